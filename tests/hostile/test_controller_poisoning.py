"""Issue 19, item 4: a controller that cannot be poisoned, in Python and in the generated C.

The second hostile round sent ``x = (1e308, 1e308)``, a finite but absurd measurement: the
C step returned u = NaN with ``AHINF_OK`` and ``SampledController.step`` returned
``[nan]``; afterwards ordinary measurements gave u = -4.7e307 for ever (the integral had
absorbed ``T_s·e ≈ -1e306``).

Oracle for every test here: a second controller that never saw the glitch. A refused
sample leaves the state untouched, so the controller that saw it must return, sample for
sample, *exactly* what the clean one returns (bit equality in Python; in C the same bits
too, both being the same generated code). ``reset`` / ``<name>_init`` must give the
outputs of a fresh controller.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from tests.codegen.conftest import CController, find_c_compiler, run_python

from adaptive_hinf import MeasurementError, NonFiniteError, ParameterError
from adaptive_hinf.control import AdaptiveLaw, SampledController
from adaptive_hinf.workflows import paper_design

#: The glitches: the issue's, a finite huge one that only the envelope catches, a spike
#: far outside the envelope, and NaN.
GLITCHES = {"1e308": [1e308, 1e308], "1e300": [1e300, 0.0], "spike": [900.0, -5.0],
            "nan": [math.nan, 0.0]}
ENVELOPE = [90.0, 500.0]  # |yaw angle| and |yaw rate| about the trim, deg and deg/s


@pytest.fixture(scope="module")
def design():
    return paper_design(gains="published")


def _controller(design, **options) -> SampledController:
    return SampledController(AdaptiveLaw.from_design(design), 0.01, C1=design.aug.plant.C1,
                             **options)


def _flight(n: int = 400, glitch_at: int = 150) -> tuple[np.ndarray, np.ndarray]:
    """A smooth measured trajectory and a step reference; the glitch goes in at glitch_at."""
    t = 0.01 * np.arange(n)
    xs = np.column_stack([18.0 * (1 - np.exp(-t / 0.4)), 40.0 * np.exp(-t / 0.4)])
    rs = np.full((n, 1), 20.0)
    return xs, rs


@pytest.mark.parametrize("glitch", list(GLITCHES))
def test_python_step_refuses_a_glitch_and_recovers(design, glitch):
    xs, rs = _flight()
    clean, hit = _controller(design, measurement_envelope=ENVELOPE), \
        _controller(design, measurement_envelope=ENVELOPE)
    for k in range(xs.shape[0]):
        if k == 150:
            before = (hit.integral, hit.theta_hat, hit.n_steps, hit.applied_input)
            expected = NonFiniteError if glitch == "nan" else MeasurementError
            with pytest.raises(expected):
                hit.step(GLITCHES[glitch], rs[k])
            after = (hit.integral, hit.theta_hat, hit.n_steps, hit.applied_input)
            for a, b in zip(before, after, strict=True):
                assert np.array_equal(a, b)  # untouched
        u_hit, u_clean = hit.step(xs[k], rs[k]), clean.step(xs[k], rs[k])
        assert np.all(np.isfinite(u_hit))
        assert np.array_equal(u_hit, u_clean)


def test_python_step_without_envelope_never_returns_nan(design):
    xs, rs = _flight()
    clean, hit = _controller(design), _controller(design)
    for k in range(xs.shape[0]):
        if k == 150:
            with pytest.raises(MeasurementError, match="overflows") as info:
                hit.step([1e308, 1e308], rs[k])
            assert info.value.reason == "overflow"
        assert np.array_equal(hit.step(xs[k], rs[k]), clean.step(xs[k], rs[k]))


def test_reset_recovers_from_an_accepted_absurd_sample(design):
    # Without an envelope 1e300 is finite all through the step and is accepted (the
    # integral absorbs -1e298): this is what the envelope is for. reset() recovers.
    xs, rs = _flight()
    ctrl = _controller(design)
    ctrl.step([1e300, 0.0], rs[0])
    assert abs(ctrl.step(xs[1], rs[1])[0]) > 1e200  # poisoned
    ctrl.reset()
    fresh = _controller(design)
    for k in range(50):
        assert np.array_equal(ctrl.step(xs[k], rs[k]), fresh.step(xs[k], rs[k]))


@pytest.mark.parametrize("value", [[0.0, 1.0], [-1.0, 1.0], [math.nan, 1.0], [1.0]])
def test_a_bad_envelope_is_refused(design, value):
    with pytest.raises((ParameterError, ValueError)):
        _controller(design, measurement_envelope=value)


@pytest.mark.parametrize("factor", [1e150, 1e300])
def test_a_law_from_extreme_but_finite_numbers_is_a_library_error(design, factor):
    with pytest.raises(ParameterError, match="rescale the design"):
        AdaptiveLaw(design.aug, design.ellipsoid, design.K0, design.K, design.P * factor)


@pytest.fixture(scope="module")
def cc():
    compiler = find_c_compiler()
    if compiler is None:
        pytest.skip("no C compiler (cc, gcc or clang) on PATH; .ci/run installs gcc")
    return compiler


@pytest.mark.parametrize("envelope", [ENVELOPE, None])
def test_c_step_refuses_a_glitch_and_recovers(design, tmp_path, cc, envelope):
    xs, rs = _flight()
    glitched = xs.copy()
    glitched[150] = GLITCHES["1e308"]
    glitched[250] = GLITCHES["nan"]
    if envelope is not None:
        glitched[200] = GLITCHES["1e300"]
        glitched[300] = GLITCHES["spike"]
    ctrl = _controller(design, measurement_envelope=envelope)
    c = CController(ctrl, tmp_path / "c", cc, name="yaw")
    got = c.run(glitched, rs)
    py = run_python(ctrl, glitched, rs)
    bad = np.array([150, 250] + ([200, 300] if envelope is not None else []))
    want_rc = {150: 2 if envelope is not None else 3, 250: 1, 200: 2, 300: 2}
    # the C step refuses the glitches with their codes, and only them; Python agrees
    assert np.array_equal(np.flatnonzero(got.rc), np.sort(bad))
    assert all(got.rc[k] == want_rc[k] for k in bad)
    assert np.array_equal(got.rc, py.rc)
    ok = got.rc == 0
    assert np.all(np.isfinite(got.u[ok]))
    # the oracle: the clean sequence without the glitched samples, in C
    clean = CController(ctrl, tmp_path / "clean", cc, name="yaw")
    want = clean.run(xs[ok], rs[ok])
    assert np.array_equal(got.u[ok], want.u)
    assert np.array_equal(got.theta[ok], want.theta)
    # and the Python step to the tolerance of docs/c-export.md (double)
    assert np.all(np.abs(got.u[ok] - py.u[ok]) <= 1e-12 + 1e-12 * np.abs(py.u[ok]))
