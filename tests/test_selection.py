"""The lab's Dissimilarity Mapping Filtering (cgda_gym.core.selection): on
the real ICRA 2018 recordings against a plain implementation written here
(its DTW row by row as a prefix-sum minimum, not the kernels' recurrence),
and on simulated demonstrations: another action among them, a noise column."""

import json

import numpy as np
import pytest

from cgda_gym import FeatureTrajectory
from cgda_gym.app.cli import main
from cgda_gym.core.datasets import XGNITIVE_ACTIONS, XGNITIVE_SENSORS, load_xgnitive
from cgda_gym.core.selection import NORMALIZATIONS, normalize, select, zscores


def plain_d(x, y):
    """The paper's D of two 1-D series: A(i, j) = |x_i - y_j| + min(A(i-1, j),
    A(i-1, j-1), A(i, j-1)), each row as C + cummin(B - C) with C the prefix
    sum of the row's local costs and B the costs from the row above."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    row = np.cumsum(np.abs(x[0] - y))
    for xi in x[1:]:
        cost = np.abs(xi - y)
        above = np.minimum(row, np.concatenate([[np.inf], row[:-1]]))
        b = cost + above
        c = np.cumsum(cost)
        row = c + np.minimum.accumulate(b - c)
    return row[-1] / (len(x) + len(y))


def plain_normalize(values_list, how):
    if how == "none":
        return values_list
    if how == "whole":
        top = np.max([v.max(axis=0) for v in values_list], axis=0)
        return [v / np.where(top == 0, 1.0, top) for v in values_list]
    out = []
    for v in values_list:
        w = np.zeros_like(v)
        for f in range(v.shape[1]):
            col = v[:, f]
            if how == "minmax" and col.max() > col.min():
                w[:, f] = (col - col.min()) / (col.max() - col.min())
            elif how == "standardize" and col.std() > 0:
                w[:, f] = (col - col.mean()) / col.std()
        out.append(w)
    return out


def plain_select(values_list, how, alpha=0.5):
    """(features dropped, demonstrations dropped) by the lab's rule."""
    values_list = plain_normalize(values_list, how)
    n, f = len(values_list), values_list[0].shape[1]
    per_feature = np.zeros(f)
    for k in range(f):
        for i in range(n):
            for j in range(n):
                if i != j:
                    per_feature[k] += plain_d(values_list[i][:, k], values_list[j][:, k])
    series = [v.sum(axis=1) for v in values_list]
    dist = np.array([[plain_d(series[i], series[j]) if i != j else 0.0 for j in range(n)]
                     for i in range(n)])
    # identical demonstrations (iron's painted share: all 0) share the dissimilarity equally
    demo = dist.sum(axis=0) / dist.sum() if dist.sum() > 0 else np.full(n, 1.0 / n)

    def z(v):
        return (v - v.mean()) / v.std() if v.std() > 0 else np.zeros_like(v)
    return per_feature, demo, z(per_feature) > alpha, z(demo) > alpha


def _cases():
    return [(a, s, n) for a in XGNITIVE_ACTIONS for s in XGNITIVE_SENSORS for n in NORMALIZATIONS]


def _check(action, sensor, how):
    demos = load_xgnitive(action, sensor)
    features, demo, features_out, demos_out = plain_select([d.values for d in demos], how)
    result = select(demos, normalization=how)
    assert result.feature_dissimilarity == pytest.approx(features, rel=1e-9)
    assert result.demo_dissimilarity == pytest.approx(demo, rel=1e-9)
    assert list(~result.feature_kept) == list(features_out)
    assert list(~result.demo_kept) == list(demos_out)


@pytest.mark.parametrize("action, sensor, how", [("iron", "teo/rightArm", "none"),
                                                 ("iron", "jr3", "minmax"),
                                                 ("paint", "teo/rightArm", "standardize"),
                                                 ("iron", "teo/leftArm", "whole")])
def test_the_real_recordings_are_selected_as_the_labs_rule_says(action, sensor, how):
    _check(action, sensor, how)


@pytest.mark.slow
@pytest.mark.parametrize("action, sensor, how", _cases())
def test_every_sensor_and_normalization_as_the_labs_rule_says(action, sensor, how):
    _check(action, sensor, how)


def test_the_angle_in_degrees_is_dropped_raw_and_kept_standardized():
    demos = load_xgnitive("iron", "teo/rightArm")
    assert select(demos).dropped_features == ("angle",)
    assert "angle" in select(demos, normalization="standardize").features


def test_normalizations_and_their_constant_columns():
    t = np.arange(5.0)
    a = FeatureTrajectory(t, np.column_stack([t, np.full(5, 3.0)]), ["up", "flat"])
    b = FeatureTrajectory(t, np.column_stack([2 * t, np.full(5, -1.0)]), ["up", "flat"])
    minmax = normalize([a, b], "minmax")
    assert minmax[1].values[:, 0] == pytest.approx(t / 4) and not minmax[0].values[:, 1].any()
    std = normalize([a, b], "standardize")
    assert std[0].values[:, 0].mean() == pytest.approx(0) and std[0].values[:, 0].std() == pytest.approx(1)
    assert not std[1].values[:, 1].any()
    whole = normalize([a, b], "whole")
    assert whole[1].values[:, 0] == pytest.approx(2 * t / 8) and whole[1].values[:, 1] == pytest.approx(-1 / 3)
    zero = FeatureTrajectory(t, np.zeros((5, 2)), ["up", "flat"])
    assert not normalize([zero, zero], "whole")[0].values.any()     # nothing to divide by
    assert zscores([2.0, 2.0, 2.0]).tolist() == [0.0, 0.0, 0.0]
    with pytest.raises(ValueError, match="normalization must be one of"):
        normalize([a, b], "physical")
    with pytest.raises(ValueError, match="at least 2 demonstrations"):
        select([a])


def _recorded(action, n, seed):
    from cgda_gym.task.demos import record_demos
    return [d.select(["x", "y", "z"]) for d in record_demos(action, n, seed)]


def test_a_move_among_wax_demonstrations_is_dropped():
    demos = _recorded("wax", 4, 0) + _recorded("move", 1, 0)
    result = select(demos)
    assert result.demo_kept.tolist() == [True, True, True, True, False]
    assert len(result.apply(demos)) == 4
    with pytest.raises(ValueError) as info:
        result.apply(demos[:3])
    assert str(info.value) == "the selection is of 5 demonstrations, got 3"


def test_a_random_walk_column_is_dropped_and_the_position_kept():
    rng = np.random.default_rng(0)
    demos = []
    for d in _recorded("wax", 5, 1):
        walk = np.cumsum(rng.normal(0.0, 0.02, len(d)))
        demos.append(FeatureTrajectory(d.times, np.column_stack([d.values, walk]),
                                       [*d.names, "walk"], source=d.source))
    result = select(demos)
    assert result.dropped_features == ("walk",)
    assert result.features == ("x", "y", "z")


def test_the_command_line_selects_writes_json_and_a_plot(tmp_path, capsys):
    files = []
    for d in _recorded("wax", 4, 0) + _recorded("move", 1, 0):
        files.append(str(d.save(tmp_path / f"{d.source}.csv")))
    plot = tmp_path / "z.png"
    assert main(["select", *files, "--json", "--plot", str(plot)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert [d["kept"] for d in out["demonstrations"]] == [True] * 4 + [False]
    assert [f["name"] for f in out["features"]] == ["x", "y", "z"]
    assert set(out["features"][0]) == {"name", "dissimilarity", "z", "kept"}
    assert plot.stat().st_size > 0
    assert main(["select", files[0]]) == 2
    assert "at least 2 demonstrations" in capsys.readouterr().err
    assert main(["select"]) == 2
    assert main(["select", *files, "--dataset", str(tmp_path)]) == 2       # --dataset is --xgnitive's
    assert "--xgnitive" in capsys.readouterr().err
    assert main(["select", *files, "--alpha", "-1"]) == 2
    assert "alpha" in capsys.readouterr().err
    assert main(["spec", *files, "-o", str(tmp_path / "w.toml"), "--alpha", "1"]) == 2
    assert "--features auto" in capsys.readouterr().err
    from cgda_gym.app.cli import NORMALIZATIONS as CLI_NORMALIZATIONS
    assert CLI_NORMALIZATIONS == NORMALIZATIONS


def test_a_spec_with_features_auto_keeps_what_the_selection_keeps(tmp_path, capsys):
    from cgda_gym.task.demos import record_demos
    from cgda_gym.task.spec import ActionSpec

    demos = record_demos("wax", 6, 2)
    files = [str(d.save(tmp_path / f"{d.source}.csv")) for d in demos]
    expected = select([FeatureTrajectory.load(f) for f in files[:-1]])
    assert main(["spec", *files, "-o", str(tmp_path / "autowax.toml"), "--features", "auto"]) == 0
    spec = ActionSpec.load(tmp_path / "autowax.toml")
    assert spec.features == expected.features and expected.dropped_features
    for name in expected.dropped_features:
        assert name in spec.description.split("dropped")[1]
    assert spec.generalization.n_demos == len(expected.demonstrations)
    assert "features by cgda select" in capsys.readouterr().out


def test_normalize_keeps_names_and_sources_and_whole_scales_by_the_largest_value():
    demos = [FeatureTrajectory([0, 1], [[2.0, -2.0], [4.0, 0.0]], ["a", "b"], source="one.csv"),
             FeatureTrajectory([0, 1], [[1.0, -1.0], [8.0, 0.0]], ["a", "b"], source="two.csv")]
    whole = normalize(demos, "whole")
    np.testing.assert_allclose(whole[1].values, [[1 / 8, -1.0], [1.0, 0.0]])   # b's largest is 0: left as it is
    assert [d.source for d in whole] == ["one.csv", "two.csv"] and whole[0].names == ("a", "b")
    assert normalize(demos) == demos
    for how in ("minmax", "standardize"):
        assert [(d.names, d.source) for d in normalize(demos, how)] == [(("a", "b"), "one.csv"),
                                                                      (("a", "b"), "two.csv")]


def test_identical_unnamed_demonstrations_share_the_dissimilarity_and_are_numbered():
    """Every pair at D 0: each demonstration's share is 1 / n, each kept at
    any alpha; sourceless ones are named #1, #2, ...; fewer than two, or a
    negative alpha, are refused by name."""
    same = [FeatureTrajectory([0, 1, 2], [[0.0, 1.0], [1.0, 2.0], [2.0, 0.0]], ["x", "y"]) for _ in range(4)]
    result = select(same, alpha=0.0)
    np.testing.assert_array_equal(result.demo_dissimilarity, [0.25] * 4)
    assert result.sources == ("#1", "#2", "#3", "#4") and result.demo_kept.all() and result.feature_kept.all()
    with pytest.raises(ValueError) as info:
        select(same[:1])
    assert str(info.value) == "select (it compares demonstrations with each other) needs at least 2 demonstrations, got 1"
    with pytest.raises(ValueError) as info:
        select(same, alpha=-1)
    assert str(info.value) == "alpha (a z-score) must be a finite number >= 0, got -1"


def _with_walk(demos, rng, scale=0.02):
    """``demos`` with one more column, a random walk of its own in each."""
    return [FeatureTrajectory(d.times, np.column_stack([d.values, np.cumsum(rng.normal(0.0, scale, len(d)))]),
                              [*d.names, "walk"], source=d.source) for d in demos]


def test_recognition_keeps_the_features_that_every_actions_selection_keeps():
    """select_for_actions is select on each action, and keeps a feature
    only if every action's selection does: the walk, noise to both, goes."""
    from cgda_gym.core.selection import select_for_actions

    rng = np.random.default_rng(3)
    demos = {"wax": _with_walk(_recorded("wax", 4, 0), rng), "move": _with_walk(_recorded("move", 4, 0), rng)}
    found = select_for_actions(demos)
    alone = {a: select(d) for a, d in demos.items()}
    for action, chosen in found.selections.items():
        assert chosen.feature_kept.tolist() == alone[action].feature_kept.tolist()
        assert chosen.demo_kept.tolist() == alone[action].demo_kept.tolist()
    every = [n for n in demos["wax"][0].names if all(n in s.features for s in alone.values())]
    assert list(found.features) == every and "walk" not in every and every
    kept = found.apply(demos)
    for action in demos:
        assert [d.source for d in kept[action]] == [demos[action][i].source
                                                    for i in alone[action].demonstrations]
        assert all(d.names == tuple(every) for d in kept[action])
    assert "walk (z +" in found.describe() and "every action (alpha 0.5" in found.describe()
    with pytest.raises(ValueError, match="the first action's"):
        select_for_actions({"wax": demos["wax"], "move": _recorded("move", 3, 0)})
    t = np.linspace(0.0, 2.0, 21)
    steady = [FeatureTrajectory(t, np.column_stack([t, t * k]), ["a", "b"]) for k in (1, 2, 3)]
    swapped = [FeatureTrajectory(t, d.values[:, ::-1], ["a", "b"]) for d in steady]
    with pytest.raises(ValueError, match="no feature is kept by every action at alpha 0"):
        select_for_actions({"one": steady, "other": swapped})   # a is one's, b the other's
    with pytest.raises(ValueError, match="mapping of action names"):
        select_for_actions([demos["wax"]])


def test_cgda_recognize_with_features_auto_generalizes_what_the_selection_keeps(tmp_path, capsys):
    from cgda_gym.core.selection import select_for_actions

    rng = np.random.default_rng(4)
    demos = {"wax": _with_walk(_recorded("wax", 5, 0), rng), "move": _with_walk(_recorded("move", 5, 0), rng)}
    files = {a: [str(d.save(tmp_path / f"{d.source}.csv")) for d in ds] for a, ds in demos.items()}
    references = [f"--reference={a}={','.join(f[:-1])}" for a, f in files.items()]
    queries = [files["wax"][-1], files["move"][-1]]
    assert main(["recognize", *references, *queries, "--features", "auto", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    expected = select_for_actions({a: [FeatureTrajectory.load(f) for f in fs[:-1]] for a, fs in files.items()})
    assert out["selection"]["features"] == list(expected.features) and "walk" not in expected.features
    assert [q["label"] for q in out["queries"]] == ["wax", "move"]
    assert out["selection"]["actions"]["wax"]["demonstrations"][0]["kept"] == \
        bool(expected.selections["wax"].demo_kept[0])
    assert main(["recognize", *references, *queries, "--features", "auto"]) == 0
    assert "kept by every action" in capsys.readouterr().out
    assert main(["recognize", references[0], "--reference", "move", queries[0], "--features", "auto"]) == 2
    assert "give move as NAME=FILE,FILE" in capsys.readouterr().err
    assert main(["recognize", *references, queries[0], "--normalize", "minmax"]) == 2
    assert "--features auto" in capsys.readouterr().err


def test_cgda_generalize_with_features_auto_or_by_name(tmp_path, capsys):
    from cgda_gym import Generalization

    demos = _with_walk(_recorded("wax", 5, 0), np.random.default_rng(5))
    files = [str(d.save(tmp_path / f"{d.source}.csv")) for d in demos]
    expected = select(demos)
    assert main(["generalize", *files, "-o", str(tmp_path / "g.npz"), "--features", "auto"]) == 0
    assert "dropped walk (z +" in capsys.readouterr().out
    gen = Generalization.load(tmp_path / "g.npz")
    assert gen.names == expected.features and gen.n_demos == len(expected.demonstrations)
    assert main(["generalize", *files, "-o", str(tmp_path / "xy.npz"), "--features", "y,x"]) == 0
    assert Generalization.load(tmp_path / "xy.npz").names == ("y", "x")
    assert main(["generalize", *files, "-o", str(tmp_path / "q.npz"), "--features", "x,q"]) == 2
    assert "'q'" in capsys.readouterr().err


def test_the_actions_selection_says_what_it_kept_and_dropped_whole():
    """describe() against the same lines built here from each Selection, and
    the refusals' messages whole; alpha and the normalization reach every
    action's selection."""
    from cgda_gym.core.selection import select_for_actions

    t = np.linspace(0.0, 3.0, 31)
    def demo(k):   # x, y alike in every repetition; two random walks of their own
        noise = np.random.default_rng(k).normal(0.0, 1.0, (31, 2)).cumsum(axis=0)
        return FeatureTrajectory(t, np.column_stack([0.1 * t, 0.2 + 0 * t, noise]),
                                 ["x", "y", "walk", "drift"], source=f"d{k}")
    demos = {"wax": [demo(k) for k in range(8)], "move": [demo(30 + k) for k in range(8)]}
    found = select_for_actions(demos)
    lines = []
    for action, trajs in demos.items():
        alone = select(trajs)
        drops = [f"{n} (z {z:+.2f})" for n, z, k in zip(alone.names, alone.feature_z, alone.feature_kept) if not k]
        gone = [f"{s} (z {z:+.2f})" for s, z, k in zip(alone.sources, alone.demo_z, alone.demo_kept) if not k]
        assert len(drops) > 1 and len(gone) > 1   # so that both lists are joined
        lines.append(f"{action}: features dropped {', '.join(drops)}; demonstrations dropped {', '.join(gone)}")
    lines.append("kept by every action (alpha 0.5, normalization none, a z-score of the dissimilarity "
                 f"above alpha drops): {', '.join(found.features)}")
    assert len(found.features) > 1 and found.describe() == "\n".join(lines)
    alike = select_for_actions({"still": [demo(1)] * 3})   # every D 0: nothing is dropped
    assert alike.describe().splitlines()[0] == "still: features dropped none; demonstrations dropped none"
    for settings in ({"alpha": 1.2}, {"normalization": "minmax"}):
        again = select_for_actions(demos, **settings)
        for action, trajs in demos.items():
            alone = select(trajs, **settings)
            assert again.selections[action].feature_z.tolist() == alone.feature_z.tolist()
            assert again.selections[action].feature_kept.tolist() == alone.feature_kept.tolist()
    assert select_for_actions(demos, alpha=1.2).selections["wax"].alpha == 1.2
    with pytest.raises(ValueError) as info:
        found.apply({"wax": demos["wax"]})
    assert str(info.value) == "the selection is of the actions ['move', 'wax'], got ['wax']"
    with pytest.raises(ValueError) as info:
        found.apply({"wax": demos["wax"][:3], "move": demos["move"]})
    assert str(info.value) == "the selection of 'wax' is of 8 demonstrations, got 3"
    with pytest.raises(ValueError) as info:
        select_for_actions([demos["wax"]])
    assert str(info.value) == "select_for_actions takes a mapping of action names to their demonstrations"
