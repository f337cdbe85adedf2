"""``ga``: the paper's steady-state tournament genetic algorithm (Sec. IV-C).

The original lab code used the ECF library's SteadyStateTournament. One step:

1. pick 3 distinct individuals of the population at random;
2. the worst of the three is replaced by the offspring of crossing the other two;
3. the offspring is mutated with probability 0.7;
4. it is evaluated.

A generation is as many steps as the population has individuals; the run stops
after 10 generations without improvement of the best D (the loop adds any
evaluation budget). Operators, chosen for real-valued genomes in a box:

* crossover ``blx`` (default): BLX-alpha, each gene uniform in the parents'
  interval widened by alpha (0.5) of its length on both sides, clipped to the
  bounds: it explores beyond the parents, which plain averaging cannot;
  ``arithmetic``: a random convex combination per gene;
* mutation ``gauss`` (default): one gene moved by N(0, sigma), sigma = 0.1 of
  the range, clipped; ``uniform``: one gene reset uniformly within the bounds.

The algorithm is sequential; ``batch`` > 1 runs that many independent
tournaments (disjoint triples) per ask, so that a parallel evaluator has work
for several workers at once.
"""

from __future__ import annotations

import numpy as np

from .base import BOUNDS, Result, check_told

__all__ = ["TournamentGA"]

TOURNAMENT = 3
MUTATION_PROBABILITY = 0.7
STAGNATION_GENERATIONS = 10


class TournamentGA:
    """Steady-state tournament GA.

    Args:
        dimension: genome length.
        seed: seeds the Generator every random choice draws from.
        population: individuals (default 20; see the README for the measurement).
        crossover: ``"blx"`` or ``"arithmetic"``.
        alpha: BLX-alpha's widening.
        mutation: ``"gauss"`` or ``"uniform"``.
        sigma: the Gaussian mutation's standard deviation, in units of the range.
        mutation_probability: 0.7 in the paper.
        stagnation: generations without improvement before stopping (10).
        batch: independent tournaments per ask.
    """

    def __init__(self, dimension: int, seed: int = 0, population: int = 20, crossover: str = "blx",
                 alpha: float = 0.5, mutation: str = "gauss", sigma: float = 0.1,
                 mutation_probability: float = MUTATION_PROBABILITY,
                 stagnation: int = STAGNATION_GENERATIONS, batch: int = 1):
        if crossover not in ("blx", "arithmetic"):
            raise ValueError(f"crossover must be 'blx' or 'arithmetic', got {crossover!r}")
        if mutation not in ("gauss", "uniform"):
            raise ValueError(f"mutation must be 'gauss' or 'uniform', got {mutation!r}")
        if population < TOURNAMENT:
            raise ValueError(f"population must be at least {TOURNAMENT}, got {population}")
        if not 1 <= batch <= population // TOURNAMENT:
            raise ValueError(f"batch must be between 1 and population // 3 = "
                             f"{population // TOURNAMENT}, got {batch}")
        self.dimension = int(dimension)
        self.population = int(population)
        self.crossover = crossover
        self.alpha = float(alpha)
        self.mutation = mutation
        self.sigma = float(sigma)
        self.mutation_probability = float(mutation_probability)
        self.stagnation = int(stagnation)
        self.batch = int(batch)
        self.rng = np.random.default_rng(seed)
        self.result = Result()
        self.genomes: np.ndarray | None = None   # (population, dimension), once evaluated
        self.values: np.ndarray | None = None
        self._pending: list[int] = []            # the individual each asked offspring replaces
        self.steps = 0
        self._improved_at = 0                    # the step of the last improvement of the best D

    @property
    def generation(self) -> int:
        return self.steps // self.population

    def ask(self) -> np.ndarray:
        low, high = BOUNDS
        if self.genomes is None:
            self._pending = []
            return self.rng.uniform(low, high, (self.population, self.dimension))
        picks = self.rng.permutation(self.population)[:TOURNAMENT * self.batch]
        offspring, self._pending = [], []
        for triple in picks.reshape(self.batch, TOURNAMENT):
            order = triple[np.argsort(self.values[triple], kind="stable")]
            a, b, worst = self.genomes[order[0]], self.genomes[order[1]], order[2]
            child = self._cross(a, b)
            if self.rng.random() < self.mutation_probability:
                child = self._mutate(child)
            offspring.append(child)
            self._pending.append(int(worst))
        return np.array(offspring)

    def tell(self, candidates, values) -> None:
        candidates, values = check_told(self, candidates, values)
        if self.genomes is None:
            if len(candidates) != self.population:
                raise ValueError(f"TournamentGA.tell: the first tell takes the {self.population} "
                                 f"initial individuals, got {len(candidates)}")
            self.genomes, self.values = candidates.copy(), values.copy()
        else:
            if len(candidates) != len(self._pending):
                raise ValueError(f"TournamentGA.tell: asked for {len(self._pending)} offspring, "
                                 f"told {len(candidates)}")
            for slot, child, value in zip(self._pending, candidates, values):
                self.genomes[slot], self.values[slot] = child, value
            self.steps += len(candidates)
            self._pending = []
        if self.result.update(candidates, values):
            self._improved_at = self.steps

    def stop(self) -> dict:
        idle = (self.steps - self._improved_at) / self.population
        if self.genomes is not None and idle >= self.stagnation:
            return {"stagnation": f"{idle:g} generations without improvement"}
        return {}

    # ------------------------------------------------------------ operators
    def _cross(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        low, high = BOUNDS
        if self.crossover == "arithmetic":
            w = self.rng.random(self.dimension)
            return w * a + (1 - w) * b
        lo, hi = np.minimum(a, b), np.maximum(a, b)
        span = hi - lo
        return np.clip(self.rng.uniform(lo - self.alpha * span, hi + self.alpha * span), low, high)

    def _mutate(self, x: np.ndarray) -> np.ndarray:
        low, high = BOUNDS
        x = x.copy()
        gene = self.rng.integers(self.dimension)
        if self.mutation == "uniform":
            x[gene] = self.rng.uniform(low, high)
        else:
            x[gene] = np.clip(x[gene] + self.rng.normal(0.0, self.sigma * (high - low)), low, high)
        return x
