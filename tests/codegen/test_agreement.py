"""The generated C step against ``SampledController.step`` on long random input sequences.

Oracle: :meth:`adaptive_hinf.control.SampledController.step` run on the same samples
(an independent implementation of the same algebra, in NumPy). Tolerances:

* ``double``: every input, every ``θ̂`` entry and every integral within
  ``1e-12 + 1e-12·|value|`` (absolute plus relative); the C code follows the Python
  order of operations, so only BLAS's summation order and fused operations differ.
* ``float``: the inputs within ``1e-5`` relative to the run's peak ``max_k |u_k|``
  (a pointwise relative error is meaningless where ``u`` crosses zero by cancellation);
  the inputs are rounded to ``float`` before both runs so that only the arithmetic
  differs.

Every configured feature is exercised: adaptive and fixed-gain laws, both integral
rules, no actuator, position + rate limits with back-calculation, position limits with
conditional integration, trims, a SISO (the paper's) and a MIMO plant with a full ``Σ``;
the test checks that saturation actually occurred where limits are configured.
"""

from __future__ import annotations

import numpy as np
import pytest

from adaptive_hinf.control import AntiWindup, SampledController
from adaptive_hinf.plants import ActuatorLimits

STEPS = 5000
DOUBLE_TOL = 1e-12
FLOAT_PEAK_RTOL = 1e-5

# (id, actuator limits per plant or None, anti-windup)
ACTUATORS = {
    "free": (None, None),
    "position+rate, back-calculation": (
        {"paper": ActuatorLimits(-3.0, 4.0, rate=200.0),
         "mimo": ActuatorLimits(-1.5, 1.5, rate=100.0)}, AntiWindup("back_calculation")),
    "position, conditional": (
        {"paper": ActuatorLimits(-3.0, 4.0), "mimo": ActuatorLimits(-1.5, 1.5)},
        AntiWindup("conditional")),
}


def make_controller(laws, plant: str, kind: str, rule: str, actuator: str
                    ) -> SampledController:
    if plant == "paper":
        law, c1 = laws["paper_law"](kind), np.array([[1.0, 0.0]])
    else:
        law, c1 = laws["mimo_law"](kind)
    limits, aw = ACTUATORS[actuator]
    m = law.n_inputs
    return SampledController(
        law, 0.01, C1=c1, integral_rule=rule,
        actuator=None if limits is None else limits[plant], anti_windup=aw,
        u_trim=None if limits is None else np.linspace(0.2, 0.5, m),
        x_trim=np.linspace(-0.1, 0.1, c1.shape[1]))


def random_sequence(seed: int, steps: int, n: int, p: int, *, single: bool
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Random states and references; a few exact zeros and NaNs (refused by both)."""
    rng = np.random.default_rng(seed)
    xs = 0.3 * rng.standard_normal((steps, n))
    rs = 0.3 * rng.standard_normal((steps, p))
    xs[0] = 0.0  # x̄ = 0 at the first sample (integral 0): the hold rule's x̄ = 0 case
    rs[0] = 0.0
    bad = rng.choice(np.arange(1, steps), size=5, replace=False)
    xs[bad[:3], 0] = np.nan
    rs[bad[3:], -1] = np.inf
    if single:
        xs = xs.astype(np.float32).astype(np.float64)
        rs = rs.astype(np.float32).astype(np.float64)
    return xs, rs


def _assert_close(c, py, tol, what):
    err = np.abs(c - py)
    bound = tol + tol * np.abs(py)
    worst = np.unravel_index(np.argmax(err - bound), err.shape) if err.size else ()
    assert np.all(err <= bound), (
        f"{what}: |C - Python| = {err[worst]:.3g} at {worst} exceeds {bound[worst]:.3g}")


CASES = [(plant, kind, rule, act)
         for plant in ("paper", "mimo")
         for kind in ("adaptive", "fixed")
         for rule in ("forward_euler", "trapezoid")
         for act in ACTUATORS]

#: The fast tier's cases: together they use every feature (both plants, both laws, both
#: rules, each actuator setting) in each precision. The other cases are the slow tier: each
#: compiles the C and runs 5000 samples through the Python reference.
FAST = {"double": {("paper", "adaptive", "trapezoid", "position+rate, back-calculation"),
                   ("mimo", "adaptive", "forward_euler", "position, conditional"),
                   ("mimo", "fixed", "trapezoid", "free")},
        "float": {("paper", "adaptive", "forward_euler", "free"),
                  ("mimo", "adaptive", "trapezoid", "position+rate, back-calculation"),
                  ("mimo", "fixed", "forward_euler", "position, conditional")}}


def _cases(precision: str) -> list:
    return [pytest.param(c, id="-".join(c),
                         marks=() if c in FAST[precision] else pytest.mark.slow)
            for c in CASES]


def _run_both(laws, build_c, python_trace, case, precision):
    plant, kind, rule, act = case
    ctrl = make_controller(laws, plant, kind, rule, act)
    n, p = ctrl.C1.shape[1], ctrl.C1.shape[0]
    seed = 1000 * CASES.index(case) + (precision == "float")
    xs, rs = random_sequence(seed, STEPS, n, p, single=precision == "float")
    c_trace = build_c(ctrl, precision=precision).run(xs, rs)
    return ctrl, c_trace, python_trace(ctrl, xs, rs)


@pytest.mark.parametrize("case", _cases("double"))
def test_double_agrees_with_python_step(laws, build_c, python_trace, agreement_log, case):
    ctrl, c, py = _run_both(laws, build_c, python_trace, case, "double")
    agreement_log("double", c, py)
    np.testing.assert_array_equal(c.rc, py.rc)  # the same samples refused (NaN/inf)
    assert np.count_nonzero(py.rc) == 5
    ok = py.rc == 0
    _assert_close(c.u[ok], py.u[ok], DOUBLE_TOL, "u")
    _assert_close(c.theta, py.theta, DOUBLE_TOL, "theta_hat")
    _assert_close(c.integral, py.integral, DOUBLE_TOL, "integral")
    _assert_close(c.applied, py.applied, DOUBLE_TOL, "applied input")
    if ctrl.actuator is not None:  # the limits bind often enough to test anti-windup
        assert np.mean(np.any(py.applied[ok] != py.u[ok], axis=1)) > 0.05


@pytest.mark.parametrize("case", _cases("float"))
def test_float_agrees_with_python_step(laws, build_c, python_trace, agreement_log, case):
    _, c, py = _run_both(laws, build_c, python_trace, case, "float")
    agreement_log("float", c, py)
    np.testing.assert_array_equal(c.rc, py.rc)
    ok = py.rc == 0
    peak = np.max(np.abs(py.u[ok]))
    err = np.max(np.abs(c.u[ok] - py.u[ok]))
    assert err <= FLOAT_PEAK_RTOL * peak, f"max |Δu| = {err:.3g}, peak |u| = {peak:.3g}"


@pytest.mark.slow  # 50 000 samples through the Python reference
def test_float_over_a_long_run(laws, build_c, python_trace, agreement_log):
    # The float integral accumulates rounding with the number of samples (about linearly
    # here); after 50 000 samples (8 min at 100 Hz) u is still within 1e-5 of its peak.
    ctrl = make_controller(laws, "paper", "adaptive", "forward_euler", "free")
    xs, rs = random_sequence(5, 50_000, 2, 1, single=True)
    c, py = build_c(ctrl, precision="float").run(xs, rs), python_trace(ctrl, xs, rs)
    agreement_log("float, 50 000 samples", c, py)
    ok = py.rc == 0
    assert np.max(np.abs(c.u[ok] - py.u[ok])) <= FLOAT_PEAK_RTOL * np.max(np.abs(py.u[ok]))
