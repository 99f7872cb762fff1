"""``ReproductionSettings(second_process=True)``: the nonlinear runs in a spawned process.

Oracle: the same reproduction in one process (``second_process=False``), run for run and
bit for bit (the same code on the same inputs); and no worker process is left, on success
or on a failure.
"""

from __future__ import annotations

import multiprocessing

import pytest

from adaptive_hinf._exceptions import ParameterError
from adaptive_hinf.workflows import ReproductionSettings, reproduce_paper
from adaptive_hinf.workflows import paper as paper_module

# Short runs: the point is where they are computed, not the paper's 10 s.
SHORT = {"t_final": 1.0, "identification": False}


def _nonlinear(rep):
    return [r for r in rep.runs if r.plant == "nonlinear"]


def test_second_process_gives_the_same_runs_bit_for_bit():
    alone = reproduce_paper(ReproductionSettings(**SHORT))
    beside = reproduce_paper(ReproductionSettings(**SHORT, second_process=True))
    assert any("second process" in k for k in beside.timings)  # it did run there
    assert not any("second process" in k for k in alone.timings)
    a, b = _nonlinear(alone), _nonlinear(beside)
    assert [(r.design, r.name) for r in a] == [(r.design, r.name) for r in b]
    assert len(a) == 4
    for ra, rb in zip(a, b, strict=True):
        for field in ("nominal", "adaptive"):
            ua, ub = getattr(ra, field), getattr(rb, field)
            for key in ("t", "x", "u", "theta_hat", "theta"):
                assert getattr(ua, key).tobytes() == getattr(ub, key).tobytes(), (ra.name, key)
    assert [r.name for r in alone.runs] == [r.name for r in beside.runs]  # the same order
    assert not multiprocessing.active_children()


def test_a_failure_in_this_process_ends_the_worker(monkeypatch):
    # The linear runs fail after the worker started: the error reaches the caller as it
    # would without the worker, and close() has ended the worker.
    started = []
    real = paper_module._start_nonlinear_runs

    def spy(*args):
        worker = real(*args)
        started.append(worker)
        return worker

    def broken(*args, **kwargs):
        raise ParameterError("broken on purpose")

    monkeypatch.setattr(paper_module, "_start_nonlinear_runs", spy)
    monkeypatch.setattr(paper_module, "simulate", broken)
    with pytest.raises(ParameterError, match="broken on purpose"):
        reproduce_paper(ReproductionSettings(**SHORT, second_process=True))
    assert started and started[0] is not None
    assert not started[0]._proc.is_alive()
    assert not multiprocessing.active_children()


def test_a_worker_that_dies_falls_back_to_this_process(monkeypatch):
    # A worker that ends without a result (killed): the runs are computed here instead,
    # with a warning, and equal the one-process ones.
    real = paper_module._start_nonlinear_runs

    def killed(*args):
        worker = real(*args)
        worker._proc.kill()
        return worker

    monkeypatch.setattr(paper_module, "_start_nonlinear_runs", killed)
    beside = reproduce_paper(ReproductionSettings(**SHORT, second_process=True))
    alone = reproduce_paper(ReproductionSettings(**SHORT))
    for ra, rb in zip(_nonlinear(alone), _nonlinear(beside), strict=True):
        assert ra.adaptive.x.tobytes() == rb.adaptive.x.tobytes()
    assert not multiprocessing.active_children()
