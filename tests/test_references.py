import numpy as np
import pytest

from cgda_gym import get_action
from cgda_gym.task.actions import BUILTIN
from cgda_gym.task.references import build_reference

ACTIONS = tuple(spec.name for spec in BUILTIN)


@pytest.mark.parametrize("action", ACTIONS)
def test_shipped_references_are_what_the_code_builds(action):
    """If the demonstrator, camera or features change, rebuild the data files:
    python -m cgda_gym.task.references"""
    gen, held_out = build_reference(action)
    shipped, shipped_held_out = get_action(action).generalization, get_action(action).human
    np.testing.assert_allclose(shipped.points, gen.points, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(shipped.times, gen.times, rtol=1e-12)
    assert shipped.names == gen.names and shipped.n_demos == 6
    np.testing.assert_allclose(shipped_held_out.values, held_out.values, rtol=1e-12, atol=1e-12)


def test_unknown_action_and_missing_reference_say_what_is_wrong(tmp_path):
    with pytest.raises(ValueError, match="action must be one of .*wax"):
        get_action("juggle")
    spec = get_action("wax").with_options(name="lost", reference=str(tmp_path / "gone.npz"))
    with pytest.raises((FileNotFoundError, ValueError), match="gone.npz"):
        spec.generalization
