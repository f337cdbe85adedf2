"""cgda_gym.core.io: format versions, fingerprints, and clear errors for bad files."""

import re
import zipfile
from pathlib import Path

import numpy as np
import pytest

from cgda_gym import FeatureTrajectory, Generalization, TrajectoryError, generalize
from cgda_gym.core import io

REFERENCES = Path(__file__).resolve().parents[1] / "assets" / "references"


def traj(n=6):
    rng = np.random.default_rng(0)
    return FeatureTrajectory(np.arange(n) * 0.5, rng.normal(size=(n, 2)), ["x", "y"])


def gen_of(seed=0, **kwargs):
    rng = np.random.default_rng(seed)
    demos = [FeatureTrajectory(np.sort(rng.uniform(0, 10, 40)), rng.normal(size=(40, 2)), ["x", "y"])
             for _ in range(3)]
    return generalize(demos, n_intervals=5, **kwargs)


def npz(path, **arrays):
    np.savez(path, **arrays)
    return path


# --------------------------------------------------------------- the functions
def test_functions_match_the_methods(tmp_path):
    t = traj()
    path = io.save_trajectory(t, tmp_path / "t.npz")
    for back in (io.load_trajectory(path), FeatureTrajectory.load(path)):
        np.testing.assert_array_equal(back.values, t.values)
        assert back.names == t.names
    g = gen_of()
    back = io.load_generalization(io.save_generalization(g, tmp_path / "g.npz"))
    np.testing.assert_array_equal(back.points, g.points)
    assert io.fingerprint(back) == io.fingerprint(Generalization.load(g.save(tmp_path / "h.npz")))


def test_io_is_imported_lazily():
    import subprocess
    import sys
    code = ("import sys, cgda_gym.core.trajectory, cgda_gym.core.generalization; "
            "assert 'cgda_gym.core.io' not in sys.modules")
    subprocess.run([sys.executable, "-c", code], check=True)


# ------------------------------------------------------------- format versions
def test_writers_stamp_format_version(tmp_path):
    for path in (traj().save(tmp_path / "t.npz"), gen_of().save(tmp_path / "g.npz")):
        with np.load(path, allow_pickle=False) as f:
            assert f["format_version"].dtype.kind == "i" and int(f["format_version"]) == 1


@pytest.mark.parametrize("name", sorted(p.name for p in REFERENCES.glob("*.npz")))
@pytest.mark.parametrize("legacy", [False, True])
def test_shipped_files_load_bit_for_bit_also_as_legacy_version_0(name, legacy, tmp_path):
    with np.load(REFERENCES / name, allow_pickle=False) as f:
        raw = {k: f[k] for k in f.files}
    assert int(raw.pop("format_version")) == 1
    path = REFERENCES / name
    if legacy:  # the same content as cgda-gym 0.1 wrote it: no format_version
        path = tmp_path / name
        np.savez(path, **raw)
    if "points" in raw:
        g = io.load_generalization(path)
        assert g.points.tobytes() == raw["points"].tobytes()
        assert g.times.tobytes() == raw["times"].tobytes()
        assert g.duration == float(raw["duration"]) and g.kernel == str(raw["kernel"])
        assert g.names == tuple(raw["names"].tolist())
    else:
        t = io.load_trajectory(path)
        assert t.times.tobytes() == raw["times"].tobytes()
        assert t.values.tobytes() == raw["values"].tobytes()
        assert t.names == tuple(raw["names"].tolist())


def test_legacy_generalization_without_optional_keys(tmp_path):
    g = gen_of()
    path = npz(tmp_path / "old.npz", points=g.points, times=g.times, duration=g.duration,
               names=np.array(g.names), kernel="linear")
    back = io.load_generalization(path)
    assert back.n_demos == 0 and back.extrapolation == "clamp"


@pytest.mark.parametrize("kind", ["trajectory", "generalization"])
def test_newer_version_is_refused(tmp_path, kind):
    path = tmp_path / "new.npz"
    (traj() if kind == "trajectory" else gen_of()).save(path)
    with np.load(path) as f:
        arrays = {k: f[k] for k in f.files}
    npz(path, **{**arrays, "format_version": np.array(2)})
    load = io.load_trajectory if kind == "trajectory" else io.load_generalization
    with pytest.raises(ValueError, match=r"format_version 2 is not understood; this cgda-gym "
                                         r"reads versions 0 \(no format_version\) to 1") as info:
        load(path)
    assert str(path) in str(info.value)


def test_format_version_must_be_an_integer(tmp_path):
    path = npz(tmp_path / "t.npz", times=traj().times, values=traj().values,
               format_version=np.array(1.0))
    with pytest.raises(TrajectoryError, match="'format_version' has dtype float64, not integers"):
        io.load_trajectory(path)


# ---------------------------------------------------------------- fingerprint
def test_fingerprint_is_stable_across_save_load_and_kernels_matter(tmp_path):
    g = gen_of()
    fp = io.fingerprint(g)
    assert len(fp) == 64 and int(fp, 16) >= 0
    assert io.fingerprint(Generalization.load(g.save(tmp_path / "g.npz"))) == fp
    assert io.fingerprint(gen_of()) == fp
    # n_demos is information only; settings that change g(tau) change the digest
    assert io.fingerprint(Generalization(g.points, g.times, g.duration, g.names, n_demos=99)) == fp
    assert io.fingerprint(gen_of(kernel="cubic")) != fp
    assert io.fingerprint(gen_of(extrapolation="rbf")) != fp
    assert io.fingerprint(Generalization(g.points, g.times, g.duration * 2, g.names)) != fp
    assert io.fingerprint(Generalization(g.points, g.times, g.duration, ["x", "z"])) != fp


def test_fingerprint_changes_when_a_point_changes():
    g = gen_of()
    points = g.points.copy()
    points[2, 1] = np.nextafter(points[2, 1], np.inf)
    assert io.fingerprint(Generalization(points, g.times, g.duration, g.names)) != io.fingerprint(g)


def test_fingerprint_is_pinned():
    """The encoding is fixed: a hand-made generalization has this digest on
    every machine and numpy version (change it only with a new encoding)."""
    g = Generalization([[0.0, 1.0], [-0.0, 2.5], [3.0, 4.0]], [0.1, 0.5, 0.9], 2.0, ["a", "b"])
    assert io.fingerprint(g) == PINNED
    assert io.fingerprint(Generalization(g.points + 0.0, g.times, 2.0, ["a", "b"])) == PINNED


PINNED = "a942ae9cccde016eb15b4c63c812a80cef3c5d643346d5555761cf4a902e27e8"


# ----------------------------------------------------------------- bad files
def test_headerless_csv_with_a_bad_first_cell(tmp_path):
    """Used to become a header: the first sample lost and the features renamed."""
    path = tmp_path / "bad.csv"
    path.write_text("0,1,oops\n1,2,3\n2,3,4\n")
    with pytest.raises(TrajectoryError, match=r"bad.csv, line 1, column 2: not a "
                                              r"number \(the first line mixes numbers and text"):
        io.load_trajectory(path)


def test_a_header_of_names_still_reads(tmp_path):
    path = tmp_path / "h.csv"
    path.write_text("time,x,y\n0,1,2\n1,2,3\n")
    t = io.load_trajectory(path)
    assert t.names == ("x", "y") and len(t) == 2


def test_text_names_that_would_not_read_back_are_refused(tmp_path):
    t = FeatureTrajectory([0, 1], [[1, 2], [3, 4]], ["x", "2"])
    with pytest.raises(TrajectoryError, match=r"names \['2'\] cannot be written to a text header"):
        t.save(tmp_path / "t.csv")
    assert FeatureTrajectory.load(t.save(tmp_path / "t.npz")).names == ("x", "2")


@pytest.mark.parametrize("content", [bytes(range(1, 256)) * 4, b"\x89PNG\r\n\x1a\n\x00\x00\x00"])
def test_binary_file_as_csv(tmp_path, content):
    path = tmp_path / "image.csv"
    path.write_bytes(content)
    with pytest.raises(TrajectoryError, match=r"image.csv: not UTF-8 text: .*offset \d+"):
        io.load_trajectory(path)


def test_latin1_csv(tmp_path):
    path = tmp_path / "latin.csv"
    path.write_bytes("time,caf\u00e9\n0,1\n1,2\n".encode("latin-1"))
    with pytest.raises(TrajectoryError) as info:
        io.load_trajectory(path)
    assert str(info.value) == (f"{path}: not UTF-8 text: byte 0xe9 at offset 8 (line 1) does "
                               "not decode; a binary file, or text in another encoding such as "
                               "Latin-1 (convert it to UTF-8)")


def test_utf8_byte_order_mark_is_dropped(tmp_path):
    path = tmp_path / "bom.csv"
    path.write_bytes(b"\xef\xbb\xbftime,x\n0,1\n1,2\n")
    assert io.load_trajectory(path).names == ("x",)


@pytest.mark.parametrize("text, message", [
    ("time,x\n0,1\n1,1e400\n", r"line 3, column 1: '1e400' overflows float64"),
    ("time,x\n0,1\n-1e999,2\n", r"line 3, column 0: '-1e999' overflows float64"),
    ("time,x,y\n0,1,2\n1,2,inf\n", r"line 3: value of feature 1 is inf \(column 2\)"),
    ("x,time\n1,0\n2,nan\n", r"line 3: time is nan \(column 1\)"),
])
def test_non_finite_values_name_line_and_column(tmp_path, text, message):
    path = tmp_path / "big.csv"
    path.write_text(text)
    with pytest.raises(TrajectoryError, match=message) as info:
        io.load_trajectory(path)
    assert str(info.value).startswith(f"{path}, line 3")


def test_non_finite_values_in_unused_columns_are_ignored(tmp_path):
    path = tmp_path / "log.txt"
    path.write_text("0 nan 1\n1 1e400 2\n")
    assert io.load_trajectory(path, columns=[2]).n_features == 1


@pytest.mark.parametrize("content", [
    b"",
    np.random.default_rng(0).bytes(300),
    b"PK\x03\x04" + np.random.default_rng(1).bytes(300),
    "truncated",
])
@pytest.mark.parametrize("kind", ["trajectory", "generalization"])
def test_corrupt_npz(tmp_path, content, kind):
    path = tmp_path / "broken.npz"
    if content == "truncated":
        (traj() if kind == "trajectory" else gen_of()).save(path)
        data = path.read_bytes()
        content = data[: len(data) // 2]
    path.write_bytes(content)
    load = io.load_trajectory if kind == "trajectory" else io.load_generalization
    with pytest.raises(ValueError, match="not a readable .npz archive") as info:
        load(path)
    assert str(path) in str(info.value)
    if kind == "trajectory":
        assert isinstance(info.value, TrajectoryError)


def test_npy_file_named_npz(tmp_path):
    path = tmp_path / "a.npz"
    with open(path, "wb") as f:
        np.save(f, np.zeros(3))
    with pytest.raises(TrajectoryError, match=r"a.npz: not a readable .npz archive \(it does not "
                                              r"begin like a zip file\)"):
        io.load_trajectory(path)


def test_complex_values_are_refused(tmp_path):
    path = npz(tmp_path / "c.npz", times=np.arange(3.0), values=np.ones((3, 2)) * (1 + 2j))
    with pytest.raises(TrajectoryError, match=r"c.npz: array 'values' is complex \(complex128\); "
                                              r"only real numbers are accepted"):
        io.load_trajectory(path)
    g = gen_of()
    path = npz(tmp_path / "g.npz", points=g.points.astype(complex), times=g.times,
               duration=g.duration, names=np.array(g.names), kernel="linear")
    with pytest.raises(ValueError, match=r"g.npz: array 'points' is complex"):
        io.load_generalization(path)


def test_object_arrays_are_refused(tmp_path):
    path = tmp_path / "o.npz"
    np.savez(path, times=np.arange(3.0), values=np.array([[1.0], [2.0], [None]], dtype=object))
    with pytest.raises(TrajectoryError, match=r"o.npz: array 'values' holds Python objects "
                                              r"\(dtype object\), which are refused"):
        io.load_trajectory(path)


def test_text_arrays_where_numbers_belong(tmp_path):
    path = npz(tmp_path / "s.npz", times=np.array(["0", "1"]), values=np.ones((2, 1)))
    with pytest.raises(TrajectoryError, match=r"array 'times' has dtype <U1, not real numbers"):
        io.load_trajectory(path)
    g = gen_of()
    path = npz(tmp_path / "g.npz", points=g.points, times=g.times, duration=g.duration,
               names=np.array(g.names), kernel=np.array(["linear", "cubic"]))
    with pytest.raises(ValueError, match=r"g.npz: 'kernel' must be one string of text"):
        io.load_generalization(path)


def test_invalid_generalization_content_names_the_file(tmp_path):
    g = gen_of()
    path = npz(tmp_path / "g.npz", points=g.points, times=g.times[::-1], duration=g.duration,
               names=np.array(g.names), kernel="linear")
    with pytest.raises(ValueError, match=r"g.npz: a generalization's times must increase"):
        io.load_generalization(path)
    path = npz(tmp_path / "t.npz", times=np.arange(3.0), values=np.ones((3, 1)))
    with pytest.raises(ValueError, match=r"t.npz: not a saved Generalization \(missing"):
        io.load_generalization(path)


def test_npz_non_finite_names_the_sample(tmp_path):
    path = npz(tmp_path / "n.npz", times=np.arange(3.0), values=np.array([1.0, np.inf, 2.0]))
    with pytest.raises(TrajectoryError, match=r"n.npz, sample 1: value of feature 0 is inf"):
        io.load_trajectory(path)


def test_zip_that_is_not_numpy(tmp_path):
    path = tmp_path / "z.npz"
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("times.npy", b"not an array at all")
        z.writestr("values.npy", b"nope")
    with pytest.raises(TrajectoryError, match=r"z.npz: 'times' is not a NumPy array \(the "
                                              r"archive holds other data under that name\)"):
        io.load_trajectory(path)


def test_a_binary_or_odd_field_is_placed_by_line_and_shown_cut_at_40_characters(tmp_path):
    """The NUL byte's line counts every newline before it, the first one
    too; a field that is not a number is quoted whole up to 40 characters
    and cut with '...' past them."""
    path = tmp_path / "nul.csv"
    path.write_bytes(b"\n0 1\n2\x003\n")
    with pytest.raises(TrajectoryError, match=r"^.*nul.csv: not UTF-8 text: a binary file "
                                              r"\(NUL byte at offset 6, line 3\)$"):
        io.load_trajectory(path)
    for field, shown in (("a" * 40, repr("a" * 40)), ("b" * 41, repr("b" * 40 + "..."))):
        path = tmp_path / "odd.csv"
        path.write_text(f"time,x\n0,1\n1,{field}\n")
        with pytest.raises(TrajectoryError) as info:
            io.load_trajectory(path)
        assert str(info.value) == f"{path}, line 3, column 1: {shown} is not a number (columns count from 0)"


@pytest.mark.parametrize("arrays, message", [
    ({"times": np.arange(3.0)}, "missing arrays ['values'] (it holds ['times'])"),
    ({"times": np.zeros((3, 1)), "values": np.zeros((3, 1))},
     "array 'times' has 2 dimensions (shape (3, 1)); it must have 1"),
    ({"times": np.arange(3.0), "values": np.zeros((3, 1, 1))},
     "array 'values' has 3 dimensions (shape (3, 1, 1)); it must have 1 or 2"),
    ({"times": np.array([True, False]), "values": np.zeros(2)}, "array 'times' has dtype bool, not real numbers"),
    ({"times": np.arange(2.0), "values": np.array([True, False])}, "array 'values' has dtype bool, not real numbers"),
    ({"times": np.arange(2.0), "values": np.zeros((2, 3)), "names": np.array(["a", "b"])},
     "2 names for 3 columns of values"),
    ({"times": np.arange(2.0), "values": np.zeros((2, 2)), "names": np.array([1, 2])},
     "'names' must be a 1-D array of text, got int64 of shape (2,)"),
])
def test_a_bad_trajectory_archive_is_named_with_what_is_wrong(tmp_path, arrays, message):
    path = tmp_path / "bad.npz"
    np.savez(path, **arrays)
    with pytest.raises(TrajectoryError) as info:
        io.load_trajectory(path)
    assert str(info.value) == f"{path}: {message}"


def test_an_archive_reads_with_default_names_chosen_columns_and_limits(tmp_path, monkeypatch):
    """Without names the columns are f0, f1, ...; columns pick by those names
    (an unknown one is refused naming the file), names= renames; one column
    stored 1-D is one feature; the limits on samples and features apply."""
    import cgda_gym.limits as limits

    path = tmp_path / "plain.npz"
    np.savez(path, times=np.arange(3.0), values=np.arange(6.0).reshape(3, 2))
    loaded = io.load_trajectory(path)
    assert loaded.names == ("f0", "f1") and loaded.source == str(path)
    picked = io.load_trajectory(path, columns=["f1"], names=["speed"])
    assert picked.names == ("speed",) and picked.values[:, 0].tolist() == [1.0, 3.0, 5.0]
    with pytest.raises(KeyError, match=re.escape(f"{path}: no feature named 'g'; it has ('f0', 'f1')")):
        io.load_trajectory(path, columns=["g"])
    single = tmp_path / "single.npz"
    np.savez(single, times=np.arange(3.0), values=np.arange(3.0))
    assert io.load_trajectory(single).values.shape == (3, 1)
    monkeypatch.setattr(limits, "MAX_FEATURES", 1)
    with pytest.raises(TrajectoryError) as info:
        io.load_trajectory(path)
    assert str(info.value) == f"{path}: 2 features, more than the 1 cgda-gym reads (cgda_gym.limits.MAX_FEATURES)"
    monkeypatch.setattr(limits, "MAX_TRAJECTORY_SAMPLES", 2)
    with pytest.raises(TrajectoryError) as info:
        io.load_trajectory(single)
    assert str(info.value) == (f"{single}: 3 samples, more than the 2 cgda-gym reads "
                               "(cgda_gym.limits.MAX_TRAJECTORY_SAMPLES)")


def test_load_trajectory_passes_on_time_column_names_and_delimiter(tmp_path):
    path = tmp_path / "semi.txt"
    path.write_text("1;2;0\n3;4;0.5\n")
    loaded = io.load_trajectory(path, time_column=2, columns=[0], names=["p"], delimiter=";")
    assert loaded.times.tolist() == [0.0, 0.5] and loaded.values[:, 0].tolist() == [1.0, 3.0]
    assert loaded.names == ("p",)


def _broken_generalization(tmp_path, **changes):
    """A saved generalization's arrays with ``changes`` (None: left out)."""
    with np.load(gen_of().save(tmp_path / "good.npz")) as data:
        arrays = {k: data[k] for k in data.files}
    arrays.update(changes)
    path = tmp_path / "bad.npz"
    np.savez(path, **{k: v for k, v in arrays.items() if v is not None})
    return path


@pytest.mark.parametrize("changes, message", [
    ({"points": np.zeros(4)}, "array 'points' has 1 dimensions (shape (4,)); it must have 2"),
    ({"points": np.zeros((4, 2), dtype=bool)}, "array 'points' has dtype bool, not real numbers"),
    ({"times": np.zeros((4, 1))}, "array 'times' has 2 dimensions (shape (4, 1)); it must have 1"),
    ({"times": np.zeros(4, dtype=bool)}, "array 'times' has dtype bool, not real numbers"),
    ({"duration": np.zeros(2)}, "'duration' must hold one number, got shape (2,)"),
    ({"names": np.array([1, 2])}, "'names' must be a 1-D array of text, got int64 of shape (2,)"),
    ({"kernel": np.array(["linear"])}, "'kernel' must be one string of text, got <U6 of shape (1,)"),
    ({"n_demos": np.array(2.5)}, "array 'n_demos' has dtype float64, not integers"),
    ({"extrapolation": np.array(1)}, "'extrapolation' must be one string of text, got int64 of shape ()"),
    ({"demo_discrepancies": np.array(["a"])}, "array 'demo_discrepancies' has dtype <U1, not real numbers"),
])
def test_a_bad_generalization_archive_is_named_with_what_is_wrong(tmp_path, changes, message):
    path = _broken_generalization(tmp_path, **changes)
    with pytest.raises(ValueError) as info:
        io.load_generalization(path)
    assert str(info.value) == f"{path}: {message}"


def test_a_generalization_file_is_bounded_and_must_be_a_file(tmp_path, monkeypatch):
    import cgda_gym.limits as limits

    path = _broken_generalization(tmp_path)
    points = len(np.load(path)["points"])
    gen = io.load_generalization(path)
    assert gen.extrapolation == "clamp" and gen.n_demos == gen_of().n_demos
    plain = _broken_generalization(tmp_path, n_demos=None, extrapolation=None, demo_discrepancies=None)
    assert (io.load_generalization(plain).n_demos, io.load_generalization(plain).demo_discrepancies) == (0, None)
    monkeypatch.setattr(limits, "MAX_FEATURES", 1)
    with pytest.raises(ValueError) as info:
        io.load_generalization(path)
    assert str(info.value) == f"{path}: 2 features, more than the 1 cgda-gym reads (cgda_gym.limits.MAX_FEATURES)"
    monkeypatch.setattr(limits, "MAX_REFERENCE_POINTS", points - 1)
    with pytest.raises(ValueError) as info:
        io.load_generalization(path)
    assert str(info.value) == (f"{path}: {points} points K, more than the {points - 1} cgda-gym reads "
                               "(cgda_gym.limits.MAX_REFERENCE_POINTS)")
    with pytest.raises(FileNotFoundError) as info:
        io.load_generalization(tmp_path / "none.npz")
    assert str(info.value) == f"{tmp_path / 'none.npz'}: no such generalization file"
    with pytest.raises(ValueError) as info:
        io.load_generalization(tmp_path)
    assert str(info.value) == f"{tmp_path}: is a folder, not a generalization file"

