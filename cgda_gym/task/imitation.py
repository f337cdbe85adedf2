"""Kinematic imitation: the demonstrated motion replayed through the arm's
inverse kinematics, as programming by demonstration would, with no search
on the effect (the ``replay`` agent's genome; the paper contrasts CGDA with
it).

What is imitated, for an action on ``CGDA-v0``:

* an action with a scripted demonstrator (the four built-ins): its nominal
  repetition (amplitude 1, no start offset, the minimum-jerk profile). A
  held object: the object's displacement and turn from its start, applied
  to where the robot holds it at the start. A tool (PAINT's spray can): the
  tool's path itself, for the robot's nozzle, its z axis along the spray
  (:func:`imitate`'s ``placement`` moves the tool about the spot it sprays:
  :data:`TOOL_PLACEMENTS`);
* any other action (a user's spec, or a built-in saved to a spec file
  under another name: files carry no code) whose features include x, y and
  z: the generalization's centroid displacement, the object's orientation
  held.

Waypoint k is the pose at the end of its interval, (k + 1) / n of the
episode. Each waypoint's angles solve the inverse kinematics from the
previous waypoint's (:func:`cgda_gym.world.kinematics.solve`); the actuator
targets add the start's steady-state offset (target minus angle, the arm's
sag under load), so that the arm settles where the kinematics put it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.paths import SPATIAL
from ..world.kinematics import frame_in_body, rotation_matrix, solve
from .demos import min_jerk
from .genome import GenomeSpace

__all__ = ["Imitation", "imitate", "imitations", "TOOL_PLACEMENTS"]

#: Where the robot may hold a demonstrated tool, as (standoff, tilt): the
#: distance from the spot the tool sprays (the point of its axis nearest the
#: object's centre) as a multiple of the demonstrator's, and the axis turned
#: about that spot by ``tilt`` degrees away from the camera's line of sight
#: to it. (1, 0) is the demonstrator's own placement. The demonstrator's hand
#: is not seen, the robot's is: at (1, 0) the hand hides the painted side
#: from the camera, and PAINT's replay scores 23 times the person's
#: objective; held farther back and turned away, it paints the same spot in
#: the camera's view (measured on cgda-gym 0.13, the objective over the
#: person's, by standoff 1 / 1.5 / 2 and tilt 0 / 10 / 20: 23, 26, 18 /
#: 12, 1.5, 6.1 / 85, 1.3, 2.1). The landscape is rugged (a few degrees
#: turn the hand into the view or the nozzle off the tiles), so the run's
#: start evaluates every placement rather than predict the best one
#: (:func:`cgda_gym.app.start.choose_start`).
TOOL_PLACEMENTS = tuple((standoff, tilt) for standoff in (1.0, 1.5, 2.0) for tilt in (0.0, 10.0, 20.0))


@dataclass(frozen=True)
class Imitation:
    """A replayed motion: the ``genome`` (in the env's action units) and,
    per waypoint, how far the kinematics left the frame from its target
    (metres, radians); ``source`` says what was imitated, ``placement`` where
    a tool was held (one of :data:`TOOL_PLACEMENTS`; None: the action has no
    tool)."""

    genome: np.ndarray
    position_errors: np.ndarray
    angle_errors: np.ndarray
    source: str
    placement: tuple[float, float] | None = None


def _demonstrator(spec):
    """The spec's scripted demonstrator; for a portable copy (which carries
    none: :meth:`~cgda_gym.task.spec.ActionSpec.portable`), that of the
    registered action of its name when it has the same reference."""
    if spec.demonstrator is not None:
        return spec.demonstrator
    from .spec import action_names, get_action

    if spec.name not in action_names():
        return None
    registered = get_action(spec.name)
    same = registered.generalization.names == spec.generalization.names and np.array_equal(
        registered.generalization.g(_CHECK_TAU), spec.generalization.g(_CHECK_TAU))
    return registered.demonstrator if same else None


_CHECK_TAU = np.linspace(0.0, 1.0, 101)


def imitations(env) -> list[Imitation]:
    """The kinematic imitations of ``env``'s action: for an action with a
    tool, one per :data:`TOOL_PLACEMENTS` (the demonstrator's first), else
    the one :func:`imitate` gives."""
    first = imitate(env)
    if first.placement is None:
        return [first]
    return [first] + [imitate(env, placement) for placement in TOOL_PLACEMENTS[1:]]


def _placed(tool, centre: np.ndarray, camera: np.ndarray, placement) -> tuple[np.ndarray, np.ndarray]:
    """The tool's (position, aim) held at ``placement`` (standoff, tilt
    degrees) about the spot it sprays, the point of its axis nearest ``centre``."""
    standoff, tilt = placement
    position, aim = np.asarray(tool[0], dtype=np.float64), np.asarray(tool[1], dtype=np.float64)
    distance = float(np.dot(centre - position, aim))
    spot = position + distance * aim
    back, sight = -aim, camera - spot           # spot -> tool, spot -> camera
    axis = np.cross(sight, back)
    if tilt and np.linalg.norm(axis) > 1e-9:    # turning back about sight x back moves it away from sight
        axis /= np.linalg.norm(axis)
        angle = np.radians(tilt)
        back = (back * np.cos(angle) + np.cross(axis, back) * np.sin(angle)
                + axis * np.dot(axis, back) * (1.0 - np.cos(angle)))
    return spot + standoff * distance * back, -back


def imitate(env, placement: tuple[float, float] = TOOL_PLACEMENTS[0]) -> Imitation:
    """The kinematic imitation of ``env``'s action (a ``CGDAEnv`` or a wrapper
    of one), a tool held at ``placement`` (see :data:`TOOL_PLACEMENTS`;
    ignored when the action has no tool); resets the env (seed 0) to read
    its start."""
    base = env.unwrapped
    base.reset(seed=0)
    scene, spec, joints = base.scene, base.action_spec, base.joints
    model, data = scene.model, scene.data
    qpos0 = data.qpos.copy()
    adr = scene.qpos_indices(joints)
    times = (np.arange(base.n_waypoints) + 1.0) / base.n_waypoints
    obj = model.body(spec.tracked_body).id
    # the frames the kinematics move, fixed where the start has them: the object in the hand, the nozzle
    held_pos, held_rot = data.xpos[obj].copy(), data.xmat[obj].reshape(3, 3).copy()
    held = frame_in_body(data, scene.hand, held_pos, held_rot)
    targets = []    # (frame, position, rotation or None, aim or None) per waypoint
    demonstrator = _demonstrator(spec)
    if demonstrator is not None:
        from ..world.scene import Scene
        pose = demonstrator.motion(Scene())
        start_pos, start_quat, _ = pose(0.0, 1.0, np.zeros(3))
        start_rot = rotation_matrix(start_quat)
        nozzle, camera = scene.nozzle_frame, scene.camera_pose("kinect")[0]
        held_tool = None
        for s in min_jerk(times):
            position, quat, tool = pose(float(s), 1.0, np.zeros(3))
            if tool is not None:       # the tool's own path, for the robot's nozzle
                held_tool = tuple(placement)
                tip, aim = _placed(tool, np.asarray(position, dtype=np.float64), camera, held_tool)
                targets.append((nozzle, tip, None, aim))
            else:                      # the object's displacement and turn, from where it is held
                turn = rotation_matrix(quat) @ start_rot.T
                targets.append((held, held_pos + (position - start_pos), turn @ held_rot, None))
        source = f"the {spec.name!r} demonstrator's nominal repetition"
        if held_tool is not None and held_tool != TOOL_PLACEMENTS[0]:
            source += f", its tool held {held_tool[0]:g} times as far, turned {held_tool[1]:g} degrees away from the camera"
    else:
        held_tool = None
        names = list(base.reference.names)
        if not set(SPATIAL) <= set(names):
            raise ValueError(f"replay: the action {spec.name!r} has no scripted demonstrator and its "
                             f"reference has no x, y and z (it has {', '.join(names)}): there is no "
                             "motion to imitate")
        cols = [names.index(f) for f in SPATIAL]
        path = base.reference.g(np.concatenate([[0.0], times]))[:, cols]
        targets = [(held, held_pos + displacement, held_rot, None) for displacement in path[1:] - path[0]]
        source = f"the {spec.name!r} generalization's centroid path"
    low, high = scene.ctrl_ranges(joints)
    offset = data.ctrl[scene.actuators(joints)] - qpos0[adr]
    qpos, angles, position_errors, angle_errors = qpos0.copy(), [], [], []
    for frame, position, rotation, aim in targets:
        found = solve(model, qpos, joints, frame, position, rotation=rotation, aim=aim)
        qpos[adr] = found.angles
        angles.append(found.angles)
        position_errors.append(found.position_error)
        angle_errors.append(found.angle_error)
    genome = GenomeSpace(env).encode(np.clip(np.array(angles) + offset, low, high)).reshape(-1)
    return Imitation(genome, np.array(position_errors), np.array(angle_errors), source, held_tool)
