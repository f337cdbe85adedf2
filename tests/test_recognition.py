import numpy as np
import pytest

from cgda_gym import (ConfusionTable, FeatureScaler, FeatureTrajectory, confusion_table,
                      discrepancy, generalize, leave_one_out, recognize)


def action(shape, rng, count=4):
    """Demonstrations of a synthetic action: a curve plus noise, varying duration."""
    demos = []
    for k in range(count):
        n = int(rng.integers(40, 70))
        tau = np.linspace(0, 1, n)
        values = np.column_stack([shape(tau), 100 * np.cos(3 * tau)]) + rng.normal(0, 0.05, (n, 2))
        values[:, 1] += rng.normal(0, 30, n)  # a large-scale, uninformative feature
        demos.append(FeatureTrajectory(tau * rng.uniform(4, 8), values, ["pos", "noise"]))
    return demos


@pytest.fixture
def actions():
    rng = np.random.default_rng(0)
    return {"rise": action(lambda t: t, rng), "fall": action(lambda t: 1 - t, rng),
            "bump": action(lambda t: np.sin(np.pi * t), rng)}


def test_recognize_picks_the_smallest_discrepancy(actions):
    refs = {name: generalize(demos[:3]) for name, demos in actions.items()}
    for name, demos in actions.items():
        label, scores = recognize(demos[3], refs, features=["pos"])
        assert label == name
        assert set(scores) == set(refs)
        assert scores[name] == pytest.approx(discrepancy(demos[3].select(["pos"]),
                                                         refs[name].select(["pos"])))
        assert scores[name] == min(scores.values())


def test_confusion_table_layout_and_accuracy(actions):
    refs = {name: generalize(demos[:3]) for name, demos in actions.items()}
    tests = [(name, demos[3]) for name, demos in actions.items()]
    table = confusion_table(tests, refs, features=["pos"], title="Table II")
    assert table.columns == list(refs) and table.labels == list(actions)
    assert table.scores.shape == (3, 3)
    assert table.accuracy == 1.0 and (table.margins > 1).all()
    text = table.format()
    assert text.splitlines()[0] == "Table II"
    assert "accuracy: 3/3 = 100%" in text
    assert text.count("*") == 3 and "(wrong)" not in text


def test_confusion_table_marks_wrong_rows():
    table = ConfusionTable(["a1", "b1"], ["a", "b"], ["a", "b"], np.array([[1.0, 2.0], [1.0, 3.0]]))
    assert table.predicted == ["a", "a"] and table.accuracy == 0.5
    np.testing.assert_allclose(table.margins, [2.0, 3.0])
    assert "(wrong)" in table.format().splitlines()[3]


def test_scaler_standardizes_and_is_fitted_on_training_only(actions):
    demos = actions["rise"]
    scaler = FeatureScaler().fit(demos[:3])
    pooled = np.concatenate([scaler.transform(d).values for d in demos[:3]])
    np.testing.assert_allclose(pooled.mean(axis=0), 0, atol=1e-12)
    np.testing.assert_allclose(pooled.std(axis=0), 1, atol=1e-12)
    with pytest.raises(RuntimeError, match="before fit"):
        FeatureScaler().transform(demos[0])
    with pytest.raises(ValueError, match="fitted on"):
        scaler.transform(demos[0].select(["pos"]))


def test_scaling_rescues_recognition_from_a_large_noisy_feature(actions):
    raw = leave_one_out(actions)
    scaled = leave_one_out(actions, scale=True)
    only_pos = leave_one_out(actions, features=["pos"])
    assert only_pos.accuracy == 1.0
    assert scaled.accuracy == 1.0
    assert raw.accuracy < 1.0  # the 'noise' feature's raw scale swamps 'pos'


def test_leave_one_out_never_sees_the_query():
    rng = np.random.default_rng(1)
    demos = {"a": action(lambda t: t, rng, 3), "b": action(lambda t: 1 - t, rng, 3)}
    table = leave_one_out(demos, features=["pos"], n_intervals=4)
    # row 0 is a's first demo scored against a generalization of a's others only
    held_out = generalize(demos["a"][1:], n_intervals=4).select(["pos"])
    assert table.scores[0, 0] == pytest.approx(discrepancy(demos["a"][0].select(["pos"]), held_out))
    assert len(table.rows) == 6
    with pytest.raises(ValueError, match="at least 2 demonstrations"):
        leave_one_out({"a": demos["a"][:1], "b": demos["b"]})


def test_the_table_as_text_marks_the_smallest_d_the_margin_and_a_wrong_decision():
    """ConfusionTable.format, laid out by hand: the first column left-aligned,
    the others right-aligned, two spaces between; D to 4 significant digits
    and the margin (second-smallest over smallest) to 3; one column has no
    margin, and an unlabelled row no accuracy."""
    table = ConfusionTable(rows=["a1", "b1"], labels=["a", "a"], columns=["a", "b"],
                           scores=np.array([[1.23456, 3.0], [2.0, 0.5]]), title="T", notes=["a note"])
    assert table.format() == "\n".join([
        "T",
        "test \\ generalization       a     b     margin",
        "---------------------  ------  ----  ---------",
        "a1                     1.235*    3        2.43",
        "b1                         2   0.5*  4 (wrong)",
        "accuracy: 1/2 = 50%",
        "a note"])
    assert str(table) == table.format()
    one = ConfusionTable(rows=["q"], labels=[None], columns=["a"], scores=np.array([[2.0]]))
    assert one.format(precision=2) == "\n".join([
        "test \\ generalization   a  margin",
        "---------------------  --  ------",
        "q                      2*       -"])


def _named(demos, action):
    return [FeatureTrajectory(d.times, d.values, d.names, source=f"/data/{action}-{k}.csv")
            for k, d in enumerate(demos)]


def test_leave_one_out_matches_a_plain_loop_with_every_option_passed_on():
    """Each row computed here again: the query left out of its own action,
    the scaler fitted on the rest (mean, and standard deviation or 1), every
    action generalized with its own interval (1 s where the mapping has none),
    the kernel and anchored ends, D within the window; two demonstrations of
    an action are enough; rows are named after label and file."""
    rng = np.random.default_rng(7)
    demos = {"up": _named(action(lambda t: 3 * t, rng, count=2), "up"),
             "down": _named(action(lambda t: 3 - 3 * t, rng, count=3), "down")}
    options = dict(interval={"up": 0.5}, kernel="cubic", window=4, anchor_ends=True, title="T")
    table = leave_one_out(demos, scale=True, **options)
    expected, rows = [], []
    for act, trajs in demos.items():
        for k, query in enumerate(trajs):
            training = {a: [d for i, d in enumerate(ds) if (a, i) != (act, k)] for a, ds in demos.items()}
            values = np.concatenate([d.values for ds in training.values() for d in ds])
            mean, std = values.mean(axis=0), values.std(axis=0)

            def scaled(d):
                return FeatureTrajectory(d.times, (d.values - mean) / std, d.names)
            refs = {a: generalize([scaled(d) for d in ds], interval={"up": 0.5}.get(a, 1.0), kernel="cubic",
                                  anchor_ends=True) for a, ds in training.items()}
            expected.append([discrepancy(scaled(query), refs[a], window=4) for a in demos])
            rows.append(f"{act}: {act}-{k}.csv")
    np.testing.assert_allclose(table.scores, expected, rtol=1e-12)
    assert table.rows == rows and table.labels == ["up"] * 2 + ["down"] * 3 and table.title == "T"
    plain = leave_one_out(demos)
    assert plain.title == "" and np.allclose(plain.scores, leave_one_out(demos, interval=1.0).scores)
    assert not np.allclose(plain.scores, leave_one_out(demos, interval=2.0).scores)
    with pytest.raises(ValueError, match="at least 2 demonstrations of 'up', got 1"):
        leave_one_out({"up": demos["up"][:1], "down": demos["down"]})


def test_confusion_table_passes_the_window_and_names_rows_by_label_and_file():
    rng = np.random.default_rng(8)
    up, down = action(lambda t: 3 * t, rng), action(lambda t: 3 - 3 * t, rng)
    refs = {"up": generalize(up[:3]), "down": generalize(down[:3])}
    query = FeatureTrajectory(up[3].times, up[3].values, up[3].names, source="/data/take.csv")
    table = confusion_table([("up", query), (None, query), (None, down[3])], refs, window=2, title="T")
    assert table.rows == ["up: take.csv", "take.csv", "#1"] and table.title == "T"
    np.testing.assert_allclose(table.scores[0], [discrepancy(query, refs[a], window=2) for a in refs])
    assert confusion_table([("up", query)], refs).title == ""


def test_the_scaler_learns_from_one_trajectory_and_keeps_names_and_source():
    """A constant feature gets the scale 1 (a later value off the constant
    keeps its distance); the transformed trajectory keeps names and source;
    one of other features is refused with its name (or 'trajectory')."""
    fit = FeatureTrajectory([0, 1, 2], [[1.0, 5.0], [2.0, 5.0], [3.0, 5.0]], ["a", "b"])
    scaler = FeatureScaler().fit([fit])
    np.testing.assert_allclose(scaler.scale_, [np.std([1.0, 2.0, 3.0]), 1.0])
    later = FeatureTrajectory([0, 1], [[2.0, 7.0], [2.0, 4.0]], ["a", "b"], source="later.csv")
    moved = scaler.transform(later)
    np.testing.assert_allclose(moved.values[:, 1], [2.0, -1.0])
    assert moved.names == ("a", "b") and moved.source == "later.csv"
    with pytest.raises(ValueError, match=r"^trajectory has features \('b', 'a'\), the scaler was fitted on"):
        scaler.transform(FeatureTrajectory([0, 1], [[1, 2], [3, 4]], ["b", "a"]))
    with pytest.raises(RuntimeError, match="^FeatureScaler.transform before fit$"):
        FeatureScaler().transform(later)
    with pytest.raises(ValueError, match="^FeatureScaler.fit needs at least one trajectory$"):
        FeatureScaler().fit([])


def test_leave_one_out_takes_n_intervals_per_action_and_numbers_unnamed_rows():
    rng = np.random.default_rng(9)
    demos = {"up": action(lambda t: 3 * t, rng, count=3), "down": action(lambda t: 3 - 3 * t, rng, count=3)}
    per_action = leave_one_out(demos, n_intervals={"up": 3, "down": 3})
    np.testing.assert_allclose(per_action.scores, leave_one_out(demos, n_intervals=3).scores, rtol=1e-12)
    assert not np.allclose(per_action.scores, leave_one_out(demos).scores)
    assert per_action.rows == ["up: #1", "up: #2", "up: #3", "down: #1", "down: #2", "down: #3"]
    refs = {a: generalize(d) for a, d in demos.items()}
    array = demos["up"][0].values
    assert confusion_table([(None, array)], refs).rows == ["#1"]
