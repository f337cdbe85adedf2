import mujoco
import numpy as np
import pytest

from cgda_gym.world.scene import load_model as load_scene
from cgda_gym.world.paint import PAINT_RGBA, Painter


@pytest.fixture
def world():
    model = load_scene()
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    return model, data, Painter(model)


def tile_top(model, data, painter, k):
    g = painter.tiles[k]
    return data.geom_xpos[g] + np.array([0, 0, model.geom_size[g, 2]])


def test_canvas_has_a_grid_of_tiles(world):
    model, data, painter = world
    assert len(painter.tiles) == 48
    centres = data.geom_xpos[painter.tiles]
    assert np.allclose(centres[:, 2], centres[0, 2])
    assert len(np.unique(np.round(centres[:, 0], 6))) == 8
    assert len(np.unique(np.round(centres[:, 1], 6))) == 6
    assert painter.fraction == 0.0


def test_touching_paints_only_the_tiles_under_the_tip(world):
    model, data, painter = world
    tip = tile_top(model, data, painter, 10) + [0, 0, 0.002]
    assert painter.touch(data, tip) == 1
    assert painter.painted[10] and painter.painted.sum() == 1
    np.testing.assert_allclose(model.geom_rgba[painter.tiles[10]], PAINT_RGBA, atol=1e-6)
    assert painter.touch(data, tip) == 0  # already painted
    # halfway between two tiles of a row (2 cm apart), a 1.2 cm brush paints both
    a, b = tile_top(model, data, painter, 20), tile_top(model, data, painter, 21)
    assert painter.touch(data, (a + b) / 2 + [0, 0, 0.001]) == 2


def test_no_paint_from_above_the_contact_height(world):
    model, data, painter = world
    tip = tile_top(model, data, painter, 5) + [0, 0, 0.02]
    assert painter.touch(data, tip) == 0 and painter.fraction == 0.0


def test_reset_cleans_every_tile(world):
    model, data, painter = world
    clean = model.geom_rgba[painter.tiles].copy()
    for k in range(0, 48, 3):
        painter.touch(data, tile_top(model, data, painter, k))
    assert painter.fraction == pytest.approx(16 / 48)
    painter.reset()
    assert painter.fraction == 0.0
    np.testing.assert_array_equal(model.geom_rgba[painter.tiles], clean)


def test_unknown_canvas():
    with pytest.raises(ValueError, match="no canvas body named 'easel'"):
        Painter(load_scene(), canvas="easel")
