"""Input checks shared by the command line, the configs, the agents, the spec
files, the file readers and the checkpoints: one wording everywhere
(scikit-learn's ``utils/validation.py`` as the model).

Each ``check_*`` returns the value converted (``check_int`` an ``int``,
``check_float`` a ``float``, ...) or raises ``error``
(:class:`~cgda_gym.errors.UserError` unless the caller passes its own
subclass, such as ``ConfigError``) with a message that names the input
(``name`` or ``where``), what it must be, and what it got.
The values a user types are never taken loosely: ``True`` is no integer and no
format version, ``"no"`` and ``1`` are no booleans, ``nan`` and ``inf`` are no
numbers unless asked for.

:func:`read_npz` is the one reader of ``.npz`` archives: the declared size of
every member and the shape in every array's header are checked against
:mod:`cgda_gym.limits` before anything is inflated, and nothing is ever
unpickled.

This module imports numpy only; it is cheap to import.
"""

from __future__ import annotations

import io
import json
import math
import numbers
import os
import struct
import unicodedata
import zipfile
import zlib
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

import numpy as np

from . import limits
from .errors import UserError

__all__ = ["check_int", "check_float", "check_bool", "check_choice", "check_names", "check_path_within",
           "check_format_version", "check_unknown_keys", "read_npz", "read_text", "parse_document",
           "differences", "no_content", "check_regular_file", "printable", "check_column",
           "check_columns", "unique_keys"]

#: What a damaged archive raises somewhere inside zipfile or numpy's reader.
UNREADABLE = (zipfile.BadZipFile, zlib.error, EOFError, OSError, ValueError, KeyError,
              struct.error, NotImplementedError, RuntimeError)


#: The control characters a name may not hold: NUL (a text file holding it is
#: binary) and those that break a line or a field (newline, tab, ...). Others,
#: such as a terminal's escape, are kept and shown escaped (:func:`printable`).
BREAKS = frozenset(c for c in map(chr, range(0x100)) if unicodedata.category(c) == "Cc"
                   and (c == "\0" or c.isspace()))


def _bounds(minimum, maximum) -> str:
    if minimum is not None and maximum is not None:
        return f"from {minimum} to {maximum}"
    if minimum is not None:
        return f">= {minimum}"
    if maximum is not None:
        return f"<= {maximum}"
    return ""


def check_int(value, name: str, minimum: int | None = None, maximum: int | None = None, *,
              optional: bool = False, error: type[Exception] = UserError) -> int | None:
    """``value`` as an int, or ``error`` naming ``name`` unless it is an integer
    (not a bool, not a float such as 2.0) within [minimum, maximum]; None is
    accepted (and returned) with ``optional``."""
    if value is None and optional:
        return None
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) \
            or (minimum is not None and value < minimum) or (maximum is not None and value > maximum):
        bounds = _bounds(minimum, maximum)
        raise error(f"{name + ' ' if name else ''}must be an integer{' ' + bounds if bounds else ''}"
                    f"{' or None' if optional else ''}, got {value!r}")
    return int(value)


def check_float(value, name: str, minimum: float | None = None, maximum: float | None = None, *,
                above: float | None = None, optional: bool = False, finite: bool = True,
                error: type[Exception] = UserError) -> float | None:
    """``value`` as a float, or ``error`` naming ``name`` unless it is a real
    number (an int or float, not a bool, not complex, not a string), finite
    (unless ``finite=False``), within [minimum, maximum] and greater than
    ``above``; None is accepted with ``optional``."""
    if value is None and optional:
        return None
    ok = not isinstance(value, bool) and isinstance(value, numbers.Real)
    if ok:
        number = float(value)  # an int too large for a float raises OverflowError
        ok = (not finite or math.isfinite(number)) and not math.isnan(number) \
            and (minimum is None or number >= minimum) and (maximum is None or number <= maximum) \
            and (above is None or number > above)
    if not ok:
        shown = [None if b is None else f"{b:g}" for b in (minimum, maximum)]
        if above is None:
            conditions = [_bounds(*shown)]
        else:
            conditions = [f"> {above:g}", _bounds(None, shown[1])]
        condition = " and ".join(c for c in conditions if c)
        raise error(f"{name} must be {'a finite number' if finite else 'a number'}"
                    f"{' ' + condition if condition else ''}{' or None' if optional else ''}, "
                    f"got {value!r}")
    return number


def check_bool(value, name: str, *, error: type[Exception] = UserError) -> bool:
    """``value`` unless it is neither True nor False (numpy's bools count):
    ``"no"``, ``0`` and ``1`` are refused, since ``bool("no")`` is True."""
    if not isinstance(value, (bool, np.bool_)):
        raise error(f"{name} must be True or False (true or false in TOML and JSON), got {value!r}")
    return bool(value)


def check_choice(value, name: str, choices: Iterable, *, error: type[Exception] = UserError):
    """``value`` unless it is not one of ``choices``."""
    choices = tuple(choices)
    if isinstance(value, bool) or not any(value == c and type(value) is type(c) for c in choices):
        raise error(f"{name} must be one of {', '.join(map(repr, choices))}, got {value!r}")
    return value


def check_names(value, name: str, *, what: str = "names", example: Iterable[str] | None = None,
                error: type[Exception] = TypeError) -> tuple[str, ...]:
    """``value`` as a tuple of strings, or ``error`` naming ``name`` unless it
    is a sequence (a list, a tuple, a 1-D array) of strings: a string, a
    number or a table is refused (``tuple("xyz")`` would be three names); a
    name holding one of :data:`BREAKS` is refused with ``error`` if it is a
    ValueError, else UserError."""
    if (isinstance(value, Sequence) and not isinstance(value, (str, bytes))) \
            or (isinstance(value, np.ndarray) and value.ndim == 1):
        names = tuple(value)
        if all(isinstance(v, str) for v in names):
            broken = next((n for n in names if any(c in BREAKS for c in n)), None)
            if broken is not None:
                raise (error if issubclass(error, ValueError) else UserError)(
                    f"{name}: {broken!r} holds a control character that no text "
                    "file's header keeps (a NUL, a line break, a tab, ...): remove it")
            return names
    shown = f"not the string {value!r}" if isinstance(value, str) else f"got {value!r}"
    eg = f", e.g. {list(example)}" if example is not None else ""
    raise error(f"{name} must be a list of {what}{eg}, {shown}")


def check_column(value, name: str, *, error: type[Exception] = UserError) -> int | str:
    """``value`` unless it is neither a column's index (an integer, not a
    bool, not a float such as 1.5) nor its header name (a string): ``True``
    and ``1.5`` would both be read as column 1."""
    if isinstance(value, str) or (isinstance(value, numbers.Integral) and not isinstance(value, bool)):
        return value if isinstance(value, str) else int(value)
    raise error(f"{name} must be a column index (an integer) or a header name (a string), got {value!r}")


def check_columns(value, name: str, *, error: type[Exception] = UserError) -> list[int | str]:
    """``value`` (one column, or a sequence of them) as a list of columns,
    each checked by :func:`check_column`."""
    if isinstance(value, (str, bytes)) or not isinstance(value, Iterable):
        value = [value]
    return [check_column(v, name, error=error) for v in value]


def check_path_within(path: str | os.PathLike, folder: str | os.PathLike, name: str, *,
                      error: type[Exception] = UserError) -> Path:
    """``folder / path`` resolved, unless ``path`` is absolute or reaches
    outside ``folder`` (by ``..`` or by a symbolic link, both resolved): a
    file that names others (a spec file) reaches only its own folder and
    below. The message never shows the file's content."""
    if not isinstance(path, (str, os.PathLike)) or not os.fspath(path):
        raise error(f"{name} must be a path (a non-empty string), got {type(path).__name__}")
    given = Path(path)
    root = Path(folder).resolve()
    how = "give the file on the command line instead, or copy it into that folder"
    if given.is_absolute():
        raise error(f"{name} {os.fspath(path)!r} is an absolute path; a file named here must lie "
                    f"in {root} or below: {how}")
    try:
        target = (root / given).resolve()
    except (RuntimeError, OSError):   # a loop of symbolic links (RuntimeError before Python 3.13)
        raise error(f"{name} {os.fspath(path)!r} is a loop of symbolic links: give a file") from None
    if target != root and root not in target.parents:
        raise error(f"{name} {os.fspath(path)!r} reaches outside {root} (to {target}); a file named "
                    f"here must lie in that folder or below: {how}")
    return target


def check_format_version(value, where: str, readable: Iterable[int], *, what: str = "",
                         hint: str = "", error: type[Exception] = UserError) -> int:
    """``value`` unless it is not an integer of ``readable`` (``true`` is no
    version: ``True == 1`` in Python)."""
    readable = tuple(readable)
    if type(value) is not int or value not in readable:
        versions = " or ".join(map(str, readable))
        raise error(f"{where}: format_version {value!r}; this cgda-gym reads "
                    f"{what + ' of ' if what else ''}version {versions}{hint}")
    return value


def check_unknown_keys(mapping: Mapping, known: Iterable[str], where: str, *, what: str = "settings",
                       error: type[Exception] = UserError) -> None:
    """``error`` naming the keys of ``mapping`` that are not ``known``, and the known ones."""
    known = set(known)
    unknown = sorted(map(str, set(mapping) - known))
    if unknown:
        raise error(f"{where}: unknown {what} {unknown} (known: {', '.join(sorted(known))})")


def differences(recorded: Mapping, expected: Mapping) -> list[tuple[str, object, object]]:
    """(name, recorded value, expected value) for every top-level key on
    which two settings mappings disagree (a missing key counts as None)."""
    keys = list(recorded) + [k for k in expected if k not in recorded]
    return [(k, recorded.get(k), expected.get(k)) for k in keys if recorded.get(k) != expected.get(k)]


def no_content(err: BaseException) -> str:
    """An exception's message for a user, unless it may quote a file's content
    (a parser's message often does): then only its kind and position."""
    for attribute in ("lineno", "colno"):
        if hasattr(err, attribute):
            line, column = getattr(err, "lineno", None), getattr(err, "colno", None)
            return f"{type(err).__name__} at line {line}, column {column}"
    return f"{type(err).__name__}"


def printable(text, keep: str = "\n") -> str:
    """``text`` with its control characters (terminal escapes among them)
    but those of ``keep`` written as escapes: what a message shows of a
    file's name or of stored text can never drive the terminal."""
    return "".join(c if c.isprintable() or c in keep else repr(c)[1:-1] for c in str(text))


# ------------------------------------------------------------------ files
def check_regular_file(path: str | os.PathLike, what: str = "file", where: str | None = None, *,
                       error: type[Exception] = UserError, missing: type[Exception] | None = None) -> Path:
    """``path`` unless it is not a regular file one may read: ``missing``
    (default ``error``) if there is nothing there; ``error`` naming what is
    there instead: a folder, a loop of symbolic links, a FIFO, a device or a
    socket (reading one may block forever, or never end). Only ``stat`` is
    called: nothing is opened."""
    import stat

    path = Path(path)
    where = where if where is not None else os.fspath(path)
    a_what = f"{'an' if what[:1] in 'aeiou' else 'a'} {what}"
    try:
        mode = path.stat().st_mode
    except FileNotFoundError:
        raise (missing or error)(f"{where}: no such {what}") from None
    except OSError as err:   # ELOOP, EACCES, ENAMETOOLONG ...
        raise error(f"{where}: cannot be read as {a_what} ({err.strerror or type(err).__name__})") from None
    if stat.S_ISDIR(mode):
        raise error(f"{where}: is a folder, not {a_what}")
    if not stat.S_ISREG(mode):
        kind = ("a FIFO" if stat.S_ISFIFO(mode) else "a device" if stat.S_ISCHR(mode) or stat.S_ISBLK(mode)
                else "a socket" if stat.S_ISSOCK(mode) else "not a regular file")
        raise error(f"{where}: is {kind}, not {a_what}: give a regular file")
    return path


# ------------------------------------------------------------------ text files
def read_text(path: str | os.PathLike, where: str | None = None, *, what: str = "file",
              max_bytes: int = limits.MAX_SPEC_FILE_BYTES, error: type[Exception] = UserError) -> str:
    """The UTF-8 text of a settings file (a spec, a bench config, run.json,
    result.json, score.json), or ``error`` naming ``where`` (default: the
    path): no such file, a folder, more than ``max_bytes`` (checked before
    reading), not UTF-8. The message never shows the file's content."""
    path = Path(path)
    where = where if where is not None else os.fspath(path)
    check_regular_file(path, what, where, error=error)
    try:
        with open(path, "rb") as f:
            data = f.read(max_bytes + 1)
    except FileNotFoundError:
        raise error(f"{where}: no such {what}") from None
    except OSError as err:
        raise error(f"{where}: cannot read the {what} ({err.strerror or type(err).__name__})") from None
    if len(data) > max_bytes:
        raise error(f"{where}: more than the {max_bytes:,} bytes a {what} may hold (cgda_gym.limits)")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise error(f"{where}: not UTF-8 text ({err.reason} at byte {err.start})") from None


def unique_keys(pairs) -> dict:
    """``object_pairs_hook`` of ``json.loads``: a JSON object as a dict, or
    ValueError naming a key it holds twice (``json`` would keep the last one
    silently; TOML refuses a duplicate key too)."""
    out = {}
    for key, value in pairs:
        if key in out:
            shown = key if len(key) <= 40 else key[:37] + "..."
            raise ValueError(f"the key {shown!r} appears twice in one object: keep one")
        out[key] = value
    return out


def parse_document(text: str, where: str, kind: str = "JSON", *,
                   error: type[Exception] = UserError):
    """``text`` parsed as ``kind`` (JSON or TOML), or ``error`` naming
    ``where`` and the position: a parser's own message (which never quotes
    the text for these two), or that the document nests too deeply (Python's
    parsers recurse: ``[[[[...]]]]`` would raise RecursionError), or that a
    JSON object holds a key twice (:func:`unique_keys`)."""
    if text.startswith("\ufeff"):   # a byte-order mark, as some editors write: not part of the text
        text = text[1:]
    try:
        if kind == "TOML":
            try:
                import tomllib
            except ModuleNotFoundError:  # Python 3.10
                import tomli as tomllib
            return tomllib.loads(text)
        return json.loads(text, object_pairs_hook=unique_keys)
    except RecursionError:
        raise error(f"{where}: not valid {kind}: it nests lists or tables too deeply") from None
    except ValueError as err:  # JSONDecodeError and TOMLDecodeError both are
        raise error(f"{where}: not valid {kind}: {err}") from None


# ------------------------------------------------------------------ .npz files
def _array_header(member):
    """(shape, dtype) from the ``.npy`` header of an archive member, read
    without reading its data; None if the member is no ``.npy``."""
    from numpy.lib import format as npy

    if member.read(6) != npy.MAGIC_PREFIX:
        return None
    version = tuple(member.read(2))
    reader = {(1, 0): npy.read_array_header_1_0, (2, 0): npy.read_array_header_2_0,
              (3, 0): npy.read_array_header_2_0}.get(version)
    if reader is None:
        return None
    shape, _fortran, dtype = reader(member)
    return shape, dtype


def read_npz(source: str | os.PathLike | bytes, where: str | None = None, *,
             error: type[Exception] = UserError, what: str = ".npz archive",
             max_array_bytes: int = limits.MAX_ARRAY_BYTES,
             max_total_bytes: int = limits.MAX_NPZ_BYTES) -> dict[str, np.ndarray]:
    """Every array of a ``.npz`` archive (a path or its bytes), read safely.

    Before anything is inflated, the archive's members are checked: their
    declared uncompressed sizes together at most ``max_total_bytes``, each
    array's header (shape, dtype) at most ``max_array_bytes`` and no more than
    its member holds, no object arrays (they would be unpickled; numpy loads
    with ``allow_pickle=False`` anyway). ``error`` names ``where`` (default:
    the path) and ``what`` the archive is meant to be; the message gives the
    kind of damage, never the file's bytes."""
    where = where if where is not None else os.fspath(source)
    if isinstance(source, (bytes, bytearray)):
        data, opened = bytes(source), None
        start = data[:4]
    else:
        opened = Path(source)
        with open(opened, "rb") as f:
            start = f.read(4)
    if start[:2] != b"PK":  # zip files, empty or not, begin with PK
        raise error(f"{where}: not a readable {what} (it does not begin like a zip file)")
    handle = io.BytesIO(data) if opened is None else opened
    arrays: dict[str, np.ndarray] = {}
    try:
        with zipfile.ZipFile(handle) as archive:
            refused = _refuse_members(archive, where, what, error, max_array_bytes, max_total_bytes)
            if refused is None:
                if opened is None:
                    handle.seek(0)
                with np.load(handle, allow_pickle=False) as loaded:
                    for key in loaded.files:
                        arrays[key] = loaded[key]
    except UNREADABLE as err:
        raise error(f"{where}: not a readable {what} ({type(err).__name__}: {err})") from None
    if refused is not None:
        raise error(refused)
    return arrays


def _refuse_members(archive: zipfile.ZipFile, where: str, what: str, error, max_array_bytes: int,
                    max_total_bytes: int) -> str | None:
    """Why the archive's members are refused (None: they are not), from their
    declared sizes and their arrays' headers alone."""
    infos = archive.infolist()
    total = sum(info.file_size for info in infos)
    if total > max_total_bytes:
        return (f"{where}: its members declare {total:,} bytes uncompressed, more than the "
                f"{max_total_bytes:,} a {what} may hold (cgda_gym.limits.MAX_NPZ_BYTES)")
    for info in infos:
        name = info.filename.removesuffix(".npy")
        with archive.open(info) as member:
            header = _array_header(member)
        if header is None:
            return (f"{where}: {name!r} is not a NumPy array (the archive holds other data under "
                    "that name)")
        shape, dtype = header
        if dtype.hasobject:
            return (f"{where}: array {name!r} holds Python objects (dtype object), which are "
                    "refused (loading them would unpickle code); store numbers and strings")
        nbytes = math.prod(shape) * dtype.itemsize
        if nbytes > max_array_bytes:
            return (f"{where}: array {name!r} of shape {shape} ({dtype}) would take {nbytes:,} "
                    f"bytes, more than the {max_array_bytes:,} one array may take "
                    "(cgda_gym.limits.MAX_ARRAY_BYTES)")
        if nbytes > info.file_size:
            return (f"{where}: array {name!r} declares shape {shape} ({dtype}), more data than its "
                    "member holds: the file is damaged")
    return None
