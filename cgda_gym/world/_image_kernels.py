"""Compiled image kernels for the object sensor (numba, cached on disk).

Plain arrays in, plain numbers out; :mod:`cgda_gym.world.features` checks and
interprets.
"""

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
