"""Tests written for mutants of cgda_gym.core.online that survived `make
mutation` (docs/development.md, "Mutation testing"): the streaming scores
against plain D after the scorers grow, the open-end band, the frames'
times, the references' sampling, the thresholds against a plain
leave-one-out, and every refusal's message."""

import math

import numpy as np
import pytest

import cgda_gym
from cgda_gym import FeatureTrajectory
from cgda_gym.core.dtw import discrepancy


def _two_actions(rng, count=3, frames=40):
    """Two actions of two features, rising on a or on b over 3.9 s at 10 Hz."""
    tau = np.linspace(0.0, 1.0, frames)
    make = {"rise": np.column_stack([tau, 0 * tau]), "side": np.column_stack([0 * tau, tau])}
    return {a: [FeatureTrajectory(np.arange(frames) / 10.0, shape + rng.normal(0, 0.02, shape.shape), ["a", "b"])
                for _ in range(count)] for a, shape in make.items()}


def test_a_long_stream_scores_every_prefix_as_plain_d_after_the_scorers_grow():
    """alignment='whole', 150 frames (the scorers start at 64 and double,
    re-reading what was seen): after every frame the score is D of the
    prefix against the sampled reference, and the moved D that of the
    displacements from the first frames, both computed afresh."""
    from cgda_gym.core.online import StreamingRecognizer

    rng = np.random.default_rng(4)
    refs = {a: cgda_gym.generalize(d) for a, d in _two_actions(rng).items()}
    recognizer = StreamingRecognizer(refs, rate=10.0, alignment="whole", open_set=False)
    query = np.column_stack([np.linspace(0, 1, 150), 0.1 * np.sin(np.linspace(0, 6, 150))])
    for frame in query:
        recognizer.update(frame)
    for n in (1, 2, 64, 65, 128, 129, 150):
        state = recognizer.history[n - 1]
        for action, y in recognizer._samples.items():
            prefix = query[:n]
            assert state.scores[action] == pytest.approx(discrepancy(prefix, y), rel=1e-10), (n, action)
            np.testing.assert_allclose(state.moved[action],
                                       discrepancy(prefix - prefix[0], y - y[0], per_feature=True)[1], rtol=1e-10)
    assert [len(y) for y in recognizer._samples.values()] == [round(r.duration * 10.0) + 1 for r in refs.values()]


def test_the_references_are_sampled_at_the_rate_with_two_samples_at_least_and_a_limit(monkeypatch):
    import cgda_gym.core.online as online

    rng = np.random.default_rng(5)
    refs = {a: cgda_gym.generalize(d) for a, d in _two_actions(rng).items()}
    slow = online.StreamingRecognizer(refs, rate=0.1, open_set=False)   # 3.9 s at 0.1 Hz: round(0.39) + 1
    assert [len(y) for y in slow._samples.values()] == [2, 2]
    m = round(refs["rise"].duration * 10.0) + 1
    monkeypatch.setattr(online, "MAX_STREAM_REFERENCE_SAMPLES", m)
    online.StreamingRecognizer({"rise": refs["rise"]}, rate=10.0, open_set=False)
    monkeypatch.setattr(online, "MAX_STREAM_REFERENCE_SAMPLES", m - 1)
    with pytest.raises(ValueError) as info:
        online.StreamingRecognizer({"rise": refs["rise"]}, rate=10.0, open_set=False)
    duration = refs["rise"].duration
    assert str(info.value) == (f"a reference of {duration:g} s at 10 frames a second is {m} samples, more than "
                               f"cgda_gym.limits.MAX_STREAM_REFERENCE_SAMPLES ({m - 1}): resample the queries "
                               f"to at most {(m - 1) / duration:.0f} Hz")


def test_label_at_reads_the_label_when_a_fraction_was_seen():
    from cgda_gym.core.online import Streamed

    streamed = Streamed(None, [], [f"l{k}" for k in range(10)], None, "undecided", "whole", {})
    assert streamed.label_at(1e-9) == "l0" and streamed.label_at(0.1) == "l0" and streamed.label_at(0.11) == "l1"
    assert streamed.label_at(0.5) == "l4" and streamed.label_at(0.999) == "l9" and streamed.label_at(1.0) == "whole"
    for bad in (0.0, -0.5, 1.5):
        with pytest.raises(ValueError) as info:
            streamed.label_at(bad)
        assert str(info.value) == f"fraction must be in (0, 1], got {bad!r}"


def test_the_thresholds_are_a_plain_leave_one_out_with_options_per_action():
    """accept times the largest leave-one-out moved D (each demonstration
    against the generalization of the others, with that action's options),
    at least floor standard deviations of every displacement and RESOLUTION
    of the largest magnitude: computed here again."""
    from cgda_gym.core.online import RESOLUTION, acceptance_thresholds, moved_discrepancy

    rng = np.random.default_rng(6)
    demos = _two_actions(rng)
    demos["side"] = [FeatureTrajectory(d.times, d.values + [5.0, 0.0], d.names) for d in demos["side"]]
    n_intervals = {"rise": 3, "side": 5}
    got = acceptance_thresholds(demos, accept=2.5, floor=0.0, n_intervals=n_intervals, anchor_ends=True)
    assert got.names == ("a", "b") and list(got) == ["rise", "side"]
    moves = np.concatenate([d.values - d.values[0] for ds in demos.values() for d in ds])
    level = np.max([np.abs(d.values).max(axis=0) for ds in demos.values() for d in ds], axis=0)
    least = np.maximum(0.0 * moves.std(axis=0), RESOLUTION * level)
    for action, ds in demos.items():
        loo = [moved_discrepancy(d, cgda_gym.generalize(ds[:k] + ds[k + 1:], n_intervals=n_intervals[action],
                                                        anchor_ends=True)) for k, d in enumerate(ds)]
        np.testing.assert_allclose(got[action], np.maximum(2.5 * np.max(loo, axis=0), least), rtol=1e-12)
        assert (2.5 * np.max(loo, axis=0) > least).all()   # the leave-one-out part is what counts here
    floored = acceptance_thresholds(demos, floor=0.3)
    np.testing.assert_allclose(floored["rise"], np.maximum(floored["rise"], 0.3 * moves.std(axis=0)))
    still = {a: [FeatureTrajectory(d.times, 0 * d.values + [1.0, -4.0], d.names) for d in ds]
             for a, ds in demos.items()}
    np.testing.assert_allclose(acceptance_thresholds(still)["rise"], [RESOLUTION * 1.0, RESOLUTION * 4.0])
    for call, message in (
            (lambda: acceptance_thresholds(demos, accept=0), "accept must be a finite number > 0, got 0"),
            (lambda: acceptance_thresholds(demos, floor=-1), "floor must be a finite number >= 0, got -1"),
            (lambda: acceptance_thresholds({}), "acceptance_thresholds needs a mapping of each action to its "
                                                "demonstrations"),
            (lambda: acceptance_thresholds(list(demos.values())), "acceptance_thresholds needs a mapping of each "
                                                                  "action to its demonstrations"),
            (lambda: acceptance_thresholds({"rise": demos["rise"][:1]}),
             "the acceptance thresholds of 'rise' (leave-one-out) needs at least 2 demonstrations, got 1"),
            (lambda: acceptance_thresholds({"rise": demos["rise"], "other": [d.select(["b", "a"]) for d in
                                                                             demos["side"]]}),
             "the demonstrations of 'other' have features ['b', 'a'], the first action's ['a', 'b']"),
            (lambda: acceptance_thresholds(demos, n_intervals={"rise": 3}),
             "n_intervals is given per action, but not for 'side'")):
        with pytest.raises(ValueError) as info:
            call()
        assert str(info.value) == message


@pytest.mark.parametrize("speed", [1.5, None])
@pytest.mark.parametrize("ahead", [False, True])
def test_the_open_end_score_is_the_best_prefix_within_the_speed_band(speed, ahead):
    """alignment='open-end': after n frames, each action's score is the
    smallest D of the prefix against the reference's first j + 1 samples,
    j within the band [ceil(n / speed), floor(n * speed)] - 1 (every j
    without one, the last when slower still), the moved D that of the
    displacements at that j, the progress (j + 1) / m; the state's time runs
    from the first frame's (at 5 s here)."""
    from cgda_gym.core.online import StreamingRecognizer

    rng = np.random.default_rng(7)
    refs = {a: cgda_gym.generalize(d) for a, d in _two_actions(rng).items()}
    recognizer = StreamingRecognizer(refs, rate=10.0, open_set=False, speed=speed)
    rise = np.linspace(0, 1, 70) ** (0.3 if ahead else 2)     # far ahead of the reference, or behind it
    query = np.column_stack([rise, 0.05 * np.cos(np.linspace(0, 3, 70))])
    for k, frame in enumerate(query):
        recognizer.update(frame, 5.0 + k / 10.0)
    for n in (1, 2, 3, 17, 40, 70):
        state = recognizer.history[n - 1]
        assert state.frames == n and state.time == pytest.approx((n - 1) / 10.0)
        prefix = query[:n]
        for action, y in recognizer._samples.items():
            m = len(y)
            if speed is None:
                lo, hi = 0, m - 1
            else:
                lo = min(m, math.ceil(n / speed)) - 1
                hi = max(lo, min(m, math.floor(n * speed)) - 1)
            ends = {j: discrepancy(prefix, y[:j + 1]) for j in range(lo, hi + 1)}
            j = min(ends, key=ends.get)
            assert state.scores[action] == pytest.approx(ends[j], rel=1e-10), (n, action)
            assert state.progress[action] == (j + 1) / m
            np.testing.assert_allclose(state.moved[action], discrepancy(prefix - prefix[0], y[:j + 1] - y[0],
                                                                        per_feature=True)[1], rtol=1e-10)


def test_frames_without_times_come_at_the_rate_and_bad_times_are_named():
    """No time: 0 s, then one frame (1 / rate) after the last. A time that is
    a bool, not a number, not after the last, or spaced unlike the rate (the
    average spacing within [0.5, 2] frames, ends included) is refused."""
    from cgda_gym.core.online import StreamingRecognizer

    rng = np.random.default_rng(8)
    refs = {a: cgda_gym.generalize(d) for a, d in _two_actions(rng).items()}
    recognizer = StreamingRecognizer(refs, rate=4.0, open_set=False, alignment="whole")
    for frame in ([0.0, 0.0], [0.1, 0.0], [0.2, 0.0]):
        state = recognizer.update(frame)
    assert recognizer._times == [0.0, 0.25, 0.5] and state.time == 0.5
    assert all(p == 1.0 for p in state.progress.values())
    for spacing in (0.125, 0.5):                      # half and twice the frames' period
        recognizer.reset()
        for k in range(4):
            recognizer.update([0.0, 0.0], 2.0 + k * spacing)
    rate = ("the recognizer was made for 4 a second (0.25 s apart): its rate must be the frames' own (are "
            "some times missing or repeated?)")
    for before, bad, message in (
            ([], True, "frame 0's time must be a finite number of seconds, got True"),
            ([], "1", "frame 0's time must be a finite number of seconds, got '1'"),
            ([], math.nan, "frame 0's time must be a finite number of seconds, got nan"),
            ([1.0], 1.0, "frame 1 at 1.0 s does not follow the last one's 1.0 s"),
            ([0.0, 0.3], 1.01, "frames come every 0.505 s on average, " + rate),
            ([0.0, 0.1], 0.2, "frames come every 0.1 s on average, " + rate)):
        recognizer.reset()
        for time in before:
            recognizer.update([0.0, 0.0], time)
        with pytest.raises(ValueError) as info:
            recognizer.update([0.0, 0.0], bad)
        assert str(info.value) == message
    with pytest.raises(ValueError) as info:
        recognizer.update([0.0, 0.0, 0.0])
    assert str(info.value) == "a frame has 2 features (a, b), got 3 values"
    recognizer.reset()
    assert recognizer.update([[0.5, 0.25]]).frames == 1   # a frame of any shape holding the two values


def test_a_recognizer_and_its_thresholds_are_checked_with_clear_messages():
    from cgda_gym.core.online import (StreamingRecognizer, Thresholds, moved_discrepancy, recognize_open,
                                      stream)

    rng = np.random.default_rng(9)
    demos = _two_actions(rng)
    refs = {a: cgda_gym.generalize(d) for a, d in demos.items()}
    ok = {"rise": [1.0, 1.0], "side": [1.0, 1.0]}
    swapped = {"rise": refs["rise"], "side": refs["side"].select(["b", "a"])}
    speed = "speed (a query at most that many times faster or slower than the reference)"
    thresholds = "the thresholds of 'rise' must be 2 finite numbers >= 0, one per feature (a, b), got"
    for kwargs, error, message in (
            (dict(references={}), ValueError, "a StreamingRecognizer needs at least one reference"),
            (dict(rate=0), ValueError, "rate (frames per second) must be a finite number > 0, got 0"),
            (dict(gap=-1), ValueError, "gap must be a finite number >= 0, got -1"),
            (dict(hold=-1), ValueError, "hold (seconds) must be a finite number >= 0, got -1"),
            (dict(alignment="end"), ValueError, "alignment must be one of 'open-end', 'whole', got 'end'"),
            (dict(open_set="no"), ValueError,
             "open_set must be True or False (true or false in TOML and JSON), got 'no'"),
            (dict(speed=0.5), ValueError, f"{speed} must be a finite number >= 1, got 0.5"),
            (dict(references={"rise": "up"}), TypeError, "the reference of 'rise' is a str, not a Generalization"),
            (dict(references=swapped), ValueError,
             "the references' features differ: 'side' has ('b', 'a'), the first ('a', 'b')"),
            (dict(thresholds=None), ValueError,
             "an open-set StreamingRecognizer needs each action's acceptance thresholds "
             "(acceptance_thresholds(demonstrations)), or open_set=False"),
            (dict(thresholds=[1.0, 1.0]), TypeError, "thresholds must map each action to its thresholds, got a list"),
            (dict(thresholds=Thresholds(ok, ["b", "a"])), ValueError,
             "the thresholds are of the features ['b', 'a'], the references' are ['a', 'b']: make them from "
             "demonstrations of the same features"),
            (dict(thresholds={}), ValueError, "no acceptance thresholds for 'rise', 'side'"),
            (dict(thresholds={**ok, "rise": [1.0]}), ValueError, f"{thresholds} [1.0]"),
            (dict(thresholds={**ok, "rise": [1.0, -0.5]}), ValueError, f"{thresholds} [1.0, -0.5]"),
            (dict(thresholds={**ok, "rise": [1.0, math.inf]}), ValueError, f"{thresholds} [1.0, inf]")):
        arguments = {"references": refs, "rate": 10.0, "thresholds": ok, **kwargs}
        with pytest.raises(error) as info:
            StreamingRecognizer(arguments.pop("references"), **arguments)
        assert str(info.value) == message
    zero = StreamingRecognizer(refs, rate=10.0, thresholds={"rise": [[0, 0]], "side": (0.0, 1)})
    np.testing.assert_array_equal(zero.thresholds["rise"], [0.0, 0.0])
    with pytest.raises(ValueError) as info:
        zero.update([0.0, 0.0])
        zero.finish()
    assert str(info.value) == "finish needs a query of 2 or more frames, got 1"
    query = demos["rise"][0]
    exact = {a: moved_discrepancy(query, ref) for a, ref in refs.items()}   # at the threshold: accepted
    assert recognize_open(query, refs, exact)[0] == recognize_open(query, refs, None)[0]
    assert recognize_open(query, refs, {a: v - 1e-9 for a, v in exact.items()})[0] == "none"
    with pytest.raises(ValueError) as info:
        recognize_open(query, {}, None)
    assert str(info.value) == "recognize_open needs at least one reference"
    with pytest.raises(ValueError) as info:
        stream(query.select(["b", "a"]), zero)
    assert str(info.value) == "the query has features ['b', 'a'], the references ['a', 'b']"


def test_displacements_are_from_the_first_sample_of_a_reference_that_moves_at_once():
    """moved_discrepancy and the streaming moved D subtract the reference's
    first sample (anchored ends: its first samples differ)."""
    from cgda_gym.core.online import StreamingRecognizer, moved_discrepancy

    rng = np.random.default_rng(10)
    demos = _two_actions(rng)
    refs = {a: cgda_gym.generalize(d, anchor_ends=True, n_intervals=8) for a, d in demos.items()}
    query = demos["rise"][0]
    y = refs["side"].g(query.tau)
    assert not np.allclose(y[0], y[1])
    np.testing.assert_allclose(moved_discrepancy(query, refs["side"]),
                               discrepancy(query.values - query.values[0], y - y[0], per_feature=True)[1])
    recognizer = StreamingRecognizer(refs, rate=10.0, alignment="whole", open_set=False)
    for frame in query.values[:5]:
        state = recognizer.update(frame)
    samples = recognizer._samples["side"]
    np.testing.assert_allclose(state.moved["side"], discrepancy(query.values[:5] - query.values[0],
                                                                samples - samples[0], per_feature=True)[1])


def test_stream_feeds_the_querys_own_times_and_reports_source_labels_and_decision():
    """Frames 0.15 s apart to a recognizer made for 10 a second (within its
    band): a candidate is the label after hold seconds of the query's own
    times (a plain loop here); a two-frame query finishes."""
    from cgda_gym.core.online import UNDECIDED, StreamingRecognizer, stream

    rng = np.random.default_rng(11)
    demos = _two_actions(rng)
    refs = {a: cgda_gym.generalize(d) for a, d in demos.items()}
    recognizer = StreamingRecognizer(refs, rate=10.0, open_set=False, hold=0.5, gap=0.0)
    take = demos["rise"][1]
    query = FeatureTrajectory(np.arange(20) * 0.15, take.values[:20], take.names, source="take.csv")
    result = stream(query, recognizer)
    assert result.source == "take.csv" and len(result.candidates) == len(result.labels) == 20
    label, start, expected = UNDECIDED, None, []
    for i, candidate in enumerate(result.candidates):   # the hold rule on the query's own times
        if i == 0 or candidate != result.candidates[i - 1]:
            start = query.times[i]
        if query.times[i] - start >= 0.5 - 1e-9:
            label = candidate
        expected.append(label)
    assert result.labels == expected and expected[:4] == [UNDECIDED] * 4
    first = next(i for i, label in enumerate(expected) if label != UNDECIDED)   # gap 0: the first label
    assert result.decision == recognizer.decision[0] == expected[first]
    assert result.decided_at == (first + 1) / 20
    undecided = stream(query, StreamingRecognizer(refs, rate=10.0, open_set=False, hold=100.0))
    assert undecided.decision == UNDECIDED and undecided.decided_at is None
    short = StreamingRecognizer(refs, rate=10.0, open_set=False)
    for frame in take.values[:2]:
        short.update(frame)
    assert short.finish()[0] in refs


def test_the_candidates_lead_is_in_its_thresholds_or_its_score():
    """The lead over the runner-up: in the sum of the candidate's thresholds,
    or (without thresholds) in its score; infinite when the score is 0."""
    from cgda_gym.core.online import StreamingRecognizer

    rng = np.random.default_rng(12)
    refs = {a: cgda_gym.generalize(d) for a, d in _two_actions(rng).items()}
    closed = StreamingRecognizer(refs, rate=10.0, open_set=False)
    assert closed._candidate({"rise": 1.0, "side": 3.0}, {}) == ("rise", 2.0)
    assert closed._candidate({"rise": 0.0, "side": 3.0}, {}) == ("rise", math.inf)
    scaled = StreamingRecognizer(refs, rate=10.0, open_set=False, thresholds={"rise": [1.0, 3.0], "side": [1, 1]})
    assert scaled._candidate({"rise": 1.0, "side": 3.0}, {}) == ("rise", 0.5)
