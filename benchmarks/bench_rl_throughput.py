"""RL throughput: stable-baselines3's PPO and SAC, environment steps per second of
``learn``, on CGDA-v0 behind each vectorization SB3 can train on.

The vectorizations, each with 2 and 4 worlds of ``CGDA-v0`` (wax, the default
arguments): ``DummyVecEnv`` (the worlds one after another in this process, what
``make_vec_env`` gives, ``agents/rl.py``'s for SAC), ``SubprocVecEnv`` (a process
per world, pipes between), ``ThreadVecEnv`` (``DummyVecEnv`` with its worlds
stepped on threads, ``agents/rl.py``'s for PPO) and ``SB3VecEnv`` over
``CGDAVectorEnv`` (the worlds on threads, ``make_sb3_vec_env``). The algorithms have
``agents/rl.py``'s settings (PPO: rollouts of 50 steps per world, 10 epochs;
SAC: learning after 200 steps, one gradient step per vector step), torch on one
thread, ``VecNormalize`` as the agents wrap it. Each configuration learns once
to warm up (the workers start, the kernels load, SAC's learning starts), then
for ``steps`` timed steps, in ``rounds`` interleaved rounds; the figure is the
median over rounds, and × DummyVecEnv compares with the same algorithm and
number of worlds in the same round.

Run alone: ``python benchmarks/bench_rl_throughput.py`` (about 3 minutes;
``--quick`` about 1); ``bench_env.py`` prints it as its section 6.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import cgda_gym  # noqa: F401  (registers CGDA-v0)

from _tables import table

ALGORITHMS = ("PPO", "SAC")
WORLDS = (2, 4)
VECTORIZATIONS = ("DummyVecEnv", "SubprocVecEnv", "ThreadVecEnv", "SB3VecEnv (CGDAVectorEnv, threads)")


def _venv(kind: str, n: int):
    import gymnasium as gym
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    from cgda_gym.task.sb3 import ThreadVecEnv, make_sb3_vec_env

    classes = {"DummyVecEnv": None, "SubprocVecEnv": SubprocVecEnv, "ThreadVecEnv": ThreadVecEnv}
    if kind in classes:
        venv = make_vec_env(lambda: gym.make("CGDA-v0"), n_envs=n, seed=0, vec_env_cls=classes[kind])
    else:
        venv = make_sb3_vec_env(n)
        venv.seed(0)
    return venv


def _model(algorithm: str, venv):
    import torch
    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.vec_env import VecNormalize

    from agents.rl import PPOAgent, SACAgent

    torch.set_num_threads(1)
    cls, agent = {"PPO": (PPO, PPOAgent), "SAC": (SAC, SACAgent)}[algorithm]
    venv = VecNormalize(venv, norm_obs=True, norm_reward=algorithm == "PPO")   # as the agents do
    return cls("MlpPolicy", venv, seed=0, device="cpu", verbose=0, **agent.defaults)


def rl_throughput(steps: int = 1000, rounds: int = 2) -> tuple[list[list[str]], dict]:
    """The table's rows and, per (algorithm, worlds), the fastest vectorization and
    its × DummyVecEnv."""
    configs = [(a, n, k) for a in ALGORITHMS for n in WORLDS for k in VECTORIZATIONS]
    models = {}
    for a, n, k in configs:
        model = _model(a, _venv(k, n))
        model.learn(max(steps // 2, 300), reset_num_timesteps=False)   # warm-up
        models[(a, n, k)] = model
    rates = {c: [] for c in configs}
    for _ in range(rounds):
        for c in configs:
            model = models[c]
            before = model.num_timesteps
            t0 = time.perf_counter()
            model.learn(steps, reset_num_timesteps=False)
            rates[c].append((model.num_timesteps - before) / (time.perf_counter() - t0))
    for model in models.values():
        model.get_env().close()
    rows, best = [], {}
    for a in ALGORITHMS:
        for n in WORLDS:
            dummy = np.array(rates[(a, n, VECTORIZATIONS[0])])
            for k in VECTORIZATIONS:
                v = np.array(rates[(a, n, k)])
                x = v / dummy
                rows.append([a, str(n), k, f"{np.median(v):.0f}",
                             f"{np.median(x):.2f}× ({x.min():.2f} to {x.max():.2f})"])
                if (a, n) not in best or np.median(v) > best[(a, n)][1]:
                    best[(a, n)] = (k, float(np.median(v)), float(np.median(x)))
    return rows, best


def print_section(steps: int, rounds: int, heading: str = "## 6. RL throughput (stable-baselines3)") -> dict:
    rows, best = rl_throughput(steps, rounds)
    print(f"{heading}\n")
    print(f"environment steps per second of learn(), {steps} steps per round after a warm-up, "
          f"{rounds} rounds; torch on 1 thread\n")
    table(["algorithm", "worlds", "vectorization", "steps/s", "× DummyVecEnv"], rows)
    return best


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="300 steps, 1 round")
    parser.add_argument("--steps", type=int, default=None, help="timed steps per round (default 1000)")
    parser.add_argument("--rounds", type=int, default=None, help="rounds (default 2)")
    args = parser.parse_args(argv)
    print_section(args.steps or (300 if args.quick else 1000), args.rounds or (1 if args.quick else 2),
                  heading="## RL throughput (stable-baselines3)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
