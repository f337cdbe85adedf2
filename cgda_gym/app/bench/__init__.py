"""``cgda bench``: many runs (action x agent x seed), resumable, and a report.

    cgda bench --preset smoke                      # or paper, rl (cgda_gym/app/presets/*.toml)
    cgda bench --config mine.toml --out runs/mine
    cgda bench --actions wax move --agents ga cmaes ga:population=10 ng:NGOpt \\
               --seeds 0 1 2 --budget 1000 --jobs 2
    cgda bench --preset paper --dry-run            # the jobs and an estimate of their time

The package's modules: :mod:`~cgda_gym.app.bench.config` (the TOML schema,
presets, ``--agents``), :mod:`~cgda_gym.app.bench.plan` (jobs, their folders'
state, the whole bench checked before its first job),
:mod:`~cgda_gym.app.bench.runner` (the process scheduler) and
:mod:`~cgda_gym.app.bench.estimate` (``--dry-run``); every public name is
importable from here.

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
    ga-large = { agent = "ga", population = 20 }
    ppo = { steps = 200_000, n_envs = 4 }

An agent label found in ``presets/agents.toml`` (e.g. ``ga-lab``) takes the
agent and options written there. Every agent is told the run's budget
(``Problem.budget``); those that plan for it (the GA and the ``ng:`` family)
use it unless their own ``budget`` option says otherwise.
"""

from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path

from ...errors import UserError
from ..options import env_options, key_values, with_variant
from .config import (AGENT_KEYS, AGENT_VARIANTS, PRESETS, BenchConfig, BenchError, agent_table,
                     agent_variants, config_from_dict, load_config, parse_agent, preset, preset_names,
                     safe_name)
from .estimate import PROBE_EPISODES, dry_run, estimate
from .plan import JOBS_FOLDER, Job, check_jobs, job_state, plan
from .runner import GRACE_S, POLL_S, run_bench

__all__ = ["BenchConfig", "Job", "BenchError", "load_config", "preset", "preset_names", "plan",
           "job_state", "check_jobs", "run_bench", "estimate", "dry_run", "add_arguments",
           "cmd_bench", "parse_agent", "safe_name", "config_from_dict", "agent_variants", "PRESETS",
           "AGENT_VARIANTS", "AGENT_KEYS", "JOBS_FOLDER", "PROBE_EPISODES", "POLL_S", "GRACE_S"]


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
    p.add_argument("--init", choices=("best", "replay", "home"),
                   help="where every run's search starts (default best: the better of the home pose "
                        "and the replayed demonstration)")
    p.add_argument("--until", choices=("human-level",),
                   help="stop each run when its best first reaches human level on every measure")
    p.add_argument("--workers", type=int, help="evaluation workers per run")
    p.add_argument("--jobs", type=int, help="runs at once")
    p.add_argument("--env", action="append", metavar="KEY=VALUE", help="CGDA-v0 options of every run")
    p.add_argument("--variant", metavar="NAME", help="the scene variant of every run (cgda variants "
                   "lists them; the same as --env variant=NAME)")
    p.add_argument("--robots", nargs="+", metavar="NAME|FILE", help="the robot axis: every action "
                   "runs with each robot (teo, other-arm, robot files; cgda robots lists them)")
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
        twice = sorted({a for a in args.actions if args.actions.count(a) > 1})
        if twice:
            raise BenchError(f"--actions {', '.join(twice)} given more than once; give each action once")
        labels = {}
        for action in args.actions:
            label = safe_name(Path(action).stem) if action.endswith((".toml", ".json", ".npz")) else action
            if label in labels:
                raise BenchError(f"--actions {labels[label]} and {action} would share the label {label!r} "
                                 "(a file is labelled by its name): rename the file")
            labels[label] = action
        changes["actions"] = {label: {"action": a, "env": {}} for label, a in labels.items()}
    if args.agents:
        variants = agent_variants()
        twice = sorted({a for a in args.agents if args.agents.count(a) > 1})
        if twice:
            raise BenchError(f"--agents {', '.join(twice)} given more than once; give each agent once")
        parsed = [parse_agent(a) for a in args.agents]
        changes["agents"] = {label: agent_table(label, table, variants, "--agents")
                             for label, table in parsed}
    for name in ("budget", "workers", "jobs", "out", "init", "until"):  # checked as the config's own
        if getattr(args, name) is not None:
            changes[name] = getattr(args, name)
    if args.seeds:
        changes["seeds"] = tuple(args.seeds)
    if getattr(args, "robots", None):
        changes["robots"] = tuple(args.robots)
    if args.env:
        changes["env"] = {**bench.env, **env_options(args.env, "--env", BenchError)}
    if args.variant is not None:
        own = {label: a["env"]["variant"] for label, a in changes.get("actions", bench.actions).items()
               if "variant" in a["env"]}
        if own:
            raise BenchError(f"--variant {args.variant}: actions set their own variant "
                             f"({', '.join(f'{k}: {v}' for k, v in own.items())}); the flag would not "
                             "reach them: drop it, or give --actions")
        given = args.env and "variant" in key_values(args.env, "--env", BenchError)
        changes["env"] = with_variant(changes.get("env", bench.env), args.variant,
                                      "--env" if given else "the config's [env]", BenchError)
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
    except (UserError, OSError) as err:
        from ..naming import command_line

        print(f"cgda bench: error: {command_line(err)}", file=sys.stderr)
        return 2

