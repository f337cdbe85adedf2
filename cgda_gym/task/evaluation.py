"""Whole-episode evaluation: the genome view of ``CGDA-v0`` and the batch
evaluator that rolls genomes through it.

An evolutionary agent treats an episode as one candidate: a genome of
``n_waypoints x len(joints)`` values in [-1, 1], waypoint after waypoint
(:class:`GenomeSpace`). A :class:`TrajectoryEvaluator` keeps its environments
between batches on one of the :data:`BACKENDS` (``serial``, ``thread``,
``process``, ``ray``; :mod:`cgda_gym.task.backends`) and returns each genome's
discrepancy D, the negative of its episode return. Every backend gives the
same values bit for bit: an episode depends only on its genome and the reset
seed.
"""

from __future__ import annotations

import functools

import numpy as np

from ..errors import UserError
from ..validation import check_choice, check_int
from .backends import BACKENDS, ProcessBackend, RayBackend, SerialBackend, ThreadBackend
from .genome import GenomeSpace
from .rollout import rollout
from .registry import get_action

__all__ = ["GenomeSpace", "TrajectoryEvaluator", "rollout", "BACKENDS", "SerialBackend",
           "ThreadBackend", "ProcessBackend", "RayBackend"]


def make_env(**env_kwargs):
    """A new ``CGDAEnv`` (a picklable factory: ``functools.partial(make_env, ...)``)."""
    from .env import CGDAEnv
    return CGDAEnv(**env_kwargs)


class TrajectoryEvaluator:
    """Evaluates batches of whole-episode genomes.

    Args:
        env_kwargs: keyword arguments of ``CGDA-v0`` (``ground_truth``
            defaults to False here: optimizers need only D). The action is
            resolved to its spec here, and the spec itself (its data, not a
            name) goes to the workers. The environments that evaluate genomes
            default to ``reward_mode="sparse"``: an optimizer needs only the
            episode's objective, which a sparse episode computes once, at its
            end (a dense one at every step, for its rewards), and returns
            exactly (a dense return is the sum of the steps' changes).
            :attr:`make_env`, which agents that learn from rewards train on,
            keeps ``CGDA-v0``'s dense default.
        workers: evaluation workers: at most the usable cores for ``thread``
            and ``process``, the cluster's CPUs for ``ray``.
        seed: the ``reset`` seed of every episode (None: fresh randomness).
        backend: one of :data:`BACKENDS` (None: ``ray`` if ``ray_address`` is
            given, else ``serial`` for one worker, ``process`` for more).
        ray_address: the Ray cluster to evaluate on (``host:port``; None:
            ``$RAY_ADDRESS``, else a local Ray for the run); ``ray`` only.

    Attributes:
        genome_size, home_genome: of the :class:`GenomeSpace`; bounds are
            [-1, 1] for every value.
        waypoint_size: the genes of one waypoint (the env's joints).
        make_env: a picklable factory of the environment being evaluated
            (with the rewards given: dense unless ``env_kwargs`` say otherwise).
        env: this process's own evaluating environment (it plays single genomes).
        evaluations: episodes run so far.
    """

    def __init__(self, env_kwargs: dict | None = None, workers: int = 1, seed: int | None = 0,
                 backend: str | None = None, ray_address: str | None = None):
        if ray_address is not None and (not isinstance(ray_address, str) or not ray_address):
            raise UserError(f"ray_address must be a cluster's host:port or None, got {ray_address!r}")
        self.workers = check_int(workers, "workers", 1)
        self.backend_name = backend or ("ray" if ray_address else "serial" if workers == 1 else "process")
        check_choice(self.backend_name, "backend", BACKENDS)
        if self.backend_name == "serial" and self.workers != 1:
            raise UserError(f"the serial backend evaluates with 1 worker, not {workers}: "
                            "choose backend='thread', 'process' or 'ray' for more")
        if ray_address is not None and self.backend_name != "ray":
            raise UserError(f"ray_address is for the ray backend, not {self.backend_name!r}")
        env_kwargs = {"ground_truth": False, **(env_kwargs or {})}
        env_kwargs["action"] = get_action(env_kwargs.get("action", "wax")).portable()
        self.env_kwargs = env_kwargs
        self.seed = seed
        self.make_env = functools.partial(make_env, **env_kwargs)
        evaluating = functools.partial(make_env, **{"reward_mode": "sparse", **env_kwargs})
        self._local = SerialBackend(evaluating)
        self.env = self._local.env
        space = GenomeSpace(self.env)
        self.genome_size = space.size
        self.home_genome = space.home
        self.waypoint_size = space.n_joints
        self.evaluations = 0
        self._backend = None
        if self.backend_name != "serial":
            options = {"address": ray_address} if self.backend_name == "ray" else {}
            try:
                self._backend = BACKENDS[self.backend_name](evaluating, self.workers, **options)
            except BaseException:
                self._local.close()
                raise

    @functools.cached_property
    def imitation(self):
        """The :class:`~cgda_gym.task.imitation.Imitation` of the action (None,
        with :attr:`demonstration_error` saying why, when it has no motion to
        imitate)."""
        from .imitation import imitate

        try:
            return imitate(self.env)
        except ValueError as err:
            self.demonstration_error = str(err)
            return None

    #: why the action has no :attr:`demonstration` (None while it has one, or before it is asked)
    demonstration_error: str | None = None

    @property
    def demonstration(self) -> np.ndarray | None:
        """The genome of the demonstrated motion through the arm's inverse
        kinematics (:func:`~cgda_gym.task.imitation.imitate`, computed on first
        use), clipped to the genome's bounds [-1, 1]; None when the action has
        no motion to imitate (:attr:`demonstration_error` says why)."""
        imitation = self.imitation
        return None if imitation is None else np.clip(imitation.genome, -1.0, 1.0)

    @property
    def backend(self):
        """The backend that evaluates batches (for one genome, :attr:`env` plays it)."""
        return self._backend or self._local

    def __call__(self, genomes) -> np.ndarray:
        return self.evaluate(genomes)

    def evaluate(self, genomes) -> np.ndarray:
        """D of each genome of ``genomes`` (B, genome_size), values in [-1, 1]."""
        genomes = np.asarray(genomes, dtype=np.float64)
        if genomes.ndim == 1:
            genomes = genomes[None]
        if genomes.ndim != 2 or genomes.shape[1] != self.genome_size:
            raise UserError(f"genomes must have shape (batch, {self.genome_size}), got {genomes.shape}")
        if not np.isfinite(genomes).all():
            row = int(np.argmax(~np.isfinite(genomes).all(axis=1)))
            raise UserError(f"genome {row} holds a non-finite value")
        if len(genomes) == 0:
            return np.zeros(0)
        backend = self._local if self._backend is None or len(genomes) == 1 else self._backend
        values = backend.evaluate(genomes, self.seed)
        self.evaluations += len(genomes)
        return values

    def close(self) -> None:
        if self._backend is not None:
            self._backend.close()
            self._backend = None
        self._local.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
