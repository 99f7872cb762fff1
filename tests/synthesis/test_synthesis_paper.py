"""Steps 1 and 2 on the paper's yaw problem, against published values and oracles.

Reading used (docs/paper-errata.md): B_ω = [0; 1] (yaw-torque disturbance), Γ = 0.
"""

from __future__ import annotations

import cvxpy as cp
import numpy as np
import pytest

from adaptive_hinf.synthesis import (
    DesignStatus,
    NominalHinfOptions,
    VariableGainOptions,
    evaluate_variable_gains,
    nominal_hinf_lmi,
    nominal_hinf_riccati,
    variable_gain_synthesis,
)
from adaptive_hinf.synthesis.certificate import corner_closed_loops, corner_pairs


@pytest.fixture(scope="module")
def published_design(paper_problem, published_gains):
    aug, ell, w = paper_problem
    return evaluate_variable_gains(aug, ell, w, *published_gains)


@pytest.fixture(scope="module")
def step2_published_k0(paper_problem, published_gains):
    aug, ell, w = paper_problem
    return variable_gain_synthesis(aug, ell, w, published_gains[0])


def _p_form_gamma(aug, ell, w, K0, K, solver):
    """Independent formulation: LMI (21) in P with the gains fixed (linear in P, δ)."""
    theta, theta_hat = corner_pairs(ell.bounding_box())
    A_M, Bw, C_cl = corner_closed_loops(aug, w, K0, K, theta, theta_hat)
    n = aug.n_states
    P = cp.Variable((n, n), symmetric=True)
    d = cp.Variable()
    cons = [P >> 1e-8 * np.eye(n)]
    for a, b, c in zip(A_M, Bw, C_cl, strict=True):
        F = cp.bmat([[a.T @ P + P @ a, P @ b, c.T],
                     [b.T @ P, -d * np.eye(b.shape[1]), w.Gamma.T],
                     [c, w.Gamma, -np.eye(c.shape[0])]])
        cons.append((F + F.T) / 2 << 0)
    cp.Problem(cp.Minimize(d), cons).solve(solver=solver)
    return float(np.sqrt(d.value))


def test_published_gains_pass_theorem1_certificate(published_design):
    # Oracle: NOTES.md, "the published K0..K3 satisfy LMI (16) at all 64 corner pairs with
    # γ ≈ 2.535" under this reading.
    d = published_design
    assert d.success, d.message
    assert d.certificate.n_pairs == 64
    assert np.all(d.certificate.lmi_max_eig < 0)
    assert d.gamma == pytest.approx(2.535, abs=5e-4)


def test_published_gamma_agrees_with_independent_p_form(paper_problem, published_gains,
                                                        published_design):
    # Oracle: the P-form LMI (21), a different formulation (variables P, not X = P⁻¹),
    # within 1 %. (SCS was tried as a second solver: 69 s and an inaccurate 1.94, below the
    # frozen-norm lower bound, so Clarabel solves this formulation too.)
    aug, ell, w = paper_problem
    g = _p_form_gamma(aug, ell, w, *published_gains, solver="CLARABEL")
    assert published_design.gamma == pytest.approx(g, rel=1e-2)


def test_published_gamma_bounded_below_by_frozen_norms(published_design, pc_hinf,
                                                       paper_problem, published_gains):
    # Oracle: python-control's H∞ norm of every frozen corner system is a lower bound on the
    # common-Lyapunov γ, and here it is nearly attained (within 1 %).
    aug, ell, w = paper_problem
    theta, theta_hat = corner_pairs(ell.bounding_box())
    A_M, Bw, C_cl = corner_closed_loops(aug, w, *published_gains, theta, theta_hat)
    norms = [pc_hinf(a, b, c, w.Gamma) for a, b, c in zip(A_M, Bw, C_cl, strict=True)]
    assert max(norms) <= published_design.gamma * (1 + 1e-6)
    assert max(norms) >= published_design.gamma * (1 - 1e-2)


def test_step2_reaches_gamma_no_larger_than_published(step2_published_k0, published_design):
    d = step2_published_k0
    assert d.success, d.message
    assert d.gamma <= published_design.gamma * (1 + 1e-9)
    assert d.n_lmis == 16 and d.n_pairs_total == 64  # B1 = B2 = 0, B_ω certain


def test_step2_frozen_corners_below_certified_gamma(step2_published_k0, pc_hinf, paper_problem):
    # Oracle: python-control norm of each frozen corner closed loop ≤ γ (1 + 1e-6); and the
    # poles of every frozen corner are stable.
    aug, ell, w = paper_problem
    d = step2_published_k0
    theta, theta_hat = corner_pairs(ell.bounding_box())
    A_M, Bw, C_cl = corner_closed_loops(aug, w, d.K0, d.K, theta, theta_hat)
    for a, b, c in zip(A_M, Bw, C_cl, strict=True):
        assert np.max(np.linalg.eigvals(a).real) < 0
        assert pc_hinf(a, b, c, w.Gamma) <= d.gamma * (1 + 1e-6)
    # the diagonal pairs θ = θ̂ are the true frozen closed loops A(θ) + B(θ)K(θ)
    for v in ell.bounding_box().vertices():
        a, b, bw = aug.at(v)
        k = d.gain(v)
        assert pc_hinf(a + b @ k, bw, w.C + w.D @ k, w.Gamma) <= d.gamma * (1 + 1e-6)


def test_pruning_does_not_change_the_answer(paper_problem, published_gains, step2_published_k0):
    aug, ell, w = paper_problem
    full = variable_gain_synthesis(aug, ell, w, published_gains[0],
                                   options=VariableGainOptions(prune=False))
    assert full.success and full.n_lmis == 64
    assert full.gamma == pytest.approx(step2_published_k0.gamma, rel=1e-6)


def test_lmi_and_riccati_gamma_min_agree(paper_problem):
    aug, _, w = paper_problem
    lmi = nominal_hinf_lmi(aug, w, options=NominalHinfOptions(suboptimality=0))
    ric = nominal_hinf_riccati(aug, w)
    assert lmi.success and ric.success
    assert lmi.gamma_min == pytest.approx(ric.gamma_min, rel=1e-3)
    # Oracle: NOTES.md, "the bounded-real LMI reaches γ ≈ 2.17 with gain entries of order 1e5"
    assert lmi.gamma_min == pytest.approx(2.17, abs=0.01)
    assert np.max(np.abs(lmi.K)) > 1e4


def test_suboptimal_lmi_approaches_riccati_central_controller(paper_problem, pc_hinf):
    # At a fixed level, max trace X tends to the inverse of the stabilising Riccati solution,
    # whose gain is the central controller: agreement within 2 %.
    aug, _, w = paper_problem
    lmi = nominal_hinf_lmi(aug, w, options=NominalHinfOptions(gamma=2.6))
    ric = nominal_hinf_riccati(aug, w, gamma=2.6)
    assert lmi.success and ric.success
    np.testing.assert_allclose(lmi.K, ric.K, rtol=2e-2)
    for d in (lmi, ric):
        a = aug.A0 + aug.B0 @ d.K
        assert pc_hinf(a, aug.Bw0, w.C + w.D @ d.K, w.Gamma) <= 2.6 * (1 + 1e-6)
        assert d.gamma == pytest.approx(pc_hinf(a, aug.Bw0, w.C + w.D @ d.K, w.Gamma),
                                        rel=1e-6)


def test_riccati_solution_satisfies_the_equation(paper_problem):
    from adaptive_hinf.synthesis import hinf_riccati_solution

    aug, _, w = paper_problem
    A, B, Bw, C, D = aug.A0, aug.B0, aug.Bw0, w.C, w.D
    g = 3.0
    P = hinf_riccati_solution(A, B, Bw, C, D, g)
    R = D.T @ D
    res = (A.T @ P + P @ A + C.T @ C - (P @ B + C.T @ D) @ np.linalg.solve(R, B.T @ P + D.T @ C)
           + P @ Bw @ Bw.T @ P / g**2)
    assert np.max(np.abs(res)) <= 1e-9 * max(1.0, np.max(np.abs(P)))


def test_requested_gamma_below_minimum_is_a_status(paper_problem):
    aug, _, w = paper_problem
    d = nominal_hinf_lmi(aug, w, options=NominalHinfOptions(gamma=2.0))
    assert d.status is DesignStatus.INFEASIBLE and "below" in d.message
    r = nominal_hinf_riccati(aug, w, gamma=2.0)
    assert r.status is DesignStatus.INFEASIBLE and not r.success


@pytest.mark.slow  # infeasible SDPs to their diagnosis
def test_integrator_row_in_every_direction_breaks_the_design(paper_problem, published_gains):
    # docs/paper-errata.md item 3: with -C1 in every Ā_i (a literal reading of eq 10) the
    # published gains fail LMI (16) and Step 2 is infeasible; with it only in Ā_0 both work.
    from adaptive_hinf.models import AugmentedSystem

    aug, ell, w = paper_problem
    A = np.array(aug.A)
    A[:, 0, 1:] = -aug.plant.C1
    literal = AugmentedSystem(plant=aug.plant, A0=aug.A0, A=A, B0=aug.B0, B=aug.B,
                              Bw0=aug.Bw0, Bw=aug.Bw)
    assert evaluate_variable_gains(literal, ell, w, *published_gains).status is \
        DesignStatus.INFEASIBLE
    assert variable_gain_synthesis(literal, ell, w, published_gains[0]).status is \
        DesignStatus.INFEASIBLE
