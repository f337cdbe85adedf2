"""Properties of the core numerics, checked on inputs hypothesis draws:

* the discrepancy D is zero for identical inputs, symmetric without a band,
  never negative, and equal to the plain reference implementation
  (tests/reference_dtw.py), with and without a Sakoe-Chiba band;
* generalizing k copies of a demonstration equals generalizing it once, and
  shifting or scaling its time stamps leaves its generalization unchanged.

The time transformations are drawn exactly representable (integer shifts of
time stamps on a grid of 1/8 s, scales by powers of two), so the rescaled
times are the same bit for bit; with arbitrary ones a sample lying exactly on
an interval boundary may round to either side.
"""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, reject, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from cgda_gym import FeatureTrajectory, discrepancy, generalize
from reference_dtw import discrepancy as reference_discrepancy

#: fast enough for the suite: numba compiles the kernels once, then each example is microseconds
SETTINGS = settings(max_examples=50, deadline=None, database=None,
                    suppress_health_check=[HealthCheck.too_slow])
#: values well inside float64, so sums of |x - y| stay exact enough to compare
VALUES = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)
#: a relative tolerance for two summation orders of the same D
RTOL = 1e-12


def series(max_length=12):
    """(length, features) float arrays, 1 to 3 features."""
    return st.tuples(st.integers(1, max_length), st.integers(1, 3)).flatmap(
        lambda shape: arrays(np.float64, shape, elements=VALUES))


def pair(max_length=12):
    """Two series with the same number of features, lengths drawn apart."""
    return st.integers(1, 3).flatmap(lambda n: st.tuples(
        st.integers(1, max_length).flatmap(lambda a: arrays(np.float64, (a, n), elements=VALUES)),
        st.integers(1, max_length).flatmap(lambda b: arrays(np.float64, (b, n), elements=VALUES))))


@SETTINGS
@given(series())
def test_discrepancy_of_identical_inputs_is_zero(x):
    assert discrepancy(x, x) == 0.0
    assert discrepancy(x, x.copy(), window=0) == 0.0


@SETTINGS
@given(pair())
def test_discrepancy_is_symmetric_without_a_band_and_never_negative(xy):
    x, y = xy
    d = discrepancy(x, y)
    assert d >= 0.0
    assert d == pytest.approx(discrepancy(y, x), rel=RTOL, abs=1e-12)


@SETTINGS
@given(pair(), st.one_of(st.none(), st.integers(0, 4)))
def test_discrepancy_equals_the_reference_implementation(xy, window):
    x, y = xy
    d, per_feature = discrepancy(x, y, window=window, per_feature=True)
    assert d == pytest.approx(reference_discrepancy(x, y, window), rel=RTOL, abs=1e-12)
    assert per_feature.shape == (x.shape[1],) and (per_feature >= 0).all()
    assert d == pytest.approx(per_feature.sum(), rel=RTOL, abs=1e-12)


@st.composite
def demonstrations(draw):
    """A demonstration on a grid of 1/8 s: strictly increasing times, 6 to 40
    samples, 1 to 3 features."""
    n = draw(st.integers(6, 40))
    ticks = draw(st.lists(st.integers(0, 8 * 120), min_size=n, max_size=n, unique=True))
    times = np.sort(np.array(ticks, dtype=np.float64)) / 8.0
    values = draw(arrays(np.float64, (n, draw(st.integers(1, 3))), elements=VALUES))
    return FeatureTrajectory(times, values, [f"f{i}" for i in range(values.shape[1])])


def generalized(demos, k):
    """generalize(demos, n_intervals=k), or the example rejected when an interval holds no sample."""
    try:
        return generalize(demos, n_intervals=k)
    except ValueError as err:
        if "holds no sample" in str(err):
            reject()
        raise


def assert_same(a, b, duration_ratio=1.0):
    np.testing.assert_allclose(a.points, b.points, rtol=RTOL, atol=1e-9)
    np.testing.assert_allclose(a.times, b.times, rtol=RTOL, atol=1e-15)
    assert a.duration == pytest.approx(b.duration * duration_ratio, rel=RTOL)
    tau = np.linspace(0.0, 1.0, 17)
    np.testing.assert_allclose(a.g(tau), b.g(tau), rtol=RTOL, atol=1e-9)


@SETTINGS
@given(demonstrations(), st.integers(2, 6), st.integers(2, 5))
def test_generalizing_k_copies_equals_generalizing_one(demo, copies, k):
    once = generalized([demo], k)
    assert_same(generalized([demo] * copies, k), once)
    # and by the paper's own K (mean duration over the interval): the same K either way
    assert len(generalize([demo] * copies, interval=demo.duration / k).points) == \
        len(generalize([demo], interval=demo.duration / k).points)


@SETTINGS
@given(demonstrations(), st.integers(-1000, 1000), st.integers(-3, 3), st.integers(2, 5))
def test_shifting_or_scaling_time_leaves_the_generalization_unchanged(demo, shift, power, k):
    once = generalized([demo], k)
    shifted = FeatureTrajectory(demo.times + shift, demo.values, demo.names)
    scaled = FeatureTrajectory(demo.times * 2.0 ** power, demo.values, demo.names)
    assert_same(generalized([shifted], k), once)
    assert_same(generalized([scaled], k), once, duration_ratio=2.0 ** power)
