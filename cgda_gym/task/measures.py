"""The score's measures of an execution against a reference, as plain
array functions (arrays (N, n): frames by features): the time-aligned error
and peak gaps of the displacements, the time error, the centroid's peak gap
and stray. :class:`~cgda_gym.task.judge.Judge` puts them together with the
yardstick; they need no simulator and no judge.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..core.paths import SPATIAL
from ..core.trajectory import FeatureTrajectory

__all__ = ["resample", "aligned_error", "peak_gaps", "time_error", "peak_gap", "stray", "spatial_columns"]


def resample(trajectory: FeatureTrajectory, tau: np.ndarray, features: Sequence[str]) -> np.ndarray:
    """``trajectory``'s ``features`` at the normalized times ``tau`` (linear
    interpolation), as an episode's frames sample them."""
    demo = trajectory.select(list(features))
    return np.column_stack([np.interp(tau, demo.tau, demo.values[:, d]) for d in range(demo.n_features)])


def aligned_error(observed: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """Per feature, the mean over frames of the gap between the displacements
    from the first frame, frame by frame (arrays (N, n) of equal shape):
    mean_t |(x(t) - x(0)) - (r(t) - r(0))|. No warping can hide an
    execution that runs ahead and waits; and a feature that should stay put
    (ROTATE's centroid) is held to how little the person moved it, not to
    where the person's repetition happened to be (the paper's D sees that
    offset)."""
    observed, reference = np.asarray(observed), np.asarray(reference)
    return np.abs((observed - observed[0]) - (reference - reference[0])).mean(axis=0)


def peak_gaps(observed: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """Per feature, the largest gap over frames between the displacements
    from the first frame (arrays (N, n) of equal shape):
    max_t |(x(t) - x(0)) - (r(t) - r(0))|, the peak of what
    :func:`aligned_error` averages."""
    observed, reference = np.asarray(observed), np.asarray(reference)
    return np.abs((observed - observed[0]) - (reference - reference[0])).max(axis=0)


def time_error(observed: np.ndarray, reference: np.ndarray, scales: np.ndarray) -> float:
    """The mean over frames of the Euclidean distance between ``observed``
    and ``reference`` at the same frame (arrays (N, n) of equal shape), each
    feature divided by its scale."""
    gap = (np.asarray(observed) - np.asarray(reference)) / np.asarray(scales)
    return float(np.sqrt((gap ** 2).sum(axis=1)).mean())


def peak_gap(observed: np.ndarray, reference: np.ndarray, names: Sequence[str]) -> float | None:
    """The largest distance over frames between the centroid's displacement
    from its first frame and the reference's (arrays (N, n) of equal shape),
    metres: max_t |(c(t) - c(0)) - (r(t) - r(0))| (None without all of x, y
    and z among ``names``). A brief excursion, which every mean over frames
    and DTW forgive, shows here; for an action that keeps the object in place
    it is the stray from where the reference stays."""
    cols = spatial_columns(names)
    if cols is None:
        return None
    o, r = np.asarray(observed)[:, cols], np.asarray(reference)[:, cols]
    return float(np.linalg.norm((o - o[0]) - (r - r[0]), axis=1).max())


def stray(observed: np.ndarray, names: Sequence[str]) -> float | None:
    """The centroid's largest distance from its first frame, metres (None
    without all of x, y and z among ``names``): its peak gap from a
    reference that stays put."""
    observed = np.asarray(observed)
    return peak_gap(observed, np.zeros_like(observed), names)


def spatial_columns(names: Sequence[str]) -> list[int] | None:
    """The columns of x, y and z among ``names`` (None unless all three are)."""
    names = list(names)
    return [names.index(f) for f in SPATIAL] if set(SPATIAL) <= set(names) else None
