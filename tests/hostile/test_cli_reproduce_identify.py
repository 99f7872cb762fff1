"""``reproduce`` and ``identify`` under hostile paths and files: one line, its exit status.

Issue 10, item 9: ``--out`` that is a file or cannot be written, ``--output`` into a missing
directory, a non-UTF-8 CSV, a directory given as DATA. Each is checked before any
computation (``reproduce`` would otherwise find out after a minute of work). Driven in
subprocesses (``run_cli`` asserts that no traceback reached stderr); the exit statuses are
those documented in ``adaptive_hinf.cli._main``.
"""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

from .conftest import IS_ROOT, one_line_error, run_cli

#: A valid header and two rows: enough to get past the reader when the test is about paths.
CSV = "t,phi,r,theta_tr\n0,0,0,5\n0.01,0,0,5\n"


def _identify(data: Path, *extra: str | Path) -> subprocess.CompletedProcess[str]:
    return run_cli("identify", data, "--noise-phi", "0.05", "--noise-r", "0.1", *extra,
                   timeout=120)


# --- reproduce: --out ----------------------------------------------------------------------

def test_reproduce_out_is_a_file(tmp_path: Path) -> None:
    target = tmp_path / "file"
    target.write_text("x")
    proc = run_cli("reproduce", "--out", target, "-q", timeout=120)
    one_line_error(proc, 73, "--out", "not a directory")
    assert target.read_text() == "x"
    assert proc.stdout == ""  # refused before any work: no design was printed


@pytest.mark.slow  # the CLI in a subprocess; the fast tier keeps one per command
def test_reproduce_out_cannot_be_created(tmp_path: Path) -> None:
    if IS_ROOT:  # root writes anywhere but in /proc
        target = Path("/proc/adaptive-hinf-test/out")
    else:
        locked = tmp_path / "ro"
        locked.mkdir(mode=0o500)
        target = locked / "out"
    proc = run_cli("reproduce", "--out", target, "-q", timeout=120)
    one_line_error(proc, 73, "--out", "cannot create")
    assert proc.stdout == ""


@pytest.mark.skipif(IS_ROOT, reason="root writes into a directory of mode 500")
def test_reproduce_out_not_writable(tmp_path: Path) -> None:
    target = tmp_path / "ro"
    target.mkdir(mode=0o500)
    proc = run_cli("reproduce", "--out", target, "-q", timeout=120)
    one_line_error(proc, 73, "not writable")
    assert proc.stdout == ""


# --- identify: DATA and --output -----------------------------------------------------------

def test_identify_output_in_a_missing_directory(tmp_path: Path) -> None:
    data = tmp_path / "d.csv"
    data.write_text(CSV, encoding="utf-8")
    out = tmp_path / "missing" / "r.json"
    proc = _identify(data, "--output", out)
    one_line_error(proc, 73, "--output", "does not exist")
    assert proc.stdout == ""  # refused before the identification, not after it
    assert not out.parent.exists()


@pytest.mark.slow  # the CLI in a subprocess; the fast tier keeps one per command
def test_identify_output_is_a_directory(tmp_path: Path) -> None:
    data = tmp_path / "d.csv"
    data.write_text(CSV, encoding="utf-8")
    proc = _identify(data, "--output", tmp_path)
    one_line_error(proc, 73, "--output", "is a directory")


@pytest.mark.skipif(IS_ROOT, reason="root writes into a directory of mode 500")
def test_identify_output_not_writable(tmp_path: Path) -> None:
    data = tmp_path / "d.csv"
    data.write_text(CSV, encoding="utf-8")
    locked = tmp_path / "ro"
    locked.mkdir(mode=0o500)
    proc = _identify(data, "--output", locked / "r.json")
    one_line_error(proc, 73, "not writable")


@pytest.mark.slow  # the CLI in a subprocess; the fast tier keeps one per command
def test_identify_non_utf8_csv(tmp_path: Path) -> None:
    data = tmp_path / "d.csv"
    data.write_bytes(b"t,phi,r,theta_tr\n0,0,0,5\n# caf\xe9\n")
    proc = _identify(data)
    one_line_error(proc, 2, "not UTF-8", "0xe9")


@pytest.mark.slow  # the CLI in a subprocess; the fast tier keeps one per command
def test_identify_data_is_a_directory(tmp_path: Path) -> None:
    proc = _identify(tmp_path)
    one_line_error(proc, 66, str(tmp_path))


@pytest.mark.slow  # the CLI in a subprocess; the fast tier keeps one per command
def test_identify_missing_data(tmp_path: Path) -> None:
    proc = _identify(tmp_path / "nope.csv")
    one_line_error(proc, 66, "nope.csv", "No such file")


@pytest.mark.skipif(IS_ROOT, reason="root reads a file of mode 000")
def test_identify_unreadable_data(tmp_path: Path) -> None:
    data = tmp_path / "d.csv"
    data.write_text(CSV, encoding="utf-8")
    data.chmod(0)
    proc = _identify(data)
    one_line_error(proc, 77, "Permission denied")
