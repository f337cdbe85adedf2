"""Environment cost: CGDA-v0 episodes against bare physics, throughput, memory.

All in one run (this machine is shared and noisy, so only the ratios within a
run mean much). Every environment is ``CGDA-v0`` with its default arguments
(action ``wax``: 10 waypoints of 3 joints, 6 camera frames of 10 physics
steps per waypoint, raycast camera 160x120), with ``ground_truth=False`` (what
optimizers use) unless a row says ``ground_truth=True`` (the default of
``gymnasium.make``, which also computes ``info["features_true"]`` every step).
Genomes are (10 x 3) waypoints in [-1, 1] drawn by a seeded numpy Generator;
an episode is ``rollout(env.unwrapped, genome)``: reset
(seed 0) and 10 steps, the path TrajectoryEvaluator takes.

1. Episode vs physics (configurations interleaved, round by round; medians):

   * ``physics``: a fresh ``MjData`` of the env's own model, reset to the
     ``home`` keyframe, then the env's ramp replicated and nothing else: for
     each waypoint, for k in 1..frames_per_waypoint, ``data.ctrl[actuators] =
     start + (target - start) * k / frames_per_waypoint`` and
     ``mj_step(model, data, nstep=steps_per_frame)``. Before timing the script
     checks that the step count equals the sum of ``info["physics_steps"]``
     of an env episode and that both end in the same ``qpos``.
   * columns: ``episode ms`` (median wall time of one episode), ``× physics``
     (median over rounds of episode / physics episode of the same round; the
     project's goal is at most 1.5× for ground_truth=False), ``extra per frame
     µs`` ((episode - physics) / camera frames, reset's frame included),
     ``physics steps``.
   * profile: cProfile over the ``--profile`` episodes of each env (cProfile's
     own overhead inflates the Python-heavy parts); the top functions by
     tottime, then a breakdown into disjoint parts: ``mj_step`` (tottime),
     camera ``capture`` (cumtime: ROI window + ``mj_multiRay``), feature
     ``extract`` (cumtime), ground-truth ``true_features`` (cumtime),
     ``discrepancy`` (cumtime: DTW), ``mj_resetDataKeyframe + mj_forward``
     (tottime), and the rest (observation, info dicts, stability checks, numpy
     glue; no wrappers: rollout calls the unwrapped env).

2. Episodes per second, on the same batch of ``--batch`` random genomes in
   every configuration (interleaved round by round, after a warm-up batch
   that starts the worker processes and loads the numba kernels); the script
   checks every configuration returns the same D for every genome:

   * ``loop``: one process, ``rollout`` on one env, genome after genome;
   * ``evaluator w=1`` / ``w=2``: ``TrajectoryEvaluator(workers=K).evaluate``;
   * ``make_vec async 2``: ``gymnasium.make_vec("CGDA-v0", num_envs=2,
     vectorization_mode="async", ground_truth=False)``, all envs stepped
     together with batched actions. Gymnasium 1.x autoreset (NEXT_STEP): the
     step after an env's terminal step is a reset step (its action ignored,
     reward 0, terminated and truncated False), so an episode costs 11
     ``step`` calls in steady state; episodes are counted on terminated |
     truncated, and the final D read from ``info["discrepancy"]``. Actions are
     passed as float64, as rollout passes them (float32 actions move the
     final qpos by ~3e-8 and so D slightly, which the equality check would
     flag).
   * columns: ``episodes/s`` (median over rounds), ``ms/episode`` (its
     inverse), ``× loop`` (median over rounds of its rate / the loop's rate).

3. Memory: VmRSS of this process (/proc/self/status) after the imports,
   after creating one env, and after its first episode (which loads the DTW
   kernels); then ``--episodes`` episodes of that env with random genomes,
   RSS read every ``--every`` episodes, with the growth from the first
   checkpoint to the last, the mean ms per episode of each chunk, and the
   peak (VmHWM).

Run: ``python benchmarks/bench_env.py`` (about 7 minutes on 2 cores, most of
it the 10,000-episode memory loop; ``--quick`` for a smoke test).
"""

from __future__ import annotations

import argparse
import cProfile
import os
import pstats
import time

import gymnasium as gym
import mujoco
import numpy as np

import cgda_gym  # noqa: F401  (registers CGDA-v0)
from cgda_gym.task.evaluation import GenomeSpace, TrajectoryEvaluator, rollout


def rss_mib(field: str = "VmRSS") -> float:
    """VmRSS (now) or VmHWM (peak) of this process, MiB."""
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(field + ":"):
                return int(line.split()[1]) / 1024.0
    raise RuntimeError(f"no {field} in /proc/self/status")


def targets_of(env, genome: np.ndarray) -> np.ndarray:
    """(n_waypoints, J) actuator targets of a genome, as CGDAEnv.step maps actions."""
    # float32 first, as CGDAEnv.step takes its actions
    a = np.asarray(genome, dtype=np.float32).astype(np.float64)
    a = np.clip(a.reshape(env.n_waypoints, len(env.joints)), -1, 1)
    return env._low + (a + 1.0) / 2.0 * (env._high - env._low)


class BarePhysics:
    """The env's model and ramp, nothing else (see the module docstring)."""

    def __init__(self, env):
        self.model = env.model
        self.data = mujoco.MjData(self.model)
        self.key = self.model.key("home").id
        self.actuators = env._actuators
        self.frames = env.frames_per_waypoint
        self.nstep = env.steps_per_frame

    def run(self, targets: np.ndarray) -> tuple[float, int]:
        m, d, act, frames, nstep = self.model, self.data, self.actuators, self.frames, self.nstep
        step = mujoco.mj_step
        steps = 0
        t0 = time.perf_counter()
        mujoco.mj_resetDataKeyframe(m, d, self.key)
        start = d.ctrl[act].copy()
        for target in targets:
            for k in range(1, frames + 1):
                d.ctrl[act] = start + (target - start) * (k / frames)
                step(m, d, nstep=nstep)
                steps += nstep
            start = target
        return time.perf_counter() - t0, steps


def timed_rollout(env, genome) -> tuple[float, float]:
    t0 = time.perf_counter()
    d, _ = rollout(env, genome)
    return time.perf_counter() - t0, d


def checked_episode(wrapped, genome) -> tuple[int, float, np.ndarray]:
    """One episode through the gymnasium.make wrappers: (sum of
    info["physics_steps"], final D, final qpos)."""
    u = wrapped.unwrapped
    wrapped.reset(seed=0)
    steps = 0
    info = {}
    for action in np.asarray(genome).reshape(u.n_waypoints, len(u.joints)):
        _, _, terminated, truncated, info = wrapped.step(action)  # float64, as rollout passes it
        steps += info["physics_steps"]
        assert not info["unstable"], "the fixed genome made the simulation unstable: change --seed"
        if terminated or truncated:
            break
    assert terminated, "the episode did not terminate after n_waypoints steps"
    return steps, info["discrepancy"], u.data.qpos.copy()


# ---------------------------------------------------------------- profile
PARTS = [  # (label, (file suffix, function name), tottime or cumtime)
    ("mj_step (physics)", ("~", "<built-in method mujoco._functions.mj_step>"), "tt"),
    ("camera capture (ROI window + mj_multiRay)", ("camera.py", "capture"), "ct"),
    ("feature extract", ("features.py", "extract"), "ct"),
    ("ground truth (true_features)", ("features.py", "true_features"), "ct"),
    ("discrepancy (DTW)", ("dtw.py", "discrepancy"), "ct"),
    ("mj_resetDataKeyframe + mj_forward", None, "tt"),
]


def _find(stats, suffix, name, kind):
    total = 0.0
    for (file, _line, func), (_cc, _nc, tt, ct, _callers) in stats.items():
        if func == name and file.endswith(suffix):
            total += tt if kind == "tt" else ct
    return total


def profile(env, genome, episodes: int):
    prof = cProfile.Profile()
    prof.enable()
    for _ in range(episodes):
        rollout(env, genome)
    prof.disable()
    st = pstats.Stats(prof)
    stats = st.stats
    total = _find(stats, "evaluation.py", "rollout", "ct")
    parts = []
    for label, key, kind in PARTS:
        if key is None:
            t = sum(_find(stats, "~", f"<built-in method mujoco._functions.{n}>", "tt")
                    for n in ("mj_resetDataKeyframe", "mj_forward"))
        else:
            t = _find(stats, key[0], key[1], kind)
        parts.append((label, t))
    parts.append(("rest (obs, info, checks, numpy glue)", total - sum(t for _, t in parts)))
    top = sorted(stats.items(), key=lambda kv: kv[1][2], reverse=True)
    return total, parts, top


def func_label(key) -> str:
    file, line, func = key
    if file == "~":
        return func.replace("<built-in method ", "").replace("<method ", "").rstrip(">")
    short = file.split("site-packages/")[-1].split("/work/main/")[-1]
    return f"{short}:{line}({func})"


# ------------------------------------------------------------- throughput
def run_vec(vec, genomes: np.ndarray, state: dict) -> np.ndarray:
    """Play genomes through an autoresetting vector env (NEXT_STEP); returns D per
    genome in order. ``state`` carries, per sub-env, whether its next step is a
    reset step, across calls."""
    n_envs = vec.num_envs
    n_wp, n_j = state["shape"]
    ways = genomes.reshape(len(genomes), n_wp, n_j)  # float64, as rollout
    d = np.full(len(genomes), np.nan)
    queue = list(range(len(genomes)))
    current = [None] * n_envs     # genome index an env plays, None: idle
    waypoint = [0] * n_envs
    needs_reset = state["needs_reset"]
    for i in range(n_envs):
        if not needs_reset[i] and queue:
            current[i] = queue.pop(0)
    done_count = 0
    while done_count < len(genomes):
        actions = np.zeros((n_envs, n_j))
        for i in range(n_envs):
            if not needs_reset[i] and current[i] is not None:
                actions[i] = ways[current[i], waypoint[i]]
        _, _, terminated, truncated, info = vec.step(actions)
        for i in range(n_envs):
            ended = bool(terminated[i] or truncated[i])
            if needs_reset[i]:           # this was a reset step
                assert not ended, "a reset step reported an episode end"
                needs_reset[i] = False
                waypoint[i] = 0
                current[i] = queue.pop(0) if queue else None
                continue
            waypoint[i] += 1
            if ended:
                assert waypoint[i] == n_wp and not truncated[i], (waypoint[i], truncated[i])
                if current[i] is not None:
                    d[current[i]] = info["discrepancy"][i]
                    done_count += 1
                needs_reset[i] = True
                current[i] = None
    return d


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true",
                        help="smoke test: fewer repeats, batch 16, 1000 memory episodes")
    parser.add_argument("--repeats", type=int, default=None,
                        help="rounds of the episode-vs-physics timing (default 21; 5 with --quick)")
    parser.add_argument("--profile", type=int, default=None,
                        help="profiled episodes per env (default 50; 10 with --quick)")
    parser.add_argument("--batch", type=int, default=None,
                        help="genomes per throughput batch (default 64; 16 with --quick)")
    parser.add_argument("--rounds", type=int, default=None,
                        help="timed throughput rounds (default 5; 2 with --quick)")
    parser.add_argument("--episodes", type=int, default=None,
                        help="episodes of the memory loop (default 10000; 1000 with --quick)")
    parser.add_argument("--every", type=int, default=None,
                        help="RSS read every this many episodes (default 1000; 100 with --quick)")
    parser.add_argument("--seed", type=int, default=0, help="of the genome Generator")
    args = parser.parse_args(argv)
    q = args.quick
    repeats = args.repeats or (5 if q else 21)
    n_profile = args.profile or (10 if q else 50)
    batch = args.batch or (16 if q else 64)
    rounds = args.rounds or (2 if q else 5)
    n_memory = args.episodes or (1000 if q else 10000)
    every = args.every or (100 if q else 1000)
    rng = np.random.default_rng(args.seed)
    t_start = time.perf_counter()
    load0 = os.getloadavg()

    # ------------------------------------------------ 3a. RSS around one env
    rss = [("after imports (numpy, mujoco, gymnasium, cgda_gym)", rss_mib())]
    env_f = gym.make("CGDA-v0", ground_truth=False)
    rss.append(("after gymnasium.make('CGDA-v0', ground_truth=False)", rss_mib()))
    uf = env_f.unwrapped
    genome = rng.uniform(-1.0, 1.0, GenomeSpace(uf).size)
    rollout(uf, genome)
    rss.append(("after its first episode (DTW kernels loaded)", rss_mib()))
    env_t = gym.make("CGDA-v0")  # ground_truth=True, the default
    ut = env_t.unwrapped

    # ------------------------------------------------ 1. episode vs physics
    physics = BarePhysics(uf)
    targets = targets_of(uf, genome)
    _, phys_steps = physics.run(targets)
    phys_qpos = physics.data.qpos.copy()
    env_steps, d_checked, env_qpos = checked_episode(env_f, genome)
    assert env_steps == phys_steps, (env_steps, phys_steps)
    d_true_steps, d_checked_t, _ = checked_episode(env_t, genome)
    assert d_true_steps == phys_steps, (d_true_steps, phys_steps)
    qpos_diff = float(np.abs(env_qpos - phys_qpos).max())
    assert qpos_diff < 1e-9, f"env and bare physics end in different states (max |Δqpos| {qpos_diff})"
    frames = uf.n_waypoints * uf.frames_per_waypoint + 1  # + the reset frame
    d_f = rollout(uf, genome)[0]
    d_t = rollout(ut, genome)[0]
    assert np.isclose(d_f, d_checked) and np.isclose(d_t, d_checked_t) and np.isclose(d_f, d_t)

    times = {"physics": [], "env": [], "env_gt": []}
    ratios = {"env": [], "env_gt": []}
    for _ in range(repeats):
        tp, _ = physics.run(targets)
        te, _ = timed_rollout(uf, genome)
        tg, _ = timed_rollout(ut, genome)
        times["physics"].append(tp)
        times["env"].append(te)
        times["env_gt"].append(tg)
        ratios["env"].append(te / tp)
        ratios["env_gt"].append(tg / tp)
    med = {k: float(np.median(v)) * 1e3 for k, v in times.items()}

    print("## 1. One episode vs bare physics\n")
    print(f"CGDA-v0 wax: {uf.n_waypoints} waypoints x {uf.frames_per_waypoint} frames x "
          f"{uf.steps_per_frame} steps of {uf.model.opt.timestep * 1e3:g} ms = {phys_steps} "
          f"mj_step, {frames} camera frames ({uf.camera.backend} "
          f"{uf.camera.intrinsics.width}x{uf.camera.intrinsics.height}); D = {d_f:.4f}; "
          f"median of {repeats} rounds; env and physics end in the same qpos "
          f"(max |Δ| {qpos_diff:.1e})\n")
    head = "| run | episode ms | × physics | extra per frame µs | physics steps |"
    print(head)
    print("|" + "---|" * (head.count("|") - 1))
    print(f"| physics | {med['physics']:.1f} | 1.00× | — | {phys_steps} |")
    for key, label in (("env", "env, ground_truth=False"), ("env_gt", "env, ground_truth=True")):
        r = float(np.median(ratios[key]))
        extra = (med[key] - med["physics"]) * 1e3 / frames
        print(f"| {label} | {med[key]:.1f} | {r:.2f}× | {extra:.0f} | {phys_steps} |")
    r = float(np.median(ratios["env"]))
    print(f"\ngoal, env (ground_truth=False) ≤ 1.5× physics: {r:.2f}× "
          f"({'met' if r <= 1.5 else 'MISSED'})\n")

    # profile
    prof_f = profile(uf, genome, n_profile)
    prof_t = profile(ut, genome, n_profile)
    print(f"### Where the time goes (cProfile, {n_profile} episodes each; ms per episode)\n")
    head = "| part | ground_truth=False | % | ground_truth=True | % |"
    print(head)
    print("|" + "---|" * (head.count("|") - 1))
    for (label, tf), (_, tt) in zip(prof_f[1], prof_t[1]):
        print(f"| {label} | {tf / n_profile * 1e3:.2f} | {100 * tf / prof_f[0]:.0f} % "
              f"| {tt / n_profile * 1e3:.2f} | {100 * tt / prof_t[0]:.0f} % |")
    print(f"| **total (rollout, profiled)** | {prof_f[0] / n_profile * 1e3:.2f} | 100 % "
          f"| {prof_t[0] / n_profile * 1e3:.2f} | 100 % |\n")
    print("Top functions by tottime, ground_truth=False:\n")
    head = "| function | calls per episode | tottime ms per episode | % |"
    print(head)
    print("|" + "---|" * (head.count("|") - 1))
    for key, (_cc, nc, tt, _ct, _callers) in prof_f[2][:12]:
        print(f"| `{func_label(key)}` | {nc / n_profile:.0f} | {tt / n_profile * 1e3:.2f} "
              f"| {100 * tt / prof_f[0]:.1f} % |")
    print()

    # ------------------------------------------------ 2. throughput
    ev1 = TrajectoryEvaluator({}, workers=1)
    ev2 = TrajectoryEvaluator({}, workers=2)
    vec = gym.make_vec("CGDA-v0", num_envs=2, vectorization_mode="async", ground_truth=False)
    assert vec.metadata.get("autoreset_mode", gym.vector.AutoresetMode.NEXT_STEP) \
        == gym.vector.AutoresetMode.NEXT_STEP, vec.metadata.get("autoreset_mode")
    vec.reset(seed=0)
    vec_state = {"needs_reset": [False] * vec.num_envs, "shape": (uf.n_waypoints, len(uf.joints))}

    def loop(g):
        return np.array([rollout(uf, x)[0] for x in g])

    configs = [("loop (1 process, 1 env)", loop),
               ("TrajectoryEvaluator workers=1", ev1.evaluate),
               ("TrajectoryEvaluator workers=2", ev2.evaluate),
               ("make_vec async, 2 envs", lambda g: run_vec(vec, g, vec_state))]
    warm = rng.uniform(-1.0, 1.0, (batch, GenomeSpace(uf).size))
    t0 = time.perf_counter()
    for _, fn in configs:
        fn(warm)  # starts workers, loads kernels; leaves the vec envs needing a reset step
    warm_s = time.perf_counter() - t0
    rates = {label: [] for label, _ in configs}
    rel = {label: [] for label, _ in configs}
    for _ in range(rounds):
        genomes = rng.uniform(-1.0, 1.0, (batch, GenomeSpace(uf).size))
        ds = []
        for label, fn in configs:
            t0 = time.perf_counter()
            d = fn(genomes)
            rates[label].append(batch / (time.perf_counter() - t0))
            ds.append(d)
        for label, d in zip(rates, ds):
            assert np.allclose(d, ds[0], rtol=1e-9, atol=1e-12), (label, d, ds[0])
        for label in rates:
            rel[label].append(rates[label][-1] / rates[configs[0][0]][-1])
    ev1.close()
    ev2.close()
    vec.close()

    print("## 2. Throughput\n")
    print(f"batches of {batch} random genomes, median of {rounds} rounds after a warm-up batch "
          f"(warm-up of all four: {warm_s:.1f} s); all configurations gave the same D\n")
    head = "| configuration | episodes/s | ms/episode | × loop |"
    print(head)
    print("|" + "---|" * (head.count("|") - 1))
    for label, _ in configs:
        rate = float(np.median(rates[label]))
        print(f"| {label} | {rate:.1f} | {1e3 / rate:.1f} | {float(np.median(rel[label])):.2f}× |")
    best = max(float(np.median(rates[label])) for label, _ in configs)
    print(f"\ngoal, ≥ 100 episodes/s on both cores at default settings: best {best:.1f} "
          f"episodes/s ({'met' if best >= 100 else 'MISSED'})\n")

    # ------------------------------------------------ 3. memory
    checkpoints = [(0, rss_mib(), float("nan"))]
    t0 = time.perf_counter()
    done = 0
    while done < n_memory:
        chunk = min(every, n_memory - done)
        for g in rng.uniform(-1.0, 1.0, (chunk, GenomeSpace(uf).size)):
            rollout(uf, g)
        t1 = time.perf_counter()
        done += chunk
        checkpoints.append((done, rss_mib(), (t1 - t0) / chunk * 1e3))
        t0 = t1

    print("## 3. Memory (VmRSS)\n")
    head = "| stage | RSS MiB | Δ MiB |"
    print(head)
    print("|" + "---|" * (head.count("|") - 1))
    prev = rss[0][1]
    for label, value in rss:
        print(f"| {label} | {value:.1f} | {value - prev:+.1f} |")
        prev = value
    print(f"\n{n_memory} episodes of one env (ground_truth=False, random genomes), "
          f"RSS every {every}:\n")
    head = "| episodes | RSS MiB | Δ from first MiB | ms/episode (chunk) |"
    print(head)
    print("|" + "---|" * (head.count("|") - 1))
    first = checkpoints[0][1]
    for n, value, ms in checkpoints:
        print(f"| {n} | {value:.1f} | {value - first:+.1f} | "
              f"{'—' if np.isnan(ms) else f'{ms:.1f}'} |")
    growth = checkpoints[-1][1] - checkpoints[1][1]
    print(f"\ngrowth from the first checkpoint after episodes ({checkpoints[1][0]}) to the last "
          f"({checkpoints[-1][0]}): {growth:+.2f} MiB "
          f"({growth * 1024 / max(1, checkpoints[-1][0] - checkpoints[1][0]):+.3f} KiB per episode); "
          f"from before the loop: {checkpoints[-1][1] - first:+.2f} MiB; peak RSS (VmHWM) "
          f"{rss_mib('VmHWM'):.1f} MiB")
    env_f.close()
    env_t.close()
    print(f"\n(total run {time.perf_counter() - t_start:.0f} s; load average at the start "
          f"{load0[0]:.2f}, at the end {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs: "
          f"other processes' load skews the absolute figures, the parallel ones most)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
