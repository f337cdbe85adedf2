"""Real recorded demonstrations: the xgnitive ICRA 2018 set (iron and paint on
the TEO humanoid, four demonstrations each).

The data are not shipped with the package; :func:`find_xgnitive` looks for
them in ``$CGDA_XGNITIVE`` and then in ``shared/datasets/xgnitive-icra2018``
beside the working directory or the source checkout.
"""

from __future__ import annotations

import os
from pathlib import Path

from ..errors import UserError
from .trajectory import FeatureTrajectory

__all__ = ["XGNITIVE_SENSORS", "XGNITIVE_INTERVALS", "find_xgnitive", "load_xgnitive"]

#: sensor folder -> (time column, {feature name: column}); see the data's README.
XGNITIVE_SENSORS = {
    "teo/rightArm": (1, {"x": 2, "y": 3, "z": 4, "axis_x": 5, "axis_y": 6, "axis_z": 7,
                         "angle": 8}),
    "teo/leftArm": (1, {"x": 2, "y": 3, "z": 4, "axis_x": 5, "axis_y": 6, "axis_z": 7,
                        "angle": 8}),
    "jr3": (1, {"fx": 2, "fy": 3, "fz": 4, "tx": 5, "ty": 6, "tz": 7}),
    "paintSquaresOnScreen": (1, {"painted": 2}),
}
#: The original lab code's seconds per generalization interval, per action.
XGNITIVE_INTERVALS = {"iron": 3.0, "paint": 10.0}
XGNITIVE_ACTIONS = ("iron", "paint")
_FOLDER = Path("shared", "datasets", "xgnitive-icra2018")


def find_xgnitive() -> Path:
    """The folder of the xgnitive data, or FileNotFoundError saying where it
    was looked for."""
    candidates = []
    if os.environ.get("CGDA_XGNITIVE"):
        candidates.append(Path(os.environ["CGDA_XGNITIVE"]))
    for base in (Path.cwd(), Path(__file__).resolve().parents[2]):   # the checkout: above cgda_gym/
        candidates += [base / _FOLDER, base.parent / _FOLDER]
    for path in candidates:
        if (path / "iron").is_dir() and (path / "paint").is_dir():
            return path
    raise FileNotFoundError("the xgnitive-icra2018 demonstrations were not found; set "
                            "CGDA_XGNITIVE to their folder (looked in: "
                            + ", ".join(str(p) for p in candidates) + ")")


def load_xgnitive(action: str, sensor: str = "teo/rightArm",
                  root: str | os.PathLike | None = None) -> list[FeatureTrajectory]:
    """The four demonstrations of ``action`` (``iron`` or ``paint``) from one
    sensor folder, with named features."""
    if action not in XGNITIVE_ACTIONS:
        raise UserError(f"unknown xgnitive action {action!r}; choose one of {XGNITIVE_ACTIONS}")
    if sensor not in XGNITIVE_SENSORS:
        raise UserError(f"unknown xgnitive sensor {sensor!r}; choose one of {tuple(XGNITIVE_SENSORS)}")
    root = Path(root) if root is not None else find_xgnitive()
    time_column, columns = XGNITIVE_SENSORS[sensor]
    files = sorted((root / action / sensor).glob("reduced-data-*.csv"))
    if not files:
        raise FileNotFoundError(f"{root / action / sensor}: no reduced-data-*.csv files")
    return [FeatureTrajectory.load(f, time_column=time_column, columns=list(columns.values()),
                                   names=list(columns)) for f in files]
