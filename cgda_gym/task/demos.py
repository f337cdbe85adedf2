"""Scripted demonstrations of an action, recorded by the camera.

We have no Kinect recordings of the paper's actions, so a scripted
demonstrator performs an action's motion (its spec's
:class:`~cgda_gym.task.spec.Demonstration`) in the scene while the robot's arm
hangs out of the way, and the simulated Kinect records the tracked body's
features at 30 Hz. The demonstrator holds the object rigidly (its pose is set,
then the scene's kinematics computed) and its own hand is not seen; a spray
nozzle the motion returns paints the object where its spray lands. Every repetition varies
as a person's would (:class:`HumanVariability`): duration, speed profile,
amplitude, start position and a small tremor, all drawn from the Generator
passed in, so a seed reproduces a set of demonstrations exactly.

With ``arm=True`` the demonstrator performs with an arm, as the paper's
person did (its Table IV): the robot's own six-joint arm, posed by inverse
kinematics frame by frame so that its hand holds the object on the
demonstrated path (PAINT: its nozzle on the spray's path and aim). The arm
is in the scene, so the camera sees it (its hand hides part of the object,
as a person's does). How the arm holds varies between repetitions as a
person's grasp does (:class:`ArmVariability`: where and how turned the
object sits in the hand, the start posture), so the wrist's and the elbow's
paths differ while the effect stays the action. :meth:`Demonstrator.perform_with_arm`
returns the arm's recording beside the object's: x, y, z of the shoulder,
elbow, wrist and hand tip (:data:`ARM_FEATURES`), world frame, metres, at
the object recording's times.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from ..core.feature_space import FEATURES
from ..core.trajectory import FeatureTrajectory
from ..errors import UserError
from ..world.camera import DepthCamera, KinectNoise
from ..world.features import ObjectSensor
from ..world.kinematics import BodyFrame, rotation_matrix, solve
from ..world.paint import Painter
from ..world.scene import ARM_POINTS, Scene
from .registry import get_action
from .spec import ActionSpec

__all__ = ["HumanVariability", "ArmVariability", "Demonstrator", "record_demos",
           "record_arm_demos", "RATE", "ARM_FEATURES"]

#: Frames per second of the demonstrations' recordings (the Kinect's rate).
RATE = 30.0
#: The columns of an arm recording: x, y, z of each of the arm's tracked
#: points, shoulder to hand tip (``shoulder_x`` ... ``hand_z``).
ARM_FEATURES = tuple(f"{point}_{axis}" for point in ARM_POINTS for axis in "xyz")
#: Past this many metres, or radians, between where the kinematics put the
#: hand's frame and the demonstrated pose, an arm performance is an error,
#: not a recording. Where a joint is at its limit the hand falls behind the
#: pose: over seeds 0 to 4, 7 repetitions of each action, the default
#: ArmVariability's worst frames are 6.3 mm and 23 degrees off (the median
#: frame: 0 mm, under 0.01 degree).
ARM_TOLERANCE = 0.01
ARM_ANGLE_TOLERANCE = 0.5


@dataclass(frozen=True)
class HumanVariability:
    """How one repetition differs from the next.

    Attributes:
        duration: range of a repetition's duration, seconds (uniform).
        amplitude: relative spread of the motion's size (uniform in 1 +- this).
        start_offset: standard deviation of the start position, metres, per axis.
        warp: range of the exponent g of the speed profile's time warp
            (progress = minimum-jerk((t / T) ** g)), sampled log-uniformly.
        tremor: amplitude of the 8 to 12 Hz hand tremor, metres.
    """

    duration: tuple[float, float] = (4.0, 8.0)
    amplitude: float = 0.08
    start_offset: float = 0.01
    warp: tuple[float, float] = (0.75, 1.33)
    tremor: float = 0.0015


@dataclass(frozen=True)
class ArmVariability:
    """How the demonstrator's arm differs from one repetition to the next.

    Attributes:
        grasp_offset: standard deviation of where the object sits in the
            hand, metres, per axis of the hand.
        grasp_turn: standard deviation of how the object is turned in the
            hand, radians, about each axis of the hand.
        posture: standard deviation of the start posture's joint angles,
            radians (where the kinematics start; it picks the arm's
            configuration where the hand's pose leaves it free, as PAINT's
            aim does about the spray's axis).
    """

    grasp_offset: float = 0.01
    grasp_turn: float = 0.15
    posture: float = 0.1

    def __post_init__(self):
        for name in ("grasp_offset", "grasp_turn", "posture"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 <= value < math.inf:
                raise UserError(f"ArmVariability.{name} must be a finite number >= 0, got {value!r}")


def min_jerk(x: np.ndarray) -> np.ndarray:
    """The minimum-jerk progress profile on [0, 1]."""
    return x ** 3 * (10 - 15 * x + 6 * x * x)


class Demonstrator:
    """Performs one action in its own copy of the scene and records it.

    Args:
        action: an :class:`~cgda_gym.task.spec.ActionSpec` with a scripted
            demonstrator, or its name.
        width, height, backend, noise: the camera's (see :class:`DepthCamera`).
        features: the features recorded (default: all eight).
        rate: frames per second.
        variability: a :class:`HumanVariability`.
        arm: perform with the robot's arm (see the module's docstring).
        arm_variability: with ``arm``, an :class:`ArmVariability`.
    """

    def __init__(self, action: ActionSpec | str, *, width: int = 160, height: int = 120,
                 backend: str = "raycast", noise: KinectNoise | None = None,
                 features=FEATURES, rate: float = RATE,
                 variability: HumanVariability = HumanVariability(), arm: bool = False,
                 arm_variability: ArmVariability = ArmVariability()):
        self.action = get_action(action)
        if self.action.demonstrator is None:
            raise UserError(f"action {self.action.name!r} has no scripted demonstrator")
        self.rate = rate
        self.variability = variability
        self.scene = Scene()
        # a noisy camera draws from a Generator seeded per performance (see perform)
        self.camera = DepthCamera(self.scene.model, "kinect", width, height, backend, noise,
                                  np.random.default_rng(0) if noise is not None else None)
        self.sensor = ObjectSensor(self.camera, self.action.tracked_body, features)
        self.painter = Painter(self.scene.model, self.action.tracked_body) if self.action.paints else None
        self.scene.reset()
        self._pose = self.action.demonstrator.motion(self.scene)
        self.arm = bool(arm)
        self.arm_variability = arm_variability
        #: with ``arm``: per frame of the last performance, metres between the
        #: hand's frame (held object or nozzle) and its demonstrated place, and
        #: radians between its orientation (or the nozzle's aim) and the pose's
        self.arm_errors = np.zeros(0)
        self.arm_angle_errors = np.zeros(0)

    def perform(self, rng: np.random.Generator) -> FeatureTrajectory:
        """One repetition, its variations drawn from ``rng`` (with ``arm``,
        the object's recording of :meth:`perform_with_arm`)."""
        return self._perform(rng)[0]

    def perform_with_arm(self, rng: np.random.Generator) -> tuple[FeatureTrajectory, FeatureTrajectory]:
        """One repetition performed with the arm: (the object's recording, the
        arm's, :data:`ARM_FEATURES` at the same times).

        Raises:
            ValueError: the demonstrator was made without ``arm=True``.
            ValueError: the arm could not follow the demonstrated path (its
                hand more than 1 cm or 0.5 rad off in some frame).
        """
        if not self.arm:
            raise UserError("perform_with_arm needs a Demonstrator(..., arm=True)")
        return self._perform(rng)

    def _perform(self, rng: np.random.Generator) -> tuple[FeatureTrajectory, FeatureTrajectory | None]:
        v = self.variability
        duration = rng.uniform(*v.duration)
        amplitude = 1.0 + rng.uniform(-v.amplitude, v.amplitude)
        warp = math.exp(rng.uniform(math.log(v.warp[0]), math.log(v.warp[1])))
        offset = rng.normal(0.0, v.start_offset, 3)
        freqs = rng.uniform(8.0, 12.0, 3)
        phases = rng.uniform(0.0, 2 * math.pi, 3)
        dirs = rng.normal(size=(3, 3))
        dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
        if self.camera.noise is not None:
            self.camera.rng = np.random.default_rng(rng.integers(2 ** 63))
        hold = self._arm_hold(rng) if self.arm else None   # drawn last: the object's draws as without

        times = np.arange(0.0, duration, 1.0 / self.rate)
        if duration - times[-1] > 1e-9:
            times = np.append(times, duration)
        progress = min_jerk((times / duration) ** warp)
        tremor = (np.sin(2 * math.pi * freqs[None, :] * times[:, None] + phases) / math.sqrt(3)
                  * v.tremor) @ dirs

        self.scene.reset()
        self.scene.hang_arm()
        self.sensor.reset()
        if self.painter is not None:
            self.painter.reset()
        values = np.empty((len(times), len(self.sensor.features)))
        points = np.empty((len(times), len(ARM_FEATURES))) if self.arm else None
        errors = np.empty((len(times), 2)) if self.arm else np.zeros((0, 2))
        for k, (s, shake) in enumerate(zip(progress, tremor)):
            position, quaternion, tool = self._pose(s, amplitude, offset + shake)
            if hold is not None:   # the arm's joints, before the kinematics are computed
                errors[k] = hold(position, quaternion, tool)
            self.scene.place_object(position, quaternion)
            if tool is not None and self.painter is not None:  # sprays over the frame's interval
                self.painter.spray(self.scene.data, *tool, times[k] - times[k - 1] if k else 0.0)
            values[k], visible = self.sensor.observe(self.scene.data)
            if not visible:   # no features to record: zeros would pass for a recording
                raise UserError(f"{self.action.name} demo: the camera "
                                f"({self.camera.intrinsics.width}x{self.camera.intrinsics.height}) "
                                f"does not see the object at t = {times[k]:.2f} s; a recording needs "
                                "it in every frame: give a larger resolution (the default is 160x120)")
            if points is not None:
                points[k] = self.scene.arm_points().reshape(-1)
        self.arm_errors, self.arm_angle_errors = errors[:, 0].copy(), errors[:, 1].copy()
        source = f"{self.action.name} demo"
        observed = FeatureTrajectory(times, values, self.sensor.features, source=source)
        if points is None:
            return observed, None
        far = ~((errors[:, 0] <= ARM_TOLERANCE) & (errors[:, 1] <= ARM_ANGLE_TOLERANCE))  # NaN is far
        if far.any():
            k = int(np.argmax(far))
            raise UserError(f"{source}: the arm cannot follow the demonstrated path: at t = "
                            f"{times[k]:.2f} s its hand is {1000 * errors[k, 0]:.1f} mm and "
                            f"{math.degrees(errors[k, 1]):.1f} degrees off (at most "
                            f"{1000 * ARM_TOLERANCE:g} mm and {math.degrees(ARM_ANGLE_TOLERANCE):.1f} "
                            "degrees); a smaller ArmVariability keeps it within reach")
        return observed, FeatureTrajectory(times, points, ARM_FEATURES, source=f"{source} (arm)")

    def _arm_hold(self, rng: np.random.Generator):
        """This repetition's grasp and start posture, drawn from ``rng``; returns
        ``hold(position, quaternion, tool)``, which poses the arm (the scene's
        qpos; kinematics not computed) for one frame of the path and returns
        how far its hand's frame is from the pose asked: (metres, radians)."""
        a, scene = self.arm_variability, self.scene
        joints = scene.arm_joints
        adr = scene.qpos_indices(joints)
        qpos = scene.model.key_qpos[scene.home].copy()
        if self.action.start.arm:
            names, angles = zip(*self.action.start.arm)
            qpos[scene.qpos_indices(names)] = angles
        low, high = scene.joint_ranges(joints)
        qpos[adr] = np.clip(qpos[adr] + rng.normal(0.0, a.posture, len(adr)), low, high)
        grasp = scene.grasp_frame
        turn = _turn(rng.normal(0.0, a.grasp_turn, 3))
        held = BodyFrame(grasp.body, grasp.position + rng.normal(0.0, a.grasp_offset, 3),
                         turn @ grasp.rotation)
        nozzle = scene.nozzle_frame

        # warm-started from the last frame's angles, 50 steps are plenty (WAX: 1.6 s
        # a repetition, was 4.6 s at solve's 200 steps; the elbow's path the same to 0.01 mm)
        steps = {"iterations": 50, "tolerance": 1e-6}

        def hold(position, quaternion, tool) -> tuple[float, float]:
            if tool is not None:     # the spray's path and aim, for the nozzle
                found = solve(scene.model, qpos, joints, nozzle, tool[0], aim=tool[1], **steps)
            else:                    # the object's pose, for the hand that holds it
                found = solve(scene.model, qpos, joints, held, position,
                              rotation=rotation_matrix(quaternion), **steps)
            qpos[adr] = found.angles
            scene.data.qpos[adr] = found.angles
            return found.position_error, found.angle_error

        return hold


def _turn(rotation_vector: np.ndarray) -> np.ndarray:
    """The 3 x 3 rotation of a rotation vector (axis times angle)."""
    quat = np.array([1.0, 0.0, 0.0, 0.0])
    mujoco.mju_quatIntegrate(quat, np.asarray(rotation_vector, dtype=np.float64), 1.0)
    return rotation_matrix(quat)


def record_demos(action: ActionSpec | str, n: int, seed: int, **kwargs) -> list[FeatureTrajectory]:
    """``n`` repetitions of ``action``; repetition k depends only on (seed, k)."""
    return [observed for observed, _ in _record(action, n, seed, False, kwargs)]


def record_arm_demos(action: ActionSpec | str, n: int, seed: int,
                     **kwargs) -> list[tuple[FeatureTrajectory, FeatureTrajectory]]:
    """``n`` repetitions of ``action`` performed with the arm: (object, arm)
    recordings each (:meth:`Demonstrator.perform_with_arm`), named ``ACTION-k``
    and ``ACTION-k-arm``; repetition k depends only on (seed, k), and its
    object path is that of :func:`record_demos`' repetition k."""
    return _record(action, n, seed, True, kwargs)


def _record(action, n: int, seed: int, arm: bool, kwargs: dict):
    demonstrator = Demonstrator(action, arm=arm, **kwargs)
    name = demonstrator.action.name
    # the actions draw from streams of their own: (seed, action) -> n repetitions
    streams = np.random.SeedSequence([seed, demonstrator.action.demo_stream()]).spawn(n)
    out = []
    for k, stream in enumerate(streams):
        label = f"{name}-{k + 1}"
        try:
            observed, points = demonstrator._perform(np.random.default_rng(stream))
        except UserError as error:
            raise UserError(f"{label} (seed {seed}): {error}") from None
        out.append((_renamed(observed, label),
                    None if points is None else _renamed(points, f"{label}-arm")))
    return out


def _renamed(trajectory: FeatureTrajectory, source: str) -> FeatureTrajectory:
    return FeatureTrajectory(trajectory.times, trajectory.values, trajectory.names, source=source)
