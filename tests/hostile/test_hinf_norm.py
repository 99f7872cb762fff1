"""Property test of ``hinf_norm`` / ``hinf_norm_batch`` on hostile systems (issue 10 item 10).

10,000 seeded random stable systems with a feed-through ``D ≠ 0``, nearly-undamped pole
pairs (damping 1e-5 .. 1e-2), non-square shapes (1..3 inputs, 1..3 outputs, 1..6
states) and dynamic parts from negligible to dominant against ``‖D‖`` (the regime in which
the old iteration stopped at ``‖D‖``).

Oracles and tolerances:

- Lower bound: ``max σ_max(G(jω))`` over a dense frequency grid (120 log-spaced points
  over six decades around the poles, plus every pole's natural frequency and imaginary
  part) is a guaranteed lower bound on the norm; ``hinf_norm`` must be ``>= (1 - 1e-7)``
  times it. The slack is the rounding of ``σ_max`` evaluated at a resonance of damping
  down to 1e-5 by two different routes (LU solve here, eigendecomposition in the oracle):
  relative differences of 1e-9..4e-9 were seen there, and the old defect was 1e-3..3e-2.
- Upper check (independent code, SciPy's Riccati solver): at ``γ = (1 + 1e-4) hinf_norm``
  the H∞ Riccati equation of the bounded-real lemma has a stabilising solution, which
  proves ``‖G‖∞ < γ``: the result does not underestimate by more than 1e-4 (the defect was
  up to 3 %). Checked on every 100th system of each shape, the SciPy call being per system.
- ``hinf_norm`` (scalar) agrees with ``hinf_norm_batch`` exactly (the same code path).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla

from adaptive_hinf.synthesis import hinf_norm
from adaptive_hinf.synthesis._norms import hinf_norm_batch

N_SYSTEMS = 10_000
LOWER_RTOL = 1e-7
UPPER_MARGIN = 1e-4


def _random_a(rng: np.random.Generator, count: int, n: int) -> np.ndarray:
    """Stable normal A, shape (count, n, n): 2x2 blocks that are lightly damped pairs (70 %)
    or two real poles, one more real pole when n is odd, rotated by an orthogonal Q."""
    a = np.zeros((count, n, n))
    for b in range(0, n - 1, 2):
        wn = 10 ** rng.uniform(-1.5, 2.5, count)
        light = rng.random(count) < 0.6
        zeta = np.where(light, 10 ** rng.uniform(-5, -2, count), rng.uniform(0.05, 1, count))
        pair = rng.random(count) < 0.7
        sig, wd = -zeta * wn, wn * np.sqrt(1 - zeta**2)
        r1, r2 = -(10 ** rng.uniform(-1.5, 2.5, (2, count)))
        a[:, b, b] = np.where(pair, sig, r1)
        a[:, b + 1, b + 1] = np.where(pair, sig, r2)
        a[:, b, b + 1] = np.where(pair, wd, 0.0)
        a[:, b + 1, b] = np.where(pair, -wd, 0.0)
    if n % 2:
        a[:, -1, -1] = -(10 ** rng.uniform(-1.5, 2.5, count))
    q, _ = np.linalg.qr(rng.standard_normal((count, n, n)))
    return q @ a @ q.transpose(0, 2, 1)


def _systems(seed: int) -> list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
    """Groups of same-shape systems (stacked), ``N_SYSTEMS`` in all."""
    rng = np.random.default_rng(seed)
    groups = []
    shapes = [(n, m, p) for n in range(1, 7) for m in range(1, 4) for p in range(1, 4)]
    per = N_SYSTEMS // len(shapes)
    for i, (n, m, p) in enumerate(shapes):
        count = per if i < len(shapes) - 1 else N_SYSTEMS - per * (len(shapes) - 1)
        A = _random_a(rng, count, n)
        B = rng.standard_normal((count, n, m))
        C = rng.standard_normal((count, p, n))
        D = rng.standard_normal((count, p, m))
        # dynamic part from negligible to dominant relative to D (B scaled by 10^U(-4, 1)),
        # so that lightly damped resonant peaks land just above ‖D‖ as well as far above
        B *= (10 ** rng.uniform(-4, 1, count))[:, None, None]
        groups.append((A, B, C, D))
    return groups


def _grid_lower_bound(A, B, C, D) -> np.ndarray:
    """``max σ_max(G(jω))`` on the grid, from the unitary eigendecomposition of the normal
    ``A`` (exact up to rounding, and independent of the code under test)."""
    lam, V = np.linalg.eig(A)
    CV = C @ V
    VB = np.conj(V.transpose(0, 2, 1)) @ B
    mag = np.abs(lam)
    lo, hi = mag.min(axis=1) / 1e3, mag.max(axis=1) * 1e3
    t = np.linspace(0.0, 1.0, 120)
    grid = np.exp(np.log(lo)[:, None] + t * np.log(hi / lo)[:, None])
    freqs = np.concatenate([np.zeros((A.shape[0], 1)), grid, mag, np.abs(lam.imag)], axis=1)
    res = 1.0 / (1j * freqs[:, :, None] - lam[:, None, :])  # (P, F, n)
    G = (CV[:, None] * res[:, :, None, :]) @ VB[:, None] + D[:, None]
    gram = np.conj(np.swapaxes(G, -1, -2)) @ G  # (P, F, m, m): σ_max² = λ_max
    return np.sqrt(np.linalg.eigvalsh(gram)[..., -1].max(axis=1))


def _riccati_proves_below(A, B, C, D, gamma) -> bool:
    """Bounded-real lemma: a stabilising solution of
    ``AᵀX + XA + CᵀC + (XB + CᵀD) R⁻¹ (BᵀX + DᵀC) = 0``, ``R = γ²I - DᵀD ≻ 0``,
    exists iff ``‖G‖∞ < γ`` (A Hurwitz)."""
    R = gamma**2 * np.eye(B.shape[1]) - D.T @ D
    if np.linalg.eigvalsh(R)[0] <= 0:
        return False
    try:
        X = sla.solve_continuous_are(A, B, C.T @ C, -R, s=C.T @ D)
    except (np.linalg.LinAlgError, ValueError):
        return False
    closed = A + B @ np.linalg.solve(R, B.T @ X + D.T @ C)
    return bool(np.all(np.linalg.eigvals(closed).real < 0))


@pytest.fixture(scope="module")
def results():
    out = []
    for A, B, C, D in _systems(2026):
        out.append((A, B, C, D, hinf_norm_batch(A, B, C, D), _grid_lower_bound(A, B, C, D)))
    return out


def test_never_below_the_grid_lower_bound(results):
    total = 0
    for _, _, _, _, norm, lower in results:
        total += norm.size
        assert np.all(np.isfinite(norm))
        bad = norm < lower * (1 - LOWER_RTOL)
        assert not np.any(bad), (norm[bad], lower[bad])
    assert total == N_SYSTEMS


def test_riccati_proves_no_underestimate(results):
    checked = 0
    for A, B, C, D, norm, _ in results:
        for k in range(0, norm.size, 100):
            assert _riccati_proves_below(A[k], B[k], C[k], D[k], norm[k] * (1 + UPPER_MARGIN)), (
                A[k], B[k], C[k], D[k], norm[k])
            checked += 1
    assert checked >= 100


def test_dense_grid_is_nearly_attained_on_the_regime_of_the_old_defect(results):
    # Where the dynamic part barely rises above ‖D‖ the result must still be the peak, not
    # ‖D‖: compare with the grid bound on those systems (the grid includes the resonances).
    near = 0
    for _, _, _, D, norm, lower in results:
        dn = np.linalg.norm(D, 2, axis=(-2, -1))
        sel = (lower > dn * (1 + 1e-6)) & (lower < dn * 1.05)
        near += int(sel.sum())
        assert np.all(norm[sel] > dn[sel])
    assert near > 50


def test_scalar_equals_batch(results):
    A, B, C, D, norm, _ = results[-1]
    for k in range(5):
        assert hinf_norm(A[k], B[k], C[k], D[k]) == norm[k]
