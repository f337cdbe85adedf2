"""Compiled dynamic-time-warping kernels (numba, cached on disk).

Plain arrays in, plain numbers out; no checking here: :mod:`cgda_gym.core.dtw`
validates and converts before it calls these. Every kernel computes, for one
pair of 1-D series ``x`` (length N) and ``y`` (length M), the accumulated cost

    A(i, j) = |x[i] - y[j]| + min(A(i-1, j), A(i, j-1), A(i-1, j-1)),  A(0, 0) = |x[0] - y[0]|

and returns A(N-1, M-1), in O(M) memory. ``radius < 0`` means no band; else
cell (i, j) is allowed when ``i - radius <= j <= i + (M - N) + radius`` (for
N <= M, and the mirror image for N > M): the Sakoe-Chiba band as tslearn
defines it, widened by the difference in length so the last cell stays
reachable.
"""

import numpy as np
from numba import njit

_INF = np.inf


@njit(cache=True, nogil=True)
def _unbanded(x, y, row):
    """A(N-1, M-1) with no band; ``row`` is scratch of length >= M.

    Rows are swept four at a time: cell (i+1, j) needs (i, j) from the same
    sweep, so the four dependent min-and-add chains overlap in the processor's
    pipeline instead of running one after another (2-3x faster at N = 500
    than one row at a time; the operations, and so the result, are the same).
    """
    n = x.shape[0]
    m = y.shape[0]
    acc = 0.0
    for j in range(m):
        acc += abs(x[0] - y[j])
        row[j] = acc
    i = 1
    while i + 3 < n:
        xa, xb, xc, xd = x[i], x[i + 1], x[i + 2], x[i + 3]
        # A(r, 0) only comes from above; l* hold A(r, j-1), d* hold A(r-1, j-1).
        da = row[0]
        la = abs(xa - y[0]) + da
        lb = abs(xb - y[0]) + la
        lc = abs(xc - y[0]) + lb
        ld = abs(xd - y[0]) + lc
        row[0] = ld
        db, dc, dd = la, lb, lc
        for j in range(1, m):
            yj = y[j]
            up = row[j]
            a = abs(xa - yj) + min(min(da, up), la)
            b = abs(xb - yj) + min(min(db, a), lb)
            c = abs(xc - yj) + min(min(dc, b), lc)
            d = abs(xd - yj) + min(min(dd, c), ld)
            row[j] = d
            da, db, dc, dd = up, a, b, c
            la, lb, lc, ld = a, b, c, d
        i += 4
    while i < n:
        xa = x[i]
        da = row[0]
        la = abs(xa - y[0]) + da
        row[0] = la
        for j in range(1, m):
            up = row[j]
            a = abs(xa - y[j]) + min(min(da, up), la)
            row[j] = a
            da, la = up, a
        i += 1
    return row[m - 1]


@njit(cache=True, nogil=True)
def _banded(x, y, radius, row):
    """A(N-1, M-1) within the band, for N <= M; ``row`` is scratch of length >= M."""
    n = x.shape[0]
    m = y.shape[0]
    width_hi = (m - n) + radius
    # Row 0: only moves to the right. Cells never reached stay infinite: the
    # band's ends only move right, so a cell right of every band so far is
    # still the infinity written here when a later row first reads it.
    hi = min(m, width_hi + 1)
    acc = 0.0
    for j in range(hi):
        acc += abs(x[0] - y[j])
        row[j] = acc
    for j in range(hi, m):
        row[j] = _INF
    for i in range(1, n):
        lo = max(0, i - radius)
        hi = min(m, i + width_hi + 1)
        xi = x[i]
        # diag holds A(i-1, j-1) while row[j] still holds A(i-1, j).
        if lo == 0:
            diag = row[0]
            left = abs(xi - y[0]) + diag
            row[0] = left
            start = 1
        else:
            diag = row[lo - 1]
            row[lo - 1] = _INF
            left = _INF
            start = lo
        for j in range(start, hi):
            up = row[j]
            left = abs(xi - y[j]) + min(min(diag, up), left)
            diag = up
            row[j] = left
    return row[m - 1]


@njit(cache=True, nogil=True)
def _accumulated(x, y, radius, row):
    """A(N-1, M-1) for 1-D ``x`` (N,), ``y`` (M,) with N <= M; ``radius < 0``
    means no band; ``row`` is scratch of length >= M."""
    if radius < 0:
        return _unbanded(x, y, row)
    return _banded(x, y, radius, row)


@njit(cache=True, nogil=True)
def dtw_1d(x, y, radius):
    """Accumulated DTW cost of two 1-D float64 series."""
    if x.shape[0] > y.shape[0]:
        x, y = y, x
    row = np.empty(y.shape[0])
    return _accumulated(x, y, radius, row)


@njit(cache=True, nogil=True)
def dtw_per_dim(xt, yt, radius, out):
    """The discrepancy D of ``xt`` (n, N) and ``yt`` (n, M), C-contiguous;
    writes each dimension's normalized cost to ``out`` (n,) and returns their sum."""
    swap = xt.shape[1] > yt.shape[1]
    row = np.empty(max(xt.shape[1], yt.shape[1]))
    scale = 1.0 / (xt.shape[1] + yt.shape[1])
    total = 0.0
    for d in range(xt.shape[0]):
        if swap:
            out[d] = _accumulated(yt[d], xt[d], radius, row) * scale
        else:
            out[d] = _accumulated(xt[d], yt[d], radius, row) * scale
        total += out[d]
    return total


@njit(cache=True, nogil=True)
def dtw_batch(flat, offsets, yt, radius, out):
    """Per-dimension cost of many queries against one reference.

    ``flat`` (n, total) holds the queries side by side, query b in columns
    ``offsets[b]:offsets[b+1]``; ``yt`` (n, M) is the reference; writes
    ``out`` (B, n) with the costs normalized by (N_b + M).
    """
    n_dims = yt.shape[0]
    m = yt.shape[1]
    longest = m
    for b in range(offsets.shape[0] - 1):
        longest = max(longest, offsets[b + 1] - offsets[b])
    row = np.empty(longest)
    for b in range(offsets.shape[0] - 1):
        a = offsets[b]
        z = offsets[b + 1]
        scale = 1.0 / ((z - a) + m)
        for d in range(n_dims):
            q = flat[d, a:z]
            if z - a > m:
                out[b, d] = _accumulated(yt[d], q, radius, row) * scale
            else:
                out[b, d] = _accumulated(q, yt[d], radius, row) * scale


@njit(cache=True, nogil=True)
def _new_columns(x, y, n_old, m_old, m_new, r, c):
    """The cells (i < n_old, m_old <= j < m_new), column by column; c holds
    A(:n_old, m_old - 1) and ends holding the last new column; r[j] gets
    A(n_old - 1, j). Swept four columns at a time (the transpose of
    _unbanded's four rows: the same operations)."""
    j = m_old
    if j == 0:  # the first column only comes from above
        acc = 0.0
        y0 = y[0]
        for i in range(n_old):
            acc += abs(x[i] - y0)
            c[i] = acc
        r[0] = c[n_old - 1]
        j = 1
    while j + 3 < m_new:
        ya, yb, yc, yd = y[j], y[j + 1], y[j + 2], y[j + 3]
        # A(0, j') only comes from the left; l* hold A(i - 1, j'), d* hold A(i - 1, j' - 1)
        da = c[0]
        la = abs(x[0] - ya) + da
        lb = abs(x[0] - yb) + la
        lc = abs(x[0] - yc) + lb
        ld = abs(x[0] - yd) + lc
        c[0] = ld
        db, dc, dd = la, lb, lc
        for i in range(1, n_old):
            xi = x[i]
            left = c[i]
            a = abs(xi - ya) + min(min(da, left), la)
            b = abs(xi - yb) + min(min(db, a), lb)
            cc = abs(xi - yc) + min(min(dc, b), lc)
            d = abs(xi - yd) + min(min(dd, cc), ld)
            c[i] = d
            da, db, dc, dd = left, a, b, cc
            la, lb, lc, ld = a, b, cc, d
        r[j], r[j + 1], r[j + 2], r[j + 3] = la, lb, lc, ld
        j += 4
    while j < m_new:
        yj = y[j]
        diag = c[0]
        up = abs(x[0] - yj) + diag
        c[0] = up
        for i in range(1, n_old):
            left = c[i]
            up = abs(x[i] - yj) + min(min(diag, up), left)
            diag = left
            c[i] = up
        r[j] = c[n_old - 1]
        j += 1


@njit(cache=True, nogil=True)
def _new_rows(x, y, n_old, n_new, m_new, r, c):
    """The rows n_old <= i < n_new over columns :m_new; r holds A(n_old - 1,
    :m_new) (unless n_old is 0) and ends holding the last row; c[i] gets
    A(i, m_new - 1). Swept four rows at a time, as _unbanded."""
    i = n_old
    if i == 0:  # the first row only comes from the left
        acc = 0.0
        x0 = x[0]
        for j in range(m_new):
            acc += abs(x0 - y[j])
            r[j] = acc
        c[0] = r[m_new - 1]
        i = 1
    while i + 3 < n_new:
        xa, xb, xc, xd = x[i], x[i + 1], x[i + 2], x[i + 3]
        da = r[0]
        la = abs(xa - y[0]) + da
        lb = abs(xb - y[0]) + la
        lc = abs(xc - y[0]) + lb
        ld = abs(xd - y[0]) + lc
        r[0] = ld
        db, dc, dd = la, lb, lc
        for j in range(1, m_new):
            yj = y[j]
            up = r[j]
            a = abs(xa - yj) + min(min(da, up), la)
            b = abs(xb - yj) + min(min(db, a), lb)
            cc = abs(xc - yj) + min(min(dc, b), lc)
            d = abs(xd - yj) + min(min(dd, cc), ld)
            r[j] = d
            da, db, dc, dd = up, a, b, cc
            la, lb, lc, ld = a, b, cc, d
        c[i], c[i + 1], c[i + 2], c[i + 3] = la, lb, lc, ld
        i += 4
    while i < n_new:
        xi = x[i]
        diag = r[0]
        left = abs(xi - y[0]) + diag
        r[0] = left
        for j in range(1, m_new):
            up = r[j]
            left = abs(xi - y[j]) + min(min(diag, up), left)
            diag = up
            r[j] = left
        c[i] = r[m_new - 1]
        i += 1


@njit(cache=True, nogil=True)
def extend_accumulated(xt, yt, n_old, n_new, m_old, m_new, row, col, out):
    """Grow the accumulated cost of ``xt[:, :n_old]`` against ``yt[:, :m_old]``
    to ``xt[:, :n_new]`` against ``yt[:, :m_new]``, one dimension at a time,
    computing only the new cells: the new columns of the old rows, then the
    new rows. ``row`` (n, >= m_new) holds A(n_old - 1, :m_old) and ``col``
    (n, >= n_new) A(:n_old, m_old - 1); both are updated to the new last row
    and column (O(N + M) memory). Every cell gets the same operations as in
    _unbanded, so the costs are bit for bit those of dtw_per_dim. Writes each
    dimension's cost normalized by (n_new + m_new) to ``out`` (n,) and returns
    their sum."""
    scale = 1.0 / (n_new + m_new)
    total = 0.0
    for d in range(xt.shape[0]):
        if n_old > 0 and m_new > m_old:
            _new_columns(xt[d], yt[d], n_old, m_old, m_new, row[d], col[d])
        if n_new > n_old:
            _new_rows(xt[d], yt[d], n_old, n_new, m_new, row[d], col[d])
        out[d] = row[d, m_new - 1] * scale
        total += out[d]
    return total
