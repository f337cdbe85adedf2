"""A custom agent plugin: a hill climber written to the agents contract
(ask, tell, stop, result), registered by name, checked, run on an action and
resumed from its checkpoint (docs: "Writing an agent plugin").

    python examples/custom_agent.py [--action wax] [--evals 400]

Published as a package, the same class goes into the entry-point group
`cgda_gym.agents`, and `cgda execute --agent hill` finds it:

    [project.entry-points."cgda_gym.agents"]
    hill = "my_package.hill:HillClimber"
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

import agents
from cgda_gym.task.evaluation import TrajectoryEvaluator, rollout


class HillClimber(agents.Agent):
    """Gaussian steps around the best genome so far, `population` at a time.

    Args:
        problem: dimension, bounds, seed and the first guess x0.
        population: candidates per ask (default: ``problem.batch``, else 8).
        sigma: the steps' standard deviation, in genome units ([-1, 1]).
    """

    needs_budget = True          # it never stops by itself: the loop needs max_evals
    checkpointable = True        # deterministic: a fresh one replays the log bit for bit

    def __init__(self, problem: agents.Problem, *, population: int | None = None, sigma: float = 0.2):
        super().__init__(problem)                                  # dimension, bounds, rng, result
        self.population = agents.base.first_given(population, problem.batch, 8)
        self.sigma = float(sigma)
        self.centre = np.zeros(problem.dimension) if problem.x0 is None else problem.x0.copy()

    def ask(self) -> np.ndarray:
        steps = self.rng.normal(0.0, self.sigma, (self.population, self.dimension))
        return np.clip(self.centre + steps, *self.bounds)

    def tell(self, candidates, values) -> None:
        candidates, values = agents.base.check_told(self, candidates, values)
        if self.result.update(candidates, values):
            self.centre = self.result.genome


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--action", default="wax")
    parser.add_argument("--evals", type=int, default=400, help="episodes to play")
    args = parser.parse_args()

    agents.register("hill", HillClimber)
    assert isinstance(agents.make("hill", agents.Problem(dimension=3)), agents.Optimizer)
    with tempfile.TemporaryDirectory() as tmp, TrajectoryEvaluator({"action": args.action}) as evaluate:
        problem = agents.Problem(dimension=evaluate.genome_size, seed=0, x0=evaluate.home_genome)
        checkpoint = Path(tmp) / "hill.npz"
        half = agents.optimize(agents.make("hill", problem), evaluate, max_evals=args.evals // 2,
                               checkpoint=checkpoint)
        print(f"{half.agent.result.evaluations} episodes: best D {half.agent.result.value:.4g}")
        # as after a kill: a fresh agent made the same way replays the checkpoint, then goes on
        run = agents.optimize(agents.make("hill", problem), evaluate, max_evals=args.evals,
                              checkpoint=checkpoint, resume=True)
        _, info = rollout(evaluate.env, run.agent.result.genome)   # the best genome, played again
        score = evaluate.env.judge.score(info["trajectory"])
    print(f"{run.agent.result.evaluations} episodes (resumed): best D {run.agent.result.value:.4g}, "
          f"stopped by {run.stop}")
    print(score.verdict())


if __name__ == "__main__":
    main()
