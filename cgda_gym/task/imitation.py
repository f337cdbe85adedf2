"""Kinematic imitation: the demonstrated motion replayed through the arm's
inverse kinematics, as programming by demonstration would, with no search
on the effect (the ``replay`` agent's genome; the paper contrasts CGDA with
it).

What is imitated, for an action on ``CGDA-v0``:

* an action with a scripted demonstrator (the four built-ins): its nominal
  repetition (amplitude 1, no start offset, the minimum-jerk profile). A
  held object: the object's displacement and turn from its start, applied
  to where the robot holds it at the start. A tool (PAINT's spray can): the
  tool's path itself, for the robot's nozzle, its z axis along the spray;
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
from ..errors import UserError
from ..world.kinematics import frame_in_body, rotation_matrix, solve
from .demos import min_jerk
from .genome import GenomeSpace

__all__ = ["Imitation", "imitate"]


@dataclass(frozen=True)
class Imitation:
    """A replayed motion: the ``genome`` (in the env's action units) and,
    per waypoint, how far the kinematics left the frame from its target
    (metres, radians); ``source`` says what was imitated."""

    genome: np.ndarray
    position_errors: np.ndarray
    angle_errors: np.ndarray
    source: str


def _demonstrator(spec):
    """The spec's scripted demonstrator; for a portable copy (which carries
    none: :meth:`~cgda_gym.task.spec.ActionSpec.portable`), that of the
    registered action of its name when it has the same reference."""
    if spec.demonstrator is not None:
        return spec.demonstrator
    from .registry import action_names, get_action

    if spec.name not in action_names():
        return None
    registered = get_action(spec.name)
    same = registered.generalization.names == spec.generalization.names and np.array_equal(
        registered.generalization.g(_CHECK_TAU), spec.generalization.g(_CHECK_TAU))
    return registered.demonstrator if same else None


_CHECK_TAU = np.linspace(0.0, 1.0, 101)


def imitate(env) -> Imitation:
    """The kinematic imitation of ``env``'s action (a ``CGDAEnv`` or a wrapper
    of one); resets the env (seed 0) to read its start."""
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
        nozzle = scene.nozzle_frame
        for s in min_jerk(times):
            position, quat, tool = pose(float(s), 1.0, np.zeros(3))
            if tool is not None:       # the tool's own path, for the robot's nozzle
                targets.append((nozzle, tool[0], None, tool[1]))
            else:                      # the object's displacement and turn, from where it is held
                turn = rotation_matrix(quat) @ start_rot.T
                targets.append((held, held_pos + (position - start_pos), turn @ held_rot, None))
        source = f"the {spec.name!r} demonstrator's nominal repetition"
    else:
        names = list(base.reference.names)
        if not set(SPATIAL) <= set(names):
            raise UserError(f"replay: the action {spec.name!r} has no scripted demonstrator and its "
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
    return Imitation(genome, np.array(position_errors), np.array(angle_errors), source)
