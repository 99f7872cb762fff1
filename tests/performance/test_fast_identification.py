"""The two back-ends of FogelHuangIdentifier.fit: the compiled loop against the template."""

from __future__ import annotations

import numpy as np
import pytest

from adaptive_hinf import ParameterError
from adaptive_hinf.identification import (
    FogelHuangIdentifier,
    IdentificationStatus,
    OBEOptions,
    SampleStatus,
)
from adaptive_hinf.identification._fogel_huang import HAVE_NUMBA

needs_numba = pytest.mark.skipif(not HAVE_NUMBA, reason="numba is not installed")


def _compare(a, b) -> None:
    """Oracle: the NumPy template on the same data; the same recursion in the same order,
    so every field agrees to round-off (centres 1e-12, shapes 1e-10 relative or 1e-12 of
    their largest entry) and the
    statuses, counts and messages exactly."""
    assert a.status is b.status and a.message == b.message
    assert a.failed_sample == b.failed_sample and a.method == b.method
    np.testing.assert_array_equal(a.sample_status, b.sample_status)
    np.testing.assert_allclose(a.center, b.center, atol=1e-12)
    scale = float(np.max(np.abs(b.shape)))
    np.testing.assert_allclose(a.shape, b.shape, rtol=1e-10, atol=1e-12 * scale)
    np.testing.assert_allclose(a.log_volumes, b.log_volumes, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(a.running_intervals, b.running_intervals, atol=1e-10)
    assert a.unexcited_directions.shape == b.unexcited_directions.shape
    if b.centers is None:
        assert a.centers is None and a.shapes is None
    else:
        np.testing.assert_allclose(a.centers, b.centers, atol=1e-12)
        hist = float(np.max(np.abs(b.shapes)))  # the prior's scale dominates the history
        np.testing.assert_allclose(a.shapes, b.shapes, rtol=1e-10, atol=1e-12 * hist)


@needs_numba
@pytest.mark.parametrize("keep_history", [True, False])
@pytest.mark.parametrize(("N", "seed"), [(2, 0), (3, 1), (6, 2), (10, 3)])
def test_numba_backend_equals_numpy_backend(N, seed, keep_history):
    rng = np.random.default_rng(seed)
    theta = rng.standard_normal(N)
    Phi = rng.standard_normal((400, N))
    y = Phi @ theta + rng.uniform(-0.1, 0.1, 400)
    P0 = 50.0 * np.eye(N)
    opts = OBEOptions(keep_history=keep_history)
    fast = FogelHuangIdentifier(np.zeros(N), P0, backend="numba", options=opts)
    slow = FogelHuangIdentifier(np.zeros(N), P0, backend="numpy", options=opts)
    _compare(fast.fit(Phi, y, 0.1), slow.fit(Phi, y, 0.1))
    assert fast.result().contains(theta)  # soundness: the true parameter stays inside


@needs_numba
@pytest.mark.parametrize("on_empty", ["stop", "skip"])
def test_backends_agree_on_an_empty_intersection(on_empty):
    # Oracle: the template's handling of a sample that contradicts the noise bound.
    rng = np.random.default_rng(5)
    Phi = rng.standard_normal((60, 3))
    y = Phi @ np.ones(3) + rng.uniform(-0.05, 0.05, 60)
    y[30] += 100.0  # an outlier far outside every strip
    opts = OBEOptions(on_empty=on_empty)
    res = {b: FogelHuangIdentifier(np.zeros(3), 10.0 * np.eye(3), backend=b,
                                   options=opts).fit(Phi, y, 0.05)
           for b in ("numba", "numpy")}
    _compare(res["numba"], res["numpy"])
    assert res["numba"].status is IdentificationStatus.EMPTY_INTERSECTION
    assert res["numba"].sample_status[30] == SampleStatus.EMPTY
    if on_empty == "stop":
        assert np.all(res["numba"].sample_status[31:] == SampleStatus.NOT_PROCESSED)


@needs_numba
def test_fit_continues_after_update_and_a_second_fit():
    """Template state carried across calls: update(), then two fits, on both back-ends."""
    rng = np.random.default_rng(9)
    Phi = rng.standard_normal((90, 4))
    y = Phi @ rng.standard_normal(4) + rng.uniform(-0.1, 0.1, 90)
    out = {}
    for b in ("numba", "numpy"):
        ident = FogelHuangIdentifier(np.zeros(4), 20.0 * np.eye(4), backend=b)
        ident.update(Phi[0], y[0], 0.1)
        ident.fit(Phi[1:40], y[1:40], 0.1)
        out[b] = ident.fit(Phi[40:], y[40:], 0.1)
    _compare(out["numba"], out["numpy"])


def test_backend_choice_and_refusals():
    auto = FogelHuangIdentifier(np.zeros(3), np.eye(3))
    assert auto.backend == ("numba" if HAVE_NUMBA else "numpy")
    assert FogelHuangIdentifier(np.zeros(3), np.eye(3), criterion="trace").backend == "numpy"
    assert FogelHuangIdentifier([0.0], [[1.0]]).backend == "numpy"  # m = 1: intervals
    with pytest.raises(ParameterError, match="minimum-volume"):
        FogelHuangIdentifier(np.zeros(3), np.eye(3), criterion="trace", backend="numba")
    with pytest.raises(ParameterError, match="backend must be one of"):
        FogelHuangIdentifier(np.zeros(3), np.eye(3), backend="fast")  # type: ignore[arg-type]
