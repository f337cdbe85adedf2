"""Self-contained run folders: what an execution was scored against, written
beside ``result.json`` in files the public loaders read, and ``cgda score``,
which re-scores a folder from those files alone.

* ``reference.npz``: the reference (a :class:`~cgda_gym.Generalization`, in
  the run's features);
* ``human.npz``: the held-out human repetition (a
  :class:`~cgda_gym.FeatureTrajectory`), when the action has one;
* ``executed.npz``: the executed feature trajectory (a FeatureTrajectory);
* ``score.json``: how the judge was set (the path features, whether the
  action keeps the object in place, the objective optimized, whether the
  yardstick is ``human.npz``: ``held_out``, from cgda-gym 0.12); the score
  itself is recomputed. Without a human repetition, the yardstick is the
  demonstrations' spread that ``reference.npz`` records; a folder whose
  ``score.json`` says it had one and whose ``human.npz`` is gone is refused,
  never scored against another yardstick.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from ..core.generalization import Generalization
from ..core.trajectory import FeatureTrajectory
from ..errors import UserError
from ..task.judge import OBJECTIVES, Judge, Score
from ..validation import (check_bool, check_choice, check_format_version, check_unknown_keys,
                          parse_document, read_text)
from .naming import named
from .outputs import file_sha256

__all__ = ["write_artifacts", "score_folder", "check_result", "REFERENCE", "HUMAN", "EXECUTED", "SCORE",
           "SCORE_FORMAT_VERSION"]

REFERENCE, HUMAN, EXECUTED, SCORE = "reference.npz", "human.npz", "executed.npz", "score.json"
#: score.json's format: 2 adds in_place and the objective, and drops the
#: yardstick figure (the reference's recorded spread is the yardstick).
SCORE_FORMAT_VERSION = 2
_SCORE_KEYS = ("format_version", "path_features", "in_place", "objective")
#: keys of later versions' score.json, absent from older folders'
_OPTIONAL_KEYS = ("held_out", "sha256")


def write_artifacts(out: str | os.PathLike, spec, judge: Judge, executed: FeatureTrajectory) -> Score:
    """Write the folder's scoring files for an execution of ``spec`` judged by
    ``judge``; returns its :class:`~cgda_gym.task.judge.Score`."""
    out = Path(out)
    features = list(judge.features)
    spec.generalization.select(features).save(out / REFERENCE)
    if judge.human is not None:
        judge.human.select(features).save(out / HUMAN)
    elif (out / HUMAN).exists():
        (out / HUMAN).unlink()
    executed.save(out / EXECUTED)
    (out / SCORE).write_text(json.dumps({"format_version": SCORE_FORMAT_VERSION,
                                         "path_features": list(judge.path_features),
                                         "in_place": judge.in_place, "objective": judge.objective,
                                         "held_out": judge.human is not None,
                                         "sha256": {name: file_sha256(out / name) for name in
                                                    (REFERENCE, HUMAN, EXECUTED) if (out / name).is_file()}},
                                        indent=2) + "\n")
    return judge.score(executed)


def score_folder(out: str | os.PathLike) -> Score:
    """Re-score a run folder from its files alone (see the module docstring)."""
    out = Path(out)
    if not out.is_dir():
        what = "not a folder" if out.exists() else "no such folder"
        raise FileNotFoundError(f"{out}: {what}; give a cgda execute output folder")
    for name in (REFERENCE, EXECUTED, SCORE):
        if not (out / name).is_file():
            raise FileNotFoundError(f"{out}: no {name} here; is this a cgda execute output folder "
                                    "(of cgda-gym 0.5 or later)?")
    where = str(out / SCORE)
    settings = parse_document(read_text(out / SCORE, what="score.json"), where)
    if not isinstance(settings, dict):
        raise UserError(f"{where}: expected a JSON object")
    try:
        check_format_version(settings.get("format_version"), where, (SCORE_FORMAT_VERSION,))
    except UserError as err:
        raise named(UserError, lambda say, err=err: f"{err} (a folder of cgda-gym 0.5 or later; run it again "
                    f"with {say('overwrite', True)})") from None
    check_unknown_keys(settings, _SCORE_KEYS + _OPTIONAL_KEYS, where, what="keys")
    missing = [k for k in _SCORE_KEYS if k not in settings]
    if missing:
        raise UserError(f"{where}: missing {missing}")
    path_features, in_place = settings["path_features"], check_bool(settings["in_place"], f"{where}: in_place")
    if not (isinstance(path_features, list) and path_features
            and all(isinstance(f, str) for f in path_features)) or len(set(path_features)) < len(path_features):
        raise UserError(f"{where}: path_features must be a non-empty list of distinct feature names, "
                        f"got {path_features!r}"[:300])
    objective = check_choice(settings["objective"], f"{where}: objective", OBJECTIVES)
    held_out = check_bool(settings.get("held_out", (out / HUMAN).exists()), f"{where}: held_out")
    if held_out and not (out / HUMAN).exists():
        raise named(UserError, lambda say: f"{out / HUMAN}: missing, though {SCORE} says the run was "
                    "scored against it (the held-out human repetition); put it back, or run again with "
                    f"{say('overwrite', True)}")
    if not held_out and (out / HUMAN).exists():
        raise named(UserError, lambda say: f"{out / HUMAN}: {SCORE} says the run had no held-out "
                    f"repetition, but this file is here: remove it, or run again with {say('overwrite', True)}")
    recorded = settings.get("sha256", {})
    if not isinstance(recorded, dict):
        raise UserError(f"{where}: sha256 must be an object of file names and digests")
    for name, digest in recorded.items():   # the files as the run wrote them (cgda-gym 0.12 on)
        if name in (REFERENCE, HUMAN, EXECUTED) and (out / name).is_file() and file_sha256(out / name) != digest:
            raise named(UserError, lambda say: f"{out / name}: changed since the run wrote it (its sha256 "
                        f"is not the one {SCORE} records): the score would not be the run's; put it back, "
                        f"or run again with {say('overwrite', True)}")
    human = FeatureTrajectory.load(out / HUMAN) if held_out else None
    executed = FeatureTrajectory.load(out / EXECUTED)
    reference = Generalization.load(out / REFERENCE)
    try:
        judge = Judge(reference, executed.names, executed.tau, human=human, path_features=path_features,
                      in_place=in_place, objective=objective)
    except UserError as err:
        raise UserError(f"{out}: {err}") from None
    return judge.score(executed)


#: The measures of result.json's ``score`` that must equal the folder's own
#: re-scoring (relative tolerance: the same arithmetic on the same files).
_CHECKED = ("discrepancy", "time_error", "path_error")


def check_result(out: str | os.PathLike, result: dict, checkpoint=None, score: Score | None = None) -> None:
    """ValueError when ``result`` (a read ``result.json``) does not agree with
    its folder's own files: the score recomputed from ``score.json`` and the
    trajectories (``score``, when the caller has it already: :func:`score_folder`'s),
    and, given the run's ``checkpoint`` (:class:`~agents.checkpoint.Checkpoint`),
    its best objective and best genome. A stored figure is shown only once
    its files back it."""
    import math

    import numpy as np

    out = Path(out)
    where = out / "result.json"

    def fix(say):
        return f"the run's files disagree (one was edited): run it again with {say('overwrite', True)}"

    if score is not None or (out / SCORE).is_file():
        score = (score or score_folder(out)).to_dict()
        stored = result.get("score") or {}
        for key in _CHECKED:
            a, b = stored.get(key), score.get(key)
            if (a is None) != (b is None) or (a is not None and not math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-12)):
                raise named(UserError, lambda say: f"{where}: its score's {key} is {a!r}, the folder's "
                            f"files give {b!r}: {fix(say)}")
        if stored.get("path_features") != score.get("path_features"):
            raise named(UserError, lambda say: f"{where}: scored on {stored.get('path_features')!r}, "
                        f"{SCORE} says {score.get('path_features')!r}: {fix(say)}")
        if not math.isclose(result["best_discrepancy"], score["discrepancy"], rel_tol=1e-9, abs_tol=1e-12):
            raise named(UserError, lambda say: f"{where}: best_discrepancy {result['best_discrepancy']!r}, "
                        f"the folder's files give {score['discrepancy']!r}: {fix(say)}")
    if checkpoint is not None and checkpoint.values:
        values = np.concatenate([np.ravel(v) for v in checkpoint.values]).astype(np.float64)
        candidates = np.concatenate([np.reshape(c, (-1, checkpoint.dimension)) for c in checkpoint.candidates])
        best = int(np.argmin(values))
        genome = np.asarray(result["best_genome"], dtype=np.float64)
        if genome.shape != (checkpoint.dimension,) or not np.array_equal(genome, candidates[best]):
            raise named(UserError, lambda say: f"{where}: its best_genome is not the best of the run's "
                        f"checkpoint: {fix(say)}")
        if not math.isclose(result["best_objective"], float(values[best]), rel_tol=1e-12, abs_tol=0.0):
            raise named(UserError, lambda say: f"{where}: best_objective {result['best_objective']!r}, the "
                        f"checkpoint's best is {float(values[best])!r}: {fix(say)}")
