"""Which objective gives executions that look right: the paper's per-feature D
against objectives that bind the features together, at equal budget.

For each (action, objective, seed): CMA-ES from the home pose minimizes the
objective of the camera's trajectory against the reference; the best genome
is then scored in the paper's D, its ratio to the held-out human repetition's
D, and the path error (discrete Fréchet distance in the action's path
features, in units of their spread; the human repetition's beside it).
Objectives:

* ``paper``: per-feature DTW, |x - y|, each / (N + M), summed (the paper's D);
* ``paper-scaled``: the same with each feature divided by its spread;
* ``dependent``: one warping path for all features, raw units;
* ``dependent-scaled``: one warping path, each feature divided by its spread;
* ``paper+dependent``: the paper's D plus the dependent one (raw units).

    python benchmarks/bench_objectives.py --actions wax move rotate --seeds 0 1 2 --budget 3000

At 3,000 episodes ``paper+dependent`` gives the lowest path error on WAX,
MOVE and ROTATE (``benchmarks/results/objectives-3000.md``), which made it
``CGDA-v0``'s execution default (``objective="paper+dependent"`` of
``cgda execute``; the environment's own default stays ``paper``).
"""

from __future__ import annotations

import argparse
import json
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context

import numpy as np

OBJECTIVES = ("paper", "paper-scaled", "dependent", "dependent-scaled", "paper+dependent")


def objective_of(name: str, reference, features):
    """(observed (N, n), reference samples (N, n)) -> the objective's value."""
    from cgda_gym import discrepancy
    from cgda_gym.core.paths import dependent_discrepancy, feature_scales

    scales = feature_scales(reference, features)
    if name == "paper":
        return lambda x, y: discrepancy(x, y)
    if name == "paper-scaled":
        return lambda x, y: discrepancy(x / scales, y / scales)
    if name == "dependent":
        return lambda x, y: dependent_discrepancy(x, y)
    if name == "dependent-scaled":
        return lambda x, y: dependent_discrepancy(x, y, scales=scales)
    if name == "paper+dependent":
        return lambda x, y: discrepancy(x, y) + dependent_discrepancy(x, y)
    raise ValueError(f"unknown objective {name!r}; choose one of {OBJECTIVES}")


def one_run(job: dict) -> dict:
    import agents
    import cgda_gym
    from cgda_gym.task.env import CGDAEnv
    from cgda_gym.task.evaluation import GenomeSpace, rollout
    from cgda_gym.task.scoring import score

    spec = cgda_gym.get_action(job["action"])
    env = CGDAEnv(action=spec)
    space = GenomeSpace(env)
    f = objective_of(job["objective"], spec.generalization, env.features)

    def evaluate(genomes):
        out = []
        for g in genomes:
            _, info = rollout(env, g)
            out.append(f(info["trajectory"].values, env.reference_samples))
        return np.array(out)

    problem = agents.Problem(dimension=space.size, seed=job["seed"], x0=space.home)
    run = agents.optimize(agents.make("cmaes", problem), evaluate, max_evals=job["budget"])
    _, info = rollout(env, run.agent.result.genome)
    s = score(info["trajectory"], spec.generalization, human=spec.human, path_features=spec.path_features)
    return {**job, "objective_value": run.agent.result.value, **s}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--actions", nargs="+", default=["wax", "move", "rotate"])
    parser.add_argument("--objectives", nargs="+", default=list(OBJECTIVES))
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--budget", type=int, default=800)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--json", help="also write every run's result here")
    args = parser.parse_args(argv)
    jobs = [{"action": a, "objective": o, "seed": s, "budget": args.budget}
            for a in args.actions for o in args.objectives for s in args.seeds]
    with ProcessPoolExecutor(args.jobs, mp_context=get_context("spawn")) as pool:
        results = list(pool.map(one_run, jobs))
    print(f"CMA-ES from home, {args.budget} evaluations, seeds {args.seeds}: medians over seeds")
    print("| action | objective | D (paper) | ratio to human | path error | human path error | path ratio |")
    print("|---|---|---|---|---|---|---|")
    for a in args.actions:
        for o in args.objectives:
            rows = [r for r in results if r["action"] == a and r["objective"] == o]
            med = lambda k: float(np.median([r[k] for r in rows]))  # noqa: E731
            print(f"| {a} | {o} | {med('discrepancy'):.4g} | {med('ratio_to_human'):.3g} | "
                  f"{med('path_error'):.3g} | {rows[0]['human_path_error']:.3g} | "
                  f"{med('path_ratio_to_human'):.3g} |")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(results, fh, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
