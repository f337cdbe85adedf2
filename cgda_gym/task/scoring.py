"""How good an execution is, in numbers a person can trust: the paper's D,
per feature, the warping-free path error, and both against the held-out human
repetition (the yardstick).

:func:`score` is what ``result.json`` and ``cgda score RUN_DIR`` report. The
ratio is always in the paper's per-feature D (best D over the human
repetition's D), whatever objective an agent optimized; the path error (the
discrete Fréchet distance in the action's ``path_features``, each divided by
its spread in the reference, :func:`cgda_gym.core.paths.feature_scales`) says
whether a low D also looks right: at or below the human's, the executed path
stays as close to the demonstrated one as a person's repetition does.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..core.dtw import discrepancy
from ..core.generalization import Generalization
from ..core.paths import feature_scales, path_error
from ..core.trajectory import FeatureTrajectory

__all__ = ["score", "resample"]


def resample(trajectory: FeatureTrajectory, tau: np.ndarray, features: Sequence[str]) -> np.ndarray:
    """``trajectory``'s ``features`` at the normalized times ``tau`` (linear
    interpolation), as an episode's frames sample them."""
    demo = trajectory.select(list(features))
    return np.column_stack([np.interp(tau, demo.tau, demo.values[:, d]) for d in range(demo.n_features)])


def score(executed: FeatureTrajectory, reference: Generalization, *,
          human: FeatureTrajectory | None = None, path_features: Sequence[str] | None = None,
          yardstick: float | None = None) -> dict:
    """Score an executed feature trajectory against the reference it was
    asked to reproduce (sampled at the executed frames' normalized times).

    Args:
        executed: the camera's trajectory of the execution.
        reference: the action's generalization (it must have the executed
            trajectory's features).
        human: the held-out human repetition, scored the same way, if any.
        path_features: the features of the path error (default: all).
        yardstick: the human D to use when there is no ``human`` (e.g. the
            demonstrations' spread, :meth:`Generalization.yardstick`).

    Returns:
        ``discrepancy``, ``discrepancy_per_feature``, ``path_error``,
        ``path_features``, ``human_discrepancy``, ``human_path_error``,
        ``ratio_to_human`` (D over the human's) and ``path_ratio_to_human``
        (the human ones None when there is no yardstick).
    """
    names = list(executed.names)
    path = list(path_features or names)
    tau = executed.tau
    ref = reference.select(names).g(tau)
    d, per_feature = discrepancy(executed.values, ref, per_feature=True)
    cols = [names.index(f) for f in path]
    scales = feature_scales(reference, path)
    error = path_error(executed.values[:, cols], ref[:, cols], scales=scales)
    human_d = human_error = None
    if human is not None:
        values = resample(human, tau, names)
        human_d = discrepancy(values, ref)
        human_error = path_error(values[:, cols], ref[:, cols], scales=scales)
    elif yardstick is not None:
        human_d = float(yardstick)
    return {
        "discrepancy": float(d), "discrepancy_per_feature": dict(zip(names, map(float, per_feature))),
        "path_error": error, "path_features": path,
        "human_discrepancy": human_d, "human_path_error": human_error,
        "ratio_to_human": float(d) / human_d if human_d else None,
        "path_ratio_to_human": error / human_error if human_error else None,
    }
