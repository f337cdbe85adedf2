"""``ng:NAME``: any nevergrad optimizer (``ng:NGOpt``, ``ng:TwoPointsDE``,
``ng:PSO``, ``ng:CMA``, ...; ``nevergrad.optimizers.registry`` lists them).

The genome is one ``ng.p.Array`` whose initial value is ``problem.x0`` (else
the centre of the box), seeded by giving the parametrization a
``random_state`` built from ``problem.seed`` *before* its bounds are set
(``set_bounds(low, high)``, nevergrad's default "bouncing" method), so every
draw of the parametrization and of the optimizer comes from it. The
optimizer is ``registry[NAME](parametrization, budget=budget,
num_workers=batch)``:

* ``budget``: the evaluations the run will spend (``cgda bench`` passes its
  budget and ``cgda execute`` its ``--max-evals`` unless ``--agent-option
  budget=N`` says otherwise). Portfolios such as NGOpt choose their algorithm from
  it (and refuse to run without one), so it is worth giving; when it is not
  given, nevergrad is told ``DEFAULT_BUDGET``. It is what nevergrad plans
  for, not a stop: the loop's ``max_evals`` stops the run.
* ``batch``: candidates per ask and nevergrad's ``num_workers`` (the option,
  else ``problem.batch``, else 1).

nevergrad's *recast* optimizers (``SequentialRecastOptimizer``: a sequential
library such as pycma's ``fmin`` or scipy's minimizers run in a thread) are
not used: they cannot be replayed (``CmaFmin2`` seeds pycma from the clock)
and their thread outlives the run (the process then hangs at exit). One named
directly (``ng:Cobyla``, ``ng:CmaFmin2``) is refused with that message; when a
portfolio such as NGOpt picks one (it does for small dimensions with one
worker), it is made again with ``num_workers`` = 2 (nevergrad's bound on the
candidates in flight; the agent still asks ``batch``), which steers its choice
to an optimizer that runs in-process, and refused if it still picks one.

The agents never stop by themselves (the loop's budget does) and are
deterministic for a seed; numpy's global random state is never touched
(:mod:`agents.external`). Install with ``pip install cgda-gym[bench]``.
"""

from __future__ import annotations

import contextlib
import warnings

import numpy as np

from cgda_gym import limits
from cgda_gym.errors import UnknownName, UserError
from cgda_gym.validation import check_float, check_int

from .base import Problem
from .external import ExternalAgent, MemberFactory, PrivateGlobalRandom, close_matches_message

__all__ = ["NevergradAgent", "factory_for", "optimizer_names"]

PREFIX = "ng:"
#: the optimizer ``ng`` alone stands for
DEFAULT_OPTIMIZER = "NGOpt"
#: the Array's initial mutation scale, in units of the box's width: 0.3 in the default
#: box (agents.cmaes's SIGMA0), which is then 6.7 sigma wide (nevergrad asks for at least 3)
SIGMA = 0.15
#: nevergrad's num_workers that steers a portfolio away from a recast optimizer
STEER_WORKERS = 2
#: the budget nevergrad plans for when none is given: the paper preset's episodes per run
DEFAULT_BUDGET = 3000


@contextlib.contextmanager
def _quiet():
    """Silence pycma's InjectionWarning ("orphanated injected solution"), which
    nevergrad's CMA-based optimizers raise in ordinary use: it is not ours to fix."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="orphanated injected solution")
        yield


def _recast_parts(optimizer, seen: set | None = None) -> list[str]:
    """The thread-based recast optimizers in ``optimizer`` (a portfolio's
    members and chosen optimizers included), by name."""
    from nevergrad.optimization import base, recaster
    from nevergrad.optimization.optimizerlib import NGOptBase

    seen = set() if seen is None else seen
    if id(optimizer) in seen:
        return []
    seen.add(id(optimizer))
    found = []
    if isinstance(optimizer, recaster.SequentialRecastOptimizer):
        found.append(str(getattr(optimizer, "method", type(optimizer).__name__)))
    children = [optimizer.optim] if isinstance(optimizer, NGOptBase) else []  # its (lazy) choice
    for value in vars(optimizer).values():
        for item in value if isinstance(value, (list, tuple)) else [value]:
            if isinstance(item, base.Optimizer):
                children.append(item)
    for child in children:
        found += _recast_parts(child, seen)
    return found


def _nevergrad():
    try:
        with PrivateGlobalRandom(0):  # nevergrad draws from numpy's global state at import
            import nevergrad
    except ImportError:
        raise ImportError("the ng: agents need nevergrad: pip install 'cgda-gym[bench]' "
                          "(or pip install nevergrad)") from None
    return nevergrad


def optimizer_names() -> list[str]:
    """Every optimizer name nevergrad's registry knows."""
    return sorted(_nevergrad().optimizers.registry)


def _optimizer_class(name: str):
    registry = _nevergrad().optimizers.registry
    if name not in registry:
        raise UnknownName(close_matches_message("nevergrad optimizer", name, registry)
                          + " (nevergrad.optimizers.registry lists them)")
    return registry[name]


class NevergradAgent(ExternalAgent):
    """A nevergrad optimizer on the genome box.

    Args:
        problem: dimension, bounds, seed, x0 (the initial value) and batch.
        optimizer: a name of ``nevergrad.optimizers.registry`` (default NGOpt).
        budget: the evaluations the run will spend (None: ``DEFAULT_BUDGET``).
        batch: candidates per ask = nevergrad's ``num_workers``.
        sigma: the Array's initial mutation scale, in units of the box's width
            (default ``SIGMA``; nevergrad's own, 1, is half the default box).
    """

    def __init__(self, problem: Problem, *, optimizer: str = DEFAULT_OPTIMIZER,
                 budget: int | None = None, batch: int | None = None, sigma: float = SIGMA):
        budget = problem.budget if budget is None else budget
        check_int(budget, f"ng:{optimizer}: budget", 1, limits.MAX_BUDGET, optional=True)
        check_float(sigma, f"ng:{optimizer}: sigma", above=0)
        _optimizer_class(optimizer)  # a clear error before anything is built
        super().__init__(problem, batch=batch, optimizer=optimizer, budget=budget, sigma=sigma)

    def _build(self) -> None:
        ng = _nevergrad()
        low, high = self.bounds
        x0 = self.problem.x0
        init = np.full(self.dimension, (low + high) / 2) if x0 is None else np.array(x0)
        sigma = float(self.options["sigma"]) * (high - low)
        parametrization = ng.p.Array(init=init).set_mutation(sigma=sigma)
        # the seed first, then the bounds: nothing draws from an unseeded state
        parametrization.random_state = np.random.RandomState(np.random.MT19937(self.problem.seed))
        parametrization.set_bounds(low, high)
        self.name = self.options["optimizer"]
        self.budget = self.options["budget"] or DEFAULT_BUDGET
        self.num_workers = self.batch
        made = _optimizer_class(self.name)
        self.optimizer = made(parametrization=parametrization.copy(), budget=self.budget,
                              num_workers=self.num_workers)
        threaded = _recast_parts(self.optimizer)
        from nevergrad.optimization.recaster import SequentialRecastOptimizer

        portfolio = not isinstance(self.optimizer, SequentialRecastOptimizer)
        if threaded and portfolio and self.num_workers < STEER_WORKERS:
            self.num_workers = STEER_WORKERS  # steer the portfolio to an in-process optimizer
            self.optimizer = made(parametrization=parametrization, budget=self.budget,
                                  num_workers=self.num_workers)
            threaded = _recast_parts(self.optimizer)
        if threaded:
            raise UserError(
                f"ng:{self.name} runs {', '.join(threaded)} (dimension {self.dimension}, budget "
                f"{self.budget}, {self.num_workers} worker(s)): a nevergrad recast optimizer, which "
                "runs a sequential library in a thread, cannot be reproduced or resumed and keeps "
                "the process from exiting; choose another optimizer (e.g. ng:CMA, ng:TwoPointsDE)")
        if x0 is not None:  # the first guess is the first candidate asked
            self.optimizer.suggest(init)
        self._pending: list = []

    def _ask(self) -> np.ndarray:
        with _quiet():
            self._pending = [self.optimizer.ask() for _ in range(self.batch)]
        return np.array([c.value for c in self._pending])

    def _tell(self, candidates: np.ndarray, values: np.ndarray) -> None:
        pending, self._pending = self._pending, []
        low, high = self.bounds
        for i, (x, value) in enumerate(zip(candidates, values)):
            asked = pending[i] if i < len(pending) else None
            if asked is None or not np.array_equal(np.clip(asked.value, low, high), x):
                asked = self.optimizer.parametrization.spawn_child(new_value=x)  # told, not asked
            with _quiet():
                self.optimizer.tell(asked, float(value))


def factory_for(name: str) -> MemberFactory:
    """The factory of ``ng:NAME`` (KeyError listing close matches if nevergrad
    has no optimizer ``name``)."""
    _optimizer_class(name or DEFAULT_OPTIMIZER)
    return MemberFactory(NevergradAgent, PREFIX, "optimizer", name or DEFAULT_OPTIMIZER)
