"""Output folders that belong to one process at a time.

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
"""

from __future__ import annotations

import errno
import json
import os
import socket
import sys
import time
from pathlib import Path

from ..errors import UserError

__all__ = ["FolderLock", "FolderBusy", "LOCK"]

#: The lock file a run or a bench holds in its folder.
LOCK = ".cgda-lock"


class FolderBusy(UserError):
    """Another process holds the folder."""


class FolderLock:
    """``with FolderLock(folder, "cgda execute"):`` holds ``folder`` exclusively.

    Args:
        folder: an existing folder.
        command: what holds it, for the message another process gets.
        what: the folder's role in that message (``--out``).
    """

    def __init__(self, folder: str | os.PathLike, command: str, what: str = "--out"):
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
                raise FolderBusy(f"{self.what} {self.folder}: cannot create its lock file "
                                 f"({err.strerror or err})") from None
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                holder = _read_holder(fd)
                os.close(fd)
                raise FolderBusy(f"{self.what} {self.folder} is in use by {holder}: wait for it to "
                                 "finish, stop it, or give another folder") from None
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
