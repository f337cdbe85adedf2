"""``CGDA-v0``'s score and reward as pure functions of arrays (tested alone,
as dm_control keeps its shaping functions)."""

from __future__ import annotations

import numpy as np

from ..core.dtw import IncrementalDiscrepancy, discrepancy
from ..core.paths import dependent_discrepancy

__all__ = ["REWARD_MODES", "OBJECTIVES", "EXECUTION_OBJECTIVE", "discrepancy_so_far",
           "discrepancy_bound", "objective_value", "objective_bound", "reward", "EpisodeDiscrepancy"]

REWARD_MODES = ("dense", "sparse")
#: What an episode's return is minus: ``paper``, the paper's per-feature D;
#: ``dependent``, one warping path for all features (local cost summed over
#: them, / (N + M)); ``paper+dependent``, their sum, which binds x, y and z to
#: one clock while keeping the paper's D in the score (the execution default:
#: ``benchmarks/bench_objectives.py`` measures why); ``human-units``, the same
#: sum with every feature in units of the held-out human repetition's D on it
#: (each feature's D divided by that scale, and the dependent D's local cost
#: too), so that metres and degrees count as a person manages them
#: (``benchmarks/rotate_in_place.py`` measures why).
OBJECTIVES = ("paper", "dependent", "paper+dependent", "human-units")
#: What ``cgda execute`` and ``cgda bench`` optimize unless told otherwise
#: (``--env objective=paper`` for the paper's own D): at equal budget it gives
#: executions whose path is nearest the reference's.
EXECUTION_OBJECTIVE = "paper+dependent"


def objective_value(objective: str, d: float, observed: np.ndarray, reference: np.ndarray,
                    per_feature: np.ndarray | None = None, scales: np.ndarray | None = None) -> float:
    """``objective`` (one of :data:`OBJECTIVES`) of ``observed`` against
    ``reference`` (arrays of equal shape), given their paper's D ``d`` (and,
    for ``human-units``, its ``per_feature`` terms and the features' ``scales``)."""
    if objective == "paper":
        return d
    if objective == "human-units":
        if per_feature is None or scales is None:
            raise ValueError("the objective 'human-units' needs per_feature and scales")
        return float(np.sum(np.asarray(per_feature) / scales)) + \
            dependent_discrepancy(observed, reference, scales=scales)
    dependent = dependent_discrepancy(observed, reference)
    return dependent if objective == "dependent" else d + dependent


def objective_bound(objective: str, per_feature_bound: np.ndarray,
                    scales: np.ndarray | None = None) -> float:
    """An objective no episode reaches, from :func:`discrepancy_bound`: the
    dependent D's local cost is at most the sum of the features' ranges too
    (in units of their ``scales`` for ``human-units``)."""
    if objective == "human-units":
        return 2.0 * float(np.sum(np.asarray(per_feature_bound) / scales))
    total = float(np.sum(per_feature_bound))
    return 2.0 * total if objective == "paper+dependent" else total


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
    """An episode's running D: after each step, :func:`discrepancy_so_far` of
    the frames observed so far, bit for bit, computed incrementally (only the
    new frames' cells of the DTW matrices; O(N M) per episode, not O(steps N M)).

    Args:
        reference: (M, n) the reference sampled at the episode's frames.
        objective: one of :data:`OBJECTIVES`; :meth:`update` also returns it.
        scales: the features' scales (required for ``human-units``).
    """

    def __init__(self, reference: np.ndarray, objective: str = "paper",
                 scales: np.ndarray | None = None):
        if objective not in OBJECTIVES:
            raise ValueError(f"objective must be one of {OBJECTIVES}, got {objective!r}")
        if objective == "human-units" and scales is None:
            raise ValueError("the objective 'human-units' needs the features' scales")
        self.scales = None if scales is None else np.asarray(scales, dtype=np.float64)
        self._dtw = IncrementalDiscrepancy(reference)
        self._reference = np.ascontiguousarray(reference, dtype=np.float64)
        self.objective = objective

    @property
    def frames(self) -> int:
        """Frames taken into account so far."""
        return self._dtw.n

    def reset(self) -> None:
        """A new episode."""
        self._dtw.reset()

    def update(self, observed: np.ndarray, frames: int) -> tuple[float, np.ndarray, float]:
        """(D, D per feature, the objective) of ``observed[:frames]``, whose
        first :attr:`frames` rows are those of the previous update. The
        dependent part is recomputed over the frames so far (O(frames^2),
        a few microseconds at an episode's 61 frames)."""
        if frames < self._dtw.n:
            raise ValueError(f"frames went back from {self._dtw.n} to {frames}: call reset() "
                             "for a new episode")
        d, per_feature = self._dtw.extend(observed[self._dtw.n:frames])
        return d, per_feature, objective_value(self.objective, d, observed[:frames],
                                               self._reference[:frames], per_feature, self.scales)
