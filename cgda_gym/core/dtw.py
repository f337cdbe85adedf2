"""The CGDA discrepancy: per-dimension dynamic time warping (paper, Sec. III-B).

For a query of shape (N, n) and a reference of shape (M, n), each dimension d is
warped on its own with the local cost ``|x_i - y_j|`` and unit step weights
(eq. 4-6); its accumulated cost is normalized by ``N + M`` (eq. 7), and the
discrepancy D is the sum of the normalized costs over the dimensions.

The compiled kernels live in :mod:`cgda_gym.core._dtw_kernels` and are imported on
the first call, so ``import cgda_gym`` does not pay for numba.
:class:`IncrementalDiscrepancy` scores a query that grows (an episode, step
after step) by extending the accumulated costs instead of recomputing them.

Inputs are checked for non-finite values after the kernel ran, not before: a
NaN or an infinity anywhere in either series always reaches the last cell
(every warping path visits every row and every column), so a finite result
proves finite inputs, and only a non-finite one pays for finding the culprit.
That keeps the check off the hot path of short series, where it would cost
more than the warping itself.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..errors import UserError
from ..validation import check_int
from .trajectory import FeatureTrajectory

__all__ = ["discrepancy", "discrepancy_batch", "dtw_cost", "IncrementalDiscrepancy"]


_KERNELS = None


def _kernels():
    """The compiled kernels, imported on first use (numba compiles them once per
    machine and caches them on disk)."""
    global _KERNELS
    if _KERNELS is None:
        from . import _dtw_kernels
        _KERNELS = _dtw_kernels
    return _KERNELS


#: a radius at least as long as the series is no band; a larger one is taken as this (the
#: kernels' integers must not overflow)
_NO_BAND_RADIUS = 2 ** 31 - 1


def _radius(window) -> int:
    if window is None:
        return -1
    return min(check_int(window, "window (the Sakoe-Chiba radius, in samples)", 0), _NO_BAND_RADIUS)


def _finite(array: np.ndarray, what: str) -> np.ndarray:
    if not np.isfinite(array).all():
        bad = tuple(int(i) for i in np.argwhere(~np.isfinite(array))[0])
        raise UserError(f"{what} holds a non-finite value {array[bad]} at index {bad}")
    return array


def _as_series(data, what: str) -> np.ndarray:
    """A float64 array of shape (N, n) with N >= 1 (finiteness is checked on
    the result, see the module docstring)."""
    array = np.asarray(data, dtype=np.float64)
    if array.ndim == 1:
        array = array[:, None]
    if array.ndim != 2 or array.shape[0] < 1 or array.shape[1] < 1:
        raise UserError(f"{what} must have shape (samples, features) or (samples,), "
                        f"got shape {array.shape}")
    return array


class DiscrepancyOverflow(OverflowError, UserError):
    """A discrepancy of finite inputs beyond a float's range: an input error
    (a UserError, so that the command line reports it as one)."""


def _non_finite(result, *named_arrays) -> None:
    """Raise for a non-finite DTW result, naming the input value behind it."""
    for array, what in named_arrays:
        _finite(array, what)
    raise _overflow(result)


def _overflow(result) -> DiscrepancyOverflow:
    return DiscrepancyOverflow(f"the discrepancy overflowed to {result} on finite inputs: values this "
                               "large square beyond a float's range; rescale the features")


def _is_generalization(obj) -> bool:
    """A :class:`~cgda_gym.Generalization` (told by what it has, so that this
    module need not import the one that imports it to record a spread)."""
    return hasattr(obj, "g") and hasattr(obj, "times") and hasattr(obj, "names")


def resolve_pair(query, reference):
    """Arrays (N, n) and (M, n) for a query and a reference, which may be arrays,
    FeatureTrajectory objects, or (the reference) a Generalization sampled at
    the query's rescaled times."""
    if _is_generalization(query):
        raise TypeError("the query must be a trajectory or an array; "
                        "a Generalization can only be the reference")
    if isinstance(query, FeatureTrajectory):
        x, tau, q_names = query.values, query.tau, query.names
    else:
        x = _as_series(query, "query")
        tau, q_names = None, None
    if _is_generalization(reference):
        if tau is None:
            tau = np.linspace(0.0, 1.0, len(x))
        y, r_names = reference.g(tau), reference.names
    elif isinstance(reference, FeatureTrajectory):
        y, r_names = reference.values, reference.names
    else:
        y, r_names = _as_series(reference, "reference"), None
    if x.shape[1] != y.shape[1]:
        raise UserError(f"the query has {x.shape[1]} features but the reference has {y.shape[1]}")
    if q_names is not None and r_names is not None and q_names != r_names:
        raise UserError(f"feature names differ: query {q_names}, reference {r_names}; "
                        "select the same features in the same order on both")
    return x, y


def dtw_cost(x, y, window: int | None = None) -> float:
    """Raw accumulated DTW cost A(N-1, M-1) of two 1-D series, local cost |x - y|.

    Args:
        x, y: 1-D sequences of finite numbers.
        window: Sakoe-Chiba radius in samples (``None``: no band). For series of
            different lengths the band is widened by the difference, as in
            tslearn, so that the last pair stays reachable.
    """
    x = np.ascontiguousarray(x, dtype=np.float64)
    y = np.ascontiguousarray(y, dtype=np.float64)
    if x.ndim != 1 or y.ndim != 1 or len(x) < 1 or len(y) < 1:
        raise UserError(f"dtw_cost takes two non-empty 1-D series, got shapes {x.shape} and {y.shape}")
    cost = float(_kernels().dtw_1d(x, y, _radius(window)))
    if not math.isfinite(cost):
        _non_finite(cost, (x, "x"), (y, "y"))
    return cost


def discrepancy(query, reference, *, window: int | None = None, per_feature: bool = False):
    """The paper's discrepancy D between a query and a reference trajectory.

    Args:
        query: array (N, n) or (N,), or a :class:`FeatureTrajectory`.
        reference: array (M, n) or (M,), a :class:`FeatureTrajectory`, or a
            :class:`~cgda_gym.Generalization`, which is then sampled at the
            query's rescaled times (evenly spaced in [0, 1] for an array).
        window: optional Sakoe-Chiba radius in samples.
        per_feature: also return the normalized cost of each dimension.

    Returns:
        D, a float (the sum over dimensions of cost / (N + M)); with
        ``per_feature``, the pair ``(D, costs)`` with ``costs`` of shape (n,).
    """
    x, y = resolve_pair(query, reference)
    costs = np.empty(x.shape[1])
    total = _kernels().dtw_per_dim(np.ascontiguousarray(x.T), np.ascontiguousarray(y.T),
                                   _radius(window), costs)
    if not math.isfinite(total):
        _non_finite(total, (x, "query"), (y, "reference"))
    return (total, costs) if per_feature else total


def discrepancy_batch(queries, reference, *, window: int | None = None,
                      per_feature: bool = False):
    """D of many queries against one reference, in one compiled call.

    Args:
        queries: an array (B, N, n), or a sequence of B arrays (N_b, n) or
            :class:`FeatureTrajectory` objects, which may differ in length.
        reference: array (M, n), a :class:`FeatureTrajectory`, or a
            :class:`~cgda_gym.Generalization`. A generalization is sampled once,
            at M evenly spaced rescaled times, where M is the first query's
            length; pass an array to choose the sampling yourself.
        window: optional Sakoe-Chiba radius in samples.
        per_feature: return costs of shape (B, n) instead of D of shape (B,).
    """
    if isinstance(queries, np.ndarray) and queries.ndim == 3:
        stacked = np.asarray(queries, dtype=np.float64)
        series = [stacked[b] for b in range(len(stacked))]
    elif isinstance(queries, Sequence) or isinstance(queries, np.ndarray):
        series = [q.values if isinstance(q, FeatureTrajectory) else _as_series(q, f"queries[{b}]")
                  for b, q in enumerate(queries)]
    else:
        raise TypeError(f"queries must be an array (B, N, n) or a sequence of arrays, "
                        f"got {type(queries).__name__}")
    if not series:
        raise UserError("queries is empty")
    if _is_generalization(reference):
        y = reference.g(np.linspace(0.0, 1.0, len(series[0])))
    elif isinstance(reference, FeatureTrajectory):
        y = reference.values
    else:
        y = _as_series(reference, "reference")
    r_names = getattr(reference, "names", None)
    for b, q in enumerate(queries if r_names is not None else ()):
        if isinstance(q, FeatureTrajectory) and q.names != r_names:
            raise UserError(f"feature names differ: queries[{b}] {q.names}, reference {r_names}")
    n = y.shape[1]
    for b, q in enumerate(series):
        if q.ndim != 2 or q.shape[1] != n or len(q) < 1:
            raise UserError(f"queries[{b}] has shape {q.shape}; the reference has {n} features")
    lengths = np.array([len(q) for q in series], dtype=np.int64)
    offsets = np.zeros(len(series) + 1, dtype=np.int64)
    np.cumsum(lengths, out=offsets[1:])
    flat = np.ascontiguousarray(np.concatenate(series, axis=0).T)
    out = np.empty((len(series), n))
    _kernels().dtw_batch(flat, offsets, np.ascontiguousarray(y.T), _radius(window), out)
    total = out.sum(axis=1)
    if not np.isfinite(total).all():
        b = int(np.argmax(~np.isfinite(total)))
        _non_finite(total[b], (series[b], f"queries[{b}]"), (y, "reference"))
    return out if per_feature else total


class IncrementalDiscrepancy:
    """D of a query that grows frame by frame, against a reference, in O(N M)
    work over the whole query instead of recomputing every prefix.

    ``extend(frames)`` appends frames to the query and returns ``(D,
    per_feature)`` of the query so far, bit for bit what
    ``discrepancy(query_so_far, reference_part, per_feature=True)`` returns,
    where ``reference_part`` is, with ``prefix=True`` (the default; what
    ``CGDA-v0`` scores after each step), the reference's first ``len(query)``
    samples, and with ``prefix=False`` the whole reference. Only the new cells
    of each feature's accumulated-cost matrix are computed (the new columns
    of the old rows, then the new rows), keeping its last row and column:
    O(N + M) memory. No Sakoe-Chiba band.

    Args:
        reference: array (M, n) (or (M,)), finite.
        n_max: the longest query, frames (None: M); with ``prefix``, at most M.
        prefix: compare against the reference's first len(query) samples.

    Attributes:
        n: frames of the query so far.
    """

    def __init__(self, reference, n_max: int | None = None, *, prefix: bool = True):
        y = _finite(_as_series(reference, "reference"), "reference")
        self.prefix = bool(prefix)
        if n_max is None:
            n_max = len(y)
        self.n_max = check_int(n_max, "n_max", 1)
        if self.prefix and self.n_max > len(y):
            raise UserError(f"n_max ({self.n_max}) is longer than the reference ({len(y)} samples): "
                            "with prefix=True the query is compared with the reference's first "
                            "len(query) samples")
        self._yt = np.ascontiguousarray(y.T)
        self.n_features = y.shape[1]
        self._xt = np.zeros((self.n_features, self.n_max))
        self._row = np.zeros((self.n_features, len(y)))
        self._col = np.zeros((self.n_features, self.n_max))
        self._out = np.zeros(self.n_features)
        self.n = 0
        self._m = 0

    def reset(self) -> None:
        """Forget the query (a new episode)."""
        self.n = 0
        self._m = 0

    def extend(self, frames) -> tuple[float, np.ndarray]:
        """Append ``frames`` (k, n) (k >= 1) and return (D, D per feature) of
        the query so far (a new array)."""
        frames = np.asarray(frames, dtype=np.float64)
        if frames.ndim == 1 and self.n_features > 1:
            frames = frames[None]
        if frames.ndim != 2 or not len(frames):
            frames = _as_series(frames, "frames")
        if not np.isfinite(frames).all():
            _finite(frames, "frames")
        k = len(frames)
        if frames.shape[1] != self.n_features:
            raise UserError(f"frames have {frames.shape[1]} features, the reference {self.n_features}")
        if self.n + k > self.n_max:
            raise UserError(f"extending a query of {self.n} frames by {k} exceeds n_max={self.n_max}")
        n_old, n_new = self.n, self.n + k
        m_old = self._m
        m_new = n_new if self.prefix else self._yt.shape[1]
        self._xt[:, n_old:n_new] = frames.T
        total = _kernels().extend_accumulated(self._xt, self._yt, n_old, n_new, m_old, m_new,
                                              self._row, self._col, self._out)
        if not math.isfinite(total):
            raise _overflow(total)
        self.n, self._m = n_new, m_new
        return total, self._out.copy()

    def open_end(self, lo: int = 0, hi: int | None = None) -> tuple[float, np.ndarray, int]:
        """The open-end discrepancy of the query so far: the smallest D over
        the reference's prefixes, ``min over j`` in ``[lo, hi]`` (default:
        every sample) of the summed accumulated costs ``A_d(n - 1, j) / (n +
        j + 1)``, with one end ``j`` for every feature (the query has come to
        one point of the reference). Returns ``(D, D per feature, j)``; ``j +
        1`` samples of the reference are matched. Needs ``prefix=False`` and
        at least one frame."""
        if self.prefix:
            raise UserError("open_end compares with every prefix of the whole reference: "
                            "make the IncrementalDiscrepancy with prefix=False")
        if not self.n:
            raise UserError("open_end before any frame: extend the query first")
        m = self._yt.shape[1]
        hi = m - 1 if hi is None else min(int(hi), m - 1)
        lo = min(max(int(lo), 0), hi)
        costs = self._row[:, lo:hi + 1].sum(axis=0) / (self.n + 1.0 + np.arange(lo, hi + 1))
        j = lo + int(np.argmin(costs))
        return float(costs[j - lo]), self._row[:, j] / (self.n + 1.0 + j), j
