"""Sampled-data certificate, frozen ZOH check and the law's inequality (issue 11, item 1).

Oracles: exact ZOH discretisation by ``scipy.signal.cont2discrete`` (an independent
implementation of the frozen check), sampled simulations by
:func:`adaptive_hinf.simulation.simulate` (soundness: no empirical gain above γ_h), the
continuous-time certificate of Theorem 1 (the h → 0 limit), and direct evaluation of
``gᵀθ - gᵀθ̂`` for the law's inequality.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.signal import cont2discrete

from adaptive_hinf import (
    AdaptiveLaw,
    NonFiniteError,
    ParameterError,
    certify_max_sample_time,
    certify_sampled,
)
from adaptive_hinf.simulation import LinearUncertainPlant, Scenario, pulse_signal, simulate
from adaptive_hinf.simulation.signals import Signal
from adaptive_hinf.synthesis import (
    DesignStatus,
    NominalHinfOptions,
    SampledDataOptions,
    continuous_limit_gamma,
    evaluate_variable_gains,
    frozen_sampled_check,
    law_frozen_check,
    min_unstable_sample_time,
    nominal_hinf_lmi,
    variable_gain_synthesis,
)


@pytest.fixture(scope="module")
def published(paper_problem, published_gains):
    aug, ell, w = paper_problem
    return evaluate_variable_gains(aug, ell, w, *published_gains)


@pytest.fixture(scope="module")
def ours(paper_problem):
    """The design ``reproduce`` writes: K0 at 5 % above γ_min, then Step 2."""
    aug, ell, w = paper_problem
    s1 = nominal_hinf_lmi(aug, w, options=NominalHinfOptions(suboptimality=0.05))
    return variable_gain_synthesis(aug, ell, w, s1.K)


@pytest.fixture(scope="module")
def published_at_100hz(published):
    return certify_sampled(published, 0.01)


# ---------------------------------------------------------------- bad input
@pytest.mark.parametrize("h", [0.0, -0.01])
def test_non_positive_sample_time_raises(published, h):
    with pytest.raises(ParameterError, match="sample_time"):
        certify_sampled(published, h)
    with pytest.raises(ParameterError, match="sample_time"):
        frozen_sampled_check(published, h)


@pytest.mark.parametrize("h", [math.nan, math.inf])
def test_non_finite_sample_time_raises(published, h):
    with pytest.raises(NonFiniteError, match="sample_time"):
        certify_sampled(published, h)


def test_failed_design_is_rejected(published):
    class Failed:
        success = False
        status = DesignStatus.INFEASIBLE
        aug, ellipsoid, weights = published.aug, published.ellipsoid, published.weights
        K0, K, P = published.K0, published.K, published.P

    with pytest.raises(ParameterError, match="did not succeed"):
        certify_sampled(Failed(), 0.01)


# ---------------------------------------------------------------- the frozen check
def _radius_by_cont2discrete(design, h, theta, theta_hat):
    aug = design.aug
    a, b, _ = aug.plant.at(theta)
    n = a.shape[0]
    ad, bd, *_ = cont2discrete((a, b, np.eye(n), np.zeros((n, b.shape[1]))), h, "zoh")
    p = aug.n_integrators
    c1 = -aug.A0[:p, p:]
    phi = np.block([[np.eye(p), -h * c1], [np.zeros((n, p)), ad]])
    gam = np.vstack([np.zeros((p, b.shape[1])), bd])
    return max(abs(np.linalg.eigvals(phi + gam @ design.gain(theta_hat))))


@pytest.mark.parametrize("rate", [100.0, 50.0])
def test_frozen_check_agrees_with_cont2discrete(ours, rate):
    """Oracle: scipy.signal.cont2discrete('zoh'); tolerance 1e-10 absolute on ρ."""
    chk = frozen_sampled_check(ours, 1.0 / rate)
    assert chk.spectral_radius.shape == (64,)
    for i in (0, 17, 42, 63):
        ref = _radius_by_cont2discrete(ours, 1.0 / rate, chk.theta[i], chk.theta_hat[i])
        assert abs(chk.spectral_radius[i] - ref) <= 1e-10


def test_frozen_check_figures_of_issue_11(ours, published):
    """The figures of issue 11 (re-derived here with cont2discrete above): ours 0.978 at
    100 Hz, 1.076 at 70 Hz, 2.05 at 50 Hz; the published gains stable at 60 Hz, not at 50."""
    assert frozen_sampled_check(ours, 0.01).max_spectral_radius == pytest.approx(0.978, abs=1e-3)
    assert frozen_sampled_check(ours, 1 / 70).max_spectral_radius == pytest.approx(1.077,
                                                                                  abs=1e-3)
    assert frozen_sampled_check(ours, 0.02).max_spectral_radius == pytest.approx(2.054,
                                                                                abs=1e-3)
    assert not frozen_sampled_check(published, 1 / 60).unstable
    assert frozen_sampled_check(published, 1 / 50).unstable


@pytest.mark.slow  # a bisection of frozen discrete loops over h
def test_min_unstable_interval_brackets_the_crossing(published):
    """h₂: stable just below, unstable at it (bisection tolerance 1e-4 relative)."""
    h2 = min_unstable_sample_time(published)
    assert 1 / 60 < h2 < 1 / 50
    assert frozen_sampled_check(published, h2).unstable
    assert not frozen_sampled_check(published, h2 * (1 - 2e-4)).unstable


# ---------------------------------------------------------------- consistency
# Each case one sampled-data SDP; at 70 Hz ours is near the edge of feasibility and the solver
# and its retries took 130 s on the loaded 2-core machine (the 50 Hz cases 2.5 s): the slow
# tier. The 50 Hz cases keep both designs in the fast tier.
@pytest.mark.parametrize("which,rate", [pytest.param("ours", 70.0, marks=pytest.mark.slow),
                                        ("ours", 50.0), ("published", 50.0)])
def test_no_certificate_where_a_frozen_loop_is_unstable(ours, published, which, rate):
    """Where a box-corner frozen loop is unstable nothing is certified; INFEASIBLE ("not
    certifiable", "unstable") only where the deployed law (17) diverges in the loop."""
    design = ours if which == "ours" else published
    cert = certify_sampled(design, 1.0 / rate)
    assert frozen_sampled_check(design, 1.0 / rate).unstable
    assert not cert.success
    assert cert.law_frozen is not None
    if cert.law_frozen.unstable:
        assert cert.status is DesignStatus.INFEASIBLE
        assert "the deployed controller is unstable" in cert.message
    else:
        assert "not shown unstable" in cert.message


def test_law_in_the_loop_limit_of_the_paper_design(ours):
    """Issue 17: the box-corner h₂ (13.8 ms) is not the deployed controller's limit; with
    law (17) in the loop the frozen runs still decay at 16 ms and diverge by 17 ms
    (oracle: the exactly discretised loop run with the package's law (17); per-step growth
    below/above 1)."""
    h2_box = min_unstable_sample_time(ours)
    assert h2_box == pytest.approx(0.0138, abs=1e-4)
    assert not law_frozen_check(ours, 0.016).unstable
    assert law_frozen_check(ours, 0.017).unstable
    assert law_frozen_check(ours, 0.02).max_growth > 1.1


def test_reachable_pairs_lie_in_the_set_the_law_reaches(ours):
    """θ̂ on ∂Δ (radius 1 within 1e-12), θ in Δ; box corners at radius sqrt(N)."""
    ell = ours.ellipsoid
    chk = frozen_sampled_check(ours, 0.01, pairs="reachable")
    r_hat = [ell.normalized_radius(t) for t in chk.theta_hat]
    r = [ell.normalized_radius(t) for t in chk.theta]
    assert max(abs(x - 1.0) for x in r_hat) < 1e-12 and max(r) <= 1 + 1e-12
    box = frozen_sampled_check(ours, 0.01)
    assert max(ell.normalized_radius(t) for t in box.theta_hat) == pytest.approx(3 ** 0.5)


def test_messages_print_enough_digits():
    from adaptive_hinf.synthesis.sampled_data import exceeds_one_text

    assert exceeds_one_text(1.0004) == "1 + 0.0004"
    assert exceeds_one_text(0.99996) == "1 - 4e-05"
    assert exceeds_one_text(1.5) == "1.5"


# ---------------------------------------------------------------- the certificate
@pytest.mark.slow  # the sampled-data SDP at 100 Hz (64 corner pairs)
def test_published_gains_certified_at_100hz(published_at_100hz):
    """Certificate checked by NumPy at all 64 corner pairs, both LMIs, with a margin."""
    c = published_at_100hz
    assert c.success, c.message
    assert c.lmi_max_eig.shape == (64, 2)
    assert np.all(c.lmi_max_eig < 0) and c.margin > 0
    assert c.p_min_eig > 0 and c.u_min_eig > 0 and c.sigma >= 0
    assert not c.frozen.unstable


@pytest.mark.slow  # two sampled-data SDPs (1 kHz, h → 0)
def test_sampled_gamma_converges_to_the_continuous_one(published):
    """As h → 0: γ_h at 1 kHz within 1e-3 relative of the h → 0 limit of the same LMI
    family, which is at most the Theorem-1 γ of the design (1e-4 relative, solver
    accuracy), and γ_h grows with h (γ(1 ms) <= γ(10 ms))."""
    g0 = continuous_limit_gamma(published)
    assert g0 <= published.gamma * (1 + 1e-4)
    c = certify_sampled(published, 1e-3)
    assert c.success
    assert g0 * (1 - 1e-4) <= c.gamma_certified <= g0 * (1 + 1e-3)


def _boundary_switching(ell, rng, t_final, period):
    """θ(t) piecewise constant on ∂Δ, switching every ``period`` seconds."""
    times = np.arange(0.0, t_final + period, period)
    dirs = rng.choice([-1.0, 1.0], size=(times.size, ell.dim)) * rng.uniform(
        0.2, 1.0, size=(times.size, ell.dim))
    pts = np.array([ell.boundary_point(d) for d in dirs])
    return Signal.from_samples(times, pts, interpolation="zoh")


@pytest.mark.slow  # needs the 100 Hz sampled-data SDP (fixture published_at_100hz)
@pytest.mark.parametrize("seed", [0, 1])
def test_soundness_sampled_runs_stay_below_gamma_h(published, published_at_100hz,
                                                   paper_problem, seed):
    """Sampled runs at the certified 100 Hz (switching θ(t) on ∂Δ, a step command held
    between samples, disturbance pulses): the empirical L2 gain from ω_a to z never exceeds
    γ_h. Oracle: simulate(controller_update='sampled'), rk4 with dt = h/10; the 1e-3
    relative slack covers the trapezoid quadrature of ‖z‖², ‖ω_a‖² on that grid."""
    aug, ell, w = paper_problem
    h = 0.01
    rng = np.random.default_rng(seed)
    dist = Signal.from_callable(lambda t: pulse_signal(5.0, 3.0, 4.0)(t)
                                + pulse_signal(-8.0, 6.0, 6.2)(t))
    scen = Scenario(8.0, [20.0], disturbance=dist,
                    theta=_boundary_switching(ell, rng, 8.0, 0.37 + 0.1 * seed),
                    weights=w, ellipsoid=ell)
    law = AdaptiveLaw.from_design(published)
    res = simulate(LinearUncertainPlant(aug.plant), law, scen, dt=h / 10,
                   controller_update="sampled", sample_time=h)
    assert res.success
    gamma_h = published_at_100hz.gamma_certified
    assert res.metrics.l2_gain <= gamma_h * (1 + 1e-3)


@pytest.mark.slow  # a bisection of sampled-data SDPs
def test_max_sample_interval_is_certified_and_below_h2(published):
    """h₁ from a coarse bisection: certified at h₁, and h₁ < h₂ (soundness)."""
    h2 = min_unstable_sample_time(published)
    c = certify_max_sample_time(published, rtol=0.2, h_min=5e-3)
    assert c.success and c.sample_time < h2
    assert c.sample_time >= 5e-3


@pytest.mark.slow  # one sampled-data SDP at 64 pairs (and, on the old code, the cvxpy form)
def test_balanced_scaling_is_one_solve_with_no_fallback(published, monkeypatch):
    """``scaling="balance"`` (the bisection's midpoints) solves once, in the balanced
    coordinates, and calls a failure not certified: at 16.04 ms (a midpoint of the default
    bisection, between h₁ = 15.69 ms and h₂ = 17.07 ms of docs/results.md) Clarabel stops
    (InsufficientProgress, not a proof of infeasibility, measured), and the cvxpy form,
    which certified none of the bisection's failed midpoints, is not tried (it was before
    issue 20: two solves)."""
    import adaptive_hinf.synthesis.sampled_data as sd

    calls = []
    real = sd._sampled_sdp

    def counted(user, h, opts, coords):
        calls.append((opts.backend, coords.t is not None))
        return real(user, h, opts, coords)

    monkeypatch.setattr(sd, "_sampled_sdp", counted)
    c = certify_sampled(published, 0.0160355,
                        options=SampledDataOptions(scaling="balance", diagnose=False))
    assert not c.success  # a solver failure: what a fallback would have retried
    assert c.status not in (DesignStatus.OPTIMAL, DesignStatus.INFEASIBLE)
    assert calls == [("clarabel", True)]
    assert "retry" not in c.info and "the retries" not in c.message


# ---------------------------------------------------------------- the law's inequality
@pytest.mark.parametrize("beta", [0.0, 0.05, 0.3])
def test_law_inequality_behind_the_switching_cost(published, beta, rng):
    """gᵀθ - gᵀθ̂ <= c‖x̄‖² for θ in Δ with c = max(2·hold_tol, β/4)·s: the inequality
    the S-procedure term uses (direct evaluation at random states, θ on ∂Δ, 1e-12 slack)."""
    opts = SampledDataOptions(boundary_layer=beta)
    from adaptive_hinf.synthesis import sampled_loop_data

    c = sampled_loop_data(published, options=opts).switching_cost
    law = AdaptiveLaw.from_design(published, boundary_layer=beta)
    assert c == pytest.approx(max(2 * law.hold_tol, beta / 4) * law.switching_scale)
    ell = published.ellipsoid
    worst = -np.inf
    for _ in range(400):
        xb = rng.normal(size=3) * rng.choice([1e-3, 1.0, 30.0])
        th_hat = law.update(xb, law.initial_memory())
        g = law.regressor(xb)
        th = ell.boundary_point(ell.sigma @ g if rng.random() < 0.7 else rng.normal(size=3))
        worst = max(worst, (g @ th - g @ th_hat) / (xb @ xb))
    assert worst <= c + 1e-12 * law.switching_scale


# ---------------------------------------------------------------- coordinates of the solve
def _random_values(rng, nb, la):
    dz = 3 * nb + la
    sym = rng.normal(size=(2, nb, nb))
    return {"P": sym[0] + sym[0].T + 10 * np.eye(nb), "U": sym[1] @ sym[1].T + np.eye(nb),
            "P2": rng.normal(size=(nb, nb)), "P3": rng.normal(size=(nb, nb)),
            "N": rng.normal(size=(dz, nb)), "sigma": 0.7, "delta": 5.0}


@pytest.mark.parametrize("alpha", [1.0, 0.01, 37.0])
def test_solve_coordinates_are_a_congruence(published, rng, alpha):
    """The state scaling ``x̄ = T x̃`` and the time unit ``α`` of ``_Coordinates``: variables
    ``ṽ`` at ``h/α`` in the scaled loop, mapped back, give the user's LMIs
    ``F = E F̃ E`` with ``E = blockdiag(T⁻¹, αT⁻¹, αT⁻¹, I, I)`` (and ``αT⁻¹`` on the ``N``
    column of the τ = h block), which is what makes the mapped answer a certificate.
    Oracle: the two assemblies of sampled_lmi_blocks, rel 1e-12 of ‖F‖."""
    from adaptive_hinf.synthesis.sampled_data import (
        _Coordinates,
        _lyapunov_scaling,
        sampled_lmi_blocks,
        sampled_loop_data,
    )

    loop = sampled_loop_data(published)
    nb, la, q = loop.Ac.shape[1], loop.Bw.shape[2], loop.Cc.shape[0]
    t = _lyapunov_scaling(published)
    assert np.all(np.log2(t) == np.round(np.log2(t)))  # powers of 2
    coords = _Coordinates(t=t, alpha=alpha)
    h = 0.01
    tv = _random_values(rng, nb, la)
    uv = coords.back(tv, nb, la)
    ti = np.diag(1 / t)
    e = sla_block_diag(ti, alpha * ti, alpha * ti, np.eye(la), np.eye(q))
    for p in (0, 17, 63):
        f0s, fhs = sampled_lmi_blocks(coords.loop(loop), p, coords.sample_time(h), tv)
        f0, fh = sampled_lmi_blocks(loop, p, h, uv)
        np.testing.assert_allclose(f0, e @ f0s @ e, rtol=0, atol=1e-12 * np.abs(f0).max())
        eh = sla_block_diag(e, alpha * ti)
        np.testing.assert_allclose(fh, eh @ fhs @ eh, rtol=0, atol=1e-12 * np.abs(fh).max())


def sla_block_diag(*blocks):
    from scipy.linalg import block_diag

    return block_diag(*blocks)


def test_equilibrated_check_resolves_a_badly_scaled_block():
    """A negative definite block in badly scaled coordinates (``F = S M S``, ``M`` with
    eigenvalues in [-2, -1], ``S`` spanning 1e-6..1e6): the eigenvalues of ``F`` itself are
    known to ``dim·ε·‖F‖`` only (its λ_max, about -1e-12, is far below that), those of the
    power-of-2 congruence ``D F D`` are in [-8, -1/8] (the diagonal within a factor 2 of
    -1), with the same inertia. Oracle: Sylvester's law and the construction of M."""
    from adaptive_hinf.synthesis.sampled_data import _equilibrated

    rng = np.random.default_rng(3)
    q, _ = np.linalg.qr(rng.normal(size=(6, 6)))
    m = -q @ np.diag(np.linspace(1.0, 2.0, 6)) @ q.T
    s = np.diag(np.logspace(-6, 6, 6))
    f = s @ m @ s
    ev = np.linalg.eigvalsh(f)
    # the unequilibrated test (margin 1e-13·‖F‖) cannot pass: λ_max is lost in rounding
    assert not ev[-1] < -1e-13 * np.abs(ev).max()
    evd = np.linalg.eigvalsh(_equilibrated(f))
    assert evd[0] >= -8 and evd[-1] <= -1 / 8
    d = np.diag(_equilibrated(f))
    assert np.all((d <= -0.5) & (d >= -2.0))
    # the ω rows kept as they are (the Schur complement on them is invariant)
    kept = _equilibrated(f, keep=slice(4, 6))
    np.testing.assert_array_equal(kept[4:, 4:], f[4:, 4:])


def test_unknown_scaling_is_rejected():
    with pytest.raises(ParameterError, match="'lyapunov'"):
        SampledDataOptions(scaling="diagonal")  # type: ignore[arg-type]
    assert SampledDataOptions(scaling="lyapunov").scaling == "lyapunov"
