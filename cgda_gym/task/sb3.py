"""stable-baselines3 on a Gymnasium vector environment.

SB3's algorithms take their own :class:`stable_baselines3.common.vec_env.VecEnv`,
and SB3 ships no adapter for Gymnasium 1.x's :class:`gymnasium.vector.VectorEnv`.
:class:`SB3VecEnv` is that adapter, for a vector environment that resets a
world on the step its episode ends (``AutoresetMode.SAME_STEP``), which is
what SB3 expects: ``step_wait`` returns the new episode's first observation
for a world that is done, with the last one in
``infos[i]["terminal_observation"]`` and ``infos[i]["TimeLimit.truncated"]``
saying whether the episode was cut short rather than ended (SB3 bootstraps
its value then)::

    from stable_baselines3 import PPO
    from cgda_gym.task.sb3 import make_sb3_vec_env

    venv = make_sb3_vec_env(num_envs=4, action="wax")   # CGDAVectorEnv, SAME_STEP, threads
    PPO("MlpPolicy", venv, n_steps=50).learn(10_000)

:class:`ThreadVecEnv` is SB3's own ``DummyVecEnv`` with its worlds stepped on
threads: any environments (wrapped as you like, ``Monitor`` included), the
same results as ``DummyVecEnv`` bit for bit. PPO on 2 worlds learned 1.09 times
``DummyVecEnv``'s steps per second on 2 cores in paired whole runs, 0.9 to 1.6
times in ``benchmarks/bench_rl_throughput.py``'s rounds (a shared machine)::

    from stable_baselines3.common.env_util import make_vec_env
    from cgda_gym.task.sb3 import ThreadVecEnv

    venv = make_vec_env("CGDA-v0", n_envs=2, seed=0, vec_env_cls=ThreadVecEnv)
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from ..errors import UserError
from ..sb3_threads import ThreadVecEnv
from ..validation import check_int

__all__ = ["SB3VecEnv", "ThreadVecEnv", "make_sb3_vec_env"]


def _unbatch(infos: dict, i: int) -> dict:
    """World i's entries of a Gymnasium batched info dict (keys with their
    ``_key`` masks; nested dicts alike)."""
    out = {}
    for key, value in infos.items():
        if key.startswith("_"):
            continue
        mask = infos.get(f"_{key}")
        if mask is not None and not mask[i]:
            continue
        out[key] = _unbatch(value, i) if isinstance(value, dict) else value[i]
    return out


class SB3VecEnv(VecEnv):
    """An SB3 ``VecEnv`` over a Gymnasium ``VectorEnv`` with same-step autoreset.

    Args:
        vector_env: the vector environment; its ``metadata["autoreset_mode"]``
            must be ``AutoresetMode.SAME_STEP``. Attribute access and method
            calls (``get_attr``, ``set_attr``, ``env_method``) reach its worlds
            through its ``envs`` list (``CGDAVectorEnv`` and ``SyncVectorEnv``
            have one).
    """

    def __init__(self, vector_env: VectorEnv):
        mode = vector_env.metadata.get("autoreset_mode")
        if mode != AutoresetMode.SAME_STEP:
            raise UserError(f"SB3VecEnv needs a vector environment that resets a world on the step its "
                            f"episode ends (AutoresetMode.SAME_STEP), got {mode}: make it with "
                            "autoreset_mode=AutoresetMode.SAME_STEP, or use make_sb3_vec_env")
        self.venv = vector_env
        super().__init__(vector_env.num_envs, vector_env.single_observation_space,
                         vector_env.single_action_space)
        self.render_mode = vector_env.render_mode
        self._actions = None

    def reset(self):
        seeds = None if all(s is None for s in self._seeds) else list(self._seeds)
        options = self._options[0] if self._options and self._options[0] else None
        obs, infos = self.venv.reset(seed=seeds, options=options)
        self.reset_infos = [_unbatch(infos, i) for i in range(self.num_envs)]
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self):
        obs, rewards, terminated, truncated, infos = self.venv.step(self._actions)
        dones = terminated | truncated
        out: list[dict[str, Any]] = []
        for i in range(self.num_envs):
            if dones[i]:
                info = _unbatch(infos["final_info"], i) if "final_info" in infos else {}
                info["terminal_observation"] = infos["final_obs"][i]
                self.reset_infos[i] = _unbatch(infos, i)
                self.reset_infos[i].pop("final_obs", None)
                self.reset_infos[i].pop("final_info", None)
            else:
                info = _unbatch(infos, i)
            info["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
            out.append(info)
        return obs, rewards.astype(np.float32), dones, out

    def close(self) -> None:
        self.venv.close()

    def get_images(self):
        return list(self.venv.render())

    # ------------------------------------------------------------ attributes
    def _worlds(self, indices):
        return [self.venv.envs[i] for i in self._get_indices(indices)]

    def get_attr(self, attr_name: str, indices=None) -> list:
        return [getattr(env, attr_name) for env in self._worlds(indices)]

    def set_attr(self, attr_name: str, value, indices=None) -> None:
        for env in self._worlds(indices):
            setattr(env, attr_name, value)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list:
        return [getattr(env, method_name)(*method_args, **method_kwargs) for env in self._worlds(indices)]

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        from stable_baselines3.common.env_util import is_wrapped
        return [is_wrapped(env, wrapper_class) for env in self._worlds(indices)]


def make_sb3_vec_env(num_envs: int = 2, *, threads: int | None = None, **env_kwargs) -> SB3VecEnv:
    """``num_envs`` ``CGDA-v0`` worlds on threads (a :class:`CGDAVectorEnv`
    with same-step autoreset) as an SB3 ``VecEnv``; ``env_kwargs`` are
    ``CGDA-v0``'s arguments."""
    from .vector_env import CGDAVectorEnv

    return SB3VecEnv(CGDAVectorEnv(num_envs, autoreset_mode=AutoresetMode.SAME_STEP, threads=threads,
                                   **env_kwargs))
