"""Which features and which demonstrations matter: the lab's Dissimilarity
Mapping Filtering (xgnitive's ``demonstration-feature-selection``; Fernandez-
Fernandez, Victores, Estevez, Balaguer, ICRA 2018).

The paper's first line of future work asks which features are relevant to an
action. A feature whose repetitions disagree is noise to the action (its
effect is the same every time); a demonstration unlike the others is of
another action, or failed. Both are found by the discrepancy D of the paper
(local cost ``|x - y|``, accumulated cost over ``N + M``), one dimension at a
time:

* **Features.** A feature's dissimilarity is the sum of D over every ordered
  pair of demonstrations (``i``, ``j``; ``i = j`` adds 0), on that column
  alone.
* **Demonstrations.** Each demonstration is collapsed to one series, the sum
  of its columns; ``dist[i][j]`` is D between series ``i`` and ``j``, and a
  demonstration's dissimilarity is its column sum of ``dist`` over the whole
  sum.

Each set of dissimilarities gets z-scores (population standard deviation;
all 0 when every value is the same), and whatever has a z-score above
``alpha`` (0.5, the lab's; 0 or more) is dropped. The columns may be normalized first
(:data:`NORMALIZATIONS`, the lab's four), each demonstration on its own or
all together:

* ``none`` (the default): as recorded;
* ``minmax``: each demonstration's column to [0, 1];
* ``standardize``: each demonstration's column to mean 0 and variance 1;
* ``whole``: every demonstration's column divided by the column's maximum
  over all of them.

A column with nothing to divide by (constant in one demonstration for
``minmax`` and ``standardize``; a maximum of 0 for ``whole``) is not divided:
``minmax`` and ``standardize`` make it 0 (it is its own minimum and mean),
``whole`` leaves it as it is. Demonstrations that are all alike (every D
between them 0, as IRON's share of the wall painted: nothing) share the
dissimilarity equally, and nothing is dropped.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import UserError
from ..validation import check_choice, check_float
from .dtw import discrepancy
from .trajectory import FeatureTrajectory, check_demonstrations

__all__ = ["select", "Selection", "select_for_actions", "ActionsSelection", "normalize", "zscores",
           "NORMALIZATIONS", "ALPHA"]

NORMALIZATIONS = ("none", "minmax", "standardize", "whole")
#: The z-score above which a feature or a demonstration is dropped (the lab's).
ALPHA = 0.5


def zscores(values) -> np.ndarray:
    """``(v - mean) / std`` with the population standard deviation; all 0
    when the values are all the same (nothing stands out)."""
    values = np.asarray(values, dtype=np.float64)
    spread = values.std()
    if not spread > 0:
        return np.zeros_like(values)
    return (values - values.mean()) / spread


def normalize(demos: Sequence[FeatureTrajectory], how: str = "none") -> list[FeatureTrajectory]:
    """The demonstrations with their columns normalized (see the module's
    docstring; ``how`` one of :data:`NORMALIZATIONS`)."""
    check_choice(how, "normalization", NORMALIZATIONS)
    demos = list(demos)
    if how == "none":
        return demos
    if how == "whole":
        top = np.max([d.values.max(axis=0) for d in demos], axis=0)
        scale = np.where(top != 0, top, 1.0)
        return [FeatureTrajectory(d.times, d.values / scale, d.names, source=d.source) for d in demos]
    out = []
    for d in demos:   # each demonstration's columns on their own: (v - centre) / spread
        v = d.values
        # a constant column has no spread, though its std can be a rounding error (0.1 thrice: 1.4e-17)
        centre, spread = (v.min(axis=0), np.ptp(v, axis=0)) if how == "minmax" else \
            (v.mean(axis=0), np.where(np.ptp(v, axis=0) > 0, v.std(axis=0), 0.0))
        scaled = np.where(spread > 0, (v - centre) / np.where(spread > 0, spread, 1.0), 0.0)
        out.append(FeatureTrajectory(d.times, scaled, d.names, source=d.source))
    return out


@dataclass(frozen=True)
class Selection:
    """What :func:`select` found.

    Attributes:
        names: the features, in input order.
        feature_dissimilarity, feature_z, feature_kept: per feature.
        sources: the demonstrations' sources, in input order.
        demo_dissimilarity, demo_z, demo_kept: per demonstration.
        alpha, normalization: as asked.
    """

    names: tuple
    feature_dissimilarity: np.ndarray
    feature_z: np.ndarray
    feature_kept: np.ndarray
    sources: tuple
    demo_dissimilarity: np.ndarray
    demo_z: np.ndarray
    demo_kept: np.ndarray
    alpha: float
    normalization: str

    @property
    def features(self) -> tuple[str, ...]:
        """The kept features' names."""
        return tuple(n for n, k in zip(self.names, self.feature_kept) if k)

    @property
    def dropped_features(self) -> tuple[str, ...]:
        return tuple(n for n, k in zip(self.names, self.feature_kept) if not k)

    @property
    def demonstrations(self) -> list[int]:
        """The kept demonstrations' indices."""
        return [i for i, k in enumerate(self.demo_kept) if k]

    def apply(self, demos: Sequence[FeatureTrajectory]) -> list[FeatureTrajectory]:
        """The kept demonstrations of ``demos`` (the ones selected on, as
        recorded), each with the kept features."""
        demos = list(demos)
        if len(demos) != len(self.sources):
            raise UserError(f"the selection is of {len(self.sources)} demonstrations, got {len(demos)}")
        return [demos[i].select(self.features) for i in self.demonstrations]

    def to_dict(self) -> dict:
        """``{"features": [{"name", "dissimilarity", "z", "kept"}],
        "demonstrations": [{"source", "dissimilarity", "z", "kept"}]}``, in
        input order, with ``alpha`` and ``normalization``."""
        return {
            "features": [{"name": n, "dissimilarity": float(d), "z": float(z), "kept": bool(k)}
                         for n, d, z, k in zip(self.names, self.feature_dissimilarity,
                                               self.feature_z, self.feature_kept)],
            "demonstrations": [{"source": s, "dissimilarity": float(d), "z": float(z), "kept": bool(k)}
                               for s, d, z, k in zip(self.sources, self.demo_dissimilarity,
                                                     self.demo_z, self.demo_kept)],
            "alpha": self.alpha, "normalization": self.normalization}


def select(demos: Sequence[FeatureTrajectory], *, alpha: float = ALPHA,
           normalization: str = "none") -> Selection:
    """Dissimilarity Mapping Filtering of ``demos`` (2 or more, the same
    features): see the module's docstring."""
    demos = check_demonstrations(demos, "select (it compares demonstrations with each other)", 2)
    alpha = check_float(alpha, "alpha (a z-score)", 0.0)
    scaled = normalize(demos, normalization)
    n = len(scaled)
    per_feature = np.zeros(len(demos[0].names))
    series = [d.values.sum(axis=1) for d in scaled]
    dist = np.zeros((n, n))
    for i in range(n):
        for j in range(i + 1, n):   # D is symmetric: each unordered pair counts twice
            per_feature += 2.0 * discrepancy(scaled[i].values, scaled[j].values, per_feature=True)[1]
            dist[i, j] = dist[j, i] = discrepancy(series[i], series[j])
    total = dist.sum()
    demo_dis = dist.sum(axis=0) / total if total > 0 else np.full(n, 1.0 / n)
    feature_z, demo_z = zscores(per_feature), zscores(demo_dis)
    return Selection(tuple(demos[0].names), per_feature, feature_z, feature_z <= alpha,
                     tuple(d.source or f"#{k + 1}" for k, d in enumerate(demos)), demo_dis, demo_z,
                     demo_z <= alpha, float(alpha), normalization)


@dataclass(frozen=True)
class ActionsSelection:
    """What :func:`select_for_actions` found: each action's :class:`Selection`,
    and the features that every one of them keeps (recognition compares a
    query with every action on one set of features)."""

    selections: dict

    @property
    def features(self) -> tuple[str, ...]:
        """The features every action's selection keeps, in input order."""
        first = next(iter(self.selections.values()))
        return tuple(n for n in first.names
                     if all(n in s.features for s in self.selections.values()))

    def apply(self, demos: Mapping[str, Sequence[FeatureTrajectory]]) -> dict:
        """Each action's kept demonstrations with :attr:`features`."""
        if set(demos) != set(self.selections):
            raise UserError(f"the selection is of the actions {sorted(self.selections)}, got {sorted(demos)}")
        for action, chosen in self.selections.items():
            if len(demos[action]) != len(chosen.sources):
                raise UserError(f"the selection of {action!r} is of {len(chosen.sources)} demonstrations, "
                                f"got {len(demos[action])}")
        return {a: [d.select(self.features) for i, d in enumerate(demos[a]) if self.selections[a].demo_kept[i]]
                for a in self.selections}

    def describe(self) -> str:
        """What was kept and dropped, and why: one line per action, then the features kept."""
        lines = []
        for action, chosen in self.selections.items():
            drops = [f"{n} (z {z:+.2f})" for n, z, k in zip(chosen.names, chosen.feature_z,
                                                           chosen.feature_kept) if not k]
            gone = [f"{s} (z {z:+.2f})" for s, z, k in zip(chosen.sources, chosen.demo_z,
                                                           chosen.demo_kept) if not k]
            lines.append(f"{action}: features dropped {', '.join(drops) or 'none'}; demonstrations "
                         f"dropped {', '.join(gone) or 'none'}")
        first = next(iter(self.selections.values()))
        lines.append(f"kept by every action (alpha {first.alpha:g}, normalization {first.normalization}, "
                     f"a z-score of the dissimilarity above alpha drops): {', '.join(self.features)}")
        return "\n".join(lines)


def select_for_actions(demos: Mapping[str, Sequence[FeatureTrajectory]], *, alpha: float = ALPHA,
                       normalization: str = "none") -> ActionsSelection:
    """:func:`select` on each action's demonstrations (2 or more each, every
    action's with the same features). A feature that one action's
    repetitions disagree on is noise to that action, and a score that sums
    it over the features would compare the actions on it too: recognition
    keeps the features that every action keeps. UserError when none is
    left."""
    if not isinstance(demos, Mapping) or not demos:
        raise UserError("select_for_actions takes a mapping of action names to their demonstrations")
    selections = {}
    names = None
    for action, trajs in demos.items():
        chosen = select(trajs, alpha=alpha, normalization=normalization)
        if names is not None and chosen.names != names:
            raise UserError(f"action {action!r}: its demonstrations have the features {list(chosen.names)}, "
                            f"the first action's {list(names)}: give every action the same features")
        names = chosen.names
        selections[action] = chosen
    found = ActionsSelection(selections)
    if not found.features:
        raise UserError(f"no feature is kept by every action at alpha {float(alpha):g}:\n"
                        f"{found.describe()}\ngive a larger alpha, or choose the features by name")
    return found
