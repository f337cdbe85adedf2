"""The simulated world: one place owns the scene's model, its data and the
named parts code refers to (dm_control's ``Physics``).

``assets/scene.xml`` holds a TEO-like arm with one position actuator per arm
joint, the tracked object (free joint ``object_free``, welded in the hand by
the equality ``grasp``, or held still by ``fixture``; paint tiles over its
faces), the spray nozzle on the back of the hand (site ``nozzle``) and the
Kinect. The arm's joints are read from the model: the joints its
actuators drive, in actuator order; its tracked points (:data:`ARM_POINTS`)
are sites. A robot (:mod:`~cgda_gym.world.robot`) may be another scene
file of cgda's with another arm (``scene_other_arm.xml``; both share
``world.xml`` and ``hand.xml``), or any MuJoCo arm a robot file names,
composed into ``world.xml`` (:mod:`~cgda_gym.world.compose`).
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import cached_property

import mujoco
import numpy as np

from ..errors import UserError
from ..resources import asset_path
from .kinematics import BodyFrame, frame_in_body
from .robot import ROBOTS, Robot, get_robot

__all__ = ["Scene", "load_model", "robot_of", "ARM_POINTS"]

#: The arm's points a skeleton tracker follows, shoulder to hand tip (the
#: model's sites ``shoulder_point`` ... ``hand_point``).
ARM_POINTS = ("shoulder", "elbow", "wrist", "hand")


def load_model(variant=None, robot=None) -> mujoco.MjModel:
    """A fresh model of the scene (fresh, since painting changes it): the
    robot's (:mod:`~cgda_gym.world.robot`: a name, a robot file, a ``Robot``
    or None for the TEO-like arm of ``assets/scene.xml``), with a
    :mod:`~cgda_gym.world.variants` variant's obstacles (a name, a
    ``Variant`` or None for the nominal scene)."""
    from .variants import build, get_variant

    variant = get_variant(variant)
    robot = robot_of(variant, robot)
    if robot.composed:
        from .compose import compiled, compose

        spec = compose(robot)
        build(spec, variant)
        return compiled(robot, spec)
    if not variant.obstacles:
        return mujoco.MjModel.from_xml_path(str(asset_path(robot.scene)))
    spec = mujoco.MjSpec.from_file(str(asset_path(robot.scene)))
    build(spec, variant)
    return spec.compile()


def robot_of(variant, robot=None) -> Robot:
    """The robot a scene holds: ``robot`` (None: the variant's, whose
    ``scene`` may be another robot's, else the TEO-like arm); ValueError if
    the two disagree, or if the variant changes joints the robot lacks."""
    chosen = get_robot(robot)
    if variant.scene != "scene.xml":   # a variant of another robot (other-arm)
        own = next(r for r in ROBOTS if get_robot(r).scene == variant.scene)
        if robot is not None and chosen.name != own:
            raise UserError(f"the variant {variant.name!r} is the robot {own!r}; the robot "
                            f"{chosen.name!r} was given too: give one of them")
        return get_robot(own)
    if chosen.composed and variant.arm_offset:
        raise UserError(f"the variant {variant.name!r} shifts the start of TEO's joints "
                        f"({', '.join(n for n, _ in variant.arm_offset)}), which the robot "
                        f"{chosen.name!r} ({chosen.where}) does not have")
    return chosen


class Scene:
    """A model of the scene with its data, named ids and start states.

    Args:
        timestep: the physics time step, seconds (None: the model's own).
        variant: a :mod:`~cgda_gym.world.variants` variant (name, ``Variant``
            or None: the nominal scene): its obstacles are in the model, its
            start-pose offsets in :meth:`start`.
        robot: a :mod:`~cgda_gym.world.robot` robot (a built-in name, a robot
            file's path, a ``Robot``; None: the variant's, else ``teo``).

    Attributes:
        model, data: MuJoCo's.
        arm_joints: the arm's joint names, shoulder to wrist (those with an actuator).
        variant: the :class:`~cgda_gym.world.variants.Variant`.
        robot: the :class:`~cgda_gym.world.robot.Robot`.
    """

    def __init__(self, timestep: float | None = None, variant=None, robot=None):
        from .variants import get_variant

        self.variant = get_variant(variant)
        self.robot = robot_of(self.variant, robot)
        self.model = load_model(self.variant, self.robot)
        if timestep is not None:
            self.model.opt.timestep = float(timestep)
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.home = m.key("home").id
        self.arm_joints = tuple(m.joint(m.actuator_trnid[a, 0]).name for a in range(m.nu)
                                if m.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT)
        self.grasp = m.equality("grasp").id
        self.fixture = m.equality("fixture").id
        adr = m.jnt_qposadr[m.joint("object_free").id]
        self.object_qpos = slice(adr, adr + 7)
        self.nozzle_site = m.site("nozzle").id
        self.nozzle_body = int(m.site_bodyid[self.nozzle_site])
        self.hand = int(m.eq_obj1id[self.grasp])

    @cached_property
    def arm_point_sites(self) -> np.ndarray:
        """The ids of the sites of :data:`ARM_POINTS` (cgda's own robots have them)."""
        try:
            return np.array([self.model.site(f"{point}_point").id for point in ARM_POINTS])
        except KeyError:
            raise UserError(f"the robot {self.robot.name!r} has no sites "
                            f"{', '.join(p + '_point' for p in ARM_POINTS)}: its arm's points "
                            "cannot be tracked (the demonstrator's arm is TEO's)") from None

    # ------------------------------------------------------------ names
    def action_joints(self, joints: Sequence[str]) -> tuple[str, ...]:
        """The joints an action that names ``joints`` drives here: those
        (checked) and the variant's extra ones on cgda's own robots; every
        driven joint of a robot file's robot (an action's joints are TEO's)."""
        if self.robot.composed:
            return self.robot.joints
        return self.check_joints(self.variant.joints_of(self.check_joints(joints)))

    def check_joints(self, joints: Sequence[str], where: str = "joints") -> tuple[str, ...]:
        """``joints`` as a tuple, or ValueError unless they are distinct arm joints."""
        joints = tuple(joints)
        bad = [j for j in joints if j not in self.arm_joints]
        if bad or not joints or len(set(joints)) != len(joints):
            raise UserError(f"{where} must be distinct arm joints from {self.arm_joints}, got {joints}")
        return joints

    def actuators(self, joints: Sequence[str]) -> np.ndarray:
        """The ids of the position actuators of ``joints`` (named like them)."""
        return np.array([self.model.actuator(j).id for j in joints], dtype=np.intp)

    def qpos_indices(self, joints: Sequence[str]) -> np.ndarray:
        return np.array([self.model.jnt_qposadr[self.model.joint(j).id] for j in joints])

    def joint_ranges(self, joints: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
        ids = [self.model.joint(j).id for j in joints]
        return self.model.jnt_range[ids, 0].copy(), self.model.jnt_range[ids, 1].copy()

    def ctrl_ranges(self, joints: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
        ids = self.actuators(joints)
        return self.model.actuator_ctrlrange[ids, 0].copy(), self.model.actuator_ctrlrange[ids, 1].copy()

    def home_ctrl(self, joints: Sequence[str], start=None) -> np.ndarray:
        """The actuators' targets of ``joints`` in the ``home`` keyframe, or
        at the start of ``start`` (a :class:`~cgda_gym.task.spec.StartState`
        whose ``arm`` pose replaces some of them)."""
        ctrl = self.model.key("home").ctrl.copy()
        if start is not None and start.arm:
            names, angles = zip(*start.arm)
            ctrl[self.actuators(names)] = angles
        if self.variant.arm_offset:
            names, angles = self._shifted(ctrl[self.actuators([n for n, _ in self.variant.arm_offset])])
            ctrl[self.actuators(names)] = angles
        return ctrl[self.actuators(joints)]

    def _shifted(self, angles) -> tuple[tuple[str, ...], np.ndarray]:
        """(the variant's shifted joints, ``angles`` of theirs plus its offsets,
        within their ranges)."""
        names, offsets = zip(*self.variant.arm_offset)
        return names, np.clip(np.asarray(angles) + offsets, *self.joint_ranges(names))

    def check_start(self, start, where: str = "start") -> None:
        """ValueError unless ``start``'s arm pose names arm joints within their ranges."""
        if not start.arm:
            return
        if not self.robot.teo:
            raise UserError(f"{where}.arm is a pose of the TEO arm's joints, and the robot "
                            f"{self.robot.name!r} is another: an action that starts from "
                            "an arm pose (such as PAINT) cannot run there")
        names, angles = zip(*start.arm)
        self.check_joints(names, f"{where}.arm's joints")
        low, high = self.joint_ranges(names)
        bad = [f"{n} = {a:g} (range {lo:g} to {hi:g})"
               for n, a, lo, hi in zip(names, angles, low, high) if not lo <= a <= hi]
        if bad:
            raise UserError(f"{where}.arm outside the joints' ranges: {', '.join(bad)}")

    def object_home_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """(position, quaternion) of the object in the ``home`` keyframe."""
        qpos = self.model.key_qpos[self.home]
        return qpos[self.object_qpos.start:self.object_qpos.start + 3].copy(), \
            qpos[self.object_qpos.start + 3:self.object_qpos.stop].copy()

    def camera_pose(self, camera: str) -> tuple[np.ndarray, np.ndarray]:
        """(position, 3 x 3 orientation) of a camera fixed to the world."""
        data = mujoco.MjData(self.model)
        mujoco.mj_forward(self.model, data)
        cam = self.model.camera(camera).id
        return data.cam_xpos[cam].copy(), data.cam_xmat[cam].reshape(3, 3).copy()

    def joint_axis_at_home(self, joint: str) -> np.ndarray:
        """The world axis of ``joint`` in the ``home`` pose."""
        data = mujoco.MjData(self.model)
        mujoco.mj_resetDataKeyframe(self.model, data, self.home)
        mujoco.mj_forward(self.model, data)
        return data.xaxis[self.model.joint(joint).id].copy()

    # ------------------------------------------------------------ states
    def reset(self) -> None:
        """The ``home`` keyframe, kinematics computed."""
        mujoco.mj_resetDataKeyframe(self.model, self.data, self.home)
        mujoco.mj_forward(self.model, self.data)

    def start(self, start) -> None:
        """An episode's start (a :class:`~cgda_gym.task.spec.StartState`): the
        ``home`` keyframe; the object released and put elsewhere if asked,
        held still where it is by the fixture if asked; the arm in its start
        pose. Kinematics are not computed (the caller may change more first)."""
        mujoco.mj_resetDataKeyframe(self.model, self.data, self.home)
        if start.arm:
            names, angles = zip(*start.arm)
            self.data.qpos[self.qpos_indices(names)] = angles
            self.data.ctrl[self.actuators(names)] = angles
        if self.variant.arm_offset:
            names, angles = self._shifted(
                self.data.qpos[self.qpos_indices([n for n, _ in self.variant.arm_offset])])
            self.data.qpos[self.qpos_indices(names)] = angles
            self.data.ctrl[self.actuators(names)] = angles
            if start.grasped:   # the held object moves with the hand
                self._place_in_hand()
        if not start.grasped:
            self.data.eq_active[self.grasp] = 0
            if start.object_position is not None:  # in its home orientation
                self.data.qpos[self.object_qpos.start:self.object_qpos.start + 3] = start.object_position
            if start.fixed:
                # weld body1 = world, body2 = object: its relpose is the object's world pose
                self.model.eq_data[self.fixture, 3:10] = self.data.qpos[self.object_qpos]
                self.data.eq_active[self.fixture] = 1

    def settle(self, seconds: float = 0.5) -> None:
        """Step the physics ``seconds`` with the controls as they are, then
        set the clock to zero: the keyframe is not at rest (the grasp weld
        is soft, so the held object sags 4.6 mm in the first 0.2 s and the
        arm's joints give 0.009 rad; still to 1e-4 rad/s after 0.5 s), and an
        episode should not start with that drop in its features."""
        mujoco.mj_step(self.model, self.data, nstep=max(1, round(seconds / self.model.opt.timestep)))
        self.data.time = 0.0

    @cached_property
    def grasp_frame(self) -> BodyFrame:
        """The held object's frame in the hand, as the ``home`` keyframe has it."""
        data = self._home_kinematics
        held = int(self.model.eq_obj2id[self.grasp])
        return frame_in_body(data, self.hand, data.xpos[held], data.xmat[held])

    @cached_property
    def nozzle_frame(self) -> BodyFrame:
        """The spray nozzle's frame (its z axis the spray) in the hand."""
        data, site = self._home_kinematics, self.nozzle_site
        return frame_in_body(data, self.nozzle_body, data.site_xpos[site], data.site_xmat[site])

    @cached_property
    def _home_kinematics(self) -> mujoco.MjData:
        """A private ``MjData`` at the ``home`` keyframe, kinematics computed."""
        data = mujoco.MjData(self.model)
        mujoco.mj_resetDataKeyframe(self.model, data, self.home)
        mujoco.mj_kinematics(self.model, data)
        return data

    def _place_in_hand(self) -> None:
        """Put the object where the grasp holds it, for the arm's pose now."""
        mujoco.mj_kinematics(self.model, self.data)
        position, rotation = self.grasp_frame.pose(self.data)
        quat = np.empty(4)
        mujoco.mju_mat2Quat(quat, rotation.reshape(-1))
        self.data.qpos[self.object_qpos] = np.concatenate([position, quat])

    def hang_arm(self) -> None:
        """Every arm joint at zero, the arm hanging out of the camera's way."""
        self.data.qpos[self.qpos_indices(self.arm_joints)] = 0.0

    def place_object(self, position, quaternion) -> None:
        """Set the object's pose and compute the kinematics."""
        self.data.qpos[self.object_qpos] = np.concatenate([position, quaternion])
        mujoco.mj_forward(self.model, self.data)

    def arm_points(self) -> np.ndarray:
        """The world positions (4, 3) of :data:`ARM_POINTS` now, as a skeleton
        tracker follows them (the ``*_point`` sites)."""
        return self.data.site_xpos[self.arm_point_sites].copy()

    def nozzle(self) -> tuple[np.ndarray, np.ndarray]:
        """The spray nozzle's world position and spray direction now."""
        return self.data.site_xpos[self.nozzle_site], self.data.site_xmat[self.nozzle_site][2::3]
