"""Figures: the paper's Fig. 1 (demonstrations and their generalization).

matplotlib is imported here only, with the non-interactive Agg backend unless
the user chose another, so nothing else in the package pays for it.
"""

from __future__ import annotations

import os
from collections.abc import Sequence

import numpy as np

from ..core.generalization import Generalization
from ..core.trajectory import FeatureTrajectory

__all__ = ["plot_generalization"]


def _pyplot():
    import matplotlib
    if "MPLBACKEND" not in os.environ:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def plot_generalization(generalization: Generalization,
                        demos: Sequence[FeatureTrajectory] = (),
                        path: str | os.PathLike | None = None, title: str = ""):
    """One panel per feature: the demonstrations in grey against rescaled time,
    the generalization on top, its interval points marked.

    Returns the matplotlib Figure; also saves it when ``path`` is given.
    """
    plt = _pyplot()
    n = generalization.n_features
    fig, axes = plt.subplots(n, 1, figsize=(7, 1.9 * n + 0.6), sharex=True, squeeze=False)
    tau = np.linspace(0.0, 1.0, 400)
    curve = generalization.g(tau)
    for d, ax in enumerate(axes[:, 0]):
        for i, demo in enumerate(demos):
            ax.plot(demo.tau, demo.values[:, d], color="0.6", lw=0.9,
                    label="demonstrations" if i == 0 else None)
        ax.plot(tau, curve[:, d], color="C3", lw=2, label="generalization")
        ax.plot(generalization.times, generalization.points[:, d], "o", color="C3", ms=3.5,
                label="interval averages")
        ax.set_ylabel(generalization.names[d])
        ax.grid(alpha=0.3)
    axes[0, 0].legend(loc="best", fontsize="small")
    axes[-1, 0].set_xlabel("rescaled time τ")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=110)
    return fig
