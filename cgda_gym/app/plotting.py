"""Figures: the paper's Fig. 1 (demonstrations and their generalization),
Fig. 4 (an execution's convergence) and Fig. 5 (its features against the
reference).

matplotlib is imported here only, with the non-interactive Agg backend unless
the user chose another, so nothing else in the package pays for it.
"""

from __future__ import annotations

import os
from collections.abc import Sequence

import numpy as np

from ..core.generalization import Generalization
from ..core.trajectory import FeatureTrajectory

__all__ = ["plot_generalization", "plot_convergence", "plot_features"]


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


def plot_convergence(history: Sequence[Sequence[float]], path: str | os.PathLike | None = None, *,
                     human: float | None = None, title: str = "", ylabel: str = "best discrepancy D"):
    """The paper's Fig. 4: the best discrepancy D found against the number of
    evaluations, as a step plot on a log scale.

    Args:
        history: ``(evaluations, best D)`` pairs, evaluations increasing.
        path: where to save the figure (PNG by its suffix); it is then closed.
        human: D of the held-out human repetition, drawn as a dashed line.
        title: the axes' title.
        ylabel: what the history holds (the run's objective).

    Returns the matplotlib Figure.
    """
    history = np.asarray(history, dtype=np.float64)
    if history.ndim != 2 or history.shape[1] != 2 or len(history) == 0:
        raise ValueError(f"history must be (evaluations, best D) pairs, got shape {history.shape}")
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.step(history[:, 0], history[:, 1], where="post", color="C3")
    if human:
        ax.axhline(human, color="0.4", ls="--", label="held-out human repetition")
        ax.legend()
    ax.set(xlabel="evaluations", ylabel=ylabel, yscale="log", title=title)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    _save(plt, fig, path)
    return fig


def plot_features(reference_times, reference, executed_times, executed, names: Sequence[str],
                  path: str | os.PathLike | None = None, *, title: str = ""):
    """The paper's Fig. 5: one panel per feature, the reference in grey and the
    executed trajectory in red, against time in seconds (shared x).

    Args:
        reference_times, reference: (M,) seconds and (M, n) features.
        executed_times, executed: (N,) seconds and (N, n) features.
        names: the n feature names (the panels' y labels).
        path: where to save the figure (PNG by its suffix); it is then closed.
        title: the figure's title.

    Returns the matplotlib Figure.
    """
    curves = []
    for label, times, values in (("reference", reference_times, reference),
                                 ("executed", executed_times, executed)):
        times = np.asarray(times, dtype=np.float64)
        values = np.asarray(values, dtype=np.float64)
        if values.ndim == 1:
            values = values[:, None]
        if times.ndim != 1 or values.shape != (len(times), len(names)):
            raise ValueError(f"{label}: times {times.shape} and values {values.shape} do not "
                             f"match each other or the {len(names)} names {tuple(names)}")
        curves.append((times, values))
    (ref_t, ref), (exe_t, exe) = curves
    plt = _pyplot()
    n = len(names)
    fig, axes = plt.subplots(n, 1, figsize=(6, 1.9 * n + 0.6), sharex=True, squeeze=False)
    for d, ax in enumerate(axes[:, 0]):
        ax.plot(ref_t, ref[:, d], color="0.4", lw=2, label="reference (generalization)")
        ax.plot(exe_t, exe[:, d], color="C3", label="executed (camera)")
        ax.set_ylabel(names[d])
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize="small")
    axes[-1, 0].set_xlabel("time [s]")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    _save(plt, fig, path)
    return fig


def _save(plt, fig, path) -> None:
    """Save ``fig`` to ``path`` (if given) and close it, freeing its memory."""
    if path is not None:
        fig.savefig(path, dpi=110)
        plt.close(fig)
