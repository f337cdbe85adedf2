"""``ga``: the paper's steady-state tournament genetic algorithm (Sec. IV-C).

The original lab code used the ECF library's SteadyStateTournament. One step:

1. pick 3 distinct individuals of the population at random;
2. the worst of the three is replaced by the offspring of crossing the other two;
3. the offspring is mutated with probability 0.7;
4. it is evaluated.

A generation is as many steps as the population has individuals; the run stops
after 10 generations without improvement of the best D (the loop adds any
evaluation budget). Given a budget (``budget``, else ``problem.budget``: ``cgda
execute`` and ``cgda bench`` set their ``--max-evals``), the GA spends it: on
stagnation it starts a new population about its best genome so far (the best
itself and the others N(0, ``init_sigma``) about it), as often as the budget
allows, and each restart halves the mutation's sigma and the restart spread
(``shrink`` 0.5), so the first population explores and the later ones refine.
``restarts=0`` asks for the paper's stop at the first stagnation (``ga-lab``
keeps it); without a budget that is the default.

The first population is seeded from the first guess ``problem.x0`` when there
is one (``init="x0"``: x0 itself and the others about it, N(0, ``init_sigma``
of the range) per gene, clipped), else uniform in ``problem.bounds``
(``init="uniform"``, the paper's). Operators (:mod:`agents.operators`), for
real-valued genomes in a box:

* crossover ``blx`` (default): BLX-alpha, each gene uniform in the parents'
  interval widened by alpha (0.5) of its length on both sides, clipped to the
  bounds; ``arithmetic``: a random convex combination per gene;
* mutation ``gauss`` (default): one gene moved by N(0, sigma), sigma = 0.1 of
  the range, clipped; ``uniform``: one gene reset uniformly within the bounds.

The defaults (6 individuals, the shrink, the operators) are measured in
``benchmarks/results/execution-0.6.md``, ``execution-0.7.md`` and
``execution-0.9.md``, with what was tried and left out; the CHANGELOG tells
when each came.

The algorithm is sequential; ``batch`` > 1 runs that many independent
tournaments (disjoint triples) per ask, so that a parallel evaluator has work
for several workers at once. ``batch`` defaults to ``problem.batch`` (else 1);
the option, when given, wins.
"""

from __future__ import annotations

import numbers
from functools import partial

import numpy as np

from cgda_gym import limits
from cgda_gym.errors import UserError
from cgda_gym.validation import check_float, check_int

from .base import Agent, Problem, check_told, first_given
from .operators import CROSSOVERS, MUTATIONS, waypoint_mutation

__all__ = ["TournamentGA"]

TOURNAMENT = 3
POPULATION = 6
ALPHA = 0.5
SIGMA = 0.1
MUTATION_PROBABILITY = 0.7
STAGNATION_GENERATIONS = 10
BATCH = 1
INITS = ("uniform", "x0")
INIT_SIGMA = 0.15
SHRINK = 0.5
#: ``sigma`` and ``init_sigma`` when the problem's x0 is to be refined
#: (``problem.refine`` given: the run starts from the replayed demonstration):
#: this many times the refining step, and never above ``SIGMA`` (refining
#: takes no longer strides than exploring). From a replay near human level
#: (a step of 0.005) that is 0.03 of the range; from PAINT's, 23 times the
#: human's objective (0.025), 0.1: at 0.03 the GA reached human level in 2
#: of 5 seeds, at 0.1 in seeds 2 to 4 too (343 to 1,133 episodes).
REFINE_STEPS = 6.0


class TournamentGA(Agent):
    """Steady-state tournament GA: its settings and state; the operators are
    :mod:`agents.operators`.

    Args:
        problem: dimension, bounds, seed and (for ``init="x0"``) the first guess.
        population: individuals (default 6, or 3 x ``batch`` if that is more;
            the module docstring says why).
        crossover: a name of ``CROSSOVERS``: ``"blx"`` or ``"arithmetic"``.
        alpha: BLX-alpha's widening.
        mutation: a name of ``MUTATIONS``: ``"gauss"`` or ``"uniform"``.
        sigma: the Gaussian mutation's standard deviation, in units of the range
            (default ``SIGMA``; with ``problem.refine``, ``REFINE_STEPS`` times it, at most ``SIGMA``).
        mutation_probability: 0.7 in the paper.
        stagnation: generations without improvement before stopping (10).
        batch: independent tournaments per ask (default: ``problem.batch``, else 1).
        init: the first population: ``"x0"`` about the problem's first guess
            (the default when it has one), or ``"uniform"`` in the bounds.
        init_sigma: with ``init="x0"``, the spread about it, in units of the range
            (and that of a restart's population about the best genome; default
            ``INIT_SIGMA``; with ``problem.refine``, as ``sigma``).
        shrink: on each restart, ``sigma`` and ``init_sigma`` are multiplied by
            this (0.5; 1: the same steps every time, cgda-gym 0.6's GA).
        waypoint_share: the share of mutations that move one waypoint's
            genes together (:func:`~agents.operators.waypoint_mutation`, with
            the Gaussian ``sigma``) instead of ``mutation``'s one gene; needs
            ``problem.waypoint_size`` when above 0 (0: every mutation is
            ``mutation``'s, as up to cgda-gym 0.8). 0.5 puts LIFT (a
            user's action: the block raised on a straight line) at human
            level in 4 of 5 seeds, and leaves WAX late and ROTATE's block
            carried.
        restarts: new populations about the best genome on stagnation before
            stopping (0: stop at the first stagnation, as the paper's GA);
            None (the default): as many as ``budget`` allows, or 0 without one.
        budget: the evaluations the run may spend (None: ``problem.budget``,
            which ``cgda execute`` and ``cgda bench`` set to theirs; None
            there too: not known); the GA stops when it has spent them.
    """

    def __init__(self, problem: Problem, *, population: int | None = None, crossover: str = "blx",
                 alpha: float = ALPHA, mutation: str = "gauss", sigma: float | None = None,
                 mutation_probability: float = MUTATION_PROBABILITY,
                 stagnation: int = STAGNATION_GENERATIONS, batch: int | None = None,
                 init: str | None = None, init_sigma: float | None = None, shrink: float = SHRINK,
                 restarts: int | None = None, budget: int | None = None,
                 waypoint_share: float = 0.0):
        super().__init__(problem)
        budget = problem.budget if budget is None else budget
        refining = None if problem.refine is None else min(SIGMA, REFINE_STEPS * problem.refine)
        if sigma is None:
            sigma = SIGMA if refining is None else refining
        if init_sigma is None:
            init_sigma = INIT_SIGMA if refining is None else refining
        if init is None:
            init = "uniform" if problem.x0 is None else "x0"
        if init not in INITS:
            raise UserError(f"init must be one of {INITS}, got {init!r}")
        if init == "x0" and problem.x0 is None:
            raise UserError("init='x0' needs a problem with a first guess x0")
        if crossover not in CROSSOVERS:
            raise UserError(f"crossover must be one of {', '.join(map(repr, CROSSOVERS))}, "
                            f"got {crossover!r}")
        if mutation not in MUTATIONS:
            raise UserError(f"mutation must be one of {', '.join(map(repr, MUTATIONS))}, "
                            f"got {mutation!r}")
        if restarts is not None and (isinstance(restarts, bool) or not isinstance(restarts, int)
                                     or restarts < 0):
            raise UserError(f"restarts must be None or an integer >= 0, got {restarts!r}")
        if budget is not None and (isinstance(budget, bool) or not isinstance(budget, int) or budget < 1):
            raise UserError(f"budget must be None or an integer >= 1, got {budget!r}")
        if isinstance(shrink, bool) or not isinstance(shrink, numbers.Real) or not 0.0 < shrink <= 1.0:
            raise UserError(f"shrink must be a number in (0, 1], got {shrink!r}")
        if isinstance(waypoint_share, bool) or not isinstance(waypoint_share, numbers.Real) \
                or not 0.0 <= waypoint_share <= 1.0:
            raise UserError(f"waypoint_share must be a number in [0, 1], got {waypoint_share!r}")
        if waypoint_share > 0 and problem.waypoint_size is None:
            raise UserError("waypoint_share > 0 needs a problem with a waypoint_size (the genes of "
                            "one waypoint; cgda execute and cgda bench give it)")
        # bounded as CMA-ES's sigma0: steps beyond the box's width are clipped to its walls
        sigma = check_float(sigma, "ga: sigma (in units of the range)", above=0, maximum=1.0)
        init_sigma = check_float(init_sigma, "ga: init_sigma (in units of the range)", 0, 1.0)
        alpha = check_float(alpha, "ga: alpha", 0, 10.0)
        mutation_probability = check_float(mutation_probability, "ga: mutation_probability", 0, 1.0)
        check_int(stagnation, "ga: stagnation (generations)", 1, limits.MAX_BUDGET)
        if restarts is None:
            restarts = 0 if budget is None else -1  # -1: as many as the budget allows
        batch = first_given(batch, problem.batch, BATCH)
        if population is None:   # room for the batch's disjoint tournaments
            population = max(POPULATION, TOURNAMENT * int(batch)) \
                if isinstance(batch, numbers.Integral) else POPULATION
        if population < TOURNAMENT:
            raise UserError(f"population must be at least {TOURNAMENT}, got {population}")
        if not 1 <= batch <= population // TOURNAMENT:
            raise UserError(f"batch must be between 1 and population // {TOURNAMENT} = "
                            f"{population // TOURNAMENT}, got {batch}")
        self.population = int(population)
        self.crossover = crossover
        self.alpha = float(alpha)
        self.mutation = mutation
        self.sigma = float(sigma)
        self.mutation_probability = float(mutation_probability)
        self.stagnation = int(stagnation)
        self.batch = int(batch)
        self.init = init
        self.init_sigma = float(init_sigma)
        self.shrink = float(shrink)
        self.waypoint_share = float(waypoint_share)
        self._waypoint_size = problem.waypoint_size
        self.restarts = restarts
        self.budget = budget
        self.restarts_done = 0
        self._x0 = problem.x0
        # the crossover with its parameter bound, as DEAP's toolbox registers it; the
        # Gaussian mutation's sigma is given at each call (it shrinks with the restarts)
        self._mate = partial(CROSSOVERS[crossover], **({"alpha": self.alpha} if crossover == "blx" else {}))
        self._mutant = MUTATIONS[mutation]
        self.genomes: np.ndarray | None = None   # (population, dimension), once evaluated
        self.values: np.ndarray | None = None
        self._pending: list[int] = []            # the individual each asked offspring replaces
        self.steps = 0
        self._improved_at = 0                    # the step of the last improvement of the best D

    @property
    def generation(self) -> int:
        return self.steps // self.population

    def ask(self) -> np.ndarray:
        if self.genomes is None:
            self._pending = []
            centre = self.result.genome if self.restarts_done else self._x0 if self.init == "x0" else None
            if centre is not None:
                low, high = self.bounds
                spread = self.rng.normal(0.0, self.init_sigma * self._scale() * (high - low),
                                         (self.population - 1, self.dimension))
                return np.clip(np.vstack([centre, centre + spread]), low, high)
            return self.rng.uniform(*self.bounds, (self.population, self.dimension))
        picks = self.rng.permutation(self.population)[:TOURNAMENT * self.batch]
        offspring, self._pending = [], []
        for triple in picks.reshape(self.batch, TOURNAMENT):
            order = triple[np.argsort(self.values[triple], kind="stable")]
            a, b, worst = self.genomes[order[0]], self.genomes[order[1]], order[2]
            child = self._mate(a, b, rng=self.rng, bounds=self.bounds)
            if self.rng.random() < self.mutation_probability:
                child = self._mutate(child)
            offspring.append(child)
            self._pending.append(int(worst))
        return np.array(offspring)

    def tell(self, candidates, values) -> None:
        candidates, values = check_told(self, candidates, values)
        if self.genomes is None:
            if len(candidates) != self.population:
                raise UserError(f"TournamentGA.tell: the first tell takes the {self.population} "
                                f"initial individuals, got {len(candidates)}")
            self.genomes, self.values = candidates.copy(), values.copy()
        else:
            if len(candidates) != len(self._pending):
                raise UserError(f"TournamentGA.tell: asked for {len(self._pending)} offspring, "
                                f"told {len(candidates)}")
            for slot, child, value in zip(self._pending, candidates, values):
                self.genomes[slot], self.values[slot] = child, value
            self.steps += len(candidates)
            self._pending = []
        if self.result.update(candidates, values):
            self._improved_at = self.steps
        if self._idle() >= self.stagnation and (self.restarts < 0 or self.restarts_done < self.restarts):
            # in tell, not stop: a replayed checkpoint restarts at the same step
            self.restarts_done += 1
            self.genomes = self.values = None
            self._improved_at = self.steps

    def _scale(self) -> float:
        """The restarts' shrink of the mutation step and the restart spread."""
        return self.shrink ** self.restarts_done

    def _mutate(self, child: np.ndarray) -> np.ndarray:
        """``child`` mutated; a Gaussian step shrinks with the restarts. With a
        ``waypoint_share``, that share of the mutations move a waypoint (without
        one, no draw: the runs are those of the GA before the option)."""
        if self.waypoint_share and self.rng.random() < self.waypoint_share:
            return waypoint_mutation(child, sigma=self.sigma * self._scale(), size=self._waypoint_size,
                                     rng=self.rng, bounds=self.bounds)
        if self.mutation == "gauss":
            return self._mutant(child, sigma=self.sigma * self._scale(), rng=self.rng, bounds=self.bounds)
        return self._mutant(child, rng=self.rng, bounds=self.bounds)

    def _idle(self) -> float:
        """Generations since the best D last improved."""
        return (self.steps - self._improved_at) / self.population

    def stop(self) -> dict:
        if self.budget is not None and self.result.evaluations >= self.budget:
            return {"budget": f"{self.result.evaluations} evaluations of a budget of {self.budget}"}
        idle = self._idle()
        if self.genomes is not None and idle >= self.stagnation:
            restarted = f" (after {self.restarts_done} restarts)" if self.restarts_done else ""
            return {"stagnation": f"{idle:g} generations without improvement{restarted}"}
        return {}
