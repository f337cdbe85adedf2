"""cgda-gym: Continuous Goal-Directed Actions.

Generalize demonstrations of an action into one feature trajectory, recognize
actions by their dynamic-time-warping discrepancy D, and execute them on a
simulated robot through the ``CGDA-v0`` Gymnasium environment (optimizers in
the sibling package ``agents``; the whole job: ``cgda execute``).

Importing the package registers the environments (``CGDA-v0`` and the
aliases ``CGDA-Move-v0``, ``CGDA-Rotate-v0``, ``CGDA-Wax-v0``, ``CGDA-Paint-v0``)
and stays cheap: MuJoCo loads with the first environment, the compiled DTW
kernels (numba) with the first discrepancy, matplotlib with the first plot.
"""

import os as _os

# Headless machines: render through EGL unless the user chose a backend
# (MuJoCo reads this when it is first imported, which comes after this line).
if "MUJOCO_GL" not in _os.environ and not _os.environ.get("DISPLAY"):
    _os.environ["MUJOCO_GL"] = "egl"

from gymnasium.envs.registration import register as _register  # noqa: E402
from gymnasium.envs.registration import registry as _registry

from .core.dtw import discrepancy, discrepancy_batch, dtw_cost
from .core.generalization import Generalization, generalize
from .core.recognition import ConfusionTable, FeatureScaler, confusion_table, leave_one_out, recognize
from .core.trajectory import FeatureTrajectory, TrajectoryError

__version__ = "0.1.0"

# CGDA-v0 takes the action as a keyword argument; the aliases fix it.
for _id, _kwargs in [("CGDA-v0", {}), ("CGDA-Move-v0", {"action": "move"}),
                     ("CGDA-Rotate-v0", {"action": "rotate"}), ("CGDA-Wax-v0", {"action": "wax"}),
                     ("CGDA-Paint-v0", {"action": "paint"})]:
    if _id not in _registry:
        _register(id=_id, entry_point="cgda_gym.task.env:CGDAEnv", kwargs=_kwargs)

__all__ = [
    "FeatureTrajectory", "TrajectoryError",
    "Generalization", "generalize",
    "discrepancy", "discrepancy_batch", "dtw_cost",
    "recognize", "confusion_table", "leave_one_out", "ConfusionTable", "FeatureScaler",
]
