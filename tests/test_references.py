import numpy as np
import pytest

from cgda_gym.task.demos import ACTIONS
from cgda_gym.task.references import build_reference, load_held_out, load_reference


@pytest.mark.parametrize("action", ACTIONS)
def test_shipped_references_are_what_the_code_builds(action):
    """If the demonstrator, camera or features change, rebuild the data files:
    python -m cgda_gym.task.references"""
    gen, held_out = build_reference(action)
    shipped, shipped_held_out = load_reference(action), load_held_out(action)
    np.testing.assert_allclose(shipped.points, gen.points, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(shipped.times, gen.times, rtol=1e-12)
    assert shipped.names == gen.names and shipped.n_demos == 6
    np.testing.assert_allclose(shipped_held_out.values, held_out.values, rtol=1e-12, atol=1e-12)


def test_missing_reference_says_how_to_rebuild():
    with pytest.raises(FileNotFoundError, match="python -m cgda_gym.task.references"):
        load_reference("juggle")
