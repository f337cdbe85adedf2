"""The paper's recognition experiment (Sec. IV-A, Tables II and III) on
scripted demonstrations of the built-in actions."""

from __future__ import annotations

from ..core.feature_space import SPATIAL_FRAMES, to_camera_frame
from ..core.generalization import generalize
from ..core.recognition import ConfusionTable, FeatureScaler, confusion_table
from ..task.actions import BUILTIN
from ..task.demos import record_demos
from ..validation import check_choice
from ..world.scene import Scene

__all__ = ["paper_recognition"]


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
    if spatial == "camera-mm":
        camera = Scene().camera_pose("kinect")
        demos = {a: [to_camera_frame(t, *camera) for t in d] for a, d in demos.items()}
    tables = []
    for features, name in ((None, "Table II (all features)"), (["x", "y", "z"], "Table III (x, y, z)")):
        chosen = {a: [t.select(features) for t in d] if features else d for a, d in demos.items()}
        if scale:
            scaler = FeatureScaler().fit([t for d in chosen.values() for t in d[:-1]])
            chosen = {a: [scaler.transform(t) for t in d] for a, d in chosen.items()}
        refs = {a: generalize(d[:-1], anchor_ends=anchor_ends) for a, d in chosen.items()}
        tests = [(a, d[-1]) for a, d in chosen.items()]
        title = f"{name}, {'standardized' if scale else 'raw'} features, {spatial}, seed {seed}"
        tables.append(confusion_table(tests, refs, title=title))
    return tuple(tables)
