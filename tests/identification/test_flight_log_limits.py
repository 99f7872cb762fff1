"""Issue 19 (hostile inputs): the flight-log readers take their file as the CSV and
Parquet readers do, through ``_input_files`` (regular files only, at most
``MAX_LOG_BYTES``, checked before a byte is parsed), and a foreign, empty, corrupt or
truncated file is one line, never pymavlink's or pyulog's own output.

Oracles: the documented exception classes and exit statuses (66 for an input that is not
a regular file or is missing, 2 for bad input), exactly one line on stderr, no output
file, and a timeout (a FIFO that blocked would fail the test, not hang it).
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from synthetic_flight import write_flight, write_flight_dataflash, write_flight_tlog

from adaptive_hinf import ParameterError
from adaptive_hinf._input_files import NotARegularFileError
from adaptive_hinf.identification import (
    ARDUPILOT_YAW_FIELDS,
    MAVLINK_YAW_FIELDS,
    PX4_YAW_FIELDS,
    read_dataflash,
    read_tlog,
    read_ulog,
)

MODEL = ["--output-signal", "r", "--term", "r[k-1]", "--term", "u[k-2]", "--term", "1"]
#: suffix -> (optional module, writer, reader, its fields, the CLI options)
FORMATS = {
    ".ulg": ("pyulog", write_flight, read_ulog, PX4_YAW_FIELDS,
             ["--px4-yaw", "--dt", "0.005", *MODEL]),
    ".bin": ("pymavlink", write_flight_dataflash, read_dataflash, ARDUPILOT_YAW_FIELDS,
             ["--ardupilot-yaw", "--dt", "0.005", *MODEL]),
    ".tlog": ("pymavlink", write_flight_tlog, read_tlog, MAVLINK_YAW_FIELDS,
              ["--ardupilot-yaw", "--signal", "u=ACTUATOR_CONTROL_TARGET.controls[2]",
               "--dt", "0.005", *MODEL]),
}
KINDS = {".ulg": "ULog", ".bin": "DataFlash .bin", ".tlog": "MAVLink .tlog"}


@pytest.fixture(scope="module", params=list(FORMATS))
def fmt(request, tmp_path_factory):
    """(suffix, a valid short flight log of that format)."""
    module, write, *_ = FORMATS[request.param]
    pytest.importorskip(module, reason=f"{request.param} needs the optional {module}")
    return request.param, write(tmp_path_factory.mktemp("log") / f"flight{request.param}",
                                duration=8.0, disarmed_s=2.0)


@contextlib.contextmanager
def _deadline(seconds: int = 30):
    """Fail (TimeoutError) instead of hanging if the body blocks, e.g. opening a FIFO."""
    def expire(*_):
        raise TimeoutError(f"still blocked after {seconds} s")

    old = signal.signal(signal.SIGALRM, expire)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


def _read(suffix: str, path: Path):
    _, _, read, fields, _ = FORMATS[suffix]
    with _deadline():
        return read(path, fields)


def _cli(suffix: str, path: Path, out: Path, capfd) -> tuple[int, list[str]]:
    """``identify PATH`` in this process; (exit status, the lines on stderr, fd level:
    a C extension's prints count too). Nothing may be written to ``--output``."""
    from adaptive_hinf.cli import main

    with _deadline():
        code = main(["identify", str(path), *FORMATS[suffix][4], "--output", str(out)])
    err = capfd.readouterr().err
    assert "Traceback" not in err, err
    assert not out.exists()
    return code, err.strip().splitlines()


def _specials(tmp_path: Path, suffix: str) -> dict[str, Path]:
    os.mkfifo(tmp_path / f"pipe{suffix}")
    os.symlink(tmp_path / f"pipe{suffix}", tmp_path / f"link{suffix}")
    paths = {"fifo": tmp_path / f"pipe{suffix}", "link to a fifo": tmp_path / f"link{suffix}"}
    if Path("/dev/zero").exists():
        os.symlink("/dev/zero", tmp_path / f"zero{suffix}")  # the reader picks by suffix
        paths["/dev/zero"] = tmp_path / f"zero{suffix}"
    return paths


def test_a_special_file_is_refused_without_blocking(fmt, tmp_path, capfd):
    suffix, _ = fmt
    for name, path in _specials(tmp_path, suffix).items():
        with pytest.raises(NotARegularFileError, match=f"not a {KINDS[suffix]} file"):
            _read(suffix, path)
        code, err = _cli(suffix, path, tmp_path / "out.json", capfd)
        assert code == 66 and len(err) == 1, (name, code, err)
        assert "FIFO" in err[0] or "device" in err[0], err[0]


def test_a_directory_or_a_missing_file_exits_66(fmt, tmp_path, capfd):
    suffix, _ = fmt
    folder = tmp_path / f"dir{suffix}"
    folder.mkdir()
    for path, words in ((folder, "directory"), (tmp_path / f"missing{suffix}", "No such")):
        with pytest.raises(OSError, match=words):
            _read(suffix, path)
        code, err = _cli(suffix, path, tmp_path / "out.json", capfd)
        assert code == 66 and len(err) == 1 and words in err[0], (code, err)


def test_a_fifo_does_not_hang_the_cli(fmt, tmp_path):
    """The same in a fresh interpreter killed after a timeout (a hang in C code would
    not see the alarm of :func:`_deadline`)."""
    suffix, _ = fmt
    os.mkfifo(tmp_path / f"pipe{suffix}")
    proc = subprocess.run(
        [sys.executable, "-c", "import sys; from adaptive_hinf.cli import main; "
         "sys.exit(main())", "identify", str(tmp_path / f"pipe{suffix}"),
         *FORMATS[suffix][4], "--output", str(tmp_path / "out.json")],
        capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 66, proc.stderr
    assert proc.stderr.count("\n") == 1 and "FIFO" in proc.stderr, proc.stderr
    assert not (tmp_path / "out.json").exists()


def test_a_log_over_the_limit_is_refused_before_it_is_parsed(fmt, tmp_path, monkeypatch,
                                                             capfd):
    """The limit is ``MAX_LOG_BYTES`` (512 MiB), made the file's size minus one here:
    refused, naming the size; at exactly its size the same file reads."""
    import adaptive_hinf._input_files as input_files

    suffix, path = fmt
    size = path.stat().st_size
    monkeypatch.setattr(input_files, "MAX_LOG_BYTES", size - 1)
    with pytest.raises(ParameterError, match=f"{size:,} bytes, more than the {size - 1:,} "
                                             f"a {KINDS[suffix]} file may have"):
        _read(suffix, path)
    code, err = _cli(suffix, path, tmp_path / "out.json", capfd)
    assert code == 2 and len(err) == 1 and f"{size:,} bytes" in err[0], (code, err)
    monkeypatch.setattr(input_files, "MAX_LOG_BYTES", size)
    assert _read(suffix, path).signals["r"][0].size > 1000


def _foreign(path: Path) -> dict[str, tuple[bytes, str]]:
    """Bad contents and what the one line must say."""
    import numpy as np

    raw = path.read_bytes()
    noise = np.random.default_rng(7).integers(0, 256, 4096, dtype=np.uint8).tobytes()
    return {
        "empty": (b"", r"the file is empty \(0 bytes\)"),
        "random bytes": (noise, "not a"),
        "a CSV renamed": (b"t,r,u\n0,0.1,0.2\n0.005,0.1,0.2\n", "not a"),
        "cut mid-message": (raw[: len(raw) // 3 + 5], "truncated|not a"),
        "cut in the header": (raw[:5], "truncated|not a"),
        "garbage inside": (raw[: len(raw) // 2] + noise[:40] + raw[len(raw) // 2:],
                           "truncated|not a|corrupt"),
    }


def test_a_foreign_empty_or_truncated_log_is_one_line(fmt, tmp_path, capfd):
    """Before: pymavlink printed a 'bad header' line on stderr for each byte of a
    foreign .bin and the reader went on; a zero-byte .tlog read as 'no message of system
    1'. Each case is now a ParameterError before the third-party parser sees it, with
    nothing on stderr."""
    suffix, path = fmt
    for name, (raw, words) in _foreign(path).items():
        bad = tmp_path / f"bad{suffix}"
        bad.write_bytes(raw)
        with pytest.raises(ParameterError, match=words):
            _read(suffix, bad)
        assert capfd.readouterr().err == "", name  # nothing from pymavlink or pyulog
        code, err = _cli(suffix, bad, tmp_path / "out.json", capfd)
        assert code == 2 and len(err) == 1, (name, code, err)


def test_dataflash_framing_errors_name_the_byte(tmp_path):
    """Oracle: the byte offsets built by hand into the files."""
    pytest.importorskip("pymavlink")
    from dataflash_writer import _fmt

    fmt = _fmt(128, 89, "FMT", "BBnNZ", "Type,Length,Name,Format,Columns")
    cases = {
        # a message of a type no FMT defined, right after the FMT of FMT
        "undefined": (fmt + b"\xa3\x95\x81" + bytes(8),
                      "a message of type 129 that no FMT message defines at byte 89"),
        # a FMT giving a type a length shorter than its own header
        "short": (fmt + _fmt(130, 2, "RATE", "Q", "TimeUS"), "a length of 2"),
        "cut header": (fmt + b"\xa3\x95", "2 byte(s) at the end form no message"),
        "not a header": (fmt + bytes(4), "no message at byte 89"),
    }
    for raw, words in cases.values():
        path = tmp_path / "x.bin"
        path.write_bytes(raw)
        with pytest.raises(ParameterError, match=words.replace("(", r"\(").replace(")", r"\)")):
            read_dataflash(path, ARDUPILOT_YAW_FIELDS)


def test_a_tlog_of_types_not_asked_for_is_not_kept(tmp_path):
    """A MAVLink 2 frame drops its payload's trailing zeros: a 21-byte FILE_TRANSFER_
    PROTOCOL frame decodes to 254 numbers. The reader kept every number of every type
    (some 40 bytes each as a Python float, some 8 MB for these 1,000 frames of 21 kB);
    a type not asked for now keeps its log time only. Oracle: the peak of traced memory
    against that count, and the signal asked for read back exactly."""
    pytest.importorskip("pymavlink")
    import tracemalloc

    from tlog_writer import write_tlog

    rows = [(1.7e9 + 1e-3 * k, 1, 1, "file_transfer_protocol",
             {"target_network": 0, "target_system": 0, "target_component": 0,
              "payload": [0] * 251}) for k in range(1000)]
    rows += [(1.7e9 + 2 + 1e-2 * k, 1, 1, "attitude",
              {"time_boot_ms": 10 * k, "roll": 0.0, "pitch": 0.0, "yaw": 0.5 * k,
               "rollspeed": 0.0, "pitchspeed": 0.0, "yawspeed": 0.0}) for k in range(10)]
    path = write_tlog(tmp_path / "ftp.tlog", rows)
    assert path.stat().st_size < 22_000
    read_tlog(path, {"psi": "ATTITUDE.yaw"})  # pymavlink's imports and caches, once
    tracemalloc.start()
    try:
        log = read_tlog(path, {"psi": "ATTITUDE.yaw"})
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert log.signals["psi"][1].tolist() == [0.5 * k for k in range(10)]
    assert peak < 3 * 2**20, peak  # 254,000 floats kept would be over 8 MB


def test_a_model_toml_goes_through_the_same_checks(tmp_path, monkeypatch):
    """``identify --model MODEL.toml`` read the file with ``read_text``: a FIFO blocked
    (the subprocess below timed out). Now a FIFO is exit 66 at once and a file over
    ``MAX_MODEL_BYTES`` (made 50 here) a ParameterError before it is read."""
    import adaptive_hinf.identification._pipeline as pipeline
    from adaptive_hinf.identification import LogIdentificationSpec

    os.mkfifo(tmp_path / "m.toml")
    with pytest.raises(NotARegularFileError, match="not a model TOML file"), _deadline():
        LogIdentificationSpec.from_toml(tmp_path / "m.toml")
    data = tmp_path / "d.csv"
    data.write_text("t,r,u\n0,0,0\n1,1,1\n")
    proc = subprocess.run(
        [sys.executable, "-c", "import sys; from adaptive_hinf.cli import main; "
         "sys.exit(main())", "identify", str(data), "--model", str(tmp_path / "m.toml")],
        capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 66 and proc.stderr.count("\n") == 1, proc.stderr
    assert "FIFO" in proc.stderr and "Traceback" not in proc.stderr
    big = tmp_path / "big.toml"
    big.write_text("[model]\noutput = 'r'\nterms = ['r[k-1]']\n# " + "x" * 40 + "\n")
    monkeypatch.setattr(pipeline, "MAX_MODEL_BYTES", 50)
    with pytest.raises(ParameterError, match=f"{big.stat().st_size:,} bytes, more than the "
                                             "50 a model TOML file may have"):
        LogIdentificationSpec.from_toml(big)
