"""Open-set recognition: whether an action accepts a query at all, and the
label "none" beyond every taught action's acceptance (see
:mod:`cgda_gym.core.online` for why on displacements, per feature and with a
floor). :class:`~cgda_gym.core.online.StreamingRecognizer` applies it frame by
frame; :func:`recognize_open` to a whole query.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from ..errors import UserError
from ..validation import check_float
from .dtw import discrepancy
from .generalization import Generalization, generalize
from .trajectory import FeatureTrajectory, check_demonstrations

__all__ = ["Thresholds", "acceptance_thresholds", "moved_discrepancy", "open_set_label", "recognize_open",
           "checked_thresholds", "accepting", "NONE", "ACCEPT", "FLOOR", "RESOLUTION"]

#: The label of a query no action accepts.
NONE = "none"
#: The acceptance thresholds, in units of the largest leave-one-out D of each feature.
ACCEPT = 4.0
#: ... and at least this many standard deviations of the feature's displacements over every
#: action's demonstrations,
FLOOR = 0.1
#: ... and at least this share of the feature's largest magnitude (for a feature none moves).
RESOLUTION = 1e-3


class Thresholds(dict):
    """Acceptance thresholds: action name -> one threshold per feature (an
    array), with the features' ``names`` (:func:`acceptance_thresholds` makes
    them), so that they are never applied to other features."""

    def __init__(self, values: Mapping, names: Sequence[str]):
        super().__init__(values)
        self.names = tuple(names)


def checked_thresholds(thresholds, actions, names) -> dict:
    """``thresholds`` for ``actions`` over the features ``names``, checked."""
    if not isinstance(thresholds, Mapping):
        raise TypeError(f"thresholds must map each action to its thresholds, got a "
                        f"{type(thresholds).__name__}")
    own = getattr(thresholds, "names", None)
    if own is not None and tuple(own) != tuple(names):
        raise UserError(f"the thresholds are of the features {list(own)}, the references' are "
                        f"{list(names)}: make them from demonstrations of the same features")
    missing = [a for a in actions if a not in thresholds]
    if missing:
        raise UserError(f"no acceptance thresholds for {', '.join(map(repr, missing))}")
    out = {}
    for action in actions:
        value = np.array(thresholds[action], dtype=np.float64).reshape(-1)
        if value.shape != (len(names),) or not np.isfinite(value).all() or (value < 0).any():
            raise UserError(f"the thresholds of {action!r} must be {len(names)} finite numbers >= 0, "
                            f"one per feature ({', '.join(names)}), got {value.tolist()}")
        out[action] = value
    return out


def moved_discrepancy(query: FeatureTrajectory, reference: Generalization) -> np.ndarray:
    """Per feature, the D of the query's displacement from its first frame
    against the reference's from its start (the reference sampled at the
    query's own times): what the acceptance thresholds bound."""
    y = reference.g(query.tau)
    return discrepancy(query.values - query.values[0], y - y[0], per_feature=True)[1]


def acceptance_thresholds(demos: Mapping[str, Sequence[FeatureTrajectory]], *,
                          accept: float = ACCEPT, floor: float = FLOOR,
                          **generalize_options) -> Thresholds:
    """Each action's acceptance thresholds, one per feature: ``accept`` times
    the largest leave-one-out :func:`moved_discrepancy` of the feature over its
    demonstrations (each against the generalization of the others, made with
    ``generalize_options``, each of which may be a mapping action -> value,
    as the lab's intervals are), and at least ``floor`` times the standard
    deviation of the feature's displacements over every demonstration given
    (of every action), and at least :data:`RESOLUTION` of the feature's
    largest magnitude (for a feature no demonstration moves). Needs 2 or
    more demonstrations an action, all of the same features. Returns
    :class:`Thresholds` (they know their features' names)."""
    accept = check_float(accept, "accept", above=0.0)
    floor = check_float(floor, "floor", 0.0)
    if not isinstance(demos, Mapping) or not demos:
        raise UserError("acceptance_thresholds needs a mapping of each action to its demonstrations")
    demos = {a: check_demonstrations(trajs, f"the acceptance thresholds of {a!r} (leave-one-out)", 2)
             for a, trajs in demos.items()}
    names = next(iter(demos.values()))[0].names
    for action, trajs in demos.items():
        if trajs[0].names != names:
            raise UserError(f"the demonstrations of {action!r} have features {list(trajs[0].names)}, "
                            f"the first action's {list(names)}")
    moves = np.concatenate([t.values - t.values[0] for trajs in demos.values() for t in trajs])
    level = np.max([np.abs(t.values).max(axis=0) for trajs in demos.values() for t in trajs], axis=0)
    # a feature no demonstration moves has no spread: a part in RESOLUTION of its size stands in
    least = np.maximum(floor * moves.std(axis=0), RESOLUTION * level)
    out = {}
    for action, trajs in demos.items():
        missing = [k for k, v in generalize_options.items() if isinstance(v, Mapping) and action not in v]
        if missing:
            raise UserError(f"{missing[0]} is given per action, but not for {action!r}")
        options = {k: v[action] if isinstance(v, Mapping) else v for k, v in generalize_options.items()}
        loo = [moved_discrepancy(t, generalize(trajs[:k] + trajs[k + 1:], **options))
               for k, t in enumerate(trajs)]
        out[action] = np.maximum(accept * np.max(loo, axis=0), least)
    return Thresholds(out, names)


def open_set_label(scores: Mapping[str, float], moved: Mapping[str, np.ndarray] | None = None,
                   thresholds: Mapping[str, np.ndarray] | None = None) -> str:
    """The best-scoring action among those that accept the query (every
    feature's displacement D, ``moved``, within its threshold; every action,
    without thresholds); :data:`NONE` when none does."""
    accepted = accepting(scores, moved, thresholds)
    return min(accepted, key=scores.get) if accepted else NONE


def accepting(actions, moved, thresholds) -> list:
    """The ``actions`` whose every feature's displacement D (``moved``) is
    within its threshold (all of them, without thresholds)."""
    return [a for a in actions if thresholds is None or bool(np.all(moved[a] <= thresholds[a]))]


def recognize_open(query: FeatureTrajectory, references: Mapping[str, Generalization],
                   thresholds: Mapping[str, np.ndarray] | None) -> tuple[str, dict]:
    """The paper's recognition of a whole query (D against each
    generalization at the query's own times), open-set with ``thresholds``
    (per action, one per feature, on :func:`moved_discrepancy`; None:
    closed-set): ``(label, scores)``."""
    if not references:
        raise UserError("recognize_open needs at least one reference")
    if thresholds is not None:
        thresholds = checked_thresholds(thresholds, references, next(iter(references.values())).names)
    scores = {a: float(discrepancy(query, ref)) for a, ref in references.items()}
    moved = None if thresholds is None else {a: moved_discrepancy(query, ref)
                                             for a, ref in references.items()}
    return open_set_label(scores, moved, thresholds), scores
