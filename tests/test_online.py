"""Online and open-set recognition (cgda_gym.core.online): the streaming
scores against whole-trajectory D and a plain loop, the decision rule on
constructed queries, the thresholds against a plain leave-one-out, the
command line and the environment's wrapper."""

import json
import math

import numpy as np
import pytest

from cgda_gym import FeatureTrajectory, discrepancy, generalize, recognize
from cgda_gym.app.cli import ACCEPT_DEFAULT, main
from cgda_gym.core.dtw import IncrementalDiscrepancy
from cgda_gym.core.online import (ACCEPT, FLOOR, NONE, RESOLUTION, UNDECIDED, StreamingRecognizer,
                                  acceptance_thresholds, moved_discrepancy, open_set_label,
                                  recognize_open, stream)

RATE = 20.0


def plain_last_row(x, y):
    """A(N - 1, j) for every j, per feature: the full matrix, Python loops."""
    rows = []
    for d in range(x.shape[1]):
        a = np.full((len(x), len(y)), math.inf)
        for i in range(len(x)):
            for j in range(len(y)):
                best = 0.0 if i == j == 0 else min(a[i - 1, j] if i else math.inf,
                                                   a[i, j - 1] if j else math.inf,
                                                   a[i - 1, j - 1] if i and j else math.inf)
                a[i, j] = abs(x[i, d] - y[j, d]) + best
        rows.append(a[-1])
    return np.array(rows)


def demos_of(shape, rng, count=5, noise=0.02):
    """Repetitions of an action: ``shape(tau)`` (two features) over 3 to 4 s at RATE, noisy."""
    out = []
    for k in range(count):
        n = int(rng.uniform(3.0, 4.0) * RATE)
        tau = np.linspace(0.0, 1.0, n)
        out.append(FeatureTrajectory(np.arange(n) / RATE, shape(tau) + rng.normal(0, noise, (n, 2)),
                                     ["a", "b"], source=f"demo-{k}"))
    return out


RISE = lambda tau: np.column_stack([tau, np.zeros_like(tau)])          # noqa: E731
STILL = lambda tau: np.column_stack([np.zeros_like(tau), np.zeros_like(tau)])  # noqa: E731
SIDE = lambda tau: np.column_stack([np.zeros_like(tau), tau])           # noqa: E731


@pytest.fixture(scope="module")
def taught():
    rng = np.random.default_rng(3)
    demos = {"rise": demos_of(RISE, rng), "still": demos_of(STILL, rng)}
    refs = {a: generalize(d[:-1]) for a, d in demos.items()}
    thresholds = acceptance_thresholds({a: d[:-1] for a, d in demos.items()})
    return demos, refs, thresholds


@pytest.mark.parametrize("band", [(0, None), (3, 9), (0, 0), (11, 40)])
def test_open_end_is_the_smallest_normalized_last_row_entry(band):
    rng = np.random.default_rng(0)
    x, y = rng.normal(size=(9, 3)), rng.normal(size=(14, 3))
    scorer = IncrementalDiscrepancy(y, 9, prefix=False)
    for k in range(len(x)):
        scorer.extend(x[k])
    d, per_feature, j = scorer.open_end(*band)
    row = plain_last_row(x, y)
    lo, hi = band[0], min(band[1] if band[1] is not None else 13, 13)
    lo = min(lo, hi)
    costs = row[:, lo:hi + 1].sum(axis=0) / (len(x) + 1 + np.arange(lo, hi + 1))
    assert j == lo + int(np.argmin(costs))
    assert d == pytest.approx(costs.min(), rel=1e-12)
    assert per_feature == pytest.approx(row[:, j] / (len(x) + 1 + j), rel=1e-12)
    with pytest.raises(ValueError, match="prefix=False"):
        IncrementalDiscrepancy(y, 9).open_end()


def test_streaming_scores_are_the_prefix_d_and_the_end_is_the_papers(taught):
    demos, refs, thresholds = taught
    query = demos["rise"][-1]
    whole = StreamingRecognizer(refs, rate=RATE, thresholds=thresholds, alignment="whole")
    stream(query, whole)
    for k in (0, 5, len(query) - 1):
        for action, ref in refs.items():
            samples = ref.g(np.linspace(0, 1, len(whole._samples[action])))
            assert whole.history[k].scores[action] == pytest.approx(
                discrepancy(query.values[:k + 1], samples), rel=1e-12)
    open_end = StreamingRecognizer(refs, rate=RATE, thresholds=thresholds, speed=None)
    result = stream(query, open_end)
    for action, ref in refs.items():   # open-end is never above the whole reference's
        samples = ref.g(np.linspace(0, 1, len(open_end._samples[action])))
        assert open_end.history[-1].scores[action] <= discrepancy(query.values, samples) + 1e-12
    label, scores = recognize(query, refs)   # at 100 %: the paper's recognition
    assert result.scores == pytest.approx(scores, rel=1e-12)
    assert result.label == label == "rise" == result.label_at(1.0)


def test_a_rising_query_is_rise_and_the_decision_follows_the_rule(taught):
    demos, refs, thresholds = taught
    recognizer = StreamingRecognizer(refs, rate=RATE, thresholds=thresholds, hold=0.25)
    result = stream(demos["rise"][-1], recognizer)
    assert result.labels[0] == UNDECIDED        # nothing is held at the first frame
    assert result.label == "rise" == result.label_at(0.75)
    # the decision: the candidate held for `hold`, ahead of the runner-up by `gap` of its thresholds
    label, frames, seconds = recognizer.decision
    assert 0.0 < result.decided_at == frames / len(demos["rise"][-1]) < 1.0
    held = recognizer.history[frames - round(0.25 * RATE):frames]
    assert all(s.candidate == label for s in held)
    state = held[-1]
    rivals = [v for a, v in state.scores.items()
              if a != label and np.all(state.moved[a] <= thresholds[a])]      # those accepting too
    lead = (min(rivals) - state.scores[label]) / thresholds[label].sum() if rivals else math.inf
    assert lead >= recognizer.gap
    assert seconds == pytest.approx(held[-1].time)
    # a label is what was held last, so it changes only after `hold`
    changes = [k for k in range(1, len(result.labels)) if result.labels[k] != result.labels[k - 1]]
    for k in changes:
        assert all(s.candidate == result.labels[k] for s in recognizer.history[k - 4:k + 1])
    late = StreamingRecognizer(refs, rate=RATE, thresholds=thresholds, hold=1.0)
    assert stream(demos["rise"][-1], late).decided_at > result.decided_at
    alone = StreamingRecognizer(refs, rate=RATE, thresholds=thresholds, gap=1e6)
    stream(demos["rise"][-1], alone)      # decided only once no other action accepts
    if alone.decision is not None:
        at = alone.history[alone.decision[1] - 1]
        assert not np.all(at.moved["still"] <= thresholds["still"])
    closed = StreamingRecognizer(refs, rate=RATE, thresholds=thresholds, gap=1e6, open_set=False)
    assert stream(demos["rise"][-1], closed).decided_at is None        # every action is a rival


def test_a_still_query_is_still_and_the_speed_band_keeps_rise_moving(taught):
    demos, refs, thresholds = taught
    recognizer = StreamingRecognizer(refs, rate=RATE, thresholds=thresholds)
    result = stream(demos["still"][-1], recognizer)
    assert result.label == "still" == result.label_at(0.75)
    # without the speed band, a still prefix matches rise's first samples as well as still
    free = StreamingRecognizer(refs, rate=RATE, thresholds=thresholds, speed=None)
    stream(demos["still"][-1], free)
    n = len(demos["still"][-1])
    assert free.history[-1].progress["rise"] < recognizer.history[-1].progress["rise"]
    assert recognizer.history[-1].progress["rise"] >= (n / 1.5) / len(recognizer._samples["rise"]) - 1e-9
    assert free.history[-1].scores["rise"] < recognizer.history[-1].scores["rise"]


def test_a_query_of_no_taught_action_is_none_online_and_at_the_end(taught):
    demos, refs, thresholds = taught
    rng = np.random.default_rng(9)
    side = demos_of(SIDE, rng, count=1)[0]
    result = stream(side, StreamingRecognizer(refs, rate=RATE, thresholds=thresholds))
    assert result.label == NONE and result.label_at(0.75) == NONE
    closed = StreamingRecognizer(refs, rate=RATE, thresholds=thresholds, open_set=False)
    assert stream(side, closed).label in refs      # closed-set: the nearest action


def test_open_set_label_needs_every_feature_within_its_threshold():
    scores = {"p": 1.0, "q": 2.0}
    features = {"p": np.array([0.9, 0.1]), "q": np.array([1.0, 1.0])}
    assert open_set_label(scores, features, None) == "p"
    assert open_set_label(scores, features, {"p": np.array([1.0, 1.0]), "q": np.array([2.0, 2.0])}) == "p"
    assert open_set_label(scores, features, {"p": np.array([1.0, 0.05]), "q": np.array([2.0, 2.0])}) == "q"
    assert open_set_label(scores, features, {"p": np.array([0.5, 1.0]), "q": np.array([0.5, 2.0])}) == NONE


def test_thresholds_are_the_largest_leave_one_out_displacement_d_per_feature(taught):
    demos, refs, thresholds = taught
    training = {a: d[:-1] for a, d in demos.items()}
    moves = np.concatenate([t.values - t.values[0] for ds in training.values() for t in ds])
    level = np.max([np.abs(t.values).max(axis=0) for ds in training.values() for t in ds], axis=0)
    for action, trajs in training.items():
        plain = np.zeros(2)
        for k in range(len(trajs)):
            others = generalize([t for i, t in enumerate(trajs) if i != k])
            tau = trajs[k].tau
            x = trajs[k].values - trajs[k].values[0]
            y = others.g(tau) - others.g(tau)[0]
            for f in range(2):
                d = plain_last_row(x[:, [f]], y[:, [f]])[0, -1] / (len(tau) + len(y))
                plain[f] = max(plain[f], d)
        expected = np.maximum(ACCEPT * plain, np.maximum(FLOOR * moves.std(axis=0), RESOLUTION * level))
        assert thresholds[action] == pytest.approx(expected, rel=1e-9)
    # a start offset is no displacement
    query = demos["rise"][-1]
    shifted = FeatureTrajectory(query.times, query.values + [0.3, -0.2], query.names)
    assert moved_discrepancy(shifted, refs["rise"]) == pytest.approx(moved_discrepancy(query, refs["rise"]))
    assert discrepancy(shifted, refs["rise"]) > discrepancy(query, refs["rise"]) + 0.1
    with pytest.raises(ValueError, match="at least 2 demonstrations"):
        acceptance_thresholds({"rise": demos["rise"][:1]})
    per_action = acceptance_thresholds(training, interval={"rise": 1.0, "still": 0.5})
    assert per_action["rise"] == pytest.approx(thresholds["rise"])


def test_recognize_open_is_recognize_with_thresholds(taught):
    demos, refs, thresholds = taught
    query = demos["still"][-1]
    label, scores = recognize_open(query, refs, thresholds)
    assert (label, scores) == (recognize(query, refs)[0], pytest.approx(recognize(query, refs)[1]))
    tight = {a: t * 1e-6 for a, t in thresholds.items()}
    assert recognize_open(query, refs, tight)[0] == NONE
    assert recognize_open(query, refs, None)[0] == recognize(query, refs)[0]


@pytest.mark.parametrize("kwargs, match", [
    ({"rate": 0}, "rate"), ({"rate": math.nan}, "rate"), ({"speed": 0.5}, "speed"),
    ({"gap": -1}, "gap"), ({"alignment": "sideways"}, "alignment"),
    ({"thresholds": {"rise": [1.0], "still": [1, 1]}}, "thresholds of 'rise'"),
    ({"thresholds": {"rise": [1.0, -1.0], "still": [1, 1]}}, "thresholds of 'rise'"),
    ({"thresholds": {"rise": [1.0, 1.0]}}, "no acceptance thresholds for 'still'"),
    ({"thresholds": None}, "open-set StreamingRecognizer needs"),
])
def test_bad_options_are_named(taught, kwargs, match):
    _, refs, thresholds = taught
    options = {"rate": RATE, "thresholds": thresholds, **kwargs}
    with pytest.raises(ValueError, match=match):
        StreamingRecognizer(refs, **options)


def test_bad_frames_are_named(taught):
    _, refs, thresholds = taught
    recognizer = StreamingRecognizer(refs, rate=RATE, thresholds=thresholds)
    with pytest.raises(ValueError, match="2 features"):
        recognizer.update([0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="non-finite"):
        recognizer.update([0.0, math.nan])
    recognizer.update([0.0, 0.0], 1.0)
    with pytest.raises(ValueError, match="does not follow"):
        recognizer.update([0.0, 0.0], 1.0)
    with pytest.raises(ValueError, match="2 or more frames"):
        recognizer.finish()


def test_what_a_hostile_pass_found_is_refused_or_right(taught):
    demos, refs, thresholds = taught
    query = demos["rise"][-1]
    recognizer = StreamingRecognizer(refs, rate=np.int64(20), thresholds=thresholds)   # numpy numbers
    for bad in (math.nan, math.inf):
        with pytest.raises(ValueError, match="finite number of seconds"):
            recognizer.update(query.values[0], bad)
    recognizer.reset()
    with pytest.raises(ValueError, match="frames come every"):   # times at 1 Hz, made for 20
        for k in range(3):
            recognizer.update(query.values[k], float(k))
    other = acceptance_thresholds({a: [FeatureTrajectory(d.times, d.values, ["p", "q"]) for d in ds[:-1]]
                                   for a, ds in demos.items()})
    with pytest.raises(ValueError, match="thresholds are of the features"):
        StreamingRecognizer(refs, rate=RATE, thresholds=other)
    mixed = [demos["rise"][0], FeatureTrajectory(demos["rise"][1].times, demos["rise"][1].values, ["a", "c"])]
    with pytest.raises(ValueError, match="has features"):
        acceptance_thresholds({"rise": mixed})
    with pytest.raises(ValueError, match="no acceptance thresholds for 'still'"):
        recognize_open(query, refs, {"rise": thresholds["rise"]})
    with pytest.raises(TypeError, match="map each action"):
        StreamingRecognizer(refs, rate=RATE, thresholds=[thresholds["rise"], thresholds["still"]])
    with pytest.raises(ValueError, match="MAX_STREAM_REFERENCE_SAMPLES"):
        StreamingRecognizer(refs, rate=1e5, thresholds=thresholds)
    # a feature no demonstration moves: a camera's jitter on it is no reason to reject
    rng = np.random.default_rng(1)
    flat = {a: [FeatureTrajectory(d.times, np.column_stack([d.values[:, 0], np.full(len(d), 124.0)]),
                                  ["a", "hue"]) for d in ds] for a, ds in demos.items()}
    flat_refs = {a: generalize(ds[:-1]) for a, ds in flat.items()}
    flat_thresholds = acceptance_thresholds({a: ds[:-1] for a, ds in flat.items()})
    jitter = flat["rise"][-1]
    jitter = FeatureTrajectory(jitter.times, jitter.values + [0.0, 1.0] * rng.normal(0, 0.01, jitter.values.shape),
                               jitter.names)
    assert recognize_open(jitter, flat_refs, flat_thresholds)[0] == "rise"


def test_a_long_query_grows_the_scorers_and_keeps_its_scores(taught):
    """Past the scorers' first size they are rebuilt from the frames seen: the
    streaming score of the whole long prefix is still its D (not finish()'s)."""
    demos, refs, thresholds = taught
    slow = demos["rise"][-1]
    slow = FeatureTrajectory(np.arange(3 * len(slow)) / RATE, np.repeat(slow.values, 3, axis=0), slow.names)
    assert len(slow) > 128                       # grown at least twice (64, then 128)
    recognizer = StreamingRecognizer(refs, rate=RATE, thresholds=thresholds, alignment="whole")
    stream(slow, recognizer)
    for k in (63, 64, 130, len(slow) - 1):
        for action, ref in refs.items():
            samples = ref.g(np.linspace(0, 1, len(recognizer._samples[action])))
            assert recognizer.history[k].scores[action] == pytest.approx(
                discrepancy(slow.values[:k + 1], samples), rel=1e-12)


def test_the_hold_is_measured_in_seconds_by_the_frames_times(taught):
    demos, refs, thresholds = taught
    recognizer = StreamingRecognizer(refs, rate=RATE, thresholds=thresholds, hold=0.5)
    stream(demos["rise"][-1], recognizer)
    history = recognizer.history
    first = next(k for k, s in enumerate(history) if s.label != UNDECIDED)
    start = first
    while start > 0 and history[start - 1].candidate == history[first].candidate:
        start -= 1
    assert history[first].time - history[start].time >= 0.5 - 1e-9      # held half a second
    assert history[first - 1].time - history[start].time < 0.5           # and no longer
    instant = StreamingRecognizer(refs, rate=RATE, thresholds=thresholds, hold=0.0)
    stream(demos["rise"][-1], instant)
    assert instant.history[0].label == instant.history[0].candidate


def test_the_command_line_recognizes_online_and_open_set(tmp_path, taught, capsys):
    demos, _, _ = taught
    files = {}
    rng = np.random.default_rng(5)
    for action, trajs in {**demos, "side": demos_of(SIDE, rng, count=1)}.items():
        files[action] = []
        for k, t in enumerate(trajs):
            path = tmp_path / f"{action}-{k}.csv"
            t.save(path)
            files[action].append(str(path))
    references = [f"--reference={a}={','.join(files[a][:-1])}" for a in demos]
    queries = [files["rise"][-1], files["still"][-1], files["side"][0]]
    assert main(["recognize", *references, *queries, "--online", "--open-set", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    labels = [q["label"] for q in out["queries"]]
    assert labels == ["rise", "still", NONE]
    first = out["queries"][0]
    assert set(first["labels_at"]) == {"0.25", "0.5", "0.75", "1.0"}
    assert first["labels_at"]["1.0"] == "rise" and 0 < first["decided_at"] < 1
    assert set(out["thresholds"]["rise"]) == {"a", "b"}
    assert main(["recognize", *references, *queries, "--open-set"]) == 0
    text = capsys.readouterr().out
    assert "side-0.csv: none" in text and "leave-one-out D over its 4 demonstrations" in text
    assert main(["recognize", *references, queries[0], "--accept", "2"]) == 2    # without --open-set
    assert "--accept" in capsys.readouterr().err
    assert main(["recognize", *references, queries[0], "--open-set", "--features", ""]) == 2
    assert "--features" in capsys.readouterr().err
    twice = f"--reference=rise={files['rise'][0]},{files['rise'][0]}"
    assert main(["recognize", twice, references[1], queries[0], "--open-set"]) == 2
    assert "given more than once" in capsys.readouterr().err
    slow = demos["rise"][-1]
    ms = FeatureTrajectory(slow.times * 1000, slow.values, slow.names).save(tmp_path / "ms.csv")
    assert main(["recognize", *references, str(ms), "--online"]) == 2
    assert "milliseconds" in capsys.readouterr().err
    saved = generalize(demos["rise"][:-1]).save(tmp_path / "rise.npz")   # thresholds need demonstrations
    assert main(["recognize", f"--reference=rise={saved}", references[1], queries[0], "--open-set"]) == 2
    assert "'rise'" in capsys.readouterr().err
    assert main(["recognize", *references, *queries, "--json"]) == 0     # closed-set: nearest
    assert [q["label"] for q in json.loads(capsys.readouterr().out)["queries"]][:2] == ["rise", "still"]
    assert ACCEPT_DEFAULT == ACCEPT


@pytest.mark.slow
def test_the_environment_carries_the_running_recognition():
    import gymnasium as gym

    from cgda_gym.task.evaluation import TrajectoryEvaluator
    from cgda_gym.task.recognition_info import RecognitionInfo

    from cgda_gym.task.demos import record_demos

    demos = {a: [d.select(["x", "y", "z"]) for d in record_demos(a, 4, 0)] for a in ("move", "wax", "rotate")}
    refs = {a: generalize(d) for a, d in demos.items()}
    thresholds = acceptance_thresholds(demos)
    env = RecognitionInfo(gym.make("CGDA-v0", action="move"), refs, thresholds=thresholds)
    _, info = env.reset(seed=0)
    assert info["recognition"]["label"] == UNDECIDED
    genome = TrajectoryEvaluator({"action": "move"}).imitation.genome.reshape(10, -1)
    for waypoint in genome:
        _, _, terminated, _, info = env.step(waypoint)
    assert terminated and info["recognition"]["label"] == "move"
    # the same frames fed at once give the same scores
    offline = StreamingRecognizer(refs, rate=1.0 / env.unwrapped.frame_dt, thresholds=thresholds)
    stream(info["trajectory"], offline)
    assert info["recognition"]["scores"] == pytest.approx(offline.history[-1].scores, rel=1e-12)
    with pytest.raises(ValueError, match="not all observed"):
        RecognitionInfo(gym.make("CGDA-v0", action="paint"), refs, thresholds=thresholds)
