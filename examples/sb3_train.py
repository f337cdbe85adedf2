"""Train stable-baselines3's PPO on `gymnasium.make("CGDA-v0", ...)`.

Four worlds at once through `cgda_gym.task.sb3.make_sb3_vec_env` (the native
vector environment on threads, in SB3's own VecEnv), the execution objective
(`objective="human-level+excess"`, what `cgda execute` optimizes) as the reward, then
the deterministic policy's episode scored by the episode's judge: every
measure against the action's held-out human repetition's, and the verdict.

    python examples/sb3_train.py [--action wax] [--steps 20000] [--seed 0]

A run that learns something takes 100,000 steps and more (10 steps an
episode); `cgda bench --preset rl` measures PPO and SAC at that budget.
"""

from __future__ import annotations

import argparse

import gymnasium as gym
from stable_baselines3 import PPO

import cgda_gym  # noqa: F401  (registers CGDA-v0)
from cgda_gym.task.judge import EXECUTION_OBJECTIVE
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
    judge = env.unwrapped.judge
    score = judge.score(info["trajectory"])
    print(f"{args.action}: PPO after {args.steps} steps: {EXECUTION_OBJECTIVE} objective "
          f"{info['objective']:.4g} (the human repetition's {judge.human_objective():.4g}), "
          f"D = {score.discrepancy:.4g} (the human's {score.yardstick.discrepancy:.4g})")
    print("each measure over the human repetition's: "
          + ", ".join(f"{name} {ratio:.2f}" for name, ratio in score.ratios.items()))
    print(score.verdict())
    env.close()
    venv.close()


if __name__ == "__main__":
    main()
