"""What an episode's return is minus (``CGDA-v0``'s ``objective``): one
record per objective, defined once, and read by the environment (which names
it may take), the judge (its value and bound), the run (its label on
convergence.png) and the benchmark report.

An objective's ``value`` is computed from a :class:`~cgda_gym.task.judge.Judge`
(its units and yardstick), the episode's first k frames ``observed``, the
reference's first k samples, and their paper's D ``d`` with its
``per_feature`` terms. Its ``bound`` is a value no episode reaches, from
per-feature bounds of D (the features' ranges: every local cost is at most
the range, every gap of displacements at most twice it).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..core.paths import dependent_discrepancy
from ..errors import UserError
from .measures import aligned_error, peak_gap

__all__ = ["Objective", "REGISTRY", "OBJECTIVES", "EXECUTION_OBJECTIVE", "get_objective"]


@dataclass(frozen=True)
class Objective:
    """One objective.

    Attributes:
        name: its ``objective=`` value.
        label: what a convergence plot's y axis calls it (``best LABEL``).
        needs_yardstick: it is in the human's units, so the action needs a
            held-out repetition or a recorded spread of its demonstrations.
        doc: what it is, in a sentence or a paragraph.
        value: ``(judge, observed, reference, d, per_feature) -> float``.
        bound: ``(judge, per_feature_bound) -> float``.
    """

    name: str
    label: str
    needs_yardstick: bool
    doc: str
    value: Callable
    bound: Callable


def _human_level(judge, observed, reference, d, per_feature) -> float:
    aligned = aligned_error(observed, reference) / judge.aligned_units
    if judge.peak_unit is not None:   # one more term of the mean: a brief excursion
        aligned = np.append(aligned, peak_gap(observed, reference, judge.features) / judge.peak_unit)
    return float(np.mean(np.asarray(per_feature) / judge.units) + np.mean(aligned)
                 + dependent_discrepancy(observed, reference, scales=judge.units) / len(judge.units))


def _human_level_bound(judge, bound) -> float:
    aligned = 2.0 * bound / judge.aligned_units
    if judge.peak_unit is not None:   # twice the centroid's diagonal bounds its peak gap
        aligned = np.append(aligned, 2.0 * np.linalg.norm(bound[judge.spatial]) / judge.peak_unit)
    return float(2.0 * np.mean(bound / judge.units) + np.mean(aligned))


def _excess(judge, observed, reference, d, per_feature) -> float:
    _, ratios = judge.measures(observed, reference, d, per_feature)
    return _human_level(judge, observed, reference, d, per_feature) + \
        sum(max(0.0, ratio - 1.0) for ratio in ratios.values())


def _goal_only(judge, observed, reference, d, per_feature) -> float:
    ends = judge.reference_samples[[0, -1]]
    gaps = np.abs(np.asarray(observed)[[0, -1]] - ends).sum(axis=0)
    return float(np.mean(gaps / judge.units))


_OBJECTIVES = (
    Objective("paper", "D", False,
              "the paper's per-feature D (the environment's default)",
              lambda judge, observed, reference, d, per_feature: float(d),
              lambda judge, bound: float(bound.sum())),
    Objective("dependent", "dependent D", False,
              "one warping path for all features (local cost summed over them, / (N + M))",
              lambda judge, observed, reference, d, per_feature: dependent_discrepancy(observed, reference),
              lambda judge, bound: float(bound.sum())),
    Objective("paper+dependent", "D + dependent D", False,
              "their sum (cgda-gym 0.3's execution default)",
              lambda judge, observed, reference, d, per_feature:
                  float(d) + dependent_discrepancy(observed, reference),
              lambda judge, bound: 2.0 * float(bound.sum())),
    Objective("human-units", "D + dependent D, in human units", True,
              "that sum with every feature in units of the human repetition's D on it (0.4)",
              lambda judge, observed, reference, d, per_feature:
                  float(np.sum(np.asarray(per_feature) / judge.units))
                  + dependent_discrepancy(observed, reference, scales=judge.units),
              lambda judge, bound: 2.0 * float(np.sum(bound / judge.units))),
    Objective("human-level", "human-level objective", True,
              "three terms, each about 1 for the human repetition: the mean over features of D on "
              "the feature in units of the human's D on it; the dependent D (one warping path for "
              "all features, each in those units) over the number of features, which binds the "
              "features to one clock; and the mean over features of the time-aligned error of the "
              "displacement (no warping) in units of the human's, which bounds the warping and "
              "holds a feature that should stay put to how little the person moved it; when x, y "
              "and z are observed, that mean has one more term, the centroid's largest gap from "
              "the reference's displacement (for ROTATE, its stray) in units of the human's: a "
              "mean over frames lets a brief excursion hide (0.5's default; "
              "benchmarks/results/objectives-0.5.md)",
              _human_level, _human_level_bound),
    Objective("human-level+excess", "human-level+excess objective", True,
              "human-level plus, for every measure of the score above the human's, its excess "
              "(ratio - 1): at human level is every ratio at most 1, and a mean lets one measure "
              "far above pay for the others below; what cgda execute optimizes (0.6; "
              "benchmarks/results/execution-0.6.md)",
              _excess,
              lambda judge, bound: _human_level_bound(judge, bound) + sum(judge.ratio_bounds(bound))),
    Objective("goal-only", "goal-only objective", True,
              "the initial and final states alone, as goal-directed actions that encode only them "
              "(the paper's ref. [4]): the mean over features of the gaps |x(0) - r(0)| + "
              "|x(now) - r(end)| in units of the human's D on the feature. What continuous "
              "tracking adds shows by contrast: WAX's goal is its own start, so holding the arm "
              "still meets it",
              _goal_only,
              lambda judge, bound: float(3.0 * np.mean(bound / judge.units))),   # two gaps, each at most the range
)

#: name -> :class:`Objective`, in the order the documentation lists them
REGISTRY = {objective.name: objective for objective in _OBJECTIVES}
#: the names ``objective=`` takes
OBJECTIVES = tuple(REGISTRY)
#: What ``cgda execute`` and ``cgda bench`` optimize unless told otherwise
#: (``--env objective=paper`` for the paper's own D).
EXECUTION_OBJECTIVE = "human-level+excess"


def get_objective(name: str) -> Objective:
    """The objective named ``name``; a ValueError naming the choices otherwise."""
    if not isinstance(name, str) or name not in REGISTRY:
        raise UserError(f"objective must be one of {OBJECTIVES}, got {name!r}")
    return REGISTRY[name]
