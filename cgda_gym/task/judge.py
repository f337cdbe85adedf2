"""What an episode is judged by, in one place (dm_control's ``Task`` beside
its ``Physics``): the reference at the episode's frames, the yardstick, the
bounds, the objective an agent optimizes, and the score a person reads.

A :class:`Judge` is made for an action's reference (and held-out human
repetition, if any) in some features, at the normalized times of an
episode's camera frames. ``CGDA-v0``, ``cgda execute``'s report, ``cgda
score`` and the benchmark report all use one, so a fix to the score is made
once.

The score (:meth:`Judge.score`) gives, beside the paper's D:

* ``D[f]``: per feature, the paper's D on that feature;
* ``time error``: the mean over frames of the distance between executed and
  reference at the same time (no warping), in the path features, each in
  units of its spread (:func:`~cgda_gym.core.paths.feature_scales`): an
  execution that runs ahead and waits is late or early at every frame in
  between, which DTW forgives and this does not;
* ``path error``: the discrete Fréchet distance in the same units (the shape
  of the path, whatever the timing);
* ``time error[f]``: per feature, the mean over frames of the gap between
  the displacements from the first frame (:func:`aligned_error`), in the
  feature's own unit: the human's, never below the feature's floor. A turn
  that comes late shows on the angle alone, and a start offset of the
  person's repetition neither excuses nor inflates it (cgda-gym 0.10);
* ``gap[f]``: per feature, the largest such gap over frames
  (:func:`peak_gaps`), in the same unit: a brief excursion that every mean
  forgives (0.10);
* ``stray``: for an action that keeps the object in place (``in_place``)
  with x, y and z among the features (ROTATE; PAINT observes colour only),
  the centroid's largest distance from where it started, metres.

Each measure has its ratio to the yardstick's (the held-out human
repetition scored the same way; without one, the demonstrations' spread,
for D only; per feature, the human's D floored at :data:`UNIT_FLOOR` of the
feature's sensor floor, and the stray likewise: never below 5 mm), and the execution is *at human level* when every
ratio is at most 1: :attr:`Score.above_human` names those that are not.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from ..core.dtw import discrepancy
from ..core.feature_space import FEATURE_BOUNDS, FEATURE_FLOORS
from ..core.generalization import Generalization
from ..core.paths import SPATIAL, feature_scales, path_error
from ..core.trajectory import FeatureTrajectory
from ..errors import UserError
from .measures import aligned_error, peak_gap, peak_gaps, resample, spatial_columns, stray, time_error
from .objectives import EXECUTION_OBJECTIVE, OBJECTIVES, get_objective

__all__ = ["Judge", "Score", "Yardstick", "OBJECTIVES", "EXECUTION_OBJECTIVE", "UNIT_FLOOR",
           "resample", "time_error", "stray", "aligned_error", "peak_gap", "peak_gaps", "verdict_of"]

#: The smallest unit a feature's yardstick takes, as a fraction of its
#: sensor-error floor (:data:`~cgda_gym.core.feature_space.FEATURE_FLOORS`:
#: 1 cm for the centroid, 2 degrees for the angle and hue): a feature the
#: human held almost still does not outweigh the motion itself. At a tenth
#: of the floor, CMA-ES kept MOVE's block still for 4 s (z then weighed
#: millimetres the camera barely resolves) and moved it in the last second;
#: at a half it moves it on time (``benchmarks/results/objectives-0.5.md``).
UNIT_FLOOR = 0.5


@dataclass(frozen=True)
class Yardstick:
    """What the yardstick scores on every measure.

    Attributes:
        source: ``"held-out repetition"`` or ``"demonstrations' spread"``
            (then only the D measures are known).
        discrepancy: its paper's D.
        per_feature: its D per feature, (n,).
        aligned: its time-aligned error per feature, (n,) (the spread's:
            twice its D, the aligned error of a D on the diagonal).
        time_error, path_error, stray: its measures (None when not known).
        gaps: its largest gap of displacements per feature, (n,)
            (:func:`peak_gaps`; None when not known).
    """

    source: str
    discrepancy: float
    per_feature: np.ndarray
    aligned: np.ndarray
    time_error: float | None = None
    path_error: float | None = None
    stray: float | None = None
    gaps: np.ndarray | None = None


def verdict_of(ratios: Mapping[str, float] | None) -> str:
    """The verdict of a score's ratios to the yardstick's (None: it has no
    yardstick): what a stored score prints, recomputed from its numbers
    rather than read from its text."""
    if ratios is None:
        return "no yardstick: the action has no held-out repetition and no recorded spread"
    above = [name for name, ratio in ratios.items() if ratio > 1.0]
    if not above:
        if not ratios:
            return "at human level on every measure"
        name = max(ratios, key=ratios.get)
        return f"at human level on every measure (worst: {name} at {ratios[name]:.2f}x the human's)"
    return "not at human level: " + ", ".join(f"{name} {ratios[name]:.2f}x" for name in above) + " the human's"


@dataclass(frozen=True)
class Score:
    """An execution's score (see the module docstring). ``ratios`` maps each
    measure (``D``, ``D[f]`` per feature, ``time error``, ``path error``,
    ``stray``, ``time error[f]`` and ``gap[f]`` per feature) to the
    execution's value over the yardstick's, for those the yardstick has.
    ``time_errors`` and ``gaps`` are per feature, in the feature's units."""

    discrepancy: float
    per_feature: dict[str, float]
    time_error: float
    path_error: float
    path_features: tuple[str, ...]
    stray: float | None
    yardstick: Yardstick | None
    ratios: dict[str, float] = field(default_factory=dict)
    time_errors: dict[str, float] = field(default_factory=dict)
    gaps: dict[str, float] = field(default_factory=dict)

    @property
    def above_human(self) -> list[str]:
        """The measures at which the execution does worse than the yardstick."""
        return [name for name, ratio in self.ratios.items() if ratio > 1.0]

    @property
    def at_human_level(self) -> bool | None:
        """Every measure at or below the yardstick's (None without one)."""
        return None if self.yardstick is None else not self.above_human

    def worst_of(self, kind: str) -> tuple[str, float] | None:
        """The feature whose ratio of ``kind`` (``"D"``, ``"time error"``,
        ``"gap"``: the per-feature measures ``KIND[f]``) is the largest, and
        the ratio (None when the yardstick has none)."""
        prefix = f"{kind}["
        per_feature = {name[len(prefix):-1]: ratio for name, ratio in self.ratios.items()
                       if name.startswith(prefix)}
        if not per_feature:
            return None
        name = max(per_feature, key=per_feature.get)
        return name, per_feature[name]

    @property
    def worst(self) -> tuple[str, float] | None:
        """The measure with the largest ratio, and the ratio."""
        if not self.ratios:
            return None
        name = max(self.ratios, key=self.ratios.get)
        return name, self.ratios[name]

    def verdict(self) -> str:
        """One line: at human level, or which measures are above the human's
        and by how much (:func:`verdict_of` its ratios)."""
        return verdict_of(None if self.yardstick is None else self.ratios)

    def to_dict(self) -> dict:
        """A JSON-ready dictionary (the keys of ``result.json`` and ``cgda score --json``)."""
        y = self.yardstick
        human = None if y is None else {
            "source": y.source, "discrepancy": y.discrepancy,
            "per_feature": dict(zip(self.per_feature, map(float, y.per_feature))),
            "time_error": y.time_error, "path_error": y.path_error, "stray": y.stray,
            "time_error_per_feature": dict(zip(self.per_feature, map(float, y.aligned))),
            "gap_per_feature": None if y.gaps is None else dict(zip(self.per_feature, map(float, y.gaps)))}
        return {"discrepancy": self.discrepancy, "discrepancy_per_feature": dict(self.per_feature),
                "time_error": self.time_error, "path_error": self.path_error,
                "time_error_per_feature": dict(self.time_errors), "gap_per_feature": dict(self.gaps),
                "path_features": list(self.path_features), "stray_m": self.stray, "human": human,
                "ratios": dict(self.ratios), "above_human": self.above_human,
                "at_human_level": self.at_human_level, "verdict": self.verdict()}


class Judge:
    """The judge of one action's episodes at given frame times.

    Args:
        reference: the action's generalization (it must have ``features``).
        features: the features observed and compared.
        tau: the normalized times (0 to 1) of an episode's frames.
        human: the held-out human repetition, or None (then the yardstick is
            the demonstrations' spread the reference records, if any).
        path_features: the features of the time and path errors (default:
            ``features``).
        in_place: the action keeps the object where it is (its stray is
            measured when x, y and z are among the features).
        objective: one of :data:`OBJECTIVES`.
        bounds: per feature (low, high); default
            :data:`~cgda_gym.core.feature_space.FEATURE_BOUNDS`. The
            reference samples are clipped into them, as the environment clips
            what it observes.

    Attributes:
        reference_samples: (frames, n) the reference at ``tau``.
        human_samples: (frames, n) the human repetition at ``tau``, or None.
        yardstick: a :class:`Yardstick`, or None.
        units: per feature, the yardstick's D (at least :data:`UNIT_FLOOR` of
            the feature's floor): the units of the human objectives.
        aligned_units: per feature, the yardstick's time-aligned error, floored
            at the feature's floor: the unit of ``time error[f]``.
        gap_units: per feature, the yardstick's largest gap of displacements,
            floored alike: the unit of ``gap[f]`` (None without a held-out
            repetition).
        scales: per path feature, the reference's spread (the units of the
            time and path errors).
    """

    def __init__(self, reference: Generalization, features: Sequence[str], tau, *,
                 human: FeatureTrajectory | None = None, path_features: Sequence[str] | None = None,
                 in_place: bool = False, objective: str = "paper", bounds=None):
        self._objective = get_objective(objective)
        self.features = tuple(features)
        self.objective = objective
        self.reference = reference.select(list(self.features))
        self.tau = np.asarray(tau, dtype=np.float64)
        self.path_features = tuple(path_features or self.features)
        missing = sorted(set(self.path_features) - set(self.features))
        if missing:
            raise UserError(f"path features {missing} are not among the features {list(self.features)}")
        self._path = [self.features.index(f) for f in self.path_features]
        self.in_place = bool(in_place)
        if bounds is None:
            bounds = (np.array([FEATURE_BOUNDS[f][0] for f in self.features]),
                      np.array([FEATURE_BOUNDS[f][1] for f in self.features]))
        self.bounds = tuple(np.asarray(b, dtype=np.float64) for b in bounds)
        self.reference_samples = np.clip(self.reference.g(self.tau), *self.bounds)
        self.scales = feature_scales(self.reference, self.path_features)
        self.human = human
        self.human_samples = None if human is None else \
            np.clip(resample(human, self.tau, self.features), *self.bounds)
        self.yardstick = self._yardstick()
        floors = UNIT_FLOOR * np.array([FEATURE_FLOORS[f] for f in self.features])
        self.gap_units = None
        if self.yardstick is not None:
            self.units = np.maximum(self.yardstick.per_feature, floors)
            self.aligned_units = np.maximum(self.yardstick.aligned, 2.0 * floors)
            if self.yardstick.gaps is not None:
                self.gap_units = np.maximum(self.yardstick.gaps, 2.0 * floors)
        else:
            self.units = self.aligned_units = None
            if self._objective.needs_yardstick:
                raise UserError(f"the objective {objective!r} needs a yardstick: a held-out human "
                                "repetition, or a reference that records its demonstrations' spread")
        floor = UNIT_FLOOR * FEATURE_FLOORS[SPATIAL[0]]
        #: The score's unit of stray: the human's, never below half the centroid's floor (None: no stray).
        self.stray_unit = None
        if self.yardstick is not None and self.yardstick.stray is not None:
            self.stray_unit = max(self.yardstick.stray, floor)
        #: The human-level objective's unit of the centroid's peak gap (:func:`peak_gap`),
        #: metres: the human's, never below half the centroid's floor (None: x, y, z not observed).
        self.spatial = spatial_columns(self.features)
        self.peak_unit = None
        if self.spatial is not None and self.human_samples is not None:
            self.peak_unit = max(peak_gap(self.human_samples, self.reference_samples, self.features), floor)
        elif self.spatial is not None and self.yardstick is not None:   # the spread's
            self.peak_unit = max(2.0 * float(np.linalg.norm(self.yardstick.per_feature[self.spatial])), floor)

    @classmethod
    def for_action(cls, spec, features: Sequence[str], tau, objective: str = "paper", bounds=None) -> Judge:
        """The judge of an :class:`~cgda_gym.task.spec.ActionSpec` in ``features``."""
        path = [f for f in (spec.path_features or features) if f in features] or list(features)
        return cls(spec.generalization, features, tau, human=spec.human, path_features=path,
                   in_place=spec.in_place, objective=objective, bounds=bounds)

    def at(self, tau) -> Judge:
        """The same judge at other frame times (an execution cut short)."""
        return Judge(self.reference, self.features, tau, human=self.human,
                     path_features=self.path_features, in_place=self.in_place,
                     objective=self.objective, bounds=self.bounds)

    # ------------------------------------------------------------ the yardstick
    def _yardstick(self) -> Yardstick | None:
        if self.human_samples is not None:
            h, ref = self.human_samples, self.reference_samples
            d, per_feature = discrepancy(h, ref, per_feature=True)
            return Yardstick("held-out repetition", float(d), per_feature, aligned_error(h, ref),
                             time_error(h[:, self._path], ref[:, self._path], self.scales),
                             path_error(h[:, self._path], ref[:, self._path], scales=self.scales),
                             stray(h, self.features) if self.in_place else None, peak_gaps(h, ref))
        spread = self.reference.demo_discrepancies
        if spread is None or not len(spread) or not np.median(spread.sum(axis=1)) > 0:
            return None   # none recorded, or a zero spread (identical demonstrations): no yardstick
        per_feature = np.median(spread, axis=0)
        return Yardstick("demonstrations' spread", float(np.median(spread.sum(axis=1))), per_feature,
                         2.0 * per_feature)

    # ------------------------------------------------------------ the objective
    def objective_value(self, observed: np.ndarray, d: float, per_feature: np.ndarray) -> float:
        """The objective of ``observed`` (the first k frames of an episode)
        against the reference's first k samples, given their paper's D ``d``
        and its ``per_feature`` terms (:mod:`~cgda_gym.task.objectives`)."""
        reference = self.reference_samples[:len(observed)]
        return self._objective.value(self, observed, reference, d, per_feature)

    def objective_bound(self, per_feature_bound: np.ndarray) -> float:
        """An objective no episode reaches, from per-feature bounds of D (the
        features' ranges): every local cost is at most the range, every gap
        of displacements at most twice it."""
        return self._objective.bound(self, np.asarray(per_feature_bound, dtype=np.float64))

    def human_objective(self) -> float | None:
        """The yardstick's value of the objective (its target; None when not known)."""
        if self.human_samples is not None:
            d, per_feature = discrepancy(self.human_samples, self.reference_samples, per_feature=True)
            return self.objective_value(self.human_samples, d, per_feature)
        if self.yardstick is not None and self.objective == "paper":
            return self.yardstick.discrepancy  # the demonstrations' spread, a D
        return None

    # ------------------------------------------------------------ the score
    def score(self, executed: FeatureTrajectory | np.ndarray) -> Score:
        """Every measure of an execution (a trajectory in :attr:`features`,
        or its values at this judge's frames) and its ratio to the yardstick's."""
        if isinstance(executed, FeatureTrajectory):
            if tuple(executed.names) != self.features:
                executed = executed.select(list(self.features))
            if len(executed.tau) != len(self.tau) or not np.allclose(executed.tau, self.tau):
                return self.at(executed.tau).score(executed.values)
            executed = executed.values
        values = np.asarray(executed, dtype=np.float64)
        if values.shape != self.reference_samples.shape:
            raise UserError(f"the execution has shape {values.shape}; this judge's frames and "
                            f"features are {self.reference_samples.shape}")
        d, per_feature = discrepancy(values, self.reference_samples, per_feature=True)
        measures, ratios = self.measures(values, self.reference_samples, d, per_feature)
        return Score(float(d), dict(zip(self.features, map(float, per_feature))),
                     measures["time error"], measures["path error"], self.path_features,
                     measures["stray"], self.yardstick, ratios,
                     dict(zip(self.features, map(float, measures["time errors"]))),
                     dict(zip(self.features, map(float, measures["gaps"]))))

    def measures(self, values: np.ndarray, ref: np.ndarray, d: float,
                  per_feature: np.ndarray) -> tuple[dict, dict]:
        """The score's measures of ``values`` against ``ref`` (of equal
        shape; an episode's first frames and the reference's), and their
        ratios to the yardstick's."""
        cols = self._path
        measures = {"time error": time_error(values[:, cols], ref[:, cols], self.scales),
                    "path error": path_error(values[:, cols], ref[:, cols], scales=self.scales),
                    "stray": stray(values, self.features) if self.in_place else None,
                    "time errors": aligned_error(values, ref), "gaps": peak_gaps(values, ref)}
        y = self.yardstick
        ratios = {}
        if y is not None:
            ratios["D"] = float(d) / max(y.discrepancy, 1e-12)
            for f, value, unit in zip(self.features, per_feature, self.units):
                ratios[f"D[{f}]"] = float(value) / unit
            # the stray in the objective's unit: the human's, never below half the sensor floor
            for name, human in self._human_measures():
                if measures[name] is not None:
                    ratios[name] = measures[name] / max(human, 1e-12)
            for kind, key, units in (("time error", "time errors", self.aligned_units),
                                     ("gap", "gaps", self.gap_units)):
                if units is not None:
                    for f, value, unit in zip(self.features, measures[key], units):
                        ratios[f"{kind}[{f}]"] = float(value) / unit
        return measures, ratios

    def _human_measures(self) -> list[tuple[str, float]]:
        """(name, the yardstick's value) of the time error, path error and
        stray, those it knows (the stray in the objective's unit)."""
        y = self.yardstick
        return [(name, human) for name, human in (("time error", y.time_error),
                                                  ("path error", y.path_error),
                                                  ("stray", self.stray_unit))
                if human is not None]

    def ratio_bounds(self, bound: np.ndarray) -> list[float]:
        """Ratios of the score no episode exceeds, given per-feature bounds of
        D (every local cost is at most the feature's range)."""
        y = self.yardstick
        scaled = np.linalg.norm(bound[self._path] / self.scales)
        largest = {"time error": scaled, "path error": scaled,
                   "stray": None if self.spatial is None else np.linalg.norm(bound[self.spatial])}
        ratios = [float(bound.sum()) / max(y.discrepancy, 1e-12), *(bound / self.units)]
        ratios += [largest[name] / max(human, 1e-12) for name, human in self._human_measures()
                   if largest[name] is not None]
        ratios += list(2.0 * bound / self.aligned_units)   # every gap of displacements is at most twice the range
        if self.gap_units is not None:
            ratios += list(2.0 * bound / self.gap_units)
        return ratios
