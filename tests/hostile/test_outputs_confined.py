"""Issue 19, items 1 and 3: nothing written outside ``--out``, nothing overwritten that the
tool did not write, a write completes or leaves the old state, and the header of
generated code claims only what the export verified.

Oracles: the bytes of files outside the output (unchanged, compared with what was put
there), the bytes of a hand-edited file (kept), the directory listing (no temporaries,
no half pair), and for γ the NumPy certificate of Theorem 1
(``certify_variable_gains``: LMI (16) at every corner pair) and the exact ZOH check of
the frozen corner loops (``frozen_sampled_check``).
"""

from __future__ import annotations

import errno
import json
import os
from pathlib import Path

import pytest

from adaptive_hinf import load_design, save_design
from adaptive_hinf.cli._main import main
from adaptive_hinf.synthesis import frozen_sampled_check
from adaptive_hinf.synthesis.certificate import certify_variable_gains
from adaptive_hinf.workflows import paper_design

from .conftest import one_line_error, run_cli, tiny_campaign

SECRET = b'{"precious": "user data that no campaign may touch"}\n'


# ---------------------------------------------------------------------- campaign
def test_a_lock_that_is_a_link_is_refused_and_its_target_untouched(tmp_path: Path):
    target = tmp_path / "precious.json"
    target.write_bytes(SECRET)
    out = tmp_path / "O"
    out.mkdir()
    (out / "campaign.lock").symlink_to(target)
    proc = run_cli("campaign", tiny_campaign(tmp_path), "--out", out, "--workers", "0",
                   "--quiet", "--no-report")
    one_line_error(proc, 2, "symbolic link", "campaign.lock")
    assert target.read_bytes() == SECRET
    assert (out / "campaign.lock").is_symlink()


def test_a_lock_that_is_a_fifo_is_refused_without_hanging(tmp_path: Path):
    out = tmp_path / "O"
    out.mkdir()
    os.mkfifo(out / "campaign.lock")
    proc = run_cli("campaign", tiny_campaign(tmp_path), "--out", out, "--workers", "0",
                   "--quiet", "--no-report", timeout=120)
    one_line_error(proc, 2, "not a regular file")


@pytest.mark.parametrize("name", ["chunks", "worst_case", "design.json"])
def test_a_preplaced_link_in_the_output_tree_is_refused(tmp_path: Path, name: str):
    outside = tmp_path / "elsewhere"
    outside.mkdir()
    out = tmp_path / "O"
    out.mkdir()
    (out / name).symlink_to(outside, target_is_directory=True)
    proc = run_cli("campaign", tiny_campaign(tmp_path), "--out", out, "--workers", "0",
                   "--quiet", "--no-report")
    one_line_error(proc, 2, "symbolic link", name)
    assert list(outside.iterdir()) == []


def test_a_link_inside_chunks_is_refused(tmp_path: Path):
    target = tmp_path / "precious.json"
    target.write_bytes(SECRET)
    out = tmp_path / "O"
    (out / "chunks").mkdir(parents=True)
    (out / "chunks" / "chunk-000000.json").symlink_to(target)
    proc = run_cli("campaign", tiny_campaign(tmp_path), "--out", out, "--workers", "0",
                   "--quiet", "--no-report")
    one_line_error(proc, 2, "symbolic link", "chunk-000000.json")
    assert target.read_bytes() == SECRET


def test_a_foreign_report_in_a_fresh_out_is_not_overwritten(tmp_path: Path):
    out = tmp_path / "O"
    out.mkdir()
    (out / "report.html").write_bytes(SECRET)
    proc = run_cli("campaign", tiny_campaign(tmp_path), "--out", out, "--workers", "0",
                   "--quiet")
    one_line_error(proc, 2, "report.html", "not written by a campaign")
    assert (out / "report.html").read_bytes() == SECRET


@pytest.mark.parametrize("contents", [b"my notes, not a lock\n", SECRET,
                                      b'{"pid": 1, "host": "h", "started": "t", "x": 0}'])
def test_a_users_file_named_campaign_lock_is_refused_and_kept(tmp_path: Path, contents: bytes,
                                                             capsys: pytest.CaptureFixture[str]):
    """Issue 19 (open item): the lock truncated a regular file it did not write. Oracle:
    the file's bytes; the refusal says what to do; nothing else is written."""
    out = tmp_path / "O"
    out.mkdir()
    (out / "campaign.lock").write_bytes(contents)
    status = main(["campaign", str(tiny_campaign(tmp_path)), "--out", str(out),
                   "--workers", "0", "--quiet", "--no-report"])
    err = capsys.readouterr().err
    assert status == 2, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert "not a campaign's lock" in err and "move it out of --out" in err
    assert (out / "campaign.lock").read_bytes() == contents
    assert sorted(p.name for p in out.iterdir()) == ["campaign.lock"]


@pytest.mark.parametrize("record", [b"", b'{"pid": 1, "host": "h", "started": "t"}'])
def test_a_dead_runs_lock_is_reused(tmp_path: Path, record: bytes):
    """The lock's own formats (empty: killed before recording itself; the unmarked record
    of 0.1.0) are taken over, and the new record carries the mark."""
    from adaptive_hinf.campaign.store import campaign_lock

    out = tmp_path / "O"
    out.mkdir()
    (out / "campaign.lock").write_bytes(record)
    with campaign_lock(out) as lock:
        info = json.loads(lock.read_text())
    assert info["pid"] == os.getpid() and info["adaptive_hinf_campaign_lock"] == 1


class _SwapMidRun:
    """An in-process executor that, after the first chunk is written, does ``swap()``."""

    def __init__(self, swap):
        self.swap = swap

    def map_unordered(self, fn, arg_lists, *, shared=()):
        chunks = 0
        for args in arg_lists:  # (kind, key): certificates first, then the chunks
            if args[0] == "chunk":
                chunks += 1
                if chunks == 2:
                    self.swap()
            yield fn(*shared, *args)


@pytest.mark.kernel  # runs the compiled simulation kernel (tests/conftest.py)
def test_chunks_replaced_by_a_link_mid_run_is_refused(tmp_path: Path, reference_metrics):
    """Issue 19 (open item): links were checked only at start; ``chunks/`` swapped for a
    link to another directory after the first chunk sent the others there. Oracle: the
    other directory's listing (empty), then the resumed run's metrics against the
    uninterrupted reference run (bit for bit)."""
    from adaptive_hinf import ParameterError
    from adaptive_hinf.campaign import InProcessExecutor, load_campaign, load_results, run_campaign

    from .conftest import assert_same_metrics

    spec = load_campaign(tiny_campaign(tmp_path))
    out, outside = tmp_path / "O", tmp_path / "elsewhere"
    outside.mkdir()

    def swap() -> None:
        (out / "chunks").rename(tmp_path / "chunks.moved")
        (out / "chunks").symlink_to(outside, target_is_directory=True)

    with pytest.raises(ParameterError, match=r"symbolic link .*chunks"):
        run_campaign(spec, out, executor=_SwapMidRun(swap))
    assert list(outside.iterdir()) == []
    # the CLI's clean-up at exit (temporaries of cut writes) does not go through it either
    from adaptive_hinf.campaign.store import clean_temporaries

    (outside / ".notes.tmp").write_bytes(SECRET)  # a name the clean-up would remove
    assert clean_temporaries(out / "chunks", root=out) == 0
    assert (outside / ".notes.tmp").read_bytes() == SECRET
    (outside / ".notes.tmp").unlink()
    (out / "chunks").unlink()
    (tmp_path / "chunks.moved").rename(out / "chunks")
    outcome = run_campaign(spec, out, executor=InProcessExecutor())
    assert outcome.resumed == 1
    assert_same_metrics(load_results(out).metrics, reference_metrics[1])


@pytest.mark.kernel  # runs the compiled simulation kernel (tests/conftest.py)
def test_a_chunk_name_preplaced_as_a_link_mid_run_is_replaced(tmp_path: Path):
    """A link put at the name of the next chunk's file is replaced by the file (rename
    onto a link replaces the link); its target keeps its bytes."""
    from adaptive_hinf.campaign import load_campaign, run_campaign

    spec = load_campaign(tiny_campaign(tmp_path))
    out, victim = tmp_path / "O", tmp_path / "precious.json"
    victim.write_bytes(SECRET)
    names = ("traj-000001.npz", "metrics-000001.parquet", "chunk-000001.json")

    def plant() -> None:
        for name in names:
            (out / "chunks" / name).symlink_to(victim)

    run_campaign(spec, out, executor=_SwapMidRun(plant))
    assert victim.read_bytes() == SECRET
    assert not any((out / "chunks" / name).is_symlink() for name in names)


# ---------------------------------------------------------------------- export
@pytest.fixture(scope="module")
def design():
    return paper_design(gains="published")


@pytest.fixture(scope="module")
def design_file(design, tmp_path_factory):
    path = tmp_path_factory.mktemp("design") / "design.json"
    save_design(design, path)
    return path


def _export(design_file: Path, out: Path, *extra: str) -> int:
    return main(["export", str(design_file), "--out", str(out), "--sample-time", "0.01",
                 *extra])


def test_export_keeps_a_hand_edited_file_unless_forced(design_file, tmp_path, capsys):
    out = tmp_path / "o"
    assert _export(design_file, out) == 0
    assert _export(design_file, out) == 0  # its own, unedited files: replaced quietly
    edited = (out / "ahinf.c").read_text() + "\n/* my fix */\n"
    (out / "ahinf.c").write_text(edited)
    capsys.readouterr()
    assert _export(design_file, out) == 2
    err = capsys.readouterr().err
    assert "did not write (or was edited since)" in err and "Traceback" not in err
    assert (out / "ahinf.c").read_text() == edited
    assert _export(design_file, out, "--force") == 0
    assert "my fix" not in (out / "ahinf.c").read_text()


def test_export_never_writes_through_a_link(design_file, tmp_path, capsys):
    target = tmp_path / "precious.h"
    target.write_bytes(SECRET)
    out = tmp_path / "o"
    out.mkdir()
    (out / "ahinf.h").symlink_to(target)
    assert _export(design_file, out) == 2
    assert "symbolic link" in capsys.readouterr().err
    assert target.read_bytes() == SECRET
    assert not (out / "ahinf.c").exists()
    # with --force the link itself is replaced, its target still untouched
    assert _export(design_file, out, "--force") == 0
    assert not (out / "ahinf.h").is_symlink() and target.read_bytes() == SECRET


def test_export_on_a_full_disk_leaves_the_old_pair(design_file, tmp_path, capsys,
                                                   monkeypatch):
    import adaptive_hinf._atomic as atomic

    out = tmp_path / "o"
    assert _export(design_file, out, "--name", "yaw") == 0
    old = {p.name: p.read_bytes() for p in out.iterdir()}
    real_fsync = os.fsync
    calls = {"n": 0}

    def fsync_fills_the_disk(fd: int) -> None:  # the second file does not fit
        calls["n"] += 1
        if calls["n"] == 2:
            raise OSError(errno.ENOSPC, "No space left on device")
        real_fsync(fd)

    monkeypatch.setattr(atomic.os, "fsync", fsync_fills_the_disk)
    capsys.readouterr()
    status = _export(design_file, out, "--name", "yaw", "--integral-rule", "trapezoid")
    err = capsys.readouterr().err
    assert status == 74 and "disk is full" in err  # EX_IOERR, one line
    assert "[Errno" not in err and "Traceback" not in err
    assert {p.name: p.read_bytes() for p in out.iterdir()} == old  # no temporaries either


def test_export_states_the_verified_gamma_not_the_files(design, tmp_path, capsys):
    path = tmp_path / "design.json"
    save_design(design, path)
    data = json.loads(path.read_text())
    data["gamma"] = 0.001
    path.write_text(json.dumps(data))
    cert = certify_variable_gains(design.aug, design.ellipsoid, design.weights, design.K0,
                                  design.K, design.X)
    assert cert.success  # the oracle
    assert _export(path, tmp_path / "o") == 0
    head = (tmp_path / "o" / "ahinf.h").read_text()
    assert f"gamma:       {cert.gamma_certified!r}" in head
    assert "gamma:       0.001" not in head
    assert "design.json states gamma = 0.001" in head


def test_export_of_an_uncertified_design_says_it_has_none(design, tmp_path):
    path = tmp_path / "design.json"
    save_design(design, path)
    data = json.loads(path.read_text())
    # X (the certificate's Lyapunov matrix) replaced by I: the law (gains, P) is unchanged
    # and stable at 100 Hz, but nothing certifies γ any more
    nbar = len(data["gains"]["X"])
    data["gains"]["X"] = [[float(i == j) for j in range(nbar)] for i in range(nbar)]
    path.write_text(json.dumps(data))
    edited = load_design(path)
    assert not certify_variable_gains(edited.aug, edited.ellipsoid, edited.weights,
                                      edited.K0, edited.K, edited.X).success  # the oracle
    assert _export(path, tmp_path / "o") == 0
    head = (tmp_path / "o" / "ahinf.h").read_text()
    assert "gamma:       not given" in head
    assert "NO continuous-time certificate" in head


def test_forced_export_at_an_unstable_rate_says_so_in_the_header(design, design_file,
                                                                 tmp_path):
    # the oracle: law (17) in the sampled loop diverges on a frozen plant at 50 Hz (issue
    # 17: the export checks the controller it writes, not the box-corner loops, whose
    # radius is 1.408 there)
    assert frozen_sampled_check(design, 0.02).unstable
    from adaptive_hinf.synthesis import law_frozen_check
    from adaptive_hinf.synthesis.sampled_data import exceeds_one_text

    law = law_frozen_check(design, 0.02)
    assert law.unstable
    assert main(["export", str(design_file), "--out", str(tmp_path / "o"),
                 "--sample-time", "0.02"]) == 2
    assert main(["export", str(design_file), "--out", str(tmp_path / "o"),
                 "--sample-time", "0.02", "--force"]) == 0
    for name in ("ahinf.h", "ahinf.c"):
        text = (tmp_path / "o" / name).read_text()
        assert ("UNSTABLE AT THIS SAMPLE TIME" in text
                and exceeds_one_text(law.max_growth) in text)


# ------------------------------------------------------- export_c, the library function
def _adaptive(design):
    from adaptive_hinf.control import AdaptiveLaw, SampledController

    return SampledController(AdaptiveLaw.from_design(design), 0.01)


def test_export_c_states_the_certified_gamma_not_the_recorded_one(design, tmp_path):
    """Issue 19 (open item): the library function wrote the gamma it was given. Oracle:
    the NumPy certificate of Theorem 1 (certify_variable_gains) of the design."""
    import dataclasses

    from adaptive_hinf import export_c

    cert = certify_variable_gains(design.aug, design.ellipsoid, design.weights, design.K0,
                                  design.K, design.X)
    assert cert.success
    forged = dataclasses.replace(design, gamma=0.001)
    head = export_c(_adaptive(forged), tmp_path / "a", design=forged).header.read_text()
    assert f"gamma:       {cert.gamma_certified!r}" in head
    assert "the design states gamma = 0.001" in head and "gamma:       0.001" not in head
    head = export_c(_adaptive(design), tmp_path / "b", design=design,
                    gamma=0.001).header.read_text()  # a claim given: checked the same way
    assert f"gamma:       {cert.gamma_certified!r}" in head
    assert "states gamma = 0.001" in head


def test_export_c_of_a_design_that_certifies_nothing_says_so(design, tmp_path):
    import dataclasses

    import numpy as np

    from adaptive_hinf import export_c

    bare = dataclasses.replace(design, X=np.eye(design.X.shape[0]))
    assert not certify_variable_gains(bare.aug, bare.ellipsoid, bare.weights, bare.K0,
                                      bare.K, bare.X).success  # the oracle
    head = export_c(_adaptive(bare), tmp_path, design=bare).header.read_text()
    assert "gamma:       not given" in head and "NO continuous-time certificate" in head


def test_export_c_refuses_a_gamma_it_cannot_verify(design, tmp_path):
    import dataclasses

    from adaptive_hinf import ParameterError, export_c

    with pytest.raises(ParameterError, match="only when export_c can verify it"):
        export_c(_adaptive(design), tmp_path / "a", gamma=2.5)
    other = dataclasses.replace(design, K=design.K * 1.01)
    with pytest.raises(ParameterError, match="not the design the controller's law"):
        export_c(_adaptive(design), tmp_path / "b", design=other)
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()
