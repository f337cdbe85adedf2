"""cgda-gym: Continuous Goal-Directed Actions.

Generalize demonstrations of an action into one feature trajectory, recognize
actions by their dynamic-time-warping discrepancy D, and execute them on a
simulated robot through the ``CGDA-v0`` Gymnasium environment (optimizers in
the sibling package ``agents``; the whole job: ``cgda execute``).

An action is one :class:`ActionSpec`. Importing the package registers the
built-in four (``move``, ``rotate``, ``wax``, ``paint``) and the environments
``CGDA-v0`` (the action as a keyword argument) and ``CGDA-<Name>-v0`` for every
registered action; :func:`register_action` adds yours. Importing stays cheap:
MuJoCo loads with the first environment, the compiled DTW kernels (numba) with
the first discrepancy, matplotlib with the first plot.

Layers, each importing only those before it: ``core`` (numerics and their
files; no simulator), ``world`` (the scene, camera, features, painting),
``task`` (action specs, demonstrator, environment, evaluation), ``app`` (runs,
command line, figures).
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
from .task import actions as _builtin_actions  # noqa: F401  (registers the built-in four)
from .task.spec import (ActionSpec, Demonstration, StartState, action_names, action_references,
                        get_action, register_action)

__version__ = "0.13.0"
#: the registered environment's id; every run records it beside the version
ENV_ID = "CGDA-v0"

if ENV_ID not in _registry:
    _register(id=ENV_ID, entry_point="cgda_gym.task.env:CGDAEnv",
              vector_entry_point="cgda_gym.task.vector_env:CGDAVectorEnv")

__all__ = [
    "FeatureTrajectory", "TrajectoryError",
    "Generalization", "generalize",
    "discrepancy", "discrepancy_batch", "dtw_cost",
    "recognize", "confusion_table", "leave_one_out", "ConfusionTable", "FeatureScaler",
    "ActionSpec", "StartState", "Demonstration", "register_action", "get_action", "action_names",
    "action_references",
]
