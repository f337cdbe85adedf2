"""What the agents wrapping another library's ask/tell optimizer share
(``ng:NAME``, :mod:`agents.nevergrad_agent`; ``optuna:NAME``,
:mod:`agents.optuna_agent`).

* **The global random state stays the user's.** Some of these libraries draw
  from ``numpy.random``'s global generator here and there (nevergrad does, in
  several optimizers and at import). Every call into the library runs inside
  :class:`PrivateGlobalRandom`: numpy's (and Python's) global state is
  swapped for a private one seeded by ``problem.seed`` and swapped back after,
  so those draws are reproducible for a seed and the caller's global state is
  never advanced.
* **Deterministic for a seed, so a log replays it.** The same seed and the
  same values told give the same candidates asked. The agent keeps the log of
  what it was told (:attr:`ExternalAgent.told`); pickling it stores only its
  settings and that log (arrays of numbers, no library objects), and
  unpickling rebuilds the library's optimizer from the seed and replays the
  log, ask after tell. That is also how a data-only checkpoint (seed plus
  log) restores it.
"""

from __future__ import annotations

import random

import numpy as np

from cgda_gym import limits
from cgda_gym.errors import UserError
from cgda_gym.validation import check_int

from .base import Agent, Problem, check_told, first_given

__all__ = ["ExternalAgent", "PrivateGlobalRandom", "close_matches_message"]

#: candidates per ask when neither the option nor ``problem.batch`` says
BATCH = 1
#: close matches listed when an optimizer's name is unknown
CLOSE_MATCHES = 6


def close_matches_message(kind: str, name: str, known) -> str:
    """"no nevergrad optimizer named 'NGopt'; close matches: NGOpt, ..."."""
    import difflib

    known = sorted(known)
    lowered = {k.lower(): k for k in known}
    close = difflib.get_close_matches(name.lower(), list(lowered), n=CLOSE_MATCHES, cutoff=0.5)
    hint = (f"close matches: {', '.join(lowered[c] for c in close)}" if close
            else f"{len(known)} known, e.g. {', '.join(known[:CLOSE_MATCHES])}")
    return f"no {kind} named {name!r}; {hint}"


class PrivateGlobalRandom:
    """A context in which numpy's and Python's global random generators are a
    private pair seeded by ``seed``; on exit the private state is kept for
    the next time and the caller's is put back."""

    def __init__(self, seed: int):
        self._numpy = np.random.RandomState(np.random.MT19937(seed)).get_state()
        self._python = random.Random(seed).getstate()
        self._saved = None

    def __enter__(self):
        self._saved = (np.random.get_state(), random.getstate())
        np.random.set_state(self._numpy)
        random.setstate(self._python)
        return self

    def __exit__(self, *exc):
        self._numpy, self._python = np.random.get_state(), random.getstate()
        numpy_state, python_state = self._saved
        np.random.set_state(numpy_state)
        random.setstate(python_state)
        self._saved = None
        return False


class ExternalAgent(Agent):
    """An ask/tell optimizer of another library behind the agents' interface.

    Subclasses implement :meth:`_build` (make the library's optimizer from
    ``self.problem`` and ``self.options``), :meth:`_ask` (``self.batch``
    candidates, shape (batch, dimension)) and :meth:`_tell` (the candidates
    and values, in the order asked); each runs inside the private global
    random state. They never stop by themselves (``needs_budget``).

    Attributes:
        problem: the Problem (``make_env`` and ``waypoint_size`` dropped: these agents use neither).
        options: the keyword options the agent was made with.
        batch: candidates per ask (the option, else ``problem.batch``, else 1).
        told: the log of (candidates, values) told so far.
    """

    needs_budget = True
    checkpointable = True

    def __init__(self, problem: Problem, *, batch: int | None = None, **options):
        super().__init__(problem)
        self.batch = check_int(first_given(batch, problem.batch, BATCH), f"{type(self).__name__}: batch",
                               1, limits.MAX_POPULATION)
        self.problem = Problem(dimension=problem.dimension, seed=problem.seed, bounds=problem.bounds,
                               x0=problem.x0, batch=problem.batch)
        self.options = {"batch": batch, **options}
        self.told: list[tuple[np.ndarray, np.ndarray]] = []
        self._random = PrivateGlobalRandom(problem.seed)
        with self._random:
            self._build()

    # -- what a subclass provides ------------------------------------------------------------
    def _build(self) -> None:
        raise NotImplementedError

    def _ask(self) -> np.ndarray:
        raise NotImplementedError

    def _tell(self, candidates: np.ndarray, values: np.ndarray) -> None:
        raise NotImplementedError

    # -- the interface --------------------------------------------------------------------------
    def ask(self) -> np.ndarray:
        with self._random:
            candidates = np.asarray(self._ask(), dtype=np.float64)
        return np.clip(candidates, *self.bounds)  # the library's bounds, to the last bit

    def tell(self, candidates, values) -> None:
        candidates, values = check_told(self, candidates, values)
        with self._random:
            self._tell(candidates, values)
        self.told.append((candidates.copy(), values.copy()))
        self.result.update(candidates, values)

    # -- pickled as data: settings and the log, replayed ----------------------------------------
    def __getstate__(self) -> dict:
        problem = self.problem
        return {"problem": {"dimension": problem.dimension, "seed": problem.seed,
                            "bounds": list(problem.bounds), "batch": problem.batch,
                            "x0": None if problem.x0 is None else problem.x0.tolist()},
                "options": self.options,
                "told": [(c.tolist(), v.tolist()) for c, v in self.told]}

    def __setstate__(self, state: dict) -> None:
        self.__init__(Problem(**state["problem"]), **state["options"])
        self.replay(state["told"])

    def replay(self, told) -> None:
        """Ask and tell again what a run of the same seed was told, in order,
        so that this fresh agent reaches the state that run had."""
        for candidates, values in told:
            self.ask()
            self.tell(np.asarray(candidates, dtype=np.float64), np.asarray(values, dtype=np.float64))


class MemberFactory:
    """The factory of one member of a family of agents (``ng:NAME``,
    ``optuna:NAME``): the family's agent class with the option ``option``
    set to NAME, declaring the capabilities like an agent class.

    Args:
        agent_class: the family's agent (an :class:`ExternalAgent`).
        prefix: the family's prefix, e.g. ``"ng:"``.
        option: the option that names the member, e.g. ``"optimizer"``.
        name: the member, e.g. ``"NGOpt"``.
    """

    def __init__(self, agent_class, prefix: str, option: str, name: str):
        self.agent_class, self.prefix, self.option, self.name = agent_class, prefix, option, name
        self.needs_budget = agent_class.needs_budget
        self.checkpointable = agent_class.checkpointable
        self.max_episodes = agent_class.max_episodes

    def __call__(self, problem: Problem, **options):
        if self.option in options:
            raise UserError(f"{self}: the {self.option} is named by the agent, not an option")
        return self.agent_class(problem, **{self.option: self.name}, **options)

    def __repr__(self) -> str:
        return f"{self.prefix}{self.name}"
