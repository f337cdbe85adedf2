"""Robot files (cgda_gym.world.robot) and their composition into the world
(cgda_gym.world.compose): the default robot is the 0.11 model bit for bit, a
user's arm (Gymnasium's Pusher, examples/robots/pusher.toml) is composed,
checked and executed, and each kind of mistake in a robot file gets its own
clear error."""

import json
import re
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import cgda_gym  # noqa: F401
from cgda_gym.world.robot import RobotError, get_robot, load_robot
from cgda_gym.world.scene import Scene, load_model

ROOT = Path(__file__).resolve().parents[1]
PUSHER = ROOT / "examples" / "robots" / "pusher.toml"
PUSHER_XML = Path(gym.__file__).parent / "envs" / "mujoco" / "assets" / "pusher_v5.xml"


def model_arrays(model: mujoco.MjModel) -> dict:
    """Every numerical array of a model, by name (what compiling produced)."""
    out = {}
    for name in dir(model):
        if name.startswith("_"):
            continue
        value = getattr(model, name)
        if isinstance(value, np.ndarray):
            out[name] = value
    return out


def episode(env, seed=0):
    """Observations and rewards of one episode of fixed actions."""
    rng = np.random.default_rng(seed)
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for _ in range(env.unwrapped.n_waypoints):
        obs, reward, *_ = env.step(rng.uniform(-1, 1, env.action_space.shape))
        out += [obs, np.array([reward])]
    return np.concatenate(out)


# ------------------------------------------------------------------ the default robot
def test_default_robot_is_the_scene_file_bit_for_bit():
    """teo (the default, a robot file of its own) compiles to exactly the
    model 0.11 loaded from assets/scene.xml; so every earlier result stands."""
    old = mujoco.MjModel.from_xml_path(str(ROOT / "assets" / "scene.xml"))
    for robot in (None, "teo", ROOT / "assets" / "robots" / "teo.toml"):
        new = load_model(robot=robot)
        a, b = model_arrays(old), model_arrays(new)
        assert a.keys() == b.keys()
        for name in a:
            assert a[name].tobytes() == b[name].tobytes(), name


def test_default_robot_episodes_bit_for_bit():
    envs = [gym.make("CGDA-v0", action="move", robot=r) for r in (None, "teo")]
    first, second = (episode(e) for e in envs)
    assert first.tobytes() == second.tobytes()
    assert envs[0].unwrapped.joints == envs[1].unwrapped.joints == ("shoulder_pitch", "shoulder_roll", "elbow_pitch")


def test_other_arm_is_a_robot_and_a_variant():
    by_robot = gym.make("CGDA-v0", action="wax", robot="other-arm")
    by_variant = gym.make("CGDA-v0", action="wax", variant="other-arm")
    assert episode(by_robot).tobytes() == episode(by_variant).tobytes()
    with pytest.raises(ValueError, match="the variant 'other-arm' is the robot 'other-arm'"):
        gym.make("CGDA-v0", action="wax", variant="other-arm", robot="teo")


# ------------------------------------------------------------------ a user's arm: Pusher's
@pytest.fixture(scope="module")
def pusher_scene():
    return Scene(robot=PUSHER)


def test_pusher_composed_and_checked(pusher_scene):
    scene = pusher_scene
    robot = scene.robot
    assert robot.composed and robot.name == "pusher" and len(robot.joints) == 7
    assert scene.arm_joints == robot.joints   # one position actuator per arm joint, named like it
    model, data = scene.model, scene.data
    for joint in robot.joints:
        actuator = model.actuator(joint)
        assert actuator.biastype[0] == mujoco.mjtBias.mjBIAS_AFFINE
        np.testing.assert_allclose(actuator.ctrlrange, model.joint(joint).range, rtol=0, atol=1e-12)
    # the object starts where the demonstrations' scene starts it, in the hand's grasp
    teo = Scene()
    teo.reset()
    scene.reset()
    np.testing.assert_allclose(data.xpos[model.body("object").id],
                               teo.data.xpos[teo.model.body("object").id], atol=1e-3)
    mujoco.mj_forward(model, data)
    grasp = model.equality("grasp").id
    assert model.eq_obj1id[grasp] == model.body("hand").id
    assert model.body(model.body_parentid[model.body("hand").id]).name == "pusher/r_wrist_roll_link"
    assert model.opt.timestep == teo.model.opt.timestep and model.opt.integrator == teo.model.opt.integrator


def test_pusher_episode_and_replay():
    from cgda_gym.task.imitation import imitate

    env = gym.make("CGDA-v0", action="move", robot=str(PUSHER), objective="human-level+excess")
    assert env.unwrapped.joints == get_robot(PUSHER).joints and env.action_space.shape == (7,)
    replayed = imitate(env)
    assert replayed.position_errors.max() < 1e-3          # MOVE's line is within its reach
    env.reset(seed=0)
    for action in replayed.genome.reshape(env.unwrapped.n_waypoints, -1):
        *_, info = env.step(action)
    # the replayed MOVE carries the object as the demonstrations did: D below the person's
    score = env.unwrapped.judge.score(env.unwrapped.frames_seen[1])
    assert score.ratios["D"] < 1.0


def test_robot_in_a_spec_file(tmp_path):
    from cgda_gym.task.registry import get_action
    from cgda_gym.task.spec import ActionSpec

    robot_file = tmp_path / "pusher.toml"
    robot_file.write_text(PUSHER.read_text().replace('package = "gymnasium"\n', "").replace(
        'file = "envs/mujoco/assets/pusher_v5.xml"', f'file = "{PUSHER_XML.name}"'))
    (tmp_path / PUSHER_XML.name).write_bytes(PUSHER_XML.read_bytes())
    spec = get_action("move").with_options(name="push", robot=str(robot_file), demonstrator=None)
    saved = spec.save(tmp_path / "push.toml")
    assert "robot = \"pusher.toml\"" in saved.read_text()
    loaded = ActionSpec.load(saved)
    env = gym.make("CGDA-v0", action=loaded)
    assert env.unwrapped.robot == "pusher" and len(env.unwrapped.joints) == 7
    # saved elsewhere, the spec carries a copy of the robot file that names its model absolutely
    elsewhere = spec.save(tmp_path / "elsewhere" / "push.toml")
    assert "robot = \"pusher-robot.toml\"" in elsewhere.read_text()
    copy = get_robot(tmp_path / "elsewhere" / "pusher-robot.toml")
    assert copy.fingerprint == get_robot(robot_file).fingerprint and copy.joints == get_robot(robot_file).joints
    assert episode(gym.make("CGDA-v0", action=ActionSpec.load(elsewhere))).tobytes() == episode(env).tobytes()


def test_variants_on_a_robot_file():
    blocked = gym.make("CGDA-v0", action="wax", robot=str(PUSHER), variant="blocked")
    assert "obstacle_block" in [blocked.unwrapped.model.body(i).name for i in range(blocked.unwrapped.model.nbody)]
    assert blocked.unwrapped.joints == get_robot(PUSHER).joints
    with pytest.raises(ValueError, match="shifts the start of TEO's joints"):
        gym.make("CGDA-v0", action="wax", robot=str(PUSHER), variant="shifted-start")
    with pytest.raises(ValueError, match="PAINT.*cannot run there"):
        gym.make("CGDA-v0", action="paint", robot=str(PUSHER))


# ------------------------------------------------------------------ each mistake, its error
def robot_file(tmp_path, text=None, xml=None, **replace):
    """The pusher robot file, with ``replace`` (old line -> new line) and an
    MJCF of its own (``xml``: the pusher's model, changed) beside it."""
    text = PUSHER.read_text() if text is None else text
    if xml is not None:
        (tmp_path / "arm.xml").write_text(xml)
        text = text.replace('package = "gymnasium"\n', "").replace(
            'file = "envs/mujoco/assets/pusher_v5.xml"', 'file = "arm.xml"')
    for old, new in replace.items():
        assert old in text, old
        text = text.replace(old, new)
    path = tmp_path / "robot.toml"
    path.write_text(text)
    return path


def compose_error(path) -> str:
    with pytest.raises(RobotError) as err:
        Scene(robot=path)
    message = str(err.value)
    assert str(path) in message
    return message


@pytest.mark.parametrize("old, new, expected", [
    ('arm = "r_shoulder_pan_link"', 'arm = "r_shoulder_link"', "is no body of pusher_v5.xml"),
    ('body = "r_wrist_roll_link"', 'body = "table"', "is not in the arm"),
])
def test_names_the_model_lacks(tmp_path, old, new, expected):
    assert expected in compose_error(robot_file(tmp_path, **{old: new}))


def test_missing_joint(tmp_path):
    path = robot_file(tmp_path, **{'"r_wrist_roll_joint"]': '"r_wrist_twist_joint"]'})
    message = compose_error(path)
    assert "['r_wrist_twist_joint']" in message and "does not have" in message and "r_wrist_roll_joint" in message


def test_arm_that_cannot_reach(tmp_path):
    message = compose_error(robot_file(tmp_path, **{"position = [-0.4, -0.3, 1.2]": "position = [-1.4, -0.3, 1.2]"}))
    assert "cannot reach the object's start" in message and "cm" in message and "[model] position" in message


def test_camera_that_cannot_see(tmp_path):
    # a shield on the hand's body, between the object and the Kinect (which looks from +x)
    xml = PUSHER_XML.read_text().replace(
        '<body name="tips_arm" pos="0 0 0">',
        '<geom name="shield" type="box" size="0.01 0.3 0.3" pos="0.4 0 0" contype="0" conaffinity="0"/>'
        '<body name="tips_arm" pos="0 0 0">')
    message = compose_error(robot_file(tmp_path, xml=xml))
    assert "the camera sees" in message and "between the camera and the object" in message


def test_starting_collision(tmp_path):
    # a post on the base that stands in the table
    xml = PUSHER_XML.read_text().replace(
        '<geom name="e1" ', '<geom name="post" type="box" size="0.05 0.05 0.3" pos="0.75 0 -0.4" '
        'contype="1" conaffinity="1"/><geom name="e1" ')
    message = compose_error(robot_file(tmp_path, xml=xml))
    assert "collide" in message and "post" in message and "table_top" in message


def test_joint_without_actuator(tmp_path):
    # the model's own actuators: the pusher's are torque motors, and one is missing
    xml = PUSHER_XML.read_text().replace(
        '<motor joint="r_wrist_roll_joint" ctrlrange="-2.0 2.0" ctrllimited="true"/>', "")
    text = PUSHER.read_text().replace('make = "position"\nkp = 300\nkv = 30\n', 'make = "model"\n')
    message = compose_error(robot_file(tmp_path, text=text, xml=xml))
    assert "'r_wrist_roll_joint' has no actuator" in message and 'make = "position"' in message
    message = compose_error(robot_file(tmp_path, text=text, xml=PUSHER_XML.read_text()))
    assert "does not hold a position" in message


@pytest.mark.parametrize("old, new, expected", [
    ("format_version = 1", "format_version = 2", "format_version 2"),
    ('package = "gymnasium"', 'package = "no_such_package_here"', "is not installed"),
    ('file = "envs/mujoco/assets/pusher_v5.xml"', 'file = "../../../etc/hosts.xml"', "reaches outside"),
    ('file = "envs/mujoco/assets/pusher_v5.xml"', 'file = "envs/mujoco/assets/pusher_v5.mjb"', "not an MJCF file"),
    ("home = [0.0, 0.0, 0.0, -0.3, 0.0, 0.0, 0.0]", "home = [0.0]", "one finite angle (radians) per joint"),
    ("kp = 300", "kp = -1", "positive number"),
    ("kp = 300", "kp = nan", "positive number"),
    ('make = "position"', 'make = "torque"', 'make must be "position"'),
    ("[hand]", "[hands]", "unknown tables"),
    ('name = "pusher"', 'name = "pu/sher"', "name must be"),
])
def test_robot_file_fields(tmp_path, old, new, expected):
    with pytest.raises(RobotError, match=expected.replace("(", r"\(").replace(")", r"\)").replace("[", r"\[")):
        load_robot(robot_file(tmp_path, **{old: new}))


def test_unknown_robot_names_the_known_ones(tmp_path):
    with pytest.raises(RobotError, match="teo, other-arm"):
        get_robot("franka")
    with pytest.raises(RobotError, match="no such robot file"):
        get_robot(tmp_path / "missing.toml")
    with pytest.raises(RobotError, match="not a regular file|is a folder"):
        get_robot(tmp_path / "x.toml" if (tmp_path / "x.toml").mkdir() is None else None)


# ------------------------------------------------------------------ the command line
def test_cli_robots_lists_and_checks(tmp_path):
    cgda = [sys.executable, "-m", "cgda_gym"]
    listed = subprocess.run(cgda + ["robots"], capture_output=True, text=True, check=True).stdout
    assert listed.split()[0] == "teo" and "other-arm" in listed
    checked = subprocess.run(cgda + ["robots", str(PUSHER)], capture_output=True, text=True, check=True)
    assert "robot 'pusher', checked" in checked.stdout and "drives 7 joints" in checked.stdout
    bad = robot_file(tmp_path, **{"position = [-0.4, -0.3, 1.2]": "position = [-1.4, -0.3, 1.2]"})
    failed = subprocess.run(cgda + ["robots", str(bad)], capture_output=True, text=True)
    assert failed.returncode != 0 and "cannot reach" in failed.stderr and "Traceback" not in failed.stderr


def test_bench_robot_axis(tmp_path):
    from cgda_gym.app.bench import plan
    from cgda_gym.app.bench.config import BenchConfig, BenchError

    bench = BenchConfig(actions={"move": {"action": "move", "env": {}}},
                        agents={"cmaes": {"agent": "cmaes", "options": {}, "episodes": None, "steps": None}},
                        seeds=(0,), budget=10, robots=("teo", str(PUSHER)))
    jobs = plan(bench, tmp_path)
    assert [j.action for j in jobs] == ["move-teo", "move-pusher"]
    assert jobs[0].config.env["robot"] == "teo" and jobs[1].config.env["robot"] == str(PUSHER.resolve())
    with pytest.raises(BenchError, match="robot axis"):
        BenchConfig(actions={"move": {"action": "move", "env": {"robot": "teo"}}}, agents=bench.agents,
                    robots=("teo",))


@pytest.mark.slow
@pytest.mark.parametrize("agent", ["cmaes", "ga"])
def test_pusher_executes_wax_at_human_level(tmp_path, agent):
    """The issue's bar, on one seed: the search from the replay reaches human
    level on every measure on the Pusher arm within 300 evaluations."""
    out = tmp_path / agent
    subprocess.run([sys.executable, "-m", "cgda_gym", "execute", "--action", "wax", "--agent", agent,
                    "--seed", "0", "--max-evals", "300", "--until", "human-level", "--robot", str(PUSHER),
                    "--out", str(out)], check=True, capture_output=True, text=True)
    result = json.loads((out / "result.json").read_text())
    assert result["score"]["at_human_level"] is True, result["score"]["verdict"]
    assert result["first_at_human_level"]["evaluations"] <= 300
    assert result["joints"] == list(get_robot(PUSHER).joints)


def test_a_run_resumes_only_with_the_robot_it_began_with(tmp_path):
    robot = robot_file(tmp_path)
    cgda = [sys.executable, "-m", "cgda_gym", "execute"]
    subprocess.run(cgda + ["--action", "wax", "--agent", "cmaes", "--max-evals", "8", "--robot", str(robot),
                           "--out", str(tmp_path / "run")], check=True, capture_output=True)
    recorded = json.loads((tmp_path / "run" / "run.json").read_text())
    assert recorded["env"]["robot"] == str(robot.resolve())
    robot.write_text(robot.read_text().replace("kv = 30", "kv = 31"))
    resumed = subprocess.run(cgda + ["--resume", str(tmp_path / "run"), "--max-evals", "16"],
                             capture_output=True, text=True)
    assert resumed.returncode != 0 and f"robot {robot.resolve()}) changed" in resumed.stderr


# ------------------------------------------------------------------ what a review found
def pusher_xml(**replace) -> str:
    text = PUSHER_XML.read_text()
    for old, new in replace.items():
        assert old in text, old
        text = text.replace(old, new)
    return text


def test_an_arm_in_degrees_gets_its_ranges_in_radians(tmp_path):
    """MuJoCo's default unit is the degree: a file in degrees composes to the
    same ranges, actuators and start as the same arm in radians."""
    import re

    def degrees(tag):   # a hinge's range in degrees
        if 'type="slide"' in tag.group(0):
            return tag.group(0)
        return re.sub(r'range="([-0-9.]+) ([-0-9.]+)"', lambda r: 'range="{:.9f} {:.9f}"'.format(
            *np.degrees([float(r.group(1)), float(r.group(2))])), tag.group(0))
    xml = re.sub(r"<joint [^>]*>", degrees, pusher_xml(**{'angle="radian"': 'angle="degree"'}))
    radians, in_degrees = Scene(robot=PUSHER), Scene(robot=robot_file(tmp_path, xml=xml))
    joints = get_robot(PUSHER).joints
    np.testing.assert_allclose(in_degrees.ctrl_ranges(joints), radians.ctrl_ranges(joints), atol=1e-5)
    np.testing.assert_allclose(in_degrees.joint_ranges(joints), radians.joint_ranges(joints), atol=1e-5)


def test_the_arms_own_pose_in_its_file_is_replaced_whatever_its_form(tmp_path):
    xml = pusher_xml(**{'<body name="r_shoulder_pan_link" pos="0 -0.6 0">':
                        '<body name="r_shoulder_pan_link" pos="0 -0.6 0" euler="0 0 1.2">'})
    turned, plain = Scene(robot=robot_file(tmp_path, xml=xml)), Scene(robot=PUSHER)
    for scene in (turned, plain):
        scene.reset()
    body = "pusher/r_shoulder_pan_link"
    np.testing.assert_allclose(turned.data.xquat[turned.model.body(body).id],
                               plain.data.xquat[plain.model.body(body).id], atol=1e-12)


def test_an_unnamed_body_of_the_arm_is_checked_for_collisions(tmp_path):
    xml = pusher_xml(**{'<geom name="e1" ': '<body><geom type="box" size="0.05 0.05 0.3" pos="0.75 0 -0.4" '
                        'contype="1" conaffinity="1"/></body><geom name="e1" '})
    message = compose_error(robot_file(tmp_path, xml=xml))
    assert "collide" in message and "table_top" in message


def test_a_model_actuator_without_a_control_range_is_refused(tmp_path):
    xml = pusher_xml(**{'<motor joint="r_shoulder_pan_joint" ctrlrange="-2.0 2.0" ctrllimited="true" />':
                        '<position joint="r_shoulder_pan_joint" kp="100"/>'})
    for joint in ("r_shoulder_lift_joint", "r_upper_arm_roll_joint", "r_elbow_flex_joint",
                  "r_forearm_roll_joint", "r_wrist_flex_joint", "r_wrist_roll_joint"):
        xml = re.sub(f'<motor joint="{joint}"[^>]*>', f'<position joint="{joint}" kp="100" ctrlrange="-1 1"/>', xml)
    text = PUSHER.read_text().replace('make = "position"\nkp = 300\nkv = 30\n', 'make = "model"\n')
    message = compose_error(robot_file(tmp_path, text=text, xml=xml))
    assert "'r_shoulder_pan_joint'" in message and "no control range" in message


def test_names_a_robot_may_take_and_a_hand_on_the_base(tmp_path):
    """A robot named like the hand's own prefix composes; a hand mounted on
    the arm's root keeps the object's contacts with the world."""
    named = Scene(robot=robot_file(tmp_path, **{'name = "pusher"': 'name = "cgda_hand"'}))
    assert named.model.body("hand").id > 0 and named.model.body("cgda_hand/r_wrist_roll_link").id > 0
    from cgda_gym.world.compose import compose

    spec = compose(get_robot(robot_file(tmp_path, **{'body = "r_wrist_roll_link"': 'body = "r_shoulder_pan_link"'})))
    assert ("world", "object") not in [(e.bodyname1, e.bodyname2) for e in spec.excludes]


def test_teo_named_overrides_a_specs_robot_and_cgda_robots_lists_the_built_in_ones(tmp_path):
    from cgda_gym.app.options import with_robot
    from cgda_gym.task.registry import get_action

    assert with_robot({}, "teo") == {"robot": "teo"}
    spec = get_action("move").with_options(name="push", robot=str(PUSHER), demonstrator=None)
    assert gym.make("CGDA-v0", action=spec, robot="teo").unwrapped.robot == "teo"
    with pytest.raises(ValueError, match="give one of them"):
        gym.make("CGDA-v0", action="wax", variant="other-arm", robot="teo")
    cgda = [sys.executable, "-m", "cgda_gym", "robots"]
    for name in ("teo", "other-arm"):
        shown = subprocess.run(cgda + [name], capture_output=True, text=True, check=True).stdout
        assert f"robot {name!r}, checked" in shown


def test_the_other_arms_world_fingerprint_is_0_11s():
    """A run of 0.11 on --variant other-arm resumes: its world's sha256 is the variant's alone."""
    from cgda_gym.app.config import RunConfig
    from cgda_gym.app.run_inputs import world_fingerprint
    from cgda_gym.task.registry import get_action
    from cgda_gym.world.variants import get_variant

    for variant in ("other-arm", "blocked", None):
        config = RunConfig(action="wax", env={"variant": variant} if variant else {})
        assert world_fingerprint(config, get_action("wax")) == get_variant(variant).fingerprint


def test_a_spec_naming_a_robot_wrongly_is_refused_clearly(tmp_path):
    from cgda_gym.task.spec import ActionSpec

    saved = ActionSpec.load(ROOT / "tests" / "fuzz_corpus" / "spec.toml").save(tmp_path / "push.toml")
    text = saved.read_text()
    for value, expected in (('["x.toml"]', "robot must be a path"), ('"nosuch"', "nosuch")):
        saved.write_text(text.replace('format_version = 1\n', f'format_version = 1\nrobot = {value}\n'))
        with pytest.raises(ValueError, match=expected):
            ActionSpec.load(saved)


def test_robot_files_with_any_text_round_trip(tmp_path):
    robot = get_robot(PUSHER)
    from dataclasses import replace

    described = replace(robot, description="arm 🤖 \x7f \x1b \"quoted\" \\ é")
    again = load_robot(described.save(tmp_path / "copy.toml"))
    assert again.description == described.description and again.fingerprint == robot.fingerprint


def test_mujocos_whole_message_reaches_the_user(tmp_path):
    """MuJoCo's first line says only "XML parse error 14:"; what and where
    follow on the next lines, and reach the message, on one line."""
    model = tmp_path / "arm.xml"
    model.write_text("<mujoco><worldbody><worldbody></mujoco>")
    robot = tmp_path / "arm.toml"
    robot.write_text(PUSHER.read_text().replace('package = "gymnasium"\n', "").replace(
        'file = "envs/mujoco/assets/pusher_v5.xml"', 'file = "arm.xml"'))
    with pytest.raises(RobotError) as info:
        load_model(robot=robot)
    message = str(info.value)
    assert "MuJoCo cannot read it: XML parse error" in message and "\n" not in message
    assert "MISMATCHED_ELEMENT" in message and "Line number=1" in message
