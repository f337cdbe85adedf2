"""The plots of a ``cgda bench`` report (:mod:`cgda_gym.app.report`), from
its records (:func:`~cgda_gym.app.report_statistics.collect`): convergence
per action, runtime distributions (COCO/BBOB's ECDF, and to human level) and
rliable's performance profiles.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..task.objectives import REGISTRY
from .report_statistics import TARGETS, episodes_to, labels_of

__all__ = ["plot_convergence", "plot_ecdf", "plot_human_level_ecdf", "plot_profiles"]

#: points of the convergence curves' common episode grid
GRID_POINTS = 200


def _best_at(history, grid):
    """The best D after each number of episodes in ``grid`` (NaN before the first tell)."""
    evals = np.array([e for e, _ in history])
    values = np.array([d for _, d in history])
    index = np.searchsorted(evals, grid, side="right") - 1
    return np.where(index >= 0, values[np.maximum(index, 0)], np.nan)


def _panels(n):
    import matplotlib.pyplot as plt

    cols = min(n, 2)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(6.4 * cols, 4.2 * rows), squeeze=False)
    for ax in axes.flat[n:]:
        ax.set_visible(False)
    return fig, list(axes.flat[:n])


def _colours(agents):
    import matplotlib.pyplot as plt

    cycle = plt.get_cmap("tab10")
    return {a: cycle(i % 10) for i, a in enumerate(agents)}


def plot_convergence(records, path: Path) -> None:
    """Best D against episodes per action: median over seeds, interquartile band, human D dashed."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    done = [r for r in records if r.get("history")]
    actions, agents = labels_of(done, "action"), labels_of(done, "agent")
    if not actions:
        return
    colours = _colours(agents)
    fig, axes = _panels(len(actions))
    for ax, action in zip(axes, actions):
        runs = [r for r in done if r["action"] == action]
        top = max(r["evaluations"] for r in runs)
        grid = np.unique(np.geomspace(1, max(top, 2), GRID_POINTS).round().astype(int))
        for agent in agents:
            mine = [r for r in runs if r["agent"] == agent]
            if not mine:
                continue
            curves = np.array([_best_at(r["history"], grid) for r in mine])
            last = max(r["evaluations"] for r in mine)
            keep = (~np.isnan(curves).any(axis=0)) & (grid <= last)
            if not keep.any():
                continue
            q25, q50, q75 = np.percentile(curves[:, keep], [25, 50, 75], axis=0)
            ax.plot(grid[keep], q50, color=colours[agent], lw=1.8, label=f"{agent} ({len(mine)})")
            ax.fill_between(grid[keep], q25, q75, color=colours[agent], alpha=0.18, lw=0)
        humans = [r.get("human_objective") for r in runs if r.get("human_objective")]
        if humans:
            ax.axhline(np.median(humans), color="k", ls="--", lw=1.2, label="human repetition")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_title(action)
        ax.set_xlabel("episodes")
        ax.set_ylabel(f"best {_objective_label(runs)} so far")
        ax.grid(True, which="both", alpha=0.25)
        ax.legend(fontsize=8, loc="best")
    fig.suptitle("Convergence: median best objective over seeds (band: interquartile range)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_human_level_ecdf(records, path: Path) -> None:
    """Per agent, the fraction of runs whose best was at human level on every
    measure by each number of episodes (``first_at_human_level``), one panel
    per action and one over all of them: COCO's runtime distribution with
    human level as the one target."""
    done = [r for r in records if r.get("history") is not None and "episodes_to_human_level" in r]

    def hits(runs):
        return [r["episodes_to_human_level"] for r in runs if r["episodes_to_human_level"] is not None], \
            len(runs)

    _plot_runtimes(done, hits, path, ylabel="fraction of runs at human level",
                   title="Episodes until the best is at human level on every measure")


def plot_ecdf(records, path: Path) -> None:
    """COCO/BBOB-style runtime distributions: per agent, the fraction of
    (seed, target) pairs whose target (TARGETS x human D) was reached by each
    number of episodes; one panel per action and one over all of them."""
    done = [r for r in records if r.get("history") and r.get("human_objective")]

    def hits(runs):
        return [e for r in runs for t in TARGETS
                if (e := episodes_to(r["history"], t * r["human_objective"])) is not None], \
            len(runs) * len(TARGETS)

    _plot_runtimes(done, hits, path, ylabel="fraction of (seed, target) pairs reached",
                   title="Episodes to reach " + ", ".join(f"{t:g}" for t in TARGETS)
                   + " x the human's value of the objective")


def _plot_runtimes(done: list[dict], hits, path: Path, *, ylabel: str, title: str) -> None:
    """The runtime distributions of ``done`` per agent, a panel per action and
    one over all of them; ``hits(runs)`` gives the episodes at which the
    runs' trials succeeded and the number of trials."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    actions, agents = labels_of(done, "action"), labels_of(done, "agent")
    if not actions:
        return
    colours = _colours(agents)
    groups = [(a, [r for r in done if r["action"] == a]) for a in actions]
    if len(actions) > 1:
        groups.append(("all actions", done))
    fig, axes = _panels(len(groups))
    top = max(r["evaluations"] for r in done)
    for ax, (panel, runs) in zip(axes, groups):
        for agent in agents:
            mine = [r for r in runs if r["agent"] == agent]
            if not mine:
                continue
            episodes, trials = hits(mine)
            episodes = sorted(episodes)
            x = [1] + episodes + [max([top, *episodes])]
            y = [0.0] + [(i + 1) / trials for i in range(len(episodes))] + [len(episodes) / trials]
            ax.step(x, y, where="post", color=colours[agent], lw=1.8, label=agent)
        ax.set_xscale("log")
        ax.set_ylim(-0.02, 1.02)
        ax.set_title(panel)
        ax.set_xlabel("episodes")
        ax.set_ylabel(ylabel)
        ax.grid(True, which="both", alpha=0.25)
        ax.legend(fontsize=8, loc="upper left")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_profiles(aggregate: dict, path: Path) -> None:
    """rliable's performance profiles: the fraction of runs above each normalized score."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    profiles = aggregate.get("profiles")
    if not profiles:
        return
    tau = np.array(profiles["tau"])
    agents = [a for a in profiles if a != "tau"]
    colours = _colours(agents)
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for agent in agents:
        p = profiles[agent]
        ax.plot(tau, p["fraction"], color=colours[agent], lw=1.8, label=agent)
        ax.fill_between(tau, p["low"], p["high"], color=colours[agent], alpha=0.15, lw=0)
    ax.axvline(1.0, color="k", ls="--", lw=1.0)
    ax.set_xlabel("human-normalized score tau (0: random search, 1: human repetition)")
    ax.set_ylabel("fraction of runs with score > tau")
    ax.set_title(f"Performance profiles over {', '.join(aggregate['actions'])}")
    ax.set_ylim(-0.02, 1.02)
    ax.grid(True, alpha=0.25)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _objective_label(runs) -> str:
    """What the runs optimized, in the objective registry's words (one
    objective), else "objective"."""
    names = {r.get("objective", "paper") for r in runs}
    if len(names) == 1 and names <= set(REGISTRY):
        return REGISTRY[next(iter(names))].label
    return "objective"
