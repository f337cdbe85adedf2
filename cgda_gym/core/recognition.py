"""Recognition: which generalized action does a trajectory look like? (Sec. III-B)

A query is compared with every action's generalization by the discrepancy D;
the smallest D names the action. :class:`ConfusionTable` lays out many such
comparisons like the paper's Table II (rows: test trajectories, columns:
generalizations), and :func:`leave_one_out` runs the paper's protocol on a set
of demonstrations per action.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import UserError
from .dtw import discrepancy
from .generalization import Generalization, generalize
from .trajectory import FeatureTrajectory

__all__ = ["recognize", "confusion_table", "leave_one_out", "ConfusionTable", "FeatureScaler"]


class FeatureScaler:
    """Standardizes each feature to zero mean and unit variance.

    Beyond the paper, which compares raw values (so that a feature measured in
    large units outweighs the rest). Fit it on training demonstrations only.

    Attributes:
        mean_: (n,) per-feature mean, learned by :meth:`fit`.
        scale_: (n,) per-feature standard deviation (1 where a feature is
            constant), learned by :meth:`fit`.
    """

    def fit(self, demos: Sequence[FeatureTrajectory]) -> FeatureScaler:
        demos = list(demos)
        if not demos:
            raise UserError("FeatureScaler.fit needs at least one trajectory")
        values = np.concatenate([d.values for d in demos])
        self.names_ = demos[0].names
        self.mean_ = values.mean(axis=0)
        std = values.std(axis=0)
        self.scale_ = np.where(std > 0, std, 1.0)
        return self

    def transform(self, traj: FeatureTrajectory) -> FeatureTrajectory:
        if not hasattr(self, "mean_"):
            raise RuntimeError("FeatureScaler.transform before fit")
        if traj.names != self.names_:
            raise UserError(f"{traj.source or 'trajectory'} has features {traj.names}, "
                            f"the scaler was fitted on {self.names_}")
        return FeatureTrajectory(traj.times, (traj.values - self.mean_) / self.scale_,
                                 traj.names, source=traj.source)


def recognize(query, references: Mapping[str, Generalization], *,
              features: Sequence[str] | None = None, window: int | None = None):
    """Classify ``query`` as the action whose generalization is nearest.

    Args:
        query: a :class:`FeatureTrajectory` (or an array with the references'
            features in order).
        references: action name -> :class:`Generalization`.
        features: compare only these features (by name), for example
            ``["x", "y", "z"]`` as in the paper's Table III.
        window: optional Sakoe-Chiba radius for the DTW.

    Returns:
        ``(label, scores)``: the recognized action, and D for every action.
    """
    if not isinstance(references, Mapping):
        raise UserError("recognize: references must be a mapping of action names to generalizations, "
                        f"got a {type(references).__name__}")
    if not references:
        raise UserError("recognize needs at least one reference generalization")
    if isinstance(query, (str, bytes, os.PathLike)):
        raise UserError(f"recognize: the query {query!r} is a path, not a trajectory: read it with "
                        "FeatureTrajectory.load")
    if features is not None and isinstance(query, FeatureTrajectory):
        query = query.select(features)
    scores = {}
    for name, ref in references.items():
        if features is not None:
            ref = ref.select(features)
        scores[name] = discrepancy(query, ref, window=window)
    label = min(scores, key=scores.get)
    return label, scores


@dataclass
class ConfusionTable:
    """Discrepancies of test trajectories (rows) against generalizations
    (columns), in the layout of the paper's Table II.

    Attributes:
        rows: a name for each test trajectory.
        labels: the true action of each row (``None`` where unknown: such rows
            are left out of the accuracy).
        columns: the generalizations' action names.
        scores: (rows, columns) array of D.
    """

    rows: list[str]
    labels: list[str | None]
    columns: list[str]
    scores: np.ndarray
    title: str = ""
    notes: list[str] = field(default_factory=list)

    @property
    def predicted(self) -> list[str]:
        return [self.columns[i] for i in np.argmin(self.scores, axis=1)]

    @property
    def correct(self) -> np.ndarray:
        """Per labelled row, whether the smallest D names its action."""
        return np.array([p == t for p, t in zip(self.predicted, self.labels) if t is not None],
                        dtype=bool)

    @property
    def accuracy(self) -> float:
        """The fraction of labelled rows recognized correctly (NaN if none is labelled)."""
        return float(self.correct.mean()) if self.correct.size else float("nan")

    @property
    def margins(self) -> np.ndarray:
        """Per row: the second-smallest D over the smallest (> 1 means a
        clear decision; needs two or more columns)."""
        ordered = np.sort(self.scores, axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            return ordered[:, 1] / ordered[:, 0]

    def format(self, precision: int = 4) -> str:
        """The table as text: one row per test trajectory, the smallest D of
        each row marked ``*``, a wrong decision marked ``(wrong)``."""
        head = ["test \\ generalization"] + self.columns + ["margin"]
        body = []
        for r, (name, label, guess) in enumerate(zip(self.rows, self.labels, self.predicted)):
            best = int(np.argmin(self.scores[r]))
            cells = [f"{s:.{precision}g}{'*' if c == best else ' '}"
                     for c, s in enumerate(self.scores[r])]
            margin = f"{self.margins[r]:.3g}" if len(self.columns) > 1 else "-"
            flag = " (wrong)" if label is not None and label != guess else ""
            body.append([name] + cells + [margin + flag])
        widths = [max(len(line[c]) for line in [head] + body) for c in range(len(head))]
        fmt = lambda line: "  ".join(s.ljust(w) if c == 0 else s.rjust(w)
                                     for c, (s, w) in enumerate(zip(line, widths)))
        out = [self.title] if self.title else []
        out += [fmt(head), "  ".join("-" * w for w in widths)] + [fmt(b) for b in body]
        if self.correct.size:
            out.append(f"accuracy: {int(self.correct.sum())}/{self.correct.size} = {self.accuracy:.0%}")
        out += self.notes
        return "\n".join(out)

    def __str__(self) -> str:
        return self.format()


def confusion_table(tests: Sequence[tuple[str | None, FeatureTrajectory]],
                    references: Mapping[str, Generalization], *,
                    features: Sequence[str] | None = None, window: int | None = None,
                    title: str = "") -> ConfusionTable:
    """Score every ``(true action or None, trajectory)`` in ``tests`` against
    every reference; rows are named after the trajectories' sources."""
    columns = list(references)
    rows, labels, scores = [], [], []
    for label, query in tests:
        _, s = recognize(query, references, features=features, window=window)
        rows.append(_row_name(label, query))
        labels.append(label)
        scores.append([s[c] for c in columns])
    return ConfusionTable(rows, labels, columns, np.array(scores), title)


def leave_one_out(demos: Mapping[str, Sequence[FeatureTrajectory]], *,
                  features: Sequence[str] | None = None, scale: bool = False,
                  interval: float | Mapping[str, float] = 1.0,
                  n_intervals: int | Mapping[str, int] | None = None,
                  kernel: str = "linear", window: int | None = None,
                  title: str = "", anchor_ends: bool = False) -> ConfusionTable:
    """Leave-one-out recognition: each demonstration in turn is the query; its
    own action is generalized from the others, every other action from all
    of its demonstrations.

    Args:
        demos: action name -> its demonstrations (at least 2 each).
        features: compare only these features.
        scale: standardize every feature with a :class:`FeatureScaler` fitted
            on that round's training demonstrations (never on the query).
        interval, n_intervals: as in :func:`generalize`, for all actions or
            per action (a mapping).
        anchor_ends: as in :func:`generalize`.
    """
    for action, trajs in demos.items():
        if len(trajs) < 2:
            raise UserError(f"leave_one_out needs at least 2 demonstrations of {action!r}, "
                            f"got {len(trajs)}")
    if features is not None:
        demos = {a: [d.select(features) for d in trajs] for a, trajs in demos.items()}
    per_action = lambda option, action: option.get(action) if isinstance(option, Mapping) else option
    rows, labels, scores = [], [], []
    for action, trajs in demos.items():
        for k, query in enumerate(trajs):
            training = {a: [d for i, d in enumerate(ds) if not (a == action and i == k)]
                        for a, ds in demos.items()}
            if scale:
                scaler = FeatureScaler().fit([d for ds in training.values() for d in ds])
                training = {a: [scaler.transform(d) for d in ds] for a, ds in training.items()}
                query = scaler.transform(query)
            refs = {a: generalize(ds, **_intervals(per_action(interval, a), per_action(n_intervals, a)),
                                  kernel=kernel, anchor_ends=anchor_ends)
                    for a, ds in training.items()}
            _, s = recognize(query, refs, window=window)
            rows.append(_row_name(action, trajs[k], k))
            labels.append(action)
            scores.append([s[a] for a in demos])
    return ConfusionTable(rows, labels, list(demos), np.array(scores), title)


def _intervals(interval, n_intervals) -> dict:
    """generalize's K: ``n_intervals`` if given, else ``interval`` (default 1 s)."""
    return {"interval": interval or 1.0} if n_intervals is None else {"n_intervals": n_intervals}


def _row_name(label: str | None, traj, k: int | None = None) -> str:
    source = getattr(traj, "source", None)
    name = Path(source).name if source else f"#{(k or 0) + 1}"
    return f"{label}: {name}" if label is not None else name
