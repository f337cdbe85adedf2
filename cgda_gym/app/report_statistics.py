"""The numbers of a ``cgda bench`` report (:mod:`cgda_gym.app.report`): a
record per job from its result.json (:func:`collect`), the rows per action and
agent (:func:`table`: medians and interquartile ranges over seeds, the score
measure by measure) and, across actions, rliable's aggregates of the
human-normalized scores (:func:`aggregates`).
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from .naming import command_line
from .results import RESULT_FILE, ResultError, RunResult

__all__ = ["collect", "table", "normalized_scores", "aggregates", "MEASURES", "TARGETS"]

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
                "episodes_to_human": episodes_to(history, target) if target else None,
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


def episodes_to(history, target: float) -> int | None:
    """The episodes spent when the best D first reached ``target`` (None: never)."""
    return next((e for e, d in history if d <= target), None)


def _median_iqr(values) -> dict | None:
    values = [float(v) for v in values if v is not None and math.isfinite(float(v))]
    if not values:
        return None
    q25, q50, q75 = np.percentile(values, [25, 50, 75])
    return {"median": float(q50), "q25": float(q25), "q75": float(q75), "n": len(values)}


def labels_of(records, key) -> list[str]:
    """The values of ``key`` over ``records``, each once, in their first order."""
    return list(dict.fromkeys(r[key] for r in records))


def table(records: list[dict]) -> list[dict]:
    """The per action and agent rows of the report."""
    rows = []
    for action in labels_of(records, "action"):
        for agent in labels_of(records, "agent"):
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
    for action in labels_of(records, "action"):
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
    for agent in labels_of(records, "agent"):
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
