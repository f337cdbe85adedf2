"""A plain, obviously correct DTW: the full matrix, Python loops. For tests."""

import math

import numpy as np


def accumulated_cost(x, y, radius=None):
    """A(N-1, M-1) with local cost |x_i - y_j|, unit steps, and (optionally) the
    Sakoe-Chiba band widened by the length difference, written from its
    definition: (i, j) allowed when i - r <= j <= i + (M - N) + r for N <= M."""
    n, m = len(x), len(y)

    def allowed(i, j):
        if radius is None:
            return True
        if n <= m:
            return i - radius <= j <= i + (m - n) + radius
        return j - radius <= i <= j + (n - m) + radius

    a = np.full((n, m), math.inf)
    for i in range(n):
        for j in range(m):
            if not allowed(i, j):
                continue
            cost = abs(float(x[i]) - float(y[j]))
            if i == 0 and j == 0:
                a[i, j] = cost
                continue
            best = min(a[i - 1, j] if i > 0 else math.inf,
                       a[i, j - 1] if j > 0 else math.inf,
                       a[i - 1, j - 1] if i > 0 and j > 0 else math.inf)
            a[i, j] = cost + best
    return a[-1, -1]


def discrepancy(x, y, radius=None):
    x = np.asarray(x, float).reshape(len(x), -1)
    y = np.asarray(y, float).reshape(len(y), -1)
    return sum(accumulated_cost(x[:, d], y[:, d], radius) / (len(x) + len(y))
               for d in range(x.shape[1]))
