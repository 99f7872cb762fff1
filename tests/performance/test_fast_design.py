"""The Clarabel back-end of Theorem 1 (the default of ``variable_gain_synthesis``) and the
batched certificate against the straightforward ones (the cvxpy back-end; per-pair NumPy
loops)."""

from __future__ import annotations

import numpy as np
import pytest

from adaptive_hinf import Ellipsoid, augment_with_integrator
from adaptive_hinf.synthesis import (
    DesignStatus,
    VariableGainOptions,
    VariableGainProblem,
    certify_variable_gains,
    evaluate_variable_gains,
    hinf_norm,
    nominal_hinf_riccati,
    variable_gain_synthesis,
)
from adaptive_hinf.synthesis._clarabel_backend import build_lmi_family, svec, svec_index
from adaptive_hinf.synthesis._norms import hinf_norm_batch
from adaptive_hinf.synthesis.certificate import (
    _delta_min,
    _full_lmi,
    corner_closed_loops,
    corner_pairs,
)

GAMMA_RTOL = 1e-6  # the tolerance on γ between the Clarabel and the cvxpy back-end


def default_synthesis(aug, ell, w, K0, *, options=None):
    """The default call (Clarabel back-end), as the tests below name it."""
    return variable_gain_synthesis(aug, ell, w, K0, options=options)


def cvxpy_synthesis(aug, ell, w, K0, *, options=None):
    return variable_gain_synthesis(aug, ell, w, K0, backend="cvxpy", options=options)


def test_svec_convention_against_explicit_lmi(rng):
    # Oracle: the LMI assembled block by block with np.block, independent of the sparse
    # index arithmetic: smat(b - A x) must equal -F(x) - εI for a random x.
    P, nbar, m, la, q, N = 3, 3, 1, 2, 4, 2
    A_p = rng.standard_normal((P, nbar, nbar))
    B_p = rng.standard_normal((P, nbar, m))
    coef = rng.standard_normal((P, N))
    W_p = rng.standard_normal((P, nbar, la))
    C_p = rng.standard_normal((P, q, nbar))
    D = rng.standard_normal((q, m))
    Gamma = rng.standard_normal((q, la))
    eps = 1e-3
    B_v = coef[:, :, None, None] * B_p[:, None]
    D_v = coef[:, :, None, None] * D
    fam = build_lmi_family(A_p, W_p, C_p, Gamma, B_v, D_v, strictness=eps)
    x = rng.standard_normal(fam.n_var)
    X, Y, delta = fam.unpack(x)
    s = fam.b - fam.A @ x
    size = fam.lmi_size
    tri = size * (size + 1) // 2
    pos, scale = svec_index(size)
    for p in range(P):
        dY = np.tensordot(coef[p], Y, axes=1)
        M = A_p[p] @ X + B_p[p] @ dY
        Z = C_p[p] @ X + D @ dY
        F = np.block([[M + M.T, W_p[p], Z.T], [W_p[p].T, -delta * np.eye(la), Gamma.T],
                      [Z, Gamma, -np.eye(q)]])
        S = s[p * tri:(p + 1) * tri][pos] / scale
        np.testing.assert_allclose(S, -F - eps * np.eye(size), atol=1e-12)
    # the X ≽ εI block
    Sx = s[P * tri:][svec_index(nbar)[0]] / svec_index(nbar)[1]
    np.testing.assert_allclose(Sx, X - eps * np.eye(nbar), atol=1e-12)
    # svec is an isometry: svec(S)ᵀsvec(T) = tr(ST)
    S1, S2 = (a + a.T for a in rng.standard_normal((2, 5, 5)))
    assert svec(S1) @ svec(S2) == pytest.approx(np.trace(S1 @ S2), rel=1e-14)


def test_paper_design_same_gamma_as_cvxpy(paper_problem, published_gains):
    # Oracle: the cvxpy back-end, γ to 1e-6 relative.
    aug, ell, w = paper_problem
    K0 = published_gains[0]
    ref = cvxpy_synthesis(aug, ell, w, K0)
    fast = default_synthesis(aug, ell, w, K0)
    assert fast.success and ref.success, (fast.message, ref.message)
    assert fast.info["fallback"] is None  # the direct path answered by itself
    assert fast.n_lmis == ref.n_lmis == 16
    assert fast.gamma == pytest.approx(ref.gamma, rel=GAMMA_RTOL)
    assert fast.certificate.n_pairs == 64


def test_paper_gains_from_fast_path_certify_same_level(paper_problem, published_gains):
    # The minimum-γ problem has many optimal (X, Y): the gains are compared by what they
    # certify. Oracle: the cvxpy path evaluating the fast path's gains finds the same γ.
    aug, ell, w = paper_problem
    fast = default_synthesis(aug, ell, w, published_gains[0])
    ev = evaluate_variable_gains(aug, ell, w, fast.K0, fast.K, backend="cvxpy")
    assert ev.success
    assert ev.gamma == pytest.approx(fast.gamma, rel=1e-5)


def test_fixed_gains_same_gamma_as_cvxpy(paper_problem, published_gains):
    # Oracle: evaluate_variable_gains on the cvxpy back-end; NOTES.md gives γ ≈ 2.535 for
    # the published gains.
    aug, ell, w = paper_problem
    ref = evaluate_variable_gains(aug, ell, w, *published_gains, backend="cvxpy")
    fast = VariableGainProblem(aug).solve(ell, w, published_gains[0], K=published_gains[1])
    assert fast.success
    assert fast.gamma == pytest.approx(ref.gamma, rel=GAMMA_RTOL)
    assert fast.gamma == pytest.approx(2.535, abs=5e-4)


def test_pruning_does_not_change_gamma(paper_problem, published_gains):
    # Oracle: the unpruned 64-LMI problem solved on the same path.
    aug, ell, w = paper_problem
    pruned = default_synthesis(aug, ell, w, published_gains[0])
    full = default_synthesis(aug, ell, w, published_gains[0],
                                        options=VariableGainOptions(prune=False))
    assert full.n_lmis == 64 and pruned.n_lmis == 16
    assert full.gamma == pytest.approx(pruned.gamma, rel=GAMMA_RTOL)


# Each seed solves Theorem 1 twice (cvxpy, fast path); seeds 1 and 2 are the slow tier.
@pytest.mark.parametrize("seed", [0, pytest.param(1, marks=pytest.mark.slow),
                                  pytest.param(2, marks=pytest.mark.slow)])
def test_random_plants_same_gamma_as_cvxpy(seed, make_random_plant, make_weights):
    # Oracle: the cvxpy formulation on seeded random plants (no pruning possible: every
    # coordinate enters B̄(θ)), K0 from the Riccati γ-iteration.
    rng = np.random.default_rng(seed)
    plant = make_random_plant(rng, n=int(rng.integers(2, 4)), m=1, n_par=2)
    aug = augment_with_integrator(plant)
    w = make_weights(aug.n_states, aug.n_inputs).checked_for(aug)
    ell = Ellipsoid(rng.uniform(0.1, 0.4, 2))
    k0 = nominal_hinf_riccati(aug, w, suboptimality=0.3).K
    ref = cvxpy_synthesis(aug, ell, w, k0)
    problem = VariableGainProblem(aug)
    fast = problem.solve(ell, w, k0)
    assert ref.status is fast.status
    if ref.success:
        assert fast.gamma == pytest.approx(ref.gamma, rel=GAMMA_RTOL)
    # a redesign with a new Σ on the same problem object
    ell2 = Ellipsoid(0.5 * ell.sigma)
    ref2 = cvxpy_synthesis(aug, ell2, w, k0)
    fast2 = problem.solve(ell2, w, k0)
    if ref2.success:
        assert fast2.gamma == pytest.approx(ref2.gamma, rel=GAMMA_RTOL)


@pytest.mark.slow  # the cvxpy back-end's phase-1 diagnosis of an infeasible problem
def test_infeasible_problem_falls_back_to_the_diagnosis(paper_problem, published_gains):
    # Oracle: the cvxpy back-end's status (phase-1 diagnosis) for a Σ far too large.
    aug, _, w = paper_problem
    big = Ellipsoid([5.0, 3.0, 2.0])
    ref = cvxpy_synthesis(aug, big, w, published_gains[0])
    fast = default_synthesis(aug, big, w, published_gains[0])
    assert not ref.success
    assert fast.status is ref.status
    assert fast.info["fallback"] is not None


def test_batched_certificate_matches_per_pair_loops(paper_problem, published_gains):
    # Oracle: the scalar routines (_delta_min, _full_lmi, hinf_norm) looped over the 64
    # pairs, as the certificate computed them before it was batched.
    aug, ell, w = paper_problem
    d = evaluate_variable_gains(aug, ell, w, *published_gains)
    cert = certify_variable_gains(aug, ell, w, d.K0, d.K, d.X)
    theta, theta_hat = corner_pairs(ell.bounding_box())
    A_M, Bw, C_cl = corner_closed_loops(aug, w, d.K0, d.K, theta, theta_hat)
    deltas = np.array([_delta_min(A_M[p], Bw[p], C_cl[p], w.Gamma, d.X)[0]
                       for p in range(64)])
    lmi = np.array([np.linalg.eigvalsh(_full_lmi(A_M[p], Bw[p], C_cl[p], w.Gamma, d.X,
                                                 cert.gamma_checked**2))[-1]
                    for p in range(64)])
    frozen = np.array([hinf_norm(A_M[p], Bw[p], C_cl[p], w.Gamma) for p in range(64)])
    assert cert.gamma_certified == pytest.approx(np.sqrt(deltas.max()), rel=1e-12)
    np.testing.assert_allclose(cert.lmi_max_eig, lmi, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(cert.frozen_hinf, frozen, rtol=1e-12)


@pytest.mark.parametrize("seed", [0, 1])
def test_hinf_norm_batch_matches_scalar(seed):
    # Oracle: hinf_norm (itself tested against python-control) system by system,
    # including unstable systems (inf) and a feed-through D.
    rng = np.random.default_rng(seed)
    P, n = 40, 4
    A = rng.standard_normal((P, n, n)) - 2.0 * np.eye(n)
    B = rng.standard_normal((P, n, 2))
    C = rng.standard_normal((P, 3, n))
    D = 0.3 * rng.standard_normal((3, 2))
    ref = np.array([hinf_norm(A[k], B[k], C[k], D) for k in range(P)])
    got = hinf_norm_batch(A, B, C, D)
    assert np.array_equal(np.isinf(got), np.isinf(ref))
    fin = np.isfinite(ref)
    assert fin.sum() > 10
    np.testing.assert_allclose(got[fin], ref[fin], rtol=1e-12)


def test_certify_false_skips_the_certificate(paper_problem, published_gains):
    aug, ell, w = paper_problem
    d = default_synthesis(aug, ell, w, published_gains[0],
                                     options=VariableGainOptions(certify=False))
    assert d.status is DesignStatus.OPTIMAL and d.certificate is None


def test_scaled_relaxation_bounds_the_vertex_method(paper_problem, published_gains):
    # Oracle: the vertex method (64 pairs, certified). The relaxation implies LMI (16) at
    # every pair, so its γ can only be >= the vertex γ; on the paper's problem (each θ_j
    # enters through one rank-one direction) it is attained: equal to 1e-6.
    aug, ell, w = paper_problem
    K0 = published_gains[0]
    vertex = default_synthesis(aug, ell, w, K0)
    scaled = variable_gain_synthesis(aug, ell, w, K0, method="scaled")
    assert scaled.success and scaled.n_lmis == 8
    assert scaled.certificate.n_pairs == 64
    assert scaled.gamma_solver >= vertex.gamma * (1 - GAMMA_RTOL)
    assert scaled.gamma == pytest.approx(vertex.gamma, rel=GAMMA_RTOL)


def _proportional_plant(make_random_plant, make_weights, seed, n_par):
    """Companion plant with m = 1: every θ_j scales the one input column (and moves A)."""
    plant = make_random_plant(np.random.default_rng(seed), n=3, m=1, n_par=n_par)
    aug = augment_with_integrator(plant)
    ell = Ellipsoid(np.full(n_par, 0.3))
    return aug, ell, make_weights(aug.n_states, 1).checked_for(aug)


@pytest.mark.parametrize("seed", [3, 4])
def test_scaled_method_same_gamma_on_both_backends(seed, make_random_plant, make_weights):
    # Oracle: the cvxpy formulation of the relaxation (cvxpy's own canonicalisation of the
    # same LMIs), γ to 1e-6 relative; both certified at all 4^N pairs.
    aug, ell, w = _proportional_plant(make_random_plant, make_weights, seed, 3)
    k0 = nominal_hinf_riccati(aug, w, suboptimality=0.3).K
    direct = variable_gain_synthesis(aug, ell, w, k0, method="scaled")
    ref = variable_gain_synthesis(aug, ell, w, k0, method="scaled", backend="cvxpy")
    assert direct.success and ref.success, (direct.message, ref.message)
    assert direct.info["fallback"] is None and direct.certificate.n_pairs == 64
    assert direct.gamma == pytest.approx(ref.gamma, rel=GAMMA_RTOL)


def test_merged_proportional_corners_are_exact(make_random_plant, make_weights):
    # Oracle: the unpruned 4^N-pair problem on the same plant. Every θ_j scales the same
    # input column, so the θ side reduces to 2 corners (16 LMIs instead of 64).
    aug, ell, w = _proportional_plant(make_random_plant, make_weights, 5, 3)
    k0 = nominal_hinf_riccati(aug, w, suboptimality=0.3).K
    merged = variable_gain_synthesis(aug, ell, w, k0)
    full = variable_gain_synthesis(aug, ell, w, k0, options=VariableGainOptions(prune=False))
    assert merged.success and full.success, (merged.message, full.message)
    assert merged.n_lmis == 16 and full.n_lmis == 64
    assert merged.gamma == pytest.approx(full.gamma, rel=GAMMA_RTOL)
