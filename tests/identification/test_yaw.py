"""The yaw regression of eq (22), its identifiability, the experiment and the Σ pipeline."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from adaptive_hinf import ParameterError
from adaptive_hinf.identification import ExactPolytopeIdentifier, IdentificationStatus
from adaptive_hinf.plants import (
    PAPER_YAW_K,
    PAPER_YAW_OMEGA,
    PAPER_YAW_TRIM,
    YawData,
    identify_yaw_uncertainty,
    multisine,
    paper_yaw_system,
    prbs,
    simulate_yaw,
    yaw_equation_error_bound,
    yaw_equilibrium_angle,
    yaw_identification_experiment,
    yaw_regression,
    yaw_uncertain_system,
)

K = np.asarray(PAPER_YAW_K)
LUMPED_TRUE = np.array([K[0], K[1] + K[3] * PAPER_YAW_OMEGA, K[2], K[4]])


def test_simulation_matches_solve_ivp():
    # Oracle: an independent integrator (DOP853, rtol 1e-11) of eq (22) with the ZOH input
    # written as a piecewise-constant function; tolerance 1e-7 absolute.
    t = np.linspace(0.0, 3.0, 61)
    th = 0.4 + prbs(t, amplitude=0.1, switch_time=0.2)
    om = 1200.0 + 50.0 * np.sin(t)
    phi, r = simulate_yaw(t, th, omega=om, x0=(0.5, -0.2))

    def f(tau, x):
        i = min(int(np.searchsorted(t, tau, side="right")) - 1, t.size - 2)
        u, w = th[i], om[i]
        return [x[1], K[0] * x[1] + K[1] * u + K[2] * u * u + K[3] * w * u + K[4] * x[0]]

    x = [0.5, -0.2]
    out = [x]
    for i in range(t.size - 1):
        sol = solve_ivp(f, (t[i], t[i + 1]), x, method="DOP853", rtol=1e-11, atol=1e-12,
                        first_step=1e-4)
        x = sol.y[:, -1]
        out.append(x)
    ref = np.asarray(out)
    np.testing.assert_allclose(phi, ref[:, 0], atol=1e-7)
    np.testing.assert_allclose(r, ref[:, 1], atol=1e-7)


def test_equilibrium_is_at_rest():
    th0 = PAPER_YAW_TRIM
    phi0 = yaw_equilibrium_angle(th0)
    t = np.linspace(0, 5, 51)
    phi, r = simulate_yaw(t, np.full(51, th0), x0=(phi0, 0.0))
    np.testing.assert_allclose(phi, phi0, atol=1e-10)
    np.testing.assert_allclose(r, 0.0, atol=1e-10)


def test_regression_is_exact_up_to_the_trapezoid_error():
    # Oracle: noise-free data satisfy y = Φ k up to |k5| h³ max|r'| / 12 (the bound of
    # yaw_equation_error_bound with zero noise, r' estimated from the data), which is
    # below 1e-4 of the output scale here.
    ex = yaw_identification_experiment(noise_phi=0.0, noise_r=0.0, duration=10.0,
                                       omega=1200.0 + 100.0 * np.sin(np.linspace(0, 7, 1001)))
    reg = yaw_regression(ex.data)
    assert reg.parameterisation == "full" and reg.identifiable
    resid = reg.y - reg.Phi @ K
    bound = yaw_equation_error_bound(ex.data, noise_phi=0.0, noise_r=0.0, k1_max=2.0,
                                     k5_max=4.0)
    assert np.all(np.abs(resid) <= bound)
    scale = np.max(np.abs(reg.y))
    assert np.max(bound) < 1e-4 * scale


def test_constant_omega_collinearity_is_detected():
    ex = yaw_identification_experiment(duration=5.0)
    reg = yaw_regression(ex.data, parameterisation="full")
    assert not reg.identifiable
    assert reg.unidentifiable.shape == (5, 1)
    d = reg.unidentifiable[:, 0]
    # Oracle: Φ d = 0 iff d ∝ (0, Ω, 0, −1, 0) at constant Ω (k2 θ + k4 Ω θ unchanged).
    ref = np.array([0, PAPER_YAW_OMEGA, 0, -1, 0]) / np.hypot(PAPER_YAW_OMEGA, 1)
    assert abs(abs(d @ ref) - 1) < 1e-9
    assert "collinear" in reg.message and "k2" in reg.message and "k4" in reg.message
    with pytest.raises(ParameterError, match="collinear"):
        identify_yaw_uncertainty(ex.data, noise_phi=ex.noise_phi, noise_r=ex.noise_r,
                                 parameterisation="full")
    assert yaw_regression(ex.data).parameterisation == "lumped"
    assert yaw_regression(ex.data).identifiable


def test_single_pitch_value_is_not_identifiable():
    t = np.linspace(0, 5, 501)
    th = np.full(501, 0.4)
    phi, r = simulate_yaw(t, th, x0=(1.0, 0.0))  # free response, constant input
    reg = yaw_regression(YawData(t, phi, r, th))
    assert not reg.identifiable
    assert "theta_tr takes a single value" in reg.message


def test_varying_omega_identifies_k2_and_k4_separately():
    n = 6001
    om = 1200.0 + 200.0 * np.sin(np.linspace(0.0, 19.0, n))
    ex = yaw_identification_experiment(omega=om)
    reg = yaw_regression(ex.data)
    assert reg.parameterisation == "full" and reg.identifiable
    out = identify_yaw_uncertainty(ex.data, noise_phi=ex.noise_phi, noise_r=ex.noise_r)
    assert out.result.success and out.result.contains(K)


@pytest.mark.parametrize("method", ["volume", "trace", "dasgupta-huang"])
@pytest.mark.parametrize("signal", ["prbs", "multisine"])
def test_identified_set_contains_the_truth_and_maps_to_sigma(method, signal):
    ex = yaw_identification_experiment(signal=signal, duration=30.0)
    out = identify_yaw_uncertainty(ex.data, noise_phi=ex.noise_phi, noise_r=ex.noise_r,
                                   method=method)
    res = out.result
    assert res.status is IdentificationStatus.SUCCESS
    assert res.contains(LUMPED_TRUE)
    # The relative deviation of the truth from the nominal lies in Δ (eqs 8-9).
    L = out.regression.paper_transform(PAPER_YAW_TRIM)
    delta = (L @ LUMPED_TRUE - out.nominal) / out.nominal
    assert out.ellipsoid.contains(delta, rtol=1e-9)
    # Oracle: the definition Σ² = D⁻¹ L S Lᵀ D⁻¹ (rtol 1e-10).
    S = L @ res.shape @ L.T / np.outer(out.nominal, out.nominal)
    np.testing.assert_allclose(out.sigma @ out.sigma, S, rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(out.sigma_diagonal, np.sqrt(np.diag(S)), rtol=1e-12)
    # Oracle: Loewner order, eigenvalues of diag(Σ_d²) − Σ² >= 0 (atol 1e-12).
    gap = np.diag(out.sigma_axis_aligned**2) - S
    assert np.linalg.eigvalsh(gap)[0] >= -1e-12
    d = out.as_dict()
    assert d["status"] == "success" and len(d["sigma_relative"]) == 3
    # The system built from the identification has the paper's structure at its nominal.
    sys_ = out.system()
    assert sys_.A0[1, 0] == pytest.approx(out.nominal[0])
    assert sys_.B0[1, 0] == pytest.approx(out.nominal[2])


def test_obe_contains_exact_polytope_on_the_yaw_experiment():
    # Oracle: the exact LP bounds over the same regression, noise bound and prior box.
    ex = yaw_identification_experiment(duration=10.0)
    out = identify_yaw_uncertainty(ex.data, noise_phi=ex.noise_phi, noise_r=ex.noise_r)
    c = np.array([K[0], K[1] + K[3] * PAPER_YAW_OMEGA, K[2], K[4]])
    h = np.abs([K[0], abs(K[1]) + abs(K[3] * PAPER_YAW_OMEGA), K[2], K[4]])
    lp = ExactPolytopeIdentifier(c - h, c + h).fit(out.regression.Phi, out.regression.y,
                                                   out.gamma)
    assert lp.success
    iv = out.result.intervals
    assert np.all(iv[:, 0] <= lp.lower + 1e-6) and np.all(iv[:, 1] >= lp.upper - 1e-6)


def test_default_trim_gives_the_printed_gain():
    # Oracle: Section IV, B0 = 72.32 = 2 k3 θ_tr0 + k2 + k4 Ω (rtol 1e-12).
    reg = yaw_regression(yaw_identification_experiment(duration=2.0).data)
    lumped = np.array([K[0], K[1] + K[3] * PAPER_YAW_OMEGA, K[2], K[4]])
    assert reg.gain_direction(PAPER_YAW_TRIM) @ lumped == pytest.approx(72.32, rel=1e-12)
    assert PAPER_YAW_TRIM == pytest.approx(7.6064, abs=1e-4)


def test_paper_nominal_gives_the_paper_system():
    # Oracle: Section IV matrices via adaptive_hinf.plants.paper_yaw_system.
    a, b = yaw_uncertain_system(-3.33, -1.38, 72.32), paper_yaw_system()
    for name in ("A0", "A", "B0", "B", "Bw0", "C1"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


def test_excitation_signals():
    t = np.linspace(0, 20, 2001)
    u = multisine(t, amplitude=0.1, frequencies=[0.1, 0.5, 1.3])
    assert np.max(np.abs(u)) == pytest.approx(0.1, rel=1e-12)
    # Oracle: an m-sequence of order n has period 2**n − 1 with 2**(n−1) ones per period.
    order = 5
    bits = prbs(np.arange(62.0), amplitude=1.0, switch_time=1.0, order=order)
    np.testing.assert_array_equal(bits[:31], bits[31:])
    assert np.count_nonzero(bits[:31] > 0) == 2 ** (order - 1)
    with pytest.raises(ParameterError, match="order"):
        prbs(t, amplitude=1.0, switch_time=0.1, order=8)
    with pytest.raises(ParameterError, match="frequencies"):
        multisine(t, amplitude=1.0, frequencies=[])
