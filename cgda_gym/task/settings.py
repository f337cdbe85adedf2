"""What a ``CGDA-v0`` environment is set to, fixed for its life (pycma's
parameters apart from its state): its arguments checked once
(:class:`EnvSettings`) and an episode's clock (:class:`Timing`).
:class:`~cgda_gym.task.env.CGDAEnv` composes them with its world
(:class:`~cgda_gym.task.world.World`) and its judge."""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..core.feature_space import FEATURE_BOUNDS, check_features
from ..errors import UserError
from ..validation import check_float, check_int, check_names
from .objectives import get_objective
from .reward import REWARD_MODES
from .registry import get_action
from .spec import ActionSpec

__all__ = ["EnvSettings", "Timing", "MAX_EPISODE_FRAMES", "MAX_EPISODE_PHYSICS_STEPS", "MAX_OBSTACLE_COST"]

#: The longest episode an environment accepts, in camera frames and in physics
#: steps (the default episode: 61 frames, 600 steps): a reference of a day, a
#: billion waypoints or a frame rate of one per decade are refused, not hung on.
MAX_EPISODE_FRAMES = 10_000
MAX_EPISODE_PHYSICS_STEPS = 1_000_000
#: The largest ``obstacle_cost``: a thousand times any objective an episode
#: reaches, and far from float overflow.
MAX_OBSTACLE_COST = 1e6


@dataclass(frozen=True)
class EnvSettings:
    """``CGDA-v0``'s arguments, checked (:meth:`checked`): the fields are
    :class:`~cgda_gym.task.env.CGDAEnv`'s arguments, with ``spec`` the
    action's :class:`ActionSpec` and the spec's ``tracked_body``,
    ``variant`` and ``robot`` where none was given (``joints`` stays None:
    the robot chooses them from the spec's)."""

    spec: ActionSpec
    features: tuple[str, ...]
    joints: tuple[str, ...] | None
    n_waypoints: int
    camera_backend: str
    camera_resolution: tuple[int, int]
    camera_noise: bool
    sample_rate: float
    timestep: float
    reward_mode: str
    reset_noise_scale: float
    ground_truth: bool
    tracked_body: str
    render_mode: str | None
    render_resolution: tuple[int, int]
    objective: str
    camera_name: str
    variant: str | None
    obstacle_cost: float
    robot: str | os.PathLike | None

    @classmethod
    def checked(cls, action, features, joints, n_waypoints, camera_backend, camera_resolution,
                camera_noise, sample_rate, timestep, reward_mode, reset_noise_scale, ground_truth,
                tracked_body, render_mode, render_resolution, objective, camera_name, variant,
                obstacle_cost, robot, *, render_modes: Sequence[str]) -> EnvSettings:
        """The settings of ``CGDAEnv(...)``'s arguments (in its order), or the
        ValueError that names the first one wrong; ``render_modes``: the
        environment's."""
        spec = get_action(action)
        features = check_features(spec.features if features is None else features, "CGDAEnv")
        reference = spec.generalization
        missing = [f for f in features if f not in reference.names]
        if missing:
            raise UserError(f"features {missing} not available: the reference of "
                            f"{spec.name!r} has {reference.names}")
        if joints is not None:
            joints = check_names(joints, "joints", what="joint names", example=spec.joints)
        check_int(n_waypoints, "n_waypoints", 1)
        for name, flag in (("camera_noise", camera_noise), ("ground_truth", ground_truth)):
            if not isinstance(flag, (bool, np.bool_)):
                raise UserError(f"{name} must be True or False, got {flag!r}")
        for name, size in (("camera_resolution", camera_resolution),
                           ("render_resolution", render_resolution)):
            if isinstance(size, np.ndarray) and size.ndim == 1:   # an array of two integers is a pair
                size = size.tolist()
            if isinstance(size, (str, bytes)) or not isinstance(size, Sequence) or len(size) != 2 \
                    or not all(isinstance(v, (int, np.integer)) and not isinstance(v, bool) for v in size):
                raise UserError(f"{name} must be (width, height), two integers, got {size!r}")
        check_float(reset_noise_scale, "reset_noise_scale (radians)", 0, math.pi)
        # bounded so that the objective plus it cannot overflow to inf
        obstacle_cost = check_float(obstacle_cost, "obstacle_cost", 0, MAX_OBSTACLE_COST)
        check_float(timestep, "timestep (seconds)", above=0, maximum=1.0)
        check_float(sample_rate, "sample_rate (frames per second)", above=0, maximum=1e4)
        if tracked_body is not None and (not isinstance(tracked_body, str) or not tracked_body):
            raise UserError(f"tracked_body must be a body's name (a string) or None, got {tracked_body!r}")
        if reward_mode not in REWARD_MODES:
            raise UserError(f"reward_mode must be one of {REWARD_MODES}, got {reward_mode!r}")
        get_objective(objective)
        if not (timestep > 0 and sample_rate > 0 and 1.0 / sample_rate >= timestep):
            raise UserError(f"need timestep > 0 and sample_rate > 0 with one frame per at least "
                            f"one time step; got timestep={timestep}, sample_rate={sample_rate}")
        if render_mode is not None and render_mode not in render_modes:
            raise UserError(f"render_mode must be None or one of {render_modes}")
        return cls(spec, features, joints, int(n_waypoints), camera_backend, tuple(map(int, camera_resolution)),
                   camera_noise, sample_rate, timestep, reward_mode, float(reset_noise_scale),
                   bool(ground_truth), tracked_body or spec.tracked_body, render_mode,
                   tuple(map(int, render_resolution)), objective, camera_name,
                   spec.variant if variant is None else variant, obstacle_cost,
                   spec.robot if robot is None else robot)

    @property
    def feature_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(low, high) of :data:`FEATURE_BOUNDS` for the features, in order."""
        return (np.array([FEATURE_BOUNDS[f][0] for f in self.features]),
                np.array([FEATURE_BOUNDS[f][1] for f in self.features]))

    def judge(self, timing: Timing):
        """The :class:`~cgda_gym.task.judge.Judge` of the episodes at
        ``timing``'s frames, or a UserError naming the action and objective."""
        spec, objective = self.spec, self.objective
        try:
            return spec.judge(timing.sample_times / timing.sample_times[-1], self.features, objective)
        except UserError as err:
            raise UserError(f"CGDAEnv(action={spec.name!r}, objective={objective!r}): {err}") from None


@dataclass(frozen=True, eq=False)
class Timing:
    """An episode's clock: whole camera frames per waypoint, whole physics
    steps per frame (:meth:`of`).

    Attributes:
        steps_per_frame: physics steps per camera frame.
        frame_dt: seconds per camera frame (whole physics steps).
        frames_per_waypoint: camera frames per waypoint (step).
        sample_times: (frames,) seconds from the reset of the episode's
            camera frames, the reset's first.
    """

    steps_per_frame: int
    frame_dt: float
    frames_per_waypoint: int
    sample_times: np.ndarray

    @classmethod
    def of(cls, settings: EnvSettings, model_timestep: float) -> Timing:
        """The clock of ``settings``' episodes in a model of that time step,
        or a ValueError if an episode would be longer than
        :data:`MAX_EPISODE_FRAMES` frames or :data:`MAX_EPISODE_PHYSICS_STEPS`
        steps."""
        spec, reference, n_waypoints = settings.spec, settings.spec.generalization, settings.n_waypoints
        steps_per_frame = max(1, round(1.0 / settings.sample_rate / settings.timestep))
        frame_dt = steps_per_frame * model_timestep
        frames_per_waypoint = max(1, round(reference.duration / n_waypoints / frame_dt))
        n_frames = n_waypoints * frames_per_waypoint + 1
        if n_frames > MAX_EPISODE_FRAMES or n_frames * steps_per_frame > MAX_EPISODE_PHYSICS_STEPS:
            raise UserError(
                f"an episode of {n_waypoints} waypoints over the {spec.name!r} reference's "
                f"{reference.duration:g} s, at {1.0 / frame_dt:g} frames per second and "
                f"{steps_per_frame} physics steps per frame, would take {n_frames} camera frames "
                f"and {n_frames * steps_per_frame} physics steps; the limits are "
                f"{MAX_EPISODE_FRAMES} frames and {MAX_EPISODE_PHYSICS_STEPS} steps: use a shorter "
                "reference, fewer waypoints or a larger timestep or sample_rate")
        return cls(steps_per_frame, frame_dt, frames_per_waypoint, np.arange(n_frames) * frame_dt)
