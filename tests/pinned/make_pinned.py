"""Writes tests/pinned/cgda-v0.npz: episodes of the registered ``CGDA-v0``
that ``tests/test_pinned.py`` holds every later version to.

Run it only when a change to CGDA-v0's episodes is meant, which Gymnasium's
rule says is a new environment version instead (see the env's Version
History). ``python tests/pinned/make_pinned.py`` from the repository.
"""

import json
import pathlib
import sys

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
OUT = HERE / "cgda-v0.npz"
FORMAT_VERSION = 1

#: (name, gym.make keyword arguments, seed of the actions): the four actions, the
#: scene variants, a robot of another kind, the human objectives, a sparse reward
#: and the Kinect's noise, each one short episode
CASES = [
    ("move", {"action": "move"}, 0),
    ("rotate", {"action": "rotate"}, 1),
    ("wax", {"action": "wax"}, 2),
    ("paint", {"action": "paint"}, 3),
    ("move-blocked", {"action": "move", "variant": "blocked", "obstacle_cost": 1.0}, 4),
    ("wax-shifted-start", {"action": "wax", "variant": "shifted-start"}, 5),
    ("rotate-other-arm", {"action": "rotate", "variant": "other-arm"}, 6),
    ("wax-human-level", {"action": "wax", "objective": "human-level"}, 7),
    ("move-human-level+excess", {"action": "move", "objective": "human-level+excess"}, 8),
    ("rotate-sparse-dependent", {"action": "rotate", "objective": "dependent", "reward_mode": "sparse"}, 9),
    ("wax-noise", {"action": "wax", "camera_noise": True, "reset_noise_scale": 0.05}, 10),
]


def episode(kwargs: dict, seed: int) -> dict:
    """One episode from reset(seed): waypoints drawn about the start pose."""
    import gymnasium as gym

    import cgda_gym  # noqa: F401  (registers CGDA-v0)

    env = gym.make("CGDA-v0", **kwargs)
    try:
        obs, info = env.reset(seed=seed)
        rng = np.random.default_rng(seed)
        low, high = env.action_space.low, env.action_space.high
        actions, observations, rewards, objectives = [], [obs], [], []
        done = False
        while not done:
            action = np.clip(obs[-1 - len(low):-1] + rng.normal(0.0, 0.15, len(low)), low, high)
            action = action.astype(env.action_space.dtype)
            obs, reward, terminated, truncated, info = env.step(action)
            actions.append(action)
            observations.append(obs)
            rewards.append(reward)
            objectives.append(info["objective"])
            done = terminated or truncated
        return {"actions": np.array(actions), "observations": np.array(observations),
                "rewards": np.array(rewards), "objectives": np.array(objectives)}
    finally:
        env.close()


def main() -> int:
    import mujoco

    import cgda_gym

    arrays = {}
    for name, kwargs, seed in CASES:
        for key, value in episode(kwargs, seed).items():
            arrays[f"{name}/{key}"] = value
    header = {"format_version": FORMAT_VERSION, "id": "CGDA-v0", "cgda_gym": cgda_gym.__version__,
              "mujoco": mujoco.__version__, "cases": [[n, k, s] for n, k, s in CASES]}
    np.savez_compressed(OUT, header=np.array(json.dumps(header)), **arrays)
    print(f"wrote {OUT} ({len(CASES)} episodes)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
