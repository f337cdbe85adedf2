"""The running recognition of what ``CGDA-v0``'s camera sees, in ``info``.

Off by default: wrap the environment to turn it on. ::

    env = RecognitionInfo(gym.make("CGDA-v0", action=...), references, thresholds=thresholds)

After every ``reset`` and ``step``, ``info["recognition"]`` holds the
:class:`~cgda_gym.core.online.StreamingRecognizer`'s view of the episode's
frames so far: ``label`` (an action, ``none`` or ``undecided``),
``candidate``, ``decision`` (``[label, frames, seconds]`` or None) and each
action's open-end ``scores``. Frames are fed as the camera gives them (several
a step, at the environment's camera rate, ``1 / frame_dt``); the references'
features are read from the environment's by name.
"""

from __future__ import annotations

from collections.abc import Mapping

import gymnasium as gym

from ..core.online import StreamingRecognizer
from ..errors import UserError

__all__ = ["RecognitionInfo"]


class RecognitionInfo(gym.Wrapper):
    """Adds ``info["recognition"]`` (see the module's docstring).

    Args:
        env: a ``CGDA-v0`` environment (or a wrapper of one).
        references: action name -> :class:`~cgda_gym.Generalization`, whose
            features the environment observes (``features=`` of ``make``).
        **options: of :class:`~cgda_gym.core.online.StreamingRecognizer`
            (``thresholds``, ``gap``, ``hold``, ...).
    """

    def __init__(self, env: gym.Env, references: Mapping, **options):
        super().__init__(env)
        base = env.unwrapped
        if not hasattr(base, "frames_seen"):
            raise TypeError(f"RecognitionInfo wraps a CGDA-v0 environment, not {type(base).__name__}")
        names = next(iter(references.values())).names if references else ()
        missing = [f for f in names if f not in base.features]
        if missing:
            raise UserError(f"the references' features {list(names)} are not all observed: the "
                            f"environment has {list(base.features)}; make it with "
                            f"features={list(names)!r} or more")
        self._columns = [list(base.features).index(f) for f in names]
        rate = 1.0 / base.frame_dt
        self.recognizer = StreamingRecognizer(references, rate=rate, **options)
        self._fed = 0

    def _feed(self, info: dict) -> dict:
        times, values = self.env.unwrapped.frames_seen
        state = None
        for k in range(self._fed, len(times)):
            state = self.recognizer.update(values[k, self._columns], float(times[k]))
        self._fed = len(times)
        if state is None and self.recognizer.history:
            state = self.recognizer.history[-1]
        info["recognition"] = None if state is None else {
            "label": state.label, "candidate": state.candidate,
            "decision": None if self.recognizer.decision is None else list(self.recognizer.decision),
            "scores": dict(state.scores)}
        return info

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self.recognizer.reset()
        self._fed = 0
        return obs, self._feed(info)

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        return obs, reward, terminated, truncated, self._feed(info)
