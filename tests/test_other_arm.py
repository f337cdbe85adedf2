"""The `other-arm` variant's robot: assets/other_arm.xml in assets/scene_other_arm.xml.

As tests/test_models.py checks the TEO-like arm: what the environment relies on (names, the
`home` keyframe, the shared world), and that the model simulates cleanly (no warnings, targets
reached without big overshoot, the held object kept in the hand); then that the variant runs the
actions it can and refuses the one it cannot.
"""

from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from test_models import (JOINT_TOLERANCE, STEP_SIZE, WELD_TOLERANCE, assert_in_kinect_image,
                         box_corners, home_data, object_in_hand_frame, step_response, warning_counts)

import cgda_gym  # noqa: F401

ASSETS = Path(__file__).resolve().parents[1] / "assets"
JOINTS = ("shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow_pitch", "wrist_yaw",
          "wrist_pitch", "wrist_roll")


@pytest.fixture(scope="module")
def model():
    return mujoco.MjModel.from_xml_path(str(ASSETS / "scene_other_arm.xml"))


@pytest.fixture(scope="module")
def teo():
    return mujoco.MjModel.from_xml_path(str(ASSETS / "scene.xml"))


def arm(model, data):
    return np.array([data.qpos[model.jnt_qposadr[model.joint(name).id]] for name in JOINTS])


def test_seven_position_servoed_hinges_of_other_lengths(model, teo):
    robot = mujoco.MjModel.from_xml_path(str(ASSETS / "other_arm.xml"))
    assert robot.nq == robot.nu == 7
    for name in JOINTS:
        joint = model.joint(name)
        assert joint.type[0] == mujoco.mjtJoint.mjJNT_HINGE and joint.limited[0]
        actuator = model.actuator(name)
        assert actuator.trnid[0] == joint.id and actuator.biastype[0] == mujoco.mjtBias.mjBIAS_AFFINE
        np.testing.assert_allclose(actuator.ctrlrange, joint.range)
    links = [model.body(b).id for b in ("upper_arm", "forearm", "wrist", "hand")]
    assert (model.body_gravcomp[links] == 1).all()

    def lengths(m):   # shoulder to elbow, elbow to wrist (body origins in their parents)
        return (np.linalg.norm(m.body_pos[m.body("forearm").id]),
                np.linalg.norm(m.body_pos[m.body("wrist").id]))
    assert lengths(model) == pytest.approx((0.27, 0.33)) and lengths(teo) == pytest.approx((0.30, 0.28))


def test_the_world_is_the_nominal_scenes(model, teo):
    """The table, the Kinect and the object come from the one world.xml."""
    for geom in ("table_top", "object_geom", "floor"):
        a, b = model.geom(geom), teo.geom(geom)
        np.testing.assert_array_equal(a.size, b.size)
        np.testing.assert_array_equal(a.pos, b.pos)
    np.testing.assert_array_equal(model.cam_pos[model.camera("kinect").id], teo.cam_pos[teo.camera("kinect").id])
    np.testing.assert_array_equal(model.eq_data[model.equality("grasp").id],
                                  teo.eq_data[teo.equality("grasp").id])


def test_home_holds_the_object_where_teo_does(model, teo):
    data, nominal = home_data(model), home_data(teo)
    hand, obj = model.body("hand").id, model.body("object").id
    np.testing.assert_allclose(data.xpos[hand], nominal.xpos[teo.body("hand").id], atol=1e-6)
    np.testing.assert_allclose(data.xmat[hand], nominal.xmat[teo.body("hand").id], atol=1e-6)
    np.testing.assert_array_equal(data.xpos[obj], nominal.xpos[teo.body("object").id])
    np.testing.assert_allclose(model.key("home").ctrl, arm(model, data))
    assert data.ncon == 0
    assert_in_kinect_image(model, data, box_corners(model, data, "object_geom"), margin=20)


def test_home_holds_and_the_hanging_arm_touches_nothing(model):
    data = home_data(model)
    target, weld = arm(model, data), object_in_hand_frame(model, data)
    mujoco.mj_step(model, data, nstep=round(3.0 / model.opt.timestep))
    assert not any(warning_counts(data)) and np.isfinite(data.qpos).all()
    assert np.abs(arm(model, data) - target).max() < JOINT_TOLERANCE
    assert np.linalg.norm(object_in_hand_frame(model, data) - weld) < WELD_TOLERANCE
    hanging = mujoco.MjData(model)      # qpos0: every arm joint at zero
    mujoco.mj_forward(model, hanging)
    robot = model.body("base").id          # the robot's every body hangs from it
    touching = [(model.geom(c.geom1).name, model.geom(c.geom2).name) for c in hanging.contact[:hanging.ncon]
                if robot in (model.body_rootid[model.geom_bodyid[c.geom1]],
                             model.body_rootid[model.geom_bodyid[c.geom2]])]
    assert touching == []


@pytest.mark.parametrize("joint", JOINTS)
def test_a_step_settles_in_0_3_s_without_big_overshoot(model, joint):
    error, overshoot = step_response(model, joint)
    assert abs(error) < JOINT_TOLERANCE, f"{joint}: {error:.3f} rad off at 0.3 s"
    assert overshoot < 0.1 * STEP_SIZE


def test_the_variant_runs_wax_and_refuses_paint():
    """WAX drives the same three joints by name; replayed (inverse kinematics of
    the demonstrated circle on this arm) it comes near the effect. PAINT starts
    from a pose of TEO's arm: refused, saying why."""
    from cgda_gym.task.imitation import imitate
    from cgda_gym.task.rollout import rollout

    env = gym.make("CGDA-v0", action="wax", variant="other-arm")
    base = env.unwrapped
    assert base.scene.arm_joints == JOINTS and base.joints == ("shoulder_pitch", "shoulder_roll", "elbow_pitch")
    replayed = imitate(env)
    # with three joints this arm's hand falls 3.3 cm short of the circle's top (waypoint 4)
    assert np.median(replayed.position_errors) < 1e-3 and replayed.position_errors.max() < 0.05
    ratios = base.judge.score(rollout(env, replayed.genome)[1]["trajectory"]).ratios
    assert ratios["D"] < 1.5 and ratios["path error"] < 1.5, ratios
    env.close()
    with pytest.raises(ValueError, match="the robot 'other-arm' is another: an action that starts "
                                         r"from an arm pose \(such as PAINT\) cannot run there"):
        gym.make("CGDA-v0", action="paint", variant="other-arm").reset(seed=0)
