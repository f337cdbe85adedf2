"""The contract every optimizer plugin follows, in the style of pycma.

A factory receives one typed :class:`Problem` and keyword options; the agent
it makes declares its capabilities as attributes (:class:`Optimizer`)::

    agent = agents.make("ga", agents.Problem(dimension=30, seed=0))
    while not agent.stop():
        candidates = agent.ask()                # (k, dimension), within the bounds
        agent.tell(candidates, evaluate(candidates))   # their discrepancies D
    agent.result.genome, agent.result.value, agent.result.history

Genomes live in the box ``problem.bounds`` (default ``BOUNDS`` = [-1, 1]) in
every coordinate: ``CGDA-v0``'s actions, waypoint after waypoint. Lower D is
better. Built-in agents subclass :class:`Agent`, which gives the capabilities
their defaults and draws every random number from
``np.random.default_rng(problem.seed)``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

from cgda_gym.errors import UserError
from cgda_gym.limits import MAX_BUDGET, MAX_DIMENSION, MAX_SEED
from cgda_gym.validation import check_int

if TYPE_CHECKING:
    import gymnasium

__all__ = ["Problem", "Optimizer", "Agent", "Result", "BOUNDS", "check_told", "first_given"]

BOUNDS = (-1.0, 1.0)


@dataclass(frozen=True, eq=False)
class Problem:
    """What an agent factory is told about the search, validated on creation.

    Attributes:
        dimension: genome length (an integer >= 1).
        seed: seeds every random draw of the agent (an integer >= 0).
        bounds: (low, high), finite, low < high: the box of every coordinate.
        x0: a first guess of shape (dimension,) within the bounds, for the
            agents that start from one (None: the agent's own start); stored
            as a read-only float64 array.
        make_env: makes a new environment (``gymnasium.Env``) whose episodes
            the genomes encode, for the agents that train on it (None: there
            is none).
        batch: candidates per ask the run asks for (None: the agent's
            default); a setting of the run, never the number of workers. An
            agent's own option of the same meaning overrides it.
        waypoint_size: the genes of one waypoint (``CGDA-v0``'s joints): the
            genome is ``dimension // waypoint_size`` waypoints one after the
            other, for the agents that vary a waypoint's genes together (None:
            not known).
        demonstration: the genome of the demonstrated motion, replayed through
            the arm's inverse kinematics (``replay`` plays it; None: there is
            none, e.g. a reference without x, y and z); within the bounds,
            stored read-only like ``x0``.
        refine: ``x0`` is a start to refine (the run starts from the replayed
            demonstration), and this is the step, as a fraction of the box's
            width, that the run expects refining it to need: agents that take
            a step size start with it rather than explore (CMA-ES's
            ``sigma0``; the GA refines with steps of its own). None: ``x0`` is
            a mere first guess.
        budget: the evaluations the run may spend (None: not known), for
            the agents that plan for it (the GA's restarts, nevergrad's
            portfolios); an agent's own ``budget`` option overrides it. The
            loop stops the run at its own budget whatever an agent plans.
    """

    dimension: int
    seed: int = 0
    bounds: tuple[float, float] = BOUNDS
    x0: np.ndarray | None = field(default=None, repr=False)
    make_env: Callable[[], gymnasium.Env] | None = None
    batch: int | None = None
    waypoint_size: int | None = None
    demonstration: np.ndarray | None = field(default=None, repr=False)
    refine: float | None = None
    budget: int | None = None

    def __post_init__(self):
        put = object.__setattr__  # the dataclass is frozen
        put(self, "dimension", check_int(self.dimension, "Problem.dimension", 1, MAX_DIMENSION))
        put(self, "seed", check_int(self.seed, "Problem.seed", 0, MAX_SEED))
        try:
            low, high = (float(b) for b in self.bounds)
        except (TypeError, ValueError):
            raise UserError(f"Problem.bounds must be two numbers (low, high), got {self.bounds!r}") from None
        if not (math.isfinite(low) and math.isfinite(high) and low < high):
            raise UserError(f"Problem.bounds must be finite with low < high, got {self.bounds!r}")
        put(self, "bounds", (low, high))
        for name in ("x0", "demonstration"):
            if getattr(self, name) is not None:
                put(self, name, self._genome(name, low, high))
        if self.refine is not None:
            if isinstance(self.refine, bool) or not isinstance(self.refine, (int, float, np.floating)) \
                    or not 0.0 < self.refine <= 1.0:
                raise UserError(f"Problem.refine must be None or a step in (0, 1] of the box's width, "
                                f"got {self.refine!r}")
            if self.x0 is None:
                raise UserError("Problem.refine needs an x0 to refine")
            put(self, "refine", float(self.refine))
        if self.make_env is not None and not callable(self.make_env):
            raise UserError(f"Problem.make_env must be None or a callable making an environment, "
                            f"got {self.make_env!r}")
        if self.batch is not None:
            put(self, "batch", check_int(self.batch, "Problem.batch", 1))
        if self.budget is not None:
            put(self, "budget", check_int(self.budget, "Problem.budget", 1, MAX_BUDGET))
        if self.waypoint_size is not None:
            put(self, "waypoint_size", check_int(self.waypoint_size, "Problem.waypoint_size", 1))
            if self.dimension % self.waypoint_size:
                raise UserError(f"Problem.waypoint_size must divide the dimension {self.dimension}, "
                                f"got {self.waypoint_size}")

    def _genome(self, name: str, low: float, high: float) -> np.ndarray:
        """The genome field ``name`` checked (shape, finite, within the bounds), read-only."""
        genome = np.array(getattr(self, name), dtype=np.float64)
        if genome.shape != (self.dimension,):
            raise UserError(f"Problem.{name} must have shape ({self.dimension},), got {genome.shape}")
        if not np.isfinite(genome).all():
            raise UserError(f"Problem.{name} must be finite")
        if genome.min() < low or genome.max() > high:
            raise UserError(f"Problem.{name} must lie within the bounds {self.bounds}, got values "
                            f"from {genome.min():g} to {genome.max():g}")
        genome.flags.writeable = False
        return genome


@dataclass
class Result:
    """The best genome so far, its D and the history of the best D.

    Attributes:
        genome: the best genome (None before the first tell).
        value: its D (inf before the first tell).
        evaluations: how many candidates were told.
        history: (evaluations, best D) after every tell that improved.
    """

    genome: np.ndarray | None = None
    value: float = float("inf")
    evaluations: int = 0
    history: list[tuple[int, float]] = field(default_factory=list)

    def update(self, candidates: np.ndarray, values: np.ndarray) -> bool:
        """Count the told candidates and keep the best; True if it improved."""
        self.evaluations += len(values)
        best = int(np.argmin(values))
        if values[best] < self.value:
            self.value = float(values[best])
            self.genome = np.array(candidates[best], dtype=np.float64)
            self.history.append((self.evaluations, self.value))
            return True
        return False


@runtime_checkable
class Optimizer(Protocol):
    """What an optimizer plugin provides: state, capabilities, ask/tell/stop."""

    dimension: int
    result: Result
    #: True if it never stops by itself: the loop then requires a budget.
    needs_budget: bool
    #: True if a fresh agent made as this one was can be brought to its state
    #: (:mod:`agents.checkpoint`): by replaying the log of asks and tells
    #: (deterministic ask/tell agents), or, for an agent that also offers
    #: ``get_state()`` and ``set_state(state)`` (:mod:`agents.snapshot`; PPO
    #: and SAC), from the state saved beside the log. Then the loop
    #: checkpoints it; False for one that can do neither.
    checkpointable: bool
    #: Optional (:data:`agents.registry.OPTIONAL_CAPABILITIES`): the most
    #: episodes it evaluates, whatever the budget (``replay``'s 1; None, the
    #: default: as many as the budget); a run that plays once has no start to
    #: choose, and ``cgda bench`` plans with it.
    max_episodes: int | None

    def ask(self) -> np.ndarray:
        """Candidates to evaluate next, shape (k, dimension), within the bounds."""

    def tell(self, candidates: np.ndarray, values: np.ndarray) -> None:
        """Their discrepancies, in the order asked."""

    def stop(self) -> dict:
        """Reasons to stop (name -> detail); empty means go on."""

    def cost(self, candidates: np.ndarray) -> int:
        """Evaluations that telling ``candidates`` (just asked) will count."""


class Agent:
    """Defaults of the capabilities, and the state every built-in agent keeps.

    Attributes:
        dimension: genome length.
        bounds: (low, high) of every coordinate.
        rng: the Generator every random draw comes from, seeded by ``problem.seed``.
        result: the best genome so far.
    """

    needs_budget: bool = False
    checkpointable: bool = True
    max_episodes: int | None = None

    def __init__(self, problem: Problem):
        self.dimension = problem.dimension
        self.bounds = problem.bounds
        self.rng = np.random.default_rng(problem.seed)
        self.result = Result()

    def cost(self, candidates: np.ndarray) -> int:
        """One evaluation per candidate."""
        return len(candidates)

    def stop(self) -> dict:
        """Never of its own accord (agents that stop override this)."""
        return {}


def first_given(*values):
    """The first value that is not None (an explicit option before ``problem.batch``
    before the agent's default)."""
    return next(v for v in values if v is not None)


def check_told(agent, candidates, values) -> tuple[np.ndarray, np.ndarray]:
    """Validate what tell() receives: shapes that match, finite values."""
    candidates = np.asarray(candidates, dtype=np.float64)
    values = np.asarray(values, dtype=np.float64).reshape(-1)
    if candidates.ndim != 2 or candidates.shape[1] != agent.dimension:
        raise UserError(f"{type(agent).__name__}.tell: candidates must have shape "
                        f"(k, {agent.dimension}), got {candidates.shape}")
    if len(values) != len(candidates):
        raise UserError(f"{type(agent).__name__}.tell: {len(candidates)} candidates but "
                        f"{len(values)} values")
    if not np.isfinite(values).all():
        raise UserError(f"{type(agent).__name__}.tell: non-finite value at "
                        f"{int(np.argmax(~np.isfinite(values)))}")
    return candidates, values
