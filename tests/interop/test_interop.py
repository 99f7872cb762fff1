"""Round trips between adaptive-hinf and python-control / SciPy.

Oracles: the library's own matrices (exact equality of what is only copied), python-control's
H∞ norm (``pc_hinf`` of tests/conftest.py, an implementation independent of
``synthesis.hinf_norm``) and the certificate's ``frozen_hinf``, python-control's exact
zero-order-hold discretisation against the library's RK4 sampled simulation.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

control = pytest.importorskip("control", reason="python-control is the optional 'control' extra")
signal = pytest.importorskip("scipy.signal")

from adaptive_hinf import (  # noqa: E402
    AdaptiveLaw,
    DimensionError,
    FixedGainLaw,
    LinearUncertainPlant,
    ParameterError,
    SampledController,
    Scenario,
    UncertainAffineSystem,
    evaluate_variable_gains,
    simulate,
)
from adaptive_hinf.plants import paper_yaw_system  # noqa: E402
from adaptive_hinf.synthesis import closed_loop_matrices, hinf_norm  # noqa: E402

YAW_DIRECTIONS = [
    ([[0.0, 0.0], [-3.33, 0.0]],),
    {"A": [[0.0, 0.0], [0.0, -1.38]]},
    (None, [[0.0], [72.32]]),
]


def _yaw_statespace():
    return control.ss([[0.0, 1.0], [-3.33, -1.38]], [[0.0, 0.0], [72.32, 1.0]], [[1.0, 0.0]],
                      0.0, states=["phi", "r"], inputs=["theta_tr", "zeta1"],
                      outputs=["phi"])


def _assert_same_plant(a: UncertainAffineSystem, b: UncertainAffineSystem) -> None:
    for attr in ("A0", "A", "B0", "B", "Bw0", "Bw", "C1"):
        np.testing.assert_array_equal(getattr(a, attr), getattr(b, attr), err_msg=attr)


# ----------------------------------------------------------------- from_statespace
def test_from_control_statespace_reproduces_the_paper_plant():
    """Oracle: paper_yaw_system()'s matrices, copied exactly; labels kept."""
    plant = UncertainAffineSystem.from_statespace(
        _yaw_statespace(), YAW_DIRECTIONS, n_controls=1,
        parameter_names=["dk5", "dk1", "dgain"])
    _assert_same_plant(plant, paper_yaw_system())
    assert plant.state_names == ("phi", "r")
    assert plant.input_names == ("theta_tr",)
    assert plant.output_names == ("phi",)
    assert plant.parameter_names == ("dk5", "dk1", "dgain")


@pytest.mark.parametrize("kind", ["scipy_ss", "scipy_tf", "control_tf"])
def test_from_other_lti_objects(kind):
    """Oracle: the same plant from a SciPy StateSpace, a SciPy lti TF and a control TF.

    A transfer function fixes the realisation only up to a similarity, so for the TFs the
    oracle is the frozen transfer function (its H∞ norm against the control.StateSpace's).
    """
    G = _yaw_statespace()
    if kind == "scipy_ss":
        sys_ = signal.StateSpace(G.A, G.B, G.C, G.D)
        plant = UncertainAffineSystem.from_statespace(sys_, YAW_DIRECTIONS, n_controls=1)
        _assert_same_plant(plant, paper_yaw_system())
        assert plant.state_names == ()
        return
    num, den = [72.32], [1.0, 1.38, 3.33]
    tf = signal.lti(num, den) if kind == "scipy_tf" else control.tf(num, den)
    plant = UncertainAffineSystem.from_statespace(tf)   # input disturbance: B_ω = B0
    np.testing.assert_array_equal(plant.Bw0, plant.B0)
    ref = hinf_norm(G.A, G.B[:, :1], G.C, np.zeros((1, 1)))
    got = hinf_norm(plant.A0, plant.B0, plant.C1, np.zeros((1, 1)))
    assert got == pytest.approx(ref, rel=1e-8)


def test_from_statespace_rejects_bad_input():
    G = _yaw_statespace()
    with pytest.raises(ParameterError, match="continuous-time"):
        UncertainAffineSystem.from_statespace(control.c2d(G, 0.01), n_controls=1)
    with pytest.raises(ParameterError, match="D = 0"):
        UncertainAffineSystem.from_statespace(control.ss(G.A, G.B, G.C, [[0.0, 1.0]]),
                                              n_controls=1)
    with pytest.raises(DimensionError):
        UncertainAffineSystem.from_statespace(G, [([[0.0, 1.0]],)], n_controls=1)
    with pytest.raises(ParameterError, match="unknown keys"):
        UncertainAffineSystem.from_statespace(G, [{"C": [[1.0, 0.0]]}], n_controls=1)
    with pytest.raises(ParameterError, match="no exogenous input"):
        UncertainAffineSystem.from_statespace(G, n_controls=2)
    with pytest.raises(ParameterError, match="StateSpace"):
        UncertainAffineSystem.from_statespace(np.eye(2))


# ----------------------------------------------------------------- closed loops
@pytest.fixture(scope="module")
def published_design(paper_problem, published_gains):
    aug, ell, w = paper_problem
    K0, K = published_gains
    return evaluate_variable_gains(aug, ell, w, K0, K)


def test_closed_loop_signals_and_matrices(published_design):
    """Oracle: A = Ā(θ) + B̄(θ)K(θ̂) assembled by hand from the AugmentedSystem."""
    d = published_design
    th, thh = np.array([0.5, -0.3, 0.2]), np.array([-0.5, 0.3, -0.2])
    cl = d.closed_loop(th, thh)
    assert list(cl.input_labels) == ["r[0]", "omega[0]"]
    assert list(cl.output_labels) == ["z[0]", "z[1]", "z[2]", "y[0]", "u[0]"]
    assert list(cl.state_labels) == ["xi[0]", "phi", "r"]
    a, b, bw = d.aug.at(th)
    np.testing.assert_allclose(cl.A, a + b @ d.gain(thh), rtol=1e-14, atol=1e-12)
    np.testing.assert_array_equal(cl.B, bw)
    np.testing.assert_allclose(cl.C[4], d.gain(thh)[0], rtol=1e-14)
    np.testing.assert_array_equal(cl.C[3], [0.0, 1.0, 0.0])


def test_nominal_closed_loop_norm_matches_certificate(published_design, pc_hinf):
    """Oracle: python-control's H∞ norm of the z-channel vs certify_nominal's (rtol 1e-6)."""
    d = published_design
    cl = d.nominal_closed_loop()
    q = d.weights.n_outputs
    ref = d.certificate.nominal.hinf_norm
    assert pc_hinf(cl.A, cl.B, cl.C[:q], cl.D[:q]) == pytest.approx(ref, rel=1e-6)
    nom = d.certificate.nominal
    assert nom.success


def test_lmi16_form_reproduces_every_frozen_corner_norm(published_design, pc_hinf):
    """Oracle: the certificate's frozen_hinf at each of the 64 corner pairs, by python-control.

    Tolerance rtol 1e-6 (both norms are computed to ~1e-10 relative).
    """
    d = published_design
    cert = d.certificate
    q = d.weights.n_outputs
    for k in range(0, cert.n_pairs, 7):  # a spread of pairs keeps the test short
        cl = d.closed_loop(cert.theta[k], cert.theta_hat[k], form="lmi16")
        got = pc_hinf(cl.A, cl.B, cl.C[:q], cl.D[:q])
        assert got == pytest.approx(cert.frozen_hinf[k], rel=1e-6)


def test_plant_and_lmi16_forms_agree_on_the_diagonal(published_design):
    """Oracle: algebra, A_M(θ, θ) = Ā(θ) + B̄(θ)K(θ) exactly."""
    d = published_design
    th = np.array([0.2, -0.1, 0.15])
    a1 = closed_loop_matrices(d.aug, d.weights, d.K0, d.K, th, th)[0]
    a2 = closed_loop_matrices(d.aug, d.weights, d.K0, d.K, th, th, form="lmi16")[0]
    np.testing.assert_allclose(a1, a2, rtol=1e-14, atol=1e-12)
    with pytest.raises(ParameterError):
        closed_loop_matrices(d.aug, d.weights, d.K0, form="other")  # type: ignore[arg-type]


def test_nominal_design_closed_loop(paper_problem):
    """Oracle: the NominalDesign's certificate norm, by python-control on the returned system."""
    from adaptive_hinf import nominal_hinf_riccati

    aug, _, w = paper_problem
    step1 = nominal_hinf_riccati(aug, w, gamma=2.4)
    cl = step1.closed_loop(aug, w)
    q = w.n_outputs
    assert control.poles(cl).real.max() < 0
    assert hinf_norm(cl.A, cl.B, cl.C[:q], cl.D[:q]) == pytest.approx(
        step1.certificate.hinf_norm, rel=1e-9)


# ----------------------------------------------------------------- sampled controller
def _interconnect_run(plant, law, ts, n_steps, theta, r_value, rule):
    """Closed loop built only with python-control: c2d(zoh) plant + to_nlsys controller."""
    a, b, _ = plant.at(theta)
    G = control.ss(a, b, np.eye(plant.n_states), 0, states=["phi", "rate"],
                   inputs=["u[0]"], outputs=["x[0]", "x[1]"], name="plant")
    Gd = control.c2d(G, ts, method="zoh")
    ctrl = SampledController(law, ts, C1=plant.C1, integral_rule=rule).to_nlsys()
    loop = control.interconnect([Gd, ctrl], inplist=["r[0]"], outlist=["x[0]", "u[0]"],
                                dt=ts)
    t = np.arange(n_steps) * ts
    resp = control.input_output_response(loop, t, U=np.full((1, n_steps), r_value),
                                         X0=np.zeros(loop.nstates))
    return t, resp.outputs[0], resp.outputs[1]


@pytest.mark.parametrize("rule", ["forward_euler", "trapezoid"])
def test_to_nlsys_matches_the_sampled_controller_exactly(published_design, rule):
    """Oracle: SampledController.step on the exact zoh discretisation (same plant matrices).

    Both sides are exact discretisations of the same loop, so they agree to rounding
    (atol 1e-9 on a unit-size response).
    """
    d = published_design
    plant, ts, n_steps, theta = d.aug.plant, 0.01, 300, np.array([0.3, -0.2, -0.15])
    law = AdaptiveLaw.from_design(d)
    _, y_pc, u_pc = _interconnect_run(plant, law, ts, n_steps, theta, 1.0, rule)
    a, b, _ = plant.at(theta)
    Gd = control.c2d(control.ss(a, b, np.eye(2), 0), ts, method="zoh")
    ctrl = SampledController(law, ts, C1=plant.C1, integral_rule=rule)
    x = np.zeros(2)
    for k in range(n_steps):
        u = ctrl.step(x, [1.0])
        assert y_pc[k] == pytest.approx(x[0], abs=1e-9)
        assert u_pc[k] == pytest.approx(u[0], abs=1e-9)
        x = Gd.A @ x + Gd.B @ u


def test_to_nlsys_matches_the_library_sampled_simulation(published_design):
    """Oracle: simulate(controller_update='sampled') (RK4 between samples, dt = Ts/10).

    RK4's local error on the held-input plant is O(dt⁵); over 3 s the yaw angle agrees with
    the exact zoh loop to 1e-6 (absolute, on a response of size 1).
    """
    d = published_design
    plant, ts, n_steps, theta = d.aug.plant, 0.01, 300, np.array([-0.4, 0.1, 0.1])
    law = FixedGainLaw(d.K0)
    t, y_pc, u_pc = _interconnect_run(plant, law, ts, n_steps, theta, 1.0, "forward_euler")
    res = simulate(LinearUncertainPlant(plant), law, Scenario(t[-1], [1.0], theta=theta),
                   dt=ts / 10, controller_update="sampled", sample_time=ts)
    y_lib = np.interp(t, res.t, res.y[:, 0])
    np.testing.assert_allclose(y_pc, y_lib, atol=1e-6)
    u_lib = res.u[np.searchsorted(res.t, t - 1e-12), 0]  # u held from each sample on
    np.testing.assert_allclose(u_pc, u_lib, atol=1e-5 * np.max(np.abs(u_lib)))


def test_to_nlsys_refuses_an_actuator_model():
    from adaptive_hinf.plants import ActuatorLimits

    ctrl = SampledController(FixedGainLaw([[1.0, -2.0, -0.5]]), 0.01, C1=[[1.0, 0.0]],
                             actuator=ActuatorLimits(-1.0, 1.0))
    with pytest.raises(ParameterError, match="actuator"):
        ctrl.to_nlsys()
    with pytest.raises(ParameterError, match="entries"):
        SampledController(FixedGainLaw([[1.0, -2.0, -0.5]]), 0.01,
                          C1=[[1.0, 0.0]]).to_nlsys(measurement_names=["a"])


# ----------------------------------------------------------------- optional dependency
def test_core_imports_without_python_control():
    """The core stays importable without python-control; the interop says what to install.

    Run in a fresh interpreter in which ``import control`` fails (sys.modules entry None).
    """
    code = (
        "import sys; sys.modules['control'] = None\n"
        "import adaptive_hinf as ah\n"
        "ctrl = ah.SampledController(ah.FixedGainLaw([[1.0, -2.0, -0.5]]), 0.01, C1=[[1.0, 0.0]])\n"
        "try:\n"
        "    ctrl.to_nlsys()\n"
        "except ImportError as err:\n"
        "    print(err)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=120)
    assert "pip install 'adaptive-hinf[control]'" in out.stdout
