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
from pathlib import Path

from ..writes import write_whole
from .report_plots import plot_convergence, plot_ecdf, plot_human_level_ecdf, plot_profiles
from .report_statistics import (BOOTSTRAP_REPS, IMPROVEMENT_REPS, MEASURES, TARGETS, aggregates, collect,
                                normalized_scores, table)

__all__ = ["write_report", "collect", "table", "aggregates", "normalized_scores", "markdown",
           "REPORT_FORMAT_VERSION"]

REPORT_FORMAT_VERSION = 1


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
    write_whole(path, lambda file: file.write_text(text, encoding="utf-8"), "bench summary")
