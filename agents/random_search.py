"""``random``: uniform random search, the floor every other agent must beat."""

from __future__ import annotations

import numpy as np

from .base import BOUNDS, Result, check_told

__all__ = ["RandomSearch"]


class RandomSearch:
    """Candidates uniform in the genome box, ``population`` at a time; it never
    stops by itself (the loop's budget does).

    Args:
        dimension: genome length.
        seed: seeds the Generator.
        population: candidates per ask.
    """

    needs_budget = True

    def __init__(self, dimension: int, seed: int = 0, population: int = 20):
        self.dimension = int(dimension)
        self.population = int(population)
        self.rng = np.random.default_rng(seed)
        self.result = Result()

    def ask(self) -> np.ndarray:
        return self.rng.uniform(*BOUNDS, (self.population, self.dimension))

    def tell(self, candidates, values) -> None:
        self.result.update(*check_told(self, candidates, values))

    def stop(self) -> dict:
        return {}
