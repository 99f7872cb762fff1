"""The one engine entry: options and records as objects, the one progress protocol, and the
checks written once in the core (both faces, both back-ends).

Oracles: the same call with the loose keywords (bit for bit: one options object is all the
core reads); the grid itself for the progress counts (``n_steps`` per run).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from adaptive_hinf import ParameterError
from adaptive_hinf.control import FixedGainLaw
from adaptive_hinf.plants import paper_yaw_system
from adaptive_hinf.simulation import (
    LinearUncertainPlant,
    Record,
    SimulationOptions,
    simulate,
    simulate_batch,
)
from adaptive_hinf.simulation._kernels import have_numba
from adaptive_hinf.workflows import paper_scenario

# They run the compiled simulation kernel: one xdist worker for all (tests/conftest.py).
pytestmark = pytest.mark.kernel

BACKENDS = ["numpy", pytest.param("numba", marks=pytest.mark.skipif(
    not have_numba(), reason="numba is not installed"))]
PLANT = LinearUncertainPlant(paper_yaw_system())
LAW = FixedGainLaw([[39.18, -22.72, -1.29]], n_params=3)


class Counting:
    """A Progress that records what it is told."""

    def __init__(self) -> None:
        self.starts: list[tuple[int, int, str]] = []
        self.advanced = 0
        self.calls = 0
        self.finished = 0

    def start(self, *, total: int, done: int, label: str) -> None:
        self.starts.append((total, done, label))

    def advance(self, runs: int) -> None:
        assert runs >= 0
        self.advanced += runs
        self.calls += 1

    def finish(self) -> None:
        self.finished += 1


@pytest.mark.parametrize("backend", BACKENDS)
def test_simulate_reports_to_the_progress_protocol(backend):
    bar = Counting()
    res = simulate(PLANT, LAW, paper_scenario(t_final=1.0), backend=backend, progress=bar)
    n_steps = res.t.shape[0] - 1
    assert bar.starts == [(n_steps, 0, "simulate")] and bar.finished == 1
    assert bar.advanced == n_steps and bar.calls >= 1


@pytest.mark.parametrize("backend", BACKENDS)
def test_simulate_batch_reports_run_steps(backend):
    bar = Counting()
    sc = paper_scenario(t_final=0.5)
    scenarios = [sc, sc]
    out = simulate_batch(PLANT, [LAW, LAW], scenarios, backend=backend, progress=bar)
    total = 2 * 2 * out[0].n_steps
    assert bar.starts == [(total, 0, "simulate_batch")] and bar.finished == 1
    assert bar.advanced == total


def test_the_old_progress_callable_warns_and_still_reports():
    calls = []
    with pytest.warns(DeprecationWarning, match="progress"):
        simulate(PLANT, LAW, paper_scenario(t_final=1.0), backend="numpy",
                 progress=lambda t, t_final: calls.append((t, t_final)))
    assert len(calls) >= 10 and calls[-1] == (1.0, 1.0)


def test_a_progress_that_is_neither_is_refused():
    with pytest.raises(ParameterError, match="progress must be a Progress"):
        simulate(PLANT, LAW, paper_scenario(t_final=0.1), progress=42)
    with pytest.raises(ParameterError, match="progress must be a Progress"):
        simulate_batch(PLANT, LAW, [paper_scenario(t_final=0.1)],
                       progress=lambda t, tf: None)


@pytest.mark.parametrize("backend", BACKENDS)
def test_options_object_is_the_loose_keywords(backend):
    sc = paper_scenario(t_final=1.0)
    opts = SimulationOptions(dt=2e-3, method="heun", backend=backend)
    by_keywords = simulate(PLANT, LAW, sc, dt=2e-3, method="heun", backend=backend)
    by_object = simulate(PLANT, LAW, sc, options=opts)
    assert by_object.options is opts
    for name in ("t", "xbar", "u", "theta_hat", "z"):
        np.testing.assert_array_equal(getattr(by_object, name), getattr(by_keywords, name))
    batch_kw = simulate_batch(PLANT, LAW, [sc, sc], dt=2e-3, method="heun", backend=backend,
                              record_every=10)
    batch_obj = simulate_batch(PLANT, LAW, [sc, sc], options=opts, record=Record(every=10))
    for name in ("t", "xbar", "u", "theta_hat"):
        np.testing.assert_array_equal(getattr(batch_obj, name), getattr(batch_kw, name))
    np.testing.assert_array_equal(batch_obj.metrics.ise, batch_kw.metrics.ise)


def test_options_and_loose_keywords_together_are_refused():
    sc = paper_scenario(t_final=0.1)
    with pytest.raises(ParameterError, match=r"options= and dt="):
        simulate(PLANT, LAW, sc, dt=2e-3, options=SimulationOptions())
    with pytest.raises(ParameterError, match=r"options= and method="):
        simulate_batch(PLANT, LAW, [sc], method="euler", options=SimulationOptions())
    with pytest.raises(ParameterError, match="record= and record_every="):
        simulate_batch(PLANT, LAW, [sc], record_every=2, record=Record(every=2))
    with pytest.raises(ParameterError, match="options must be a SimulationOptions"):
        simulate(PLANT, LAW, sc, options={"dt": 1e-3})
    with pytest.raises(ParameterError, match="record_every must be a positive integer"):
        Record(every=-1)


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_sample_time_longer_than_the_run_is_refused_by_both_entries(backend):
    sc = paper_scenario(t_final=0.5)
    kw = {"controller_update": "sampled", "sample_time": 0.6, "dt": 1e-3}
    with pytest.raises(ParameterError, match=r"sample_time = 0\.6 s is longer than t_final"):
        simulate_batch(PLANT, LAW, [sc], backend=backend, **kw)
    with pytest.raises(ParameterError, match=r"sample_time = 0\.6 s is longer than t_final"):
        simulate(PLANT, LAW, sc, backend="numpy", **kw)
    # the period equal to the run is allowed (the controller acts at t = 0 and t_final)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = simulate_batch(PLANT, LAW, [sc], backend=backend,
                             **{**kw, "sample_time": 0.5})
    assert res.n_steps == 500
