"""``random``: uniform random search, the floor every other agent must beat."""

from __future__ import annotations

import numpy as np

from cgda_gym import limits
from cgda_gym.validation import check_int

from .base import Agent, Problem, check_told, first_given

__all__ = ["RandomSearch"]

POPULATION = 20


class RandomSearch(Agent):
    """Candidates uniform in ``problem.bounds``, ``population`` at a time
    (the first guess ``problem.x0``, when there is one, is the first
    candidate asked); it never stops by itself (the loop's budget does).

    Args:
        problem: dimension, bounds, seed and x0.
        population: candidates per ask (default: ``problem.batch``, else 20).
    """

    needs_budget = True

    def __init__(self, problem: Problem, *, population: int | None = None):
        super().__init__(problem)
        self.population = check_int(first_given(population, problem.batch, POPULATION),
                                    "random: population", 1, limits.MAX_POPULATION)
        self._x0 = problem.x0

    def ask(self) -> np.ndarray:
        candidates = self.rng.uniform(*self.bounds, (self.population, self.dimension))
        if self._x0 is not None and self.result.evaluations == 0:
            candidates[0] = self._x0
        return candidates

    def tell(self, candidates, values) -> None:
        self.result.update(*check_told(self, candidates, values))
