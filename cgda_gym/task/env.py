"""``CGDA-v0``: reproduce an action's effect on an object, watched by a depth camera."""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from operator import attrgetter

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium.utils import EzPickle

from ..core.feature_space import FEATURE_BOUNDS
from ..core.trajectory import FeatureTrajectory
from ..errors import UserError
from .reward import EpisodeDiscrepancy, discrepancy_bound, reward
from .settings import EnvSettings, Timing
from .spec import ActionSpec
from .world import SceneRenderer, World

__all__ = ["CGDAEnv", "FEATURE_BOUNDS"]

class CGDAEnv(gym.Env, EzPickle):
    """
    ## Description
    Continuous Goal-Directed Actions (Morante et al., ICRA 2014): a humanoid's right
    arm must reproduce the *effect* a demonstrated action had on an object, as a
    Kinect-like depth camera sees it. The camera samples the tracked object's
    features (3-D centroid, area, HSV colour, main-axis angle; see
    `cgda_gym.world.features`) while the arm moves, and the episode's score is the
    paper's discrepancy D: per-feature dynamic time warping of the observed
    feature trajectory against the action's generalized trajectory, each
    normalized by N + M, summed. The action is an `ActionSpec`
    (`cgda_gym.task.spec`): its reference, default features and joints, tracked
    body and start state. Built-in actions (`cgda_gym.task.actions`): `move`
    (the object 30 cm to the robot's right), `rotate` (90 degrees), `wax` (a
    30 cm circle), and `paint` (spray the object, held still, blue); their
    references are generalized from scripted demonstrations
    (`cgda_gym.task.references`). `cgda_gym.register_action` adds yours.

    ## Action Space
    `Box(-1, 1, (len(joints),), float32)`: the next waypoint, a target position
    for each driven joint, scaled linearly from [-1, 1] to the joint's range. The
    position actuators' targets move linearly from the previous waypoint to this
    one over the waypoint's duration (updated at the camera's rate); joints not
    driven hold their `home` position.

    ## Observation Space
    `Box(float32)` of size 2 F + J + 1, for F = `len(features)` and J = `len(joints)`:

    | Index | Observation | Min | Max | Unit |
    |-------|-------------|-----|-----|------|
    | 0 to F-1 | the object's features seen in this step's last frame | see `FEATURE_BOUNDS` | | feature units |
    | F to 2F-1 | the reference's features at the end of the next waypoint | see `FEATURE_BOUNDS` | | feature units |
    | 2F to 2F+J-1 | the driven joints' positions | joint range min | joint range max | rad |
    | 2F+J | phase: the fraction of the episode's waypoints done | 0 | 1 | 1 |

    Feature units: x, y, z in metres (world frame); area in pixels of a 640 x 480
    image; hue in degrees; saturation and value in [0, 1]; angle in degrees,
    unwrapped over the episode. Values are clipped into `FEATURE_BOUNDS`.

    ## Rewards
    With `reward_mode="dense"`, each step's reward is `-(D_t - D_{t-1})`, where
    D_t is the objective of the trajectory observed so far against the
    reference sampled at the same normalized times (D_0 = 0): the return of an
    episode is exactly -D. With `reward_mode="sparse"` every reward is 0 but
    the last, which is -D; an objective other than the paper's is then
    computed at the episode's end only (`info["objective"]` is 0 before),
    which is what the batch evaluator uses. `info["reward_terms"]` holds the
    reward's parts.
    D is the `objective`'s value, judged by `env.judge` (a
    `cgda_gym.task.judge.Judge`; the objectives are defined in
    `cgda_gym.task.objectives`): by default (`"paper"`) the paper's
    per-feature discrepancy, so that results on `CGDA-v0` stay comparable;
    `"human-level+excess"` is what `cgda execute` optimizes, each measure of
    the score held to the held-out human repetition's.
    `info["discrepancy"]` is always the paper's D so far,
    `info["objective"]` the objective's; `env.judge.score(info["trajectory"])`
    gives every measure of the score at the episode's end. In a variant with
    obstacles, `info["obstacle_frames"]` counts the camera frames so far at
    whose end the arm (or the object) touches one: the score sees the effect
    alone, and an execution may reach it by leaning on the obstacle.

    ## Starting State
    The `home` keyframe: arm bent, the object welded in the hand, its paint
    tiles clean; an action's `StartState` may release the object, put it
    elsewhere, hold it still and start the arm in its own pose (`paint`: the
    object is held 4.6 cm from its home place, the arm starts with the spray
    nozzle on the back of its hand aimed at it, and only actions with
    `paints=True` paint). With `reset_noise_scale` > 0 the driven joints start
    uniformly within that many radians of that pose. The physics then runs
    0.5 s with the arm held there, so the episode starts at rest (the held
    object sags 4.6 mm in the soft grasp otherwise, in its first frames).

    ## Episode End
    ### Termination
    After `n_waypoints` steps, or when the simulation goes unstable (a MuJoCo
    bad-state warning or a non-finite state): then `info["unstable"]` is True
    and the episode's discrepancy is `env.unstable_discrepancy.sum()` (for
    the other objectives, their value with every local cost and error at
    that bound: `env.judge.objective_bound`), the sum
    over features of (high - low) of `FEATURE_BOUNDS`. Since the features that
    enter D are clipped into those bounds, that is more than any finite
    episode's D (each feature's D is at most (N + M - 1) / (N + M) of its
    range); the rewards still sum to -D. A blow-up is an outcome of the
    actions, not a time limit, so it terminates: a bootstrapping agent does
    not value the blown-up state as if the episode went on.
    ### Truncation
    Never: no time limit is added by the registration, the episode length is fixed.

    ## Arguments
    `gymnasium.make("CGDA-v0", action="rotate", reward_mode="sparse")`

    | Parameter | Type | Default | Description |
    |-----------|------|---------|-------------|
    | `action` | **ActionSpec or str** | `"wax"` | an `ActionSpec`, a registered action's name (`move`, `rotate`, `wax`, `paint`, yours), a spec file (.toml, .json) or a saved `Generalization` (.npz) |
    | `features` | **tuple[str] or None** | `None` | features observed and compared; None: the spec's (wax: x, y, z) |
    | `joints` | **tuple[str] or None** | `None` | arm joints driven; None: the spec's (wax: shoulder_pitch, shoulder_roll, elbow_pitch) |
    | `n_waypoints` | **int** | `10` | waypoints (steps) per episode |
    | `camera_backend` | **str** | `"raycast"` | `"raycast"` or `"opengl"` |
    | `camera_resolution` | **tuple[int, int]** | `(160, 120)` | camera width and height, pixels |
    | `camera_noise` | **bool** | `False` | Kinect-like depth noise (`cgda_gym.world.camera.KinectNoise`), drawn from `np_random` |
    | `sample_rate` | **float** | `10.0` | camera frames per second during the motion |
    | `timestep` | **float** | `0.01` | physics time step, seconds |
    | `reward_mode` | **str** | `"dense"` | `"dense"` or `"sparse"` |
    | `reset_noise_scale` | **float** | `0.0` | uniform noise on the driven joints' start, radians |
    | `ground_truth` | **bool** | `False` | also compute `info["features_true"]` from the simulator's state (about +45 % per episode) |
    | `tracked_body` | **str or None** | `None` | the body whose features count; None: the spec's (`object`) |
    | `render_mode` | **str or None** | `None` | `"rgb_array"` or `"depth_array"` (metres): a frame of the current state, so a video plays at one frame per waypoint; `"rgb_array_list"` or `"depth_array_list"`: every camera frame since the last `render()`, at `metadata["render_fps"]` = `sample_rate` (true to the simulation) |
    | `render_resolution` | **tuple[int, int]** | `(480, 360)` | width and height of rendered frames |
    | `camera_name` | **str** | `"overview"` | the camera rendered: `"overview"` (robot, table and camera), `"closeup"` (follows the object) or `"kinect"` (what the depth camera sees) |
    | `objective` | **str** | `"paper"` | what the return is minus: `"paper"` (D), `"human-level+excess"` (what `cgda execute` optimizes), `"human-level"`, `"dependent"`, `"paper+dependent"`, `"human-units"` or `"goal-only"` (the first and last frames alone; see Rewards) |
    | `obstacle_cost` | **float** | `0.0` | (0 to 1e6) added to the objective: this times the share of the episode's camera frames that end with the arm or the object touching an obstacle (`info["obstacle_frames"]` of them); 0: the objective sees the effect alone. The score (`env.judge`) never sees it |
    | `variant` | **str or None** | `None` | a scene variant (`cgda_gym.world.variants`, `cgda variants`): `"blocked"` (a box in the elbow's way; every action also drives the shoulder's yaw), `"shifted-start"` (the arm starts elsewhere), `"other-arm"` (a seven-joint arm of other link lengths; not PAINT); None: the nominal scene. The reference stays the demonstrations' |
    | `robot` | **str, path or None** | `None` | the robot (`cgda_gym.world.robot`, `cgda robots`): `"teo"` (the TEO-like arm the demonstrations were made with), `"other-arm"`, or a robot file (.toml) naming any MuJoCo arm; None: the spec's, else `"teo"`. A robot file's robot drives all its joints (`joints` its `[joints] drive`) |

    ## Version History
    From cgda-gym 0.14 a change to the reward, observation or dynamics gets
    a new id (`CGDA-v1`): for the same arguments, seed and actions, the
    observations, rewards and `info["objective"]` stay 0.13's (eleven pinned
    episodes, relative 1e-5: `tests/test_pinned.py`). Before, the id stayed
    `v0` while rewards changed (below; CHANGELOG.md).
    * v0 (cgda-gym 0.12): `robot` (a built-in name or a robot file; the
      default robot's episodes are bit for bit 0.11's).
    * v0 (cgda-gym 0.10): `objective="human-level+excess"` also pays the
      excess of the score's new measures, the time error and the largest gap
      of the displacements per feature (`env.judge.score`); the default
      reward (`"paper"`) and every other objective are unchanged.
    * v0 (cgda-gym 0.9): `variant="blocked"`'s box is 30 cm long (was 18)
      and stands 2 cm nearer the arm, so that it holds the forearm as well as
      the elbow (rewards in the other scenes unchanged); `obstacle_cost`
      (its default, 0, changes nothing).
    * v0 (cgda-gym 0.8): a waypoint's frames run in one compiled call without
      the GIL (`cgda_gym.world.engine`; episodes bit for bit the frame loop's,
      which PAINT and the `"..._list"` render modes keep); with
      `reward_mode="sparse"` an objective other than `"paper"` is computed at
      the episode's end only (`info["objective"]` 0 before; rewards unchanged).
    * v0 (cgda-gym 0.7): `variant="other-arm"` (another robot; rewards in
      the other scenes unchanged).
    * v0 (cgda-gym 0.6): an episode starts settled, after 0.5 s of physics
      holding the start pose (every reward changes a little: the held
      object no longer sags 4.6 mm in its first frames);
      `objective="human-level+excess"`.
    * v0 (cgda-gym 0.5): `objective="human-level"`; `env.judge` (the
      reference and the yardstick at the frames, the objective, the score)
      replaces `env.human_units` and `env.human_samples()`; the shipped
      references are anchored at the demonstrations' mean first and last
      frames (every reward changes a little; PAINT's most); the human
      objectives' units are floored at half of each feature's sensor
      floor (were 1e-9 of its range); `camera_name` (`"overview"`,
      `"closeup"`, `"kinect"`) and the render modes `"rgb_array_list"` and
      `"depth_array_list"` (every camera frame, `render_fps` = `sample_rate`).
    * v0 (cgda-gym 0.4): `objective="human-units"` and `env.human_units`
      (nothing else changes).
    * v0 (cgda-gym 0.3): the `objective` argument (its default, `"paper"`,
      keeps 0.2's reward) and `info["objective"]`; PAINT's arm starts with
      the nozzle aimed at the object and drives five joints (0.2: from home,
      three).
    * v0 (cgda-gym 0.2): the action is an `ActionSpec` (a name, a spec or a
      file); an unstable simulation terminates the episode (it truncated it)
      with D = the sum of the features' ranges (it was 100, which ordinary
      ROTATE and area-only episodes exceed); the features entering D are
      clipped into `FEATURE_BOUNDS` like the observations; `ground_truth`
      defaults to False; `step()` before `reset()` is refused.
    * v0 (cgda-gym 0.1): initial version.
    """

    metadata = {"render_modes": ["rgb_array", "depth_array", "rgb_array_list", "depth_array_list"],
                "render_fps": 10}

    def __init__(self, action: ActionSpec | str = "wax", features: Sequence[str] | None = None,
                 joints: Sequence[str] | None = None, n_waypoints: int = 10,
                 camera_backend: str = "raycast", camera_resolution: tuple[int, int] = (160, 120),
                 camera_noise: bool = False, sample_rate: float = 10.0, timestep: float = 0.01,
                 reward_mode: str = "dense", reset_noise_scale: float = 0.0,
                 ground_truth: bool = False, tracked_body: str | None = None,
                 render_mode: str | None = None, render_resolution: tuple[int, int] = (480, 360),
                 objective: str = "paper", camera_name: str = "overview", variant: str | None = None,
                 obstacle_cost: float = 0.0, robot: str | os.PathLike | None = None):
        args = (action, features, joints, n_waypoints, camera_backend, camera_resolution, camera_noise,
                sample_rate, timestep, reward_mode, reset_noise_scale, ground_truth, tracked_body, render_mode,
                render_resolution, objective, camera_name, variant, obstacle_cost, robot)
        EzPickle.__init__(self, *args)
        #: The checked arguments (:class:`~cgda_gym.task.settings.EnvSettings`).
        self.settings = s = EnvSettings.checked(*args, render_modes=self.metadata["render_modes"])
        self.render_mode = render_mode
        #: The simulated world (:class:`~cgda_gym.task.world.World`): scene, joints, camera, sensor, spray.
        self.world = w = World.build(s)
        self._actuators, self._qpos_idx = w.actuators, w.qpos_indices
        self._low, self._high = w.ctrl_low, w.ctrl_high
        #: An episode's clock (:class:`~cgda_gym.task.settings.Timing`).
        self.timing = t = Timing.of(s, w.scene.model.opt.timestep)
        w.check_view(camera_name, render_resolution)
        self._f_bounds = f_low, f_high = s.feature_bounds
        #: What an episode is judged by (:class:`~cgda_gym.task.judge.Judge`):
        #: the reference and the yardstick at the frames, the objective, the score.
        self.judge = s.judge(t)
        #: The reference sampled at the frames' normalized times, within the
        #: features' bounds: what D compares against.
        self.reference_samples = self.judge.reference_samples
        #: Per feature, a D above any finite episode's: an unstable episode's.
        self.unstable_discrepancy = discrepancy_bound(f_low, f_high)
        self._running_d = EpisodeDiscrepancy(self.reference_samples)
        self.observation_space, self.action_space = w.spaces(self._f_bounds)
        self._renderer = None if render_mode is None else SceneRenderer(
            w.scene, s.camera_name, s.render_resolution, render_mode.startswith("depth_array"))
        # "rgb_array": a frame per step, so RecordVideo plays at the waypoints' pace;
        # "..._list": a frame per camera frame (render() returns those since its last call)
        listed = render_mode is not None and render_mode.endswith("_list")
        self._rendered = [] if listed else None
        self.metadata = {**self.metadata, "render_fps": 1.0 / (
            t.frame_dt if listed else t.frames_per_waypoint * t.frame_dt)}
        self._observed = np.zeros((len(t.sample_times), len(s.features)))
        self._frames = self._obstacle_frames = 0
        self._waypoint, self._unstable = s.n_waypoints, False  # step() before reset() is refused
        # frames with nothing for Python between the physics and the sensor run compiled
        self._engine = w.frame_engine(t.steps_per_frame, self._f_bounds, listed)

    # ------------------------------------------------------------ its parts' attributes
    action_spec = property(attrgetter("settings.spec"), doc="The action's :class:`ActionSpec`.")
    features = property(attrgetter("settings.features"), doc="The features observed and compared, in order.")
    reference = property(attrgetter("settings.spec.generalization"), doc="The action's reference.")
    n_waypoints = property(attrgetter("settings.n_waypoints"), doc="Waypoints (steps) per episode.")
    reward_mode = property(attrgetter("settings.reward_mode"), doc='"dense" or "sparse".')
    objective = property(attrgetter("settings.objective"), doc="What the return is minus.")
    obstacle_cost = property(attrgetter("settings.obstacle_cost"), doc="The objective's cost of obstacles.")
    reset_noise_scale = property(attrgetter("settings.reset_noise_scale"), doc="Start noise, radians.")
    ground_truth = property(attrgetter("settings.ground_truth"), doc='Whether info has "features_true".')
    render_resolution = property(attrgetter("settings.render_resolution"), doc="Rendered (width, height).")
    camera_name = property(attrgetter("settings.camera_name"), doc="The camera rendered.")
    scene = property(attrgetter("world.scene"), doc="The :class:`~cgda_gym.world.scene.Scene`.")
    joints = property(attrgetter("world.joints"), doc="The driven joints, in order.")
    painter = property(attrgetter("world.painter"), doc="The spray, or None.")
    camera = property(attrgetter("world.camera"), doc="The depth camera.")
    sensor = property(attrgetter("world.sensor"), doc="The tracked body's object sensor.")
    variant = property(attrgetter("world.scene.variant.name"), doc="The scene variant's name.")
    robot = property(attrgetter("world.scene.robot.name"), doc="The robot's name.")
    steps_per_frame = property(attrgetter("timing.steps_per_frame"), doc="Physics steps per camera frame.")
    frame_dt = property(attrgetter("timing.frame_dt"), doc="Seconds per camera frame.")
    frames_per_waypoint = property(attrgetter("timing.frames_per_waypoint"), doc="Camera frames per waypoint.")
    sample_times = property(attrgetter("timing.sample_times"), doc="The frames' times from the reset, seconds.")
    model = property(attrgetter("world.scene.model"), doc="The scene's ``mujoco.MjModel``.")
    data = property(attrgetter("world.scene.data"), doc="The scene's ``mujoco.MjData``.")
    action_name = property(attrgetter("settings.spec.name"), doc="The action's name.")

    @property
    def frames_seen(self) -> tuple[np.ndarray, np.ndarray]:
        """``(times, features)`` of the camera's frames so far this episode
        (seconds from the reset; one row per frame, :attr:`features` in
        order): read-only views, valid until the next step or reset."""
        times, values = self.sample_times[:self._frames], self._observed[:self._frames]
        times.flags.writeable = values.flags.writeable = False
        return times, values

    # ------------------------------------------------------------ gymnasium
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if options:
            raise UserError(f"CGDA-v0's reset takes no options (its start is the action's), got {options!r}")
        super().reset(seed=seed)
        self.scene.start(self.action_spec.start)
        if self.reset_noise_scale > 0:
            noise = self.np_random.uniform(-self.reset_noise_scale, self.reset_noise_scale, len(self.joints))
            self.data.qpos[self._qpos_idx] = np.clip(self.data.qpos[self._qpos_idx] + noise,
                                                     *self.world.joint_bounds)
            self.data.ctrl[self._actuators] = self.data.qpos[self._qpos_idx]
        self.world.settle(self.action_spec.name, keep=self.reset_noise_scale == 0)
        if self.painter is not None:
            self.painter.reset()
        self.sensor.reset()
        if self.camera.noise is not None:
            self.camera.rng = self.np_random
        self._target = self.data.ctrl[self._actuators].copy()
        self._observed[:] = 0.0
        self._frames = 0
        self._running_d.reset()
        self._waypoint = 0
        self._d = self._value = 0.0
        self._unstable = False
        self._obstacle_frames = 0
        self._warnings = self.world.bad_state_count()
        visible = self._sample()
        if self._rendered is not None:
            self._rendered[:] = [self._renderer.frame()]
        self.world.check_visible(visible, self.action_spec.name)
        return self._obs(), self._info(visible, 0, np.zeros(len(self.features)))

    def step(self, action):
        if self._waypoint >= self.n_waypoints or self._unstable:
            raise RuntimeError("step() before reset() or after the episode ended: call reset()")
        target = self.world.targets(action)
        start = self._target
        # the targets of the frames k = 1..frames: start + (target - start) * (k / frames)
        frames = self.frames_per_waypoint
        ramp = start + (target - start) * (np.arange(1, frames + 1) / frames)[:, None]
        if self._compiled:   # no per-frame Python
            done, visible, touched = self._engine.run(ramp, self._observed, self._frames)
            self._frames += done
            self._obstacle_frames += touched
        else:
            visible = self._step_frames(ramp)
        # checked once per step: frames sampled after a blow-up are discarded with the episode
        self._went_unstable()
        self._target = target
        self._waypoint += 1
        previous = self._value
        terminated = done = self._waypoint >= self.n_waypoints or self._unstable
        if self._unstable:
            per_feature = self.unstable_discrepancy.copy()
            self._d = float(per_feature.sum())
            self._value = self.judge.objective_bound(per_feature) + self.obstacle_cost
        else:
            self._d, per_feature = self._running_d.update(self._observed, self._frames)
            # sparse rewards need the objective at the end only (the paper's, D, costs nothing)
            if done or self.reward_mode == "dense" or self.objective == "paper":
                self._value = self.judge.objective_value(self._observed[:self._frames], self._d, per_feature)
                if self.obstacle_cost:   # the share of the episode's frames that end touching an obstacle
                    self._value += self.obstacle_cost * self._obstacle_frames / (self.n_waypoints *
                                                                                 self.frames_per_waypoint)
        r, terms = reward(self._value, previous, self.reward_mode, done)
        info = self._info(visible, self.frames_per_waypoint * self.steps_per_frame, per_feature)
        info["reward_terms"] = terms
        if done:
            info["trajectory"] = FeatureTrajectory(self.sample_times[:self._frames],
                                                   self._observed[:self._frames].copy(),
                                                   self.features, source=f"CGDA-v0 {self.action_name}")
        return self._obs(), float(r), terminated, False, info

    def render(self):
        """The scene from ``camera_name``: "rgb_array" an (H, W, 3) uint8 image
        and "depth_array" an (H, W) float32 depth in metres, of the current
        state; the "..._list" modes every frame the camera saw since the last
        call (reset's, then one per camera frame, at ``metadata["render_fps"]``)."""
        if self.render_mode is None:
            gym.logger.warn("render() without a render_mode: pass render_mode='rgb_array' to make()")
            return None
        if self._rendered is not None:
            frames, self._rendered = self._rendered, []
            return frames
        return self._renderer.frame()

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
        self.camera.close()

    # ------------------------------------------------------------ internals
    def _step_frames(self, ramp: np.ndarray) -> bool:
        """A waypoint's frames, one per row of ``ramp`` (the driven actuators'
        targets), frame by frame in Python, where something happens between a
        frame's physics and its sensor (the spray, a rendered frame); otherwise
        :class:`FrameEngine` runs them compiled, with the same result (it
        counts an obstacle's contacts by the obstacle's contact sensor).
        Returns whether the last frame saw the object."""
        visible = False
        model, data, ctrl, actuators = self.model, self.data, self.data.ctrl, self._actuators
        nstep, sample, rendered = self.steps_per_frame, self._sample, self._rendered
        obstacles = self.world.obstacles
        for targets in ramp:
            ctrl[actuators] = targets
            mujoco.mj_step(model, data, nstep=nstep)
            visible = sample()
            if rendered is not None:
                rendered.append(self._renderer.frame())
            if obstacles and any(c.geom1 in obstacles or c.geom2 in obstacles
                                 for c in data.contact[:data.ncon]):
                self._obstacle_frames += 1
        return visible

    def _sample(self) -> bool:
        """Observe a frame into the next row of the observed features, clipped
        into their bounds."""
        data = self.scene.data
        if not math.isfinite(data.qpos.sum()):
            self._frames += 1  # this frame's features stay as they were; the episode is void
            return False
        if self.painter is not None:  # the nozzle sprays over the frame's interval
            self.painter.spray(data, *self.scene.nozzle(), self.frame_dt if self._frames else 0.0,
                               exclude_body=self.scene.nozzle_body)
        row = self._observed[self._frames]
        visible = self.sensor.observe_into(data, row)
        # np.clip's values (NaN included), without its dispatch
        np.minimum(np.maximum(row, self._f_bounds[0], out=row), self._f_bounds[1], out=row)
        self._frames += 1
        return visible

    def _went_unstable(self) -> bool:
        if self.world.blown_up(self._warnings):
            self._unstable = True
        return self._unstable

    @property
    def _compiled(self) -> bool:
        """Whether the next waypoint runs compiled (checked at every step: a
        MuJoCo callback set from Python, or an arena filling up, needs the
        frame loop, where MuJoCo's errors raise instead of ending the process)."""
        return self._engine is not None and self._engine.available()

    @property
    def _current(self) -> np.ndarray:
        """The features of the latest frame."""
        return self._observed[max(self._frames - 1, 0)]

    def _obs(self) -> np.ndarray:
        n_f, n_j = len(self.features), len(self.joints)
        nxt = min(self._waypoint + 1, self.n_waypoints) * self.frames_per_waypoint
        qpos = self.data.qpos[self._qpos_idx]
        if not np.isfinite(qpos).all():
            qpos = np.zeros(n_j)
        obs = np.empty(2 * n_f + n_j + 1, dtype=np.float32)   # each value rounded once
        obs[:n_f] = self._current
        obs[n_f:2 * n_f] = self.reference_samples[nxt]
        j_low, j_high = self.world.joint_bounds
        obs[2 * n_f:-1] = np.minimum(np.maximum(qpos, j_low), j_high)
        obs[-1] = self._waypoint / self.n_waypoints
        return obs

    def _info(self, visible: bool, physics_steps: int, per_feature: np.ndarray) -> dict:
        info = {"discrepancy": float(self._d), "discrepancy_per_feature": per_feature,
                "objective": float(self._value),
                "features": self._current.copy(),
                "object_visible": bool(visible), "physics_steps": physics_steps,
                "unstable": self._unstable}
        if self.world.obstacles:
            info["obstacle_frames"] = self._obstacle_frames
        if self.ground_truth:
            info["features_true"] = self.sensor.true_features(self.data)[0] if not self._unstable \
                else info["features"].copy()
        return info
