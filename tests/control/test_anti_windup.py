"""Anti-windup of the integral state: options, discrete and continuous laws.

Oracles: hand computation of the first samples; the closed-form solution of the
back-calculation ODE on a plant the input cannot move; the simulator's ``"sampled"``
mode (its own loop) for the sampled controller with an actuator model; the nonlinear yaw
model (22) at ±0.5° for the direction of the effect (measured values in the comments).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg as sla

from adaptive_hinf import DimensionError, NonFiniteError, ParameterError
from adaptive_hinf.control import (
    AdaptiveLaw,
    AntiWindup,
    FixedGainLaw,
    SampledController,
    StateFeedbackLaw,
)
from adaptive_hinf.control.anti_windup import IntegratorProtection, integral_gain_of
from adaptive_hinf.models import augment_with_integrator
from adaptive_hinf.plants import (
    PAPER_GAINS,
    ActuatorLimits,
    paper_identified_yaw_model,
    paper_trim,
    paper_yaw_ellipsoid,
    paper_yaw_system,
)
from adaptive_hinf.simulation import (
    LinearUncertainPlant,
    NonlinearPlant,
    Scenario,
    Signal,
    pulse_signal,
    simulate,
    step_signal,
)

K0 = np.array([PAPER_GAINS["K0"]], dtype=float)
K = np.array(PAPER_GAINS["K"], dtype=float)[:, None, :]


# ---------------------------------------------------------------- options
@pytest.mark.parametrize(("kwargs", "error", "message"), [
    ({"mode": "clamp"}, ParameterError, "mode must be one of"),
    ({"mode": None}, ParameterError, "mode must be one of"),
    ({"mode": "back_calculation", "gain": -1.0}, ParameterError, "must be > 0"),
    ({"mode": "back_calculation", "gain": 0.0}, ParameterError, "must be > 0"),
    ({"mode": "conditional", "gain": math.nan}, NonFiniteError, "must be finite"),
    ({"mode": "back_calculation", "gain": "fast"}, ParameterError, "real number"),
])
def test_bad_options_raise(kwargs, error, message):
    with pytest.raises(error, match=message):
        AntiWindup(**kwargs)


def test_option_is_a_frozen_value():
    aw = AntiWindup("back_calculation", gain=3)
    assert aw.gain == 3.0 and isinstance(aw.gain, float)
    assert aw == AntiWindup("back_calculation", 3.0)
    with pytest.raises(AttributeError):
        aw.gain = 4.0  # type: ignore[misc]


class _NoGainLaw(StateFeedbackLaw):
    n_states, n_inputs, n_params = 3, 1, 0  # type: ignore[assignment]

    def initial_memory(self):
        return np.zeros(0)

    def _evaluate(self, xbar, memory):
        return np.array([xbar[0]]), memory


def test_controller_rejects_bad_combinations():
    law = FixedGainLaw(K0)
    with pytest.raises(ParameterError, match="needs an actuator"):
        SampledController(law, 0.01, C1=[[1.0, 0.0]], anti_windup=AntiWindup("conditional"))
    with pytest.raises(ParameterError, match=">= 2"):
        SampledController(law, 0.01, C1=[[1.0, 0.0]], actuator=ActuatorLimits(-1.0, 1.0),
                          anti_windup=AntiWindup("back_calculation", gain=200.0))
    with pytest.raises(ParameterError, match="has no K0"):
        SampledController(_NoGainLaw(), 0.01, C1=[[1.0, 0.0]],
                          actuator=ActuatorLimits(-1.0, 1.0),
                          anti_windup=AntiWindup("conditional"))
    with pytest.raises(ParameterError, match="integral block"):
        integral_gain_of(FixedGainLaw([[0.0, 1.0, 1.0]]), 1)
    with pytest.raises(ParameterError, match="ActuatorLimits"):
        SampledController(law, 0.01, C1=[[1.0, 0.0]], actuator=(-1.0, 1.0))
    with pytest.raises(ParameterError, match="inside the actuator limits"):
        SampledController(law, 0.01, C1=[[1.0, 0.0]], u_trim=[5.0],
                          actuator=ActuatorLimits(-1.0, 1.0))


def test_pseudo_inverse_map():
    # Oracle: M = K_I⁺; for m = 1 < p = 2, K_I M = I (the excess decays at rate k_aw).
    k_i = np.array([[3.0, 4.0]])
    rule = IntegratorProtection(AntiWindup("back_calculation", gain=2.0), k_i)
    np.testing.assert_allclose(rule.M, k_i.T / 25.0, rtol=1e-15)
    np.testing.assert_allclose(k_i @ rule.M, [[1.0]], rtol=1e-15)
    e = np.array([1.0, -1.0])
    np.testing.assert_allclose(rule.rate(e, np.array([2.0]), np.array([1.0])),
                               e - 2.0 * k_i[0] / 25.0, rtol=1e-15)


def test_conditional_rule_freezes_only_the_driving_components():
    # Oracle: the rule K_I[j, i] e_i (u_cmd,j - u_applied,j) > 0 freezes component i.
    rule = IntegratorProtection(AntiWindup("conditional"), [[2.0, -1.0]])
    up = (np.array([3.0]), np.array([1.0]))  # saturated high
    np.testing.assert_array_equal(rule.rate(np.array([1.0, 1.0]), *up), [0.0, 1.0])
    np.testing.assert_array_equal(rule.rate(np.array([-1.0, -1.0]), *up), [-1.0, 0.0])
    free = (np.array([0.5]), np.array([0.5]))
    np.testing.assert_array_equal(rule.rate(np.array([1.0, 1.0]), *free), [1.0, 1.0])


# ---------------------------------------------------------------- discrete, by hand
@pytest.mark.parametrize(("mode", "expected"), [
    # ξ_{k+1} = ξ_k + T e + T k_aw M (v_k - u_cmd,k), T = 0.1, e = 10, K_I = 2, k_aw = 5,
    # upper = 1: u = 2ξ = 0, 2, 3.5, 4.25; ξ = 0, 1, 1.75, 2.125, 2.3125 -> 2.5.
    ("back_calculation", [0.0, 2.0, 3.5, 4.25, 4.625]),
    # conditional: ξ_1 = 1 (not saturated at k = 0), then frozen while e > 0.
    ("conditional", [0.0, 2.0, 2.0, 2.0, 2.0]),
])
def test_first_samples_by_hand(mode, expected):
    law = FixedGainLaw([[2.0, 0.0, 0.0]])
    ctrl = SampledController(law, 0.1, C1=[[1.0, 0.0]],
                             actuator=ActuatorLimits(lower=-1.0, upper=1.0),
                             anti_windup=AntiWindup(mode, gain=5.0))
    u = [float(ctrl.step([0.0, 0.0], [10.0])[0]) for _ in expected]
    np.testing.assert_allclose(u, expected, rtol=1e-14)
    assert ctrl.saturated
    np.testing.assert_array_equal(ctrl.applied_input, [1.0])


def test_conditional_integrates_again_when_the_error_reverses():
    # Oracle: hand computation; with e = -10 the integral leaves the limit at once.
    law = FixedGainLaw([[2.0, 0.0, 0.0]])
    ctrl = SampledController(law, 0.1, C1=[[1.0, 0.0]],
                             actuator=ActuatorLimits(lower=-1.0, upper=1.0),
                             anti_windup=AntiWindup("conditional"))
    for _ in range(3):
        ctrl.step([0.0, 0.0], [10.0])
    u = [float(ctrl.step([0.0, 0.0], [-10.0])[0]) for _ in range(3)]
    np.testing.assert_allclose(u, [2.0, 0.0, -2.0], rtol=1e-14)


def test_rate_limit_in_the_controller_by_hand():
    # Oracle: the discrete slew-rate limiter, ρ T = 0.5: the applied input climbs 0, 0.5,
    # 1.0, 1.5 toward a command that grows as 2ξ (no anti-windup).
    law = FixedGainLaw([[2.0, 0.0, 0.0]])
    ctrl = SampledController(law, 0.1, C1=[[1.0, 0.0]],
                             actuator=ActuatorLimits(lower=-3.0, upper=3.0, rate=5.0))
    applied = []
    for _ in range(4):
        ctrl.step([0.0, 0.0], [10.0])
        applied.append(float(ctrl.applied_input[0]))
    np.testing.assert_allclose(applied, [0.0, 0.5, 1.0, 1.5], rtol=1e-14)
    assert ctrl.actuator is not None and ctrl.anti_windup is None


def test_without_actuator_the_controller_is_unchanged():
    # Oracle: the controller without the options; exact equality of every output.
    law = FixedGainLaw(K0, n_params=3)
    a = SampledController(law, 0.01, C1=[[1.0, 0.0]])
    rng = np.random.default_rng(3)
    for _ in range(20):
        x, r = rng.normal(size=2), rng.normal(size=1)
        ua = a.step(x, r)
        np.testing.assert_array_equal(a.applied_input, ua)
    assert not a.saturated and a.actuator is None


# ---------------------------------------------------------------- continuous, closed form
def frozen_plant():
    """``ẋ = 0``: the input cannot move the output, so ``e`` is constant."""
    return NonlinearPlant(lambda x, u, w, th: np.zeros(1), n_states=1, n_inputs=1,
                          n_disturbances=0, n_params=0, C1=[[1.0]])


def test_back_calculation_closed_form():
    # Oracle: with e ≡ 10, u = K_I ξ (K_I = 4), U = 1, k = 5: ξ = e t until K_I ξ = U at
    # t1 = U/(K_I e) = 0.025 (a grid point), then ξ̇ = e + (k/K_I)(U - K_I ξ), i.e.
    # ξ = ξ* + (ξ(t1) - ξ*) exp(-k (t - t1)) with ξ* = (U + K_I e / k)/K_I. RK4 at
    # dt = 1e-3 on this linear ODE: error ~ (k dt)^5/120 per step; tolerance 1e-10.
    e, k_i, u_max, k_aw = 10.0, 4.0, 1.0, 5.0
    res = simulate(frozen_plant(), FixedGainLaw([[k_i, 0.0]]),
                   Scenario(1.0, [e], x0=[0.0]), dt=1e-3,
                   actuator=ActuatorLimits(lower=-u_max, upper=u_max),
                   anti_windup=AntiWindup("back_calculation", gain=k_aw))
    t = res.t
    t1 = u_max / (k_i * e)
    xi_star = (u_max + k_i * e / k_aw) / k_i
    exact = np.where(t <= t1, e * t, xi_star + (e * t1 - xi_star) * np.exp(-k_aw * (t - t1)))
    np.testing.assert_allclose(res.xbar[:, 0], exact, rtol=0, atol=1e-10)
    # The command relaxes toward the applied input: u_cmd - U -> K_I e / k = 8.
    assert res.u[-1, 0] - u_max == pytest.approx(k_i * e / k_aw
                                                 * (1 - math.exp(-k_aw * (1 - t1))),
                                                 rel=1e-9)


@pytest.mark.parametrize("method", ["euler", "rk4"])
def test_conditional_integration_stops_at_the_limit(method):
    # Oracle: with e ≡ 10 and u = K_I ξ, the integral stops once K_I ξ exceeds U; it
    # stays in [U/K_I, U/K_I + e·dt] (one step past the switching surface at most).
    e, k_i, u_max, dt = 10.0, 4.0, 1.0, 1e-3
    res = simulate(frozen_plant(), FixedGainLaw([[k_i, 0.0]]),
                   Scenario(0.5, [e], x0=[0.0]), dt=dt, method=method,
                   actuator=ActuatorLimits(lower=-u_max, upper=u_max),
                   anti_windup=AntiWindup("conditional"))
    xi = res.xbar[:, 0]
    assert u_max / k_i <= xi[-1] <= u_max / k_i + e * dt
    assert np.all(np.diff(xi[res.t > 0.03]) == 0.0)


# ---------------------------------------------------------------- sampled = simulator
def make_law(kind):
    if kind == "fixed":
        return FixedGainLaw(K0, n_params=3)
    aug = augment_with_integrator(paper_yaw_system())
    p = sla.solve_continuous_lyapunov((aug.A0 + aug.B0 @ K0).T, -np.eye(3))
    return AdaptiveLaw(aug, paper_yaw_ellipsoid(), K0, K, p)


def sampled_scenario():
    return Scenario(2.0, lambda t: [min(40.0 * t, 20.0)],
                    disturbance=lambda t: [5.0 if 0.8 <= t <= 1.2 else 0.0],
                    theta=[0.3, -0.15, 0.1], ellipsoid=paper_yaw_ellipsoid())


@pytest.mark.parametrize("kind", ["fixed", "adaptive"])
@pytest.mark.parametrize("rule", ["forward_euler", "trapezoid"])
@pytest.mark.parametrize("aw", [None, AntiWindup("back_calculation", gain=20.0),
                                AntiWindup("conditional")])
@pytest.mark.parametrize("rate", [math.inf, 20.0])
def test_controller_matches_simulator_in_sampled_mode(kind, rule, aw, rate):
    # Oracle: simulate(..., controller_update="sampled") with the same actuator and
    # anti-windup computes the command, the applied input and the discrete integral in
    # its own loop; replaying its samples through the controller gives the same values.
    # The limits (±0.5, the command peaks at 11.8) bind most of the run. Tolerance 1e-12
    # relative (identical arithmetic up to reordering).
    law = make_law(kind)
    plant = LinearUncertainPlant(paper_yaw_system())
    ts = 1e-2
    limits = ActuatorLimits(lower=-0.5, upper=0.5, rate=rate)
    res = simulate(plant, law, sampled_scenario(), dt=ts / 2, controller_update="sampled",
                   integral_rule=rule, sample_time=ts, actuator=limits, anti_windup=aw)
    assert res.success and res.saturated_fraction > 0.5
    ctrl = SampledController(law, ts, C1=plant.C1, integral_rule=rule, actuator=limits,
                             anti_windup=aw)
    u, applied, integral = [], [], []
    for x, r in zip(res.x[::2], res.reference[::2], strict=True):
        u.append(ctrl.step(x, r))
        applied.append(ctrl.applied_input)
        integral.append(ctrl.integral)
    scale = np.max(np.abs(res.u))
    np.testing.assert_allclose(u, res.u[::2], rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(applied, res.u_applied[::2], rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(integral, res.xbar[::2, :1], rtol=0,
                               atol=1e-12 * np.max(np.abs(res.xbar[:, 0])))


def test_bad_measurement_leaves_the_limited_controller_unchanged():
    ctrl = SampledController(make_law("adaptive"), 0.01, C1=[[1.0, 0.0]],
                             actuator=ActuatorLimits(-0.5, 0.5, rate=10.0),
                             anti_windup=AntiWindup("back_calculation"))
    ctrl.step([0.1, -0.2], [20.0])
    ctrl.step([0.2, -0.1], [20.0])
    before = (ctrl.integral.tolist(), ctrl.applied_input.tolist(), ctrl.n_steps,
              ctrl._integral.tolist())
    with pytest.raises(DimensionError):
        ctrl.step([0.0, 0.0, 0.0], [20.0])
    with pytest.raises(NonFiniteError):
        ctrl.step([np.nan, 0.0], [20.0])
    assert before == (ctrl.integral.tolist(), ctrl.applied_input.tolist(), ctrl.n_steps,
                      ctrl._integral.tolist())
    ctrl.reset()
    assert ctrl.n_steps == 0 and not ctrl.saturated


# ---------------------------------------------------------------- the windup case (22)
MODEL = paper_identified_yaw_model()
TRIM = paper_trim(MODEL)
PHI0, U0 = float(TRIM.x[0]), float(TRIM.u[0])


def windup_runs(command_off):
    plant = NonlinearPlant.from_model(MODEL, trim=TRIM)
    if command_off is None:
        ref = step_signal([PHI0 + 20.0])
    else:
        step = step_signal([20.0], t_off=command_off)
        ref = Signal(1, lambda t: PHI0 + step.batch(t))
    scen = Scenario(10.0, ref, disturbance=pulse_signal([5.0], 3.0, 4.0), x0=TRIM.x)
    limits = ActuatorLimits(lower=U0 - 0.5, upper=U0 + 0.5)
    return {name: simulate(plant, FixedGainLaw(K0, n_params=3), scen, dt=5e-3,
                           actuator=limits, anti_windup=aw)
            for name, aw in (("off", None), ("bc", AntiWindup("back_calculation")),
                             ("cond", AntiWindup("conditional")))}


@pytest.fixture(scope="module")
def held_runs():
    return windup_runs(None)


@pytest.fixture(scope="module")
def released_runs():
    return windup_runs(5.0)


def test_anti_windup_bounds_the_integral_at_half_a_degree(held_runs):
    # Oracle: eq (22) at ±0.5° cannot hold φ0 + 20 (it needs 0.81°): the unprotected
    # integral grows linearly (measured 86 at 10 s, still rising), the protected ones stay
    # near the value that saturates the command (measured 7.6 / 8.1) and are flat at the
    # end. The ISE does not improve (measured at dt = 5 ms: 817.6 / 817.6 / 887.9): no
    # controller can track an infeasible command, anti-windup only stops the integrator,
    # and conditional integration, a switched law, is a little worse (its command chatters
    # at the limit with an amplitude ~ K_I e dt).
    off, bc, cond = held_runs["off"], held_runs["bc"], held_runs["cond"]
    assert off.integral[-1, 0] > 80.0 and off.integral[-1, 0] > off.integral[-200, 0] + 5
    for run in (bc, cond):
        assert run.success
        assert np.max(np.abs(run.integral[:, 0])) < 12.0
        assert abs(run.integral[-1, 0] - run.integral[-200, 0]) < 0.1
    assert bc.metrics.ise == pytest.approx(off.metrics.ise, rel=1e-3)
    assert off.metrics.ise <= cond.metrics.ise < 1.15 * off.metrics.ise


def test_anti_windup_speeds_up_the_recovery_at_half_a_degree(released_runs):
    # Oracle: measured direction. The command returns to φ0 at t = 5 s; the wound-up
    # integral (measured 44.7 at 5 s) holds the pitch at its upper limit for seconds
    # before the loop can turn round, the protected ones do not. Measured (dt = 5 ms):
    # ISE 969.5 (off) against 542.9 (back-calculation) and 611.1 (conditional).
    off, bc, cond = (released_runs[k] for k in ("off", "bc", "cond"))
    i5 = int(np.searchsorted(off.t, 5.0))
    assert off.integral[i5, 0] > 40.0
    for run in (bc, cond):
        assert run.integral[i5, 0] < 10.0
        assert run.metrics.ise < 0.7 * off.metrics.ise
        # time after 5 s during which the pitch is still at the upper limit
        at_top = run.u_applied[i5:, 0] >= U0 + 0.5 - 1e-9
        at_top_off = off.u_applied[i5:, 0] >= U0 + 0.5 - 1e-9
        assert np.sum(at_top) < 0.5 * np.sum(at_top_off)
