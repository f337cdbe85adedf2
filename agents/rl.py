"""``ppo``, ``sac``: stable-baselines3 on the problem's environment.

They train on ``problem.make_env()`` (``n_envs`` copies, vectorized: PPO's
stepped on threads, :class:`~cgda_gym.sb3_threads.ThreadVecEnv`, SAC's one after
another, ``DummyVecEnv``, the faster for each; the same results) and fit
the genome agents' outer interface: each :meth:`ask` trains for
``chunk_episodes`` more episodes, then plays the deterministic policy once on
one more ``problem.make_env()`` and returns the actions it took, waypoint
after waypoint, as a genome; the loop evaluates that genome like any other, so
every agent is compared on D per episode spent (``cost`` and
``result.evaluations`` count training episodes too). The environment must
have a Box action space and episodes of ``problem.dimension`` / its size
steps (the agents read nothing else of it, and import nothing of the task
layer); they learn from its
reward as it is (for ``CGDA-v0``, the dense one). ``problem.x0`` and
``problem.batch`` are not used (an ask is always one genome).

Observations (and, for PPO, rewards) are normalized by ``VecNormalize``.
They never stop by themselves (``needs_budget``). stable-baselines3 seeds
Python's, NumPy's and torch's global generators from ``problem.seed`` (SAC's
replay buffer draws from NumPy's), and the agent sets torch to one thread, so
a seed reproduces a run in a fresh process.

Checkpoints: a run is resumed from the agent's own state, as data
(:meth:`get_state`, :meth:`set_state`, :mod:`agents.snapshot`): the
networks' and optimizers' tensors, the normalization statistics, SAC's
replay buffer, the training counters, the state of every generator drawn
from (Python's, NumPy's and torch's global ones, the action space's), and
how each training environment's current episode began (its seed, or its
generator's state before the reset) and the actions it took since, so that
a fresh one is brought to the same point of the same episode. A resumed run
goes on bit for bit as one never interrupted. stable-baselines3's own
``.zip`` (written by :meth:`save`) is not what is read back: loading it can
unpickle objects.
"""

from __future__ import annotations

import random

import gymnasium
import numpy as np

from cgda_gym.errors import UserError

from .base import Agent, Problem, check_told

__all__ = ["PPOAgent", "SACAgent"]

N_ENVS = 2
CHUNK_EPISODES = 100
#: the reset seed of the episode that plays the policy
PLAY_SEED = 0
#: the bit generators an environment's saved generator may name
BIT_GENERATORS = ("PCG64", "PCG64DXSM", "MT19937", "Philox", "SFC64")


class EpisodeLog(gymnasium.Wrapper):
    """Remembers how its current episode began (the reset's seed, or the
    generator's state before an unseeded reset) and the actions taken since,
    so that a restored agent can bring a fresh environment to the same point."""

    def __init__(self, env: gymnasium.Env):
        super().__init__(env)
        self.began: dict | None = None
        self.actions: list[np.ndarray] = []

    def reset(self, *, seed=None, options=None):
        if seed is not None:
            self.began = {"seed": int(seed)}
        else:
            self.began = {"generator": self.unwrapped.np_random.bit_generator.state}
        self.actions = []
        return super().reset(seed=seed, options=options)

    def step(self, action):
        self.actions.append(np.array(action))
        return super().step(action)

    def state(self) -> dict:
        shape = (0, *self.action_space.shape)
        return {"began": self.began,
                "actions": np.stack(self.actions) if self.actions else np.zeros(shape, np.float32)}

    def begin_again(self, began: dict) -> None:
        """Set the generator as ``began`` says, for the next reset to begin that episode."""
        if set(began) == {"seed"}:
            return
        state = began.get("generator")
        name = state.get("bit_generator") if isinstance(state, dict) else None
        if name not in BIT_GENERATORS:
            raise UserError(f"an environment's episode began from {began!r}, not from a seed "
                            f"or a generator of {', '.join(BIT_GENERATORS)}")
        bit_generator = getattr(np.random, name)()
        bit_generator.state = state
        self.unwrapped.np_random = np.random.Generator(bit_generator)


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
    #: step the training environments on threads (ThreadVecEnv) rather than one
    #: after another (DummyVecEnv): the faster of the two for the algorithm
    #: (benchmarks/bench_rl_throughput.py); the same results either way
    threaded = False
    checkpointable = True
    needs_budget = True

    def __init__(self, problem: Problem, *, n_envs: int = N_ENVS,
                 chunk_episodes: int = CHUNK_EPISODES, normalize: bool = True,
                 tensorboard_log: str | None = None, **algorithm_kwargs):
        name = self.algorithm.lower()
        if problem.make_env is None:
            raise UserError(f"{name} needs a problem with make_env (the environment it trains on)")
        import torch
        from stable_baselines3 import PPO, SAC
        from stable_baselines3.common.env_util import make_vec_env
        from stable_baselines3.common.vec_env import VecNormalize

        from cgda_gym.sb3_threads import ThreadVecEnv

        super().__init__(problem)
        torch.set_num_threads(1)  # the same seed gives the same policy
        self.eval_env = problem.make_env()
        per_step = int(np.prod(self.eval_env.action_space.shape))
        if problem.dimension % per_step:
            raise UserError(f"{name}: the environment's steps take {per_step} actions each, which "
                            f"do not divide problem.dimension {problem.dimension} into whole steps")
        self.n_waypoints = problem.dimension // per_step
        self.seed = problem.seed
        self.chunk_episodes = int(chunk_episodes)
        self.episodes: list[EpisodeLog] = []  # the training environments, in the vector's order

        def make_env():
            self.episodes.append(EpisodeLog(problem.make_env()))
            return self.episodes[-1]

        venv = make_vec_env(make_env, n_envs=n_envs, seed=self.seed,
                            vec_env_cls=ThreadVecEnv if self.threaded else None)
        self.venv = VecNormalize(venv, norm_obs=normalize, norm_reward=normalize and self.algorithm == "PPO")
        algorithm = {"PPO": PPO, "SAC": SAC}[self.algorithm]
        self.model = algorithm("MlpPolicy", self.venv, seed=self.seed, device="cpu", verbose=0,
                         tensorboard_log=tensorboard_log, **{**self.defaults, **algorithm_kwargs})
        if tensorboard_log is None:   # else SB3's logger makes a folder SB3-<time> in /tmp per learn()
            from stable_baselines3.common.logger import Logger

            self.model.set_logger(Logger(folder=None, output_formats=[]))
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
            obs, _, terminated, truncated, info = self.eval_env.step(genome[-1])
            if terminated or truncated:
                break
        unstable = bool(info.get("unstable")) if isinstance(info, dict) else False
        if not unstable and (len(genome) != self.n_waypoints or not (terminated or truncated)):
            ended = f"end after {len(genome)} steps" if terminated or truncated else \
                f"go on past {len(genome)} steps"
            raise UserError(f"{self.algorithm.lower()}: the environment's episodes {ended}, but "
                            f"problem.dimension {self.dimension} is {self.n_waypoints} steps of "
                            f"{self.dimension // self.n_waypoints} actions")
        genome += [genome[-1]] * (self.n_waypoints - len(genome))   # an episode cut short by a blow-up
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
        """stable-baselines3's ``.zip`` of the model, for stable-baselines3 to load
        (a checkpoint does not use it)."""
        self.model.save(path)

    # -- checkpoints: the state as data -------------------------------------------------------
    def get_state(self) -> dict:
        """Everything the next ask depends on, as arrays and JSON values."""
        import torch
        from stable_baselines3.common.save_util import recursive_getattr

        model, norm = self.model, self.venv
        variables = model._get_torch_save_params()[1]
        python = random.getstate()
        state = {
            "pending": {"episodes": self._trained, "steps": self._steps},
            "counters": {"num_timesteps": model.num_timesteps, "episode_num": model._episode_num,
                         "n_updates": model._n_updates},
            "parameters": {name: _arrays(sd) for name, sd in model.get_parameters().items()},
            "variables": {name: recursive_getattr(model, name).detach().numpy().copy()
                          for name in variables},
            "last": {"obs": model._last_obs, "original_obs": model._last_original_obs,
                     "episode_starts": model._last_episode_starts},
            "normalize": {"obs_mean": norm.obs_rms.mean, "obs_var": norm.obs_rms.var,
                          "obs_count": float(norm.obs_rms.count), "ret_mean": norm.ret_rms.mean,
                          "ret_var": norm.ret_rms.var, "ret_count": float(norm.ret_rms.count),
                          "returns": norm.returns, "old_obs": norm.old_obs},
            "generators": {"python": [python[0], list(python[1]), python[2]],
                           "numpy": np.random.get_state(legacy=False),
                           "torch": torch.get_rng_state().numpy(),
                           "action_space": model.action_space.np_random.bit_generator.state},
            "episodes": [episode.state() for episode in self.episodes],
        }
        buffer = getattr(model, "replay_buffer", None)
        if buffer is not None:
            rows = buffer.buffer_size if buffer.full else buffer.pos
            state["replay"] = {"pos": int(buffer.pos), "full": bool(buffer.full),
                               **{key: getattr(buffer, key)[:rows] for key in _REPLAY
                                  if getattr(buffer, key, None) is not None}}
        return state

    def set_state(self, state: dict) -> None:
        """Take the state :meth:`get_state` gave (ValueError if it does not fit)."""
        import torch
        from stable_baselines3.common.save_util import recursive_getattr

        model, norm = self.model, self.venv
        if len(state["episodes"]) != len(self.episodes):
            raise UserError(f"the state is of {len(state['episodes'])} environments, this "
                            f"agent trains on {len(self.episodes)}")
        params = {}
        for name, saved in state["parameters"].items():
            target = recursive_getattr(model, name)
            if isinstance(target, torch.optim.Optimizer):  # its hyperparameters are the fresh ones
                params[name] = {"state": {int(k): _tensors(v) for k, v in saved["state"].items()},
                                "param_groups": target.state_dict()["param_groups"]}
            else:
                params[name] = _tensors(saved)
        model.set_parameters(params, exact_match=True)
        for name, value in state["variables"].items():
            with torch.no_grad():
                recursive_getattr(model, name).copy_(torch.from_numpy(np.array(value)))
        counters = state["counters"]
        model.num_timesteps = int(counters["num_timesteps"])
        model._episode_num = int(counters["episode_num"])
        model._n_updates = int(counters["n_updates"])
        self._trained = int(state["pending"]["episodes"])
        self._steps = int(state["pending"]["steps"])
        stats = state["normalize"]
        for rms, prefix in ((norm.obs_rms, "obs"), (norm.ret_rms, "ret")):
            rms.mean = _fitting(stats[f"{prefix}_mean"], rms.mean, f"normalize.{prefix}_mean")
            rms.var = _fitting(stats[f"{prefix}_var"], rms.var, f"normalize.{prefix}_var")
            rms.count = float(stats[f"{prefix}_count"])
        norm.returns = _fitting(stats["returns"], norm.returns, "normalize.returns")
        if "replay" in state:
            buffer, replay = model.replay_buffer, state["replay"]
            for key in _REPLAY:
                if key in replay:
                    into = getattr(buffer, key)
                    rows = _fitting(replay[key], into, f"replay.{key}", rows=True)
                    into[:len(rows)] = rows
            buffer.pos, buffer.full = int(replay["pos"]), bool(replay["full"])
        last = state["last"]
        if last["obs"] is not None:  # trained before: each environment goes where it was
            old_obs = np.array(stats["old_obs"])
            for i, (episode, where) in enumerate(zip(self.episodes, state["episodes"])):
                episode.begin_again(where["began"])
                env = self.venv.venv.envs[i]  # with its Monitor, which counts the episode's steps
                obs, _ = env.reset(seed=where["began"].get("seed"))
                for action in where["actions"]:
                    obs = env.step(action)[0]
                if not np.array_equal(np.asarray(obs, dtype=old_obs.dtype), old_obs[i]):
                    raise UserError(f"training environment {i} did not come back to the saved "
                                    "observation (another environment, or not deterministic?)")
            norm.old_obs = old_obs
            model._last_obs = np.array(last["obs"])
            model._last_original_obs = None if last["original_obs"] is None else np.array(last["original_obs"])
            model._last_episode_starts = np.array(last["episode_starts"])
        generators = state["generators"]
        version, internal, gauss = generators["python"]
        random.setstate((version, tuple(internal), gauss))
        np.random.set_state(generators["numpy"])
        torch.set_rng_state(torch.from_numpy(np.array(generators["torch"], dtype=np.uint8)))
        model.action_space.np_random.bit_generator.state = generators["action_space"]


#: the arrays of a stable-baselines3 ReplayBuffer that a state holds (their first rows)
_REPLAY = ("observations", "next_observations", "actions", "rewards", "dones", "timeouts")


def _arrays(state_dict) -> dict:
    """A module's or an optimizer's state_dict as arrays and JSON values (an
    optimizer's per-parameter ``state`` only: its hyperparameters are the agent's)."""
    import torch

    def plain(value):
        return value.detach().cpu().numpy().copy() if isinstance(value, torch.Tensor) else value

    if set(state_dict) == {"state", "param_groups"}:
        return {"state": {str(k): {name: plain(v) for name, v in entry.items()}
                          for k, entry in state_dict["state"].items()}}
    return {name: plain(v) for name, v in state_dict.items()}


def _tensors(saved: dict) -> dict:
    import torch

    return {name: torch.from_numpy(np.array(v)) if isinstance(v, np.ndarray) else v
            for name, v in saved.items()}


def _fitting(saved, like: np.ndarray, where: str, rows: bool = False) -> np.ndarray:
    """A copy of ``saved`` if it has ``like``'s dtype and shape (``rows``: the
    shape of at most its rows), else ValueError naming ``where``."""
    saved, like = np.asarray(saved), np.asarray(like)
    fits = (saved.shape[1:] == like.shape[1:] and len(saved) <= len(like)) if rows \
        else saved.shape == like.shape
    if not fits or saved.dtype != like.dtype:
        raise UserError(f"{where} is {saved.dtype} of shape {saved.shape}, the agent's "
                        f"{like.dtype} of shape {like.shape}")
    return np.array(saved)


class PPOAgent(_StableBaselinesAgent):
    """PPO with defaults for 10-step episodes: rollouts of 5 episodes per env
    (arguments: those of :class:`_StableBaselinesAgent`)."""

    algorithm = "PPO"
    threaded = True   # 1.09 times DummyVecEnv's steps per second (2 cores, paired whole runs)
    defaults = {"n_steps": 50, "batch_size": 50, "n_epochs": 10, "learning_rate": 3e-4,
                "gamma": 0.99}


class SACAgent(_StableBaselinesAgent):
    """SAC with a short warm-up (learning starts after 20 episodes of 10 steps;
    arguments: those of :class:`_StableBaselinesAgent`)."""

    algorithm = "SAC"
    threaded = False   # its gradient steps take the time: threads were 0.6 to 1.0 times DummyVecEnv
    defaults = {"learning_starts": 200, "batch_size": 128, "learning_rate": 3e-4, "gamma": 0.99}
