"""Evaluation backends: per-evaluation overhead against serial, and scaling
from 1 to 2 workers, all in one run (this machine is shared and noisy, so
only the ratios within a run mean much).

Every configuration evaluates default ``CGDA-v0`` episodes (action ``wax``,
10 waypoints of 3 joints, ``ground_truth=False``) through
``TrajectoryEvaluator``, on the same batch of ``--batch`` random genomes
(seeded), round after round with the configurations interleaved, after a
warm-up batch that starts the workers and loads the numba kernels; the script
checks that every configuration returns the same D as serial, bit for bit.

* ``serial``: one environment in this process;
* ``thread w=K``: K environments in this process, stepped by K threads;
* ``process w=K``: K spawned worker processes;
* ``ray w=K``: K Ray actors on a local Ray started by this script with
  ``--ray-cpus`` logical CPUs (3 by default, so that the w=1 and w=2
  backends' actors, idle in turn, can exist side by side).

Columns: ``start s`` (construction plus the warm-up batch), ``ms/episode``
(median over rounds of the batch's wall time / its episodes), ``episodes/s``,
``x serial`` (median over rounds of the rate / serial's rate in the same
round), ``overhead ms/ep`` (for w=1: serial's ms/episode x (the median over
rounds of the batch's time / serial's - 1), i.e. what the backend's dispatch,
pickling and IPC cost per evaluation at this batch size), ``1->2`` (the backend's w=2 rate / its w=1
rate, median over rounds).

The GIL: ``thread w=2`` against ``process w=2`` in the same rounds is what
the GIL costs two threads; with py-spy (``--py-spy PATH`` or on PATH), the
share of a serial episode loop's samples that hold the GIL (``py-spy record
--gil``): mj_step, mj_multiRay and the numba kernels release it, the per-frame
Python around them holds it, and threads can give at most 1 / share of one.

The dispatch floor: the median round trip of a no-op call to a spawned
process pool and to a Ray actor.

Then, on paper, a cluster: the ``paper`` benchmark (``--actions`` x
``--agents`` x ``--seeds`` jobs of ``--episodes`` episodes) on
``--cluster-cores`` cores, from the measured serial episode cost and Ray's
dispatch floor: whole jobs spread over the cores, against one job at a time
whose asks of ``--ask`` candidates are spread over the actors.

Run: ``python benchmarks/bench_backends.py`` (about a minute on 2 cores;
``--quick`` for a smoke test; ``--no-ray`` without Ray).
"""

from __future__ import annotations

import argparse
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np

from cgda_gym.task.backends import usable_cores
from cgda_gym.task.evaluation import TrajectoryEvaluator

#: py-spy's sampling of the GIL: seconds per pass, samples per second, and the
#: loop's time beyond both passes
GIL_PROBE_S = 4
GIL_SAMPLE_RATE = 500
GIL_SLACK_S = 5.0
#: no-op calls timed for the dispatch floor
ROUND_TRIPS = 200
#: the paper benchmark's shape (the brief's: 4 actions, 7 agents, 5 seeds, 3000 episodes)
PAPER = {"actions": 4, "agents": 7, "seeds": 5, "episodes": 3000}


_GIL_LOOP = """
import time, numpy as np
from cgda_gym.task.evaluation import TrajectoryEvaluator, rollout
ev = TrajectoryEvaluator({"action": "wax"})
genomes = np.random.default_rng(0).uniform(-1, 1, (20, ev.genome_size))
ev(genomes)
print("ready", flush=True)
end, n = time.perf_counter() + %f, 0
while time.perf_counter() < end:
    rollout(ev.env, genomes[n %% 20])
    n += 1
"""


def gil_share(py_spy: str, seconds: float) -> float:
    """The share of py-spy's samples of a serial episode loop (another process)
    in which it holds the GIL: ``py-spy record --gil --idle`` against
    ``--idle`` alone, ``seconds`` each."""
    loop = subprocess.Popen([sys.executable, "-c", _GIL_LOOP % (2 * seconds + GIL_SLACK_S)],
                            stdout=subprocess.PIPE, text=True)
    try:
        loop.stdout.readline()
        counts = []
        with tempfile.TemporaryDirectory() as folder:
            for flags in (["--idle"], ["--idle", "--gil"]):
                out = os.path.join(folder, "samples.txt")
                subprocess.run([py_spy, "record", "--pid", str(loop.pid), "--duration", str(int(seconds)),
                                "--rate", str(GIL_SAMPLE_RATE), "--nonblocking", "--format", "raw",
                                "-o", out, *flags], check=True, capture_output=True)
                with open(out) as f:
                    counts.append(sum(int(line.rsplit(" ", 1)[1]) for line in f if line.strip()))
    finally:
        loop.kill()
        loop.wait()
    return counts[1] / counts[0]


def _round_trips(submit, n: int) -> float:
    """Median ms of ``n`` no-op round trips ``submit()`` (which waits for its answer)."""
    submit()
    times = []
    for _ in range(n):
        t = time.perf_counter()
        submit()
        times.append(time.perf_counter() - t)
    return 1e3 * float(np.median(times))


def dispatch_floor(ray_on: bool) -> dict:
    """ms of a no-op call's round trip: a spawned process pool's and a Ray actor's."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    floors = {}
    with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as pool:
        floors["process"] = _round_trips(lambda: pool.submit(int).result(), ROUND_TRIPS)
    if ray_on:
        import ray

        @ray.remote(num_cpus=0)
        class Noop:
            def call(self):
                return 0

        actor = Noop.remote()
        floors["ray"] = _round_trips(lambda: ray.get(actor.call.remote()), ROUND_TRIPS)
        ray.kill(actor)
    return floors


def duration(seconds: float) -> str:
    if seconds < 120:
        return f"{seconds:.0f} s"
    return f"{seconds / 60:.0f} min" if seconds < 7200 else f"{seconds / 3600:.1f} h"


def configurations(ray_cpus: int | None):
    """(name, backend, workers) of every configuration measured."""
    rows = [("serial", "serial", 1), ("thread w=1", "thread", 1), ("thread w=2", "thread", 2),
            ("process w=1", "process", 1), ("process w=2", "process", 2)]
    if ray_cpus:
        rows += [("ray w=1", "ray", 1), ("ray w=2", "ray", 2)]
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a smoke test: small batch, 2 rounds")
    parser.add_argument("--batch", type=int, default=None, help="genomes per batch (default 20)")
    parser.add_argument("--rounds", type=int, default=None, help="rounds (default 5)")
    parser.add_argument("--no-ray", action="store_true", help="leave the ray rows out")
    parser.add_argument("--ray-cpus", type=int, default=3, help="logical CPUs of the local Ray")
    parser.add_argument("--py-spy", default=None, help="py-spy's path (default: on PATH)")
    parser.add_argument("--cluster-cores", type=int, default=64)
    parser.add_argument("--ask", type=int, default=14,
                        help="candidates per ask for the one-job-at-a-time row (CMA-ES on 30 genes: 14)")
    for key, value in PAPER.items():
        parser.add_argument(f"--{key}", type=int, default=value, help=f"paper benchmark's {key}")
    args = parser.parse_args(argv)
    batch = args.batch or (6 if args.quick else 20)
    rounds = args.rounds or (2 if args.quick else 5)
    env_kwargs = {"action": "wax"}

    ray_cpus = None
    if not args.no_ray:
        try:
            import ray
        except ImportError:
            print("(ray is not installed: no ray rows; pip install 'cgda-gym[ray]')")
        else:
            os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
            from cgda_gym.task.backends import RAY_LOCAL_NODE_IP, RAY_LOCAL_OBJECT_STORE_BYTES
            ray.init(address="local", num_cpus=args.ray_cpus, include_dashboard=False,
                     log_to_driver=False, object_store_memory=RAY_LOCAL_OBJECT_STORE_BYTES,
                     _node_ip_address=RAY_LOCAL_NODE_IP)
            ray_cpus = args.ray_cpus

    print(f"usable cores: {usable_cores()}; batch {batch} genomes, {rounds} rounds; "
          f"CGDA-v0 {env_kwargs}")
    evaluators, start_s = {}, {}
    genomes = None
    try:
        for name, backend, workers in configurations(ray_cpus):
            t = time.perf_counter()
            ev = TrajectoryEvaluator(env_kwargs, workers=workers, backend=backend)
            if genomes is None:
                genomes = np.random.default_rng(0).uniform(-1.0, 1.0, (batch, ev.genome_size))
            ev(genomes)  # warm-up: workers up, kernels loaded
            start_s[name] = time.perf_counter() - t
            evaluators[name] = ev

        reference = evaluators["serial"](genomes)
        times = {name: [] for name in evaluators}
        for _ in range(rounds):
            for name, ev in evaluators.items():
                t = time.perf_counter()
                values = ev(genomes)
                times[name].append(time.perf_counter() - t)
                if not np.array_equal(values, reference):
                    raise SystemExit(f"{name} gave other values than serial: {values} vs {reference}")
        times = {name: np.array(v) for name, v in times.items()}
        floors = dispatch_floor(ray_cpus is not None)
    finally:
        for ev in evaluators.values():
            ev.close()
        if ray_cpus:
            import ray
            ray.shutdown()

    serial = times["serial"]
    serial_ms = 1e3 * np.median(serial) / batch
    print("\n| backend | start s | ms/episode | episodes/s | x serial | overhead ms/ep | 1->2 |")
    print("|---|---|---|---|---|---|---|")
    summary = {}
    for name, t in times.items():
        ms = 1e3 * np.median(t) / batch
        ratio = float(np.median(serial / t))
        kind, _, w = name.partition(" w=")
        extra = serial_ms * (float(np.median(t / serial)) - 1.0)  # paired within rounds
        overhead = f"{extra:+.2f}" if w == "1" else ""
        scaling = ""
        if w == "2":
            scaling = f"{float(np.median(times[f'{kind} w=1'] / t)):.2f}x"
        summary[name] = {"ms": ms, "overhead": extra}
        print(f"| {name} | {start_s[name]:.1f} | {ms:.2f} | {1e3 / ms:.1f} | {ratio:.2f}x | "
              f"{overhead} | {scaling} |")
    print("\nno-op round trip (the dispatch floor, per chunk of a batch): " +
          ", ".join(f"{k} {v:.2f} ms" for k, v in floors.items()))
    if "thread w=2" in times:
        penalty = float(np.median(times["process w=2"] / times["thread w=2"]))
        print(f"thread w=2 runs at {penalty:.2f}x the rate of process w=2 (same rounds)")
    py_spy = args.py_spy or shutil.which("py-spy")
    if py_spy:
        share = gil_share(py_spy, GIL_PROBE_S)
        print(f"GIL: a serial episode loop holds it in {100 * share:.0f} % of py-spy's samples: "
              f"threads could give at most {1 / max(share, 1e-9):.1f}x of one")
    else:
        print("GIL: give --py-spy PATH (pip install py-spy) to measure the share an episode holds it")

    # ------------------------------------------------ on paper: a cluster
    cores = args.cluster_cores
    jobs = args.actions * args.agents * args.seeds
    episodes = jobs * args.episodes
    floor_ms = floors.get("ray", floors["process"])
    episode_s = serial_ms / 1e3
    waves = math.ceil(jobs / cores)
    one_core = episodes * episode_s
    here = one_core / max(float(np.median(serial / times["process w=2"])), 1e-9)
    per_ask = min(args.ask, cores)
    print(f"\nOn paper: {jobs} jobs ({args.actions} actions x {args.agents} agents x {args.seeds} "
          f"seeds) of {args.episodes} episodes = {episodes:,} episodes at {serial_ms:.1f} ms each "
          f"(this machine's serial figure; a cluster core of the same speed):")
    print("| where | how | wall time |")
    print("|---|---|---|")
    print(f"| 1 core | serial | {duration(one_core)} |")
    print(f"| here, 2 cores | every job with process w=2 | {duration(here)} |")
    print(f"| {cores} cores | jobs as Ray tasks, one core each, serial inside ({waves} waves of "
          f"up to {cores} jobs) | {duration(waves * args.episodes * episode_s)} |")
    print(f"| {cores} cores | perfect packing (every core busy to the end) | "
          f"{duration(one_core / cores)} |")
    print(f"| {cores} cores | one job at a time, each ask of {args.ask} over {per_ask} actors "
          f"(+{floor_ms:.2f} ms dispatch per ask) | "
          f"{duration(episodes / args.ask * (math.ceil(args.ask / per_ask) * episode_s + floor_ms / 1e3))} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
