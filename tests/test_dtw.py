import numpy as np
import pytest

from cgda_gym import FeatureTrajectory, discrepancy, discrepancy_batch, dtw_cost, generalize
from cgda_gym.core.dtw import DiscrepancyOverflow, IncrementalDiscrepancy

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


@pytest.mark.slow  # tslearn compiles its numba kernels in each new process (about 12 s)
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


# ----------------------------------------------------------------------------- incremental
@pytest.mark.parametrize("prefix", [True, False])
def test_incremental_equals_recomputing_every_prefix_bit_for_bit(prefix):
    """IncrementalDiscrepancy.extend, chunk after chunk of random sizes, gives exactly the
    D and per-feature costs of discrepancy() on the query so far against the reference's
    same-length prefix (prefix=True, what CGDA-v0 scores) or the whole reference; the
    plain full-matrix DTW agrees."""
    rng = np.random.default_rng(7 + prefix)
    for trial in range(25):
        m = int(rng.integers(1, 70))
        dims = int(rng.integers(1, 5))
        y = rng.normal(size=(m, dims))
        n_max = m if prefix else int(rng.integers(1, 90))
        x = rng.normal(size=(n_max, dims)) * rng.uniform(0.5, 3.0)
        inc = IncrementalDiscrepancy(y, n_max, prefix=prefix)
        n = 0
        while n < n_max:
            k = int(min(n_max - n, rng.integers(1, 9)))
            d, per_feature = inc.extend(x[n:n + k])
            n += k
            part = y[:n] if prefix else y
            d_full, per_full = discrepancy(x[:n], part, per_feature=True)
            assert d == d_full, (trial, n)
            np.testing.assert_array_equal(per_feature, per_full)
            if trial < 4:
                assert d == pytest.approx(reference_discrepancy(x[:n], part), rel=1e-12)
        assert inc.n == n_max
        inc.reset()
        d, _ = inc.extend(x[:1])
        assert d == discrepancy(x[:1], y[:1] if prefix else y)


def test_episode_discrepancy_is_discrepancy_so_far():
    """CGDA-v0's running D (cgda_gym.task.reward.EpisodeDiscrepancy), updated after each
    step of 6 frames, is bit for bit discrepancy_so_far of the frames observed so far."""
    from cgda_gym.task.reward import EpisodeDiscrepancy, discrepancy_so_far

    rng = np.random.default_rng(3)
    reference = rng.normal(size=(61, 3))
    observed = np.zeros_like(reference)
    running = EpisodeDiscrepancy(reference)
    for episode in range(2):
        running.reset()
        observed[:] = 0.0
        for frames in range(1, 62, 6):
            observed[frames - (6 if frames > 1 else 1):frames] = rng.normal(size=(6 if frames > 1 else 1, 3))
            d, per_feature = running.update(observed, frames)
            d_full, per_full = discrepancy_so_far(observed, reference, frames)
            assert d == d_full
            np.testing.assert_array_equal(per_feature, per_full)
        assert running.frames == 61
    with pytest.raises(ValueError, match="reset"):
        running.update(observed, 10)


def test_incremental_errors_are_clear():
    y = np.zeros((5, 2))
    with pytest.raises(ValueError, match="n_max .* longer than the reference"):
        IncrementalDiscrepancy(y, 6)
    with pytest.raises(ValueError, match="reference holds a non-finite"):
        IncrementalDiscrepancy(np.array([[0.0], [np.nan]]))
    inc = IncrementalDiscrepancy(y)
    with pytest.raises(ValueError, match="frames have 3 features, the reference 2"):
        inc.extend(np.zeros((1, 3)))
    with pytest.raises(ValueError, match="frames holds a non-finite value"):
        inc.extend(np.array([[0.0, np.inf]]))
    inc.extend(np.ones((4, 2)))
    with pytest.raises(ValueError, match="exceeds n_max=5"):
        inc.extend(np.ones((2, 2)))
    d, _ = inc.extend(np.ones((1, 2)))  # the refused calls left the state alone
    assert d == discrepancy(np.ones((5, 2)), y)


#: What a discrepancy of finite inputs beyond a float's range says.
OVERFLOW = ("the discrepancy overflowed to inf on finite inputs: values this large square beyond a float's range; "
            "rescale the features")


def assert_refusals(function, cases):
    """For each (arguments, error, message) of ``cases``, ``function(*arguments)``
    raises ``error`` saying exactly ``message``."""
    for arguments, error, message in cases:
        with pytest.raises(error) as info:
            function(*arguments)
        assert str(info.value) == message


def test_batch_takes_rows_trajectories_and_one_sample_queries_and_names_its_inputs():
    """A 2-D array of queries is B one-feature series; FeatureTrajectory
    queries against an array and an array against a FeatureTrajectory are
    scored as their values; a one-sample query is a query; integer arrays
    score as floats; each bad input is named (queries[b], reference)."""
    rng = np.random.default_rng(9)
    ref = rng.normal(size=(12, 1))
    rows = rng.normal(size=(4, 7))
    np.testing.assert_allclose(discrepancy_batch(rows, ref), [discrepancy(r[:, None], ref) for r in rows], rtol=1e-13)
    trajectory = FeatureTrajectory(np.arange(7.0), rows[0][:, None], ["x"])
    named = FeatureTrajectory(np.arange(12.0), ref, ["x"])
    assert discrepancy_batch([trajectory], ref)[0] == pytest.approx(discrepancy(rows[0][:, None], ref), rel=1e-13)
    assert discrepancy_batch([rows[1][:, None]], named)[0] == pytest.approx(discrepancy(rows[1][:, None], ref))
    assert discrepancy_batch([ref[:1]], ref)[0] == pytest.approx(discrepancy(ref[:1], ref), rel=1e-13)
    ints = rng.integers(-5, 5, size=(3, 6, 2))
    np.testing.assert_allclose(discrepancy_batch(ints, ints[0]), [discrepancy(q * 1.0, ints[0] * 1.0) for q in ints])
    assert_refusals(discrepancy_batch, (
            ((5, ref), TypeError, "queries must be an array (B, N, n) or a sequence of arrays, got int"),
            (([], ref), ValueError, "queries is empty"),
            (([np.zeros((2, 1, 1))], ref), ValueError,
             "queries[0] must have shape (samples, features) or (samples,), got shape (2, 1, 1)"),
            (([ref], np.zeros((2, 1, 1))), ValueError,
             "reference must have shape (samples, features) or (samples,), got shape (2, 1, 1)"),
            (([ref, np.array([[1.0], [np.nan]])], ref), ValueError,
             "queries[1] holds a non-finite value nan at index (1, 0)"),
            (([ref], np.array([[1.0], [np.inf]])), ValueError,
             "reference holds a non-finite value inf at index (1, 0)"),
            (([ref, np.full((2, 1), 1e308)], -np.full((2, 1), 1e308)), DiscrepancyOverflow, OVERFLOW)))


def test_open_end_by_default_looks_at_every_prefix_and_says_what_it_needs():
    rng = np.random.default_rng(1)
    x, y = rng.normal(size=(5, 2)), rng.normal(size=(8, 2))
    scorer = IncrementalDiscrepancy(y, 5, prefix=False)
    with pytest.raises(ValueError) as info:
        scorer.open_end()
    assert str(info.value) == "open_end before any frame: extend the query first"
    for frame in x:
        scorer.extend(frame)
    d, _, j = scorer.open_end()
    assert (d, j) == scorer.open_end(0, 7)[::2]
    ends = [discrepancy(x, y[:k + 1]) for k in range(8)]   # D against each prefix of the reference
    assert d == pytest.approx(min(ends), rel=1e-12) and j == int(np.argmin(ends))
    rising = np.cumsum(np.ones((8, 1)), axis=0)
    for query, end in ((rising, 7), (rising[:1].repeat(3, axis=0), 0)):   # the whole, or the first sample
        scorer = IncrementalDiscrepancy(rising, 8, prefix=False)
        scorer.extend(query)
        assert scorer.open_end()[::2] == (0.0, end)
    with pytest.raises(ValueError) as info:
        IncrementalDiscrepancy(y, 5).open_end()
    assert str(info.value) == ("open_end compares with every prefix of the whole reference: make the "
                               "IncrementalDiscrepancy with prefix=False")


def test_dtw_cost_names_a_bad_series():
    assert dtw_cost([0, 3], [1]) == 3.0   # |0 - 1| + |3 - 1|
    assert dtw_cost([0.0, 3.0], [1.0, 1.0, 3.0], window=0) == 2.0   # |0 - 1| twice, then 3 on 3
    shapes = "dtw_cost takes two non-empty 1-D series, got shapes"
    assert_refusals(dtw_cost, (
            ((np.zeros((2, 1)), [1.0]), ValueError, f"{shapes} (2, 1) and (1,)"),
            (([1.0], np.zeros((2, 1))), ValueError, f"{shapes} (1,) and (2, 1)"),
            (([], [1.0]), ValueError, f"{shapes} (0,) and (1,)"),
            (([1.0], []), ValueError, f"{shapes} (1,) and (0,)"),
            (([1.0, np.nan], [1.0]), ValueError, "x holds a non-finite value nan at index (1,)"),
            (([1.0], [np.inf]), ValueError, "y holds a non-finite value inf at index (0,)"),
            (([1e308, 1e308], [-1e308]), DiscrepancyOverflow, OVERFLOW)))

