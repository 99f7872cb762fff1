r"""The on-disk layout of a campaign, written atomically.

::

    OUT/
      campaign.json               manifest: fingerprint, normalised settings, the TOML text
      design.json                 the design flown (exact floats; reused on resume)
      certificates.json           certified γ per controller
      chunks/traj-000012.npz      downsampled trajectories of chunk 12 (float32 arrays)
      chunks/metrics-000012.parquet   one row per (run, controller); written last
      worst_case/<controller>.json    the worst-case search of one controller (+ .npz)
      report.html

Every file is written to a temporary name in the same directory, flushed and
``fsync``-ed, then moved into place with :func:`os.replace` (atomic on POSIX), and the
directory is ``fsync``-ed. A chunk counts as finished when its metrics file exists and holds
the expected rows; its trajectories are written before it. A campaign killed at any
instant (``kill -9``, power loss) therefore leaves only whole chunks, plus temporary files
that :func:`clean_temporaries` removes, and resuming recomputes exactly the missing chunks.
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from .._atomic import atomic_write as atomic_write
from .._atomic import atomic_write_text as atomic_write_text
from .._atomic import remove_stale_temporaries
from .._exceptions import ParameterError

__all__ = [
    "atomic_write",
    "atomic_write_text",
    "chunk_paths",
    "clean_temporaries",
    "finished_chunks",
    "read_json",
    "read_metrics",
    "read_trajectories",
    "write_chunk",
]

_METRICS_RE = re.compile(r"^metrics-(\d{6})\.parquet$")


def read_json(path: Path) -> Any:
    """Read a JSON file."""
    return json.loads(path.read_text(encoding="utf-8"))


def clean_temporaries(directory: Path) -> int:
    """Remove temporary files left by interrupted writes of dead processes; returns how many.

    Only :mod:`adaptive_hinf._atomic`'s own ``.NAME.<pid>.<token>.tmp`` files whose process
    no longer runs are removed, never a live run's.
    """
    return len(remove_stale_temporaries(directory))


def chunk_paths(out_dir: Path, chunk: int) -> tuple[Path, Path]:
    """``(trajectories, metrics)`` paths of chunk ``chunk``."""
    d = out_dir / "chunks"
    return d / f"traj-{chunk:06d}.npz", d / f"metrics-{chunk:06d}.parquet"


def _columns_to_table(columns: dict[str, np.ndarray]) -> Any:
    import pyarrow as pa

    arrays = {}
    for name, values in columns.items():
        if values.dtype == object:
            arrays[name] = pa.array([str(v) for v in values], type=pa.string())
        else:
            arrays[name] = pa.array(values)
    return pa.table(arrays)


def write_chunk(out_dir: Path, chunk: int, columns: dict[str, np.ndarray],
                trajectories: dict[str, np.ndarray]) -> None:
    """Write one finished chunk: trajectories first, then the metrics (the 'done' mark)."""
    import pyarrow.parquet as pq

    traj_path, metrics_path = chunk_paths(out_dir, chunk)

    def write_npz(tmp: Path) -> None:
        with open(tmp, "wb") as fh:
            np.savez(fh, **trajectories)  # type: ignore[arg-type]

    atomic_write(traj_path, write_npz)
    table = _columns_to_table(columns)
    atomic_write(metrics_path, lambda tmp: pq.write_table(table, tmp))


def finished_chunks(out_dir: Path, expected_rows: Callable[[int], int]) -> set[int]:
    """Chunks whose metrics file exists, is readable and has ``expected_rows(chunk)`` rows.

    A metrics file that is unreadable or has the wrong number of rows is removed (it cannot
    come from an atomic write of this campaign, but a user may have copied files around).
    """
    import pyarrow.parquet as pq

    d = out_dir / "chunks"
    done: set[int] = set()
    if not d.is_dir():
        return done
    for path in d.iterdir():
        match = _METRICS_RE.match(path.name)
        if not match:
            continue
        chunk = int(match.group(1))
        traj_path, _ = chunk_paths(out_dir, chunk)
        try:
            rows = pq.read_metadata(path).num_rows
        except Exception:  # any unreadable file is recomputed
            rows = -1
        if rows != expected_rows(chunk) or not traj_path.is_file():
            path.unlink(missing_ok=True)
            continue
        done.add(chunk)
    return done


def read_metrics(out_dir: Path) -> dict[str, np.ndarray]:
    """All metrics rows, sorted by run index then controller order of the chunk files.

    Returns
    -------
    dict of str to ndarray
        String columns are object arrays.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    d = Path(out_dir) / "chunks"
    paths = sorted(p for p in d.glob("metrics-*.parquet") if _METRICS_RE.match(p.name))
    if not paths:
        raise ParameterError(f"{out_dir}: no finished chunk (chunks/metrics-*.parquet)")
    table = pa.concat_tables([pq.read_table(p) for p in paths])
    out: dict[str, np.ndarray] = {}
    for name in table.column_names:
        col = table.column(name)
        if pa.types.is_string(col.type):
            out[name] = np.asarray(col.to_pylist(), dtype=object)
        else:
            out[name] = col.to_numpy()
    return out


def read_trajectories(out_dir: Path) -> dict[str, np.ndarray]:
    """The downsampled trajectories of all finished chunks, concatenated in run order."""
    d = Path(out_dir) / "chunks"
    paths = sorted(d.glob("traj-*.npz"))
    finished = {p.name[len("metrics-"):-len(".parquet")] for p in d.glob("metrics-*.parquet")}
    parts = []
    for p in paths:
        if p.name[len("traj-"):-len(".npz")] in finished:
            with np.load(p) as f:
                parts.append({k: f[k] for k in f.files})
    if not parts:
        raise ParameterError(f"{out_dir}: no finished chunk")
    out = {"t": parts[0]["t"], "controllers": parts[0]["controllers"]}
    for key in ("run_index", "theta", "reference", "disturbance"):
        out[key] = np.concatenate([q[key] for q in parts], axis=0)
    for key in ("x", "u", "theta_hat"):
        out[key] = np.concatenate([q[key] for q in parts], axis=1)
    return out
