"""``cgda bench``: many runs (action x agent x seed), resumable, and a report.

    cgda bench --preset smoke                      # or paper, rl (cgda_gym/app/presets/*.toml)
    cgda bench --config mine.toml --out runs/mine
    cgda bench --actions wax move --agents ga cmaes ga:population=10 ng:NGOpt \\
               --seeds 0 1 2 --budget 1000 --jobs 2
    cgda bench --preset paper --dry-run            # the jobs and an estimate of their time

Each job is one :func:`cgda_gym.app.run.run` of a
:class:`~cgda_gym.app.config.RunConfig`, in its own folder ``OUT/jobs/<action>-<agent>-<seed>``
(characters other than letters, digits, ``.``, ``_`` and ``-`` become ``_``:
``ng:NGOpt`` is ``ng_NGOpt``), run in its own process, ``--jobs`` at once. A
rerun with the same settings skips the jobs whose folder holds a
``result.json`` and a ``run.json`` with the job's settings
(``RunConfig.settings()``: where and how a run is evaluated, such as ``out``
and ``workers``, aside), resumes the interrupted ones from their checkpoint
(starts those of agents that are not checkpointed again), and refuses, before running anything,
a job whose folder holds other settings. A job that fails is recorded (its
traceback in the job's ``error.txt``, its message in ``summary.json``) and the
others go on. The report (:mod:`cgda_gym.app.report`) is written at the end:
``summary.md``, ``summary.json`` and the plots.

A bench config (TOML; the presets are examples)::

    description = "..."
    out = "runs/bench-mine"          # default output folder (--out overrides)
    seeds = [0, 1, 2]
    budget = 1000                    # episodes per run (an agent's own `episodes` or
                                     # `steps` overrides it)
    workers = 1                      # evaluation workers per run
    jobs = 2                         # runs at once
    [env]                            # CGDA-v0 options of every run
    n_waypoints = 4
    [actions]                        # label = {action = NAME-or-spec-file, env = {...}}
    wax = { env = { features = ["x", "y", "z"] } }
    [agents]                         # label = {agent = NAME, episodes = N, steps = N, options...}
    ga = {}
    ga-small = { agent = "ga", population = 10 }
    ppo = { steps = 200_000, n_envs = 4 }

An agent label found in ``presets/agents.toml`` (e.g. ``ga-lab``) takes the
agent and options written there. An agent whose factory declares
``takes_budget`` (the ``ng:`` family) is given the run's budget as its
``budget`` option unless one is set.
"""

from __future__ import annotations

import inspect
import json
import math
import os
import re
import signal
import sys
import time
import traceback
from dataclasses import dataclass, field, fields, replace
from pathlib import Path

from .. import limits
from ..validation import check_int, check_unknown_keys
from .config import ConfigError, RunConfig
from .options import key_values

__all__ = ["BenchConfig", "Job", "BenchError", "load_config", "preset", "preset_names", "plan",
           "job_state", "run_bench", "estimate", "add_arguments", "cmd_bench", "PRESETS"]

PRESETS = Path(__file__).with_name("presets")
#: named agent variants (label -> agent and options) shared by every config
AGENT_VARIANTS = PRESETS / "agents.toml"
#: keys of an agent's table that are not the agent's options
AGENT_KEYS = ("agent", "episodes", "steps")
JOBS_FOLDER = "jobs"
#: episodes (at least: an agent's first ask may cost more) timed per action and agent by --dry-run
PROBE_EPISODES = 40
#: seconds between two looks at the running jobs
POLL_S = 0.2
#: seconds a job may take to exit after an interruption before it is terminated
GRACE_S = 10.0
_UNSAFE = re.compile(r"[^A-Za-z0-9._-]")


class BenchError(ValueError):
    """A bench config is invalid, or a job's folder holds other settings."""


def _toml(path: Path) -> dict:
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        import tomli as tomllib
    try:
        with open(path, "rb") as f:
            return tomllib.load(f)
    except FileNotFoundError:
        raise BenchError(f"{path}: no such bench config") from None
    except tomllib.TOMLDecodeError as err:
        raise BenchError(f"{path}: not valid TOML: {err}") from None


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
            check_int(seed, "each seed", 0, error=BenchError)
        if len(set(self.seeds)) != len(self.seeds):
            raise BenchError(f"seeds are repeated: {list(self.seeds)}")
        if not isinstance(self.out, (str, os.PathLike)) or not os.fspath(self.out):
            raise BenchError(f"out must be a folder's path (a string), got {self.out!r}")
        if not isinstance(self.description, str):
            raise BenchError(f"description must be text, got {self.description!r}")
        check_int(self.budget, "budget", 1, limits.MAX_BUDGET, optional=True, error=BenchError)
        check_int(self.workers, "workers", 1, error=BenchError)
        check_int(self.jobs, "jobs", 1, limits.MAX_CONCURRENT_JOBS, error=BenchError)
        planned = len(self.actions) * len(self.agents) * len(self.seeds)
        if planned > limits.MAX_BENCH_JOBS:
            raise BenchError(f"{len(self.actions)} actions x {len(self.agents)} agents x "
                             f"{len(self.seeds)} seeds make {planned:,} jobs, more than the "
                             f"{limits.MAX_BENCH_JOBS:,} of a bench (cgda_gym.limits.MAX_BENCH_JOBS)")
        for label, agent in self.agents.items():
            check_int(agent.get("episodes"), f"agent {label!r}: episodes", 1, limits.MAX_BUDGET,
                      optional=True, error=BenchError)
            check_int(agent.get("steps"), f"agent {label!r}: steps", 1, limits.MAX_BUDGET,
                      optional=True, error=BenchError)
            if agent.get("episodes") is not None and agent.get("steps") is not None:
                raise BenchError(f"agent {label!r}: give episodes or steps, not both")


def _agent_table(label: str, table, variants: dict, where: str) -> dict:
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


def config_from_dict(raw: dict, where: str = "the bench config") -> BenchConfig:
    """A BenchConfig from a TOML file's tables; errors name ``where``."""
    check_unknown_keys(raw, [f.name for f in fields(BenchConfig)], where, error=BenchError)
    variants = agent_variants()
    actions = raw.get("actions", {})
    agents = raw.get("agents", {})
    if isinstance(actions, list):
        actions = {a: {} for a in actions}
    if isinstance(agents, list):
        agents = {a: {} for a in agents}
    if not isinstance(actions, dict) or not isinstance(agents, dict):
        raise BenchError(f"{where}: actions and agents must be tables (or lists of names)")
    env = raw.get("env", {})
    if not isinstance(env, dict):
        raise BenchError(f"{where}: env must be a table of CGDA-v0 options")
    settings = {k: raw[k] for k in ("budget", "workers", "jobs", "out", "description") if k in raw}
    tables = {"actions": {label: _action_table(label, t, where) for label, t in actions.items()},
              "agents": {label: _agent_table(label, t, variants, where) for label, t in agents.items()}}
    try:
        seeds = raw.get("seeds", (0,))
        return BenchConfig(**tables, seeds=tuple(seeds) if isinstance(seeds, list) else seeds,
                           env=dict(env), **settings)
    except BenchError as err:
        raise BenchError(f"{where}: {err}") from None


def load_config(path: str | os.PathLike) -> BenchConfig:
    """The bench config in a TOML file."""
    return config_from_dict(_toml(Path(path)), where=str(path))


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


# -- jobs ----------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Job:
    """One run of a bench: its labels and the RunConfig it executes."""

    action: str
    agent: str
    seed: int
    config: RunConfig

    @property
    def folder(self) -> Path:
        return Path(self.config.out)

    @property
    def name(self) -> str:
        return self.folder.name


def _default_waypoints() -> int:
    from ..task.env import CGDAEnv
    return int(inspect.signature(CGDAEnv).parameters["n_waypoints"].default)


def plan(bench: BenchConfig, out: str | os.PathLike | None = None) -> list[Job]:
    """Every job of ``bench``, actions first, then agents, then seeds, each with
    its folder under ``out`` (default ``bench.out``) and its episode budget."""
    import agents

    root = Path(out if out is not None else bench.out)
    jobs, folders = [], {}
    for action_label, action in bench.actions.items():
        env = {**bench.env, **action["env"]}
        for agent_label, agent in bench.agents.items():
            try:
                made_by = agents.factory(agent["agent"])
            except (KeyError, ImportError) as err:
                message = err.args[0] if err.args else err
                raise BenchError(f"agent {agent_label!r}: {message}") from None
            episodes = agent["episodes"] or bench.budget
            if agent["steps"] is not None:
                waypoints = int(env.get("n_waypoints", _default_waypoints()))
                episodes = max(1, agent["steps"] // waypoints)
            if episodes is None and made_by.needs_budget:
                raise BenchError(f"agent {agent_label!r} never stops by itself: give the bench a "
                                 "budget (--budget, or `episodes`/`steps` in its table)")
            options = dict(agent["options"])
            if getattr(made_by, "takes_budget", False) and episodes is not None:
                options.setdefault("budget", episodes)
            for seed in bench.seeds:
                name = safe_name(f"{action_label}-{agent_label}-{seed}")
                if name.lower() in folders:
                    raise BenchError(f"jobs {folders[name.lower()]} and {(action_label, agent_label, seed)} "
                                     f"would share the folder {name!r}: rename a label")
                folders[name.lower()] = (action_label, agent_label, seed)
                try:
                    config = RunConfig(action=action["action"], agent=agent["agent"], seed=seed,
                                       max_evals=episodes, workers=bench.workers,
                                       out=os.fspath(root / JOBS_FOLDER / name), agent_options=options,
                                       env=env)
                except ConfigError as err:
                    raise BenchError(f"job {name}: {err}") from None
                jobs.append(Job(action_label, agent_label, seed, config))
    return jobs


def job_state(job: Job) -> tuple[str, str]:
    """(state, detail): ``new`` (nothing there yet), ``done`` (finished with the
    same settings), ``unfinished`` (same settings, no result yet: interrupted
    or failed) or ``changed`` (other settings; detail names the differences)."""
    settings = job.folder / "run.json"
    if not settings.is_file():
        return "new", ""
    try:
        saved = RunConfig.from_json(settings.read_text(), where=str(settings))
    except ConfigError as err:
        return "changed", str(err)
    wrong = job.config.differences(saved.settings())
    if wrong:
        return "changed", "; ".join(f"{name} was {old!r}, is now {new!r}" for name, old, new in wrong)
    if (job.folder / "result.json").is_file():
        return "done", ""
    return "unfinished", ""


def _check_unchanged(jobs: list[Job]) -> None:
    changed = [(job, detail) for job in jobs for state, detail in [job_state(job)] if state == "changed"]
    if changed:
        lines = "\n".join(f"  {job.folder}: {detail}" for job, detail in changed)
        raise BenchError(f"{len(changed)} job(s) ran before with other settings:\n{lines}\n"
                         "give another --out, or delete those folders to run them again")


# -- running -------------------------------------------------------------------------------------

def _die_with_parent() -> None:
    """Linux: this process gets SIGTERM when the bench that started it dies."""
    if sys.platform.startswith("linux"):
        import ctypes
        try:
            ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
        except OSError:
            pass


def _job_main(config_json: str, mode: str) -> None:
    """A job's process: run it (``mode``: fresh, resume or overwrite); a
    failure leaves its traceback in error.txt."""
    _die_with_parent()
    from .run import run

    config = RunConfig.from_json(config_json)
    error = Path(config.out) / "error.txt"
    try:
        run(config, progress=False, resume=mode == "resume", overwrite=mode == "overwrite")
    except KeyboardInterrupt:
        sys.exit(130)
    except BaseException as err:  # recorded, then the bench goes on
        Path(config.out).mkdir(parents=True, exist_ok=True)
        error.write_text(f"{type(err).__name__}: {err}\n\n{traceback.format_exc()}")
        sys.exit(1)
    error.unlink(missing_ok=True)


def _start(job: Job, context):
    import agents

    mode = "fresh"
    if job_state(job)[0] == "unfinished":  # interrupted or failed before: go on, or start again
        mode = "resume" if agents.factory(job.config.agent).checkpointable else "overwrite"
    process = context.Process(target=_job_main, args=(job.config.to_json(), mode), daemon=False,
                              name=f"cgda-bench {job.name}")
    process.start()
    return process


def _outcome(job: Job, exitcode: int | None) -> dict:
    error = job.folder / "error.txt"
    if exitcode == 0 and (job.folder / "result.json").is_file():
        return {"status": "done"}
    if exitcode == 130 or exitcode == -signal.SIGINT:
        return {"status": "interrupted"}
    if error.is_file():
        return {"status": "failed", "error": error.read_text().split("\n", 1)[0]}
    return {"status": "failed", "error": f"the job's process ended with exit code {exitcode}"}


def _line(job: Job, outcome: dict, seconds: float) -> str:
    head = f"{job.action} / {job.agent} / seed {job.seed}"
    if outcome["status"] == "done":
        result = json.loads((job.folder / "result.json").read_text())
        ratio, total = result.get("ratio_to_reference"), result["wall_time_s"]
        return (f"{head}: D = {result['best_discrepancy']:.4g}"
                + (f" (ratio to human {ratio:.3g})" if ratio is not None else "")
                + f", {result['evaluations']} episodes, {total:.0f} s"
                # a resumed run's wall time counts its earlier sittings; its process, this one
                + (f" (resumed: {seconds:.0f} s of it in this sitting)" if seconds < total else ""))
    return f"{head}: {outcome['status'].upper()}" + (f": {outcome['error']}" if "error" in outcome else "")


def run_bench(bench: BenchConfig, out: str | os.PathLike | None = None, *, jobs: int | None = None,
              report: bool = True, log=print) -> dict:
    """Run every job of ``bench`` not finished yet, ``jobs`` at once (default
    ``bench.jobs``), then write the report; returns the summary (also in
    ``OUT/summary.json``). KeyboardInterrupt stops the jobs (they keep their
    checkpoints), writes the report of what is finished and is raised again.

    The folder is the bench's alone while it runs (a second bench on it is
    refused at once, naming this one), and the whole config is checked
    (:func:`check_jobs`) before its first job starts."""
    from .folders import FolderLock

    root = Path(out if out is not None else bench.out)
    all_jobs = plan(bench, root)
    check_jobs(all_jobs)  # the whole bench, before anything is written
    if root.exists() and not root.is_dir():
        raise BenchError(f"--out {root}: exists and is not a folder; give a folder's path")
    try:
        root.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise BenchError(f"--out {root}: cannot create the folder ({err.strerror or err})") from None
    with FolderLock(root, "cgda bench"):  # one bench at a time in a folder
        return _run_held(bench, root, all_jobs, jobs, report, log)


def _run_held(bench: BenchConfig, root: Path, all_jobs: list[Job], jobs: int | None, report: bool,
              log) -> dict:
    """:func:`run_bench` once its folder is held."""
    import multiprocessing

    _check_unchanged(all_jobs)
    at_once = _at_once(jobs or bench.jobs, bench.workers, log)
    (root / "bench.json").write_text(json.dumps(_bench_record(bench), indent=2) + "\n")
    outcomes = {}
    todo = []
    for job in all_jobs:
        if job_state(job)[0] == "done":
            outcomes[job.name] = {"status": "done", "skipped": True}
        else:
            todo.append(job)
    log(f"cgda bench: {len(all_jobs)} jobs, {len(all_jobs) - len(todo)} finished before, "
        f"{len(todo)} to run, {at_once} at once -> {root}")
    context = multiprocessing.get_context("spawn")
    running: dict = {}
    started: dict = {}
    finished = len(all_jobs) - len(todo)
    interrupted = False
    try:
        while todo or running:
            while todo and len(running) < at_once:
                job = todo.pop(0)
                running[job.name] = (job, _start(job, context))
                started[job.name] = time.perf_counter()
            for name, (job, process) in list(running.items()):
                if process.exitcode is None:
                    continue
                process.join()
                del running[name]
                outcomes[name] = _outcome(job, process.exitcode)
                finished += 1
                log(f"[{finished}/{len(all_jobs)}] "
                    + _line(job, outcomes[name], time.perf_counter() - started[name]))
            time.sleep(POLL_S)
    except KeyboardInterrupt:
        interrupted = True
        _stop(running)
        for name, (job, _process) in running.items():
            outcomes[name] = {"status": "interrupted"}
    summary = None
    if report:
        from .report import write_report
        summary = write_report(root, all_jobs, outcomes, description=bench.description)
        log(f"report -> {root / 'summary.md'}")
    if interrupted:
        log(f"interrupted; run the same command again to resume ({finished} of {len(all_jobs)} "
            "jobs finished)")
        raise KeyboardInterrupt
    return summary


def check_jobs(jobs: list[Job]) -> None:
    """Check a bench as a whole before its first job starts: every action
    (its spec, reference and environment options), every agent with its
    options on each action, and the workers per job against this machine's
    cores; BenchError naming the job at fault."""
    import agents

    from ..task.evaluation import TrajectoryEvaluator
    from ..task.spec import get_action

    if jobs and jobs[0].config.workers > limits.usable_cores() and jobs[0].config.backend != "ray":
        raise BenchError(f"workers={jobs[0].config.workers} per job is more than the "
                         f"{limits.usable_cores()} usable cores of this machine: give at most "
                         f"workers = {limits.usable_cores()}")
    problems: dict = {}
    checked: set = set()
    for job in jobs:
        config = job.config
        where = f"job {job.name} ({job.action} / {job.agent})"
        key = (config.action, json.dumps(config.env, sort_keys=True))
        if key not in problems:
            try:
                spec = get_action(config.action)
                with TrajectoryEvaluator({"action": spec, **config.env}, workers=1) as evaluate:
                    problems[key] = (evaluate.genome_size, evaluate.home_genome, evaluate.make_env)
            except TypeError as err:
                raise BenchError(f"{where}: environment options {dict(config.env)}: {err}") from None
            except (ValueError, KeyError, OSError) as err:
                raise BenchError(f"{where}: {err.args[0] if isinstance(err, KeyError) else err}") from None
        agent_key = (key, config.agent, json.dumps(config.agent_options, sort_keys=True), config.batch)
        if agent_key in checked:
            continue
        checked.add(agent_key)
        dimension, x0, make_env = problems[key]
        problem = agents.Problem(dimension=dimension, seed=config.seed, x0=x0, make_env=make_env,
                                 batch=config.batch)
        try:
            agent = agents.make(config.agent, problem, **config.agent_options)
        except TypeError as err:
            raise BenchError(f"{where}: agent options {dict(config.agent_options)}: {err}") from None
        except (ValueError, KeyError, ImportError) as err:
            raise BenchError(f"{where}: {err.args[0] if isinstance(err, KeyError) else err}") from None
        except MemoryError:
            raise BenchError(f"{where}: agent options {dict(config.agent_options)}: the agent "
                             "would not fit in memory") from None
        close = getattr(agent, "close", None)
        if callable(close):
            close()


def _at_once(wanted: int, workers: int, log) -> int:
    """How many jobs run at once: ``wanted``, at most the usable cores //
    ``workers`` (one job at least)."""

    fits = max(1, limits.usable_cores() // workers)
    if wanted > fits:
        log(f"cgda bench: {wanted} jobs at once asked for, but {limits.usable_cores()} usable cores run "
            f"{fits} of {workers} worker(s) each: {fits} at once")
        return fits
    return wanted


def _stop(running: dict) -> None:
    """After Ctrl-C: the jobs got SIGINT too (one process group); give them a
    moment to exit, then terminate the rest."""
    deadline = time.monotonic() + GRACE_S
    for _job, process in running.values():
        if process.exitcode is None and process.pid is not None:
            try:
                os.kill(process.pid, signal.SIGINT)
            except ProcessLookupError:
                pass
    for _job, process in running.values():
        process.join(max(0.0, deadline - time.monotonic()))
        if process.exitcode is None:
            process.terminate()
            process.join()


def _bench_record(bench: BenchConfig) -> dict:
    return {"format_version": 1, "description": bench.description, "seeds": list(bench.seeds),
            "budget": bench.budget, "workers": bench.workers, "jobs": bench.jobs, "env": bench.env,
            "actions": bench.actions, "agents": bench.agents}


# -- the estimate ---------------------------------------------------------------------------------

def _probe(job: Job) -> tuple[float, float]:
    """(seconds of set-up, seconds per episode) of ``job``'s action and agent,
    timed on at least PROBE_EPISODES real episodes (a whole first ask)."""
    import agents

    from ..task.evaluation import TrajectoryEvaluator
    from ..task.spec import get_action

    config = job.config
    start = time.perf_counter()
    with TrajectoryEvaluator({"action": get_action(config.action), **config.env}, workers=1) as evaluate:
        problem = agents.Problem(dimension=evaluate.genome_size, seed=config.seed,
                                 x0=evaluate.home_genome, make_env=evaluate.make_env, batch=config.batch)
        evaluate(evaluate.home_genome[None])  # warm-up: compiled kernels, caches
        agent = agents.make(config.agent, problem, **config.agent_options)
        setup = time.perf_counter() - start
        start = time.perf_counter()
        while agent.result.evaluations < PROBE_EPISODES and not agent.stop():
            candidates = agent.ask()
            agent.tell(candidates, evaluate(candidates))
        per_episode = (time.perf_counter() - start) / max(1, agent.result.evaluations)
    return setup, per_episode


def estimate(jobs: list[Job], n_jobs: int, log=print) -> dict:
    """Time each (action, agent) pair on a few real episodes, then estimate
    every job's time (its budget x the measured cost per episode + set-up) and
    the wall time with ``n_jobs`` at once. Returns the figures."""
    probes, rows = {}, []
    for job in jobs:
        key = (job.action, job.agent)
        if key not in probes:
            log(f"timing {job.action} / {job.agent} ...")
            probes[key] = _probe(replace(job, config=replace(job.config, seed=0)))
        setup, per_episode = probes[key]
        episodes = job.config.max_evals
        seconds = setup + per_episode * episodes if episodes is not None else math.nan
        rows.append({"job": job.name, "episodes": episodes, "seconds": seconds,
                     "state": job_state(job)[0]})
    remaining = [r["seconds"] for r in rows if r["state"] != "done"]
    total = sum(remaining)
    workers = jobs[0].config.workers if jobs else 1
    usable = max(1, (os.cpu_count() or 1) // workers)
    wall = total / max(1, min(n_jobs, usable, len(remaining) or 1))
    return {"jobs": rows, "probes": {f"{a} / {b}": {"setup_s": s, "per_episode_s": e}
                                     for (a, b), (s, e) in probes.items()},
            "total_s": total, "wall_s": wall, "n_jobs": n_jobs}


def _duration(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "unknown (no budget: the agent's own stop)"
    hours, rest = divmod(int(round(seconds)), 3600)
    return f"{hours} h {rest // 60:02d} min" if hours else f"{rest // 60} min {rest % 60:02d} s"


def dry_run(bench: BenchConfig, out: str | os.PathLike | None = None, *, jobs: int | None = None,
            log=print) -> dict:
    """Print the jobs and an estimate of their time; runs nothing but the timing probes."""
    all_jobs = plan(bench, out)
    n_jobs = jobs or bench.jobs
    figures = estimate(all_jobs, n_jobs, log=log)
    log(f"{len(all_jobs)} jobs -> {Path(out if out is not None else bench.out)}")
    for row, job in zip(figures["jobs"], all_jobs):
        log(f"  {job.name:<40} {job.config.agent:<16} {str(row['episodes']):>7} episodes  "
            f"~{_duration(row['seconds'])}  [{row['state']}]")
    log("measured cost per episode (set-up): " + "; ".join(
        f"{k} {v['per_episode_s'] * 1e3:.1f} ms ({v['setup_s']:.1f} s)" for k, v in figures["probes"].items()))
    log(f"estimate: {_duration(figures['total_s'])} of run time for the jobs not finished, about "
        f"{_duration(figures['wall_s'])} of wall time with {n_jobs} at once on {os.cpu_count()} cores "
        "(plus about 5 s per job to start it and draw its plots)")
    return figures


# -- the command line -----------------------------------------------------------------------------

def add_arguments(p) -> None:
    """``cgda bench``'s options (on an argparse parser)."""
    source = p.add_mutually_exclusive_group()
    source.add_argument("--preset", help=f"a shipped bench: {', '.join(preset_names())}")
    source.add_argument("--config", metavar="FILE.toml", help="a bench config file")
    p.add_argument("--out", help="output folder (default: the config's `out`, else runs/bench)")
    p.add_argument("--actions", nargs="+", metavar="ACTION", help="actions: built-in, registered or spec files")
    p.add_argument("--agents", nargs="+", metavar="NAME[:KEY=VALUE,...]",
                   help="agents, each with its options, e.g. ga ga:population=10 ng:NGOpt ga-lab")
    p.add_argument("--seeds", nargs="+", type=int, metavar="SEED")
    p.add_argument("--budget", type=int, help="episodes per run")
    p.add_argument("--workers", type=int, help="evaluation workers per run")
    p.add_argument("--jobs", type=int, help="runs at once")
    p.add_argument("--env", action="append", metavar="KEY=VALUE", help="CGDA-v0 options of every run")
    p.add_argument("--dry-run", action="store_true", help="print the jobs and an estimate of their time")
    p.set_defaults(run=cmd_bench)


def config_from_args(args) -> BenchConfig:
    """The bench that ``cgda bench``'s arguments describe: a preset or config
    file, with the flags given on top of it."""
    if args.preset:
        bench = preset(args.preset)
    elif args.config:
        bench = load_config(args.config)
    else:
        if not args.actions or not args.agents:
            raise BenchError("give --preset NAME, --config FILE.toml, or at least --actions and --agents")
        # a placeholder of the flags' own first action and agent: both are replaced below
        first, agent = args.actions[0], args.agents[0]
        bench = BenchConfig(actions={"a": {"action": first, "env": {}}},
                            agents={"a": {"agent": agent, "options": {}, "episodes": None, "steps": None}})
    changes = {}
    if args.actions:
        changes["actions"] = {safe_name(Path(a).stem) if a.endswith((".toml", ".json", ".npz")) else a:
                              {"action": a, "env": {}} for a in args.actions}
    if args.agents:
        variants = agent_variants()
        parsed = [parse_agent(a) for a in args.agents]
        changes["agents"] = {label: _agent_table(label, table, variants, "--agents")
                             for label, table in parsed}
    for name in ("budget", "workers", "jobs"):
        if getattr(args, name) is not None:
            changes[name] = getattr(args, name)
    if args.seeds:
        changes["seeds"] = tuple(args.seeds)
    if args.env:
        changes["env"] = {**bench.env, **key_values(args.env, "--env", BenchError)}
    return replace(bench, **changes) if changes else bench


def cmd_bench(args) -> int:
    bench = config_from_args(args)
    if args.dry_run:
        dry_run(bench, args.out)
        return 0
    try:
        summary = run_bench(bench, args.out)
    except KeyboardInterrupt:
        return 130
    failed = [j for j in summary["jobs"] if j["status"] != "done"]
    return 1 if failed else 0


def main(argv: list[str] | None = None) -> int:
    """``python -m cgda_gym.app.bench`` = ``cgda bench``."""
    import argparse

    parser = argparse.ArgumentParser(prog="cgda bench", description=__doc__.splitlines()[0])
    add_arguments(parser)
    args = parser.parse_args(argv)
    try:
        return args.run(args)
    except (ValueError, KeyError, FileNotFoundError) as err:
        message = err.args[0] if isinstance(err, KeyError) and err.args else err
        print(f"cgda bench: error: {message}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
