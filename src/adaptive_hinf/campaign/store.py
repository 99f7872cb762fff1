r"""The on-disk layout of a campaign: one owner, atomic files, verified chunks.

::

    OUT/
      campaign.lock               held (``flock``) by the one process running the campaign
      campaign.json               manifest: fingerprint, settings, the TOML text, and the
                                  SHA-256 of every file below that the campaign wrote
      design.json                 the design flown (exact floats; reused on resume)
      certificates.json           certified γ per controller
      chunks/traj-000012.npz      downsampled trajectories of chunk 12 (float32 arrays)
      chunks/metrics-000012.parquet   one row per (run, controller)
      chunks/chunk-000012.json    the chunk's record, written last: the campaign's identity
                                  (fingerprint, design digest), row count, SHA-256 of both
      worst_case/<controller>.json    the worst-case search of one controller (+ .npz)
      report.html

**One owner.** :func:`campaign_lock` takes an exclusive :func:`fcntl.flock` on
``campaign.lock`` for the whole run and writes the holder (PID, host, start time) into it; a
second run into the same directory is refused with :class:`CampaignLockedError` naming the
holder. The kernel releases the lock when the holder dies (even by ``kill -9``), so a stale
lock never blocks. The file is opened with ``O_NOFOLLOW`` (a link is refused) and is
rewritten only when it is empty or holds a campaign's own record (its JSON marked
``adaptive_hinf_campaign_lock``, or the unmarked record of 0.1.0): a user's file named
``campaign.lock`` is refused and left as it was.

**Atomic files.** Every file is written through :func:`adaptive_hinf._atomic.atomic_write`
(a temporary file in the same directory, ``fsync``, :func:`os.replace`) with ``OUT`` as
its root: the directories below ``OUT`` are opened without following links at every
write, so a link placed in the tree mid-run (``chunks/`` swapped for a link) is refused,
not followed. A campaign killed at any instant leaves only whole files, plus temporary
files that the next owner removes (:func:`clean_temporaries`).

**Nothing used that the campaign did not write.** A chunk counts as finished only when its
record exists, names this campaign's fingerprint and design, and both data files match the
SHA-256 digests recorded when they were written (:func:`verify_chunks`); anything else is
removed and recomputed, with the reason. Files at the top level are trusted only when their
digest is the one the manifest recorded (:func:`owned_file`).
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import io
import json
import os
import re
import socket
import stat
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .._atomic import atomic_write_bytes as _atomic_write_bytes
from .._atomic import atomic_write_text as _atomic_write_text
from .._atomic import open_directory, refuse_links, remove_stale_temporaries
from .._exceptions import AdaptiveHinfError, ParameterError

__all__ = [
    "LOCK_NAME",
    "MANIFEST_NAME",
    "CampaignLockedError",
    "ChunkCheck",
    "atomic_write_bytes",
    "atomic_write_text",
    "campaign_lock",
    "chunk_paths",
    "clean_temporaries",
    "owned_file",
    "read_json",
    "read_metrics",
    "read_trajectories",
    "refuse_output_links",
    "sha256_bytes",
    "sha256_file",
    "verify_chunks",
    "write_chunk",
]

#: File names at the top of an output directory.
LOCK_NAME = "campaign.lock"
MANIFEST_NAME = "campaign.json"

_PID_TAGGED = re.compile(r"^\..+\.[0-9]+\.[0-9a-f]{12}\.tmp$")
_RECORD_RE = re.compile(r"^chunk-(\d{6})\.json$")
_DATA_RE = re.compile(r"^(traj|metrics)-(\d{6})\.(npz|parquet)$")


class CampaignLockedError(AdaptiveHinfError, RuntimeError):
    """Another process is running a campaign into the same output directory."""

    #: Exit status of the command line (``EX_TEMPFAIL`` of sysexits.h: try again later).
    exit_status = 75


# ---------------------------------------------------------------------------- the lock
_HELD: dict[Path, int] = {}


#: The key that marks a lock file as a campaign's own (its value: the format's version).
_LOCK_MARK = "adaptive_hinf_campaign_lock"
#: The keys of the lock record, in the format before the mark (0.1.0), also recognised.
_LOCK_KEYS = {"pid", "host", "started"}
#: A lock record is a few dozen bytes; a longer file is not one.
_LOCK_MAX_BYTES = 4096


def _lock_record(fd: int) -> dict[str, Any] | None:
    """The holder record in the lock file, ``{}`` if empty, ``None`` if not a lock's."""
    try:
        if os.fstat(fd).st_size > _LOCK_MAX_BYTES:
            return None
        data = os.pread(fd, _LOCK_MAX_BYTES + 1, 0)
    except OSError:
        return None
    if not data:
        return {}  # just created, or a holder killed before it recorded itself
    try:
        info = json.loads(data.decode("utf-8"))
    except (ValueError, UnicodeDecodeError):
        return None
    if not isinstance(info, dict):
        return None
    return info if set(info) - {_LOCK_MARK} == _LOCK_KEYS else None


def _holder(fd: int) -> str:
    info = _lock_record(fd)
    if info:
        return f"PID {info['pid']} on {info['host']}, started {info['started']}"
    return "a process that has not yet recorded itself"


def _open_lock(path: Path) -> int:
    """Open (or create) the lock file itself: never through a link, never a special file.

    ``O_NOFOLLOW`` makes the kernel refuse a symbolic link at ``path`` (a link would have
    the holder's record written over its target), ``O_NONBLOCK`` keeps a FIFO from
    blocking the open, and a file that is not regular is refused before anything is
    written.
    """
    flags = os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_NONBLOCK | os.O_CLOEXEC
    try:
        fd = os.open(path, flags, 0o666)
    except OSError:
        if path.is_symlink():
            raise ParameterError(
                f"refusing to follow the symbolic link {path} (-> {os.readlink(path)}): the "
                "campaign writes its lock only inside --out; remove the link") from None
        raise
    if not stat.S_ISREG(os.fstat(fd).st_mode):
        os.close(fd)
        raise ParameterError(f"{path} is not a regular file; remove it (the campaign's "
                             "lock is a plain file)")
    return fd


#: Names in an output directory that a campaign writes, and so refuses as links.
_TREE_NAMES = ("campaign.json", "design.json", "certificates.json", "report.html",
               "chunks", "worst_case")


def refuse_output_links(out_dir: str | Path) -> None:
    """Refuse an output tree in which a name the campaign writes is a symbolic link.

    Checks the top-level names (``chunks/`` and ``worst_case/`` included) and every entry
    of those two directories: a pre-placed link would send the campaign's files outside
    ``--out``.

    Raises
    ------
    ParameterError
        Naming the first link found.
    """
    out = Path(out_dir)
    for name in _TREE_NAMES:
        refuse_links(out, out / name)
    for sub in ("chunks", "worst_case"):
        d = out / sub
        if d.is_dir():
            for entry in d.iterdir():
                refuse_links(out, entry)


@contextlib.contextmanager
def campaign_lock(out_dir: str | Path) -> Iterator[Path]:
    """Hold the exclusive lock of ``out_dir`` (created if needed) for the ``with`` block.

    Re-entrant within one process (the CLI holds it around :func:`run_campaign`, which
    takes it too).

    Yields
    ------
    Path
        The lock file.

    Raises
    ------
    CampaignLockedError
        If another process holds it; the message names that process.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / LOCK_NAME
    key = out.resolve()
    if _HELD.get(key):
        _HELD[key] += 1
        try:
            yield path
        finally:
            _HELD[key] -= 1
        return
    fd = _open_lock(path)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise CampaignLockedError(
                f"{out} is in use by another campaign ({_holder(fd)}); wait for it to end, "
                "or use another --out") from None
        if _lock_record(fd) is None:
            fcntl.flock(fd, fcntl.LOCK_UN)
            raise ParameterError(
                f"{path} exists and is not a campaign's lock (its contents are not the "
                "record adaptive-hinf writes there); it is left untouched: move it out of "
                "--out, or use another --out")
        os.ftruncate(fd, 0)
        os.pwrite(fd, json.dumps({
            _LOCK_MARK: 1, "pid": os.getpid(), "host": socket.gethostname(),
            "started": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}).encode(), 0)
        _HELD[key] = 1
        try:
            yield path
        finally:
            del _HELD[key]
            fcntl.flock(fd, fcntl.LOCK_UN)
    finally:
        os.close(fd)


# ---------------------------------------------------------------------------- files
def sha256_bytes(data: bytes) -> str:
    """Hex SHA-256 of ``data``."""
    return hashlib.sha256(data).hexdigest()


def sha256_file(path: Path) -> str:
    """Hex SHA-256 of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def atomic_write_bytes(path: Path, data: bytes, *, root: Path) -> str:
    """Write ``data`` to ``path`` in the output tree ``root`` atomically; its SHA-256.

    No link below ``root`` is followed, at the moment of the write
    (:func:`adaptive_hinf._atomic.atomic_write`'s ``root``).
    """
    _atomic_write_bytes(path, data, root=root)
    return sha256_bytes(data)


def atomic_write_text(path: Path, text: str, *, root: Path) -> Path:
    """Write ``text`` to ``path`` in the output tree ``root`` atomically (no link below
    ``root`` followed)."""
    return _atomic_write_text(path, text, root=root)


def read_json(path: Path) -> Any:
    """Read a JSON file."""
    return json.loads(path.read_text(encoding="utf-8"))


def owned_file(out_dir: Path, name: str, manifest: dict[str, Any]) -> bool:
    """Whether ``out_dir/name`` exists with the digest the manifest recorded for it."""
    digest = manifest.get("files", {}).get(name)
    path = out_dir / name
    return bool(digest) and path.is_file() and sha256_file(path) == digest


def clean_temporaries(directory: Path, *, root: Path | None = None) -> int:
    """Remove temporary files left by interrupted writes; returns how many.

    :mod:`adaptive_hinf._atomic`'s own ``.NAME.<pid>.<token>.tmp`` files are removed when
    their process no longer runs (never a live writer's); temporaries without a process tag
    (``.NAME.XXXX.tmp``, written by versions before 0.1.0's atomic helper) are removed too,
    which is safe because the caller holds :func:`campaign_lock`: no other campaign writes
    here. Below ``root`` (the output tree) no link is followed: a directory that is a
    link, or missing, has nothing to clean.
    """
    try:
        fd = open_directory(directory, root=root, create=False)
    except (OSError, ParameterError):
        return 0
    try:
        removed = len(remove_stale_temporaries(directory, root=root))
        for name in os.listdir(fd):
            if name.startswith(".") and name.endswith(".tmp") and not _PID_TAGGED.match(name):
                with contextlib.suppress(FileNotFoundError):
                    os.unlink(name, dir_fd=fd)
                    removed += 1
    finally:
        os.close(fd)
    return removed


# ---------------------------------------------------------------------------- chunks
def chunk_paths(out_dir: Path, chunk: int) -> tuple[Path, Path, Path]:
    """``(trajectories, metrics, record)`` paths of chunk ``chunk``."""
    d = out_dir / "chunks"
    return (d / f"traj-{chunk:06d}.npz", d / f"metrics-{chunk:06d}.parquet",
            d / f"chunk-{chunk:06d}.json")


#: The Arrow types of the metrics columns and their NumPy dtypes (both ways, exactly).
_NUMERIC = {"int64": np.int64, "int32": np.int32, "double": np.float64}


def _columns_to_table(columns: dict[str, np.ndarray]) -> Any:
    """The metrics columns as an Arrow table, built from their buffers.

    ``pa.array`` and ``Array.to_numpy`` import pandas when it is installed (about 1 s of
    CPU in the process that writes the chunks while the workers compute); building the
    arrays from their buffers gives the same table without it."""
    import pyarrow as pa

    arrays = []
    for name, values in columns.items():
        if values.dtype == object:
            encoded = [str(v).encode("utf-8") for v in values]
            offsets = np.zeros(len(encoded) + 1, dtype=np.int64)
            np.cumsum([len(e) for e in encoded], out=offsets[1:])
            if offsets[-1] > np.iinfo(np.int32).max:
                raise ParameterError(f"metrics column {name!r} holds over 2 GiB of text")
            arrays.append(pa.Array.from_buffers(
                pa.string(), len(encoded),
                [None, pa.py_buffer(offsets.astype(np.int32)), pa.py_buffer(b"".join(encoded))]))
        else:
            data = np.ascontiguousarray(values)
            arrays.append(pa.Array.from_buffers(pa.from_numpy_dtype(data.dtype), len(data),
                                                [None, pa.py_buffer(data)]))
    return pa.Table.from_arrays(arrays, names=list(columns))


def _column_to_numpy(table: Any, name: str) -> np.ndarray:
    """One column of a metrics table (no nulls: :func:`write_chunk` writes none) as NumPy,
    through Python values (``to_numpy`` would import pandas), exact for these types."""
    col = table.column(name)
    if col.null_count:
        raise ParameterError(f"metrics column {name!r} has missing values")
    kind = str(col.type)
    if kind == "string":
        return np.asarray(col.to_pylist(), dtype=object)
    if kind not in _NUMERIC:
        raise ParameterError(f"metrics column {name!r} has the unexpected type {kind}")
    return np.asarray(col.to_pylist(), dtype=_NUMERIC[kind])


def write_chunk(out_dir: Path, chunk: int, columns: dict[str, np.ndarray],
                trajectories: dict[str, np.ndarray], *, identity: dict[str, str]) -> None:
    """Write one finished chunk: trajectories, metrics, then its record (the 'done' mark).

    ``identity`` (the campaign's fingerprint and design digest) goes into the record with
    the row count and the SHA-256 of both data files.
    """
    import pyarrow.parquet as pq

    traj_path, metrics_path, record_path = chunk_paths(out_dir, chunk)
    buf = io.BytesIO()
    np.savez(buf, **trajectories)  # type: ignore[arg-type]
    traj_sha = atomic_write_bytes(traj_path, buf.getvalue(), root=out_dir)
    table = _columns_to_table(columns)
    buf = io.BytesIO()
    pq.write_table(table, buf)
    metrics_sha = atomic_write_bytes(metrics_path, buf.getvalue(), root=out_dir)
    record = {"chunk": chunk, **identity, "rows": int(table.num_rows),
              "sha256": {traj_path.name: traj_sha, metrics_path.name: metrics_sha}}
    atomic_write_text(record_path, json.dumps(record, indent=1), root=out_dir)


@dataclass(frozen=True)
class ChunkCheck:
    """What :func:`verify_chunks` found.

    Attributes
    ----------
    done : frozenset of int
        Chunks whose record and data match this campaign.
    rejected : dict of int to str
        Chunks found but not usable, with the reason (their files were removed).
    """

    done: frozenset[int]
    rejected: dict[int, str] = field(default_factory=dict)


def _chunk_problem(out_dir: Path, chunk: int, identity: dict[str, str], rows: int) -> str | None:
    traj_path, metrics_path, record_path = chunk_paths(out_dir, chunk)
    if not record_path.is_file():
        return "no record (not written by a finished chunk of a campaign)"
    try:
        rec = read_json(record_path)
        digests = dict(rec["sha256"])
        n_rows = int(rec["rows"])
    except (OSError, ValueError, KeyError, TypeError):
        return "unreadable record"
    for key, value in identity.items():
        if rec.get(key) != value:
            return f"written by another campaign ({key} differs)"
    if rec.get("chunk") != chunk or n_rows != rows:
        return f"record of chunk {rec.get('chunk')} with {n_rows} rows, expected {rows}"
    for path in (traj_path, metrics_path):
        if not path.is_file():
            return f"{path.name} is missing"
        if sha256_file(path) != digests.get(path.name):
            return f"{path.name} is damaged (SHA-256 differs from the one recorded)"
    return None


def _chunks_present(out_dir: Path) -> set[int]:
    d = out_dir / "chunks"
    found: set[int] = set()
    if d.is_dir():
        for path in d.iterdir():
            m = _RECORD_RE.match(path.name) or _DATA_RE.match(path.name)
            if m:
                found.add(int(m.groups()[-1] if m.re is _RECORD_RE else m.group(2)))
    return found


def verify_chunks(out_dir: Path, *, identity: dict[str, str], expected_rows: Callable[[int], int],
                  n_chunks: int, remove: bool = True) -> ChunkCheck:
    """The chunks of ``out_dir`` that this campaign wrote, intact.

    Parameters
    ----------
    out_dir : Path
    identity : dict of str to str
        What a chunk's record must hold (fingerprint, design digest).
    expected_rows : callable
        Rows of chunk ``c``.
    n_chunks : int
        Chunks ``0 .. n_chunks - 1`` exist; others are rejected.
    remove : bool
        Delete the files of rejected chunks (only under :func:`campaign_lock`).
    """
    done: set[int] = set()
    rejected: dict[int, str] = {}
    for chunk in sorted(_chunks_present(out_dir)):
        problem = (f"chunk index beyond the campaign's {n_chunks} chunks"
                   if chunk >= n_chunks else
                   _chunk_problem(out_dir, chunk, identity, expected_rows(chunk)))
        if problem is None:
            done.add(chunk)
            continue
        rejected[chunk] = problem
        if remove:
            for path in chunk_paths(out_dir, chunk):
                path.unlink(missing_ok=True)
    return ChunkCheck(done=frozenset(done), rejected=rejected)


def read_metrics(out_dir: Path, chunks: Iterable[int]) -> dict[str, np.ndarray]:
    """The metrics rows of ``chunks`` (verified ones), in chunk order.

    Returns
    -------
    dict of str to ndarray
        String columns are object arrays.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    paths = [chunk_paths(Path(out_dir), c)[1] for c in sorted(chunks)]
    if not paths:
        raise ParameterError(f"{out_dir}: no finished chunk of this campaign")
    # ParquetFile.read, not pq.read_table: the latter imports pandas (for its metadata)
    table = pa.concat_tables([pq.ParquetFile(p).read() for p in paths])
    return {name: _column_to_numpy(table, name) for name in table.column_names}


def read_trajectories(out_dir: Path, chunks: Iterable[int]) -> dict[str, np.ndarray]:
    """The downsampled trajectories of ``chunks`` (verified ones), concatenated in run order."""
    parts = []
    for c in sorted(chunks):
        with np.load(chunk_paths(Path(out_dir), c)[0]) as f:
            parts.append({k: f[k] for k in f.files})
    if not parts:
        raise ParameterError(f"{out_dir}: no finished chunk of this campaign")
    out = {"t": parts[0]["t"], "controllers": parts[0]["controllers"]}
    for key in ("run_index", "theta", "reference", "disturbance"):
        out[key] = np.concatenate([q[key] for q in parts], axis=0)
    for key in ("x", "u", "theta_hat"):
        out[key] = np.concatenate([q[key] for q in parts], axis=1)
    return out
