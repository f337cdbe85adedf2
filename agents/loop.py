"""The loop that drives every agent, written once: budget, callbacks,
progress and checkpoints. It reads the agent's declared capabilities
(:class:`agents.base.Optimizer`): ``needs_budget`` (then ``max_evals`` is
required), ``checkpointable`` (else no checkpoint is written) and ``cost``
(the evaluations an ask will count, checked against the budget before it is
evaluated).

Checkpoints (:mod:`agents.checkpoint`) hold data, not code: how the agent was
made and the log of every batch asked and the values told, written
atomically after every tell, so a run killed at any moment loses at most the
evaluations in flight. ``optimize(fresh_agent, ..., checkpoint=path,
resume=True)`` replays that log into an agent made as the first one was (or,
for an agent with ``get_state``/``set_state``, gives it the state saved
beside the log) and goes on: with deterministic evaluations it reaches the
same result as a run never interrupted.

The budget is never exceeded: a batch that would take the run past
``max_evals`` is not evaluated, and the stop reason says so, e.g.
``{"max_evaluations": "40 (the next batch of 14 would exceed it; 28 run)"}``;
the numbers behind that text are ``Run.budget``, a :class:`BudgetStop`.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from cgda_gym.errors import UserError
from cgda_gym.validation import check_int

from .base import Optimizer
from .checkpoint import Checkpoint, agent_class, canonical_settings, read_checkpoint

__all__ = ["optimize", "Run", "BudgetStop"]


@dataclass(frozen=True)
class BudgetStop:
    """Why the budget stopped a run, as numbers: the budget ``max_evals``, the
    ``evaluations`` run, and the ``next_batch`` that would have exceeded it
    (None when the budget was spent). ``str()`` is the text ``Run.stop`` and
    ``result.json`` hold: ``"40"``, or ``"40 (the next batch of 14 would
    exceed it; 28 run)"``."""

    max_evals: int
    evaluations: int
    next_batch: int | None = None

    @property
    def spent(self) -> bool:
        """True when every evaluation of the budget was run."""
        return self.next_batch is None or self.evaluations >= self.max_evals

    def __str__(self) -> str:
        if self.spent:
            return str(self.max_evals)
        return (f"{self.max_evals} (the next batch of {self.next_batch} would exceed it; "
                f"{self.evaluations} run)")

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass
class Run:
    """What :func:`optimize` returns: the agent (its ``result`` holds the best
    genome, its D and the history), why it stopped (reason -> text), the wall
    time, and, when the budget stopped it, its numbers (``stop["max_evaluations"]``
    is their text)."""

    agent: object
    stop: dict
    wall_time_s: float
    budget: BudgetStop | None = None


def optimize(agent, evaluate: Callable[[np.ndarray], np.ndarray], *, max_evals: int | None = None,
             callback: Callable[[object], bool | None] | None = None, progress: bool = False,
             checkpoint: str | os.PathLike | None = None, elapsed: float = 0.0,
             settings: Mapping | None = None, resume: bool = False,
             may_differ: tuple[str, ...] = ()) -> Run:
    """Ask, evaluate, tell until the agent stops or the budget is spent.

    Args:
        agent: an optimizer (``agents.base.Optimizer``; TypeError if it is not).
        evaluate: candidates (k, dimension) -> their D (k,).
        max_evals: the evaluation budget; an ask that would exceed it is not
            evaluated (``agent.cost``); an agent counts its own evaluations in
            ``result.evaluations``.
        callback: called with the agent after every tell; returning True stops.
        progress: show a progress bar (evaluations, best D, time left).
        checkpoint: a file (``.npz``) to write the run's log to after every tell
            (ignored for agents that are not ``checkpointable``).
        elapsed: wall time already spent (when resuming, the checkpoint's).
        settings: a record of the run (JSON values: for ``cgda execute``, its
            RunConfig) written into the checkpoint; on resume the checkpoint's
            must equal these (CheckpointError naming the differences).
        may_differ: on resume, the keys of ``settings`` that may differ from
            the checkpoint's (a finished run given a larger budget: its
            ``max_evals``); the checkpoint then records the new ones. The
            replay still checks that the agent retraces the log bit for bit.
        resume: ``agent`` is fresh, made as the checkpointed one was: replay
            the log in ``checkpoint`` into it (ReplayError if it does not
            retrace it bit for bit), or give it the saved state, and go on
            from there.
    """
    if not isinstance(agent, Optimizer):
        raise TypeError(f"{type(agent).__name__} is not an agents.base.Optimizer: it needs "
                        "dimension, result, needs_budget, checkpointable, ask, tell, stop and cost")
    if max_evals is None and agent.needs_budget:
        raise UserError(f"{type(agent).__name__} never stops by itself: give it max_evals")
    check_int(max_evals, "optimize: max_evals (the evaluation budget)", 1, optional=True)
    if checkpoint is not None and Path(checkpoint).suffix != ".npz":
        raise UserError(f"optimize: checkpoint {os.fspath(checkpoint)!r}: a checkpoint is an .npz archive; "
                        "give a path ending in .npz")
    log = None
    if checkpoint is not None and agent.checkpointable:
        log = Checkpoint(agent=agent_class(agent), dimension=int(agent.dimension),
                         settings=canonical_settings(settings, "optimize(settings=...)"))
    if resume:
        if checkpoint is None:
            raise UserError("resume=True needs checkpoint=, the file to resume from")
        if not agent.checkpointable:
            raise UserError(f"{type(agent).__name__} is not checkpointable: its runs cannot be resumed")
        log = read_checkpoint(checkpoint)
        log.check_settings(settings, may_differ=may_differ)
        if may_differ:
            log.settings = canonical_settings(settings, "optimize(settings=...)")
        log.restore(agent)
        elapsed = log.wall_time_s
    path = Path(checkpoint) if log is not None else None
    get_state = getattr(agent, "get_state", None) if log is not None else None
    start = time.perf_counter() - elapsed
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=max_evals, initial=agent.result.evaluations, unit="eval", dynamic_ncols=True)
    reasons: dict = {}
    budget = None
    try:
        while True:
            reasons = dict(agent.stop())
            if max_evals is not None and agent.result.evaluations >= max_evals:
                budget = BudgetStop(max_evals, agent.result.evaluations)
                reasons["max_evaluations"] = str(budget)
            if reasons:
                break
            candidates = agent.ask()
            cost = agent.cost(candidates)
            if max_evals is not None and agent.result.evaluations + cost > max_evals:
                budget = BudgetStop(max_evals, agent.result.evaluations, cost)
                reasons["max_evaluations"] = str(budget)
                break
            before = agent.result.evaluations
            asked = np.array(candidates, dtype=np.float64) if log is not None else None  # as asked
            values = evaluate(candidates)
            agent.tell(candidates, values)
            if log is not None:
                log.record(asked, values, agent.result.evaluations)
                log.save(path, time.perf_counter() - start,
                         state=get_state() if get_state is not None else None)
            if bar is not None:
                bar.update(agent.result.evaluations - before)
                bar.set_postfix(best_objective=f"{agent.result.value:.4g}", refresh=False)
            if callback is not None and callback(agent):
                reasons["callback"] = True
                break
    finally:
        if bar is not None:
            bar.close()
    return Run(agent, reasons, time.perf_counter() - start, budget)

