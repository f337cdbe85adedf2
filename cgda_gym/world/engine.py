"""A waypoint's frames in one compiled call: MuJoCo's ``mj_step`` and the lean
object sensor run in a numba kernel that holds no GIL, so that an episode has
no per-frame Python and threads running episodes of different worlds scale.

:class:`FrameEngine` calls MuJoCo's own C function ``mj_step`` (from the
``mujoco`` package's shared library, through ctypes) on the raw model and
data, the same calls in the same order as ``mujoco.mj_step(model, data,
nstep)`` per frame: an episode is bit for bit the per-frame loop's (tested).
It serves frames that need nothing from Python between the physics and the
sensor (an obstacle's contacts it reads from the obstacle's contact sensor):
where a frame does (the spray painting the object, a rendered frame per camera
frame, a noisy or rendering camera, a MuJoCo callback set from Python),
:func:`compiled_mj_step` or :meth:`FrameEngine.available` says so and the
caller steps frame by frame.

MuJoCo's fatal errors cannot be raised from the kernel: one there ends the
process (the bindings' ``mj_step`` turns them into ``mujoco.FatalError``). The
one a simulation can run into, an arena too small for its contacts, is kept
away by :data:`ARENA_MARGIN`: a world whose arena has ever been a quarter full
steps frame by frame, where the error raises.
"""

from __future__ import annotations

import ctypes
import functools
import glob
import os

import mujoco
import numpy as np

from ..errors import UserError

__all__ = ["FrameEngine", "compiled_mj_step"]

#: The compiled path runs while the data's arena (contacts, constraints, the
#: stack) has never been more than 1 / ARENA_MARGIN used: MuJoCo's fatal
#: errors (an arena overflowing: "mj_stackAlloc: out of memory") are raised as
#: ``mujoco.FatalError`` by the bindings' ``mj_step``, but end the process
#: when ``mj_step`` is called from the kernel. The default scenes use under
#: 0.2 % of theirs.
ARENA_MARGIN = 4
#: MuJoCo's callbacks: a Python one set would be called from the kernel
#: without the GIL, so any set makes the engine step frame by frame.
_CALLBACKS = ("control", "passive", "sensor", "time", "act_bias", "act_gain", "act_dyn",
              "contactfilter")


@functools.cache
def compiled_mj_step():
    """MuJoCo's ``mj_step`` as a ctypes function of two addresses (model,
    data), from the ``mujoco`` package's own library; None where that library
    is not found (the engine then steps frame by frame)."""
    folder = os.path.dirname(mujoco.__file__)
    names = sorted(glob.glob(os.path.join(folder, "libmujoco*.so*")) +
                   glob.glob(os.path.join(folder, "libmujoco*.dylib")) +
                   glob.glob(os.path.join(folder, "mujoco.dll")))
    versioned = [n for n in names if mujoco.__version__ in os.path.basename(n)]
    for name in versioned + names:
        try:
            step = ctypes.CDLL(name).mj_step
        except (OSError, AttributeError):
            continue
        step.argtypes = [ctypes.c_size_t, ctypes.c_size_t]   # mjModel*, mjData*
        step.restype = None
        return step
    return None


_CALLBACK_GETTERS = tuple(getattr(mujoco, f"get_mjcb_{name}") for name in _CALLBACKS)


def _callback_set() -> bool:
    for getter in _CALLBACK_GETTERS:
        if getter() is not None:
            return True
    return False


class FrameEngine:
    """Runs a waypoint's camera frames for one model, data and lean sensor.

    Args:
        model, data: the simulation.
        sensor: an :class:`~cgda_gym.world.features.ObjectSensor` whose camera
            is lean (raycast, no noise).
        actuators: ids of the driven actuators.
        nstep: physics steps per frame.
        low, high: the features' bounds, per observed feature.
        touch: where in ``sensordata`` obstacles' contact sensors count the
            contacts touching them (:func:`~cgda_gym.world.variants.obstacle_touch_sensors`).
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, sensor, actuators: np.ndarray,
                 nstep: int, low: np.ndarray, high: np.ndarray, touch: np.ndarray | None = None):
        if not sensor.lean:
            raise UserError("FrameEngine needs a lean sensor (the raycast camera, no noise)")
        self.model, self.data, self.sensor = model, data, sensor
        self._step = compiled_mj_step()
        self._actuators = np.ascontiguousarray(actuators, dtype=np.int64)
        self._nstep = int(nstep)
        self._low = np.ascontiguousarray(low, dtype=np.float64)
        self._high = np.ascontiguousarray(high, dtype=np.float64)
        self._touch = np.zeros(0, dtype=np.int64) if touch is None else \
            np.ascontiguousarray(touch, dtype=np.int64)
        self._kernel = None

    def available(self) -> bool:
        """Whether the compiled path can run now: MuJoCo's library found, no
        MuJoCo callback set from Python, and the data's arena less than a
        quarter used so far (:data:`ARENA_MARGIN`)."""
        return self._step is not None and not _callback_set() and \
            self.data.maxuse_arena * ARENA_MARGIN < self.model.narena

    def run(self, ramp: np.ndarray, observed: np.ndarray, first: int) -> tuple[int, bool, int]:
        """Frames ``first`` to ``first + len(ramp) - 1``: for each, the driven
        actuators' targets set to its row of ``ramp``, the physics stepped
        and the object's features written, clipped, into its row of
        ``observed``. Returns (the frames run, whether the last saw the
        object, how many touched an obstacle at their end)."""
        if self._kernel is None:   # numba and the cached kernel load on the first waypoint
            from ._engine_kernels import run_frames
            self._kernel = run_frames
        run_frames, data, sensor = self._kernel, self.data, self.sensor
        ramp = np.ascontiguousarray(ramp, dtype=np.float64)
        args = sensor.kernel_args(data)
        done, visible, touched = 0, False, 0
        while done < len(ramp):
            n, status, touching = run_frames(
                self._step, self.model._address, data._address, self._nstep, data.ctrl,
                self._actuators, ramp[done:], first + done, data.qpos, args, observed, self._low,
                self._high, data.sensordata, self._touch)
            done += n
            touched += touching
            visible = bool(status)
            if done < len(ramp):   # stepped, not cast: the lean sensor's fallback observes it
                row = observed[first + done]
                visible = sensor.observe_into(data, row)
                np.minimum(np.maximum(row, self._low, out=row), self._high, out=row)
                done += 1
        return done, visible, touched
