import numpy as np
import pytest

from cgda_gym import FeatureTrajectory, discrepancy, discrepancy_batch, dtw_cost, generalize

from reference_dtw import accumulated_cost, discrepancy as reference_discrepancy

SHAPES = [(1, 1), (1, 7), (7, 1), (2, 2), (5, 9), (9, 5), (10, 10), (23, 17), (40, 64), (100, 3)]


@pytest.mark.parametrize("n, m", SHAPES)
def test_cost_matches_plain_reference(n, m):
    rng = np.random.default_rng(n * 100 + m)
    x, y = rng.normal(size=n), rng.normal(size=m) * 2 + 0.5
    assert dtw_cost(x, y) == pytest.approx(accumulated_cost(x, y), rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("n, m", [(6, 6), (10, 10), (8, 13), (13, 8), (30, 30), (20, 45)])
@pytest.mark.parametrize("radius", [0, 1, 2, 5])
def test_band_matches_plain_reference(n, m, radius):
    rng = np.random.default_rng(radius + n * m)
    x, y = rng.normal(size=n), rng.normal(size=m)
    expected = accumulated_cost(x, y, radius)
    assert dtw_cost(x, y, window=radius) == pytest.approx(expected, rel=1e-12)
    assert dtw_cost(x, y, window=radius) >= dtw_cost(x, y) - 1e-12


def test_radius_zero_on_equal_lengths_is_the_l1_distance():
    rng = np.random.default_rng(1)
    x, y = rng.normal(size=20), rng.normal(size=20)
    assert dtw_cost(x, y, window=0) == pytest.approx(np.abs(x - y).sum())


def test_identical_and_time_warped_series_cost_nothing():
    x = np.sin(np.linspace(0, 3, 30))
    assert dtw_cost(x, x) == 0.0
    assert dtw_cost(x, np.repeat(x, 3)) == 0.0
    assert discrepancy(np.column_stack([x, -x]), np.column_stack([np.repeat(x, 2), -np.repeat(x, 2)])) == 0.0


@pytest.mark.parametrize("n, m, dims", [(1, 1, 1), (4, 9, 2), (17, 11, 3), (50, 50, 8), (3, 80, 1)])
def test_discrepancy_is_sum_of_normalized_costs(n, m, dims):
    rng = np.random.default_rng(dims * 7 + n)
    x, y = rng.normal(size=(n, dims)), rng.normal(size=(m, dims))
    total, costs = discrepancy(x, y, per_feature=True)
    assert costs.shape == (dims,)
    assert total == pytest.approx(reference_discrepancy(x, y), rel=1e-12)
    for d in range(dims):
        assert costs[d] == pytest.approx(accumulated_cost(x[:, d], y[:, d]) / (n + m), rel=1e-12)


def test_symmetric():
    rng = np.random.default_rng(3)
    x, y = rng.normal(size=(12, 3)), rng.normal(size=(19, 3))
    assert discrepancy(x, y) == pytest.approx(discrepancy(y, x), rel=1e-14)


def test_matches_tslearn_on_many_shapes():
    tslearn_metrics = pytest.importorskip("tslearn.metrics")
    rng = np.random.default_rng(42)
    for trial in range(40):
        n, m = rng.integers(1, 60, size=2)
        x, y = rng.normal(size=n), rng.normal(size=m) * rng.uniform(0.1, 3)
        _, cost = tslearn_metrics.dtw_path_from_metric(x[:, None], y[:, None], metric="cityblock")
        assert dtw_cost(x, y) == pytest.approx(cost, rel=1e-10), (n, m)
        if min(n, m) > 3:
            r = int(rng.integers(0, 4))
            _, cost = tslearn_metrics.dtw_path_from_metric(
                x[:, None], y[:, None], metric="cityblock",
                global_constraint="sakoe_chiba", sakoe_chiba_radius=r)
            assert dtw_cost(x, y, window=r) == pytest.approx(cost, rel=1e-10), (n, m, r)


def test_matches_dtaidistance_c_code():
    dtw_c = pytest.importorskip("dtaidistance.dtw")
    rng = np.random.default_rng(7)
    for trial in range(30):
        n, m = rng.integers(2, 80, size=2)
        x, y = rng.normal(size=n), rng.normal(size=m)
        expected = dtw_c.distance_fast(x, y, inner_dist="euclidean")
        assert dtw_cost(x, y) == pytest.approx(expected, rel=1e-10)


def test_batch_matches_single_calls_including_ragged():
    rng = np.random.default_rng(5)
    ref = rng.normal(size=(20, 3))
    queries = [rng.normal(size=(int(k), 3)) for k in rng.integers(1, 40, size=12)]
    expected = [discrepancy(q, ref) for q in queries]
    np.testing.assert_allclose(discrepancy_batch(queries, ref), expected, rtol=1e-13)
    per = discrepancy_batch(queries, ref, per_feature=True)
    assert per.shape == (12, 3)
    np.testing.assert_allclose(per.sum(axis=1), expected, rtol=1e-13)
    stacked = rng.normal(size=(6, 15, 3))
    np.testing.assert_allclose(discrepancy_batch(stacked, ref, window=3),
                               [discrepancy(q, ref, window=3) for q in stacked], rtol=1e-13)


def test_generalization_reference_is_sampled_at_query_times():
    rng = np.random.default_rng(0)
    demos = [FeatureTrajectory(np.sort(rng.uniform(0, 5, 40)), rng.normal(size=(40, 2)), ["a", "b"])
             for _ in range(3)]
    gen = generalize(demos, n_intervals=6)
    query = demos[0]
    assert discrepancy(query, gen) == pytest.approx(discrepancy(query.values, gen.g(query.tau)))
    arr = query.values
    assert discrepancy(arr, gen) == pytest.approx(
        discrepancy(arr, gen.g(np.linspace(0, 1, len(arr)))))
    assert discrepancy_batch([query], gen)[0] == pytest.approx(
        discrepancy(query.values, gen.g(np.linspace(0, 1, len(query)))))


def test_errors_are_clear():
    x = np.zeros((5, 2))
    with pytest.raises(ValueError, match="query has 2 features but the reference has 3"):
        discrepancy(x, np.zeros((4, 3)))
    bad = x.copy()
    bad[3, 1] = np.nan
    with pytest.raises(ValueError, match=r"reference holds a non-finite value nan at index \(3, 1\)"):
        discrepancy(x, bad)
    with pytest.raises(ValueError, match="shape"):
        discrepancy(np.zeros((0, 2)), x)
    with pytest.raises(ValueError, match="window"):
        discrepancy(x, x, window=-1)
    with pytest.raises(ValueError, match="window"):
        discrepancy(x, x, window=1.5)
    with pytest.raises(ValueError, match=r"queries\[1\] has shape"):
        discrepancy_batch([x, np.zeros((3, 4))], x)
    a = FeatureTrajectory([0, 1, 2], np.zeros((3, 2)), ["x", "y"])
    b = FeatureTrajectory([0, 1, 2], np.zeros((3, 2)), ["y", "x"])
    with pytest.raises(ValueError, match="feature names differ"):
        discrepancy(a, b)


def test_batch_checks_feature_names_too():
    a = FeatureTrajectory([0, 1, 2], np.zeros((3, 2)), ["x", "y"])
    b = FeatureTrajectory([0, 1, 2], np.ones((3, 2)), ["y", "x"])
    with pytest.raises(ValueError, match=r"feature names differ: queries\[0\]"):
        discrepancy_batch([a], b)
