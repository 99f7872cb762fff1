"""A campaign on an existing Dask cluster (``--scheduler``) equals the local run."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

# They run the compiled simulation kernel: one xdist worker for all (tests/conftest.py).
pytestmark = pytest.mark.kernel

distributed = pytest.importorskip("distributed")


def test_scheduler_run_is_identical_to_the_local_run(
        tmp_path: Path, small_campaign_file: Path, small_local_results) -> None:
    """Oracle: the in-process run of the same file and seed, bit for bit."""
    from adaptive_hinf.campaign import load_results
    from adaptive_hinf.cli._campaign import main

    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  host="127.0.0.1", protocol="tcp://",
                                  dashboard_address=None) as cluster:
        address = cluster.scheduler_address
        assert address.startswith("tcp://127.0.0.1:")
        status = main([str(small_campaign_file), "--out", str(tmp_path / "dask"),
                       "--scheduler", address, "--quiet", "--no-report"])
    assert status == 0
    remote = load_results(tmp_path / "dask")
    local = small_local_results
    assert remote.complete
    for key, values in local.metrics.items():
        if key == "chunk":
            continue
        if values.dtype == object:
            assert list(values) == list(remote.metrics[key]), key
        else:
            np.testing.assert_array_equal(values, remote.metrics[key], err_msg=key)
    for name, wc in local.worst_cases.items():
        assert remote.worst_cases[name].gain == wc.gain
        np.testing.assert_array_equal(remote.worst_cases[name].x, wc.x)


@pytest.mark.slow  # a local cluster of two worker processes, in a subprocess
def test_a_busy_port_8787_does_not_reach_the_terminal(tmp_path: Path,
                                                      small_campaign_file: Path) -> None:
    """The local cluster serves no dashboard; its scheduler's HTTP routes used to take
    port 8787 and, when another cluster or campaign held it, Dask's "Port 8787 is already
    in use" warning reached the user's terminal (it broke the Ctrl-C test's one-line
    check while another campaign ran). Oracle: the CLI's stderr with 8787 held here."""
    import socket
    import subprocess
    import sys

    holder = socket.socket()
    holder.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        holder.bind(("0.0.0.0", 8787))
        holder.listen()
    except OSError:  # held already: the condition of the test
        pass
    try:
        proc = subprocess.run(
            [sys.executable, "-m", "adaptive_hinf", "campaign", str(small_campaign_file),
             "--out", str(tmp_path / "out"), "--workers", "2", "--quiet", "--no-report",
             "--no-worst-case"],
            capture_output=True, text=True, timeout=600, check=False)
    finally:
        holder.close()
    assert proc.returncode == 0, proc.stderr
    assert "8787" not in proc.stderr and "Traceback" not in proc.stderr, proc.stderr


def _trim_threshold() -> str | None:
    import os

    return os.environ.get("MALLOC_TRIM_THRESHOLD_")


@pytest.mark.slow  # starts a local cluster of one worker process
def test_local_workers_keep_glibcs_trim_threshold(monkeypatch: pytest.MonkeyPatch) -> None:
    """Dask's nannies set MALLOC_TRIM_THRESHOLD_=65536 in their workers; the campaign's
    local cluster does not (each freed signal table was handed back to the OS and faulted
    in again: 5 s more system CPU on a 4,000-run campaign). Oracle: the worker's own
    environment, and Dask's setting left as it was for other clusters."""
    import dask

    from adaptive_hinf.campaign.runner import open_executor

    monkeypatch.delenv("MALLOC_TRIM_THRESHOLD_", raising=False)
    before = dict(dask.config.get("distributed.nanny.pre-spawn-environ"))
    with open_executor(n_workers=1) as ex:
        seen = ex.client.run(_trim_threshold)  # type: ignore[attr-defined]
    assert list(seen.values()) == [None]
    assert dask.config.get("distributed.nanny.pre-spawn-environ") == before
