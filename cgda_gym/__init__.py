"""cgda-gym: Continuous Goal-Directed Actions.

Generalize demonstrations of an action into one feature trajectory, recognize
actions by their dynamic-time-warping discrepancy D, and execute them on a
simulated robot through the ``CGDA-v0`` Gymnasium environment (optimizers in
the sibling package ``agents``; the whole job: ``cgda execute``).

An action is one :class:`ActionSpec`. Importing the package registers the
environments ``CGDA-v0`` (the action as a keyword argument) and
``CGDA-<Name>-v0`` for the built-in four (``move``, ``rotate``, ``wax``,
``paint``); :func:`register_action` adds yours, with its own id. Importing
stays cheap: the public names below load their modules on first use, MuJoCo
with the first environment, the compiled DTW kernels (numba) with the first
discrepancy, matplotlib with the first plot.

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

from importlib import import_module as _import_module  # noqa: E402

from gymnasium.envs.registration import register as _register  # noqa: E402
from gymnasium.envs.registration import registry as _registry

__version__ = "0.15.0"
#: the registered environment's id; every run records it beside the version
ENV_ID = "CGDA-v0"
#: the built-in actions (:data:`cgda_gym.task.actions.BUILTIN`), registered as
#: ``CGDA-<Name>-v0`` here so that registering them loads no layer
BUILTIN_ACTIONS = ("move", "rotate", "wax", "paint")



def register_env(gym_id: str, **kwargs) -> None:
    """Register ``gym_id`` with Gymnasium as ``CGDAEnv`` (and its vector
    form) made with ``kwargs``, unless it is registered already: ``CGDA-v0``,
    and each action's ``CGDA-<Name>-v0``."""
    if gym_id not in _registry:
        _register(id=gym_id, entry_point="cgda_gym.task.env:CGDAEnv",
                  vector_entry_point="cgda_gym.task.vector_env:CGDAVectorEnv", kwargs=kwargs)


register_env(ENV_ID)
for _name in BUILTIN_ACTIONS:
    register_env(f"CGDA-{_name.capitalize()}-v0", action=_name)
del _name

#: the public names, each imported from its module on first use (PEP 562)
_LAZY = {
    "FeatureTrajectory": "core.trajectory", "TrajectoryError": "errors", "UserError": "errors",
    "Generalization": "core.generalization", "generalize": "core.generalization",
    "discrepancy": "core.dtw", "discrepancy_batch": "core.dtw", "dtw_cost": "core.dtw",
    "recognize": "core.recognition", "confusion_table": "core.recognition",
    "leave_one_out": "core.recognition", "ConfusionTable": "core.recognition",
    "FeatureScaler": "core.recognition",
    "ActionSpec": "task.spec", "StartState": "task.spec_parts", "Demonstration": "task.spec_parts",
    "register_action": "task.registry", "get_action": "task.registry", "action_names": "task.registry",
    "action_references": "task.registry",
}


#: the subpackages and modules, imported on first use as attributes too (``cgda_gym.core``)
_SUBMODULES = ("core", "world", "task", "app", "errors", "limits", "validation", "resources", "sb3_threads")


def __getattr__(name: str):
    if name in _SUBMODULES:
        return _import_module(f"{__name__}.{name}")
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'cgda_gym' has no attribute {name!r}")
    value = getattr(_import_module(f"{__name__}.{module}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_LAZY})


__all__ = [
    "FeatureTrajectory", "TrajectoryError",
    "Generalization", "generalize",
    "discrepancy", "discrepancy_batch", "dtw_cost",
    "recognize", "confusion_table", "leave_one_out", "ConfusionTable", "FeatureScaler",
    "ActionSpec", "StartState", "Demonstration", "register_action", "get_action", "action_names",
    "action_references", "UserError", "ENV_ID", "BUILTIN_ACTIONS",
]
