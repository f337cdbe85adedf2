"""``CGDA-v0``'s reward as pure functions of arrays (tested alone, as
dm_control keeps its shaping functions); the objective it is the decrease of
is the :class:`~cgda_gym.task.judge.Judge`'s."""

from __future__ import annotations

import numpy as np

from ..core.dtw import IncrementalDiscrepancy, discrepancy
from ..errors import UserError

__all__ = ["REWARD_MODES", "discrepancy_so_far", "discrepancy_bound", "reward", "EpisodeDiscrepancy"]

REWARD_MODES = ("dense", "sparse")


def discrepancy_so_far(observed: np.ndarray, reference: np.ndarray,
                       frames: int) -> tuple[float, np.ndarray]:
    """(D, D per feature) of the first ``frames`` observed frames against the
    reference sampled at the same normalized times: the paper's per-feature
    DTW, each normalized by N + M, summed."""
    return discrepancy(observed[:frames], reference[:frames], per_feature=True)


def discrepancy_bound(low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """Per feature, a D no episode reaches: with both trajectories inside
    [low, high], every local cost is at most high - low and a warping path
    of N + M - 1 cells normalized by N + M stays below it."""
    return np.asarray(high, dtype=np.float64) - np.asarray(low, dtype=np.float64)


def reward(d: float, previous: float, mode: str, done: bool) -> tuple[float, dict]:
    """(reward, its named terms) of a step that took the episode's objective
    (D) from ``previous`` to ``d``: dense, its decrease (the return is -D);
    sparse, -D at the episode's end and 0 before."""
    if mode == "dense":
        change = previous - d
        return change, {"discrepancy_change": change}
    final = -d if done else 0.0
    return final, {"final_discrepancy": final}


class EpisodeDiscrepancy:
    """An episode's running paper's D: after each step, :func:`discrepancy_so_far`
    of the frames observed so far, bit for bit, computed incrementally (only
    the new frames' cells of the DTW matrices; O(N M) per episode, not
    O(steps N M)). The objective is the :class:`~cgda_gym.task.judge.Judge`'s.

    Args:
        reference: (M, n) the reference sampled at the episode's frames.
    """

    def __init__(self, reference: np.ndarray):
        self._dtw = IncrementalDiscrepancy(reference)

    @property
    def frames(self) -> int:
        """Frames taken into account so far."""
        return self._dtw.n

    def reset(self) -> None:
        """A new episode."""
        self._dtw.reset()

    def update(self, observed: np.ndarray, frames: int) -> tuple[float, np.ndarray]:
        """(D, D per feature) of ``observed[:frames]``, whose first
        :attr:`frames` rows are those of the previous update."""
        if frames < self._dtw.n:
            raise UserError(f"frames went back from {self._dtw.n} to {frames}: call reset() "
                            "for a new episode")
        return self._dtw.extend(observed[self._dtw.n:frames])
