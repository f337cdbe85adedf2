"""Scripted demonstrations of the paper's four actions, recorded by the camera.

We have no Kinect recordings of MOVE, ROTATE, WAX and PAINT, so a scripted
demonstrator performs them in the scene while the robot's arm hangs out of the
way, and the simulated Kinect records the object's features at 30 Hz:

* ``move``: the object displaced 30 cm in a straight line (to the robot's right);
* ``rotate``: the object turned 90 degrees about its centre, on the axis the
  robot's wrist turns about in the home pose (roughly the camera's line of sight);
* ``wax``: the object's centre moved once around a circle of 30 cm diameter in
  the vertical plane facing the camera, orientation fixed;
* ``paint``: the canvas on the table painted by a marker sweeping over it in
  rows, until almost all of it is blue.

The demonstrator holds the object rigidly (its pose is set, then the scene's
kinematics computed) and its own hand is not seen. Every repetition varies as
a person's would (:class:`HumanVariability`): duration, speed profile,
amplitude, start position and a small tremor, all drawn from the Generator
passed in, so a seed reproduces a set of demonstrations exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from ..world.camera import DepthCamera, KinectNoise
from ..world.features import FEATURES, ObjectSensor
from ..world.paint import Painter
from ..resources import asset_path
from ..core.trajectory import FeatureTrajectory

__all__ = ["ACTIONS", "ARM_JOINTS", "TRACKED_BODY", "HumanVariability", "Demonstrator", "record_demos",
           "load_scene"]

ACTIONS = ("move", "rotate", "wax", "paint")
#: The robot's right-arm joints (assets/teo_arm.xml), shoulder to wrist.
ARM_JOINTS = ("shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow_pitch", "wrist_yaw",
              "wrist_pitch")
#: The body whose features each action is about.
TRACKED_BODY = {"move": "object", "rotate": "object", "wax": "object", "paint": "canvas"}
#: Frames per second of the demonstrations' recordings (the Kinect's rate).
RATE = 30.0
MOVE_DISTANCE = 0.30        # m
MOVE_DIRECTION = (0.0, -1.0, 0.0)
ROTATE_ANGLE = 90.0         # degrees
WAX_DIAMETER = 0.30         # m
PAINT_HOVER = 0.002         # m, the tip above the tiles' top while painting
#: Where the object waits on the table while the canvas is painted.
PARKED_OBJECT = (0.80, 0.30, 0.775)


def load_scene() -> mujoco.MjModel:
    """A fresh model of ``assets/scene.xml`` (fresh, since painting changes it)."""
    return mujoco.MjModel.from_xml_path(str(asset_path("scene.xml")))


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


def min_jerk(x: np.ndarray) -> np.ndarray:
    """The minimum-jerk progress profile on [0, 1]."""
    return x ** 3 * (10 - 15 * x + 6 * x * x)


class Demonstrator:
    """Performs one action in its own copy of the scene and records it.

    Args:
        action: one of :data:`ACTIONS`.
        width, height, backend, noise: the camera's (see :class:`DepthCamera`).
        features: the features recorded (default: all eight).
        rate: frames per second.
        variability: a :class:`HumanVariability`.
    """

    def __init__(self, action: str, *, width: int = 160, height: int = 120,
                 backend: str = "raycast", noise: KinectNoise | None = None,
                 features=FEATURES, rate: float = RATE,
                 variability: HumanVariability = HumanVariability()):
        if action not in ACTIONS:
            raise ValueError(f"unknown action {action!r}; choose one of {ACTIONS}")
        self.action = action
        self.rate = rate
        self.variability = variability
        self.model = load_scene()
        self.data = mujoco.MjData(self.model)
        # a noisy camera draws from a Generator seeded per performance (see perform)
        self.camera = DepthCamera(self.model, "kinect", width, height, backend, noise,
                                  np.random.default_rng(0) if noise is not None else None)
        self.sensor = ObjectSensor(self.camera, TRACKED_BODY[action], features)
        self.painter = Painter(self.model)
        home = self.model.key("home").id
        mujoco.mj_resetDataKeyframe(self.model, self.data, home)
        adr = self.model.jnt_qposadr[self.model.joint("object_free").id]
        self._obj = slice(adr, adr + 7)
        self.home_pos = self.data.qpos[adr:adr + 3].copy()
        self.home_quat = self.data.qpos[adr + 3:adr + 7].copy()
        mujoco.mj_forward(self.model, self.data)
        j = self.model.joint("wrist_yaw").id
        self.rotate_axis = self.data.xaxis[j].copy()
        canvas = self.model.body("canvas").id
        self.canvas_pos = self.data.xpos[canvas].copy()
        self.canvas_mat = self.data.xmat[canvas].reshape(3, 3).copy()
        tiles = self.painter.tiles
        local = (self.data.geom_xpos[tiles] - self.canvas_pos) @ self.canvas_mat
        self._tile_top = float(local[0, 2] + self.model.geom_size[tiles[0], 2])
        self._tile_rows = np.unique(np.round(local[:, 1], 6))
        self._tile_span = (float(local[:, 0].min()), float(local[:, 0].max()))

    def perform(self, rng: np.random.Generator) -> FeatureTrajectory:
        """One repetition, its variations drawn from ``rng``."""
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

        times = np.arange(0.0, duration, 1.0 / self.rate)
        if duration - times[-1] > 1e-9:
            times = np.append(times, duration)
        progress = min_jerk((times / duration) ** warp)
        tremor = (np.sin(2 * math.pi * freqs[None, :] * times[:, None] + phases) / math.sqrt(3)
                  * v.tremor) @ dirs

        self._start()
        values = np.empty((len(times), len(self.sensor.features)))
        for k, (s, shake) in enumerate(zip(progress, tremor)):
            self._pose(s, amplitude, offset + shake)
            values[k], _ = self.sensor.observe(self.data)
        return FeatureTrajectory(times, values, self.sensor.features, source=f"{self.action} demo")

    # ------------------------------------------------------------ internals
    def _start(self) -> None:
        mujoco.mj_resetDataKeyframe(self.model, self.data, self.model.key("home").id)
        arm = self.model.jnt_qposadr[[self.model.joint(n).id for n in ARM_JOINTS]]
        self.data.qpos[arm] = 0.0  # the robot's arm hangs out of the way
        self.sensor.reset()
        self.painter.reset()

    def _pose(self, s: float, amplitude: float, offset: np.ndarray) -> None:
        pos, quat = self.home_pos + offset, self.home_quat.copy()
        if self.action == "move":
            pos = pos + s * amplitude * MOVE_DISTANCE * np.asarray(MOVE_DIRECTION)
        elif self.action == "rotate":
            turn = np.empty(4)
            mujoco.mju_axisAngle2Quat(turn, self.rotate_axis,
                                      math.radians(s * amplitude * ROTATE_ANGLE))
            mujoco.mju_mulQuat(quat, turn, self.home_quat)
        elif self.action == "wax":
            # a circle in the y-z plane through the start point, centred to its right
            r = amplitude * WAX_DIAMETER / 2
            phi = 2 * math.pi * s
            pos = pos + r * np.array([0.0, math.cos(phi) - 1.0, math.sin(phi)])
        else:  # paint: the object waits on the table, the tip sweeps the canvas
            pos = np.asarray(PARKED_OBJECT)
        self.data.qpos[self._obj] = np.concatenate([pos, quat])
        mujoco.mj_forward(self.model, self.data)
        if self.action == "paint":
            tip = self._paint_tip(s, amplitude, offset)
            self.painter.touch(self.data, tip)

    def _paint_tip(self, s: float, amplitude: float, offset: np.ndarray) -> np.ndarray:
        """The marker tip along a boustrophedon over the tile rows (canvas frame),
        at arc-length fraction s, scaled about the canvas centre by amplitude."""
        x0, x1 = self._tile_span
        rows = self._tile_rows
        nrows = len(rows)
        leg = s * nrows
        k = min(int(leg), nrows - 1)
        f = leg - k
        x = x0 + (x1 - x0) * (f if k % 2 == 0 else 1.0 - f)
        local = np.array([x * amplitude, rows[k] * amplitude, self._tile_top + PAINT_HOVER])
        local[:2] += offset[:2]
        local[2] += offset[2] * 0.1  # a steadier hand along the pressing direction
        return self.canvas_pos + self.canvas_mat @ local


def record_demos(action: str, n: int, seed: int, **kwargs) -> list[FeatureTrajectory]:
    """``n`` repetitions of ``action``; repetition k depends only on (seed, k)."""
    demonstrator = Demonstrator(action, **kwargs)
    # the actions draw from streams of their own: (seed, action) -> n repetitions
    streams = np.random.SeedSequence([seed, ACTIONS.index(action)]).spawn(n)
    out = []
    for k, stream in enumerate(streams):
        traj = demonstrator.perform(np.random.default_rng(stream))
        out.append(FeatureTrajectory(traj.times, traj.values, traj.names,
                                     source=f"{action}-{k + 1}"))
    return out


def paper_recognition(seed: int, n: int = 7, scale: bool = False, **kwargs):
    """The paper's recognition experiment (Sec. IV-A) on scripted demonstrations:
    ``n`` repetitions per action, the first ``n - 1`` generalized, the last the
    test query. With ``scale``, every feature is standardized with statistics
    of the training repetitions (beyond the paper). Returns the Table II (all
    features) and Table III (x, y, z) :class:`~cgda_gym.ConfusionTable`."""
    from ..core.generalization import generalize
    from ..core.recognition import FeatureScaler, confusion_table

    demos = {a: record_demos(a, n, seed, **kwargs) for a in ACTIONS}
    tables = []
    for features, name in ((None, "Table II (all features)"), (["x", "y", "z"], "Table III (x, y, z)")):
        chosen = {a: [t.select(features) for t in d] if features else d for a, d in demos.items()}
        if scale:
            scaler = FeatureScaler().fit([t for d in chosen.values() for t in d[:-1]])
            chosen = {a: [scaler.transform(t) for t in d] for a, d in chosen.items()}
        refs = {a: generalize(d[:-1]) for a, d in chosen.items()}
        tests = [(a, d[-1]) for a, d in chosen.items()]
        title = f"{name}, {'standardized' if scale else 'raw'} features, seed {seed}"
        tables.append(confusion_table(tests, refs, title=title))
    return tuple(tables)
