"""A campaign killed with SIGKILL resumes with the same command: every run exactly once,
nothing finished recomputed, results identical to an uninterrupted run."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from adaptive_hinf.campaign import InProcessExecutor, load_campaign, load_results, run_campaign

from .conftest import SMALL_CAMPAIGN, write_campaign

pytest.importorskip("distributed")

RESUME_CAMPAIGN = (SMALL_CAMPAIGN.replace("runs = 12", "runs = 10")
                   .replace("chunk_size = 5", "chunk_size = 1")
                   .replace("t_final = 3.0\ndt = 5e-3", "t_final = 6.0\ndt = 2e-3")
                   .replace('name = "small"', 'name = "resume"'))


def _command(path: Path, out: Path) -> list[str]:
    return [sys.executable, "-m", "adaptive_hinf.cli._campaign", str(path), "--out", str(out),
            "--workers", "1", "--no-worst-case", "--no-report", "--quiet"]


def _finished(out: Path) -> list[Path]:
    """The files of finished chunks: each chunk's record (written last) and its data."""
    d = out / "chunks"
    if not d.is_dir():
        return []
    done = [p.name[len("chunk-"):-len(".json")] for p in d.glob("chunk-*.json")]
    return sorted(p for c in done for p in (d / f"chunk-{c}.json", d / f"traj-{c}.npz",
                                            d / f"metrics-{c}.parquet"))


@pytest.mark.slow
def test_kill_and_resume(tmp_path: Path) -> None:
    path = write_campaign(tmp_path, RESUME_CAMPAIGN, "resume.toml")
    spec = load_campaign(path)
    assert spec.n_chunks == 10 and spec.t_final == 6.0
    out = tmp_path / "out"
    log = tmp_path / "first.log"
    with open(log, "wb") as fh:
        proc = subprocess.Popen(_command(path, out), start_new_session=True,
                                stdout=subprocess.DEVNULL, stderr=fh)
    deadline = time.monotonic() + 120
    try:
        while len(_finished(out)) < 3 * 3 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.02)
    finally:
        exited = proc.poll() is not None
        # SIGKILL the CLI and its worker processes (its own process group), like a power cut
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    assert not exited, f"the campaign ended before the kill: {log.read_text()[-2000:]!r}"
    before = {p.name: (p.stat().st_ino, p.stat().st_mtime_ns) for p in _finished(out)}
    n_before = len(before) // 3
    assert 3 <= n_before < spec.n_chunks, f"kill came too late: {n_before} chunks"
    partial = load_results(out)
    assert not partial.complete

    rerun = subprocess.run(_command(path, out), capture_output=True, text=True, timeout=300,
                           check=False)
    assert rerun.returncode == 0, rerun.stderr
    assert f"{n_before} resumed" in rerun.stdout
    after = {p.name: (p.stat().st_ino, p.stat().st_mtime_ns) for p in _finished(out)}
    for name, stamp in before.items():  # finished chunks were not rewritten
        assert after[name] == stamp, name
    assert not list((out / "chunks").glob(".*.tmp"))

    resumed = load_results(out)
    missing, dup = resumed.missing_or_duplicated()
    assert not missing and not dup
    runs = resumed.metrics["run_index"]
    for name in resumed.controllers:
        ids = np.sort(runs[resumed.metrics["controller"] == name])
        np.testing.assert_array_equal(ids, np.arange(spec.runs))  # each run exactly once

    ref_out = tmp_path / "uninterrupted"
    run_campaign(spec, ref_out, executor=InProcessExecutor())
    ref = load_results(ref_out)
    for key, values in ref.metrics.items():
        if key == "chunk":
            continue
        if values.dtype == object:
            assert list(values) == list(resumed.metrics[key]), key
        else:
            np.testing.assert_array_equal(values, resumed.metrics[key], err_msg=key)
