"""agents.snapshot: an agent's state as data, and what it refuses."""

import io
import json
import zipfile

import numpy as np
import pytest

from agents.snapshot import SNAPSHOT_FORMAT_VERSION, pack, unpack

STATE = {"counters": {"steps": 12, "rate": 0.5, "done": False, "name": "sac", "none": None},
         "weights": {"w": np.arange(6, dtype=np.float32).reshape(2, 3), "b": np.zeros(0)},
         "rng": {"key": np.arange(4, dtype=np.uint32), "big": 2 ** 100 + 1},
         "list": [np.ones(2, dtype=np.int64), [1, 2], {"x": np.array(3.5)}]}


def test_a_state_comes_back_as_it_was_with_its_dtypes():
    header, back = unpack(pack(STATE, {"agent": "a:B", "tells": 3}), "s.npz")
    assert header == {"agent": "a:B", "tells": 3, "format_version": SNAPSHOT_FORMAT_VERSION}
    assert back["counters"] == STATE["counters"] and back["rng"]["big"] == 2 ** 100 + 1
    for got, want in ((back["weights"]["w"], STATE["weights"]["w"]), (back["rng"]["key"], STATE["rng"]["key"]),
                      (back["list"][0], STATE["list"][0]), (back["list"][2]["x"], STATE["list"][2]["x"])):
        assert got.dtype == want.dtype and got.shape == want.shape
        np.testing.assert_array_equal(got, want)
    assert back["list"][1] == [1, 2] and back["weights"]["b"].shape == (0,)


@pytest.mark.parametrize("state, match", [
    ({"x": object()}, r"state.x: a object is not data"),
    ({"x": np.array(["a"], dtype=object)}, r"state.x: an array of object is not data"),
    ({"x": [1.0, float("nan")]}, r"state.x\[1\]: nan is not a finite number"),
    ({1: 2}, "mapping keys must be strings"),
    ({"__array__": "a0"}, "mapping keys must be strings other than '__array__'"),
])
def test_what_is_not_data_is_refused_with_its_place(state, match):
    with pytest.raises(ValueError, match=match):
        pack(state, {})


def _archive(**arrays) -> bytes:
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    return buffer.getvalue()


def test_a_damaged_or_foreign_archive_is_refused_by_name():
    data = pack(STATE, {})
    with pytest.raises(ValueError, match="s.npz: not a state archive"):
        unpack(b"\x80\x04pickle", "s.npz")
    with pytest.raises(ValueError, match="s.npz: not a readable state archive"):
        unpack(data[: len(data) // 2], "s.npz")
    with pytest.raises(ValueError, match=r"holds Python objects \(dtype object\), which are refused"):
        unpack(_archive(header=np.array("{}"), a0=np.array([{"x": 1}], dtype=object)), "s.npz")
    with pytest.raises(ValueError, match="format_version 7; this cgda-gym reads state files of version 1"):
        unpack(_archive(header=np.array(json.dumps({"format_version": 7}))), "s.npz")
    with pytest.raises(ValueError, match="no JSON 'header'"):
        unpack(_archive(a0=np.zeros(2)), "s.npz")
    wrong = {"format_version": 1, "state": {"w": {"__array__": "a9"}}}
    with pytest.raises(ValueError, match="state.w names array 'a9'"):
        unpack(_archive(header=np.array(json.dumps(wrong)), a0=np.zeros(2)), "s.npz")
    extra = {"format_version": 1, "state": {}}
    with pytest.raises(ValueError, match=r"arrays \['a0'\] are not in the header"):
        unpack(_archive(header=np.array(json.dumps(extra)), a0=np.zeros(2)), "s.npz")
    assert zipfile.is_zipfile(io.BytesIO(data))
