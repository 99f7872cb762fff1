"""Reading an input file the user names: regular files only, of a bounded size.

A path that is a FIFO, a terminal or ``/dev/zero`` would block or never end; a file of
gigabytes would be read whole before any check. :func:`read_input_bytes` opens without
blocking (``O_NONBLOCK``), refuses anything but a regular file, and refuses a file larger
than the caller's limit before reading it, each with a one-line
:class:`~adaptive_hinf.ParameterError` naming the file.
"""

from __future__ import annotations

import errno
import os
import stat
from pathlib import Path

from ._exceptions import ParameterError

__all__ = ["NotARegularFileError", "check_input_file", "read_input_bytes"]


class NotARegularFileError(ParameterError):
    """An input path that is a FIFO, a device or a socket: bad input, and for the CLI an
    input it cannot read (``EX_NOINPUT``, 66, as a missing file or a directory)."""

    exit_status = 66


def _kind(mode: int) -> str:
    for test, name in ((stat.S_ISFIFO, "a FIFO (named pipe)"), (stat.S_ISCHR, "a device"),
                       (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket"),
                       (stat.S_ISDIR, "a directory")):
        if test(mode):
            return name
    return "not a regular file"


def check_input_file(path: str | os.PathLike[str], what: str) -> Path:
    """Refuse ``path`` unless it is an existing regular file (links followed).

    Raises
    ------
    FileNotFoundError, IsADirectoryError
        If it does not exist, or is a directory (the caller words those).
    NotARegularFileError
        If it is a FIFO, a device or a socket (a :class:`ParameterError`).
    """
    p = Path(path)
    mode = os.stat(p).st_mode
    if stat.S_ISDIR(mode):
        raise IsADirectoryError(errno.EISDIR, os.strerror(errno.EISDIR), str(p))
    if not stat.S_ISREG(mode):
        raise NotARegularFileError(f"{p}: is {_kind(mode)}, not a {what} file; give a "
                                   "regular file")
    return p


def read_input_bytes(path: str | os.PathLike[str], what: str, *, limit: int) -> bytes:
    """The bytes of the regular file ``path``, refused over ``limit`` bytes before reading.

    Raises
    ------
    FileNotFoundError, IsADirectoryError, PermissionError, OSError
        From opening it (the caller words those).
    NotARegularFileError
        If it is not a regular file (a :class:`ParameterError`).
    ParameterError
        If it is larger than ``limit``.
    """
    p = Path(path)
    fd = os.open(p, os.O_RDONLY | os.O_NONBLOCK | os.O_CLOEXEC)
    try:
        info = os.fstat(fd)
        if stat.S_ISDIR(info.st_mode):  # as open() says it (the CLI's "no input", 66)
            raise IsADirectoryError(errno.EISDIR, os.strerror(errno.EISDIR), str(p))
        if not stat.S_ISREG(info.st_mode):
            raise NotARegularFileError(f"{p}: is {_kind(info.st_mode)}, not a {what} file; "
                                       "give a regular file")
        if info.st_size > limit:
            raise ParameterError(f"{p}: {info.st_size:,} bytes, more than the {limit:,} a "
                                 f"{what} file may have; is it the right file?")
        chunks = []
        remaining = limit + 1
        while remaining > 0:
            block = os.read(fd, min(remaining, 1 << 20))
            if not block:
                break
            chunks.append(block)
            remaining -= len(block)
        data = b"".join(chunks)
        if len(data) > limit:  # grew while being read
            raise ParameterError(f"{p}: more than the {limit:,} bytes a {what} file may have")
        return data
    finally:
        os.close(fd)
