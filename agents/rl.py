"""``ppo``, ``sac``: stable-baselines3 on the problem's environment.

They train on ``problem.make_env()`` (``n_envs`` copies, vectorized) and fit
the genome agents' outer interface: each :meth:`ask` trains for
``chunk_episodes`` more episodes, then plays the deterministic policy once on
one more ``problem.make_env()`` and returns the actions it took, waypoint
after waypoint, as a genome; the loop evaluates that genome like any other, so
every agent is compared on D per episode spent (``cost`` and
``result.evaluations`` count training episodes too). The environment must
have ``unwrapped.n_waypoints`` steps per episode and a Box action space, with
``problem.dimension`` = n_waypoints x actions per step; they learn from its
reward as it is (for ``CGDA-v0``, the dense one). ``problem.x0`` and
``problem.batch`` are not used (an ask is always one genome).

Observations (and, for PPO, rewards) are normalized by ``VecNormalize``.
These agents are not checkpointed (``checkpointable = False``); save the
model with :meth:`save`. They never stop by themselves (``needs_budget``).
stable-baselines3 seeds Python's, NumPy's and torch's global generators from
``problem.seed`` (SAC's replay buffer draws from NumPy's), and the agent sets
torch to one thread, so a seed reproduces a run in a fresh process.
"""

from __future__ import annotations

import numpy as np

from .base import Agent, Problem, check_told

__all__ = ["PPOAgent", "SACAgent"]

N_ENVS = 2
CHUNK_EPISODES = 100
#: the reset seed of the episode that plays the policy
PLAY_SEED = 0


class _StableBaselinesAgent(Agent):
    """A stable-baselines3 algorithm behind ask/tell.

    Args:
        problem: dimension, bounds, seed and make_env (required).
        n_envs: environments trained on at once.
        chunk_episodes: training episodes per ask.
        normalize: normalize observations (and PPO's rewards).
        tensorboard_log: a folder for stable-baselines3's logs.
        algorithm_kwargs: further arguments of the algorithm (over ``defaults``).
    """

    algorithm = ""
    defaults: dict = {}
    checkpointable = False
    needs_budget = True

    def __init__(self, problem: Problem, *, n_envs: int = N_ENVS,
                 chunk_episodes: int = CHUNK_EPISODES, normalize: bool = True,
                 tensorboard_log: str | None = None, **algorithm_kwargs):
        name = self.algorithm.lower()
        if problem.make_env is None:
            raise ValueError(f"{name} needs a problem with make_env (the environment it trains on)")
        import torch
        from stable_baselines3 import PPO, SAC
        from stable_baselines3.common.env_util import make_vec_env
        from stable_baselines3.common.vec_env import VecNormalize

        super().__init__(problem)
        torch.set_num_threads(1)  # the same seed gives the same policy
        self.eval_env = problem.make_env()
        self.n_waypoints = int(self.eval_env.unwrapped.n_waypoints)
        per_step = int(np.prod(self.eval_env.action_space.shape))
        if problem.dimension != self.n_waypoints * per_step:
            raise ValueError(f"{name}: the environment's episodes have {self.n_waypoints} steps of "
                             f"{per_step} actions = {self.n_waypoints * per_step} values, but "
                             f"problem.dimension is {problem.dimension}")
        self.seed = problem.seed
        self.chunk_episodes = int(chunk_episodes)
        venv = make_vec_env(problem.make_env, n_envs=n_envs, seed=self.seed)
        self.venv = VecNormalize(venv, norm_obs=normalize, norm_reward=normalize and self.algorithm == "PPO")
        algorithm = {"PPO": PPO, "SAC": SAC}[self.algorithm]
        self.model = algorithm("MlpPolicy", self.venv, seed=self.seed, device="cpu", verbose=0,
                         tensorboard_log=tensorboard_log, **{**self.defaults, **algorithm_kwargs})
        self._trained = 0   # training episodes not yet counted in result.evaluations
        self._steps = 0     # training steps not yet counted as whole episodes

    def cost(self, candidates) -> int:
        """The asked genome, and the training episodes run for it."""
        return self._trained + len(candidates)

    def train(self, steps: int) -> None:
        """Train for ``steps`` more environment steps (a budget in steps, as RL counts)."""
        before = self.model.num_timesteps
        self.model.learn(int(steps), reset_num_timesteps=False)
        self._steps += self.model.num_timesteps - before  # it may run a little past steps
        episodes, self._steps = divmod(self._steps, self.n_waypoints)
        self._trained += episodes

    def best_trajectory(self) -> np.ndarray:
        """The deterministic policy's episode as a genome (1, dimension)."""
        obs, _ = self.eval_env.reset(seed=PLAY_SEED)
        genome = []
        for _ in range(self.n_waypoints):
            action, _ = self.model.predict(self.venv.normalize_obs(obs), deterministic=True)
            genome.append(np.clip(action, *self.bounds))
            obs, _, terminated, truncated, _ = self.eval_env.step(genome[-1])
            if terminated or truncated:
                break
        genome += [genome[-1]] * (self.n_waypoints - len(genome))
        return np.concatenate(genome)[None]

    def ask(self) -> np.ndarray:
        self.train(self.chunk_episodes * self.n_waypoints)
        return self.best_trajectory()

    def tell(self, candidates, values) -> None:
        candidates, values = check_told(self, candidates, values)
        self.result.evaluations += self._trained  # training episodes count, before the history
        self._trained = 0
        self.result.update(candidates, values)

    def save(self, path) -> None:
        self.model.save(path)


class PPOAgent(_StableBaselinesAgent):
    """PPO with defaults for 10-step episodes: rollouts of 5 episodes per env
    (arguments: those of :class:`_StableBaselinesAgent`)."""

    algorithm = "PPO"
    defaults = {"n_steps": 50, "batch_size": 50, "n_epochs": 10, "learning_rate": 3e-4,
                "gamma": 0.99}


class SACAgent(_StableBaselinesAgent):
    """SAC with a short warm-up (learning starts after 20 episodes of 10 steps;
    arguments: those of :class:`_StableBaselinesAgent`)."""

    algorithm = "SAC"
    defaults = {"learning_starts": 200, "batch_size": 128, "learning_rate": 3e-4, "gamma": 0.99}
