"""Whole-episode evaluation: roll genomes through ``CGDA-v0``, get their D.

An evolutionary agent treats an episode as one candidate: a genome of
``n_waypoints x len(joints)`` values in [-1, 1], waypoint after waypoint. A
:class:`TrajectoryEvaluator` keeps its environments between batches (one in
this process, or one per worker process) and returns each genome's
discrepancy D, the negative of its episode return.
"""

from __future__ import annotations

import multiprocessing
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from .._checks import check_int

__all__ = ["TrajectoryEvaluator", "rollout"]


def rollout(env, genome: np.ndarray, seed: int | None = 0) -> tuple[float, dict]:
    """Play one genome through ``env`` (a :class:`~cgda_gym.task.env.CGDAEnv`, or a
    wrapper of one, such as RecordVideo); returns (D, the last step's info).
    D is minus the episode's return."""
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


_WORKER_ENV = None


def _worker_init(env_kwargs: dict) -> None:
    global _WORKER_ENV
    from .env import CGDAEnv
    _WORKER_ENV = CGDAEnv(**env_kwargs)


def _worker_batch(genomes: np.ndarray, seed) -> np.ndarray:
    return np.array([rollout(_WORKER_ENV, g, seed)[0] for g in genomes])


class TrajectoryEvaluator:
    """Evaluates batches of whole-episode genomes.

    Args:
        env_kwargs: keyword arguments of ``CGDA-v0`` (``ground_truth`` defaults
            to False here: optimizers need only D).
        workers: 1 evaluates in this process; more start that many worker
            processes, each keeping one environment.
        seed: the ``reset`` seed of every episode (None: fresh randomness).

    Attributes:
        genome_size: values per genome; bounds are [-1, 1] for every value.
        evaluations: episodes run so far.
    """

    def __init__(self, env_kwargs: dict | None = None, workers: int = 1, seed: int | None = 0):
        from .env import CGDAEnv

        self.env_kwargs = {"ground_truth": False, **(env_kwargs or {})}
        self.workers = check_int(workers, "workers", 1)
        self.seed = seed
        self.env = CGDAEnv(**self.env_kwargs)
        self.genome_size = self.env.genome_size
        self.home_genome = self.env.home_genome
        self.evaluations = 0
        self._pool = None
        if workers > 1:
            self._pool = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"),
                                             initializer=_worker_init, initargs=(self.env_kwargs,))

    def __call__(self, genomes) -> np.ndarray:
        return self.evaluate(genomes)

    def evaluate(self, genomes) -> np.ndarray:
        """D of each genome of ``genomes`` (B, genome_size), values in [-1, 1]."""
        genomes = np.asarray(genomes, dtype=np.float64)
        if genomes.ndim == 1:
            genomes = genomes[None]
        if genomes.ndim != 2 or genomes.shape[1] != self.genome_size:
            raise ValueError(f"genomes must have shape (batch, {self.genome_size}), got {genomes.shape}")
        if not np.isfinite(genomes).all():
            row = int(np.argmax(~np.isfinite(genomes).all(axis=1)))
            raise ValueError(f"genome {row} holds a non-finite value")
        if self._pool is None or len(genomes) == 1:
            values = np.array([rollout(self.env, g, self.seed)[0] for g in genomes])
        else:
            chunks = np.array_split(genomes, min(self.workers, len(genomes)))
            values = np.concatenate(list(self._pool.map(_worker_batch, chunks,
                                                        [self.seed] * len(chunks))))
        self.evaluations += len(genomes)
        return values

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown()
            self._pool = None
        self.env.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
