"""SB3's ``DummyVecEnv`` with its worlds stepped on threads
(:class:`ThreadVecEnv`): a utility shared by the task layer
(:mod:`cgda_gym.task.sb3` re-exports it) and the RL agents, which import
nothing of the task layer. It knows nothing of CGDA: any environments."""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from copy import deepcopy
from typing import Any

import numpy as np
from stable_baselines3.common.vec_env import DummyVecEnv

from .limits import usable_cores
from .validation import check_int

__all__ = ["ThreadVecEnv"]


class ThreadVecEnv(DummyVecEnv):
    """SB3's ``DummyVecEnv`` whose worlds step (and reset) on threads, a block
    of worlds per thread. Each world is made, stepped, reset, rendered, has its
    methods called and is closed on its own thread (an OpenGL context stays on
    the thread that made it). It pays off for environments whose steps release
    the GIL, as ``CGDA-v0``'s compiled waypoints do; the results are
    ``DummyVecEnv``'s, bit for bit.

    Args:
        env_fns: functions that make the environments (as ``DummyVecEnv``'s).
        threads: threads that step them (None: one per usable core, at most
            one per world).
    """

    def __init__(self, env_fns: list[Callable[[], Any]], threads: int | None = None):
        n = len(env_fns)
        threads = min(n, usable_cores()) if threads is None else check_int(threads, "threads", 1)
        self.threads = max(1, min(threads, n))
        blocks = np.array_split(np.arange(n), self.threads)
        self._owner = [k for k, block in enumerate(blocks) for _ in block]
        self._executors = [ThreadPoolExecutor(1, thread_name_prefix=f"cgda-sb3-{k}")
                           for k in range(self.threads)]
        try:   # made one after another, in order, as DummyVecEnv makes them
            made = [self._executors[self._owner[i]].submit(fn).result() for i, fn in enumerate(env_fns)]
        except BaseException:
            self._shutdown()
            raise
        super().__init__([lambda env=env: env for env in made])

    def _on_threads(self, work, indices=None) -> list:
        """``work(i)`` for every world (or those of ``indices``) on its thread;
        the results in order."""
        indices = range(self.num_envs) if indices is None else indices
        futures = [self._executors[self._owner[i]].submit(work, i) for i in indices]
        return [future.result() for future in futures]

    def step_wait(self):
        def work(i):
            env = self.envs[i]
            obs, reward, terminated, truncated, info = env.step(self.actions[i])
            info["TimeLimit.truncated"] = truncated and not terminated
            reset_info = None
            if terminated or truncated:
                info["terminal_observation"] = obs
                obs, reset_info = env.reset()
            return obs, reward, terminated or truncated, info, reset_info

        for i, (obs, reward, done, info, reset_info) in enumerate(self._on_threads(work)):
            self.buf_rews[i], self.buf_dones[i], self.buf_infos[i] = reward, done, info
            if reset_info is not None:
                self.reset_infos[i] = reset_info
            self._save_obs(i, obs)
        return (self._obs_from_buf(), np.copy(self.buf_rews), np.copy(self.buf_dones),
                deepcopy(self.buf_infos))

    def reset(self):
        def work(i):
            options = {"options": self._options[i]} if self._options[i] else {}
            return self.envs[i].reset(seed=self._seeds[i], **options)

        for i, (obs, info) in enumerate(self._on_threads(work)):
            self.reset_infos[i] = info
            self._save_obs(i, obs)
        self._reset_seeds()
        self._reset_options()
        return self._obs_from_buf()

    def get_images(self):
        if self.render_mode != "rgb_array":
            return super().get_images()   # DummyVecEnv's warning and Nones
        return self._on_threads(lambda i: self.envs[i].render())

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list:
        def call(i):
            return self.envs[i].get_wrapper_attr(method_name)(*method_args, **method_kwargs)

        return self._on_threads(call, self._get_indices(indices))

    def close(self) -> None:
        try:
            if self._executors:
                self._on_threads(lambda i: self.envs[i].close())
        finally:
            self._shutdown()

    def _shutdown(self) -> None:
        for executor in self._executors:
            executor.shutdown()
        self._executors = []
