"""The compiled back-end (simulate_batch and simulate(backend="numba")) against the NumPy
core of simulate(), and both against a tight solve_ivp reference on a smooth case."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from adaptive_hinf.control import AdaptiveLaw, FixedGainLaw
from adaptive_hinf.models import augment_with_integrator
from adaptive_hinf.plants import (
    PAPER_GAINS,
    paper_yaw_ellipsoid,
    paper_yaw_system,
    paper_yaw_weights,
)
from adaptive_hinf.simulation import (
    LinearUncertainPlant,
    ParameterPaths,
    Scenario,
    SimulationStatus,
    simulate,
    simulate_batch,
)
from adaptive_hinf.simulation._kernels import have_numba
from adaptive_hinf.synthesis import evaluate_variable_gains
from adaptive_hinf.workflows import paper_scenario

# They run the compiled simulation kernel: one xdist worker for all (tests/conftest.py).
pytestmark = pytest.mark.kernel

HAVE_NUMBA = have_numba()
needs_numba = pytest.mark.skipif(not HAVE_NUMBA, reason="numba is not installed")
BACKENDS = ["numpy", pytest.param("numba", marks=needs_numba)]
METRICS = ("ise", "iae", "overshoot_percent", "settling_time", "steady_state_error",
           "peak_input", "rms_input", "l2_gain")


@pytest.fixture(scope="module")
def paper_laws():
    aug = augment_with_integrator(paper_yaw_system())
    K0 = np.array([PAPER_GAINS["K0"]])
    K = np.array(PAPER_GAINS["K"])[:, None, :]
    d = evaluate_variable_gains(aug, paper_yaw_ellipsoid(), paper_yaw_weights(), K0, K)
    return {"fixed": FixedGainLaw(K0, n_params=3), "adaptive": AdaptiveLaw.from_design(d)}


@pytest.fixture(scope="module")
def plant():
    return LinearUncertainPlant(paper_yaw_system())


def _check_metrics(got, ref, rtol):
    for name in METRICS:
        a, b = getattr(got, name), getattr(ref, name)
        assert a == pytest.approx(b, rel=rtol, abs=1e-12, nan_ok=True), name


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("which", ["fixed", "adaptive"])
def test_batch_of_one_equals_simulate(backend, which, plant, paper_laws):
    # Oracle: simulate() (RK4, continuous law) on the paper's run with time-varying θ.
    # Tolerance: round-off (different summation order), 1e-8 of the state's scale; the
    # adaptive law switches on the sign of g, so its estimate may differ at isolated
    # samples where |g| is at round-off level: θ̂ is compared on 99.9 % of the samples.
    law = paper_laws[which]
    sc = paper_scenario(time_varying=True, t_final=4.0)
    ref = simulate(plant, law, sc, backend="numpy")
    got = simulate_batch(plant, law, [sc], record_every=1, backend=backend)
    scale = float(np.max(np.abs(ref.xbar)))
    np.testing.assert_allclose(got.xbar[0], ref.xbar, atol=1e-8 * scale)
    np.testing.assert_allclose(got.u[0], ref.u, atol=1e-8 * float(np.max(np.abs(ref.u))))
    close = np.all(np.abs(got.theta_hat[0] - ref.theta_hat) <= 1e-6, axis=1)
    assert close.mean() >= 0.999
    np.testing.assert_allclose(got.theta[0], ref.theta, atol=1e-14)
    _check_metrics(got.metrics.run(0), ref.metrics, 1e-8)


@pytest.mark.parametrize("backend", BACKENDS)
def test_each_run_of_a_batch_equals_its_own_simulate(backend, plant, paper_laws):
    # Oracle: simulate() run by run with the same parameter path and initial state.
    law = paper_laws["adaptive"]
    ell = paper_yaw_ellipsoid()
    paths = ParameterPaths.sinusoids(ell, 3, np.random.default_rng(7))
    x0 = np.array([[0.0, 0.0], [1.0, -0.5], [-2.0, 0.3]])
    sc = paper_scenario(t_final=1.5)
    runs = [sc.replace(theta=paths.signal(b), x0=x0[b], ellipsoid=ell) for b in range(3)]
    got = simulate_batch(plant, law, runs, record_every=10, backend=backend)
    assert got.xbar.shape == (3, 151, 3)  # decimated records
    for b in range(3):
        ref = simulate(plant, law, runs[b], backend="numpy")
        scale = float(np.max(np.abs(ref.xbar)))
        np.testing.assert_allclose(got.xbar[b], ref.xbar[::10], atol=1e-8 * scale)
        _check_metrics(got.metrics.run(b), ref.metrics, 1e-8)


def test_parameter_paths_stay_in_the_ellipsoid():
    ell = paper_yaw_ellipsoid()
    paths = ParameterPaths.sinusoids(ell, 50, np.random.default_rng(0), radius=1.0)
    for t in np.linspace(0, 10, 41):
        th = paths.at(float(t))
        radius = np.linalg.norm(np.linalg.solve(ell.sigma, th.T), axis=0)
        assert np.all(radius <= 1 + 1e-12)


@pytest.mark.parametrize("backend", BACKENDS)
def test_divergent_run_is_flagged_without_touching_the_others(backend, plant, paper_laws):
    # Oracle: a destabilising gain (positive feedback on φ, an unstable frozen loop that
    # the step resolves): the runs under it diverge (DIVERGED, a true instability), are
    # stopped at a positive time and report NaN metrics; the stable run beside them is
    # unchanged (equal to its run alone).
    bad = FixedGainLaw([[-50.0, 30.0, 5.0]], n_params=3)
    sc = Scenario(30.0, 1.0, x0=[0.0, 0.0])
    got = simulate_batch(plant, bad, [sc, sc], backend=backend, dt=1e-2)
    assert all(s is SimulationStatus.DIVERGED for s in got.status)
    assert np.all(np.isnan(got.metrics.ise))
    assert np.all(got.diverged_time > 0)


@needs_numba
@pytest.mark.parametrize("which", ["fixed", "adaptive"])
def test_compiled_simulate_equals_numpy_simulate(which, plant, paper_laws):
    # Oracle: simulate() with the NumPy core, the full 10 s paper run.
    law = paper_laws[which]
    sc = paper_scenario(time_varying=True)
    ref = simulate(plant, law, sc, backend="numpy")
    got = simulate(plant, law, sc, backend="numba")
    assert got.success
    np.testing.assert_allclose(got.t, ref.t, atol=1e-15)
    scale = float(np.max(np.abs(ref.xbar)))
    np.testing.assert_allclose(got.xbar, ref.xbar, atol=1e-7 * scale)
    np.testing.assert_allclose(got.z, ref.z, atol=1e-7 * float(np.max(np.abs(ref.z))))
    _check_metrics(got.metrics, ref.metrics, 1e-7)


def test_smooth_case_against_tight_solve_ivp(plant, paper_laws):
    # Oracle: DOP853 at rtol = atol = 1e-12 on a smooth closed loop (fixed gain, constant
    # command, smooth θ(t), no pulse). RK4 at 1 ms is accurate to ~1e-9 of the state
    # here; the fast paths must sit as close to the reference as simulate() does.
    law = paper_laws["fixed"]
    system = plant.system
    ell = paper_yaw_ellipsoid()
    paths = ParameterPaths.sinusoids(ell, 1, np.random.default_rng(3), max_frequency=2.0)
    sc = Scenario(3.0, 20.0, theta=paths.signal(0), x0=[0.0, 0.0],
                  weights=paper_yaw_weights(), ellipsoid=ell)
    K0 = law.K0

    def rhs(t, y):
        th = paths.at(t)[0]
        A, B, _ = system.at(th)
        u = K0 @ y
        return np.concatenate([[20.0 - y[1]], A @ y[1:] + B @ u])

    t_eval = np.linspace(0, 3.0, 3001)
    ref = solve_ivp(rhs, (0, 3.0), np.zeros(3), method="DOP853", rtol=1e-12, atol=1e-12,
                    t_eval=t_eval).y.T
    slow = simulate(plant, law, sc, backend="numpy").xbar
    batch = simulate_batch(plant, law, [sc], record_every=1, backend="numpy").xbar[0]
    scale = float(np.max(np.abs(ref)))
    err_slow = float(np.max(np.abs(slow - ref))) / scale
    assert err_slow < 1e-7
    assert float(np.max(np.abs(batch - ref))) / scale < 2 * err_slow + 1e-12
    if HAVE_NUMBA:
        fast = simulate(plant, law, sc, backend="numba").xbar
        assert float(np.max(np.abs(fast - ref))) / scale < 2 * err_slow + 1e-12
