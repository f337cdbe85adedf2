"""Files of the numerics: trajectories (``.csv``, whitespace-separated text,
``.npz``) and generalizations (``.npz``) on disk, read and written; the
public face of :mod:`cgda_gym.core.formats`, which describes the formats,
their versions (:data:`FORMAT_VERSION`) and their checks, and of the classes'
``load`` and ``save``; and :func:`fingerprint`, what defines a
generalization's g(tau) as one digest.
"""

from __future__ import annotations

import hashlib
import os
import struct
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .formats import FORMAT_VERSION, READABLE_VERSIONS, TIME_NAMES
from .generalization import Generalization
from .trajectory import FeatureTrajectory

__all__ = ["load_trajectory", "save_trajectory", "load_generalization", "save_generalization",
           "fingerprint", "FORMAT_VERSION", "READABLE_VERSIONS", "TIME_NAMES"]


# ----------------------------------------------------------------- trajectories
def load_trajectory(path: str | os.PathLike, time_column: int | str | None = None,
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
        names: names for the selected features; by default the header's (or
            the archive's), else ``f0, f1, ...``.
        delimiter: the text files' field separator; by default a comma if
            the first line holds one, else any run of white space.

    A text file's first line is a header when none of its fields is a number;
    a first line mixing numbers and text is an error. Line numbers in errors
    count from 1, columns from 0 (like ``time_column`` and ``columns``).

    Raises:
        FileNotFoundError: no such file.
        TrajectoryError: the file is not UTF-8 text or not a readable archive,
            a field is not a finite number, or the data are not a trajectory.
    """
    return FeatureTrajectory.load(path, time_column, columns, names, delimiter)


def save_trajectory(traj: FeatureTrajectory, path: str | os.PathLike) -> Path:
    """Write ``traj``; the suffix picks the format (``.npz``, ``.csv``, else
    space-separated text). Text files get a header line ``time <names>`` so
    that :func:`load_trajectory` reads them back with no further arguments.
    Returns the path."""
    return traj.save(path)


# ------------------------------------------------------------- generalizations
def save_generalization(gen: Generalization, path: str | os.PathLike) -> Path:
    """Write ``gen``'s points and settings to ``.npz`` (the only format);
    :func:`load_generalization` refits the interpolant. Returns the path."""
    return gen.save(path)


def load_generalization(path: str | os.PathLike) -> Generalization:
    """Read a :class:`Generalization` written by :func:`save_generalization`
    (or a legacy file without ``format_version``).

    Raises:
        FileNotFoundError: no such file.
        ValueError: not a readable archive, not a saved generalization, a
            version this code does not know, or invalid content; the message
            names the file.
    """
    return Generalization.load(path)


def fingerprint(gen: Generalization) -> str:
    """The sha256 hex digest of what defines ``gen``'s g(tau): its points and
    times (float64, little-endian, C order; -0.0 counted as 0.0), duration,
    feature names (UTF-8), kernel and extrapolation; not ``n_demos``. Every
    field is tagged and length-prefixed, so the digest depends neither on the
    file format nor on the numpy version."""
    digest = hashlib.sha256()

    def put(tag: str, payload: bytes) -> None:
        digest.update(tag.encode("ascii") + struct.pack("<Q", len(payload)) + payload)

    def floats(a) -> bytes:
        return (np.asarray(a, dtype=np.float64) + 0.0).astype("<f8").tobytes(order="C")

    put("cgda-gym generalization fingerprint", b"1")
    put("shape", struct.pack("<QQ", *gen.points.shape))
    put("points", floats(gen.points))
    put("times", floats(gen.times))
    put("duration", floats(gen.duration))
    put("names", b"".join(struct.pack("<Q", len(b)) + b for b in
                          (n.encode("utf-8") for n in gen.names)))
    put("kernel", gen.kernel.encode("utf-8"))
    put("extrapolation", gen.extrapolation.encode("utf-8"))
    return digest.hexdigest()
