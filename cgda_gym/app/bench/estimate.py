"""``cgda bench --dry-run``: the jobs and an estimate of their time, from a
few real episodes of each action and agent."""

from __future__ import annotations

import math
import os
import time
from dataclasses import replace
from pathlib import Path

from ... import limits
from .config import BenchConfig, BenchError
from .plan import Job, job_state, plan

__all__ = ["estimate", "dry_run", "PROBE_EPISODES"]

#: episodes (at least: an agent's first ask may cost more) timed per action and agent by --dry-run
PROBE_EPISODES = 40


def _probe(job: Job) -> tuple[float, float]:
    """(seconds of set-up, seconds per episode) of ``job``'s action and agent,
    timed on at least PROBE_EPISODES real episodes (a whole first ask);
    BenchError when the job's budget cannot hold the agent's first batch, as
    the run itself would find."""
    import agents

    from ...task.evaluation import TrajectoryEvaluator
    from ...task.registry import get_action
    from ..start import choose_start, plays_once, problem_for, too_small_a_budget

    config = job.config
    start = time.perf_counter()
    with TrajectoryEvaluator({"action": get_action(config.action), **config.env}, workers=1) as evaluate:
        # the run's own start (its x0 and step set the agent's first batch: CMA-ES refines a near one with 8)
        problem = problem_for(config, evaluate,
                              choose_start("home" if plays_once(config.agent) else config.init, evaluate))
        evaluate(evaluate.home_genome[None])  # warm-up: compiled kernels, caches
        agent = agents.make(config.agent, problem, **config.agent_options)
        setup = time.perf_counter() - start
        start = time.perf_counter()
        # the run's own loop (agents.optimize), stopped once PROBE_EPISODES are spent
        agents.optimize(agent, evaluate, max_evals=config.max_evals,
                        callback=lambda a: a.result.evaluations >= PROBE_EPISODES)
        per_episode = (time.perf_counter() - start) / max(1, agent.result.evaluations)
    if agent.result.evaluations == 0:
        raise BenchError(f"job {job.name}: {too_small_a_budget(config, agent)}: give a larger budget")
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
    usable = max(1, limits.usable_cores() // workers)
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
    from .plan import check_jobs, check_out

    all_jobs = plan(bench, out)
    check_jobs(all_jobs)   # as a run would: bad options are a BenchError, not a traceback
    check_out(Path(out if out is not None else bench.out))
    n_jobs = jobs or bench.jobs
    figures = estimate(all_jobs, n_jobs, log=log)
    log(f"{len(all_jobs)} jobs -> {Path(out if out is not None else bench.out)}")
    for row, job in zip(figures["jobs"], all_jobs):
        log(f"  {job.name:<40} {job.config.agent:<16} {str(row['episodes']):>7} episodes  "
            f"~{_duration(row['seconds'])}  [{row['state']}]")
    log("measured cost per episode (set-up): " + "; ".join(
        f"{k} {v['per_episode_s'] * 1e3:.1f} ms ({v['setup_s']:.1f} s)" for k, v in figures["probes"].items()))
    log(f"estimate: {_duration(figures['total_s'])} of run time for the jobs not finished, about "
        f"{_duration(figures['wall_s'])} of wall time with {n_jobs} at once on {limits.usable_cores()} cores "
        "(plus about 5 s per job to start it and draw its plots)")
    return figures
