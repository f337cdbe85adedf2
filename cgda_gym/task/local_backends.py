"""The backends of this machine: ``serial`` (this process), ``thread`` (this
process's threads) and ``process`` (spawned worker processes), with what
every backend shares: the bounds on workers, the chunks of a batch and
:func:`play`. :mod:`cgda_gym.task.backends` describes them all and holds
the registry, :data:`~cgda_gym.task.backends.BACKENDS`.
"""

from __future__ import annotations

import logging
import multiprocessing
import multiprocessing.context
import os
import signal
import sys
import threading
import time
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
from concurrent.futures.process import BrokenProcessPool

import numpy as np

from ..errors import UserError
from ..limits import usable_cores
from ..validation import check_int

__all__ = ["SerialBackend", "ThreadBackend", "ProcessBackend", "play"]

LOG = logging.getLogger("cgda_gym.evaluation")

#: How often a worker process checks that its parent is alive, seconds.
PARENT_POLL_S = 0.2
#: The exit status of a worker process whose parent died.
ORPHAN_EXIT_STATUS = 3
#: Times one batch may lose a worker (and re-run the lost chunks) before the
#: evaluation gives up: a genome that crashes every worker it meets must end
#: the run with a message, not loop.
MAX_WORKER_DEATHS = 3


def check_workers(workers, limit: int, what: str) -> int:
    """``workers``, an integer from 1 to ``limit`` (``what`` says what bounds it)."""
    workers = check_int(workers, "workers", 1)
    if workers > limit:
        raise UserError(f"workers={workers} is more than {what}: use at most {limit} workers")
    return workers


def chunks(n: int, parts: int) -> list[slice]:
    """``n`` items as at most ``parts`` contiguous, nearly equal slices."""
    bounds = np.linspace(0, n, min(parts, n) + 1).round().astype(int)
    return [slice(a, b) for a, b in zip(bounds[:-1], bounds[1:])]


def play(env, genomes: np.ndarray, seed) -> np.ndarray:
    """D of each genome of ``genomes``, played one after another through ``env``."""
    from .rollout import rollout
    return np.array([rollout(env, g, seed)[0] for g in genomes], dtype=np.float64)


# ------------------------------------------------------------------ serial
class SerialBackend:
    """Evaluates in this process, on one environment kept between batches."""

    def __init__(self, env_factory, workers: int = 1):
        if workers != 1:
            raise UserError(f"the serial backend evaluates with 1 worker, not {workers}")
        self.workers = 1
        self.env = env_factory()

    def evaluate(self, genomes: np.ndarray, seed) -> np.ndarray:
        return play(self.env, genomes, seed)

    def close(self) -> None:
        self.env.close()


# ------------------------------------------------------------------ thread
class ThreadBackend:
    """Evaluates in this process on ``workers`` threads, each owning one
    environment that it made and only it steps (so an OpenGL camera's context
    stays on its thread)."""

    def __init__(self, env_factory, workers: int = 2):
        self.workers = check_workers(workers, usable_cores(),
                                      f"the {usable_cores()} usable cores of this machine")
        self._threads = [ThreadPoolExecutor(1, thread_name_prefix=f"cgda-eval-{i}")
                         for i in range(self.workers)]
        self._envs = []
        try:
            for future in [t.submit(env_factory) for t in self._threads]:
                self._envs.append(future.result())
        except BaseException:
            self.close()
            raise

    def evaluate(self, genomes: np.ndarray, seed) -> np.ndarray:
        futures = [thread.submit(play, env, genomes[part], seed)
                   for thread, env, part in zip(self._threads, self._envs, chunks(len(genomes), self.workers))]
        return np.concatenate([f.result() for f in futures])

    def close(self) -> None:
        for thread, env in zip(self._threads, self._envs):
            thread.submit(env.close).result()
        for thread in self._threads:
            thread.shutdown()
        self._envs, self._threads = [], []


# ------------------------------------------------------------------ process
class _QuietSpawnProcess(multiprocessing.context.SpawnProcess):
    """A spawned process that starts with SIGINT blocked (a signal mask is
    inherited through fork and exec): the Ctrl-C a terminal sends to the
    whole foreground process group reaches only the parent, which stops the
    workers, and no worker prints a traceback, even during its start-up."""

    def start(self):
        if not hasattr(signal, "pthread_sigmask"):
            return super().start()
        previous = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
        try:
            return super().start()
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, previous)


class _QuietSpawnContext(multiprocessing.context.SpawnContext):
    Process = _QuietSpawnProcess


_WORKER_ENV = None


def _exit_with_parent(parent_pid: int) -> None:
    """End this process as soon as ``parent_pid`` is no longer its parent (it
    died: the process was handed to init or a subreaper). A polling thread
    rather than Linux's PR_SET_PDEATHSIG, which fires when the parent's
    *thread* that started the worker ends, and is Linux only."""
    def watch():
        while os.getppid() == parent_pid:
            time.sleep(PARENT_POLL_S)
        os._exit(ORPHAN_EXIT_STATUS)
    threading.Thread(target=watch, name="cgda-parent-watch", daemon=True).start()


def _worker_init(env_factory, parent_pid: int, log_to_file: bool = True) -> None:
    global _WORKER_ENV
    if hasattr(signal, "SIGINT"):
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    _exit_with_parent(parent_pid)
    if not log_to_file:   # as the process that started it: MuJoCo's warnings to the console alone
        import mujoco

        log = mujoco.MjLogConfig.get()
        log.logto_file = False
        log.set()
    _WORKER_ENV = env_factory()


def _logs_to_file() -> bool:
    """Whether MuJoCo writes its warnings to MUJOCO_LOG.TXT in this process."""
    import mujoco

    return not hasattr(mujoco, "MjLogConfig") or bool(mujoco.MjLogConfig.get().logto_file)


def _worker_batch(genomes: np.ndarray, seed) -> np.ndarray:
    return play(_WORKER_ENV, genomes, seed)


#: Why a script's process backend cannot start its workers, and the fix.
UNGUARDED = ("the process backend's workers are spawned, and each imports the script that "
             "started them: a script must start its runs under  if __name__ == \"__main__\":  "
             "(or use backend='serial' or 'thread')")


def _importing_the_script() -> bool:
    """True in a spawned worker while it imports the script of its parent."""
    # multiprocessing's own test for "started before bootstrapping finished"
    return bool(getattr(multiprocessing.current_process(), "_inheriting", False))


def _run_from_a_script() -> bool:
    main = sys.modules.get("__main__")
    return bool(getattr(main, "__file__", None)) and not hasattr(sys, "ps1")


class ProcessBackend:
    """Evaluates in ``workers`` spawned processes, each keeping one
    environment; a batch is split into contiguous chunks, one per worker. A
    worker that dies (killed, out of memory, a crash) breaks the pool: a new
    pool is started and the chunks not finished run again on it."""

    def __init__(self, env_factory, workers: int = 2):
        if _importing_the_script():
            raise RuntimeError(UNGUARDED)
        self.workers = check_workers(workers, usable_cores(),
                                      f"the {usable_cores()} usable cores of this machine")
        self._env_factory = env_factory
        self._pool = self._new_pool()
        self._batches = 0  # finished: a pool that never finished one may never have started

    def _new_pool(self) -> ProcessPoolExecutor:
        return ProcessPoolExecutor(self.workers, mp_context=_QuietSpawnContext(),
                                   initializer=_worker_init,
                                   initargs=(self._env_factory, os.getpid(), _logs_to_file()))

    def worker_pids(self) -> list[int]:
        """The pids of the worker processes started so far (they start with
        the first batches that need them)."""
        return sorted(getattr(self._pool, "_processes", None) or {})

    def evaluate(self, genomes: np.ndarray, seed) -> np.ndarray:
        parts = chunks(len(genomes), self.workers)
        results: list = [None] * len(parts)
        todo, deaths = list(range(len(parts))), 0
        try:
            while todo:
                futures, lost = {}, []
                for i in todo:
                    try:
                        futures[i] = self._pool.submit(_worker_batch, genomes[parts[i]], seed)
                    except BrokenProcessPool:
                        lost.append(i)
                for i, future in futures.items():
                    try:
                        results[i] = future.result()
                    except BrokenProcessPool:
                        lost.append(i)
                todo = sorted(lost)
                if todo:
                    deaths += 1
                    self._restart(genomes, parts, todo, deaths)
        except KeyboardInterrupt:
            self._terminate()  # the workers ignore Ctrl-C: stop them now, not after their chunk
            raise
        self._batches += 1
        return np.concatenate(results)

    def _restart(self, genomes, parts, todo, deaths) -> None:
        n = sum(len(genomes[parts[i]]) for i in todo)
        if deaths > MAX_WORKER_DEATHS:
            if self._batches == 0 and _run_from_a_script():
                raise RuntimeError(f"the worker processes died {deaths} times before finishing a "
                                   f"first batch: {UNGUARDED} (else see their own error above)")
            raise RuntimeError(f"worker processes died {deaths} times during one batch; the last "
                               f"time {n} of its {len(genomes)} genomes were unfinished: the "
                               "environment may crash on them, or the workers cannot start "
                               "(see their own error above)")
        LOG.warning("a worker process died during a batch: starting %d new workers and running "
                    "the %d unfinished genomes (of %d) again", self.workers, n, len(genomes))
        self._pool.shutdown(wait=True)
        self._pool = self._new_pool()

    def _terminate(self) -> None:
        for process in list((getattr(self._pool, "_processes", None) or {}).values()):
            process.terminate()
        self._pool.shutdown(wait=False, cancel_futures=True)

    def close(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)
