"""The limits on what cgda-gym reads and runs, in one place.

Every input a user (or a file a user names) can make large is bounded, and
checked before anything large is allocated, inflated or solved: a small file
must never hang a run or exhaust memory. An input over a limit is refused
with a message naming the input, the limit and this module.

=================================  ===============  ==================================================
limit                              value            what it bounds
=================================  ===============  ==================================================
``MAX_REFERENCE_POINTS``           1,000            points K of a loaded generalization (loading one
                                                    solves a dense K x K system)
``MAX_TRAJECTORY_SAMPLES``         200,000          samples of one trajectory (a text or ``.npz``
                                                    file; DTW costs samples x samples)
``MAX_FEATURES``                   1,000            features (columns) of a trajectory or reference
``MAX_STREAM_REFERENCE_SAMPLES``   10,000           a reference sampled at an online query's frame
                                                    rate (every frame costs this many cells a feature)
``MAX_TEXT_FILE_BYTES``            256 MiB          size of a text trajectory file, before it is read
``MAX_ARRAY_BYTES``                1 GiB            one array of an ``.npz`` file, from its header,
                                                    before it is inflated
``MAX_NPZ_BYTES``                  2 GiB            the declared uncompressed size of all of an
                                                    ``.npz`` file's members together
``MAX_SPEC_FILE_BYTES``            1 MiB            an action spec or bench config file
``MAX_DTW_CELLS``                  2 * 10**10       cells of the warping matrices of one ``cgda recognize``
                                                    query, over its references and features (a query of
                                                    N samples against a reference sampled alike: N * N
                                                    per feature; about 30 s here)
``MAX_POPULATION``                 100,000          an agent's population (candidates held at once)
``MAX_DIMENSION``                  10,000           genes of one genome (``agents.Problem.dimension``:
                                                    CMA-ES holds a dimension-squared matrix)
``MAX_VECTOR_ENVS``                1,024            worlds of one ``gymnasium.make_vec("CGDA-v0")``
                                                    (each a model, its data and a camera: ~6 MB)
``MAX_BUDGET``                     10**9            evaluations of one run (``--max-evals``, ``budget``)
``MAX_SEED``                       2**32 - 1        a run's seed (``--seed``, a bench's ``seeds``, an
                                                    agent's ``Problem.seed``): stable-baselines3 seeds
                                                    ``np.random.seed`` and optuna's samplers a
                                                    ``RandomState``, which take at most this
``MAX_BENCH_JOBS``                 10,000           jobs one bench config plans
``MAX_CONCURRENT_JOBS``            64               ``cgda bench --jobs`` (runs at once); a bench runs
                                                    at most usable cores // workers at once
``RAY_CONNECT_TIMEOUT_S``          30 s             connecting to a Ray cluster (``--ray-address``,
                                                    ``$RAY_ADDRESS``); ``$CGDA_RAY_CONNECT_TIMEOUT_S``
                                                    overrides it
``MAX_RAY_CONNECT_TIMEOUT_S``      1 day            the longest ``$CGDA_RAY_CONNECT_TIMEOUT_S`` taken
=================================  ===============  ==================================================

Other modules keep limits of their own beside what they bound (the episode's
frames and physics steps and the camera's resolution in
:mod:`cgda_gym.task.env`, a run's candidates per ask in
:mod:`cgda_gym.app.config`); this table is the list of those about inputs.
"""

from __future__ import annotations

import os

from .errors import UserError

__all__ = ["MAX_REFERENCE_POINTS", "MAX_TRAJECTORY_SAMPLES", "MAX_FEATURES", "MAX_TEXT_FILE_BYTES",
           "MAX_ARRAY_BYTES", "MAX_NPZ_BYTES", "MAX_SPEC_FILE_BYTES", "MAX_POPULATION", "MAX_DTW_CELLS", "MAX_DIMENSION", "MAX_BUDGET",
           "MAX_SEED", "MAX_BENCH_JOBS", "MAX_VECTOR_ENVS", "MAX_CONCURRENT_JOBS", "RAY_CONNECT_TIMEOUT_S", "MAX_RAY_CONNECT_TIMEOUT_S", "usable_cores", "ray_connect_timeout_s"]

MAX_REFERENCE_POINTS = 1_000
MAX_TRAJECTORY_SAMPLES = 200_000
MAX_FEATURES = 1_000
MAX_STREAM_REFERENCE_SAMPLES = 10_000
MAX_TEXT_FILE_BYTES = 256 * 2 ** 20
MAX_ARRAY_BYTES = 2 ** 30
MAX_NPZ_BYTES = 2 * 2 ** 30
MAX_SPEC_FILE_BYTES = 2 ** 20
MAX_POPULATION = 100_000
MAX_DTW_CELLS = 2 * 10 ** 10
MAX_DIMENSION = 10_000
MAX_VECTOR_ENVS = 1_024
MAX_BUDGET = 10 ** 9
MAX_SEED = 2 ** 32 - 1
MAX_BENCH_JOBS = 10_000
MAX_CONCURRENT_JOBS = 64
RAY_CONNECT_TIMEOUT_S = 30.0
#: The longest ``$CGDA_RAY_CONNECT_TIMEOUT_S`` taken (a day; the socket's clock overflows far beyond).
MAX_RAY_CONNECT_TIMEOUT_S = 86400.0


def usable_cores() -> int:
    """The cores this process may run on (its CPU affinity, e.g. a container's
    or ``taskset``'s share), not the machine's count."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def ray_connect_timeout_s() -> float:
    """:data:`RAY_CONNECT_TIMEOUT_S`, or ``$CGDA_RAY_CONNECT_TIMEOUT_S`` when set
    to a positive number of seconds."""
    text = os.environ.get("CGDA_RAY_CONNECT_TIMEOUT_S")
    if not text:
        return RAY_CONNECT_TIMEOUT_S
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not 0 < value <= MAX_RAY_CONNECT_TIMEOUT_S:
        raise UserError(f"$CGDA_RAY_CONNECT_TIMEOUT_S must be a positive number of seconds, at most "
                        f"{MAX_RAY_CONNECT_TIMEOUT_S:g} (a day), got {text!r}")
    return value
