"""simulate_batch on the campaign's drawn signals against simulate() (the oracle), and the
campaign's guarantee that a run does not depend on the batch it is in."""

from __future__ import annotations

import numpy as np
import pytest

from adaptive_hinf.campaign import CampaignDesign, ControllerSpec, build_law
from adaptive_hinf.campaign.families import (
    ConstantTheta,
    NoiseDisturbance,
    PulseDisturbance,
    SignalContext,
    SinusoidTheta,
    StaircaseReference,
    StepReference,
    SwitchingTheta,
    run_generators,
)
from adaptive_hinf.simulation import (
    LinearUncertainPlant,
    Scenario,
    SimulationStatus,
    simulate,
    simulate_batch,
)
from adaptive_hinf.simulation._kernels import have_numba
from adaptive_hinf.workflows import paper_design

# They run the compiled simulation kernel: one xdist worker for all (tests/conftest.py).
pytestmark = pytest.mark.kernel

T_FINAL, DT = 4.0, 2e-3
BACKENDS = ["numpy", pytest.param("numba", marks=pytest.mark.skipif(
    not have_numba(), reason="numba is not installed"))]


@pytest.fixture(scope="module")
def design():
    return CampaignDesign.from_design(paper_design(), source="paper")


@pytest.fixture(scope="module")
def runs(design):
    ctx = SignalContext(T_FINAL, np.array(design.ellipsoid.sigma), 1, 1)
    recipes = [(SwitchingTheta(rate=3.0), PulseDisturbance(amplitude=(-9.0, 9.0),
                                                           start=(0.5, 2.0)),
                StepReference(amplitude=(5.0, 30.0))),
               (SinusoidTheta(frequency=(0.5, 2.0)), NoiseDisturbance(std=(2.0, 2.0)),
                StaircaseReference(hold=1.0)),
               (ConstantTheta(sampling="corners"), PulseDisturbance(), StepReference())]
    out = []
    for i, (th, w, r) in enumerate(recipes):
        g = run_generators(11, i)
        out.append(Scenario(T_FINAL, r.draw(g["reference"], ctx).as_signal(),
                            disturbance=w.draw(g["disturbance"], ctx).as_signal(),
                            theta=th.draw(g["theta"], ctx).as_signal(), x0=[0.0, 0.0],
                            weights=design.weights, ellipsoid=design.ellipsoid))
    return out


# Tolerances: the fixed gain is a linear ODE, the two implementations differ by rounding
# only (rtol 1e-10 of the trajectory's scale). Law (17) switches θ̂ discontinuously where
# (P x̄)_3 changes sign; rounding can move a switch by one stage, which the RK4 step
# smooths to ~1e-9 relative in the state and ~1e-6 in θ̂ (checked to 1e-7 / 1e-5 here).
TOL = {"nominal": (1e-10, 1e-10), "adaptive": (1e-7, 1e-5)}


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("kind", ["nominal", "adaptive"])
@pytest.mark.parametrize("method", ["rk4", "heun", "euler"])
def test_batch_equals_simulate(design, runs, kind: str, method: str, backend: str) -> None:
    # Oracle: simulate() with the NumPy back-end, run by run.
    law = build_law(design, ControllerSpec(kind, kind))  # type: ignore[arg-type]
    bt = simulate_batch(design.system, law, runs, dt=DT, method=method, record_every=1,
                        backend=backend)
    plant = LinearUncertainPlant(design.system)
    rtol_x, tol_th = TOL[kind]
    for i, sc in enumerate(runs):
        res = simulate(plant, law, sc, dt=DT, method=method, backend="numpy")
        np.testing.assert_array_equal(bt.t, res.t)
        scale = float(np.max(np.abs(res.xbar)))
        np.testing.assert_allclose(bt.xbar[i], res.xbar, rtol=0, atol=rtol_x * scale)
        np.testing.assert_allclose(bt.u[i], res.u, rtol=0,
                                   atol=rtol_x * 100 * float(np.max(np.abs(res.u))))
        np.testing.assert_allclose(bt.theta_hat[i], res.theta_hat, rtol=0, atol=tol_th)
        np.testing.assert_allclose(bt.theta[i], res.theta, rtol=0, atol=1e-15)
        np.testing.assert_array_equal(bt.reference[i], res.reference)
        np.testing.assert_array_equal(bt.disturbance[i], res.disturbance)
        assert bt.status[i] is SimulationStatus.SUCCESS


@pytest.mark.parametrize("backend", BACKENDS)
def test_unstable_step_is_numerically_unstable_at_the_same_step_as_simulate(
        design, runs, backend) -> None:
    """Oracle: simulate's truncation; explicit Euler with a step far outside its stability
    region is refused by default, and with step_check='warn' the run that blows up is
    NUMERICALLY_UNSTABLE (not DIVERGED, not SUCCESS)."""
    from adaptive_hinf import ParameterError
    from adaptive_hinf.control import FixedGainLaw

    law = FixedGainLaw(design.K0, n_params=3)
    sc = runs[0].replace(t_final=200.0, weights=None)
    with pytest.raises(ParameterError, match="too large"):
        simulate_batch(design.system, law, [sc], dt=0.5, method="euler", backend=backend)
    with pytest.warns(RuntimeWarning, match="too large"):
        bt = simulate_batch(design.system, law, [sc], dt=0.5, method="euler",
                            backend=backend, step_check="warn")
    with pytest.warns(RuntimeWarning, match="too large"):
        res = simulate(LinearUncertainPlant(design.system), law, sc, dt=0.5, method="euler",
                       backend="numpy", step_check="warn")
    assert res.status is SimulationStatus.NUMERICALLY_UNSTABLE
    assert bt.status[0] is SimulationStatus.NUMERICALLY_UNSTABLE
    assert int(bt.last[0]) == res.t.shape[0] - 1


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("kind", ["nominal", "adaptive"])
def test_a_run_does_not_depend_on_its_position_in_the_batch(design, runs, kind: str,
                                                             backend: str) -> None:
    """Bit for bit: run i alone, and at another position among other runs (the property
    that makes campaign results independent of the chunk size)."""
    law = build_law(design, ControllerSpec(kind, kind))  # type: ignore[arg-type]
    short = [r.replace(t_final=1.0) for r in runs]
    together = simulate_batch(design.system, law, [short[2], short[0], short[1]] * 3, dt=DT,
                              record_every=1, backend=backend)
    alone = simulate_batch(design.system, law, [short[0]], dt=DT, record_every=1,
                           backend=backend)
    for pos in (1, 4, 7):
        np.testing.assert_array_equal(together.xbar[pos], alone.xbar[0])
        np.testing.assert_array_equal(together.theta_hat[pos], alone.theta_hat[0])
        np.testing.assert_array_equal(together.metrics.l2_gain[pos], alone.metrics.l2_gain[0])


@pytest.mark.parametrize("backend", BACKENDS)
def test_several_laws_equal_each_law_alone(design, runs, backend) -> None:
    """Oracle: ``simulate_batch`` with one law. A sequence of laws shares the signal tables
    only, so each law's result must equal its own call bit for bit (tolerance 0)."""
    laws = [build_law(design, ControllerSpec("nominal", "nominal")),
            build_law(design, ControllerSpec("adaptive", "adaptive"))]
    together = simulate_batch(design.system, laws, runs, dt=DT, record_every=50,
                              backend=backend)
    assert isinstance(together, list) and len(together) == 2
    for law, got in zip(laws, together, strict=True):
        alone = simulate_batch(design.system, law, runs, dt=DT, record_every=50,
                               backend=backend)
        for key in ("xbar", "u", "theta_hat", "theta", "reference", "disturbance", "last"):
            np.testing.assert_array_equal(getattr(got, key), getattr(alone, key))
        for key in ("ise", "l2_gain", "z_l2", "peak_input", "settling_time"):
            np.testing.assert_array_equal(getattr(got.metrics, key),
                                          getattr(alone.metrics, key))
        assert list(got.status) == list(alone.status)


@pytest.mark.skipif(not have_numba(), reason="numba is not installed")
@pytest.mark.parametrize("kind", ["nominal", "adaptive"])
def test_a_run_does_not_depend_on_the_thread_count(design, runs, kind: str,
                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    """Bit for bit: 19 runs (three lane groups, the last one short) on one thread, and
    in slices on two and three threads (the compiled back-end's threads over the runs)."""
    from adaptive_hinf.simulation import _kernels

    law = build_law(design, ControllerSpec(kind, kind))  # type: ignore[arg-type]
    batch = [r.replace(t_final=0.5) for r in runs] * 6 + [runs[1].replace(t_final=0.5)]
    out = {}
    for threads in (1, 2, 3):
        monkeypatch.setattr(_kernels, "kernel_threads", lambda threads=threads: threads)
        out[threads] = simulate_batch(design.system, law, batch, dt=DT, record_every=1,
                                      backend="numba")
    for threads in (2, 3):
        for key in ("xbar", "u", "theta_hat", "last"):
            np.testing.assert_array_equal(getattr(out[threads], key), getattr(out[1], key))
        for key in vars(out[1].metrics):
            np.testing.assert_array_equal(getattr(out[threads].metrics, key),
                                          getattr(out[1].metrics, key))
