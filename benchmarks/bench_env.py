"""Environment cost: CGDA-v0 episodes against bare physics, batch and vector throughput, memory
and how an episode's cost grows, with every goal's ratio printed in one run.

This machine is shared and noisy, so only ratios measured within one run mean much: every
comparison below runs its configurations interleaved, round by round, and reports the median
over rounds of the per-round ratio (with the range over rounds). Every environment is
``CGDA-v0`` with its default arguments (action ``wax``: 10 waypoints of 3 joints, 6 camera
frames of 10 physics steps per waypoint, lean raycast camera 160x120, ``ground_truth=False``)
unless a row says otherwise. Genomes are (10 x 3) waypoints in [-1, 1] drawn by a seeded
numpy Generator; an episode is ``rollout(env.unwrapped, genome)``: reset (seed 0) and 10 steps,
the path TrajectoryEvaluator takes.

1. Episode vs bare physics. The floor, ``physics``: a fresh ``MjData`` of the env's own
   model, reset to the ``home`` keyframe, then the env's ramp and nothing else, each
   waypoint in one compiled call (for k in 1..frames_per_waypoint, ``data.ctrl[actuators]
   = start + (target - start) * k / frames_per_waypoint`` and ``steps_per_frame`` calls of
   MuJoCo's ``mj_step``: the engine's kernel without the sensor). Beside it the same
   physics stepped from Python, ``mj_step(model, data, nstep=steps_per_frame)`` per frame.
   The script first checks that its step count is the env's and that all end in the same
   ``qpos``. Wall time and the thread's CPU time (``time.thread_time``, less disturbed by
   other processes) are both reported. Goal: an episode at most 1.25x the floor. Then a
   profile (cProfile, which inflates the Python-heavy parts) split into the compiled
   waypoints (``run_frames``: the floor's physics plus the sensor), the running DTW
   (``IncrementalDiscrepancy.extend``), the objective, the observation, reset, and the
   rest of the step's Python.

2. Batch evaluation: episodes per second on the same batches of ``--batch`` random genomes
   (after a warm-up batch that starts the workers and loads the kernels; every configuration
   must return the same D for every genome): ``bare physics, 1 core`` (BarePhysics.run per
   genome, the floor), ``loop`` (rollout genome after genome), ``TrajectoryEvaluator`` with
   the ``serial``, ``process`` (2 workers) and, when the evaluation module has it, ``thread``
   (2 workers) backends, and ``make_vec async`` with 2 worlds. Goals, on 2 cores: at least 150
   episodes/s, and at least 1.5x the floor's rate on one core, side by side.

3. Vector environments, ``num_envs=4``: steps per second of the same random actions through
   ``make_vec(..., vectorization_mode="vector_entry_point")`` (CGDAVectorEnv, threads),
   ``"sync"`` and ``"async"`` (NEXT_STEP autoreset: every 11th step of a world is its reset
   step); all must give the same rewards. Goals: at least 1.5x sync and at least async.

4. Memory: VmRSS after the imports, after making one env, after its first episode (the numba
   kernels load), then over ``--episodes`` episodes.

5. Cost growth (``--growth``; on by default, smaller with ``--quick``): one episode's cost
   against its own bare physics as the reference's duration, the waypoints, the camera's
   resolution and frame rate, and the features vary one at a time from the default; with
   the running DTW's share, and what recomputing every prefix's DTW (as CGDA-v0 did before)
   would cost on the same frames.

6. RL throughput (``--no-rl`` skips it): stable-baselines3's PPO and SAC, steps per second
   of ``learn`` on DummyVecEnv, SubprocVecEnv, ThreadVecEnv and SB3VecEnv over CGDAVectorEnv,
   2 and 4 worlds (``bench_rl_throughput.py``, which says how).

Run: ``python benchmarks/bench_env.py`` (about 6 minutes on 2 cores; ``--quick`` for a smoke
test of about 2 minutes); ``--write benchmarks/results/bench-env.md`` also writes the report
as the docs' results page. Run it on an idle machine: the parallel rows need both cores.
"""

from __future__ import annotations

import argparse
import contextlib
import cProfile
import io
import os
import platform
import pstats
import subprocess
import sys
import time
from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np

import cgda_gym  # noqa: F401  (registers CGDA-v0)
from cgda_gym import discrepancy, get_action
from cgda_gym.core.generalization import Generalization
from cgda_gym.task import evaluation
from cgda_gym.task.evaluation import GenomeSpace, TrajectoryEvaluator, rollout
from cgda_gym.world._engine_kernels import physics_frames
from cgda_gym.world.engine import compiled_mj_step

from _tables import table

GOAL_EPISODE_X_PHYSICS = 1.25
GOAL_EPISODES_PER_S = 150.0
GOAL_X_ONE_CORE_PHYSICS = 1.5
GOAL_VECTOR_X_SYNC = 1.5
VECTOR_ENVS = 4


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
        self.actuators = np.asarray(env._actuators, dtype=np.int64)
        self.frames = env.frames_per_waypoint
        self.nstep = env.steps_per_frame
        self._mj_step = compiled_mj_step()

    def _ramps(self, targets: np.ndarray):
        m, d, frames = self.model, self.data, self.frames
        mujoco.mj_resetDataKeyframe(m, d, self.key)
        start = d.ctrl[self.actuators].copy()
        k = (np.arange(1, frames + 1) / frames)[:, None]
        for target in targets:
            yield start + (target - start) * k
            start = target

    def run(self, targets: np.ndarray) -> int:
        """One episode, the floor: each waypoint's physics in one compiled call (no
        Python between its mj_steps); returns the physics steps taken."""
        m, d = self.model, self.data
        for ramp in self._ramps(targets):
            physics_frames(self._mj_step, m._address, d._address, self.nstep, d.ctrl,
                           self.actuators, ramp)
        return len(targets) * self.frames * self.nstep

    def run_python(self, targets: np.ndarray) -> int:
        """One episode stepped from Python, frame by frame (``mj_step(model, data,
        nstep)`` per camera frame, as the env's frame loop)."""
        m, d, act, nstep = self.model, self.data, self.actuators, self.nstep
        for ramp in self._ramps(targets):
            for row in ramp:
                d.ctrl[act] = row
                mujoco.mj_step(m, d, nstep=nstep)
        return len(targets) * self.frames * self.nstep


def clocked(fn, *args):
    """(wall seconds, thread CPU seconds, result) of fn(*args)."""
    w0, c0 = time.perf_counter(), time.thread_time()
    out = fn(*args)
    return time.perf_counter() - w0, time.thread_time() - c0, out


def checked_episode(wrapped, genome) -> tuple[int, float, np.ndarray]:
    """One episode through the gymnasium.make wrappers: (sum of info["physics_steps"],
    final D, final qpos)."""
    u = wrapped.unwrapped
    wrapped.reset(seed=0)
    steps = 0
    info = {}
    for action in np.asarray(genome).reshape(u.n_waypoints, len(u.joints)):
        _, _, terminated, truncated, info = wrapped.step(action)
        steps += info["physics_steps"]
        assert not info["unstable"], "the fixed genome made the simulation unstable: change --seed"
        if terminated or truncated:
            break
    assert terminated, "the episode did not terminate after n_waypoints steps"
    return steps, info["discrepancy"], u.data.qpos.copy()


def ratio_text(values) -> str:
    v = np.asarray(values)
    return f"{np.median(v):.2f}× ({v.min():.2f} to {v.max():.2f})"


def verdict(ok: bool | None) -> str:
    return "—" if ok is None else "met" if ok else "MISSED"


# ---------------------------------------------------------------- profile
PARTS = [  # (label, (file suffix, function name), tottime or cumtime)
    ("compiled waypoints (run_frames: physics and sensor, no GIL)", ("_engine_kernels.py", "run_frames"), "tt"),
    ("mj_step called from Python (frame loop only)", ("~", "<built-in method mujoco._functions.mj_step>"), "tt"),
    ("sensor called from Python (frame loop only)", ("features.py", "observe_into"), "ct"),
    ("running DTW (IncrementalDiscrepancy.extend)", ("dtw.py", "extend"), "ct"),
    ("objective (Judge.objective_value)", ("judge.py", "objective_value"), "ct"),
    ("observation (CGDAEnv._obs)", ("env.py", "_obs"), "ct"),
    ("reset (CGDAEnv.reset)", ("env.py", "reset"), "ct"),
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
    stats = pstats.Stats(prof).stats
    total = _find(stats, "rollout.py", "rollout", "ct")
    parts = [(label, _find(stats, *key, kind)) for label, key, kind in PARTS]
    parts.append(("rest (step's Python: checks, ramp, info, reward)", total - sum(t for _, t in parts)))
    return total, parts


# ------------------------------------------------------------- vector envs
def play_actions(vec, actions) -> np.ndarray:
    """Step ``vec`` through ``actions`` (steps, num_envs, J); returns the rewards."""
    return np.array([vec.step(a)[1] for a in actions])


# ------------------------------------------------------------- growth
def stretched(spec, factor: float):
    """The action with its reference's duration times ``factor`` (same shape)."""
    g = spec.generalization
    gen = Generalization(g.points, g.times, g.duration * factor, g.names, kernel=g.kernel,
                         n_demos=g.n_demos, extrapolation=g.extrapolation)
    return spec.with_options(name=f"{spec.name}-x{factor:g}".replace(".", "p"), reference=gen,
                             held_out=None)


def growth_case(label, kwargs, rng, repeats):
    """Median episode and bare-physics times of one configuration, its DTW time and what
    recomputing every prefix would have cost on the same frames."""
    env = gym.make("CGDA-v0", **kwargs).unwrapped
    physics = BarePhysics(env)
    genome = rng.uniform(-1.0, 1.0, GenomeSpace(env).size)
    targets = targets_of(env, genome)
    rollout(env, genome)
    physics.run(targets)
    times, ratios = [], []
    for _ in range(repeats):
        tp, cp, _ = clocked(physics.run, targets)
        te, ce, _ = clocked(rollout, env, genome)
        times.append(te)
        ratios.append(ce / cp)
    # the DTW work of one episode: incremental (as now) vs every prefix recomputed (as before)
    frames = env._frames
    observed, reference = env._observed[:frames].copy(), env.reference_samples[:frames]
    ends = list(range(1 + env.frames_per_waypoint, frames + 1, env.frames_per_waypoint))
    from cgda_gym.task.reward import EpisodeDiscrepancy
    running = EpisodeDiscrepancy(env.reference_samples)
    running.update(observed, ends[0])  # warm both paths up (kernels loaded, buffers touched)
    discrepancy(observed[:ends[0]], reference[:ends[0]], per_feature=True)
    t0 = time.perf_counter()
    for _ in range(repeats):
        running.reset()
        for end in ends:
            running.update(observed, end)
    t_inc = (time.perf_counter() - t0) / repeats
    t0 = time.perf_counter()
    for _ in range(repeats):
        for end in ends:
            discrepancy(observed[:end], reference[:end], per_feature=True)
    t_full = (time.perf_counter() - t0) / repeats
    row = [label, f"{frames}", f"{env.n_waypoints}", f"{float(np.median(times)) * 1e3:.1f}",
           f"{np.median(ratios):.2f}×", f"{t_inc * 1e3:.2f}", f"{t_full * 1e3:.2f}"]
    env.close()
    return row


def growth_table(quick: bool, seed: int) -> None:
    """Section 5: the cost-growth table (every row's genome from the same seed: the same
    genome wherever the genome has the same size)."""
    g_repeats = 5 if quick else 11
    wax = get_action("wax")
    cases = [(f"default (wax, {wax.generalization.duration:.1f} s, 10 waypoints, 160x120, 10 Hz, "
               "x y z)", {})]
    for factor in ((2.0, 4.0) if quick else (0.5, 2.0, 4.0)):
        cases.append((f"reference {wax.generalization.duration * factor:.1f} s",
                      {"action": stretched(wax, factor)}))
    for n in ((40,) if quick else (5, 20, 40)):
        cases.append((f"{n} waypoints", {"n_waypoints": n}))
    for res in (((640, 480),) if quick else ((80, 60), (320, 240), (640, 480))):
        cases.append((f"camera {res[0]}x{res[1]}", {"camera_resolution": res}))
    for rate in ((50.0,) if quick else (5.0, 20.0, 50.0)):
        cases.append((f"{rate:g} frames/s", {"sample_rate": rate}))
    for feats in ((("x", "y", "z", "area", "hue", "saturation", "value", "angle"),) if quick else
                  (("x",), ("x", "y", "z", "area", "hue", "saturation", "value", "angle"))):
        cases.append((f"{len(feats)} feature{'s' if len(feats) > 1 else ''}",
                      {"features": feats, "joints": ("shoulder_pitch", "shoulder_roll",
                                                     "elbow_pitch")}))
    cases.append(("4 x longer reference, 40 waypoints", {"action": stretched(wax, 4.0),
                                                        "n_waypoints": 40}))
    print("## 5. How an episode's cost grows\n")
    print(f"one random genome per row (the same one where the sizes agree), {g_repeats} rounds each; × physics is thread CPU time "
          f"against the same episode's bare physics; DTW ms: the running DTW of the episode's "
          f"steps (as now) against recomputing each step's growing prefix (as before), on the "
          f"same frames\n")
    table(["configuration", "frames", "waypoints", "episode ms", "× physics",
           "DTW ms (incremental)", "DTW ms (every prefix)"],
          [growth_case(label, kwargs, np.random.default_rng(seed), g_repeats) for label, kwargs in cases])


class Tee:
    """Writes to several streams at once (the console and the report)."""

    def __init__(self, *streams):
        self.streams = streams

    def write(self, text):
        for stream in self.streams:
            stream.write(text)
        return len(text)

    def flush(self):
        for stream in self.streams:
            stream.flush()


def _commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                              cwd=Path(__file__).resolve().parent, timeout=30).stdout.strip() or "not recorded"
    except (OSError, subprocess.SubprocessError):
        return "not recorded"


LOAD_AT_START = os.getloadavg()


def report(args) -> int:
    """Every section, printed; returns the exit status."""
    q = args.quick
    repeats = args.repeats or (9 if q else 31)
    n_profile = args.profile or (10 if q else 50)
    batch = args.batch or (32 if q else 64)
    rounds = args.rounds or (3 if q else 5)
    vector_steps = args.vector_steps or (55 if q else 110)
    n_memory = args.episodes or (500 if q else 5000)
    rng = np.random.default_rng(args.seed)
    t_start = time.perf_counter()
    load0 = os.getloadavg()
    goals = []
    if args.growth_only:
        growth_table(q, args.seed)
        return 0

    # ------------------------------------------------ 4a. RSS around one env
    rss = [("after imports (numpy, mujoco, gymnasium, cgda_gym)", rss_mib())]
    env = gym.make("CGDA-v0")
    rss.append(("after gymnasium.make('CGDA-v0')", rss_mib()))
    u = env.unwrapped
    genome = rng.uniform(-1.0, 1.0, GenomeSpace(u).size)
    rollout(u, genome)
    rss.append(("after its first episode (numba kernels loaded)", rss_mib()))

    # ------------------------------------------------ 1. episode vs physics
    physics = BarePhysics(u)
    targets = targets_of(u, genome)
    phys_steps = physics.run(targets)
    phys_qpos = physics.data.qpos.copy()
    physics.run_python(targets)
    assert np.array_equal(physics.data.qpos, phys_qpos), "the floor's physics is not Python's"
    env_steps, d_checked, env_qpos = checked_episode(env, genome)
    assert env_steps == phys_steps, (env_steps, phys_steps)
    qpos_diff = float(np.abs(env_qpos - phys_qpos).max())
    assert qpos_diff < 1e-9, f"env and bare physics end in different states (max |Δqpos| {qpos_diff})"
    frames = u.n_waypoints * u.frames_per_waypoint + 1  # + the reset frame
    d_f = rollout(u, genome)[0]
    assert np.isclose(d_f, d_checked)

    wall = {"physics": [], "python": [], "env": []}
    ratios = {"python": ([], []), "env": ([], [])}   # (wall, thread CPU) over the floor, per round
    for _ in range(repeats):
        tp, cp, _ = clocked(physics.run, targets)
        ty, cy, _ = clocked(physics.run_python, targets)
        te, ce, _ = clocked(rollout, u, genome)
        for key, t, c in (("physics", tp, cp), ("python", ty, cy), ("env", te, ce)):
            wall[key].append(t)
            if key != "physics":
                ratios[key][0].append(t / tp)
                ratios[key][1].append(c / cp)
    med = {k: float(np.median(v)) * 1e3 for k, v in wall.items()}
    print("## 1. One episode vs bare physics\n")
    print(f"CGDA-v0 wax: {u.n_waypoints} waypoints x {u.frames_per_waypoint} frames x "
          f"{u.steps_per_frame} steps of {u.model.opt.timestep * 1e3:g} ms = {phys_steps} mj_step, "
          f"{frames} camera frames ({u.camera.backend} {u.camera.intrinsics.width}x"
          f"{u.camera.intrinsics.height}, lean sensor: {u.sensor.lean}, compiled waypoints: "
          f"{getattr(u, '_compiled', False)}); D = {d_f:.4f}; {repeats} rounds; env and physics end in the same "
          f"qpos (max |Δ| {qpos_diff:.1e})\n")
    extra = (med["env"] - med["physics"]) * 1e3 / frames
    table(["run", "episode ms (wall)", "× the floor, wall", "× the floor, thread CPU time",
           "extra per frame µs"],
          [["bare physics, a waypoint per compiled call (the floor)", f"{med['physics']:.2f}",
            "1.00×", "1.00×", "—"],
           ["bare physics stepped from Python, mj_step(nstep) per frame", f"{med['python']:.2f}",
            ratio_text(ratios["python"][0]), ratio_text(ratios["python"][1]),
            f"{(med['python'] - med['physics']) * 1e3 / frames:.0f}"],
           ["CGDA-v0", f"{med['env']:.2f}", ratio_text(ratios["env"][0]), ratio_text(ratios["env"][1]),
            f"{extra:.0f}"]])
    r = float(np.median(ratios["env"][1]))
    goals.append((f"episode ≤ {GOAL_EPISODE_X_PHYSICS}× the physics floor (thread CPU time; wall "
                  f"{np.median(ratios['env'][0]):.2f}×)", f"{r:.2f}×", r <= GOAL_EPISODE_X_PHYSICS))

    total, parts = profile(u, genome, n_profile)
    print(f"Where the time goes (cProfile, {n_profile} episodes; ms per episode; the compiled "
          f"waypoints hold the physics, {med['physics']:.2f} ms an episode in the rounds above, and "
          f"the sensor):\n")
    table(["part", "ms", "%"], [[label, f"{t / n_profile * 1e3:.2f}", f"{100 * t / total:.0f} %"]
                                for label, t in parts]
          + [["**total (rollout, profiled)**", f"{total / n_profile * 1e3:.2f}", "100 %"]])

    # ------------------------------------------------ 2. batch evaluation
    evaluators = [("TrajectoryEvaluator serial (1 worker)", TrajectoryEvaluator({}, workers=1)),
                  ("TrajectoryEvaluator process, 2 workers",
                   TrajectoryEvaluator({}, workers=2, backend="process"))]
    if "thread" in evaluation.BACKENDS:
        evaluators.append(("TrajectoryEvaluator thread, 2 workers",
                           TrajectoryEvaluator({}, workers=2, backend="thread")))
    vec2 = gym.make_vec("CGDA-v0", num_envs=2, vectorization_mode="async")

    def bare(g):
        for x in g:
            physics.run(targets_of(u, x))
        return None

    def loop(g):
        return np.array([rollout(u, x)[0] for x in g])

    def async_vec(g):
        # whole episodes on 2 worlds: reset, 10 steps each, D from the last info
        vec2.reset(seed=0)
        out = []
        for pair in range(0, len(g), 2):
            chunk = g[pair:pair + 2]
            if len(chunk) < 2:
                chunk = np.vstack([chunk, chunk])
            vec2.reset(seed=0)
            ways = chunk.reshape(2, u.n_waypoints, len(u.joints))
            for t in range(u.n_waypoints):
                _, _, _, _, info = vec2.step(ways[:, t])
            out.extend(info["discrepancy"][:len(g[pair:pair + 2])])
        return np.array(out)

    configs = [("bare physics, 1 core (the floor)", bare), ("loop (rollout, 1 env)", loop)] + \
        [(label, ev.evaluate) for label, ev in evaluators] + \
        [("make_vec async, 2 worlds (whole episodes)", async_vec)]
    warm = rng.uniform(-1.0, 1.0, (batch, GenomeSpace(u).size))
    t0 = time.perf_counter()
    for _, fn in configs:
        fn(warm)
    warm_s = time.perf_counter() - t0
    rates = {label: [] for label, _ in configs}
    for _ in range(rounds):
        genomes = rng.uniform(-1.0, 1.0, (batch, GenomeSpace(u).size))
        ds = []
        for label, fn in configs:
            t0 = time.perf_counter()
            d = fn(genomes)
            rates[label].append(batch / (time.perf_counter() - t0))
            if d is not None:
                ds.append((label, d))
        for label, d in ds:
            assert np.allclose(d, ds[0][1], rtol=1e-9, atol=1e-12), (label, d, ds[0][1])
    for _, ev in evaluators:
        ev.close()
    vec2.close()
    floor = np.array(rates[configs[0][0]])
    print("## 2. Batch evaluation\n")
    print(f"batches of {batch} random genomes, {rounds} rounds after a warm-up batch ({warm_s:.1f} s); "
          f"every configuration gave the same D; × bare physics: per round, over the bare-physics "
          f"rate of one core in the same round\n")
    rows = []
    for label, _ in configs:
        v = np.array(rates[label])
        rows.append([label, f"{np.median(v):.0f}", f"{1e3 / np.median(v):.2f}", ratio_text(v / floor)])
    table(["configuration", "episodes/s", "ms/episode", "× bare physics, 1 core"], rows)
    for label, _ in evaluators[1:]:
        v = np.array(rates[label])
        goals.append((f"{label}: ≥ {GOAL_EPISODES_PER_S:g} episodes/s", f"{np.median(v):.0f}/s",
                      np.median(v) >= GOAL_EPISODES_PER_S))
        x = np.median(v / floor)
        goals.append((f"{label}: ≥ {GOAL_X_ONE_CORE_PHYSICS}× one core's bare physics",
                      f"{x:.2f}×", x >= GOAL_X_ONE_CORE_PHYSICS))

    # ------------------------------------------------ 3. vector envs
    vecs = {mode: gym.make_vec("CGDA-v0", num_envs=VECTOR_ENVS, vectorization_mode=mode)
            for mode in ("vector_entry_point", "sync", "async")}
    actions = rng.uniform(-1.0, 1.0, (vector_steps, VECTOR_ENVS, len(u.joints))).astype(np.float32)
    for vec in vecs.values():
        vec.reset(seed=0)
        play_actions(vec, actions[:11])
    steps_per_s = {mode: [] for mode in vecs}
    for _ in range(rounds):
        rewards = {}
        for mode, vec in vecs.items():
            vec.reset(seed=1)
            t0 = time.perf_counter()
            rewards[mode] = play_actions(vec, actions)
            steps_per_s[mode].append(vector_steps * VECTOR_ENVS / (time.perf_counter() - t0))
        for mode in vecs:
            assert np.array_equal(rewards[mode], rewards["sync"]), mode
    threads = vecs["vector_entry_point"].unwrapped.threads
    for vec in vecs.values():
        vec.close()
    native, sync, asyn = (np.array(steps_per_s[m]) for m in ("vector_entry_point", "sync", "async"))
    print(f"## 3. Vector environments, num_envs={VECTOR_ENVS}\n")
    print(f"{vector_steps} steps of {VECTOR_ENVS} worlds per round, {rounds} rounds; the same "
          f"rewards in every mode; CGDAVectorEnv on {threads} threads\n")
    table(["vectorization_mode", "steps/s", "× sync"],
          [["vector_entry_point (CGDAVectorEnv)", f"{np.median(native):.0f}", ratio_text(native / sync)],
           ["sync", f"{np.median(sync):.0f}", "1.00×"],
           ["async", f"{np.median(asyn):.0f}", ratio_text(asyn / sync)]])
    goals.append((f"vector env ≥ {GOAL_VECTOR_X_SYNC}× sync", f"{np.median(native / sync):.2f}×",
                  np.median(native / sync) >= GOAL_VECTOR_X_SYNC))
    goals.append(("vector env ≥ async", f"{np.median(native / asyn):.2f}× async",
                  np.median(native / asyn) >= 1.0))

    # ------------------------------------------------ 4. memory
    every = max(1, n_memory // 5)
    checkpoints = [(0, rss_mib())]
    done = 0
    while done < n_memory:
        for g in rng.uniform(-1.0, 1.0, (every, GenomeSpace(u).size)):
            rollout(u, g)
        done += every
        checkpoints.append((done, rss_mib()))
    print("## 4. Memory (VmRSS)\n")
    prev = rss[0][1]
    rows = []
    for label, value in rss:
        rows.append([label, f"{value:.1f}", f"{value - prev:+.1f}"])
        prev = value
    table(["stage", "RSS MiB", "Δ MiB"], rows)
    growth_mib = checkpoints[-1][1] - checkpoints[1][1]
    print(f"{n_memory} episodes: RSS {checkpoints[0][1]:.1f} MiB before, "
          + ", ".join(f"{v:.1f} after {n}" for n, v in checkpoints[1:])
          + f"; growth after the first {checkpoints[1][0]}: {growth_mib:+.2f} MiB; "
          f"peak (VmHWM) {rss_mib('VmHWM'):.1f} MiB\n")
    env.close()

    # ------------------------------------------------ 5. growth
    if not args.no_growth:
        growth_table(q, args.seed)

    # ------------------------------------------------ 6. RL throughput
    if not args.no_rl:
        from bench_rl_throughput import print_section
        best = print_section(300 if q else 1000, 1 if q else 2)
        for (algorithm, n), (kind, rate, x) in best.items():
            goals.append((f"{algorithm}, {n} worlds: the fastest vectorization", f"{kind}: {rate:.0f} "
                          f"steps/s, {x:.2f}× DummyVecEnv", None))

    # ------------------------------------------------ goals
    print("## Goals (ratios within this run)\n")
    table(["goal", "measured", ""], [[g, m, verdict(ok)] for g, m, ok in goals])
    print(f"(total run {time.perf_counter() - t_start:.0f} s; load average at the start "
          f"{load0[0]:.2f}, at the end {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs: other "
          f"processes' load skews the absolute figures, the parallel ones most)")
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true",
                        help="smoke test: fewer repeats, smaller batches, 500 memory episodes")
    parser.add_argument("--repeats", type=int, default=None,
                        help="rounds of the episode-vs-physics timing (default 31; 9 with --quick)")
    parser.add_argument("--profile", type=int, default=None,
                        help="profiled episodes (default 50; 10 with --quick)")
    parser.add_argument("--batch", type=int, default=None,
                        help="genomes per throughput batch (default 64; 32 with --quick)")
    parser.add_argument("--rounds", type=int, default=None,
                        help="timed throughput rounds (default 5; 3 with --quick)")
    parser.add_argument("--vector-steps", type=int, default=None,
                        help="vector env steps per round (default 110; 55 with --quick)")
    parser.add_argument("--episodes", type=int, default=None,
                        help="episodes of the memory loop (default 5000; 500 with --quick)")
    parser.add_argument("--no-growth", action="store_true", help="skip the cost-growth table")
    parser.add_argument("--growth-only", action="store_true", help="only the cost-growth table")
    parser.add_argument("--seed", type=int, default=0, help="of the genome Generator")
    parser.add_argument("--no-rl", action="store_true", help="skip the RL throughput section")
    parser.add_argument("--write", metavar="FILE.md", default=None,
                        help="also write the report to FILE.md, headed with the command, commit, "
                             "machine and date, as the docs' results pages read it "
                             "(benchmarks/results/bench-env.md is the page of the docs)")
    args = parser.parse_args(argv)
    if args.write is None:
        return report(args)
    out = io.StringIO()
    with contextlib.redirect_stdout(Tee(sys.stdout, out)):
        status = report(args)
    header = [f"<!-- command: python benchmarks/bench_env.py{' --quick' if args.quick else ''} "
              f"--write {args.write} -->",
              f"<!-- machine: {os.cpu_count()} CPUs ({platform.processor() or platform.machine()}), "
              f"Python {platform.python_version()}, mujoco {mujoco.__version__}; load average at the "
              f"start {LOAD_AT_START[0]:.2f} -->",
              f"<!-- commit: {_commit()} -->",
              f"<!-- date: {time.strftime('%Y-%m-%d')} -->", "",
              "# CGDA-v0's cost: the report of `benchmarks/bench_env.py`", "",
              "Written by the command above, every figure from that one run; the module's "
              "docstring says what each section measures.", ""]
    Path(args.write).write_text("\n".join(header) + "\n" + out.getvalue())
    return status


if __name__ == "__main__":
    raise SystemExit(main())
