"""Which execution objective gives executions that look right, at equal budget.

For each (objective, action, seed), ``cgda execute --agent cmaes --max-evals
BUDGET --env objective=OBJECTIVE`` runs into ``OUT/OBJECTIVE-ACTION-cmaes-SEED``
(a finished folder is reported, not run again); then every measure of the
score (:class:`cgda_gym.task.judge.Score`) over the held-out human
repetition's is tabulated, median over the seeds, with how far ROTATE's block
strays and how many runs are at human level on every measure.

    python benchmarks/bench_objectives.py --out runs/objectives --seeds 0 1 \\
        --objectives human-level human-units paper+dependent --actions rotate wax move paint

``benchmarks/results/objectives-0.5.md`` holds the table that made
``human-level`` the execution default.
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path

import numpy as np

from cgda_gym.app.results import RESULT_FILE, RunResult

MEASURES = ("D", "worst D[f]", "time error", "path error", "stray")


def one_run(job: dict) -> dict:
    from cgda_gym.app.run import execute

    execute(action=job["action"], agent="cmaes", seed=job["seed"], max_evals=job["budget"],
            out=job["out"], progress=False, env_kwargs={"objective": job["objective"]})
    return job


def folder_measures(folder: Path) -> dict | None:
    """The measures of a finished run folder (None when it has not finished)."""
    path = folder / RESULT_FILE
    if not path.is_file():
        return None
    score = RunResult.read(path).score
    ratios = score["ratios"]
    per_feature = [v for k, v in ratios.items() if k.startswith("D[")]
    return {"D": ratios.get("D"), "worst D[f]": max(per_feature) if per_feature else None,
            "time error": ratios.get("time error"), "path error": ratios.get("path error"),
            "stray": ratios.get("stray"), "stray_cm": None if score.get("stray_m") is None
            else 100 * score["stray_m"], "at": bool(score["at_human_level"])}


def table(root: Path, objectives, actions, seeds, agent: str = "cmaes") -> str:
    """The markdown table of the runs under ``root``."""
    head = ["action", "objective", "runs"] + list(MEASURES) + ["strays (cm)", "at human level"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for action in actions:
        for objective in objectives:
            runs = [m for s in seeds
                    if (m := folder_measures(root / f"{objective}-{action}-{agent}-{s}")) is not None]
            if not runs:
                continue

            def med(key, digits=3):
                values = [r[key] for r in runs if r[key] is not None]
                return f"{np.median(values):.{digits}g}" if values else "-"
            lines.append("| " + " | ".join([action, objective, str(len(runs))]
                                          + [med(m) for m in MEASURES]
                                          + [med("stray_cm", 2), f"{sum(r['at'] for r in runs)}/{len(runs)}"])
                         + " |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", required=True, help="the folder of the runs")
    parser.add_argument("--objectives", nargs="+", default=["human-level", "human-units", "paper+dependent"])
    parser.add_argument("--actions", nargs="+", default=["rotate", "wax", "move", "paint"])
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1])
    parser.add_argument("--budget", type=int, default=3000)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--report-only", action="store_true", help="tabulate the finished runs only")
    parser.add_argument("--agents", nargs="+", default=["cmaes"], help="with --report-only: the agents "
                        "whose folders (OBJECTIVE-ACTION-AGENT-SEED) to tabulate")
    args = parser.parse_args()
    root = Path(args.out)
    if not args.report_only:
        jobs = [{"objective": o, "action": a, "seed": s, "budget": args.budget,
                 "out": str(root / f"{o}-{a}-cmaes-{s}")}
                for a in args.actions for o in args.objectives for s in args.seeds]
        with ProcessPoolExecutor(args.jobs, mp_context=get_context("spawn")) as pool:
            for job in pool.map(one_run, jobs):
                print(f"done: {job['out']}", flush=True)
    for agent in args.agents if args.report_only else ["cmaes"]:
        print(f"\n{agent}:\n" + table(root, args.objectives, args.actions, args.seeds, agent))


if __name__ == "__main__":
    main()
