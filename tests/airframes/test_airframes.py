"""Issue 17: real airframes from their raw data to a certified sampled controller.

Oracles: the NumPy certificates of Theorem 1 (``certify_variable_gains``) and of the
sampled-data LMIs (``check_sampled_variables``), both in the user's coordinates; the exact
ZOH discretisation for the frozen checks; ``||K||₂`` and the closed-loop poles from
``numpy.linalg``. Figures quoted in docs/airframes.md were measured with these functions.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from adaptive_hinf.models import Ellipsoid, augment_with_integrator
from adaptive_hinf.synthesis import (
    DesignStatus,
    NominalHinfOptions,
    SampledDataOptions,
    VariableGainOptions,
    certify_sampled,
    check_vertices_contain,
    frozen_sampled_check,
    law_frozen_check,
    nominal_hinf_lmi,
    robust_state_feedback,
    variable_gain_synthesis,
)

from .conftest import (
    NAVION,
    NAVION_RANGES,
    helicopter_tail_servo,
    identified_helicopter_yaw,
    navion_pitch,
    quadrotor_yaw,
    servo,
)


# ---------------------------------------------------------------- uncertainty set
def test_from_box_passes_through_the_corners_and_states_its_volume():
    """Oracle: θᵀΣ⁻²θ = 1 at the corners; vol ratio π/2 (N=2), 4π/3·3^{3/2}/8 (N=3)."""
    e2 = Ellipsoid.from_box([1.0, 2.0])
    assert e2.normalized_radius([1.0, 2.0]) == pytest.approx(1.0, abs=1e-12)
    assert e2.box_volume_ratio([1.0, 2.0]) == pytest.approx(math.pi / 2, rel=1e-12)
    e3 = Ellipsoid.from_box([1.0, 1.0, 1.0])
    assert e3.box_volume_ratio([1, 1, 1]) == pytest.approx(
        4 * math.pi / 3 * 3 ** 1.5 / 8, rel=1e-12)


@pytest.mark.parametrize("sigma", [[0.5], [1.0, 2.0], [0.5, 0.3, 0.2]])
def test_polytope_contains_the_ellipsoid_and_is_tighter_than_the_box(sigma):
    """Facets at normalised distance >= 1 (ConvexHull); vertices closer than the box's."""
    ell = Ellipsoid(sigma)
    v = ell.circumscribing_vertices("polytope")
    assert check_vertices_contain(ell, v) >= 1.0 - 1e-9
    r_poly = max(ell.normalized_radius(x) for x in v)
    r_box = max(ell.normalized_radius(x) for x in ell.circumscribing_vertices("box"))
    assert r_box == pytest.approx(math.sqrt(len(sigma)))
    if len(sigma) == 2:
        assert r_poly == pytest.approx(1 / math.cos(math.pi / 8), rel=1e-9)
    assert r_poly <= r_box + 1e-12


def test_quadrotor_ranges_give_the_two_parameter_model():
    """Oracle: a = -d/I, b = 1e-3 k_m/I at the extreme corners of the physical box."""
    rm, _ = quadrotor_yaw(motor_lag=False)
    assert rm.system.n_params == 2 and rm.max_error < 1e-12 and rm.extremes_at_corners
    inertia = 7.03e-3 * np.array([0.8, 1.25 * 1.2])
    a_range = rm.entry_ranges["A[1,1]"]
    assert a_range == pytest.approx((-0.918 * 7.03e-3 / inertia[0], -0.918 * 7.03e-3
                                     / inertia[1]), rel=1e-12)
    assert rm.entry_ranges["B[1,0]"] == pytest.approx((1e-3 * 0.7 / inertia[1],
                                                       1e-3 * 1.3 / inertia[0]), rel=1e-12)
    np.testing.assert_allclose(rm.ellipsoid.sigma, math.sqrt(2) * np.eye(2))


# ---------------------------------------------------------------- quadrotor, two states
@pytest.fixture(scope="module")
def quad2():
    rm, w = quadrotor_yaw(motor_lag=False)
    aug = augment_with_integrator(rm.system)
    step1 = nominal_hinf_lmi(aug, w)
    box = variable_gain_synthesis(aug, rm.ellipsoid, w, step1.K)
    poly = variable_gain_synthesis(aug, rm.ellipsoid, w, step1.K,
                                   options=VariableGainOptions(vertices="polytope"))
    return aug, rm, w, step1, box, poly


def test_quadrotor_step1_default_is_moderate(quad2):
    _, _, _, step1, _, _ = quad2
    assert step1.success
    assert step1.gain_norm == pytest.approx(np.linalg.norm(step1.K, 2), rel=1e-12)
    assert step1.gain_norm < 1e4 and step1.bandwidth < 1e3
    assert step1.gamma <= 1.05 * step1.gamma_min * (1 + 1e-6)


def test_quadrotor_polytope_is_sound_and_no_worse(quad2):
    """Both certified in NumPy; the polytope lies inside the box, so its γ is no larger
    (solver tolerance 1e-4 relative)."""
    _, _, _, _, box, poly = quad2
    assert box.success and poly.success
    assert poly.certificate.n_pairs == 64 and box.certificate.n_pairs == 16
    assert poly.gamma <= box.gamma * (1 + 1e-4)


def test_quadrotor_box_corner_instability_is_not_the_deployed_controllers(quad2):
    """Issue 17: at 200 Hz the frozen loop with θ̂ at a box corner (outside Δ) is unstable;
    with θ̂ on ∂Δ and with law (17) in the loop every frozen loop is stable, and the
    certificate passes (checked in NumPy at all corner pairs)."""
    _, rm, _, _, box, _ = quad2
    h = 1 / 200
    corner = frozen_sampled_check(box, h)
    assert corner.unstable
    assert rm.ellipsoid.normalized_radius(corner.worst_theta_hat) == pytest.approx(
        math.sqrt(2))
    assert not frozen_sampled_check(box, h, pairs="reachable").unstable
    assert not law_frozen_check(box, h).unstable
    cert = certify_sampled(box, h)
    assert cert.success, cert.message
    assert np.all(cert.lmi_max_eig < 0)


def test_the_chain_says_when_theorem_1_on_k0_is_much_worse(quad2):
    """Issue 17, item 4: design_plant compares Theorem 1 on the nominal K0 with the
    co-designed K0 and the best fixed gain, both with ||K0||₂ bounded by the nominal's.
    Oracle: the three NumPy certificates; the warning names co-design and the bound, and
    co-design at that bound (a separate solve) reproduces the compared γ (rel 1e-4)."""
    from adaptive_hinf.workflows import PlantDesignSettings, design_plant

    _, rm, w, step1, box, _ = quad2
    res = design_plant(rm.system, rm.ellipsoid, w)
    assert res.success and res.comparison is not None
    given = res.comparison.designs["given K0"]
    assert given.gamma == pytest.approx(box.gamma, rel=1e-6)
    best = res.comparison.designs[res.comparison.best]
    assert res.comparison.best != "given K0" and best.certificate.success
    bound = np.linalg.norm(step1.K, 2)
    assert np.linalg.norm(best.K0, 2) <= bound * (1 + 1e-6)
    assert given.gamma > 2 * best.gamma  # 8.70 against 3.20 (measured)
    (warning,) = res.warnings
    assert "try co-design" in warning and f"--gain-bound {bound:.6g}" in warning
    co = design_plant(rm.system, rm.ellipsoid, w, settings=PlantDesignSettings(
        k0="codesign", step2=VariableGainOptions(gain_bound=float(f"{bound:.6g}"))))
    assert co.success
    assert co.design.gamma == pytest.approx(res.comparison.designs["co-designed K0"].gamma,
                                            rel=1e-4)
    quiet = design_plant(rm.system, rm.ellipsoid, w,
                         settings=PlantDesignSettings(compare=False))
    assert quiet.comparison is None and quiet.warnings == ()


# ---------------------------------------------------------------- quadrotor with motor lag
@pytest.fixture(scope="module")
def quad3():
    rm, w = quadrotor_yaw(motor_lag=True)
    aug = augment_with_integrator(rm.system)
    step1 = nominal_hinf_lmi(aug, w)
    step2 = variable_gain_synthesis(aug, rm.ellipsoid, w, step1.K)
    return aug, rm, w, step1, step2


def test_motor_lag_steps_1_and_2_certify(quad3):
    """Step 1 (the central gain where the max-trace stage is unbounded) and Step 2 (solved
    in balanced coordinates, certified in the user's) on the plant with a 5 ms actuator."""
    _, _, _, step1, step2 = quad3
    assert step1.success, step1.message
    assert step1.bandwidth == pytest.approx(200, rel=0.05)  # the motor pole
    assert step2.success, step2.message
    assert step2.certificate.success and step2.certificate.n_pairs == 16


@pytest.mark.slow  # two failed solves (NumericalError), then the retry: 121-157 s loaded
def test_motor_lag_sampled_at_500hz(quad3):
    """Issue 17: certified at 500 Hz, solved in the law's P coordinates with time in samples
    (the balanced ones span 2^16 and Clarabel stops on a NumericalError there). Oracle: the
    NumPy check in the user's coordinates at all 16 box pairs, both LMIs (``λ_max < 0`` of
    every block, equilibrated, with the margin 1e-13·‖DFD‖; γ checked at 1 + 1e-6)."""
    cert = certify_sampled(quad3[4], 1 / 500)
    assert cert.success, cert.message
    assert cert.status is DesignStatus.OPTIMAL and cert.lmi_max_eig.shape == (16, 2)
    assert np.all(cert.lmi_max_eig < 0) and cert.p_min_eig > 0 and cert.u_min_eig > 0
    assert math.isfinite(cert.gamma_certified) and cert.gamma_certified > 0
    assert "500 Hz" in cert.message


def test_motor_lag_at_500hz_names_no_unstable_reachable_pair(quad3):
    design = quad3[4]
    assert not frozen_sampled_check(design, 1 / 500, pairs="reachable").unstable
    assert not law_frozen_check(design, 1 / 500).unstable


# ---------------------------------------------------------------- helicopter + tail servo
@pytest.fixture(scope="module")
def heli_servo():
    plant, ell, w = helicopter_tail_servo()
    aug = augment_with_integrator(plant)
    step1 = nominal_hinf_lmi(aug, w, options=NominalHinfOptions(sample_time=1 / 50))
    return variable_gain_synthesis(aug, ell, w, step1.K)


def test_tail_servo_theorem_1_and_law_at_50hz(heli_servo):
    """Gallery 6(c): Theorem 1 certified at the 64 box pairs (NumPy), γ = 2.3172 (measured,
    rel 1e-3); law (17) in the loop on the frozen plants stable at 50 Hz (growth < 1) and
    diverging at 20 Hz (a counterexample there)."""
    d = heli_servo
    assert d.success and d.certificate.success and d.certificate.n_pairs == 64
    assert d.gamma == pytest.approx(2.3172, rel=1e-3)
    assert not law_frozen_check(d, 1 / 50).unstable
    assert law_frozen_check(d, 1 / 20).unstable


@pytest.mark.slow  # three sampled-data SDPs (the coordinates tried), law (17): 61 s loaded
def test_tail_servo_at_50hz_is_infeasible_not_a_crash(heli_servo):
    """At 50 Hz the sampled-data LMIs have no solution for these gains: the solver proves it
    (a status, INFEASIBLE, not a solver failure), and the message says law (17) in the loop
    is not shown unstable there (the input-delay certificate is sufficient only)."""
    cert = certify_sampled(heli_servo, 1 / 50)
    assert not cert.success and cert.status is DesignStatus.INFEASIBLE
    assert cert.info["solver_status"] in ("PrimalInfeasible", "AlmostPrimalInfeasible")
    assert "infeasible at h = 0.02 s" in cert.message and "not shown unstable" in cert.message
    assert cert.law_frozen is not None and not cert.law_frozen.unstable


@pytest.mark.slow  # one sampled-data SDP at 64 pairs and its recentring: 43 s loaded
def test_tail_servo_certified_at_80hz(heli_servo):
    """Inside the longest interval certified (h₁ = 14.6 ms from certify_max_sample_time,
    2 % bisection, measured): certified at 80 Hz, the NumPy check in the user's coordinates
    at all 64 box pairs (every block's λ_max < 0, equilibrated, margin 1e-13·‖DFD‖; γ
    checked at 1 + 1e-6; 7.20 measured)."""
    cert = certify_sampled(heli_servo, 1 / 80)
    assert cert.success, cert.message
    assert np.all(cert.lmi_max_eig < 0) and cert.lmi_max_eig.shape == (64, 2)
    assert math.isfinite(cert.gamma_certified)


@pytest.mark.slow  # Step 1 + Step 2 for h (descriptor LMIs) and two certificates: 25 s loaded
def test_tail_servo_designed_for_50hz_is_certified():
    """Gallery 6(c) at its real rate: gains designed for h = 20 ms
    (``design_for_sample_time``) are certified there. Oracles: the design's own
    certificate, and an independent ``certify_sampled`` of its gains at 50 Hz (the NumPy
    check at all 64 box pairs, every equilibrated block's λ_max < 0); Theorem 1's
    continuous certificate of the same gains; law (17) in the sampled loop stable at 50 Hz.
    γ_h = 2.73177 measured (rel 1e-3)."""
    from adaptive_hinf.synthesis import design_for_sample_time

    plant, ell, w = helicopter_tail_servo()
    sd = design_for_sample_time(augment_with_integrator(plant), ell, w, 1 / 50)
    assert sd.status is DesignStatus.OPTIMAL, sd.message
    assert sd.certificate is not None and sd.certificate.success
    assert sd.design.certificate.success
    again = certify_sampled(sd.design, 1 / 50)
    assert again.success, again.message
    assert np.all(again.lmi_max_eig < 0) and again.lmi_max_eig.shape[0] == 64
    assert again.gamma_certified == pytest.approx(2.73177, rel=1e-3)
    assert not law_frozen_check(sd.design, 1 / 50).unstable


# ---------------------------------------------------------------- servo
@pytest.fixture(scope="module")
def servo_designs():
    plant, ell, w = servo()
    aug = augment_with_integrator(plant)
    return aug, ell, w


def test_servo_default_step1_runs_at_1khz(servo_designs):
    """Default Step 1: ||K|| < 100 and ω_max h < 0.2 at 1 kHz; the minimum-γ gain
    (suboptimality=0) has ||K|| > 1e6 and warns for h = 1 ms."""
    aug, _, w = servo_designs
    d = nominal_hinf_lmi(aug, w)
    assert d.success and d.gain_norm < 100 and d.bandwidth * 1e-3 < 0.2
    assert "% above γ_min" in d.message and not d.warnings
    hi = nominal_hinf_lmi(aug, w, options=NominalHinfOptions(suboptimality=0,
                                                             sample_time=1e-3))
    assert hi.success and hi.gain_norm > 1e6
    assert hi.warnings and "too fast for h = 0.001" in hi.warnings[0]


def test_servo_certified_at_1khz(servo_designs):
    aug, ell, w = servo_designs
    d = variable_gain_synthesis(aug, ell, w, nominal_hinf_lmi(aug, w).K)
    assert d.success
    cert = certify_sampled(d, 1e-3)
    assert cert.success, cert.message
    assert cert.gamma_certified == pytest.approx(d.gamma, rel=1e-2)


@pytest.mark.parametrize("backend", ["clarabel", "cvxpy"])
@pytest.mark.parametrize("which", ["robust", "co-design"])
def test_servo_codesigned_gain_is_sane_by_default(servo_designs, which, backend):
    """Issue 17 item 3 on a plant that is not the paper's. Oracles: the NumPy certificate
    of the returned matrices; γ <= 1.05 γ_min (the minimum-γ design's solver γ, to 1e-6
    relative); ||K0||₂ and the nominal poles from numpy.linalg: the minimum-γ gains
    (suboptimality=0) are near-singular (measured 2.5e6 robust, 5.3e7 co-designed, poles
    above 8e5 rad/s, warned at 1 kHz), the default ones below 10 (measured 4.4 and 3.6,
    poles below 10 rad/s) with no warning."""
    from adaptive_hinf.synthesis import certify_variable_gains

    aug, ell, w = servo_designs

    def design(options=None):
        if which == "robust":
            return robust_state_feedback(aug, ell, w, backend=backend, options=options)
        return variable_gain_synthesis(aug, ell, w, None, backend=backend, options=options)

    d_min, d = design(VariableGainOptions(suboptimality=0)), design()
    assert d_min.success and d.success, (d_min.message, d.message)
    again = certify_variable_gains(aug, ell, w, d.K0, d.K, d.X)
    assert again.success and again.gamma_certified == pytest.approx(d.gamma, rel=1e-12)
    assert d.gamma <= 1.05 * d_min.gamma_solver * (1 + 1e-6)
    assert np.linalg.norm(d_min.K0, 2) > 1e6 and d_min.warnings

    def wmax(k0):
        return float(np.max(np.abs(np.linalg.eigvals(aug.A0 + aug.B0 @ k0))))

    assert wmax(d_min.K0) * 1e-3 > 1
    assert np.linalg.norm(d.K0, 2) < 10 and np.linalg.norm(d.K, axis=(1, 2)).max() < 10
    assert wmax(d.K0) < 10 and not d.warnings
    assert d.gain_norm == pytest.approx(np.linalg.norm(d.K0, 2), rel=1e-12)


def test_sampled_options_reject_unknown_vertex_sets():
    from adaptive_hinf import ParameterError

    with pytest.raises(ParameterError, match="vertices"):
        SampledDataOptions(vertices="sphere")  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="vertices"):
        VariableGainOptions(vertices="sphere")  # type: ignore[arg-type]


def test_compare_designs_says_when_the_given_k0_is_worse(quad2):
    """Issue 17 item 4: Theorem 1 on the Step-1 K0 (8.70) against the co-design and the
    best fixed gain, both bounded (||K0|| <= 1e4); every design certified in NumPy."""
    from adaptive_hinf.synthesis import compare_designs

    aug, rm, w, step1, box, _ = quad2
    c = compare_designs(aug, rm.ellipsoid, w, step1.K,
                        options=VariableGainOptions(gain_bound=1e4))
    assert all(d.success for d in c.designs.values())
    given = c.designs["given K0"].gamma
    assert given == pytest.approx(box.gamma, rel=1e-4)
    assert c.best != "given K0" and c.design.gamma < given
    assert np.linalg.norm(c.design.K0, 2) <= 1e4 * (1 + 1e-6)
    assert f"{given:.6g}" in c.message and f"{c.design.gamma:.6g}" in c.message


# ---------------------------------------------------------------- Navion pitch, N = 4
def test_navion_ranges_give_the_four_parameter_model():
    """Oracles: Nelson's Navion short-period mode (ω_n ≈ 3.6 rad/s, ζ ≈ 0.69, 2 %); the
    entry ranges at the corners of the physical box; Σ = 2 I (``from_box``, N = 4)."""
    rm, _ = navion_pitch()
    assert rm.system.n_params == 4 and rm.max_error < 1e-12 and rm.extremes_at_corners
    assert rm.entries == ("A[0,0]", "A[1,0]", "A[1,1]", "B[1,0]")
    lam = np.linalg.eigvals(rm.system.A0)  # the recentred model's nominal is the mid-box
    wn = abs(lam[0])
    assert wn == pytest.approx(3.6, rel=0.02)
    assert -lam[0].real / wn == pytest.approx(0.69, rel=0.02)
    lo, hi = NAVION_RANGES["z_alpha"]
    za = NAVION["z_alpha"] / NAVION["u0"]
    assert sorted(rm.entry_ranges["A[0,0]"]) == pytest.approx(sorted((lo * za, hi * za)),
                                                              rel=1e-12)
    np.testing.assert_allclose(rm.ellipsoid.sigma, 2.0 * np.eye(4))


@pytest.fixture(scope="module")
def navion():
    from adaptive_hinf.workflows import design_plant

    rm, w = navion_pitch()
    res = design_plant(rm.system, rm.ellipsoid, w)
    assert res.success, res.message
    return rm, res


def test_navion_theorem_1_holds_at_frozen_pairs_inside_delta(navion):
    """The certificate at the 256 box pairs (NumPy, in the design) and, independently,
    ``Ā_cl X + X Ā_clᵀ < 0`` and Hurwitz ``Ā_cl`` at 200 random frozen pairs of Δ × Δ
    (numpy.linalg; the LMI at the pairs implies both, by convexity)."""
    _, res = navion
    d = res.design
    assert d.certificate.success and d.certificate.n_pairs == 256
    aug, ell = d.aug, d.ellipsoid
    rng = np.random.default_rng(17)
    for _ in range(200):
        th, thh = (ell.sigma @ _unit_ball(rng, 4) for _ in range(2))
        a = aug.A0 + np.einsum("i,ijk->jk", th, aug.A)
        b = aug.B0 + np.einsum("i,ijk->jk", th, aug.B)
        acl = a + b @ (d.K0 + np.einsum("i,ijk->jk", thh, d.K))
        assert np.max(np.linalg.eigvals(acl).real) < 0
        assert np.max(np.linalg.eigvalsh(acl @ d.X + d.X @ acl.T)) < 0
    assert res.comparison is not None
    # measured: the best fixed gain (3.9200) is as good as Theorem 1 here (3.9205)
    assert all(c.certificate.success for c in res.comparison.designs.values())


def _unit_ball(rng, n):
    v = rng.standard_normal(n)
    return v / np.linalg.norm(v) * rng.uniform() ** (1 / n)


@pytest.mark.slow  # the sampled-data SDP at 256 vertex pairs: ~10 s alone, more loaded
def test_navion_certified_at_100hz(navion):
    """Oracles: the NumPy check of the sampled-data LMIs (every block's λ_max < 0); law (17)
    in the loop stable at 100 Hz and unstable at 80 ms (h₂ ≈ 65 ms, measured)."""
    _, res = navion
    d = res.design
    cert = certify_sampled(d, 1 / 100)
    assert cert.success, cert.message
    assert "256 box vertex pairs" in cert.message and np.all(cert.lmi_max_eig < 0)
    assert not law_frozen_check(d, 1 / 100).unstable
    assert law_frozen_check(d, 0.08).unstable


# ---------------------------------------------------------------- identified helicopter
@pytest.fixture(scope="module")
def helicopter_designs():
    """Step 1 + Theorem 1 on the yaw-rate model identified from the shipped ULog, with the
    ``design`` command's default input weight (ρ = 0.1) and with ρ = 1."""
    pytest.importorskip("pyulog", reason="reading ULog needs the optional pyulog "
                                         "(extra 'ulog')")
    from adaptive_hinf.workflows import tracking_weights

    plant, ell = identified_helicopter_yaw()
    aug = augment_with_integrator(plant)
    out = {}
    for rho in (0.1, 1.0):
        w = tracking_weights(aug, input=rho)
        s1 = nominal_hinf_lmi(aug, w)
        out[rho] = variable_gain_synthesis(aug, ell, w, s1.K)
        assert out[rho].success, out[rho].message
    return out


def test_identified_helicopter_certified_at_200hz_with_rho_1(helicopter_designs):
    """Oracles: the NumPy check of the sampled-data LMIs at the log's 5 ms; with the
    default ρ = 0.1 the same certificate fails (the sampled SDP infeasible) although law
    (17) in the loop is stable on the frozen plants: the docs say both."""
    fast, slow = helicopter_designs[0.1], helicopter_designs[1.0]
    cert = certify_sampled(slow, 0.005)
    assert cert.success, cert.message
    assert np.all(cert.lmi_max_eig < 0)
    failed = certify_sampled(fast, 0.005)
    assert not failed.success and "not shown unstable" in failed.message
    assert not law_frozen_check(fast, 0.005).unstable


@pytest.mark.slow  # law (17) in the loop on a grid of frozen plants at two intervals
def test_identified_helicopter_default_design_is_at_the_edge_of_200hz(helicopter_designs):
    """The default design's law-in-the-loop limit h₂ lies between 5 and 6 ms (5.63 ms
    measured): stable at the log's rate, unstable at 6 ms."""
    fast = helicopter_designs[0.1]
    assert not law_frozen_check(fast, 0.005).unstable
    assert law_frozen_check(fast, 0.006).unstable
