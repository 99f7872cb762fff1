"""Every CLI failure a user can cause is one line on stderr with its own exit status, never
a traceback (issue 10, item 9). Driven in subprocesses; exit codes are those documented in
``adaptive_hinf.cli._main``."""

from __future__ import annotations

import errno
import os
import signal
import subprocess
import time
from pathlib import Path

import pytest

from .conftest import CLI, IS_ROOT, campaign_args, one_line_error, run_cli, tiny_campaign


def test_missing_campaign_file(tmp_path: Path) -> None:
    proc = run_cli(*campaign_args(tmp_path / "nope.toml", tmp_path / "out"))
    one_line_error(proc, 66, "nope.toml", "No such file")
    assert not (tmp_path / "out").exists()  # nothing created before the input is read


@pytest.mark.slow  # the CLI in a subprocess (a fresh import each); the fast tier keeps one per kind
def test_campaign_file_is_a_directory(tmp_path: Path) -> None:
    proc = run_cli(*campaign_args(tmp_path, tmp_path / "out"))
    one_line_error(proc, 66, "directory")


@pytest.mark.skipif(IS_ROOT, reason="root reads a file of mode 000")
def test_unreadable_campaign_file(tmp_path: Path) -> None:
    path = tiny_campaign(tmp_path)
    path.chmod(0)
    proc = run_cli(*campaign_args(path, tmp_path / "out"))
    one_line_error(proc, 77, "Permission denied")


@pytest.mark.slow  # the CLI in a subprocess (a fresh import each); the fast tier keeps one per kind
def test_non_utf8_campaign_file(tmp_path: Path) -> None:
    path = tmp_path / "bad.toml"
    path.write_bytes(b'[campaign]\nname = "caf\xe9"\nruns = 2\nseed = 1\n')
    proc = run_cli(*campaign_args(path, tmp_path / "out"))
    one_line_error(proc, 2, "not UTF-8", "0xe9")


@pytest.mark.slow  # the CLI in a subprocess (a fresh import each); the fast tier keeps one per kind
def test_malformed_toml(tmp_path: Path) -> None:
    path = tmp_path / "bad.toml"
    path.write_text("[campaign\nruns = 2\n", encoding="utf-8")
    proc = run_cli(*campaign_args(path, tmp_path / "out"))
    one_line_error(proc, 2, "not valid TOML")


def test_out_is_a_file(tmp_path: Path) -> None:
    target = tmp_path / "file"
    target.write_text("x")
    proc = run_cli(*campaign_args(tiny_campaign(tmp_path), target))
    one_line_error(proc, 73, "not a directory")
    assert target.read_text() == "x"


@pytest.mark.slow  # the CLI in a subprocess (a fresh import each); the fast tier keeps one per kind
def test_out_cannot_be_created(tmp_path: Path) -> None:
    if IS_ROOT:  # root writes anywhere but in /proc
        target = Path("/proc/adaptive-hinf-test/out")
    else:
        locked = tmp_path / "ro"
        locked.mkdir(mode=0o500)
        target = locked / "out"
    proc = run_cli(*campaign_args(tiny_campaign(tmp_path), target))
    one_line_error(proc, 73, "cannot create")


@pytest.mark.skipif(IS_ROOT, reason="root writes into a directory of mode 500")
def test_out_not_writable(tmp_path: Path) -> None:
    target = tmp_path / "ro"
    target.mkdir(mode=0o500)
    proc = run_cli(*campaign_args(tiny_campaign(tmp_path), target))
    one_line_error(proc, 73, "not writable")


@pytest.mark.parametrize("option", [["--workers", "-1"], *(  # one fast, a subprocess each
    pytest.param(o, marks=pytest.mark.slow)
    for o in (["--max-chunks", "-1"], ["--max-chunks", "0"], ["--workers", "two"]))])
def test_bad_counts_are_rejected_by_argparse(tmp_path: Path, option: list[str]) -> None:
    proc = run_cli("campaign", tiny_campaign(tmp_path), "--out", tmp_path / "out", *option)
    assert proc.returncode == 2 and option[0] in proc.stderr, proc.stderr
    assert not (tmp_path / "out").exists()


@pytest.mark.slow  # the CLI in a subprocess (a fresh import each); the fast tier keeps one per kind
def test_bad_scheduler_address(tmp_path: Path) -> None:
    proc = run_cli(*campaign_args(tiny_campaign(tmp_path), tmp_path / "out"),
                   "--scheduler", "not-an-address")
    one_line_error(proc, 2, "--scheduler", "tls://")
    assert not (tmp_path / "out" / "design.json").exists()  # refused before any work


@pytest.mark.slow  # waits out the 10 s connect timeout
def test_unreachable_scheduler_fails_fast(tmp_path: Path) -> None:
    """A closed port: the connect times out (10 s) into exit 69 with the tcp:// warning,
    before the design is built."""
    import socket

    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    proc = run_cli(*campaign_args(tiny_campaign(tmp_path), tmp_path / "out"),
                   "--scheduler", f"tcp://127.0.0.1:{port}", timeout=120)
    one_line_error(proc, 69, "no Dask scheduler answered")
    assert "warning:" in proc.stderr and "tls://" in proc.stderr
    assert not (tmp_path / "out" / "design.json").exists()


def test_busy_out_names_the_holder(tmp_path: Path) -> None:
    from adaptive_hinf.campaign import campaign_lock

    out = tmp_path / "out"
    with campaign_lock(out):
        proc = run_cli(*campaign_args(tiny_campaign(tmp_path), out))
    one_line_error(proc, 75, "in use by another campaign", f"PID {os.getpid()}")
    assert not (out / "campaign.json").exists()


@pytest.mark.kernel  # runs the compiled simulation kernel (tests/conftest.py)
def test_full_disk_is_one_line_and_resumable(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                            monkeypatch: pytest.MonkeyPatch) -> None:
    """ENOSPC on the third chunk write (injected): exit 74, the written chunks kept, and the
    same command then completes."""
    from adaptive_hinf.campaign import load_results, store
    from adaptive_hinf.cli import main

    real = store.atomic_write_bytes
    calls = {"n": 0}

    def full(path: Path, data: bytes, *, root: Path) -> str:
        calls["n"] += 1
        if calls["n"] > 4:  # two chunks (trajectories + metrics each) fit
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))
        return real(path, data, root=root)

    monkeypatch.setattr(store, "atomic_write_bytes", full)
    path, out = tiny_campaign(tmp_path), tmp_path / "out"
    assert main(campaign_args(path, out)) == 74
    err = capsys.readouterr().err
    assert "No space left" in err and "rerun the same command" in err
    assert "Traceback" not in err
    assert len(load_results(out).chunks) == 2
    monkeypatch.setattr(store, "atomic_write_bytes", real)
    assert main(campaign_args(path, out)) == 0
    assert "2 resumed" in capsys.readouterr().out


# a campaign in a subprocess, a local Dask cluster started (about 10 s under load) and torn
# down, then the resume: 20-40 s per case
@pytest.mark.slow
@pytest.mark.parametrize("workers", ["0", "2"])
def test_ctrl_c_ends_cleanly_and_resumes(tmp_path: Path, workers: str) -> None:
    """Ctrl-C after the first chunk, in this process (0) or with two Dask workers (2).

    The SIGINT goes to the whole process group, as a terminal's Ctrl-C does, so the worker
    processes get it too (issue 19: they died with KeyboardInterrupt tracebacks and the
    workers' "cancelled" warnings reached the terminal). Only the one line may show.
    """
    text = (tiny_campaign(tmp_path).read_text().replace("runs = 4", "runs = 40")
            .replace("t_final = 0.5", "t_final = 3.0"))
    path = tiny_campaign(tmp_path, text=text, name="long.toml")
    out = tmp_path / "out"
    args = campaign_args(path, out)
    args[args.index("--workers") + 1] = workers
    proc = subprocess.Popen([*CLI, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)
    deadline = time.monotonic() + 240
    while (not list((out / "chunks").glob("chunk-*.json")) if (out / "chunks").is_dir()
           else True) and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    assert proc.poll() is None, proc.communicate()
    os.killpg(proc.pid, signal.SIGINT)  # the process group: the CLI and its workers
    _, err = proc.communicate(timeout=120)
    assert "Traceback" not in err, err
    assert proc.returncode == 130, err
    lines = [ln for ln in err.splitlines()
             if ln.strip() and not ln.startswith("numba is compiling")]  # a cold cache
    assert lines == ["adaptive-hinf campaign: interrupted; resume with the same command"], err
    rerun = run_cli(*campaign_args(path, out))
    assert rerun.returncode == 0, rerun.stderr
    assert "resumed" in rerun.stdout
    # A Dask worker interrupted mid-write may leave its temporary behind it (it can outlive
    # the CLI by a moment); the next run, holding the lock, removes those of dead processes.
    assert not list(out.rglob(".*.tmp"))


@pytest.mark.skipif(not hasattr(signal, "pthread_sigmask"), reason="POSIX signal masks")
def test_local_workers_are_started_with_sigint_blocked() -> None:
    """The mechanism of the Ctrl-C test above, without a cluster: a thread started while
    the local cluster starts, and a process it spawns, have SIGINT blocked, even after the
    thread starts multiprocessing's resource tracker (which unblocks SIGINT in the thread
    that starts it); this thread's mask is restored."""
    import multiprocessing
    import sys
    import threading

    from adaptive_hinf.campaign.runner import _workers_ignore_sigint

    probe = ("import signal, sys; "
             "sys.stdout.write(str(signal.SIGINT in signal.pthread_sigmask(signal.SIG_BLOCK, [])))")
    seen: dict[str, object] = {}

    def spawner() -> None:
        multiprocessing.get_context("spawn").Lock()  # may start the resource tracker
        seen["thread"] = signal.SIGINT in signal.pthread_sigmask(signal.SIG_BLOCK, [])
        seen["child"] = subprocess.run([sys.executable, "-c", probe], capture_output=True,
                                       text=True, check=True, timeout=60).stdout

    before = signal.pthread_sigmask(signal.SIG_BLOCK, [])
    with _workers_ignore_sigint():
        thread = threading.Thread(target=spawner)
        thread.start()
        thread.join()
    assert seen == {"thread": True, "child": "True"}
    assert signal.pthread_sigmask(signal.SIG_BLOCK, []) == before
