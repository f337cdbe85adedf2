"""One typed record of a run's settings: :class:`RunConfig`.

It drives ``cgda execute``, ``--resume`` and the benchmarks through one
:func:`cgda_gym.app.run.run`; ``run.json`` is this record serialized with a
format version, and the command line's options and help text are its fields'.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from dataclasses import MISSING, asdict, dataclass, field, fields
from functools import cached_property
from pathlib import Path

from .. import limits
from ..errors import UserError
from ..task.judge import EXECUTION_OBJECTIVE
from ..validation import (check_bool, check_choice, check_format_version, check_int, check_unknown_keys, differences,
                          parse_document)

__all__ = ["RunConfig", "RUN_FORMAT_VERSION", "ConfigError", "WHERE_AND_HOW"]

RUN_FORMAT_VERSION = 1
#: The most candidates one ask may hold (a batch is held in memory, and
#: evaluated, at once).
MAX_BATCH = 10_000
#: Fields that say where and how a run is evaluated, never what it computes:
#: they may differ between a run and its checkpoint or a later look at its folder.
WHERE_AND_HOW = ("out", "workers", "backend", "ray_address")
#: The key of run.json that records a run's inputs (:mod:`cgda_gym.app.run`):
#: not a setting, so a RunConfig read from run.json leaves it out.
INPUTS = "inputs"
#: Where a run's search starts (:mod:`cgda_gym.app.start`).
INITS = ("best", "replay", "home")
#: What a run may stop at besides its budget and its agent's own stop.
UNTILS = ("human-level",)
#: The value of a setting that a run.json or checkpoint of an older version
#: lacks: what that version did (0.9 searched from the home pose).
_BEFORE = {"init": "home"}
#: Environment options a run may not set: the run sets them itself.
#: CGDA-v0's options that a run sets itself, and what the user gives instead.
_RUN_OWNED_ENV = {"action": "give the action as `action` (--action)",
                  "ground_truth": "the run records the camera's features; ground truth is for "
                                  "gym.make(\"CGDA-v0\", ground_truth=True)",
                  "render_mode": "a run renders its video with --video"}


class ConfigError(UserError):
    """A run's settings are invalid, or a run.json cannot be read."""


def _help(text: str, **kw):
    return field(metadata={"help": text}, **kw)


@dataclass(frozen=True)
class RunConfig:
    """The settings of one execution run (one action, one agent, one seed)."""

    action: str = _help("a built-in or registered action (move, rotate, wax, paint), a spec "
                        "file (.toml, .json) or a saved generalization (.npz)", default="wax")
    agent: str = _help("the optimizer: ga, cmaes, random, ppo, sac, replay (kinematic imitation, "
                       "no search), or a plugin's name", default="ga")
    seed: int = _help("seeds the agent (every episode resets with seed 0)", default=0)
    max_evals: int | None = _help("the evaluation budget in episodes (default: the agent's own "
                                  "stop; random, ppo and sac need one)", default=None)
    batch: int | None = _help("candidates per ask (default: the agent's own); a setting of the "
                              "run, so results never depend on the number of workers", default=None)
    workers: int = _help("evaluation workers", default=1)
    backend: str | None = _help("evaluation backend: serial, process, thread or ray (default: ray "
                                "with a ray_address, else serial for one worker, process for "
                                "more; $RAY_ADDRESS alone does not choose ray)", default=None)
    ray_address: str | None = _help("a Ray cluster's address, where the ray backend connects "
                                    "(default: $RAY_ADDRESS if set, else a local Ray for the run)", default=None)
    out: str | None = _help("output folder (default runs/ACTION-AGENT-SEED)", default=None)
    video: bool = _help("also record video/best.mp4: the best execution at the camera's 10 frames per second, from the env's camera_name (--env camera_name=closeup for a close-up of the object)", default=False)
    init: str = _help("where the search starts: best (the default: evaluate the home pose and the "
                      "replayed demonstration, start from the better), replay (the demonstrated "
                      "motion through inverse kinematics, refined with small steps) or home (the "
                      "home pose, cgda-gym 0.9's start)", default="best")
    until: str | None = _help("stop early: human-level (when the best execution first reaches "
                              "human level on every measure)", default=None)
    agent_options: Mapping = _help("the agent's own options, KEY=VALUE", default_factory=dict)
    env: Mapping = _help("CGDA-v0 options, KEY=VALUE (e.g. n_waypoints=12; objective defaults to "
                         f"{EXECUTION_OBJECTIVE!r} here)", default_factory=dict)

    def __post_init__(self):
        for name in ("action", "agent"):
            value = getattr(self, name)
            if not isinstance(value, str) or not value:
                raise ConfigError(f"{name} must be a non-empty string, got {value!r}")
        check_int(self.seed, "seed", 0, limits.MAX_SEED, error=ConfigError)
        check_int(self.max_evals, "max_evals", 1, limits.MAX_BUDGET, optional=True, error=ConfigError)
        check_int(self.batch, "batch", 1, MAX_BATCH, optional=True, error=ConfigError)
        check_int(self.workers, "workers", 1, error=ConfigError)
        for name in ("backend", "ray_address"):
            value = getattr(self, name)
            if value is not None and (not isinstance(value, str) or not value):
                raise ConfigError(f"{name} must be a non-empty string or None, got {value!r}")
        if self.out is not None and (not isinstance(self.out, (str, os.PathLike)) or not os.fspath(self.out)):
            raise ConfigError(f"out must be a folder's path, got {self.out!r}")
        check_bool(self.video, "video", error=ConfigError)
        check_choice(self.init, "init", INITS, error=ConfigError)
        if self.until is not None:
            check_choice(self.until, "until", UNTILS, error=ConfigError)
        for name in ("agent_options", "env"):
            value = getattr(self, name)
            if not isinstance(value, Mapping) or not all(isinstance(k, str) for k in value):
                raise ConfigError(f"{name} must be a mapping of option names to values, got {value!r}")
            _check_json(value, name)
            # as run.json will hold it (tuples become lists), so a config survives the round trip
            object.__setattr__(self, name, json.loads(json.dumps(dict(value))))
        if "objective" not in self.env:  # written out, so run.json says what was optimized
            object.__setattr__(self, "env", {"objective": EXECUTION_OBJECTIVE, **self.env})
        owned = [k for k in self.env if k in _RUN_OWNED_ENV]
        if owned:
            raise ConfigError(f"env options {owned} are set by the run itself: "
                              + "; ".join(f"{k}: {_RUN_OWNED_ENV[k]}" for k in owned))

    @property
    def out_dir(self) -> Path:
        """The output folder."""
        if self.out is not None:
            return Path(self.out)
        stem = Path(self.action).stem if self.action.endswith((".npz", ".toml", ".json")) else self.action
        variant = self.env.get("variant")
        scene = f"-{variant}" if isinstance(variant, str) and variant != "nominal" else ""
        return Path("runs") / f"{stem}{scene}-{self.agent}-{self.seed}"

    def settings(self, recorded: Mapping | None = None) -> dict:
        """The settings a run's result depends on, as run.json holds them: every
        field but where and how it is evaluated (:data:`WHERE_AND_HOW`). A
        checkpoint records them; a folder's run is the same run if they agree.
        Given the ``recorded`` settings of an older version's run, those it
        lacks are left out (:meth:`differences` takes them as that version's)."""
        settings = {k: v for k, v in json.loads(self.to_json()).items()
                    if k not in WHERE_AND_HOW and k != "format_version"}
        if recorded is not None:
            settings = {k: v for k, v in settings.items()
                        if k in recorded or (k not in _BEFORE and k != "until")}
        return settings

    def differences(self, recorded: Mapping) -> list[tuple[str, object, object]]:
        """(name, recorded value, this config's value) for each of :meth:`settings`
        on which ``recorded`` (another config's settings) disagrees."""
        ignored = (*WHERE_AND_HOW, "format_version")
        recorded = {**_BEFORE, **recorded}
        return differences({k: v for k, v in recorded.items() if k not in ignored}, self.settings())

    def to_json(self) -> str:
        """``run.json``'s text: the fields and the format version."""
        return self._json

    @cached_property
    def _json(self) -> str:
        """:meth:`to_json`'s text, made once: a run reads its config's settings
        several times (its checkpoint, the folder's run, its result), and the
        config is frozen."""
        return json.dumps({"format_version": RUN_FORMAT_VERSION, **asdict(self)}, indent=2) + "\n"

    @classmethod
    def from_json(cls, text: str, where: str = "run.json") -> RunConfig:
        """The config ``to_json`` wrote; errors name ``where``."""
        raw = parse_document(text, where, error=ConfigError)
        if not isinstance(raw, dict):
            raise ConfigError(f"{where}: expected a JSON object")
        check_format_version(raw.pop("format_version", None), where, (RUN_FORMAT_VERSION,),
                             hint=" (a run.json of cgda-gym 0.1 has none: start that run again)",
                             error=ConfigError)
        raw.pop(INPUTS, None)
        for key, value in _BEFORE.items():   # an older version's run.json: what it did
            raw.setdefault(key, value)
        check_unknown_keys(raw, [f.name for f in fields(cls)], where, error=ConfigError)
        try:
            return cls(**raw)
        except ConfigError as err:
            raise ConfigError(f"{where}: {err}") from None

    @classmethod
    def help(cls) -> dict[str, str]:
        """Field name -> help text."""
        return {f.name: f.metadata["help"] for f in fields(cls)}

    @classmethod
    def defaults(cls) -> dict:
        """Field name -> default value."""
        return {f.name: (f.default if f.default is not MISSING else f.default_factory())
                for f in fields(cls)}


def _check_json(value, where: str) -> None:
    """Settings must survive run.json unchanged: JSON types, finite numbers."""
    if isinstance(value, Mapping):
        for k, v in value.items():
            _check_json(v, f"{where}.{k}")
    elif isinstance(value, (list, tuple)):
        for i, v in enumerate(value):
            _check_json(v, f"{where}[{i}]")
    elif isinstance(value, float) and not math.isfinite(value):
        raise ConfigError(f"{where} must be a finite number, got {value!r}")
    elif value is not None and not isinstance(value, (str, bool, int, float)):
        raise ConfigError(f"{where} must be a JSON value (string, number, bool, list, mapping), "
                          f"got {type(value).__name__}")
