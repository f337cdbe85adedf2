"""Soak: many genomes through CGDA-v0 on every built-in action, and many
episodes in one process, looking for exceptions, NaNs and memory growth.

1. Genomes: for each built-in action (move, rotate, wax, paint), one
   ``CGDAEnv`` (default arguments, ``ground_truth=False``) plays ``--genomes``
   genomes: first the extremes (every value -1, every value +1, alternating
   -1/+1 and +1/-1 value by value, alternating waypoint by waypoint, all 0,
   the home genome), then bang-bang genomes (each value -1 or +1 at random),
   then uniform ones, all from ``np.random.default_rng(--seed)``. Each episode
   is reset (seed 0) and stepped waypoint by waypoint; every observation,
   reward and ``info["discrepancy"]`` must be finite, the rewards must sum to
   -D, and D must be >= 0 (an unstable simulation is a legitimate outcome:
   it terminates with the D of ``env.unstable_discrepancy``; they are
   counted). Any exception or failed check is recorded with the genome's
   index, and the script exits with status 1.
2. Memory: one wax environment plays ``--episodes`` uniform genomes; VmRSS
   (/proc/self/status) is read every ``--every`` episodes. Reported: RSS
   before the loop, after the first chunk (the compiled kernels and caches
   are loaded by then), at the end, the growth from the first chunk to the
   end (in MiB and KiB per episode) and the peak (VmHWM).

Run: ``nice -n 10 python benchmarks/soak.py`` (10,000 genomes per action and
10,000 episodes: about 20 minutes on 2 cores); ``--quick`` for 40 genomes per
action and 400 episodes. ``tests/test_soak.py`` runs the small counts.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from dataclasses import dataclass, field

import numpy as np

#: A reward sum may differ from -D by float rounding of the per-step differences.
RETURN_TOLERANCE = 1e-9
#: Genomes per action and episodes of the full run (the issue's figures).
FULL_GENOMES, FULL_EPISODES = 10_000, 10_000
QUICK_GENOMES, QUICK_EPISODES = 40, 400
#: RSS is read every this many episodes.
EVERY = 500


def rss_mib(field_name: str = "VmRSS") -> float:
    """VmRSS (now) or VmHWM (peak) of this process, MiB (Linux)."""
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(field_name + ":"):
                return int(line.split()[1]) / 1024.0
    raise RuntimeError(f"no {field_name} in /proc/self/status")


def extreme_genomes(size: int, n_waypoints: int, home: np.ndarray) -> list[np.ndarray]:
    """The genomes at the corners and edges of the box, and the home genome."""
    per_waypoint = size // n_waypoints
    alternate = np.where(np.arange(size) % 2 == 0, -1.0, 1.0)
    by_waypoint = np.repeat(np.where(np.arange(n_waypoints) % 2 == 0, -1.0, 1.0), per_waypoint)
    return [np.full(size, -1.0), np.full(size, 1.0), alternate, -alternate, by_waypoint,
            -by_waypoint, np.zeros(size), np.array(home, dtype=np.float64)]


def genomes_for(env, n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` genomes for ``env``: the extremes first, then bang-bang, then uniform."""
    from cgda_gym.task.evaluation import GenomeSpace

    space = GenomeSpace(env)
    chosen = extreme_genomes(space.size, space.n_waypoints, space.home)[:n]
    rest = n - len(chosen)
    bang = rest // 2
    out = np.array(chosen).reshape(len(chosen), space.size)
    return np.concatenate([out, rng.choice([-1.0, 1.0], (bang, space.size)),
                           rng.uniform(-1.0, 1.0, (rest - bang, space.size))])


def checked_episode(env, genome: np.ndarray) -> tuple[float, bool]:
    """Play one genome; (D, unstable). AssertionError naming what is wrong."""
    base = env.unwrapped
    obs, info = env.reset(seed=0)
    assert np.isfinite(obs).all(), "reset: non-finite observation"
    total, d = 0.0, 0.0
    for step, action in enumerate(genome.reshape(base.n_waypoints, len(base.joints))):
        obs, reward, terminated, truncated, info = env.step(action)
        assert np.isfinite(obs).all(), f"step {step}: non-finite observation"
        assert math.isfinite(reward), f"step {step}: reward {reward}"
        d = info["discrepancy"]
        assert math.isfinite(d) and d >= 0.0, f"step {step}: D = {d}"
        assert np.isfinite(info["discrepancy_per_feature"]).all(), f"step {step}: per-feature D"
        total += reward
        if terminated or truncated:
            break
    assert abs(-total - d) <= RETURN_TOLERANCE * max(1.0, d), f"return {total} is not -D = {-d}"
    return d, bool(info["unstable"])


@dataclass
class ActionSoak:
    """What one action's genomes did."""

    action: str
    episodes: int = 0
    unstable: int = 0
    failures: list = field(default_factory=list)  # (genome index, what went wrong)
    d_min: float = math.inf
    d_max: float = 0.0
    seconds: float = 0.0


def soak_genomes(n: int, seed: int = 0, actions=None) -> list[ActionSoak]:
    """Section 1: ``n`` genomes on each of ``actions`` (default: the built-ins)."""
    from cgda_gym.task.actions import BUILTIN
    from cgda_gym.task.env import CGDAEnv

    report = []
    for spec in actions or BUILTIN:
        soak = ActionSoak(spec.name)
        env = CGDAEnv(action=spec)
        rng = np.random.default_rng(seed)
        start = time.perf_counter()
        for i, genome in enumerate(genomes_for(env, n, rng)):
            try:
                d, unstable = checked_episode(env, genome)
            except Exception as err:  # every failure is recorded, then the soak goes on
                soak.failures.append((i, f"{type(err).__name__}: {err}"))
                continue
            soak.episodes += 1
            soak.unstable += unstable
            soak.d_min, soak.d_max = min(soak.d_min, d), max(soak.d_max, d)
        soak.seconds = time.perf_counter() - start
        env.close()
        report.append(soak)
    return report


@dataclass
class MemorySoak:
    """Section 2's figures, MiB."""

    episodes: int
    before: float
    after_first_chunk: float
    end: float
    peak: float
    readings: list  # (episodes done, RSS MiB)

    @property
    def growth(self) -> float:
        """From the first chunk to the end, MiB."""
        return self.end - self.after_first_chunk

    @property
    def growth_kib_per_episode(self) -> float:
        span = self.readings[-1][0] - self.readings[1][0] if len(self.readings) > 2 else 1
        return self.growth * 1024.0 / max(1, span)


def soak_memory(n_episodes: int, every: int = EVERY, seed: int = 0) -> MemorySoak:
    """Section 2: ``n_episodes`` of one wax environment, RSS every ``every``."""
    from cgda_gym.task.env import CGDAEnv
    from cgda_gym.task.evaluation import GenomeSpace, rollout

    env = CGDAEnv(action="wax")
    rng = np.random.default_rng(seed)
    size = GenomeSpace(env).size
    readings = [(0, rss_mib())]
    done = 0
    while done < n_episodes:
        chunk = min(every, n_episodes - done)
        for genome in rng.uniform(-1.0, 1.0, (chunk, size)):
            rollout(env, genome)
        done += chunk
        readings.append((done, rss_mib()))
    env.close()
    first = readings[1][1] if len(readings) > 1 else readings[0][1]
    return MemorySoak(n_episodes, readings[0][1], first, readings[-1][1], rss_mib("VmHWM"), readings)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--genomes", type=int, default=FULL_GENOMES, help="genomes per action")
    parser.add_argument("--episodes", type=int, default=FULL_EPISODES, help="episodes of the memory soak")
    parser.add_argument("--every", type=int, default=EVERY, help="episodes between RSS readings")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--quick", action="store_true",
                        help=f"{QUICK_GENOMES} genomes per action, {QUICK_EPISODES} episodes")
    args = parser.parse_args(argv)
    if args.quick:
        args.genomes, args.episodes, args.every = QUICK_GENOMES, QUICK_EPISODES, QUICK_EPISODES // 4
    t0 = time.perf_counter()
    load = os.getloadavg()[0]
    print(f"## 1. {args.genomes} genomes per action (8 extremes, then half bang-bang, half "
          f"uniform; seed {args.seed})\n")
    print("| action | episodes | failures | unstable | D min | D max | ms/episode |")
    print("|---|---|---|---|---|---|---|")
    failed = 0
    for soak in soak_genomes(args.genomes, args.seed):
        failed += len(soak.failures)
        print(f"| {soak.action} | {soak.episodes} | {len(soak.failures)} | {soak.unstable} | "
              f"{soak.d_min:.4g} | {soak.d_max:.4g} | "
              f"{soak.seconds / max(1, soak.episodes + len(soak.failures)) * 1e3:.1f} |")
        for index, what in soak.failures[:5]:
            print(f"    genome {index}: {what}")
    memory = soak_memory(args.episodes, args.every, args.seed)
    print(f"\n## 2. Memory: {memory.episodes} wax episodes in one process, VmRSS every "
          f"{args.every}\n")
    print("| episodes | RSS MiB |")
    print("|---|---|")
    for n, value in memory.readings:
        print(f"| {n} | {value:.1f} |")
    print(f"\nbefore the loop {memory.before:.1f} MiB, after the first {args.every} episodes "
          f"{memory.after_first_chunk:.1f} MiB, at the end {memory.end:.1f} MiB: growth "
          f"{memory.growth:+.2f} MiB ({memory.growth_kib_per_episode:+.3f} KiB per episode); "
          f"peak (VmHWM) {memory.peak:.1f} MiB")
    print(f"\n(total {time.perf_counter() - t0:.0f} s; load average {load:.2f} at the start, "
          f"{os.getloadavg()[0]:.2f} at the end on {os.cpu_count()} CPUs)")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
