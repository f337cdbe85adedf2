"""Tests written for mutants of cgda_gym.core.generalization, core.trajectory and
core.feature_space that survived `make mutation` (docs/development.md, "Mutation
testing"): each checks a behaviour no other test pinned (a refusal and what its
message names, a dtype, a read-only array, an edge case), against a plain
reference or a value derived in the test."""

import numpy as np
import pytest
from scipy.interpolate import RBFInterpolator

from cgda_gym import FeatureTrajectory, Generalization, TrajectoryError, UserError, generalize, limits
from cgda_gym.core.dtw import discrepancy
from cgda_gym.core.feature_space import MIXED_UNITS, check_same_units
from cgda_gym.core.generalization import KERNELS, check_intervals


def _curve(n=11, duration=2.0, source=None):
    """One feature moving as tau squared over ``duration`` seconds."""
    tau = np.linspace(0.0, 1.0, n)
    return FeatureTrajectory(tau * duration, tau ** 2, ["a"], source=source)


def _three_points(**kwargs):
    """A generalization of one feature through three points."""
    return Generalization([[0.0], [1.0], [4.0]], [0.2, 0.5, 0.8], 1.0, ["a"], **kwargs)


# ------------------------------------------------------------ feature space
def test_a_spread_within_a_hundredfold_passes_at_every_scale_and_beyond_it_is_refused():
    """The test is big > MIXED_UNITS * small whatever the units: fiftyfold
    in millimetres passes, a hair over a hundredfold in centimetres of a metre
    is refused."""
    def demo(size, source):
        return FeatureTrajectory([0, 1], [[0.0], [size]], ["x"], source=source)

    check_same_units([demo(20.0, "a.csv"), demo(50 * 20.0, "b.csv")])
    check_same_units([demo(0.01, "a.csv"), demo(0.99 * MIXED_UNITS * 0.01, "b.csv")])
    with pytest.raises(UserError, match="^b.csv: x reaches 1.01, but only 0.01 in a.csv"):
        check_same_units([demo(0.01, "a.csv"), demo(1.01 * MIXED_UNITS * 0.01, "b.csv")])


def test_selecting_features_names_the_source_or_what_was_asked_in_its_refusals():
    """select's refusals start with the trajectory's source, 'trajectory'
    when it has none, or 'generalization'; a bad index is named as the
    'features' argument."""
    unnamed = FeatureTrajectory([0, 1], [[0.0, 1.0], [1.0, 2.0]], ["a", "b"])
    named = FeatureTrajectory([0, 1], [[0.0, 1.0], [1.0, 2.0]], ["a", "b"], source="demo.csv")
    with pytest.raises(UserError, match="^trajectory: no feature named 'w'; it has \\('a', 'b'\\)$"):
        unnamed.select(["w"])
    with pytest.raises(UserError, match="^demo.csv: no feature named 'w'"):
        named.select(["w"])
    with pytest.raises(UserError, match="^demo.csv: no features selected$"):
        named.select([])
    with pytest.raises(UserError, match="^trajectory: features must be a column index .*, got 1.5$"):
        unnamed.select([1.5])
    with pytest.raises(UserError, match="^generalization: no feature named 'w'; it has \\('a',\\)$"):
        _three_points().select(["w"])


# ------------------------------------------------------------ generalization
def test_too_many_intervals_are_refused_naming_the_limit_and_the_options_that_lower_k():
    most = limits.MAX_REFERENCE_POINTS
    assert check_intervals(most) == most
    with pytest.raises(UserError) as info:
        check_intervals(most + 1)
    message = str(info.value)
    assert message.startswith(f"K = {most + 1:,} intervals, more than the {most:,} points a generalization "
                              "may have (cgda_gym.limits.MAX_REFERENCE_POINTS: fitting one solves a dense "
                              "K x K system): ")
    assert message.endswith("give a longer interval (--interval SECONDS) or fewer intervals "
                            f"(--n-intervals K); demonstrations of more than {most:,} s at one interval "
                            "a second are not in seconds")


def test_anchored_ends_replace_interval_points_that_fall_on_the_first_and_last_sample():
    """Three samples in three intervals: each interval holds one, so the first
    and last intervals' points lie at tau = 0 and 1; anchoring replaces them
    (times stay strictly increasing) by the first and last frames."""
    demo = FeatureTrajectory([0.0, 1.0, 2.0], [[3.0], [5.0], [11.0]], ["a"])
    gen = generalize(demo, n_intervals=3, anchor_ends=True)
    np.testing.assert_array_equal(gen.times, [0.0, 0.5, 1.0])
    np.testing.assert_array_equal(gen.points, demo.values)


@pytest.mark.parametrize("extrapolation", ["clamp", "rbf"])
def test_the_recorded_spread_is_each_demonstrations_discrepancy_against_the_result(extrapolation):
    """demo_discrepancies are measured against the generalization returned,
    extrapolation included (the two differ before the first point)."""
    demos = [_curve(), _curve(n=15, duration=3.0)]
    gen = generalize(demos, n_intervals=3, extrapolation=extrapolation)
    assert gen.extrapolation == extrapolation and gen.n_demos == 2
    for demo, spread in zip(demos, gen.demo_discrepancies):
        np.testing.assert_allclose(spread, discrepancy(demo, gen, per_feature=True)[1])
    other = generalize(demos, n_intervals=3, extrapolation={"clamp": "rbf", "rbf": "clamp"}[extrapolation])
    assert not np.allclose(gen.demo_discrepancies, other.demo_discrepancies)


@pytest.mark.parametrize("demos, kwargs, error, message", [
    ([], {}, UserError, "^generalize needs at least one demonstration, got 0$"),
    ([_curve(n=2, duration=0.01)], {}, UserError,
     "^a demonstration: lasts 0.01 s, less than a camera frame"),
    ([_curve()], {"interval": 1.0, "n_intervals": 3}, UserError,
     "give one \\(drop interval to fit K = n_intervals points, or n_intervals for K = mean duration / "
     "interval\\)$"),
    ([_curve(n=3)], {"n_intervals": 4}, UserError,
     "^4 intervals for 3 samples in all: an interval would hold no sample; ask for fewer intervals "
     "\\(a longer interval\\)$"),
    ([_curve(), [0.0, 1.0]], {}, TypeError, "^demos\\[1\\] is a list, not a FeatureTrajectory$"),
    ([_curve(), FeatureTrajectory([0, 1], [0, 1], ["b"], source="b.csv")], {}, UserError,
     "^demos\\[1\\] \\(b.csv\\) has features \\('b',\\), but demos\\[0\\] has \\('a',\\)$"),
])
def test_generalize_refuses_what_it_cannot_fit_and_says_why(demos, kwargs, error, message):
    with pytest.raises(error, match=message):
        generalize(demos, **kwargs)


SHAPES = "^a generalization needs points \\(K, n\\) and times \\(K,\\) with K >= 2, got shapes "
NOT_FINITE = "^a generalization's points and times must be finite$"
NOT_INCREASING = "^a generalization's times must increase strictly within \\[0, 1\\]"
SPREAD = "^demo_discrepancies must be \\(demos, 1\\) finite non-negative values, got shape "


@pytest.mark.parametrize("points, times, kwargs, message", [
    ([[0.0]], [0.5], {}, SHAPES + "\\(1, 1\\) and \\(1,\\)$"),
    ([[0.0], [1.0], [2.0]], [0.2, 0.5], {}, SHAPES + "\\(3, 1\\) and \\(2,\\)$"),
    ([0.0, 1.0, 2.0], [0.2, 0.5, 0.8], {}, SHAPES + "\\(3,\\) and \\(3,\\)$"),
    ([[np.nan], [1.0], [2.0]], [0.2, 0.5, 0.8], {}, NOT_FINITE),
    ([[None], [1.0], [2.0]], [0.2, 0.5, 0.8], {}, NOT_FINITE),
    ([[0.0], [1.0], [2.0]], [0.2, None, 0.8], {}, NOT_FINITE),
    ([[0.0], [1.0], [2.0]], [0.5, 0.5, 0.8], {}, NOT_INCREASING),
    ([[0.0], [1.0], [2.0]], [-0.1, 0.5, 0.8], {}, NOT_INCREASING),
    ([[0.0], [1.0], [2.0]], [0.2, 0.5, 1.5], {}, NOT_INCREASING),
    ([[0.0], [1.0], [2.0]], [0.2, 0.5, 0.8], {"names": ["a", "b"]}, "^2 names \\('a', 'b'\\) for 1 features$"),
    ([[0.0], [1.0], [2.0]], [0.2, 0.5, 0.8], {"n_demos": -1},
     "^n_demos \\(demonstrations averaged\\) must be an integer"),
    ([[0.0], [1.0], [2.0]], [0.2, 0.5, 0.8], {"demo_discrepancies": [[np.nan]]}, SPREAD + "\\(1, 1\\)$"),
    ([[0.0], [1.0], [2.0]], [0.2, 0.5, 0.8], {"demo_discrepancies": [[None]]}, SPREAD + "\\(1, 1\\)$"),
    ([[0.0], [1.0], [2.0]], [0.2, 0.5, 0.8], {"demo_discrepancies": [[-1.0]]}, SPREAD + "\\(1, 1\\)$"),
    ([[0.0], [1.0], [2.0]], [0.2, 0.5, 0.8], {"demo_discrepancies": [[1.0, 2.0]]}, SPREAD + "\\(1, 2\\)$"),
    ([[0.0], [1.0], [2.0]], [0.2, 0.5, 0.8], {"demo_discrepancies": [1.0, 2.0]}, SPREAD + "\\(2,\\)$"),
])
def test_a_generalization_refuses_bad_points_times_names_and_spread_naming_them(points, times, kwargs, message):
    kwargs = {"names": ["a"], **kwargs}
    with pytest.raises(UserError, match=message):
        Generalization(points, times, 1.0, **kwargs)


def test_a_generalization_holds_read_only_float64_arrays_and_counts_no_demonstration_by_default():
    gen = Generalization([[0], [2]], [0, 1], 1.0, ["a"], demo_discrepancies=[[1], [3]])
    assert gen.n_demos == 0
    for array in (gen.points, gen.times, gen.demo_discrepancies):
        assert array.dtype == np.float64
        with pytest.raises(ValueError, match="read-only"):
            array[0] = 5.0


@pytest.mark.parametrize("kernel", [k for k in KERNELS if k != "linear"])
def test_a_polyharmonic_kernel_is_scipys_rbf_interpolator_of_that_kernel(kernel):
    points = np.array([[0.0], [1.0], [4.0], [2.0], [3.0]])
    times = np.array([0.1, 0.3, 0.5, 0.7, 0.9])
    gen = Generalization(points, times, 1.0, ["a"], kernel=kernel)
    tau = np.linspace(times[0], times[-1], 17)
    np.testing.assert_allclose(gen.g(tau), RBFInterpolator(times[:, None], points, kernel=kernel)(tau[:, None]))


@pytest.mark.parametrize("tau, message", [
    ([[0.5]], "^tau must be a scalar or 1-D, got shape \\(1, 1\\)$"),
    ([0.0, 1.5], "^tau must lie in \\[0, 1\\] \\(rescaled time\\), got 1.5$"),
    ([1.0, -0.5], "got -0.5$"),
    ([0.5, None], "got nan$"),
])
def test_g_refuses_a_tau_outside_zero_to_one_naming_the_first_bad_one(tau, message):
    with pytest.raises(UserError, match=message):
        _three_points().g(tau)


# ---------------------------------------------------------------- trajectory
@pytest.mark.parametrize("times, values, message", [
    ([[0, 1], [2, 3]], [[1.0], [2.0]], "^demo: times must be 1-D, got shape \\(2, 2\\)$"),
    ([0, 1], np.zeros((2, 1, 1)), "^demo: values must be 2-D \\(samples, features\\), got shape \\(2, 1, 1\\)$"),
    ([0, 1], np.zeros((2, 0)), "^demo: a trajectory needs at least one feature$"),
    ([0, 1], [1 + 1j, 2], "^demo: values are complex numbers \\(complex128\\); a trajectory holds real ones: "
                          "give the real parts \\(numpy's .real\\) if they are meant$"),
    ([0, 1, 3, 2], [1.0, 2.0, 3.0, 4.0],
     "^demo, sample 3: time 2.0 does not increase \\(previous sample at 3.0\\)$"),
    ([0, 1, 2], [[1.0], [None], [3.0]], "^demo, sample 1: value of feature 0 is nan$"),
    ([0, None, 2], [1.0, 2.0, 3.0], "^demo, sample 1: time is nan$"),
])
def test_a_trajectory_refuses_bad_times_and_values_naming_the_sample(times, values, message):
    with pytest.raises(TrajectoryError, match=message):
        FeatureTrajectory(times, values, source="demo")


def test_a_trajectory_holds_read_only_float64_times_and_values():
    traj = FeatureTrajectory([0, 1, 2], [[1], [2], [3]])
    for array in (traj.times, traj.values):
        assert array.dtype == np.float64
        with pytest.raises(ValueError, match="read-only"):
            array[0] = 5.0
