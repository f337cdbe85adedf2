"""The report of a ``cgda bench``: ``summary.json``, ``summary.md`` and plots.

Per action and agent, over the seeds that finished: the final D and the path
error when the results have one (median and interquartile range), the ratio
to the held-out human repetition, the episodes to reach human level (the
first history entry at or below the human repetition's value of the objective
the run optimized, its ``human_objective``: D itself for ``objective=paper``;
median over the seeds that got there, and the fraction that did), wall time
and episodes per second. D and the ratio are always the paper's D.

Across actions (with ``rliable``, when it is installed and the bench has
random search): the human-normalized score (D_random - D) / (D_random -
D_human), 0 at random search and 1 at human level, where D_random is random
search's D at the same action and seed (the median over its seeds when that
seed is missing); its interquartile mean with stratified bootstrap 95 %
confidence intervals, seeded (``BOOTSTRAP_SEED``); performance profiles (the
fraction of runs above each score); and the probability that one agent's
score beats another's (the Mann-Whitney statistic averaged over actions).

Plots: ``convergence.png`` (the best objective against episodes, median and
interquartile band over seeds, one panel per action, the human's value
dashed), ``ecdf.png`` (COCO/BBOB style: the fraction of (seed, target) pairs
reached against episodes, targets ``TARGETS`` times the human's value) and
``profiles.png``.
"""

from __future__ import annotations

import json
import math
import warnings
from pathlib import Path

import numpy as np

from .naming import command_line
from .results import RESULT_FILE, ResultError, RunResult

__all__ = ["write_report", "collect", "table", "aggregates", "REPORT_FORMAT_VERSION"]

REPORT_FORMAT_VERSION = 1
#: targets of the ECDF, as multiples of the human repetition's D
TARGETS = (10.0, 3.0, 1.0, 0.5)
RANDOM_AGENT = "random"
BOOTSTRAP_REPS = 2000
#: bootstrap replications of each pair's probability of improvement (a slower statistic)
IMPROVEMENT_REPS = 500
BOOTSTRAP_SEED = 0
CONFIDENCE = 0.95
#: thresholds of the performance profiles: from 0 to this (or the best score, if higher)
PROFILE_TAU_MAX = 1.5
PROFILE_POINTS = 61
#: points of the convergence curves' common episode grid
GRID_POINTS = 200


# -- the data -----------------------------------------------------------------------------------

def collect(jobs, outcomes: dict) -> list[dict]:
    """One record per job: labels, status, error, and its result.json's numbers."""
    records = []
    for job in jobs:
        outcome = outcomes.get(job.name) or _outcome_from_files(job)
        record = {"job": job.name, "action": job.action, "agent": job.agent, "seed": job.seed,
                  "folder": str(job.folder), "status": outcome["status"]}
        if "error" in outcome:
            record["error"] = outcome["error"]
        result_file = job.folder / RESULT_FILE
        if record["status"] == "done" and result_file.is_file():
            try:
                result = RunResult.read(result_file)
            except ResultError as err:
                record.update(status="failed", error=command_line(err))
                records.append(record)
                continue
            score = result.score
            # the history holds the objective optimized; its target is the human's value of it
            target = result.human_objective
            history = [(int(e), float(d)) for e, d in result.history]
            record.update({
                "best_discrepancy": result.best_discrepancy,
                "human_discrepancy": result.reference_discrepancy, "objective": result.objective,
                "human_objective": target,
                "ratio_to_human": result.ratio_to_reference,
                "path_error": score["path_error"],
                "human_path_error": (score["human"] or {}).get("path_error"),
                "ratios": score["ratios"], "above_human": score["above_human"],
                "at_human_level": score["at_human_level"], "stray_m": score["stray_m"],
                "best_objective": result.best_objective,
                "evaluations": result.evaluations,
                "wall_time_s": result.wall_time_s,
                "history": history,
                "episodes_to_human": _episodes_to(history, target) if target else None,
                # the run's episodes when its best was first at human level on every measure
                # (the agent's evaluations, and those that chose where it started)
                "episodes_to_human_level": None if result.first_at_human_level is None else
                result.first_at_human_level["evaluations"] + (result.start or {}).get("episodes", 0),
                "start": (result.start or {}).get("source"),
            })
        records.append(record)
    return records


def _outcome_from_files(job) -> dict:
    if (job.folder / RESULT_FILE).is_file():
        return {"status": "done"}
    error = job.folder / "error.txt"
    if error.is_file():
        return {"status": "failed", "error": error.read_text().split("\n", 1)[0]}
    return {"status": "not run"}


def _episodes_to(history, target: float) -> int | None:
    """The episodes spent when the best D first reached ``target`` (None: never)."""
    return next((e for e, d in history if d <= target), None)


def _median_iqr(values) -> dict | None:
    values = [float(v) for v in values if v is not None and math.isfinite(float(v))]
    if not values:
        return None
    q25, q50, q75 = np.percentile(values, [25, 50, 75])
    return {"median": float(q50), "q25": float(q25), "q75": float(q75), "n": len(values)}


def _labels(records, key) -> list[str]:
    return list(dict.fromkeys(r[key] for r in records))


def table(records: list[dict]) -> list[dict]:
    """The per action and agent rows of the report."""
    rows = []
    for action in _labels(records, "action"):
        for agent in _labels(records, "agent"):
            runs = [r for r in records if r["action"] == action and r["agent"] == agent]
            done = [r for r in runs if r["status"] == "done" and "best_discrepancy" in r]
            row = {"action": action, "agent": agent, "seeds": len(runs), "finished": len(done)}
            if done:
                reached = [r["episodes_to_human"] for r in done if r["episodes_to_human"] is not None]
                leveled = [r["episodes_to_human_level"] for r in done
                           if r.get("episodes_to_human_level") is not None]
                row.update({
                    "best_discrepancy": _median_iqr(r["best_discrepancy"] for r in done),
                    "path_error": _median_iqr(r["path_error"] for r in done),
                    "human_path_error": _median_iqr(r.get("human_path_error") for r in done),
                    "objective": "/".join(sorted({r.get("objective", "paper") for r in done})),
                    "objective_ratio_to_human": _median_iqr(
                        r["best_objective"] / r["human_objective"] for r in done
                        if r.get("best_objective") is not None and r.get("human_objective")),
                    "ratio_to_human": _median_iqr(r["ratio_to_human"] for r in done),
                    "human_discrepancy": _median_iqr(r["human_discrepancy"] for r in done),
                    "episodes_to_human": _median_iqr(reached),
                    "reached_human": f"{len(reached)}/{len(done)}",
                    "reached_human_fraction": len(reached) / len(done),
                    "episodes_to_human_level": _median_iqr(leveled),
                    "reached_human_level": f"{len(leveled)}/{len(done)}",
                    "wall_time_s": _median_iqr(r["wall_time_s"] for r in done),
                    "episodes_per_s": _median_iqr(r["evaluations"] / r["wall_time_s"]
                                                  for r in done if r["wall_time_s"] > 0),
                    **_measures(done),
                })
            rows.append(row)
    return rows


#: The score's measures in the report's order (Judge's ratios; "worst D[f]"
#: is the largest per-feature ratio of each run).
MEASURES = ("D", "worst D[f]", "time error", "path error", "stray", "worst time error[f]", "worst gap[f]")


def _measures(done: list[dict]) -> dict:
    """Per measure, the median ratio to the human's over the finished runs;
    the runs at human level on every measure; each measure above the human's
    in some run, with in how many (``"stray (5 of 5)"``); and the median
    stray in metres."""
    scored = [r for r in done if r.get("ratios") is not None]
    if not scored:
        return {}
    ratios = {}
    for measure in MEASURES:
        if measure.startswith("worst "):   # the largest of the per-feature ratios KIND[f]
            kind = measure[len("worst "):-len("[f]")] + "["
            values = [max((v for k, v in r["ratios"].items() if k.startswith(kind)), default=None)
                      for r in scored]
        else:
            values = [r["ratios"].get(measure) for r in scored]
        ratios[measure] = _median_iqr(values)
    worst = {}
    for r in scored:
        per_feature = {k: v for k, v in r["ratios"].items() if k.startswith("D[")}
        if per_feature:
            name = max(per_feature, key=per_feature.get)
            worst[name] = worst.get(name, 0) + 1
    at = sum(bool(r.get("at_human_level")) for r in scored)
    return {"measure_ratios": ratios, "worst_feature": max(worst, key=worst.get) if worst else None,
            "at_human_level": f"{at}/{len(scored)}",
            "above_human": _above_human(scored),
            "stray_m": _median_iqr(r.get("stray_m") for r in scored)}


def _above_human(scored: list[dict]) -> list[str]:
    counts = {}
    for r in scored:
        for name, ratio in r["ratios"].items():
            if ratio is not None and ratio > 1.0:
                counts[name] = counts.get(name, 0) + 1
    return [f"{name} ({n} of {len(scored)})" for name, n in sorted(counts.items(), key=lambda kv: -kv[1])]


def normalized_scores(records: list[dict]) -> tuple[dict, list[str], list[str]]:
    """agent -> (seeds x actions) human-normalized scores, the actions used and
    notes on what was left out. Only actions where random search's D is above
    the human's count; an agent's seeds are those finished on all of them."""
    done = [r for r in records if r["status"] == "done" and "best_discrepancy" in r]
    notes, actions = [], []
    random_d = {}
    for action in _labels(records, "action"):
        runs = [r for r in done if r["action"] == action]
        rand = {r["seed"]: r["best_discrepancy"] for r in runs if r["agent"] == RANDOM_AGENT}
        humans = [r["human_discrepancy"] for r in runs if r["human_discrepancy"]]
        if not rand or not humans:
            notes.append(f"{action}: left out of the aggregates (no finished {RANDOM_AGENT} run"
                         f"{'' if humans else ' or no human repetition'})")
            continue
        human = float(np.median(humans))
        if np.median(list(rand.values())) <= human:
            notes.append(f"{action}: left out (random search already reaches the human's D)")
            continue
        actions.append(action)
        random_d[action] = (rand, float(np.median(list(rand.values()))), human)
    scores = {}
    for agent in _labels(records, "agent"):
        per_seed = {}
        for r in done:
            if r["agent"] == agent and r["action"] in random_d:
                rand, rand_median, human = random_d[r["action"]]
                d_random = rand.get(r["seed"], rand_median)
                per_seed.setdefault(r["seed"], {})[r["action"]] = \
                    (d_random - r["best_discrepancy"]) / (d_random - human)
        seeds = sorted(s for s, by_action in per_seed.items() if len(by_action) == len(actions))
        if actions and seeds:
            scores[agent] = np.array([[per_seed[s][a] for a in actions] for s in seeds])
        if actions and len(seeds) < len(per_seed):
            notes.append(f"{agent}: {len(per_seed) - len(seeds)} seed(s) without a finished run on "
                         "every action are left out of the aggregates")
    return scores, actions, notes


def aggregates(records: list[dict], *, reps: int = BOOTSTRAP_REPS,
               improvement_reps: int = IMPROVEMENT_REPS) -> dict:
    """rliable's aggregates of the human-normalized scores (see the module's docstring)."""
    scores, actions, notes = normalized_scores(records)
    out = {"actions": actions, "notes": notes, "confidence": CONFIDENCE, "bootstrap_reps": reps,
           "bootstrap_seed": BOOTSTRAP_SEED}
    if not scores:
        out["notes"] = notes + ["no normalized scores: the aggregates need random search on the "
                                "same actions and a human repetition"]
        return out
    try:
        from rliable import library as rly
        from rliable import metrics
    except ImportError:
        out["notes"] = notes + ["rliable is not installed (pip install 'cgda-gym[bench]'): no aggregates"]
        return out

    def interval(score_dict, func, n):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", FutureWarning)  # arch's random_state deprecation
            return rly.get_interval_estimates(score_dict, func, reps=n, confidence_interval_size=CONFIDENCE,
                                              random_state=np.random.RandomState(BOOTSTRAP_SEED))

    point, ci = interval(scores, lambda s: np.array([metrics.aggregate_iqm(s), metrics.aggregate_mean(s)]),
                         reps)
    out["iqm"] = {a: {"value": float(point[a][0]), "low": float(ci[a][0][0]), "high": float(ci[a][1][0]),
                      "runs": int(scores[a].shape[0])} for a in scores}
    out["mean"] = {a: {"value": float(point[a][1]), "low": float(ci[a][0][1]), "high": float(ci[a][1][1])}
                   for a in scores}
    taus = np.linspace(0.0, max(PROFILE_TAU_MAX, max(float(s.max()) for s in scores.values())),
                       PROFILE_POINTS)
    point, ci = interval(scores, lambda s: np.array([np.mean(s > tau) for tau in taus]), reps)
    out["profiles"] = {"tau": taus.tolist(),
                       **{a: {"fraction": point[a].tolist(), "low": ci[a][0].tolist(),
                              "high": ci[a][1].tolist()} for a in scores}}
    names = list(scores)
    pairs = {f"{x},{y}": (scores[x], scores[y]) for i, x in enumerate(names) for y in names[i + 1:]}
    improvement = {}
    if pairs:
        point, ci = interval(pairs, metrics.probability_of_improvement, improvement_reps)
        for key in pairs:
            x, y = key.split(",")
            low, high = np.ravel(ci[key])
            improvement[key] = {"x": x, "y": y, "value": float(np.ravel(point[key])[0]),
                                "low": float(low), "high": float(high)}
    out["probability_of_improvement"] = improvement
    return out


# -- the plots ----------------------------------------------------------------------------------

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
    actions, agents = _labels(done, "action"), _labels(done, "agent")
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
        ax.set_ylabel("best objective so far" if any(r.get("objective", "paper") != "paper" for r in runs)
                      else "best D so far")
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
                if (e := _episodes_to(r["history"], t * r["human_objective"])) is not None], \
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

    actions, agents = _labels(done, "action"), _labels(done, "agent")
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


# -- the files ----------------------------------------------------------------------------------

def _fmt(stat, digits=4) -> str:
    if not stat:
        return "-"
    return f"{stat['median']:.{digits}g} [{stat['q25']:.{digits}g}, {stat['q75']:.{digits}g}]"


def _median(stat, digits=3) -> str:
    return f"{stat['median']:.{digits}g}" if stat else "-"


def markdown(summary: dict) -> str:
    """summary.md's text."""
    lines = ["# Benchmark summary", ""]
    if summary.get("description"):
        lines += [summary["description"], ""]
    counts = summary["counts"]
    lines += [f"{counts['jobs']} jobs: {counts['done']} finished, {counts['failed']} failed, "
              f"{counts['other']} not run or interrupted. Medians over seeds, [interquartile range].", ""]
    has_path = any(r.get("path_error") for r in summary["table"])
    objectives = {r["objective"] for r in summary["table"] if r.get("objective")}
    has_objective = bool(objectives - {"paper"})
    one = len(objectives) == 1
    head = ["action", "agent", "final D", "ratio to human"] + \
        (["path error", "human's"] if has_path else []) + \
        ([f"{next(iter(objectives)) if one else 'objective'}, ratio to human's"] if has_objective else []) + \
        ["episodes to human (reached)", "episodes to human level (reached)", "wall s", "episodes/s"]
    lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for row in summary["table"]:
        if not row["finished"]:
            cells = [row["action"], row["agent"], f"no finished run of {row['seeds']}"] + \
                ["-"] * (len(head) - 3)
        else:
            cells = [row["action"], row["agent"], _fmt(row["best_discrepancy"]),
                     _fmt(row["ratio_to_human"], 3)] + \
                    ([_fmt(row["path_error"], 3), _median(row["human_path_error"])] if has_path else []) + \
                    ([("" if one else f"{row['objective']}: ") + _fmt(row["objective_ratio_to_human"], 3)]
                     if has_objective else []) + \
                    [f"{_fmt(row['episodes_to_human'])} ({row['reached_human']})",
                     f"{_fmt(row['episodes_to_human_level'])} ({row['reached_human_level']})",
                     _fmt(row["wall_time_s"], 3), _fmt(row["episodes_per_s"], 3)]
        lines.append("| " + " | ".join(cells) + " |")
    scored = [row for row in summary["table"] if row.get("measure_ratios")]
    if scored:
        lines += ["", "## The score, measure by measure", "",
                  "Each measure over the held-out human repetition's (<= 1: at or below the human's), "
                  "median [IQR] over seeds; \"at human level\" counts the runs at or below the human's "
                  "on every measure.", ""]
        head = ["action", "agent"] + list(MEASURES) + ["strays (cm)", "at human level", "above the human's"]
        lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for row in scored:
            ratios = row["measure_ratios"]
            worst = _fmt(ratios["worst D[f]"], 3) + (f" ({row['worst_feature']})" if row["worst_feature"] else "")
            stray = row["stray_m"]
            cells = [row["action"], row["agent"], _fmt(ratios["D"], 3), worst] + \
                [_fmt(ratios[m], 3) for m in MEASURES[2:]] + \
                [f"{100 * stray['median']:.2g}" if stray else "-", row["at_human_level"],
                 ", ".join(row["above_human"]) or "none"]
            lines.append("| " + " | ".join(cells) + " |")
    agg = summary["aggregate"]
    if agg.get("iqm"):
        lines += ["", f"## Human-normalized score across {', '.join(agg['actions'])}", "",
                  "(D_random - D) / (D_random - D_human): 0 at random search, 1 at human level. "
                  f"Interquartile mean and mean with {agg['confidence']:.0%} stratified bootstrap "
                  f"confidence intervals ({agg['bootstrap_reps']} replications, seed {agg['bootstrap_seed']}).",
                  "", "| agent | runs | IQM | mean |", "|---|---|---|---|"]
        for agent, iqm in agg["iqm"].items():
            mean = agg["mean"][agent]
            lines.append(f"| {agent} | {iqm['runs']} | {iqm['value']:.3f} [{iqm['low']:.3f}, {iqm['high']:.3f}] "
                         f"| {mean['value']:.3f} [{mean['low']:.3f}, {mean['high']:.3f}] |")
        if agg.get("probability_of_improvement"):
            lines += ["", "Probability that X's score beats Y's (averaged over actions, with CI):", "",
                      "| X | Y | P(X > Y) |", "|---|---|---|"]
            for p in agg["probability_of_improvement"].values():
                lines.append(f"| {p['x']} | {p['y']} | {p['value']:.2f} [{p['low']:.2f}, {p['high']:.2f}] |")
    if agg.get("notes"):
        lines += ["", "Notes:", ""] + [f"- {n}" for n in agg["notes"]]
    failed = [j for j in summary["jobs"] if j["status"] == "failed"]
    if failed:
        lines += ["", "## Failed jobs", ""] + [f"- `{j['job']}`: {j.get('error', '')}" for j in failed]
    lines += ["", "Plots: " + ", ".join(f"`{p}`" for p in summary["plots"]), ""]
    return "\n".join(lines)


def write_report(root: Path, jobs, outcomes: dict, *, description: str = "",
                 reps: int = BOOTSTRAP_REPS, improvement_reps: int = IMPROVEMENT_REPS) -> dict:
    """Write ``summary.json``, ``summary.md`` and the plots into ``root``; returns the summary."""
    root = Path(root)
    records = collect(jobs, outcomes)
    rows = table(records)
    agg = aggregates(records, reps=reps, improvement_reps=improvement_reps)
    plots = []
    for name, draw in (("convergence.png", lambda p: plot_convergence(records, p)),
                       ("ecdf.png", lambda p: plot_ecdf(records, p)),
                       ("ecdf-human-level.png", lambda p: plot_human_level_ecdf(records, p)),
                       ("profiles.png", lambda p: plot_profiles(agg, p))):
        (root / name).unlink(missing_ok=True)  # never a stale plot of an earlier report
        draw(root / name)
        if (root / name).is_file():
            plots.append(name)
    statuses = [r["status"] for r in records]
    summary = {
        "format_version": REPORT_FORMAT_VERSION, "description": description,
        "counts": {"jobs": len(records), "done": statuses.count("done"),
                   "failed": statuses.count("failed"),
                   "other": len(records) - statuses.count("done") - statuses.count("failed")},
        "table": rows, "aggregate": agg, "plots": plots, "targets": list(TARGETS),
        "jobs": [{k: v for k, v in r.items() if k != "history"} for r in records],
    }
    _write(root / "summary.json", json.dumps(summary, indent=2) + "\n")
    _write(root / "summary.md", markdown(summary))
    return summary


def _write(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text)
    tmp.replace(path)
