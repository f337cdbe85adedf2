"""``result.json`` as a typed, versioned record: :class:`RunResult`, beside
:class:`~cgda_gym.app.config.RunConfig`.

The runner writes it, and ``cgda execute``, ``cgda bench`` and the benchmark
report read it through :meth:`RunResult.read`, which checks every field's
type, finiteness and range: a hand-edited file is data to check, not to
trust, and a wrong one is refused with the file and the field named.

Format 2 (cgda-gym 0.5) holds the :class:`~cgda_gym.task.judge.Score` under
``score`` (every measure, its ratio to the human's, the verdict); format 1
(0.2 to 0.4) is recognised and refused with what to do.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import asdict, dataclass, fields
from pathlib import Path

from .. import limits
from ..errors import UserError
from ..validation import parse_document, read_text
from .naming import named

__all__ = ["RunResult", "RESULT_FORMAT_VERSION", "RESULT_FILE", "ResultError"]

RESULT_FORMAT_VERSION = 2
RESULT_FILE = "result.json"


class ResultError(UserError):
    """A result.json that is not one this version reads."""


@dataclass(frozen=True)
class RunResult:
    """What an execution ended with (see the fields' comments)."""

    action: str
    agent: str
    seed: int
    objective: str                    # what the agent optimized (CGDA-v0's objective)
    best_objective: float             # its best value
    human_objective: float | None     # the yardstick's value of it (its target)
    best_discrepancy: float           # the paper's D of the best genome's execution
    reference_discrepancy: float | None  # the yardstick's D
    ratio_to_reference: float | None  # their ratio
    evaluations: int
    budget: int | None                # the run's --max-evals
    wall_time_s: float
    history: list                     # (evaluations, best objective) after each improvement
    best_genome: list
    stop: dict                        # why it stopped: reason -> detail
    score: dict                       # Score.to_dict(): every measure, ratios, verdict
    features: list
    joints: list
    reference_sha256: str
    config: dict                      # the RunConfig's settings
    provenance: dict
    format_version: int = RESULT_FORMAT_VERSION
    # from cgda-gym 0.10 (absent from older files: None)
    first_at_human_level: dict | None = None  # {"evaluations", "seconds"} when the best first was
    start: dict | None = None         # where the search started (cgda_gym.app.start.Start.to_dict)
    # added after cgda-gym 0.13.0 (absent from older files: None)
    budget_stop: dict | None = None   # stop["max_evaluations"]'s numbers (agents.loop.BudgetStop.to_dict)

    @property
    def at_human_level(self) -> bool | None:
        return self.score.get("at_human_level")

    def to_dict(self) -> dict:
        return asdict(self)

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2)

    @classmethod
    def read(cls, path: str | os.PathLike) -> RunResult:
        """The result in ``path`` (a file, or a run folder holding result.json), checked."""
        path = Path(path)
        if path.is_dir():
            path = path / RESULT_FILE
        raw = parse_document(read_text(path, what="result file", error=ResultError,
                                       max_bytes=limits.MAX_TEXT_FILE_BYTES), str(path),
                             error=ResultError)
        return cls.from_dict(raw, where=str(path))

    @classmethod
    def from_dict(cls, raw, where: str = "result.json") -> RunResult:
        """A result from its dictionary, every field checked (errors name ``where``)."""
        if not isinstance(raw, dict):
            raise ResultError(f"{where}: expected a JSON object")
        version = raw.get("format_version", 1)
        if type(version) is not int or version != RESULT_FORMAT_VERSION:
            raise named(ResultError, lambda say: f"{where}: format_version {version!r}; this cgda-gym "
                        f"reads {RESULT_FORMAT_VERSION} (a run of cgda-gym 0.4 or earlier: run it again "
                        f"with {say('overwrite', True)})")
        names = {f.name for f in fields(cls)}
        missing = sorted(names - set(raw) - set(_OPTIONAL) - {"format_version"})
        if missing:
            raise ResultError(f"{where}: missing {missing}")
        unknown = sorted(set(raw) - names)
        if unknown:
            raise ResultError(f"{where}: unknown fields {unknown}")
        for name, kind in _SCHEMA.items():
            _check(raw.get(name), kind, f"{where}: {name}")
        for name in ("best_objective", "best_discrepancy", "wall_time_s"):
            if raw[name] < 0:
                raise ResultError(f"{where}: {name} is {raw[name]!r}, below 0")
        for name in ("human_objective", "reference_discrepancy", "ratio_to_reference"):
            if raw[name] is not None and raw[name] <= 0:
                raise ResultError(f"{where}: {name} is {raw[name]!r}; it must be above 0 or null")
        if raw["evaluations"] < 1:
            raise ResultError(f"{where}: evaluations is {raw['evaluations']}, below 1")
        for i, entry in enumerate(raw["history"]):
            if not (isinstance(entry, list) and len(entry) == 2):
                raise ResultError(f"{where}: history[{i}] must be [evaluations, best objective]")
            _check(entry[0], "int", f"{where}: history[{i}][0]")
            _check(entry[1], "float", f"{where}: history[{i}][1]")
        if raw.get("first_at_human_level") is not None:
            from .milestones import check_first

            check_first(raw["first_at_human_level"], where, ResultError)
        budget = raw.get("budget_stop")
        if budget is not None:
            if set(budget) != {"max_evals", "evaluations", "next_batch"}:
                raise ResultError(f"{where}: budget_stop must hold max_evals, evaluations and next_batch")
            for key, kind in (("max_evals", "int"), ("evaluations", "int"), ("next_batch", "int|None")):
                _check(budget[key], kind, f"{where}: budget_stop.{key}")
        for i, gene in enumerate(raw["best_genome"]):
            _check(gene, "float", f"{where}: best_genome[{i}]")
        score = raw["score"]
        for key in ("discrepancy", "time_error", "path_error"):
            _check(score.get(key), "float", f"{where}: score.{key}")
        _check(score.get("stray_m"), "float|None", f"{where}: score.stray_m")
        for key in ("discrepancy_per_feature", "ratios"):
            if not isinstance(score.get(key), dict):
                raise ResultError(f"{where}: score.{key} must be an object")
        for key, value in score["discrepancy_per_feature"].items():
            _check(value, "float", f"{where}: score.discrepancy_per_feature[{key!r}]")
        for key in ("time_error_per_feature", "gap_per_feature"):   # later versions' measures
            if key in score:
                if not isinstance(score[key], dict):
                    raise ResultError(f"{where}: score.{key} must be an object")
                for feature, value in score[key].items():
                    _check(value, "float", f"{where}: score.{key}[{feature!r}]")
        paths = score.get("path_features")
        if not (isinstance(paths, list) and paths and all(isinstance(f, str) for f in paths)):
            raise ResultError(f"{where}: score.path_features must be a non-empty list of feature names")
        human = score.get("human")
        if human is not None:
            if not isinstance(human, dict):
                raise ResultError(f"{where}: score.human must be an object or null")
            for key in ("discrepancy", "time_error", "path_error"):
                _check(human.get(key), "float|None", f"{where}: score.human.{key}")
            _check(human.get("source"), "str", f"{where}: score.human.source")
        above = score.get("above_human")
        if not (isinstance(above, list) and all(isinstance(a, str) for a in above)):
            raise ResultError(f"{where}: score.above_human must be a list of measure names")
        for key, value in score["ratios"].items():
            _check(value, "float", f"{where}: score.ratios[{key!r}]")
            if value < 0:
                raise ResultError(f"{where}: score.ratios[{key!r}] is {value!r}, below 0")
        if score.get("at_human_level") not in (True, False, None) or not isinstance(score.get("verdict"), str):
            raise ResultError(f"{where}: score.at_human_level must be true, false or null and "
                              "score.verdict a string")
        return cls(**raw)


#: Field -> its kind: int, float (finite), str, list, dict, or "X|None".
_SCHEMA = {"action": "str", "agent": "str", "seed": "int", "objective": "str",
           "best_objective": "float", "human_objective": "float|None", "best_discrepancy": "float",
           "reference_discrepancy": "float|None", "ratio_to_reference": "float|None",
           "evaluations": "int", "budget": "int|None", "wall_time_s": "float", "history": "list",
           "best_genome": "list", "stop": "dict", "score": "dict", "features": "list",
           "joints": "list", "reference_sha256": "str", "config": "dict", "provenance": "dict",
           "first_at_human_level": "dict|None", "start": "dict|None", "budget_stop": "dict|None"}
#: Fields an older result.json may lack (added after format 2 began).
_OPTIONAL = ("first_at_human_level", "start", "budget_stop")


def _check(value, kind: str, where: str) -> None:
    if kind.endswith("|None"):
        if value is None:
            return
        kind = kind[:-5]
    ok = {"int": type(value) is int,
          "float": type(value) in (int, float) and math.isfinite(value),
          "str": isinstance(value, str), "list": isinstance(value, list),
          "dict": isinstance(value, dict)}[kind]
    if not ok:
        what = {"int": "an integer", "float": "a finite number", "str": "a string",
                "list": "a list", "dict": "an object"}[kind]
        raise ResultError(f"{where} must be {what}, got {value!r}"[:300])
