"""``CGDA-v0`` as a native vector environment: N worlds stepped together on threads.

``gymnasium.make_vec("CGDA-v0", num_envs=N)`` (``vectorization_mode=
"vector_entry_point"``, the default for our ids) returns a
:class:`CGDAVectorEnv`. Each world is a :class:`~cgda_gym.task.env.CGDAEnv`
of its own (model, data, camera, sensor, discrepancy), and a step runs the
worlds' steps on a thread pool, a contiguous block of worlds per thread. That
pays off because the heavy part of a step does not hold the GIL: its frames'
physics and sensor run in one compiled call (:mod:`cgda_gym.world.engine`),
so two threads on two cores run nearly twice as many worlds as one, in one
process, without the pickling and pipes of ``vectorization_mode="async"``.

Results are those of the single environment, step for step (the tests check
it against :class:`gymnasium.vector.SyncVectorEnv` of ``CGDA-v0``): the same
observations, rewards, terminations, truncations and infos (in Gymnasium's
batched form, key and ``_key`` mask) for the same seeds and actions, in each
of Gymnasium 1.x's autoreset modes (:class:`gymnasium.vector.AutoresetMode`):

* ``NEXT_STEP`` (the default): the step after a world's episode ended resets
  it (its action ignored, reward 0, not terminated);
* ``SAME_STEP``: the ending step resets the world at once and returns its new
  first observation, the final one in ``info["final_obs"]`` and its info in
  ``info["final_info"]`` (what stable-baselines3 expects: see
  :mod:`cgda_gym.task.sb3`);
* ``DISABLED``: no reset; ``reset(options={"reset_mask": mask})`` resets some.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .. import limits
from ..errors import UserError
from ..limits import usable_cores
from ..validation import check_int

__all__ = ["CGDAVectorEnv"]


class CGDAVectorEnv(VectorEnv):
    """``num_envs`` copies of ``CGDA-v0`` stepped together on threads.

    Args:
        num_envs: worlds.
        autoreset_mode: a :class:`gymnasium.vector.AutoresetMode` (or its value).
        threads: threads that step the worlds (None: one per usable core, at
            most ``num_envs``; 1 steps them in the calling thread).
        copy: return copies of the observation batch (False: the same array,
            overwritten by the next step).
        **env_kwargs: ``CGDA-v0``'s arguments, the same for every world.

    Attributes:
        envs: the worlds (``CGDAEnv``).
    """

    def __init__(self, num_envs: int = 1, *, autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
                 threads: int | None = None, copy: bool = True, **env_kwargs):
        from .env import CGDAEnv

        # each world is a model, its data and a camera (about 6 MB): bounded before any is made
        self.num_envs = check_int(num_envs, "num_envs", 1,
                                  limits.MAX_VECTOR_ENVS)
        try:
            self.autoreset_mode = AutoresetMode(autoreset_mode)
        except ValueError:
            raise UserError(f"autoreset_mode must be one of {[m.value for m in AutoresetMode]}, "
                            f"got {autoreset_mode!r}") from None
        threads = min(self.num_envs, usable_cores()) if threads is None else threads
        self.threads = min(check_int(threads, "threads", 1), self.num_envs)
        self.copy = bool(copy)
        # world i belongs to thread k for good (made there too: an OpenGL camera's context
        # stays on the thread that made it)
        self._blocks = [block.tolist() for block in np.array_split(np.arange(self.num_envs), self.threads)]
        self._executors = [ThreadPoolExecutor(1, thread_name_prefix=f"cgda-world-{k}")
                           for k in range(self.threads)] if self.threads > 1 else []
        self.envs = [None] * self.num_envs

        def make(i):
            self.envs[i] = CGDAEnv(**env_kwargs)

        try:
            self._run(make, range(self.num_envs))
        except BaseException:
            self._shutdown()
            raise
        first = self.envs[0]
        self.metadata = {**first.metadata, "autoreset_mode": self.autoreset_mode}
        self.render_mode = first.render_mode
        self.single_observation_space = first.observation_space
        self.single_action_space = first.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._observations = np.zeros((self.num_envs, *self.single_observation_space.shape),
                                      dtype=self.single_observation_space.dtype)
        self._rewards = np.zeros(self.num_envs)
        self._terminations = np.zeros(self.num_envs, dtype=bool)
        self._truncations = np.zeros(self.num_envs, dtype=bool)
        self._autoreset = np.zeros(self.num_envs, dtype=bool)
        self._infos: list[Any] = [None] * self.num_envs

    # ------------------------------------------------------------ gymnasium
    def reset(self, *, seed: int | list[int | None] | None = None,
              options: dict[str, Any] | None = None):
        """Reset every world (or those of ``options["reset_mask"]``); an int
        seed s seeds world i with s + i, as SyncVectorEnv does."""
        super().reset(seed=seed if isinstance(seed, int) else None)
        if seed is None:
            seeds = [None] * self.num_envs
        elif isinstance(seed, (int, np.integer)):
            seeds = [int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise UserError(f"seed: a list of {self.num_envs} seeds (one per world), got {len(seeds)}")
        options = dict(options) if options else {}
        mask = options.pop("reset_mask", None)
        if mask is None:
            mask = np.ones(self.num_envs, dtype=bool)
        elif not (isinstance(mask, np.ndarray) and mask.dtype == np.bool_
                  and mask.shape == (self.num_envs,) and mask.any()):
            raise UserError(f"options['reset_mask'] must be a bool array of shape ({self.num_envs},) "
                            f"with at least one True, got {mask!r}")
        env_options = options or None

        def work(i):
            self._observations[i], self._infos[i] = self.envs[i].reset(seed=seeds[i], options=env_options)

        self._run(work, np.nonzero(mask)[0])
        self._terminations[mask] = False
        self._truncations[mask] = False
        self._autoreset[mask] = False
        infos: dict = {}
        for i in np.nonzero(mask)[0]:
            infos = self._add_info(infos, self._infos[i], i)
        return (self._observations.copy() if self.copy else self._observations), infos

    def step(self, actions):
        actions = np.asarray(actions)
        if actions.shape != self.action_space.shape:
            raise UserError(f"actions must have shape {self.action_space.shape} (num_envs, "
                            f"actions per world), got {actions.shape}")
        mode = self.autoreset_mode
        if mode == AutoresetMode.DISABLED and self._autoreset.any():
            raise RuntimeError(f"worlds {np.nonzero(self._autoreset)[0].tolist()} ended their episodes: "
                               "with autoreset disabled, reset them (options={'reset_mask': ...})")
        finals: list = [None] * self.num_envs

        def work(i):
            env = self.envs[i]
            if mode == AutoresetMode.NEXT_STEP and self._autoreset[i]:
                self._observations[i], self._infos[i] = env.reset()
                self._rewards[i] = 0.0
                self._terminations[i] = self._truncations[i] = False
                return
            obs, self._rewards[i], self._terminations[i], self._truncations[i], info = env.step(actions[i])
            if mode == AutoresetMode.SAME_STEP and (self._terminations[i] or self._truncations[i]):
                finals[i] = (obs, info)
                obs, info = env.reset()
            self._observations[i], self._infos[i] = obs, info

        self._run(work, range(self.num_envs))
        infos: dict = {}
        for i in range(self.num_envs):
            if finals[i] is not None:
                infos = self._add_info(infos, {"final_obs": finals[i][0], "final_info": finals[i][1]}, i)
            infos = self._add_info(infos, self._infos[i], i)
        self._autoreset = self._terminations | self._truncations
        return ((self._observations.copy() if self.copy else self._observations), self._rewards.copy(),
                self._terminations.copy(), self._truncations.copy(), infos)

    def render(self):
        return tuple(env.render() for env in self.envs)

    def close_extras(self, **kwargs) -> None:
        self._run(lambda i: self.envs[i].close(), range(self.num_envs))
        self._shutdown()

    def _shutdown(self) -> None:
        for executor in self._executors:
            executor.shutdown()
        self._executors = []

    # ------------------------------------------------------------ attributes
    def call(self, name: str, *args, **kwargs) -> tuple:
        """Call method ``name`` of every world (or read attribute ``name``)."""
        out = []
        for env in self.envs:
            value = getattr(env, name)
            out.append(value(*args, **kwargs) if callable(value) else value)
        return tuple(out)

    def get_attr(self, name: str) -> tuple:
        """Attribute ``name`` of every world."""
        return tuple(getattr(env, name) for env in self.envs)

    def set_attr(self, name: str, values) -> None:
        """Set attribute ``name`` of every world: one value for all, or a list of one per world."""
        if not isinstance(values, (list, tuple)):
            values = [values] * self.num_envs
        if len(values) != self.num_envs:
            raise UserError(f"set_attr({name!r}): {self.num_envs} values (one per world), got {len(values)}")
        for env, value in zip(self.envs, values):
            setattr(env, name, value)

    # ------------------------------------------------------------ internals
    def _run(self, work, indices) -> None:
        """``work(i)`` for the worlds ``indices``, each on its own thread (a
        block of worlds per thread, in order); exceptions propagate."""
        if not self._executors:
            for i in indices:
                work(int(i))
            return
        wanted = set(int(i) for i in indices)

        def block(worlds):
            for i in worlds:
                if i in wanted:
                    work(i)

        futures = [executor.submit(block, worlds) for executor, worlds in zip(self._executors, self._blocks)]
        for future in futures:
            future.result()
