"""The sampled (discrete-time) controller.

Oracles: the simulator's ``"sampled"`` mode (the same algebra written independently), and
an exact zero-order-hold discretisation of the plant (``scipy.linalg.expm``).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla

from adaptive_hinf import DimensionError, NonFiniteError, ParameterError, augment_with_integrator
from adaptive_hinf.control import AdaptiveLaw, FixedGainLaw, SampledController
from adaptive_hinf.plants import PAPER_GAINS, paper_yaw_ellipsoid, paper_yaw_system
from adaptive_hinf.simulation import LinearUncertainPlant, Scenario, simulate

PAPER_K0 = np.array([PAPER_GAINS["K0"]], dtype=float)
PAPER_K = np.array(PAPER_GAINS["K"], dtype=float)[:, None, :]


def nominal_lyapunov_p():
    """Any SPD P serves the law's algebra; this one solves the nominal Lyapunov equation."""
    aug = augment_with_integrator(paper_yaw_system())
    acl = aug.A0 + aug.B0 @ PAPER_K0
    return sla.solve_continuous_lyapunov(acl.T, -np.eye(3))


def make_law(kind: str):
    if kind == "fixed":
        return FixedGainLaw(PAPER_K0, n_params=3)
    aug = augment_with_integrator(paper_yaw_system())
    return AdaptiveLaw(aug, paper_yaw_ellipsoid(), PAPER_K0, PAPER_K, nominal_lyapunov_p())


def sampled_scenario():
    return Scenario(2.0, lambda t: [min(40.0 * t, 20.0)],
                    disturbance=lambda t: [5.0 if 0.8 <= t <= 1.2 else 0.0],
                    theta=[0.3, -0.15, 0.1], ellipsoid=paper_yaw_ellipsoid())


@pytest.mark.parametrize("kind", ["fixed", "adaptive"])
@pytest.mark.parametrize("rule", ["forward_euler", "trapezoid"])
def test_matches_simulator_in_sampled_mode(kind, rule):
    # Oracle: simulate(..., controller_update="sampled") computes u_k, the discrete integral
    # and θ̂ in its own loop; replaying its samples through the controller must give the
    # same inputs. Tolerance 1e-12 relative (identical arithmetic up to reordering).
    law = make_law(kind)
    plant = LinearUncertainPlant(paper_yaw_system())
    ts = 0.01
    res = simulate(plant, law, sampled_scenario(), dt=ts, method="rk4",
                   controller_update="sampled", integral_rule=rule)
    ctrl = SampledController(law, ts, C1=plant.C1, integral_rule=rule)
    u = np.array([ctrl.step(x, r) for x, r in zip(res.x, res.reference, strict=True)])
    scale = np.max(np.abs(res.u))
    np.testing.assert_allclose(u, res.u, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(ctrl.theta_hat, res.theta_hat[-1], rtol=0, atol=1e-12)
    np.testing.assert_allclose(ctrl.integral, res.xbar[-1, :1], rtol=0, atol=1e-12)


@pytest.mark.parametrize("rule", ["forward_euler", "trapezoid"])
def test_matches_simulator_with_a_slower_controller_period(rule):
    # Oracle: as above, with the controller at 100 Hz and the plant integrated at 1 kHz:
    # the simulator's samples every 10th step replayed through the controller give the
    # same inputs (tolerance 1e-12 relative), and u is held between samples (exactly).
    law = make_law("adaptive")
    plant = LinearUncertainPlant(paper_yaw_system())
    res = simulate(plant, law, sampled_scenario(), dt=1e-3, controller_update="sampled",
                   integral_rule=rule, sample_time=1e-2)
    ctrl = SampledController(law, 1e-2, C1=plant.C1, integral_rule=rule)
    u = np.array([ctrl.step(x, r) for x, r in zip(res.x[::10], res.reference[::10],
                                                   strict=True)])
    np.testing.assert_allclose(u, res.u[::10], rtol=0, atol=1e-12 * np.max(np.abs(res.u)))
    held = np.repeat(res.u[::10], 10, axis=0)[: res.u.shape[0]]
    np.testing.assert_array_equal(res.u, held)


@pytest.mark.parametrize(("kind", "dt", "tol"),
                         [("fixed", 1e-2, 1e-7), ("adaptive", 1e-2, 1e-7),
                          ("adaptive", 1e-3, 1e-10)])
def test_closed_loop_with_exact_zoh_plant_matches_simulator(kind, dt, tol):
    # Oracle: the plant with constant θ and a held input is LTI over a sample; its exact
    # discretisation expm([[A, B, Bw], [0, 0, 0]] Ts) driven by the controller gives the
    # sampled closed loop exactly. The simulator integrates the plant with RK4 steps of
    # dt (1 or 10 per sample): local error O((‖A‖dt)^5) with ‖A‖·0.01 ≈ 0.04; tolerance
    # 1e-7 relative for dt = Ts, 1e-10 for dt = Ts/10.
    law = make_law(kind)
    system = paper_yaw_system()
    theta = np.array([0.3, -0.15, 0.1])
    a, b, bw = system.at(theta)
    ts, steps = 0.01, 200
    n, m, l = 2, 1, 1
    big = np.zeros((n + m + l, n + m + l))
    big[:n, :n], big[:n, n:n + m], big[:n, n + m:] = a, b, bw
    phi = sla.expm(big * ts)
    ad, bd, bwd = phi[:n, :n], phi[:n, n:n + m], phi[:n, n + m:]
    ctrl = SampledController(law, ts, C1=system.C1)
    x, w, r = np.zeros(n), np.array([1.5]), np.array([20.0])
    xs = [x]
    for _ in range(steps):
        u = ctrl.step(x, r)
        x = ad @ x + bd @ u + bwd @ w
        xs.append(x)
    scen = Scenario(steps * ts, r, disturbance=w, theta=theta)
    res = simulate(LinearUncertainPlant(system), law, scen, dt=dt, controller_update="sampled",
                   sample_time=ts)
    scale = np.max(np.abs(res.x))
    every = round(ts / dt)
    np.testing.assert_allclose(np.array(xs), res.x[::every], rtol=0, atol=tol * scale)


def test_first_steps_by_hand():
    # Oracle: hand computation. Forward Euler uses ξ_k = Ts Σ_{j<k} e_j; trapezoid uses
    # ξ_k = ξ_{k-1} + Ts (e_{k-1} + e_k)/2 with ξ_0 = 0. K0 = [1, 0, 0] gives u = ξ.
    law = FixedGainLaw([[1.0, 0.0, 0.0]])
    fe = SampledController(law, 0.1, C1=[[1.0, 0.0]])
    tr = SampledController(law, 0.1, C1=[[1.0, 0.0]], integral_rule="trapezoid")
    errs = [1.0, 3.0, -2.0]
    u_fe = [float(fe.step([0.0, 0.0], [e])[0]) for e in errs]
    u_tr = [float(tr.step([0.0, 0.0], [e])[0]) for e in errs]
    np.testing.assert_allclose(u_fe, [0.0, 0.1, 0.4], rtol=1e-14)
    np.testing.assert_allclose(u_tr, [0.0, 0.2, 0.25], rtol=1e-14)
    assert fe.n_steps == 3
    np.testing.assert_allclose(fe.time, 0.3, rtol=1e-14)


def test_trim_offsets():
    # Oracle: the law sees x - x_trim and the output is u_trim + u_law.
    law = FixedGainLaw([[0.0, 2.0, 0.0]])
    ctrl = SampledController(law, 0.1, C1=[[1.0, 0.0]], x_trim=[1.0, 0.0], u_trim=[0.5])
    np.testing.assert_allclose(ctrl.step([3.0, 0.0], [3.0]), [0.5 + 2.0 * 2.0], rtol=1e-15)


def _state(ctrl):
    return (ctrl.integral.tolist(), ctrl.theta_hat.tolist(), ctrl.n_steps,
            None if ctrl._prev_error is None else ctrl._prev_error.tolist(),
            ctrl._integral.tolist())


@pytest.mark.parametrize("rule", ["forward_euler", "trapezoid"])
@pytest.mark.parametrize(
    ("x", "r", "error", "message"),
    [
        ([0.0, 0.0], [1.0, 2.0], DimensionError, r"reference must have shape \(1,\); got \(2,\)"),
        ([0.0, 0.0, 1.0], [1.0], DimensionError,
         r"measurement_x must have shape \(2,\); got \(3,\)"),
        ([np.nan, 0.0], [1.0], NonFiniteError, "measurement_x must be finite"),
        ([0.0, np.inf], [1.0], NonFiniteError, "measurement_x must be finite"),
        ([0.0, 0.0], [np.nan], NonFiniteError, "reference must be finite"),
    ],
)
def test_bad_input_leaves_state_unchanged(rule, x, r, error, message):
    ctrl = SampledController(make_law("adaptive"), 0.01, C1=[[1.0, 0.0]], integral_rule=rule)
    ctrl.step([0.1, -0.2], [1.0])
    ctrl.step([0.2, -0.1], [1.0])
    before = _state(ctrl)
    with pytest.raises(error, match=message):
        ctrl.step(x, r)
    assert _state(ctrl) == before


def test_reset_restores_the_initial_state():
    law = make_law("adaptive")
    ctrl = SampledController(law, 0.01, C1=[[1.0, 0.0]])
    first = ctrl.step([0.1, 0.0], [1.0])
    ctrl.step([0.3, 0.2], [1.0])
    ctrl.reset()
    assert ctrl.n_steps == 0
    np.testing.assert_array_equal(ctrl.theta_hat, law.initial_memory())
    np.testing.assert_array_equal(ctrl.step([0.1, 0.0], [1.0]), first)


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        ({"sample_time": 0.0}, ParameterError, "sample_time must be > 0"),
        ({"sample_time": -1e-3}, ParameterError, "sample_time must be > 0"),
        ({"sample_time": np.nan}, NonFiniteError, "sample_time must be finite"),
        ({"integral_rule": "backward_euler"}, ParameterError, "integral_rule must be one of"),
        ({"C1": [[1.0, 0.0, 0.0]]}, DimensionError, "the law expects n̄ = 3"),
        ({"x_trim": [1.0]}, DimensionError, "x_trim must have shape"),
        ({"u_trim": [1.0, 2.0]}, DimensionError, "u_trim must have shape"),
    ],
)
def test_bad_construction(kwargs, error, message):
    kw = {"sample_time": 0.01, "C1": [[1.0, 0.0]]}
    kw.update(kwargs)
    ts = kw.pop("sample_time")
    with pytest.raises(error, match=message):
        SampledController(make_law("fixed"), ts, **kw)


def test_law_must_be_a_state_feedback_law():
    with pytest.raises(ParameterError, match="StateFeedbackLaw"):
        SampledController(lambda x, m: (x, m), 0.01, C1=[[1.0, 0.0]])  # type: ignore[arg-type]
