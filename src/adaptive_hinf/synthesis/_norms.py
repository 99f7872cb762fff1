"""H∞ norm of stable LTI systems by the Boyd-Balakrishnan-Bruinsma-Steinbuch iteration,
batched over a stack of systems.

Kept inside the package so that certificates do not depend on the conic solver nor on an
optional library; the tests compare it with python-control's ``norm(sys, "inf")`` and with
the lower bound ``max σ_max(G(jω))`` on dense frequency grids.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from .._validation import FloatArray

__all__ = ["hinf_norm", "hinf_norm_batch", "is_hurwitz"]

#: Eigenvalues with ``|Re λ| <= _IMAG_TOL · max(1, max|λ|)`` count as imaginary. Tolerant on
#: purpose: a spurious one only adds a frequency where ``σ_max`` is evaluated (the result
#: stays a lower bound made of evaluations), a missed one stops the iteration too early.
_IMAG_TOL = 1e-6
#: Levels within this relative distance of ``‖D‖`` make ``γ²I - DᵀD`` nearly singular and
#: the Hamiltonian's eigenvalues inaccurate: such systems get a frequency sweep and the
#: inverse-free pencil (QZ) instead.
_NEAR_D = 1e-4
#: Rows per batched complex solve (bounds the memory of the frequency evaluations).
_CHUNK = 20_000


def is_hurwitz(A: FloatArray) -> bool:
    """All eigenvalues strictly in the open left half-plane."""
    return bool(np.all(np.linalg.eigvals(A).real < 0)) if A.size else True


def _sigma_max_batch(A: FloatArray, B: FloatArray, C: FloatArray, D: FloatArray,
                     sys_idx: np.ndarray, w: FloatArray) -> FloatArray:
    """``σ_max(C_k (jwI - A_k)⁻¹ B_k + D_k)`` for ``k = sys_idx[i]`` at ``w[i]``, in chunks."""
    n = A.shape[-1]
    out = np.empty(w.shape[0])
    eye = np.eye(n)
    for lo in range(0, w.shape[0], _CHUNK):
        k = sys_idx[lo:lo + _CHUNK]
        wk = w[lo:lo + _CHUNK]
        g = C[k] @ np.linalg.solve(1j * wk[:, None, None] * eye - A[k], B[k]) + D[k]
        out[lo:lo + _CHUNK] = _spectral_norm(g)
    return out


def _spectral_norm(g: np.ndarray) -> FloatArray:
    """``σ_max`` of a stack of complex matrices: the Euclidean norm for a row or a column,
    else the largest eigenvalue of the smaller Gram matrix (cheaper than an SVD, accurate
    to rounding relative to ``σ_max``)."""
    p, m = g.shape[-2:]
    if p == 1 or m == 1:
        return np.asarray(np.sqrt(np.sum(np.abs(g) ** 2, axis=(-2, -1))), dtype=np.float64)
    gh = np.conj(np.swapaxes(g, -1, -2))
    gram = gh @ g if m <= p else g @ gh
    return np.asarray(np.sqrt(np.maximum(np.linalg.eigvalsh(gram)[..., -1], 0.0)),
                      dtype=np.float64)


def _max_sigma_at(A: FloatArray, B: FloatArray, C: FloatArray, D: FloatArray,
                  sys_idx: np.ndarray, rows: np.ndarray, freqs: FloatArray, n_rows: int
                  ) -> FloatArray:
    """``max σ_max`` of system ``sys_idx[i]`` at ``freqs[i]``, gathered per output row
    ``rows[i]``, shape (n_rows,) (-inf where a row has no frequency)."""
    best = np.full(n_rows, -np.inf)
    if rows.size:
        np.maximum.at(best, rows, _sigma_max_batch(A, B, C, D, sys_idx, freqs))
    return best


def _sweep(poles: np.ndarray, dense: bool) -> FloatArray:
    """Frequencies of the first lower bound: 0, the poles' natural frequencies and
    imaginary parts, and (``dense``) a log sweep two decades beyond them, shape (P, F)."""
    mag = np.abs(poles)
    parts = [np.zeros((poles.shape[0], 1)), mag, np.abs(poles.imag)]
    if dense:
        pos = np.where(mag > 0, mag, np.nan)
        lo = np.nan_to_num(np.nanmin(pos, axis=1, initial=np.inf), posinf=1.0) / 100
        hi = np.nan_to_num(np.nanmax(pos, axis=1, initial=0.0), nan=1.0) * 100
        hi = np.maximum(hi, 10 * lo)
        parts.append(np.exp(np.linspace(np.log(lo), np.log(hi), 60, axis=1)))
    return np.concatenate(parts, axis=1)


def _hamiltonian_eigs(A: FloatArray, B: FloatArray, C: FloatArray, D: FloatArray,
                      gam: FloatArray) -> np.ndarray:
    """Eigenvalues of the Hamiltonian at levels ``gam`` (batched; needs ``γ > ‖D‖``)."""
    Dt = D.transpose(0, 2, 1)
    g2 = (gam**2)[:, None, None]
    r = g2 * np.eye(D.shape[2]) - Dt @ D
    s = g2 * np.eye(D.shape[1]) - D @ Dt
    ri = np.linalg.inv(r)
    a_h = A + B @ ri @ Dt @ C
    ham = np.block([
        [a_h, B @ ri @ B.transpose(0, 2, 1)],
        [-C.transpose(0, 2, 1) @ (g2 * np.linalg.inv(s)) @ C, -a_h.transpose(0, 2, 1)],
    ])
    return np.linalg.eigvals(ham)


def _pencil_eigs(A: FloatArray, B: FloatArray, C: FloatArray, D: FloatArray,
                 gamma: float) -> np.ndarray:
    r"""Finite eigenvalues of the inverse-free pencil whose imaginary eigenvalues ``jω`` are
    the frequencies where ``γ`` is a singular value of ``G(jω)``.

    ``s [x; p; u; y]`` with ``E = diag(I, I, 0, 0)`` and
    ``M = [[A, 0, B, 0], [0, -Aᵀ, 0, -Cᵀ], [C, 0, D, -γI], [0, Bᵀ, -γI, Dᵀ]]``; no
    ``(γ²I - DᵀD)⁻¹`` is formed, so it stays accurate for ``γ`` close to ``‖D‖``.
    """
    n, m = B.shape
    p = C.shape[0]
    M = np.zeros((2 * n + m + p,) * 2)
    M[:n, :n] = A
    M[:n, 2 * n:2 * n + m] = B
    M[n:2 * n, n:2 * n] = -A.T
    M[n:2 * n, 2 * n + m:] = -C.T
    M[2 * n + m:, :n] = C  # rows of the output equation
    M[2 * n + m:, 2 * n:2 * n + m] = D
    M[2 * n + m:, 2 * n + m:] = -gamma * np.eye(p)
    M[2 * n:2 * n + m, n:2 * n] = B.T  # rows of the adjoint input equation
    M[2 * n:2 * n + m, 2 * n:2 * n + m] = -gamma * np.eye(m)
    M[2 * n:2 * n + m, 2 * n + m:] = D.T
    E = np.zeros_like(M)
    E[:2 * n, :2 * n] = np.eye(2 * n)
    ev = sla.eigvals(M, E)
    return np.asarray(ev[np.isfinite(ev)])


def _crossings(ev: np.ndarray) -> FloatArray:
    """Sorted non-negative imaginary parts of the (nearly) imaginary eigenvalues ``ev``."""
    if ev.size == 0:
        return np.zeros(0)
    scale = max(1.0, float(np.max(np.abs(ev))))
    im = ev[(np.abs(ev.real) <= _IMAG_TOL * scale) & (ev.imag >= 0)].imag
    return np.sort(im)


def _crossings_batch(ev: np.ndarray) -> FloatArray:
    """:func:`_crossings` of each row of ``ev`` (P, k), padded with NaN, shape (P, k)."""
    scale = np.maximum(1.0, np.max(np.abs(ev), axis=1, initial=0.0))
    keep = (np.abs(ev.real) <= _IMAG_TOL * scale[:, None]) & (ev.imag >= 0)
    return np.sort(np.where(keep, ev.imag, np.nan), axis=1)


def _probe_points(crossings: FloatArray) -> tuple[np.ndarray, FloatArray, np.ndarray]:
    """Midpoints of consecutive crossings (or the tangency point) per row.

    ``crossings`` is sorted per row and NaN-padded (P, k). Returns ``rows, freqs`` of the
    points and ``count`` (crossings per row).
    """
    count = np.sum(~np.isnan(crossings), axis=1)
    mids = 0.5 * (crossings[:, :-1] + crossings[:, 1:])
    rows, cols = np.nonzero(~np.isnan(mids))
    tang = np.nonzero(count == 1)[0]
    return (np.concatenate([rows, tang]).astype(int),
            np.concatenate([mids[rows, cols], crossings[tang, 0]]), count)


def _iterate(A: FloatArray, B: FloatArray, C: FloatArray, D: FloatArray, lb: FloatArray,
             pencil: np.ndarray, rtol: float, max_iter: int) -> FloatArray:
    """Bruinsma-Steinbuch iteration from the lower bounds ``lb`` (one per system).

    ``pencil[k]`` selects the inverse-free pencil for system ``k`` (level near ``‖D_k‖``),
    else the batched Hamiltonian.
    """
    out = lb.copy()
    active = np.nonzero(lb > 0)[0]
    for _ in range(max_iter):
        if active.size == 0:
            break
        gam = (1 + 2 * rtol) * out[active]
        ham = ~pencil[active]
        n_ev = 2 * A.shape[-1]
        crossings = np.full((active.size, n_ev), np.nan)
        if np.any(ham):
            k = active[ham]
            crossings[ham] = _crossings_batch(_hamiltonian_eigs(A[k], B[k], C[k], D[k],
                                                                gam[ham]))
        for r in np.nonzero(~ham)[0]:
            k = active[r]
            c = _crossings(_pencil_eigs(A[k], B[k], C[k], D[k], float(gam[r])))[:n_ev]
            crossings[r, :c.size] = c
        rows, freqs, count = _probe_points(crossings)
        new = _max_sigma_at(A, B, C, D, active[rows], rows, freqs, active.size)
        grow = (count >= 2) & (new > out[active] * (1 + rtol))
        out[active] = np.maximum(out[active], new)
        active = active[grow]
    return out


def hinf_norm_batch(
    A: FloatArray, B: FloatArray, C: FloatArray, D: FloatArray, *, rtol: float = 1e-10,
    max_iter: int = 100,
) -> FloatArray:
    """H∞ norms ``sup_w σ_max(C_k (jwI - A_k)⁻¹ B_k + D_k)`` of a stack of systems.

    Parameters
    ----------
    A, B, C : ndarray, shapes (P, n, n), (P, n, m), (P, p, n)
    D : ndarray, shape (p, m) or (P, p, m)
    rtol : float
        Relative accuracy of the returned values (lower bounds within ``rtol``).
    max_iter : int

    Returns
    -------
    ndarray, shape (P,)
        The norms; ``inf`` where ``A_k`` is not Hurwitz.

    Notes
    -----
    Two-step algorithm of Bruinsma & Steinbuch (1990): the imaginary-axis eigenvalues of the
    Hamiltonian at level ``γ`` give the frequency intervals where ``σ_max > γ``; the level is
    raised to the largest ``σ_max`` at their midpoints until none remain. Every returned
    value is an evaluation of ``σ_max`` (or ``‖D‖``, its limit at ``ω → ∞``), hence a lower
    bound. Robustness, as in SLICOT ``AB13DD``: the first level is the largest ``σ_max``
    at ``ω = 0``, at the poles' natural frequencies and imaginary parts (and, when that
    level is within ``1e-4`` of ``‖D‖``, on a log sweep two decades beyond the poles), the
    imaginary-axis test is tolerant, and levels near ``‖D‖``, where ``γ²I - DᵀD`` is nearly
    singular, use the inverse-free pencil (QZ) instead of the Hamiltonian.
    """
    A = np.asarray(A, dtype=np.float64)
    B = np.asarray(B, dtype=np.float64)
    C = np.asarray(C, dtype=np.float64)
    n_sys, n = A.shape[0], A.shape[-1]
    Dk = np.broadcast_to(np.asarray(D, dtype=np.float64),
                         (n_sys, C.shape[-2], B.shape[-1]))
    out = np.full(n_sys, np.inf)
    if n_sys == 0:
        return out
    d_norm = (np.linalg.norm(Dk, 2, axis=(-2, -1)) if Dk.size else np.zeros(n_sys))
    if n == 0 or B.shape[-1] == 0 or C.shape[-2] == 0:
        out[:] = d_norm
        return out
    poles = np.linalg.eigvals(A)
    idx = np.nonzero(np.all(poles.real < 0, axis=1))[0]
    if idx.size == 0:
        return out
    As, Bs, Cs, Ds = A[idx], B[idx], C[idx], np.ascontiguousarray(Dk[idx])
    freqs = _sweep(poles[idx], dense=False)
    rows = np.repeat(np.arange(idx.size), freqs.shape[1])
    lb = np.maximum(d_norm[idx],
                    _max_sigma_at(As, Bs, Cs, Ds, rows, rows, freqs.ravel(), idx.size))
    near = lb <= (1 + _NEAR_D) * d_norm[idx]
    if np.any(near):
        sub = np.nonzero(near)[0]
        fd = _sweep(poles[idx[sub]], dense=True)
        rows = np.repeat(sub, fd.shape[1])
        dense_lb = _max_sigma_at(As, Bs, Cs, Ds, rows, rows, fd.ravel(), idx.size)
        lb = np.maximum(lb, dense_lb)
    pencil = lb <= (1 + _NEAR_D) * d_norm[idx]
    out[idx] = _iterate(As, Bs, Cs, Ds, lb, pencil, rtol, max_iter)
    return out


def hinf_norm(
    A: FloatArray, B: FloatArray, C: FloatArray, D: FloatArray, *, rtol: float = 1e-10,
    max_iter: int = 100,
) -> float:
    """H∞ norm ``sup_w σ_max(C (jwI - A)⁻¹ B + D)`` of a continuous-time system.

    Parameters
    ----------
    A, B, C, D : ndarray
        State-space matrices, shapes (n, n), (n, m), (p, n), (p, m).
    rtol : float
        Relative accuracy of the returned value (a lower bound within ``rtol``).
    max_iter : int

    Returns
    -------
    float
        The norm, or ``inf`` if ``A`` is not Hurwitz.

    Notes
    -----
    :func:`hinf_norm_batch` on a stack of one (the same algorithm and safeguards).

    Examples
    --------
    >>> import numpy as np
    >>> round(hinf_norm(np.array([[-1.0]]), np.array([[1.0]]), np.array([[2.0]]),
    ...                 np.array([[0.0]])), 12)
    2.0
    """
    A = np.asarray(A, dtype=np.float64)
    B = np.asarray(B, dtype=np.float64)
    C = np.asarray(C, dtype=np.float64)
    D = np.asarray(D, dtype=np.float64)
    return float(hinf_norm_batch(A[None], B[None], C[None], D[None], rtol=rtol,
                                 max_iter=max_iter)[0])
