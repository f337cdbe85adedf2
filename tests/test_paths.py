"""Dependent DTW and the Fréchet path error against plain references (and
tslearn's multivariate DTW with the same local cost)."""

import numpy as np
import pytest

from cgda_gym import FeatureTrajectory, generalize
from cgda_gym.core.paths import dependent_discrepancy, feature_scales, path_error


def plain_dependent(x, y, w):
    n, m = len(x), len(y)
    a = np.full((n + 1, m + 1), np.inf)
    a[0, 0] = 0.0
    for i in range(n):
        for j in range(m):
            a[i + 1, j + 1] = (w * np.abs(x[i] - y[j])).sum() + min(a[i, j], a[i, j + 1], a[i + 1, j])
    return a[n, m] / (n + m)


def plain_frechet(x, y, w):
    n, m = len(x), len(y)
    d = np.sqrt((((x[:, None, :] - y[None, :, :]) * w) ** 2).sum(axis=2))
    c = np.empty((n, m))
    for i in range(n):
        for j in range(m):
            if i == 0 and j == 0:
                c[i, j] = d[0, 0]
            elif i == 0:
                c[i, j] = max(c[i, j - 1], d[i, j])
            elif j == 0:
                c[i, j] = max(c[i - 1, j], d[i, j])
            else:
                c[i, j] = max(min(c[i - 1, j], c[i - 1, j - 1], c[i, j - 1]), d[i, j])
    return c[-1, -1]


@pytest.mark.parametrize("n, m, k", [(1, 1, 1), (5, 9, 2), (17, 11, 3), (30, 30, 4)])
def test_against_plain_references(n, m, k):
    rng = np.random.default_rng(n * m + k)
    x, y = rng.normal(size=(n, k)), rng.normal(size=(m, k))
    scales = rng.uniform(0.5, 2.0, k)
    assert dependent_discrepancy(x, y, scales=scales) == pytest.approx(plain_dependent(x, y, 1 / scales), rel=1e-12)
    assert path_error(x, y, scales=scales) == pytest.approx(plain_frechet(x, y, 1 / scales), rel=1e-12)
    assert dependent_discrepancy(x, x) == 0.0 and path_error(x, x) == 0.0


@pytest.mark.slow  # tslearn compiles its numba kernels in each new process (about 12 s)
def test_dependent_dtw_matches_tslearn_with_the_same_local_cost():
    from tslearn.metrics import dtw_path_from_metric
    rng = np.random.default_rng(1)
    x, y = rng.normal(size=(12, 3)), rng.normal(size=(15, 3))
    _, cost = dtw_path_from_metric(x, y, metric="cityblock")
    assert dependent_discrepancy(x, y) * (12 + 15) == pytest.approx(cost, rel=1e-10)


def test_out_of_step_features_cost_a_path_error_the_paper_d_forgives():
    """y lags x by a quarter period: per-feature DTW warps each on its own
    clock and nearly forgives it; one warping path and the Fréchet distance
    do not."""
    from cgda_gym import discrepancy
    t = np.linspace(0, 1, 60)
    ref = np.column_stack([np.cos(2 * np.pi * t), np.sin(2 * np.pi * t)])
    lagged = np.column_stack([np.cos(2 * np.pi * t), np.sin(2 * np.pi * np.clip(t - 0.25, 0, 1))])
    assert discrepancy(lagged, ref) < 0.2 * dependent_discrepancy(lagged, ref)
    assert path_error(lagged, ref) > 0.5


def test_feature_scales_floor_and_order():
    times = np.linspace(0, 2, 21)
    demo = FeatureTrajectory(times, np.column_stack([np.full(21, 0.4), times * 10.0]), ["x", "angle"])
    gen = generalize([demo])
    scales = feature_scales(gen)
    assert scales[0] == 0.01  # x does not move: its floor
    assert scales[1] == pytest.approx(gen.points[:, 1].std())
    np.testing.assert_array_equal(feature_scales(gen, ["angle", "x"]), scales[::-1])
    xyz = generalize([FeatureTrajectory(times, np.column_stack([times * 0.1, times * 0.0 + 0.3, times * 0.2]),
                                        ["x", "y", "z"])])
    s = feature_scales(xyz)
    assert s[0] == s[1] == s[2] == pytest.approx(np.sqrt(np.mean(xyz.points.std(axis=0) ** 2)))
    with pytest.raises(ValueError, match="positive finite"):
        path_error(np.zeros((3, 2)), np.zeros((3, 2)), scales=[1.0, 0.0])
