"""kill -9 at a random point, then the same command: no lock left behind, every run exactly
once, results bit-identical to an uninterrupted run (oracle: ``reference_metrics``)."""

from __future__ import annotations

import os
import signal
import subprocess
import time
from pathlib import Path

import pytest

from .conftest import CLI, assert_same_metrics, campaign_args, run_cli, tiny_campaign


@pytest.mark.slow
@pytest.mark.parametrize("records", [0, 1, 3])
def test_kill_9_then_resume(tmp_path: Path, records: int, reference_metrics) -> None:
    from adaptive_hinf.campaign import load_results

    path, out = tiny_campaign(tmp_path), tmp_path / "out"
    proc = subprocess.Popen([*CLI, *campaign_args(path, out)], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    while proc.poll() is None and time.monotonic() < deadline:
        d = out / "chunks"
        if (records == 0 and (out / "campaign.json").exists()) or (
                d.is_dir() and len(list(d.glob("chunk-*.json"))) >= records > 0):
            break
        time.sleep(0.01)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)
    rerun = run_cli(*campaign_args(path, out))
    assert rerun.returncode == 0, rerun.stderr
    results = load_results(out)
    assert results.complete
    assert_same_metrics(results.metrics, reference_metrics[1])
    assert not list(out.rglob(".*.tmp"))
