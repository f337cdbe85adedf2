"""Tests written for mutants of cgda_gym.core and the judge that survived `make
mutation` (docs/development.md, "Mutation testing"): each checks one behaviour
that no other test pinned, against a plain reference or a derived value (those
of cgda_gym.core.online are in test_mutants_online.py)."""

import json

import numpy as np
import pytest

import cgda_gym
from cgda_gym import FeatureTrajectory, Generalization, TrajectoryError
from cgda_gym.core.dtw import discrepancy
from cgda_gym.task.judge import Judge, verdict_of

NAMES = ["x", "y", "z", "angle"]


def _turn(frames=31, seed=11):
    """A reference of a block turned 90 degrees in place (four noisy
    demonstrations), a held-out repetition of it, and the frame times."""
    rng = np.random.default_rng(seed)
    tau = np.linspace(0, 1, frames)
    start = np.array([0.4, -0.2, 1.0, 0.0])
    turn = np.column_stack([0 * tau, 0 * tau, 0 * tau, 90 * tau])
    demos = [FeatureTrajectory(tau * 4, start + turn + rng.normal(0, [0.002, 0.002, 0.002, 1.0], (frames, 4)),
                               NAMES) for _ in range(4)]
    human = FeatureTrajectory(tau * 4, start + turn + rng.normal(0, [0.003, 0.003, 0.003, 2.0], (frames, 4)),
                              NAMES)
    return cgda_gym.generalize(demos, n_intervals=4, anchor_ends=True), human, tau


# ------------------------------------------------------------------ the judge
def test_a_judge_at_other_frames_keeps_every_setting_but_the_frames():
    """Judge.at (and so score() of a trajectory at other frames) is the judge
    made afresh with the same reference, features, human, path features,
    in_place, objective and bounds: here bounds that clip the angle at 60
    degrees, path features two of the four."""
    reference, human, tau = _turn()
    bounds = ([-2.0, -2.0, -2.0, -1.0], [2.0, 2.0, 2.0, 60.0])
    settings = dict(human=human, path_features=["x", "angle"], in_place=True, objective="human-level",
                    bounds=bounds)
    judge = Judge(reference, NAMES, tau, **settings)
    short = np.linspace(0, 1, 9)
    fresh, moved = Judge(reference, NAMES, short, **settings), judge.at(short)
    assert fresh.reference_samples[:, 3].max() == 60.0 < reference.g(short)[:, 3].max()
    for name in ("features", "path_features", "in_place", "objective", "stray_unit", "peak_unit"):
        assert getattr(moved, name) == getattr(fresh, name), name
    for name in ("tau", "reference_samples", "human_samples", "units", "aligned_units", "gap_units", "scales"):
        np.testing.assert_array_equal(getattr(moved, name), getattr(fresh, name), err_msg=name)
    executed = fresh.reference_samples + 0.01
    assert judge.score(FeatureTrajectory(short * 4, executed, NAMES)).to_dict() == fresh.score(executed).to_dict()


def test_the_ratio_bounds_are_each_measures_bound_over_the_yardsticks():
    """ratio_bounds from per-feature bounds b of D (plain formulas): the sum of
    b over the human's D, b over each feature's unit, the norm of b over the
    scales (path features) over the human's time and path errors, the norm of
    b on x, y, z over the stray's unit, and twice b over the aligned and the
    gap units. human-level's bound and human-level+excess's (that plus the sum
    of these) likewise."""
    reference, human, tau = _turn()
    judge = Judge(reference, NAMES, tau, human=human, path_features=["x", "y", "angle"], in_place=True,
                  objective="human-level+excess")
    b = np.array([0.5, 0.25, 0.125, 180.0])
    y = judge.yardstick
    scaled = np.sqrt(sum((b[i] / s) ** 2 for i, s in zip([0, 1, 3], judge.scales)))
    expected = [b.sum() / y.discrepancy, *(b / judge.units), scaled / y.time_error, scaled / y.path_error,
                np.sqrt((b[:3] ** 2).sum()) / judge.stray_unit, *(2 * b / judge.aligned_units),
                *(2 * b / judge.gap_units)]
    np.testing.assert_allclose(judge.ratio_bounds(b), expected, rtol=1e-12)
    level = np.mean(2 * b / judge.units) + np.mean([*(2 * b / judge.aligned_units),
                                                    2 * np.sqrt((b[:3] ** 2).sum()) / judge.peak_unit])
    assert judge.objective_bound(b) == pytest.approx(level + sum(expected), rel=1e-12)
    assert Judge(reference, NAMES, tau, human=human, objective="human-level").objective_bound(b) == \
        pytest.approx(level, rel=1e-12)
    bare = Judge(reference, ["angle"], tau, human=human)     # no centroid: no stray, no peak term
    assert len(bare.ratio_bounds(b[3:])) == 6   # D, D[angle], time and path errors, the aligned, the gap


def test_the_verdict_names_the_ratios_above_one():
    assert verdict_of(None) == "no yardstick: the action has no held-out repetition and no recorded spread"
    assert verdict_of({}) == "at human level on every measure"
    assert verdict_of({"D": 0.5, "stray": 1.0, "gap[x]": 0.25}) == \
        "at human level on every measure (worst: stray at 1.00x the human's)"
    assert verdict_of({"D": 0.9, "stray": 0.2, "gap[x]": 0.25}) == \
        "at human level on every measure (worst: D at 0.90x the human's)"   # the largest ratio, not name
    assert verdict_of({"D": 1.5, "stray": 0.2, "gap[x]": 2.254}) == \
        "not at human level: D 1.50x, gap[x] 2.25x the human's"


def test_a_scores_dictionary_holds_every_measure_and_the_yardsticks_per_feature():
    """to_dict (result.json's keys): each measure of the score, the yardstick's
    per feature under the feature's name (the human's D per feature computed
    here again), the ratios and the verdict; JSON reads it back alike."""
    reference, human, tau = _turn()
    judge = Judge(reference, NAMES, tau, human=human, in_place=True, path_features=["x", "y", "z"])
    observed = judge.reference_samples + np.column_stack([0.02 * np.sin(np.pi * tau), 0 * tau, 0 * tau, 0 * tau])
    score = judge.score(observed)
    d, per_feature = discrepancy(observed, judge.reference_samples, per_feature=True)
    _, human_d = discrepancy(judge.human_samples, judge.reference_samples, per_feature=True)
    y = judge.yardstick
    got = score.to_dict()
    assert json.loads(json.dumps(got)) == got
    assert got == {
        "discrepancy": pytest.approx(d), "discrepancy_per_feature": pytest.approx(dict(zip(NAMES, per_feature))),
        "time_error": score.time_error, "path_error": score.path_error,
        "time_error_per_feature": score.time_errors, "gap_per_feature": score.gaps,
        "path_features": ["x", "y", "z"], "stray_m": pytest.approx(score.stray),
        "human": {"source": "held-out repetition", "discrepancy": pytest.approx(human_d.sum()),
                  "per_feature": pytest.approx(dict(zip(NAMES, human_d))),
                  "time_error": y.time_error, "path_error": y.path_error, "stray": y.stray,
                  "time_error_per_feature": dict(zip(NAMES, y.aligned)), "gap_per_feature": dict(zip(NAMES, y.gaps))},
        "ratios": score.ratios, "above_human": score.above_human,
        "at_human_level": False, "verdict": score.verdict()}
    assert {"D[x]", "stray", "gap[x]"} <= set(score.above_human)
    assert list(score.time_errors) == list(score.gaps) == NAMES and score.gaps["x"] > score.time_errors["x"] > 0
    assert all(score.ratios[f"{kind}[{f}]"] == 0 for kind in ("D", "time error", "gap") for f in NAMES[1:])
    assert got["verdict"].startswith("not at human level: D[x] ") and all(
        type(v) is float for v in got["human"]["per_feature"].values())
    assert score.stray == pytest.approx(0.02, abs=0.005)


def test_the_spread_yardstick_scores_d_alone_and_no_yardstick_nothing():
    """A reference that records its demonstrations' spread: the yardstick is
    its median D (per feature too), the human objective of ``paper`` that D
    and of the others unknown; the dictionary has no gaps for it; a bare
    reference has no yardstick, no human part and the verdict says so."""
    tau = np.linspace(0, 1, 41)
    demos = [FeatureTrajectory(tau * 6.0, np.column_stack([tau * (1 + 0.05 * k), 0.01 * k + 0 * tau]),
                               ["x", "y"]) for k in range(4)]
    gen = cgda_gym.generalize(demos)
    judge = Judge(gen, ["x", "y"], tau)
    spread = gen.demo_discrepancies
    assert judge.yardstick.discrepancy == pytest.approx(np.median(spread.sum(axis=1)))
    np.testing.assert_allclose(judge.yardstick.per_feature, np.median(spread, axis=0))
    assert judge.human_objective() == judge.yardstick.discrepancy
    assert Judge(gen, ["x", "y"], tau, objective="dependent").human_objective() is None
    human = judge.score(gen.g(tau) + [0.0, 0.05]).to_dict()["human"]
    assert human["source"] == "demonstrations' spread" and human["gap_per_feature"] is None
    assert human["time_error"] is None and human["per_feature"] == pytest.approx(
        dict(zip(["x", "y"], np.median(spread, axis=0))))
    bare = Judge(Generalization(gen.points, gen.times, gen.duration, gen.names), ["x", "y"], tau)
    plain = bare.score(gen.g(tau) + [0.0, 0.05])
    assert bare.human_objective() is None and plain.to_dict()["human"] is None and plain.ratios == {}
    assert plain.verdict() == verdict_of(None)


def test_the_human_objective_is_the_objective_of_the_human_repetition():
    from cgda_gym.task.objectives import OBJECTIVES

    reference, human, tau = _turn()
    for objective in OBJECTIVES:
        judge = Judge(reference, NAMES, tau, human=human, objective=objective, in_place=True)
        d, per_feature = discrepancy(judge.human_samples, judge.reference_samples, per_feature=True)
        assert judge.human_objective() == judge.objective_value(judge.human_samples, d, per_feature), objective



def test_a_spread_yardstick_of_the_centroid_sets_every_unit():
    """From the demonstrations' spread (median D per feature s): units
    max(s, half the floor), aligned units max(2 s, the floor), the peak
    unit max(2 |s on x, y, z|, half the centroid's floor); no gap unit, no
    stray unit; a bare reference has none of them."""
    from cgda_gym.core.feature_space import FEATURE_FLOORS
    from cgda_gym.task.judge import UNIT_FLOOR

    rng = np.random.default_rng(12)
    tau = np.linspace(0, 1, 31)
    names = ["x", "y", "z", "hue"]
    demos = [FeatureTrajectory(tau * 4, np.column_stack([0.3 * tau, 0.1 * tau, 0 * tau, 40 * tau])
                               + rng.normal(0, [0.03, 0.001, 0.001, 3.0], (31, 4)), names) for _ in range(4)]
    gen = cgda_gym.generalize(demos, n_intervals=4)
    judge = Judge(gen, names, tau)
    s = np.median(gen.demo_discrepancies, axis=0)
    floors = UNIT_FLOOR * np.array([FEATURE_FLOORS[f] for f in names])
    np.testing.assert_allclose(judge.units, np.maximum(s, floors))
    np.testing.assert_allclose(judge.yardstick.aligned, 2 * s)
    np.testing.assert_allclose(judge.aligned_units, np.maximum(2 * s, 2 * floors))
    assert judge.peak_unit == pytest.approx(max(2 * np.linalg.norm(s[:3]), 0.005))
    assert judge.gap_units is None and judge.stray_unit is None and judge.yardstick.stray is None
    bare = Judge(Generalization(gen.points, gen.times, gen.duration, gen.names), names, tau)
    assert (bare.yardstick, bare.units, bare.aligned_units, bare.gap_units, bare.stray_unit, bare.peak_unit) == \
        (None,) * 6


def test_a_judge_scores_trajectories_in_its_own_feature_order_and_refuses_other_shapes():
    reference, human, tau = _turn()
    judge = Judge(reference, NAMES, tau, human=human)
    assert judge.in_place is False and judge.yardstick.stray is None
    values = judge.reference_samples + 0.01 * np.sin(np.arange(4) + tau[:, None])
    shuffled = FeatureTrajectory(tau * 4, values[:, [3, 1, 0, 2]], ["angle", "y", "x", "z"])
    assert judge.score(shuffled).to_dict() == judge.score(values).to_dict()
    assert judge.score(values).stray is None and Judge(reference, NAMES, tau, human=human,
                                                      in_place=True).score(values).stray is not None
    with pytest.raises(ValueError) as info:
        judge.score(values[:3, :2])
    assert str(info.value) == "the execution has shape (3, 2); this judge's frames and features are (31, 4)"
    with pytest.raises(ValueError) as info:
        Judge(reference, ["x", "y"], tau, path_features=["z", "angle"])
    assert str(info.value) == "path features ['angle', 'z'] are not among the features ['x', 'y']"


def test_a_judge_for_an_action_takes_its_observed_path_features_human_and_bounds():
    spec = cgda_gym.get_action("rotate")
    tau = np.linspace(0, 1, 21)
    bounds = ([-1.0, -720.0], [1.0, 720.0])
    judge = Judge.for_action(spec, ["x", "angle"], tau, bounds=bounds)
    assert judge.path_features == ("x", "angle") and judge.objective == "paper" and judge.in_place
    np.testing.assert_array_equal(judge.bounds[0], bounds[0])
    np.testing.assert_array_equal(judge.human_samples, Judge(spec.generalization, ["x", "angle"], tau,
                                                             human=spec.human, bounds=bounds).human_samples)
    assert Judge.for_action(spec, ["hue", "area"], tau).path_features == ("hue", "area")   # none of its own


# ------------------------------------------------------------------ core
def test_toml_text_writes_scalars_lists_then_tables_that_tomllib_reads_back():
    """The document laid out by hand, and read back by tomllib as it was:
    scalars and lists first (in order), then each table; inline tables as
    values; strings in JSON's escapes, DEL too."""
    import tomllib

    from cgda_gym.core.toml_writer import toml_text

    raw = {"name": "wax\t\x7f\u00e9", "on": True, "off": False, "n": 3, "size": 0.5,
           "table": {"a": [1, 2.5], "b": {"c": "d", "e": False}},
           "list": ["x", ("y", 1)], "more": {"f": 1}}
    text = toml_text(raw)
    assert text == ('name = "wax\\t\\u007f\u00e9"\non = true\noff = false\nn = 3\nsize = 0.5\n'
                    'list = ["x", ["y", 1]]\n\n[table]\na = [1, 2.5]\nb = {c = "d", e = false}\n\n'
                    '[more]\nf = 1\n')
    assert tomllib.loads(text) == {**raw, "list": ["x", ["y", 1]]}


def test_check_metres_accepts_the_scenes_bounds_and_names_millimetres():
    """Within FEATURE_BOUNDS (ends included) passes; outside, the message names
    the column, its farthest value and the bounds, and calls it millimetres
    when a thousandth of it is within them (ends included); x, y and z are
    each checked, whichever of them the names hold."""
    from cgda_gym.core.feature_space import check_metres

    check_metres([[0, -3.0, -1.0], [0, 3.0, 4.0]], ["angle", "y", "z"], "w")
    check_metres([[5000.0]], ["angle"], "w")
    mm = ": these look like millimetres or centimetres; metres are expected (divide x, y and z by 1000 " \
         "for millimetres, by 100 for centimetres)"
    metres = ": x, y and z are metres in the world frame"
    for names, values, message in (
            (["x"], [[0.5], [3.0001]], "w: x reaches 3.0001, outside the scene's -3 to 3 m" + mm),
            (["angle", "y"], [[0, 0.5], [0, -2500.0]], "w: y reaches -2500, outside the scene's -3 to 3 m" + mm),
            (["y"], [[-3000.0]], "w: y reaches -3000, outside the scene's -3 to 3 m" + mm),
            (["z"], [[4000.0]], "w: z reaches 4000, outside the scene's -1 to 4 m" + mm),
            (["z"], [[-1.5]], "w: z reaches -1.5, outside the scene's -1 to 4 m" + mm),
            (["z"], [[4003.0]], "w: z reaches 4003, outside the scene's -1 to 4 m" + metres)):
        with pytest.raises(ValueError) as info:
            check_metres(values, names, "w")
        assert str(info.value) == message, names


def test_to_camera_frame_turns_points_by_the_cameras_rotation():
    """A camera turned 90 degrees about z (its matrix given flat, as MuJoCo's
    cam_xmat): a point's camera coordinates are R^T (p - c), in mm, with y and
    z flipped (plain sums here); names, times and source stay."""
    from cgda_gym.core.feature_space import to_camera_frame

    rot = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]
    points = np.array([[1.5, 2.0, 2.0, 7.0], [0.0, 2.5, 1.0, 8.0]])
    trajectory = FeatureTrajectory([0.0, 0.5], points, ["x", "y", "z", "hue"], source="cam.csv")
    moved = to_camera_frame(trajectory, [1, 2, 3], [v for row in rot for v in row])
    for i, p in enumerate(points):
        local = [sum((p[k] - c) * rot[k][j] for k, c in enumerate([1, 2, 3])) for j in range(3)]
        np.testing.assert_allclose(moved.values[i], [1000 * local[0], -1000 * local[1], -1000 * local[2], p[3]])
    assert moved.names == trajectory.names and moved.source == "cam.csv"
    np.testing.assert_array_equal(moved.times, trajectory.times)
    only = FeatureTrajectory([0.0, 0.5], points[:, :3], ["x", "y", "z"])   # the triple is all it has
    np.testing.assert_allclose(to_camera_frame(only, [1, 2, 3], rot).values, moved.values[:, :3])
    with pytest.raises(ValueError) as info:
        to_camera_frame(only, [0, 0, 0], rot, triples="xyz")
    assert str(info.value) == ("to_camera_frame: triples must be (x, y, z) column-name triples, no column twice, "
                               "e.g. (('x', 'y', 'z'),); got 'xyz'")


def test_check_features_names_what_is_unknown_missing_or_twice():
    from cgda_gym.core.feature_space import FEATURES, check_features

    assert check_features(["x", "hue"], "spec") == ("x", "hue")
    for given, error, message in (
            ("xyz", TypeError, "spec: features must be a list of feature names, e.g. ['x', 'y', 'z'], "
                               "not the string 'xyz'"),
            (["x", "speed"], ValueError, f"spec: features ['speed'] not available; the camera gives {FEATURES}"),
            ([], ValueError, f"spec: features [] not available; the camera gives {FEATURES}"),
            (["x", "y", "x"], ValueError, "spec: features ['x', 'y', 'x'] name a feature twice")):
        with pytest.raises(error) as info:
            check_features(given, "spec")
        assert str(info.value) == message


def test_check_same_units_names_the_largest_and_the_smallest_beyond_a_hundredfold():
    """Per x, y and z, the largest magnitude of each trajectory (zeros and
    empty ones left out): more than MIXED_UNITS times apart is refused
    naming both files (or 'a demonstration'); exactly that far is not."""
    from cgda_gym.core.feature_space import MIXED_UNITS, check_same_units

    def demo(column, value, source=""):
        values = np.zeros((2, 3))
        values[1, "xyz".index(column)] = value
        return FeatureTrajectory([0, 1], values, ["x", "y", "z"], source=source)

    check_same_units([demo("y", 0.5), demo("y", -0.5 * MIXED_UNITS), demo("y", 0.0)])
    check_same_units([demo("z", 2.0)])
    for column in "xyz":
        with pytest.raises(ValueError) as info:
            check_same_units([demo(column, 0.4, "a.csv"), demo(column, -400.0, "b.csv"), demo(column, 2.0)])
        assert str(info.value) == (f"b.csv: {column} reaches 400, but only 0.4 in a.csv: the demonstrations are "
                                   "in different units (millimetres among metres?); give them all in metres")
    with pytest.raises(ValueError, match="^a demonstration: x reaches 300, but only 2 in a demonstration: "):
        check_same_units([demo("x", 2.0), demo("x", 300.0)])


def test_extend_takes_one_frame_a_one_feature_series_or_a_block_and_refuses_the_rest():
    from cgda_gym.core.dtw import IncrementalDiscrepancy

    rng = np.random.default_rng(13)
    y = rng.normal(size=(6, 1))
    single = IncrementalDiscrepancy(y, 6, prefix=False)
    single.extend([0.5, -0.5, 1.0])                      # one feature: a 1-D input is three frames
    assert single.n == 3 and single.open_end()[0] == pytest.approx(
        min(discrepancy(np.array([[0.5], [-0.5], [1.0]]), y[:j + 1]) for j in range(6)))
    pair = IncrementalDiscrepancy(rng.normal(size=(6, 2)), 6, prefix=False)
    pair.extend([0.5, 1.0])                              # two features: one frame
    assert pair.n == 1
    for frames, message in ((np.zeros((1, 1, 2)), "frames must have shape (samples, features) or (samples,), "
                                                  "got shape (1, 1, 2)"),
                            (np.zeros((0, 2)), "frames must have shape (samples, features) or (samples,), "
                                               "got shape (0, 2)")):
        with pytest.raises(ValueError) as info:
            pair.extend(frames)
        assert str(info.value) == message


def test_names_stored_as_bytes_read_as_text_and_a_newer_format_is_refused(tmp_path):
    from cgda_gym.core import io

    path = tmp_path / "bytes.npz"
    np.savez(path, times=np.arange(2.0), values=np.zeros((2, 2)), names=np.array([b"x", b"y"]))
    assert io.load_trajectory(path).names == ("x", "y")
    newer = tmp_path / "newer.npz"
    np.savez(newer, format_version=np.array(9), times=np.arange(2.0), values=np.zeros(2))
    with pytest.raises(TrajectoryError) as info:
        io.load_trajectory(newer)
    assert str(info.value) == (f"{newer}: format_version 9 is not understood; this cgda-gym reads versions 0 "
                               "(no format_version) to 1: upgrade cgda-gym to read it")
    two = tmp_path / "two.npz"
    np.savez(two, format_version=np.array([1, 1]), times=np.arange(2.0), values=np.zeros(2))
    with pytest.raises(TrajectoryError) as info:
        io.load_trajectory(two)
    assert str(info.value) == f"{two}: 'format_version' must hold one number, got shape (2,)"


def test_the_selection_as_a_dictionary_names_every_feature_and_demonstration():
    from cgda_gym.core.selection import select

    rng = np.random.default_rng(14)
    tau = np.linspace(0, 1, 30)
    demos = [FeatureTrajectory(tau * 3, np.column_stack([tau + rng.normal(0, 0.01, 30), rng.normal(0, 1, 30)]),
                               ["x", "y"], source=f"d{k}.csv") for k in range(4)]
    result = select(demos)
    got = result.to_dict()
    assert json.loads(json.dumps(got)) == got
    assert got == {
        "features": [{"name": n, "dissimilarity": float(d), "z": float(z), "kept": bool(k)} for n, d, z, k in
                     zip(["x", "y"], result.feature_dissimilarity, result.feature_z, result.feature_kept)],
        "demonstrations": [{"source": f"d{i}.csv", "dissimilarity": float(result.demo_dissimilarity[i]),
                            "z": float(result.demo_z[i]), "kept": bool(result.demo_kept[i])} for i in range(4)],
        "alpha": result.alpha, "normalization": result.normalization}
    assert [f["kept"] for f in got["features"]] == [True, False]   # the noise column is dropped


def test_recognize_and_the_interval_name_their_refusals():
    from cgda_gym.core.generalization import n_intervals_for
    from cgda_gym.core.recognition import recognize

    with pytest.raises(ValueError) as info:
        recognize(np.zeros((3, 1)), {})
    assert str(info.value) == "recognize needs at least one reference generalization"
    with pytest.raises(ValueError) as info:
        n_intervals_for([1e308], 1e-300)
    assert str(info.value) == "interval 1e-300 s gives more intervals than a float holds"


def test_a_trajectorys_source_shows_a_control_character_of_its_file_name_escaped(tmp_path):
    from cgda_gym.core import io

    path = tmp_path / "odd\nname.npz"
    np.savez(path, times=np.arange(2.0), values=np.zeros(2))
    assert io.load_trajectory(path).source == str(path).replace("\n", "\\n")


def test_the_dependent_discrepancy_of_a_non_finite_input_is_refused():
    from cgda_gym.core.paths import dependent_discrepancy

    with pytest.raises(ValueError) as info:
        dependent_discrepancy(np.array([[0.0], [np.nan]]), np.zeros((2, 1)))
    assert str(info.value) == "the dependent discrepancy is nan: an input holds a non-finite value"
