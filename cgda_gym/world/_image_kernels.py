"""Compiled image kernels of the object sensor's captured frames (numba,
cached on disk, all ``nogil``: threads run frames of different worlds in
parallel).

Plain arrays in, plain numbers out; :mod:`cgda_gym.world.features` checks and
interprets. Two groups:

* the frame path: :func:`object_pixel_sums` over a captured window,
  :func:`projected_window`, :func:`world_rays` (the rays both raycast paths
  cast);
* the features: :func:`features_from_sums` and :func:`remember` (the sensor's
  memory and angle unwrapping), shared by both paths.

The lean sensor, one call per frame, is :mod:`cgda_gym.world._lean_kernels`,
built on MuJoCo's ray-geom intersections (:mod:`cgda_gym.world._ray_kernels`).
"""

import math

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def object_pixel_sums(seg, depth, is_object, slot, colours, row0, col0, fx, fy, cx, cy,
                      cam_mat, cam_pos, out):
    """Sums over the object's pixels of a window (seg, depth: (h, w)), each
    back-projected to the world with its depth. Writes ``out`` (12,):
    count, sum x, y, z, sum r, g, b, sum u, v, sum uu, vv, uv (u = column + 0.5,
    v = -(row + 0.5): image y up)."""
    out[:] = 0.0
    h, w = seg.shape
    for r in range(h):
        v = row0 + r + 0.5
        ry = -(v - cy) / fy
        for c in range(w):
            g = seg[r, c]
            z = depth[r, c]
            if g < 0 or z <= 0.0 or not is_object[g]:
                continue
            u = col0 + c + 0.5
            rx = (u - cx) / fx
            # camera frame (rx, ry, -1) * z, to world
            px = cam_pos[0] + z * (cam_mat[0, 0] * rx + cam_mat[0, 1] * ry - cam_mat[0, 2])
            py = cam_pos[1] + z * (cam_mat[1, 0] * rx + cam_mat[1, 1] * ry - cam_mat[1, 2])
            pz = cam_pos[2] + z * (cam_mat[2, 0] * rx + cam_mat[2, 1] * ry - cam_mat[2, 2])
            k = slot[g]
            vu = -v
            out[0] += 1.0
            out[1] += px
            out[2] += py
            out[3] += pz
            out[4] += colours[k, 0]
            out[5] += colours[k, 1]
            out[6] += colours[k, 2]
            out[7] += u
            out[8] += vu
            out[9] += u * u
            out[10] += vu * vu
            out[11] += u * vu


@njit(cache=True, nogil=True)
def projected_window(xpos, xmat, aabb, cam_pos, cam_mat, fx, fy, cx, cy, width, height, out):
    """The pixel window (row0, row1, col0, col1) that holds the projections of
    the geoms' bounding boxes (xpos (G, 3), xmat (G, 9), aabb (G, 6): centre
    and half sizes in the geom frame), a pixel of margin around it; the full
    image if a corner is at or behind the camera. Writes ``out`` (4,) int."""
    umin, umax, vmin, vmax = np.inf, -np.inf, np.inf, -np.inf
    for g in range(xpos.shape[0]):
        for corner in range(8):
            lx = aabb[g, 0] + (1.0 if corner & 1 else -1.0) * aabb[g, 3]
            ly = aabb[g, 1] + (1.0 if corner & 2 else -1.0) * aabb[g, 4]
            lz = aabb[g, 2] + (1.0 if corner & 4 else -1.0) * aabb[g, 5]
            # world, then camera frame (cam_mat columns are the camera axes)
            wx = xpos[g, 0] + xmat[g, 0] * lx + xmat[g, 1] * ly + xmat[g, 2] * lz - cam_pos[0]
            wy = xpos[g, 1] + xmat[g, 3] * lx + xmat[g, 4] * ly + xmat[g, 5] * lz - cam_pos[1]
            wz = xpos[g, 2] + xmat[g, 6] * lx + xmat[g, 7] * ly + xmat[g, 8] * lz - cam_pos[2]
            px = cam_mat[0, 0] * wx + cam_mat[1, 0] * wy + cam_mat[2, 0] * wz
            py = cam_mat[0, 1] * wx + cam_mat[1, 1] * wy + cam_mat[2, 1] * wz
            pz = cam_mat[0, 2] * wx + cam_mat[1, 2] * wy + cam_mat[2, 2] * wz
            if pz > -1e-6:
                out[0], out[1], out[2], out[3] = 0, height, 0, width
                return
            u = cx + fx * px / -pz
            v = cy - fy * py / -pz
            umin, umax = min(umin, u), max(umax, u)
            vmin, vmax = min(vmin, v), max(vmax, v)
    col0 = max(0, int(np.ceil(umin - 0.5)) - 1)
    col1 = min(width, int(np.floor(umax - 0.5)) + 2)
    row0 = max(0, int(np.ceil(vmin - 0.5)) - 1)
    row1 = min(height, int(np.floor(vmax - 0.5)) + 2)
    out[0], out[1], out[2], out[3] = row0, max(row0, row1), col0, max(col0, col1)


@njit(cache=True, nogil=True)
def _rgb_to_hsv(r, g, b):
    """colorsys.rgb_to_hsv, operation for operation."""
    maxc = max(r, g, b)
    minc = min(r, g, b)
    rangec = maxc - minc
    if minc == maxc:
        return 0.0, 0.0, maxc
    s = rangec / maxc
    rc = (maxc - r) / rangec
    gc = (maxc - g) / rangec
    bc = (maxc - b) / rangec
    if r == maxc:
        h = bc - gc
    elif g == maxc:
        h = 2.0 + rc - bc
    else:
        h = 4.0 + gc - rc
    h = (h / 6.0) % 1.0
    return h, s, maxc


@njit(cache=True, nogil=True)
def features_from_sums(sums, kinect_pixels, image_pixels, out):
    """The eight features (x, y, z, area, hue, saturation, value, angle) from a
    region's sums (see object_pixel_sums), as
    :func:`cgda_gym.world.features.features_from_sums` computes them. Writes out (8,)."""
    total = sums[0]
    mx = sums[1] / total
    my = sums[2] / total
    mz = sums[3] / total
    r = min(max(sums[4] / total, 0.0), 1.0)
    g = min(max(sums[5] / total, 0.0), 1.0)
    b = min(max(sums[6] / total, 0.0), 1.0)
    mu = sums[7] / total
    mv = sums[8] / total
    muu = sums[9] / total
    mvv = sums[10] / total
    muv = sums[11] / total
    hue, sat, val = _rgb_to_hsv(r, g, b)
    mu20 = muu - mu * mu
    mu02 = mvv - mv * mv
    mu11 = muv - mu * mv
    angle = 0.5 * math.degrees(math.atan2(2 * mu11, mu20 - mu02))
    if angle <= -90.0:
        angle += 180.0
    out[0], out[1], out[2] = mx, my, mz
    out[3] = total * kinect_pixels / image_pixels
    out[4], out[5], out[6], out[7] = hue * 360.0, sat, val, angle


@njit(cache=True, nogil=True)
def remember(values, state, index, min_pixels, total, out):
    """The sensor's memory: with at least ``min_pixels`` pixels, unwrap the
    angle (values[7]) against the last one seen (state[8], NaN before the
    first) and keep values as the last seen (state[:8]); else repeat the last
    seen. Writes the selected features out[k] = state[index[k]] and returns
    whether the object was visible."""
    if total < min_pixels:
        for k in range(index.shape[0]):
            out[k] = state[index[k]]
        return False
    if not np.isnan(state[8]):
        values[7] += 180.0 * np.rint((state[8] - values[7]) / 180.0)
    state[8] = values[7]
    for k in range(8):
        state[k] = values[k]
    for k in range(index.shape[0]):
        out[k] = values[index[k]]
    return True


@njit(cache=True, nogil=True)
def world_rays(r0, r1, c0, c1, fx, fy, cx, cy, R, out):
    """World directions (k, 3) of the rays of window rows r0:r1, columns
    c0:c1, row-major, each the camera-frame ((c + 0.5 - cx) / fx,
    -(r + 0.5 - cy) / fy, -1) rotated by R (cam_xmat, (9,)): the rays both
    raycast paths cast."""
    k = 0
    for r in range(r0, r1):
        ry = -(r + 0.5 - cy) / fy
        for c in range(c0, c1):
            rx = (c + 0.5 - cx) / fx
            out[k, 0] = R[0] * rx + R[1] * ry - R[2]
            out[k, 1] = R[3] * rx + R[4] * ry - R[5]
            out[k, 2] = R[6] * rx + R[7] * ry - R[8]
            k += 1
