"""The paper's recognition experiments (Sec. IV-A) on scripted demonstrations
of the built-in actions: Tables II and III (the object's features) and, with
the demonstrator's arm, Table IV (the arm's points)."""

from __future__ import annotations

import numpy as np

from ..core.feature_space import SPATIAL_FRAMES, to_camera_frame
from ..core.generalization import generalize
from ..core.recognition import ConfusionTable, FeatureScaler, confusion_table
from ..core.selection import select_for_actions
from ..core.trajectory import FeatureTrajectory
from ..errors import UserError
from ..task.actions import BUILTIN
from ..task.demos import ARM_FEATURES, record_arm_demos, record_demos
from ..validation import check_choice
from ..world.scene import Scene

__all__ = ["paper_recognition", "arm_recognition", "recognition_tables"]

#: The arm recording's x, y, z column names, point by point.
_ARM_TRIPLES = tuple(ARM_FEATURES[i:i + 3] for i in range(0, len(ARM_FEATURES), 3))


def paper_recognition(seed: int, n: int = 7, scale: bool = False, spatial: str = "world-m",
                      anchor_ends: bool = False, **kwargs) -> tuple[ConfusionTable, ConfusionTable]:
    """``n`` repetitions per built-in action, the first ``n - 1`` generalized,
    the last the test query. With ``scale``, every feature is standardized with
    statistics of the training repetitions (beyond the paper); ``spatial`` is
    one of :data:`~cgda_gym.core.feature_space.SPATIAL_FRAMES` (``camera-mm``:
    x, y, z as the paper's sensor gave them); ``anchor_ends`` as in
    :func:`~cgda_gym.generalize`. Returns the Table II (all
    features) and Table III (x, y, z) :class:`~cgda_gym.ConfusionTable`;
    ``kwargs`` go to the camera (:class:`~cgda_gym.task.demos.Demonstrator`)."""
    return recognition_tables(seed, n, spatial, scales=(scale,), anchor_ends=anchor_ends, **kwargs)[0]


def arm_recognition(seed: int, n: int = 7, scale: bool = False, spatial: str = "world-m",
                    anchor_ends: bool = False, **kwargs) -> tuple[ConfusionTable, ConfusionTable]:
    """The paper's Table IV beside Table II, on demonstrations performed with
    the arm (:func:`~cgda_gym.task.demos.record_arm_demos`): the same
    repetitions recognized from the object's features (Table II) and from the
    arm's shoulder, elbow, wrist and hand-tip paths (Table IV), each as
    :func:`paper_recognition` recognizes (the first ``n - 1`` generalized,
    the last the query). ``spatial`` applies to every point's x, y, z."""
    return recognition_tables(seed, n, spatial, arm=True, scales=(scale,), anchor_ends=anchor_ends,
                              **kwargs)[0]


def recognition_tables(seed: int, n: int = 7, spatial: str = "world-m", *, arm: bool = False,
                       scales=(False, True), anchor_ends: bool = False, selection: dict | None = None,
                       **kwargs) -> list[tuple[ConfusionTable, ...]]:
    """The two tables of :func:`paper_recognition` (or, with ``arm``, of
    :func:`arm_recognition`) for each of ``scales``, from one recording of the
    demonstrations. With ``selection`` (the ``alpha`` and ``normalization`` of
    :func:`~cgda_gym.core.selection.select_for_actions`), a third table: the
    features kept for every action (with ``arm``, of the object's and the
    arm's together, the paper's question of which matter) and each action's
    kept training repetitions; the queries are not selected on."""
    check_choice(spatial, "spatial", SPATIAL_FRAMES)
    if arm:
        recorded = {spec.name: record_arm_demos(spec, n, seed, **kwargs) for spec in BUILTIN}
        sets = ((_in_frame({a: [o for o, _ in d] for a, d in recorded.items()}, spatial, (("x", "y", "z"),)),
                 "Table II (all features, the arm's demonstrations)"),
                (_in_frame({a: [t for _, t in d] for a, d in recorded.items()}, spatial, _ARM_TRIPLES),
                 "Table IV (the arm: shoulder, elbow, wrist, hand)"))
    else:
        demos = _in_frame({spec.name: record_demos(spec, n, seed, **kwargs) for spec in BUILTIN},
                          spatial, (("x", "y", "z"),))
        sets = ((demos, "Table II (all features)"),
                ({a: [t.select(["x", "y", "z"]) for t in d] for a, d in demos.items()},
                 "Table III (x, y, z)"))
    if selection is not None:
        both = ({a: [_beside(o, t) for o, t in d] for a, d in _joined(sets)} if arm else sets[0][0])
        sets = (*sets, _selected(both, "Table II+IV (the object's and the arm's features)" if arm
                                 else "Table II (the object's features)", selection))
    return [tuple(_table(chosen, f"{name}, {_setting(scale, spatial, seed)}", scale, anchor_ends)
                  for chosen, name in sets) for scale in scales]


def _joined(sets) -> list:
    """(action, [(object, arm) recording of each repetition]) from the Table II and IV sets."""
    (objects, _), (arms, _) = sets
    return [(a, list(zip(objects[a], arms[a]))) for a in objects]


def _beside(obj: FeatureTrajectory, arm: FeatureTrajectory) -> FeatureTrajectory:
    """One repetition's object features and arm points as one trajectory."""
    if obj.times.shape != arm.times.shape or not np.array_equal(obj.times, arm.times):
        raise UserError(f"{obj.source} and {arm.source}: the object's and the arm's recordings "
                        "are not at the same times")
    return FeatureTrajectory(obj.times, np.hstack([obj.values, arm.values]), [*obj.names, *arm.names],
                             source=obj.source)


def _selected(demos: dict, title: str, settings: dict) -> tuple[dict, str]:
    """The training repetitions (all but each action's last) that the lab's
    selection keeps, with the features it keeps for every action, and the
    query with those features; the title says what was kept and dropped."""
    training = {a: d[:-1] for a, d in demos.items()}
    chosen = select_for_actions(training, **settings)
    kept = chosen.apply(training)
    dropped = [s for c in chosen.selections.values() for s, k in zip(c.sources, c.demo_kept) if not k]
    out = {a: [*kept[a], d[-1].select(chosen.features)] for a, d in demos.items()}
    return out, (f"{title}, those cgda select keeps ({', '.join(chosen.features)}; repetitions "
                 f"dropped: {', '.join(dropped) or 'none'})")


def _setting(scale: bool, spatial: str, seed: int) -> str:
    return f"{'standardized' if scale else 'raw'} features, {spatial}, seed {seed}"


def _in_frame(demos: dict, spatial: str, triples) -> dict:
    """The demonstrations with each (x, y, z) triple of columns in ``spatial``'s frame."""
    if spatial != "camera-mm":
        return demos
    camera = Scene().camera_pose("kinect")
    return {a: [to_camera_frame(t, *camera, triples=triples) for t in d] for a, d in demos.items()}


def _table(demos: dict, title: str, scale: bool, anchor_ends: bool) -> ConfusionTable:
    """Each action's first repetitions generalized, its last recognized."""
    if scale:
        scaler = FeatureScaler().fit([t for d in demos.values() for t in d[:-1]])
        demos = {a: [scaler.transform(t) for t in d] for a, d in demos.items()}
    refs = {a: generalize(d[:-1], anchor_ends=anchor_ends) for a, d in demos.items()}
    return confusion_table([(a, d[-1]) for a, d in demos.items()], refs, title=title)
