import numpy as np
import pytest

from cgda_gym import FeatureTrajectory, TrajectoryError


def make(n=5, dims=3, names=None):
    rng = np.random.default_rng(0)
    return FeatureTrajectory(np.arange(n) * 0.1 + 2.0, rng.normal(size=(n, dims)), names)


def test_basic_properties():
    traj = make(names=["x", "y", "z"])
    assert len(traj) == 5 and traj.n_features == 3
    assert traj.duration == pytest.approx(0.4)
    np.testing.assert_allclose(traj.tau, [0, 0.25, 0.5, 0.75, 1.0])
    assert traj.tau[-1] == 1.0 and traj.tau[0] == 0.0
    assert traj.names == ("x", "y", "z")
    assert make().names == ("f0", "f1", "f2")


def test_values_are_read_only():
    traj = make()
    with pytest.raises(ValueError):
        traj.values[0, 0] = 1.0


def test_one_dimensional_values_become_one_feature():
    traj = FeatureTrajectory([0, 1, 2], [1.0, 2.0, 3.0])
    assert traj.values.shape == (3, 1)


def test_select_by_name_and_index():
    traj = make(names=["x", "y", "z"])
    sub = traj.select(["z", 0])
    assert sub.names == ("z", "x")
    np.testing.assert_array_equal(sub.values, traj.values[:, [2, 0]])
    with pytest.raises(KeyError, match="no feature named 'w'"):
        traj.select(["w"])
    with pytest.raises(KeyError, match="index 3 out of range"):
        traj.select([3])


@pytest.mark.parametrize("times, values, message", [
    ([0.0], [[1.0]], "at least 2 samples"),
    ([0, 1, 2], [[1.0], [2.0]], "3 times but 2 rows"),
    ([0, 1, 1], [[1.0], [2.0], [3.0]], "sample 2: time 1.0 does not increase"),
    ([0, 2, 1], [[1.0], [2.0], [3.0]], "sample 2: time 1.0 does not increase"),
    ([0, 1, 2], [[1.0], [np.nan], [3.0]], "sample 1: value of feature 0 is nan"),
    ([0, 1, 2], [[1.0, 0], [2.0, np.inf], [3.0, 0]], "sample 1: value of feature 1 is inf"),
    ([0, np.nan, 2], [[1.0], [2.0], [3.0]], "sample 1: time is nan"),
])
def test_validation(times, values, message):
    with pytest.raises(TrajectoryError, match=message):
        FeatureTrajectory(times, values, source="demo")


def test_wrong_number_of_names():
    with pytest.raises(TrajectoryError, match="2 names"):
        FeatureTrajectory([0, 1], [[1, 2, 3], [4, 5, 6]], ["a", "b"])
    with pytest.raises(TrajectoryError, match="repeat"):
        FeatureTrajectory([0, 1], [[1, 2], [4, 5]], ["a", "a"])


@pytest.mark.parametrize("suffix", [".csv", ".txt", ".npz"])
def test_round_trip(tmp_path, suffix):
    traj = make(n=7, names=["x", "y", "area"])
    path = traj.save(tmp_path / f"traj{suffix}")
    back = FeatureTrajectory.load(path)
    np.testing.assert_array_equal(back.times, traj.times)
    np.testing.assert_array_equal(back.values, traj.values)
    assert back.names == traj.names
    assert back.source == str(path)


def test_load_whitespace_log_with_columns(tmp_path):
    path = tmp_path / "log.csv"  # YARP-style: spaces, even though it says .csv
    path.write_text("-1 100.0 0.5 1.5 9\n-1 100.2 0.6 1.4 9\n\n-1 100.4 0.7 1.3 9\n")
    traj = FeatureTrajectory.load(path, time_column=1, columns=[2, 3], names=["x", "y"])
    np.testing.assert_allclose(traj.times, [100.0, 100.2, 100.4])
    np.testing.assert_allclose(traj.values, [[0.5, 1.5], [0.6, 1.4], [0.7, 1.3]])
    assert traj.names == ("x", "y")


def test_load_header_picks_time_column_and_names(tmp_path):
    path = tmp_path / "h.csv"
    path.write_text("x, time, y\n1, 0.0, 2\n3, 0.5, 4\n")
    traj = FeatureTrajectory.load(path)
    assert traj.names == ("x", "y")
    np.testing.assert_allclose(traj.times, [0.0, 0.5])
    assert FeatureTrajectory.load(path, columns=["y"]).names == ("y",)


def test_load_npz_columns(tmp_path):
    path = make(names=["x", "y", "z"]).save(tmp_path / "t.npz")
    assert FeatureTrajectory.load(path, columns=["y"]).names == ("y",)
    with pytest.raises(TrajectoryError, match="time_column applies to text files"):
        FeatureTrajectory.load(path, time_column=0)


@pytest.mark.parametrize("text, kwargs, message", [
    ("0 1\n1 2\n2 3 4\n", {}, r"line 3: 3 fields, expected 2"),
    ("0 1\n1 2\n2 oops\n", {}, r"line 3, column 1: 'oops' is not a number"),
    ("0 1\n1 nan\n", {}, r"line 2: value of feature 0 is nan"),
    ("# comment\n0 1\n\n0 2\n", {}, r"line 4: time 0.0 does not increase"),
    ("0 1\n", {}, r"line 1|at least 2 samples"),
    ("0 1\n1 2\n", {"columns": [5]}, r"column index 5 out of range; the file has 2 columns"),
    ("0 1\n1 2\n", {"time_column": 7}, r"time column index 7 out of range"),
    ("0 1\n1 2\n", {"columns": ["x"]}, r"given by name, but the file has no header"),
    ("", {}, r"holds no data"),
])
def test_load_errors_name_file_and_line(tmp_path, text, kwargs, message):
    path = tmp_path / "bad.txt"
    path.write_text(text)
    with pytest.raises(TrajectoryError, match=message) as info:
        FeatureTrajectory.load(path, **kwargs)
    assert str(path) in str(info.value)


def test_load_missing_file(tmp_path):
    with pytest.raises(FileNotFoundError, match="no such trajectory file"):
        FeatureTrajectory.load(tmp_path / "nope.csv")


def test_the_repr_names_size_duration_features_and_source():
    trajectory = FeatureTrajectory([0.0, 1.0, 2.5], [[1.0], [2.0], [3.0]], ["x"])
    assert repr(trajectory) == "FeatureTrajectory(3 samples over 2.5 s, names=('x',))"
    named = FeatureTrajectory([0.0, 1.0], [[1.0], [2.0]], ["x"], source="demo.csv")
    assert repr(named) == "FeatureTrajectory(2 samples over 1 s, names=('x',), source='demo.csv')"


def test_a_column_index_one_past_the_last_is_out_of_range(tmp_path):
    path = tmp_path / "three.csv"
    path.write_text("0,1,2\n1,2,3\n")
    with pytest.raises(TrajectoryError) as info:
        FeatureTrajectory.load(path, columns=[3])
    assert str(info.value) == f"{path}: column index 3 out of range; the file has 3 columns (0 to 2)"
    with pytest.raises(TrajectoryError) as info:
        FeatureTrajectory.load(path, time_column="t")
    assert str(info.value) == f"{path}: time column 't' given by name, but the file has no header line"


@pytest.mark.parametrize("text, time_column, message", [
    ("0,1,nan\n1,inf,2\n", None, "line 1: value of feature 1 is nan (column 2)"),          # the first row first
    ("0,inf,nan\n1,2,3\n", 2, "line 1: time is nan (column 2)"),                          # then the time column
    ("0,1,+Infinity\n1,2,3\n", None, "line 1: value of feature 1 is inf (column 2)"),
    ("0,1,-1e999\n1,2,3\n", None, "line 1, column 2: '-1e999' overflows float64 (its largest magnitude is 1.798e+308)"),
])
def test_the_first_non_finite_value_is_named_by_row_then_the_time_column(tmp_path, text, time_column, message):
    path = tmp_path / "odd.csv"
    path.write_text(text)
    with pytest.raises(TrajectoryError) as info:
        FeatureTrajectory.load(path, time_column=time_column)
    assert str(info.value) == f"{path}, {message}"


def test_a_text_file_skips_comments_reads_quoted_names_and_is_bounded(tmp_path, monkeypatch):
    """'#' lines are comments; a quoted field loses its quotes (a doubled
    quote inside is one); a first line mixing numbers and text names its
    odd column (the number among names, the text among numbers); more
    columns than MAX_FEATURES + 1 are refused."""
    import cgda_gym.limits as limits

    path = tmp_path / "quoted.csv"
    path.write_text('# a comment, 1, 2\ntime,"x""y","z"\n0,1,2\n1,2,3\n')
    assert FeatureTrajectory.load(path).names == ('x"y', "z")
    for first, col in (("time,1,x", 1), ("0,x,2", 1)):
        path.write_text(f"{first}\n0,1,2\n")
        with pytest.raises(TrajectoryError) as info:
            FeatureTrajectory.load(path)
        assert str(info.value) == (f"{path}, line 1, column {col}: not a number (the first line mixes numbers and "
                                   "text, so it is neither a header of names nor a row of data)")
    monkeypatch.setattr(limits, "MAX_FEATURES", 1)
    path.write_text("0,1,2\n")
    with pytest.raises(TrajectoryError) as info:
        FeatureTrajectory.load(path)
    assert str(info.value) == (f"{path}: 3 columns, more than the 2 cgda-gym reads "
                               "(cgda_gym.limits.MAX_FEATURES (+ 1 for time))")
