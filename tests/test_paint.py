"""Spray painting: where the spray lands, how it fades, what hides a tile,
what the camera then sees, and PAINT executed on the held-still object."""

import colorsys

import mujoco
import numpy as np
import pytest

from cgda_gym.world.camera import DepthCamera
from cgda_gym.world.features import ObjectSensor
from cgda_gym.world.paint import PAINT_RGBA, Painter, SprayNozzle
from cgda_gym.world.scene import Scene


@pytest.fixture
def world():
    scene = Scene()
    scene.reset()
    return scene, Painter(scene.model)


def top(scene):
    """(centre of the object's top face, its outward normal)."""
    d, obj = scene.data, scene.model.body("object").id
    rot = d.xmat[obj].reshape(3, 3)
    return d.xpos[obj] + 0.0205 * rot[:, 2], rot[:, 2]


def test_the_object_carries_tiles_on_the_faces_the_camera_sees(world):
    scene, painter = world
    assert len(painter.tiles) == 36 and painter.fraction == 0.0
    names = [scene.model.geom(g).name for g in painter.tiles]
    assert sum(n.startswith("paint_top") for n in names) == 24
    assert sum(n.startswith("paint_side") for n in names) == 12
    assert (scene.model.geom_contype[painter.tiles] == 0).all()


def test_a_spot_under_the_nozzle_fading_with_angle_and_distance(world):
    scene, painter = world
    centre, normal = top(scene)
    painter.spray(scene.data, centre + 0.1 * normal, -normal, dt=1.0)
    near = painter.deposit.copy()
    hit = near > 0
    assert 0 < hit.sum() < len(near)  # a spot, not the whole object
    assert near.argmax() in np.argsort(np.linalg.norm(scene.data.geom_xpos[painter.tiles] - centre, axis=1))[:4]
    far = Painter(scene.model)
    far.spray(scene.data, centre + 0.3 * normal, -normal, dt=1.0)
    assert 0 < far.deposit.max() < near.max() / 4        # about 1/r^2 further away
    assert (far.deposit > 0).sum() >= hit.sum()           # and a wider spot
    away = Painter(scene.model)
    assert away.spray(scene.data, centre + 0.1 * normal, normal, dt=1.0) == 0.0  # pointing away


def test_colour_blends_towards_the_paint_and_reset_cleans(world):
    scene, painter = world
    centre, normal = top(scene)
    clean = scene.model.geom_rgba[painter.tiles].copy()
    for _ in range(200):
        painter.spray(scene.data, centre + 0.08 * normal, -normal, dt=0.1)
    k = painter.deposit.argmax()
    np.testing.assert_allclose(scene.model.geom_rgba[painter.tiles[k]], PAINT_RGBA, atol=0.02)
    assert painter.coverage.max() > 0.98 and (painter.coverage <= 1.0).all()
    painter.reset()
    np.testing.assert_array_equal(scene.model.geom_rgba[painter.tiles], clean)
    assert painter.fraction == 0.0


def test_a_tile_facing_the_nozzle_behind_an_occluder_gets_no_paint():
    """The same spray from above the top face: the tiles it paints in the
    open get none once a box stands between the nozzle and them (the
    'blocked' variant's box, moved there)."""
    scene = Scene(variant="blocked")
    scene.reset()
    centre, normal = top(scene)
    nozzle = centre + 0.12 * normal
    open_air = Painter(scene.model)
    open_air.spray(scene.data, nozzle, -normal, dt=1.0)
    painted = open_air.deposit > 0
    assert painted.sum() >= 4                      # the spray reaches the top face in the open
    model = scene.model        # the box, made a 10 x 10 x 1 cm plate halfway between them
    plate = model.geom("obstacle_block").id
    model.geom_size[plate] = (0.05, 0.05, 0.005)
    model.geom_rbound[plate] = float(np.linalg.norm(model.geom_size[plate]))
    model.body_pos[model.body("obstacle_block").id] = centre + 0.06 * normal
    mujoco.mj_kinematics(model, scene.data)
    shielded = Painter(scene.model)
    shielded.spray(scene.data, nozzle, -normal, dt=1.0)
    assert (shielded.deposit[painted] == 0).all()  # what faced the nozzle is hidden now
    assert shielded.deposit.sum() == 0.0


def test_the_camera_sees_the_hue_move_towards_blue(world):
    scene, painter = world
    camera = DepthCamera(scene.model, "kinect", 160, 120)
    sensor = ObjectSensor(camera, "object", ["hue", "saturation", "value"])
    before, _ = sensor.observe(scene.data)
    centre, normal = top(scene)
    for _ in range(50):
        painter.spray(scene.data, centre + 0.1 * normal, -normal, dt=0.2)
    after, _ = sensor.observe(scene.data)
    hue_blue = 360 * colorsys.rgb_to_hsv(*PAINT_RGBA[:3])[0]
    assert 120 < before[0] < 130 and before[0] + 20 < after[0] < hue_blue


def test_bad_nozzles_and_bodies_are_refused(world):
    scene, _ = world
    with pytest.raises(ValueError, match="cone must be a positive number"):
        SprayNozzle(cone=0)
    with pytest.raises(ValueError, match="no paint tiles"):
        Painter(scene.model, body="table")
    with pytest.raises(ValueError, match="no body named"):
        Painter(scene.model, body="easel")


def test_paint_starts_with_the_nozzle_where_the_demonstrators_can_is():
    """PAINT's start pose puts the nozzle SPRAY_DISTANCE from the object's
    centre along the tilted normal (to 1 mm), aimed at the centre (to 1 degree)."""
    from cgda_gym.task.actions import PAINT, PAINT_PLACE, SPRAY_DISTANCE, spray_axes
    scene = Scene()
    scene.start(PAINT.start)
    mujoco.mj_forward(scene.model, scene.data)
    _, out = spray_axes(scene)
    position, axis = scene.nozzle()
    assert np.linalg.norm(position - (np.asarray(PAINT_PLACE) + SPRAY_DISTANCE * out)) < 1e-3
    assert np.degrees(np.arccos(np.clip(axis @ -out, -1, 1))) < 1.0
    assert scene.data.ncon == 0 or all(  # the hand touches nothing at the start
        scene.data.contact[i].dist > 0 for i in range(scene.data.ncon))


def test_paint_episode_keeps_the_object_still_and_paints_it():
    """PAINT in CGDA-v0: the object is held still; holding the start pose
    (the nozzle aimed at it) paints it; the hand pulled back paints less."""
    from cgda_gym.task.env import CGDAEnv
    from cgda_gym.task.evaluation import GenomeSpace, rollout
    env = CGDAEnv(action="paint", features=("x", "y", "z", "hue"))
    hold = GenomeSpace(env).home
    env.reset(seed=0)
    start = env.data.xpos[env.model.body("object").id].copy()
    _, info = rollout(env, hold)
    values = info["trajectory"].values
    assert np.linalg.norm(env.data.xpos[env.model.body("object").id] - start) < 0.002  # held still
    assert np.ptp(values[:, :3], axis=0).max() < 0.02  # what the camera sees of it: the hand hides some
    assert values[-1, 3] > values[0, 3] + 20 and env.painter.fraction > 0.2
    held = env.painter.fraction
    back = hold.reshape(env.n_waypoints, -1).copy()
    back[1:, env.joints.index("shoulder_pitch")] = -1.0     # the upper arm swung down and back
    rollout(env, back.ravel())
    assert env.painter.fraction < 0.5 * held
