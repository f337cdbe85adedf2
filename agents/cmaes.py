"""``cmaes``: CMA-ES through pycma, with bounds, seed and budget.

The mean starts at ``problem.x0`` (else the centre of the box), with a
small step when the problem asks to refine it (``problem.refine``: the
replayed demonstration); the
population (pycma's ``popsize``) is the ``population`` option, else
``problem.batch``, else ``REFINE_POPULATION`` when refining a start near a
solution, else pycma's own 4 + 3 ln n. pycma draws its samples from
``numpy.random`` unless told otherwise; here it is given a sampler bound to
this agent's own Generator and ``seed=nan`` (pycma's "leave numpy's global
state alone"), so runs are reproducible and never touch the global random
state.
"""

from __future__ import annotations

import math

import numpy as np

from cgda_gym import limits
from cgda_gym.errors import UserError
from cgda_gym.validation import check_float, check_int

from .base import Agent, Problem, check_told

__all__ = ["CMAES"]

SIGMA0 = 0.3
#: The population when refining a start near a solution (``problem.refine``
#: at most REFINE_NEAR of the box's width): more generations for the same
#: episodes. From the replay (seeds 0 to 4, until human level), 8 against
#: pycma's 14 on 30 genes: a LIFT in 162 episodes (median) against 324, WAX
#: 26 against 30, MOVE 66 against 44; PAINT's far start (0.025) did worse
#: with 8 (378 against 317), and keeps pycma's.
REFINE_POPULATION = 8
REFINE_NEAR = 0.01
#: pycma's tolflatfitness: iterations of flat fitness before it stops.
FLAT_FITNESS_ITERATIONS = 10


class _Normal:
    """A picklable ``randn(*shape)`` drawing from a Generator."""

    def __init__(self, rng: np.random.Generator):
        self.rng = rng

    def __call__(self, *shape):
        return self.rng.standard_normal(shape)


class CMAES(Agent):
    """CMA-ES (pycma) on the genome box.

    Args:
        problem: dimension, bounds, seed (it seeds the sampler) and x0 (the
            initial mean, and the first candidate asked; ``cgda execute``
            passes the genome that holds the robot's home pose).
        population: pycma's ``popsize`` (default: ``problem.batch``, else
            ``REFINE_POPULATION`` when refining a start near a solution, else pycma's).
        sigma0: initial step size, in genome units (the default box is 2 wide;
            default ``SIGMA0``, or the problem's ``refine`` step times the
            box's width when it has one).
        options: further pycma options.
    """

    def __init__(self, problem: Problem, *, population: int | None = None, sigma0: float | None = None,
                 options: dict | None = None):
        import cma

        super().__init__(problem)
        if sigma0 is None:
            sigma0 = SIGMA0 if problem.refine is None else problem.refine * (self.bounds[1] - self.bounds[0])
        sigma0 = check_float(sigma0, "cmaes: sigma0 (the initial step size)", above=0,
                             maximum=self.bounds[1] - self.bounds[0])
        population = check_int(population, "cmaes: population", 2, limits.MAX_POPULATION, optional=True)
        if options is not None and not isinstance(options, dict):
            raise UserError(f"cmaes: options must be a mapping of pycma options, got {options!r}")
        for key in ("popsize", "maxfevals"):  # bounded like the agent's own options
            if options and key in options:
                check_int(options[key], f"cmaes: options.{key}", 2 if key == "popsize" else 1,
                          limits.MAX_POPULATION if key == "popsize" else limits.MAX_BUDGET)
        opts = {"bounds": list(self.bounds), "seed": math.nan, "randn": _Normal(self.rng),
                "verbose": -9, "verb_disp": 0, "verb_log": 0, "verb_filenameprefix": "",
                "tolflatfitness": FLAT_FITNESS_ITERATIONS, **(options or {})}
        popsize = population if population is not None else problem.batch
        if popsize is None and problem.refine is not None and problem.refine <= REFINE_NEAR:
            popsize = REFINE_POPULATION
        if popsize is not None:
            opts["popsize"] = int(popsize)
        centre = np.full(self.dimension, sum(self.bounds) / 2)
        x0 = centre if problem.x0 is None else np.array(problem.x0)
        self.es = cma.CMAEvolutionStrategy(x0, sigma0, opts)
        if problem.x0 is not None:  # the first guess is evaluated first, as it is
            self.es.inject([x0], force=True)
        self.population = self.es.popsize

    def ask(self) -> np.ndarray:
        return np.array(self.es.ask())  # pycma's bounds handling keeps them in the box

    def tell(self, candidates, values) -> None:
        candidates, values = check_told(self, candidates, values)
        self.es.tell(list(candidates), list(values))
        self.result.update(candidates, values)

    def stop(self) -> dict:
        return {str(k): v for k, v in self.es.stop().items()}
