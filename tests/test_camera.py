"""Tests of the simulated depth camera (cgda_gym/world/camera.py) on the scene's `kinect` camera.

Poses are set kinematically (no physics): the arm at random joint values in a safe box around
the `home` keyframe with the object at the pose its `grasp` weld implies, the object alone at a
random pose near its home position (sometimes behind the arm), or the object centred on the ray
of a random border pixel (partly out of view).
"""

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import math  # noqa: E402

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from cgda_gym.world.camera import DepthCamera, Frame, Intrinsics, KinectNoise  # noqa: E402
from cgda_gym.world.features import ObjectSensor, body_geoms  # noqa: E402
from cgda_gym.resources import asset_path  # noqa: E402

from poses import (ROBOT_GROUP, load_model, object_qpos_adr, random_poses,  # noqa: E402
                   scene_with_mesh, to_home)


def object_pixels_without_robot(model, data, cam, geoms):
    """How many full-image pixels would see the object if the robot were transparent
    (an independent ray cast that leaves out the robot's geom group)."""
    pos, mat = cam.pose(data)
    intr = cam.intrinsics
    rows, cols = np.mgrid[0:intr.height, 0:intr.width]
    rays = intr.rays(rows.ravel(), cols.ravel()) @ mat.T
    n = len(rays)
    groups = np.array([1, 1, 1, 0, 0, 0], dtype=np.uint8)
    groups[ROBOT_GROUP] = 0
    hit = np.empty(n, dtype=np.int32)
    dist = np.empty(n)
    mujoco.mj_multiRay(model, data, pos, rays.ravel(), groups, 1, -1, hit, dist, None, n,
                       mujoco.mjMAXVAL)
    return int(np.isin(hit, geoms).sum())


def touches_border(mask):
    return bool(mask[0].any() or mask[-1].any() or mask[:, 0].any() or mask[:, -1].any())


def box_signed_distance(model, data, geom, points):
    """Signed distance of world points to a box geom's surface (negative inside)."""
    local = (points - data.geom_xpos[geom]) @ data.geom_xmat[geom].reshape(3, 3)
    q = np.abs(local) - model.geom_size[geom]
    outside = np.linalg.norm(np.maximum(q, 0.0), axis=1)
    return outside + np.minimum(q.max(axis=1), 0.0)


# ----------------------------------------------------------------------------- fixtures
# (model and data: tests/conftest.py)
@pytest.fixture(scope="module")
def object_geoms(model):
    return body_geoms(model, "object")


@pytest.fixture(scope="module")
def raycam(model):
    return DepthCamera(model)


@pytest.fixture(scope="module")
def glcam(model):
    try:
        cam = DepthCamera(model, backend="opengl")
    except Exception as err:  # no OpenGL context (MUJOCO_GL unset or no EGL/OSMesa)
        pytest.skip(f"mujoco.Renderer cannot be created (MUJOCO_GL="
                    f"{os.environ.get('MUJOCO_GL')!r}): {type(err).__name__}: {err}")
    yield cam
    cam.close()


# ----------------------------------------------------------------------------- intrinsics
def test_intrinsics_from_fovy_fields_of_view():
    """The pinhole model MuJoCo renders with: square pixels, principal point at the image
    centre, so fovx = 2 atan(W/H tan(fovy/2)) (55.4 deg for the Kinect's 43 deg at 4:3)."""
    intr = Intrinsics.from_fovy(160, 120, 43.0)
    assert intr.fy == pytest.approx(60 / math.tan(math.radians(21.5)))
    assert intr.fx == intr.fy
    assert (intr.cx, intr.cy) == (80, 60)
    expected_fovx = math.degrees(2 * math.atan(160 / 120 * math.tan(math.radians(21.5))))
    assert intr.fovx_degrees == pytest.approx(expected_fovx, abs=1e-9)
    assert intr.fovx_degrees == pytest.approx(55.42, abs=0.01)
    # the resolution does not change the field of view
    assert Intrinsics.from_fovy(640, 480, 43.0).fovx_degrees == pytest.approx(expected_fovx)


def test_intrinsics_centre_rays_look_down_minus_z():
    """The rays of the central pixels straddle the optical axis (-z) symmetrically, the
    centre pixel of an odd-sized image looks exactly along it, and every ray has z = -1."""
    intr = Intrinsics.from_fovy(160, 120, 43.0)
    rays = intr.rays(np.array([59, 59, 60, 60]), np.array([79, 80, 79, 80]))
    np.testing.assert_allclose(rays[:, 2], -1.0)
    np.testing.assert_allclose(rays.mean(axis=0), [0.0, 0.0, -1.0], atol=1e-15)
    # half a pixel off the axis in each direction, x right and y up
    half = 0.5 / intr.fx
    np.testing.assert_allclose(rays[:, :2], [[-half, half], [half, half], [-half, -half],
                                             [half, -half]], atol=1e-15)
    odd = Intrinsics.from_fovy(161, 121, 43.0)
    np.testing.assert_allclose(odd.rays(np.array([60]), np.array([80])), [[0.0, 0.0, -1.0]],
                               atol=1e-15)


def test_intrinsics_project_inverts_rays():
    """project(rays(r, c) * depth) is (c + 0.5, r + 0.5, depth): pixel centres round trip."""
    intr = Intrinsics.from_fovy(160, 120, 43.0)
    rng = np.random.default_rng(0)
    rows = rng.integers(0, 120, 200)
    cols = rng.integers(0, 160, 200)
    depth = rng.uniform(0.3, 5.0, 200)
    u, v, z = intr.project(intr.rays(rows, cols) * depth[:, None])
    np.testing.assert_allclose(u, cols + 0.5, atol=1e-9)
    np.testing.assert_allclose(v, rows + 0.5, atol=1e-9)
    np.testing.assert_allclose(z, depth, atol=1e-12)


# ----------------------------------------------------------------------------- frames
def test_to_world_lands_on_object_surface(model, data, raycam, object_geoms):
    """Every object pixel of a full raycast capture back-projects (Frame.to_world with its
    depth) onto the surface of the object's geom it sees: depth, intrinsics and camera pose
    agree."""
    checked = 0
    for _ in random_poses(model, data, raycam, seed=10, n=12):
        frame = raycam.capture(data)
        assert frame.origin == (0, 0) and frame.depth.shape == (120, 160)
        mask = np.isin(frame.segmentation, object_geoms)
        if not mask.any():
            continue
        rows, cols = np.nonzero(mask)
        points = frame.to_world(rows, cols, frame.depth[mask])
        # on the surface of the geom the pixel sees (the box or one of its paint tiles)
        seen = frame.segmentation[mask]
        dist = np.array([box_signed_distance(model, data, g, p[None])[0] for g, p in zip(seen, points)])
        assert np.abs(dist).max() < 1e-6, f"back-projected points {np.abs(dist).max():.2e} m off"
        checked += len(rows)
    assert checked > 500


def test_roi_capture_equals_full_image(model, data, raycam, object_geoms):
    """With the object's geoms the raycast backend casts only the rays of the object's window,
    and yet finds exactly the object pixels of a full image, with the same depths: under
    occlusion by the arm and with the object partly out of view."""
    occluded = cut = smaller = 0
    n = 30
    for kind in random_poses(model, data, raycam, seed=1, n=n):
        full = raycam.capture(data)
        roi = raycam.capture(data, object_geoms)
        depth, seg = roi.full()
        assert depth.shape == seg.shape == (120, 160)
        full_mask = np.isin(full.segmentation, object_geoms)
        roi_mask = np.isin(seg, object_geoms)
        np.testing.assert_array_equal(roi_mask, full_mask, err_msg=f"{kind} pose")
        np.testing.assert_allclose(depth[roi_mask], full.depth[full_mask], rtol=0, atol=1e-9)
        # the window's own pixels are those of the full image at its origin
        r, c = roi.origin
        h, w = roi.depth.shape
        np.testing.assert_array_equal(roi.segmentation, full.segmentation[r:r + h, c:c + w])
        smaller += roi.depth.size < full.depth.size
        occluded += object_pixels_without_robot(model, data, raycam, object_geoms) > full_mask.sum()
        cut += touches_border(full_mask)
    print(f"ROI vs full image: {n} poses, {occluded} occluded by the arm, {cut} cut by the border")
    assert smaller == n, "the ROI capture should cast fewer rays than the full image"
    assert occluded >= 3, f"only {occluded} poses with the object partly behind the arm"
    assert cut >= 3, f"only {cut} poses with the object at the image border"


def test_roi_object_straddling_the_camera_plane(model, data, raycam, object_geoms):
    """Object right next to the lens, partly behind the camera's plane but partly in view (its
    corners cannot be projected): the ROI capture still finds all its pixels."""
    pos, mat = raycam.pose(data)
    along_view = np.stack([mat[:, 2], mat[:, 0], mat[:, 1]], axis=1)  # long edge along the axis
    a = object_qpos_adr(model)
    for offset in ([0.06, 0.0, -0.03], [0.05, 0.01, -0.02], [-0.05, -0.02, -0.04]):
        data.qpos[a:a + 3] = pos + mat @ offset
        mujoco.mju_mat2Quat(data.qpos[a + 3:a + 7], along_view.ravel())
        mujoco.mj_forward(model, data)
        full_mask = np.isin(raycam.capture(data).segmentation, object_geoms)
        _, seg = raycam.capture(data, object_geoms).full()
        assert full_mask.sum() > 1000
        np.testing.assert_array_equal(np.isin(seg, object_geoms), full_mask)


def test_roi_when_object_out_of_view(model, data, raycam, object_geoms):
    """Object entirely outside the image or behind the camera: the ROI capture finds no
    object pixel (an empty window or the full image), like the full capture."""
    a = object_qpos_adr(model)
    pos, mat = raycam.pose(data)
    for where in (pos + mat @ [3.0, 0.0, -1.0],   # far to the right of the image
                  pos + mat @ [0.0, 0.0, 0.5]):   # behind the camera
        data.qpos[a:a + 3] = where
        mujoco.mj_forward(model, data)
        frame = raycam.capture(data, object_geoms)
        assert not np.isin(frame.full()[1], object_geoms).any()
        assert not np.isin(raycam.capture(data).segmentation, object_geoms).any()


# ----------------------------------------------------------------------------- backends
def test_backends_agree(model, data, raycam, glcam, object_geoms):
    """The opengl backend (MuJoCo's renderer) and the raycast backend see the same object:
    pixel masks (IoU >= 0.95), depths (median difference < 5 mm) and ObjectSensor features
    (the lean raycast sensor's against OpenGL frames': centroid within 5 mm, angle within 3
    deg, area within 10%), under occlusion too."""
    ray_sensor = ObjectSensor(raycam)
    gl_sensor = ObjectSensor(glcam)
    ious, centroid, angle, area = [], [], [], []
    occluded = 0
    for kind in random_poses(model, data, raycam, seed=2, n=30):
        ray = raycam.capture(data)
        gl = glcam.capture(data)
        assert gl.depth.shape == gl.segmentation.shape == (120, 160)
        ray_mask = np.isin(ray.segmentation, object_geoms)
        gl_mask = np.isin(gl.segmentation, object_geoms)
        if ray_mask.sum() < 30:
            continue
        occluded += object_pixels_without_robot(model, data, raycam, object_geoms) > ray_mask.sum()
        ious.append((ray_mask & gl_mask).sum() / (ray_mask | gl_mask).sum())
        common = ray_mask & gl_mask
        assert np.median(np.abs(ray.depth[common] - gl.depth[common])) < 0.005
        ray_sensor.reset()
        gl_sensor.reset()
        (vr, seen_r), (vg, seen_g) = ray_sensor.observe(data), gl_sensor.extract(gl)  # lean raycast
        assert seen_r and seen_g
        centroid.append(np.linalg.norm(vr[:3] - vg[:3]))
        angle.append(abs((vr[7] - vg[7] + 90.0) % 180.0 - 90.0))
        area.append(abs(vg[3] / vr[3] - 1.0))
    summary = (f"{len(ious)} poses ({occluded} occluded): min IoU {min(ious):.3f}, max centroid "
               f"difference {1000 * max(centroid):.2f} mm, max angle difference {max(angle):.2f} "
               f"deg, max area difference {100 * max(area):.1f}%")
    print(summary)
    assert len(ious) >= 20, summary
    assert occluded >= 3, summary
    assert min(ious) >= 0.95, summary
    assert max(centroid) < 0.005, summary
    assert max(angle) < 3.0, summary
    assert max(area) < 0.10, summary


def test_opengl_segmentation_ids_are_geoms(model, data, raycam, glcam):
    """The opengl backend's segmentation holds geom ids (the same ones the rays hit) and its
    depth is 0 exactly where nothing is seen."""
    ray = raycam.capture(data)
    gl = glcam.capture(data)
    assert gl.segmentation.dtype == np.int32
    assert set(np.unique(gl.segmentation)) <= set(range(-1, model.ngeom))
    np.testing.assert_array_equal(gl.depth == 0, gl.segmentation < 0)
    assert (gl.segmentation == ray.segmentation).mean() > 0.97


# ----------------------------------------------------------------------------- construction
def test_resolution_limits(model, data):
    """640 x 480 (the Kinect's resolution) works; 0 or beyond 640 x 480 raises ValueError
    naming the resolution."""
    cam = DepthCamera(model, width=640, height=480)
    frame = cam.capture(data)
    assert frame.depth.shape == frame.segmentation.shape == frame.shape == (480, 640)
    assert (frame.depth > 0).mean() > 0.5
    for width, height in ((0, 120), (641, 480), (160, 0), (640, 481), (-1, 120)):
        with pytest.raises(ValueError, match=f"resolution {width}x{height}"):
            DepthCamera(model, width=width, height=height)


def test_unknown_backend_and_camera(model):
    """Unknown backend or camera names raise ValueError naming them."""
    with pytest.raises(ValueError, match="backend 'vulkan'"):
        DepthCamera(model, backend="vulkan")
    with pytest.raises(ValueError, match="no camera named 'webcam'"):
        DepthCamera(model, camera="webcam")
    assert DepthCamera(model, camera="overview").cam_id == model.camera("overview").id


# ----------------------------------------------------------------------------- noise
def test_noise_is_reproducible_by_seed(model, data, object_geoms):
    """The same rng seed gives identical noisy frames (full and ROI); another seed another
    depth image."""
    def frames(seed):
        cam = DepthCamera(model, noise=KinectNoise(), rng=np.random.default_rng(seed))
        return cam.capture(data), cam.capture(data, object_geoms)

    (a_full, a_roi), (b_full, b_roi), (c_full, _) = frames(7), frames(7), frames(8)
    for a, b in ((a_full, b_full), (a_roi, b_roi)):
        np.testing.assert_array_equal(a.depth, b.depth)
        np.testing.assert_array_equal(a.segmentation, b.segmentation)
    hit = (a_full.depth > 0) & (c_full.depth > 0)
    assert (a_full.depth[hit] != c_full.depth[hit]).mean() > 0.5


def test_noise_off_gives_exact_depths(model, data):
    """Without noise the depths are exact ray distances along the optical axis (checked
    against mj_ray per pixel) and every capture is identical."""
    cam = DepthCamera(model)
    frame = cam.capture(data)
    np.testing.assert_array_equal(frame.depth, cam.capture(data).depth)
    pos, mat = cam.pose(data)
    rng = np.random.default_rng(3)
    geomid = np.zeros(1, dtype=np.int32)
    for r, c in zip(rng.integers(0, 120, 50), rng.integers(0, 160, 50)):
        ray = mat @ cam.intrinsics.rays(np.array([r]), np.array([c]))[0]
        unit = ray / np.linalg.norm(ray)
        dist = mujoco.mj_ray(model, data, pos, unit, np.array([1, 1, 1, 0, 0, 0], np.uint8), 1,
                             -1, geomid)
        if geomid[0] < 0:
            assert frame.depth[r, c] == 0 and frame.segmentation[r, c] == -1
        else:
            assert frame.segmentation[r, c] == geomid[0]
            assert frame.depth[r, c] == pytest.approx(dist / np.linalg.norm(ray), rel=1e-12)


@pytest.mark.parametrize("dropout", [0.02, 0.2])
def test_noise_dropout_fraction(model, data, dropout):
    """About `dropout` of the pixels with a return lose it (depth 0, segment -1), on a full
    image; the others keep their segment and stay near their true depth."""
    exact = DepthCamera(model, width=320, height=240).capture(data)
    cam = DepthCamera(model, width=320, height=240, noise=KinectNoise(dropout=dropout),
                      rng=np.random.default_rng(1))
    noisy = cam.capture(data)
    # returns within the Kinect's range (beyond it, the floor up to 226 m away is always lost)
    noise = KinectNoise(dropout=dropout)
    hit = (exact.depth >= noise.min_range) & (exact.depth <= noise.max_range)
    assert (noisy.depth[(exact.depth > noise.max_range)] == 0).all()
    lost = noisy.depth == 0
    np.testing.assert_array_equal(lost[hit], noisy.segmentation[hit] == -1)
    binomial_sd = math.sqrt(dropout * (1 - dropout) / hit.sum())
    assert lost[hit].mean() == pytest.approx(dropout, abs=4 * binomial_sd)
    kept = hit & ~lost
    np.testing.assert_array_equal(noisy.segmentation[kept], exact.segmentation[kept])
    near = kept & (exact.depth < 3.0)
    assert np.abs(noisy.depth[near] - exact.depth[near]).max() < 0.1


def test_noise_follows_the_kinect_model(model, data):
    """Depth errors at 0.5 to 3 m match the model: zero mean, standard deviation
    sigma0 + sigma2 (z - 0.4)^2 combined with the disparity-like quantization quantum z^2
    (a uniform error of variance step^2 / 12)."""
    noise = KinectNoise(dropout=0.0)
    exact = DepthCamera(model, width=320, height=240).capture(data)
    noisy = DepthCamera(model, width=320, height=240, noise=noise,
                        rng=np.random.default_rng(2)).capture(data)
    z = exact.depth[(exact.depth > 0.5) & (exact.depth < 3.0)]
    err = noisy.depth[(exact.depth > 0.5) & (exact.depth < 3.0)] - z
    sigma = noise.sigma0 + noise.sigma2 * (z - 0.4) ** 2
    expected = np.sqrt(np.mean(sigma ** 2 + (noise.quantum * z ** 2) ** 2 / 12))
    assert len(z) > 10000
    assert abs(err.mean()) < 0.1 * expected
    assert err.std() == pytest.approx(expected, rel=0.1)


def test_noise_needs_rng(model):
    """A noisy camera without a Generator raises ValueError (no global random state)."""
    with pytest.raises(ValueError, match="rng"):
        DepthCamera(model, noise=KinectNoise())


def test_noisy_depth_never_negative(model, data):
    """A noisy frame keeps the Frame contract: depth >= 0, 0 exactly where there is no segment."""
    noisy = DepthCamera(model, noise=KinectNoise(), rng=np.random.default_rng(0)).capture(data)
    assert (noisy.depth >= 0).all()
    np.testing.assert_array_equal(noisy.depth == 0, noisy.segmentation == -1)


def test_noise_without_quantization(model, data):
    """quantum=0 (no quantization), no Gaussian noise, no dropout, unlimited range: exact depths."""
    exact = DepthCamera(model).capture(data)
    off = KinectNoise(sigma0=0.0, sigma2=0.0, quantum=0.0, dropout=0.0, min_range=0.0,
                      max_range=np.inf)
    with np.errstate(divide="ignore", invalid="ignore"):
        frame = DepthCamera(model, noise=off, rng=np.random.default_rng(0)).capture(data)
    np.testing.assert_array_equal(frame.depth, exact.depth)


# ----------------------------------------------------------------------------- lean sensor
def mj_ray_frame(model, data, cam, geoms):
    """The object's window cast pixel by pixel with mj_ray, which tests every geom (no
    culling), the rays' directions written out as the camera computes them."""
    r0, r1, c0, c1 = cam.window(data, geoms)
    pos, mat = cam.pose(data)
    R, intr = mat.ravel(), cam.intrinsics
    depth = np.zeros((r1 - r0, c1 - c0))
    seg = np.full(depth.shape, -1, dtype=np.int32)
    gid = np.zeros(1, dtype=np.int32)
    for r in range(r0, r1):
        for c in range(c0, c1):
            rx, ry = (c + 0.5 - intr.cx) / intr.fx, -(r + 0.5 - intr.cy) / intr.fy
            vec = np.array([R[0] * rx + R[1] * ry - R[2], R[3] * rx + R[4] * ry - R[5],
                            R[6] * rx + R[7] * ry - R[8]])
            dist = mujoco.mj_ray(model, data, pos, vec, cam._groups, 1, -1, gid)
            if gid[0] >= 0:
                depth[r - r0, c - c0], seg[r - r0, c - c0] = dist, gid[0]
    return Frame(depth, seg, (r0, c0), intr, pos, mat)


@pytest.mark.parametrize("width, height, n", [(160, 120, 24), (320, 240, 6)])
def test_lean_sensor_is_casting_every_pixel(model, data, width, height, n):
    """The lean sensor (ObjectSensor.observe: one compiled call that casts only against the
    geoms that can be hit in the object's window) gives bit for bit the features of the
    window cast pixel by pixel with mj_ray, occluded and border-cut poses included; and those
    of the mj_multiRay frame wherever that frame has the same object pixels."""
    cam = DepthCamera(model, width=width, height=height)
    sensor = ObjectSensor(cam)
    assert cam.lean and sensor.lean
    occluded = cut = culled = 0
    for kind in random_poses(model, data, cam, seed=21, n=n):
        sensor.reset()
        lean, seen = sensor.observe(data)
        sensor.reset()
        exact = mj_ray_frame(model, data, cam, sensor.geoms)
        truth, truly_seen = sensor.extract(exact)
        assert seen == truly_seen, kind
        np.testing.assert_array_equal(lean, truth, err_msg=kind)
        multi = cam.capture(data, sensor.geoms)
        mask = np.isin(exact.full()[1], sensor.geoms)
        if np.array_equal(np.isin(multi.full()[1], sensor.geoms), mask):
            sensor.reset()
            np.testing.assert_array_equal(sensor.extract(multi)[0], lean, err_msg=kind)
        else:
            culled += 1
        occluded += object_pixels_without_robot(model, data, cam, sensor.geoms) > mask.sum()
        cut += touches_border(mask)
    print(f"lean sensor at {width}x{height}: {n} poses, {occluded} occluded, {cut} cut by the "
          f"border, {culled} where mj_multiRay missed a pixel mj_ray hits")
    assert sensor.fallback_frames == 0
    if n > 20:
        assert occluded >= 3 and cut >= 3


def test_lean_sensor_sees_paint_and_the_arm_moving(model):
    """The lean sensor reads the model's colours and the data's poses each frame: after
    painting tiles and moving the arm it still equals the frame path."""
    model = load_model()  # colours change: a model of its own
    data = mujoco.MjData(model)
    to_home(model, data)
    cam = DepthCamera(model)
    sensor = ObjectSensor(cam)
    tiles = [g for g in sensor.geoms if model.geom(g).name.startswith("paint")]
    model.geom_rgba[tiles[::2]] = [0.1, 0.2, 0.9, 1.0]
    for shoulder in (0.2, 0.3, 0.4):
        data.qpos[model.jnt_qposadr[model.joint("shoulder_pitch").id]] = shoulder
        mujoco.mj_forward(model, data)
        state = sensor._state.copy()
        lean, _ = sensor.observe(data)
        sensor._state[:] = state
        frame_path, _ = sensor.extract(mj_ray_frame(model, data, cam, sensor.geoms))
        np.testing.assert_array_equal(lean, frame_path)
    assert 124 + 20 < lean[4] < 232  # the hue moved towards the paint's


def test_lean_sensor_falls_back_for_a_mesh_in_view():
    """A mesh geom (not cast by the compiled sensor) between the camera and the object makes
    the frame fall back to mj_multiRay, with the same values as the frame path; the same mesh
    out of the object's window costs nothing."""
    for place, falls_back in (([1.0, -0.23, 1.22], True), ([1.0, 0.6, 0.3], False)):
        model = scene_with_mesh(place)
        data = mujoco.MjData(model)
        to_home(model, data)
        cam = DepthCamera(model)
        sensor = ObjectSensor(cam)
        lean, seen = sensor.observe(data)
        assert sensor.fallback_frames == int(falls_back)
        sensor.reset()
        np.testing.assert_array_equal(lean, sensor.extract(cam.capture(data, sensor.geoms))[0])
        assert seen


def test_only_the_raycast_camera_without_noise_is_lean(model, glcam):
    assert DepthCamera(model).lean
    assert not DepthCamera(model, noise=KinectNoise(), rng=np.random.default_rng(0)).lean
    assert not glcam.lean
