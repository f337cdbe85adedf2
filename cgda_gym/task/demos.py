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
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.feature_space import FEATURES
from ..core.trajectory import FeatureTrajectory
from ..world.camera import DepthCamera, KinectNoise
from ..world.features import ObjectSensor
from ..world.paint import Painter
from ..world.scene import Scene
from .spec import ActionSpec, get_action

__all__ = ["HumanVariability", "Demonstrator", "record_demos", "RATE"]

#: Frames per second of the demonstrations' recordings (the Kinect's rate).
RATE = 30.0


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
        action: an :class:`~cgda_gym.task.spec.ActionSpec` with a scripted
            demonstrator, or its name.
        width, height, backend, noise: the camera's (see :class:`DepthCamera`).
        features: the features recorded (default: all eight).
        rate: frames per second.
        variability: a :class:`HumanVariability`.
    """

    def __init__(self, action: ActionSpec | str, *, width: int = 160, height: int = 120,
                 backend: str = "raycast", noise: KinectNoise | None = None,
                 features=FEATURES, rate: float = RATE,
                 variability: HumanVariability = HumanVariability()):
        self.action = get_action(action)
        if self.action.demonstrator is None:
            raise ValueError(f"action {self.action.name!r} has no scripted demonstrator")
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

        self.scene.reset()
        self.scene.hang_arm()
        self.sensor.reset()
        if self.painter is not None:
            self.painter.reset()
        values = np.empty((len(times), len(self.sensor.features)))
        for k, (s, shake) in enumerate(zip(progress, tremor)):
            position, quaternion, tool = self._pose(s, amplitude, offset + shake)
            self.scene.place_object(position, quaternion)
            if tool is not None and self.painter is not None:  # sprays over the frame's interval
                self.painter.spray(self.scene.data, *tool, times[k] - times[k - 1] if k else 0.0)
            values[k], _ = self.sensor.observe(self.scene.data)
        return FeatureTrajectory(times, values, self.sensor.features, source=f"{self.action.name} demo")


def record_demos(action: ActionSpec | str, n: int, seed: int, **kwargs) -> list[FeatureTrajectory]:
    """``n`` repetitions of ``action``; repetition k depends only on (seed, k)."""
    demonstrator = Demonstrator(action, **kwargs)
    name = demonstrator.action.name
    # the actions draw from streams of their own: (seed, action) -> n repetitions
    streams = np.random.SeedSequence([seed, demonstrator.action.demo_stream()]).spawn(n)
    out = []
    for k, stream in enumerate(streams):
        traj = demonstrator.perform(np.random.default_rng(stream))
        out.append(FeatureTrajectory(traj.times, traj.values, traj.names,
                                     source=f"{name}-{k + 1}"))
    return out
