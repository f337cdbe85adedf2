"""Generalization of demonstrations into one trajectory (paper, Sec. III-A).

Each demonstration's time is rescaled to [0, 1] and split into K equal
intervals. The point of an interval is the average, in every feature and in
rescaled time, of all the samples of all the demonstrations that fall in it
(sample tau belongs to interval floor(tau K), computed in floating point; the
last sample, at tau = 1, to the last interval). The K points are then joined by radial basis functions: with the
paper's linear kernel phi(r) = r, the K weights w solve the K linear equations

    sum_j w_j |t_i - t_j| = p_i,    i = 1..K      (eq. 1-3, no polynomial term)

and f(tau) = sum_j w_j |tau - t_j|. Between the first and the last point this is
exactly the piecewise-linear interpolation of the points.

Outside that range (tau below the first interval's mean time, about 1 / 2K,
or above the last's) the paper's formula extrapolates with slopes -sum(w) and
+sum(w), which have nothing to do with the data: on a constant feature it
leaves the constant by as much as the data's own range at tau = 0 and 1. By
default (``extrapolation="clamp"``) f holds the first and last points there
instead; ``extrapolation="rbf"`` evaluates the paper's formula everywhere.
"""

from __future__ import annotations

import math
import numbers
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .. import limits
from ..errors import UserError
from ..validation import check_bool, check_int
from ..writes import write_whole
from .feature_space import feature_indices
from .formats import read_generalization, write_generalization
from .trajectory import FeatureTrajectory, check_demonstrations

__all__ = ["Generalization", "generalize", "KERNELS"]

#: Kernels offered: the paper's ``linear`` (solved here, no polynomial term) and
#: scipy's polyharmonic kernels (``scipy.interpolate.RBFInterpolator``, with the
#: low-degree polynomial those kernels need).
KERNELS = ("linear", "cubic", "quintic", "thin_plate_spline")
#: What f does before the first point and after the last: hold them, or
#: evaluate the radial basis functions there too.
EXTRAPOLATIONS = ("clamp", "rbf")


#: The shortest duration of a generalization, seconds: a Kinect frame's (30 Hz).
MIN_DURATION_S = 1.0 / 30


class Generalization:
    """A generalized trajectory f(tau), tau in [0, 1], fitted to K points.

    Usually made by :func:`generalize`; constructing one directly fits the
    interpolant to the given points.

    Args:
        points: (K, n) the interval averages.
        times: (K,) their mean rescaled times, strictly increasing in [0, 1].
        duration: the demonstrations' mean duration, seconds.
        names: the n feature names.
        kernel: one of :data:`KERNELS`.
        n_demos: how many demonstrations were averaged (information only).
        extrapolation: one of :data:`EXTRAPOLATIONS` (see the module docstring).
        demo_discrepancies: (n_demos, n) each demonstration's per-feature D
            against this generalization (:func:`generalize` records them), or
            None: the demonstrations' spread about it, the yardstick of an
            action that has no held-out repetition (:meth:`yardstick`).
    """

    def __init__(self, points, times, duration: float, names: Sequence[str],
                 kernel: str = "linear", n_demos: int = 0, extrapolation: str = "clamp",
                 demo_discrepancies=None):
        points = np.array(points, dtype=np.float64)
        times = np.array(times, dtype=np.float64)
        if points.ndim != 2 or times.shape != (len(points),) or len(points) < 2:
            raise UserError(f"a generalization needs points (K, n) and times (K,) with K >= 2, "
                            f"got shapes {points.shape} and {times.shape}")
        check_intervals(len(points))
        if not (np.isfinite(points).all() and np.isfinite(times).all()):
            raise UserError("a generalization's points and times must be finite")
        if (np.diff(times) <= 0).any() or times[0] < 0 or times[-1] > 1:
            raise UserError(f"a generalization's times must increase strictly within [0, 1], got {times}")
        if not (math.isfinite(duration) and MIN_DURATION_S <= duration):
            raise UserError(f"duration must be a number of seconds of at least {MIN_DURATION_S:g} (a "
                            f"camera frame's worth), got {duration!r}")
        if kernel not in KERNELS:
            raise UserError(f"unknown kernel {kernel!r}; choose one of {KERNELS}")
        if extrapolation not in EXTRAPOLATIONS:
            raise UserError(f"unknown extrapolation {extrapolation!r}; choose one of {EXTRAPOLATIONS}")
        names = tuple(str(n) for n in names)
        if len(names) != points.shape[1]:
            raise UserError(f"{len(names)} names {names} for {points.shape[1]} features")
        points.flags.writeable = False
        times.flags.writeable = False
        self.points = points
        self.times = times
        self.duration = float(duration)
        self.names = names
        self.kernel = kernel
        self.n_demos = check_int(n_demos, "n_demos (demonstrations averaged)", 0)
        self.extrapolation = extrapolation
        if demo_discrepancies is not None:
            demo_discrepancies = np.array(demo_discrepancies, dtype=np.float64)
            if demo_discrepancies.ndim != 2 or demo_discrepancies.shape[1] != points.shape[1] \
                    or not np.isfinite(demo_discrepancies).all() or (demo_discrepancies < 0).any():
                raise UserError(f"demo_discrepancies must be (demos, {points.shape[1]}) finite "
                                f"non-negative values, got shape {demo_discrepancies.shape}")
            demo_discrepancies.flags.writeable = False
        self.demo_discrepancies = demo_discrepancies
        if kernel == "linear":
            phi = np.abs(times[:, None] - times[None, :])
            self._weights = np.linalg.solve(phi, points)
            self._rbf = None
        else:
            from scipy.interpolate import RBFInterpolator
            self._weights = None
            self._rbf = RBFInterpolator(times[:, None], points, kernel=kernel)

    def __repr__(self) -> str:
        return (f"Generalization(K={len(self.points)}, duration={self.duration:.3g} s, "
                f"names={self.names}, kernel={self.kernel!r}, extrapolation={self.extrapolation!r})")

    @property
    def n_features(self) -> int:
        """How many features f has."""
        return self.points.shape[1]

    def g(self, tau) -> np.ndarray:
        """f(tau): the generalized features at rescaled times ``tau`` in [0, 1];
        shape (len(tau), n) (a scalar gives (1, n))."""
        tau = np.atleast_1d(np.asarray(tau, dtype=np.float64))
        if tau.ndim != 1:
            raise UserError(f"tau must be a scalar or 1-D, got shape {tau.shape}")
        if not np.isfinite(tau).all() or (tau < 0).any() or (tau > 1).any():
            bad = tau[~(np.isfinite(tau) & (tau >= 0) & (tau <= 1))][0]
            raise UserError(f"tau must lie in [0, 1] (rescaled time), got {bad}")
        if self.extrapolation == "clamp":
            tau = np.clip(tau, self.times[0], self.times[-1])
        if self._rbf is not None:
            return self._rbf(tau[:, None])
        return np.abs(tau[:, None] - self.times[None, :]) @ self._weights

    def yardstick(self) -> float | None:
        """The median over its demonstrations of their D against this
        generalization (in-sample, so stricter than a held-out repetition's),
        or None when they were not recorded."""
        if self.demo_discrepancies is None or not len(self.demo_discrepancies):
            return None
        return float(np.median(self.demo_discrepancies.sum(axis=1)))

    def sample(self, n: int) -> FeatureTrajectory:
        """f at ``n`` evenly spaced rescaled times, as a trajectory over
        ``duration`` seconds."""
        tau = np.linspace(0.0, 1.0, check_int(n, "sample's n", 2))
        return FeatureTrajectory(tau * self.duration, self.g(tau), self.names,
                                 source="generalization")

    def select(self, features: Sequence[str | int]) -> Generalization:
        """The generalization of a subset of features, by name or index."""
        idx = feature_indices(self.names, features, "generalization")
        spread = None if self.demo_discrepancies is None else self.demo_discrepancies[:, idx]
        return Generalization(self.points[:, idx], self.times, self.duration,
                              [self.names[i] for i in idx], self.kernel, self.n_demos,
                              self.extrapolation, spread)

    def save(self, path: str | os.PathLike) -> Path:
        """Write the points and metadata to ``.npz``; :meth:`load` refits
        (see :func:`cgda_gym.core.io.save_generalization`)."""
        return write_whole(path, lambda file: write_generalization(file, self), "generalization file")

    @classmethod
    def load(cls, path: str | os.PathLike) -> Generalization:
        """Read a generalization saved by :meth:`save` (see
        :func:`cgda_gym.core.io.load_generalization`)."""
        path, fields = read_generalization(path)
        try:
            return cls(**fields)
        except ValueError as err:
            raise UserError(f"{path}: {err}") from None


def check_intervals(k: int) -> int:
    """``k`` unless a generalization of K = ``k`` points is more than cgda-gym
    fits or reads (``limits.MAX_REFERENCE_POINTS``: fitting solves a dense
    K x K system), checked before anything is allocated."""
    if k > limits.MAX_REFERENCE_POINTS:
        raise UserError(f"K = {k:,} intervals, more than the {limits.MAX_REFERENCE_POINTS:,} points a "
                        "generalization may have (cgda_gym.limits.MAX_REFERENCE_POINTS: fitting one "
                        "solves a dense K x K system): give a longer interval (--interval SECONDS) or "
                        "fewer intervals (--n-intervals K); demonstrations of more than "
                        f"{limits.MAX_REFERENCE_POINTS:,} s at one interval a second are not in seconds")
    return k


def n_intervals_for(durations: Sequence[float], interval: float) -> int:
    """The paper's K: the mean duration over ``interval`` seconds, rounded half
    up, and at least 2."""
    if isinstance(interval, bool) or not isinstance(interval, numbers.Real) \
            or not (math.isfinite(interval) and interval > 0):
        raise UserError(f"interval must be a positive number of seconds, got {interval!r}")
    k = float(np.mean(durations)) / interval + 0.5
    if not math.isfinite(k):
        raise UserError(f"interval {interval!r} s gives more intervals than a float holds")
    return max(2, math.floor(k))


def interval_averages(demos: Sequence[FeatureTrajectory], k: int):
    """The K interval points: (points (K, n), times (K,)). Raises when an
    interval holds no sample."""
    tau = np.concatenate([d.tau for d in demos])
    if k > len(tau):
        raise UserError(f"{float(k):.4g} intervals for {len(tau)} samples in all: an interval would hold no "
                        "sample; ask for fewer intervals (a longer interval)")
    check_intervals(k)
    values = np.concatenate([d.values for d in demos])
    bins = np.minimum((tau * k).astype(np.int64), k - 1)
    counts = np.bincount(bins, minlength=k)
    if (counts == 0).any():
        empty = int(np.argmax(counts == 0))
        raise UserError(f"interval {empty} of {k} holds no sample of any demonstration; "
                        f"the demonstrations have {min(len(d) for d in demos)} samples at "
                        f"the fewest: ask for fewer intervals")
    times = np.bincount(bins, weights=tau, minlength=k) / counts
    points = np.stack([np.bincount(bins, weights=values[:, c], minlength=k)
                       for c in range(values.shape[1])], axis=1) / counts[:, None]
    return points, times


def _anchored(demos, points, times):
    """The interval points with the demonstrations' mean first and last
    frames added at tau = 0 and 1 (replacing an interval point already at 0 or 1)."""
    first = np.mean([d.values[0] for d in demos], axis=0)
    last = np.mean([d.values[-1] for d in demos], axis=0)
    inner = (times > 0.0) & (times < 1.0)
    return (np.vstack([first, points[inner], last]),
            np.concatenate([[0.0], times[inner], [1.0]]))


def generalize(demos: Sequence[FeatureTrajectory], interval: float | None = None,
               n_intervals: int | None = None, kernel: str = "linear",
               extrapolation: str = "clamp", anchor_ends: bool = False) -> Generalization:
    """Generalize demonstrations of one action into a :class:`Generalization`.

    Args:
        demos: one or more :class:`FeatureTrajectory` with the same features.
        interval: seconds per interval: K is the mean demonstration duration
            divided by this, rounded, at least 2 (default 1 s: the paper's).
        n_intervals: K itself, instead of ``interval`` (give one of them).
        kernel: the radial basis function; ``"linear"`` is the paper's.
        extrapolation: ``"clamp"`` holds the first and last points before and
            after them; ``"rbf"`` is the paper's formula everywhere.
        anchor_ends: beyond the paper: add the demonstrations' mean first
            frame at tau = 0 and their mean last frame at tau = 1, so that f
            starts and ends where the demonstrations do instead of at the
            first and last intervals' averages (which, for a feature that
            moves from the start, lie half an interval into the motion: PAINT's
            hue starts 13 degrees past every demonstration's). Nothing is then
            extrapolated.
    """
    if isinstance(demos, FeatureTrajectory):
        demos = [demos]
    demos = check_demonstrations(demos, "generalize")
    durations = [d.duration for d in demos]
    for demo, duration in zip(demos, durations):
        if not duration >= MIN_DURATION_S:
            raise UserError(f"{demo.source or 'a demonstration'}: lasts {duration:g} s, less than a "
                            f"camera frame ({MIN_DURATION_S:g} s): are its times in seconds?")
    anchor_ends = check_bool(anchor_ends, "anchor_ends")
    if interval is not None and n_intervals is not None:
        raise UserError(f"interval {interval!r} and n_intervals {n_intervals!r}: give one (drop interval "
                        "to fit K = n_intervals points, or n_intervals for K = mean duration / interval)")
    if n_intervals is None:
        k = n_intervals_for(durations, 1.0 if interval is None else interval)
    else:
        k = check_int(n_intervals, "n_intervals", 2)
    from .dtw import discrepancy

    points, times = interval_averages(demos, k)
    if anchor_ends:
        points, times = _anchored(demos, points, times)
    gen = Generalization(points, times, float(np.mean(durations)), demos[0].names,
                         kernel, n_demos=len(demos), extrapolation=extrapolation)
    spread = [discrepancy(demo, gen, per_feature=True)[1] for demo in demos]
    return Generalization(points, times, gen.duration, gen.names, kernel, len(demos),
                          extrapolation, spread)
