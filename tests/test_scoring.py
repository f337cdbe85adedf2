"""Scoring an execution: the paper's D, the path error, and both against the
held-out human repetition."""

import numpy as np
import pytest

import cgda_gym
from cgda_gym import FeatureTrajectory
from cgda_gym.core.paths import feature_scales, path_error
from cgda_gym.task.scoring import resample, score


@pytest.mark.parametrize("name", ["wax", "rotate", "paint"])
def test_the_human_repetition_scores_ratio_one_and_the_reference_zero(name):
    spec = cgda_gym.get_action(name)
    features = list(spec.features)
    tau = np.linspace(0, 1, 61)
    human = FeatureTrajectory(tau * 6.0, resample(spec.human, tau, features), features)
    s = score(human, spec.generalization, human=spec.human, path_features=spec.path_features)
    assert s["ratio_to_human"] == pytest.approx(1.0) and s["path_ratio_to_human"] == pytest.approx(1.0)
    assert s["human_discrepancy"] == pytest.approx(spec.human_discrepancy(tau))
    assert s["path_features"] == list(spec.path_features)
    assert sum(s["discrepancy_per_feature"].values()) == pytest.approx(s["discrepancy"])
    perfect = FeatureTrajectory(tau * 6.0, spec.generalization.select(features).g(tau), features)
    s = score(perfect, spec.generalization, human=spec.human, path_features=spec.path_features)
    assert s["discrepancy"] < 1e-12 and s["path_error"] < 1e-12 and s["ratio_to_human"] < 1e-12


def test_path_error_is_in_units_of_the_references_spread():
    spec = cgda_gym.get_action("wax")
    tau = np.linspace(0, 1, 61)
    ref = spec.generalization.select(["x", "y", "z"]).g(tau)
    scale = feature_scales(spec.generalization, ["x", "y", "z"])[0]
    shifted = ref + [0.0, 0.0, 2 * scale]  # the whole circle 2 spreads higher
    assert path_error(shifted, ref, scales=feature_scales(spec.generalization, ["x", "y", "z"])) \
        == pytest.approx(2.0)
    executed = FeatureTrajectory(tau * 6.0, shifted, ["x", "y", "z"])
    s = score(executed, spec.generalization, yardstick=0.5)
    assert s["path_error"] == pytest.approx(2.0) and s["ratio_to_human"] == pytest.approx(s["discrepancy"] / 0.5)
    assert s["human_path_error"] is None and s["path_ratio_to_human"] is None


def test_a_run_folder_is_self_contained_and_cgda_score_rescores_it(tmp_path, capsys):
    import json
    from cgda_gym import Generalization
    from cgda_gym.app.cli import main
    from cgda_gym.app.run import execute
    result = execute(action="rotate", agent="random", max_evals=20, out=tmp_path / "run", progress=False,
                     env_kwargs={"n_waypoints": 4})
    run = tmp_path / "run"
    reference = Generalization.load(run / "reference.npz")
    executed = FeatureTrajectory.load(run / "executed.npz")
    human = FeatureTrajectory.load(run / "human.npz")
    assert reference.names == executed.names == human.names == tuple(result["features"])
    assert main(["score", str(run), "--json"]) == 0
    again = json.loads(capsys.readouterr().out)
    assert again["discrepancy"] == pytest.approx(result["best_discrepancy"], rel=1e-12)
    assert again["human_discrepancy"] == pytest.approx(result["reference_discrepancy"], rel=1e-12)
    assert again["path_error"] == pytest.approx(result["path_error"], rel=1e-12)
    assert result["path_features"] == ["angle"] and result["path_ratio_to_human"] > 0
    assert main(["score", str(tmp_path)]) == 2  # not a run folder: a message, not a traceback
    assert "no reference.npz here" in capsys.readouterr().err
