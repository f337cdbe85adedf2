"""Camera cost: a simulated episode with and without the depth camera sensing the object.

All in one run (this machine is shared and noisy, so only the ratios within a
run mean much). The episode is 6 s of simulated time from the ``home``
keyframe of assets/scene.xml: ``6 / model.opt.timestep`` calls of mj_step,
the six position actuators following a smooth joint-target trajectory (10
waypoints drawn by a seeded Generator within +-0.2 rad of home, clipped to
ctrlrange; each segment of 0.6 s eases from one waypoint to the next in its
first half, then holds it). The trajectory is computed before timing. The
camera rows add ``ObjectSensor(camera, body="object", features=...).observe(data)``
every ``round(0.1 / timestep)`` steps (10 Hz: 60 frames per episode): for the raycast
backend that is the lean sensor (one compiled call per frame that casts the object's
window against the geoms that can be hit there only).

Columns:

* ``camera``       ``physics`` (no camera), ``raycast`` (the lean sensor) or
                   ``opengl`` (the DepthCamera backend); ``raycast, frame
                   path`` captures the object's window with ``mj_multiRay``
                   and extracts from the frame
                   (``sensor.extract(camera.capture(data, sensor.geoms))``, the
                   sensor before the lean one); ``raycast, no ROI`` casts the
                   full image (``sensor.extract(camera.capture(data))``), to
                   show what the region-of-interest window saves;
* ``resolution``   the camera image, W x H;
* ``episode ms``   median over the repeats of one episode's wall time;
* ``× physics``    median over the repeats of episode / physics-alone episode
                   of the same round (configurations run interleaved, round by
                   round); the stated goal for the default camera (raycast
                   160x120) is at most 1.5×;
* ``per frame µs`` (episode - physics) / frames: what each 10 Hz sample costs
                   inside the episode;
* ``observe µs``   one ``sensor.observe(data)`` alone (the ``home`` pose),
                   median of 5 repeats;
* ``capture µs``   one ``camera.capture(data, sensor.geoms)`` alone (the
                   ``home`` pose), median of 5 repeats;
* ``extract µs``   one ``sensor.extract(frame)`` alone, on a frame captured
                   beforehand, median of 5 repeats;
* ``seen``         frames of the episode in which the object was visible.

Before timing, the script checks that the raycast ROI frame gives the same
features as the full image, and that the opengl features match raycast's.
Run: ``python benchmarks/bench_camera.py`` (about 1 to 2 minutes on 2 cores;
``--quick`` for a smoke test, ``--opengl-640`` to add the slow opengl 640x480 episode).
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import argparse  # noqa: E402
import time  # noqa: E402
import timeit  # noqa: E402

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from cgda_gym.world.camera import DepthCamera  # noqa: E402
from cgda_gym.world.features import FEATURES, ObjectSensor  # noqa: E402
from cgda_gym.resources import asset_path  # noqa: E402

EPISODE_S = 6.0
SAMPLE_S = 0.1
WAYPOINTS = 10
SPREAD = 0.2  # rad around home


def control_table(model: mujoco.MjModel, home_ctrl: np.ndarray, steps: int, seed: int) -> np.ndarray:
    """(steps, nu) joint targets: WAYPOINTS segments, each easing (smoothstep)
    from the previous waypoint to its own in the first half, then holding it."""
    rng = np.random.default_rng(seed)
    lo, hi = model.actuator_ctrlrange.T
    targets = np.clip(home_ctrl + rng.uniform(-SPREAD, SPREAD, (WAYPOINTS, model.nu)), lo, hi)
    starts = np.vstack([home_ctrl, targets[:-1]])
    seg = steps / WAYPOINTS
    i = np.arange(steps)
    k = np.minimum((i // seg).astype(int), WAYPOINTS - 1)
    s = np.clip((i - k * seg) / (seg / 2), 0.0, 1.0)
    s = s * s * (3 - 2 * s)
    return starts[k] + s[:, None] * (targets[k] - starts[k])


class Episode:
    def __init__(self, model, ctrl, every):
        self.model = model
        self.data = mujoco.MjData(model)
        self.key = model.key("home").id
        self.ctrl = ctrl
        self.every = every

    def run(self, sample=None, reset=None) -> tuple[float, int]:
        """Seconds of wall time for one episode and the frames the object was seen in."""
        m, d, ctrl, every = self.model, self.data, self.ctrl, self.every
        seen = 0
        t0 = time.perf_counter()
        mujoco.mj_resetDataKeyframe(m, d, self.key)
        mujoco.mj_forward(m, d)
        if reset is not None:
            reset()
        step = mujoco.mj_step
        if sample is None:
            for i in range(len(ctrl)):
                d.ctrl[:] = ctrl[i]
                step(m, d)
        else:
            for i in range(len(ctrl)):
                d.ctrl[:] = ctrl[i]
                if i % every == 0:
                    seen += sample(d)[1]
                step(m, d)
        return time.perf_counter() - t0, seen


def per_call_us(fn, min_time=0.1) -> float:
    """Median over 5 repeats of the mean time per call, in microseconds."""
    number = 1
    while timeit.timeit(fn, number=number) < min_time / 5:
        number *= 2
    return float(np.median(timeit.repeat(fn, number=number, repeat=5)) / number * 1e6)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=None,
                        help="episodes per configuration (default 5; 3 with --quick)")
    parser.add_argument("--quick", action="store_true",
                        help="smoke test: 3 repeats, shorter micro-timings, no opengl 320x240")
    parser.add_argument("--opengl-640", action="store_true",
                        help="also run episodes with opengl at 640x480 (slow without a GPU)")
    parser.add_argument("--seed", type=int, default=0, help="of the waypoint Generator")
    args = parser.parse_args(argv)
    repeats = args.repeats or (3 if args.quick else 5)
    min_time = 0.02 if args.quick else 0.1

    model = mujoco.MjModel.from_xml_path(str(asset_path("scene.xml")))
    home = model.key("home")
    steps = round(EPISODE_S / model.opt.timestep)
    every = round(SAMPLE_S / model.opt.timestep)
    episode = Episode(model, control_table(model, home.ctrl.copy(), steps, args.seed), every)
    frames = len(range(0, steps, every))

    # (label, backend, (W, H), ROI?, run episodes?)
    configs = [("raycast", "raycast", (160, 120), True, True),
               ("raycast, frame path", "raycast", (160, 120), True, True),
               ("raycast", "raycast", (320, 240), True, True),
               ("raycast", "raycast", (640, 480), True, True),
               ("raycast, no ROI", "raycast", (160, 120), False, True),
               ("opengl", "opengl", (160, 120), True, True),
               ("opengl", "opengl", (320, 240), True, not args.quick),
               ("opengl", "opengl", (640, 480), True, args.opengl_640)]

    # a still state in view, for the capture and extract timings and the checks
    still = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, still, home.id)
    mujoco.mj_forward(model, still)

    cases = []
    reference = {}
    for label, backend, (w, h), roi, run_episodes in configs:
        cam = DepthCamera(model, width=w, height=h, backend=backend)
        sensor = ObjectSensor(cam, body="object", features=FEATURES)
        geoms = sensor.geoms if roi else None
        frame = cam.capture(still, geoms)  # also warms the renderer up
        values, visible = sensor.extract(frame)
        assert visible, (label, w, h)
        if backend == "raycast" and roi:
            sensor.reset()
            full_values, _ = sensor.extract(cam.capture(still))
            assert np.allclose(values, full_values, rtol=0, atol=1e-9), (w, h, values, full_values)
            sensor.reset()
            lean_values, _ = sensor.observe(still)
            assert np.array_equal(values, lean_values), (w, h, values, lean_values)
            reference[(w, h)] = values
        elif backend == "opengl" and (w, h) in reference:
            # same pixels up to depth-buffer precision: centroid to 0.1 mm, area to 1 %
            ref = reference[(w, h)]
            assert np.allclose(values[:3], ref[:3], atol=1e-4), (w, h, values, ref)
            assert abs(values[3] - ref[3]) <= 0.01 * ref[3], (w, h, values, ref)
        sensor.reset()
        capture_us = per_call_us(lambda: cam.capture(still, geoms), min_time)
        extract_us = per_call_us(lambda: sensor.extract(frame), min_time)
        observe_us = per_call_us(lambda: sensor.observe(still), min_time)
        if roi and label != "raycast, frame path":
            sample = sensor.observe
        elif roi:
            def sample(d, cam=cam, sensor=sensor):
                return sensor.extract(cam.capture(d, sensor.geoms))
        else:
            def sample(d, cam=cam, sensor=sensor):
                return sensor.extract(cam.capture(d))
        cases.append(dict(label=label, res=f"{w}x{h}", cam=cam, sensor=sensor, sample=sample,
                          run=run_episodes, capture=capture_us, extract=extract_us,
                          observe=observe_us,
                          times=[], ratios=[], seen=None))

    # episodes, interleaved round by round
    episode.run()  # warm-up
    physics = []
    for _ in range(repeats):
        t_phys, _ = episode.run()
        physics.append(t_phys)
        for c in cases:
            if not c["run"]:
                continue
            t, seen = episode.run(c["sample"], c["sensor"].reset)
            c["times"].append(t)
            c["ratios"].append(t / t_phys)
            c["seen"] = seen
    for c in cases:
        c["cam"].close()

    phys_ms = float(np.median(physics)) * 1e3
    head = ("| camera | resolution | episode ms | × physics | per frame µs | observe µs "
            "| capture µs | extract µs | seen |")
    print(f"{steps} steps of {model.opt.timestep * 1e3:g} ms, {frames} frames at "
          f"{1 / SAMPLE_S:g} Hz, features {','.join(FEATURES)}; median of {repeats} episodes\n")
    print(head)
    print("|" + "---|" * (head.count("|") - 1))
    print(f"| physics | — | {phys_ms:.1f} | 1.00× | — | — | — | — | — |")
    for c in cases:
        if c["times"]:
            ep_ms = float(np.median(c["times"])) * 1e3
            per_frame = (ep_ms - phys_ms) * 1e3 / frames
            ep = (f"{ep_ms:.1f} | {float(np.median(c['ratios'])):.2f}× | {per_frame:.0f}")
            seen = f"{c['seen']}/{frames}"
        else:
            ep, seen = "not run | — | —", "—"
        print(f"| {c['label']} | {c['res']} | {ep} | {c['observe']:.0f} | {c['capture']:.0f} "
              f"| {c['extract']:.0f} | {seen} |")
    goal = cases[0]
    if goal["ratios"]:
        r = float(np.median(goal["ratios"]))
        print(f"\ngoal, raycast 160x120 ≤ 1.5× physics: {r:.2f}× ({'met' if r <= 1.5 else 'MISSED'})")
    if not args.opengl_640:
        print("(opengl 640x480 episodes not run: add --opengl-640; "
              "capture and extract are measured)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
