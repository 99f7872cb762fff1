"""The actuator hook of ``simulate``: position saturation and slew-rate limit.

Oracles: the simulator before the hook (SHA-256 digests of the paper runs recorded at
commit d744fd0, now of the runs with the NumPy form of the law, tests/oracles/adaptive_law.py;
the library's runs within 1e-12 of them, and their own digests), the run without an actuator
(exact equality when no limit binds), closed-form trajectories of an integrator plant
driven at its limits, and the limits themselves (bounds checked to a few ulps).
"""

from __future__ import annotations

import hashlib
import math

import numpy as np
import pytest
import scipy.linalg as sla
from hypothesis import given, settings
from hypothesis import strategies as st

from adaptive_hinf import ParameterError
from adaptive_hinf.control import AdaptiveLaw, AntiWindup, FixedGainLaw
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
    pulse_signal,
    simulate,
    step_signal,
)
from adaptive_hinf.workflows import paper_scenario

K0 = np.array([PAPER_GAINS["K0"]], dtype=float)
K = np.array(PAPER_GAINS["K"], dtype=float)[:, None, :]
FIELDS = ("t", "x", "xbar", "u", "y", "theta_hat", "z")


def make_law(kind):
    if kind == "fixed":
        return FixedGainLaw(K0, n_params=3)
    aug = augment_with_integrator(paper_yaw_system())
    p = sla.solve_continuous_lyapunov((aug.A0 + aug.B0 @ K0).T, -np.eye(3))
    return AdaptiveLaw(aug, paper_yaw_ellipsoid(), K0, K, p)


def mode_options(mode):
    return {} if mode == "continuous" else {"controller_update": "sampled",
                                             "sample_time": 1e-2}


# Recorded with the simulator of commit d744fd0 (before the actuator hook), numpy 2.4.6:
# sha256 over the bytes of t, x, xbar, u, theta_hat, z of the time-varying paper run. The
# law was then the NumPy form, now the oracle tests/oracles/adaptive_law.py: these are the
# digests of the oracle's runs.
DIGESTS = {
    ("fixed", "continuous"): "b0070f8d070d9fcce70da26db83b7ace564ad9bda269050ced54faa2088f8707",
    ("fixed", "sampled"): "a918374d500b21f60786163c9c09231fcb0cfa8f4ae41207181ab6907dd9b941",
    ("adaptive", "continuous"):
        "bb2bb0fc9a69c1fd8d38147149103062ac3d100f0b9ca39254dd4cb21c87e230",
    ("adaptive", "sampled"): "664ff5dc98d7d68606f68e77cfe4645adf456dec33193a1e64c768237c7ad67d",
}
# The same runs with the library's law since it is written once (the loop form of law (17),
# compiled by numba: another summation order than the oracle's matrix products). Recorded on
# branch s2-law (2026-12-16) with numpy 2.4.6 and numba 0.68.1, after
# test_library_runs_equal_the_oracle_runs showed them within 1e-12 of the runs above.
LIBRARY_DIGESTS = {
    ("fixed", "continuous"): "4f92715face03e6cf33d07e6ff00758deed14809f8a8467514d5aa8aa8cc1cee",
    ("fixed", "sampled"): "95cf3a67b9c128af216922b4b3f006789b611216e63328bf86f9ddcd214c9b7f",
    ("adaptive", "continuous"):
        "8e0bd394849dcdbacb92d1963c1e8ffa8099522444511fca8dce03684d374892",
    ("adaptive", "sampled"): "8f9a560292f73b5856d29b589fdd298d06f2bcafc97f49aa95faef4c28971ffd",
}
DIGEST_NUMPY = "2.4.6"


#: The paper run costs seconds (NumPy core): the fast tier flies two of the four
#: (mode, law) settings, between them both modes and both laws; the other two are the
#: slow tier.
FAST_RUNS = {("continuous", "adaptive"), ("sampled", "fixed")}
RUNS = [pytest.param(mode, kind, id=f"{mode}-{kind}",
                     marks=() if (mode, kind) in FAST_RUNS else pytest.mark.slow)
        for mode in ("continuous", "sampled") for kind in ("fixed", "adaptive")]


def oracle_law(kind):
    """The NumPy form of the law (the oracle) with the settings of make_law(kind)."""
    from tests.oracles.adaptive_law import NumpyAdaptiveLaw, NumpyFixedGainLaw

    law = make_law(kind)
    if isinstance(law, AdaptiveLaw):
        return NumpyAdaptiveLaw(law)
    return NumpyFixedGainLaw(law.K0, n_params=law.n_params)


def paper_run(law, mode):
    return simulate(LinearUncertainPlant(paper_yaw_system()), law,
                    paper_scenario(time_varying=True), backend="numpy", **mode_options(mode))


def digest(res):
    h = hashlib.sha256()
    for f in ("t", "x", "xbar", "u", "theta_hat", "z"):
        h.update(np.ascontiguousarray(getattr(res, f)).tobytes())
    return h.hexdigest()


needs_digest_numpy = pytest.mark.skipif(
    np.__version__ != DIGEST_NUMPY,
    reason=f"bitwise digests were recorded with numpy {DIGEST_NUMPY}; the equality tests "
           "below still cover the unchanged path")


@needs_digest_numpy
@pytest.mark.parametrize(("mode", "kind"), RUNS)
def test_oracle_paper_run_is_bitwise_as_before(mode, kind):
    # Oracle: the trajectories of the simulator before the actuator hook (digest of the raw
    # bytes; exact equality), with the back-end and the law that recorded them (the NumPy
    # core and the NumPy form of the law, now tests/oracles/adaptive_law.py).
    assert digest(paper_run(oracle_law(kind), mode)) == DIGESTS[(kind, mode)]


@pytest.mark.parametrize(("mode", "kind"), RUNS)
def test_library_runs_equal_the_oracle_runs(mode, kind):
    # Oracle: the runs with the NumPy form of the law (whose digests are pinned above).
    # Tolerance: 1e-12 of each field's largest magnitude (measured 5e-14 at most, on θ̂).
    lib, ref = paper_run(make_law(kind), mode), paper_run(oracle_law(kind), mode)
    for f in FIELDS:
        want = getattr(ref, f)
        np.testing.assert_allclose(getattr(lib, f), want, rtol=0,
                                   atol=1e-12 * float(np.max(np.abs(want))), err_msg=f)


@needs_digest_numpy
@pytest.mark.parametrize(("mode", "kind"), RUNS)
def test_paper_run_without_actuator_is_bitwise_as_before(mode, kind):
    # Oracle: the library's runs recorded when the law was written once (LIBRARY_DIGESTS,
    # within 1e-12 of the oracle's runs); exact equality, NumPy core.
    res = paper_run(make_law(kind), mode)
    assert digest(res) == LIBRARY_DIGESTS[(kind, mode)]
    assert res.u_applied is res.u
    assert res.saturated_fraction == 0.0
    assert res.options.actuator is None and res.options.anti_windup is None


NEVER_BIND = [
    (ActuatorLimits(), None),  # unlimited, through the hook
    (ActuatorLimits(lower=-50.0, upper=50.0), AntiWindup("back_calculation")),
    (ActuatorLimits(lower=-50.0, upper=50.0, rate=1e6), None),  # |u̇| stays below 1e4/s
    (ActuatorLimits(lower=-50.0, upper=50.0, rate=1e6), AntiWindup("conditional")),
]
MODE_KIND = [(m, k) for m in ("continuous", "sampled") for k in ("fixed", "adaptive")]


# Every limit setting in every (mode, law); the fast tier takes each limit setting once,
# with the four (mode, law) settings in turn (two runs of 2 s each per case).
@pytest.mark.parametrize(("limits", "aw", "mode", "kind"), [
    pytest.param(lim, aw, mode, kind, id=f"limits{i}-aw{i}-{mode}-{kind}",
                 marks=() if j == i else pytest.mark.slow)
    for i, (lim, aw) in enumerate(NEVER_BIND) for j, (mode, kind) in enumerate(MODE_KIND)])
def test_limits_that_never_bind_change_nothing(limits, aw, mode, kind):
    # Oracle: the run without an actuator; exact equality (a limit that does not bind
    # returns its input bit for bit, and so does the anti-windup correction).
    plant = LinearUncertainPlant(paper_yaw_system())
    scen = paper_scenario(time_varying=True, t_final=2.0)
    free = simulate(plant, make_law(kind), scen, backend="numpy", **mode_options(mode))
    lim = simulate(plant, make_law(kind), scen, actuator=limits, anti_windup=aw,
                   **mode_options(mode))
    assert np.max(np.abs(free.u)) < 50.0
    for f in FIELDS:
        np.testing.assert_array_equal(getattr(lim, f), getattr(free, f), err_msg=f)
    np.testing.assert_array_equal(lim.u_applied, lim.u)
    assert lim.saturated_fraction == 0.0


MODEL = paper_identified_yaw_model()
TRIM = paper_trim(MODEL)


def yaw_plant():
    return NonlinearPlant.from_model(MODEL, trim=TRIM)


def yaw_scenario(t_final=6.0):
    return Scenario(t_final, step_signal([TRIM.x[0] + 20.0]),
                    disturbance=pulse_signal([5.0], 3.0, 4.0), x0=TRIM.x)


@pytest.mark.parametrize("mode", ["continuous", "sampled"])
@pytest.mark.parametrize("rate", [math.inf, 5.0])
def test_applied_input_stays_within_the_limits(mode, rate):
    # Oracle: the limits. ±0.5° about the trim is below the 0.81° the step needs, so the
    # applied pitch sits on the upper limit most of the time; it never leaves
    # [lower, upper] by more than 4 ulps of the limit (the limits are converted to
    # deviations once, u_trim + (upper - u_trim) may differ from upper by rounding).
    u0 = float(TRIM.u[0])
    limits = ActuatorLimits(lower=u0 - 0.5, upper=u0 + 0.5, rate=rate)
    opts = {} if mode == "continuous" else {"controller_update": "sampled",
                                             "sample_time": 1e-2}
    res = simulate(yaw_plant(), FixedGainLaw(K0, n_params=3), yaw_scenario(), dt=5e-3,
                   actuator=limits, **opts)
    assert res.success
    tol = 4 * np.spacing(limits.upper)
    assert np.all(res.u_applied <= limits.upper + tol)
    assert np.all(res.u_applied >= limits.lower - tol)
    assert np.max(res.u) > limits.upper + 1.0  # the command does leave the range
    assert res.saturated_fraction > 0.9
    mask = np.any(res.u_applied != res.u, axis=1)
    assert res.saturated_fraction == pytest.approx(float(np.mean(mask)), abs=0)


@pytest.mark.parametrize(("mode", "dt", "period"), [("continuous", 1e-3, 1e-3),
                                                    ("continuous", 5e-3, 5e-3),
                                                    ("sampled", 1e-3, 1e-2)])
@pytest.mark.parametrize("aw", [None, AntiWindup("back_calculation")])
def test_rate_limit_respected(mode, dt, period, aw):
    # Oracle: the rate limit. |Δu_applied| <= rate·Δt between grid samples, to 1e-12
    # relative to the range of the input; the limit is active (the largest move equals
    # rate·Δt within 1e-9).
    u0 = float(TRIM.u[0])
    rate = 5.0
    limits = ActuatorLimits(lower=u0 - 1.0, upper=u0 + 1.0, rate=rate)
    opts = {} if mode == "continuous" else {"controller_update": "sampled",
                                             "sample_time": period}
    res = simulate(yaw_plant(), FixedGainLaw(K0, n_params=3), yaw_scenario(2.0), dt=dt,
                   actuator=limits, anti_windup=aw, **opts)
    assert res.success
    moves = np.abs(np.diff(res.u_applied[:, 0]))
    tol = 1e-12 * 2.0
    if mode == "sampled":  # held between samples, moves by up to rate·T at samples
        every = round(period / dt)
        assert np.all(moves[np.arange(moves.size) % every != every - 1] == 0.0)
        moves = np.abs(np.diff(res.u_applied[::every, 0]))
        assert np.max(moves) <= rate * period + tol
        assert np.max(moves) == pytest.approx(rate * period, rel=1e-9)
    else:
        assert np.max(moves) <= rate * dt + tol
        assert np.max(moves) == pytest.approx(rate * dt, rel=1e-9)


def integrator_plant(x_trim=0.0):
    """``ẋ = u`` with ``y = x``."""
    return NonlinearPlant(lambda x, u, w, th: np.array([u[0]]), n_states=1, n_inputs=1,
                          n_disturbances=0, n_params=0, C1=[[1.0]], x_trim=[x_trim])


@pytest.mark.parametrize("method", ["euler", "heun", "rk4"])
def test_position_saturation_closed_form(method):
    # Oracle: ẋ = u with the command u = 100 (x - x_trim) = 1000 at t = 0 growing, limited
    # to U = 2: x(t) = U t exactly (the applied input is the constant U, integrated
    # exactly by every method); tolerance 1e-12 relative.
    law = FixedGainLaw([[0.0, 100.0]])
    res = simulate(integrator_plant(x_trim=-10.0), law, Scenario(1.0, [0.0], x0=[0.0]),
                   dt=1e-2, method=method, actuator=ActuatorLimits(lower=-2.0, upper=2.0))
    np.testing.assert_allclose(res.x[:, 0], 2.0 * res.t, rtol=1e-12, atol=1e-14)
    np.testing.assert_array_equal(res.u_applied, 2.0)
    assert res.saturated_fraction == 1.0


@pytest.mark.parametrize("method", ["heun", "rk4"])
def test_slew_rate_limit_closed_form_continuous(method):
    # Oracle: ẋ = u from x = 0, the command (u = 1000 ∫e with e = 100 - x) stays above the
    # ramp, the actuator slews from 0 at ρ = 2 up to U = 1 (reached at t = 0.5, a grid
    # point): u_applied = min(2t, 1) and x = t² for t <= 0.5, 0.25 + (t - 0.5) after.
    # The applied input is piecewise linear with its kink on the grid, so Heun and RK4
    # are exact to rounding; tolerance 1e-12.
    law = FixedGainLaw([[1000.0, 0.0]])
    res = simulate(integrator_plant(), law, Scenario(1.0, [100.0], x0=[0.0]), dt=1e-2,
                   method=method, actuator=ActuatorLimits(lower=-1.0, upper=1.0, rate=2.0))
    t = res.t
    np.testing.assert_allclose(res.u_applied[:, 0], np.minimum(2.0 * t, 1.0), rtol=0,
                               atol=1e-12)
    x_exact = np.where(t <= 0.5, t**2, 0.25 + (t - 0.5))
    np.testing.assert_allclose(res.x[:, 0], x_exact, rtol=0, atol=1e-12)


def test_slew_rate_limit_closed_form_sampled():
    # Oracle: the discrete limiter a_k = min(ρ T k, U), held: x_{k+1} = x_k + T a_k, so
    # x_k = T Σ_{j<k} a_j (ρ = 2, T = 0.05, U = 1, reached at k = 10); plant integrated
    # at dt = T/5 with the input held (exact for ẋ = const); tolerance 1e-12.
    law = FixedGainLaw([[1000.0, 0.0]])
    ts = 0.05
    res = simulate(integrator_plant(), law, Scenario(1.0, [100.0], x0=[0.0]), dt=ts / 5,
                   controller_update="sampled", sample_time=ts,
                   actuator=ActuatorLimits(lower=-1.0, upper=1.0, rate=2.0))
    a = np.minimum(2.0 * ts * np.arange(21), 1.0)
    x_exact = np.concatenate([[0.0], ts * np.cumsum(a[:-1])])
    np.testing.assert_allclose(res.u_applied[::5, 0], a, rtol=0, atol=1e-12)
    np.testing.assert_allclose(res.x[::5, 0], x_exact, rtol=0, atol=1e-12)


def test_result_records_the_options():
    limits = ActuatorLimits(lower=-1.0, upper=1.0)
    aw = AntiWindup("conditional")
    res = simulate(integrator_plant(), FixedGainLaw([[1.0, -1.0]]),
                   Scenario(0.1, [1.0], x0=[0.0]), dt=1e-2, actuator=limits, anti_windup=aw)
    assert res.options.actuator is limits and res.options.anti_windup is aw
    assert res.u_applied.shape == res.u.shape
    assert not res.u_applied.flags.writeable
    np.testing.assert_array_equal(res.integral, res.xbar[:, :1])


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"anti_windup": AntiWindup("conditional")}, "anti_windup needs an actuator"),
    ({"actuator": (-1.0, 1.0)}, "actuator must be an ActuatorLimits"),
    ({"actuator": ActuatorLimits(-1.0, 1.0), "anti_windup": "conditional"},
     "anti_windup must be an AntiWindup"),
    ({"actuator": ActuatorLimits(1.0, 2.0)}, "must lie inside the actuator limits"),
    ({"actuator": ActuatorLimits(-1.0, 1.0),
      "anti_windup": AntiWindup("back_calculation", gain=500.0)}, ">= 2"),
])
def test_bad_actuator_options_raise(kwargs, message):
    with pytest.raises(ParameterError, match=message):
        simulate(integrator_plant(), FixedGainLaw([[1.0, -1.0]]),
                 Scenario(0.1, [1.0], x0=[0.0]), dt=1e-2, **kwargs)


@settings(max_examples=25, deadline=None)
@given(lower=st.floats(-5.0, -0.01), upper=st.floats(0.01, 5.0),
       rate=st.one_of(st.just(math.inf), st.floats(0.1, 100.0)),
       gain=st.floats(-50.0, 50.0), mode=st.sampled_from(["continuous", "sampled"]))
def test_limits_hold_for_any_limits_and_gain(lower, upper, rate, gain, mode):
    # Invariant (oracle: the limits): on ẋ = u - x driven by u = gain·(r - x)-like
    # feedback, the applied input stays in [lower, upper] (4 ulps) and moves by at most
    # rate·dt per step (1e-12 absolute), whatever the limits, the rate and the gain.
    plant = NonlinearPlant(lambda x, u, w, th: np.array([u[0] - x[0]]), n_states=1,
                           n_inputs=1, n_disturbances=0, n_params=0, C1=[[1.0]])
    law = FixedGainLaw([[abs(gain), -gain]])
    scen = Scenario(0.5, lambda t: [3.0 * math.sin(7.0 * t)], x0=[0.0])
    limits = ActuatorLimits(lower=lower, upper=upper, rate=rate)
    opts = {} if mode == "continuous" else {"controller_update": "sampled"}
    res = simulate(plant, law, scen, dt=1e-2, actuator=limits, **opts)
    tol = 4 * np.spacing(max(abs(lower), abs(upper)))
    assert np.all(res.u_applied >= lower - tol) and np.all(res.u_applied <= upper + tol)
    if math.isfinite(rate):
        assert np.max(np.abs(np.diff(res.u_applied[:, 0]))) <= rate * 1e-2 + 1e-12
    assert 0.0 <= res.saturated_fraction <= 1.0
