"""Tests written for mutants of cgda_gym.core.dtw, core.online, core.open_set,
core.paths, core.selection, core.toml_writer and the judge (task/judge.py,
objectives.py, measures.py) that survived `make mutation` (docs/development.md,
"Mutation testing"): the refusals' messages, the conversion of inputs to
float64, the streaming recognizer's capacity and boundaries, the open-set
thresholds' floor, and the judge's settings, each against a plain reference or
a derived value."""

import types
import warnings
from fractions import Fraction

import numpy as np
import pytest

from cgda_gym import FeatureTrajectory, Generalization
from cgda_gym.core import open_set
from cgda_gym.core.dtw import DiscrepancyOverflow, IncrementalDiscrepancy, discrepancy, discrepancy_batch
from cgda_gym.core.online import StreamingRecognizer
from cgda_gym.core.paths import feature_scales, path_error
from cgda_gym.core.selection import normalize, select, zscores
from cgda_gym.errors import UserError
from cgda_gym.task.judge import Judge
from cgda_gym.task.measures import peak_gap, resample, spatial_columns


def _line(names, start, end, duration=1.0):
    """A generalization going straight from ``start`` to ``end``."""
    return Generalization([start, end], [0.0, 1.0], duration, names)


def _fractions(array):
    """``array`` as an object array of Fractions (exactly its float values)."""
    return np.vectorize(Fraction, otypes=[object])(np.asarray(array, dtype=np.float64))


# ------------------------------------------------------------------ inputs as float64
def test_numbers_of_other_types_are_taken_as_float64():
    """Public functions convert what they are given to float64 before the
    compiled kernels and the arithmetic see it: Fractions (an object array)
    give exactly what their float values give, and the judge's arrays are
    float64 whatever the caller's type."""
    rng = np.random.default_rng(3)
    x, y = rng.normal(size=(7, 2)), rng.normal(size=(5, 2))
    assert discrepancy(_fractions(x), _fractions(y)) == discrepancy(x, y)
    batch = np.stack([x, x[::-1]])
    np.testing.assert_array_equal(discrepancy_batch(_fractions(batch), y), discrepancy_batch(batch, y))
    scorer, plain = IncrementalDiscrepancy(y, 4, prefix=False), IncrementalDiscrepancy(y, 4, prefix=False)
    assert scorer.extend(_fractions(x[:3]))[0] == plain.extend(x[:3])[0]
    assert path_error(x, y, scales=_fractions([0.5, 0.25])) == path_error(x, y, scales=[0.5, 0.25])
    np.testing.assert_array_equal(zscores(_fractions([0.1, 0.2, 0.4])), zscores([0.1, 0.2, 0.4]))
    assert zscores([3, 3, 3]).dtype == np.float64   # nothing stands out: float zeros
    ref = _line(["a", "b"], [0.0, 0.0], [1.0, 0.5])
    assert open_set.checked_thresholds({"r": _fractions([0.1, 0.2])}, ["r"], ["a", "b"])["r"].dtype == np.float64
    recognizer = StreamingRecognizer({"r": ref}, rate=4.0, open_set=False)
    assert recognizer.update(_fractions([0.1, 0.3])).scores == \
        StreamingRecognizer({"r": ref}, rate=4.0, open_set=False).update([0.1, 0.3]).scores
    tau, xy = np.linspace(0.0, 1.0, 5), _line(["x", "y"], [0.0, 0.0], [1.0, 0.5])
    judge = Judge(xy, ["x", "y"], _fractions(tau), bounds=(_fractions([-1, -1]), _fractions([0.7, 0.7])))
    assert judge.tau.dtype == judge.reference_samples.dtype == np.float64
    assert [b.dtype for b in judge.bounds] == [np.float64, np.float64]
    executed = judge.reference_samples + 0.1
    assert judge.score(FeatureTrajectory(tau, executed, ["x", "y"])).to_dict() == judge.score(executed).to_dict()
    assert judge.score(_fractions(executed)).to_dict() == judge.score(executed).to_dict()
    hue = Judge(_line(["hue"], [10.0], [5.0]), ["hue"], [0.0, 1.0])
    bytes_ = np.array([[10], [5]], dtype=np.uint8)   # unsigned: 5 - 10 must not wrap around
    assert hue.score(bytes_).to_dict() == hue.score(bytes_.astype(float)).to_dict()
    bound = [Fraction(1, 10), Fraction(2, 10)]   # 0.1 + 0.2 is not 3/10 in floats
    assert judge.objective_bound(bound) == judge.objective_bound([0.1, 0.2]) == float(np.sum([0.1, 0.2]))


# ------------------------------------------------------------------ core.dtw refusals
def test_a_generalization_is_refused_as_the_query_with_the_reason():
    ref = _line(["a"], [0.0], [1.0])
    with pytest.raises(TypeError, match=r"^the query must be a trajectory or an array; "
                                        r"a Generalization can only be the reference$"):
        discrepancy(ref, np.zeros(3))


def test_a_badly_shaped_series_is_named_in_the_refusal():
    cube = np.zeros((2, 2, 2))
    with pytest.raises(UserError, match=r"^query must have shape \(samples, features\) or \(samples,\), "
                                        r"got shape \(2, 2, 2\)$"):
        discrepancy(cube, np.zeros(3))
    for call in (lambda: discrepancy(np.zeros(3), cube), lambda: IncrementalDiscrepancy(cube)):
        with pytest.raises(UserError, match=r"^reference must have shape \(samples, features\)"):
            call()


def test_feature_names_that_differ_are_refused_with_the_fix():
    t = np.arange(3.0)
    with pytest.raises(UserError, match=r"^feature names differ: query \('a',\), reference \('b',\); "
                                        r"select the same features in the same order on both$"):
        discrepancy(FeatureTrajectory(t, t, ["a"]), FeatureTrajectory(t, t, ["b"]))


def test_a_non_finite_input_is_named_and_finite_inputs_that_overflow_say_so():
    finite = np.zeros((3, 1))
    with pytest.raises(UserError, match=r"^query holds a non-finite value nan at index \(1, 0\)$"):
        discrepancy([[0.0], [np.nan], [0.0]], finite)
    with pytest.raises(UserError, match=r"^reference holds a non-finite value inf at index \(2, 0\)$"):
        discrepancy(finite, [[0.0], [0.0], [np.inf]])
    overflow = r"^the discrepancy overflowed to inf on finite inputs: values this large"
    with pytest.raises(DiscrepancyOverflow, match=overflow):
        discrepancy([[1e308]], [[-1e308]])
    with pytest.raises(DiscrepancyOverflow, match=overflow):
        IncrementalDiscrepancy([[1e308]]).extend([[-1e308]])


def test_queries_of_no_samples_in_a_stacked_array_are_named():
    with pytest.raises(UserError, match=r"^queries\[0\] has shape \(0, 1\); the reference has 1 features$"):
        discrepancy_batch(np.zeros((2, 0, 1)), np.zeros((3, 1)))


def test_an_incremental_discrepancys_n_max_is_an_integer_from_one_to_the_references_length():
    y = np.zeros((3, 1))
    assert IncrementalDiscrepancy(y, 1).n_max == 1
    assert IncrementalDiscrepancy(y, 5, prefix=False).n_max == 5
    for bad in (0, 1.5):
        with pytest.raises(UserError, match=rf"^n_max must be an integer >= 1, got {bad!r}$"):
            IncrementalDiscrepancy(y, bad)
    with pytest.raises(UserError, match=r"^n_max \(4\) is longer than the reference \(3 samples\): with "
                                        r"prefix=True the query is compared with the reference's first "
                                        r"len\(query\) samples$"):
        IncrementalDiscrepancy(y, 4)


# ------------------------------------------------------------------ core.online
def test_the_streaming_scorers_start_at_64_frames_and_double_when_full():
    """Both scorers of every action hold 64 frames at first and double when a
    frame would not fit (amortized O(M) work a frame)."""
    recognizer = StreamingRecognizer({"r": _line(["a"], [0.0], [1.0])}, rate=10.0, open_set=False)
    for n in range(1, 131):
        recognizer.update([n / 130])
        expected = 64 if n <= 64 else 128 if n <= 128 else 256
        assert [s.n_max for s in recognizer._scorers["r"]] == [expected, expected], n


def test_a_candidate_held_for_hold_seconds_within_a_relative_1e_9_is_the_label():
    """The hold is met at hold - 1e-9 * max(1, hold) seconds (and not below), so that
    frame times summed in floats do not miss it."""
    ref = _line(["a"], [0.0], [1.0])
    for hold in (0.5, 4.0):
        tolerance = 1e-9 * max(1.0, hold)
        for late, label in ((hold - tolerance, "r"), (hold - 0.5 * tolerance, "r"),
                            (hold - 1.5 * tolerance, "undecided")):
            recognizer = StreamingRecognizer({"r": ref}, rate=1.0 / hold, hold=hold, open_set=False)
            recognizer.update([0.0], 0.0)
            assert recognizer.update([0.1], late).label == label, (hold, late)


def test_with_gap_zero_a_tie_is_decided():
    """The decision needs a lead of at least ``gap``: with gap 0, two identical
    references (a lead of 0) decide at the first frame, for the first."""
    ref = _line(["a"], [0.0], [1.0])
    recognizer = StreamingRecognizer({"r": ref, "s": ref}, rate=10.0, gap=0.0, hold=0.0, open_set=False)
    state = recognizer.update([0.3])
    assert state.scores["r"] == state.scores["s"] > 0
    assert recognizer.decision == ("r", 1, 0.0)


# ------------------------------------------------------------------ core.open_set
def test_the_thresholds_floor_is_the_spread_of_every_displacement_per_feature():
    """With a negligible ``accept``, each threshold is its floor: ``floor``
    standard deviations of the feature's displacements from each
    demonstration's first frame over every action's demonstrations, or a part
    in RESOLUTION of its largest magnitude for a feature none moves (here ``a``,
    constant at another level in each demonstration; ``b`` ramps at another
    rate in each)."""
    t = np.linspace(0.0, 2.0, 21)
    demos = {action: [FeatureTrajectory(t, np.column_stack([np.full_like(t, level), rate * t]), ["a", "b"])
                      for level, rate in zip(levels, rates)]
             for action, levels, rates in (("p", (1.0, 2.0), (0.5, 1.5)), ("q", (3.0, 5.0), (-1.0, 0.2)))}
    thresholds = open_set.acceptance_thresholds(demos, accept=1e-12, floor=10.0, n_intervals=4)
    moves = np.concatenate([d.values - d.values[0] for trajs in demos.values() for d in trajs])
    assert moves[:, 0].max() == 0.0
    expected = np.array([open_set.RESOLUTION * 5.0, 10.0 * moves[:, 1].std()])
    for action in demos:
        np.testing.assert_allclose(thresholds[action], expected, rtol=1e-12)


def test_closed_set_recognition_does_not_score_displacements(monkeypatch):
    def refuse(*args):
        raise AssertionError("moved_discrepancy called without thresholds")

    monkeypatch.setattr(open_set, "moved_discrepancy", refuse)
    query = FeatureTrajectory(np.arange(4.0), [[0.0], [0.2], [0.6], [1.0]], ["a"])
    refs = {"up": _line(["a"], [0.0], [1.0]), "down": _line(["a"], [1.0], [0.0])}
    assert open_set.recognize_open(query, refs, None)[0] == "up"


# ------------------------------------------------------------------ core.paths
def test_scales_are_any_n_positive_numbers_whatever_their_shape():
    x, y = np.array([[0.0, 0.0], [1.0, 2.0]]), np.array([[0.0, 1.0], [1.0, 1.0]])
    assert path_error(x, y, scales=[[0.5, 2.0]]) == path_error(x, y, scales=[0.5, 2.0]) == \
        path_error(x / [0.5, 2.0], y / [0.5, 2.0])


def test_feature_scales_of_a_trajectory_and_of_features_without_a_floor():
    """A trajectory's scale is the standard deviation of its values; a feature
    without a floor (not one of the camera's) is floored at 1e-12 only."""
    t = np.arange(4.0)
    values = np.column_stack([[0.0, 1e-3, 0.0, 1e-3], np.full(4, 7.0), [0.0, 0.01, 0.02, 0.03]])
    scales = feature_scales(FeatureTrajectory(t, values, ["a", "b", "hue"]))
    np.testing.assert_array_equal(scales, [values[:, 0].std(), 1e-12, 2.0])


def test_a_non_finite_input_to_the_path_error_is_refused_wherever_it_is():
    """Also a NaN after the first sample, which the Fréchet kernel's max()
    passes over (it gave 0.0)."""
    for query in ([[np.nan], [0.0]], [[0.0], [np.nan], [1.0]]):
        with pytest.raises(UserError, match=r"^the path error is nan: an input holds a non-finite value$"):
            path_error(query, [[0.0], [1.0]])


# ------------------------------------------------------------------ core.selection
def test_standardize_makes_a_constant_column_zero():
    """A column constant in a demonstration has no spread: standardize makes
    it 0, also when its mean is not exactly its value in floats (0.1 three
    times has the mean 0.10000000000000002 and NumPy's standard deviation
    1.4e-17), so two demonstrations constant at other values do not differ."""
    t = np.arange(3.0)
    demos = [FeatureTrajectory(t, np.column_stack([np.full(3, c), [0.0, 1.0, 3.0]]), ["a", "b"])
             for c in (0.1, 0.5)]
    for scaled in normalize(demos, "standardize"):
        np.testing.assert_array_equal(scaled.values[:, 0], 0.0)
    assert select(demos, normalization="standardize").feature_dissimilarity[0] == 0.0


def test_normalizing_a_constant_column_warns_nothing():
    demo = FeatureTrajectory(np.arange(3.0), [[1.0, 0.0], [1.0, 2.0], [1.0, 5.0]], ["a", "b"])
    for how in ("minmax", "standardize"):
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            np.testing.assert_array_equal(normalize([demo], how)[0].values[:, 0], 0.0)


def test_the_selection_records_its_normalization():
    t = np.arange(3.0)
    demos = [FeatureTrajectory(t, np.column_stack([t * k, t]), ["a", "b"]) for k in (1.0, 2.0, 3.0)]
    assert select(demos, normalization="minmax").to_dict()["normalization"] == "minmax"


# ------------------------------------------------------------------ the judge
def test_a_judge_clips_the_human_repetition_into_the_bounds():
    tau = np.linspace(0.0, 1.0, 6)
    human = FeatureTrajectory(tau, np.column_stack([np.linspace(-2.0, 2.0, 6)]), ["x"])
    judge = Judge(_line(["x"], [0.0], [1.0]), ["x"], tau, human=human, bounds=([-1.0], [1.5]))
    np.testing.assert_array_equal(judge.human_samples, np.clip(resample(human, tau, ["x"]), -1.0, 1.5))


def test_a_median_spread_of_zero_is_no_yardstick_and_a_human_objective_says_what_it_needs():
    """Two of three demonstrations recorded at no spread: the median is 0, so
    the spread is no yardstick."""
    ref = Generalization([[0.0, 0.0], [1.0, 1.0]], [0.0, 1.0], 1.0, ["x", "y"],
                         demo_discrepancies=[[0.0, 0.0], [0.0, 0.0], [0.5, 0.1]])
    assert Judge(ref, ["x", "y"], np.linspace(0, 1, 5)).yardstick is None
    with pytest.raises(UserError, match=r"^the objective 'human-level' needs a yardstick: a held-out human "
                                        r"repetition, or a reference that records its demonstrations' spread$"):
        Judge(ref, ["x", "y"], np.linspace(0, 1, 5), objective="human-level")


def test_a_judge_for_an_action_keeps_its_path_features_among_those_observed():
    ref = _line(["x", "y", "angle"], [0.0, 0.0, 0.0], [1.0, 1.0, 90.0])
    tau = np.linspace(0, 1, 5)
    for path, expected in ((("angle", "x", "hue"), ("angle", "x")), (("hue",), ("x", "y", "angle")),
                           (None, ("x", "y", "angle"))):
        spec = types.SimpleNamespace(generalization=ref, human=None, path_features=path, in_place=False)
        assert Judge.for_action(spec, ["x", "y", "angle"], tau).path_features == expected


def test_a_trajectory_at_other_times_of_the_same_count_is_scored_at_its_own_times():
    ref = _line(["x"], [0.0], [1.0])
    judge = Judge(ref, ["x"], np.linspace(0, 1, 5))
    tau = np.linspace(0, 1, 5) ** 2
    executed = FeatureTrajectory(tau, np.column_stack([tau + 0.05]), ["x"])
    assert judge.score(executed).to_dict() == judge.at(tau).score(executed.values).to_dict()
    assert judge.score(executed).discrepancy == pytest.approx(5 * 0.05 / (5 + 5))   # the diagonal


def test_peak_gap_and_spatial_columns_against_plain_references():
    rng = np.random.default_rng(5)
    observed, reference = rng.normal(size=(6, 4)), rng.normal(size=(6, 4))
    assert spatial_columns(["x", "y", "z"]) == [0, 1, 2]
    assert spatial_columns(["angle", "z", "x", "y"]) == [2, 3, 1]
    assert spatial_columns(["x", "y", "angle"]) is None
    plain = max(np.linalg.norm((o[:3] - observed[0, :3]) - (r[:3] - reference[0, :3]))
                for o, r in zip(observed, reference))
    assert peak_gap(observed, reference, ["x", "y", "z", "angle"]) == pytest.approx(plain, rel=1e-12)
    assert peak_gap(observed[:, :3], reference[:, :3], ["x", "y", "z"]) == pytest.approx(plain, rel=1e-12)
