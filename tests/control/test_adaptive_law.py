"""The adaptive law (17) and the fixed-gain law.

Oracles: the definitions of eq (14) (E1, E2 built column by column), the Cauchy-Schwarz
argument in the proof of Theorem 1 (``gᵀθ <= ‖Σg‖ = gᵀθ̂`` for θ in Δ), Remark 1
(``θ̂ᵀΣ⁻²θ̂ = 1``), the hold rule of (17), and the NumPy form of the law that the library
ran before it was written once (tests/oracles/adaptive_law.py).
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from adaptive_hinf import (
    DimensionError,
    Ellipsoid,
    NonFiniteError,
    ParameterError,
    UncertainAffineSystem,
    augment_with_integrator,
)
from adaptive_hinf._jit import have_numba
from adaptive_hinf.control import (
    AdaptiveLaw,
    FixedGainLaw,
    StateFeedbackLaw,
    evaluate_variable_gain_law,
)
from adaptive_hinf.plants import PAPER_GAINS, paper_yaw_ellipsoid, paper_yaw_system

PAPER_K0 = np.array([PAPER_GAINS["K0"]], dtype=float)
PAPER_K = np.array(PAPER_GAINS["K"], dtype=float)[:, None, :]


def random_spd(rng: np.random.Generator, n: int, low: float = 0.1, high: float = 10.0):
    q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    return (q * rng.uniform(low, high, n)) @ q.T


def random_problem(seed: int, full_sigma: bool):
    """A random plant, augmented system, ellipsoid (diagonal or full Σ), gains and SPD P."""
    rng = np.random.default_rng(seed)
    n, m, big_n = int(rng.integers(1, 5)), int(rng.integers(1, 3)), int(rng.integers(1, 5))
    p, l = int(rng.integers(1, n + 1)), int(rng.integers(1, 3))
    plant = UncertainAffineSystem(
        A0=rng.standard_normal((n, n)), A=rng.standard_normal((big_n, n, n)),
        B0=rng.standard_normal((n, m)), B=rng.standard_normal((big_n, n, m)),
        Bw0=rng.standard_normal((n, l)), Bw=rng.standard_normal((big_n, n, l)),
        C1=rng.standard_normal((p, n)))
    aug = augment_with_integrator(plant)
    sigma = random_spd(rng, big_n, 0.2, 2.0) if full_sigma else rng.uniform(0.05, 2.0, big_n)
    ell = Ellipsoid(sigma)
    nbar = aug.n_states
    K0 = rng.standard_normal((m, nbar))
    K = rng.standard_normal((big_n, m, nbar))
    P = random_spd(rng, nbar)
    law = AdaptiveLaw(aug, ell, K0, K, P)
    return rng, aug, ell, K0, K, P, law


def regressor_by_definition(aug, K0, P, xbar):
    """g = (E1 + E2)ᵀ P x̄ with E1 = [Ā_i x̄]_i and E2 = [B̄_i K0 x̄]_i (eq 14)."""
    e1 = np.column_stack([aug.A[i] @ xbar for i in range(aug.n_params)])
    e2 = np.column_stack([aug.B[i] @ K0 @ xbar for i in range(aug.n_params)])
    return (e1 + e2).T @ P @ xbar


seeds = st.integers(0, 2**32 - 1)


@given(seeds, st.booleans())
@settings(max_examples=60, deadline=None)
def test_estimate_lies_on_the_boundary(seed, full):
    # Oracle: Remark 1, θ̂ᵀΣ⁻²θ̂ = 1; tolerance 1e-9 (cond(Σ) <= 40 here).
    rng, aug, ell, *_, law = random_problem(seed, full)
    th = law.update(rng.standard_normal(aug.n_states), law.initial_memory())
    inv = np.linalg.inv(ell.sigma_squared)
    assert abs(th @ inv @ th - 1.0) <= 1e-9


@given(seeds, st.booleans())
@settings(max_examples=60, deadline=None)
def test_regressor_matches_definition(seed, full):
    # Oracle: eq (14) built column by column; tolerance 1e-12 relative to ‖(E1+E2)‖‖P‖‖x̄‖².
    rng, aug, _, K0, _, P, law = random_problem(seed, full)
    xbar = rng.standard_normal(aug.n_states)
    ref = regressor_by_definition(aug, K0, P, xbar)
    scale = 1.0 + np.linalg.norm(P) * (np.linalg.norm(aug.A) + np.linalg.norm(aug.B)
                                       * np.linalg.norm(K0)) * (xbar @ xbar)
    np.testing.assert_allclose(law.regressor(xbar), ref, rtol=0, atol=1e-12 * scale)


@given(seeds, st.booleans())
@settings(max_examples=60, deadline=None)
def test_estimate_maximises_the_cross_term_over_the_ellipsoid(seed, full):
    # Oracle: proof of Theorem 1, x̄ᵀP(E1+E2)θ <= x̄ᵀP(E1+E2)θ̂ for every θ in Δ, with
    # equality value ‖Σg‖. Tolerance 1e-10 ‖Σg‖ (rounding in two inner products).
    rng, aug, ell, K0, _, P, law = random_problem(seed, full)
    xbar = rng.standard_normal(aug.n_states)
    g = regressor_by_definition(aug, K0, P, xbar)
    th_hat = law.update(xbar, law.initial_memory())
    bound = np.linalg.norm(ell.sigma @ g)
    tol = 1e-10 * bound
    np.testing.assert_allclose(g @ th_hat, bound, rtol=1e-10)
    thetas = np.vstack([ell.sample(rng, 200), ell.sample(rng, 200, boundary=True)])
    assert np.all(thetas @ g <= g @ th_hat + tol)


@given(seeds, st.booleans())
@settings(max_examples=40, deadline=None)
def test_input_is_the_variable_gain_at_the_new_estimate(seed, full):
    # Oracle: u = K(θ̂(t)) x̄(t) with K(θ̂) = K0 + Σ θ̂_i K_i (law 17 is algebraic in x̄);
    # tolerance 1e-12 of (‖K0‖ + Σ‖K_i‖‖Σ‖)‖x̄‖. Covers m = 1 and m = 2.
    rng, aug, ell, K0, K, _, law = random_problem(seed, full)
    xbar = rng.standard_normal(aug.n_states)
    u, th = law(xbar, law.initial_memory())
    np.testing.assert_allclose(th, law.update(xbar, law.initial_memory()), rtol=0, atol=1e-12)
    expected = (K0 + np.tensordot(th, K, axes=1)) @ xbar
    scale = (np.linalg.norm(K0) + np.linalg.norm(K) * np.linalg.norm(ell.sigma)) \
        * np.linalg.norm(xbar)
    np.testing.assert_allclose(u, expected, rtol=0, atol=1e-12 * scale)
    assert u.shape == (K0.shape[0],)


@given(seeds, st.booleans(), st.floats(-1e3, 1e3).filter(lambda c: abs(c) > 1e-3))
@settings(max_examples=40, deadline=None)
def test_estimate_is_invariant_to_scaling_of_the_state(seed, full, c):
    # Oracle: g is quadratic in x̄, so θ̂(c x̄) = θ̂(x̄) for c ≠ 0; tolerance 1e-9.
    rng, aug, *_, law = random_problem(seed, full)
    xbar = rng.standard_normal(aug.n_states)
    prev = law.initial_memory()
    np.testing.assert_allclose(law.update(c * xbar, prev), law.update(xbar, prev),
                               rtol=1e-9, atol=1e-12)


@given(seeds, st.booleans())
@settings(max_examples=30, deadline=None)
def test_hold_rule_at_zero_state(seed, full):
    # Oracle: (17), θ̂(t) = θ̂(t⁻) when (E1+E2)ᵀPx̄ = 0; x̄ = 0 gives g = 0 exactly.
    rng, aug, ell, *_, law = random_problem(seed, full)
    prev = ell.boundary_point(rng.standard_normal(ell.dim))
    out = law.update(np.zeros(aug.n_states), prev)
    np.testing.assert_array_equal(out, prev)
    u, mem = law(np.zeros(aug.n_states), prev)
    np.testing.assert_array_equal(mem, prev)
    np.testing.assert_array_equal(u, 0.0)


def test_hold_rule_when_the_directions_vanish(rng):
    # Oracle: (17). With Ā_i = 0 and B̄_i = 0 the regressor is identically zero, so the
    # estimate is held at θ̂0 for any state.
    plant = UncertainAffineSystem(A0=[[0.0, 1.0], [-1.0, -1.0]], A=np.zeros((2, 2, 2)),
                                  B0=[[0.0], [1.0]], Bw0=[[0.0], [1.0]], C1=[[1.0, 0.0]])
    aug = augment_with_integrator(plant)
    ell = Ellipsoid([0.5, 0.2])
    th0 = ell.boundary_point([1.0, -2.0])
    law = AdaptiveLaw(aug, ell, np.ones((1, 3)), np.ones((2, 1, 3)), np.eye(3), theta_hat0=th0)
    for xbar in rng.standard_normal((5, 3)):
        np.testing.assert_array_equal(law.update(xbar, law.initial_memory()), th0)


def test_hold_threshold_is_relative():
    # Oracle: the documented rule ‖Σg‖ <= hold_tol·s·‖x̄‖² with ‖Σg‖ <= s‖x̄‖²: a
    # hold_tol above 1 holds every update, hold_tol = 0 updates for every nonzero g, and a
    # tiny state (1e-160) is not mistaken for g = 0 (an absolute threshold would hold).
    aug = augment_with_integrator(paper_yaw_system())
    ell = paper_yaw_ellipsoid()
    xbar = np.array([0.1, -0.3, 0.7])
    prev = ell.boundary_point([0.0, 0.0, 1.0])
    holding = AdaptiveLaw(aug, ell, PAPER_K0, PAPER_K, np.eye(3), hold_tol=1.0 + 1e-9)
    np.testing.assert_array_equal(holding.update(xbar, prev), prev)
    exact = AdaptiveLaw(aug, ell, PAPER_K0, PAPER_K, np.eye(3), hold_tol=0.0)
    assert not np.allclose(exact.update(xbar, prev), prev)
    default = AdaptiveLaw(aug, ell, PAPER_K0, PAPER_K, np.eye(3))
    for c in (1e-160, 1e-100, 1e100, 1e150):  # ‖Σg‖² would under/overflow unscaled
        np.testing.assert_allclose(default.update(c * xbar, prev), default.update(xbar, prev),
                                   rtol=1e-12)


def test_variable_gain_is_affine_in_the_estimate():
    # Oracle: K(θ̂) = K0 + Σ θ̂_i K_i with the published gains (Section IV); u = K(θ̂)x̄.
    aug = augment_with_integrator(paper_yaw_system())
    law = AdaptiveLaw(aug, paper_yaw_ellipsoid(), PAPER_K0, PAPER_K, np.eye(3))
    th = np.array([0.3, -0.1, 0.05])
    expected = PAPER_K0 + 0.3 * PAPER_K[0] - 0.1 * PAPER_K[1] + 0.05 * PAPER_K[2]
    np.testing.assert_allclose(law.gain(th), expected, rtol=1e-15, atol=1e-15)
    xbar = np.array([0.2, 1.0, -0.5])
    u, th_new = law(xbar, law.initial_memory())
    np.testing.assert_allclose(u, law.gain(th_new) @ xbar, rtol=1e-14)


def test_default_initial_estimate_is_on_the_boundary():
    # Oracle: Theorem 1 requires θ̂(0) on ∂Δ; tolerance 1e-12.
    aug = augment_with_integrator(paper_yaw_system())
    ell = paper_yaw_ellipsoid()
    law = AdaptiveLaw(aug, ell, PAPER_K0, PAPER_K, np.eye(3))
    assert abs(ell.normalized_radius(law.initial_memory()) - 1.0) < 1e-12
    np.testing.assert_array_equal(law.theta_hat(law.initial_memory()), law.theta_hat0)


def test_from_design_reads_the_attributes():
    aug = augment_with_integrator(paper_yaw_system())
    design = SimpleNamespace(aug=aug, ellipsoid=paper_yaw_ellipsoid(), K0=PAPER_K0,
                             K=PAPER_K, P=np.eye(3))
    law = AdaptiveLaw.from_design(design, hold_tol=1e-8)
    np.testing.assert_array_equal(law.K, PAPER_K)
    assert law.hold_tol == 1e-8
    nominal = FixedGainLaw.from_design(design)
    assert (nominal.n_params, nominal.n_inputs, nominal.n_states) == (3, 1, 3)
    with pytest.raises(ParameterError, match="missing"):
        AdaptiveLaw.from_design(SimpleNamespace(aug=aug))


def _paper_args(**over):
    aug = augment_with_integrator(paper_yaw_system())
    kw = dict(aug=aug, ellipsoid=paper_yaw_ellipsoid(), K0=PAPER_K0, K=PAPER_K, P=np.eye(3))
    kw.update(over)
    return kw


@pytest.mark.parametrize(
    ("override", "error", "message"),
    [
        ({"K0": np.ones((1, 2))}, DimensionError, "K0 must have shape"),
        ({"K": np.ones((2, 1, 3))}, DimensionError, "K must hold 3"),
        ({"K": np.ones((3, 1, 2))}, DimensionError, "K"),
        ({"P": np.eye(2)}, DimensionError, "P must have shape"),
        ({"P": [[1, 2, 0], [0, 1, 0], [0, 0, 1]]}, ParameterError, "P must be symmetric"),
        ({"P": -np.eye(3)}, ParameterError, "P must be positive definite"),
        ({"P": np.diag([1.0, np.nan, 1.0])}, NonFiniteError, "P must be finite"),
        ({"K0": [[np.inf, 0, 0]]}, NonFiniteError, "K0 must be finite"),
        ({"ellipsoid": Ellipsoid([0.5, 0.3])}, DimensionError, "dimension N = 3"),
        ({"theta_hat0": [0.1, 0.0, 0.0]}, ParameterError, "boundary"),
        ({"theta_hat0": [0.5, 0.0]}, DimensionError, "theta_hat0 must have shape"),
        ({"hold_tol": -1.0}, ParameterError, "hold_tol"),
        ({"aug": paper_yaw_system()}, ParameterError, "AugmentedSystem"),
    ],
)
def test_bad_construction_is_rejected(override, error, message):
    kw = _paper_args(**override)
    options = {k: kw.pop(k) for k in ("theta_hat0", "hold_tol") if k in kw}
    with pytest.raises(error, match=message):
        AdaptiveLaw(kw["aug"], kw["ellipsoid"], kw["K0"], kw["K"], kw["P"], **options)


def test_user_initial_estimate_on_boundary_is_accepted():
    law = AdaptiveLaw(**_paper_args(), theta_hat0=[0.0, 0.3, 0.0])
    np.testing.assert_array_equal(law.initial_memory(), [0.0, 0.3, 0.0])


@pytest.mark.parametrize(
    ("xbar", "error"),
    [([1.0, 2.0], DimensionError), ([1.0, np.nan, 0.0], NonFiniteError),
     ([[1.0, 2.0, 3.0]], DimensionError)],
)
def test_bad_state_is_rejected(xbar, error):
    law = AdaptiveLaw(**_paper_args())
    with pytest.raises(error, match="xbar"):
        law(xbar, law.initial_memory())
    with pytest.raises(error, match="xbar"):
        law.update(xbar, law.initial_memory())
    with pytest.raises(error, match="xbar"):
        law.regressor(xbar)


def test_fixed_gain_law():
    # Oracle: u = K0 x̄ (the nominal controller), θ̂ logged as zeros.
    law = FixedGainLaw(PAPER_K0, n_params=3)
    assert isinstance(law, StateFeedbackLaw)
    xbar = np.array([0.5, -1.0, 2.0])
    u, mem = law(xbar, law.initial_memory())
    np.testing.assert_allclose(u, PAPER_K0 @ xbar, rtol=1e-15)
    np.testing.assert_array_equal(mem, np.zeros(3))
    with pytest.raises(DimensionError, match="xbar"):
        law([1.0], law.initial_memory())
    with pytest.raises(ParameterError, match="n_params"):
        FixedGainLaw(PAPER_K0, n_params=-1)


def test_both_laws_share_the_interface():
    adaptive = AdaptiveLaw(**_paper_args())
    nominal = FixedGainLaw(PAPER_K0, n_params=3)
    for law in (adaptive, nominal):
        assert isinstance(law, StateFeedbackLaw)
        assert (law.n_states, law.n_inputs, law.n_params) == (3, 1, 3)


SCALES = [1e-310, 1e-150, 1e-60, 1e-3, 1.0, 1e3, 1e60, 1e150]


def _close(got, want, what):
    # rtol 1e-12, and atol 1e-12 of the largest entry (an entry near zero by cancellation)
    big = float(np.max(np.abs(want))) if np.size(want) else 0.0
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12 * big, err_msg=what)


@given(seeds, st.booleans(), st.sampled_from(SCALES), st.sampled_from([0.0, 0.2]),
       st.sampled_from(["random", "zero", "held"]))
@settings(max_examples=150, deadline=None)
def test_library_law_equals_the_numpy_oracle(seed, full, scale, layer, case):
    # Oracle: tests/oracles/adaptive_law.py, the NumPy form the library ran before (17) was
    # written once (matrix products, another summation order): θ̂, u and g agree to 1e-12
    # relative, over states 1e-310..1e150 (the scaled fallback, a subnormal included),
    # diagonal and full Σ, with and without the boundary layer, and the hold rule (x̄ = 0;
    # hold_tol = 1 + 1e-9, above the bound ‖Σg‖ <= s‖x̄‖², holds every update).
    from tests.oracles.adaptive_law import NumpyAdaptiveLaw

    rng, aug, ell, K0, K, P, _ = random_problem(seed, full)
    hold_tol = 1.0 + 1e-9 if case == "held" else 1e-10
    law = AdaptiveLaw(aug, ell, K0, K, P, boundary_layer=layer, hold_tol=hold_tol)
    oracle = NumpyAdaptiveLaw(law)
    xbar = (rng.standard_normal(aug.n_states) * scale if case != "zero"
            else np.zeros(aug.n_states))
    prev = ell.boundary_point(rng.standard_normal(ell.dim))
    u, th = law._evaluate(xbar, prev)
    u_ref, th_ref = oracle._evaluate(xbar, prev)
    _close(th, th_ref, "theta_hat")
    _close(u, u_ref, "u")
    _close(law.update(xbar, prev), oracle.update(xbar, prev), "update")
    if case != "random":
        np.testing.assert_array_equal(th, prev)  # the hold rule returns θ̂(t⁻) exactly
    if 1e-150 <= scale <= 1e60:  # g ~ scale² is representable (and not subnormal)
        _close(law.regressor(xbar), oracle.regressor(xbar), "regressor")
    assert law.switching_scale == pytest.approx(oracle.scale, rel=1e-15)


@pytest.mark.skipif(not have_numba(), reason="numba is not installed")
@given(seeds, st.booleans(), st.sampled_from(SCALES), st.sampled_from([0.0, 0.2]))
@settings(max_examples=60, deadline=None)
def test_compiled_law_equals_its_python_function(seed, full, scale, layer):
    # Oracle: evaluate_variable_gain_law run by the Python interpreter. numba compiles it
    # with IEEE arithmetic (no fast-math: no reordering, no fused multiply-add), so the
    # compiled law performs the same operations in the same order: bit for bit.
    from adaptive_hinf.control.adaptive_law import compiled_variable_gain_law

    rng, aug, ell, K0, K, P, _ = random_problem(seed, full)
    law = AdaptiveLaw(aug, ell, K0, K, P, boundary_layer=layer)
    a = law.law_arrays()
    xbar = rng.standard_normal(aug.n_states) * scale
    prev = law.initial_memory()
    out = []
    for fn in (compiled_variable_gain_law(), evaluate_variable_gain_law):
        th, u = np.empty(aug.n_params), np.empty(aug.n_inputs)
        fn(xbar, prev, True, a.G, a.Kall, a.sigma, a.hold_factor, a.layer_factor, th, u,
           np.empty(aug.n_params), np.empty(aug.n_params))
        out.append((th, u))
    assert compiled_variable_gain_law() is not evaluate_variable_gain_law
    np.testing.assert_array_equal(out[0][0], out[1][0])
    np.testing.assert_array_equal(out[0][1], out[1][1])


def test_subnormal_state_gives_a_boundary_estimate():
    # Oracle: θ̂(c x̄) = θ̂(x̄) (g is quadratic in x̄) and Remark 1; found by hypothesis: the
    # loop form once scaled x̄ by 1/max|x̄_j|, which overflows for a subnormal state.
    aug = augment_with_integrator(paper_yaw_system())
    ell = paper_yaw_ellipsoid()
    law = AdaptiveLaw(aug, ell, PAPER_K0, PAPER_K, np.eye(3))
    prev = law.initial_memory()
    x = np.array([0.0, 0.0, 1.0])
    th = law.update(2.225073858507e-311 * x, prev)
    np.testing.assert_allclose(th, law.update(x, prev), rtol=1e-12)
    assert abs(ell.normalized_radius(th) - 1.0) < 1e-12


def test_array_form_of_a_fixed_gain_is_k0():
    # Oracle: u = K0 x̄ by hand (small integers and halves: exact in any summation order),
    # θ̂ unchanged.
    law = FixedGainLaw([[2.0, -1.0, 0.5]], n_params=2)
    a = law.law_arrays()
    x = np.array([1.0, 3.0, -2.0])
    th, u, g, sg = np.empty(2), np.empty(1), np.empty(2), np.empty(2)
    evaluate_variable_gain_law(x, a.theta_hat0, a.adaptive, a.G, a.Kall, a.sigma, 0.0, 0.0,
                               th, u, g, sg)
    assert u.tolist() == [2.0 - 3.0 - 1.0]
    assert th.tolist() == [0.0, 0.0]
    u2, mem = law(x, np.array([0.25, -0.5]))
    assert u2.tolist() == [-2.0] and mem.tolist() == [0.25, -0.5]
