"""Atomic file writes: the one helper every writer of the package uses.

A file is written to a temporary name in its own directory, ``.NAME.<pid>.<token>.tmp``,
flushed and ``fsync``-ed, moved onto ``NAME`` with :func:`os.replace` (atomic on POSIX),
and the directory is ``fsync``-ed. A reader therefore never sees a half-written file, and a
write that fails (a full disk, an exception in the writer, Ctrl-C) leaves the previous file,
if any, intact.

Mode
    The temporary file is created with ``os.open(..., 0o666)``, so the kernel applies the
    process's umask itself (``umask 022`` gives ``0644``, ``077`` gives ``0600``), as
    ``open(path, "w")`` would. The umask is never read or changed (``os.umask`` is
    process-global and not thread-safe), and ``tempfile.mkstemp``'s fixed ``0600`` is not
    used.

Stale temporaries
    A run killed between creating and renaming its temporary file leaves it behind. The
    process id in the name tells whose it is: before each write, temporaries of the same
    target whose process no longer exists are removed (:func:`remove_stale_temporaries`).
    A temporary of a live process (another run writing the same file right now, or this
    process's other threads) is never touched.

Links
    :func:`os.replace` replaces a symbolic link at the target by the new file; it never
    writes through it. A link among the *directories* of an output tree would send the
    file elsewhere: :func:`refuse_links` checks every component of a path below the
    output's root, and writers of an output tree call it first.

Several files
    :func:`atomic_write_texts` writes every file to its temporary first and renames only
    when all of them are written: a failure while writing (a full disk) leaves every old
    file as it was, never one new file beside an old one.
"""

from __future__ import annotations

import contextlib
import os
import re
import secrets
from collections.abc import Callable
from pathlib import Path

__all__ = [
    "atomic_write",
    "atomic_write_bytes",
    "atomic_write_text",
    "atomic_write_texts",
    "refuse_links",
    "remove_stale_temporaries",
    "temporary_name",
]

#: ``.NAME.<pid>.<token>.tmp``: what :func:`temporary_name` creates and nothing else.
_TEMP_RE = re.compile(r"^\.(?P<name>.+)\.(?P<pid>[0-9]+)\.[0-9a-f]{12}\.tmp$")


def temporary_name(target: Path) -> Path:
    """A fresh temporary path beside ``target``: ``.NAME.<pid>.<12 hex digits>.tmp``."""
    return target.with_name(f".{target.name}.{os.getpid()}.{secrets.token_hex(6)}.tmp")


def _process_alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # exists, owned by someone else
        return True
    except OSError:  # e.g. pid out of range: no such process
        return False
    return True


def remove_stale_temporaries(directory: str | os.PathLike[str], *,
                             name: str | None = None) -> list[Path]:
    """Remove temporaries in ``directory`` left by processes that no longer run.

    Parameters
    ----------
    directory : path-like
    name : str, optional
        Only temporaries of this target file name (default: of every target).

    Returns
    -------
    list of Path
        The files removed. Only names of the form ``.NAME.<pid>.<token>.tmp`` whose
        ``<pid>`` is not a live process are candidates; anything else is left alone.
    """
    d = Path(directory)
    removed: list[Path] = []
    try:
        entries = list(d.iterdir())
    except OSError:
        return removed
    for entry in entries:
        match = _TEMP_RE.match(entry.name)
        if match is None or (name is not None and match.group("name") != name):
            continue
        if _process_alive(int(match.group("pid"))):
            continue
        with contextlib.suppress(FileNotFoundError):
            entry.unlink()
            removed.append(entry)
    return removed


def _fsync_dir(directory: Path) -> None:
    with contextlib.suppress(OSError):  # not every file system supports it
        fd = os.open(directory, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def atomic_write(path: str | os.PathLike[str], writer: Callable[[Path], object]) -> Path:
    """Write ``path`` atomically: ``writer(tmp)`` fills a temporary file that replaces it.

    Parameters
    ----------
    path : path-like
        The target; its directory is created if missing.
    writer : callable
        Called with the temporary path (the file exists, empty, with the umask's mode);
        it may open it by name (``np.savez``, ``pyarrow.parquet.write_table``, ...).

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    OSError
        From the writer or the file system; the previous ``path`` is then unchanged and the
        temporary file removed.
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_temporaries(target.parent, name=target.name)
    tmp = temporary_name(target)
    os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
    try:
        writer(tmp)
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
    _fsync_dir(target.parent)
    return target


def refuse_links(root: str | os.PathLike[str], path: str | os.PathLike[str]) -> Path:
    """Refuse ``path`` if it, or a directory between ``root`` and it, is a symbolic link.

    ``root`` itself (the output the user named) may be a link; everything below it that
    exists must be a real directory or, for the last component, not a link.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    ParameterError
        Naming the link and where it points.
    """
    from ._exceptions import ParameterError

    base, target = Path(root), Path(path)
    try:
        parts = target.relative_to(base).parts
    except ValueError:
        raise ParameterError(f"{target} is not inside {base}") from None
    current = base
    for part in parts:
        current = current / part
        if current.is_symlink():
            try:
                where = os.readlink(current)
            except OSError:
                where = "?"
            raise ParameterError(
                f"refusing to write through the symbolic link {current} (-> {where}): "
                f"files are written only inside {base}; remove the link")
    return target


def atomic_write_texts(files: dict[Path, str]) -> list[Path]:
    """Write several text files, all or none: every temporary first, then the renames.

    A failure while writing (a full disk, an exception) removes the temporaries and leaves
    every target as it was. Only a failure between two renames (which need no space) could
    leave some targets new and others old.
    """
    staged: list[tuple[Path, Path]] = []
    try:
        for path, text in files.items():
            target = Path(path)
            target.parent.mkdir(parents=True, exist_ok=True)
            remove_stale_temporaries(target.parent, name=target.name)
            tmp = temporary_name(target)
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
            staged.append((tmp, target))
            with os.fdopen(fd, "w", encoding="utf-8", newline="") as fh:
                fh.write(text)
                fh.flush()
                os.fsync(fh.fileno())
        for tmp, target in staged:
            os.replace(tmp, target)
    finally:
        for tmp, _ in staged:
            with contextlib.suppress(FileNotFoundError):
                tmp.unlink()
    for parent in {target.parent for _, target in staged}:
        _fsync_dir(parent)
    return [target for _, target in staged]


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically."""
    return atomic_write(path, lambda tmp: tmp.write_bytes(data))


def atomic_write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` to ``path`` atomically (UTF-8, newlines as given)."""
    def write(tmp: Path) -> None:
        with open(tmp, "w", encoding="utf-8", newline="") as fh:
            fh.write(text)

    return atomic_write(path, write)
