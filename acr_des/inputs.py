"""What the user hands in: input files that must be regular files, TOML text, output paths.

Reading a named pipe blocks until a writer comes (for ever, if none does), a device such as
``/dev/zero`` never ends, and a folder is no file: :func:`read_bytes` opens without waiting
and asks the open descriptor what it is, so there is no gap between the check and the read.
Python's TOML reader recurses once per bracket, so deeply nested brackets raise RecursionError
instead of a decode error: :func:`loads_toml` turns that into one. :func:`broken_link` names a
dangling symlink or a symlink loop on the way to an output, which the OS would only call "Not a
directory" or "File exists". A leaf module, so every layer may use it.

May import: nothing of acr_des (the standard library only).
"""

from __future__ import annotations

import errno
import os
import stat
import tomllib
from pathlib import Path
from typing import Any

# what a path that is not a regular file is, by its mode
_KINDS = (
    (stat.S_ISDIR, "a folder"),
    (stat.S_ISFIFO, "a named pipe"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
)


class NotRegularFile(OSError):
    """``path`` is a folder, a named pipe, a device or a socket; ``kind`` says which ("a named pipe")."""

    def __init__(self, path: str | os.PathLike[str], kind: str) -> None:
        code = errno.EISDIR if kind == "a folder" else errno.EINVAL
        super().__init__(code, f"is {kind}, not a regular file", str(path))
        self.kind = kind


def _kind(mode: int) -> str:
    return next((name for test, name in _KINDS if test(mode)), "not a regular file")


def read_bytes(path: str | os.PathLike[str]) -> bytes:
    """Return the bytes of the regular file ``path``; raise NotRegularFile for anything else.

    Other failures (no such file, no permission, a name too long) are the OSError ``open``
    raises, for the caller to name.
    """
    # O_NONBLOCK: opening a named pipe returns at once instead of waiting for a writer
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0)
    fd = os.open(path, flags)
    try:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            raise NotRegularFile(path, _kind(mode))
        with os.fdopen(fd, "rb") as fh:  # closes fd
            fd = -1
            return fh.read()
    finally:
        if fd >= 0:
            os.close(fd)


def read_text(path: str | os.PathLike[str]) -> str:
    """Return the UTF-8 text of the regular file ``path``, a leading byte-order mark dropped.

    Raise NotRegularFile, another OSError, or UnicodeDecodeError.
    """
    return read_bytes(path).decode("utf-8-sig")  # -sig: a BOM (from some editors) is not text


def loads_toml(text: str) -> dict[str, Any]:
    """``tomllib.loads``, but brackets nested too deeply raise TOMLDecodeError, not RecursionError."""
    try:
        return tomllib.loads(text)
    except RecursionError:
        raise tomllib.TOMLDecodeError("brackets or tables nested too deeply to read") from None


def broken_link(path: str | os.PathLike[str]) -> str | None:
    """Say what is wrong if ``path`` or a folder above it is a dangling symlink or a symlink loop; else None."""
    p = Path(path)
    for q in (p, *p.parents):
        if not q.is_symlink():
            continue
        try:
            os.stat(q)
        except OSError as e:
            if e.errno == errno.ELOOP:
                return f"{str(q)!r} is a symlink loop (it leads back to itself)"
            if e.errno == errno.ENOENT:
                return f"{str(q)!r} is a symlink to {os.readlink(q)!r}, which does not exist"
    return None
