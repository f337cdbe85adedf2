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
from ..errors import UserError

__all__ = ["plot_generalization", "plot_convergence", "plot_features", "path_plane", "plot_selection"]

SPATIAL = ("x", "y", "z")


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
        ax.set_ylabel(_label(generalization.names[d]))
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
                     human: float | None = None, title: str = "", ylabel: str = "best discrepancy D",
                     last: int | None = None):
    """The paper's Fig. 4: the best discrepancy D found against the number of
    evaluations, as a step plot on a log scale.

    Args:
        history: ``(evaluations, best D)`` pairs, evaluations increasing.
        path: where to save the figure (PNG by its suffix); it is then closed.
        human: D of the held-out human repetition, drawn as a dashed line.
        title: the axes' title.
        ylabel: what the history holds (the run's objective).
        last: the run's last evaluation: the curve is drawn on to it (the
            best stays flat after the last improvement), so a run does not
            look as if it ended early.

    Returns the matplotlib Figure.
    """
    history = np.asarray(history, dtype=np.float64)
    if history.ndim != 2 or history.shape[1] != 2 or len(history) == 0:
        raise UserError(f"history must be (evaluations, best D) pairs, got shape {history.shape}")
    if last is not None and last > history[-1, 0]:
        history = np.vstack([history, [last, history[-1, 1]]])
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
                  path: str | os.PathLike | None = None, *, title: str = "",
                  human: tuple | None = None, plane: Sequence[str] | None = None):
    """The paper's Fig. 5: one panel per feature, the reference in grey and the
    executed trajectory in red, against time in seconds (shared x); with
    ``plane``, beside them the path in two of the features against each other,
    where time cannot hide the shape (WAX's circle, MOVE's line).

    Args:
        reference_times, reference: (M,) seconds and (M, n) features.
        executed_times, executed: (N,) seconds and (N, n) features.
        names: the n feature names (the panels' y labels).
        path: where to save the figure (PNG by its suffix); it is then closed.
        title: the figure's title.
        human: (times, values) of the held-out human repetition, drawn thin
            and dashed (its values (K, n) in ``names``), or None.
        plane: two of ``names`` for the path panel, or None for none.

    Returns the matplotlib Figure.
    """
    curves = []
    given = [("reference", reference_times, reference), ("executed", executed_times, executed)]
    if human is not None:
        given.append(("human", *human))
    for label, times, values in given:
        times = np.asarray(times, dtype=np.float64)
        values = np.asarray(values, dtype=np.float64)
        if values.ndim == 1:
            values = values[:, None]
        if times.ndim != 1 or values.shape != (len(times), len(names)):
            raise UserError(f"{label}: times {times.shape} and values {values.shape} do not "
                            f"match each other or the {len(names)} names {tuple(names)}")
        curves.append((label, times, values))
    if plane is not None and (len(plane) != 2 or not set(plane) <= set(names) or plane[0] == plane[1]):
        raise UserError(f"plane must be two different names of {tuple(names)}, got {plane!r}")
    styles = {"reference": dict(color="0.4", lw=2, label="reference (generalization)"),
              "executed": dict(color="C3", label="executed (camera)"),
              "human": dict(color="C0", lw=1, ls="--", label="held-out human repetition")}
    plt = _pyplot()
    n = len(names)
    fig = plt.figure(figsize=(6 + (4 if plane else 0), 1.9 * n + 0.6))
    grid = fig.add_gridspec(n, 2 if plane else 1, width_ratios=[6, 4] if plane else None)
    axes = []
    for d in range(n):
        ax = fig.add_subplot(grid[d, 0], sharex=axes[0] if axes else None)
        for label, times, values in curves:
            ax.plot(times, values[:, d], **styles[label])
        ax.set_ylabel(_label(names[d]))
        ax.grid(alpha=0.3)
        if d < n - 1:
            ax.tick_params(labelbottom=False)
        axes.append(ax)
    axes[0].legend(fontsize="small")
    axes[-1].set_xlabel("time [s]")
    if plane:
        i, j = (list(names).index(f) for f in plane)
        ax = fig.add_subplot(grid[:, 1])
        for label, _, values in curves:
            ax.plot(values[:, i], values[:, j], **styles[label])
            ax.plot(values[0, i], values[0, j], "o", color=styles[label]["color"], ms=4)
        ax.set(xlabel=_label(plane[0]), ylabel=_label(plane[1]), title="path (dot: start)")
        # equal scales by widening the limits, not by narrowing the panel: a
        # straight path (MOVE's, a lift's) keeps a panel wide enough for its ticks
        ax.set_aspect("equal", adjustable="datalim")
        ax.locator_params(axis="x", nbins=3)
        ax.grid(alpha=0.3)
    if title:   # wrapped to the figure's width (about 10 characters an inch at this size)
        import textwrap

        fig.suptitle("\n".join(textwrap.wrap(title, width=int(10 * fig.get_figwidth()))))
    fig.tight_layout()
    _save(plt, fig, path)
    return fig


def path_plane(reference, names: Sequence[str], path_features: Sequence[str]) -> tuple[str, str] | None:
    """The two of x, y, z among ``path_features`` along which ``reference``
    ((M, n) in ``names``) spreads most, in x-y-z order: the plane a person
    would look at the path in; None when fewer than two are there."""
    spatial = [f for f in SPATIAL if f in path_features and f in names]
    if len(spatial) < 2:
        return None
    reference = np.asarray(reference, dtype=np.float64).reshape(len(reference), -1)
    spread = {f: np.ptp(reference[:, list(names).index(f)]) for f in spatial}
    top = sorted(spatial, key=lambda f: -spread[f])[:2]
    return tuple(f for f in SPATIAL if f in top)


def plot_selection(selection, path: str | os.PathLike | None = None, title: str = ""):
    """The z-scores of a :class:`~cgda_gym.core.selection.Selection` as bars,
    features and demonstrations side by side, with the threshold ``alpha``
    as a line (as the lab draws them); dropped bars are hatched. Returns the
    Figure; also saves it when ``path`` is given."""
    from pathlib import Path

    plt = _pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.6),
                             gridspec_kw={"width_ratios": [max(2, len(selection.names)),
                                                           max(2, len(selection.sources))]})
    panels = ((axes[0], "features", list(selection.names), selection.feature_z, selection.feature_kept),
              (axes[1], "demonstrations", [Path(s).name for s in selection.sources], selection.demo_z,
               selection.demo_kept))
    for ax, what, labels, z, kept in panels:
        x = np.arange(len(labels))
        ax.bar(x, z, color=["C0" if k else "C3" for k in kept],
               hatch=[None if k else "//" for k in kept], edgecolor="k", lw=0.5)
        ax.axhline(selection.alpha, color="k", ls="--", lw=1, label=f"alpha = {selection.alpha:g}")
        ax.axhline(0.0, color="0.5", lw=0.5)
        ax.set_xticks(x, labels, rotation=30 if max(map(len, labels)) > 6 else 0, ha="right"
                      if max(map(len, labels)) > 6 else "center", fontsize=8)
        dropped = [label for label, k in zip(labels, kept) if not k]
        ax.set_title(f"{what}: {len(dropped)} of {len(labels)} dropped"
                     + (f" ({', '.join(dropped)})" if dropped and len(', '.join(dropped)) < 28 else ""),
                     fontsize=10)
        ax.set_ylabel("z-score of the dissimilarity")
        ax.legend(fontsize=8, loc="upper left")
    fig.suptitle(title or f"Dissimilarity mapping filtering, normalization {selection.normalization}",
                 fontsize=11)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=110)
    return fig


def _label(feature: str) -> str:
    """An axis label: the feature and its unit (``x [m]``)."""
    from ..core.feature_space import UNITS

    unit = UNITS.get(feature)
    return f"{feature} [{unit}]" if unit and unit != "1" else feature


def _save(plt, fig, path) -> None:
    """Save ``fig`` to ``path`` (if given) and close it, freeing its memory."""
    if path is not None:
        fig.savefig(path, dpi=110)
        plt.close(fig)
