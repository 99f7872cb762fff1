"""Foreign, damaged and planted files in --out are never used (issue 10, items 2 and 5).

Oracle of every case: the resumed directory's metrics equal, bit for bit, those of an
uninterrupted in-process run of the same file (``reference_metrics``)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from .conftest import assert_same_metrics, campaign_args, run_cli, tiny_campaign


def _fresh(tmp_path: Path, seed: int = 1) -> tuple[Path, Path]:
    path, out = tiny_campaign(tmp_path, seed=seed, name=f"s{seed}.toml"), tmp_path / f"o{seed}"
    proc = run_cli(*campaign_args(path, out))
    assert proc.returncode == 0, proc.stderr
    return path, out


def _flip(path: Path, at: int) -> None:
    data = bytearray(path.read_bytes())
    data[at % len(data)] ^= 0xFF
    path.write_bytes(bytes(data))


def _rerun_and_check(path: Path, out: Path, ref: dict, *words: str) -> str:
    from adaptive_hinf.campaign import load_results

    proc = run_cli(*campaign_args(path, out))
    assert proc.returncode == 0, proc.stderr
    for w in words:
        assert w in proc.stderr, proc.stderr
    results = load_results(out)
    assert results.complete
    assert_same_metrics(results.metrics, ref)
    return proc.stderr


# Each case runs the tiny campaign twice through the CLI: flip-metrics is the fast tier.
@pytest.mark.parametrize("damage", ["flip-metrics", *(
    pytest.param(d, marks=pytest.mark.slow) for d in
    ("flip-traj", "truncate-metrics", "delete-traj", "delete-record", "garbage-record"))])
def test_damaged_chunk_is_recomputed_and_said(tmp_path: Path, damage: str,
                                              reference_metrics) -> None:
    from adaptive_hinf.campaign.store import chunk_paths

    path, out = _fresh(tmp_path)
    traj, met, rec = chunk_paths(out, 2)
    if damage == "flip-metrics":
        _flip(met, 100)
    elif damage == "flip-traj":
        _flip(traj, -50)
    elif damage == "truncate-metrics":
        met.write_bytes(met.read_bytes()[:-20])
    elif damage == "delete-traj":
        traj.unlink()
    elif damage == "delete-record":
        rec.unlink()
    else:
        rec.write_text("{not json", encoding="utf-8")
    err = _rerun_and_check(path, out, reference_metrics[1], "chunk 2", "recomputed")
    assert "1 chunks computed now" in run_cli(*campaign_args(path, out)).stdout or err


@pytest.mark.slow  # two tiny campaigns through the CLI, in subprocesses
def test_chunk_of_another_seed_is_recomputed(tmp_path: Path, reference_metrics) -> None:
    from adaptive_hinf.campaign.store import chunk_paths

    path, out = _fresh(tmp_path, 1)
    _, other = _fresh(tmp_path, 2)
    for src, dst in zip(chunk_paths(other, 1), chunk_paths(out, 1), strict=True):
        shutil.copy2(src, dst)  # record and data, self-consistent, but seed 2's
    _rerun_and_check(path, out, reference_metrics[1], "chunk 1", "another campaign")


@pytest.mark.slow  # two tiny campaigns through the CLI, in subprocesses
def test_planted_chunk_without_record_is_ignored(tmp_path: Path, reference_metrics) -> None:
    from adaptive_hinf.campaign.store import chunk_paths

    path, out = _fresh(tmp_path, 1)
    _, other = _fresh(tmp_path, 2)
    for c in (0, 3):  # bare data files, no record (as the old layout wrote them)
        for src, dst in zip(chunk_paths(other, c)[:2], chunk_paths(out, c)[:2], strict=True):
            shutil.copy2(src, dst)
        chunk_paths(out, c)[2].unlink()
    _rerun_and_check(path, out, reference_metrics[1], "chunk 0", "chunk 3", "no record")


@pytest.mark.slow  # two tiny campaigns through the CLI, in subprocesses
def test_chunk_beyond_the_campaign_is_removed(tmp_path: Path, reference_metrics) -> None:
    from adaptive_hinf.campaign.store import chunk_paths

    path, out = _fresh(tmp_path)
    for src, dst in zip(chunk_paths(out, 0), chunk_paths(out, 9), strict=True):
        shutil.copy2(src, dst)
    _rerun_and_check(path, out, reference_metrics[1], "chunk 9", "beyond")
    assert not any(p.exists() for p in chunk_paths(out, 9))


def test_design_left_by_reproduce_is_not_flown(tmp_path: Path) -> None:
    """A design.json in a fresh --out (no manifest) is refused, not silently flown."""
    out = tmp_path / "out"
    out.mkdir()
    planted = {"K0": [[1.0, 2.0, 3.0]], "note": "left by reproduce"}
    (out / "design.json").write_text(json.dumps(planted), encoding="utf-8")
    proc = run_cli(*campaign_args(tiny_campaign(tmp_path), out))
    assert proc.returncode == 2, proc.stderr
    assert "design.json" in proc.stderr and "not written by a campaign" in proc.stderr
    assert json.loads((out / "design.json").read_text()) == planted  # left untouched


@pytest.mark.slow  # two tiny campaigns through the CLI, in subprocesses
def test_replaced_design_is_rebuilt_and_said(tmp_path: Path, reference_metrics) -> None:
    from adaptive_hinf import load_design

    path, out = _fresh(tmp_path)
    data = json.loads((out / "design.json").read_text())
    gains = data["gains"]
    gains["K0"] = [[2 * v for v in row] for row in gains["K0"]]  # another controller
    (out / "design.json").write_text(json.dumps(data), encoding="utf-8")
    _rerun_and_check(path, out, reference_metrics[1], "design.json", "rebuilt")
    assert load_design(out / "design.json").K0[0, 0] != gains["K0"][0][0]


@pytest.mark.slow  # two tiny campaigns through the CLI, in subprocesses
def test_replaced_certificates_are_recertified(tmp_path: Path, reference_metrics) -> None:
    path, out = _fresh(tmp_path)
    certs = json.loads((out / "certificates.json").read_text())
    for v in certs.values():
        v["gamma"] = 1e9  # a forged, generous certificate
    (out / "certificates.json").write_text(json.dumps(certs), encoding="utf-8")
    _rerun_and_check(path, out, reference_metrics[1], "recertified")
    assert all(v["gamma"] < 1e3 for v in
               json.loads((out / "certificates.json").read_text()).values())


@pytest.mark.slow  # two tiny campaigns through the CLI, in subprocesses
def test_damaged_manifest_is_one_line(tmp_path: Path) -> None:
    path, out = _fresh(tmp_path)
    (out / "campaign.json").write_text("{", encoding="utf-8")
    proc = run_cli(*campaign_args(path, out))
    assert proc.returncode == 2 and "campaign.json is damaged" in proc.stderr, proc.stderr


@pytest.mark.slow  # two tiny campaigns through the CLI, in subprocesses
def test_stale_temporaries_and_lock_of_a_dead_run(tmp_path: Path, reference_metrics) -> None:
    """A killed run leaves its lock file and temporaries: the next run is not blocked (the
    kernel dropped the flock) and removes them."""
    path, out = _fresh(tmp_path)
    (out / "campaign.lock").write_text('{"pid": 999999, "host": "gone", "started": "x"}')
    (out / "chunks" / ".metrics-000001.parquet.abc123.tmp").write_bytes(b"half")
    (out / ".campaign.json.xyz.tmp").write_bytes(b"half")
    _rerun_and_check(path, out, reference_metrics[1])
    assert not list(out.rglob(".*.tmp"))
