"""Run folders: a folder belongs to one process at a time (its lock), and
to one run (what a run may write, and remove, there).

:class:`FolderLock` takes an exclusive ``fcntl.flock`` on a lock file in the
folder (:data:`LOCK`) for as long as a run (or a bench) writes there. A
second process that asks for the same folder is refused at once, with a
message naming the holder: its pid, host, command and start time, which the
lock file holds. The lock is the kernel's: it goes with the process, however
it ends (kill -9 included), so a stale lock file never blocks a folder; the
holder removes the file when it is done.

On a platform without ``fcntl`` (Windows) the folder is not locked, nor is
one that nobody may write (a read-only mount: a finished run there is still
reported).

A held folder takes a fresh run only as :func:`claim` allows (a new or empty
folder, or one holding this run: :mod:`cgda_gym.app.run` says which);
:func:`remove_ours` removes only the files a run writes (:func:`ours`), and
no run writes through a symbolic link in its folder (:func:`refuse_links`).
"""

from __future__ import annotations

import errno
import json
import os
import shutil
import socket
import sys
import time
from pathlib import Path

from ..errors import UserError
from ..validation import parse_document, read_text
from .config import ConfigError, RunConfig
from .naming import named
from .run_files import BENCH_ERROR, CHECKPOINT, OUTPUTS, SETTINGS, settings_text
from .run_inputs import changed_inputs, recorded_inputs, spec_of
from .run_report import finished

__all__ = ["FolderLock", "FolderBusy", "LOCK", "claim", "ours", "remove_ours", "refuse_links",
           "remove_temporaries", "drop_if_empty"]

#: The lock file a run or a bench holds in its folder.
LOCK = ".cgda-lock"


class FolderBusy(UserError):
    """Another process holds the folder."""


class FolderLock:
    """``with FolderLock(folder, "cgda execute"):`` holds ``folder`` exclusively.

    Args:
        folder: an existing folder.
        command: what holds it, for the message another process gets.
        what: the folder's role in that message: the parameter (``out``),
            named as the flag (``--out``) on the command line.
    """

    def __init__(self, folder: str | os.PathLike, command: str, what: str = "out"):
        self.folder = Path(folder)
        self.command = command
        self.what = what
        self._fd: int | None = None

    @property
    def path(self) -> Path:
        return self.folder / LOCK

    def acquire(self) -> FolderLock:
        try:
            import fcntl
        except ImportError:  # Windows: no advisory locks of this kind
            return self
        while True:
            try:
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            except OSError as err:
                # nobody can write there: nothing to guard (reading goes on); a lock file
                # of another user's in a folder we may write is theirs, not a read-only folder
                if err.errno == errno.EROFS or (err.errno in (errno.EACCES, errno.EPERM)
                                                and not os.access(self.folder, os.W_OK)):
                    return self
                raise named(FolderBusy, lambda say, err=err: f"{say(self.what, self.folder)}: cannot create "
                            f"its lock file ({err.strerror or err})") from None
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                holder = _read_holder(fd)
                os.close(fd)
                raise named(FolderBusy, lambda say: f"{say(self.what, self.folder)} is in use by {holder}: "
                            "wait for it to finish, stop it, or give another folder") from None
            # the holder before us may have removed the file after we opened it: the lock
            # then guards a file nobody else will find; take the one at the path instead
            try:
                same = os.path.samestat(os.fstat(fd), os.stat(self.path))
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        record = {"pid": os.getpid(), "host": socket.gethostname(), "command": self.command,
                  "started": time.strftime("%Y-%m-%d %H:%M:%S %z"), "argv": sys.argv[:8]}
        os.ftruncate(fd, 0)
        os.write(fd, (json.dumps(record) + "\n").encode("utf-8"))
        self._fd = fd
        return self

    def release(self) -> None:
        if self._fd is None:
            return
        try:
            self.path.unlink(missing_ok=True)  # still held: nobody else can be using it
        except OSError:
            pass
        os.close(self._fd)  # closing releases the lock
        self._fd = None

    def __enter__(self) -> FolderLock:
        return self.acquire()

    def __exit__(self, *exc) -> None:
        self.release()


def _read_holder(fd: int) -> str:
    """'process 123 on host (cgda execute, since ...)' from a held lock file."""
    try:
        record = json.loads(os.pread(fd, 4096, 0).decode("utf-8"))
        return (f"process {int(record['pid'])} on {record['host']} ({record['command']}, since "
                f"{record['started']})")
    except (OSError, ValueError, KeyError, TypeError):
        return "another process (its lock file names no holder yet)"


# ------------------------------------------------------------------ what a run owns in its folder
def ours(out: Path) -> list[str]:
    """The names in ``out`` that a run writes (and may remove with ``overwrite``)."""
    stem = Path(CHECKPOINT).stem
    return sorted(p.name for p in out.iterdir()
                  if p.name in OUTPUTS or (p.name.startswith(f"{stem}-") and p.suffix == ".npz"))


def remove_ours(out: Path) -> None:
    """Remove the files and folders of ``out`` that a run writes (:func:`ours`)."""
    for name in ours(out):
        path = out / name
        shutil.rmtree(path) if path.is_dir() else path.unlink(missing_ok=True)


def refuse_links(out: Path) -> None:
    """ConfigError when the run folder holds a symbolic link: the run writes
    its files in place, so a link would send a write outside the folder."""
    for path in sorted(out.rglob("*")):
        if path.is_symlink():
            raise ConfigError(f"{path}: a symbolic link in the run folder {out}; a run folder holds "
                              "only the files its run wrote: remove the link")


def remove_temporaries(out: Path) -> None:
    """Remove the temporary files that a write into ``out`` killed midway left
    (``write_atomically``'s ``.NAME.XXXXXXXX.tmp`` of the run's own files):
    the folder is held, so no writer of ours is at work there."""
    part = f"{Path(CHECKPOINT).stem}-"
    for entry in out.iterdir():
        if not (entry.name.startswith(".") and entry.name.endswith(".tmp") and entry.is_file()):
            continue
        base = entry.name[1:].rsplit(".", 2)[0]   # .checkpoint.npz.k3j2h1g0.tmp -> checkpoint.npz
        if base in OUTPUTS or (base.startswith(part) and base.endswith(".npz")):
            entry.unlink(missing_ok=True)


def drop_if_empty(out: Path, *, made: bool) -> None:
    """Remove the folder made for a run that could not start, if it is still empty."""
    if made and out.is_dir() and not any(out.iterdir()):
        out.rmdir()


def claim(config: RunConfig, out: Path, *, overwrite: bool) -> dict | None:
    """Check that ``out`` (held) can take a fresh run of ``config``; the
    stored result when it holds this run finished."""
    def again(say):
        return f"add {say('overwrite', True)} to replace it, or give another {say('out')}"

    if not (out / SETTINGS).is_file():
        # not a run's folder: a fresh run writes only into one without files of its own
        theirs = sorted(p.name for p in out.iterdir() if p.name not in (LOCK, BENCH_ERROR))
        clash = [name for name in ours(out) if name != BENCH_ERROR]
        if clash:
            raise named(ConfigError, lambda say: f"{out} holds {', '.join(clash)}, which a run writes, "
                        f"but no {SETTINGS}: not a run's files, so they are never written over (not even "
                        f"with {say('overwrite', True)}): give another {say('out')}")
        if theirs and not overwrite:
            shown = ", ".join(theirs[:5]) + (f" and {len(theirs) - 5} more" if len(theirs) > 5 else "")
            raise named(ConfigError, lambda say: f"{out} is not empty ({shown}) and holds no run: give an "
                        f"empty or new {say('out')}, or add {say('overwrite', True)} to run there beside "
                        "those files (which are kept)")
        return None
    try:
        existing = RunConfig.from_json(settings_text(out / SETTINGS), where=str(out / SETTINGS))
    except ConfigError as err:
        if not _a_run_json(out / SETTINGS):  # marks no run of ours: nothing there is ours to replace
            raise named(ConfigError, lambda say, err=err: f"{say.of(err)}; it is not a cgda run's {SETTINGS}, "
                        f"so the folder is never written over: give another {say('out')}") from None
        if overwrite:
            return None  # a run of ours that this version cannot read
        raise named(ConfigError, lambda say, err=err: f"{say.of(err)}; {again(say)}") from None
    if overwrite:
        return None
    wrong = config.differences(existing.settings())
    if wrong:
        raise named(ConfigError, lambda say: f"{out} holds a run with other settings (" + "; ".join(
            f"{key} {old!r} there, {new!r} here" for key, old, new in wrong) + f"): {again(say)}")
    changed = changed_inputs(config, spec_of(config), recorded_inputs(out))
    if changed:
        raise named(ConfigError, lambda say: f"{out} holds this run, but since it ran {changed}: add "
                    f"{say('overwrite', True)} to run it again on what is there now, or give another "
                    f"{say('out')}")
    stored = finished(config, out)
    if stored is not None:
        return stored
    raise named(ConfigError, lambda say: f"{out} holds this run, unfinished: continue it with "
                f"{say('resume', out)} (or add {say('overwrite', True)} to start it again)")


def _a_run_json(path: Path) -> bool:
    """Whether ``path`` looks like a run.json of some cgda-gym version: a JSON
    object naming an action and an agent."""
    try:
        raw = parse_document(read_text(path), str(path))
    except ValueError:
        return False
    return isinstance(raw, dict) and {"action", "agent"} <= set(raw)
