"""A bench's config: :class:`BenchConfig` from a TOML file, a preset or the
command line's agents; every setting checked when it is made."""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, field, fields
from pathlib import Path

from ... import limits
from ...errors import UserError
from ...validation import check_choice, check_int, check_unknown_keys, parse_document, read_text
from ..config import INITS, UNTILS
from ..options import key_values

__all__ = ["BenchConfig", "BenchError", "load_config", "preset", "preset_names", "parse_agent",
           "config_from_dict", "agent_variants", "safe_name", "PRESETS", "AGENT_VARIANTS", "AGENT_KEYS"]

PRESETS = Path(__file__).parents[1] / "presets"
#: named agent variants (label -> agent and options) shared by every config
AGENT_VARIANTS = PRESETS / "agents.toml"
#: keys of an agent's table that are not the agent's options
AGENT_KEYS = ("agent", "episodes", "steps")
_UNSAFE = re.compile(r"[^A-Za-z0-9._-]")


class BenchError(UserError):
    """A bench config is invalid, or a job's folder holds other settings."""


def _toml(path: Path) -> dict:
    return parse_document(read_text(path, what="bench config", error=BenchError), str(path), "TOML",
                          error=BenchError)


def safe_name(text: str) -> str:
    """``text`` as a file name that is valid on every file system."""
    return _UNSAFE.sub("_", text).strip(".") or "_"  # Windows refuses names ending in a dot


@dataclass(frozen=True)
class BenchConfig:
    """What a bench runs: actions x agents x seeds, with a budget in episodes.

    Attributes:
        actions: label -> {"action": name or spec file, "env": CGDA-v0 options}.
        agents: label -> {"agent": registered name, "options": {...},
            "episodes": int or None, "steps": int or None}.
        seeds: the agents' seeds.
        budget: episodes per run (None: each agent's own stop, or its table's).
        workers: evaluation workers per run.
        jobs: runs at once.
        env: CGDA-v0 options of every run (an action's own win).
        robots: the robot axis: each action runs with each of these robots
            (built-in names or robot files; empty: the env's robot, else ``teo``).
        init: where every run's search starts (``best``, ``replay``, ``home``;
            :mod:`cgda_gym.app.start`).
        until: ``"human-level"``: every run stops when its best first reaches
            human level on every measure (None: at its budget or its agent's stop).
        out: the output folder.
        description: one line saying what it is.
    """

    actions: dict
    agents: dict
    seeds: tuple = (0,)
    budget: int | None = None
    workers: int = 1
    jobs: int = 1
    env: dict = field(default_factory=dict)
    robots: tuple = ()
    init: str = "best"
    until: str | None = None
    out: str = "runs/bench"
    description: str = ""

    def __post_init__(self):
        if not self.actions:
            raise BenchError("a bench needs at least one action")
        if not self.agents:
            raise BenchError("a bench needs at least one agent")
        if isinstance(self.seeds, (str, bytes)) or not isinstance(self.seeds, (list, tuple)) \
                or not self.seeds:
            raise BenchError(f"seeds must be a non-empty list of integers >= 0 (e.g. seeds = [0, 1, "
                             f"2]), got {self.seeds!r}")
        for seed in self.seeds:
            check_int(seed, "each seed", 0, limits.MAX_SEED, error=BenchError)
        if len(set(self.seeds)) != len(self.seeds):
            raise BenchError(f"seeds are repeated: {list(self.seeds)}")
        if not isinstance(self.out, (str, os.PathLike)) or not os.fspath(self.out):
            raise BenchError(f"out must be a folder's path (a string), got {self.out!r}")
        if not isinstance(self.description, str):
            raise BenchError(f"description must be text, got {self.description!r}")
        check_int(self.budget, "budget", 1, limits.MAX_BUDGET, optional=True, error=BenchError)
        check_choice(self.init, "init", INITS, error=BenchError)
        if self.until is not None:
            check_choice(self.until, "until", UNTILS, error=BenchError)
        check_int(self.workers, "workers", 1, error=BenchError)
        check_int(self.jobs, "jobs", 1, limits.MAX_CONCURRENT_JOBS, error=BenchError)
        if isinstance(self.robots, (str, bytes)) or not isinstance(self.robots, (list, tuple)) \
                or not all(isinstance(r, str) and r for r in self.robots):
            raise BenchError(f"robots must be a list of robots' names or robot files, got {self.robots!r}")
        if len(set(self.robots)) != len(self.robots):
            raise BenchError(f"robots are repeated: {list(self.robots)}")
        if self.robots and ("robot" in self.env or any("robot" in a.get("env", {})
                                                         for a in self.actions.values())):
            raise BenchError("robots is the bench's robot axis: an action's env or the bench's env "
                             "names a robot too; give one of them")
        planned = len(self.actions) * max(1, len(self.robots)) * len(self.agents) * len(self.seeds)
        if planned > limits.MAX_BENCH_JOBS:
            raise BenchError(f"{len(self.actions)} actions x {max(1, len(self.robots))} robots x "
                             f"{len(self.agents)} agents x "
                             f"{len(self.seeds)} seeds make {planned:,} jobs, more than the "
                             f"{limits.MAX_BENCH_JOBS:,} of a bench (cgda_gym.limits.MAX_BENCH_JOBS)")
        for label, agent in self.agents.items():
            check_int(agent.get("episodes"), f"agent {label!r}: episodes", 1, limits.MAX_BUDGET,
                      optional=True, error=BenchError)
            check_int(agent.get("steps"), f"agent {label!r}: steps", 1, limits.MAX_BUDGET,
                      optional=True, error=BenchError)
            if agent.get("episodes") is not None and agent.get("steps") is not None:
                raise BenchError(f"agent {label!r}: give episodes or steps, not both")


def agent_table(label: str, table, variants: dict, where: str) -> dict:
    """The agent table ``label`` of a config (or of ``--agents``), checked,
    on top of its variant's options unless it names an agent itself."""
    if not isinstance(table, dict):
        raise BenchError(f"{where}: agent {label!r} must be a table of options, got {table!r}")
    base = dict(variants.get(label, {})) if "agent" not in table else {}
    merged = {**base, **table}
    name = merged.pop("agent", label)
    entry = {"agent": name, "episodes": merged.pop("episodes", None), "steps": merged.pop("steps", None),
             "options": merged}
    if not isinstance(name, str) or not name:
        raise BenchError(f"{where}: agent {label!r}: `agent` must be a registered agent's name")
    return entry


def _action_table(label: str, table, where: str) -> dict:
    if not isinstance(table, dict):
        raise BenchError(f"{where}: action {label!r} must be a table (e.g. {{}} or "
                         f"{{env = {{...}}}}), got {table!r}")
    unknown = sorted(set(table) - {"action", "env"})
    if unknown:
        raise BenchError(f"{where}: action {label!r}: unknown keys {unknown} (known: action, env)")
    env = table.get("env", {})
    if not isinstance(env, dict):
        raise BenchError(f"{where}: action {label!r}: env must be a table of CGDA-v0 options")
    return {"action": table.get("action", label), "env": dict(env)}


def agent_variants() -> dict:
    """The named agent variants of ``presets/agents.toml`` (label -> table)."""
    return _toml(AGENT_VARIANTS)


def config_from_dict(raw: dict, where: str = "the bench config", base: Path | None = None) -> BenchConfig:
    """A BenchConfig from a TOML file's tables; errors name ``where``; robot
    files (in ``robots``, ``[env]`` and the actions' ``env``) are relative to
    ``base`` (the config's folder), and so are the actions' spec files found
    there (others, as before 0.14, to the working folder)."""
    check_unknown_keys(raw, [f.name for f in fields(BenchConfig)], where, error=BenchError)
    variants = agent_variants()
    actions = raw.get("actions", {})
    agents = raw.get("agents", {})
    for key, items in (("actions", actions), ("agents", agents)):
        if isinstance(items, list) and not all(isinstance(a, str) and a for a in items):
            raise BenchError(f"{where}: {key} as a list must list names, got {items!r}")
    if isinstance(actions, list):
        actions = {a: {} for a in actions}
    if isinstance(agents, list):
        agents = {a: {} for a in agents}
    if not isinstance(actions, dict) or not isinstance(agents, dict):
        raise BenchError(f"{where}: actions and agents must be tables (or lists of names)")
    env = raw.get("env", {})
    if not isinstance(env, dict):
        raise BenchError(f"{where}: env must be a table of CGDA-v0 options")
    settings = {k: raw[k] for k in ("budget", "workers", "jobs", "out", "description", "init", "until")
                if k in raw}

    def beside(name, suffixes=(".toml",)):   # a file named in the config: relative to the config's folder
        return os.fspath(base / name) if base is not None and isinstance(name, str) \
            and name.endswith(suffixes) else name

    robots = raw.get("robots", ())
    if isinstance(robots, list):
        robots = [beside(r) for r in robots]
    if isinstance(env, dict) and "robot" in env:
        env = {**env, "robot": beside(env["robot"])}
    for table in actions.values():
        if isinstance(table, dict) and isinstance(table.get("env"), dict) and "robot" in table["env"]:
            table["env"] = {**table["env"], "robot": beside(table["env"]["robot"])}
    tables = {"actions": {label: _action_table(label, t, where) for label, t in actions.items()},
              "agents": {label: agent_table(label, t, variants, where) for label, t in agents.items()}}
    for table in tables["actions"].values():
        # an action's spec file beside the config, as a robot file; one not there is looked for,
        # as before 0.14, from the working folder
        found = beside(table["action"], (".toml", ".json", ".npz"))
        if found != table["action"] and Path(found).exists():
            table["action"] = found
    try:
        seeds = raw.get("seeds", (0,))
        return BenchConfig(**tables, seeds=tuple(seeds) if isinstance(seeds, list) else seeds,
                           env=dict(env), robots=tuple(robots) if isinstance(robots, list) else robots,
                           **settings)
    except BenchError as err:
        raise BenchError(f"{where}: {err}") from None


def load_config(path: str | os.PathLike) -> BenchConfig:
    """The bench config in a TOML file."""
    return config_from_dict(_toml(Path(path)), where=str(path), base=Path(path).parent)


def preset_names() -> list[str]:
    """The shipped presets (``smoke``, ``paper``, ``rl``)."""
    return sorted(p.stem for p in PRESETS.glob("*.toml") if p != AGENT_VARIANTS)


def preset(name: str) -> BenchConfig:
    """A shipped preset by name."""
    if name not in preset_names():
        raise BenchError(f"no bench preset named {name!r}; available: {', '.join(preset_names())}")
    return load_config(PRESETS / f"{name}.toml")


def parse_agent(text: str) -> tuple[str, dict]:
    """``ga:population=10,mutation=uniform`` -> label and agent table; the
    trailing ``:``-separated parts holding ``=`` are options (``ng:NGOpt`` is a
    name, ``ng:PSO:budget=500`` a name with an option). A label of
    ``presets/agents.toml`` (``ga-lab``) stands for its variant."""
    parts = text.split(":")
    split = len(parts)
    while split > 1 and "=" in parts[split - 1]:
        split -= 1
    name = ":".join(parts[:split])
    expected = f"--agents {text!r}: expected NAME[:KEY=VALUE[,KEY=VALUE...]]"
    try:
        options = key_values(",".join(parts[split:]).split(",") if split < len(parts) else [], "--agents")
    except ValueError:
        raise BenchError(expected) from None
    if "=" in name or not name:
        raise BenchError(expected)
    table = {"agent": name, **options} if options else {}
    return (text if options else name), table
