"""Issue 19, item 2: a verdict is never better than the numerics.

Two cases the second hostile round found labelled ``success``:

* RK4 at ``dt = 0.05`` on a short horizon: the step check says the step must be at most
  0.03 s (the loop's fastest mode λ ≈ -93 s⁻¹ gives |hλ| ≈ 4.6, outside RK4's interval
  of 2.785), but the state had not yet left the divergence bound, so the runs were
  "successes" with gains up to 1.3·10⁶. Oracle: RK4's stability function at hλ (the
  check itself), which makes every run of that step untrustworthy.
* The published gains sampled at 50 Hz: the exact ZOH discretisation of the frozen corner
  loop at θ = (0.5, -0.3, 0.2), θ̂ = (0.5, -0.3, -0.2) has spectral radius 1.408 (> 1, so
  that loop grows by 1.408 per sample, ×10⁸ in 55 samples); a run there that grew to 10⁷
  was a "success". Oracle: ``frozen_sampled_check``.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from adaptive_hinf.control import AdaptiveLaw
from adaptive_hinf.plants import paper_yaw_system
from adaptive_hinf.simulation import (
    DIVERGENCE_FACTOR,
    Scenario,
    SimulationStatus,
    simulate,
    simulate_batch,
)
from adaptive_hinf.simulation._kernels import have_numba
from adaptive_hinf.synthesis import frozen_sampled_check
from adaptive_hinf.workflows import paper_design, paper_scenario

# They run the compiled simulation kernel: one xdist worker for all (tests/conftest.py).
pytestmark = pytest.mark.kernel

BACKENDS = ["numpy", pytest.param("numba", marks=pytest.mark.skipif(
    not have_numba(), reason="numba is not installed"))]


@pytest.fixture(scope="module")
def design():
    return paper_design(gains="published")


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_coarse_step_that_stays_in_the_bound_is_not_success(backend, design):
    law = AdaptiveLaw.from_design(design)
    with pytest.warns(RuntimeWarning, match=r"Use dt <= 0\.0"):
        res = simulate(paper_yaw_system(), law, paper_scenario(t_final=0.25), dt=0.05,
                       backend=backend, step_check="warn")
    # it reached t_final inside the bound: only the step check can call it
    assert res.t[-1] == pytest.approx(0.25)
    assert res.status is SimulationStatus.NUMERICALLY_UNSTABLE
    assert not res.success and "not a success" in res.message


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_coarse_step_batch_labels_every_run_and_keeps_no_metric(backend, design):
    law = AdaptiveLaw.from_design(design)
    rng = np.random.default_rng(0)
    scenarios = [Scenario(0.5, [float(r)]) for r in rng.uniform(-20, 20, 10)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        res = simulate_batch(paper_yaw_system(), law, scenarios, dt=0.05, backend=backend,
                             step_check="warn")
    assert all(s is SimulationStatus.NUMERICALLY_UNSTABLE for s in res.status)
    assert np.all(np.isnan(res.metrics.ise)) and np.all(np.isnan(res.metrics.l2_gain))


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_sampled_loop_unstable_at_its_rate_is_diverged(backend, design):
    frozen = frozen_sampled_check(design, 0.02)
    assert frozen.unstable and frozen.max_spectral_radius > 1.4  # the oracle
    law = AdaptiveLaw.from_design(design)
    scenario = Scenario(1.2, [20.0], theta=frozen.worst_theta)
    res = simulate_batch(paper_yaw_system(), law, [scenario], controller_update="sampled",
                         sample_time=0.02, backend=backend, record_every=1)
    assert res.status[0] is SimulationStatus.DIVERGED
    # stopped at the bound: 20 (the reference) times the factor, never 10⁷ as a success
    assert np.nanmax(np.abs(res.xbar[0])) <= DIVERGENCE_FACTOR * 20.0 * (1 + 1e-9)
    assert res.diverged_time[0] < 1.2


def test_the_same_loop_at_100_hz_is_a_success(design):
    # the control case: at 10 ms every frozen corner loop is stable (radius 0.981)
    assert not frozen_sampled_check(design, 0.01).unstable
    law = AdaptiveLaw.from_design(design)
    scenario = Scenario(1.2, [20.0], theta=frozen_sampled_check(design, 0.02).worst_theta)
    res = simulate(paper_yaw_system(), law, scenario, controller_update="sampled",
                   sample_time=0.01, backend="numpy")
    assert res.status is SimulationStatus.SUCCESS
    assert np.max(np.abs(res.xbar)) < 100.0
