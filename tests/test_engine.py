"""The compiled waypoint (cgda_gym.world.engine): bit for bit the per-frame loop it replaces."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco
import numpy as np
import pytest

from cgda_gym.resources import asset_path
from cgda_gym.task.actions import BUILTIN
from cgda_gym.task.env import CGDAEnv
from cgda_gym.world.camera import DepthCamera, KinectNoise
from cgda_gym.world.engine import ARENA_MARGIN, FrameEngine, compiled_mj_step
from cgda_gym.core.feature_space import FEATURE_BOUNDS
from cgda_gym.world.features import FEATURES, ObjectSensor

from poses import scene_with_mesh

CASES = [(spec.name, None) for spec in BUILTIN] + [
    ("wax", "shifted-start"), ("rotate", "shifted-start"), ("move", "other-arm"),
    ("rotate", "other-arm"), ("wax", "blocked")]


def episode(env, genome):
    """Every observation, reward and info value of one episode."""
    obs, info = env.reset(seed=0)
    out = [obs, info["features"]]
    for action in genome.reshape(env.n_waypoints, len(env.joints)):
        obs, reward, terminated, _, info = env.step(action)
        out += [obs, np.float64(reward), info["discrepancy_per_feature"], np.float64(info["objective"]),
                np.int64(info.get("obstacle_frames", -1))]
        if terminated:
            break
    return out + [info["trajectory"].values]


def test_the_library_is_found():
    assert compiled_mj_step() is not None


@pytest.mark.parametrize("action, variant", CASES)
def test_episodes_are_those_of_the_frame_loop(action, variant):
    """Random genomes (wild ones included) give the same observations, rewards and
    trajectories and the frames touching an obstacle, to the last bit, compiled as
    frame by frame (the frame loop counts contacts from data.contact, the compiled
    waypoint from the obstacle's contact sensor); the spray keeps the frame loop."""
    compiled = CGDAEnv(action=action, variant=variant, objective="human-level+excess")
    loop = CGDAEnv(action=action, variant=variant, objective="human-level+excess")
    loop._engine = None
    rng = np.random.default_rng(7)
    size = compiled.n_waypoints * len(compiled.joints)
    touched = 0
    for scale in (0.3, 1.0):
        genome = rng.uniform(-scale, scale, size)
        a, b = episode(compiled, genome), episode(loop, genome)
        assert len(a) == len(b)
        for x, y in zip(a, b):
            np.testing.assert_array_equal(x, y)
        touched += max(0, int(a[-2]))   # the episode's obstacle_frames (-1: no obstacle)
    assert (touched > 0) == (variant == "blocked")   # the blocked genomes did touch the box
    assert compiled._compiled == (action != "paint")
    assert not loop._compiled


@pytest.mark.parametrize("kwargs, seeds", [
    ({"action": "wax", "timestep": 0.05}, (0,)),                          # blows up
    ({"action": "rotate", "reset_noise_scale": 0.3, "ground_truth": True}, (0, 1, 2)),
    ({"action": "move", "timestep": 0.0037, "sample_rate": 7.3, "n_waypoints": 3}, (0,)),
])
def test_unstable_noisy_and_odd_episodes_are_those_of_the_frame_loop(kwargs, seeds):
    compiled, loop = CGDAEnv(**kwargs), CGDAEnv(**kwargs)
    loop._engine = None
    rng = np.random.default_rng(2)
    unstable = False
    for seed in seeds:
        genome = np.sign(rng.uniform(-1, 1, compiled.n_waypoints * len(compiled.joints)))
        obs, info = compiled.reset(seed=seed)
        obs2, info2 = loop.reset(seed=seed)
        np.testing.assert_array_equal(obs, obs2)
        for action in genome.reshape(compiled.n_waypoints, len(compiled.joints)):
            a, b = compiled.step(action), loop.step(action)
            for x, y in zip(a[:4], b[:4]):
                np.testing.assert_array_equal(x, y)
            for key in ("discrepancy", "objective", "features", "unstable", "features_true"):
                np.testing.assert_array_equal(a[4].get(key), b[4].get(key))
            np.testing.assert_array_equal(compiled.data.qpos, loop.data.qpos)
            unstable |= a[4]["unstable"]
            if a[2]:
                break
    assert unstable == (kwargs.get("timestep") == 0.05)


def test_a_mesh_in_view_falls_back_within_an_env_episode(monkeypatch):
    """The env's compiled waypoints with a mesh in the object's window (the scene
    loaded with one): frames fall back to the sensor's frame path mid-waypoint,
    and the episodes are the frame loop's."""
    from cgda_gym.world import scene

    monkeypatch.setattr(scene, "load_model", lambda variant=None, robot=None: scene_with_mesh([1.0, -0.23, 1.22]))
    compiled, loop = CGDAEnv(action="move"), CGDAEnv(action="move")
    loop._engine = None
    genome = np.random.default_rng(4).uniform(-0.5, 0.5, compiled.n_waypoints * len(compiled.joints))
    a, b = episode(compiled, genome), episode(loop, genome)
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, y)
    assert compiled._compiled and compiled.sensor.fallback_frames == loop.sensor.fallback_frames > 0


def test_a_python_callback_makes_the_env_step_frame_by_frame():
    """A MuJoCo callback set from Python cannot run without the GIL: from the next
    step on (set mid-episode too) the env steps frame by frame, with the same
    episodes (the callback does nothing)."""
    env = CGDAEnv(action="move")
    genome = np.random.default_rng(3).uniform(-0.5, 0.5, env.n_waypoints * len(env.joints))
    compiled = episode(env, genome)
    assert env._compiled
    calls = []
    obs, info = env.reset(seed=0)
    looped = [obs, info["features"]]
    try:
        for k, action in enumerate(genome.reshape(env.n_waypoints, len(env.joints))):
            if k == 4:   # mid-episode
                mujoco.set_mjcb_control(lambda m, d: calls.append(1))
                assert not env._compiled
            obs, reward, terminated, _, info = env.step(action)
            looped += [obs, np.float64(reward), info["discrepancy_per_feature"],
                       np.float64(info["objective"]), np.int64(info.get("obstacle_frames", -1))]
    finally:
        mujoco.set_mjcb_control(None)
    looped.append(info["trajectory"].values)
    assert len(calls) == 6 * 6 * 10   # every physics step of the last 6 waypoints called it
    assert env._compiled
    for x, y in zip(compiled, looped, strict=True):
        np.testing.assert_array_equal(x, y)


def test_an_arena_filling_up_makes_the_env_step_frame_by_frame():
    """MuJoCo's fatal errors (an arena overflowing) would end the process from the
    kernel: a world whose arena was ever a quarter full steps frame by frame."""
    env = CGDAEnv(action="wax")
    env.reset(seed=0)
    assert env._compiled and env.data.maxuse_arena * ARENA_MARGIN < env.model.narena
    env.data.maxuse_arena = env.model.narena // ARENA_MARGIN + 1
    assert not env._compiled


def test_a_frame_the_lean_sensor_cannot_cast_falls_back_mid_waypoint():
    """A mesh in the object's window: the kernel stops at that frame, the sensor's
    fallback observes it and the kernel goes on; the same features as stepping and
    observing frame by frame."""
    model = scene_with_mesh([1.0, -0.23, 1.22])
    actuators = np.array([model.actuator(n).id for n in ("shoulder_pitch", "elbow_pitch")])
    low, high = np.array([FEATURE_BOUNDS[f] for f in FEATURES]).T
    runs = []
    for compiled in (True, False):
        data = mujoco.MjData(model)
        mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
        mujoco.mj_forward(model, data)
        sensor = ObjectSensor(DepthCamera(model))
        ramp = data.ctrl[actuators] + np.linspace(0.0, 0.2, 6)[:, None]
        observed = np.zeros((7, 8))
        if compiled:
            done, visible, touched = FrameEngine(model, data, sensor, actuators, 10, low, high).run(
                ramp, observed, 1)
            assert touched == 0   # no obstacles
            assert done == 6
        else:
            for k, targets in enumerate(ramp):
                data.ctrl[actuators] = targets
                mujoco.mj_step(model, data, nstep=10)
                visible = sensor.observe_into(data, observed[1 + k])
                np.clip(observed[1 + k], low, high, out=observed[1 + k])
        runs.append((observed, visible, sensor.fallback_frames, data.qpos.copy()))
    (a, seen_a, falls_a, q_a), (b, seen_b, falls_b, q_b) = runs
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(q_a, q_b)
    assert seen_a == seen_b and falls_a == falls_b > 0
    assert not a[0].any() and a[1:, 0].all()   # the first row untouched, the others written


def test_it_refuses_a_camera_it_cannot_cast_for():
    model = mujoco.MjModel.from_xml_path(str(asset_path("scene.xml")))
    noisy = DepthCamera(model, noise=KinectNoise(), rng=np.random.default_rng(0))
    with pytest.raises(ValueError, match="lean sensor"):
        FrameEngine(model, mujoco.MjData(model), ObjectSensor(noisy), np.array([0]), 10,
                    np.zeros(8), np.ones(8))
