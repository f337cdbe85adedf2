"""Where a batch of genomes is played: the evaluation backends.

A backend is a class ``(env_factory, workers)`` with ``evaluate(genomes,
seed) -> D`` and ``close()``; it keeps its environments between batches and
splits each batch into contiguous chunks, one per worker. An episode depends
only on its genome and the reset seed, so every backend, with any number of
workers, returns the same values bit for bit.

* ``serial``: this process, one environment.
* ``thread``: this process, one environment per worker thread. A waypoint's
  frames run in one compiled call that releases the GIL
  (:mod:`cgda_gym.world.engine`); only the step's own Python holds it, so
  two threads run about 1.8 times one thread's episodes (PAINT steps frame
  by frame, for its spray, and holds it more often).
* ``process``: spawned worker processes. A worker that dies mid-batch breaks
  the pool; the pool is started again and the unfinished chunks re-run on
  the new workers (logged on ``cgda_gym.evaluation``). Workers exit when their
  parent dies and never see a Ctrl-C meant for the parent.
* ``ray``: Ray actors, one per worker, each owning an environment; on a
  cluster (``address``, else ``$RAY_ADDRESS``) or on a local Ray started for
  the run and shut down at ``close()``. A dead actor is replaced and its chunk
  re-run. Ray is an optional extra: ``pip install "cgda-gym[ray]"``.

Workers are bounded by the usable cores (``os.sched_getaffinity``) for
``thread`` and ``process``, and by the cluster's CPUs for ``ray``. This
module holds ``ray`` and the registry, :data:`BACKENDS`; the backends of one
machine are in :mod:`cgda_gym.task.local_backends`.
"""

from __future__ import annotations

import os
import shutil
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

from ..limits import usable_cores
from ..validation import check_int
from .local_backends import (LOG, MAX_WORKER_DEATHS, ORPHAN_EXIT_STATUS, PARENT_POLL_S, ProcessBackend,
                             SerialBackend, ThreadBackend, check_workers, chunks, play)

# (SerialBackend, ThreadBackend, ProcessBackend and play import from here too;
# cgda_gym.task.local_backends documents them)
__all__ = ["BACKENDS", "RayBackend", "usable_cores"]

#: How long Ray may take to place and start an actor (import, environment).
RAY_ACTOR_START_TIMEOUT_S = 300.0
#: The object store of a local Ray: batches are a few kilobytes.
RAY_LOCAL_OBJECT_STORE_BYTES = 128 * 2 ** 20
#: The node address of a local Ray on Linux. Ray replaces 127.0.0.1 by the
#: machine's network address; any other address of 127/8 (all loopback on
#: Linux) keeps a run's own Ray off the network. Elsewhere Ray itself uses
#: 127.0.0.1 for a single machine.
RAY_LOCAL_NODE_IP = "127.0.0.2" if sys.platform.startswith("linux") else None


# ------------------------------------------------------------------ ray
#: The session folders of local Rays (in the temporary folder): PREFIX<pid>-<random>.
RAY_TEMP_PREFIX = "cgda-ray-"


def _sweep_ray_folders() -> None:
    """Remove the session folders of local Rays whose run is gone (killed
    before it could remove its own)."""
    for folder in Path(tempfile.gettempdir()).glob(f"{RAY_TEMP_PREFIX}*-*"):
        pid = folder.name[len(RAY_TEMP_PREFIX):].split("-", 1)[0]
        if not pid.isdigit():
            continue
        try:
            os.kill(int(pid), 0)
        except ProcessLookupError:
            shutil.rmtree(folder, ignore_errors=True)
        except OSError:
            pass


def _exit_with_driver(driver_pid: int) -> None:
    """End this process as soon as the process ``driver_pid`` (on this machine)
    is gone: a local Ray's actors do not outlive a run killed with kill -9."""
    def watch():
        while True:
            try:
                os.kill(driver_pid, 0)
            except ProcessLookupError:
                os._exit(ORPHAN_EXIT_STATUS)
            except OSError:  # it exists, under another user: keep watching
                pass
            time.sleep(PARENT_POLL_S)
    threading.Thread(target=watch, name="cgda-driver-watch", daemon=True).start()


class _EnvWorker:
    """A Ray actor's state: one environment kept between batches; on a local
    Ray (``driver_pid`` given), it ends with the process that started the run."""

    def __init__(self, env_factory, driver_pid: int | None = None):
        if driver_pid is not None:
            _exit_with_driver(driver_pid)
        self.env = env_factory()

    def pid(self) -> int:
        return os.getpid()

    def evaluate(self, genomes: np.ndarray, seed) -> np.ndarray:
        return play(self.env, genomes, seed)


def _import_ray():
    try:
        import ray
    except ImportError as err:
        raise ImportError("the ray backend needs Ray: pip install 'cgda-gym[ray]' "
                          "(or pip install ray)") from err
    return ray


def _check_reachable(address: str) -> None:
    """ConnectionError naming ``address`` unless a TCP connection to it (a
    ``host:port``, ``ray://`` or not) opens within :func:`cgda_gym.limits.ray_connect_timeout_s`
    (Ray itself retries an unreachable address for minutes). Addresses of
    other forms (``auto``) are left to Ray."""
    import socket

    from ..limits import ray_connect_timeout_s

    host, sep, port = address.removeprefix("ray://").rpartition(":")
    if not sep or not port.isdigit() or not host:
        return
    timeout = ray_connect_timeout_s()
    try:
        with socket.create_connection((host.strip("[]"), int(port)), timeout=timeout):
            pass
    except OSError as err:
        raise ConnectionError(f"cannot reach the Ray cluster at {address} (tried for at most "
                              f"{timeout:g} s: {err.strerror or err}); check --ray-address or "
                              "$RAY_ADDRESS, or leave both unset for a local Ray") from None


class RayBackend:
    """Evaluates on ``workers`` Ray actors (one CPU each), each owning one
    environment kept between batches; a batch is split into contiguous
    chunks, one per actor. An actor that dies is replaced by a new one, which
    runs its chunk again.

    Args:
        env_factory: a picklable factory of the environment; the cluster's
            nodes need cgda-gym installed (the same version).
        workers: actors, at most the cluster's CPUs.
        address: a Ray cluster's address (``host:port``); None: ``$RAY_ADDRESS``,
            else a local Ray is started with ``workers`` CPUs and stopped at
            :meth:`close`. If this process is already connected to Ray
            (``ray.init`` by the caller), that connection is used and kept.
    """

    def __init__(self, env_factory, workers: int = 2, address: str | None = None):
        ray = self._ray = _import_ray()
        self.workers = check_int(workers, "workers", 1)
        self._env_factory = env_factory
        self._actors: list = []
        self._pids: list[int] = []
        self._connected = False
        self._temp_dir: str | None = None
        self._driver_pid: int | None = None
        address = address or os.environ.get("RAY_ADDRESS") or None
        if ray.is_initialized():
            self.address = "the Ray this process is connected to"
        elif address is not None:
            self.address = f"the Ray cluster at {address}"
            _check_reachable(address)
            ray.init(address=address, log_to_driver=False)
            self._connected = True
        else:
            self.address = "a local Ray"
            check_workers(workers, usable_cores(),
                           f"the {usable_cores()} usable cores of this machine (a local Ray; "
                           "give an address to use a cluster)")
            os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")  # a run's own Ray reports nothing
            # its session files in a folder of its own, removed at close (not left in /tmp/ray)
            _sweep_ray_folders()
            self._temp_dir = tempfile.mkdtemp(prefix=f"{RAY_TEMP_PREFIX}{os.getpid()}-")
            self._driver_pid = os.getpid()
            ray.init(address="local", num_cpus=self.workers, include_dashboard=False,
                     log_to_driver=False, object_store_memory=RAY_LOCAL_OBJECT_STORE_BYTES,
                     _node_ip_address=RAY_LOCAL_NODE_IP, _temp_dir=self._temp_dir)
            self._connected = True
        try:
            cpus = int(ray.cluster_resources().get("CPU", 0))
            check_workers(workers, cpus, f"the {cpus} CPUs of {self.address}")
            self._actor_class = ray.remote(num_cpus=1, max_restarts=0)(_EnvWorker)
            self._actors = [self._actor_class.remote(env_factory, self._driver_pid)
                            for _ in range(self.workers)]
            self._pids = self._started(self._actors)
        except BaseException:
            self.close()
            raise

    def _started(self, actors) -> list[int]:
        ray = self._ray
        try:
            return ray.get([a.pid.remote() for a in actors], timeout=RAY_ACTOR_START_TIMEOUT_S)
        except ray.exceptions.GetTimeoutError:
            raise RuntimeError(f"{self.address} did not start {len(actors)} evaluation actors "
                               f"within {RAY_ACTOR_START_TIMEOUT_S:g} s: are its CPUs busy?") from None

    def worker_pids(self) -> list[int]:
        """The pids of the actors' processes (on their nodes)."""
        return list(self._pids)

    def evaluate(self, genomes: np.ndarray, seed) -> np.ndarray:
        ray = self._ray
        parts = chunks(len(genomes), self.workers)
        results: list = [None] * len(parts)
        pending = {self._actors[i].evaluate.remote(genomes[part], seed): i
                   for i, part in enumerate(parts)}
        deaths = 0
        while pending:
            (ref,), _ = ray.wait(list(pending), num_returns=1)
            i = pending.pop(ref)
            try:
                results[i] = ray.get(ref)
            except ray.exceptions.RayActorError as err:
                deaths += 1
                if deaths > MAX_WORKER_DEATHS:
                    raise RuntimeError(f"Ray actors died {deaths} times during one batch of "
                                       f"{len(genomes)} genomes: the environment may crash on "
                                       "them") from err
                LOG.warning("a Ray actor (pid %d) died during a batch: a new actor runs its %d "
                            "genomes (of %d) again", self._pids[i], len(genomes[parts[i]]), len(genomes))
                self._replace(i)
                pending[self._actors[i].evaluate.remote(genomes[parts[i]], seed)] = i
        return np.concatenate(results)

    def _replace(self, i: int) -> None:
        ray = self._ray
        try:
            ray.kill(self._actors[i], no_restart=True)
        except Exception:  # noqa: BLE001 - it is dead already; nothing to release
            pass
        self._actors[i] = self._actor_class.remote(self._env_factory, self._driver_pid)
        self._pids[i] = self._started([self._actors[i]])[0]

    def close(self) -> None:
        ray = self._ray
        for actor in self._actors:
            try:
                ray.kill(actor, no_restart=True)
            except Exception:  # noqa: BLE001 - an actor that died needs no kill
                pass
        self._actors = []
        if self._connected:
            ray.shutdown()  # disconnects from a cluster; stops a local Ray
            self._connected = False
        if self._temp_dir is not None:
            shutil.rmtree(self._temp_dir, ignore_errors=True)
            self._temp_dir = None


#: name -> backend class ``(env_factory, workers)`` with ``evaluate(genomes,
#: seed)`` and ``close()``; ``ray`` also takes ``address``.
BACKENDS = {"serial": SerialBackend, "thread": ThreadBackend, "process": ProcessBackend,
            "ray": RayBackend}
