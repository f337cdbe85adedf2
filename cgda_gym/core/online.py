"""Recognition while an action unfolds, and "none of these" (open-set).

The paper recognizes a finished trajectory: the action whose generalization
is nearest by D (:func:`~cgda_gym.core.recognition.recognize`). A
:class:`StreamingRecognizer` is fed one frame at a time, as a camera gives
them, and after each frame scores the prefix seen so far against every
action:

* ``alignment="open-end"`` (the default): the prefix against the
  best-matching prefix of each reference, the smallest ``sum_d A_d(N - 1, j)
  / (N + j + 1)`` over the reference's samples ``j`` (open-end DTW), one end
  for all the features, and ``j`` within a band: the prefix may be at most
  ``speed`` times faster or slower than the reference (1.5; without the
  band, a still prefix matches the first, still samples of any action, as
  well after 5 s as after 0.5);
* ``alignment="whole"``: the prefix against the whole reference (the paper's
  D of an unfinished query, which counts against it all that is to come).

Each reference is sampled at the query's frame rate over its own duration
(the demonstrations' mean), and scored by one
:class:`~cgda_gym.core.dtw.IncrementalDiscrepancy` (O(M) a frame and feature).

**Open set** (:mod:`cgda_gym.core.open_set`). An action accepts a query when every feature's displacement
from the query's first frame is near the reference's from its start: its D
(:func:`moved_discrepancy`) within the action's threshold for the feature
(:func:`acceptance_thresholds`: ``accept`` times the largest leave-one-out
value of the feature over the action's demonstrations, each against the
generalization of the others, and at least ``floor`` standard deviations of
the feature's displacements over every action's demonstrations). On
displacements, because a person's start is 1 to 1.5 cm off the reference's,
as much as a 15 cm LIFT's mean departure from a block held still; per
feature, because a sum hides the one feature that differs; with a floor,
because a feature that barely varies between one action's demonstrations (a
painted block's angle) would otherwise reject a new repetition for a jitter
far below anything that tells actions apart. Beyond every taught action's
acceptance, the label is ``none``. The defaults are measured
(``benchmarks/online_recognition.py``, the docs' online recognition page).

**The rule.** After each frame the candidate is the best-scoring action
among those that accept the prefix (``none`` if none does). A candidate
held for ``hold`` seconds (0.5, by the frames' times) is the label: what the
recognizer says now, to be revised by another held as long. The decision is
the first label that leads the runner-up (among the actions that accept the
prefix too) by ``gap`` (0.2) times the sum of its own thresholds: a
lead measured in the action's own spread means the same for an action of
large and of small D, and is small at the first frames, where actions start
alike (a ratio of two tiny scores would not be). :attr:`StreamingRecognizer.decision`
records it with its frame and time. When the query ends, :meth:`~StreamingRecognizer.finish`
gives the paper's recognition of the whole query, open-set
(:func:`recognize_open`): the label at 100 %.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import UserError
from ..limits import MAX_STREAM_REFERENCE_SAMPLES
from ..validation import check_bool, check_choice, check_float
from .dtw import IncrementalDiscrepancy
from .generalization import Generalization
from .open_set import (ACCEPT, FLOOR, NONE, RESOLUTION, Thresholds, acceptance_thresholds, accepting,
                       checked_thresholds, moved_discrepancy, open_set_label, recognize_open)
from .trajectory import FeatureTrajectory

__all__ = ["StreamingRecognizer", "OnlineState", "Streamed", "stream", "acceptance_thresholds",
           "moved_discrepancy", "open_set_label", "recognize_open", "ALIGNMENTS", "UNDECIDED", "NONE",
           "GAP", "HOLD", "ACCEPT", "FLOOR", "RESOLUTION", "SPEED", "Thresholds"]

#: The label before a candidate has held (:data:`~cgda_gym.core.open_set.NONE`: no action's).
UNDECIDED = "undecided"
ALIGNMENTS = ("open-end", "whole")

#: The decision's lead over the runner-up, in the sum of the candidate's thresholds.
GAP = 0.2
#: Seconds a candidate must hold to be the label.
HOLD = 0.5
#: The open-end match's band: the query is at most this many times faster or slower than the
#: reference (None: any prefix of the reference may match).
SPEED = 1.5
@dataclass(frozen=True)
class OnlineState:
    """The recognition after one frame.

    Attributes:
        frames: frames seen.
        time: the last frame's time, seconds from the first.
        scores: per action, the prefix's score (see ``alignment``).
        moved: per action, the open-end D of the prefix's displacement from
            its first frame, one per feature (what the thresholds bound).
        progress: per action, the fraction of its reference matched (open-end;
            1.0 with ``alignment="whole"``).
        candidate: the best-scoring action that accepts the prefix, or ``none``.
        label: the last candidate held for ``hold`` seconds (``undecided``
            until one is): what the recognizer says now.
    """

    frames: int
    time: float
    scores: dict
    moved: dict
    progress: dict
    candidate: str
    label: str


class StreamingRecognizer:
    """Recognizes a trajectory frame by frame (see the module's docstring).

    Args:
        references: action name -> :class:`Generalization` (the same features,
            in order).
        rate: the query's frames per second (the references are sampled at it).
        thresholds: action name -> acceptance thresholds, one per feature
            (:func:`acceptance_thresholds`); None only with ``open_set=False``.
        gap: the decision's lead over the runner-up, in the sum of the
            candidate's thresholds.
        hold: seconds a candidate must hold to be the label.
        alignment: one of :data:`ALIGNMENTS`.
        open_set: label a query that no action accepts ``none``; without
            it, the best-scoring action is the candidate, and the thresholds
            (if given) only scale the gap, else the candidate's score does.
        speed: the open-end band (:data:`SPEED`; None: no band).

    Attributes:
        decision: ``(label, frames, seconds)`` of the first label that led
            by ``gap`` (later labels may revise it), or None.
        history: the :class:`OnlineState` of every frame.
    """

    def __init__(self, references: Mapping[str, Generalization], *, rate: float,
                 thresholds: Mapping[str, Sequence[float]] | None = None, gap: float = GAP,
                 hold: float = HOLD, alignment: str = "open-end", open_set: bool = True,
                 speed: float | None = SPEED):
        if not references:
            raise UserError("a StreamingRecognizer needs at least one reference")
        self.rate = check_float(rate, "rate (frames per second)", above=0.0)
        self.gap = check_float(gap, "gap", 0.0)
        self.hold = check_float(hold, "hold (seconds)", 0.0)
        self.alignment = check_choice(alignment, "alignment", ALIGNMENTS)
        self.open_set = check_bool(open_set, "open_set")
        self.speed = None if speed is None else check_float(
            speed, "speed (a query at most that many times faster or slower than the reference)", 1.0)
        self.references = dict(references)
        names = None
        for action, ref in self.references.items():
            if not isinstance(ref, Generalization):
                raise TypeError(f"the reference of {action!r} is a {type(ref).__name__}, not a Generalization")
            if names is not None and ref.names != names:
                raise UserError(f"the references' features differ: {action!r} has {ref.names}, "
                                f"the first {names}")
            names = ref.names
        self.names = names
        if thresholds is None:
            if self.open_set:
                raise UserError("an open-set StreamingRecognizer needs each action's acceptance "
                                "thresholds (acceptance_thresholds(demonstrations)), or open_set=False")
            self.thresholds = None
        else:
            self.thresholds = checked_thresholds(thresholds, self.references, names)
        self._samples = {a: self._sampled(ref) for a, ref in self.references.items()}
        self.reset()

    def _sampled(self, reference: Generalization) -> np.ndarray:
        m = max(2, int(round(reference.duration * self.rate)) + 1)
        if m > MAX_STREAM_REFERENCE_SAMPLES:
            raise UserError(f"a reference of {reference.duration:g} s at {self.rate:g} frames a second "
                            f"is {m} samples, more than cgda_gym.limits.MAX_STREAM_REFERENCE_SAMPLES "
                            f"({MAX_STREAM_REFERENCE_SAMPLES}): resample the queries to at most "
                            f"{MAX_STREAM_REFERENCE_SAMPLES / reference.duration:.0f} Hz")
        return reference.g(np.linspace(0.0, 1.0, m))

    def reset(self) -> None:
        """Forget the query (a new one begins)."""
        self._frames = []
        self._times = []
        self.history: list[OnlineState] = []
        self.decision = None
        self._label = UNDECIDED
        self._streak = (None, 0)
        self._scorers = {}

    def _grow(self, n: int) -> None:
        """Scorers long enough for ``n`` frames (they double, keeping what was seen)."""
        size = next(iter(self._scorers.values()))[0].n_max if self._scorers else 0
        if n <= size:
            return
        size = max(n, 2 * size, 64)
        seen = np.array(self._frames[:-1]) if len(self._frames) > 1 else None
        self._scorers = {a: (IncrementalDiscrepancy(y, size, prefix=False),
                             IncrementalDiscrepancy(y - y[0], size, prefix=False))
                         for a, y in self._samples.items()}
        if seen is not None:
            for absolute, moved in self._scorers.values():
                absolute.extend(seen)
                moved.extend(seen - seen[0])

    def update(self, frame, time: float | None = None) -> OnlineState:
        """Add one frame (its features in the references' order) seen at
        ``time`` seconds (None: one frame after the last, at ``rate``); returns
        the recognition so far."""
        frame = np.asarray(frame, dtype=np.float64).reshape(-1)
        if frame.shape != (len(self.names),):
            raise UserError(f"a frame has {len(self.names)} features ({', '.join(self.names)}), "
                            f"got {frame.size} values")
        if not np.isfinite(frame).all():
            raise UserError(f"frame {len(self._frames)} has a non-finite value: {frame.tolist()}")
        if time is None:
            time = self._times[-1] + 1.0 / self.rate if self._times else 0.0
        elif isinstance(time, (bool, np.bool_)) or not isinstance(time, numbers.Real) \
                or not math.isfinite(time):
            raise UserError(f"frame {len(self._frames)}'s time must be a finite number of seconds, "
                            f"got {time!r}")
        elif self._times and not time > self._times[-1]:
            raise UserError(f"frame {len(self._frames)} at {time!r} s does not follow the last "
                            f"one's {self._times[-1]} s")
        elif len(self._times) >= 2:   # the speed band counts frames at `rate`
            spacing = (time - self._times[0]) / len(self._times)
            if not 0.5 / self.rate <= spacing <= 2.0 / self.rate:
                raise UserError(f"frames come every {spacing:.4g} s on average, the recognizer was "
                                f"made for {self.rate:g} a second ({1 / self.rate:.4g} s apart): its "
                                "rate must be the frames' own (are some times missing or repeated?)")
        self._frames.append(frame)
        self._times.append(float(time))
        self._grow(len(self._frames))
        scores, moved, progress = {}, {}, {}
        shift = frame - self._frames[0]
        for action, (absolute, displaced) in self._scorers.items():
            whole, _ = absolute.extend(frame[None])
            _, moved_whole = displaced.extend(shift[None])
            if self.alignment == "open-end":
                lo, hi = self._band(len(self._frames), len(self._samples[action]))
                scores[action], _, j = absolute.open_end(lo, hi)
                _, moved[action], _ = displaced.open_end(j, j)   # where the score ends
                progress[action] = (j + 1) / len(self._samples[action])
            else:
                scores[action], moved[action], progress[action] = whole, moved_whole, 1.0
        candidate, lead = self._candidate(scores, moved)
        if candidate != self._streak[0]:    # a new candidate, held from this frame's time
            self._streak = (candidate, self._times[-1])
        elapsed = self._times[-1] - self._times[0]
        if self._times[-1] - self._streak[1] >= self.hold - 1e-9 * max(1.0, self.hold):
            self._label = candidate
            if self.decision is None and lead >= self.gap:
                self.decision = (candidate, len(self._frames), elapsed)
        state = OnlineState(len(self._frames), elapsed, scores, moved, progress, candidate,
                            self._label)
        self.history.append(state)
        return state

    def _band(self, n: int, m: int) -> tuple[int, int]:
        """The reference samples (first, last) a query of ``n`` frames may end
        at, out of ``m``: those that make it at most ``speed`` times faster or
        slower; the last when it is slower still."""
        if self.speed is None:
            return 0, m - 1
        lo = min(m, math.ceil(n / self.speed)) - 1
        return lo, max(lo, min(m, math.floor(n * self.speed)) - 1)

    def _candidate(self, scores: dict, moved: dict) -> tuple[str, float]:
        """(the best action that accepts the frame, or NONE; its lead over the
        runner-up among the actions that accept it too, in its thresholds
        (closed-set, without them: in its score); inf for NONE or when no other
        action accepts)."""
        accepted = accepting(scores, moved, self.thresholds if self.open_set else None)
        if not accepted:
            return NONE, math.inf
        best = min(accepted, key=scores.get)
        others = [scores[a] for a in accepted if a != best]
        if not others:
            return best, math.inf
        scale = self.thresholds[best].sum() if self.thresholds is not None else scores[best]
        return best, (min(others) - scores[best]) / scale if scale > 0 else math.inf

    def finish(self) -> tuple[str, dict]:
        """The whole query, recognized as the paper does (D against each
        generalization at the query's own times), with the thresholds when
        ``open_set``: ``(label, scores)``."""
        if len(self._frames) < 2:
            raise UserError(f"finish needs a query of 2 or more frames, got {len(self._frames)}")
        query = FeatureTrajectory(np.array(self._times), np.array(self._frames), self.names)
        return recognize_open(query, self.references, self.thresholds if self.open_set else None)


@dataclass(frozen=True)
class Streamed:
    """A whole query fed to a :class:`StreamingRecognizer`, frame by frame.

    Attributes:
        source: the query's source.
        candidates, labels: per frame, as in :class:`OnlineState`.
        decided_at: the fraction of the query seen when the decision was
            made (None: no decision before it ended).
        decision: the decision (``undecided`` if none).
        label: the label of the whole query (:meth:`StreamingRecognizer.finish`).
        scores: the whole query's D per action.
    """

    source: str | None
    candidates: list
    labels: list
    decided_at: float | None
    decision: str
    label: str
    scores: dict

    def label_at(self, fraction: float) -> str:
        """The label when ``fraction`` of the query's frames were seen (the
        last candidate held for ``hold``), and at 1.0 the whole query's label."""
        if not 0.0 < fraction <= 1.0:
            raise UserError(f"fraction must be in (0, 1], got {fraction!r}")
        if fraction == 1.0:
            return self.label
        return self.labels[max(0, int(math.ceil(fraction * len(self.labels))) - 1)]


def stream(query: FeatureTrajectory, recognizer: StreamingRecognizer) -> Streamed:
    """Feed ``query`` to ``recognizer`` (reset first) frame by frame, at its
    own times; returns what it said along the way and at the end."""
    if not isinstance(query, FeatureTrajectory):
        raise UserError(f"stream: the query must be a FeatureTrajectory (FeatureTrajectory.load reads "
                        f"a file), got a {type(query).__name__}")
    if tuple(query.names) != tuple(recognizer.names):
        raise UserError(f"{query.source or 'the query'} has features {list(query.names)}, the "
                        f"references {list(recognizer.names)}")
    recognizer.reset()
    for t, frame in zip(query.times, query.values):
        recognizer.update(frame, float(t))
    label, scores = recognizer.finish()
    decision = recognizer.decision
    return Streamed(query.source, [s.candidate for s in recognizer.history],
                    [s.label for s in recognizer.history],
                    None if decision is None else decision[1] / len(query),
                    UNDECIDED if decision is None else decision[0], label, scores)
