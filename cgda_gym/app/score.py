"""Self-contained run folders: what an execution was scored against, written
beside ``result.json`` in files the public loaders read, and ``cgda score``,
which re-scores a folder from those files alone.

* ``reference.npz``: the reference (a :class:`~cgda_gym.Generalization`, in
  the run's features);
* ``human.npz``: the held-out human repetition (a
  :class:`~cgda_gym.FeatureTrajectory`), when the action has one;
* ``executed.npz``: the executed feature trajectory (a FeatureTrajectory);
* ``score.json``: the path features and the yardstick used when there is no
  human repetition (text; the score itself is recomputed).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from ..core.generalization import Generalization
from ..core.trajectory import FeatureTrajectory
from ..task.scoring import score

__all__ = ["write_artifacts", "score_folder", "REFERENCE", "HUMAN", "EXECUTED", "SCORE"]

REFERENCE, HUMAN, EXECUTED, SCORE = "reference.npz", "human.npz", "executed.npz", "score.json"


def write_artifacts(out: str | os.PathLike, spec, features, executed: FeatureTrajectory) -> dict:
    """Write the folder's scoring files for an execution of ``spec`` observed
    in ``features``; returns its :func:`~cgda_gym.task.scoring.score`."""
    out = Path(out)
    features = list(features)
    reference = spec.generalization.select(features)
    reference.save(out / REFERENCE)
    human = spec.human.select(features) if spec.human is not None else None
    if human is not None:
        human.save(out / HUMAN)
    elif (out / HUMAN).exists():
        (out / HUMAN).unlink()
    executed.save(out / EXECUTED)
    path = [f for f in (spec.path_features or features) if f in features] or features
    yardstick = None if human is not None else reference.yardstick()
    (out / SCORE).write_text(json.dumps({"format_version": 1, "path_features": path,
                                         "yardstick": yardstick}, indent=2) + "\n")
    return score(executed, reference, human=human, path_features=path, yardstick=yardstick)


def score_folder(out: str | os.PathLike) -> dict:
    """Re-score a run folder from its files alone (see the module docstring)."""
    out = Path(out)
    for name in (REFERENCE, EXECUTED, SCORE):
        if not (out / name).is_file():
            raise FileNotFoundError(f"{out}: no {name} here; is this a cgda execute output folder "
                                    "(of cgda-gym 0.2 or later)?")
    try:
        settings = json.loads((out / SCORE).read_text())
    except ValueError as err:
        raise ValueError(f"{out / SCORE}: not valid JSON: {err}") from None
    if not isinstance(settings, dict) or settings.get("format_version") != 1:
        raise ValueError(f"{out / SCORE}: expected a JSON object with format_version 1")
    human = FeatureTrajectory.load(out / HUMAN) if (out / HUMAN).is_file() else None
    return score(FeatureTrajectory.load(out / EXECUTED), Generalization.load(out / REFERENCE),
                 human=human, path_features=settings.get("path_features"),
                 yardstick=settings.get("yardstick"))
