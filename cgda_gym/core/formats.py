"""The file formats of the numerics, as plain data: the readers return the
arrays and names a trajectory or a generalization is made of, checked; the
writers take them. :class:`~cgda_gym.core.trajectory.FeatureTrajectory` and
:class:`~cgda_gym.core.generalization.Generalization` build themselves from
what these return (their ``load`` and ``save``), and :mod:`cgda_gym.core.io`
is the public face; this module imports neither class, so no import circle
runs through the files.

* Trajectories: comma-separated text (``.csv``), with or without a header line
  of names; whitespace-separated text such as YARP's logs (any other suffix,
  or a ``.csv`` whose first line holds no comma); NumPy archives (``.npz``)
  with the arrays ``times``, ``values`` and ``names``.
* Generalizations: ``.npz`` with ``points``, ``times``, ``duration``,
  ``names``, ``kernel``, ``n_demos`` and ``extrapolation``.

Both ``.npz`` kinds carry ``format_version`` (:data:`FORMAT_VERSION`); a file
without it is the legacy version 0 (same arrays). Readers refuse versions they
do not know, complex and object arrays, and files that are not what they claim,
with a :class:`~cgda_gym.errors.TrajectoryError` (trajectories) or a
ValueError (generalizations) naming the file, and the line and column in text.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .. import limits
from ..validation import check_column, check_columns, check_regular_file, printable, read_npz
from ..errors import TrajectoryError, UserError
from .feature_space import feature_indices

__all__ = ["read_trajectory", "write_trajectory", "read_generalization", "write_generalization",
           "FORMAT_VERSION", "READABLE_VERSIONS", "TIME_NAMES"]

#: The ``format_version`` the writers put in ``.npz`` files.
FORMAT_VERSION = 1
#: The versions the readers understand (0: files without ``format_version``).
READABLE_VERSIONS = (0, 1)
#: Header names recognised as the time column when ``time_column`` is not given.
TIME_NAMES = ("time", "t", "timestamp")
_GENERALIZATION_KEYS = ("points", "times", "duration", "names", "kernel")


# ----------------------------------------------------------------- trajectories
def read_trajectory(path: str | os.PathLike, time_column: int | str | None = None,
                    columns: Sequence[int | str] | None = None,
                    names: Sequence[str] | None = None,
                    delimiter: str | None = None) -> dict:
    """The keyword arguments of the :class:`~cgda_gym.core.trajectory.FeatureTrajectory`
    in the file (``times``, ``values``, ``names``, ``source``, and for text
    the samples' line numbers); see :func:`cgda_gym.core.io.load_trajectory`
    for the arguments and errors."""
    path = check_regular_file(path, "trajectory file", error=TrajectoryError, missing=FileNotFoundError)
    if path.suffix == ".npz":
        if time_column is not None:
            raise TrajectoryError(f"{path}: time_column applies to text files; "
                                  ".npz files store their times separately")
        return _load_trajectory_npz(path, columns, names)
    return _load_trajectory_text(path, time_column, columns, names, delimiter)


def write_trajectory(path: str | os.PathLike, times: np.ndarray, values: np.ndarray,
                     names: Sequence[str]) -> Path:
    """Write a trajectory's ``times``, ``values`` and ``names``; see
    :func:`cgda_gym.core.io.save_trajectory`."""
    path = Path(path)
    if path.suffix != ".npz":
        unfit = [n for n in names if not n or _is_number(n)
                 or any(ch.isspace() or ch == "," for ch in n)]
        if unfit:
            raise TrajectoryError(f"{path}: feature names {unfit} cannot be written to a text "
                                  "header (empty, numbers, or holding spaces or commas); use .npz")
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix == ".npz":
        np.savez(path, format_version=np.array(FORMAT_VERSION), times=times,
                 values=values, names=np.array(names, dtype=str))
        return path
    sep = "," if path.suffix == ".csv" else " "
    header = sep.join(("time", *names))
    data = np.column_stack([times, values])
    np.savetxt(path, data, fmt="%.17g", delimiter=sep, header=header, comments="", encoding="utf-8")
    return path


def _load_trajectory_npz(path: Path, columns, names) -> dict:
    arrays = _read_npz(path, TrajectoryError)
    missing = {"times", "values"} - set(arrays)
    if missing:
        raise TrajectoryError(f"{path}: missing arrays {sorted(missing)} (it holds {sorted(arrays)})")
    times = _numbers(arrays, "times", path, TrajectoryError, kinds="iuf", ndims=(1,))
    values = _numbers(arrays, "values", path, TrajectoryError, kinds="iuf", ndims=(1, 2))
    if values.ndim == 1:
        values = values[:, None]
    _check_extent(path, "samples", len(times), limits.MAX_TRAJECTORY_SAMPLES, "MAX_TRAJECTORY_SAMPLES",
                  TrajectoryError)
    _check_extent(path, "features", values.shape[-1], limits.MAX_FEATURES, "MAX_FEATURES", TrajectoryError)
    if "names" in arrays:
        stored = _strings(arrays, "names", path, TrajectoryError, ndim=1)
        if len(stored) != values.shape[1]:
            raise TrajectoryError(f"{path}: {len(stored)} names for {values.shape[1]} columns of values")
    else:
        stored = [f"f{i}" for i in range(values.shape[-1])]
    if columns is not None:
        idx = feature_indices(stored, columns, str(path), "columns")
        values, stored = values[:, idx], [stored[i] for i in idx]
    return {"times": times, "values": values, "names": names if names is not None else stored,
            "source": printable(path, keep="")}


def _load_trajectory_text(path: Path, time_column, columns, names, delimiter) -> dict:
    header: list[str] | None = None
    rows: list[list[float]] = []
    lines: list[int] = []
    odd: dict[int, tuple[int, str]] = {}  # column -> (row, text) of its first non-finite value
    width = None
    for lineno, line in enumerate(_text_lines(path), 1):
        text = line.strip()
        if not text or text.startswith("#"):
            continue
        if delimiter is None:
            delimiter = "," if "," in text else ""
        fields = [_unquoted(s.strip()) for s in (text.split(delimiter) if delimiter else text.split())]
        if width is None:
            width = len(fields)
            _check_extent(path, "columns", width, limits.MAX_FEATURES + 1, "MAX_FEATURES (+ 1 for time)",
                          TrajectoryError)
            numeric = [_is_number(s) for s in fields]
            if not any(numeric):
                header = fields
                continue
            if not all(numeric):   # the odd one out: a number among names, or text among numbers
                col = numeric.index(True) if numeric.count(True) < numeric.count(False) \
                    else numeric.index(False)
                raise TrajectoryError(f"{path}, line {lineno}, column {col}: not a number (the "
                                      "first line mixes numbers and text, so it is neither a "
                                      "header of names nor a row of data)")
        if len(fields) != width:
            raise TrajectoryError(f"{path}, line {lineno}: {len(fields)} fields, "
                                  f"expected {width} like the first line")
        try:
            row = [_float(s) for s in fields]
        except ValueError:
            col = next(i for i, s in enumerate(fields) if not _is_number(s))
            raise TrajectoryError(f"{path}, line {lineno}, column {col}: {_shown(fields[col])} is not a "
                                  "number (columns count from 0)") from None
        if not all(map(math.isfinite, row)):
            for col, v in enumerate(row):
                if not math.isfinite(v) and col not in odd:
                    odd[col] = (len(rows), fields[col])
        rows.append(row)
        lines.append(lineno)
        if len(rows) > limits.MAX_TRAJECTORY_SAMPLES:
            _check_extent(path, "samples", len(rows), limits.MAX_TRAJECTORY_SAMPLES,
                          "MAX_TRAJECTORY_SAMPLES", TrajectoryError)
    if width is None:
        raise TrajectoryError(f"{path}: the file holds no data")
    table = np.array(rows, dtype=np.float64).reshape(len(rows), width)
    t_col, cols = _pick_columns(path, header, width, time_column, columns)
    _refuse_non_finite(path, odd, lines, t_col, cols)
    if names is None and header is not None:
        names = [header[c] for c in cols]
    return {"times": table[:, t_col], "values": table[:, cols], "names": names,
            "source": printable(path, keep=""), "_lines": lines}


def _unquoted(field: str) -> str:
    """A CSV field without the double quotes a spreadsheet puts around it
    (``"x"`` is the name x; a doubled quote inside stands for one)."""
    if len(field) >= 2 and field[0] == field[-1] == '"':
        return field[1:-1].replace('""', '"').strip()
    return field


def _text_lines(path: Path) -> list[str]:
    """The file's lines, decoded as UTF-8 (a leading byte-order mark is
    dropped), or TrajectoryError saying where it is not UTF-8 text."""
    _check_extent(path, "bytes", path.stat().st_size, limits.MAX_TEXT_FILE_BYTES, "MAX_TEXT_FILE_BYTES",
                  TrajectoryError)
    data = path.read_bytes()
    nul = data.find(b"\x00")
    if nul >= 0:
        raise TrajectoryError(f"{path}: not UTF-8 text: a binary file (NUL byte at offset {nul}, "
                              f"line {_line_at(data, nul)})")
    try:
        text = data.decode("utf-8").removeprefix("\ufeff")
    except UnicodeDecodeError as err:
        raise TrajectoryError(f"{path}: not UTF-8 text: byte 0x{data[err.start]:02x} at offset "
                              f"{err.start} (line {_line_at(data, err.start)}) does not "
                              "decode; a binary file, or text in another encoding such as "
                              "Latin-1 (convert it to UTF-8)") from None
    return text.replace("\r\n", "\n").replace("\r", "\n").split("\n")


def _line_at(data: bytes, offset: int) -> int:
    """The 1-based line number of byte ``offset``."""
    return data.count(b"\n", 0, offset) + 1


def _pick_columns(path: Path, header, width: int, time_column, columns) -> tuple[int, list[int]]:
    """The time column's index and the feature columns' indices, checked."""
    def column_index(col, role, argument):
        col = check_column(col, f"{path}: {argument}", error=TrajectoryError)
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
        time_column = next((lowered.index(n) for n in TIME_NAMES if n in lowered), None)
        if time_column is None and header is not None:   # a header of names, none of them the time's
            raise TrajectoryError(f"{path}: the header {header} names no time column (one of "
                                  f"{', '.join(TIME_NAMES)}): give time_column, its index or name "
                                  "(--time-column on the command line)")
        time_column = 0 if time_column is None else time_column
    t_col = column_index(time_column, "time column", "time_column")
    if columns is None:
        cols = [c for c in range(width) if c != t_col]
    else:
        cols = [column_index(c, "column", "columns")
                for c in check_columns(columns, f"{path}: columns", error=TrajectoryError)]
    if not cols:
        raise TrajectoryError(f"{path}: no feature columns besides the time column {t_col}")
    if t_col in cols:
        raise TrajectoryError(f"{path}: column {t_col} is both the time and a feature")
    return t_col, cols


def _refuse_non_finite(path: Path, odd: dict, lines: list[int], t_col: int, cols: list[int]) -> None:
    """TrajectoryError naming line and column of the first non-finite value in
    the columns used (unused columns may hold anything numeric)."""
    used = [c for c in [t_col, *cols] if c in odd]
    if not used:
        return
    col = min(used, key=lambda c: (odd[c][0], c != t_col))
    row, text = odd[col]
    where = f"{path}, line {lines[row]}"
    if text.lstrip("+-").lower() not in ("nan", "inf", "infinity"):
        raise TrajectoryError(f"{where}, column {col}: {_shown(text)} overflows float64 "
                              f"(its largest magnitude is {np.finfo(np.float64).max:.4g})")
    value = float(text)
    if col == t_col:
        raise TrajectoryError(f"{where}: time is {value} (column {col})")
    raise TrajectoryError(f"{where}: value of feature {cols.index(col)} is {value} (column {col})")


def _check_extent(path: Path, what: str, count: int, limit: int, name: str, error) -> None:
    """``error`` naming the file when it holds more ``what`` than ``limit``."""
    if count > limit:
        raise error(f"{path}: {count:,} {what}, more than the {limit:,} cgda-gym reads "
                    f"(cgda_gym.limits.{name})")


def _float(text: str) -> float:
    """A number as a text file writes one: Python's ``float`` without its
    digit separators (``1_000``), which no CSV writer means as a number."""
    if "_" in text:
        raise ValueError(text)
    return float(text)


def _is_number(text: str) -> bool:
    try:
        _float(text)
    except ValueError:
        return False
    return True


def _shown(text: str, limit: int = 40) -> str:
    """A field, quoted for a message, cut to ``limit`` characters."""
    return repr(text if len(text) <= limit else text[:limit] + "...")


# ------------------------------------------------------------- generalizations
def write_generalization(path: str | os.PathLike, gen) -> Path:
    """Write a generalization's points and settings (``gen``: anything with
    its attributes) to ``.npz``; see :func:`cgda_gym.core.io.save_generalization`."""
    path = Path(path)
    if path.suffix != ".npz":
        raise UserError(f"{path}: a generalization is saved as .npz")
    path.parent.mkdir(parents=True, exist_ok=True)
    extra = {} if gen.demo_discrepancies is None else {"demo_discrepancies": gen.demo_discrepancies}
    np.savez(path, format_version=np.array(FORMAT_VERSION), points=gen.points, times=gen.times,
             duration=gen.duration, names=np.array(gen.names, dtype=str), kernel=gen.kernel,
             n_demos=gen.n_demos, extrapolation=gen.extrapolation, **extra)
    return path


def read_generalization(path: str | os.PathLike) -> tuple[Path, dict]:
    """The checked path and the keyword arguments of the
    :class:`~cgda_gym.core.generalization.Generalization` in the file; see
    :func:`cgda_gym.core.io.load_generalization` for the errors."""
    path = check_regular_file(path, "generalization file", missing=FileNotFoundError)
    arrays = _read_npz(path, UserError)
    missing = set(_GENERALIZATION_KEYS) - set(arrays)
    if missing:
        raise UserError(f"{path}: not a saved Generalization (missing {sorted(missing)})")
    points = _numbers(arrays, "points", path, UserError, kinds="iuf", ndims=(2,))
    times = _numbers(arrays, "times", path, UserError, kinds="iuf", ndims=(1,))
    # loading refits the interpolant: a dense K x K solve, so K is bounded first
    _check_extent(path, "points K", len(points), limits.MAX_REFERENCE_POINTS, "MAX_REFERENCE_POINTS",
                  UserError)
    _check_extent(path, "features", points.shape[1], limits.MAX_FEATURES, "MAX_FEATURES", UserError)
    duration = float(_scalar(arrays, "duration", path))
    names = _strings(arrays, "names", path, UserError, ndim=1)
    kernel = _strings(arrays, "kernel", path, UserError, ndim=0)
    n_demos = _scalar(arrays, "n_demos", path, kinds="iu") if "n_demos" in arrays else 0
    extrapolation = (_strings(arrays, "extrapolation", path, UserError, ndim=0)
                     if "extrapolation" in arrays else "clamp")
    spread = (_numbers(arrays, "demo_discrepancies", path, UserError)
              if "demo_discrepancies" in arrays else None)
    return path, {"points": points, "times": times, "duration": duration, "names": names, "kernel": kernel,
                  "n_demos": n_demos, "extrapolation": extrapolation, "demo_discrepancies": spread}


# ------------------------------------------------------------------ archives
def _read_npz(path: Path, error: type[ValueError]) -> dict[str, np.ndarray]:
    """Every array of the archive at ``path`` (:func:`cgda_gym.validation.read_npz`:
    sizes bounded, nothing unpickled), its format version checked."""
    arrays = read_npz(path, str(path), error=error)
    if "format_version" in arrays:
        version = _scalar(arrays, "format_version", path, error, kinds="iu")
    else:
        version = 0
    if version not in READABLE_VERSIONS:
        raise error(f"{path}: format_version {version} is not understood; this cgda-gym reads "
                    f"versions {READABLE_VERSIONS[0]} (no format_version) to "
                    f"{READABLE_VERSIONS[-1]}: upgrade cgda-gym to read it")
    return arrays


def _numbers(arrays: dict, key: str, path: Path, error: type[ValueError],
             kinds: str = "biuf", ndims: tuple[int, ...] | None = None) -> np.ndarray:
    """``arrays[key]``, refused unless it holds real numbers (in an array of
    one of ``ndims`` dimensions, when given)."""
    a = arrays[key]
    if not isinstance(a, np.ndarray):
        raise error(f"{path}: {key!r} is not a NumPy array (the archive holds other data "
                    "under that name)")
    if ndims is not None and a.ndim not in ndims:
        raise error(f"{path}: array {key!r} has {a.ndim} dimensions (shape {a.shape}); it must have "
                    f"{' or '.join(map(str, ndims))}")
    if a.dtype.kind == "c":
        raise error(f"{path}: array {key!r} is complex ({a.dtype}); only real numbers are "
                    "accepted (the imaginary part would be lost)")
    if a.dtype.kind not in kinds:
        raise error(f"{path}: array {key!r} has dtype {a.dtype}, not "
                    f"{'integers' if kinds == 'iu' else 'real numbers'}")
    return a


def _scalar(arrays: dict, key: str, path: Path, error: type[ValueError] = UserError,
            kinds: str = "biuf"):
    """The single number in ``arrays[key]``, as a Python int or float."""
    a = _numbers(arrays, key, path, error, kinds)
    if a.size != 1:
        raise error(f"{path}: {key!r} must hold one number, got shape {a.shape}")
    return a.reshape(-1)[0].item()


def _strings(arrays: dict, key: str, path: Path, error: type[ValueError], ndim: int):
    """``arrays[key]`` as a list of str (``ndim`` 1) or one str (``ndim`` 0)."""
    a = arrays[key]
    if not isinstance(a, np.ndarray) or a.dtype.kind not in "US" or a.ndim != ndim:
        shape = "a 1-D array" if ndim else "one string"
        raise error(f"{path}: {key!r} must be {shape} of text, got "
                    f"{getattr(a, 'dtype', type(a).__name__)} of shape {getattr(a, 'shape', '?')}")
    items = [a.item()] if ndim == 0 else a.tolist()
    items = [s.decode("utf-8", "replace") if isinstance(s, bytes) else str(s) for s in items]
    return items[0] if ndim == 0 else items
