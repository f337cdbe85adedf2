"""The one protocol every optimizer plugin follows, in the style of pycma.

    agent = agents.make("ga", dimension=30, seed=0)
    while not agent.stop():
        candidates = agent.ask()                # (k, dimension), within the bounds
        agent.tell(candidates, evaluate(candidates))   # their discrepancies D
    agent.result.genome, agent.result.value, agent.result.history

Genomes live in the box [-1, 1]^dimension (``BOUNDS``): ``CGDA-v0``'s
actions, waypoint after waypoint. Lower D is better.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

__all__ = ["Optimizer", "Result", "BOUNDS"]

BOUNDS = (-1.0, 1.0)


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
    """What an optimizer plugin provides."""

    dimension: int
    result: Result

    def ask(self) -> np.ndarray:
        """Candidates to evaluate next, shape (k, dimension), within BOUNDS."""

    def tell(self, candidates: np.ndarray, values: np.ndarray) -> None:
        """Their discrepancies, in the order asked."""

    def stop(self) -> dict:
        """Reasons to stop (name -> detail); empty means go on."""


def check_told(agent, candidates, values) -> tuple[np.ndarray, np.ndarray]:
    """Validate what tell() receives: shapes that match, finite values."""
    candidates = np.asarray(candidates, dtype=np.float64)
    values = np.asarray(values, dtype=np.float64).reshape(-1)
    if candidates.ndim != 2 or candidates.shape[1] != agent.dimension:
        raise ValueError(f"{type(agent).__name__}.tell: candidates must have shape "
                         f"(k, {agent.dimension}), got {candidates.shape}")
    if len(values) != len(candidates):
        raise ValueError(f"{type(agent).__name__}.tell: {len(candidates)} candidates but "
                         f"{len(values)} values")
    if not np.isfinite(values).all():
        raise ValueError(f"{type(agent).__name__}.tell: non-finite value at "
                         f"{int(np.argmax(~np.isfinite(values)))}")
    return candidates, values
