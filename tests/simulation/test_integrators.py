"""Convergence order of the fixed-step integrators.

Oracle: a linear closed loop (fixed gain, constant reference, disturbance and θ) is LTI with
a constant input, so ``x̄(t) = expm(t [[A_cl, b], [0, 0]]) [x̄0; 1]`` exactly.
"""

from __future__ import annotations

from typing import get_args

import numpy as np
import pytest
import scipy.linalg as sla

from adaptive_hinf import ParameterError, UncertainAffineSystem, augment_with_integrator
from adaptive_hinf.control import FixedGainLaw
from adaptive_hinf.simulation import (
    RK4,
    Euler,
    Heun,
    LinearUncertainPlant,
    NonlinearPlant,
    Scenario,
    integrators,
    simulate,
)
from adaptive_hinf.simulation._kernels import have_numba
from adaptive_hinf.simulation.integrators import (
    METHODS,
    ButcherTableau,
    FixedStepIntegrator,
    register_integrator,
    registered_methods,
)

# They run the compiled simulation kernel: one xdist worker for all (tests/conftest.py).
pytestmark = pytest.mark.kernel

SYSTEM = UncertainAffineSystem(
    A0=[[0.0, 1.0], [-2.0, -0.5]], A=[[[0.0, 0.0], [-1.0, 0.0]]],
    B0=[[0.0], [1.0]], B=[[[0.0], [0.5]]], Bw0=[[0.0], [1.0]], C1=[[1.0, 0.0]])
K0 = np.array([[2.0, -3.0, -2.0]])
THETA = np.array([0.3])
REF, DIST, X0 = np.array([1.5]), np.array([-0.7]), np.array([0.4, -0.2])
T_FINAL = 2.0


def exact_final_state() -> np.ndarray:
    aug = augment_with_integrator(SYSTEM)
    a, b, bw = aug.at(THETA)
    acl = a + b @ K0
    assert np.all(np.linalg.eigvals(acl).real < 0)  # the loop is stable
    big = np.zeros((4, 4))
    big[:3, :3] = acl
    big[:3, 3] = bw @ np.concatenate([REF, DIST])
    return (sla.expm(big * T_FINAL) @ np.concatenate([[0.0], X0, [1.0]]))[:3]


@pytest.mark.parametrize(("method", "order"), [("euler", 1), ("heun", 2), ("rk4", 4)])
def test_convergence_order(method, order):
    # Measured order: slope of log(error at t = 2) against log(dt) over dt = 0.1 .. 0.0125;
    # it must be within ±0.3 of the classical order.
    exact = exact_final_state()
    plant = LinearUncertainPlant(SYSTEM)
    scenario = Scenario(T_FINAL, REF, disturbance=DIST, theta=THETA, x0=X0)
    dts = np.array([0.1, 0.05, 0.025, 0.0125])
    errors = [np.linalg.norm(simulate(plant, FixedGainLaw(K0), scenario, dt=dt,
                                      method=method).xbar[-1] - exact) for dt in dts]
    slope = np.polyfit(np.log(dts), np.log(errors), 1)[0]
    assert abs(slope - order) <= 0.3, (slope, errors)


def test_integrator_classes_declare_their_order_and_nodes():
    assert (Euler.order, Heun.order, RK4.order) == (1, 2, 4)
    assert RK4.nodes == (0.0, 0.5, 0.5, 1.0)
    assert Heun.nodes == (0.0, 1.0)
    assert Euler.nodes == (0.0,)


# --- the seam: a new integrator is a tableau registered in one place -----------------------

class Midpoint(FixedStepIntegrator):
    """A toy for the seam: the explicit midpoint rule, ``y⁺ = y + h f(t + h/2, y + h/2 k1)``."""

    name = "midpoint"
    order = 2
    tableau = ButcherTableau(c=(0.0, 0.5), a=((), (0.5,)), weights=(0.0, 1.0),
                             denominator=1.0)


@pytest.fixture
def registry(monkeypatch):
    """A private copy of the registry, so that the toy does not outlive its test."""
    monkeypatch.setattr(integrators, "_REGISTRY", dict(integrators._REGISTRY))


def _final_errors(method, backend="numpy"):
    plant = LinearUncertainPlant(SYSTEM)
    scenario = Scenario(T_FINAL, REF, disturbance=DIST, theta=THETA, x0=X0)
    dts = np.array([0.1, 0.05, 0.025, 0.0125])
    finals = [simulate(plant, FixedGainLaw(K0), scenario, dt=dt, method=method,
                       backend=backend).xbar[-1] for dt in dts]
    return dts, np.array([np.linalg.norm(f - exact_final_state()) for f in finals]), finals


def test_a_registered_integrator_runs_at_its_order(registry):
    # Oracle: the exact solution (expm) above; the measured order of the midpoint rule
    # must be within ±0.3 of 2.
    assert register_integrator(Midpoint) is Midpoint
    assert "midpoint" in registered_methods() and "midpoint" not in METHODS
    dts, errors, _ = _final_errors("midpoint")
    slope = np.polyfit(np.log(dts), np.log(errors), 1)[0]
    assert abs(slope - 2) <= 0.3, (slope, errors)



def _logistic_errors(method):
    """Errors at t = 2 on ``ẋ = -x²`` (x0 = 1, no input): exact ``x(t) = 1/(1 + t)``. On a
    linear loop every two-stage order-2 method gives the same step; here they differ."""
    plant = NonlinearPlant(lambda x, u, w, th: -x * x + 0.0 * u, n_states=1, n_inputs=1,
                           n_disturbances=0, n_params=0, C1=[[1.0]])
    scenario = Scenario(T_FINAL, [0.0], x0=[1.0])
    law = FixedGainLaw(np.zeros((1, 2)), n_params=0)
    dts = np.array([0.1, 0.05, 0.025, 0.0125])
    return dts, np.array([abs(simulate(plant, law, scenario, dt=dt, method=method).x[-1, 0]
                              - 1.0 / (1.0 + T_FINAL)) for dt in dts])


def test_a_registered_integrator_is_its_own_method(registry):
    # Oracle: the exact solution of ẋ = -x²; the midpoint rule converges at order 2 (±0.3)
    # with errors that are not Heun's (they differ by more than 10 %).
    register_integrator(Midpoint)
    dts, midpoint = _logistic_errors("midpoint")
    _, heun = _logistic_errors("heun")
    assert abs(np.polyfit(np.log(dts), np.log(midpoint), 1)[0] - 2) <= 0.3, midpoint
    assert np.all(np.abs(midpoint - heun) > 0.1 * heun), (midpoint, heun)


def test_an_integrator_instance_needs_no_registration():
    _, by_instance, _ = _final_errors(Midpoint())
    assert "midpoint" not in registered_methods()
    dts = np.array([0.1, 0.05, 0.025, 0.0125])
    assert abs(np.polyfit(np.log(dts), np.log(by_instance), 1)[0] - 2) <= 0.3


@pytest.mark.skipif(not have_numba(), reason="numba is not installed")
def test_a_registered_integrator_runs_in_the_compiled_kernel(registry):
    # Oracle: the NumPy step of the same tableau (same order of operations; the two
    # back-ends agree to rounding: 1e-12 relative on the final state).
    register_integrator(Midpoint)
    _, _, numpy_finals = _final_errors("midpoint")
    _, _, numba_finals = _final_errors("midpoint", backend="numba")
    np.testing.assert_allclose(numba_finals, numpy_finals, rtol=1e-12, atol=1e-12)


def test_registration_refuses_a_taken_name_and_a_non_integrator(registry):
    class FakeRK4(Midpoint):
        name = "rk4"

    with pytest.raises(ParameterError, match="taken by RK4"):
        register_integrator(FakeRK4)
    with pytest.raises(ParameterError, match="must subclass FixedStepIntegrator"):
        register_integrator(dict)  # type: ignore[type-var]
    with pytest.raises(ParameterError, match="method must be one of"):
        simulate(LinearUncertainPlant(SYSTEM), FixedGainLaw(K0),
                 Scenario(T_FINAL, REF, theta=THETA), method="midpoint")


def test_method_literal_lists_the_builtin_integrators():
    assert get_args(integrators.Method) == METHODS == tuple(c.name for c in integrators._BUILTIN)
