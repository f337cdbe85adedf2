"""The files a command writes outside run folders (``cgda generalize -o``,
``--plot``, ``cgda spec -o``, ``cgda demos -o DIR``), with the run folders'
rules (:mod:`cgda_gym.app.run`):

* never over one of the command's own inputs, even with ``--overwrite``;
* never over a file cgda did not write (or that was changed since it did),
  unless ``--overwrite``: each folder written into keeps, in
  :data:`MANIFEST`, the sha256 of every file cgda wrote there;
* every check before any work, so that a refused command leaves nothing;
* each file written whole or not at all: into a temporary file beside it,
  then renamed; the temporary files of a write that was killed are removed
  by the next command that writes into that folder.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
from collections.abc import Callable, Iterable
from pathlib import Path

from ..errors import UserError

__all__ = ["Outputs", "MANIFEST", "file_sha256"]

#: The record, in a folder, of the files cgda wrote there: {name: sha256}.
MANIFEST = ".cgda-written.json"
#: A temporary file of a write in progress: ``.NAME.cgda-tmp-PID.SUFFIX``.
_TEMPORARY = re.compile(r"^\.(?P<name>.+)\.cgda-tmp-(?P<pid>\d+)(?P<suffix>\.[^.]*)?$")


def file_sha256(path: str | os.PathLike) -> str:
    """The sha256 hex digest of a file's bytes, read a block at a time."""
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(2 ** 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:   # another user's: alive
        return True
    return True


#: The largest record read (a few hundred bytes a file: far more than any folder of ours needs).
MAX_MANIFEST_BYTES = 2 ** 20


def _check_manifest(folder: Path, option: str) -> None:
    """ValueError when the folder's record is there but not a regular file
    of ours (a folder, a link, a device), which no write may go through."""
    record = folder / MANIFEST
    if record.is_symlink() or (record.exists() and not record.is_file()):
        raise UserError(f"{option}: {record} is not a regular file (cgda's record of the files it "
                        "wrote there): remove it, or write elsewhere")


def _manifest(folder: Path) -> dict:
    record = folder / MANIFEST
    try:
        if record.is_symlink() or not record.is_file() or record.stat().st_size > MAX_MANIFEST_BYTES:
            return {}
        raw = json.loads(record.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return {k: v for k, v in raw.items() if isinstance(k, str) and isinstance(v, str)} \
        if isinstance(raw, dict) else {}


class Outputs:
    """The outputs of one command.

    Args:
        command: the command, for messages (``cgda generalize``).
        inputs: the files it reads (never written over).
        overwrite: whether a file cgda did not write may be replaced.
    """

    def __init__(self, command: str, inputs: Iterable[str | os.PathLike] = (), *, overwrite: bool = False):
        self.command = command
        self.inputs = [Path(p) for p in inputs]
        self.overwrite = bool(overwrite)

    def claim(self, path: str | os.PathLike, option: str) -> Path:
        """``path``, checked as an output of ``option``: ValueError if it is an
        input, a folder, or a file cgda did not write (without ``overwrite``).
        Stale temporary files in its folder are removed."""
        path = Path(path)
        for given in self.inputs:
            if path.exists() and given.exists() and os.path.samefile(path, given):
                raise UserError(f"{option} {path}: is one of the command's inputs ({given}); "
                                "write the output elsewhere")
        if path.is_dir():
            raise UserError(f"{option} {path}: is a folder; give the path of a file to write")
        _check_manifest(path.parent, f"{option} {path}")
        if path.exists() or path.is_symlink():
            if not path.is_file():
                raise UserError(f"{option} {path}: exists and is not a regular file; give another path")
            if not self.overwrite and _manifest(path.parent).get(path.name) != file_sha256(path):
                raise UserError(f"{option} {path}: exists, and cgda did not write it (or it was "
                                "changed since): give --overwrite to replace it, or another path")
        self._clean(path.parent)
        return path

    def write(self, path: str | os.PathLike, write: Callable[[Path], object]) -> Path:
        """Call ``write(temporary)`` (a path beside ``path``, of the same
        suffix), then rename it to ``path`` and record it as cgda's. The
        folder is made if need be."""
        return self.write_all([(path, write)])[0]

    def write_all(self, writes) -> list[Path]:
        """Each ``(path, write)`` as :meth:`write` does, all or none: every
        temporary file is written before any is renamed, so that a write
        that fails (a plot on a full disk) leaves none of the outputs."""
        done = []
        try:
            for path, write in writes:
                path = Path(path)
                try:
                    path.parent.mkdir(parents=True, exist_ok=True)
                    temporary = path.with_name(f".{path.stem}.cgda-tmp-{os.getpid()}{path.suffix}")
                    done.append((path, temporary))
                    write(temporary)
                except OSError as err:
                    if err.strerror is None:   # a message of ours (write_whole's), naming the file
                        raise OSError(str(err).replace(os.fspath(temporary), os.fspath(path))) from None
                    raise OSError(f"{path}: cannot be written ({err.strerror})") from None
            for path, temporary in done:
                os.replace(temporary, path)
        finally:
            for _, temporary in done:
                temporary.unlink(missing_ok=True)
        for path, _ in done:
            self._record(path)
        return [path for path, _ in done]

    def record(self, paths: Iterable[str | os.PathLike]) -> None:
        """Record files written by other means (``ActionSpec.save``) as cgda's."""
        for path in paths:
            if Path(path).is_file():
                self._record(Path(path))

    @staticmethod
    def _record(path: Path) -> None:
        folder = path.parent
        written = _manifest(folder)
        written[path.name] = file_sha256(path)
        temporary = folder / f".{MANIFEST}.cgda-tmp-{os.getpid()}"
        try:
            temporary.write_text(json.dumps(written, indent=1, sort_keys=True) + "\n", encoding="utf-8")
            os.replace(temporary, folder / MANIFEST)
        finally:
            temporary.unlink(missing_ok=True)

    @staticmethod
    def _clean(folder: Path) -> None:
        """Remove the temporary files of writes into ``folder`` whose process is gone."""
        if not folder.is_dir():
            return
        for entry in folder.iterdir():
            match = _TEMPORARY.match(entry.name)
            if match and entry.is_file() and not _alive(int(match["pid"])):
                entry.unlink(missing_ok=True)
