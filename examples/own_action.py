"""Your own action from CSV demonstrations, end to end.

1. Five demonstrations of LIFT (the block raised 15 cm with a minimum-jerk
   profile, as a person's reach is) are written as CSV files, as your
   recordings would be: a header `time,x,y,z`, seconds, and the block's
   centre in metres in the world frame, starting where the camera sees it
   when an episode starts.
2. Four are generalized into the action's reference, anchored at their mean
   first and last frames (as the shipped references are); the fifth is kept
   as the held-out human repetition, the yardstick.
3. The action is saved as a spec file, `lift.toml`, and recognized against WAX.
4. CMA-ES executes it: `--evals` episodes of `CGDA-v0` with the execution
   objective (`human-level+excess`), then the best execution is scored by the
   episode's judge: every measure against the held-out repetition's, and the
   verdict.

    python examples/own_action.py [--evals 1500] [--out lift]

Everything is written under `--out`. `cgda execute --action lift/lift.toml`
runs the same execution with a run folder, plots and checkpoints.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import gymnasium as gym
import numpy as np

import agents
import cgda_gym as cg
from cgda_gym.task.demos import min_jerk
from cgda_gym.task.evaluation import TrajectoryEvaluator, rollout
from cgda_gym.task.judge import EXECUTION_OBJECTIVE


def record(out: Path, n: int = 5, rise: float = 0.15, seed: int = 0) -> list[Path]:
    """Made-up demonstrations: the block raised `rise` metres in 3.5 to 4.5 s."""
    start = gym.make("CGDA-v0").reset(seed=0)[1]["features"][:3]   # x, y, z seen at the start
    rng = np.random.default_rng(seed)
    paths = []
    for i in range(n):
        t = np.linspace(0.0, rng.uniform(3.5, 4.5), 60)
        xyz = start + np.outer(min_jerk(t / t[-1]), [0.0, 0.0, rise]) + rng.normal(0.0, 0.002, (60, 3))
        path = out / f"lift-{i}.csv"
        np.savetxt(path, np.column_stack([t, xyz]), fmt="%.6f", delimiter=",",
                   header="time,x,y,z", comments="")
        paths.append(path)
    return paths


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--evals", type=int, default=1500, help="episodes CMA-ES may play")
    parser.add_argument("--out", default="lift", help="folder for the files")
    args = parser.parse_args()
    if args.evals < 1:
        parser.error(f"--evals must be at least 1, got {args.evals}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    demos = [cg.FeatureTrajectory.load(p) for p in record(out)]
    gen = cg.generalize(demos[:4], interval=1.0, anchor_ends=True)
    spec = cg.ActionSpec(name="lift", reference=gen, features=("x", "y", "z"), held_out=demos[4],
                         joints=("shoulder_pitch", "shoulder_roll", "elbow_pitch"),
                         description="the block raised 15 cm")
    path = spec.save(out / "lift.toml")
    print(f"{gen} from {len(demos) - 1} demonstrations -> {path}")

    label, scores = cg.recognize(demos[4], cg.action_references([path, "wax"], features=spec.features))
    print(f"the held-out demonstration is recognized as {label!r}: {scores}")

    env_kwargs = {"action": str(path), "objective": EXECUTION_OBJECTIVE}
    with TrajectoryEvaluator(env_kwargs) as evaluate:
        problem = agents.Problem(dimension=evaluate.genome_size, seed=0, x0=evaluate.home_genome)
        run = agents.optimize(agents.make("cmaes", problem), evaluate, max_evals=args.evals)
    env = gym.make("CGDA-v0", **env_kwargs)
    objective, info = rollout(env, run.agent.result.genome)     # the best execution, played again
    judge = env.unwrapped.judge
    score = judge.score(info["trajectory"])
    print(f"after {run.agent.result.evaluations} episodes: {EXECUTION_OBJECTIVE} objective "
          f"{objective:.4g} (the held-out demonstration's {judge.human_objective():.4g})")
    print(f"D = {score.discrepancy:.4g} (the held-out demonstration's {score.yardstick.discrepancy:.4g}); "
          f"time error {score.time_error:.3g}, path error {score.path_error:.3g} "
          f"(the held-out demonstration's {score.yardstick.time_error:.3g}, {score.yardstick.path_error:.3g})")
    print("each measure over the held-out demonstration's: "
          + ", ".join(f"{name} {ratio:.2f}" for name, ratio in score.ratios.items()))
    print(score.verdict())
    env.close()


if __name__ == "__main__":
    main()
