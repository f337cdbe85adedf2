"""Compiled image kernels for the object sensor (numba, cached on disk, all
``nogil``: threads run frames of different worlds in parallel).

Plain arrays in, plain numbers out; :mod:`cgda_gym.world.features` checks and
interprets. Three groups:

* the frame path: :func:`object_pixel_sums` over a captured window,
  :func:`projected_window`, :func:`world_rays` (the rays both raycast paths
  cast);
* the features: :func:`features_from_sums` and :func:`remember` (the sensor's
  memory and angle unwrapping), shared by both paths;
* the lean sensor: :func:`observe_object`, one call per frame, built on
  MuJoCo's ray-geom intersections written out operation for operation
  (:func:`_ray_geom`) and a culling of the geoms to those that can be hit in
  the object's window in front of it.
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


# ------------------------------------------------------------------ ray casting
# The lean sensor's ray casting: MuJoCo's own ray-geom intersections
# (engine_ray.c: ray_quad, ray_sphere, ray_box, ray_capsule, ray_cylinder,
# ray_ellipsoid, ray_plane), written out operation for operation so that a
# pixel's hit distance is the one mj_multiRay returns, cast only against the
# geoms that can be seen in the object's window.

#: MuJoCo's mjMINVAL (mjtype.h), the smallest denominator its ray code divides by.
MJ_MINVAL = 1e-15
#: mjtGeom values of the primitive geoms cast here (plane, sphere, capsule,
#: ellipsoid, cylinder, box); any other type in the window falls back to mj_multiRay.
GEOM_PLANE, GEOM_SPHERE, GEOM_CAPSULE, GEOM_ELLIPSOID, GEOM_CYLINDER, GEOM_BOX = 0, 2, 3, 4, 5, 6
#: Side of the square pixel cells that bin the geoms a pixel may see.
CELL_PIXELS = 4
#: At most this many cells: bigger windows get bigger cells.
MAX_CELLS = 1024
#: Geoms listed per cell; a fuller cell tests every geom of the window.
CELL_CAPACITY = 24
#: Margin, metres, of the depth and frustum tests that drop geoms which cannot
#: be hit in front of the object (far above the rounding of the ray code).
CULL_MARGIN = 1e-6
#: Margin, pixels, of a geom's projected bounding box: the pixels whose
#: centres it holds can see the geom (rounding in the ray code is ~1e-12 pixels).
PIXEL_MARGIN = 1e-6
#: observe_object's return values.
NOT_VISIBLE, VISIBLE, FALLBACK = 0, 1, -1


@njit(cache=True, nogil=True, inline="always")
def _quad_lo(a, b, c):
    """ray_quad: the smallest non-negative root of a x^2 + 2 b x + c = 0, else -1."""
    det = b * b - a * c
    if det < 0 or a < MJ_MINVAL:
        return -1.0
    det = np.sqrt(det)
    x0 = (-b - det) / a
    if x0 >= 0:
        return x0
    x1 = (-b + det) / a
    if x1 >= 0:
        return x1
    return -1.0


@njit(cache=True, nogil=True, inline="always")
def _quad_both(a, b, c):
    """ray_quad's two roots (x0 <= x1), both -1 without real ones."""
    det = b * b - a * c
    if det < 0 or a < MJ_MINVAL:
        return -1.0, -1.0
    det = np.sqrt(det)
    return (-b - det) / a, (-b + det) / a


@njit(cache=True, nogil=True, inline="always")
def _sphere(vv, vx, vy, vz, dx, dy, dz, c):
    """ray_sphere with ``dif = pnt - pos`` (dx, dy, dz), ``vv = vec . vec`` and
    ``c = dif . dif - dist_sqr`` precomputed (the same values MuJoCo computes)."""
    b = vx * dx + vy * dy + vz * dz
    return _quad_lo(vv, b, c)


@njit(cache=True, nogil=True, inline="always")
def _sphere_hit(vv, vx, vy, vz, dx, dy, dz, c):
    """``_sphere(...) >= 0`` without its division (and mostly without its root):
    a root x = (-b +- sqrt(det)) / a with a > 0 is >= 0 exactly when its
    numerator is, and the larger one's is when b <= 0 or sqrt(det) >= b."""
    b = vx * dx + vy * dy + vz * dz
    det = b * b - vv * c
    if det < 0 or vv < MJ_MINVAL:
        return False
    return b <= 0 or np.sqrt(det) >= b


@njit(cache=True, nogil=True, inline="always")
def _ray_geom(gtype, geom, j, vv, vx, vy, vz):
    """Distance along the ray (pnt + x vec) to one primitive geom, -1 for a miss.

    ``geom[j]`` holds what observe_object prepared for the geom, the same for
    every pixel: its xmat (0:9), size (9:12), the ray origin in its frame
    (ray_map's lpnt, 12:15), pnt - pos (15:18) and dif . dif minus the squared
    radius of its bounding sphere test (18; ray_box, ray_capsule,
    ray_cylinder; the sphere itself for a sphere)."""
    dx, dy, dz, c_bound = geom[j, 15], geom[j, 16], geom[j, 17], geom[j, 18]
    if gtype == GEOM_SPHERE:
        return _sphere(vv, vx, vy, vz, dx, dy, dz, c_bound)
    if gtype != GEOM_PLANE and gtype != GEOM_ELLIPSOID:
        if not _sphere_hit(vv, vx, vy, vz, dx, dy, dz, c_bound):
            return -1.0
    # ray_map: lvec = mat' vec
    l0 = geom[j, 0] * vx + geom[j, 3] * vy + geom[j, 6] * vz
    l1 = geom[j, 1] * vx + geom[j, 4] * vy + geom[j, 7] * vz
    l2 = geom[j, 2] * vx + geom[j, 5] * vy + geom[j, 8] * vz
    p0, p1, p2 = geom[j, 12], geom[j, 13], geom[j, 14]
    s0, s1, s2 = geom[j, 9], geom[j, 10], geom[j, 11]
    if gtype == GEOM_BOX:
        x = -1.0
        if abs(l0) > MJ_MINVAL:
            for side in (-1.0, 1.0):
                sol = (side * s0 - p0) / l0
                if sol >= 0:
                    q0 = p1 + sol * l1
                    q1 = p2 + sol * l2
                    if abs(q0) <= s1 and abs(q1) <= s2 and (x < 0 or sol < x):
                        x = sol
        if abs(l1) > MJ_MINVAL:
            for side in (-1.0, 1.0):
                sol = (side * s1 - p1) / l1
                if sol >= 0:
                    q0 = p0 + sol * l0
                    q1 = p2 + sol * l2
                    if abs(q0) <= s0 and abs(q1) <= s2 and (x < 0 or sol < x):
                        x = sol
        if abs(l2) > MJ_MINVAL:
            for side in (-1.0, 1.0):
                sol = (side * s2 - p2) / l2
                if sol >= 0:
                    q0 = p0 + sol * l0
                    q1 = p1 + sol * l1
                    if abs(q0) <= s0 and abs(q1) <= s1 and (x < 0 or sol < x):
                        x = sol
        return x
    if gtype == GEOM_CAPSULE:
        x = -1.0
        a = l0 * l0 + l1 * l1
        b = l0 * p0 + l1 * p1
        c = p0 * p0 + p1 * p1 - s0 * s0
        sol = _quad_lo(a, b, c)
        if sol >= 0 and abs(p2 + sol * l2) <= s1:
            x = sol
        a = l0 * l0 + l1 * l1 + l2 * l2
        d2 = p2 - s1
        b = l0 * p0 + l1 * p1 + l2 * d2
        c = p0 * p0 + p1 * p1 + d2 * d2 - s0 * s0
        xa, xb = _quad_both(a, b, c)
        if xa >= 0 and p2 + xa * l2 >= s1 and (x < 0 or xa < x):
            x = xa
        if xb >= 0 and p2 + xb * l2 >= s1 and (x < 0 or xb < x):
            x = xb
        d2 = p2 + s1
        b = l0 * p0 + l1 * p1 + l2 * d2
        c = p0 * p0 + p1 * p1 + d2 * d2 - s0 * s0
        xa, xb = _quad_both(a, b, c)
        if xa >= 0 and p2 + xa * l2 <= -s1 and (x < 0 or xa < x):
            x = xa
        if xb >= 0 and p2 + xb * l2 <= -s1 and (x < 0 or xb < x):
            x = xb
        return x
    if gtype == GEOM_CYLINDER:
        x = -1.0
        if abs(l2) > MJ_MINVAL:
            for side in (-1.0, 1.0):
                sol = (side * s1 - p2) / l2
                if sol >= 0:
                    q0 = p0 + sol * l0
                    q1 = p1 + sol * l1
                    if q0 * q0 + q1 * q1 <= s0 * s0 and (x < 0 or sol < x):
                        x = sol
        a = l0 * l0 + l1 * l1
        b = l0 * p0 + l1 * p1
        c = p0 * p0 + p1 * p1 - s0 * s0
        sol = _quad_lo(a, b, c)
        if sol >= 0 and abs(p2 + sol * l2) <= s1 and (x < 0 or sol < x):
            x = sol
        return x
    if gtype == GEOM_ELLIPSOID:
        i0 = 1 / (s0 * s0)
        i1 = 1 / (s1 * s1)
        i2 = 1 / (s2 * s2)
        a = i0 * l0 * l0 + i1 * l1 * l1 + i2 * l2 * l2
        b = i0 * l0 * p0 + i1 * l1 * p1 + i2 * l2 * p2
        c = i0 * p0 * p0 + i1 * p1 * p1 + i2 * p2 * p2 - 1
        return _quad_lo(a, b, c)
    # plane: only its front face, within its rendered rectangle if it has one
    if l2 > -MJ_MINVAL:
        return -1.0
    x = -p2 / l2
    if x < 0:
        return -1.0
    q0 = p0 + x * l0
    q1 = p1 + x * l1
    if (s0 <= 0 or abs(q0) <= s0) and (s1 <= 0 or abs(q1) <= s1):
        return x
    return -1.0


@njit(cache=True, nogil=True, inline="always")
def _eliminated(g, geom_rgba, geom_matid, mat_rgba):
    """MuJoCo's ray_eliminate for what can change while running: an invisible
    geom (alpha 0, its own or its material's) is not hit."""
    mat = geom_matid[g]
    if mat < 0:
        return geom_rgba[g, 3] == 0
    return mat_rgba[mat, 3] == 0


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


@njit(cache=True, nogil=True)
def _prepare(g, t, geom_xpos, geom_xmat, geom_size, cam_pos, prep, n):
    """Fill prep[n] (19,) with what _ray_geom needs of geom g (type t)."""
    dx = cam_pos[0] - geom_xpos[g, 0]
    dy = cam_pos[1] - geom_xpos[g, 1]
    dz = cam_pos[2] - geom_xpos[g, 2]
    for q in range(9):
        prep[n, q] = geom_xmat[g, q]
    s0, s1, s2 = geom_size[g, 0], geom_size[g, 1], geom_size[g, 2]
    prep[n, 9], prep[n, 10], prep[n, 11] = s0, s1, s2
    # ray_map: lpnt = mat' (pnt - pos), the same for every pixel
    prep[n, 12] = prep[n, 0] * dx + prep[n, 3] * dy + prep[n, 6] * dz
    prep[n, 13] = prep[n, 1] * dx + prep[n, 4] * dy + prep[n, 7] * dz
    prep[n, 14] = prep[n, 2] * dx + prep[n, 5] * dy + prep[n, 8] * dz
    prep[n, 15], prep[n, 16], prep[n, 17] = dx, dy, dz
    if t == GEOM_BOX:
        ssz = s0 * s0 + s1 * s1 + s2 * s2
    elif t == GEOM_CAPSULE:
        ssz = (s0 + s1) * (s0 + s1)
    elif t == GEOM_CYLINDER:
        ssz = s0 * s0 + s1 * s1
    else:
        ssz = s0 * s0
    prep[n, 18] = dx * dx + dy * dy + dz * dz - ssz


@njit(cache=True, nogil=True)
def _bin(n, boxes, near, r0, c0, cell, ncc, counts, lists):
    """Per cell of the window, the geoms (of n) whose pixel boxes overlap it,
    nearest bounding box first (a pixel stops at the first geom that cannot
    come nearer than its best hit so far); a cell with more than the lists
    hold gets count -1 (test every geom)."""
    counts[:] = 0
    cap = lists.shape[1]
    for j in range(n):
        for cr in range((boxes[j, 0] - r0) // cell, (boxes[j, 1] - 1 - r0) // cell + 1):
            for cc in range((boxes[j, 2] - c0) // cell, (boxes[j, 3] - 1 - c0) // cell + 1):
                k = cr * ncc + cc
                m = counts[k]
                if m < 0:
                    continue
                if m >= cap:
                    counts[k] = -1
                    continue
                q = m  # insertion by near depth
                while q > 0 and near[lists[k, q - 1]] > near[j]:
                    lists[k, q] = lists[k, q - 1]
                    q -= 1
                lists[k, q] = j
                counts[k] = m + 1


@njit(cache=True, nogil=True)
def _corners(g, geom_xpos, geom_xmat, geom_aabb, cam_pos, R, out, n):
    """out[n] (8, 3): the corners of geom g's bounding box in the camera frame
    (x right, y up, z backwards: depth is -z)."""
    ex = geom_xpos[g, 0] - cam_pos[0]
    ey = geom_xpos[g, 1] - cam_pos[1]
    ez = geom_xpos[g, 2] - cam_pos[2]
    a0, a1, a2 = geom_aabb[g, 0], geom_aabb[g, 1], geom_aabb[g, 2]
    h0, h1, h2 = geom_aabb[g, 3], geom_aabb[g, 4], geom_aabb[g, 5]
    for i in range(3):
        # row i of the camera-from-geom rotation R' xmat
        m0 = R[i] * geom_xmat[g, 0] + R[3 + i] * geom_xmat[g, 3] + R[6 + i] * geom_xmat[g, 6]
        m1 = R[i] * geom_xmat[g, 1] + R[3 + i] * geom_xmat[g, 4] + R[6 + i] * geom_xmat[g, 7]
        m2 = R[i] * geom_xmat[g, 2] + R[3 + i] * geom_xmat[g, 5] + R[6 + i] * geom_xmat[g, 8]
        centre = R[i] * ex + R[3 + i] * ey + R[6 + i] * ez + m0 * a0 + m1 * a1 + m2 * a2
        d0, d1, d2 = m0 * h0, m1 * h1, m2 * h2
        for corner in range(8):
            out[n, corner, i] = centre + (d0 if corner & 1 else -d0) \
                + (d1 if corner & 2 else -d1) + (d2 if corner & 4 else -d2)


@njit(cache=True, nogil=True)
def _box_of(corners, n, fx, fy, cx, cy, r0, r1, c0, c1, boxes):
    """boxes[n] = (row0, row1, col0, col1): the pixels of the window (r0, r1,
    c0, c1) whose centres lie where a bounding box (its camera-frame corners,
    corners[n]) projects, within PIXEL_MARGIN; the whole window if a corner
    is at or behind the camera. Returns the least and the greatest depth of
    a corner."""
    umin, umax, vmin, vmax = np.inf, -np.inf, np.inf, -np.inf
    nearest, farthest = np.inf, -np.inf
    behind = False
    for corner in range(8):
        depth = -corners[n, corner, 2]
        nearest = min(nearest, depth)
        farthest = max(farthest, depth)
        if depth < 1e-6:
            behind = True
            continue
        inv = 1.0 / depth
        u = cx + fx * corners[n, corner, 0] * inv
        v = cy - fy * corners[n, corner, 1] * inv
        umin, umax = min(umin, u), max(umax, u)
        vmin, vmax = min(vmin, v), max(vmax, v)
    if behind:
        boxes[n, 0], boxes[n, 1], boxes[n, 2], boxes[n, 3] = r0, r1, c0, c1
    else:
        lo = max(r0, int(np.ceil(vmin - 0.5 - PIXEL_MARGIN)))
        boxes[n, 0] = lo
        boxes[n, 1] = max(lo, min(r1, int(np.floor(vmax - 0.5 + PIXEL_MARGIN)) + 1))
        lo = max(c0, int(np.ceil(umin - 0.5 - PIXEL_MARGIN)))
        boxes[n, 2] = lo
        boxes[n, 3] = max(lo, min(c1, int(np.floor(umax - 0.5 + PIXEL_MARGIN)) + 1))
    return nearest, farthest


@njit(cache=True, nogil=True)
def _plane_can_hide(g, geom_xpos, geom_xmat, geom_rbound, cam_pos, objects, n_obj):
    """Whether plane geom g can be hit in front of the object: MuJoCo's rays
    hit a plane's front face only, so not if the camera is behind it, nor if
    the camera and the bounding sphere of every object geom (``objects[:n_obj]``)
    are in front of it (a segment between two points in front never crosses
    it)."""
    m = geom_xmat[g]
    nx, ny, nz = m[2], m[5], m[8]  # the plane's normal (its z axis), world frame
    ox, oy, oz = geom_xpos[g, 0], geom_xpos[g, 1], geom_xpos[g, 2]
    cam = nx * (cam_pos[0] - ox) + ny * (cam_pos[1] - oy) + nz * (cam_pos[2] - oz)
    if cam < -CULL_MARGIN:
        return False
    if cam <= CULL_MARGIN:
        return True
    for i in range(n_obj):
        o = objects[i]
        height = nx * (geom_xpos[o, 0] - ox) + ny * (geom_xpos[o, 1] - oy) + nz * (geom_xpos[o, 2] - oz)
        if height - geom_rbound[o] <= CULL_MARGIN:
            return True
    return False


@njit(cache=True, nogil=True)
def observe_object(cam_xpos, cam_xmat, cam_id, geom_xpos, geom_xmat, geom_size, geom_aabb,
                   geom_rbound, geom_type, geom_rgba, geom_matid, mat_rgba, seen, is_object,
                   slot, material_rgb, use_material, fx, fy, cx, cy, width, height,
                   kinect_pixels, min_pixels, state, index, work, out):
    """One frame of the lean sensor in one call: the object's pixel window,
    the geoms that can be hit there in front of it, a ray per pixel against
    those only, the object pixels' sums (as object_pixel_sums over the frame
    that casting every pixel would give), the features, the sensor's memory.

    Per pixel, the object's geoms are cast first; only if one is hit, the
    other geoms whose bounding box reaches nearer than that hit: one of them
    hides the pixel if it is hit nearer, or as near with a smaller id (the
    geom mj_ray would report: the nearest hit, the smallest id among equally
    near ones). A pixel only tests the geoms whose projected bounding box
    holds its centre (binned in cells of the window), nearest box first, and
    stops at the first that cannot come nearer than its best hit.

    Args:
        seen: (S,) ids of the geoms the camera's groups see, ascending
            (object geoms included); is_object, slot: (ngeom + 1,) per geom;
            material_rgb (K, 3), use_material (K,): the object geoms'
            colours by MuJoCo's renderer's rule (see ObjectSensor._colours).
        state, index, out: as :func:`remember`; work: (20,) scratch (the
            12 sums, then the 8 features).

    Returns VISIBLE, NOT_VISIBLE or FALLBACK (a geom that is not a primitive
    could be hit: cast this frame with mj_multiRay instead).
    """
    sums = work[:12]
    feats = work[12:20]
    sums[:] = 0.0
    cam_pos = cam_xpos[cam_id]
    R = cam_xmat[cam_id]
    n_seen = seen.shape[0]
    hits = np.empty(n_seen, dtype=np.int64)     # geom ids: the object's, then the others
    types = np.empty(n_seen, dtype=np.int64)
    near = np.empty(n_seen)                     # least depth of its bounding box
    boxes = np.empty((n_seen, 4), dtype=np.int64)
    prep = np.empty((n_seen, 19))               # see _ray_geom
    corners = np.empty((n_seen, 8, 3))

    # the object's geoms: their boxes in the image, the window that holds them all
    n = 0
    far = -np.inf
    r0, r1, c0, c1 = height, 0, width, 0
    for i in range(n_seen):
        g = seen[i]
        if not is_object[g] or _eliminated(g, geom_rgba, geom_matid, mat_rgba):
            continue
        _corners(g, geom_xpos, geom_xmat, geom_aabb, cam_pos, R, corners, n)
        nearest, farthest = _box_of(corners, n, fx, fy, cx, cy, 0, height, 0, width, boxes)
        far = max(far, farthest)
        if farthest <= 0 or boxes[n, 0] >= boxes[n, 1] or boxes[n, 2] >= boxes[n, 3]:
            continue
        t = geom_type[g]
        if t != GEOM_PLANE and t != GEOM_SPHERE and t != GEOM_CAPSULE and \
                t != GEOM_ELLIPSOID and t != GEOM_CYLINDER and t != GEOM_BOX:
            return FALLBACK
        r0, r1 = min(r0, boxes[n, 0]), max(r1, boxes[n, 1])
        c0, c1 = min(c0, boxes[n, 2]), max(c1, boxes[n, 3])
        _prepare(g, t, geom_xpos, geom_xmat, geom_size, cam_pos, prep, n)
        hits[n] = g
        types[n] = t
        near[n] = nearest - CULL_MARGIN
        n += 1
    n_o = n
    h = r1 - r0
    w = c1 - c0
    if n_o == 0 or h <= 0 or w <= 0:
        return remember(feats, state, index, min_pixels, 0.0, out)
    far += CULL_MARGIN

    # the other geoms that may be hit in the window in front of the object
    tl = (c0 - cx) / fx      # x / depth at the window's left and right edges,
    tr = (c1 - cx) / fx
    tt = (cy - r0) / fy      # y / depth at its top and bottom
    tb = (cy - r1) / fy
    # a sphere of radius rb is outside a side if its centre is farther out than rb * these
    sl, sr, st, sb = np.sqrt(1 + tl * tl), np.sqrt(1 + tr * tr), np.sqrt(1 + tt * tt), \
        np.sqrt(1 + tb * tb)
    for i in range(n_seen):
        g = seen[i]
        if is_object[g] or _eliminated(g, geom_rgba, geom_matid, mat_rgba):
            continue
        t = geom_type[g]
        if t == GEOM_PLANE:
            if not _plane_can_hide(g, geom_xpos, geom_xmat, geom_rbound, cam_pos, hits, n_o):
                continue
            boxes[n, 0], boxes[n, 1], boxes[n, 2], boxes[n, 3] = r0, r1, c0, c1
            near[n] = -np.inf
        else:
            # its bounding sphere: behind the object, behind the camera, outside a side of the window
            rb = geom_rbound[g] + CULL_MARGIN
            ex = geom_xpos[g, 0] - cam_pos[0]
            ey = geom_xpos[g, 1] - cam_pos[1]
            ez = geom_xpos[g, 2] - cam_pos[2]
            qx = R[0] * ex + R[3] * ey + R[6] * ez
            qy = R[1] * ex + R[4] * ey + R[7] * ez
            depth = -(R[2] * ex + R[5] * ey + R[8] * ez)
            if depth - rb > far or depth + rb < 0:
                continue
            if (tl * depth - qx) > rb * sl or (qx - tr * depth) > rb * sr or \
                    (qy - tt * depth) > rb * st or (tb * depth - qy) > rb * sb:
                continue
            # then its bounding box
            _corners(g, geom_xpos, geom_xmat, geom_aabb, cam_pos, R, corners, n)
            nearest, farthest = _box_of(corners, n, fx, fy, cx, cy, r0, r1, c0, c1, boxes)
            if boxes[n, 0] >= boxes[n, 1] or boxes[n, 2] >= boxes[n, 3] or \
                    farthest < -CULL_MARGIN or nearest > far:
                continue
            near[n] = nearest - CULL_MARGIN
        if t != GEOM_PLANE and t != GEOM_SPHERE and t != GEOM_CAPSULE and \
                t != GEOM_ELLIPSOID and t != GEOM_CYLINDER and t != GEOM_BOX:
            return FALLBACK
        _prepare(g, t, geom_xpos, geom_xmat, geom_size, cam_pos, prep, n)
        hits[n] = g
        types[n] = t
        n += 1

    # bin them into cells of the window, the object's geoms and the others apart
    cell = CELL_PIXELS
    while ((h + cell - 1) // cell) * ((w + cell - 1) // cell) > MAX_CELLS:
        cell *= 2
    ncr = (h + cell - 1) // cell
    ncc = (w + cell - 1) // cell
    obj_counts = np.empty(ncr * ncc, dtype=np.int64)
    obj_lists = np.empty((ncr * ncc, CELL_CAPACITY), dtype=np.int64)
    _bin(n_o, boxes, near, r0, c0, cell, ncc, obj_counts, obj_lists)
    occ_counts = np.empty(ncr * ncc, dtype=np.int64)
    occ_lists = np.empty((ncr * ncc, CELL_CAPACITY), dtype=np.int64)
    _bin(n - n_o, boxes[n_o:], near[n_o:], r0, c0, cell, ncc, occ_counts, occ_lists)

    # a ray per pixel, row-major (the order object_pixel_sums adds in)
    for r in range(r0, r1):
        v = r + 0.5
        ry = -(v - cy) / fy
        crow = ((r - r0) // cell) * ncc
        for c in range(c0, c1):
            k = crow + (c - c0) // cell
            cnt = obj_counts[k]
            if cnt == 0:
                continue
            u = c + 0.5
            rx = (u - cx) / fx
            vx = R[0] * rx + R[1] * ry - R[2]
            vy = R[3] * rx + R[4] * ry - R[5]
            vz = R[6] * rx + R[7] * ry - R[8]
            vv = vx * vx + vy * vy + vz * vz
            best = -1.0
            bestg = -1
            for q in range(cnt if cnt > 0 else n_o):
                j = obj_lists[k, q] if cnt > 0 else q
                if best >= 0 and near[j] > best:
                    if cnt > 0:
                        break  # the rest of the cell's list is farther still
                    continue
                if r < boxes[j, 0] or r >= boxes[j, 1] or c < boxes[j, 2] or c >= boxes[j, 3]:
                    continue
                x = _ray_geom(types[j], prep, j, vv, vx, vy, vz)
                g = hits[j]
                if x >= 0 and (best < 0 or x < best or (x == best and g < bestg)):
                    best = x
                    bestg = g
            if bestg < 0 or best <= 0.0:
                continue
            cnt = occ_counts[k]
            hidden = False
            for q in range(cnt if cnt > 0 else n - n_o):
                j = n_o + (occ_lists[k, q] if cnt > 0 else q)
                if near[j] > best:
                    if cnt > 0:
                        break  # the rest of the cell's list is farther still
                    continue
                if r < boxes[j, 0] or r >= boxes[j, 1] or c < boxes[j, 2] or c >= boxes[j, 3]:
                    continue
                x = _ray_geom(types[j], prep, j, vv, vx, vy, vz)
                if x >= 0 and (x < best or (x == best and hits[j] < bestg)):
                    hidden = True
                    break
            if hidden:
                continue
            z = best
            pxw = cam_pos[0] + z * (R[0] * rx + R[1] * ry - R[2])
            pyw = cam_pos[1] + z * (R[3] * rx + R[4] * ry - R[5])
            pzw = cam_pos[2] + z * (R[6] * rx + R[7] * ry - R[8])
            ks = slot[bestg]
            if use_material[ks]:
                cr_, cg_, cb_ = material_rgb[ks, 0], material_rgb[ks, 1], material_rgb[ks, 2]
            else:
                cr_, cg_, cb_ = geom_rgba[bestg, 0], geom_rgba[bestg, 1], geom_rgba[bestg, 2]
            vu = -v
            sums[0] += 1.0
            sums[1] += pxw
            sums[2] += pyw
            sums[3] += pzw
            sums[4] += cr_
            sums[5] += cg_
            sums[6] += cb_
            sums[7] += u
            sums[8] += vu
            sums[9] += u * u
            sums[10] += vu * vu
            sums[11] += u * vu
    if sums[0] >= min_pixels:
        features_from_sums(sums, kinect_pixels, width * height, feats)
    return remember(feats, state, index, min_pixels, sums[0], out)
