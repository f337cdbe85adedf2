"""CGDA-v0: registration, documentation, conformance, rewards, determinism, failure."""

import ast
import inspect
import os
import pickle
import re
import subprocess
import sys

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym
import numpy as np
import pytest

import cgda_gym
from cgda_gym.task.actions import BUILTIN
from cgda_gym.core.feature_space import FEATURE_BOUNDS
from cgda_gym.task.env import CGDAEnv
from cgda_gym.task.evaluation import GenomeSpace, TrajectoryEvaluator, rollout

ACTIONS = tuple(spec.name for spec in BUILTIN)


def play(env, actions, seed=0):
    obs, info = env.reset(seed=seed)
    out = [(obs, 0.0, info)]
    for a in actions:
        obs, r, term, trunc, info = env.step(a)
        out.append((obs, r, info))
        if term or trunc:
            break
    return out


def random_actions(env, seed=0, scale=0.3):
    rng = np.random.default_rng(seed)
    return rng.uniform(-scale, scale, (env.unwrapped.n_waypoints,) + env.action_space.shape)


def test_registered_ids_and_aliases():
    env = gym.make("CGDA-v0")
    assert env.unwrapped.action_name == "wax"
    assert env.unwrapped.features == ("x", "y", "z")
    assert env.action_space.shape == (3,)
    for action in ACTIONS:
        alias = gym.make(f"CGDA-{action.capitalize()}-v0")
        assert alias.unwrapped.action_name == action
        assert alias.unwrapped.joints == cgda_gym.get_action(action).joints


def test_make_with_module_prefix_needs_no_import(tmp_path):
    code = ("import gymnasium, sys; assert 'cgda_gym' not in sys.modules; "
            "env = gymnasium.make('cgda_gym:CGDA-v0'); env.reset(seed=0); print(env.unwrapped.action_name)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "wax"


def test_docstring_arguments_table_matches_the_signature():
    doc = inspect.getdoc(CGDAEnv)
    for section in ("## Description", "## Action Space", "## Observation Space", "## Rewards",
                    "## Starting State", "## Episode End", "## Arguments", "## Version History"):
        assert section in doc
    rows = re.findall(r"^\| `(\w+)` \| \*\*[^|]*\*\* \| `([^`]*)` \|", doc, flags=re.M)
    documented = {name: ast.literal_eval(default) for name, default in rows}
    params = inspect.signature(CGDAEnv.__init__).parameters
    actual = {n: p.default for n, p in params.items() if n != "self"}
    assert documented == actual


@pytest.mark.parametrize("action", ACTIONS)
@pytest.mark.parametrize("reward_mode", ["dense", "sparse"])
def test_gymnasium_and_sb3_check_env(action, reward_mode):
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env
    env = CGDAEnv(action=action, reward_mode=reward_mode, ground_truth=False)
    check_env(env, skip_render_check=True)
    sb3_check_env(CGDAEnv(action=action, reward_mode=reward_mode, ground_truth=False), warn=True)


@pytest.mark.parametrize("action", ACTIONS)
def test_return_equals_minus_final_discrepancy_in_both_modes(action):
    dense = CGDAEnv(action=action, reward_mode="dense")
    sparse = CGDAEnv(action=action, reward_mode="sparse")
    actions = random_actions(dense, seed=1)
    a, b = play(dense, actions), play(sparse, actions)
    d = a[-1][2]["discrepancy"]
    assert d > 0
    assert sum(r for _, r, _ in a) == pytest.approx(-d, abs=1e-12)
    assert sum(r for _, r, _ in b) == pytest.approx(-d, abs=1e-12)
    assert all(r == 0.0 for _, r, _ in b[:-1])
    for _, r, info in a[1:]:
        assert r == pytest.approx(sum(info["reward_terms"].values()))
    # D is the paper's score of the whole observed trajectory against the reference
    traj = a[-1][2]["trajectory"]
    env = dense
    assert d == pytest.approx(cgda_gym.discrepancy(traj.values, env.reference_samples))
    assert d == pytest.approx(sum(a[-1][2]["discrepancy_per_feature"]))


def test_info_and_observation_layout():
    assert "features_true" not in CGDAEnv().reset(seed=0)[1]  # ground truth only when asked for
    env = CGDAEnv(ground_truth=True)
    obs, info = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    assert obs.shape == (2 * 3 + 3 + 1,)
    np.testing.assert_allclose(obs[:3], info["features"], rtol=1e-6)
    np.testing.assert_allclose(obs[3:6], env.reference_samples[env.frames_per_waypoint], rtol=1e-6)
    assert obs[-1] == 0.0
    obs, r, term, trunc, info = env.step(np.zeros(3))
    for key in ("discrepancy", "discrepancy_per_feature", "features", "features_true",
                "object_visible", "physics_steps", "unstable"):
        assert key in info
    assert info["physics_steps"] == env.frames_per_waypoint * env.steps_per_frame
    assert info["object_visible"] and not info["unstable"]
    assert np.linalg.norm(info["features"] - info["features_true"]) < 0.01  # the sensor's error
    np.testing.assert_allclose(obs[6:9], env.data.qpos[env._qpos_idx], rtol=1e-6)
    assert obs[-1] == pytest.approx(0.1)
    for _ in range(9):
        obs, r, term, trunc, info = env.step(np.zeros(3))
    assert term and not trunc
    assert len(info["trajectory"]) == len(env.sample_times)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(3))


def test_bad_arguments_and_actions():
    with pytest.raises(ValueError, match="action must be one of"):
        CGDAEnv(action="dance")
    with pytest.raises(ValueError, match="joints must be distinct arm joints"):
        CGDAEnv(joints=("knee",))
    with pytest.raises(ValueError, match="features"):
        CGDAEnv(features=("colour",))
    with pytest.raises(ValueError, match="reward_mode"):
        CGDAEnv(reward_mode="shaped")
    env = CGDAEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(4))
    with pytest.raises(ValueError, match="non-finite"):
        env.step(np.array([0.0, np.nan, 0.0]))


def test_deterministic_within_and_across_processes(tmp_path):
    env = CGDAEnv(camera_noise=True, reset_noise_scale=0.05)
    actions = random_actions(env, seed=3)
    a, b = play(env, actions, seed=7), play(CGDAEnv(camera_noise=True, reset_noise_scale=0.05), actions, seed=7)
    for (oa, ra, ia), (ob, rb, ib) in zip(a, b):
        np.testing.assert_array_equal(oa, ob)
        assert ra == rb and ia["discrepancy"] == ib["discrepancy"]
        np.testing.assert_array_equal(ia["features"], ib["features"])
    c = play(env, actions, seed=8)
    assert c[-1][2]["discrepancy"] != a[-1][2]["discrepancy"]  # the noise follows the seed
    code = ("import numpy as np; from cgda_gym.task.env import CGDAEnv; "
            "env = CGDAEnv(camera_noise=True, reset_noise_scale=0.05); env.reset(seed=7); "
            f"acts = np.array({actions.tolist()!r}); "
            "print(repr([env.step(x)[1] for x in acts]))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert ast.literal_eval(out.stdout.strip()) == [r for _, r, _ in a[1:]]


def blow_up(env, after=1):
    """Play `after` steps, then make the next physics step explode."""
    env.reset(seed=0)
    for _ in range(after):
        env.step(np.zeros(env.action_space.shape))
    env.data.qvel[:] = 1e12
    return env.step(np.zeros(env.action_space.shape))


def test_the_return_is_minus_the_objective_and_info_keeps_the_papers_d(tmp_path, monkeypatch):
    """objective="paper+dependent" (0.3 and 0.4's execution objective): the rewards
    sum to minus D + the dependent D of the whole episode, info["discrepancy"]
    stays the paper's D (that of objective="paper" for the same genome), and
    an unstable episode scores above any finite one in the objective too."""
    from cgda_gym.core.paths import dependent_discrepancy

    genome = np.random.default_rng(5).uniform(-1, 1, 4 * 3)
    paper = CGDAEnv(action="wax", n_waypoints=4)
    d, info_paper = rollout(paper, genome)
    env = CGDAEnv(action="wax", n_waypoints=4, objective="paper+dependent")
    value, info = rollout(env, genome)
    assert info["discrepancy"] == d == info_paper["objective"] and info["objective"] == pytest.approx(value)
    expected = d + dependent_discrepancy(info["trajectory"].values, env.reference_samples)
    assert value == pytest.approx(expected, rel=1e-9)
    monkeypatch.chdir(tmp_path)
    _, _, _, _, info = blow_up(env)
    assert info["objective"] == pytest.approx(2 * env.unstable_discrepancy.sum()) and info["objective"] > value
    with pytest.raises(ValueError, match="objective must be one of"):
        CGDAEnv(action="wax", objective="frechet")


@pytest.mark.parametrize("objective", ["human-units", "human-level", "human-level+excess"])
def test_the_human_objectives_prefer_rotate_in_place_to_the_block_carried_about(objective):
    """The objectives in units of the held-out human repetition: on ROTATE,
    the wrist's yaw alone (the block turned where it is) scores far better
    than the same turn with the shoulder and elbow swinging (the block
    carried about), by far more than the paper's D says; the units are the
    human's per-feature D, sampled as an episode is (floored at half the
    feature's sensor floor)."""
    from cgda_gym.core.dtw import discrepancy
    from cgda_gym.core.feature_space import FEATURE_FLOORS
    from cgda_gym.task.evaluation import TrajectoryEvaluator
    from cgda_gym.task.judge import UNIT_FLOOR, resample

    with TrajectoryEvaluator({"action": "rotate"}) as evaluate:
        home = evaluate.home_genome.reshape(10, 3)
    in_place = home.copy()
    in_place[:, 2] = home[0, 2] + (0.9 - home[0, 2]) * np.linspace(0.1, 1.0, 10)
    carried = in_place.copy()
    carried[:, :2] += 0.5 * np.sin(np.linspace(0, 2 * np.pi, 10))[:, None]
    values = {}
    for name in ("paper", objective):
        env = CGDAEnv(action="rotate", objective=name)
        values[name] = [rollout(env, np.clip(g, -1, 1).reshape(-1))[0] for g in (in_place, carried)]
    paper, human = (values[o][1] / values[o][0] for o in ("paper", objective))
    assert human > 3 * paper and human > 4
    spec = cgda_gym.get_action("rotate")
    repetition = resample(spec.human, env.sample_times / env.sample_times[-1], env.features)
    expected = discrepancy(repetition, env.reference_samples, per_feature=True)[1]
    floors = UNIT_FLOOR * np.array([FEATURE_FLOORS[f] for f in env.features])
    np.testing.assert_allclose(env.judge.units, np.maximum(expected, floors), rtol=1e-12)


@pytest.mark.parametrize("action, features", [("wax", None), ("rotate", None), ("wax", ("area",)),
                                               ("paint", None), ("rotate", ("area", "angle"))])
def test_an_unstable_episode_terminates_worse_than_any_finite_one(action, features, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo logs its warning to MUJOCO_LOG.TXT here
    env = CGDAEnv(action=action, features=features)
    obs, r, term, trunc, info = blow_up(env)
    assert term and not trunc and info["unstable"]
    assert np.isfinite(r) and np.isfinite(obs).all() and env.observation_space.contains(obs)
    bound = sum(FEATURE_BOUNDS[f][1] - FEATURE_BOUNDS[f][0] for f in env.features)
    assert info["discrepancy"] == pytest.approx(bound)
    np.testing.assert_allclose(info["discrepancy_per_feature"], env.unstable_discrepancy)
    # ordinary episodes, extreme ones included, all score below it
    rng = np.random.default_rng(0)
    finite = [rollout(env, g)[0] for g in rng.uniform(-1, 1, (8, GenomeSpace(env).size))]
    finite += [rollout(env, np.full(GenomeSpace(env).size, v))[0] for v in (-1.0, 1.0)]
    assert max(finite) < info["discrepancy"]
    # and so does the worst trajectory the clipped features allow: constant at
    # one bound against a reference constant at the other
    low = np.array([FEATURE_BOUNDS[f][0] for f in env.features])
    high = np.array([FEATURE_BOUNDS[f][1] for f in env.features])
    n = len(env.sample_times)
    worst = cgda_gym.discrepancy(np.tile(low, (n, 1)), np.tile(high, (n, 1)))
    assert worst < info["discrepancy"]
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(env.action_space.shape))
    assert np.isfinite(play(env, [np.zeros(env.action_space.shape)])[-1][1])  # a fresh episode works


def test_unstable_dense_rewards_sum_to_minus_the_bound(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    env = CGDAEnv(reward_mode="dense")
    env.reset(seed=0)
    total = env.step(np.zeros(3))[1]
    env.data.qvel[:] = 1e12
    _, r, term, _, info = env.step(np.zeros(3))
    assert term and total + r == pytest.approx(-info["discrepancy"], abs=1e-12)


def test_pickle_and_async_vector_env():
    env = gym.make("CGDA-v0", action="rotate")
    clone = pickle.loads(pickle.dumps(env.unwrapped))
    actions = random_actions(env, seed=2)
    assert play(clone, actions)[-1][2]["discrepancy"] == play(env.unwrapped, actions)[-1][2]["discrepancy"]
    vec = gym.make_vec("CGDA-v0", num_envs=4, vectorization_mode="async")
    try:
        obs, _ = vec.reset(seed=0)
        assert obs.shape == (4, 10)
        obs, rewards, term, trunc, infos = vec.step(np.zeros((4, 3)))
        assert rewards.shape == (4,) and np.isfinite(rewards).all()
        np.testing.assert_allclose(rewards, rewards[0])  # same seed offsets? no: same start, same action
    finally:
        vec.close()


@pytest.mark.parametrize("mode, shape, dtype", [("rgb_array", (360, 480, 3), np.uint8),
                                                 ("depth_array", (360, 480), np.float32)])
def test_render_modes(mode, shape, dtype):
    env = CGDAEnv(render_mode=mode)
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == shape and frame.dtype == dtype
    if mode == "depth_array":
        assert 0.5 < np.median(frame) < 10.0  # metres
    else:
        assert frame.std() > 10  # a picture, not a blank
    env.close()


def test_record_video(tmp_path):
    from gymnasium.wrappers import RecordVideo
    env = RecordVideo(gym.make("CGDA-v0", render_mode="rgb_array", render_resolution=(160, 120)),
                      str(tmp_path / "videos"), episode_trigger=lambda e: True, disable_logger=True)
    play(env, random_actions(env))
    env.close()
    videos = list((tmp_path / "videos").glob("*.mp4"))
    assert videos and videos[0].stat().st_size > 1000


def test_the_list_render_modes_give_every_camera_frame_at_the_simulations_pace():
    env = CGDAEnv(action="move", render_mode="rgb_array_list", render_resolution=(64, 48))
    assert env.metadata["render_fps"] == pytest.approx(1.0 / env.frame_dt) == pytest.approx(10.0)
    env.reset(seed=0)
    frames = env.render()
    assert len(frames) == 1 and frames[0].shape == (48, 64, 3)
    assert env.render() == []                       # nothing new since the last call
    for action in random_actions(env):
        env.step(action)
        frames += env.render()
    # one frame per camera frame: the video lasts as long as the episode
    assert len(frames) == len(env.sample_times)
    assert len(frames) / env.metadata["render_fps"] == pytest.approx(env.sample_times[-1] + env.frame_dt)
    assert max(np.abs(frames[k].astype(int) - frames[k - 1]).max() for k in range(1, len(frames))) > 0
    env.close()
    assert CGDAEnv(render_mode="rgb_array").metadata["render_fps"] == pytest.approx(
        1.0 / (CGDAEnv().frames_per_waypoint * CGDAEnv().frame_dt))


def _object_pixels(env, camera: str) -> np.ndarray:
    """Where the tracked object is in ``camera``'s segmentation (pixel rows, cols)."""
    import mujoco
    renderer = mujoco.Renderer(env.model, height=96, width=128)
    renderer.update_scene(env.data, camera=camera)
    renderer.enable_segmentation_rendering()
    ids = renderer.render()[..., 0]
    renderer.close()
    geoms = [g for g in range(env.model.ngeom) if env.model.body(env.model.geom_bodyid[g]).name == "object"]
    return np.argwhere(np.isin(ids, geoms))


def test_the_closeup_camera_keeps_the_object_in_the_middle_of_its_view():
    env = CGDAEnv(action="move", render_mode="rgb_array", camera_name="closeup", render_resolution=(64, 48))
    env.reset(seed=0)
    start = _object_pixels(env, "closeup")
    for action in np.tile([0.6, -0.6, 0.6], (env.n_waypoints, 1)):
        env.step(action)
    end = _object_pixels(env, "closeup")
    overview = _object_pixels(env, "overview")
    for pixels in (start, end):
        assert len(pixels) > len(overview)          # closer than the overview camera
        assert np.abs(pixels.mean(axis=0) - [48, 64]).max() < 20   # near the centre of 96 x 128
    assert env.render().shape == (48, 64, 3)
    with pytest.raises(ValueError, match=r"camera_name must be one of the scene's cameras \[.*'closeup'.*\], got 'top'"):
        CGDAEnv(camera_name="top")


def test_a_users_own_generalization(tmp_path):
    path = cgda_gym.get_action("move").generalization.select(["x", "y", "z", "angle"]).save(tmp_path / "mine.npz")
    env = CGDAEnv(action=str(path))
    assert env.features == ("x", "y", "z", "angle")
    out = play(env, random_actions(env))
    assert np.isfinite(out[-1][2]["discrepancy"])


def test_evaluator_matches_rollouts_serial_and_parallel():
    rng = np.random.default_rng(0)
    genomes = rng.uniform(-0.5, 0.5, (5, 30))
    with TrajectoryEvaluator() as serial, TrajectoryEvaluator(workers=2) as parallel:
        d1 = serial(genomes)
        d2 = parallel(genomes)
        d3 = parallel(genomes)  # workers keep their environments
        assert serial.evaluations == 5 and parallel.evaluations == 10
        np.testing.assert_array_equal(d1, d2)
        np.testing.assert_array_equal(d2, d3)
        env = CGDAEnv(ground_truth=False)
        assert d1[0] == rollout(env, genomes[0])[0]
        with pytest.raises(ValueError, match=r"shape \(batch, 30\)"):
            serial(np.zeros((2, 29)))


@pytest.mark.slow
def test_installed_wheel_works_outside_the_repository(tmp_path):
    """pip install (not editable) into a folder, then make the env from elsewhere."""
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    target = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--no-build-isolation",
                    "--target", str(target), root], check=True, capture_output=True)
    run_dir = tmp_path / "elsewhere"
    run_dir.mkdir()
    code = ("import gymnasium, cgda_gym; print(cgda_gym.__file__); "
            "env = gymnasium.make('CGDA-v0'); env.reset(seed=0); print(env.step([0, 0, 0])[1])")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=run_dir,
                         env={**os.environ, "PYTHONPATH": str(target)})
    assert out.returncode == 0, out.stderr
    assert out.stdout.splitlines()[0].startswith(str(target))


def test_argument_types_are_checked():
    with pytest.raises(TypeError, match="list of feature names"):
        CGDAEnv(features="xyz")
    with pytest.raises(ValueError, match="reset_noise_scale"):
        CGDAEnv(reset_noise_scale=-0.1)
    with pytest.raises(ValueError, match="n_waypoints must be an integer >= 1"):
        CGDAEnv(n_waypoints=0)


def test_frames_follow_the_rounded_frame_rate():
    env = CGDAEnv(sample_rate=30.0, timestep=0.01)  # 3 steps a frame: 33.3 Hz
    assert env.frame_dt == pytest.approx(0.03)
    episode = env.sample_times[-1]
    assert abs(episode - env.reference.duration) <= env.n_waypoints * env.frame_dt / 2


def test_home_genome_holds_the_home_pose():
    env = CGDAEnv(ground_truth=False)
    rollout(env, GenomeSpace(env).home)
    home = env.model.key("home").qpos[env._qpos_idx]
    np.testing.assert_allclose(env.data.qpos[env._qpos_idx], home, atol=0.02)


@pytest.mark.parametrize("action", ["rotate", "paint"])
def test_an_episode_starts_at_rest(action):
    """The start is settled: an episode that holds the start pose sees the
    object stay where its first frame saw it (the home keyframe is not at
    rest, and the held object sagged 4.6 mm in its first 0.2 s before), and
    the settled start copied into later resets steps exactly as one settled
    anew (and as in a fresh environment)."""
    import mujoco

    from cgda_gym.world.scene import Scene

    env = CGDAEnv(action=action, features=("x", "y", "z"))
    home = GenomeSpace(env).home
    first = rollout(env, home)[1]["trajectory"].values
    assert np.abs(first - first[0]).max() < 1e-4            # a tenth of a millimetre
    again = rollout(env, home)[1]["trajectory"].values
    fresh = rollout(CGDAEnv(action=action, features=("x", "y", "z")), home)[1]["trajectory"].values
    np.testing.assert_array_equal(first, again)
    np.testing.assert_array_equal(first, fresh)
    if action == "rotate":   # unsettled, the keyframe's object drops by millimetres
        scene = Scene()
        scene.start(env.action_spec.start)
        mujoco.mj_forward(scene.model, scene.data)
        body = scene.model.body("object").id
        before = scene.data.xpos[body].copy()
        scene.settle()
        assert 0.003 < np.linalg.norm(scene.data.xpos[body] - before) < 0.01
        assert scene.data.time == 0.0


def test_under_the_goal_only_objective_holding_still_is_a_wax():
    """WAX's goal is its own start: holding the arm still meets the initial
    and final states better than the person's repetition does, while its
    paper's D is several times the person's; continuous tracking is what
    tells it is no WAX."""
    env = CGDAEnv(action="wax", objective="goal-only")
    value, info = rollout(env, GenomeSpace(env).home)
    score = env.judge.score(info["trajectory"])
    assert value < env.judge.human_objective() and score.ratios["D"] > 4
