"""The features a camera reports about an object: their names, units and bounds.

The vocabulary shared by the sensor (``cgda_gym.world.features``), the action
specs and the environment, kept here so that none of them needs a simulator to
name a feature.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..errors import UnknownName, UserError
from ..validation import check_columns, check_names

__all__ = ["FEATURES", "feature_indices", "UNITS", "FEATURE_BOUNDS", "FEATURE_FLOORS", "SPATIAL_FRAMES", "check_features",
           "check_same_units", "MIXED_UNITS",
           "check_metres", "to_camera_frame"]

FEATURES = ("x", "y", "z", "area", "hue", "saturation", "value", "angle")
UNITS = {"x": "m", "y": "m", "z": "m", "area": "px (640x480)", "hue": "deg",
         "saturation": "1", "value": "1", "angle": "deg"}
#: Finite bounds per feature: observations and the features entering D are
#: clipped into them, so that sum(high - low) bounds every discrepancy.
FEATURE_BOUNDS = {"x": (-3.0, 3.0), "y": (-3.0, 3.0), "z": (-1.0, 4.0), "area": (0.0, 640.0 * 480.0),
                  "hue": (0.0, 360.0), "saturation": (0.0, 1.0), "value": (0.0, 1.0),
                  "angle": (-720.0, 720.0)}
#: The smallest spread a feature's scale takes (about its sensor error): a
#: feature that barely moves in an action is not blown up by a tiny spread.
FEATURE_FLOORS = {"x": 0.01, "y": 0.01, "z": 0.01, "area": 100.0, "hue": 2.0, "saturation": 0.01,
                  "value": 0.01, "angle": 2.0}


def check_features(features: Sequence[str], where: str) -> tuple[str, ...]:
    """``features`` as a tuple of distinct names from :data:`FEATURES`, or an
    error naming ``where`` and what is wrong."""
    features = check_names(features, f"{where}: features", what="feature names", example=("x", "y", "z"))
    unknown = [f for f in features if f not in FEATURES]
    if unknown or not features:
        raise UserError(f"{where}: features {unknown or list(features)} not available; the camera "
                        f"gives {FEATURES}")
    if len(set(features)) != len(features):
        raise UserError(f"{where}: features {list(features)} name a feature twice")
    return features


def check_metres(values, names: Sequence[str], where: str) -> None:
    """ValueError naming ``where`` unless the x, y and z columns of
    ``values`` (samples x features, in ``names``) are metres of the world
    frame: within :data:`FEATURE_BOUNDS`. Values a thousand times too large
    are named as millimetres (where the camera would clip them silently)."""
    values = np.asarray(values, dtype=np.float64)
    for f in ("x", "y", "z"):
        if f not in names:
            continue
        column = values[:, list(names).index(f)]
        low, high = FEATURE_BOUNDS[f]
        if column.size and (column.min() < low or column.max() > high):
            far = float(column[np.argmax(np.abs(column))])
            scaled = low <= far / 1000.0 <= high
            raise UserError(
                f"{where}: {f} reaches {far:g}, outside the scene's {low:g} to {high:g} m: "
                + ("these look like millimetres or centimetres; metres are expected (divide x, y and "
                   "z by 1000 for millimetres, by 100 for centimetres)"
                   if scaled else "x, y and z are metres in the world frame"))


#: x, y or z a hundred times larger in one demonstration than in another: another unit
MIXED_UNITS = 100.0


def check_same_units(trajectories) -> None:
    """ValueError naming the files when one trajectory's x, y or z is
    :data:`MIXED_UNITS` times another's (millimetres among metres would be
    averaged in)."""
    for f in ("x", "y", "z"):
        sizes = [(float(np.abs(t.values[:, list(t.names).index(f)]).max()), t.source or "a demonstration")
                 for t in trajectories if f in t.names and len(t)]
        sizes = [(size, where) for size, where in sizes if size > 0]
        if len(sizes) > 1 and max(sizes)[0] > MIXED_UNITS * min(sizes)[0]:
            (big, big_at), (small, small_at) = max(sizes), min(sizes)
            raise UserError(f"{big_at}: {f} reaches {big:g}, but only {small:g} in {small_at}: the "
                            "demonstrations are in different units (millimetres among metres?); "
                            "give them all in metres")


#: How x, y, z are reported: the world frame in metres (the default), or the
#: camera's optical frame in millimetres (x right, y down, z along the optical
#: axis: what a Kinect's SDK reports, and the paper's sensor units).
SPATIAL_FRAMES = ("world-m", "camera-mm")


def to_camera_frame(trajectory, camera_position, camera_matrix, triples=(("x", "y", "z"),)):
    """``trajectory`` (a FeatureTrajectory) with its x, y, z (world frame,
    metres) in the camera's optical frame in millimetres; ``camera_position``
    and ``camera_matrix`` are the MuJoCo camera's world pose (its frame: x
    right, y up, looking down -z). ``triples`` names each point's x, y and z
    columns (an arm recording has four: ``("shoulder_x", "shoulder_y",
    "shoulder_z")``, ...). Other features are unchanged."""

    names = list(trajectory.names)
    values = trajectory.values.copy()
    rot = np.asarray(camera_matrix, dtype=np.float64).reshape(3, 3)
    columns = [name for triple in triples for name in triple] if not isinstance(triples, str) else []
    if not triples or isinstance(triples, str) or any(isinstance(t, str) or len(t) != 3 for t in triples) \
            or len(set(columns)) != len(columns):
        raise UserError("to_camera_frame: triples must be (x, y, z) column-name triples, no column "
                        f"twice, e.g. (('x', 'y', 'z'),); got {triples!r}")
    for triple in triples:
        if not set(triple) <= set(names):
            raise UserError(f"to_camera_frame needs {', '.join(triple)}; the trajectory has {names}")
        index = [names.index(n) for n in triple]
        local = (values[:, index] - np.asarray(camera_position, dtype=np.float64)) @ rot
        values[:, index] = 1000.0 * local * np.array([1.0, -1.0, -1.0])
    return type(trajectory)(trajectory.times, values, names, source=trajectory.source)


def feature_indices(names: Sequence[str], features: Sequence[str | int], where: str,
                    argument: str = "features") -> list[int]:
    """Indices of ``features`` (names or indices, the argument ``argument``) among ``names``, checked."""
    idx = []
    for feature in check_columns(features, f"{where}: {argument}"):
        if isinstance(feature, int):
            if not 0 <= feature < len(names):
                raise UnknownName(f"{where}: feature index {feature} out of range "
                                  f"for {len(names)} features {tuple(names)}")
            idx.append(int(feature))
        elif feature in names:
            idx.append(list(names).index(feature))
        else:
            raise UnknownName(f"{where}: no feature named {feature!r}; "
                              f"it has {tuple(names)}")
    if not idx:
        raise UnknownName(f"{where}: no features selected")
    return idx
