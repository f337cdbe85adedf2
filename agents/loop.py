"""The loop that drives every agent, written once: budget, callbacks,
progress and checkpoints. It reads the agent's declared capabilities
(:class:`agents.base.Optimizer`): ``needs_budget`` (then ``max_evals`` is
required), ``checkpointable`` (else no checkpoint is written) and ``cost``
(the evaluations an ask will count, checked against the budget before it is
evaluated).

Checkpoints pickle the whole agent (its Generator included) after every tell,
atomically (write, then rename), so a run killed at any moment loses at most
the evaluations in flight, and a resumed run continues exactly where the
checkpoint left it: with deterministic evaluations it reaches the same result
as a run never interrupted.
"""

from __future__ import annotations

import os
import pickle
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .base import Optimizer

__all__ = ["optimize", "Run", "load_checkpoint"]


@dataclass
class Run:
    """What :func:`optimize` returns: the agent (its ``result`` holds the best
    genome, its D and the history), why it stopped, and the wall time."""

    agent: object
    stop: dict
    wall_time_s: float


def load_checkpoint(path: str | os.PathLike) -> tuple[object, float]:
    """(agent, wall time so far) from a checkpoint file."""
    with open(path, "rb") as f:
        state = pickle.load(f)
    return state["agent"], state["wall_time_s"]


def _save(path: Path, agent, wall: float) -> None:
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as f:
        pickle.dump({"agent": agent, "wall_time_s": wall}, f, protocol=pickle.HIGHEST_PROTOCOL)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def optimize(agent, evaluate: Callable[[np.ndarray], np.ndarray], *, max_evals: int | None = None,
             callback: Callable[[object], bool | None] | None = None, progress: bool = False,
             checkpoint: str | os.PathLike | None = None, elapsed: float = 0.0) -> Run:
    """Ask, evaluate, tell until the agent stops or the budget is spent.

    Args:
        agent: an optimizer (``agents.base.Optimizer``; TypeError if it is not).
        evaluate: candidates (k, dimension) -> their D (k,).
        max_evals: the evaluation budget; an ask that would exceed it is not
            evaluated (``agent.cost``); an agent counts its own evaluations in
            ``result.evaluations``.
        callback: called with the agent after every tell; returning True stops.
        progress: show a progress bar (evaluations, best D, time left).
        checkpoint: a file to pickle the agent to after every tell (ignored for
            agents that are not ``checkpointable``).
        elapsed: wall time already spent (when resuming).
    """
    if not isinstance(agent, Optimizer):
        raise TypeError(f"{type(agent).__name__} is not an agents.base.Optimizer: it needs "
                        "dimension, result, needs_budget, checkpointable, ask, tell, stop and cost")
    if max_evals is None and agent.needs_budget:
        raise ValueError(f"{type(agent).__name__} never stops by itself: give it max_evals")
    start = time.perf_counter() - elapsed
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=max_evals, initial=agent.result.evaluations, unit="eval", dynamic_ncols=True)
    path = Path(checkpoint) if checkpoint is not None and agent.checkpointable else None
    reasons: dict = {}
    try:
        while True:
            reasons = dict(agent.stop())
            if max_evals is not None and agent.result.evaluations >= max_evals:
                reasons["max_evaluations"] = max_evals
            if reasons:
                break
            candidates = agent.ask()
            if max_evals is not None and agent.result.evaluations + agent.cost(candidates) > max_evals:
                reasons["max_evaluations"] = max_evals
                break
            before = agent.result.evaluations
            agent.tell(candidates, evaluate(candidates))
            if path is not None:
                _save(path, agent, time.perf_counter() - start)
            if bar is not None:
                bar.update(agent.result.evaluations - before)
                bar.set_postfix(best_D=f"{agent.result.value:.4g}", refresh=False)
            if callback is not None and callback(agent):
                reasons["callback"] = True
                break
    finally:
        if bar is not None:
            bar.close()
    return Run(agent, reasons, time.perf_counter() - start)
