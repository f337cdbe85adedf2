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
