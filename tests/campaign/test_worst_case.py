"""The worst-case search, held against the certified γ (Theorem 1)."""

from __future__ import annotations

import dataclasses
import logging

import numpy as np
import pytest

from adaptive_hinf.campaign import (
    CampaignDesign,
    ControllerCertificate,
    ControllerSpec,
    WorstCaseSpec,
    WorstCaseStatus,
    build_law,
    certify_controller,
    worst_case_search,
)
from adaptive_hinf.simulation import LinearUncertainPlant, Scenario, Signal, simulate
from adaptive_hinf.workflows import paper_design

# They run the compiled simulation kernel: one xdist worker for all (tests/conftest.py).
pytestmark = pytest.mark.kernel

SEARCH = WorstCaseSpec(t_final=3.0, dt=5e-3, segments=3, disturbance_segments=3,
                       reference_segments=2, maxiter=3, popsize=2, seed=3)


@pytest.fixture(scope="module")
def design():
    return CampaignDesign.from_design(paper_design(), source="paper")


@pytest.mark.parametrize("kind", ["adaptive", "nominal"])
def test_search_stays_within_the_certified_gamma(design, kind: str) -> None:
    """Oracle: Theorem 1 — from zero initial state the L2 gain over any horizon is at most
    the certified γ, for every θ(t) in Δ (adaptive law: the design's P; nominal: the same
    LMI with K_i = 0)."""
    spec = ControllerSpec(kind, kind)  # type: ignore[arg-type]
    cert = certify_controller(design, spec)
    assert cert.certified
    res = worst_case_search(SEARCH, design, spec, cert)
    assert res.status is WorstCaseStatus.WITHIN_CERTIFICATE, res.message
    assert 0 < res.gain <= cert.gamma
    assert res.history.shape == (SEARCH.maxiter + 1,)
    assert np.all(np.diff(res.history) >= 0) and res.gain == pytest.approx(res.history[-1])
    # θ(t) of the worst case is on the boundary of Δ (the parameterisation), at most 1 + 1e-12
    radius = np.linalg.norm(np.linalg.solve(design.ellipsoid.sigma, res.theta.T), axis=0)
    assert np.all(radius <= 1 + 1e-12) and np.all(radius >= 1 - 1e-12)


def test_worst_trajectory_reproduces_with_simulate(design) -> None:
    """Oracle: simulate() on the decoded worst θ(t), ω(t), r_d(t); its metrics' l2_gain
    equals the search's gain to 1e-7 relative (the batch and scalar integrators agree to
    rounding, see test_batch_simulation)."""
    spec = ControllerSpec("adaptive", "adaptive")
    cert = certify_controller(design, spec)
    res = worst_case_search(SEARCH, design, spec, cert)
    t_f = SEARCH.t_final
    q, d = SEARCH.reference_segments, SEARCH.disturbance_segments

    def pc(times: np.ndarray, levels: np.ndarray) -> Signal:
        return Signal.from_samples(np.append(times, 2 * t_f), np.vstack([levels, levels[-1]]),
                                   interpolation="zoh")

    sc = Scenario(t_f, pc(np.arange(q) * t_f / q, res.reference_levels),
                  disturbance=pc(np.arange(d) * t_f / d, res.disturbance_levels),
                  theta=pc(res.switch_times, res.theta_levels), x0=[0.0, 0.0],
                  weights=design.weights, ellipsoid=design.ellipsoid)
    sim = simulate(LinearUncertainPlant(design.system), build_law(design, spec), sc,
                   dt=SEARCH.dt)
    assert sim.metrics.l2_gain == pytest.approx(res.gain, rel=1e-7)


def test_a_gain_above_gamma_is_reported_loudly(design, caplog) -> None:
    """A certificate of γ = 1 (false on purpose) must be flagged, with a warning."""
    spec = ControllerSpec("adaptive", "adaptive")
    fake = ControllerCertificate("adaptive", 1.0, "fake", "for the test")
    small = dataclasses.replace(SEARCH, maxiter=1)
    with caplog.at_level(logging.WARNING, logger="adaptive_hinf.campaign.worst_case"):
        res = worst_case_search(small, design, spec, fake)
    assert res.status is WorstCaseStatus.EXCEEDS_CERTIFICATE and res.exceeds
    assert "EXCEEDS THE CERTIFIED" in res.message
    assert any("EXCEEDS" in r.getMessage() for r in caplog.records)


def test_no_certificate_is_a_status(design) -> None:
    spec = ControllerSpec("mine", "gain", ((39.18, -22.72, -1.29),))
    none = ControllerCertificate("mine", float("nan"), "theorem1_fixed_gain", "infeasible")
    res = worst_case_search(dataclasses.replace(SEARCH, maxiter=1), design, spec, none)
    assert res.status is WorstCaseStatus.NO_CERTIFICATE


def test_search_is_reproducible(design) -> None:
    spec = ControllerSpec("nominal", "nominal")
    cert = certify_controller(design, spec)
    small = dataclasses.replace(SEARCH, maxiter=1)
    a = worst_case_search(small, design, spec, cert)
    b = worst_case_search(small, design, spec, cert)
    assert a.gain == b.gain
    np.testing.assert_array_equal(a.theta_levels, b.theta_levels)
