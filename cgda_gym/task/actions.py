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
* ``paint``: the object, set down 4.6 cm from where the others start and held
  still, while a spray can sweeps over it and its colour turns from green
  towards blue; the robot starts with the nozzle on its hand where the can
  is (:data:`PAINT_ARM`) and drives five joints, the wrist's two to aim it.

A motion receives the demonstrator's scene and returns ``pose(s, amplitude,
offset) -> (position, quaternion, tool tip or None)`` (see
:class:`~cgda_gym.task.spec.Demonstration`); the demonstrator holds the object
rigidly and its own hand is not seen. Motions import MuJoCo only when they run.
"""

from __future__ import annotations

import math

import numpy as np

from ..resources import ASSETS
from .spec import ActionSpec, Demonstration, StartState

__all__ = ["MOVE", "ROTATE", "WAX", "PAINT", "BUILTIN", "PAINT_ARM", "spray_axes"]

MOVE_DISTANCE = 0.30        # m
MOVE_DIRECTION = (0.0, -1.0, 0.0)
ROTATE_ANGLE = 90.0         # degrees
WAX_DIAMETER = 0.30         # m
#: Where the object is set down to be painted: 4.6 cm from where it is held at home
#: (3 cm nearer the camera, 3.5 cm lower).
PAINT_PLACE = (0.449234, -0.249492, 1.036365)
SPRAY_DISTANCE = 0.12      # m, the spray can from the object's centre
SPRAY_TILT = math.radians(35.0)  # from the top's normal towards the side the camera sees
SPRAY_SWEEP = 0.05          # m, half the sweep along the object's long edge
#: The robot's start pose for PAINT (radians): the nozzle on the back of its
#: hand where the demonstrator's spray can is at the middle of its sweep,
#: SPRAY_DISTANCE from the object's centre along the tilted normal, aimed at
#: the centre (inverse kinematics over the six arm joints; a test checks it
#: to 1 mm and 1 degree), so that execution, like the demonstration, sprays
#: from the first frame instead of first reaching over from home.
PAINT_ARM = {"shoulder_pitch": 1.1054, "shoulder_roll": 0.2380, "shoulder_yaw": 0.6211,
             "elbow_pitch": 0.8089, "wrist_yaw": -0.7662, "wrist_pitch": -1.1726}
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


def spray_axes(scene) -> tuple[np.ndarray, np.ndarray]:
    """(the object's long edge, the tilted normal the spray comes along) in
    the world frame, for the object in its home orientation."""
    _, quat0 = scene.object_home_pose()
    from ..world.kinematics import rotation_matrix   # MuJoCo's, imported when a scene is there

    rot = rotation_matrix(quat0)
    long_edge, camera_side = rot[:, 0], -rot[:, 1]
    return long_edge, rot[:, 2] * math.cos(SPRAY_TILT) + camera_side * math.sin(SPRAY_TILT)


def _paint(scene):
    """The object is put down at :data:`PAINT_PLACE` (displaced by the
    repetition's start offset) in its home orientation and left there; a
    spray can held over it, tilted towards the camera's side, sweeps twice
    along its long edge, so the paint lands on its top and on the side the
    camera sees."""
    _, quat0 = scene.object_home_pose()
    long_edge, out = spray_axes(scene)
    place = np.asarray(PAINT_PLACE)
    placed = [place]

    def pose(s, amplitude, offset):
        if s == 0.0:  # a repetition starts: the object is put down, then left alone
            placed[0] = place + offset
        where = placed[0]
        sweep = -math.cos(2 * math.pi * s) * amplitude * SPRAY_SWEEP
        nozzle = place + offset + SPRAY_DISTANCE * out + sweep * long_edge
        aim = where + 0.5 * sweep * long_edge - nozzle
        return where, quat0.copy(), (nozzle, aim / np.linalg.norm(aim))
    return pose


def _spec(name, motion, stream, features, joints, description, **kwargs) -> ActionSpec:
    return ActionSpec(name=name, reference=str(_REFERENCES / f"{name}-reference.npz"),
                      held_out=str(_REFERENCES / f"{name}-held-out.npz"), features=features,
                      joints=joints, demonstrator=Demonstration(motion, stream),
                      description=description, **kwargs)


MOVE = _spec("move", _move, 0, ("x", "y", "z"), ("shoulder_pitch", "shoulder_roll", "elbow_pitch"),
             "the object 30 cm in a straight line, to the robot's right", path_features=("x", "y", "z"))
ROTATE = _spec("rotate", _rotate, 1, ("x", "y", "z", "angle"),
               ("shoulder_roll", "elbow_pitch", "wrist_yaw"), "the object turned 90 degrees",
               path_features=("x", "y", "z", "angle"), in_place=True)
WAX = _spec("wax", _wax, 2, ("x", "y", "z"), ("shoulder_pitch", "shoulder_roll", "elbow_pitch"),
            "the object's centre once around a 30 cm circle, orientation fixed",
            path_features=("x", "y", "z"))
PAINT = _spec("paint", _paint, 3, ("hue", "saturation", "value"),
              ("shoulder_pitch", "shoulder_roll", "elbow_pitch", "wrist_yaw", "wrist_pitch"),
              "the object, held still, spray-painted blue by the nozzle on the robot's hand",
              paints=True, start=StartState(grasped=False, object_position=PAINT_PLACE, fixed=True,
                                            arm=PAINT_ARM),
              path_features=("hue", "saturation", "value"), in_place=True)
#: the built-in four, which :mod:`cgda_gym.task.registry` registers
BUILTIN = (MOVE, ROTATE, WAX, PAINT)
