import numpy as np
import pytest

from cgda_gym import FeatureTrajectory
from cgda_gym.app.cli import main
from cgda_gym.app.experiments import paper_recognition
from cgda_gym.task.actions import BUILTIN
from cgda_gym.task.demos import Demonstrator, HumanVariability, record_demos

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
