"""The GA's variation operators: pure functions in the style of DEAP's, for
real-valued genomes in a box.

Each takes the parent genome(s), its parameters, an explicit
``numpy.random.Generator`` ``rng`` (the only source of randomness) and the
box ``bounds`` = (low, high); it returns a new genome within the bounds and
leaves its arguments unchanged. ``CROSSOVERS`` and ``MUTATIONS`` name them.
"""

from __future__ import annotations

import numpy as np

__all__ = ["blx_crossover", "arithmetic_crossover", "gaussian_mutation", "uniform_mutation",
           "waypoint_mutation", "CROSSOVERS", "MUTATIONS"]


def blx_crossover(a: np.ndarray, b: np.ndarray, alpha: float, rng: np.random.Generator,
                  bounds: tuple[float, float]) -> np.ndarray:
    """BLX-alpha: each gene uniform in the parents' interval widened by
    ``alpha`` of its length on both sides, clipped to the bounds."""
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    span = hi - lo
    return np.clip(rng.uniform(lo - alpha * span, hi + alpha * span), *bounds)


def arithmetic_crossover(a: np.ndarray, b: np.ndarray, rng: np.random.Generator,
                         bounds: tuple[float, float]) -> np.ndarray:
    """A random convex combination of the parents, gene by gene (clipped to
    the bounds against rounding)."""
    w = rng.random(len(a))
    return np.clip(w * a + (1 - w) * b, *bounds)


def gaussian_mutation(x: np.ndarray, sigma: float, rng: np.random.Generator,
                      bounds: tuple[float, float]) -> np.ndarray:
    """One gene, chosen uniformly, moved by N(0, ``sigma`` x (high - low)), clipped."""
    low, high = bounds
    x = np.array(x, dtype=np.float64)
    gene = rng.integers(len(x))
    x[gene] = np.clip(x[gene] + rng.normal(0.0, sigma * (high - low)), low, high)
    return x


def uniform_mutation(x: np.ndarray, rng: np.random.Generator,
                     bounds: tuple[float, float]) -> np.ndarray:
    """One gene, chosen uniformly, reset uniformly within the bounds."""
    x = np.array(x, dtype=np.float64)
    gene = rng.integers(len(x))
    x[gene] = rng.uniform(*bounds)
    return x


def waypoint_mutation(x: np.ndarray, sigma: float, size: int, rng: np.random.Generator,
                      bounds: tuple[float, float]) -> np.ndarray:
    """One waypoint, chosen uniformly (``size`` consecutive genes: its joints),
    every gene of it moved by its own N(0, ``sigma`` x (high - low)), clipped:
    the joints of one pose moved together, as a raised hand that must stay
    on its line needs of the shoulder and the elbow."""
    low, high = bounds
    x = np.array(x, dtype=np.float64)
    start = size * int(rng.integers(len(x) // size))
    x[start:start + size] = np.clip(x[start:start + size] + rng.normal(0.0, sigma * (high - low), size),
                                    low, high)
    return x


#: crossover name -> operator ``(a, b, [parameter,] rng, bounds) -> child``
CROSSOVERS = {"blx": blx_crossover, "arithmetic": arithmetic_crossover}
#: mutation name -> operator ``(x, [parameter,] rng, bounds) -> mutant``
MUTATIONS = {"gauss": gaussian_mutation, "uniform": uniform_mutation}
