"""The smallest noise bound the data admit: an L∞ (Chebyshev) regression by linear programming.

``γ* = min_θ max_k |y_k − φ_kᵀθ| / w_k`` (``w_k > 0`` the relative weights of a per-sample
bound ``γ_k = γ w_k``). For ``γ < γ*`` the membership set ``{θ : |y_k − φ_kᵀθ| <= γ w_k}`` is
empty; at ``γ = γ*`` it is (generically) the single point ``θ*``; above, it has a volume.

The LP ``min t s.t. −t w_k <= y_k − φ_kᵀθ <= t w_k`` is solved by SciPy's HiGHS on a working
set of rows that grows by the most violated constraints (constraint generation): the
optimum of an L∞ fit is fixed by ``m + 1`` active rows, so a few rounds of small LPs
replace one LP with ``2n`` rows (64 s at ``n = 10⁶`` on the development machine). At exit
every row outside the working set satisfies its constraint within ``rtol``, so the
working-set optimum is the optimum of the full problem (to HiGHS's tolerance); the
reported ``γ*`` is the largest residual at the minimiser, a bound that point attains.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import linprog

from .._exceptions import DimensionError, NonFiniteError, ParameterError, SolverError
from .._validation import FloatArray, as_matrix, as_vector

__all__ = ["NoiseBound", "smallest_noise_bound"]


@dataclass(frozen=True, eq=False)
class NoiseBound:
    """The smallest admissible noise bound and the parameter that attains it.

    Attributes
    ----------
    gamma_star : float
        ``γ*``: the data admit a parameter for every ``γ >= γ*`` and none below.
    theta : ndarray, shape (m,)
        A minimiser ``θ*`` (the Chebyshev estimate).
    active : ndarray of int
        Samples whose residual reaches ``γ* w_k`` at ``θ*`` (within ``rtol``).
    rounds : int
        Constraint-generation rounds (LPs solved).
    """

    gamma_star: float
    theta: FloatArray
    active: np.ndarray
    rounds: int


def _lp(Phi: FloatArray, y: FloatArray, w: FloatArray) -> tuple[float, FloatArray]:
    m = Phi.shape[1]
    A = np.block([[Phi, -w[:, None]], [-Phi, -w[:, None]]])
    b = np.concatenate([y, -y])
    c = np.zeros(m + 1)
    c[-1] = 1.0
    res = linprog(c, A_ub=A, b_ub=b, bounds=[(None, None)] * m + [(0.0, None)],
                  method="highs", options={"primal_feasibility_tolerance": 1e-10,
                                           "dual_feasibility_tolerance": 1e-10})
    if res.status != 0:
        raise SolverError(f"HiGHS failed on the smallest-noise-bound LP (status "
                          f"{res.status}: {res.message}); try rescaling the regressors")
    return float(res.x[-1]), np.asarray(res.x[:m], dtype=np.float64)


def smallest_noise_bound(
    Phi: ArrayLike,
    y: ArrayLike,
    *,
    weights: ArrayLike | None = None,
    rtol: float = 1e-9,
    working_set: int = 2000,
    max_rounds: int = 100,
) -> NoiseBound:
    r"""Smallest ``γ`` for which ``{θ : |y_k − φ_kᵀθ| <= γ w_k, all k}`` is nonempty.

    Parameters
    ----------
    Phi : array_like, shape (n, m)
    y : array_like, shape (n,)
    weights : array_like, shape (n,), optional
        Positive relative bounds ``w_k`` (all ones by default).
    rtol : float
        A row counts as satisfied when ``|r_k| <= γ w_k (1 + rtol) + rtol·scale_k`` with
        ``scale_k = |y_k| + |φ_k|·|θ|`` (round-off of the residual).
    working_set : int
        Rows in the first LP (and at most that many added per round).
    max_rounds : int

    Returns
    -------
    NoiseBound

    Raises
    ------
    DimensionError, NonFiniteError, ParameterError
        For a bad shape, NaN/inf, non-positive weights or fewer rows than parameters.
    SolverError
        If HiGHS fails or the rounds do not converge.

    Examples
    --------
    >>> import numpy as np
    >>> nb = smallest_noise_bound(np.ones((3, 1)), [0.0, 1.0, 4.0])
    >>> round(nb.gamma_star, 9), nb.theta.round(9).tolist()
    (2.0, [2.0])
    """
    ph = as_matrix(Phi, "Phi")
    n, m = ph.shape
    yy = as_vector(y, "y", n)
    w = np.ones(n) if weights is None else as_vector(weights, "weights", n)
    if not (np.all(np.isfinite(ph)) and np.all(np.isfinite(yy)) and np.all(np.isfinite(w))):
        raise NonFiniteError("Phi, y and weights must be finite")
    if np.any(w <= 0):
        raise ParameterError("weights must be > 0")
    if n < m:
        raise DimensionError(f"the regression has {m} parameters but only {n} samples; "
                             "give at least as many samples as parameters")
    # Start: a spread of rows plus the largest |y| (likely active).
    k0 = min(n, max(working_set, 4 * (m + 1)))
    start = np.unique(np.concatenate([np.linspace(0, n - 1, k0).astype(np.int64),
                                      np.argsort(-np.abs(yy) / w)[: min(n, m + 1)]]))
    rows = start
    for rounds in range(1, max_rounds + 1):
        t, theta = _lp(ph[rows], yy[rows], w[rows])
        r = yy - ph @ theta
        scale = np.abs(yy) + np.abs(ph) @ np.abs(theta)
        excess = np.abs(r) - (t * w * (1.0 + rtol) + rtol * scale)
        bad = np.setdiff1d(np.flatnonzero(excess > 0), rows, assume_unique=True)
        if bad.size == 0:
            # Every row outside the working set holds; those inside hold to HiGHS's
            # tolerance. γ* is the largest residual at θ*: attained, so the set at γ* is
            # not empty (θ* is in it), and within round-off of the LP's optimum t.
            ratio = np.abs(r) / w
            g = float(np.max(ratio))
            active = np.flatnonzero(ratio >= g * (1.0 - 1e-7))
            return NoiseBound(gamma_star=g, theta=theta, active=active, rounds=rounds)
        add = bad[np.argsort(-excess[bad])[:working_set]]
        rows = np.union1d(rows, add)
    raise SolverError(f"the smallest-noise-bound LP did not converge in {max_rounds} rounds "
                      f"({rows.size} of {n} rows in the working set); raise max_rounds")


def is_consistent(Phi: FloatArray, y: FloatArray, gamma: FloatArray, theta: FloatArray,
                  *, rtol: float = 1e-9) -> bool:
    """Whether ``θ`` satisfies ``|y_k − φ_kᵀθ| <= γ_k`` for every row (a witness test)."""
    r = np.abs(y - Phi @ theta)
    scale = np.abs(y) + np.abs(Phi) @ np.abs(theta)
    return bool(np.all(r <= gamma * (1.0 + rtol) + rtol * scale))


def consistency_ratio(Phi: FloatArray, y: FloatArray, gamma: FloatArray,
                      witness: FloatArray | None = None) -> tuple[float, FloatArray | None]:
    """``γ*/γ`` for per-sample bounds ``γ_k`` (``<= 1``: the set is nonempty).

    A ``witness`` that satisfies every constraint proves consistency without an LP (the
    ratio is then reported as ``nan`` with the witness); otherwise the LP decides.
    """
    if Phi.shape[0] == 0:
        return math.nan, None
    if witness is not None and is_consistent(Phi, y, gamma, witness):
        return math.nan, witness
    if Phi.shape[0] < Phi.shape[1]:  # fewer samples than parameters so far: one small LP
        # (smallest_noise_bound refuses such a regression from a user; an identifier that
        # has seen only a few samples still asks whether they are consistent)
        t, theta = _lp(Phi, y, gamma)
        return t, theta
    nb = smallest_noise_bound(Phi, y, weights=gamma)
    return nb.gamma_star, nb.theta
