"""Step 2 with K0 co-designed, and the fixed robust gain (issue 12 item 3).

Oracles: the solver-independent certificate (LMI 16 at all 4^N corner pairs, frozen H∞
norms, poles), python-control's H∞ norm of the frozen closed loops, and the ordering that
follows from feasibility: every feasible point of Step 2 with a fixed K0 (``Y0 = K0 X``)
and of the robust gain (``Y_i = 0``) is feasible for the co-design, so
γ(co-design) ≤ γ(fixed K0) and γ(co-design) ≤ γ(robust). The certified γ of each is the
level its solver's X proves; with the solvers' gap and feasibility tolerances at 1e-9 the
ordering is asserted to ``ORDER_RTOL = 1e-6`` relative. The ordering holds for the
minimum-γ designs (``suboptimality=0``); the default co-design (issue 17 item 3: the least
gain at ``(1 + s) γ_min``) is checked against them at the end of the file.
"""

from __future__ import annotations

import numpy as np
import pytest

from adaptive_hinf import Ellipsoid, ParameterError, augment_with_integrator
from adaptive_hinf.synthesis import (
    DesignStatus,
    VariableGainOptions,
    certify_variable_gains,
    nominal_hinf_riccati,
    robust_state_feedback,
    variable_gain_synthesis,
)
from adaptive_hinf.synthesis.nominal_lmi import DEFAULT_SUBOPTIMALITY

ORDER_RTOL = 1e-6
#: The minimum-γ co-design (what the ordering oracle is about).
MIN = VariableGainOptions(suboptimality=0)


def _assert_certified(d):
    assert d.success, d.message
    cert = d.certificate
    assert cert.success and cert.n_pairs == d.n_pairs_total
    assert np.all(cert.lmi_max_eig < 0)
    assert np.all(cert.frozen_max_real_pole < 0)
    # re-certify from the returned matrices alone
    again = certify_variable_gains(d.aug, d.ellipsoid, d.weights, d.K0, d.K, d.X)
    assert again.success
    assert again.gamma_certified == pytest.approx(d.gamma, rel=1e-12)


@pytest.fixture(scope="module")
def paper_designs(paper_problem, published_gains):
    aug, ell, w = paper_problem
    return {
        "co": variable_gain_synthesis(aug, ell, w, None, options=MIN),
        "fixed": variable_gain_synthesis(aug, ell, w, published_gains[0]),
        "robust": robust_state_feedback(aug, ell, w, options=MIN),
    }


def test_paper_codesign_certified_and_ordered(paper_designs):
    co, fixed, robust = paper_designs["co"], paper_designs["fixed"], paper_designs["robust"]
    for d in (co, fixed, robust):
        _assert_certified(d)
    assert co.gamma <= fixed.gamma * (1 + ORDER_RTOL)
    assert co.gamma <= robust.gamma * (1 + ORDER_RTOL)


def test_paper_robust_gain_is_a_fixed_gain(paper_designs, paper_problem, pc_hinf):
    # Oracle: python-control's H∞ norm of A(θ) + B(θ)K0 at every corner of the box is at
    # most the certified γ (one common Lyapunov function proves them all).
    aug, ell, w = paper_problem
    d = paper_designs["robust"]
    _assert_certified(d)
    assert np.all(d.K == 0)
    for v in ell.bounding_box().vertices():
        a, b, bw = aug.at(v)
        assert pc_hinf(a + b @ d.K0, bw, w.C + w.D @ d.K0, w.Gamma) <= d.gamma * (1 + 1e-6)


def test_codesign_through_the_cvxpy_backend_is_certified(paper_problem, paper_designs):
    aug, ell, w = paper_problem
    d = variable_gain_synthesis(aug, ell, w, None, backend="cvxpy", options=MIN)
    _assert_certified(d)
    assert d.info["backend"] == "cvxpy"
    assert d.gamma <= paper_designs["fixed"].gamma * (1 + ORDER_RTOL)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_random_plants_ordering(seed, make_random_plant, make_weights):
    # z = [x̄; u] penalises the input, so the gains stay bounded and the three designs are
    # genuinely different problems.
    rng = np.random.default_rng(100 + seed)
    plant = make_random_plant(rng, n=int(rng.integers(2, 4)), m=1, n_par=2)
    aug = augment_with_integrator(plant)
    w = make_weights(aug.n_states, aug.n_inputs).checked_for(aug)
    ell = Ellipsoid(rng.uniform(0.2, 0.5, 2))
    k0 = nominal_hinf_riccati(aug, w, suboptimality=0.3).K
    co = variable_gain_synthesis(aug, ell, w, None, options=MIN)
    fixed = variable_gain_synthesis(aug, ell, w, k0)
    robust = robust_state_feedback(aug, ell, w, options=MIN)
    _assert_certified(co)
    if fixed.success:
        _assert_certified(fixed)
        assert co.gamma <= fixed.gamma * (1 + ORDER_RTOL)
    else:  # not a test that cannot fail: then it must be proven infeasible
        assert fixed.status is DesignStatus.INFEASIBLE
    _assert_certified(robust)
    assert co.gamma <= robust.gamma * (1 + ORDER_RTOL)


def test_codesign_with_the_scaled_method(paper_problem, paper_designs):
    # The relaxation is sufficient: its certified γ is no better than the vertex co-design's.
    aug, ell, w = paper_problem
    d = variable_gain_synthesis(aug, ell, w, None, method="scaled", options=MIN)
    _assert_certified(d)
    assert d.gamma >= paper_designs["co"].gamma * (1 - ORDER_RTOL)


@pytest.fixture(scope="module")
def bounded_designs(paper_problem):
    aug, ell, w = paper_problem
    opts = VariableGainOptions(gain_bound=100.0)
    return (variable_gain_synthesis(aug, ell, w, None, options=opts),
            robust_state_feedback(aug, ell, w, options=opts))


def test_gain_bound_is_met_and_ordering_holds(bounded_designs, paper_designs):
    # Oracle: ||K0||₂ computed from the returned gain; the certificate; the ordering (a
    # feasible (X, Y0) of the robust problem at a grid μ is feasible for the co-design at
    # the same μ, with Y_i = 0); and the bounded problems are restrictions of the unbounded
    # ones, so their γ is no smaller.
    co, robust = bounded_designs
    for d in (co, robust):
        _assert_certified(d)
        assert np.linalg.norm(d.K0, 2) <= 100.0 * (1 + 1e-6)
    assert co.gamma <= robust.gamma * (1 + ORDER_RTOL)
    assert co.gamma >= paper_designs["co"].gamma * (1 - ORDER_RTOL)
    assert robust.gamma >= paper_designs["robust"].gamma * (1 - ORDER_RTOL)


def test_gain_bound_needs_a_codesigned_k0(paper_problem, published_gains):
    aug, ell, w = paper_problem
    with pytest.raises(ParameterError, match="co-designed"):
        variable_gain_synthesis(aug, ell, w, published_gains[0],
                                options=VariableGainOptions(gain_bound=10.0))


def test_codesigned_gain_reports_its_size_and_speed(paper_designs, bounded_designs):
    # Oracle: ||K0||₂ and the largest |eig(Ā0 + B̄0 K0)| computed here from the returned
    # gain. At the minimum γ, the paper's co-design and robust gain are near-singular
    # (||K0|| ~1e8, a pole far beyond what a 1 kHz controller runs): the result says so.
    # Bounded at 100 the loop is slower than 1000 rad/s (checked here) and nothing is said.
    # A given K0 is not reported on (it is the user's, reported by Step 1).
    for d in (paper_designs["co"], paper_designs["robust"], *bounded_designs):
        a_cl = d.aug.A0 + d.aug.B0 @ d.K0
        wmax = float(np.max(np.abs(np.linalg.eigvals(a_cl))))
        assert d.gain_norm == pytest.approx(np.linalg.norm(d.K0, 2), rel=1e-12)
        assert d.bandwidth == pytest.approx(wmax, rel=1e-12)
        assert f"||K0||₂ = {d.gain_norm:.4g}" in d.message
        assert bool(d.warnings) == (wmax * 1e-3 > 1.0), (wmax, d.warnings)
    warning = paper_designs["robust"].warnings[0]
    assert "gain_bound" in warning and "suboptimality" in warning
    assert "WARNING" in paper_designs["co"].message
    assert not any(d.warnings for d in bounded_designs)
    fixed = paper_designs["fixed"]
    assert np.isnan(fixed.gain_norm) and fixed.warnings == ()


# ------------------------------------------------- the default: sane gains (issue 17 item 3)
@pytest.fixture(scope="module")
def default_designs(paper_problem):
    aug, ell, w = paper_problem
    return {"co": variable_gain_synthesis(aug, ell, w, None),
            "robust": robust_state_feedback(aug, ell, w)}


@pytest.mark.parametrize("name", ["co", "robust"])
def test_default_codesign_has_a_sane_gain(default_designs, paper_designs, name):
    """Oracles: the NumPy certificate re-run on the returned matrices; ``γ <= (1 + s)
    γ_min`` with ``γ_min`` the minimum-γ design's (``suboptimality=0``, its own solve) to
    1e-6 relative; ``||K0||₂`` and ``||[K0; K1; …]||₂`` from numpy.linalg: within the
    stage's ``κ`` and below 1e-5 times the minimum-γ gain's (measured: 17.9 and 18.7
    against 1.64e8 and 2.62e8); the nominal closed-loop poles from numpy.linalg, slow
    enough for 1 kHz (no warning)."""
    d, d_min = default_designs[name], paper_designs[name]
    _assert_certified(d)
    s = DEFAULT_SUBOPTIMALITY
    assert d.info["suboptimality"] == s
    # the first stage is the suboptimality=0 design itself (the same deterministic solve)
    assert d.info["gamma_min"] == d_min.gamma_solver
    assert d.info["minimum_gamma_design"]["gain_norm"] == d_min.gain_norm
    assert d_min.gamma * (1 - ORDER_RTOL) <= d.gamma <= (1 + s) * d_min.gamma * (1 + 1e-6)
    k_all = d.K0 if name == "robust" else np.concatenate([d.K0, *d.K])
    assert np.linalg.norm(k_all, 2) <= d.info["kappa"] * (1 + 1e-6)
    assert np.linalg.norm(d.K0, 2) <= 1e-5 * np.linalg.norm(d_min.K0, 2)
    wmax = float(np.max(np.abs(np.linalg.eigvals(d.aug.A0 + d.aug.B0 @ d.K0))))
    assert d.bandwidth == pytest.approx(wmax, rel=1e-12)
    assert wmax * 1e-3 < 1.0 and d.warnings == ()
    assert f"({100 * s:g} % above the minimum γ_min = {d_min.gamma_solver:.6g}" in d.message


def test_suboptimality_option(paper_problem):
    """A larger suboptimality buys a smaller gain (measured: ||K0|| 2.25 at 20 %); the
    option is validated, and exclusive with a gain bound."""
    aug, ell, w = paper_problem
    d = variable_gain_synthesis(aug, ell, w, None,
                                options=VariableGainOptions(suboptimality=0.2))
    _assert_certified(d)
    assert d.gamma <= 1.2 * d.info["gamma_min"] * (1 + 1e-6)
    assert np.linalg.norm(d.K0, 2) <= np.linalg.norm(np.concatenate([d.K0, *d.K]), 2)
    assert np.linalg.norm(np.concatenate([d.K0, *d.K]), 2) <= d.info["kappa"] * (1 + 1e-6)
    assert VariableGainOptions().co_design_suboptimality == DEFAULT_SUBOPTIMALITY
    assert VariableGainOptions(gain_bound=10.0).co_design_suboptimality == 0.0
    with pytest.raises(ParameterError, match="suboptimality"):
        VariableGainOptions(suboptimality=-0.1)
    with pytest.raises(ParameterError, match="either gain_bound or a positive"):
        VariableGainOptions(gain_bound=10.0, suboptimality=0.05)


def test_a_failed_least_gain_stage_returns_the_minimum_gamma_design(paper_problem,
                                                                     paper_designs):
    """A back-end that solves the minimum-γ problem but no least-gain step: the result is
    the minimum-γ design (bit for bit the suboptimality=0 one), said in its message, with
    its warning kept."""
    from adaptive_hinf.synthesis._clarabel_solve import solve_clarabel
    from adaptive_hinf.synthesis._method_base import SynthesisBackend
    from adaptive_hinf.synthesis._registry import BACKENDS, register_backend

    def solve(problem, ellipsoid, w, k0, kk, gain):
        if gain is not None and gain.mu is None:
            return problem._failed(ellipsoid, w, k0, kk, DesignStatus.SOLVER_FAILED,
                                   "refused", {}, 0)
        return solve_clarabel(problem, ellipsoid, w, k0, kk, gain)

    register_backend(SynthesisBackend(name="no-least-gain", formulation="conic",
                                      solve=solve))
    try:
        aug, ell, w = paper_problem
        d = variable_gain_synthesis(aug, ell, w, None, backend="no-least-gain")
    finally:
        BACKENDS.pop("no-least-gain")
    ref = paper_designs["co"]
    assert d.success and d.gamma == ref.gamma
    np.testing.assert_array_equal(d.K0, ref.K0)
    assert "so this is the minimum-γ design" in d.message and d.warnings
    assert "least_gain_failed" in d.info and d.info["least_gain_solves"] >= 8
