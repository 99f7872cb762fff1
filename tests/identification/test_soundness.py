"""Soundness and monotonicity of the OBE identifiers over random systems (hypothesis).

Oracles: the true parameter (noise drawn within its bound, including at the bound); the
exact membership polytope from HiGHS LPs (its bound-attaining vertices, random vertices
and convex mixtures, all inside the prior box and hence the prior ellipsoid). Tolerance on
the normalised radius: 1 + 1e-7 (true θ) or 1 + 1e-6 (LP points; HiGHS feasibility is 1e-7
absolute), plus 100·eps·max_j<=k cond(S_j): the round-off of a dense shape matrix is
eps·cond relative across its thin directions and, once made, persists. It matters for
Dasgupta-Huang with noise at its bound, which drives θ to within 1e-8 of the boundary
while cond(S) reaches 1e12 (an mpmath replay at 50 digits keeps θ inside; see
docs/identification.md).
"""


from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from obe_helpers import METHODS, make_identifier, random_problem

from adaptive_hinf.identification import (
    ExactPolytopeIdentifier,
    FogelHuangIdentifier,
    IdentificationStatus,
    SampleStatus,
)

BOX = 5.0


def _radius_tols(shapes, base):
    conds = np.maximum.accumulate([np.linalg.cond(S) for S in shapes])
    return base + 100.0 * np.finfo(float).eps * conds


@pytest.mark.parametrize("method", METHODS)
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31), m=st.integers(1, 5), n=st.integers(1, 120),
       at_bound=st.booleans(), per_sample=st.booleans())
# fewer samples than parameters, the centre not a witness: the consistency check refused it
# with smallest_noise_bound's DimensionError (found by hypothesis)
@example(seed=268, m=5, n=3, at_bound=False, per_sample=True)
def test_true_parameter_in_every_ellipsoid(method, seed, m, n, at_bound, per_sample):
    rng = np.random.default_rng(seed)
    theta, Phi, y, g = random_problem(rng, m, n, at_bound=at_bound, per_sample=per_sample)
    lo, hi = -BOX * np.ones(m), BOX * np.ones(m)
    res = make_identifier(method, lo, hi).fit(Phi, y, g)
    assert res.status in (IdentificationStatus.SUCCESS, IdentificationStatus.RANK_DEFICIENT)
    assert res.centers is not None and res.shapes is not None
    tols = _radius_tols(res.shapes, 1e-7)
    for c, S, tol in zip(res.centers, res.shapes, tols, strict=True):
        d = theta - c
        assert np.sqrt(d @ np.linalg.solve(S, d)) <= 1.0 + tol


@pytest.mark.parametrize("method", METHODS)
@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31), m=st.integers(2, 4), n=st.integers(3, 60))
def test_every_consistent_parameter_in_the_ellipsoid(method, seed, m, n):
    # The polytope of the first k samples ∩ the prior box lies in the k-th ellipsoid.
    rng = np.random.default_rng(seed)
    _, Phi, y, g = random_problem(rng, m, n, at_bound=bool(seed % 2))
    lo, hi = -BOX * np.ones(m), BOX * np.ones(m)
    res = make_identifier(method, lo, hi).fit(Phi, y, g)
    assert res.centers is not None and res.shapes is not None
    tols = _radius_tols(res.shapes, 1e-6)
    for k in sorted({1, n // 2, n}):
        poly = ExactPolytopeIdentifier(lo, hi).fit(Phi[:k], y[:k], g[:k])
        assert poly.success
        pts = poly.feasible_points(rng, 4 * m + 10)
        c, S = res.centers[k], res.shapes[k]
        radii = [np.sqrt((p - c) @ np.linalg.solve(S, p - c)) for p in pts]
        assert max(radii) <= 1.0 + tols[k]
        # Consequently the projected intervals contain the exact ones.
        h = np.sqrt(np.diag(S))
        slack = tols[k] * h
        assert np.all(c - h <= poly.lower + slack) and np.all(c + h >= poly.upper - slack)
    # The running intersection of the projections is a valid bound too, at the end.
    run = res.running_intervals
    slack = tols[-1] * np.sqrt(np.diag(res.shape))
    assert np.all(run[:, 0] <= poly.lower + slack) and np.all(run[:, 1] >= poly.upper - slack)
    assert np.all(run[:, 0] >= res.intervals[:, 0] - 1e-12)
    assert np.all(run[:, 1] <= res.intervals[:, 1] + 1e-12)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31), m=st.integers(1, 6), n=st.integers(1, 200))
def test_min_volume_never_increases(seed, m, n):
    rng = np.random.default_rng(seed)
    _, Phi, y, g = random_problem(rng, m, n)
    res = make_identifier("fh-volume", -BOX * np.ones(m), BOX * np.ones(m)).fit(Phi, y, g)
    assert np.all(np.diff(res.log_volumes) <= 1e-12 * np.maximum(1.0, np.abs(res.log_volumes[1:])))
    # The tracked log-volume agrees with a dense recomputation (oracle: slogdet, abs 1e-8).
    from adaptive_hinf.identification._result import ellipsoid_log_volume
    assert res.log_volumes[-1] == pytest.approx(ellipsoid_log_volume(res.shape), abs=1e-8)


@pytest.mark.parametrize("criterion", ["volume", "trace"])
def test_scalar_case_is_the_exact_interval(criterion, rng):
    # Oracle: for m = 1 the exact set is an interval; the LP returns its ends (atol 1e-9).
    theta, Phi, y, g = random_problem(rng, 1, 40)
    res = FogelHuangIdentifier.from_box([-BOX], [BOX], criterion=criterion).fit(Phi, y, g)
    poly = ExactPolytopeIdentifier([-BOX], [BOX]).fit(Phi, y, g)
    np.testing.assert_allclose(res.intervals, poly.intervals, atol=1e-9)
    assert res.contains(theta)


@pytest.mark.parametrize("method", METHODS)
def test_streaming_equals_batch(method, rng):
    # Oracle: the same code path (fit's NumPy backend is a loop over update's step);
    # bitwise equality of centre and shape. The compiled backend is compared to it in
    # tests/performance/test_fast_identification.py (round-off).
    _, Phi, y, g = random_problem(rng, 3, 80)
    lo, hi = -BOX * np.ones(3), BOX * np.ones(3)
    kw = {} if method == "dh" else {"backend": "numpy"}
    batch = make_identifier(method, lo, hi, **kw).fit(Phi, y, g)
    stream = make_identifier(method, lo, hi)
    statuses = [stream.update(Phi[k], y[k], g[k]) for k in range(80)]
    res = stream.result()
    np.testing.assert_array_equal(res.center, batch.center)
    np.testing.assert_array_equal(res.shape, batch.shape)
    np.testing.assert_array_equal(res.sample_status, [int(s) for s in statuses])


@pytest.mark.parametrize("method", METHODS)
def test_shrinks_and_counts_uninformative_samples(method, rng):
    _, Phi, y, g = random_problem(rng, 3, 400)
    lo, hi = -BOX * np.ones(3), BOX * np.ones(3)
    res = make_identifier(method, lo, hi).fit(Phi, y, g)
    assert res.success
    assert res.n_updates + res.n_uninformative == res.n_samples
    assert res.n_uninformative > 0  # selective updating skips most late samples
    assert np.all(res.half_widths < 0.1 * BOX)
    assert res.used.sum() == res.n_updates
    # Repeating a sample adds no information for the minimum-volume criterion: the
    # current ellipsoid is already the stationary point for that strip, so c = 0 in exact
    # arithmetic (round-off picks its sign) and the volume may change by round-off only.
    if method == "fh-volume":
        ident = make_identifier(method, lo, hi)
        ident.fit(Phi, y, g)
        k = int(np.flatnonzero(res.used)[-1])
        before = ident.result().log_volumes[-1]
        status = ident.update(Phi[k], y[k], g[k])
        assert status in (SampleStatus.UNINFORMATIVE, SampleStatus.UPDATED)
        assert abs(ident.result().log_volumes[-1] - before) <= 1e-9
