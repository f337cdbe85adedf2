"""How cgda writes a file: whole or not at all, and only where a regular file
may go. A reader never sees a half-written file, a failure (a full disk, a
file size limit, a kill) leaves neither it nor a temporary, a FIFO or a
device where the file would go is refused (writing would block on one, or
pour into it), and an error names the file the user asked for."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path

from .errors import UserError
from .validation import check_regular_file

__all__ = ["check_writable_file", "check_name_length", "write_whole", "write_atomically", "MAX_NAME_BYTES"]


def check_writable_file(path: str | os.PathLike, what: str = "file", *,
                        error: type[Exception] = UserError) -> Path:
    """``path`` unless something other than a regular file is there (or is
    what its symbolic link reaches): writing would block on a FIFO, pour
    into a device, or (by renaming over it) replace a device or a folder.
    Nothing there, or a regular file, is fine."""
    path = Path(path)
    if not path.exists():   # nothing there, or a link to nothing yet: the file is made
        return path
    return check_regular_file(path, what, f"{os.fspath(path)} (to be written)", error=error)


#: The longest file name (in bytes) that a cgda command writes: 255, most file systems'
#: limit, less what the two temporaries it may write through add (``.NAME.cgda-tmp-PID``
#: of the command's outputs, and that of :func:`write_whole` beside it).
MAX_NAME_BYTES = 255 - 2 * 24


def check_name_length(path: str | os.PathLike, *, error: type[Exception] = UserError) -> None:
    """``error`` unless the file name of ``path`` is at most
    :data:`MAX_NAME_BYTES` long (a longer one fails deep inside a write, as
    ``[Errno 36]``, naming a temporary file): checked before any work."""
    size = _name_bytes(path)
    if size > MAX_NAME_BYTES:
        raise error(f"{os.fspath(path)[:80]}...: a file name of {size} bytes; cgda writes names of at most "
                    f"{MAX_NAME_BYTES} (the file system's 255, less its temporary files' suffixes): give a "
                    "shorter name")


def _name_bytes(path: str | os.PathLike) -> int:
    return len(Path(path).name.encode("utf-8", "surrogateescape"))


def write_whole(path: str | os.PathLike, write, what: str = "file") -> Path:
    """``write(temporary)`` then the temporary renamed to ``path``: a reader
    never sees a half-written file, a failure (a full disk, a file size
    limit) leaves none (nor the temporary), and what is at ``path`` must be
    a regular file or nothing (:func:`check_writable_file`). The temporary,
    ``.NAME.cgda-tmp-PID.SUFFIX`` beside ``path``, keeps its suffix, so
    ``write`` picks the same format; an error of ours that names it names
    ``path`` instead. A symbolic link is written through, to its target."""
    path = Path(path)
    if path.is_symlink():   # the file it names is the one to write, as open() would
        path = path.resolve()
    check_writable_file(path, what)
    temporary = path.with_name(f".{path.stem}.cgda-tmp-{os.getpid()}{path.suffix}")
    if _name_bytes(temporary) > 255:
        raise UserError(f"{os.fspath(path)[:80]}...: a file name of {_name_bytes(path)} bytes is too long to "
                        f"write through a temporary file ({_name_bytes(temporary)} bytes; the file "
                        "system's limit is 255): give a shorter name")
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        write(temporary)
        os.replace(temporary, path)
    except UserError as err:
        raise type(err)(str(err).replace(os.fspath(temporary), os.fspath(path))) from None
    except OSError as err:
        raise OSError(f"{path}: cannot be written ({err.strerror or type(err).__name__})") from None
    finally:
        temporary.unlink(missing_ok=True)
    return path


def write_atomically(path: str | os.PathLike, write: Callable) -> Path:
    """Write a file so that a reader (or a process killed meanwhile) never sees
    it half written: ``write(f)`` fills a temporary file in the same folder,
    which is flushed, fsync'ed and renamed over ``path`` (``os.replace``), and
    the folder is fsync'ed so the rename itself survives a crash. The
    temporary file's name is unique (``tempfile.mkstemp``), so writers of the
    same file never trip over each other's."""
    path = check_writable_file(path, "checkpoint or result file")   # a device is never renamed over
    try:   # a name of its own (mkstemp), so that two writers never share a temporary file
        handle, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as err:   # no such folder, a read-only one
        raise OSError(f"{path}: cannot be written ({err.strerror or type(err).__name__})") from None
    tmp = Path(tmp)
    try:
        with os.fdopen(handle, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp's 0600 would make results private
        os.replace(tmp, path)
    except OSError as err:   # a full disk, a file size limit: the path is what the user knows
        tmp.unlink(missing_ok=True)
        raise OSError(f"{path}: cannot be written ({err.strerror or type(err).__name__})") from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    try:
        folder = os.open(path.parent, os.O_RDONLY)
    except OSError:  # a platform that cannot open folders: the rename is still atomic
        return path
    try:
        os.fsync(folder)
    except OSError:
        pass
    finally:
        os.close(folder)
    return path


def _read_umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


#: The process's umask, read once at import (reading it sets it for a moment,
#: which would race with files other threads create).
_UMASK = _read_umask()


def _umask() -> int:
    return _UMASK
