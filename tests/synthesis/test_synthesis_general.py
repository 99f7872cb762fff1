"""Synthesis on other plants, options, and bad input."""

from __future__ import annotations

import numpy as np
import pytest

from adaptive_hinf import (
    DimensionError,
    Ellipsoid,
    NotStabilizableError,
    ParameterError,
    PerformanceWeights,
    UncertainAffineSystem,
    augment_with_integrator,
)
from adaptive_hinf.synthesis import (
    DampingCone,
    DecayRate,
    DesignStatus,
    Disk,
    NominalHinfOptions,
    certify_variable_gains,
    hinf_norm,
    nominal_hinf_lmi,
    nominal_hinf_riccati,
    variable_gain_synthesis,
)


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_random_plants_design_and_certify(seed, pc_hinf, make_random_plant, make_weights):
    # Oracle: the certificate (eigenvalues of LMI 16 at all 4^N corner pairs) and
    # python-control's H∞ norm at the frozen diagonal corners θ = θ̂.
    rng = np.random.default_rng(seed)
    plant = make_random_plant(rng, n=int(rng.integers(2, 4)), m=1, n_par=2)
    aug = augment_with_integrator(plant)
    w = make_weights(aug.n_states, aug.n_inputs).checked_for(aug)
    nom = nominal_hinf_lmi(aug, w, options=NominalHinfOptions(suboptimality=0.2))
    assert nom.success, nom.message
    ell = Ellipsoid([0.2, 0.1])
    d = variable_gain_synthesis(aug, ell, w, nom.K)
    assert d.success, d.message
    assert d.certificate.n_pairs == 16 and np.all(d.certificate.lmi_max_eig < 0)
    assert d.gamma >= nom.gamma * (1 - 1e-6)  # θ = θ̂ = 0 is inside the box
    for v in ell.bounding_box().vertices():
        a, b, bw = aug.at(v)
        k = d.gain(v)
        assert pc_hinf(a + b @ k, bw, w.C + w.D @ k, w.Gamma) <= d.gamma * (1 + 1e-6)


def test_certificate_rejects_wrong_lyapunov_matrix(paper_problem, published_gains):
    aug, ell, w = paper_problem
    cert = certify_variable_gains(aug, ell, w, *published_gains, -np.eye(3))
    assert not cert.success and "positive definite" in cert.messages[0]
    cert = certify_variable_gains(aug, ell, w, *published_gains, np.diag([1.0, 1e-3, 1e3]))
    assert not cert.success


def test_certificate_rejects_destabilising_gains(paper_problem, published_gains):
    aug, ell, w = paper_problem
    K0, K = published_gains
    cert = certify_variable_gains(aug, ell, w, K0, 80 * K, np.eye(3))
    assert not cert.success


@pytest.mark.parametrize(
    "region",
    [DecayRate(3.0), Disk(radius=50.0), Disk(radius=20.0, center=10.0),
     DampingCone.from_damping(0.8)],
    ids=["decay", "disk", "shifted-disk", "cone"],
)
def test_pole_regions_hold(paper_problem, region):
    aug, _, w = paper_problem
    d = nominal_hinf_lmi(aug, w, options=NominalHinfOptions(regions=(region,)))
    assert d.success, d.message
    poles = np.linalg.eigvals(aug.A0 + aug.B0 @ d.K)
    assert region.contains(poles), (region.describe(), poles)


def test_gain_bound_holds(paper_problem):
    aug, _, w = paper_problem
    d = nominal_hinf_lmi(aug, w, options=NominalHinfOptions(gain_bound=10.0))
    assert d.success, d.message
    assert np.linalg.norm(d.K, 2) <= 10.0 * (1 + 1e-6)


def test_suboptimal_level_respected(paper_problem):
    aug, _, w = paper_problem
    d = nominal_hinf_lmi(aug, w, options=NominalHinfOptions(suboptimality=0.1))
    assert d.success
    a = aug.A0 + aug.B0 @ d.K
    # Oracle: our Hamiltonian norm; the level is (1 + 0.1) γ_min
    assert hinf_norm(a, aug.Bw0, w.C + w.D @ d.K, w.Gamma) <= 1.1 * d.gamma_min * (1 + 1e-6)
    assert np.max(np.abs(d.K)) < 1e3  # usable, unlike the minimum-γ gain


def test_infeasible_region_is_a_status(paper_problem):
    aug, _, w = paper_problem
    d = nominal_hinf_lmi(aug, w, options=NominalHinfOptions(
        regions=(DecayRate(10.0), Disk(radius=1.0))))
    assert d.status is DesignStatus.INFEASIBLE
    assert "relax" in d.message and not d.success


def test_infeasible_theorem1_is_a_status_with_advice(paper_problem, published_gains):
    # Σ so large that B(θ) changes sign inside the box: no K(θ̂) can stabilise every corner.
    aug, _, w = paper_problem
    d = variable_gain_synthesis(aug, Ellipsoid([0.5, 0.3, 1.5]), w, published_gains[0])
    assert d.status is DesignStatus.INFEASIBLE
    assert "smaller Σ" in d.message
    assert np.all(np.isnan(d.K))


def test_destabilising_k0_is_a_status(paper_problem):
    aug, ell, w = paper_problem
    d = variable_gain_synthesis(aug, ell, w, [[0.0, 0.0, 0.0]])
    assert d.status is DesignStatus.INFEASIBLE and "does not stabilise" in d.message


def test_unstabilisable_plant_raises():
    plant = UncertainAffineSystem(A0=[[1.0, 0.0], [0.0, -1.0]], A=[np.zeros((2, 2))],
                                  B0=[[0.0], [1.0]], Bw0=[[1.0], [0.0]], C1=[[0.0, 1.0]])
    aug = augment_with_integrator(plant)
    w = PerformanceWeights(np.eye(3), [[0], [0], [1]])
    with pytest.raises(NotStabilizableError, match="not stabilisable"):
        nominal_hinf_lmi(aug, w)
    with pytest.raises(NotStabilizableError):
        nominal_hinf_riccati(aug, w)


def test_bad_shapes_raise(paper_problem):
    aug, ell, w = paper_problem
    with pytest.raises(DimensionError, match="K0 must have shape"):
        variable_gain_synthesis(aug, ell, w, [[1.0, 2.0]])
    with pytest.raises(DimensionError, match="ellipsoid has dimension 2"):
        variable_gain_synthesis(aug, Ellipsoid([0.1, 0.1]), w, [[1.0, 2.0, 3.0]])


def test_bad_options_raise():
    with pytest.raises(ParameterError):
        NominalHinfOptions(gamma=2.0, suboptimality=0.1)
    with pytest.raises(ParameterError):
        NominalHinfOptions(gamma=-1.0)
    with pytest.raises(ParameterError):
        DampingCone.from_damping(1.5)


def test_riccati_rejects_feedthrough(paper_problem):
    aug, _, w = paper_problem
    with pytest.raises(ParameterError, match="Γ = 0"):
        nominal_hinf_riccati(aug, PerformanceWeights(w.C, w.D, np.ones((3, 2))))


@pytest.mark.parametrize("seed", range(5))
def test_hinf_norm_matches_python_control(seed, pc_hinf):
    rng = np.random.default_rng(seed)
    n, m, p = (int(v) for v in rng.integers(1, 5, 3))
    A = rng.standard_normal((n, n))
    A -= (np.max(np.linalg.eigvals(A).real) + 0.2) * np.eye(n)
    B, C, D = rng.standard_normal((n, m)), rng.standard_normal((p, n)), 0.3 * rng.standard_normal(
        (p, m))
    assert hinf_norm(A, B, C, D) == pytest.approx(pc_hinf(A, B, C, D), rel=1e-8)


def test_hinf_norm_of_unstable_system_is_inf():
    assert hinf_norm(np.eye(1), np.eye(1), np.eye(1), np.zeros((1, 1))) == np.inf
