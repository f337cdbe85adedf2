"""Execution quality: every agent on every built-in action, equal budgets, several seeds.

For each (action, agent, seed) one ``cgda execute`` run (``cgda_gym.app.run.run``,
default settings) with the same evaluation budget; reported per action and
agent over the seeds: the median best D, the median ratio best D / D of the
held-out human repetition (``ActionSpec.human_discrepancy``; <= 1 means the robot
reproduces the effect as well as a person repeating it), the number of seeds
where the agent beat random search's D at the same seed, and the median wall
time of a run. Runs go to a process pool (``--jobs``), each evaluating in its
own process, so wall times are comparable within one invocation only.

Also (``--ga-study``): the GA's population size (10, 20, 50) and batched
tournaments (1, 4 per ask) on wax, which justify the defaults.

    python benchmarks/bench_agents.py                      # the quality table
    python benchmarks/bench_agents.py --ga-study           # population and batch
    python benchmarks/bench_agents.py --agents ppo sac --actions wax --budget 1500
"""

from __future__ import annotations

import argparse
import json
import time
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path

import numpy as np


def one_run(job: dict) -> dict:
    """One ``cgda execute`` run (the run pipeline, into a scratch folder)."""
    import tempfile

    from cgda_gym.app.config import RunConfig
    from cgda_gym.app.run import run

    with tempfile.TemporaryDirectory() as out:
        config = RunConfig(action=job["action"], agent=job["agent"], seed=job["seed"],
                           max_evals=job["budget"], agent_options=job.get("options", {}), out=out)
        result = run(config, progress=False)
    return {**job, "best": result["best_discrepancy"], "evaluations": result["evaluations"],
            "reference": result["reference_discrepancy"], "ratio": result["ratio_to_reference"],
            "wall_s": result["wall_time_s"], "stop": sorted(result["stop"]),
            "history": result["history"]}


def run_all(jobs, n_jobs):
    with ProcessPoolExecutor(n_jobs, mp_context=get_context("spawn")) as pool:
        return list(pool.map(one_run, jobs))


def quality_table(results, agent_names, actions):
    print("| action | agent | median best D | median ratio to human | beats random (seeds) | "
          "median evaluations | median wall s |")
    print("|---|---|---|---|---|---|---|")
    for action in actions:
        rand = {r["seed"]: r["best"] for r in results if r["action"] == action and r["agent"] == "random"}
        for name in agent_names:
            rows = [r for r in results if r["action"] == action and r["agent"] == name]
            if not rows:
                continue
            beats = sum(r["best"] < rand[r["seed"]] for r in rows if r["seed"] in rand)
            beats_text = "-" if name == "random" or not rand else f"{beats}/{len(rows)}"
            print(f"| {action} | {name} | {np.median([r['best'] for r in rows]):.4g} | "
                  f"{np.median([r['ratio'] for r in rows]):.3g} | {beats_text} | "
                  f"{np.median([r['evaluations'] for r in rows]):.0f} | "
                  f"{np.median([r['wall_s'] for r in rows]):.0f} |")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--actions", nargs="+", default=["wax", "move", "rotate", "paint"])
    parser.add_argument("--agents", nargs="+", default=["ga", "cmaes", "random"])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--budget", type=int, default=1500, help="evaluations per run")
    parser.add_argument("--jobs", type=int, default=2, help="runs at once")
    parser.add_argument("--ga-study", action="store_true")
    parser.add_argument("--json", type=Path, help="also write every run's result here")
    args = parser.parse_args(argv)

    if args.ga_study:
        variants = [("population 10", {"population": 10}), ("population 20", {"population": 20}),
                    ("population 50", {"population": 50}),
                    ("population 20, batch 4", {"population": 20, "batch": 4})]
        jobs = [{"action": "wax", "agent": "ga", "seed": s, "budget": args.budget, "options": o,
                 "variant": v} for v, o in variants for s in args.seeds]
        results = run_all(jobs, args.jobs)
        print("| GA variant (wax) | median best D | median ratio to human | runs stopped by stagnation |")
        print("|---|---|---|---|")
        for v, _ in variants:
            rows = [r for r in results if r["variant"] == v]
            stagn = sum("stagnation" in r["stop"] for r in rows)
            print(f"| {v} | {np.median([r['best'] for r in rows]):.4g} | "
                  f"{np.median([r['ratio'] for r in rows]):.3g} | {stagn}/{len(rows)} |")
    else:
        jobs = [{"action": a, "agent": n, "seed": s, "budget": args.budget}
                for a in args.actions for n in args.agents for s in args.seeds]
        results = run_all(jobs, args.jobs)
        quality_table(results, args.agents, args.actions)
    if args.json:
        args.json.write_text(json.dumps(results, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
