"""Inverse kinematics (cgda_gym.world.kinematics) against MuJoCo's forward
kinematics: poses the arm can reach are reached, within the joints' ranges."""

import mujoco
import numpy as np
import pytest

from cgda_gym.world.kinematics import frame_in_body, solve
from cgda_gym.world.scene import Scene

JOINTS = ("shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow_pitch", "wrist_yaw", "wrist_pitch")


def forward(scene, qpos, frame):
    data = mujoco.MjData(scene.model)
    data.qpos[:] = qpos
    mujoco.mj_kinematics(scene.model, data)
    return frame.pose(data)


@pytest.mark.parametrize("target", ["position", "rotation", "aim"])
def test_a_reachable_pose_is_reached_from_another_start(target):
    """A pose made by forward kinematics at random angles near home is found
    again from home: to a tenth of a millimetre and a tenth of a degree."""
    scene = Scene()
    scene.reset()
    m, d = scene.model, scene.data
    hand = m.body("hand").id
    frame = frame_in_body(d, hand, d.xpos[m.body("object").id], d.xmat[m.body("object").id])
    rng = np.random.default_rng(3)
    adr = scene.qpos_indices(JOINTS)
    low, high = scene.joint_ranges(JOINTS)
    for _ in range(5):
        goal = d.qpos.copy()
        goal[adr] = np.clip(goal[adr] + rng.uniform(-0.3, 0.3, len(JOINTS)), low, high)
        position, rotation = forward(scene, goal, frame)
        kwargs = {"position": {}, "rotation": {"rotation": rotation}, "aim": {"aim": rotation[:, 2]}}[target]
        found = solve(m, d.qpos, JOINTS, frame, position, **kwargs)
        assert np.all(found.angles >= low) and np.all(found.angles <= high)
        reached, axes = forward(scene, np.where(np.isin(np.arange(m.nq), adr), 0, d.qpos)
                                + np.bincount(adr, found.angles, m.nq), frame)
        assert found.position_error < 1e-4 and np.linalg.norm(reached - position) < 1e-4
        if target != "position":
            assert np.degrees(found.angle_error) < 0.1
        if target == "rotation":
            np.testing.assert_allclose(axes, rotation, atol=2e-3)


def test_the_joints_ranges_hold_and_the_caller_data_is_left_alone():
    """A target out of reach: the angles stop at the ranges and the error
    says how far the frame is left; the scene's own data does not move."""
    scene = Scene()
    scene.reset()
    m, d = scene.model, scene.data
    before = d.qpos.copy()
    frame = frame_in_body(d, m.body("hand").id, d.xpos[m.body("hand").id], d.xmat[m.body("hand").id])
    far = d.xpos[m.body("hand").id] + np.array([2.0, 0.0, 0.0])    # two metres ahead
    found = solve(m, d.qpos, JOINTS, frame, far)
    low, high = scene.joint_ranges(JOINTS)
    assert np.all(found.angles >= low) and np.all(found.angles <= high)
    assert 1.0 < found.position_error < 2.0
    np.testing.assert_array_equal(d.qpos, before)
    with pytest.raises(ValueError, match="a rotation or an aim, not both"):
        solve(m, d.qpos, JOINTS, frame, far, rotation=np.eye(3), aim=np.ones(3))
