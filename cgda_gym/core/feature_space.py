"""The features a camera reports about an object: their names, units and bounds.

The vocabulary shared by the sensor (``cgda_gym.world.features``), the action
specs and the environment, kept here so that none of them needs a simulator to
name a feature.
"""

from __future__ import annotations

from collections.abc import Sequence

__all__ = ["FEATURES", "UNITS", "FEATURE_BOUNDS", "check_features"]

FEATURES = ("x", "y", "z", "area", "hue", "saturation", "value", "angle")
UNITS = {"x": "m", "y": "m", "z": "m", "area": "px (640x480)", "hue": "deg",
         "saturation": "1", "value": "1", "angle": "deg"}
#: Finite bounds per feature: observations and the features entering D are
#: clipped into them, so that sum(high - low) bounds every discrepancy.
FEATURE_BOUNDS = {"x": (-3.0, 3.0), "y": (-3.0, 3.0), "z": (-1.0, 4.0), "area": (0.0, 640.0 * 480.0),
                  "hue": (0.0, 360.0), "saturation": (0.0, 1.0), "value": (0.0, 1.0),
                  "angle": (-720.0, 720.0)}


def check_features(features: Sequence[str], where: str) -> tuple[str, ...]:
    """``features`` as a tuple of distinct names from :data:`FEATURES`, or an
    error naming ``where`` and what is wrong."""
    if isinstance(features, str):
        raise TypeError(f"{where}: features must be a sequence of names, e.g. ('x', 'y', 'z'), "
                        f"not the string {features!r}")
    features = tuple(features)
    unknown = [f for f in features if f not in FEATURES]
    if unknown or not features:
        raise ValueError(f"{where}: features {unknown or list(features)} not available; the camera "
                         f"gives {FEATURES}")
    if len(set(features)) != len(features):
        raise ValueError(f"{where}: features {list(features)} name a feature twice")
    return features
