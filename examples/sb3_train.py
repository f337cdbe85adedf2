"""Train stable-baselines3's PPO on `gymnasium.make("CGDA-v0", ...)`.

Four worlds at once through `cgda_gym.task.sb3.make_sb3_vec_env` (the native
vector environment on threads, in SB3's own VecEnv), the execution objective
as the reward, then the deterministic policy's episode against the action's
held-out human repetition.

    python examples/sb3_train.py [--action wax] [--steps 20000] [--seed 0]

A run that learns something takes 100,000 steps and more (10 steps an
episode); `cgda bench --preset rl` measures PPO and SAC at that budget.
"""

from __future__ import annotations

import argparse

import gymnasium as gym
from stable_baselines3 import PPO

import cgda_gym as cg
from cgda_gym.task.reward import EXECUTION_OBJECTIVE
from cgda_gym.task.sb3 import make_sb3_vec_env


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--action", default="wax")
    parser.add_argument("--steps", type=int, default=20_000, help="environment steps to train")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    venv = make_sb3_vec_env(num_envs=4, action=args.action, objective=EXECUTION_OBJECTIVE)
    model = PPO("MlpPolicy", venv, n_steps=max(8, min(256, args.steps // 4)), batch_size=32,
                seed=args.seed, verbose=0)
    model.learn(total_timesteps=args.steps)

    env = gym.make("CGDA-v0", action=args.action, objective=EXECUTION_OBJECTIVE)
    obs, info = env.reset(seed=0)
    terminated = truncated = False
    while not (terminated or truncated):
        action, _ = model.predict(obs, deterministic=True)
        obs, reward, terminated, truncated, info = env.step(action)
    base = env.unwrapped
    human = cg.discrepancy(base.human_samples(), base.reference_samples)
    print(f"{args.action}: PPO after {args.steps} steps: D = {info['discrepancy']:.4g}, "
          f"the human repetition's {human:.4g} (ratio {info['discrepancy'] / human:.3g})")


if __name__ == "__main__":
    main()
