"""Feature trajectories: what a sensor saw of an object over time.

A :class:`FeatureTrajectory` holds ``values[i]``, the object's features observed
at ``times[i]``. It validates itself on construction, so every later stage
(generalization, discrepancy, recognition) can trust finite values and strictly
increasing times, and it reads and writes three formats:

* comma-separated text (``.csv``), with or without a header line of names;
* whitespace-separated text, such as YARP's logs (any other suffix; a ``.csv``
  file whose first line holds no comma is read this way too);
* NumPy archives (``.npz``) with the arrays ``times``, ``values`` and ``names``.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

__all__ = ["FeatureTrajectory", "TrajectoryError"]

#: Header names recognised as the time column when ``time_column`` is not given.
TIME_NAMES = ("time", "t", "timestamp")


class TrajectoryError(ValueError):
    """Malformed trajectory data. The message names the source and, where it
    applies, the line or sample at fault."""


class FeatureTrajectory:
    """A trajectory in feature space.

    Args:
        times: shape ``(N,)``, strictly increasing, in seconds.
        values: shape ``(N, n)`` (or ``(N,)`` for one feature), finite.
        names: ``n`` feature names; ``("f0", "f1", ...)`` when not given.
        source: where the data came from (a file name), used in error messages.

    Raises:
        TrajectoryError: fewer than 2 samples, mismatched lengths, non-finite
            values or times, times that do not strictly increase, or a wrong
            number of names.
    """

    __slots__ = ("times", "values", "names", "source")

    def __init__(self, times, values, names: Sequence[str] | None = None, *,
                 source: str | None = None, _lines: Sequence[int] | None = None):
        where = _Locator(source, _lines)
        times = np.array(times, dtype=np.float64)
        values = np.array(values, dtype=np.float64)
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
            names = tuple(str(name) for name in names)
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
        """Read a trajectory from ``.csv``, whitespace-separated text or ``.npz``.

        Args:
            path: the file.
            time_column: index (0-based) or header name of the time column in a
                text file; by default the column named ``time``, ``t`` or
                ``timestamp``, else column 0.
            columns: indices or header names of the feature columns; by default
                every column but the time column.
            names: names for the selected features; by default the header's,
                else ``f0, f1, ...``.
            delimiter: the text files' field separator; by default a comma if
                the first line holds one, else any run of white space.
        """
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"{path}: no such trajectory file")
        if path.suffix == ".npz":
            if time_column is not None:
                raise TrajectoryError(f"{path}: time_column applies to text files; "
                                      ".npz files store their times separately")
            return _load_npz(path, columns, names)
        return _load_text(path, time_column, columns, names, delimiter)

    def save(self, path: str | os.PathLike) -> Path:
        """Write the trajectory; the suffix picks the format (``.npz``, ``.csv``,
        else space-separated text). Text files get a header line ``time <names>``
        so that :meth:`load` reads them back with no further arguments."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        if path.suffix == ".npz":
            np.savez(path, times=self.times, values=self.values, names=np.array(self.names))
            return path
        if any(ch.isspace() or ch == "," for name in self.names for ch in name):
            raise TrajectoryError(f"{path}: feature names {self.names} cannot be written to a "
                                  "text header (they hold spaces or commas); use .npz")
        sep = "," if path.suffix == ".csv" else " "
        header = sep.join(("time",) + self.names)
        data = np.column_stack([self.times, self.values])
        np.savetxt(path, data, fmt="%.17g", delimiter=sep, header=header, comments="")
        return path


def feature_indices(names: Sequence[str], features: Sequence[str | int], where: str) -> list[int]:
    """Indices of ``features`` (names or indices) among ``names``, checked."""
    if isinstance(features, (str, int)):
        features = [features]
    idx = []
    for feature in features:
        if isinstance(feature, (int, np.integer)) and not isinstance(feature, bool):
            if not 0 <= feature < len(names):
                raise KeyError(f"{where}: feature index {feature} out of range "
                               f"for {len(names)} features {tuple(names)}")
            idx.append(int(feature))
        elif feature in names:
            idx.append(list(names).index(feature))
        else:
            raise KeyError(f"{where}: no feature named {feature!r}; "
                           f"it has {tuple(names)}")
    if not idx:
        raise KeyError(f"{where}: no features selected")
    return idx


class _Locator:
    """Builds the 'where' prefix of an error: the source and the line or sample."""

    def __init__(self, source, lines):
        self.source = source or "trajectory"
        self.lines = lines

    def __call__(self, row: int | None = None) -> str:
        if row is None:
            return self.source
        if self.lines is not None:
            return f"{self.source}, line {self.lines[row]}"
        return f"{self.source}, sample {row}"


def _load_npz(path: Path, columns, names) -> FeatureTrajectory:
    with np.load(path, allow_pickle=False) as archive:
        missing = {"times", "values"} - set(archive.files)
        if missing:
            raise TrajectoryError(f"{path}: missing arrays {sorted(missing)} "
                                  f"(it holds {archive.files})")
        times, values = archive["times"], archive["values"]
        stored = [str(n) for n in archive["names"]] if "names" in archive.files else None
    if values.ndim == 1:
        values = values[:, None]
    if stored is None:
        stored = [f"f{i}" for i in range(values.shape[-1])]
    if columns is not None:
        idx = feature_indices(stored, columns, str(path))
        values, stored = values[:, idx], [stored[i] for i in idx]
    return FeatureTrajectory(times, values, names if names is not None else stored,
                             source=str(path))


def _load_text(path: Path, time_column, columns, names, delimiter) -> FeatureTrajectory:
    header: list[str] | None = None
    rows: list[list[float]] = []
    lines: list[int] = []
    width = None
    with open(path, encoding="utf-8") as f:
        for lineno, line in enumerate(f, 1):
            text = line.strip()
            if not text or text.startswith("#"):
                continue
            if delimiter is None:
                delimiter = "," if "," in text else ""
            fields = [s.strip() for s in (text.split(delimiter) if delimiter else text.split())]
            if width is None:
                width = len(fields)
                if not _all_numbers(fields):
                    header = fields
                    continue
            if len(fields) != width:
                raise TrajectoryError(f"{path}, line {lineno}: {len(fields)} fields, "
                                      f"expected {width} like the first line")
            try:
                rows.append([float(s) for s in fields])
            except ValueError:
                col = next(i for i, s in enumerate(fields) if not _is_number(s))
                raise TrajectoryError(f"{path}, line {lineno}, column {col}: "
                                      f"{fields[col]!r} is not a number") from None
            lines.append(lineno)
    if width is None:
        raise TrajectoryError(f"{path}: the file holds no data")
    table = np.array(rows, dtype=np.float64).reshape(len(rows), width)

    def column_index(col, role):
        if isinstance(col, str):
            if header is None:
                raise TrajectoryError(f"{path}: {role} {col!r} given by name, "
                                      "but the file has no header line")
            if col not in header:
                raise TrajectoryError(f"{path}: no {role} named {col!r}; the header has {header}")
            return header.index(col)
        if not 0 <= col < width:
            raise TrajectoryError(f"{path}: {role} index {col} out of range; "
                                  f"the file has {width} columns (0 to {width - 1})")
        return int(col)

    if time_column is None:
        lowered = [h.lower() for h in header] if header else []
        time_column = next((lowered.index(n) for n in TIME_NAMES if n in lowered), 0)
    t_col = column_index(time_column, "time column")
    if columns is None:
        cols = [c for c in range(width) if c != t_col]
    else:
        if isinstance(columns, (str, int)):
            columns = [columns]
        cols = [column_index(c, "column") for c in columns]
    if not cols:
        raise TrajectoryError(f"{path}: no feature columns besides the time column {t_col}")
    if t_col in cols:
        raise TrajectoryError(f"{path}: column {t_col} is both the time and a feature")
    if names is None and header is not None:
        names = [header[c] for c in cols]
    return FeatureTrajectory(table[:, t_col], table[:, cols], names,
                             source=str(path), _lines=lines)


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _all_numbers(fields: Sequence[str]) -> bool:
    return all(_is_number(s) for s in fields)
