"""Object features from the camera's images, and the same features from the
simulator's state (for measuring the sensor's error).

The features, by name (:data:`FEATURES`; units in :data:`UNITS`):

* ``x``, ``y``, ``z``: the 3-D centroid of the object's visible surface, world
  frame, metres (from its pixels back-projected with their depths);
* ``area``: the visible area in pixels of a 640 x 480 Kinect image (the
  paper's vision library counted pixels), whatever the simulated resolution;
* ``hue`` (degrees, 0 to 360), ``saturation``, ``value`` (0 to 1): the HSV of
  the mean surface colour of the object's pixels (albedo, not lit shading:
  an ideally white-balanced colour camera);
* ``angle``: the main axis of the object's image region (second moments),
  degrees counter-clockwise from the image's x axis. A :class:`ObjectSensor`
  unwraps it from frame to frame, so a continuous rotation never jumps at
  +-90 degrees; the first frame is in (-90, 90].

:func:`features_from_sums` turns a region's weighted sums into the features,
for both paths: the sensor sums its object pixels (weight 1 each, in a
compiled kernel, which also casts them on a lean camera: see
:meth:`ObjectSensor.observe_into`); :meth:`ObjectSensor.true_features` sums, through
:func:`region_features`, a dense sampling of the object's visible surface from
its geometry, each sample weighted by the image area it would cover, so sensor
error is measured against the same definitions.
"""

from __future__ import annotations

import colorsys
import math
from collections.abc import Sequence

import mujoco
import numpy as np

from ..core.feature_space import FEATURES, UNITS
from ..errors import UserError
from .camera import DepthCamera, Frame, Intrinsics

__all__ = ["FEATURES", "UNITS", "ObjectSensor", "region_features", "features_from_sums", "body_geoms"]

KINECT_PIXELS = 640 * 480
#: Fewer object pixels than this and the object counts as not visible.
MIN_PIXELS = 3
_DEFAULT_RGBA = np.array([0.5, 0.5, 0.5, 1.0], dtype=np.float32)
#: Spacing of the surface samples of the ground truth, metres.
SURFACE_SPACING = 0.004


def region_features(points: np.ndarray, u: np.ndarray, v: np.ndarray, rgb: np.ndarray,
                    weights: np.ndarray, intrinsics: Intrinsics) -> np.ndarray:
    """All of :data:`FEATURES` for one image region.

    Args:
        points: (k, 3) world points of the region's surface.
        u, v: (k,) their image coordinates (column, row; continuous).
        rgb: (k, 3) surface colours in [0, 1].
        weights: (k,) image area each stands for, in pixels.
        intrinsics: of the image the area is counted in.
    """
    up = -v  # image y pointing up, so angles are counter-clockwise
    sums = np.concatenate([[weights.sum()], weights @ points, weights @ rgb,
                           [weights @ u, weights @ up, weights @ (u * u), weights @ (up * up),
                            weights @ (u * up)]])
    return features_from_sums(sums, intrinsics)


def features_from_sums(sums: np.ndarray, intrinsics: Intrinsics) -> np.ndarray:
    """:data:`FEATURES` from a region's weighted sums: total weight; sums of
    x, y, z; of r, g, b; of u, v (v pointing up); of u^2, v^2, uv."""
    total = sums[0]
    mean = sums[1:12] / total
    area = total * KINECT_PIXELS / (intrinsics.width * intrinsics.height)
    hue, sat, val = colorsys.rgb_to_hsv(*np.clip(mean[3:6], 0.0, 1.0))
    mu20 = mean[8] - mean[6] * mean[6]
    mu02 = mean[9] - mean[7] * mean[7]
    mu11 = mean[10] - mean[6] * mean[7]
    angle = 0.5 * math.degrees(math.atan2(2 * mu11, mu20 - mu02))
    if angle <= -90.0:
        angle += 180.0
    return np.array([mean[0], mean[1], mean[2], area, hue * 360.0, sat, val, angle])


def body_geoms(model: mujoco.MjModel, body: str) -> np.ndarray:
    """Ids of the geoms of ``body`` and of the bodies below it."""
    root = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body)
    if root < 0:
        raise UserError(f"no body named {body!r} in the model")
    if root == 0:  # every geom is below the world: the floor, the robot, the object
        raise UserError(f"the body {body!r} is the fixed world, not an object the camera can track; "
                        "name the object's body (such as 'object')")
    bodies = {root}
    for b in range(root + 1, model.nbody):  # children come after their parent
        if model.body_parentid[b] in bodies:
            bodies.add(b)
    return np.array([g for g in range(model.ngeom) if model.geom_bodyid[g] in bodies], dtype=np.int32)


class ObjectSensor:
    """Tracks one object's features through a :class:`DepthCamera`.

    Args:
        camera: the camera.
        body: the object's body name; its geoms (and those of bodies below it)
            are the object.
        features: names from :data:`FEATURES`, in the order wanted.

    :meth:`observe` returns ``(values, visible)``. While the object is out of
    view or hidden (fewer than :data:`MIN_PIXELS` pixels), ``values`` repeats
    the last values seen (zeros before the first sighting) and ``visible`` is
    False: never NaN, never an exception.
    """

    def __init__(self, camera: DepthCamera, body: str = "object",
                 features: Sequence[str] = FEATURES):
        unknown = [f for f in features if f not in FEATURES]
        if unknown or not features:
            raise UserError(f"unknown features {unknown}; choose from {FEATURES}")
        self.camera = camera
        self.model = camera.model
        self.features = tuple(features)
        self._index = np.array([FEATURES.index(f) for f in features])
        self.geoms = body_geoms(self.model, body)
        self._is_object = np.zeros(self.model.ngeom + 1, dtype=bool)  # index -1: nothing
        self._is_object[self.geoms] = True
        self._slot = np.zeros(self.model.ngeom + 1, dtype=np.int64)  # geom id -> row of _colours()
        self._slot[self.geoms] = np.arange(len(self.geoms))
        self._surface = [_box_surface(self.model, g) for g in self.geoms]
        mat = self.model.geom_matid[self.geoms]
        default = np.all(self.model.geom_rgba[self.geoms] == _DEFAULT_RGBA, axis=1)
        self._material_rows = np.nonzero((mat >= 0) & default)[0]
        self._material_rgb = self.model.mat_rgba[mat[self._material_rows], :3]
        self._use_material = np.zeros(len(self.geoms), dtype=bool)
        self._use_material[self._material_rows] = True
        self._slot_rgb = np.zeros((len(self.geoms), 3), dtype=np.float32)
        self._slot_rgb[self._material_rows] = self._material_rgb
        # scratch of the compiled kernels: the 12 sums, then the 8 features
        self._work = np.zeros(12 + len(FEATURES))
        self._out = np.zeros(len(self.features))
        self._bound = None  # the MjData whose arrays _args holds
        self._args = ()
        #: The sensor's memory: the last values seen (all eight features), then
        #: the last angle (NaN before the first sighting).
        self._state = np.zeros(len(FEATURES) + 1)
        #: Frames a lean sensor cast with mj_multiRay instead (a mesh, height
        #: field or SDF geom could be hit in the object's window).
        self.fallback_frames = 0
        self.reset()

    def reset(self) -> None:
        """Forget the last sighting (call at the start of every episode)."""
        self._state[:] = 0.0
        self._state[-1] = np.nan

    @property
    def lean(self) -> bool:
        """Whether :meth:`observe` casts the object's pixels in one compiled call
        (the camera's :attr:`~cgda_gym.world.camera.DepthCamera.lean`) rather than
        through a captured :class:`Frame`; both give the same values."""
        return self.camera.lean

    # --------------------------------------------------------------- sensor
    def observe(self, data: mujoco.MjData) -> tuple[np.ndarray, bool]:
        """The object's features now, from its pixels."""
        visible = self.observe_into(data, self._out)
        return self._out.copy(), visible

    def observe_into(self, data: mujoco.MjData, out: np.ndarray) -> bool:
        """:meth:`observe`, writing the values into ``out`` (len(features),
        float64); returns whether the object was visible.

        A lean sensor (:attr:`lean`) casts a ray per pixel of the object's
        window against the geoms that can be hit there only (MuJoCo's own
        ray-geom intersections, compiled, without the GIL) and sums the
        object's pixels as it goes, in one call: bit for bit the values of
        casting each pixel with ``mj_ray``, and of
        ``extract(camera.capture(data, geoms))`` but where ``mj_multiRay``
        misses a geom that lies outside its body's collision geoms (it culls
        by a bounding volume built from those only: the paint tiles, which
        have no contacts and stand out of the object's box, at grazing
        pixels now and then). It falls back to the captured frame for a
        frame in which a mesh, height field or SDF geom could be hit
        (:attr:`fallback_frames` counts them)."""
        if self.camera.lean:
            if data is not self._bound:
                self._bind(data)
            status = self._kernel(*self._args, out)
            if status != self._fallback:
                return status == self._visible
            self.fallback_frames += 1
        values, visible = self.extract(self.camera.capture(data, self.geoms))
        out[:] = values
        return visible

    def kernel_args(self, data: mujoco.MjData) -> tuple:
        """The lean sensor's compiled call's arguments for ``data`` but its
        ``out`` (for :mod:`cgda_gym.world.engine`, which calls it per frame)."""
        if data is not self._bound:
            self._bind(data)
        return self._args

    def _bind(self, data: mujoco.MjData) -> None:
        """Keep ``data``'s and the model's arrays (views, valid while they live)
        for the compiled call, so a frame costs no attribute lookups."""
        from . import _lean_kernels as kernels

        m, cam, intr = self.model, self.camera, self.camera.intrinsics
        self._kernel = kernels.observe_object
        self._fallback, self._visible = kernels.FALLBACK, kernels.VISIBLE
        self._bound = data
        self._args = (data.cam_xpos, data.cam_xmat, cam.cam_id, data.geom_xpos, data.geom_xmat,
                      m.geom_size, m.geom_aabb, m.geom_rbound, m.geom_type, m.geom_rgba,
                      m.geom_matid, m.mat_rgba, cam.seen_geoms, self._is_object, self._slot,
                      self._slot_rgb, self._use_material, intr.fx, intr.fy, intr.cx, intr.cy,
                      intr.width, intr.height, float(KINECT_PIXELS), float(MIN_PIXELS),
                      self._state, self._index, self._work)

    def extract(self, frame: Frame) -> tuple[np.ndarray, bool]:
        """The features of a captured frame's object pixels (weight 1 each)."""
        from ._image_kernels import features_from_sums as compiled_features
        from ._image_kernels import object_pixel_sums, remember

        intr = frame.intrinsics
        sums, values = self._work[:12], self._work[12:]
        object_pixel_sums(frame.segmentation, frame.depth, self._is_object, self._slot,
                          self._colours(), frame.origin[0], frame.origin[1], intr.fx, intr.fy,
                          intr.cx, intr.cy, frame.cam_mat, frame.cam_pos, sums)
        if sums[0] >= MIN_PIXELS:
            compiled_features(sums, float(KINECT_PIXELS), intr.width * intr.height, values)
        out = np.empty(len(self.features))
        visible = remember(values, self._state, self._index, float(MIN_PIXELS), sums[0], out)
        return out, bool(visible)

    # --------------------------------------------------------- ground truth
    def true_features(self, data: mujoco.MjData) -> tuple[np.ndarray, bool]:
        """The same features computed from the simulator's state: the object's
        surface sampled every :data:`SURFACE_SPACING` metres, kept where it faces
        the camera, lies in the image and is not hidden (one ray per sample),
        each sample weighted by the image area it covers. Does not touch the
        sensor's memory."""
        intr = self.camera.intrinsics
        pos, mat = self.camera.pose(data)
        colours = self._colours()
        pts, nrm, area, rgb = [], [], [], []
        for i, (g, (local, normals, dA)) in enumerate(zip(self.geoms, self._surface)):
            rot = data.geom_xmat[g].reshape(3, 3)
            pts.append(data.geom_xpos[g] + local @ rot.T)
            nrm.append(normals @ rot.T)
            area.append(dA)
            rgb.append(np.broadcast_to(colours[i], (len(dA), 3)))
        pts, nrm, area, rgb = (np.concatenate(a) for a in (pts, nrm, area, rgb))
        owner = np.repeat(self.geoms, [len(s[2]) for s in self._surface])
        to_cam = pos - pts
        r = np.linalg.norm(to_cam, axis=1)
        cos_surface = np.einsum("ij,ij->i", nrm, to_cam) / r
        cam = (pts - pos) @ mat
        depth = -cam[:, 2]
        keep = (cos_surface > 1e-9) & (depth > 1e-6)
        u, v, _ = intr.project(np.where(keep[:, None], cam, [0.0, 0.0, -1.0]))
        keep &= (u >= 0) & (u < intr.width) & (v >= 0) & (v < intr.height)
        idx = np.nonzero(keep)[0]
        if len(idx):
            vec = (pts[idx] - pos).ravel()
            hit = np.empty(len(idx), dtype=np.int32)
            dist = np.empty(len(idx))
            mujoco.mj_multiRay(self.model, data, pos, vec, np.array(self.camera._groups), 1, -1,
                               hit, dist, None, len(idx), mujoco.mjMAXVAL)
            seen = (hit == owner[idx]) & (np.abs(dist - 1.0) < 1e-4)
            idx = idx[seen]
        weights = area[idx] * cos_surface[idx] * intr.fx * intr.fy * r[idx] / depth[idx] ** 3
        if weights.sum() < MIN_PIXELS:
            return np.zeros(len(self.features)), False
        values = region_features(pts[idx], u[idx], v[idx], rgb[idx], weights, intr)
        return values[self._index], True

    def _colours(self) -> np.ndarray:
        """(len(geoms), 3) the object's geoms' colours now (painting changes
        geom rgba), by MuJoCo's renderer's rule: a geom's own rgba, unless it
        has a material and its rgba is the default (decided when the sensor is
        made; later changes of such a geom's rgba are not seen)."""
        rgb = self.model.geom_rgba[self.geoms, :3]
        if self._material_rows.size:
            rgb[self._material_rows] = self._material_rgb
        return rgb



def _box_surface(model: mujoco.MjModel, geom: int):
    """Surface samples of a box geom in its own frame: points (s, 3), outward
    normals (s, 3) and the area each stands for (s,)."""
    if model.geom_type[geom] != mujoco.mjtGeom.mjGEOM_BOX:
        raise NotImplementedError(f"ground-truth features support box geoms; geom {geom} "
                                  f"({model.geom(geom).name!r}) is of type {model.geom_type[geom]}")
    half = model.geom_size[geom]
    points, normals, areas = [], [], []
    for axis in range(3):
        a, b = [i for i in range(3) if i != axis]
        na = max(1, math.ceil(2 * half[a] / SURFACE_SPACING))
        nb = max(1, math.ceil(2 * half[b] / SURFACE_SPACING))
        sa = (np.arange(na) + 0.5) / na * 2 * half[a] - half[a]
        sb = (np.arange(nb) + 0.5) / nb * 2 * half[b] - half[b]
        ga, gb = (g.ravel() for g in np.meshgrid(sa, sb, indexing="ij"))
        dA = (2 * half[a] / na) * (2 * half[b] / nb)
        for sign in (-1.0, 1.0):
            p = np.empty((len(ga), 3))
            p[:, a], p[:, b], p[:, axis] = ga, gb, sign * half[axis]
            n = np.zeros((len(ga), 3))
            n[:, axis] = sign
            points.append(p)
            normals.append(n)
            areas.append(np.full(len(ga), dA))
    return np.concatenate(points), np.concatenate(normals), np.concatenate(areas)
