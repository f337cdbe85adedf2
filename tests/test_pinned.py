"""CGDA-v0's episodes do not change: Gymnasium's rule that a change to a
registered id's reward, observation or dynamics gets a new version.

tests/pinned/cgda-v0.npz holds eleven episodes (the four actions, the scene
variants, another arm, the human objectives, a sparse reward, the Kinect's
noise), written by tests/pinned/make_pinned.py. Each is played again from the
same seed and actions and compared with tolerances that leave room for
floating-point differences between machines and MuJoCo releases (relative
1e-5) but not for a change of behaviour: a millimetre in the scene, a frame
more or less, or a reward defined otherwise moves these numbers by 1e-3 or
more.
"""

import json
import pathlib
import sys

import numpy as np
import pytest

PINNED = pathlib.Path(__file__).resolve().parent / "pinned"
sys.path.insert(0, str(PINNED))
from make_pinned import CASES, FORMAT_VERSION, OUT, episode  # noqa: E402

RTOL, ATOL = 1e-5, 1e-6


@pytest.fixture(scope="module")
def pinned():
    with np.load(OUT, allow_pickle=False) as data:
        arrays = {key: data[key] for key in data.files}
    header = json.loads(str(arrays.pop("header")))
    assert header["format_version"] == FORMAT_VERSION and header["id"] == "CGDA-v0"
    assert [tuple(c[:1]) for c in header["cases"]] == [(c[0],) for c in CASES]
    return arrays


@pytest.mark.parametrize("name, kwargs, seed", CASES, ids=[c[0] for c in CASES])
def test_an_episode_of_cgda_v0_is_the_pinned_one(pinned, name, kwargs, seed):
    got = episode(kwargs, seed)
    for key in ("actions", "observations", "rewards", "objectives"):
        want = pinned[f"{name}/{key}"]
        assert got[key].shape == want.shape, f"{name}: {key} has shape {got[key].shape}, pinned {want.shape}"
        np.testing.assert_allclose(got[key], want, rtol=RTOL, atol=ATOL, err_msg=f"{name}: {key}")


def test_the_pinned_tolerance_sees_a_change_of_behaviour():
    """The camera at 9 frames per second instead of 10 moves the rewards
    far outside the tolerance (by more than 1e-3)."""
    name, kwargs, seed = CASES[2]
    base = episode(kwargs, seed)
    slower = episode({**kwargs, "sample_rate": 9.0}, seed)
    assert not np.allclose(slower["rewards"], base["rewards"], rtol=RTOL, atol=ATOL)
    assert np.max(np.abs(slower["rewards"] - base["rewards"])) > 1e-3
