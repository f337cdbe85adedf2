"""Playing one genome through an environment: what every evaluation backend
and the run's report do with a genome (its own module, so that the backends
and the evaluator import it without importing each other)."""

from __future__ import annotations

import numpy as np

__all__ = ["rollout"]


def rollout(env, genome: np.ndarray, seed: int | None = 0) -> tuple[float, dict]:
    """Play one genome through ``env`` (a :class:`~cgda_gym.task.env.CGDAEnv`, or a
    wrapper of one, such as RecordVideo); returns (the episode's objective,
    the last step's info): minus the episode's return."""
    base = env.unwrapped
    waypoints = np.asarray(genome, dtype=np.float64).reshape(base.n_waypoints, len(base.joints))
    env.reset(seed=seed)
    total = 0.0
    info = {}
    for action in waypoints:
        _, reward, terminated, truncated, info = env.step(action)
        total += reward
        if terminated or truncated:
            break
    return -total, info
