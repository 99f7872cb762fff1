"""Issue 19, item 5: limits and one-line errors at every boundary (second hostile round).

Each case used to end in an internal error (exit 70), a hang, or a silent acceptance.
Oracle: the documented exit status (2, bad input) with exactly one ``error:`` line
naming the problem, no traceback, within a timeout (a hang fails the test).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from adaptive_hinf import ParameterError, load_design, save_design
from adaptive_hinf.workflows import paper_design

from .conftest import one_line_error, run_cli, tiny_campaign


@pytest.fixture(scope="module")
def design_json(tmp_path_factory) -> dict:
    path = tmp_path_factory.mktemp("d") / "design.json"
    save_design(paper_design(gains="published"), path)
    return json.loads(path.read_text())


def _write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def _export(path: Path | str | bytes, tmp_path: Path, *extra: str):
    return run_cli("export", os.fsdecode(path), "--out", tmp_path / "o", "--sample-time",
                   "0.01", *extra, timeout=120)


def _variants(data: dict) -> dict[str, tuple[str, str]]:
    big = json.loads(json.dumps(data))
    big["gains"]["P"][0][0] *= 1e300
    digits = json.dumps(data).replace('"gamma": ', '"gamma": ' + "1" * 5000 + ', "g": ', 1)
    return {"x1e300": (json.dumps(big), "rescale the design"),
            "5000 digits": (digits, "5,000 characters"),
            "200000 brackets": ("[" * 200_000 + "]" * 200_000, "nested deeper"),
            "1 GiB-ish": (" " * (17 * 2**20) + "{}", "bytes, more than")}


@pytest.mark.parametrize("case", list(_variants({"gains": {"P": [[1.0]]}, "gamma": 1})))
def test_a_hostile_design_file_is_one_line(design_json, tmp_path, case):
    text, words = _variants(design_json)[case]
    path = _write(tmp_path, "design.json", text)
    one_line_error(_export(path, tmp_path), 2, words)
    try:  # the library: a design it can read, or its own error, never another exception
        load_design(path)
    except ParameterError:
        pass


# /dev/zero in the slow tier: every subcommand again in a fresh interpreter (the FIFO stays)
@pytest.mark.parametrize("kind", ["fifo", pytest.param("/dev/zero", marks=pytest.mark.slow)])
def test_a_special_file_is_refused_without_hanging(tmp_path, kind):
    if kind == "fifo":
        path = tmp_path / "pipe"
        os.mkfifo(path)
    else:
        path = Path(kind)
        if not path.exists():
            pytest.skip("no /dev/zero here")
    # 66 (EX_NOINPUT) for every subcommand, as the exit-code table of `--help` says
    one_line_error(_export(path, tmp_path), 66, "not a design.json file")
    with pytest.raises(ParameterError, match=r"not a design\.json file|no such"):
        load_design(path)
    one_line_error(run_cli("campaign", path, "--out", tmp_path / "c", timeout=120), 66,
                   "not a campaign file")
    one_line_error(run_cli("identify", path, "--noise-phi", "0.01", "--noise-r", "0.01",
                           timeout=120), 66, "not a CSV file")


def test_a_design_path_in_a_campaign_that_is_a_fifo(tmp_path):
    os.mkfifo(tmp_path / "pipe.json")
    text = tiny_campaign(tmp_path).read_text().replace(
        '[design]\nsource = "paper"\ngains = "published"',
        '[design]\nsource = "file"\npath = "pipe.json"')
    path = _write(tmp_path, "c.toml", text)
    one_line_error(run_cli("campaign", path, "--out", tmp_path / "o", timeout=120), 66,
                   "FIFO")


def test_a_csv_with_one_huge_field(tmp_path):
    path = _write(tmp_path, "data.csv", "t,phi,r,theta_tr\n" + "1" * 300_000 + ",1,1,1\n")
    one_line_error(run_cli("identify", path, "--noise-phi", "0.01", "--noise-r", "0.01",
                           timeout=120), 2, "not a readable CSV file")


def _sparse(path: Path, head: bytes, size: int) -> Path:
    """``head`` then NUL bytes up to ``size`` (a sparse file: no disk space used)."""
    with open(path, "wb") as fh:
        fh.write(head)
        fh.truncate(size)
    return path


def _read_both(path: Path) -> list[str]:
    """The two CSV readers of identify (eq (22) and the model path), each refusing
    ``path``; the messages, and the peak of memory traced while reading."""
    import tracemalloc

    from adaptive_hinf.identification import read_table
    from adaptive_hinf.plants import load_yaw_csv

    messages = []
    for read in (load_yaw_csv, lambda p: read_table(p, ["t", "phi"])):
        tracemalloc.start()
        try:
            with pytest.raises(ParameterError) as info:
                read(path)
            peak = tracemalloc.get_traced_memory()[1]
        finally:
            tracemalloc.stop()
        # the oracle of "not read whole": a 200 MB field read whole is a 200 MB str
        assert peak < 16 * 2**20, peak
        messages.append(str(info.value))
    return messages


def test_a_csv_with_one_200_mb_field_is_refused_before_reading_it(tmp_path):
    """Issue 19 (open item): identify read a whole line before csv's field limit."""
    from adaptive_hinf._input_files import MAX_LOG_LINE_CHARS

    path = _sparse(tmp_path / "data.csv", b"t,phi,r,theta_tr\n", 200 * 10**6)
    for message in _read_both(path):
        assert f"line 2 is longer than {MAX_LOG_LINE_CHARS:,} characters" in message


def test_an_absurdly_large_csv_is_refused_before_reading(tmp_path):
    from adaptive_hinf._input_files import MAX_LOG_BYTES

    path = _sparse(tmp_path / "data.csv", b"t,phi,r,theta_tr\n0,0,0,0\n", MAX_LOG_BYTES + 1)
    for message in _read_both(path):
        assert f"more than the {MAX_LOG_BYTES:,} a CSV file may have" in message
    one_line_error(run_cli("identify", path, "--noise-phi", "0.01", "--noise-r", "0.01",
                           timeout=120), 2, f"{MAX_LOG_BYTES + 1:,} bytes")


def test_an_absurd_sample_time_is_one_line(design_json, tmp_path):
    path = _write(tmp_path, "design.json", json.dumps(design_json))
    one_line_error(run_cli("export", path, "--out", tmp_path / "o", "--sample-time",
                           "1e300", timeout=120), 2, "realistic sample time")


def test_a_design_with_too_many_parameters_is_refused_before_work(tmp_path):
    # N = 12 exported for over 300 s at 3.2 GB; the limit is checked on the loaded file
    import numpy as np

    from adaptive_hinf.synthesis.design_file import load_design as load

    d = paper_design(gains="published")
    data = json.loads(json.dumps(_as_json(d, tmp_path)))
    plant = data["plant"]
    n = len(plant["A0"])
    reps = 4  # N = 12
    for key, zero in (("A", np.zeros((n, n))), ("B", np.zeros((n, 1)))):
        plant[key] = plant[key] + [zero.tolist()] * (3 * (reps - 1))
    plant["Bw"] = plant["Bw"] + [np.zeros_like(np.asarray(plant["Bw"][0])).tolist()] * 9
    data["Sigma"] = np.diag(np.r_[np.diag(np.asarray(data["Sigma"])), [0.1] * 9]).tolist()
    data["gains"]["K"] = data["gains"]["K"] + [data["gains"]["K"][0]] * 9
    plant["parameter_names"] = [f"p{i}" for i in range(12)]
    path = _write(tmp_path, "big.json", json.dumps(data))
    assert load(path).aug.n_params == 12  # the oracle: the file holds N = 12
    one_line_error(_export(path, tmp_path), 2, "N = 12", "4^N = 16,777,216")


def _as_json(design, tmp_path: Path) -> dict:
    path = tmp_path / "base.json"
    save_design(design, path)
    return json.loads(path.read_text())


def test_a_non_utf8_file_name_is_printed_escaped(design_json, tmp_path):
    name = os.fsencode(tmp_path) + b"/d\xff.json"
    with open(name, "wb") as fh:
        fh.write(json.dumps(design_json).encode())
    proc = _export(name, tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "Design:      d\\udcff.json" in (tmp_path / "o" / "ahinf.h").read_text()


def test_a_sample_time_longer_than_the_run_is_refused(tmp_path):
    text = tiny_campaign(tmp_path).read_text().replace(
        "[design]", 'controller_update = "sampled"\nsample_time = 1e9\n\n[design]')
    path = _write(tmp_path, "c.toml", text)
    one_line_error(run_cli("campaign", path, "--out", tmp_path / "o", timeout=120), 2,
                   "longer than t_final")


def test_from_statespace_refuses_a_nonlinear_system():
    control = pytest.importorskip("control")
    from adaptive_hinf.models import UncertainAffineSystem

    sys = control.nlsys(lambda t, x, u, p: -x + u, lambda t, x, u, p: x, states=1,
                        inputs=1, outputs=1)
    with pytest.raises(ParameterError, match="linear time-invariant"):
        UncertainAffineSystem.from_statespace(sys, [([[1.0]],)])
