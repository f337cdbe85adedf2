"""Actions as specs: the built-in four, a user's own action registered in a
process, written as a file and run in a fresh process, and installed plugins."""

import json
import os
import subprocess
import sys
from dataclasses import FrozenInstanceError

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym
import numpy as np
import pytest

import cgda_gym
from cgda_gym import ActionSpec, StartState, get_action, register_action
from cgda_gym.app.cli import main
from cgda_gym.task.actions import BUILTIN
from cgda_gym.task.env import CGDAEnv
from cgda_gym.task.evaluation import GenomeSpace

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.fixture(scope="module")
def tilt(tmp_path_factory):
    """A user's action: ROTATE's reference in x, y, z and angle, saved as a
    file, driving four joints of its own."""
    folder = tmp_path_factory.mktemp("tilt")
    gen = get_action("rotate").generalization.select(["x", "y", "z", "angle"])
    gen.save(folder / "tilt-reference.npz")
    spec = ActionSpec(name="tilt", reference=str(folder / "tilt-reference.npz"),
                      features=("x", "y", "z", "angle"),
                      joints=("shoulder_pitch", "shoulder_roll", "elbow_pitch", "wrist_yaw"),
                      description="ROTATE's reference, four joints")
    return spec, folder


def test_the_builtin_actions_are_four_specs():
    assert [s.name for s in BUILTIN] == ["move", "rotate", "wax", "paint"]
    assert cgda_gym.action_names()[:4] == ["move", "rotate", "wax", "paint"]
    for spec in BUILTIN:
        assert get_action(spec.name) is spec
        assert get_action(gym.spec(spec.gym_id).kwargs["action"]) is spec   # registered by name
        assert spec.human is not None and spec.demonstrator is not None
        assert set(spec.features) <= set(spec.generalization.names)
    with pytest.raises(FrozenInstanceError):
        BUILTIN[0].name = "other"


def test_no_other_module_names_an_action():
    """What an action is lives in task/actions.py only: no `if action ==`
    branch, no table keyed by action names anywhere else in the package (the
    real recordings' loader names the recorded actions, iron and paint, which
    are folders of that data set)."""
    import re
    package = os.path.join(ROOT, "cgda_gym")
    offenders = []
    for folder, _, files in os.walk(package):
        for name in files:
            path = os.path.join(folder, name)
            if not name.endswith(".py") or path.endswith((os.path.join("task", "actions.py"),
                                                          os.path.join("core", "datasets.py"))):
                continue
            text = open(path, encoding="utf-8").read()
            for needle in (r'== "(move|rotate|wax|paint)"', r'"(move|rotate|wax|paint)":',
                           r"self\.paint\b", "ACTION_DEFAULTS", "TRACKED_BODY", "PARKED_OBJECT"):
                if re.search(needle, text):
                    offenders.append((os.path.relpath(path, ROOT), needle))
    assert offenders == []


def test_a_users_action_through_gymnasium_execute_and_recognition(tilt, tmp_path):
    spec, _ = tilt
    register_action(spec)
    register_action(spec)  # the same spec again: a no-op
    with pytest.raises(ValueError, match="registered already"):
        register_action(spec.with_options(description="another"))

    env = gym.make("CGDA-v0", action="tilt")
    assert env.unwrapped.features == spec.features and env.unwrapped.joints == spec.joints
    assert env.action_space.shape == (4,)
    env.reset(seed=0)
    _, reward, *_ = env.step(np.zeros(4))
    assert np.isfinite(reward)
    assert gym.make("CGDA-Tilt-v0").unwrapped.action_spec == spec

    from cgda_gym.app.run import execute
    result = execute(action="tilt", agent="random", max_evals=40, out=tmp_path / "run", progress=False,
                     workers=2)  # worker processes receive the spec itself, not its name
    assert result["action"] == "tilt" and result["evaluations"] == 40
    # no held-out repetition: the yardstick is the demonstrations' spread
    assert result["reference_discrepancy"] == pytest.approx(spec.generalization.select(
        list(spec.features)).yardstick())

    query = get_action("rotate").human.select(list(spec.features))
    label, scores = cgda_gym.recognize(query, cgda_gym.action_references(["wax", "tilt"],
                                                                         features=spec.features))
    assert label == "tilt" and scores["tilt"] < scores["wax"]


def test_a_spec_file_runs_in_a_fresh_process(tilt, tmp_path):
    spec, folder = tilt
    human = get_action("rotate").human.select(list(spec.features))
    path = spec.with_options(held_out=human, start=StartState(grasped=True)).save(folder / "tilt.toml")
    loaded = ActionSpec.load(path)
    assert loaded.name == "tilt" and loaded.joints == spec.joints and loaded.features == spec.features
    np.testing.assert_array_equal(loaded.generalization.points, spec.generalization.points)
    np.testing.assert_array_equal(loaded.human.values, human.values)
    assert ActionSpec.load(spec.save(folder / "tilt.json")).generalization.n_features == 4

    out = tmp_path / "fresh"
    proc = subprocess.run([sys.executable, "-m", "cgda_gym", "execute", "--action", str(path),
                           "--agent", "cmaes", "--max-evals", "30", "--out", str(out)],
                          capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    result = json.loads((out / "result.json").read_text())
    assert result["action"] == "tilt" and result["joints"] == list(spec.joints)
    assert result["reference_discrepancy"] > 0 and result["ratio_to_reference"] > 0

    proc = subprocess.run([sys.executable, "-m", "cgda_gym", "recognize", "--reference", "wax",
                           "--reference", str(path), "--features", "x,y,z,angle",
                           str(folder / "tilt-held-out.npz")],
                          capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "tilt-held-out" in proc.stdout and ": tilt" in proc.stdout


def test_a_bare_generalization_is_an_anonymous_spec_with_its_own_yardstick(tmp_path):
    gen = get_action("move").generalization.select(["x", "y", "z", "angle"])
    spec = get_action(str(gen.save(tmp_path / "mine.npz")))
    assert spec.name == "mine" and spec.features == ("x", "y", "z", "angle")
    assert spec.joints == ("shoulder_pitch", "shoulder_roll", "elbow_pitch", "wrist_yaw")  # angle: + wrist
    assert spec.human is None
    # no held-out repetition: the spread of the demonstrations it was generalized from
    tau = np.linspace(0, 1, 61)
    judge = spec.judge(tau)
    assert judge.yardstick.source == "demonstrations' spread"
    assert judge.yardstick.discrepancy == pytest.approx(gen.yardstick()) and gen.yardstick() > 0


@pytest.mark.parametrize("text, message", [
    ('format_version = 1\nname = "a"\nfeatures = ["x"]\n', "'reference' is missing"),
    ('format_version = 2\nname = "a"\nreference = "r.npz"\nfeatures = ["x"]\n', "format_version 2"),
    ('format_version = 1\nname = "a"\nreference = "r.npz"\nfeatures = ["colour"]\n', "colour"),
    ('format_version = 1\nname = "a b"\nreference = "r.npz"\nfeatures = ["x"]\n', "name must be"),
    ('format_version = 1\nname = "a"\nreference = "r.npz"\nfeatures = ["x"]\nspeed = 3\n', "unknown fields"),
    ('format_version = 1\nname = "a"\nreference = "r.npz"\nfeatures = "x"\n', "not the string"),
    ('name = "a" = 3', "not valid TOML"),
])
def test_bad_spec_files_say_what_is_wrong(tmp_path, text, message):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ValueError, match=message) as err:
        ActionSpec.load(path)
    assert str(path) in str(err.value)


def test_an_installed_plugin_offers_an_action(tmp_path, monkeypatch):
    """A distribution with an entry point in `cgda_gym.actions`, found by name
    in a fresh process."""
    site = tmp_path / "site"
    pkg = site / "tilt_plugin"
    pkg.mkdir(parents=True)
    gen = get_action("rotate").generalization.select(["x", "y", "z", "angle"])
    gen.save(pkg / "ref.npz")
    (pkg / "__init__.py").write_text(
        "from pathlib import Path\nfrom cgda_gym import ActionSpec\n"
        "SPIN = ActionSpec(name='spin', reference=str(Path(__file__).parent / 'ref.npz'), "
        "features=('x', 'y', 'z', 'angle'))\n")
    dist = site / "tilt_plugin-1.0.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: tilt-plugin\nVersion: 1.0\n")
    (dist / "entry_points.txt").write_text("[cgda_gym.actions]\nspin = tilt_plugin:SPIN\n")
    code = ("import gymnasium, cgda_gym; print('spin' in cgda_gym.action_names()); "
            "env = gymnasium.make('CGDA-v0', action='spin'); print(env.unwrapped.features); "
            "print('CGDA-Spin-v0' in gymnasium.registry)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path,
                         env={**os.environ, "PYTHONPATH": str(site)})
    assert out.returncode == 0, out.stderr
    assert out.stdout.split("\n")[:3] == ["True", "('x', 'y', 'z', 'angle')", "True"]


def test_a_start_pose_of_the_arm_round_trips_and_starts_the_episode(tmp_path):
    paint = get_action("paint")
    pose = {"wrist_pitch": -1.0, "shoulder_yaw": 0.5}
    spec = paint.with_options(name="aimed", start=StartState(grasped=False, fixed=True, arm=pose))
    assert spec.start.arm == (("shoulder_yaw", 0.5), ("wrist_pitch", -1.0))
    for suffix in (".toml", ".json"):
        assert ActionSpec.load(spec.save(tmp_path / f"aimed{suffix}")).start == spec.start

    env = CGDAEnv(action=spec, joints=("shoulder_yaw", "elbow_pitch"))
    env.reset(seed=0)
    for joint, angle in pose.items():
        qpos = env.data.qpos[env.model.jnt_qposadr[env.model.joint(joint).id]]
        assert qpos == pytest.approx(angle) and env.data.ctrl[env.model.actuator(joint).id] == angle
    space = GenomeSpace(env)  # the first guess holds the start pose, not home's
    low, high = env.scene.ctrl_ranges(env.joints)
    np.testing.assert_allclose(low + (space.home[:2] + 1) / 2 * (high - low),
                               [0.5, env.scene.home_ctrl(["elbow_pitch"])[0]])
    env.close()


@pytest.mark.parametrize("arm, message", [
    ({"wrist_pitch": float("nan")}, "finite"), ({"wrist_pitch": "up"}, "angles in radians")])
def test_a_bad_start_pose_says_what_is_wrong(arm, message):
    with pytest.raises(ValueError, match=message):
        StartState(grasped=False, arm=arm)
    with pytest.raises(ValueError, match="released object"):
        StartState(arm={"wrist_pitch": 0.1})


def test_a_start_pose_outside_the_joints_ranges_is_refused():
    spec = get_action("paint").with_options(
        name="bent", start=StartState(grasped=False, arm={"elbow_pitch": 3.0, "elbow_yaw": 0.0}))
    with pytest.raises(ValueError, match="arm's joints"):
        CGDAEnv(action=spec)
    spec = spec.with_options(start=StartState(grasped=False, arm={"elbow_pitch": 3.0}))
    with pytest.raises(ValueError, match=r"elbow_pitch = 3 \(range 0 to 2.4\)"):
        CGDAEnv(action=spec)
