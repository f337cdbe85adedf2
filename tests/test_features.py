"""Tests of the object features (cgda_gym/world/features.py): the region_features kernel on synthetic
regions, ObjectSensor (pixels of the simulated Kinect) against its ground truth
(ObjectSensor.true_features, from the simulator's state), visibility, angle unwrapping, feature
selection and the colour of the painted object.

Poses are set kinematically (no physics), as in test_camera.py: the arm at random joint values
in a safe box around `home` with the object where its `grasp` weld holds it, the object alone at
a random pose near its home position, or the object centred on a border pixel's ray.
"""

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import colorsys  # noqa: E402
import math  # noqa: E402

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from cgda_gym.world.camera import DepthCamera, Intrinsics  # noqa: E402
from cgda_gym.world.features import FEATURES, ObjectSensor, body_geoms, region_features  # noqa: E402
from cgda_gym.world.paint import PAINT_RGBA, Painter  # noqa: E402
from cgda_gym.resources import asset_path  # noqa: E402

from poses import load_model, object_qpos_adr, random_poses, to_home  # noqa: E402

OBJECT_HALF_SIZE = (0.06, 0.04, 0.02)  # scene.xml: object_geom
I_X, I_Y, I_Z, I_AREA, I_HUE, I_SAT, I_VAL, I_ANGLE = range(8)


def place_object(model, data, pos, mat):
    """Put the object's centre at world `pos` with rotation matrix `mat` (free joint)."""
    a = object_qpos_adr(model)
    data.qpos[a:a + 3] = pos
    mujoco.mju_mat2Quat(data.qpos[a + 3:a + 7], np.asarray(mat, dtype=float).ravel())
    mujoco.mj_forward(model, data)


def face_on(model, data, cam, distance, theta_degrees):
    """The object on the optical axis, its large 0.12 x 0.08 face towards the camera `distance`
    away, its long edge `theta_degrees` counter-clockwise from the image's x axis."""
    pos, mat = cam.pose(data)
    t = math.radians(theta_degrees)
    spin = np.array([[math.cos(t), -math.sin(t), 0], [math.sin(t), math.cos(t), 0], [0, 0, 1]])
    centre = pos - mat[:, 2] * (distance + OBJECT_HALF_SIZE[2])  # the camera looks along -z
    place_object(model, data, centre, mat @ spin)
    return centre + mat[:, 2] * OBJECT_HALF_SIZE[2]  # the centre of the visible face


def angle_difference(a, b):
    """|a - b| for axis angles (degrees), modulo 180."""
    return abs((a - b + 90.0) % 180.0 - 90.0)


def elongation(mask):
    """Ratio of the principal second moments of a pixel mask (1 = no main axis)."""
    rows, cols = np.nonzero(mask)
    low, high = np.linalg.eigvalsh(np.cov(np.stack([cols, -rows]).astype(float), bias=True))
    return high / max(low, 1e-12)


# ----------------------------------------------------------------------------- fixtures
# (model and data: tests/conftest.py)
@pytest.fixture(scope="module")
def camera(model):
    return DepthCamera(model)


# ----------------------------------------------------------------------------- region_features
def line_region(theta_degrees, n=41, length=40.0, width=2.0, centre=(80.0, 60.0)):
    """Image points of a thin rectangle along a line at theta (counter-clockwise, y up)."""
    t = np.repeat(np.linspace(-length / 2, length / 2, n), 3)
    s = np.tile([-width / 2, 0.0, width / 2], n)
    th = math.radians(theta_degrees)
    u = centre[0] + t * math.cos(th) - s * math.sin(th)
    v = centre[1] - (t * math.sin(th) + s * math.cos(th))  # image v points down
    return u, v


@pytest.mark.parametrize("theta, expected", [(30, 30), (0, 0), (-30, -30), (60, 60), (90, 90),
                                             (120, -60), (-90, 90), (179, -1)])
def test_region_angle_of_a_line(theta, expected):
    """A thin region along a line at theta has angle theta: counter-clockwise from the image x
    axis with y up (image v points down), reported in (-90, 90]."""
    u, v = line_region(theta)
    k = len(u)
    values = region_features(np.zeros((k, 3)), u, v, np.full((k, 3), 0.5), np.ones(k),
                             Intrinsics.from_fovy(160, 120, 43.0))
    assert -90.0 < values[I_ANGLE] <= 90.0
    assert values[I_ANGLE] == pytest.approx(expected, abs=1e-6)


def test_region_centroid_colour_and_area():
    """Centroid is the weighted mean point (the plain mean for equal weights), colour the HSV
    of the weighted mean colour (hue in degrees), area counted in 640 x 480 pixels."""
    rng = np.random.default_rng(0)
    k = 50
    points = rng.normal(size=(k, 3))
    rgb = rng.uniform(0, 1, (k, 3))
    u, v = rng.uniform(0, 160, k), rng.uniform(0, 120, k)
    intr = Intrinsics.from_fovy(160, 120, 43.0)

    values = region_features(points, u, v, rgb, np.ones(k), intr)
    np.testing.assert_allclose(values[:3], points.mean(axis=0), atol=1e-12)
    h, s, val = colorsys.rgb_to_hsv(*rgb.mean(axis=0))
    np.testing.assert_allclose(values[[I_HUE, I_SAT, I_VAL]], [360 * h, s, val], atol=1e-12)
    assert values[I_AREA] == pytest.approx(k * 16)  # a 160 x 120 pixel is 16 Kinect pixels

    weights = rng.uniform(0.1, 2.0, k)
    values = region_features(points, u, v, rgb, weights, intr)
    np.testing.assert_allclose(values[:3], weights @ points / weights.sum(), atol=1e-12)
    h, s, val = colorsys.rgb_to_hsv(*(weights @ rgb / weights.sum()))
    np.testing.assert_allclose(values[[I_HUE, I_SAT, I_VAL]], [360 * h, s, val], atol=1e-12)
    assert values[I_AREA] == pytest.approx(weights.sum() * 16)

    for (w, hgt), scale in (((640, 480), 1), ((320, 240), 4), ((80, 60), 64)):
        values = region_features(points, u, v, rgb, np.ones(k), Intrinsics.from_fovy(w, hgt, 43))
        assert values[I_AREA] == pytest.approx(k * scale)


def test_body_geoms(model):
    """body_geoms: the object's box with its 36 paint tiles; unknown bodies raise ValueError."""
    geoms = body_geoms(model, "object")
    assert len(geoms) == 37 and model.geom("object_geom").id in geoms
    assert all(model.geom(g).name.startswith(("object_geom", "paint")) for g in geoms)
    with pytest.raises(ValueError, match="no body named 'bucket'"):
        body_geoms(model, "bucket")


# ----------------------------------------------------------------------------- ground truth
def test_true_features_of_a_face_on_box():
    """true_features of the bare box (the scene without its paint tiles) face-on on the
    optical axis, 1 m away: centroid at the face's centre, area the face's projection
    fx fy A / d^2, angle the spin, the object's colour; the sensor agrees to within its
    pixels."""
    spec = mujoco.MjSpec.from_file(str(asset_path("scene.xml")))
    for geom in list(spec.geoms):
        if geom.name.startswith("paint"):
            spec.delete(geom)
    model = spec.compile()
    data = mujoco.MjData(model)
    to_home(model, data)
    camera = DepthCamera(model)
    sensor = ObjectSensor(camera)
    assert len(sensor.geoms) == 1
    intr = camera.intrinsics
    face = face_on(model, data, camera, 1.0, 25.0)
    truth, visible = sensor.true_features(data)
    assert visible
    np.testing.assert_allclose(truth[:3], face, atol=1e-9)
    face_pixels = intr.fx * intr.fy * (4 * OBJECT_HALF_SIZE[0] * OBJECT_HALF_SIZE[1]) / 1.0 ** 2
    assert truth[I_AREA] == pytest.approx(face_pixels * 16, rel=1e-9)
    assert truth[I_ANGLE] == pytest.approx(25.0, abs=1e-6)
    green = model.mat_rgba[model.material("object_green").id, :3]
    h, s, v = colorsys.rgb_to_hsv(*green)
    np.testing.assert_allclose(truth[[I_HUE, I_SAT, I_VAL]], [360 * h, s, v], atol=1e-6)

    seen, visible = sensor.observe(data)
    assert visible
    assert np.linalg.norm(seen[:3] - truth[:3]) < 0.003
    assert seen[I_AREA] == pytest.approx(truth[I_AREA], rel=0.05)
    assert seen[I_ANGLE] == pytest.approx(truth[I_ANGLE], abs=2.0)


def sensor_errors(model, data, camera, seed, n):
    """Sensor-minus-truth errors over random poses where the object shows >= 30 pixels at
    160 x 120 (scaled with the resolution)."""
    sensor = ObjectSensor(camera)
    min_pixels = 30 * camera.intrinsics.width * camera.intrinsics.height / (160 * 120)
    rows = []
    for _ in random_poses(model, data, camera, seed, n):
        sensor.reset()
        frame = camera.capture(data, sensor.geoms)
        mask = np.isin(frame.segmentation, sensor.geoms)
        if mask.sum() < min_pixels:
            continue
        seen, visible = sensor.observe(data)  # the lean sensor CGDA-v0 uses (see test_camera.py)
        truth, truly_visible = sensor.true_features(data)
        assert visible and truly_visible
        rows.append((np.linalg.norm(seen[:3] - truth[:3]),
                     angle_difference(seen[I_ANGLE], truth[I_ANGLE]),
                     abs(seen[I_AREA] / truth[I_AREA] - 1),
                     angle_difference(seen[I_HUE] * 0.5, truth[I_HUE] * 0.5) * 2,  # modulo 360
                     abs(seen[I_SAT] - truth[I_SAT]), abs(seen[I_VAL] - truth[I_VAL]),
                     elongation(mask)))
    return np.array(rows)


def test_sensor_matches_ground_truth(model, data, camera):
    """ObjectSensor at 160 x 120, no noise, against true_features over random poses (occluded
    and cut by the image border included): centroid within 1 cm, area within 15%, colour within
    2 deg of hue and 0.02 of saturation and value, angle within 3 deg in most poses (a region
    of 30 to 150 pixels cannot fix its axis better: see the 640 x 480 test)."""
    err = sensor_errors(model, data, camera, seed=0, n=90)
    centroid, angle, area = err[:, 0], err[:, 1], err[:, 2]
    summary = (f"{len(err)} poses: centroid error max {1000 * centroid.max():.2f} mm, mean "
               f"{1000 * centroid.mean():.2f} mm; angle error max {angle.max():.2f} deg, mean "
               f"{angle.mean():.2f} deg, median {np.median(angle):.2f} deg, over 3 deg in "
               f"{(angle > 3).sum()}; area error max {100 * area.max():.1f}%, mean "
               f"{100 * area.mean():.1f}%; hue/sat/value error max {err[:, 3].max():.2g} deg, "
               f"{err[:, 4].max():.2g}, {err[:, 5].max():.2g}")
    print(summary)
    assert len(err) >= 30, summary
    assert centroid.max() < 0.01, summary
    assert area.max() < 0.15, summary
    assert err[:, 3].max() < 2.0 and err[:, 4].max() < 0.02 and err[:, 5].max() < 0.02, summary
    assert angle.mean() < 2.0, summary
    assert np.percentile(angle, 80) < 3.0, summary


def test_sensor_angle_converges_at_kinect_resolution(model, data):
    """At 640 x 480 the sensor's angle is within 3 deg of the truth in every pose whose region
    has a main axis (principal moments at least 1.5 apart), its centroid within 3 mm and its
    area within 5%: the 160 x 120 angle errors are pixel quantization, not a bias."""
    camera = DepthCamera(model, width=640, height=480)
    err = sensor_errors(model, data, camera, seed=4, n=45)
    axis = err[:, 6] >= 1.5
    summary = (f"{len(err)} poses ({axis.sum()} with a main axis): angle error max "
               f"{err[axis, 1].max():.2f} deg, centroid error max {1000 * err[:, 0].max():.2f} "
               f"mm, area error max {100 * err[:, 2].max():.1f}%")
    print(summary)
    assert axis.sum() >= 30, summary
    assert err[axis, 1].max() < 3.0, summary
    assert err[:, 0].max() < 0.003, summary
    assert err[:, 2].max() < 0.05, summary


# ----------------------------------------------------------------------------- visibility
def test_hidden_or_out_of_view(model, data, camera):
    """Out of view (behind the camera, far to the side), under the floor or hidden behind the
    trunk: visible is False, values are zeros before any sighting and the last values seen
    after one, never NaN; true_features says not visible without crashing."""
    sensor = ObjectSensor(camera)
    pos, mat = camera.pose(data)
    home_quat = model.key("home").qpos[object_qpos_adr(model) + 3:][:4]
    home_mat = np.zeros(9)
    mujoco.mju_quat2Mat(home_mat, home_quat)
    hidden_places = {
        "behind the camera": pos + 0.5 * mat[:, 2],
        "beside the image": pos + mat @ [3.0, 0.0, -1.0],
        "under the floor": [0.5, -0.2, -0.3],
        "behind the trunk": [-0.3, 0.0, 1.1],
    }
    for name, where in hidden_places.items():
        place_object(model, data, where, home_mat.reshape(3, 3))
        values, visible = sensor.observe(data)
        assert not visible, name
        np.testing.assert_array_equal(values, np.zeros(len(FEATURES)), err_msg=name)
        truth, truly_visible = sensor.true_features(data)
        assert not truly_visible and np.isfinite(truth).all(), name

    to_home(model, data)
    last, visible = sensor.observe(data)
    assert visible and np.isfinite(last).all() and last[I_AREA] > 0
    for name, where in hidden_places.items():
        place_object(model, data, where, home_mat.reshape(3, 3))
        values, visible = sensor.observe(data)
        assert not visible, name
        np.testing.assert_array_equal(values, last, err_msg=name)
    sensor.reset()
    values, visible = sensor.observe(data)
    np.testing.assert_array_equal(values, np.zeros(len(FEATURES)))


def test_angle_unwraps_through_a_full_turn(model, data, camera):
    """The object face-on 0.6 m away, spun in 4 deg steps from -80 to 200 deg about the optical
    axis: the observed angle follows the spin continuously (no jump at +-90 deg); after reset()
    the first angle is back in (-90, 90]."""
    sensor = ObjectSensor(camera)
    spins = np.arange(-80.0, 200.1, 4.0)
    angles = []
    for spin in spins:
        face_on(model, data, camera, 0.6, spin)
        values, visible = sensor.observe(data)
        assert visible
        angles.append(values[I_ANGLE])
    angles = np.array(angles)
    assert np.abs(np.diff(angles)).max() < 20.0
    assert np.abs(angles - spins).max() < 3.0, np.round(angles - spins, 2)
    sensor.reset()
    face_on(model, data, camera, 0.6, 200.0)
    values, _ = sensor.observe(data)
    assert values[I_ANGLE] == pytest.approx(20.0, abs=3.0)


# ----------------------------------------------------------------------------- selection
def test_feature_selection(model, data, camera):
    """features=... picks and orders the values; unknown or no features raise ValueError."""
    full, _ = ObjectSensor(camera).observe(data)
    xyz, visible = ObjectSensor(camera, features=["x", "y", "z"]).observe(data)
    assert visible and xyz.shape == (3,)
    np.testing.assert_array_equal(xyz, full[:3])
    picked, _ = ObjectSensor(camera, features=("angle", "hue", "x")).observe(data)
    np.testing.assert_array_equal(picked, full[[I_ANGLE, I_HUE, I_X]])
    truth, _ = ObjectSensor(camera, features=["area"]).true_features(data)
    assert truth.shape == (1,) and truth[0] == ObjectSensor(camera).true_features(data)[0][I_AREA]
    with pytest.raises(ValueError, match="colour"):
        ObjectSensor(camera, features=["x", "colour"])
    with pytest.raises(ValueError):
        ObjectSensor(camera, features=[])


# ----------------------------------------------------------------------------- painting
def test_painting_shifts_hue_towards_blue():
    """Spraying the object's top more and more raises its hue from the object's
    green (124 deg) towards the paint blue (232 deg). The sensor's colour is the
    mean of its pixels' geom colours (checked independently) and stays near the
    ground truth."""
    model = load_model()  # painting changes the model's colours: a model of its own
    data = mujoco.MjData(model)
    to_home(model, data)
    camera = DepthCamera(model)
    sensor = ObjectSensor(camera, body="object")
    painter = Painter(model)
    hue_green = 360 * colorsys.rgb_to_hsv(0.05, 0.8, 0.1)[0]
    hue_blue = 360 * colorsys.rgb_to_hsv(*PAINT_RGBA[:3])[0]
    obj = model.body("object").id
    normal = data.xmat[obj].reshape(3, 3)[:, 2]
    nozzle = data.xpos[obj] + 0.15 * normal - 0.05 * data.xmat[obj].reshape(3, 3)[:, 1]
    aim = data.xpos[obj] - nozzle

    hues = []
    for step in range(8):  # nothing painted, then more spray each time
        if step:
            assert painter.spray(data, nozzle, aim / np.linalg.norm(aim), dt=0.5 * step) > 0
        frame = camera.capture(data, sensor.geoms)
        values, visible = sensor.extract(frame)
        assert visible
        seg = frame.segmentation[np.isin(frame.segmentation, sensor.geoms) & (frame.depth > 0)]
        rgb = model.geom_rgba[seg, :3].astype(float)
        rgb[seg == model.geom("object_geom").id] = model.mat_rgba[model.geom_matid[model.geom("object_geom").id], :3]
        assert values[I_HUE] == pytest.approx(360 * colorsys.rgb_to_hsv(*rgb.mean(axis=0))[0], abs=1e-6)
        truth, _ = sensor.true_features(data)
        assert values[I_HUE] == pytest.approx(truth[I_HUE], abs=6.0)
        hues.append(values[I_HUE])
    assert hues[0] == pytest.approx(hue_green, abs=0.5)
    assert np.all(np.diff(hues) > 1.0), np.round(hues, 1)
    assert hues[-1] > hue_green + 40 and hues[-1] < hue_blue

def test_colour_follows_the_renderers_rgba_over_material_rule():
    """A geom with a material shows its own rgba once that is not the default."""
    import mujoco
    from cgda_gym.world.camera import DepthCamera
    from cgda_gym.world.scene import load_model as load_scene
    from cgda_gym.world.features import ObjectSensor
    model = load_scene()
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    # the object's bare bottom face (no paint tiles) towards the camera, 1 m away
    pos, mat = DepthCamera(model).pose(data)
    place_object(model, data, pos - mat[:, 2] * (1.0 + OBJECT_HALF_SIZE[2]), mat @ np.diag([1.0, -1.0, -1.0]))
    hue = ObjectSensor(DepthCamera(model), features=["hue"]).observe(data)[0][0]
    assert abs(hue - 124) < 1  # the object's green material
    model.geom_rgba[model.geom("object_geom").id] = [0.9, 0.1, 0.1, 1.0]
    red = ObjectSensor(DepthCamera(model), features=["hue"]).observe(data)[0][0]
    assert red < 1 or red > 359
