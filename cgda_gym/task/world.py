"""The simulated world of a ``CGDA-v0`` environment (dm_control's
``Physics`` beside its task): the scene with its driven joints, the depth
camera and the object sensor on it, the spray, the obstacles, the settled
start, an action's actuator targets, the physics' bad states and which
frames run compiled (:class:`World`, built from an environment's
:class:`~cgda_gym.task.settings.EnvSettings`); and what ``render()`` shows
(:class:`SceneRenderer`)."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from gymnasium import spaces

from ..errors import UserError
from ..world.camera import DepthCamera, KinectNoise, open_renderer
from ..world.engine import FrameEngine
from ..world.features import ObjectSensor
from ..world.paint import Painter
from ..world.scene import Scene
from ..world.variants import obstacle_geoms, obstacle_touch_sensors
from .settings import EnvSettings

__all__ = ["World", "SceneRenderer"]

#: MuJoCo's bad-state warnings (their rows of ``data.warning``)
_BAD_STATE = tuple(int(w) for w in (mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQPOS,
                                    mujoco.mjtWarning.mjWARN_BADQVEL))
#: What a settled start state holds (physics state, controls, warm start): an
#: episode from it steps exactly as one settled anew.
_START_STATE = mujoco.mjtState.mjSTATE_INTEGRATION


@dataclass(eq=False)
class World:
    """A scene and what an environment drives and watches in it (:meth:`build`).

    Attributes:
        scene: the :class:`~cgda_gym.world.scene.Scene` (model and data).
        joints: the driven joints' names.
        actuators, qpos_indices: the driven joints' position actuators and
            ``qpos`` indices, in order.
        ctrl_low, ctrl_high: the actuators' control ranges.
        joint_bounds: (low, high) of the driven joints' ranges.
        painter: the spray (:class:`~cgda_gym.world.paint.Painter`), or None
            for an action that does not paint.
        camera: the depth camera (:class:`~cgda_gym.world.camera.DepthCamera`).
        sensor: the tracked body's :class:`~cgda_gym.world.features.ObjectSensor`.
        obstacles: the ids of the variant's obstacle geoms.
        settled: the settled start state, once computed (:meth:`settle`).
    """

    scene: Scene
    joints: tuple[str, ...]
    actuators: np.ndarray
    qpos_indices: np.ndarray
    ctrl_low: np.ndarray
    ctrl_high: np.ndarray
    joint_bounds: tuple[np.ndarray, np.ndarray]
    painter: Painter | None
    camera: DepthCamera
    sensor: ObjectSensor
    obstacles: frozenset
    settled: np.ndarray | None = None

    @classmethod
    def build(cls, settings: EnvSettings) -> World:
        """The world of ``settings``: its scene (variant, robot, time step),
        joints, start checked against the scene, spray, camera and sensor."""
        s, spec = settings, settings.spec
        scene = Scene(s.timestep, s.variant, s.robot)
        joints = scene.action_joints(spec.joints) if s.joints is None else scene.check_joints(s.joints)
        scene.check_start(spec.start, f"the {spec.name!r} action's start")
        actuators, qpos_indices = scene.actuators(joints), scene.qpos_indices(joints)
        (low, high), joint_bounds = scene.ctrl_ranges(joints), scene.joint_ranges(joints)
        painter = Painter(scene.model, s.tracked_body) if spec.paints else None
        width, height = s.camera_resolution
        camera = DepthCamera(scene.model, "kinect", int(width), int(height), s.camera_backend,
                             KinectNoise() if s.camera_noise else None,
                             np.random.default_rng(0) if s.camera_noise else None)
        sensor = ObjectSensor(camera, s.tracked_body, s.features)
        return cls(scene, joints, actuators, qpos_indices, low, high, joint_bounds, painter, camera, sensor,
                   frozenset(obstacle_geoms(scene.model, scene.variant).tolist()))

    def spaces(self, feature_bounds) -> tuple[spaces.Box, spaces.Box]:
        """(observation space, action space) of ``CGDA-v0`` in this world,
        its features within ``feature_bounds``."""
        (f_low, f_high), (j_low, j_high) = feature_bounds, self.joint_bounds
        observation_space = spaces.Box(
            np.concatenate([f_low, f_low, j_low, [0.0]]).astype(np.float32),
            np.concatenate([f_high, f_high, j_high, [1.0]]).astype(np.float32), dtype=np.float32)
        return observation_space, spaces.Box(-1.0, 1.0, (len(self.joints),), dtype=np.float32)

    def check_view(self, camera_name: str, render_resolution: tuple[int, int]) -> None:
        """ValueError unless ``camera_name`` is one of the scene's cameras and
        ``render_resolution`` fits the model's offscreen buffer."""
        model = self.scene.model
        cameras = [model.camera(i).name for i in range(model.ncam)]
        if camera_name not in cameras:
            raise UserError(f"camera_name must be one of the scene's cameras {cameras}, got {camera_name!r}")
        off = (model.vis.global_.offwidth, model.vis.global_.offheight)
        if not all(1 <= v <= limit for v, limit in zip(render_resolution, off)):
            raise UserError(f"render_resolution {render_resolution[0]}x{render_resolution[1]} "
                            f"outside 1x1 to {off[0]}x{off[1]} (the model's offscreen buffer)")

    def frame_engine(self, steps_per_frame: int, bounds, frame_by_frame: bool) -> FrameEngine | None:
        """The compiled frames (:class:`~cgda_gym.world.engine.FrameEngine`,
        features clipped into ``bounds``) when nothing happens for Python
        between a frame's physics and its sensor; None (the frame loop in
        Python) for ``frame_by_frame`` (rendered frames), the spray or a
        sensor that captures frames."""
        if not (self.sensor.lean and self.painter is None and not frame_by_frame):
            return None
        scene = self.scene
        return FrameEngine(scene.model, scene.data, self.sensor, self.actuators, steps_per_frame,
                           *bounds, obstacle_touch_sensors(scene.model, scene.variant))

    def bad_state_count(self) -> int:
        """MuJoCo's bad-state warnings so far (their counters)."""
        counts = self.scene.data.warning.number
        return sum(int(counts[w]) for w in _BAD_STATE)

    def blown_up(self, warnings: int) -> bool:
        """More bad-state warnings than ``warnings``, or a non-finite state."""
        data = self.scene.data
        return self.bad_state_count() > warnings or not (
            np.isfinite(data.qpos).all() and np.isfinite(data.qvel).all())

    def settle(self, action_name: str, keep: bool) -> None:
        """Let the physics settle in the start pose set (:meth:`Scene.settle
        <cgda_gym.world.scene.Scene.settle>`), or copy the settled state kept
        from a first time; ``keep``: keep it (the same start every episode).
        UserError if the start pose of ``action_name`` blows up."""
        model, data = self.scene.model, self.scene.data
        if self.settled is not None:   # the same start every episode: settled once, then copied
            mujoco.mj_setState(model, data, self.settled, _START_STATE)
        else:
            self.scene.settle()
            if self.blown_up(0):
                raise UserError(f"the {action_name!r} action's start pose went unstable "
                                   f"while it settled (timestep {model.opt.timestep:g} s): give a "
                                   "smaller timestep, or a start pose within the joints' reach")
            if keep:   # with noise, every start is its own
                self.settled = np.empty(mujoco.mj_stateSize(model, _START_STATE))
                mujoco.mj_getState(model, data, self.settled, _START_STATE)
        mujoco.mj_forward(model, data)

    def check_visible(self, visible: bool, action_name: str) -> None:
        """ValueError unless the tracked body is ``visible`` at the start of
        ``action_name``: the features of an object the camera cannot see are
        no score."""
        if not visible:
            model, data = self.scene.model, self.scene.data
            body = model.body(model.geom_bodyid[self.sensor.geoms[0]])
            where = ", ".join(f"{v:.3g}" for v in data.xpos[body.id])
            raise UserError(f"the tracked body {body.name!r} is not visible to the camera at the "
                            f"start of the {action_name!r} action: it is at ({where}) m "
                            "in the world frame, out of the camera's view or hidden; put it where "
                            "the camera sees it (the spec's start.object_position)")

    def targets(self, action) -> np.ndarray:
        """The driven actuators' targets for ``action``, one value in [-1, 1]
        per driven joint (clipped into it), scaled linearly to their control
        ranges; ValueError unless it holds that many finite real numbers."""
        # float32 like the action space, so every path (genome, policy, vector env) gives the same D
        if np.ma.isMaskedArray(action):   # asarray would drop the mask and use the values under it
            raise UserError("action is a masked array: give plain values (what is masked has no angle)")
        action, shape = np.asarray(action), (len(self.joints),)
        if action.dtype.kind not in "iuf":  # complex: its imaginary part would be dropped; bools are no angles
            raise UserError(f"action must hold real numbers, got dtype {action.dtype}")
        if action.shape != shape:
            raise UserError(f"action must have shape {shape}, got {action.shape}")
        if not np.isfinite(action).all():
            raise UserError(f"action holds a non-finite value: {action}")
        # clipped first, so that a finite action beyond float32's range is not taken for inf
        action = np.minimum(np.maximum(action, -1.0), 1.0).astype(np.float32).astype(np.float64)
        return self.ctrl_low + (action + 1.0) / 2.0 * (self.ctrl_high - self.ctrl_low)


class SceneRenderer:
    """What ``render()`` shows: the scene from one of its cameras, an RGB
    image or (``depth``) a depth in metres; MuJoCo's renderer is made for
    the first frame."""

    def __init__(self, scene: Scene, camera_name: str, resolution: tuple[int, int], depth: bool):
        self.scene, self.camera_name, self.resolution, self.depth = scene, camera_name, resolution, depth
        self._renderer = None

    def frame(self) -> np.ndarray:
        """The current state: (H, W, 3) uint8, or (H, W) float32 metres."""
        if self._renderer is None:
            width, height = self.resolution
            self._renderer = open_renderer(self.scene.model, width, height)
        r = self._renderer
        r.update_scene(self.scene.data, camera=self.camera_name)
        if self.depth:
            r.enable_depth_rendering()
            frame = r.render().copy()
            r.disable_depth_rendering()
            return frame
        return r.render().copy()

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
