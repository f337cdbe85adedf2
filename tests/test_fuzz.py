"""A fuzz harness over every reader of what a user hands us (issue 33).

Each test takes a seed file of ``tests/fuzz_corpus/`` (one small valid file
of each format, and a small run folder: ``make_corpus.py`` wrote them),
mutates a copy as hypothesis draws it (bytes flipped, cut, repeated or
inserted; a TOML or JSON value replaced by a value of any type; an ``.npz``
array replaced by one of any dtype and shape), and hands it to the reader.
The reader must either give a sound result (finite numbers) or refuse with
the error a user sees as one line (a ``ValueError`` or ``OSError``
naming the file); any other exception, a NaN let through or an example of
more than ``HANG_S`` seconds is a finding. ``cgda`` itself, in process,
must end with status 0 or 2, never 70 (its last line of defence: a bug).

The examples are drawn from a fixed seed (``derandomize``), so a run is
reproducible; the slow lane runs them (``make test-slow``).
"""

from __future__ import annotations

import io
import json
import shutil
import signal
import zipfile
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

pytestmark = pytest.mark.slow

CORPUS = Path(__file__).resolve().parent / "fuzz_corpus"
#: an example taking longer than this is a hang (generous: the machine is shared)
HANG_S = 60
SETTINGS = settings(max_examples=1000, deadline=None, database=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
#: what a reader may raise: the errors the command line shows as one line
REFUSED = (ValueError, OSError)


class Hang(BaseException):
    """Not an Exception: no reader's handler, nor cgda's last line of defence, may take it."""


@contextmanager
def no_hang():
    def alarm(signum, frame):
        raise Hang(f"an example took more than {HANG_S} s")
    previous = signal.signal(signal.SIGALRM, alarm)
    signal.alarm(HANG_S)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


def reads_or_refuses(read, *args):
    """``read(*args)``, or None when it refuses as it may."""
    with no_hang():
        try:
            return read(*args)
        except REFUSED:
            return None


# ------------------------------------------------------------------ mutations
#: one edit of a byte string: (kind, position as a share of the length, payload)
EDITS = st.tuples(st.sampled_from(["flip", "cut", "repeat", "insert", "truncate"]),
                  st.floats(0.0, 1.0), st.binary(min_size=1, max_size=16))


def mutated(data: bytes, edits) -> bytes:
    for kind, where, payload in edits:
        at = int(where * len(data))
        if kind == "flip" and data:
            at = min(at, len(data) - 1)
            data = data[:at] + bytes([data[at] ^ payload[0]]) + data[at + 1:]
        elif kind == "cut":
            data = data[:at] + data[at + len(payload):]
        elif kind == "repeat":
            data = data[:at] + data[at:at + 64] * (1 + payload[0] % 4) + data[at:]
        elif kind == "insert":
            data = data[:at] + payload + data[at:]
        else:
            data = data[:at]
    return data


#: any value a TOML or JSON document could hold, and some it should not
VALUES = st.recursive(
    st.none() | st.booleans() | st.integers(-2 ** 70, 2 ** 70)
    | st.floats(allow_nan=True, allow_infinity=True) | st.text(max_size=20)
    | st.sampled_from(["", "..", "/etc/passwd", "../../x.npz", "\x1b[2J", "wax", "teo", "nan"]),
    lambda children: st.lists(children, max_size=4) | st.dictionaries(st.text(max_size=8), children,
                                                                         max_size=4),
    max_leaves=8)


def replace_value(document, path_choice: int, value):
    """``document`` (parsed JSON or TOML) with one of its values (the
    ``path_choice``-th of a walk over it, modulo their count) replaced."""
    paths = []

    def walk(node, path):
        if isinstance(node, dict):
            for key, child in node.items():
                paths.append(path + (key,))
                walk(child, path + (key,))
        elif isinstance(node, list):
            for i, child in enumerate(node):
                paths.append(path + (i,))
                walk(child, path + (i,))
    walk(document, ())
    if not paths:
        return value
    *parents, last = paths[path_choice % len(paths)]
    node = document
    for key in parents:
        node = node[key]
    node[last] = value
    return document


def toml_of(document) -> str | None:
    """``document`` as TOML text, or None where TOML cannot hold it (null)."""
    from cgda_gym.core.toml_writer import toml_text

    def clean(v):
        if v is None:
            raise TypeError
        if isinstance(v, float) and not np.isfinite(v):
            return str(v).replace("inf", "inf").lower()   # TOML's inf, -inf and nan: as text
        if isinstance(v, dict):
            return {str(k): clean(x) for k, x in v.items()}
        if isinstance(v, list):
            return [clean(x) for x in v]
        return v
    try:
        if not isinstance(document, dict):
            return None
        return toml_text(clean(document))
    except (TypeError, ValueError):
        return None


def npz_with(path: Path, key_choice: int, array: np.ndarray) -> bytes:
    """The bytes of ``path``'s archive with one member replaced by ``array``
    (saved as numpy saves it: an object array pickled)."""
    with np.load(path, allow_pickle=False) as archive:
        arrays = {k: archive[k] for k in archive.files}
    keys = sorted(arrays)
    arrays[keys[key_choice % len(keys)]] = array
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    return buffer.getvalue()


ARRAYS = hnp.arrays(st.sampled_from([np.float64, np.float32, np.int64, np.bool_, np.uint8, "<U3", np.complex128]),
                    hnp.array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=6),
                    elements=None) | st.just(np.array([{"a": 1}], dtype=object))


def finite(values) -> bool:
    return bool(np.isfinite(np.asarray(values, dtype=np.float64)).all())


# ------------------------------------------------------------------ demonstrations
@SETTINGS
@given(name=st.sampled_from(["demo.csv", "demo.npz"]), edits=st.lists(EDITS, min_size=1, max_size=4))
def test_trajectory_files_read_or_refuse(tmp_path, name, edits):
    from cgda_gym.core.io import load_trajectory

    path = tmp_path / name
    path.write_bytes(mutated((CORPUS / name).read_bytes(), edits))
    traj = reads_or_refuses(load_trajectory, path)
    if traj is not None:
        assert finite(traj.values) and finite(traj.times) and len(traj.times) >= 1
        assert np.all(np.diff(traj.times) > 0)


@SETTINGS
@given(key=st.integers(0, 10), array=ARRAYS)
def test_trajectory_npz_arrays_read_or_refuse(tmp_path, key, array):
    from cgda_gym.core.io import load_trajectory

    path = tmp_path / "demo.npz"
    path.write_bytes(npz_with(CORPUS / "demo.npz", key, array))
    traj = reads_or_refuses(load_trajectory, path)
    if traj is not None:
        assert finite(traj.values) and finite(traj.times)


@SETTINGS
@given(key=st.integers(0, 20), array=ARRAYS, edits=st.lists(EDITS, max_size=2))
def test_generalization_files_read_or_refuse(tmp_path, key, array, edits):
    from cgda_gym.core.io import load_generalization

    path = tmp_path / "generalization.npz"
    path.write_bytes(mutated(npz_with(CORPUS / "generalization.npz", key, array), edits))
    gen = reads_or_refuses(load_generalization, path)
    if gen is not None:
        assert finite(gen.g(np.linspace(0.0, 1.0, 11)))


# ------------------------------------------------------------------ settings files
def _spec(path: Path):
    from cgda_gym.task.spec import ActionSpec

    spec = ActionSpec.load(path)
    spec.generalization, spec.human   # what it names is read too
    return spec


def _bench(path: Path):
    from cgda_gym.app.bench import plan
    from cgda_gym.app.bench.config import load_config

    return plan(load_config(path), path.parent / "out")


def _robot(path: Path):
    from cgda_gym.world.compose import compiled
    from cgda_gym.world.robot import load_robot

    robot = load_robot(path)
    return compiled(robot) if robot.composed else robot


READERS = {"spec.toml": _spec, "bench.toml": _bench, "robot.toml": _robot}


@SETTINGS
@given(name=st.sampled_from(sorted(READERS)), choice=st.integers(0, 100), value=VALUES,
       edits=st.lists(EDITS, max_size=2))
def test_toml_files_read_or_refuse(tmp_path, name, choice, value, edits):
    import tomllib

    for other in ("generalization.npz", "demo.npz"):
        shutil.copyfile(CORPUS / other, tmp_path / other)
    document = tomllib.loads((CORPUS / name).read_text(encoding="utf-8"))
    text = toml_of(replace_value(document, choice, value))
    data = (text if text is not None else (CORPUS / name).read_text(encoding="utf-8")).encode("utf-8")
    (tmp_path / name).write_bytes(mutated(data, edits))
    reads_or_refuses(READERS[name], tmp_path / name)


# ------------------------------------------------------------------ run folders and checkpoints
RUN_FILES = ("run.json", "result.json", "score.json", "executed.npz", "reference.npz", "human.npz",
             "checkpoint.npz")


def _run_folder(tmp_path: Path) -> Path:
    folder = tmp_path / "run"
    if folder.exists():
        shutil.rmtree(folder)
    shutil.copytree(CORPUS / "run", folder)
    return folder


@SETTINGS
@given(name=st.sampled_from(RUN_FILES), choice=st.integers(0, 200), value=VALUES, key=st.integers(0, 10),
       array=ARRAYS, edits=st.lists(EDITS, max_size=2))
def test_run_folders_score_or_refuse(tmp_path, capsys, name, choice, value, key, array, edits):
    """cgda score and cgda execute --resume on a run folder with one file
    changed: status 0 or 2, never an internal error, and nothing printed
    that could drive a terminal."""
    from cgda_gym.app.cli import main

    folder = _run_folder(tmp_path)
    path = folder / name
    if name.endswith(".json"):
        document = replace_value(json.loads(path.read_text(encoding="utf-8")), choice, value)
        data = json.dumps(document).encode("utf-8")
    else:
        data = npz_with(path, key, array)
    path.write_bytes(mutated(data, edits))
    with no_hang():
        for argv in (["score", str(folder)], ["execute", "--resume", str(folder)]):
            status = main(argv)
            out = capsys.readouterr()
            assert status in (0, 2), out.err[-2000:]
            assert "\x1b" not in out.out + out.err


@SETTINGS
@given(key=st.integers(0, 10), array=ARRAYS, edits=st.lists(EDITS, max_size=3))
def test_checkpoints_read_or_refuse(tmp_path, key, array, edits):
    from agents.checkpoint import read_checkpoint

    path = tmp_path / "checkpoint.npz"
    path.write_bytes(mutated(npz_with(CORPUS / "run" / "checkpoint.npz", key, array), edits))
    checkpoint = reads_or_refuses(read_checkpoint, path)
    if checkpoint is not None:
        assert all(finite(v) for v in checkpoint.values)


def test_the_corpus_is_valid():
    """Every seed is read as it is: the harness mutates valid files."""
    from cgda_gym.core.io import load_generalization, load_trajectory

    assert len(load_trajectory(CORPUS / "demo.csv").times) == 31
    assert len(load_trajectory(CORPUS / "demo.npz").times) == 31
    load_generalization(CORPUS / "generalization.npz")
    for name, read in READERS.items():
        assert read(CORPUS / name) is not None, name
    with zipfile.ZipFile(CORPUS / "run" / "checkpoint.npz") as archive:
        assert archive.namelist()
