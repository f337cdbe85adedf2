"""Feature trajectories: what a sensor saw of an object over time.

A :class:`FeatureTrajectory` holds ``values[i]``, the object's features observed
at ``times[i]``. It validates itself on construction, so every later stage
(generalization, discrepancy, recognition) can trust finite values and strictly
increasing times. Its :meth:`~FeatureTrajectory.load` and
:meth:`~FeatureTrajectory.save` read and write ``.csv``, whitespace-separated
text and ``.npz`` (:mod:`cgda_gym.core.formats`).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..errors import TrajectoryError, UserError
from ..validation import check_names
from ..writes import write_whole
from .feature_space import feature_indices
from .formats import read_trajectory, write_trajectory

__all__ = ["FeatureTrajectory", "feature_indices"]   # TrajectoryError too, from cgda_gym.errors


class FeatureTrajectory:
    """A trajectory in feature space.

    Args:
        times: shape ``(N,)``, strictly increasing, in seconds.
        values: shape ``(N, n)`` (or ``(N,)`` for one feature), finite.
        names: ``n`` feature names; ``("f0", "f1", ...)`` when not given.
        source: where the data came from (a file name), used in error messages.

    Raises:
        TrajectoryError: fewer than 2 samples, mismatched lengths, complex or
            non-finite values or times, times that do not strictly increase,
            names that are no sequence of strings (a string is refused), hold
            a control character, or are of the wrong number.
    """

    __slots__ = ("times", "values", "names", "source")

    def __init__(self, times, values, names: Sequence[str] | None = None, *,
                 source: str | None = None, _lines: Sequence[int] | None = None):
        where = _Locator(source, _lines)
        times, values = (_real(a, what, where) for a, what in ((times, "times"), (values, "values")))
        if values.ndim == 1:
            values = values[:, None]
        if times.ndim != 1:
            raise TrajectoryError(f"{where()}: times must be 1-D, got shape {times.shape}")
        if values.ndim != 2:
            raise TrajectoryError(f"{where()}: values must be 2-D (samples, features), "
                                  f"got shape {values.shape}")
        if len(times) != len(values):
            raise TrajectoryError(f"{where()}: {len(times)} times but {len(values)} rows of values")
        if len(times) < 2:
            raise TrajectoryError(f"{where()}: a trajectory needs at least 2 samples, got {len(times)}")
        if values.shape[1] < 1:
            raise TrajectoryError(f"{where()}: a trajectory needs at least one feature")
        bad = ~np.isfinite(times)
        if bad.any():
            row = int(np.argmax(bad))
            raise TrajectoryError(f"{where(row)}: time is {times[row]}")
        bad = ~np.isfinite(values)
        if bad.any():
            row, col = (int(i) for i in np.argwhere(bad)[0])
            raise TrajectoryError(f"{where(row)}: value of feature {col} is {values[row, col]}")
        steps = np.diff(times)
        if (steps <= 0).any():
            row = int(np.argmax(steps <= 0)) + 1
            raise TrajectoryError(f"{where(row)}: time {float(times[row])!r} does not increase "
                                  f"(previous sample at {float(times[row - 1])!r})")
        if names is None:
            names = tuple(f"f{i}" for i in range(values.shape[1]))
        else:
            names = check_names(names, f"{where()}: names", what="feature names", error=TrajectoryError)
            names = tuple(str(name) for name in names)   # numpy's strings as str
            if not all(names):
                raise TrajectoryError(f"{where()}: a feature has no name (an empty string): {names}")
            if len(names) != values.shape[1]:
                raise TrajectoryError(f"{where()}: {len(names)} names {names} "
                                      f"for {values.shape[1]} features")
            if len(set(names)) != len(names):
                raise TrajectoryError(f"{where()}: feature names repeat: {names}")
        times.flags.writeable = False
        values.flags.writeable = False
        self.times = times
        self.values = values
        self.names = names
        self.source = source

    # ------------------------------------------------------------------ views
    def __len__(self) -> int:
        return len(self.times)

    def __repr__(self) -> str:
        origin = f", source={self.source!r}" if self.source else ""
        return (f"FeatureTrajectory({len(self)} samples over {self.duration:.3g} s, "
                f"names={self.names}{origin})")

    @property
    def n_features(self) -> int:
        """How many features each sample holds."""
        return self.values.shape[1]

    @property
    def duration(self) -> float:
        """Seconds from the first sample to the last."""
        return float(self.times[-1] - self.times[0])

    @property
    def tau(self) -> np.ndarray:
        """The times rescaled to [0, 1]: 0 at the first sample, 1 at the last."""
        tau = (self.times - self.times[0]) / self.duration
        tau[-1] = 1.0  # exactly, whatever the rounding
        return tau

    def select(self, features: Sequence[str | int]) -> FeatureTrajectory:
        """The trajectory of a subset of features, chosen by name or index."""
        idx = feature_indices(self.names, features, self.source or "trajectory")
        return FeatureTrajectory(self.times, self.values[:, idx],
                                 [self.names[i] for i in idx], source=self.source)

    # -------------------------------------------------------------------- I/O
    @classmethod
    def load(cls, path: str | os.PathLike, time_column: int | str | None = None,
             columns: Sequence[int | str] | None = None,
             names: Sequence[str] | None = None,
             delimiter: str | None = None) -> FeatureTrajectory:
        """Read a trajectory from ``.csv``, whitespace-separated text or ``.npz``;
        see :func:`cgda_gym.core.io.load_trajectory` for the arguments."""
        return cls(**read_trajectory(path, time_column, columns, names, delimiter))

    def save(self, path: str | os.PathLike) -> Path:
        """Write the trajectory; the suffix picks the format (``.npz``, ``.csv``,
        else space-separated text); see :func:`cgda_gym.core.io.save_trajectory`."""
        return write_whole(path, lambda file: write_trajectory(file, self.times, self.values, self.names),
                           "trajectory file")


def check_demonstrations(demos, what: str, minimum: int = 1) -> list[FeatureTrajectory]:
    """``demos`` as a list, unless they are fewer than ``minimum``, not all
    :class:`FeatureTrajectory`, or of different features (ValueError or
    TypeError naming the one at fault; ``what`` names the caller)."""
    demos = list(demos)
    if len(demos) < minimum:
        count = "one demonstration" if minimum == 1 else f"{minimum} demonstrations"
        raise UserError(f"{what} needs at least {count}, got {len(demos)}")
    for i, demo in enumerate(demos):
        if not isinstance(demo, FeatureTrajectory):
            raise TypeError(f"demos[{i}] is a {type(demo).__name__}, not a FeatureTrajectory")
        if demo.names != demos[0].names:
            source = f" ({demo.source})" if demo.source else ""
            raise UserError(f"demos[{i}]{source} has features {demo.names}, "
                            f"but demos[0] has {demos[0].names}")
    return demos


def _real(array, what: str, where) -> np.ndarray:
    """``array`` as float64, unless it holds complex numbers (numpy would only
    warn and drop their imaginary parts) or is a masked array (its mask
    would be dropped, and the values under it used)."""
    if np.ma.isMaskedArray(array):
        raise TrajectoryError(f"{where()}: {what} are a masked array; give plain values (drop the "
                              "masked samples, or fill them)")
    given = np.asarray(array)
    if given.dtype.kind in "mM":   # float() of them is a count of their unit (2000 for 2 s in ms)
        raise TrajectoryError(f"{where()}: {what} are {given.dtype} (dates or durations); give "
                              "seconds, e.g. (t - t[0]) / np.timedelta64(1, 's')")
    if given.dtype.kind == "c":
        raise TrajectoryError(f"{where()}: {what} are complex numbers ({given.dtype}); a trajectory "
                              "holds real ones: give the real parts (numpy's .real) if they are meant")
    return np.array(given, dtype=np.float64)


class _Locator:
    """Builds the 'where' prefix of a validation error: the source and the
    line (when a text reader passed the samples' line numbers) or sample."""

    def __init__(self, source, lines):
        self.source = source or "trajectory"
        self.lines = lines

    def __call__(self, row: int | None = None) -> str:
        if row is None:
            return self.source
        if self.lines is not None:
            return f"{self.source}, line {self.lines[row]}"
        return f"{self.source}, sample {row}"
