"""Tests for mutants of cgda_gym.core.formats and cgda_gym.core.io that survived
`make mutation` (docs/development.md, "Mutation testing"): each pins a
behaviour of the trajectory and generalization files that no other test
pinned (a message, a limit, a line end, a separator), against a derived value
or a plain reference."""

import codecs
import locale
import re
import warnings

import numpy as np
import pytest

from cgda_gym import FeatureTrajectory, Generalization, TrajectoryError, limits
from cgda_gym.core import formats

ROWS = ["time,x", "0,1", "1,2", "2,3"]


def _file(tmp_path, text, name="t.csv"):
    """``text`` (str as UTF-8, or bytes) written to ``tmp_path / name``."""
    path = tmp_path / name
    path.write_bytes(text.encode("utf-8") if isinstance(text, str) else text)
    return path


def _refused(path, message, **kwargs):
    """Loading ``path`` raises TrajectoryError holding ``message`` verbatim."""
    with pytest.raises(TrajectoryError, match=re.escape(message)):
        FeatureTrajectory.load(path, **kwargs)


def _two_features(names=("x", "y")):
    times = np.array([0.0, 0.5, 2.0])
    return FeatureTrajectory(times, np.column_stack([times * 3, 1e-20 - times]), names)


# ------------------------------------------------------------------ limits
def test_a_text_file_of_more_samples_than_the_limit_names_the_file_the_count_and_the_limit(
        tmp_path, monkeypatch):
    limit = 3
    monkeypatch.setattr(limits, "MAX_TRAJECTORY_SAMPLES", limit)
    at_limit = _file(tmp_path, "\n".join(["time x", *(f"{i} {i}" for i in range(limit))]), "a.txt")
    assert len(FeatureTrajectory.load(at_limit)) == limit
    over = _file(tmp_path, "\n".join(["time x", *(f"{i} {i}" for i in range(2 * limit))]), "b.txt")
    _refused(over, f"{over}: {limit + 1:,} samples, more than the {limit:,} cgda-gym reads "
                   "(cgda_gym.limits.MAX_TRAJECTORY_SAMPLES)")


def test_a_text_file_larger_than_the_byte_limit_names_the_file_its_size_and_the_limit(
        tmp_path, monkeypatch):
    limit = 10
    monkeypatch.setattr(limits, "MAX_TEXT_FILE_BYTES", limit)
    path = _file(tmp_path, "\n".join(ROWS))
    size = path.stat().st_size
    assert size > limit
    _refused(path, f"{path}: {size:,} bytes, more than the {limit:,} cgda-gym reads "
                   "(cgda_gym.limits.MAX_TEXT_FILE_BYTES)")


# ------------------------------------------------------------------ bytes and lines
@pytest.mark.parametrize("data", [b"\x00time x\n0 1\n1 2\n", b"time x\n0 1\x00\n1 2\x00\n"],
                         ids=["at the first byte", "two of them"])
def test_a_nul_byte_is_named_by_the_offset_and_line_of_the_first(tmp_path, data):
    path = _file(tmp_path, data, "t.txt")
    offset = data.index(b"\x00")
    line = data[:offset].count(b"\n") + 1
    _refused(path, f"{path}: not UTF-8 text: a binary file (NUL byte at offset {offset}, line {line})")


@pytest.mark.parametrize("end", ["\r\n", "\r"], ids=["CRLF", "CR"])
def test_crlf_and_cr_line_ends_read_like_lf_and_count_lines_alike(tmp_path, end):
    lf = FeatureTrajectory.load(_file(tmp_path, "\n".join(ROWS), "lf.csv"))
    other = FeatureTrajectory.load(_file(tmp_path, end.join(ROWS) + end, "other.csv"))
    np.testing.assert_array_equal(other.times, lf.times)
    np.testing.assert_array_equal(other.values, lf.values)
    assert other.names == lf.names == ("x",)
    bad = ["time,x", "0,1", "1,abc"]
    path = _file(tmp_path, end.join(bad) + end, "bad.csv")
    _refused(path, f"{path}, line {len(bad)}, column 1: 'abc' is not a number")


def test_a_header_field_of_two_quotes_is_an_empty_name(tmp_path):
    path = _file(tmp_path, 'time,""\n0,1\n1,2\n')
    _refused(path, "a feature has no name (an empty string)")
    assert FeatureTrajectory.load(_file(tmp_path, 'time,"""x"""\n0,1\n1,2\n', "q.csv")).names == ('"x"',)


@pytest.mark.parametrize("first, column", [("1,x,2,y", 1), ("1,2,x", 2), ("a,b,3", 2)])
def test_a_first_line_mixing_numbers_and_text_names_the_odd_one_out_and_text_on_a_tie(
        tmp_path, first, column):
    path = _file(tmp_path, first + "\n")
    _refused(path, f"{path}, line 1, column {column}: not a number")


# ------------------------------------------------------------------ columns
@pytest.mark.parametrize("text, kwargs, message", [
    ("time,x\n0,1\n1,2\n", {"columns": ["q"]}, "no column named 'q'; the header has ['time', 'x']"),
    ("a,b\n0,1\n1,2\n", {}, "names no time column (one of time, t, timestamp): give time_column, "
                            "its index or name (--time-column on the command line)"),
    ("0\n1\n", {}, "no feature columns besides the time column 0"),
    ("0,1\n1,2\n", {"columns": [0]}, "column 0 is both the time and a feature"),
    ("0,1\n1,2\n", {"time_column": 1.5}, "time_column must be a column index (an integer)"),
    ("0,1\n1,2\n", {"columns": [1.5]}, "columns must be a column index (an integer)"),
], ids=["unknown name", "no time name", "only a time", "time is a feature", "float time_column",
        "float column"])
def test_a_bad_choice_of_columns_is_a_trajectory_error_saying_what_is_wrong(tmp_path, text, kwargs,
                                                                             message):
    path = _file(tmp_path, text)
    _refused(path, f"{path}: ", **kwargs)
    _refused(path, message, **kwargs)


def test_an_archive_takes_no_time_column_and_a_folder_is_no_trajectory_file(tmp_path):
    path = _two_features().save(tmp_path / "t.npz")
    _refused(path, f"{path}: time_column applies to text files; .npz files store their times "
                   "separately", time_column=0)
    _refused(tmp_path, f"{tmp_path}: is a folder, not a trajectory file")


def test_an_overflowing_field_names_float64s_largest_magnitude_and_warns_nothing(tmp_path):
    path = _file(tmp_path, "time,x\n0,1\n1,1e999\n")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        _refused(path, f"{path}, line 3, column 1: '1e999' overflows float64 (its largest "
                       f"magnitude is {np.finfo(np.float64).max:.4g})")


# ------------------------------------------------------------------ archives
def test_names_stored_as_bytes_that_are_not_utf8_read_with_replacement_characters(tmp_path):
    stored = [b"a\xff", b"b"]
    path = tmp_path / "t.npz"
    np.savez(path, times=np.arange(3.0), values=np.zeros((3, 2)), names=np.array(stored))
    assert FeatureTrajectory.load(path).names == tuple(s.decode("utf-8", "replace") for s in stored)


def test_the_refusal_of_a_newer_format_names_the_newest_version_this_code_reads(tmp_path, monkeypatch):
    readable = (0, 1, 2)
    monkeypatch.setattr(formats, "READABLE_VERSIONS", readable)
    path = tmp_path / "t.npz"
    np.savez(path, format_version=np.array(9), times=np.arange(3.0), values=np.zeros(3))
    _refused(path, f"format_version 9 is not understood; this cgda-gym reads versions {readable[0]} "
                   f"(no format_version) to {readable[-1]}: upgrade cgda-gym to read it")


def test_a_generalization_of_no_features_saves_its_names_as_text_and_loads_back(tmp_path):
    gen = Generalization(np.zeros((2, 0)), [0.0, 1.0], 1.0, [])
    path = gen.save(tmp_path / "g.npz")
    with np.load(path) as stored:
        assert stored["names"].dtype.kind == "U"
    assert Generalization.load(path).names == ()


# ------------------------------------------------------------------ writing
@pytest.mark.parametrize("suffix", [".npz", ".csv", ".txt"])
def test_saving_creates_the_missing_parent_folders(tmp_path, suffix):
    traj = _two_features()
    back = FeatureTrajectory.load(traj.save(tmp_path / "a" / "b" / f"t{suffix}"))
    np.testing.assert_array_equal(back.values, traj.values)
    gen = Generalization(traj.values, [0.0, 0.25, 1.0], 2.0, traj.names)
    np.testing.assert_array_equal(Generalization.load(gen.save(tmp_path / "c" / "d" / "g.npz")).points,
                                  gen.points)


@pytest.mark.parametrize("suffix", [".csv", ".txt"])
@pytest.mark.parametrize("name", ["a b", "a,b"])
def test_a_name_holding_a_space_or_a_comma_is_refused_for_text_but_kept_in_npz(tmp_path, suffix, name):
    traj = _two_features((name, "y"))
    with pytest.raises(TrajectoryError, match=re.escape(f"feature names [{name!r}] cannot be written to "
                                                        "a text header")):
        traj.save(tmp_path / f"t{suffix}")
    assert FeatureTrajectory.load(traj.save(tmp_path / "t.npz")).names == (name, "y")


@pytest.mark.parametrize("suffix, sep", [(".csv", ","), (".txt", " "), (".log", " ")])
def test_text_is_written_with_the_suffixs_separator_a_time_header_and_17_significant_digits(
        tmp_path, suffix, sep):
    """A header ``time <names>``, then per sample the time and values in
    ``%.17g`` (exact when read back, a whole number without a point or an
    exponent, a lower-case ``e``)."""
    traj = _two_features()
    lines = traj.save(tmp_path / f"t{suffix}").read_text(encoding="utf-8").splitlines()
    assert lines[0] == sep.join(("time", *traj.names))
    rows = np.column_stack([traj.times, traj.values])
    assert lines[1:] == [sep.join(f"{v:.17g}" for v in row) for row in rows]
    assert lines[1].split(sep)[0] == "0" and "e-" in lines[1]


@pytest.fixture
def ascii_locale():
    """The C locale of LC_CTYPE, where open() without an encoding writes ASCII
    (like a Windows code page, it cannot hold every name), restored after."""
    before = locale.setlocale(locale.LC_CTYPE)
    locale.setlocale(locale.LC_CTYPE, "C")
    try:
        if codecs.lookup(locale.getpreferredencoding(False)).name == "utf-8":
            pytest.skip("open() writes UTF-8 here even in the C locale")
        yield
    finally:
        locale.setlocale(locale.LC_CTYPE, before)


@pytest.mark.parametrize("suffix", [".csv", ".txt"])
def test_names_beyond_ascii_are_written_as_utf8_whatever_the_locale_and_read_back(
        tmp_path, suffix, ascii_locale):
    traj = _two_features(("θ", "ångström"))
    path = traj.save(tmp_path / f"t{suffix}")
    header = path.read_bytes().decode("utf-8").splitlines()[0]
    assert header.split("," if suffix == ".csv" else " ") == ["time", *traj.names]
    assert FeatureTrajectory.load(path).names == traj.names
