"""The judge of an episode (cgda_gym.task.judge): the yardstick, every measure
of the score against plain references, and what the score must not be fooled by."""

import json
import re

import numpy as np
import pytest

import cgda_gym
from cgda_gym import FeatureTrajectory, Generalization
from cgda_gym.core.paths import feature_scales
from cgda_gym.task.judge import (EXECUTION_OBJECTIVE, UNIT_FLOOR, Judge, aligned_error, resample, stray,
                                 time_error)

TAU = np.linspace(0.0, 1.0, 61)


def plain_time_error(x, y, scales):
    """Mean over frames of the scaled Euclidean distance, in plain Python."""
    total = 0.0
    for i in range(len(x)):
        total += sum(((a - b) / s) ** 2 for a, b, s in zip(x[i], y[i], scales)) ** 0.5
    return total / len(x)


def plain_aligned(x, y):
    return [sum(abs((x[i][f] - x[0][f]) - (y[i][f] - y[0][f])) for i in range(len(x))) / len(x)
            for f in range(len(x[0]))]


def plain_stray(xyz):
    return max(sum((a - b) ** 2 for a, b in zip(p, xyz[0])) ** 0.5 for p in xyz)


def test_the_measures_match_plain_references():
    rng = np.random.default_rng(0)
    x, y = rng.normal(size=(30, 4)), rng.normal(size=(30, 4))
    scales = np.array([0.5, 1.0, 2.0, 4.0])
    assert time_error(x, y, scales) == pytest.approx(plain_time_error(x, y, scales), rel=1e-12)
    np.testing.assert_allclose(aligned_error(x, y), plain_aligned(x, y), rtol=1e-12)
    assert stray(x, ["x", "y", "z", "angle"]) == pytest.approx(plain_stray(x[:, :3]), rel=1e-12)
    assert stray(x, ["x", "y", "angle", "hue"]) is None


@pytest.mark.parametrize("name", ["move", "rotate", "wax", "paint"])
def test_the_human_repetition_is_the_yardstick_and_the_reference_scores_zero(name):
    spec = cgda_gym.get_action(name)
    judge = spec.judge(TAU, objective=EXECUTION_OBJECTIVE)
    human = judge.score(judge.human_samples)
    for measure in ("D", "time error", "path error"):
        assert human.ratios[measure] == pytest.approx(1.0), measure
    # per feature and for the stray, the human's own over its (floored) unit: at most 1
    assert all(human.ratios[f"D[{f}]"] <= 1.0 + 1e-12 for f in spec.features)
    if name == "rotate":
        assert human.ratios["stray"] == pytest.approx(human.stray / max(human.stray, 0.005))
    assert human.at_human_level and human.yardstick.source == "held-out repetition"
    assert human.discrepancy == pytest.approx(sum(human.per_feature.values()))
    perfect = judge.score(judge.reference_samples)
    assert perfect.discrepancy < 1e-12 and perfect.time_error < 1e-12 and perfect.path_error < 1e-12
    assert perfect.at_human_level and "at human level on every measure" in perfect.verdict()
    # the human's objective: in the human's own units, about 1 per term (the floors lower it)
    assert 0 < judge.human_objective() <= 4.0
    assert json.loads(json.dumps(human.to_dict()))["at_human_level"] is True


def test_rotate_is_judged_on_its_centroid_too():
    spec = cgda_gym.get_action("rotate")
    assert spec.in_place and spec.path_features == ("x", "y", "z", "angle")
    judge = spec.judge(TAU)
    carried = judge.reference_samples.copy()
    carried[:, 1] += 0.2 * np.sin(np.pi * TAU)  # the same turn, the block carried 20 cm aside
    score = judge.score(carried)
    assert score.stray == pytest.approx(0.2, abs=0.005)  # the reference itself drifts a few mm
    assert {"stray", "D[y]", "time error"} <= set(score.above_human)
    assert "not at human level" in score.verdict() and "stray" in score.verdict()


def test_running_ahead_and_waiting_scores_worse_than_keeping_time():
    """Two executions along WAX's reference path: one keeps the reference's
    time (a little late), the other goes round the loop by 60 % of the time
    and then holds still. DTW forgives the second; the time error and the
    execution objective do not."""
    judge = cgda_gym.get_action("wax").judge(TAU, objective=EXECUTION_OBJECTIVE)
    reference = judge.reference
    on_time = reference.g(np.clip(TAU - 0.02, 0, 1))
    ahead = reference.g(np.clip(TAU / 0.6, 0, 1))
    kept, ran = judge.score(on_time), judge.score(ahead)
    assert ran.time_error > 3 * kept.time_error
    assert ran.ratios["time error"] > 1.0 >= kept.ratios["time error"]
    assert ran.ratios["path error"] < 1.0  # the same path: the Fréchet distance does not see it
    value = {}
    for name, values in (("on time", on_time), ("ahead", ahead)):
        from cgda_gym.core.dtw import discrepancy
        d, per_feature = discrepancy(values, judge.reference_samples, per_feature=True)
        value[name] = judge.objective_value(values, d, per_feature)
    assert value["ahead"] > 2 * value["on time"]


def test_a_genome_that_turns_rotates_block_in_place_beats_the_carrying_optima():
    """The wrist's yaw ramped, shoulder and elbow at home (the block turned
    where it is), against the best genome CMA-ES found for cgda-gym 0.4's
    execution objective (paper+dependent, seed 0, 3,000 evaluations), which
    carries the block about while it turns: under the execution objective
    the one in place is better, and the score says the carried one strays."""
    from cgda_gym.task.env import CGDAEnv
    from cgda_gym.task.evaluation import GenomeSpace, rollout

    env = CGDAEnv(action="rotate", objective=EXECUTION_OBJECTIVE)
    home = GenomeSpace(env).home.reshape(env.n_waypoints, -1)
    yaw = list(env.joints).index("wrist_yaw")
    in_place = home.copy()
    in_place[:, yaw] = home[0, yaw] + (CARRYING_YAW_END - home[0, yaw]) * np.linspace(0.1, 1, env.n_waypoints)
    results = {}
    for name, genome in (("in place", in_place.reshape(-1)), ("carried", np.array(CARRYING_OPTIMUM))):
        value, info = rollout(env, genome)
        results[name] = (value, env.judge.score(info["trajectory"]))
    (placed, placed_score), (carried, carried_score) = results["in place"], results["carried"]
    assert placed < carried
    assert carried_score.stray > 0.15 and placed_score.stray < carried_score.stray / 4
    assert "stray" in carried_score.above_human
    env.close()


#: The best genome of `cgda execute --action rotate --agent cmaes --seed 0 --max-evals 3000
#: --env objective=paper+dependent` on cgda-gym 0.4 (its references, clamped ends): an
#: input, not a result; its block strays about 20 cm while it turns.
CARRYING_OPTIMUM = [
    -0.42574979555712528, 0.36338484279960198, 0.044867655509212012,
    -0.61750337578100134, 0.498619355179035, 0.23231619344125046,
    -0.79092735553898652, 0.69442467674748742, 0.46265313062103169,
    -0.10207527123752619, 0.66850464283183786, 0.24569324652476252,
    -0.76250669251746261, 0.57497041640644286, 0.74105207178164745,
    -0.41898232362361054, -0.57147182000928931, 0.43379866594143607,
    -0.68624374787999609, 0.15985738279377126, 0.73059069384624908,
    -0.49574519085670765, 0.60544783119938872, 0.88871642708405829,
    0.26305293753250025, 0.90101917086541417, 0.54899641570886581,
    -0.57358456416837256, 0.6664907287784857, 0.97833236542903834,
]
CARRYING_YAW_END = 0.9


@pytest.mark.parametrize("objective", ["paper", "dependent", "paper+dependent", "human-units", "human-level"])
def test_every_objective_against_a_plain_reference(objective):
    """Each objective of the first k frames against the reference's first k
    samples, computed here with plain loops: the per-feature and dependent
    DTW (local cost |x - y|, / (N + M)), the aligned displacement error, the
    human units (the human's per-feature D and aligned error, floored)."""
    from cgda_gym.core.dtw import discrepancy
    from cgda_gym.core.feature_space import FEATURE_FLOORS
    from cgda_gym.task.judge import UNIT_FLOOR
    from reference_dtw import discrepancy as plain_discrepancy

    rng = np.random.default_rng(4)
    tau = np.linspace(0, 1, 13)
    names = ["x", "hue"]
    demos = [FeatureTrajectory(tau * 3, np.column_stack([0.1 * tau + 0.01 * rng.normal(size=13),
                                                          30 * tau + rng.normal(size=13)]), names)
             for _ in range(3)]
    reference = cgda_gym.generalize(demos, n_intervals=4)
    human = FeatureTrajectory(tau * 3, np.column_stack([0.1 * tau + 0.02, 30 * tau + 2 * np.sin(6 * tau)]), names)
    judge = Judge(reference, names, tau, human=human, objective=objective)
    ref, rep = reference.g(tau), judge.human_samples

    def plain_dependent(x, y, scales):
        acc = np.full((len(x) + 1, len(y) + 1), np.inf)
        acc[0, 0] = 0.0
        for i in range(len(x)):
            for j in range(len(y)):
                acc[i + 1, j + 1] = (np.abs(x[i] - y[j]) / scales).sum() + \
                    min(acc[i, j], acc[i, j + 1], acc[i + 1, j])
        return acc[-1, -1] / (len(x) + len(y))

    def per_feature(x, y):
        return np.array([plain_discrepancy(x[:, [f]], y[:, [f]]) for f in range(x.shape[1])])

    floors = UNIT_FLOOR * np.array([FEATURE_FLOORS[f] for f in names])
    units = np.maximum(per_feature(rep, ref), floors)
    aligned_units = np.maximum(plain_aligned(rep, ref), 2 * floors)
    np.testing.assert_allclose(judge.units, units, rtol=1e-9)
    np.testing.assert_allclose(judge.aligned_units, aligned_units, rtol=1e-9)
    observed = ref + rng.normal(scale=[0.01, 3.0], size=ref.shape)
    for frames in (2, 7, 13):
        x, y = observed[:frames], ref[:frames]
        d, d_f = discrepancy(x, y, per_feature=True)
        expected = {"paper": d_f.sum(), "dependent": plain_dependent(x, y, np.ones(2)),
                    "paper+dependent": d_f.sum() + plain_dependent(x, y, np.ones(2)),
                    "human-units": (per_feature(x, y) / units).sum() + plain_dependent(x, y, units),
                    "human-level": np.mean(per_feature(x, y) / units)
                    + np.mean(np.array(plain_aligned(x, y)) / aligned_units)
                    + plain_dependent(x, y, units) / 2}[objective]
        assert judge.objective_value(x, d, d_f) == pytest.approx(expected, rel=1e-9)
    with pytest.raises(ValueError, match="objective must be one of"):
        Judge(reference, names, tau, objective="frechet")


def test_the_human_level_objective_counts_the_centroids_peak_gap_in_human_units():
    """When x, y and z are observed, the human-level objective's mean of
    aligned errors has one more term: the largest distance over frames
    between the centroid's displacement from its first frame and the
    reference's (computed here with a plain loop), in units of the human's,
    floored at half the centroid's sensor floor; without the centroid there
    is no such term, and no other objective changes."""
    from cgda_gym.core.dtw import discrepancy
    from cgda_gym.core.feature_space import FEATURE_FLOORS
    from cgda_gym.core.paths import dependent_discrepancy
    from cgda_gym.task.judge import UNIT_FLOOR, peak_gap

    rng = np.random.default_rng(5)
    tau = np.linspace(0, 1, 11)
    names = ["x", "y", "z", "angle"]
    start = np.array([0.4, -0.2, 1.0, 0.0])
    lift = np.column_stack([0 * tau, 0 * tau, 0.15 * tau, 90 * tau])
    demos = [FeatureTrajectory(tau * 4, start + lift + np.column_stack([rng.normal(0, 0.002, (11, 3)), 0 * tau]),
                               names) for _ in range(3)]
    reference = cgda_gym.generalize(demos, n_intervals=4)
    human = FeatureTrajectory(tau * 4, start + lift + np.column_stack([0.03 * np.sin(np.pi * tau), 0 * tau,
                                                                       0 * tau, 0 * tau]), names)
    # the same lift, with a brief 8 cm swing sideways
    observed = reference.g(tau) + np.column_stack([0 * tau, 0.08 * np.sin(np.pi * tau) ** 8, 0 * tau, 0 * tau])

    def plain_peak(x, r):
        return max(sum(((x[t][i] - x[0][i]) - (r[t][i] - r[0][i])) ** 2 for i in range(3)) ** 0.5
                   for t in range(len(x)))

    judge = Judge(reference, names, tau, human=human, objective="human-level")
    ref = judge.reference_samples
    unit = max(plain_peak(judge.human_samples, ref), UNIT_FLOOR * FEATURE_FLOORS["x"])
    assert judge.peak_unit == pytest.approx(unit, rel=1e-9) and 0.02 < unit < 0.05   # the human's 3 cm, and noise
    assert peak_gap(observed, ref, names) == pytest.approx(plain_peak(observed, ref), rel=1e-9)
    d, d_f = discrepancy(observed, ref, per_feature=True)
    aligned = np.array(plain_aligned(observed, ref)) / judge.aligned_units
    expected = (np.mean(d_f / judge.units) + (aligned.sum() + plain_peak(observed, ref) / unit) / 5
                + dependent_discrepancy(observed, ref, scales=judge.units) / 4)
    assert judge.objective_value(observed, d, d_f) == pytest.approx(expected, rel=1e-9)
    assert Judge(reference, ["angle"], tau, human=human, objective="human-level").peak_unit is None
    # a brief excursion: a few frames, so the means barely see it; the peak term does
    assert plain_peak(observed, ref) / unit > 2 > 2 * np.mean(aligned)
    for objective in ("human-units", "paper", "paper+dependent"):   # no peak term there
        assert Judge(reference, names, tau, human=human, objective=objective).objective_value(
            observed, d, d_f) == Judge(reference, names, tau, human=human, objective=objective,
                                       in_place=True).objective_value(observed, d, d_f)


def test_the_excess_objective_adds_each_measure_above_the_humans_its_excess():
    """human-level+excess is human-level plus, for every ratio of the score
    above 1, that ratio minus 1 (the ratios recomputed here from the
    score's measures and the yardstick's): the human repetition pays
    nothing more; an execution above the human's on one measure pays its
    excess on that measure, however far below the human's the others are."""
    from cgda_gym.core.dtw import discrepancy

    rng = np.random.default_rng(11)
    tau = np.linspace(0, 1, 31)
    names = ["x", "y", "z", "angle"]
    start = np.array([0.4, -0.2, 1.0, 0.0])
    turn = np.column_stack([0 * tau, 0 * tau, 0 * tau, 90 * tau])
    demos = [FeatureTrajectory(tau * 4, start + turn + rng.normal(0, [0.002, 0.002, 0.002, 1.0], (31, 4)),
                               names) for _ in range(4)]
    reference = cgda_gym.generalize(demos, n_intervals=4, anchor_ends=True)
    human = FeatureTrajectory(tau * 4, start + turn + rng.normal(0, [0.003, 0.003, 0.003, 2.0], (31, 4)),
                              names)
    excess = Judge(reference, names, tau, human=human, objective="human-level+excess", in_place=True)
    level = Judge(reference, names, tau, human=human, objective="human-level", in_place=True)
    carried = excess.reference_samples + np.column_stack([0.02 * np.sin(np.pi * tau), 0 * tau, 0 * tau,
                                                          0 * tau])   # turned on time, carried 2 cm aside
    for observed in (excess.human_samples, carried):
        d, d_f = discrepancy(observed, excess.reference_samples, per_feature=True)
        score = excess.score(observed)
        y = score.yardstick
        ratios = [score.discrepancy / y.discrepancy, *(np.array(list(score.per_feature.values())) / excess.units),
                  score.time_error / y.time_error, score.path_error / y.path_error,
                  score.stray / excess.stray_unit]
        # per feature, the mean and the largest gap of displacements, in the human's (floored) unit
        ratios += _displacement_ratios(observed, excess.reference_samples, excess.human_samples, names, np.mean)
        ratios += _displacement_ratios(observed, excess.reference_samples, excess.human_samples, names, np.max)
        np.testing.assert_allclose(ratios, list(score.ratios.values()), rtol=1e-12)
        paid = sum(r - 1 for r in ratios if r > 1)
        assert excess.objective_value(observed, d, d_f) == pytest.approx(
            level.objective_value(observed, d, d_f) + paid, rel=1e-12)
    assert excess.human_objective() == pytest.approx(level.human_objective(), rel=1e-12)
    assert "stray" in excess.score(carried).above_human   # 2 cm against the human's few mm


def _displacement_ratios(observed, reference, human, names, over) -> list[float]:
    """Per feature, ``over`` frames (mean: the time error, max: the largest
    gap) of |(x(t) - x(0)) - (r(t) - r(0))|, over the human's, floored at
    the feature's sensor floor: a plain loop."""
    from cgda_gym.core.feature_space import FEATURE_FLOORS

    ratios = []
    for f, name in enumerate(names):
        def gaps(series):
            return [abs((series[t, f] - series[0, f]) - (reference[t, f] - reference[0, f]))
                    for t in range(len(reference))]
        unit = max(over(gaps(human)), 2 * UNIT_FLOOR * FEATURE_FLOORS[name])
        ratios.append(over(gaps(observed)) / unit)
    return ratios


def test_a_late_turn_is_above_the_humans_time_error_on_the_angle():
    """A turn that comes late (the angle held, then turned in the second
    half) is above the human's per-feature time error on the angle, though
    the combined time error, in which a start offset of the person's
    centroid weighs, is below the human's; and a brief excursion of x, which
    every mean forgives, is above the human's largest gap on x."""
    rng = np.random.default_rng(3)
    tau = np.linspace(0, 1, 51)
    names = ["x", "y", "z", "angle"]
    start = np.array([0.4, -0.2, 1.0, 0.0])
    turn = np.column_stack([0 * tau, 0 * tau, 0 * tau, 90 * tau])
    demos = [FeatureTrajectory(tau * 5, start + turn + rng.normal(0, [0.002, 0.002, 0.002, 1.0], (51, 4)),
                               names) for _ in range(4)]
    reference = cgda_gym.generalize(demos, n_intervals=5, anchor_ends=True)
    # the person's repetition turns on time, but starts 1.5 cm aside (the combined time error sees that)
    human = FeatureTrajectory(tau * 5, start + [0.015, 0.0, 0.0, 0.0] + turn
                              + rng.normal(0, [0.002, 0.002, 0.002, 2.0], (51, 4)), names)
    judge = Judge(reference, names, tau, human=human, objective="human-level+excess", in_place=True)
    late = judge.reference_samples.copy()
    late[:, 3] = 90 * np.clip((tau - 0.5) / 0.5, 0, 1)   # unturned until half way, then turned twice as fast
    score = judge.score(late)
    assert score.ratios["time error"] < 1.0             # what 0.9's score said of a late turn
    assert score.ratios["time error[angle]"] > 2.0
    assert "time error[angle]" in score.above_human and not score.at_human_level
    assert score.worst_of("time error")[0] == "angle"
    on_time = judge.score(judge.reference_samples)
    assert all(on_time.ratios[f"time error[{f}]"] <= 1.0 for f in names)
    excursion = judge.reference_samples.copy()
    excursion[-3:, 0] += 0.04                           # x leaves by 4 cm in the last frames
    brief = judge.score(excursion)
    assert brief.ratios["gap[x]"] > 2.0 and brief.ratios["time error[x]"] < 1.0


def test_the_goal_only_objective_sees_the_first_and_last_frames_alone():
    """goal-only: the mean over features of |x(0) - r(0)| + |x(now) - r(end)|
    in the human's units (a plain loop here); what happens in between does
    not count, and on a prefix the frame so far is held to the final state."""
    from cgda_gym.core.dtw import discrepancy

    tau = np.linspace(0, 1, 21)
    names = ["x", "y"]
    demos = [FeatureTrajectory(tau * 4, np.column_stack([0.3 * tau + 0.01 * k, 0.1 * np.sin(np.pi * tau)]),
                               names) for k in range(3)]
    reference = cgda_gym.generalize(demos, n_intervals=4, anchor_ends=True)
    judge = Judge(reference, names, tau, human=demos[1], objective="goal-only")
    ref = judge.reference_samples
    rng = np.random.default_rng(2)
    observed = ref + rng.normal(0, 0.02, ref.shape)
    wandering = observed.copy()
    wandering[1:-1] += 0.5                                  # far off between the ends
    for frames in (3, 21):
        x = observed[:frames]
        plain = np.mean([(abs(x[0][f] - ref[0][f]) + abs(x[-1][f] - ref[-1][f])) / judge.units[f]
                         for f in range(2)])
        d, d_f = discrepancy(x, ref[:frames], per_feature=True)
        assert judge.objective_value(x, d, d_f) == pytest.approx(plain, rel=1e-12)
    d, d_f = discrepancy(wandering, ref, per_feature=True)
    assert judge.objective_value(wandering, d, d_f) == pytest.approx(
        judge.objective_value(observed, *discrepancy(observed, ref, per_feature=True)), rel=1e-12)


def test_a_spec_without_a_held_out_repetition_is_judged_by_its_demonstrations_spread():
    demos = [FeatureTrajectory(TAU * 6.0, np.column_stack([TAU * (1 + 0.05 * k), 0.01 * k + 0 * TAU]),
                               ["x", "y"]) for k in range(4)]
    gen = cgda_gym.generalize(demos)
    judge = Judge(gen, ["x", "y"], TAU)
    assert judge.yardstick.source == "demonstrations' spread"
    score = judge.score(gen.g(TAU) + [0.0, 0.05])
    assert score.ratios["D"] == pytest.approx(score.discrepancy / gen.yardstick())
    assert "time error" not in score.ratios  # the spread gives the D measures only
    bare = Generalization(gen.points, gen.times, gen.duration, gen.names)
    assert Judge(bare, ["x", "y"], TAU).score(gen.g(TAU)).at_human_level is None
    with pytest.raises(ValueError, match="needs a yardstick"):
        Judge(bare, ["x", "y"], TAU, objective="human-level")


def test_each_objective_is_one_record_the_judge_and_the_env_read():
    """The registry names every objective once, with its own label, and what
    a record says it needs is what the judge and CGDA-v0 enforce."""
    import gymnasium as gym

    from cgda_gym.task.objectives import OBJECTIVES, REGISTRY

    assert OBJECTIVES == tuple(REGISTRY) and len({o.label for o in REGISTRY.values()}) == len(REGISTRY)
    assert REGISTRY["goal-only"].label == "goal-only objective"     # was "D + dependent D"
    demos = [FeatureTrajectory(TAU * 6.0, np.column_stack([TAU * (1 + 0.05 * k), 0.01 * k + 0 * TAU]),
                               ["x", "y"]) for k in range(4)]
    gen = cgda_gym.generalize(demos)
    bare = Generalization(gen.points, gen.times, gen.duration, gen.names)
    for name, objective in REGISTRY.items():
        assert objective.doc and objective.label
        if objective.needs_yardstick:
            with pytest.raises(ValueError, match=re.escape(f"the objective '{name}' needs a yardstick")):
                Judge(bare, ["x", "y"], TAU, objective=name)
        else:
            assert Judge(bare, ["x", "y"], TAU, objective=name).objective == name
    with pytest.raises(ValueError, match=r"objective must be one of \('paper'"):
        gym.make("CGDA-v0", objective="papers")
    # the bench's convergence plot names what its runs optimized from the same records
    from cgda_gym.app.report_plots import _objective_label

    assert _objective_label([{"objective": "goal-only"}] * 2) == "goal-only objective"
    assert _objective_label([{}]) == "D" and _objective_label([{"objective": "paper"}, {"objective": "dependent"}]) \
        == "objective"


def test_path_and_time_errors_are_in_units_of_the_references_spread():
    spec = cgda_gym.get_action("wax")
    judge = spec.judge(TAU)
    scale = feature_scales(spec.generalization, ["x", "y", "z"])[0]
    shifted = judge.reference_samples + [0.0, 0.0, 2 * scale]  # the whole circle 2 spreads higher
    score = judge.score(shifted)
    assert score.path_error == pytest.approx(2.0) and score.time_error == pytest.approx(2.0)


def test_a_run_folder_is_self_contained_and_cgda_score_rescores_it(tmp_path, capsys):
    from cgda_gym.app.cli import main
    from cgda_gym.app.run import execute

    result = execute(action="rotate", agent="random", max_evals=20, out=tmp_path / "run", progress=False,
                     env_kwargs={"n_waypoints": 4}, init="home")   # from home: far from human level
    run = tmp_path / "run"
    reference = Generalization.load(run / "reference.npz")
    executed = FeatureTrajectory.load(run / "executed.npz")
    human = FeatureTrajectory.load(run / "human.npz")
    assert reference.names == executed.names == human.names == tuple(result["features"])
    assert main(["score", str(run), "--json"]) == 0
    again = json.loads(capsys.readouterr().out)
    stored = result["score"]
    for key in ("discrepancy", "time_error", "path_error", "stray_m"):
        assert again[key] == pytest.approx(stored[key], rel=1e-12), key
    assert again["ratios"] == pytest.approx(stored["ratios"], rel=1e-12)
    assert again["human"]["discrepancy"] == pytest.approx(result["reference_discrepancy"], rel=1e-12)
    assert stored["path_features"] == ["x", "y", "z", "angle"] and not stored["at_human_level"]
    assert main(["score", str(run)]) == 0
    out = capsys.readouterr().out
    assert "not at human level" in out and "strays" in out
    assert main(["score", str(tmp_path)]) == 2  # not a run folder: a message, not a traceback
    assert "no reference.npz here" in capsys.readouterr().err


@pytest.mark.parametrize("objective", ["paper", "dependent", "paper+dependent", "human-units", "human-level",
                                       "human-level+excess", "goal-only"])
def test_no_episode_inside_the_bounds_reaches_the_objective_bound(objective):
    """The value of a blown-up episode (objective_bound of the features'
    ranges) is above that of any episode inside the bounds, even the worst:
    a reference that jumps across the whole range at once against an
    execution that jumps the other way (displacement gaps of twice the
    range), and a human repetition whose D units are large but its aligned
    units the floor."""
    from cgda_gym.core.dtw import discrepancy
    from cgda_gym.core.feature_space import FEATURE_BOUNDS

    tau = np.linspace(0, 1, 21)
    names = ["x", "y", "z"]
    low = np.array([FEATURE_BOUNDS[f][0] for f in names])
    high = np.array([FEATURE_BOUNDS[f][1] for f in names])
    across = np.where(tau[:, None] > 0, high - 0.5, low)      # low, then at once near high
    demos = [FeatureTrajectory(tau * 4, across, names) for _ in range(3)]
    reference = cgda_gym.generalize(demos, n_intervals=20, anchor_ends=True)
    human = FeatureTrajectory(tau * 4, across + 0.5, names)   # a constant offset
    judge = Judge(reference, names, tau, human=human, objective=objective, in_place=True)
    worst = np.where(tau[:, None] > 0, low, high)              # high, then at once low
    d, d_f = discrepancy(worst, judge.reference_samples, per_feature=True)
    bound = judge.objective_bound(high - low)
    assert judge.objective_value(worst, d, d_f) < bound
