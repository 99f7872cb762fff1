"""Closed-loop simulation.

Oracles: SciPy ``solve_ivp`` (DOP853, rtol 1e-10) on independently written closed-loop
right-hand sides; Theorem 1 (Lyapunov decrease with ω_a = 0, and the dissipation inequality
(20) bounding the finite-horizon L2 gain by γ) with a P certified in conftest.py; Remark 1.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from adaptive_hinf import DimensionError, NonFiniteError, ParameterError
from adaptive_hinf.control import AdaptiveLaw, FixedGainLaw
from adaptive_hinf.plants import paper_yaw_ellipsoid, paper_yaw_system
from adaptive_hinf.simulation import (
    LinearUncertainPlant,
    NonlinearPlant,
    Scenario,
    SimulationStatus,
    ellipsoid_trajectory,
    simulate,
)
from adaptive_hinf.workflows import paper_scenario

# They run the compiled simulation kernel: one xdist worker for all (tests/conftest.py).
pytestmark = pytest.mark.kernel

# eq (22) coefficients; the nonlinear test model below leaves out the k4 Ω term
# (the reading under which the linearisation has B0 = 72.32, see NOTES.md).
K1, K2, K3, K5 = -1.38, 63.09, 11.65, -3.33
U_TRIM = 0.396
PHI_TRIM = -(K2 * U_TRIM + K3 * U_TRIM**2) / K5


def yaw_rhs(x, u, w, theta):
    """φ' = r, r' = k1(1+θ2) r + (1+θ3)(k2 u + k3 u²) + k5(1+θ1) φ + ω."""
    return np.array([
        x[1],
        K1 * (1 + theta[1]) * x[1] + (1 + theta[2]) * (K2 * u[0] + K3 * u[0] ** 2)
        + K5 * (1 + theta[0]) * x[0] + w[0],
    ])


def nonlinear_yaw_plant():
    return NonlinearPlant(yaw_rhs, n_states=2, n_inputs=1, n_disturbances=1,
                          C1=[[1.0, 0.0]], n_params=3, x_trim=[PHI_TRIM, 0.0],
                          u_trim=[U_TRIM], name="yaw eq 22 (no k4 Ω)")


def smooth_scenario(offset=0.0, t_final=5.0):
    ell = paper_yaw_ellipsoid()
    return Scenario(t_final, lambda t: [offset + 20.0 * (1.0 - np.cos(t))],
                    disturbance=lambda t: [np.sin(2.0 * t)],
                    theta=ellipsoid_trajectory(ell), ellipsoid=ell)


def test_linear_plant_agrees_with_solve_ivp(paper_design):
    # Oracle: solve_ivp DOP853 (rtol 1e-10, atol 1e-12) on x̄' = Ā(θ)x̄ + B̄(θ)K0x̄ +
    # B̄_ω(θ)[r_d; ω] built from aug.at(θ(t)). RK4 at dt = 1e-3 measured 2e-11 relative;
    # tolerance 1e-9 relative to max|x̄|.
    d = paper_design
    scen = smooth_scenario()

    def f(t, xb):
        a, b, bw = d.aug.at(scen.theta(t))
        wa = np.concatenate([scen.reference(t), scen.disturbance(t)])
        return a @ xb + b @ (d.K0 @ xb) + bw @ wa

    res = simulate(LinearUncertainPlant(d.plant), FixedGainLaw(d.K0), scen, dt=1e-3)
    sol = solve_ivp(f, (0.0, scen.t_final), np.zeros(3), method="DOP853", rtol=1e-10,
                    atol=1e-12, t_eval=res.t)
    assert sol.success
    scale = np.max(np.abs(sol.y))
    np.testing.assert_allclose(res.xbar, sol.y.T, rtol=0, atol=1e-9 * scale)


# A tight solve_ivp run each; the fixed-gain case is the slow tier.
@pytest.mark.parametrize("kind", [pytest.param("fixed", marks=pytest.mark.slow),
                                  "adaptive"])
def test_nonlinear_plant_agrees_with_solve_ivp(paper_design, kind):
    # Oracle: solve_ivp DOP853 (rtol 1e-10) on the closed loop in absolute coordinates,
    # [ξ, φ, r]' = [r_d - φ, f(x, u_trim + K(θ̂)[ξ; x - x_trim], ω, θ)]. Measured 2.6e-10
    # (fixed) and 2.9e-10 (adaptive) relative to max|state|; tolerance 1e-8. (The adaptive
    # law is not smooth where g changes sign; on this trajectory that costs nothing
    # visible.)
    d = paper_design
    law = FixedGainLaw(d.K0, n_params=3) if kind == "fixed" else AdaptiveLaw.from_design(d)
    plant = nonlinear_yaw_plant()
    scen = smooth_scenario(offset=PHI_TRIM, t_final=3.0)
    x_trim = np.array([PHI_TRIM, 0.0])
    memory = [law.initial_memory()]

    def f(t, s):
        x = s[1:]
        u, memory[0] = law(np.concatenate([s[:1], x - x_trim]), memory[0])
        dx = yaw_rhs(x, U_TRIM + u, scen.disturbance(t), scen.theta(t))
        return np.concatenate([scen.reference(t) - x[:1], dx])

    res = simulate(plant, law, scen, dt=1e-3)
    sol = solve_ivp(f, (0.0, scen.t_final), np.concatenate([[0.0], x_trim]),
                    method="DOP853", rtol=1e-10, atol=1e-12, t_eval=res.t)
    assert sol.success
    got = np.column_stack([res.xbar[:, 0], res.x])
    scale = np.max(np.abs(sol.y))
    np.testing.assert_allclose(got, sol.y.T, rtol=0, atol=1e-8 * scale)
    np.testing.assert_allclose(res.y[:, 0], res.x[:, 0], rtol=1e-15)  # y = C1 x


@pytest.mark.parametrize("mode", ["continuous", "sampled"])
def test_nonlinear_path_with_a_linear_f_reproduces_the_linear_plant(paper_design, mode):
    # Oracle: the same model through two code paths (LinearUncertainPlant vs NonlinearPlant
    # with f = A(θ)x + B(θ)u + B_ω(θ)ω); tolerance 1e-12 relative (rounding only).
    d = paper_design
    system = d.plant

    def f(x, u, w, theta):
        a, b, bw = system.at(theta)
        return a @ x + b @ u + bw @ w

    nonlinear = NonlinearPlant(f, n_states=2, n_inputs=1, n_disturbances=1, C1=system.C1,
                               n_params=3)
    law = AdaptiveLaw.from_design(d)
    scen = smooth_scenario(t_final=2.0)
    a = simulate(LinearUncertainPlant(system), law, scen, controller_update=mode)
    b = simulate(nonlinear, law, scen, controller_update=mode)
    np.testing.assert_allclose(b.xbar, a.xbar, rtol=0, atol=1e-12 * np.max(np.abs(a.xbar)))
    np.testing.assert_allclose(b.theta_hat, a.theta_hat, rtol=0, atol=1e-9)


@pytest.mark.parametrize("time_varying", [False, True])
@pytest.mark.parametrize("mode", ["continuous", "sampled"])
def test_paper_run_estimate_stays_on_the_boundary(paper_design, time_varying, mode):
    # Oracle: Remark 1, θ̂ᵀΣ⁻²θ̂ = 1 at every sample; tolerance 1e-9. Also NaN-free arrays.
    d = paper_design
    res = simulate(LinearUncertainPlant(d.plant), AdaptiveLaw.from_design(d),
                   paper_scenario(time_varying=time_varying), controller_update=mode)
    assert res.success
    radius = np.linalg.norm(np.linalg.solve(d.ellipsoid.sigma, res.theta_hat.T), axis=0)
    np.testing.assert_allclose(radius, 1.0, rtol=0, atol=1e-9)
    for name in ("t", "x", "xbar", "u", "y", "reference", "disturbance", "theta",
                 "theta_hat", "exogenous", "z"):
        arr = getattr(res, name)
        assert arr.shape[0] == 10001 and np.all(np.isfinite(arr)), name
    assert res.z.shape == (10001, 3)


@pytest.mark.parametrize("time_varying", [False, True])
def test_paper_run_obeys_the_dissipation_inequality(paper_design, time_varying):
    # Oracle: Theorem 1, inequality (20) with x̄(0) = 0 and V(T) >= 0:
    # ∫₀ᵀ zᵀz <= γ² ∫₀ᵀ ω_aᵀω_a on every horizon, γ = 2.5356 certified at the 64 corner
    # pairs (conftest.py). Quadrature/integration error is < 1e-6 relative; margin 1e-3.
    d = paper_design
    res = simulate(LinearUncertainPlant(d.plant), AdaptiveLaw.from_design(d),
                   paper_scenario(time_varying=time_varying))
    assert res.metrics.l2_gain <= d.gamma * (1 + 1e-3)
    # the paper's claims for Figs 5-6: zero steady-state error (integral action) and a
    # stable response despite the 3-4 s pulse; tolerance 1e-3 of the 20-unit command
    assert res.metrics.steady_state_error <= 1e-3 * 20.0


@pytest.mark.parametrize("mode", ["continuous", "sampled"])
def test_lyapunov_function_decreases_without_exogenous_input(paper_design, mode):
    # Oracle: Theorem 1, V̇ <= -α‖x̄‖² for ω_a = 0 under law (17), for any θ(t) in Δ; here
    # θ(t) moves on the whole ellipsoid (radius 1) at 3-11 rad/s. V(t_k) must not increase
    # by more than rounding (1e-12 of V(0)).
    d = paper_design
    theta = ellipsoid_trajectory(d.ellipsoid, radius=1.0, frequencies=[3.0, 7.0, 11.0])
    scen = Scenario(5.0, [0.0], theta=theta, x0=[1.0, -2.0], ellipsoid=d.ellipsoid)
    res = simulate(LinearUncertainPlant(d.plant), AdaptiveLaw.from_design(d), scen,
                   controller_update=mode)
    v = np.einsum("ki,ij,kj->k", res.xbar, d.P, res.xbar)
    assert np.all(np.diff(v) <= 1e-12 * v[0])
    assert v[-1] < 1e-6 * v[0]


def test_fixed_gain_logs_zero_estimate(paper_design):
    res = simulate(LinearUncertainPlant(paper_design.plant),
                   FixedGainLaw(paper_design.K0, n_params=3), paper_scenario(t_final=1.0))
    np.testing.assert_array_equal(res.theta_hat, 0.0)
    np.testing.assert_array_equal(res.theta, 0.0)
    # Oracle: u = K0 x̄ at every sample (the law's definition); tolerance 1e-13 of
    # max |K0||x̄| (u is a difference of terms ~100 times larger than itself).
    scale = np.max(np.abs(res.xbar) @ np.abs(paper_design.K0.T))
    np.testing.assert_allclose(res.u, res.xbar @ paper_design.K0.T, rtol=0, atol=1e-13 * scale)


def test_nonlinear_plant_logs_absolute_coordinates(paper_design):
    # Oracle: the trim offsets, x̄ = [ξ; x - x_trim] and u = u_trim + K0 x̄.
    plant = nonlinear_yaw_plant()
    scen = Scenario(1.0, [PHI_TRIM + 1.0])
    res = simulate(plant, FixedGainLaw(paper_design.K0), scen)
    np.testing.assert_allclose(res.x[0], [PHI_TRIM, 0.0], rtol=1e-15)
    np.testing.assert_allclose(res.xbar[:, 1:], res.x - [PHI_TRIM, 0.0], rtol=0, atol=1e-12)
    scale = np.max(np.abs(res.xbar) @ np.abs(paper_design.K0.T))
    np.testing.assert_allclose(res.u, U_TRIM + res.xbar @ paper_design.K0.T, rtol=0,
                               atol=1e-13 * scale)
    np.testing.assert_allclose(res.exogenous[:, 0], 1.0, rtol=1e-12)


def test_divergence_is_a_status_not_an_exception():
    # An unstable loop (positive feedback) overflows: the run stops with DIVERGED and
    # NaN-free, truncated arrays.
    law = FixedGainLaw([[0.0, 0.0, 50.0]], n_params=3)
    res = simulate(LinearUncertainPlant(paper_yaw_system()), law, paper_scenario())
    assert res.status is SimulationStatus.DIVERGED and not res.success
    assert "diverged" in res.message
    assert res.t.shape[0] < 10001 and res.x.shape[0] == res.t.shape[0]
    assert np.all(np.isfinite(res.x)) and np.all(np.isfinite(res.u))


def test_progress_is_reported():
    # the old callable form (deprecated; the Progress protocol: test_engine_entry.py)
    calls = []
    with pytest.warns(DeprecationWarning, match="progress"):
        simulate(LinearUncertainPlant(paper_yaw_system()),
                 FixedGainLaw([[39.18, -22.72, -1.29]]), paper_scenario(t_final=1.0),
                 progress=lambda t, t_final: calls.append((t, t_final)), backend="numpy")
    times = [c[0] for c in calls]
    assert len(calls) >= 10 and times == sorted(times)
    assert calls[-1] == (1.0, 1.0)


def test_grid_is_uniform_and_ends_at_t_final():
    res = simulate(LinearUncertainPlant(paper_yaw_system()),
                   FixedGainLaw([[39.18, -22.72, -1.29]]), paper_scenario(t_final=0.1),
                   dt=0.03)
    # ceil(0.1 / 0.03) = 4 steps of 0.025 (|hλ| = 2.3 for the fastest mode, inside RK4's
    # stability interval, so the check lets it run)
    np.testing.assert_allclose(res.t, [0.0, 0.025, 0.05, 0.075, 0.1], rtol=1e-15)


def _good():
    return dict(plant=LinearUncertainPlant(paper_yaw_system()),
                law=FixedGainLaw([[39.18, -22.72, -1.29]], n_params=3),
                scenario=Scenario(1.0, [1.0]))


@pytest.mark.parametrize(
    ("override", "options", "error", "message"),
    [
        ({"scenario": Scenario(1.0, [1.0, 2.0])}, {}, DimensionError,
         r"reference must have size 1 \(plant outputs p\); got a signal of size 2"),
        ({"scenario": Scenario(1.0, [1.0], disturbance=[0.0, 0.0])}, {}, DimensionError,
         "disturbance must have size 1"),
        ({"scenario": Scenario(1.0, [1.0], theta=[0.0])}, {}, DimensionError,
         "theta must have size 3"),
        ({"scenario": Scenario(1.0, [1.0], x0=[0.0])}, {}, DimensionError,
         r"x0 must have shape \(2,\)"),
        ({"scenario": Scenario(1.0, lambda t: [np.nan if t > 0.5 else 0.0])}, {},
         NonFiniteError, "reference is not finite at t = 0.50"),
        ({"law": FixedGainLaw([[1.0, 2.0]])}, {}, DimensionError, "law acts on n̄ = 2"),
        ({"law": FixedGainLaw(np.ones((2, 3)))}, {}, DimensionError, "law gives 2 inputs"),
        ({}, {"dt": 0.0}, ParameterError, "dt must be > 0"),
        ({}, {"dt": -1e-3}, ParameterError, "dt must be > 0"),
        ({}, {"dt": np.inf}, NonFiniteError, "dt must be finite"),
        ({}, {"method": "RK45"}, ParameterError, "method must be one of"),
        ({}, {"method": "rk"}, ParameterError, "method must be one of"),
        ({}, {"controller_update": "discrete"}, ParameterError,
         "controller_update must be one of"),
        ({}, {"integral_rule": "simpson"}, ParameterError, "integral_rule must be one of"),
        ({}, {"controller_update": "sampled", "sample_time": 2.5e-3}, ParameterError,
         "sample_time must be an integer multiple of dt"),
        ({}, {"controller_update": "sampled", "sample_time": 0.0}, ParameterError,
         "sample_time must be > 0"),
        ({}, {"sample_time": 1e-2}, ParameterError,
         "sample_time is only meaningful with controller_update='sampled'"),
        ({"scenario": "paper"}, {}, ParameterError, "scenario must be a Scenario"),
        ({"law": np.eye(3)}, {}, ParameterError, "law must be a StateFeedbackLaw"),
        ({"plant": "yaw"}, {}, ParameterError, "plant must be a PlantModel"),
    ],
)
def test_bad_input_is_rejected(override, options, error, message):
    kw = _good()
    kw.update(override)
    with pytest.raises(error, match=message):
        simulate(kw["plant"], kw["law"], kw["scenario"], **options)


def test_theta_outside_the_ellipsoid_names_the_time():
    # θ(t) = (0.6 t/2, 0, 0) leaves Δ (σ1 = 0.5) when 0.3 t > 0.5, i.e. after t = 5/3 s;
    # the first grid or stage time beyond it is reported.
    ell = paper_yaw_ellipsoid()
    scen = Scenario(2.0, [1.0], theta=lambda t: [0.3 * t, 0.0, 0.0], ellipsoid=ell)
    kw = _good()
    with pytest.raises(ParameterError, match=r"leaves the ellipsoid at t = 1\.667"):
        simulate(kw["plant"], kw["law"], scen, dt=1e-3)
    # without the set, the same run is allowed (deliberately outside the design set)
    off = Scenario(2.0, [1.0], theta=lambda t: [0.3 * t, 0.0, 0.0])
    assert simulate(kw["plant"], kw["law"], off, dt=1e-2).success


def test_nonlinear_plant_validates_its_callable():
    with pytest.raises(DimensionError, match=r"f must return shape \(2,\)"):
        NonlinearPlant(lambda x, u, w, th: np.zeros(3), n_states=2, n_inputs=1,
                       n_disturbances=0, C1=[[1.0, 0.0]], n_params=0)
    with pytest.raises(NonFiniteError, match="non-finite derivative"):
        NonlinearPlant(lambda x, u, w, th: np.array([np.nan, 0.0]), n_states=2, n_inputs=1,
                       n_disturbances=0, C1=[[1.0, 0.0]], n_params=0)
    with pytest.raises(ParameterError, match="n_states must be an integer >= 1"):
        NonlinearPlant(yaw_rhs, n_states=0, n_inputs=1, n_disturbances=1, C1=[[1.0]],
                       n_params=3)
    with pytest.raises(DimensionError, match="C1 must have shape"):
        NonlinearPlant(yaw_rhs, n_states=2, n_inputs=1, n_disturbances=1, C1=[[1.0]],
                       n_params=3)


def _identified_yaw_runs(amplitudes):
    from adaptive_hinf.plants import PAPER_GAINS, paper_identified_yaw_model, paper_trim

    model = paper_identified_yaw_model()
    trim = paper_trim(model)
    plant = NonlinearPlant.from_model(model, trim=trim)
    law = FixedGainLaw([PAPER_GAINS["K0"]], n_params=3)
    linear = LinearUncertainPlant(paper_yaw_system())
    out = []
    for amp in amplitudes:
        nl = simulate(plant, law, Scenario(2.0, [trim.x[0] + amp]), dt=2e-3)
        li = simulate(linear, law, Scenario(2.0, [amp]), dt=2e-3)
        out.append(float(np.max(np.abs(nl.x - trim.x - li.x))))
    return out


def test_identified_yaw_model_stays_at_its_trim():
    # Oracle: the trim is an equilibrium (residual 1e-13) and e = 0 there, so the loop
    # must not move; tolerance 1e-9.
    (dev,) = _identified_yaw_runs([0.0])
    assert dev < 1e-9


def test_identified_yaw_model_matches_its_linearisation_to_second_order():
    # Oracle: Taylor's theorem. The paper's linear model is the Jacobian of eq (22) at the
    # trim, so the nonlinear and linear closed loops differ by O(a²) for a step of size a:
    # the measured order log(d(0.1)/d(0.01))/log(10) must be 2 ± 0.15.
    d_small, d_large = _identified_yaw_runs([0.01, 0.1])
    order = np.log10(d_large / d_small)
    assert abs(order - 2.0) <= 0.15, (d_small, d_large)


def test_from_model_needs_the_attributes():
    with pytest.raises(ParameterError, match="model lacks the attributes"):
        NonlinearPlant.from_model(object())


def test_overflowing_plant_is_reported_as_diverged():
    # A right-hand side that raises OverflowError (as Python floats do) must end the run with
    # status DIVERGED and NaN-free arrays, not an exception.
    from adaptive_hinf.control import FixedGainLaw
    from adaptive_hinf.simulation import NonlinearPlant, Scenario, SimulationStatus, simulate

    def f(x, u, w, theta):
        v = float(x[0])
        if abs(v) > 10.0:  # as IdentifiedYawModel's float arithmetic does, far earlier
            raise OverflowError(34, "Numerical result out of range")
        return [v + float(u[0]), 0.0]

    plant = NonlinearPlant(f, n_states=2, n_inputs=1, n_disturbances=1, C1=[[1.0, 0.0]],
                           n_params=0)
    res = simulate(plant, FixedGainLaw([[0.0, 0.0, 0.0]]), Scenario(5.0, [0.0], x0=[1.0, 0.0]),
                   dt=1e-2)
    assert res.status is SimulationStatus.DIVERGED
    assert res.t[-1] < 5.0 and np.all(np.isfinite(res.x))
