"""Atomic writes and the verification of finished chunks."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from adaptive_hinf.campaign.store import (
    atomic_write_bytes,
    chunk_paths,
    read_metrics,
    verify_chunks,
    write_chunk,
)

ME = {"fingerprint": "f" * 64, "design_sha256": "d" * 64}


def _columns(n: int) -> dict[str, np.ndarray]:
    return {"run_index": np.arange(n, dtype=np.int64),
            "controller": np.array(["a"] * n, dtype=object), "l2_gain": np.linspace(1, 2, n)}


def test_failed_write_leaves_nothing(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import os

    def broken(*args: object, **kwargs: object) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", broken)
    with pytest.raises(OSError, match="disk full"):
        atomic_write_bytes(tmp_path / "x.bin", b"partial", root=tmp_path)
    assert list(tmp_path.iterdir()) == []


def test_only_verified_chunks_count(tmp_path: Path) -> None:
    """Oracle: the chunk written intact by this campaign is the only one kept."""
    write_chunk(tmp_path, 0, _columns(4), {"t": np.zeros(3)}, identity=ME)
    write_chunk(tmp_path, 1, _columns(3), {"t": np.zeros(3)}, identity=ME)  # wrong rows
    traj2, met2, _ = chunk_paths(tmp_path, 2)
    met2.write_bytes(b"PAR1 truncated")  # no record
    traj2.write_bytes(b"")
    write_chunk(tmp_path, 3, _columns(4), {"t": np.zeros(3)}, identity=ME)
    chunk_paths(tmp_path, 3)[0].unlink()  # metrics without trajectories
    write_chunk(tmp_path, 4, _columns(4), {"t": np.zeros(3)},
                identity={**ME, "fingerprint": "0" * 64})  # another campaign's
    write_chunk(tmp_path, 5, _columns(4), {"t": np.zeros(3)}, identity=ME)
    with open(chunk_paths(tmp_path, 5)[1], "r+b") as fh:  # one flipped byte
        fh.seek(40)
        b = fh.read(1)
        fh.seek(40)
        fh.write(bytes([b[0] ^ 0xFF]))
    check = verify_chunks(tmp_path, identity=ME, expected_rows=lambda c: 4, n_chunks=6)
    assert check.done == {0}
    assert set(check.rejected) == {1, 2, 3, 4, 5}
    assert "another campaign" in check.rejected[4] and "damaged" in check.rejected[5]
    for c in (1, 2, 3, 4, 5):  # rejected files are removed
        assert not any(p.exists() for p in chunk_paths(tmp_path, c))
    m = read_metrics(tmp_path, check.done)
    np.testing.assert_array_equal(m["run_index"], np.arange(4))


def test_metrics_round_trip_is_exact_and_needs_no_pandas(tmp_path: Path) -> None:
    """Oracle: pyarrow's own ``pa.table``/``to_numpy`` path (what the store used before it
    built the arrays from their buffers): the same Parquet bytes and the same columns back;
    and the writing and reading process never imports pandas (about 1 s of CPU)."""
    import subprocess
    import sys

    script = f"""
import io, sys
import numpy as np
import pyarrow as pa, pyarrow.parquet as pq
from pathlib import Path
from adaptive_hinf.campaign.store import write_chunk, read_metrics, chunk_paths
cols = {{"run_index": np.array([3, 1, 2], dtype=np.int64),
        "chunk": np.array([0, 0, 7], dtype=np.int32),
        "controller": np.array(["nominal", "ädaptive ✓ <b>&", ""], dtype=object),
        "l2_gain": np.array([1.5, np.nan, np.inf])}}
out = Path({str(tmp_path)!r})
write_chunk(out, 0, cols, {{"t": np.zeros(2)}}, identity={{"fingerprint": "f"}})
back = read_metrics(out, [0])
print("pandas" in sys.modules)
for k, v in cols.items():
    assert back[k].dtype == v.dtype, k
    assert list(back[k]) == list(v) if v.dtype == object else back[k].tobytes() == v.tobytes(), k
ref = pa.table({{k: pa.array([str(x) for x in v], type=pa.string()) if v.dtype == object
               else pa.array(v) for k, v in cols.items()}})
buf = io.BytesIO()
pq.write_table(ref, buf)
print(chunk_paths(out, 0)[1].read_bytes() == buf.getvalue())
"""
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          check=True)
    assert done.stdout.split() == ["False", "True"]
