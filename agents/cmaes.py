"""``cmaes``: CMA-ES through pycma, with bounds, seed and budget.

pycma draws its samples from ``numpy.random`` unless told otherwise; here it is
given a sampler bound to this agent's own Generator and ``seed=nan`` (pycma's
"leave numpy's global state alone"), so runs are reproducible and never touch
the global random state.
"""

from __future__ import annotations

import math

import numpy as np

from .base import BOUNDS, Result, check_told

__all__ = ["CMAES"]


class _Normal:
    """A picklable ``randn(*shape)`` drawing from a Generator."""

    def __init__(self, rng: np.random.Generator):
        self.rng = rng

    def __call__(self, *shape):
        return self.rng.standard_normal(shape)


class CMAES:
    """CMA-ES (pycma) on the genome box.

    Args:
        dimension: genome length.
        seed: seeds the sampler.
        population: pycma's ``popsize`` (default: its own 4 + 3 ln n).
        sigma0: initial step size, in genome units (the box is 2 wide).
        x0: the initial mean (default: the centre of the box; ``cgda execute``
            passes the genome that holds the robot's home pose).
        options: further pycma options.
    """

    def __init__(self, dimension: int, seed: int = 0, population: int | None = None,
                 sigma0: float = 0.3, x0=None, options: dict | None = None):
        import cma

        self.dimension = int(dimension)
        self.rng = np.random.default_rng(seed)
        opts = {"bounds": list(BOUNDS), "seed": math.nan, "randn": _Normal(self.rng),
                "verbose": -9, "verb_disp": 0, "verb_log": 0, "verb_filenameprefix": "",
                "tolflatfitness": 10, **(options or {})}
        if population is not None:
            opts["popsize"] = int(population)
        x0 = np.zeros(self.dimension) if x0 is None else np.asarray(x0, dtype=np.float64)
        self.es = cma.CMAEvolutionStrategy(x0, sigma0, opts)
        self.population = self.es.popsize
        self.result = Result()

    def ask(self) -> np.ndarray:
        return np.array(self.es.ask())  # pycma's bounds handling keeps them in the box

    def tell(self, candidates, values) -> None:
        candidates, values = check_told(self, candidates, values)
        self.es.tell(list(candidates), list(values))
        self.result.update(candidates, values)

    def stop(self) -> dict:
        return {str(k): v for k, v in self.es.stop().items()}
