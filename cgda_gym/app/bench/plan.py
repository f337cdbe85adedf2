"""A bench's jobs: one :class:`Job` (a RunConfig in its own folder) per
action, agent and seed; what each folder holds; the whole bench checked
before its first job starts."""

from __future__ import annotations

import inspect
import json
import os
from dataclasses import dataclass
from pathlib import Path

from ... import limits
from ...errors import UserError
from ...validation import read_text
from ..config import ConfigError, RunConfig
from ..results import RESULT_FILE
from .config import BenchConfig, BenchError, safe_name

__all__ = ["Job", "plan", "job_state", "check_jobs", "JOBS_FOLDER"]

JOBS_FOLDER = "jobs"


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
    from ...task.env import CGDAEnv
    return int(inspect.signature(CGDAEnv).parameters["n_waypoints"].default)


def _robot_label(robot: str) -> str:
    """A robot's name, for a job's label: a built-in's, or its file's ``name``."""
    from ...world.robot import get_robot

    try:
        return get_robot(robot).name
    except ValueError as err:
        raise BenchError(f"robots: {err}") from None


def plan(bench: BenchConfig, out: str | os.PathLike | None = None) -> list[Job]:
    """Every job of ``bench``, actions first, then agents, then seeds, each with
    its folder under ``out`` (default ``bench.out``) and its episode budget."""
    import agents

    root = Path(out if out is not None else bench.out)
    jobs, folders = [], {}
    from ..options import with_robot

    axis = [(label, action, None) for label, action in bench.actions.items()]
    if bench.robots:   # the robot axis: each action with each robot, labelled by both
        named = {robot: _robot_label(robot) for robot in bench.robots}
        if len(set(named.values())) != len(named):
            raise BenchError(f"robots {list(bench.robots)} share names: rename a robot file's name")
        axis = [(f"{label}-{named[robot]}", action, robot) for label, action, _ in axis
                for robot in bench.robots]
    for action_label, action, robot in axis:
        env = with_robot({**bench.env, **action["env"]}, robot, "the env", BenchError)
        for agent_label, agent in bench.agents.items():
            try:
                made_by = agents.factory(agent["agent"])
            except (UserError, ImportError) as err:
                raise BenchError(f"agent {agent_label!r}: {err}") from None
            episodes = agent["episodes"] or bench.budget
            if agent["steps"] is not None:
                waypoints = int(env.get("n_waypoints", _default_waypoints()))
                episodes = max(1, agent["steps"] // waypoints)
            if episodes is None and made_by.needs_budget:
                raise BenchError(f"agent {agent_label!r} never stops by itself: give the bench a "
                                 "budget (--budget, or `episodes`/`steps` in its table)")
            most = agents.capabilities(agent["agent"])["max_episodes"]   # replay's one, whatever the budget
            if most is not None:
                episodes = most if episodes is None else min(episodes, most)
            options = dict(agent["options"])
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
                                       env=env, init=bench.init, until=bench.until)
                except ConfigError as err:
                    raise BenchError(f"job {name}: {err}") from None
                jobs.append(Job(action_label, agent_label, seed, config))
    return jobs


def job_state(job: Job) -> tuple[str, str]:
    """(state, detail): ``new`` (nothing there yet), ``done`` (finished with the
    same settings), ``unfinished`` (same settings, no result yet: interrupted
    or failed) or ``changed`` (other settings, or inputs that changed since:
    an action's reference, held-out repetition or robot file; detail names
    the differences)."""
    settings = job.folder / "run.json"
    if not settings.is_file():
        return "new", ""
    try:
        saved = RunConfig.from_json(read_text(settings, what="run.json", error=ConfigError), where=str(settings))
    except ConfigError as err:
        return "changed", str(err)
    wrong = job.config.differences(saved.settings())
    if wrong:
        return "changed", "; ".join(f"{name} was {old!r}, is now {new!r}" for name, old, new in wrong)
    from ..run_inputs import changed_inputs, recorded_inputs, spec_of

    changed = changed_inputs(job.config, spec_of(job.config), recorded_inputs(job.folder))
    if changed:
        return "changed", f"since it ran {changed}"
    if (job.folder / RESULT_FILE).is_file():
        return "done", ""
    return "unfinished", ""


def check_out(root: Path) -> None:
    """BenchError unless the bench's folder is a folder or nothing yet."""
    if root.exists() and not root.is_dir():
        raise BenchError(f"--out {root}: exists and is not a folder; give a folder's path")


def check_unchanged(jobs: list[Job]) -> None:
    """BenchError naming every job whose folder holds a run of other settings or inputs."""
    changed = [(job, detail) for job in jobs for state, detail in [job_state(job)] if state == "changed"]
    if changed:
        lines = "\n".join(f"  {job.folder}: {detail}" for job, detail in changed)
        raise BenchError(f"{len(changed)} job(s) ran before with other settings or inputs:\n{lines}\n"
                         "give another --out, or delete those folders to run them again")


def check_jobs(jobs: list[Job]) -> None:
    """Check a bench as a whole before its first job starts: every action
    (its spec, reference and environment options), every agent with its
    options on each action, and the workers per job against this machine's
    cores; BenchError naming the job at fault."""
    import agents

    from ...task.evaluation import TrajectoryEvaluator
    from ...task.registry import get_action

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
                    problems[key] = (evaluate.genome_size, evaluate.home_genome, evaluate.make_env,
                                     evaluate.waypoint_size, evaluate.demonstration)
            except TypeError as err:
                raise BenchError(f"{where}: environment options {dict(config.env)}: {err}") from None
            except (UserError, OSError) as err:
                raise BenchError(f"{where}: {err}") from None
        agent_key = (key, config.agent, json.dumps(config.agent_options, sort_keys=True), config.batch)
        if agent_key in checked:
            continue
        checked.add(agent_key)
        dimension, x0, make_env, waypoint_size, demonstration = problems[key]
        problem = agents.Problem(dimension=dimension, seed=config.seed, x0=x0, make_env=make_env,
                                 batch=config.batch, waypoint_size=waypoint_size,
                                 demonstration=demonstration,   # replay plays it
                                 budget=config.max_evals)
        try:
            agent = agents.make(config.agent, problem, **config.agent_options)
        except (UserError, ImportError) as err:
            raise BenchError(f"{where}: {err}") from None
        except (TypeError, ValueError) as err:   # the options reach the agent's library as given
            raise BenchError(f"{where}: agent options {dict(config.agent_options)}: {err}") from None
        except MemoryError:
            raise BenchError(f"{where}: agent options {dict(config.agent_options)}: the agent "
                             "would not fit in memory") from None
        close = getattr(agent, "close", None)
        if callable(close):
            close()
