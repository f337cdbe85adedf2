"""``ppo``, ``sac``: stable-baselines3 on ``CGDA-v0`` (dense reward).

They fit the genome agents' outer interface: each :meth:`ask` trains for
``chunk_episodes`` more episodes, then plays the deterministic policy once
and returns the actions it took, waypoint after waypoint, as a genome; the
loop evaluates that genome like any other, so every agent is compared on
D per episode spent (``result.evaluations`` counts training episodes too).
Observations (and, for PPO, rewards) are normalized by ``VecNormalize``.
These agents are not checkpointed (``checkpointable = False``); save the
model with :meth:`save`. They never stop by themselves (``needs_budget``).
stable-baselines3 seeds Python's, NumPy's and torch's global generators from
``seed`` (SAC's replay buffer draws from NumPy's), and the agent sets torch to
one thread, so a seed reproduces a run in a fresh process.
"""

from __future__ import annotations

import numpy as np

from .base import Result, check_told

__all__ = ["PPOAgent", "SACAgent"]


class _StableBaselinesAgent:
    algorithm = ""
    defaults: dict = {}
    checkpointable = False
    needs_budget = True

    def __init__(self, dimension: int, seed: int = 0, env_kwargs: dict | None = None,
                 n_envs: int = 2, chunk_episodes: int = 100, normalize: bool = True,
                 tensorboard_log: str | None = None, **algorithm_kwargs):
        import stable_baselines3
        import torch
        from stable_baselines3.common.env_util import make_vec_env
        from stable_baselines3.common.vec_env import VecNormalize

        from cgda_gym.task.env import CGDAEnv

        torch.set_num_threads(1)  # the same seed gives the same policy
        self.env_kwargs = {"ground_truth": False, **(env_kwargs or {}), "reward_mode": "dense"}
        self.eval_env = CGDAEnv(**self.env_kwargs)
        if self.eval_env.genome_size != dimension:
            raise ValueError(f"{self.algorithm}: the environment's genome has "
                             f"{self.eval_env.genome_size} values, not {dimension}")
        self.dimension = int(dimension)
        self.seed = int(seed)
        self.chunk_episodes = int(chunk_episodes)
        venv = make_vec_env(CGDAEnv, n_envs=n_envs, seed=seed, env_kwargs=self.env_kwargs)
        self.venv = VecNormalize(venv, norm_obs=normalize, norm_reward=normalize and self.algorithm == "PPO")
        cls = getattr(stable_baselines3, self.algorithm)
        self.model = cls("MlpPolicy", self.venv, seed=seed, device="cpu", verbose=0,
                         tensorboard_log=tensorboard_log, **{**self.defaults, **algorithm_kwargs})
        self.result = Result()
        self._trained = 0   # training episodes not yet counted in result.evaluations
        self._steps = 0     # training steps not yet counted as whole episodes

    def cost_of(self, candidates) -> int:
        return self._trained + len(candidates)

    def train(self, steps: int) -> None:
        """Train for ``steps`` more environment steps (a budget in steps, as RL counts)."""
        before = self.model.num_timesteps
        self.model.learn(int(steps), reset_num_timesteps=False)
        self._steps += self.model.num_timesteps - before  # it may run a little past steps
        episodes, self._steps = divmod(self._steps, self.eval_env.n_waypoints)
        self._trained += episodes

    def best_trajectory(self) -> np.ndarray:
        """The deterministic policy's episode as a genome (1, dimension)."""
        obs, _ = self.eval_env.reset(seed=0)
        genome = []
        for _ in range(self.eval_env.n_waypoints):
            action, _ = self.model.predict(self.venv.normalize_obs(obs), deterministic=True)
            genome.append(np.clip(action, -1.0, 1.0))
            obs, _, terminated, truncated, _ = self.eval_env.step(genome[-1])
            if terminated or truncated:
                break
        genome += [genome[-1]] * (self.eval_env.n_waypoints - len(genome))
        return np.concatenate(genome)[None]

    def ask(self) -> np.ndarray:
        self.train(self.chunk_episodes * self.eval_env.n_waypoints)
        return self.best_trajectory()

    def tell(self, candidates, values) -> None:
        candidates, values = check_told(self, candidates, values)
        self.result.evaluations += self._trained  # training episodes count, before the history
        self._trained = 0
        self.result.update(candidates, values)

    def stop(self) -> dict:
        return {}

    def save(self, path) -> None:
        self.model.save(path)


class PPOAgent(_StableBaselinesAgent):
    """PPO with defaults for 10-step episodes: rollouts of 5 episodes per env."""

    algorithm = "PPO"
    defaults = {"n_steps": 50, "batch_size": 50, "n_epochs": 10, "learning_rate": 3e-4,
                "gamma": 0.99}


class SACAgent(_StableBaselinesAgent):
    """SAC with a short warm-up (learning starts after 20 episodes)."""

    algorithm = "SAC"
    defaults = {"learning_starts": 200, "batch_size": 128, "learning_rate": 3e-4, "gamma": 0.99}
