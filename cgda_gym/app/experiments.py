"""The paper's recognition experiments (Sec. IV-A) on scripted demonstrations
of the built-in actions: Tables II and III (the object's features) and, with
the demonstrator's arm, Table IV (the arm's points)."""

from __future__ import annotations

from ..core.feature_space import SPATIAL_FRAMES, to_camera_frame
from ..core.generalization import generalize
from ..core.recognition import ConfusionTable, FeatureScaler, confusion_table
from ..task.actions import BUILTIN
from ..task.demos import record_arm_demos, record_demos
from ..validation import check_choice
from ..world.scene import ARM_POINTS, Scene

__all__ = ["paper_recognition", "arm_recognition"]

#: The arm recording's x, y, z column names, point by point.
_ARM_TRIPLES = tuple(tuple(f"{point}_{axis}" for axis in "xyz") for point in ARM_POINTS)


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
    check_choice(spatial, "spatial", SPATIAL_FRAMES)
    demos = {spec.name: record_demos(spec, n, seed, **kwargs) for spec in BUILTIN}
    demos = _in_frame(demos, spatial, (("x", "y", "z"),))
    return tuple(_table({a: [t.select(features) for t in d] if features else d
                         for a, d in demos.items()},
                        f"{name}, {_setting(scale, spatial, seed)}", scale, anchor_ends)
                 for features, name in ((None, "Table II (all features)"),
                                        (["x", "y", "z"], "Table III (x, y, z)")))


def arm_recognition(seed: int, n: int = 7, scale: bool = False, spatial: str = "world-m",
                    anchor_ends: bool = False, **kwargs) -> tuple[ConfusionTable, ConfusionTable]:
    """The paper's Table IV beside Table II, on demonstrations performed with
    the arm (:func:`~cgda_gym.task.demos.record_arm_demos`): the same
    repetitions recognized from the object's features (Table II) and from the
    arm's shoulder, elbow, wrist and hand-tip paths (Table IV), each as
    :func:`paper_recognition` recognizes (the first ``n - 1`` generalized,
    the last the query). ``spatial`` applies to every point's x, y, z."""
    check_choice(spatial, "spatial", SPATIAL_FRAMES)
    recorded = {spec.name: record_arm_demos(spec, n, seed, **kwargs) for spec in BUILTIN}
    setting = _setting(scale, spatial, seed)
    objects = _in_frame({a: [o for o, _ in d] for a, d in recorded.items()}, spatial, (("x", "y", "z"),))
    arms = _in_frame({a: [arm for _, arm in d] for a, d in recorded.items()}, spatial, _ARM_TRIPLES)
    return (_table(objects, f"Table II (all features, the arm's demonstrations), {setting}", scale,
                   anchor_ends),
            _table(arms, f"Table IV (the arm: shoulder, elbow, wrist, hand), {setting}", scale,
                   anchor_ends))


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
