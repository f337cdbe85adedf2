"""What ``cgda execute`` and ``cgda score`` print of a run's result: the
budget it stopped short of, where its search started, its measures beside the
human's, and what to try when it is not at human level. Everything is
formatted here from the result's numbers; no stored text is parsed."""

from __future__ import annotations


def budget_note(result: dict) -> str:
    """`` of 40 (the next batch of 14 would exceed it)`` when the budget stopped
    the run short of it (``budget_stop``, :class:`agents.loop.BudgetStop`'s
    numbers; a result of 0.13 or before, without them: `` of 40``), else
    nothing."""
    from agents.loop import BudgetStop

    numbers = result.get("budget_stop")
    if not numbers:
        budget, evaluations = result.get("budget"), result.get("evaluations")
        short = "max_evaluations" in (result.get("stop") or {}) and isinstance(budget, int) \
            and isinstance(evaluations, int) and evaluations < budget
        return f" of {budget}" if short else ""
    budget = BudgetStop(**numbers)
    if budget.spent:
        return ""
    return f" of {budget.max_evals} (the next batch of {budget.next_batch} would exceed it)"


def start_note(result: dict) -> str:
    """`` from the replay (2 more episodes chose the start)``: where the search began."""
    start = result.get("start") or {}
    if not start or start.get("source") is None:
        return ""
    chose = start.get("episodes") or 0
    where = {"replay": "the replayed demonstration", "home": "the home pose"}.get(start["source"], start["source"])
    return f" from {where}" + (f" ({chose} more episodes chose it)" if chose else "")


def cost_label(result: dict) -> str:
    """What the objective adds when the run gives an ``obstacle_cost`` (``--env obstacle_cost=C``)."""
    cost = result.get("config", {}).get("env", {}).get("obstacle_cost")
    return f" + {cost:g} x the share of frames touching an obstacle" if cost else ""


def measures(score: dict) -> str:
    """One line of a score's measures, each beside the human's where known."""
    ratios = score["ratios"]

    def beside(name, text):
        return text + (f" ({ratios[name]:.2f}x the human's)" if name in ratios else "")

    parts = [beside("time error", f"time error {score['time_error']:.3g}"),
             beside("path error", f"path error {score['path_error']:.3g}")]
    if score.get("stray_m") is not None:
        parts.append(beside("stray", f"strays {100 * score['stray_m']:.2g} cm"))
    line = "; ".join(parts) + f" (in {', '.join(score['path_features'])})"
    feature = ", ".join(f"{f} {ratios[f'D[{f}]']:.2f}x" for f in score["discrepancy_per_feature"]
                        if f"D[{f}]" in ratios)
    return line + (f"; D per feature over the human's: {feature}" if feature else "")


def advice(result: dict, where=None) -> str:
    """What to try when a run is not at human level, from what the run measured:
    where it started, whether the reference leaves the arm's reach, its agent."""
    budget = result.get("budget")
    agent = result.get("agent")
    config = result.get("config") or {}
    start = result.get("start") or {}
    options = config.get("agent_options") or {}
    tips = []
    if start.get("reach"):
        tips.append(f"first, demonstrations the arm can follow ({start['reach']})")
    if agent == "replay":
        tips.append("a search from the replay: --agent cmaes or --agent ga (they start from it)")
    elif start.get("init") == "home":
        tips.append("--init best (the default): the search starts from the demonstration replayed "
                    "through the arm's kinematics when it scores better than home")
    if budget and agent != "replay":
        tips.append(f"a larger budget: cgda execute --resume {where} --max-evals {2 * budget} goes on "
                    "where this run stopped" if where is not None else f"--max-evals {2 * budget}")
    elif agent != "replay":
        tips.append("a larger --max-evals than the agent's own stop")
    other = {"ga": "cmaes", "cmaes": "ga"}.get(agent, "cmaes")
    tips.append(f"--agent {other}")
    if agent in ("ga", "cmaes"):
        example = "ga waypoint_share=0, the default" if agent == "ga" and options.get("waypoint_share") \
            else _ADVICE_EXAMPLES[agent]
        tips.append(f"the agent's options (--agent-option KEY=VALUE, e.g. {example}; cgda execute "
                    "--help-agents lists them)")
    return ". To try: " + "; ".join(tips)


#: an option worth trying per agent, for the advice of a run not at human level
_ADVICE_EXAMPLES = {
    "cmaes": "cmaes sigma0=0.3",
    "ga": ("ga waypoint_share=0.5: a waypoint's joints moved together, which a straight line "
           "such as LIFT's needs and which leaves WAX's circle late and ROTATE's turn off its place"),
}
