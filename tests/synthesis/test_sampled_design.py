"""Design for a given sample interval and the deployed (smoothed) law (issue 11, items 2-3).

Oracles: the independent sampled-data certificate (NumPy check at all corner pairs), the
exact ZOH frozen check, and sampled simulations (empirical gain below the certified γ_h).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from adaptive_hinf import (
    AdaptiveLaw,
    NonFiniteError,
    ParameterError,
    design_for_sample_time,
)
from adaptive_hinf.simulation import LinearUncertainPlant, Scenario, pulse_signal, simulate
from adaptive_hinf.simulation.signals import Signal
from adaptive_hinf.synthesis import (
    DesignStatus,
    SampledDesignOptions,
    evaluate_variable_gains,
    frozen_sampled_check,
)
from adaptive_hinf.workflows import measure_chattering


@pytest.fixture(scope="module")
def design_50hz(paper_problem):
    aug, ell, w = paper_problem
    return design_for_sample_time(aug, ell, w, 0.02,
                                      options=SampledDesignOptions(search_best_rate=False))


@pytest.mark.parametrize("h,exc", [(0.0, ParameterError), (-1.0, ParameterError),
                                   (math.nan, NonFiniteError), (math.inf, NonFiniteError)])
def test_bad_sample_time(paper_problem, h, exc):
    aug, ell, w = paper_problem
    with pytest.raises(exc):
        design_for_sample_time(aug, ell, w, h)


@pytest.mark.slow  # design_for_sample_interval: a search of sampled-data SDPs
def test_yaw_loop_design_at_50hz_is_certified(design_50hz):
    """A certified 50 Hz design exists: its sampled certificate passed at h = 0.02 s, every
    frozen ZOH corner loop is stable there, and its continuous-time Theorem 1 certificate
    passed too."""
    d = design_50hz
    assert d.success, d.message
    assert d.certificate is not None and d.certificate.success
    assert d.certificate.sample_time == 0.02
    assert np.isfinite(d.gamma) and d.certificate.margin > 0
    assert frozen_sampled_check(d, 0.02).max_spectral_radius < 1.0
    assert d.design.certificate is not None and d.design.certificate.success


@pytest.mark.slow  # needs the 50 Hz sampled-data design (fixture design_50hz)
def test_50hz_design_simulation_stays_below_gamma_h(design_50hz, paper_problem):
    """Sampled run at 50 Hz with θ(t) switching on ∂Δ every 0.41 s, the step command and two
    disturbance pulses: empirical L2 gain <= γ_h (1e-3 slack for the trapezoid quadrature;
    rk4, dt = h/10)."""
    aug, ell, w = paper_problem
    rng = np.random.default_rng(7)
    times = np.arange(0.0, 9.0, 0.41)
    pts = np.array([ell.boundary_point(rng.choice([-1.0, 1.0], 3) * rng.uniform(0.2, 1, 3))
                    for _ in times])
    dist = Signal.from_callable(lambda t: pulse_signal(5.0, 3.0, 4.0)(t)
                                + pulse_signal(-10.0, 5.5, 5.6)(t))
    scen = Scenario(8.0, [20.0], disturbance=dist,
                    theta=Signal.from_samples(times, pts, interpolation="zoh"),
                    weights=w, ellipsoid=ell)
    res = simulate(LinearUncertainPlant(aug.plant), AdaptiveLaw.from_design(design_50hz),
                   scen, dt=0.002, controller_update="sampled", sample_time=0.02)
    assert res.success
    assert res.metrics.l2_gain <= design_50hz.gamma * (1 + 1e-3)


@pytest.mark.slow  # design_for_sample_interval: sampled-data SDPs until infeasible
def test_infeasible_interval_reports_why(paper_problem):
    """At 4 Hz (h = 0.25 s, far beyond the frozen-instability interval of every design found)
    the status is INFEASIBLE with a message that says what to try."""
    aug, ell, w = paper_problem
    d = design_for_sample_time(
        aug, ell, w, 0.25, options=SampledDesignOptions(
            descriptor_eps=(0.1,), joint_fallback=False, search_best_rate=False))
    assert d.status is DesignStatus.INFEASIBLE and not d.success
    assert "Try a faster rate" in d.message
    assert np.isnan(d.gamma)


def test_boundary_layer_removes_the_chattering_of_law_17(paper_problem, published_gains):
    """Published gains at 100 Hz, paper's scenario (nominal plant), t >= 6 s: the exact law
    switches θ̂ at every sample and the yaw rate chatters (peak-to-peak 0.20 measured); with
    β = 0.01 θ̂ settles (no switch) and the peak-to-peak drops by more than 100x (0.0005
    measured)."""
    aug, ell, w = paper_problem
    pub = evaluate_variable_gains(aug, ell, w, *published_gains)
    exact, smooth = measure_chattering(pub, 0.01, [0.0, 0.01], certify=False)
    assert exact.n_switches > 100 and smooth.n_switches == 0
    assert exact.rate_peak_to_peak > 100 * smooth.rate_peak_to_peak
