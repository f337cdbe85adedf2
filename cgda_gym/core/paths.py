"""Scores that bind the features together, beside the paper's per-feature D.

The paper's discrepancy (:func:`cgda_gym.discrepancy`) warps every feature on
its own clock, so a low D does not by itself mean the executed path is the
demonstrated one: x, y and z can each match while out of step. Here:

* :func:`dependent_discrepancy`: multivariate (dependent) DTW, one warping
  path for all features, the local cost summed over them (optionally
  weighted), normalized by N + M like the paper's;
* :func:`path_error`: a warping-free path error, the discrete Fréchet
  distance between two trajectories in the chosen features (LocoMuJoCo scores
  imitation by DTW and Fréchet together), each feature divided by its scale;
* :func:`feature_scales`: per feature, the spread of a generalization (the
  standard deviation of its interval averages over time, floored at
  :data:`~cgda_gym.core.feature_space.FEATURE_FLOORS`), so that metres,
  degrees and pixels count alike.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..errors import UserError
from .dtw import resolve_pair
from .feature_space import FEATURE_FLOORS
from .generalization import Generalization
from .trajectory import FeatureTrajectory

SPATIAL = ("x", "y", "z")

__all__ = ["feature_scales", "dependent_discrepancy", "path_error"]


def feature_scales(reference: Generalization | FeatureTrajectory,
                   names: Sequence[str] | None = None) -> np.ndarray:
    """Per feature of ``reference`` (or of ``names``, in that order): the
    standard deviation of its points over time, at least the feature's floor
    (features without a floor get 1e-12); x, y and z share one scale, the
    root mean square of their deviations, so the centroid's path keeps its
    shape."""
    names = list(names) if names is not None else list(reference.names)
    values = reference.points if isinstance(reference, Generalization) else reference.values
    index = [list(reference.names).index(n) for n in names]
    spread = values[:, index].std(axis=0)
    spatial = [i for i, n in enumerate(names) if n in SPATIAL]
    if spatial:  # metres count alike along x, y and z: one scale for the centroid
        spread[spatial] = np.sqrt(np.mean(spread[spatial] ** 2))
    floors = np.array([FEATURE_FLOORS.get(n, 1e-12) for n in names])
    return np.maximum(spread, floors)


def _weights(scales, n: int) -> np.ndarray:
    if scales is None:
        return np.ones(n)
    scales = np.asarray(scales, dtype=np.float64).reshape(-1)
    if scales.shape != (n,) or not (np.isfinite(scales).all() and (scales > 0).all()):
        raise UserError(f"scales must be {n} positive finite numbers, got {scales}")
    return 1.0 / scales


def dependent_discrepancy(query, reference, *, scales=None) -> float:
    """Dependent DTW of ``query`` against ``reference`` (arrays (N, n) and
    (M, n), trajectories, or a Generalization sampled at the query's rescaled
    times): one warping path, local cost sum_f |x_f - y_f| / scale_f,
    accumulated cost divided by N + M."""
    from ._path_kernels import dependent_dtw

    x, y = resolve_pair(query, reference)
    cost = dependent_dtw(np.ascontiguousarray(x), np.ascontiguousarray(y), _weights(scales, x.shape[1]))
    if not np.isfinite(cost):
        raise UserError(f"the dependent discrepancy is {cost}: an input holds a non-finite value")
    return float(cost) / (len(x) + len(y))


def path_error(query, reference, *, scales=None) -> float:
    """The discrete Fréchet distance between ``query`` and ``reference``
    (same inputs as :func:`dependent_discrepancy`), each feature divided by
    its scale: the largest gap, in units of spread, that a monotone matching
    of the two paths must allow. No warping can hide a detour or features out
    of step."""
    from ._path_kernels import discrete_frechet

    x, y = resolve_pair(query, reference)
    d = discrete_frechet(np.ascontiguousarray(x), np.ascontiguousarray(y), _weights(scales, x.shape[1]))
    if not (np.isfinite(x).all() and np.isfinite(y).all()):
        d = np.nan   # the kernel's max() can pass over a NaN: a finite result proves nothing
    if not np.isfinite(d):
        raise UserError(f"the path error is {d}: an input holds a non-finite value")
    return float(d)
