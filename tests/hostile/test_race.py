"""Two campaigns started together into one --out: one runs, the other is refused, and the
manifest always agrees with the chunks (issue 10, item 1).

The two processes are forked from this (already imported) interpreter and released by one
barrier, so they reach the lock within microseconds of each other; the seeds differ, so a
mixed directory would be detected. Oracle: the in-process run of the winner's seed
(``reference_metrics``), bit for bit, and every chunk record naming the manifest's
fingerprint.
"""

from __future__ import annotations

import multiprocessing as mp
import os
from pathlib import Path

import pytest

from .conftest import assert_same_metrics, campaign_args, tiny_campaign

TRIALS = 20


def _child(barrier: object, path: str, out: str, devnull: str) -> None:
    import sys

    from adaptive_hinf.cli import main

    fd = os.open(devnull, os.O_WRONLY)
    os.dup2(fd, 1)
    barrier.wait()  # type: ignore[attr-defined]
    code = main(campaign_args(Path(path), Path(out)))
    sys.stdout.flush()
    os._exit(code)


@pytest.mark.slow
@pytest.mark.parametrize("trial", range(TRIALS))
def test_two_campaigns_into_one_out(tmp_path: Path, trial: int, reference_metrics) -> None:
    from adaptive_hinf.campaign import load_results
    from adaptive_hinf.campaign.store import read_json, verify_chunks

    paths = {s: tiny_campaign(tmp_path, seed=s, name=f"s{s}.toml") for s in (1, 2)}
    out = tmp_path / "out"
    ctx = mp.get_context("fork")
    barrier = ctx.Barrier(2)
    procs = {s: ctx.Process(target=_child, args=(barrier, str(paths[s]), str(out),
                                                 os.devnull)) for s in (1, 2)}
    for p in procs.values():
        p.start()
    for p in procs.values():
        p.join(timeout=300)
    codes = {s: p.exitcode for s, p in procs.items()}
    winners = [s for s, c in codes.items() if c == 0]
    assert len(winners) == 1, codes
    loser = 3 - winners[0]
    assert codes[loser] in (75, 2), codes  # locked out, or (if it came late) another campaign
    manifest = read_json(out / "campaign.json")
    assert manifest["settings"]["seed"] == winners[0]
    check = verify_chunks(out, identity={"fingerprint": manifest["fingerprint"],
                                         "design_sha256": manifest["files"]["design.json"]},
                          expected_rows=lambda c: 2, n_chunks=4, remove=False)
    assert check.done == {0, 1, 2, 3} and not check.rejected
    results = load_results(out)
    assert results.complete
    assert_same_metrics(results.metrics, reference_metrics[winners[0]])
    assert not list(out.rglob(".*.tmp"))
