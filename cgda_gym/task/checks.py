"""An action's data held against the scene before a run spends anything on it.

* the frame: an action's reference and held-out repetition must start where
  the camera sees the object when an episode starts (the world frame, in
  metres); data recorded relative to its start (0, 0, 0), or in another
  frame, is refused with both positions named (:func:`check_start`); and
  so is a smaller offset that alone puts every execution above the held-out
  repetition (the reference itself, moved to start where the object does,
  is not at human level: the object cannot start elsewhere, so no search
  can get there);
* the reach: where the replayed demonstration's inverse kinematics leave the
  target by more than :data:`REACH_TOLERANCE_M`, the reference leaves the
  arm's reach, and the time at which it does is named (:func:`reach_note`).

The units (metres, not millimetres) are checked where the data enters, by
:func:`~cgda_gym.core.feature_space.check_metres`.
"""

from __future__ import annotations

import numpy as np

from ..errors import UserError
from .measures import spatial_columns
from .spec import source_of

__all__ = ["check_start", "reach_note", "START_TOLERANCE_M", "REACH_TOLERANCE_M"]

#: How far the first sample may lie from where the camera sees the object at
#: reset (a person's repetitions start within about 2 cm of each other; the
#: shifted-start variant moves the start by 4 cm).
START_TOLERANCE_M = 0.05
#: How far the kinematics may leave the demonstrated path before the
#: reference is said to leave the arm's reach.
REACH_TOLERANCE_M = 0.02


def check_start(spec, start: np.ndarray, names, judge=None) -> None:
    """ValueError unless ``spec``'s reference and held-out repetition begin
    within :data:`START_TOLERANCE_M` of ``start``, the camera's features at
    reset (in ``names``), and, given the action's ``judge``
    (:class:`~cgda_gym.task.judge.Judge` with a held-out repetition), unless
    the reference moved to begin at ``start`` is at human level; an action
    without x, y and z is not checked."""
    cols = spatial_columns(names)
    if cols is None:
        return
    seen = np.asarray(start, dtype=np.float64)[cols]
    firsts = []
    reference = spec.generalization
    if (ref_cols := spatial_columns(reference.names)) is not None:
        firsts.append(("reference", reference.g(np.zeros(1))[0][ref_cols], spec.reference))
    human = spec.human
    if human is not None and (human_cols := spatial_columns(human.names)) is not None:
        firsts.append(("held-out repetition", human.values[0][human_cols], spec.held_out))
    for what, first, given in firsts:
        gap = float(np.linalg.norm(first - seen))
        if gap > START_TOLERANCE_M:
            raise UserError(
                f"action {spec.name!r}: its {what}{source_of(given)} starts at x, y, z = {_xyz(first)} m, "
                f"{100 * gap:.1f} cm from where the camera sees the object when an episode starts, "
                f"{_xyz(seen)} m: demonstrations are the object's positions in the world frame, from "
                "where it starts (add that start to data recorded from (0, 0, 0); "
                "gym.make('CGDA-v0').reset(seed=0)[1]['features'][:3] gives it)")
    if judge is not None and judge.human_samples is not None:
        _check_reachable_from(spec, judge, seen)


def _check_reachable_from(spec, judge, seen: np.ndarray) -> None:
    """ValueError when the reference, moved to begin at ``seen`` (where the
    object starts), is not at human level: the offset alone decides it."""
    cols = spatial_columns(judge.features)
    if cols is None:
        return
    moved = judge.reference_samples.copy()
    first = moved[0, cols].copy()
    moved[:, cols] += seen - first
    score = judge.score(moved)
    if score.at_human_level:
        return
    human_gap = float(np.linalg.norm(judge.human_samples[0, cols] - first))
    raise UserError(
        f"action {spec.name!r}: its reference{source_of(spec.reference)} starts at x, y, z = {_xyz(first)} m, "
        f"{100 * float(np.linalg.norm(seen - first)):.1f} cm from where the camera sees the object "
        f"when an episode starts, {_xyz(seen)} m, and its held-out repetition "
        f"{100 * human_gap:.1f} cm from it: that offset alone puts every execution above the "
        f"held-out repetition (the reference itself, moved to start where the object does, is "
        f"{score.verdict()}). Move the demonstrations by {_xyz(seen - first)} m, or record them "
        "from where the object starts (gym.make('CGDA-v0').reset(seed=0)[1]['features'][:3])")


def reach_note(imitation, duration: float) -> str | None:
    """Where the replayed demonstration's kinematics leave the demonstrated
    path by more than :data:`REACH_TOLERANCE_M` (the reference leaves the
    arm's reach), as a sentence naming the time; None if they never do.
    ``duration`` is the episode's, seconds."""
    errors = np.asarray(imitation.position_errors)
    far = np.flatnonzero(errors > REACH_TOLERANCE_M)
    if not far.size:
        return None
    k = int(far[0])
    at = duration * (k + 1) / len(errors)
    return (f"the reference leaves the arm's reach at {at:.1f} s of {duration:.1f} s: the arm's "
            f"kinematics miss it by {100 * errors[k]:.1f} cm there ({100 * errors.max():.1f} cm at "
            "most); no search can follow it beyond")


def _xyz(point) -> str:
    return "(" + ", ".join(f"{v:.3f}" for v in point) + ")"
