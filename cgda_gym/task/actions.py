"""The paper's four actions, as four :class:`~cgda_gym.task.spec.ActionSpec`.

The only module that names an action. Each spec's reference and held-out
human repetition ship in ``assets/references/`` (``python -m
cgda_gym.task.references`` rebuilds them from the scripted demonstrators
below):

* ``move``: the object displaced 30 cm in a straight line (to the robot's right);
* ``rotate``: the object turned 90 degrees about its centre, on the axis the
  robot's wrist turns about in the home pose (roughly the camera's line of sight);
* ``wax``: the object's centre moved once around a circle of 30 cm diameter in
  the vertical plane facing the camera, orientation fixed;
* ``paint``: the canvas on the table painted by a marker sweeping over it in
  rows, until almost all of it is blue.

A motion receives the demonstrator's scene and returns ``pose(s, amplitude,
offset) -> (position, quaternion, tool tip or None)`` (see
:class:`~cgda_gym.task.spec.Demonstration`); the demonstrator holds the object
rigidly and its own hand is not seen. Motions import MuJoCo only when they run.
"""

from __future__ import annotations

import math

import numpy as np

from ..resources import ASSETS
from .spec import ActionSpec, Demonstration, StartState, register_action

__all__ = ["MOVE", "ROTATE", "WAX", "PAINT", "BUILTIN"]

MOVE_DISTANCE = 0.30        # m
MOVE_DIRECTION = (0.0, -1.0, 0.0)
ROTATE_ANGLE = 90.0         # degrees
WAX_DIAMETER = 0.30         # m
PAINT_HOVER = 0.002         # m, the tip above the tiles' top while painting
#: Where the object waits on the table while the canvas is painted.
PARKED_OBJECT = (0.80, 0.30, 0.775)
_REFERENCES = ASSETS / "references"


def _move(scene):
    pos0, quat0 = scene.object_home_pose()
    direction = np.asarray(MOVE_DIRECTION)

    def pose(s, amplitude, offset):
        return pos0 + offset + s * amplitude * MOVE_DISTANCE * direction, quat0.copy(), None
    return pose


def _rotate(scene):
    import mujoco

    pos0, quat0 = scene.object_home_pose()
    axis = scene.joint_axis_at_home("wrist_yaw")

    def pose(s, amplitude, offset):
        turn, quat = np.empty(4), quat0.copy()
        mujoco.mju_axisAngle2Quat(turn, axis, math.radians(s * amplitude * ROTATE_ANGLE))
        mujoco.mju_mulQuat(quat, turn, quat0)
        return pos0 + offset, quat, None
    return pose


def _wax(scene):
    pos0, quat0 = scene.object_home_pose()

    def pose(s, amplitude, offset):
        # a circle in the y-z plane through the start point, centred to its right
        r = amplitude * WAX_DIAMETER / 2
        phi = 2 * math.pi * s
        return pos0 + offset + r * np.array([0.0, math.cos(phi) - 1.0, math.sin(phi)]), quat0.copy(), None
    return pose


def _paint(scene):
    """The object waits on the table; the marker tip sweeps the canvas along a
    boustrophedon over the tile rows (canvas frame), at arc-length fraction s,
    scaled about the canvas centre by the amplitude."""
    from ..world.paint import Painter

    _, quat0 = scene.object_home_pose()
    canvas = Painter(scene.model).layout(scene.data)
    x0, x1 = canvas.span
    rows = canvas.rows
    parked = np.asarray(PARKED_OBJECT)

    def pose(s, amplitude, offset):
        leg = s * len(rows)
        k = min(int(leg), len(rows) - 1)
        f = leg - k
        x = x0 + (x1 - x0) * (f if k % 2 == 0 else 1.0 - f)
        local = np.array([x * amplitude, rows[k] * amplitude, canvas.top + PAINT_HOVER])
        local[:2] += offset[:2]
        local[2] += offset[2] * 0.1  # a steadier hand along the pressing direction
        return parked, quat0.copy(), canvas.position + canvas.rotation @ local
    return pose


def _spec(name, motion, stream, features, joints, description, **kwargs) -> ActionSpec:
    return ActionSpec(name=name, reference=str(_REFERENCES / f"{name}-reference.npz"),
                      held_out=str(_REFERENCES / f"{name}-held-out.npz"), features=features,
                      joints=joints, demonstrator=Demonstration(motion, stream),
                      description=description, **kwargs)


MOVE = _spec("move", _move, 0, ("x", "y", "z"), ("shoulder_pitch", "shoulder_roll", "elbow_pitch"),
             "the object 30 cm in a straight line, to the robot's right")
ROTATE = _spec("rotate", _rotate, 1, ("x", "y", "z", "angle"),
               ("shoulder_roll", "elbow_pitch", "wrist_yaw"), "the object turned 90 degrees")
WAX = _spec("wax", _wax, 2, ("x", "y", "z"), ("shoulder_pitch", "shoulder_roll", "elbow_pitch"),
            "the object's centre once around a 30 cm circle, orientation fixed")
PAINT = _spec("paint", _paint, 3, ("hue", "saturation", "value"),
              ("shoulder_pitch", "shoulder_roll", "elbow_pitch"),
              "the canvas on the table painted blue by the marker on the robot's hand",
              tracked_body="canvas", paints=True,
              start=StartState(grasped=False, object_position=PARKED_OBJECT))
BUILTIN = (MOVE, ROTATE, WAX, PAINT)

for _spec_ in BUILTIN:
    register_action(_spec_)
