"""Compiled kernels for scores that bind the features together (numba,
cached on disk): dependent (multivariate) DTW and the discrete Fréchet
distance. Plain 2-D arrays in (samples x features, C-contiguous float64),
plain numbers out; :mod:`cgda_gym.core.paths` checks and converts."""

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def _cost(x, y, w, i, j):
    c = 0.0
    for f in range(x.shape[1]):
        c += w[f] * abs(x[i, f] - y[j, f])
    return c


@njit(cache=True, nogil=True)
def dependent_dtw(x, y, w):
    """A(N-1, M-1) of DTW with one warping path for all features, local cost
    sum_f w[f] |x[i, f] - y[j, f]|; O(M) memory."""
    n, m = x.shape[0], y.shape[0]
    row = np.empty(m)
    acc = 0.0
    for j in range(m):
        acc += _cost(x, y, w, 0, j)
        row[j] = acc
    for i in range(1, n):
        diag = row[0]
        left = row[0] + _cost(x, y, w, i, 0)
        row[0] = left
        for j in range(1, m):
            up = row[j]
            left = _cost(x, y, w, i, j) + min(min(diag, up), left)
            row[j] = left
            diag = up
    return row[m - 1]


@njit(cache=True, nogil=True)
def discrete_frechet(x, y, w):
    """The discrete Fréchet distance between the polygonal paths x and y, the
    distance between two points the weighted Euclidean norm
    sqrt(sum_f (w[f] (x[i, f] - y[j, f]))^2); O(M) memory."""
    n, m = x.shape[0], y.shape[0]
    row = np.empty(m)
    for j in range(m):
        d = 0.0
        for f in range(x.shape[1]):
            d += (w[f] * (x[0, f] - y[j, f])) ** 2
        d = np.sqrt(d)
        row[j] = d if j == 0 else max(row[j - 1], d)
    for i in range(1, n):
        diag = row[0]
        d = 0.0
        for f in range(x.shape[1]):
            d += (w[f] * (x[i, f] - y[0, f])) ** 2
        left = max(row[0], np.sqrt(d))
        row[0] = left
        for j in range(1, m):
            d = 0.0
            for f in range(x.shape[1]):
                d += (w[f] * (x[i, f] - y[j, f])) ** 2
            up = row[j]
            left = max(min(min(diag, up), left), np.sqrt(d))
            row[j] = left
            diag = up
    return row[m - 1]
