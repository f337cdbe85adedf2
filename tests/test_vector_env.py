"""The native vector environment (cgda_gym/task/vector_env.py) and the SB3 adapter
(cgda_gym/task/sb3.py): registered through vector_entry_point, step for step the same as
Gymnasium's SyncVectorEnv of the single environment in every autoreset mode, on threads."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import cgda_gym  # noqa: F401  (registers the ids)
from cgda_gym.core.trajectory import FeatureTrajectory
from cgda_gym.task.vector_env import CGDAVectorEnv

N_ENVS = 3
STEPS = 23  # two whole 10-step episodes per world and then some: autoresets included


def same(a, b, where="") -> None:
    """Deep equality of step results: arrays bit for bit, dicts key by key,
    trajectories by their times, values and names."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and sorted(a) == sorted(b), f"{where}: keys {sorted(a)} vs {sorted(b)}"
        for key in a:
            same(a[key], b[key], f"{where}.{key}")
    elif isinstance(a, (tuple, list)):
        assert type(a) is type(b) and len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b)):
            same(x, y, f"{where}[{i}]")
    elif isinstance(a, FeatureTrajectory):
        assert isinstance(b, FeatureTrajectory), where
        np.testing.assert_array_equal(a.times, b.times, err_msg=where)
        np.testing.assert_array_equal(a.values, b.values, err_msg=where)
        assert a.names == b.names, where
    elif isinstance(a, np.ndarray) and a.dtype == object:
        assert isinstance(b, np.ndarray) and a.shape == b.shape, where
        for i, (x, y) in enumerate(zip(a, b)):
            same(x, y, f"{where}[{i}]")
    elif isinstance(a, np.ndarray):
        assert isinstance(b, np.ndarray) and a.dtype == b.dtype, f"{where}: {a.dtype} vs {getattr(b, 'dtype', b)}"
        np.testing.assert_array_equal(a, b, err_msg=where)
    else:
        assert a == b or (a is None and b is None), f"{where}: {a!r} vs {b!r}"


def play_both(native, reference, steps, seed):
    """Reset both with one seed, then step both with the same random actions,
    comparing every result."""
    same(native.reset(seed=seed), reference.reset(seed=seed), "reset")
    rng = np.random.default_rng(seed)
    ends = 0
    for t in range(steps):
        actions = rng.uniform(-1, 1, native.action_space.shape).astype(np.float32)
        a, b = native.step(actions), reference.step(actions)
        for name, x, y in zip(("obs", "reward", "terminated", "truncated", "info"), a, b):
            same(x, y, f"step {t} {name}")
        ends += int(a[2].sum())
    return ends


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_matches_sync_vector_env_step_by_step(mode):
    """make_vec's vector_entry_point gives a CGDAVectorEnv whose observations, rewards,
    terminations, truncations and infos (final_obs and final_info with same-step autoreset)
    are those of SyncVectorEnv over CGDA-v0, for the same seeds and actions, with the worlds
    stepped on two threads."""
    native = gym.make_vec("CGDA-v0", num_envs=N_ENVS, vectorization_mode="vector_entry_point",
                          autoreset_mode=mode, threads=2)
    reference = gym.make_vec("CGDA-v0", num_envs=N_ENVS, vectorization_mode="sync",
                             vector_kwargs={"autoreset_mode": mode})
    assert isinstance(native.unwrapped, CGDAVectorEnv) and native.unwrapped.threads == 2
    assert native.metadata["autoreset_mode"] == mode
    assert native.single_observation_space == reference.single_observation_space
    assert native.action_space == reference.action_space
    ends = play_both(native, reference, STEPS, seed=5)
    assert ends == 2 * N_ENVS  # every world finished two episodes and autoreset
    native.close()
    reference.close()


def test_per_action_ids_and_options_reach_the_worlds():
    """The per-action ids register the vector entry point too; keyword arguments are the
    single environment's, and a world matches a single CGDA-v0 made with them."""
    vec = gym.make_vec("CGDA-Rotate-v0", num_envs=2, reward_mode="sparse", threads=1)
    assert isinstance(vec.unwrapped, CGDAVectorEnv)
    assert vec.unwrapped.envs[0].action_name == "rotate" and vec.unwrapped.envs[0].reward_mode == "sparse"
    single = gym.make_vec("CGDA-Rotate-v0", num_envs=2, vectorization_mode="sync", reward_mode="sparse")
    play_both(vec, single, 11, seed=1)


def test_autoreset_disabled_and_reset_mask():
    """With autoreset disabled a finished world must be reset by reset_mask; stepping it
    before is refused with a message; the other worlds are left as they were."""
    vec = CGDAVectorEnv(2, autoreset_mode="Disabled")
    vec.reset(seed=0)
    actions = np.zeros(vec.action_space.shape, dtype=np.float32)
    for _ in range(10):
        obs, _, terminated, _, _ = vec.step(actions)
    assert terminated.all()
    with pytest.raises(RuntimeError, match="reset_mask"):
        vec.step(actions)
    obs2, info = vec.reset(options={"reset_mask": np.array([True, False])})
    assert info["_discrepancy"].tolist() == [True, False]
    np.testing.assert_array_equal(obs2[1], obs[1])
    assert obs2[0, -1] == 0.0  # phase back at the start
    with pytest.raises(ValueError, match="reset_mask"):
        vec.reset(options={"reset_mask": np.array([False, False])})
    vec.close()


def test_bad_arguments_say_what_is_wrong():
    with pytest.raises(ValueError, match="autoreset_mode must be one of"):
        CGDAVectorEnv(1, autoreset_mode="sometimes")
    with pytest.raises(ValueError, match="num_envs must be an integer"):
        CGDAVectorEnv(0)
    vec = CGDAVectorEnv(2, threads=2)
    vec.reset(seed=0)
    with pytest.raises(ValueError, match=r"actions must have shape \(2, 3\)"):
        vec.step(np.zeros(3))
    bad = np.zeros((2, 3))
    bad[1, 0] = np.nan
    with pytest.raises(ValueError, match="non-finite"):  # raised in a worker thread, re-raised here
        vec.step(bad)
    with pytest.raises(ValueError, match="2 seeds"):
        vec.reset(seed=[1, 2, 3])
    vec.close()


# ----------------------------------------------------------------------------- SB3
def test_sb3_adapter_terminal_observations_and_ppo_trains():
    """SB3VecEnv returns the new episode's first observation for a finished world, the last
    one in terminal_observation (the single environment's final observation), infos per
    world; PPO and SAC train on it."""
    torch = pytest.importorskip("torch")
    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.vec_env import VecMonitor

    from cgda_gym.task.sb3 import SB3VecEnv, make_sb3_vec_env

    venv = make_sb3_vec_env(num_envs=2, threads=2)
    venv.seed(3)
    obs = venv.reset()
    single = gym.make("CGDA-v0")
    single_obs, _ = single.reset(seed=3)
    np.testing.assert_array_equal(obs[0], single_obs)
    actions = np.full((2, 3), 0.25, dtype=np.float32)
    for t in range(10):
        obs, rewards, dones, infos = venv.step(actions)
        single_obs, single_reward, *_ = single.step(actions[0])
        assert rewards[0] == np.float32(single_reward)
    assert dones.all() and not infos[0]["TimeLimit.truncated"]
    np.testing.assert_array_equal(infos[0]["terminal_observation"], single_obs)
    assert obs[0, -1] == 0.0 and "discrepancy" in infos[0] and "reward_terms" in infos[0]
    venv.close()

    with pytest.raises(ValueError, match="SAME_STEP"):
        SB3VecEnv(CGDAVectorEnv(1))

    torch.set_num_threads(1)
    venv = VecMonitor(make_sb3_vec_env(num_envs=4, threads=2))
    model = PPO("MlpPolicy", venv, n_steps=50, batch_size=50, n_epochs=1, seed=0, device="cpu")
    model.learn(200)
    assert model.num_timesteps == 200 and len(model.ep_info_buffer) == 20
    assert all(e["l"] == 10 and e["r"] < 0 for e in model.ep_info_buffer)
    sac = SAC("MlpPolicy", make_sb3_vec_env(num_envs=2), learning_starts=20, batch_size=16,
              seed=0, device="cpu")
    sac.learn(40)
    assert sac.num_timesteps == 40
    venv.close()


def test_thread_vec_env_trains_as_dummy_vec_env():
    """ThreadVecEnv steps its worlds on threads and is DummyVecEnv bit for bit: the same
    observations, rewards, dones and infos (terminal observations included), and PPO
    trained on either ends with the same parameters."""
    torch = pytest.importorskip("torch")
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv

    from cgda_gym.task.sb3 import ThreadVecEnv

    venvs = [make_vec_env("CGDA-v0", n_envs=3, seed=5, vec_env_cls=cls, vec_env_kwargs=kwargs,
                          env_kwargs={"action": "rotate", "render_mode": "rgb_array"})
             for cls, kwargs in ((DummyVecEnv, None), (ThreadVecEnv, {"threads": 2}))]
    assert venvs[1].threads == 2
    assert venvs[1].env_method("get_wrapper_attr", "n_waypoints", indices=[0, 2]) == [10, 10]
    actions = np.random.default_rng(0).uniform(-1, 1, (23, 3, 3)).astype(np.float32)
    same(venvs[0].reset(), venvs[1].reset(), "reset")
    for t, a in enumerate(actions):
        results = [venv.step(a) for venv in venvs]
        for _, _, _, infos in results:   # Monitor's wall-clock time is the only difference
            for info in infos:
                info.get("episode", {}).pop("t", None)
        same(*results, f"step {t}")
    # rendered on the worlds' threads (the OpenGL context made there), closed there too
    same(*[venv.get_images() for venv in venvs], "get_images")
    for venv in venvs:
        venv.close()
    assert not venvs[1]._executors
    torch.set_num_threads(1)
    params = []
    for cls in (DummyVecEnv, ThreadVecEnv):
        model = PPO("MlpPolicy", make_vec_env("CGDA-v0", n_envs=2, seed=0, vec_env_cls=cls),
                    n_steps=50, batch_size=50, n_epochs=2, seed=0, device="cpu")
        model.learn(200)
        params.append(torch.nn.utils.parameters_to_vector(model.policy.parameters()).detach().numpy())
        model.get_env().close()
    np.testing.assert_array_equal(params[0], params[1])


# ----------------------------------------------------------------------------- running D
@pytest.mark.parametrize("action", ["move", "rotate", "wax", "paint"])
def test_each_steps_discrepancy_is_the_full_recomputation(action):
    """CGDA-v0 extends the DTW matrices by each step's frames instead of recomputing the
    growing prefixes: after every step D and its per-feature parts are bit for bit
    discrepancy() of the frames so far against the reference's first as many samples (and
    the plain full-matrix DTW agrees); the dense rewards sum to -D."""
    from reference_dtw import discrepancy as reference_discrepancy

    from cgda_gym import discrepancy

    env = gym.make("CGDA-v0", action=action).unwrapped
    env.reset(seed=2)
    rng = np.random.default_rng(2)
    total = 0.0
    for t in range(env.n_waypoints):
        _, reward, terminated, _, info = env.step(rng.uniform(-1, 1, env.action_space.shape))
        total += reward
        frames = env._frames
        d, per_feature = discrepancy(env._observed[:frames], env.reference_samples[:frames],
                                     per_feature=True)
        assert info["discrepancy"] == d and not info["unstable"]
        np.testing.assert_array_equal(info["discrepancy_per_feature"], per_feature)
    assert d == pytest.approx(reference_discrepancy(env._observed[:frames],
                                                    env.reference_samples[:frames]), rel=1e-12)
    assert terminated and total == pytest.approx(-d, abs=1e-12)
