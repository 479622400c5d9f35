"""One writer per folder: an exclusive ``fcntl.flock`` on ``<folder>/.lock``.

The kernel drops a flock when the process holding it dies, however it dies, so a lock left by
a dead process never blocks. A forked child (a pool worker) would share the lock's open file
description and keep the lock alive after its parent died, so children close the descriptor
right after the fork.
"""

from __future__ import annotations

import fcntl
import os
from pathlib import Path

LOCK_NAME = ".lock"
_held: set[int] = set()  # descriptors of the locks this process holds


def _close_in_child() -> None:
    for fd in list(_held):
        try:
            os.close(fd)
        except OSError:
            pass
    _held.clear()


os.register_at_fork(after_in_child=_close_in_child)


class FolderBusy(ValueError):
    """Another live process is writing to the folder."""


class FolderLock:
    """``with FolderLock(folder):`` holds the folder's lock; raises :class:`FolderBusy` if taken."""

    def __init__(self, folder: str | Path) -> None:
        self.path = Path(folder) / LOCK_NAME
        self._fd: int | None = None

    def acquire(self) -> FolderLock:
        """Take the folder's lock (without waiting), write this process's pid into the lock file, return self.

        Raise FolderBusy, naming the holder's pid, if another process holds it.
        """
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            owner = os.pread(fd, 32, 0).decode(errors="replace").strip() or "?"
            os.close(fd)
            raise FolderBusy(
                f"{self.path.parent} is in use by another sweep (pid {owner}): wait for it to finish, or choose "
                "another folder"
            ) from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        self._fd = fd
        _held.add(fd)
        return self

    def release(self) -> None:
        """Drop the lock if this object holds it (closing the descriptor); safe to call twice."""
        if self._fd is not None:
            _held.discard(self._fd)
            os.close(self._fd)  # closing the last descriptor drops the flock
            self._fd = None

    def __enter__(self) -> FolderLock:
        """Take the lock (see :meth:`acquire`)."""
        return self.acquire()

    def __exit__(self, *exc: object) -> None:
        """Release the lock."""
        self.release()
