"""Tests of the MuJoCo model files: assets/teo_arm.xml (the robot) and assets/scene.xml.

They check what the environment code relies on (names, counts, the `home` keyframe, the Kinect
camera) and that the model simulates cleanly: no MuJoCo warnings, the position-controlled arm
holds and reaches targets, and the grasped object stays welded to the hand.
"""

from pathlib import Path

import mujoco
import numpy as np
import pytest
from poses import SAFE_ARM_BOX

ASSETS = Path(__file__).resolve().parents[1] / "assets"
SCENE_XML = ASSETS / "scene.xml"
ROBOT_XML = ASSETS / "teo_arm.xml"

ARM_JOINTS = (
    "shoulder_pitch",
    "shoulder_roll",
    "shoulder_yaw",
    "elbow_pitch",
    "wrist_yaw",
    "wrist_pitch",
)
CAMERAS = ("kinect", "overview")

KINECT_FOVY_DEG = 43.0  # Kinect v1 vertical field of view.
KINECT_IMAGE_SIZE = (640, 480)  # width, height: the Kinect's 4:3 image.

JOINT_TOLERANCE = 0.05  # rad
WELD_TOLERANCE = 0.01  # m, object position relative to the hand
HOLD_SECONDS = 5.0
TARGET_HOLD_SECONDS = 1.0
N_RANDOM_TARGETS = 5
STEP_SIZE = 0.3  # rad, joint step of the response-time test
STEP_SETTLE_SECONDS = 0.3  # a joint should be within JOINT_TOLERANCE of a step target by then

# Random joint targets are drawn from this sub-range of the control ranges, a box around `home`
# (0.22, 0.19, 0.11, 1.7, 0, -0.7) in which the arm, its nozzle and the held object touch neither
# the table nor the trunk (checked on 20,000 random configurations with the object at its grasp
# pose, 0.02 rad beyond every face of the box included). Outside it some targets push the hand
# into the table or the forearm into the trunk, where a position-controlled joint cannot reach
# its target and the weld is strained; contacts with the table are real, so they are not excluded
# from the model.
SAFE_TARGET_RANGE = SAFE_ARM_BOX


@pytest.fixture(scope="module")
def model():
    return mujoco.MjModel.from_xml_path(str(SCENE_XML))


def home_data(model):
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    return data


def arm_qpos(model, data):
    return np.array([data.qpos[model.jnt_qposadr[model.joint(name).id]] for name in ARM_JOINTS])


def arm_ctrl_indices(model):
    return [model.actuator(name).id for name in ARM_JOINTS]


def object_in_hand_frame(model, data):
    """Position of the object's body frame in the hand's frame."""
    hand, obj = model.body("hand").id, model.body("object").id
    rotation = data.xmat[hand].reshape(3, 3)
    return rotation.T @ (data.xpos[obj] - data.xpos[hand])


def warning_counts(data):
    return [warning.number for warning in data.warning]


def project_to_kinect(model, data, point):
    """Pixel (u, v) and depth of a world point in the kinect image (pinhole model).

    MuJoCo cameras look along their -z axis with x to the right and y up; the columns of
    cam_xmat are those axes in world coordinates. fovy is the vertical field of view.
    """
    cam = model.camera("kinect").id
    rotation = data.cam_xmat[cam].reshape(3, 3)
    x, y, z = rotation.T @ (np.asarray(point) - data.cam_xpos[cam])
    depth = -z
    width, height = KINECT_IMAGE_SIZE
    focal = (height / 2) / np.tan(np.deg2rad(model.cam_fovy[cam]) / 2)
    return width / 2 + focal * x / depth, height / 2 - focal * y / depth, depth


def box_corners(model, data, geom_name):
    geom = model.geom(geom_name).id
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    local = signs * model.geom_size[geom]
    return data.geom_xpos[geom] + local @ data.geom_xmat[geom].reshape(3, 3).T


def assert_in_kinect_image(model, data, points, margin=0.0):
    width, height = KINECT_IMAGE_SIZE
    for point in np.atleast_2d(points):
        u, v, depth = project_to_kinect(model, data, point)
        assert depth > 0.1, f"{point} is behind the kinect camera"
        assert margin <= u <= width - margin, f"{point} projects outside the image (u={u:.0f})"
        assert margin <= v <= height - margin, f"{point} projects outside the image (v={v:.0f})"


# Structure -----------------------------------------------------------------------------------


def test_robot_file_compiles_alone():
    robot = mujoco.MjModel.from_xml_path(str(ROBOT_XML))
    assert robot.nq == 6 and robot.nv == 6 and robot.nu == 6


def test_scene_counts(model):
    assert model.nu == 6
    assert model.nq == 6 + 7  # six arm hinges and the object's free joint
    assert model.nv == 6 + 6
    assert model.nkey >= 1 and model.key("home").id >= 0


def test_arm_joints_actuators_and_sensors(model):
    for name in ARM_JOINTS:
        joint = model.joint(name)
        assert joint.type[0] == mujoco.mjtJoint.mjJNT_HINGE
        assert joint.limited[0]
        actuator = model.actuator(name)
        assert actuator.trntype[0] == mujoco.mjtTrn.mjTRN_JOINT
        assert actuator.trnid[0] == joint.id
        np.testing.assert_allclose(actuator.ctrlrange, joint.range)
        assert actuator.biastype[0] == mujoco.mjtBias.mjBIAS_AFFINE  # a position servo
        sensor = model.sensor(f"{name}_pos")
        assert sensor.type[0] == mujoco.mjtSensor.mjSENS_JOINTPOS
        assert sensor.objid[0] == joint.id


def test_named_elements_exist(model):
    for name in CAMERAS:
        assert model.camera(name).id >= 0
    for name in ("hand", "object", "table", "torso"):
        assert model.body(name).id >= 0
    for name in ("table_top", "object_geom", "nozzle", "floor"):
        assert model.geom(name).id >= 0
    assert model.site("grip").bodyid[0] == model.body("hand").id
    assert model.geom("nozzle").bodyid[0] == model.body("hand").id
    assert model.site("nozzle").bodyid[0] == model.body("hand").id


def test_grasp_is_an_active_weld_of_object_to_hand(model):
    grasp = model.equality("grasp")
    assert grasp.type[0] == mujoco.mjtEq.mjEQ_WELD
    assert {grasp.obj1id[0], grasp.obj2id[0]} == {model.body("hand").id, model.body("object").id}
    assert model.eq_active0[grasp.id]


def test_object_has_free_joint_and_holdable_box(model):
    obj = model.body("object").id
    assert model.body_jntnum[obj] == 1
    joint = model.body_jntadr[obj]
    assert model.joint(joint).name == "object_free"
    assert model.jnt_type[joint] == mujoco.mjtJoint.mjJNT_FREE
    geom = model.geom("object_geom")
    assert geom.type[0] == mujoco.mjtGeom.mjGEOM_BOX and geom.bodyid[0] == obj
    np.testing.assert_allclose(np.sort(2 * geom.size)[::-1], [0.12, 0.08, 0.04])
    assert 0.05 < model.body_mass[obj] < 0.5


def test_table_top_height(model):
    data = home_data(model)
    top = model.geom("table_top").id
    assert data.geom_xpos[top][2] + model.geom_size[top][2] == pytest.approx(0.75, abs=0.02)


# Home keyframe and camera --------------------------------------------------------------------


def test_home_keyframe_is_consistent(model):
    data = home_data(model)
    key = model.key("home")
    np.testing.assert_allclose(key.ctrl[arm_ctrl_indices(model)], arm_qpos(model, data))
    # The object sits at the weld's grasp pose (relpose position) and the pose has no contacts.
    relpose_pos = model.eq_data[model.equality("grasp").id][3:6]
    np.testing.assert_allclose(object_in_hand_frame(model, data), relpose_pos, atol=1e-3)
    assert data.ncon == 0
    # The object is held over the table, above its top.
    table_top = model.geom("table_top").id
    half = model.geom_size[table_top]
    centre = data.geom_xpos[table_top]
    obj = data.xpos[model.body("object").id]
    assert np.all(np.abs(obj[:2] - centre[:2]) < half[:2])
    assert box_corners(model, data, "object_geom")[:, 2].min() > centre[2] + half[2] + 0.05


def test_kinect_camera_fovy(model):
    assert model.cam_fovy[model.camera("kinect").id] == pytest.approx(KINECT_FOVY_DEG)


def test_kinect_faces_robot_from_far_side_of_table(model):
    data = home_data(model)
    cam_pos = data.cam_xpos[model.camera("kinect").id]
    torso = data.xpos[model.body("torso").id]
    assert 1.5 <= np.linalg.norm((cam_pos - torso)[:2]) <= 2.0
    assert 1.2 <= cam_pos[2] <= 1.5
    table_top = model.geom("table_top").id
    assert cam_pos[0] > data.geom_xpos[table_top][0] + model.geom_size[table_top][0]
    # The robot (trunk, head) and the table are in the picture.
    for geom in ("trunk", "head", "table_top"):
        assert_in_kinect_image(model, data, data.geom_xpos[model.geom(geom).id])


def test_object_in_kinect_view_at_home(model):
    data = home_data(model)
    assert_in_kinect_image(model, data, box_corners(model, data, "object_geom"), margin=20)
    # ... and near the middle of the image.
    u, v, _ = project_to_kinect(model, data, data.xpos[model.body("object").id])
    width, height = KINECT_IMAGE_SIZE
    assert abs(u - width / 2) < width / 4 and abs(v - height / 2) < height / 4


# Simulation ----------------------------------------------------------------------------------


def test_home_pose_holds_for_five_seconds(model):
    data = home_data(model)
    target = arm_qpos(model, data)
    weld_start = object_in_hand_frame(model, data)
    mujoco.mj_step(model, data, nstep=round(HOLD_SECONDS / model.opt.timestep))
    assert not any(warning_counts(data))
    assert np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))
    assert np.abs(arm_qpos(model, data) - target).max() < JOINT_TOLERANCE
    assert np.linalg.norm(object_in_hand_frame(model, data) - weld_start) < WELD_TOLERANCE
    corners = box_corners(model, data, "object_geom")
    assert_in_kinect_image(model, data, corners, margin=20)


def test_safe_target_range_lies_in_ctrl_range(model):
    for name, (low, high) in SAFE_TARGET_RANGE.items():
        ctrl_low, ctrl_high = model.actuator(name).ctrlrange
        assert ctrl_low <= low < high <= ctrl_high


def test_random_targets_are_reached_and_object_stays_in_hand(model):
    rng = np.random.default_rng(0)
    data = home_data(model)
    ctrl = arm_ctrl_indices(model)
    low, high = np.array([SAFE_TARGET_RANGE[name] for name in ARM_JOINTS]).T
    weld_start = object_in_hand_frame(model, data)
    steps = round(TARGET_HOLD_SECONDS / model.opt.timestep)
    for _ in range(N_RANDOM_TARGETS):
        target = rng.uniform(low, high)
        data.ctrl[ctrl] = target
        weld_error, contacts = 0.0, 0
        for _ in range(steps):
            mujoco.mj_step(model, data)
            weld_error = max(weld_error, np.linalg.norm(object_in_hand_frame(model, data) - weld_start))
            contacts = max(contacts, data.ncon)
        assert not any(warning_counts(data))
        assert np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))
        assert contacts == 0, "targets in SAFE_TARGET_RANGE should be free of contacts"
        np.testing.assert_array_less(np.abs(arm_qpos(model, data) - target), JOINT_TOLERANCE)
        assert weld_error < WELD_TOLERANCE


def step_response(model, joint):
    """A STEP_SIZE step of ``joint``'s target from the home pose (away from its
    nearer limit): the joint's error at STEP_SETTLE_SECONDS and its largest
    overshoot over three times that."""
    data = home_data(model)

    def angle():
        return data.qpos[model.jnt_qposadr[model.joint(joint).id]]
    start = angle()
    low, high = model.actuator(joint).ctrlrange
    target = start + STEP_SIZE if start + STEP_SIZE <= high else start - STEP_SIZE
    assert low <= target <= high
    data.ctrl[model.actuator(joint).id] = target
    direction = np.sign(target - start)
    settle_step = round(STEP_SETTLE_SECONDS / model.opt.timestep)
    overshoot, settled = 0.0, None
    for step in range(1, 3 * settle_step + 1):
        mujoco.mj_step(model, data)
        error = angle() - target
        overshoot = max(overshoot, direction * error)
        if step == settle_step:
            settled = error
    assert not any(warning_counts(data))
    return settled, overshoot


@pytest.mark.parametrize("joint", ARM_JOINTS)
def test_joint_step_response_is_fast_without_big_overshoot(model, joint):
    error, overshoot = step_response(model, joint)
    assert abs(error) < JOINT_TOLERANCE, f"{joint} too slow: {error:.3f} rad off at 0.3 s"
    assert overshoot < 0.1 * STEP_SIZE


@pytest.mark.parametrize("turn", [-np.pi / 2, np.pi / 2])
def test_wrist_yaw_turns_object_90_degrees_in_view(model, turn):
    data = home_data(model)
    obj = model.body("object").id
    start_quat = data.xquat[obj].copy()
    wrist = model.actuator("wrist_yaw").id
    data.ctrl[wrist] += turn
    mujoco.mj_step(model, data, nstep=round(TARGET_HOLD_SECONDS / model.opt.timestep))
    assert not any(warning_counts(data)) and data.ncon == 0
    assert abs(arm_qpos(model, data)[ARM_JOINTS.index("wrist_yaw")] - data.ctrl[wrist]) < JOINT_TOLERANCE
    # Angle of the object's rotation since home.
    difference = np.zeros(4)
    mujoco.mju_mulQuat(difference, data.xquat[obj], start_quat * [1, -1, -1, -1])
    angle = 2 * np.arccos(min(1.0, abs(difference[0])))
    assert angle == pytest.approx(np.pi / 2, abs=0.05)
    assert_in_kinect_image(model, data, box_corners(model, data, "object_geom"), margin=20)
