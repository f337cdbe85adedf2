"""MuJoCo's own ray-geom intersections, compiled (numba, cached on disk,
``nogil``), for the lean sensor (:mod:`cgda_gym.world._lean_kernels`).

MuJoCo's engine_ray.c (ray_quad, ray_sphere, ray_box, ray_capsule,
ray_cylinder, ray_ellipsoid, ray_plane) written out operation for operation,
so that a pixel's hit distance is the one mj_multiRay returns:
:func:`ray_geom` casts one ray at one primitive geom, which :func:`prepare_rays`
made ready for every pixel of a frame.
"""

import numpy as np
from numba import njit

#: MuJoCo's mjMINVAL (mjtype.h), the smallest denominator its ray code divides by.
MJ_MINVAL = 1e-15
#: mjtGeom values of the primitive geoms cast here (plane, sphere, capsule,
#: ellipsoid, cylinder, box); any other type in the window falls back to mj_multiRay.
GEOM_PLANE, GEOM_SPHERE, GEOM_CAPSULE, GEOM_ELLIPSOID, GEOM_CYLINDER, GEOM_BOX = 0, 2, 3, 4, 5, 6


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
def ray_geom(gtype, geom, j, vv, vx, vy, vz):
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
def eliminated(g, geom_rgba, geom_matid, mat_rgba):
    """MuJoCo's ray_eliminate for what can change while running: an invisible
    geom (alpha 0, its own or its material's) is not hit."""
    mat = geom_matid[g]
    if mat < 0:
        return geom_rgba[g, 3] == 0
    return mat_rgba[mat, 3] == 0

@njit(cache=True, nogil=True)
def prepare_rays(g, t, geom_xpos, geom_xmat, geom_size, cam_pos, prep, n):
    """Fill prep[n] (19,) with what ray_geom needs of geom g (type t)."""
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
