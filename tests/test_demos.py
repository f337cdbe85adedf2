import numpy as np
import pytest

from cgda_gym import FeatureTrajectory
from cgda_gym.app.cli import main
from cgda_gym.app.experiments import paper_recognition
from cgda_gym.task.actions import BUILTIN
from cgda_gym.task.demos import (ARM_FEATURES, ArmVariability, Demonstrator, HumanVariability,
                                 record_arm_demos, record_demos)

ACTIONS = tuple(spec.name for spec in BUILTIN)
from cgda_gym.world.features import FEATURES

IDX = {name: i for i, name in enumerate(FEATURES)}


@pytest.fixture(scope="module")
def demos():
    return {a: record_demos(a, 3, seed=0) for a in ACTIONS}


def test_recorded_at_30_hz_with_all_features(demos):
    for action, trajs in demos.items():
        for t in trajs:
            assert t.names == FEATURES
            assert 4.0 <= t.duration <= 8.0
            np.testing.assert_allclose(np.diff(t.times)[:-1], 1 / 30)
            assert np.isfinite(t.values).all()


def test_same_seed_same_demos_other_seed_other_demos(demos):
    again = record_demos("wax", 3, seed=0)
    for a, b in zip(again, demos["wax"]):
        np.testing.assert_array_equal(a.values, b.values)
        np.testing.assert_array_equal(a.times, b.times)
    other = record_demos("wax", 1, seed=1)[0]
    assert other.duration != demos["wax"][0].duration
    # repetitions differ from one another (duration, speed, amplitude, start)
    assert len({round(t.duration, 6) for t in demos["wax"]}) == 3


def displacement(traj):
    xyz = traj.values[:, :3]
    return xyz[-1] - xyz[0], xyz


def test_move_goes_30_cm_in_a_straight_line(demos):
    for t in demos["move"]:
        d, xyz = displacement(t)
        assert 0.26 < np.linalg.norm(d) < 0.34
        direction = d / np.linalg.norm(d)
        off_line = np.linalg.norm(np.cross(xyz - xyz[0], direction), axis=1)
        assert off_line.max() < 0.015
        assert abs(t.values[-1, IDX["angle"]] - t.values[0, IDX["angle"]]) < 15


def test_rotate_turns_the_image_region_by_90_degrees_in_place(demos):
    for t in demos["rotate"]:
        turn = abs(t.values[-1, IDX["angle"]] - t.values[0, IDX["angle"]])
        assert 70 < turn < 110
        d, xyz = displacement(t)
        assert np.linalg.norm(xyz - xyz[0], axis=1).max() < 0.03
        assert np.abs(np.diff(t.values[:, IDX["angle"]])).max() < 10  # no wrap-around jumps


def test_wax_circles_30_cm_back_to_the_start(demos):
    for t in demos["wax"]:
        d, xyz = displacement(t)
        assert np.linalg.norm(d) < 0.03
        extent = xyz.max(axis=0) - xyz.min(axis=0)
        assert 0.25 < extent[1] < 0.35 and 0.25 < extent[2] < 0.35  # the y-z plane
        assert extent[0] < 0.03


def test_paint_changes_colour_not_position(demos):
    for t in demos["paint"]:
        _, xyz = displacement(t)
        assert np.ptp(xyz, axis=0).max() < 0.005
        hue = t.values[:, IDX["hue"]]
        assert hue[0] < 130 and hue[-1] > 190  # green towards the blue paint
        assert (np.diff(hue) > -1e-9).all()  # paint only accumulates


def test_variability_can_be_switched_off():
    still = HumanVariability(duration=(5.0, 5.0), amplitude=0.0, start_offset=0.0, warp=(1, 1), tremor=0.0)
    a, b = record_demos("move", 2, seed=3, variability=still)
    np.testing.assert_allclose(a.values, b.values)


def test_unknown_action():
    with pytest.raises(ValueError, match="action must be one of .* got 'dance'"):
        Demonstrator("dance")


def test_paper_recognition_tables():
    """Raw features in the paper's sensor units (camera frame, mm) and
    standardized ones (world frame) recognize all four actions; on x, y, z,
    PAINT and ROTATE (both stay in place) are the hard pair, as in the paper."""
    raw2, raw3 = paper_recognition(seed=0, spatial="camera-mm")
    std2, std3 = paper_recognition(seed=0, scale=True)
    assert raw2.columns == list(ACTIONS) and raw3.scores.shape == (4, 4)
    for table in (raw2, raw3, std2, std3):
        assert table.accuracy == 1.0, table.format()
    assert (raw3.margins > 1.5).all() and (std3.margins > 1.2).all()
    with pytest.raises(ValueError, match="spatial must be one of"):
        paper_recognition(seed=0, spatial="inches")


def test_paint_holds_the_object_within_5_cm_of_the_others_start(demos):
    home = demos["wax"][0].values[0, :3]
    for t in demos["paint"]:
        xyz = t.values[:, :3]
        assert np.ptp(xyz, axis=0).max() < 1e-9          # still, to the sensor's last digit
        assert np.linalg.norm(xyz[0] - home) < 0.05 + 0.03  # 4.6 cm away, plus the start offset


# ------------------------------------------------------------ the demonstrator's arm (Table IV)
@pytest.fixture(scope="module")
def arm_demos():
    return {a: record_arm_demos(a, 2, seed=0, width=80, height=60) for a in ("move", "paint")}


def test_arm_recording_beside_the_objects(arm_demos, tmp_path):
    """An arm recording has time and x, y, z of shoulder, elbow, wrist and hand
    tip, at the object recording's times, and loads back from its CSV; the
    object's path is that of the demonstrations without the arm."""
    without = record_demos("move", 2, seed=0, width=80, height=60)
    for (observed, arm), plain in zip(arm_demos["move"], without):
        # the same object path: the seen centroid differs only where the hand hides some of it
        # (median 0 mm; another repetition's is 8 mm away)
        assert np.median(np.abs(observed.values[:, :3] - plain.values[:, :3])) < 1e-3
        assert arm.names == ARM_FEATURES and ARM_FEATURES[0] == "shoulder_x" and ARM_FEATURES[-1] == "hand_z"
        assert arm.source == f"{observed.source}-arm"
        np.testing.assert_array_equal(arm.times, observed.times)
        np.testing.assert_array_equal(observed.times, plain.times)   # the same repetition
        loaded = FeatureTrajectory.load(arm.save(tmp_path / f"{arm.source}.csv"))
        assert loaded.names == ARM_FEATURES
        np.testing.assert_allclose(loaded.values, arm.values, rtol=0, atol=1e-12)


def test_the_arm_holds_the_object_along_its_path(arm_demos):
    """MOVE: the hand tip goes the object's 30 cm with it; PAINT: the hand
    moves the nozzle about while the object stays on the table (the camera
    sees the hand in front of it: the seen region shrinks)."""
    for observed, arm in arm_demos["move"]:
        hand = arm.values[:, 9:12]
        carried = np.linalg.norm(hand[-1] - hand[0])
        moved = np.linalg.norm(observed.values[-1, :3] - observed.values[0, :3])
        assert abs(carried - moved) < 0.03 and 0.25 < carried < 0.4, (carried, moved)
        assert np.ptp(arm.values[:, :3], axis=0).max() < 1e-12   # the shoulder is fixed to the torso
    plain = record_demos("paint", 2, seed=0, width=80, height=60)
    area = FEATURES.index("area")
    for (observed, arm), alone in zip(arm_demos["paint"], plain):
        assert np.ptp(arm.values[:, 9:12], axis=0).max() > 0.03
        assert np.median(observed.values[:, area] / alone.values[:, area]) < 0.8


def test_arm_kinematics_reach_the_demonstrated_pose():
    d = Demonstrator("wax", arm=True, width=80, height=60)
    d.perform_with_arm(np.random.default_rng(0))
    assert len(d.arm_errors) == len(d.arm_angle_errors) > 100
    assert d.arm_errors.max() < 0.01 and np.median(d.arm_errors) < 1e-3
    assert d.arm_angle_errors.max() < 0.5 and np.median(d.arm_angle_errors) < 0.01
    with pytest.raises(ValueError, match="perform_with_arm needs a Demonstrator"):
        Demonstrator("wax", width=80, height=60).perform_with_arm(np.random.default_rng(0))


def test_the_arm_varies_between_repetitions_while_the_effect_does_not():
    """With the person's variability off, the object's path is the same in
    every repetition; the grasp and posture still move the elbow by
    centimetres (a person's elbow height and wrist posture)."""
    still = HumanVariability(duration=(5.0, 5.0), amplitude=0.0, start_offset=0.0, warp=(1, 1), tremor=0.0)
    (a, arm_a), (b, arm_b) = record_arm_demos("move", 2, seed=3, variability=still, width=80, height=60)
    elbow = np.linalg.norm(arm_a.values[:, 3:6] - arm_b.values[:, 3:6], axis=1)
    assert elbow.max() > 0.01, elbow.max()
    assert np.abs(a.values[:, :3] - b.values[:, :3]).max() < 0.01   # the seen centroid: the hands differ


def test_arm_variability_out_of_reach_or_malformed_is_refused():
    """Wide spreads put WAX's circle out of the arm's reach: an error naming the
    repetition, not a recording; a spread that is not a finite number >= 0 is
    refused where it is made."""
    far = ArmVariability(grasp_offset=0.1, grasp_turn=1.5, posture=1.0)
    with pytest.raises(ValueError, match=r"wax-1 \(seed 0\): wax demo: the arm cannot follow the "
                                         r"demonstrated path: at t = .* s its hand is .* mm and .* degrees off"):
        record_arm_demos("wax", 1, seed=0, width=80, height=60, arm_variability=far)
    for bad in (-0.01, float("nan"), float("inf"), "0.1", True):
        with pytest.raises(ValueError, match=r"ArmVariability.posture must be a finite number >= 0, got"):
            ArmVariability(posture=bad)


def test_to_camera_frame_moves_every_point_and_refuses_malformed_triples():
    """Each (x, y, z) triple goes into the camera's optical frame in mm, the other
    columns stay; a plain reference: a camera at (1, 2, 3) looking down -z with
    x right and y up maps a world point p to 1000 * (p - c) * (1, -1, -1)."""
    from cgda_gym.core.feature_space import to_camera_frame

    values = np.array([[1.5, 2.0, 2.0, 7.0, 1.0, 2.5, 3.0], [1.0, 2.5, 1.0, 8.0, 0.0, 2.0, 0.0]])
    names = ("a_x", "a_y", "a_z", "area", "b_x", "b_y", "b_z")
    trajectory = FeatureTrajectory([0.0, 1.0], values, names)
    moved = to_camera_frame(trajectory, [1.0, 2.0, 3.0], np.eye(3),
                            triples=(("a_x", "a_y", "a_z"), ("b_x", "b_y", "b_z")))
    expected = values.copy()
    for cols in ([0, 1, 2], [4, 5, 6]):
        expected[:, cols] = 1000.0 * (values[:, cols] - [1.0, 2.0, 3.0]) * [1.0, -1.0, -1.0]
    np.testing.assert_allclose(moved.values, expected)
    for bad in (("a_x", "a_y", "a_z"), (), (("a_x", "a_y"),), (("a_x", "a_y", "a_z"), ("a_x", "a_y", "a_z"))):
        with pytest.raises(ValueError, match="triples must be"):
            to_camera_frame(trajectory, [0, 0, 0], np.eye(3), triples=bad)
    with pytest.raises(ValueError, match="to_camera_frame needs x, y, z"):
        to_camera_frame(trajectory, [0, 0, 0], np.eye(3))
