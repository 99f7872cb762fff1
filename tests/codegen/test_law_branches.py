"""The branches of law (17) and of the actuator model in C, against the Python step.

Oracle and tolerance as in test_agreement.py (``SampledController.step``; ``double``
within ``1e-12 + 1e-12·|value|``). Each test builds inputs that must take the branch it
names and checks, on the Python side, that the branch was indeed taken (so the agreement
is not vacuous).
"""

from __future__ import annotations

import numpy as np
import pytest

from adaptive_hinf.control import AntiWindup, SampledController
from adaptive_hinf.plants import ActuatorLimits, paper_yaw_ellipsoid

TOL = 1e-12


def _close(c, py, what):
    err = np.abs(c - py)
    assert np.all(err <= TOL + TOL * np.abs(py)), f"{what}: max |C - Python| = {err.max():.3g}"


def test_rescaled_branch_for_tiny_and_huge_states(laws, build_c, python_trace):
    # ‖x̄‖² outside (1e-100, 1e100) (and overflowing to inf beyond 1e154) must take the
    # rescaled branch of law (17); r = C1 x makes e = 0 exactly, so the integral stays 0
    # and every sample keeps its own scale.
    rng = np.random.default_rng(7)
    steps = 400
    scales = 10.0 ** rng.uniform(-170, 170, steps)
    xs = rng.standard_normal((steps, 2)) * scales[:, None]
    rs = xs[:, :1].copy()
    ctrl = SampledController(laws["paper_law"]("adaptive"), 0.01, C1=[[1.0, 0.0]])
    with np.errstate(over="ignore"):  # ‖x̄‖² overflows to inf on purpose
        py = python_trace(ctrl, xs, rs)
        xx = np.sum(xs ** 2, axis=1)
    c = build_c(ctrl).run(xs, rs)
    assert np.sum((xx < 1e-100) | (xx > 1e100)) > 100  # many samples on that branch
    assert np.all(py.integral == 0.0)
    _close(c.u, py.u, "u")
    _close(c.theta, py.theta, "theta_hat")


def test_hold_rule_keeps_the_estimate(laws, build_c, python_trace):
    # x̄ = 0 holds θ̂ (eq 17, g = 0); so does a state on which g vanishes identically:
    # x = (0, 0) with integral 0. A sample with a nonzero state in between moves θ̂, and
    # the next zero state must hold that *new* value, in C as in Python.
    xs = np.array([[0.0, 0.0], [0.3, -0.2], [0.0, 0.0], [0.0, 0.0], [-0.1, 0.4], [0.0, 0.0]])
    rs = xs[:, :1].copy()  # e = 0: the integral stays 0, x̄ = 0 at the zero samples
    ctrl = SampledController(laws["paper_law"]("adaptive"), 0.01, C1=[[1.0, 0.0]])
    py = python_trace(ctrl, xs, rs)
    c = build_c(ctrl).run(xs, rs)
    np.testing.assert_array_equal(py.theta[0], ctrl.law.theta_hat0)
    np.testing.assert_array_equal(py.theta[2], py.theta[1])
    np.testing.assert_array_equal(py.theta[5], py.theta[4])
    assert not np.array_equal(py.theta[4], py.theta[1])
    _close(c.theta, py.theta, "theta_hat")
    _close(c.u, py.u, "u")


@pytest.mark.parametrize("plant", ["paper", "mimo"])
def test_boundary_layer(laws, build_c, python_trace, plant):
    # β = 0.5: many samples fall inside the layer, where θ̂ lies strictly inside Δ.
    if plant == "paper":
        law, c1 = laws["paper_law"]("adaptive", boundary_layer=0.5), np.array([[1.0, 0.0]])
    else:
        law, c1 = laws["mimo_law"]("adaptive", boundary_layer=0.5)
    ctrl = SampledController(law, 0.01, C1=c1, integral_rule="trapezoid")
    rng = np.random.default_rng(11)
    xs = 0.3 * rng.standard_normal((3000, c1.shape[1]))
    rs = 0.3 * rng.standard_normal((3000, c1.shape[0]))
    py = python_trace(ctrl, xs, rs)
    c = build_c(ctrl).run(xs, rs)
    radius = np.array([law.ellipsoid.normalized_radius(t) for t in py.theta])
    assert np.mean(radius < 1 - 1e-6) > 0.1
    _close(c.theta, py.theta, "theta_hat")
    _close(c.u, py.u, "u")


@pytest.mark.parametrize("hold_tol", [0.0, 1e-3])
def test_hold_tolerance(laws, build_c, python_trace, hold_tol):
    # hold_tol = 0 holds only at Σg = 0 exactly; 1e-3 holds on a visible fraction of
    # random samples (checked), in C at the same samples.
    ctrl = SampledController(laws["paper_law"]("adaptive", hold_tol=hold_tol), 0.01,
                             C1=[[1.0, 0.0]])
    rng = np.random.default_rng(5)
    xs = 0.3 * rng.standard_normal((3000, 2))
    rs = 0.3 * rng.standard_normal((3000, 1))
    py = python_trace(ctrl, xs, rs)
    c = build_c(ctrl).run(xs, rs)
    held = np.all(py.theta[1:] == py.theta[:-1], axis=1)
    if hold_tol > 0:
        assert held.sum() >= 3
    np.testing.assert_array_equal(np.all(c.theta[1:] == c.theta[:-1], axis=1), held)
    _close(c.theta, py.theta, "theta_hat")


@pytest.mark.parametrize(("limits", "aw"), [
    (ActuatorLimits(rate=50.0), None),
    (ActuatorLimits(upper=1.0), AntiWindup("conditional")),
    (ActuatorLimits(upper=2.5, rate=80.0), AntiWindup("back_calculation", gain=40.0)),
    (ActuatorLimits(), AntiWindup("back_calculation")),
])
@pytest.mark.parametrize("rule", ["forward_euler", "trapezoid"])
def test_partial_actuator_models(laws, build_c, python_trace, limits, aw, rule):
    # One-sided position limits, a rate limit alone, and an unlimited model (identical
    # to no model); u_trim = 0.7 shifts the deviation limits.
    ctrl = SampledController(laws["paper_law"]("adaptive"), 0.01, C1=[[1.0, 0.0]],
                             integral_rule=rule, actuator=limits, anti_windup=aw,
                             u_trim=[0.7])
    rng = np.random.default_rng(3)
    xs = 0.3 * rng.standard_normal((3000, 2))
    rs = 0.3 * rng.standard_normal((3000, 1))
    py = python_trace(ctrl, xs, rs)
    c = build_c(ctrl).run(xs, rs)
    limited = np.mean(np.any(py.applied != py.u, axis=1))
    assert (limited == 0.0) if limits.is_unlimited else (limited > 0.01)
    _close(c.u, py.u, "u")
    _close(c.applied, py.applied, "applied")
    _close(c.integral, py.integral, "integral")


def test_full_sigma_of_the_paper_size(build_c, python_trace):
    # A rotated Σ for the paper's plant (non-diagonal branch with N = 3).
    from adaptive_hinf import AdaptiveLaw, augment_with_integrator
    from adaptive_hinf.models import Ellipsoid
    from adaptive_hinf.plants import PAPER_GAINS, paper_yaw_system

    aug = augment_with_integrator(paper_yaw_system())
    q = np.linalg.qr(np.random.default_rng(1).standard_normal((3, 3)))[0]
    sigma = q @ paper_yaw_ellipsoid().sigma @ q.T
    law = AdaptiveLaw(aug, Ellipsoid(sigma), [PAPER_GAINS["K0"]],
                      np.array(PAPER_GAINS["K"])[:, None, :], np.diag([3.0, 2.0, 1.0]))
    ctrl = SampledController(law, 0.005, C1=[[1.0, 0.0]])
    rng = np.random.default_rng(9)
    xs = rng.standard_normal((2000, 2))
    rs = rng.standard_normal((2000, 1))
    py = python_trace(ctrl, xs, rs)
    c = build_c(ctrl).run(xs, rs)
    _close(c.theta, py.theta, "theta_hat")
    _close(c.u, py.u, "u")
