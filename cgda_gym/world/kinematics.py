"""Inverse kinematics of the arm: the joint angles that put a frame fixed to
one of its bodies at a pose, by damped least squares on MuJoCo's Jacobians
(``mj_jac``), within the joints' ranges, the other joints held.

A :class:`BodyFrame` is a point and an orientation fixed in a body (the
object as the hand holds it, or the spray nozzle); :func:`solve` moves the
chosen joints from a start so that the frame reaches a position and,
optionally, an orientation (all three axes) or an aim (the frame's z axis
along a direction). Only kinematics are computed (``mj_kinematics``), on a
private ``MjData``: the caller's simulation is left alone.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from ..errors import UserError

__all__ = ["BodyFrame", "Solution", "solve", "frame_in_body", "rotation_matrix"]

#: Metres of position error one radian of orientation error weighs: 0.01 makes
#: 1 degree weigh 0.17 mm, so that an arm of too few joints for both keeps
#: the position (MOVE's three joints: 0.3 mm off the path, the orientation
#: 48 degrees off; at 0.05, 7 mm and 47 degrees) while one that can turn the
#: object does (ROTATE: 1.3 mm, 2.4 degrees).
ROTATION_WEIGHT = 0.01


@dataclass(frozen=True)
class BodyFrame:
    """A frame fixed in ``body``: its origin ``position`` (3,) and axes
    ``rotation`` (3, 3) in the body's frame."""

    body: int
    position: np.ndarray
    rotation: np.ndarray

    def pose(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """(world position, world rotation) of the frame in ``data``'s kinematics."""
        body_rotation = data.xmat[self.body].reshape(3, 3)
        return data.xpos[self.body] + body_rotation @ self.position, body_rotation @ self.rotation


def frame_in_body(data: mujoco.MjData, body: int, position, rotation) -> BodyFrame:
    """The frame at the world ``position`` and ``rotation`` now, fixed in ``body``."""
    body_rotation = data.xmat[body].reshape(3, 3)
    return BodyFrame(body, body_rotation.T @ (np.asarray(position) - data.xpos[body]),
                     body_rotation.T @ np.asarray(rotation).reshape(3, 3))


@dataclass(frozen=True)
class Solution:
    """The joint angles found (in the order asked) and how far the frame is
    from its target there: metres, and radians (0 without an orientation)."""

    angles: np.ndarray
    position_error: float
    angle_error: float


def rotation_matrix(quat) -> np.ndarray:
    """The 3 x 3 rotation of a unit quaternion (w, x, y, z)."""
    mat = np.empty(9)
    mujoco.mju_quat2Mat(mat, np.asarray(quat, dtype=np.float64))
    return mat.reshape(3, 3)


def _rotation_error(target: np.ndarray, now: np.ndarray) -> np.ndarray:
    """The rotation vector taking ``now`` to ``target`` (world frame)."""
    quat, error = np.empty(4), np.empty(3)
    mujoco.mju_mat2Quat(quat, (target @ now.T).reshape(-1))
    mujoco.mju_quat2Vel(error, quat, 1.0)
    return error


def solve(model: mujoco.MjModel, qpos: np.ndarray, joints: Sequence[str], frame: BodyFrame,
          position, rotation=None, aim=None, *, iterations: int = 200, damping: float = 1e-4,
          rotation_weight: float = ROTATION_WEIGHT, max_step: float = 0.1,
          tolerance: float = 1e-7) -> Solution:
    """The angles of ``joints`` (hinges) that bring ``frame`` to ``position``
    and, if given, to ``rotation`` (3, 3) or its z axis along ``aim`` (3,),
    starting from the whole configuration ``qpos`` (the other joints stay
    there). Each iteration is a damped least-squares step, at most
    ``max_step`` radians on any joint, clipped to the joints' ranges; it
    stops when a step is below ``tolerance``, and returns the angles of the
    smallest weighted error met (a target out of reach ends as near as the
    steps got, not wherever they wandered)."""
    if rotation is not None and aim is not None:
        raise UserError("solve: give a rotation or an aim, not both")
    if rotation is not None:
        rotation = np.asarray(rotation, dtype=np.float64)
    if aim is not None:
        aim = np.asarray(aim, dtype=np.float64) / np.linalg.norm(aim)

    def turn(axes: np.ndarray) -> np.ndarray | None:
        """The orientation error, a world rotation vector (None: no orientation
        asked); for an aim, the cross product that turns the z axis onto it."""
        if rotation is not None:
            return _rotation_error(rotation, axes)
        return None if aim is None else np.cross(axes[:, 2], aim)

    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    ids = [model.joint(name).id for name in joints]
    adr = np.array([model.jnt_qposadr[j] for j in ids])
    dof = np.array([model.jnt_dofadr[j] for j in ids])
    low, high = model.jnt_range[ids, 0], model.jnt_range[ids, 1]
    position = np.asarray(position, dtype=np.float64)
    jacp, jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    q = data.qpos[adr].copy()
    best, best_error = q.copy(), np.inf
    for _ in range(iterations):
        data.qpos[adr] = q
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        where, axes = frame.pose(data)
        mujoco.mj_jac(model, data, jacp, jacr, where, frame.body)
        jac, error = jacp[:, dof], position - where
        turned = turn(axes)
        if turned is not None:
            jac = np.vstack([jac, rotation_weight * jacr[:, dof]])
            error = np.concatenate([error, rotation_weight * turned])
        if np.linalg.norm(error) < best_error:
            best, best_error = q.copy(), float(np.linalg.norm(error))
        step = np.linalg.solve(jac.T @ jac + damping * np.eye(len(dof)), jac.T @ error)
        step *= min(1.0, max_step / max(np.abs(step).max(), 1e-300))
        q_next = np.clip(q + step, low, high)
        moved = np.abs(q_next - q).max()
        q = q_next
        if moved < tolerance:
            break
    q = best
    data.qpos[adr] = q
    mujoco.mj_kinematics(model, data)
    where, axes = frame.pose(data)
    angle = 0.0
    if rotation is not None:
        angle = float(np.linalg.norm(turn(axes)))
    elif aim is not None:   # the angle itself (the cross product's norm is its sine)
        angle = float(np.arccos(np.clip(np.dot(axes[:, 2], aim), -1.0, 1.0)))
    return Solution(q, float(np.linalg.norm(position - where)), angle)
