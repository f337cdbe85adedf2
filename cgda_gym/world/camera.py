"""A simulated depth camera (a Kinect) on a named MJCF camera.

Each :meth:`DepthCamera.capture` gives a :class:`Frame`: a metric depth image
(distance along the optical axis, metres; 0 where nothing is seen, as a Kinect
reports a missing return) and a segmentation image (the geom id each pixel
sees; -1 for none), from one of two backends with the same interface:

* ``raycast``: MuJoCo's own ray casting (``mj_multiRay``), no OpenGL needed.
  Given the geoms of a tracked object, it casts only the rays of the object's
  projected bounding box, which yields exactly the object pixels of a full
  image (a pixel outside that box cannot see the object), occlusion included.
* ``opengl``: ``mujoco.Renderer``'s depth and segmentation rendering
  (headless with ``MUJOCO_GL=egl``).

A raycast camera without noise is :attr:`DepthCamera.lean`: an
:class:`~cgda_gym.world.features.ObjectSensor` on it does not capture frames
but casts the object's window itself, in one compiled call per frame, against
the geoms that can be hit there only (``_lean_kernels.observe_object``).

Pixel (row r, column c) looks through its centre: in the camera frame (x right,
y up, looking down -z) its ray is ``((c + 0.5 - cx) / fx, -(r + 0.5 - cy) / fy, -1)``,
with ``fy = (H / 2) / tan(fovy / 2)``, ``fx = fy`` and ``(cx, cy) = (W / 2, H / 2)``,
the pinhole model MuJoCo renders with. Both raycast paths rotate it to the
world with the same arithmetic (``_image_kernels.world_rays``, not a BLAS
product, whose rounding depends on the machine).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import mujoco
import numpy as np

from ..errors import UserError

__all__ = ["open_renderer", "DepthCamera", "Frame", "Intrinsics", "KinectNoise", "BACKENDS"]

BACKENDS = ("raycast", "opengl")
#: Geom groups the camera sees: 0 to 2, like MuJoCo's renderer by default.
VISIBLE_GROUPS = (1, 1, 1, 0, 0, 0)
MAX_RESOLUTION = (640, 480)
_NO_EFFECTS = (mujoco.mjtRndFlag.mjRND_SHADOW, mujoco.mjtRndFlag.mjRND_REFLECTION,
               mujoco.mjtRndFlag.mjRND_SKYBOX)



def open_renderer(model: mujoco.MjModel, width: int, height: int) -> mujoco.Renderer:
    """MuJoCo's offscreen renderer, or a UserError naming ``MUJOCO_GL`` when
    the OpenGL library it picks does not start (``osmesa`` without libOSMesa,
    ``glfw`` without a display): the machine's setting, not a bug. Sizes
    beyond the model's offscreen buffer stay MuJoCo's ValueError."""
    try:
        return mujoco.Renderer(model, height=height, width=width)
    except ValueError:
        raise
    except Exception as err:   # PyOpenGL's own errors (NullFunctionError, ...) have no common base
        gl = os.environ.get("MUJOCO_GL", "(unset)")
        raise UserError(f"OpenGL rendering did not start with MUJOCO_GL={gl} ({type(err).__name__}: "
                        f"{err}): use MUJOCO_GL=egl (headless), or a backend whose library is "
                        "installed") from None


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole intrinsics in pixels for a W x H image."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    @classmethod
    def from_fovy(cls, width: int, height: int, fovy_degrees: float) -> Intrinsics:
        fy = (height / 2) / math.tan(math.radians(fovy_degrees) / 2)
        return cls(width, height, fy, fy, width / 2, height / 2)

    @property
    def fovx_degrees(self) -> float:
        return math.degrees(2 * math.atan(self.width / 2 / self.fx))

    def rays(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """Camera-frame ray directions (k, 3), scaled so that z = -1: a hit at
        ray distance t lies at depth t."""
        out = np.empty((rows.size, 3))
        out[:, 0] = (cols + 0.5 - self.cx) / self.fx
        out[:, 1] = -(rows + 0.5 - self.cy) / self.fy
        out[:, 2] = -1.0
        return out

    def project(self, points_cam: np.ndarray):
        """Camera-frame points (k, 3) -> (u, v) image coordinates (columns and
        rows, continuous; pixel centres at integer + 0.5) and depth (k,)."""
        depth = -points_cam[:, 2]
        u = self.cx + self.fx * points_cam[:, 0] / depth
        v = self.cy - self.fy * points_cam[:, 1] / depth
        return u, v, depth


@dataclass
class Frame:
    """One capture: depth and segmentation of the window ``rows x cols`` of the
    full ``shape`` image (the whole image, unless the raycast backend was told
    which object to look at), with the camera's pose at that instant."""

    depth: np.ndarray          # (h, w) float64, metres along the optical axis, 0 = no return
    segmentation: np.ndarray   # (h, w) int32 geom ids, -1 = nothing
    origin: tuple[int, int]    # (row, column) of the window's top-left pixel
    intrinsics: Intrinsics
    cam_pos: np.ndarray        # (3,) world position of the camera
    cam_mat: np.ndarray        # (3, 3) camera-to-world rotation (columns: x, y, z axes)

    @property
    def shape(self) -> tuple[int, int]:
        return self.intrinsics.height, self.intrinsics.width

    def full(self) -> tuple[np.ndarray, np.ndarray]:
        """Depth and segmentation as full-size images (0 and -1 outside the window)."""
        depth = np.zeros(self.shape)
        seg = np.full(self.shape, -1, dtype=np.int32)
        r, c = self.origin
        h, w = self.depth.shape
        depth[r:r + h, c:c + w] = self.depth
        seg[r:r + h, c:c + w] = self.segmentation
        return depth, seg

    def to_world(self, rows: np.ndarray, cols: np.ndarray, depth: np.ndarray) -> np.ndarray:
        """Back-project full-image pixels with their depths to world points (k, 3)."""
        rays = self.intrinsics.rays(rows, cols) * depth[:, None]
        return self.cam_pos + rays @ self.cam_mat.T


@dataclass(frozen=True)
class KinectNoise:
    """A Kinect-like depth error model (off unless passed to the camera).

    A return outside ``[min_range, max_range]`` metres is lost (the Kinect v1
    sees from about 0.4 to 4.5 m). Within range, depth gets Gaussian noise of
    standard deviation ``sigma0 + sigma2 * (z - 0.4)^2`` (metres; the axial
    noise measured for the Kinect by Nguyen, Izadi and Lovell, 2012) and is
    quantized to disparity-like steps of ``quantum * z^2`` (0: no quantization);
    a fraction ``dropout`` of the pixels return nothing. A lost pixel has depth
    0 and no segment, like a missing Kinect return.
    """

    sigma0: float = 0.0012
    sigma2: float = 0.0019
    quantum: float = 0.00285
    dropout: float = 0.02
    min_range: float = 0.4
    max_range: float = 4.5

    def apply(self, depth: np.ndarray, seg: np.ndarray, rng: np.random.Generator):
        depth = depth.copy()
        seg = seg.copy()
        hit = (depth > 0) & (depth >= self.min_range) & (depth <= self.max_range)
        z = depth[hit]
        z = z + rng.normal(size=z.shape) * (self.sigma0 + self.sigma2 * (z - 0.4) ** 2)
        if self.quantum > 0:
            step = self.quantum * z ** 2
            z = np.round(z / step) * step
        depth[hit] = np.maximum(z, 1e-3)
        lost = ~hit | (rng.random(depth.shape) < self.dropout)
        depth[lost] = 0.0
        seg[lost] = -1
        return depth, seg


class DepthCamera:
    """A depth and segmentation camera on the MJCF camera ``camera``.

    Args:
        model: the MjModel.
        camera: the camera's name.
        width, height: resolution (default 160 x 120; at most 640 x 480).
        backend: ``"raycast"`` (default) or ``"opengl"``.
        noise: a :class:`KinectNoise`, or None for ideal depth.
        rng: the Generator the noise draws from (required with noise).
    """

    def __init__(self, model: mujoco.MjModel, camera: str = "kinect", width: int = 160,
                 height: int = 120, backend: str = "raycast", noise: KinectNoise | None = None,
                 rng: np.random.Generator | None = None):
        if backend not in BACKENDS:
            raise UserError(f"unknown camera backend {backend!r}; choose one of {BACKENDS}")
        if not (1 <= width <= MAX_RESOLUTION[0] and 1 <= height <= MAX_RESOLUTION[1]):
            raise UserError(f"camera resolution {width}x{height} outside 1x1 to "
                            f"{MAX_RESOLUTION[0]}x{MAX_RESOLUTION[1]}")
        cam_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
        if cam_id < 0:
            names = [model.camera(i).name for i in range(model.ncam)]
            raise UserError(f"no camera named {camera!r} in the model; it has {names}")
        if noise is not None and rng is None:
            raise UserError("a noisy camera needs rng, a numpy.random.Generator")
        self.model = model
        self.camera = camera
        self.cam_id = cam_id
        self.backend = backend
        self.noise = noise
        self.rng = rng
        self.intrinsics = Intrinsics.from_fovy(width, height, float(model.cam_fovy[cam_id]))
        self._groups = np.array(VISIBLE_GROUPS, dtype=np.uint8)
        self._renderer = None
        self._window = np.zeros(4, dtype=np.int64)
        if backend == "opengl":
            self._renderer = open_renderer(model, width, height)
            # see what the rays see: geoms of the visible groups, no sites
            self._scene_option = mujoco.MjvOption()
            self._scene_option.geomgroup[:] = self._groups
            self._scene_option.sitegroup[:] = 0
        #: Ids of the geoms the camera can see (its groups), ascending.
        self.seen_geoms = np.array([g for g in range(model.ngeom)
                                    if self._groups[min(max(int(model.geom_group[g]), 0), len(VISIBLE_GROUPS) - 1)]],
                                   dtype=np.int32)

    @property
    def lean(self) -> bool:
        """Whether :class:`~cgda_gym.world.features.ObjectSensor` may cast an
        object's pixels itself, in one compiled call per frame (the raycast
        backend without noise), instead of capturing a :class:`Frame`."""
        return self._renderer is None and self.noise is None

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __del__(self):
        try:
            self.close()
        except Exception:  # interpreter shutdown: nothing left to free
            pass

    def pose(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        return data.cam_xpos[self.cam_id].copy(), data.cam_xmat[self.cam_id].reshape(3, 3).copy()

    def window(self, data: mujoco.MjData, geoms) -> tuple[int, int, int, int]:
        """(row0, row1, col0, col1), the pixels whose rays can meet ``geoms``:
        the bounding box of their bounding boxes' projected corners, a pixel
        of margin around it. The full image if any corner is behind the camera."""
        from ._image_kernels import projected_window

        intr = self.intrinsics
        geoms = np.asarray(geoms)
        projected_window(data.geom_xpos[geoms], data.geom_xmat[geoms], self.model.geom_aabb[geoms],
                         data.cam_xpos[self.cam_id], data.cam_xmat[self.cam_id].reshape(3, 3),
                         intr.fx, intr.fy, intr.cx, intr.cy, intr.width, intr.height, self._window)
        return tuple(int(i) for i in self._window)

    def capture(self, data: mujoco.MjData, geoms=None) -> Frame:
        """Depth and segmentation now. With ``geoms`` (ids of the tracked
        object's geoms) the raycast backend casts only the rays that can meet
        them; the opengl backend always renders the whole image."""
        pos, mat = self.pose(data)
        if self._renderer is not None:
            depth, seg = self._render(data)
            origin = (0, 0)
        else:
            h, w = self.intrinsics.height, self.intrinsics.width
            r0, r1, c0, c1 = self.window(data, geoms) if geoms is not None else (0, h, 0, w)
            depth, seg = self._cast(data, pos, mat, r0, r1, c0, c1)
            origin = (r0, c0)
        if self.noise is not None:
            depth, seg = self.noise.apply(depth, seg, self.rng)
        return Frame(depth, seg, origin, self.intrinsics, pos, mat)

    def _cast(self, data, pos, mat, r0, r1, c0, c1):
        from ._image_kernels import world_rays

        intr = self.intrinsics
        n = (r1 - r0) * (c1 - c0)
        rays = np.empty((n, 3))
        geomid = np.empty(n, dtype=np.int32)
        dist = np.empty(n)
        if n:
            # the same arithmetic as the lean sensor's (observe_object), not BLAS's
            world_rays(r0, r1, c0, c1, intr.fx, intr.fy, intr.cx, intr.cy, mat.ravel(), rays)
            mujoco.mj_multiRay(self.model, data, pos, rays.ravel(), self._groups, 1, -1,
                               geomid, dist, None, n, mujoco.mjMAXVAL)
        shape = (r1 - r0, c1 - c0)
        depth = np.where(geomid >= 0, dist, 0.0).reshape(shape)
        return depth, geomid.reshape(shape)

    def _render(self, data):
        r = self._renderer
        r.update_scene(data, camera=self.cam_id, scene_option=self._scene_option)
        for flag in _NO_EFFECTS:  # depth and ids need no shadows, reflections or sky
            r.scene.flags[flag] = False
        r.enable_depth_rendering()
        depth = r.render().astype(np.float64)
        r.disable_depth_rendering()
        r.enable_segmentation_rendering()
        ids = r.render()
        r.disable_segmentation_rendering()
        # int(): comparing with the pybind enum itself would loop in Python per pixel
        seg = np.where(ids[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM), ids[..., 0], -1).astype(np.int32)
        depth = np.where(seg >= 0, depth, 0.0)
        return depth, seg
