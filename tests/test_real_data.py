"""The real TEO demonstrations (../shared/datasets/xgnitive-icra2018)."""

import math

import numpy as np
import pytest

from cgda_gym import FeatureTrajectory, generalize, leave_one_out
from cgda_gym.core import datasets
from cgda_gym.core.datasets import XGNITIVE_INTERVALS, load_xgnitive


@pytest.fixture(scope="module")
def arm(xgnitive_root):
    return {a: load_xgnitive(a, "teo/rightArm", xgnitive_root) for a in ("iron", "paint")}


def test_loads_all_demonstrations(arm, xgnitive_root):
    assert [len(d) for d in arm["iron"]] == [189, 173, 96, 72]
    for demos in arm.values():
        assert len(demos) == 4
        for d in demos:
            assert d.names == ("x", "y", "z", "axis_x", "axis_y", "axis_z", "angle")
    first = arm["iron"][0]
    raw = np.loadtxt(xgnitive_root / "iron/teo/rightArm/reduced-data-1.csv")
    np.testing.assert_array_equal(first.times, raw[:, 1])
    np.testing.assert_array_equal(first.values, raw[:, 2:9])
    jr3 = load_xgnitive("iron", "jr3", xgnitive_root)
    assert jr3[0].names == ("fx", "fy", "fz", "tx", "ty", "tz")
    # with no columns named, every column but the time is a feature (the id too)
    assert FeatureTrajectory.load(xgnitive_root / "paint/jr3/reduced-data-1.csv", time_column=1).n_features == 7


def test_lab_rule_gives_nine_intervals_for_iron(arm):
    durations = [d.duration for d in arm["iron"]]
    assert int(np.mean([math.ceil(d) for d in durations])) // 3 == 9
    assert len(generalize(arm["iron"], interval=XGNITIVE_INTERVALS["iron"]).points) == 9


def test_iron_interval_points_match_the_lab_rule(arm):
    """The lab: rescale each demo to [0, 1], split into K = 9 equal intervals,
    average every sample of every demo that falls in each (written out here
    independently of the library)."""
    k = 9
    sums, tsum, count = np.zeros((k, 7)), np.zeros(k), np.zeros(k)
    for demo in arm["iron"]:
        t = demo.times
        for ti, v in zip(t, demo.values):
            tau = (ti - t[0]) / (t[-1] - t[0])
            i = min(int(tau * k), k - 1)
            sums[i] += v
            tsum[i] += tau
            count[i] += 1
    gen = generalize(arm["iron"], n_intervals=9)
    np.testing.assert_allclose(gen.points, sums / count[:, None], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(gen.times, tsum / count, rtol=1e-12)
    assert count.sum() == sum(len(d) for d in arm["iron"])


def test_leave_one_out_on_right_arm_xyz_is_perfect(arm):
    for interval in (1.0, XGNITIVE_INTERVALS):
        table = leave_one_out(arm, features=["x", "y", "z"], interval=interval)
        assert table.accuracy == 1.0, table.format()
        assert (table.margins > 1.3).all()


def test_standardizing_all_arm_columns_helps(arm):
    """The README's table: on all seven columns the degrees column dominates
    the raw score; standardizing with training statistics fixes it."""
    raw = leave_one_out(arm, interval=XGNITIVE_INTERVALS)
    scaled = leave_one_out(arm, scale=True, interval=XGNITIVE_INTERVALS)
    assert raw.accuracy == 7 / 8
    assert scaled.accuracy == 1.0


def test_the_xgnitive_data_are_found_beside_the_checkout_and_read_by_sensor(tmp_path, monkeypatch):
    """find_xgnitive looks in $CGDA_XGNITIVE, then in shared/datasets/
    xgnitive-icra2018 in or beside the working folder and the checkout (the
    folder above cgda_gym/), for a folder holding both iron/ and paint/;
    load_xgnitive reads a sensor's reduced-data-*.csv files (default: the
    right arm) from the root given, and names what is wrong."""
    monkeypatch.delenv("CGDA_XGNITIVE", raising=False)
    work, checkout = tmp_path / "work", tmp_path / "repo"
    work.mkdir()
    monkeypatch.chdir(work)
    monkeypatch.setattr(datasets, "__file__", str(checkout / "cgda_gym" / "core" / "datasets.py"))
    beside = tmp_path / "shared" / "datasets" / "xgnitive-icra2018"
    (beside / "iron").mkdir(parents=True)
    candidates = [work / datasets._FOLDER, tmp_path / datasets._FOLDER, checkout / datasets._FOLDER,
                  tmp_path / datasets._FOLDER]
    with pytest.raises(FileNotFoundError) as info:   # iron/ alone is not the data set
        datasets.find_xgnitive()
    assert str(info.value) == ("the xgnitive-icra2018 demonstrations were not found; set CGDA_XGNITIVE to their "
                               "folder (looked in: " + ", ".join(map(str, candidates)) + ")")
    (beside / "paint").mkdir()
    assert datasets.find_xgnitive() == beside
    arm = beside / "iron" / "teo" / "rightArm"
    arm.mkdir(parents=True)
    for k in (1, 2):
        (arm / f"reduced-data-{k}.csv").write_text("\n".join(" ".join(str(10 * k + i + j) for j in range(9))
                                                             for i in range(3)) + "\n")
    other = tmp_path / "other"
    (other / "iron" / "teo" / "rightArm").mkdir(parents=True)
    (other / "iron" / "teo" / "rightArm" / "reduced-data-1.csv").write_text("0 0 1 2 3 4 5 6 7\n0 1 1 2 3 4 5 6 7\n")
    demos = datasets.load_xgnitive("iron", root=beside)
    assert len(demos) == 2 and demos[0].names == ("x", "y", "z", "axis_x", "axis_y", "axis_z", "angle")
    assert demos[1].values[0].tolist() == [22.0, 23, 24, 25, 26, 27, 28] and demos[1].times.tolist() == [21.0, 22, 23]
    assert len(datasets.load_xgnitive("iron", "teo/rightArm", other)) == 1
    for call, error, message in (
            (lambda: datasets.load_xgnitive("wax"), ValueError,
             "unknown xgnitive action 'wax'; choose one of ('iron', 'paint')"),
            (lambda: datasets.load_xgnitive("iron", "kinect"), ValueError,
             f"unknown xgnitive sensor 'kinect'; choose one of {tuple(datasets.XGNITIVE_SENSORS)}"),
            (lambda: datasets.load_xgnitive("paint", root=beside), FileNotFoundError,
             f"{beside / 'paint' / 'teo/rightArm'}: no reduced-data-*.csv files")):
        with pytest.raises(error) as info:
            call()
        assert str(info.value) == message

