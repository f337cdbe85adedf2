"""The lean object sensor in one compiled call per frame (numba, cached on
disk, ``nogil``): :func:`observe_object` finds the object's pixel window,
culls the geoms to those that can be hit there in front of it (bounding
boxes binned in pixel cells), casts a ray per pixel against those only with
MuJoCo's ray-geom intersections (:mod:`cgda_gym.world._ray_kernels`), and
sums the object's pixels into features as the captured-frame path does
(:mod:`cgda_gym.world._image_kernels`).
"""

import numpy as np
from numba import njit

from ._image_kernels import features_from_sums, remember
from ._ray_kernels import (GEOM_BOX, GEOM_CAPSULE, GEOM_CYLINDER, GEOM_ELLIPSOID, GEOM_PLANE,
                           GEOM_SPHERE, eliminated, prepare_rays, ray_geom)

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
    prep = np.empty((n_seen, 19))               # see ray_geom
    corners = np.empty((n_seen, 8, 3))

    # the object's geoms: their boxes in the image, the window that holds them all
    n = 0
    far = -np.inf
    r0, r1, c0, c1 = height, 0, width, 0
    for i in range(n_seen):
        g = seen[i]
        if not is_object[g] or eliminated(g, geom_rgba, geom_matid, mat_rgba):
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
        prepare_rays(g, t, geom_xpos, geom_xmat, geom_size, cam_pos, prep, n)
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
        if is_object[g] or eliminated(g, geom_rgba, geom_matid, mat_rgba):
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
        prepare_rays(g, t, geom_xpos, geom_xmat, geom_size, cam_pos, prep, n)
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
                x = ray_geom(types[j], prep, j, vv, vx, vy, vz)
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
                x = ray_geom(types[j], prep, j, vv, vx, vy, vz)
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
