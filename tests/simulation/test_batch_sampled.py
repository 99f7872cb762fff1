"""simulate_batch(..., controller_update="sampled") on both back-ends.

Oracles: ``simulate(..., backend="numpy", controller_update="sampled")`` of the same
scenario (the NumPy stepping core of the single run: law at the controller samples, ZOH,
discrete integral), run by run; and the batch itself (a run's result does not depend on
its position in the batch or on the batch size, bit for bit).
"""

from __future__ import annotations

import numpy as np
import pytest

from adaptive_hinf import NonFiniteError, ParameterError
from adaptive_hinf.campaign import CampaignDesign, ControllerSpec, build_law
from adaptive_hinf.campaign.families import (
    ConstantTheta,
    PulseDisturbance,
    SignalContext,
    SinusoidTheta,
    StaircaseReference,
    StepDisturbance,
    StepReference,
    SwitchingTheta,
    run_generators,
)
from adaptive_hinf.simulation import LinearUncertainPlant, Scenario, simulate, simulate_batch
from adaptive_hinf.simulation._kernels import have_numba
from adaptive_hinf.workflows import paper_design

# They run the compiled simulation kernel: one xdist worker for all (tests/conftest.py).
pytestmark = pytest.mark.kernel

T_FINAL, DT, TS = 3.0, 1e-3, 0.01
NUMBA = pytest.mark.skipif(not have_numba(), reason="numba is not installed")
METRICS = ("ise", "iae", "overshoot_percent", "settling_time", "steady_state_error",
           "peak_input", "rms_input", "l2_gain")


@pytest.fixture(scope="module")
def design():
    return CampaignDesign.from_design(paper_design(), source="paper")


@pytest.fixture(scope="module")
def runs(design):
    ctx = SignalContext(T_FINAL, np.array(design.ellipsoid.sigma), 1, 1)
    recipes = [(SwitchingTheta(rate=3.0), PulseDisturbance(amplitude=(-9.0, 9.0),
                                                           start=(0.5, 2.0)),
                StepReference(amplitude=(5.0, 30.0))),
               (SinusoidTheta(frequency=(0.5, 2.0)), StepDisturbance(amplitude=(-3.0, 3.0),
                                                                     start=(0.2, 2.0)),
                StaircaseReference(hold=1.0)),
               (ConstantTheta(sampling="corners"), PulseDisturbance(), StepReference()),
               (SwitchingTheta(rate=5.0), PulseDisturbance(amplitude=(-5.0, 5.0)),
                StepReference(amplitude=(-20.0, 20.0)))]
    out = []
    for i, (th, w, r) in enumerate(recipes):
        g = run_generators(5, i)
        out.append(Scenario(T_FINAL, r.draw(g["reference"], ctx).as_signal(),
                            disturbance=w.draw(g["disturbance"], ctx).as_signal(),
                            theta=th.draw(g["theta"], ctx).as_signal(), x0=[0.0, 0.0],
                            weights=design.weights, ellipsoid=design.ellipsoid))
    return out


def _oracle(design, law, sc, rule, ts=TS):
    return simulate(LinearUncertainPlant(design.system), law, sc, dt=DT, backend="numpy",
                    controller_update="sampled", sample_time=ts, integral_rule=rule)


# Each case simulates the whole batch run by run through simulate (NumPy core): the fast
# tier takes two of the four, between them both laws and both rules.
@pytest.mark.parametrize(("kind", "rule"), [
    pytest.param(kind, rule, id=f"{kind}-{rule}",
                 marks=() if (kind, rule) in {("nominal", "forward_euler"),
                                              ("adaptive", "trapezoid")} else pytest.mark.slow)
    for kind in ("nominal", "adaptive") for rule in ("forward_euler", "trapezoid")])
def test_numpy_batch_is_simulate(design, runs, kind: str, rule: str) -> None:
    # Oracle: simulate(backend="numpy"); the NumPy back-end runs the same core: equal.
    law = build_law(design, ControllerSpec(kind, kind))  # type: ignore[arg-type]
    bt = simulate_batch(design.system, law, runs, dt=DT, record_every=1, backend="numpy",
                        controller_update="sampled", sample_time=TS, integral_rule=rule)
    for i, sc in enumerate(runs):
        res = _oracle(design, law, sc, rule)
        np.testing.assert_allclose(bt.xbar[i], res.xbar, rtol=1e-12, atol=0)
        np.testing.assert_allclose(bt.u[i], res.u, rtol=1e-12, atol=0)  # trim u = 0
        np.testing.assert_allclose(bt.theta_hat[i], res.theta_hat, rtol=1e-12, atol=0)
        for name in METRICS:
            np.testing.assert_allclose(getattr(bt.metrics, name)[i],
                                       getattr(res.metrics, name), rtol=1e-12)


@NUMBA
@pytest.mark.parametrize("rule", ["forward_euler", "trapezoid"])
@pytest.mark.parametrize("kind", ["nominal", "adaptive"])
def test_numba_batch_matches_simulate(design, runs, kind: str, rule: str) -> None:
    # Oracle: simulate(backend="numpy", controller_update="sampled"). Tolerance: the two
    # implementations differ by rounding only (the kernel's scalar loops against NumPy's
    # tabulated F y + G u + c): metrics to 1e-9 relative, states to 1e-9 of their scale for
    # the fixed gain. The switching law (17) amplifies a last-bit difference wherever g is
    # near zero at a sample (θ̂ jumps across Δ): there 1e-7 of the scale, the tolerance the
    # continuous adaptive runs have against simulate (measured: 1.5e-9 of the scale, paper
    # design, trapezoid rule, after law (17) became one loop form in both back-ends).
    tol = 1e-9 if kind == "nominal" else 1e-7
    law = build_law(design, ControllerSpec(kind, kind))  # type: ignore[arg-type]
    bt = simulate_batch(design.system, law, runs, dt=DT, record_every=1, backend="numba",
                        controller_update="sampled", sample_time=TS, integral_rule=rule)
    assert bt.backend == "numba"
    for i, sc in enumerate(runs):
        res = _oracle(design, law, sc, rule)
        scale = float(np.max(np.abs(res.xbar)))
        np.testing.assert_allclose(bt.xbar[i], res.xbar, rtol=0, atol=tol * scale)
        # the input is held: constant over each controller period, as in the oracle
        u = bt.u[i, :, 0]
        held = u[:-1].reshape(-1, round(TS / DT))
        assert np.all(held == held[:, :1])
        for name in METRICS:
            np.testing.assert_allclose(getattr(bt.metrics, name)[i],
                                       getattr(res.metrics, name), rtol=tol)


@NUMBA
def test_numba_sampled_run_independent_of_batch(design, runs) -> None:
    # Oracle: the same run alone and at another position of a larger batch: bit-identical.
    law = build_law(design, ControllerSpec("adaptive", "adaptive"))
    kw = {"dt": DT, "record_every": 7, "backend": "numba", "controller_update": "sampled",
          "sample_time": TS}
    full = simulate_batch(design.system, law, runs, **kw)
    for i in (0, 3):
        alone = simulate_batch(design.system, law, [runs[i]], **kw)
        np.testing.assert_array_equal(alone.xbar[0], full.xbar[i])
        np.testing.assert_array_equal(alone.theta_hat[0], full.theta_hat[i])
        for name in METRICS:
            np.testing.assert_array_equal(getattr(alone.metrics, name)[0],
                                          getattr(full.metrics, name)[i])
    shuffled = simulate_batch(design.system, law, [runs[3], runs[1], runs[0]], **kw)
    np.testing.assert_array_equal(shuffled.metrics.l2_gain,
                                  full.metrics.l2_gain[[3, 1, 0]])


@NUMBA
def test_numba_sampled_every_step_and_long_period(design, runs) -> None:
    # Oracle: simulate(backend="numpy") at sample_time = dt (sub = 1) and at a period that
    # does not divide the kernel's block of grid steps (sub = 7: the held input and error
    # cross the block boundary).
    law = build_law(design, ControllerSpec("nominal", "nominal"))
    for ts in (DT, 7 * DT):
        bt = simulate_batch(design.system, law, runs[:2], dt=DT, backend="numba",
                            controller_update="sampled", sample_time=ts)
        for i, sc in enumerate(runs[:2]):
            res = _oracle(design, law, sc, "forward_euler", ts)
            np.testing.assert_allclose(bt.metrics.l2_gain[i], res.metrics.l2_gain, rtol=1e-9)
            np.testing.assert_allclose(bt.metrics.ise[i], res.metrics.ise, rtol=1e-9)


@pytest.mark.parametrize("kw, words", [
    ({"controller_update": "sampled", "sample_time": 2.5e-3}, "integer multiple of dt"),
    ({"controller_update": "sampled", "sample_time": -0.01}, "sample_time"),
    ({"controller_update": "sampled", "sample_time": float("inf")}, "sample_time must be finite"),
    ({"sample_time": 0.01}, "only meaningful with controller_update='sampled'"),
    ({"controller_update": "digital"}, "controller_update must be one of"),
    ({"controller_update": "sampled", "integral_rule": "simpson"}, "must be one of .*simpson"),
])
def test_bad_sampling_options_are_refused_as_simulate_refuses_them(design, runs, kw,
                                                                   words: str) -> None:
    law = build_law(design, ControllerSpec("nominal", "nominal"))
    with pytest.raises((ParameterError, NonFiniteError), match=words):
        simulate_batch(design.system, law, runs[:1], dt=DT, backend="numpy", **kw)
