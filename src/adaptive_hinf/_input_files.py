"""Reading an input file the user names: regular files only, of a bounded size.

A path that is a FIFO, a terminal or ``/dev/zero`` would block or never end; a file of
gigabytes would be read whole before any check. :func:`read_input_bytes` opens without
blocking (``O_NONBLOCK``), refuses anything but a regular file, and refuses a file larger
than the caller's limit before reading it, each with a one-line
:class:`~adaptive_hinf.ParameterError` naming the file. :func:`input_lines` does the same
for a text file read line by line (a CSV log) and bounds each line, so one huge field is
refused after a megabyte, not read whole.
"""

from __future__ import annotations

import contextlib
import errno
import itertools
import os
import stat
from collections.abc import Iterator
from pathlib import Path
from typing import TextIO

from ._exceptions import ParameterError

__all__ = ["MAX_LOG_BYTES", "MAX_LOG_LINE_CHARS", "NotARegularFileError", "check_input_file",
           "input_lines", "read_input_bytes"]

#: Largest log read (bytes): CSV, Parquet, PX4 ULog, ArduPilot DataFlash, MAVLink
#: ``.tlog``. An hour of ten columns at 1 kHz is about 400 MB of CSV; parsing takes some
#: three times the file's size in memory (the flight-log readers state their own bound).
MAX_LOG_BYTES = 512 * 2**20
#: Longest line of a CSV log (characters, newline included): a row of numbers is a few
#: hundred; ``csv`` itself refuses a field over 131,072, but only after reading the line.
MAX_LOG_LINE_CHARS = 2**20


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


def _open_checked(p: Path, what: str, limit: int) -> int:
    """An fd of the regular file ``p`` (opened without blocking), at most ``limit`` bytes."""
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
    except BaseException:
        os.close(fd)
        raise
    return fd


@contextlib.contextmanager
def input_lines(path: str | os.PathLike[str], what: str, *, limit: int,
                max_line: int) -> Iterator[Iterator[str]]:
    """The lines of the UTF-8 text file ``path``, each read with a bound (for ``csv``).

    The file is checked as :func:`read_input_bytes` checks it (a regular file, at most
    ``limit`` bytes) before anything is read; a line longer than ``max_line`` characters
    is refused after reading ``max_line + 1`` of them, never read whole (a 200 MB field
    costs a megabyte). Lines keep their line endings (open with ``newline=""``, as
    :mod:`csv` wants).

    Raises
    ------
    FileNotFoundError, IsADirectoryError, PermissionError, OSError
        From opening it.
    NotARegularFileError
        If it is not a regular file.
    ParameterError
        If it is larger than ``limit`` bytes, or a line is longer than ``max_line``.
    UnicodeDecodeError
        If it is not UTF-8.
    """
    p = Path(path)
    fd = _open_checked(p, what, limit)
    with open(fd, encoding="utf-8", newline="") as fh:
        yield _bounded_lines(fh, p, what, limit, max_line)


def _bounded_lines(fh: TextIO, p: Path, what: str, limit: int, max_line: int
                   ) -> Iterator[str]:
    total = 0
    for line_no in itertools.count(1):
        line = fh.readline(max_line + 1)
        if not line:
            return
        if len(line) > max_line:
            raise ParameterError(f"{p}: line {line_no} is longer than {max_line:,} "
                                 f"characters; not a {what} file of numbers (is it the "
                                 "right file?)")
        total += len(line)
        if total > limit:  # grew while being read
            raise ParameterError(f"{p}: more than the {limit:,} bytes a {what} file may "
                                 "have")
        yield line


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
    fd = _open_checked(p, what, limit)
    try:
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
