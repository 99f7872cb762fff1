"""Exact membership set: the polytope of parameters consistent with all the data.

``Θ_n = {θ ∈ [lower, upper] : |y_k − φ_kᵀθ| <= γ_k, k < n}``. Its per-parameter bounds are
``2m`` linear programs solved by SciPy's HiGHS. It is the reference the OBE identifiers are
validated against, and an identifier in its own right for small problems.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import linprog

from .._exceptions import DimensionError, ParameterError, SolverError
from .._validation import FloatArray, as_matrix, as_vector
from ._base import as_noise_bounds
from ._result import IdentificationStatus

__all__ = ["ExactPolytopeIdentifier", "PolytopeResult"]


@dataclass(frozen=True, eq=False)
class PolytopeResult:
    """Per-parameter bounds of the exact membership polytope.

    Attributes
    ----------
    lower, upper : ndarray, shape (m,)
        ``min θ_i`` and ``max θ_i`` over the polytope (NaN when it is empty).
    argmin, argmax : ndarray, shape (m, m)
        Row ``i``: a point of the polytope attaining ``lower[i]`` (``upper[i]``).
    status : IdentificationStatus
        ``SUCCESS`` or ``EMPTY_INTERSECTION`` (or ``NO_DATA``).
    message : str
    failed_sample : int or None
        First sample ``k`` such that samples ``0..k`` and the box have no common point.
    A_ub, b_ub : ndarray
        The polytope as ``A_ub θ <= b_ub`` (data rows only; the box is ``lower_box``,
        ``upper_box``).
    lower_box, upper_box : ndarray, shape (m,)
    parameter_names : tuple of str
    """

    lower: FloatArray
    upper: FloatArray
    argmin: FloatArray
    argmax: FloatArray
    status: IdentificationStatus
    message: str
    failed_sample: int | None
    A_ub: FloatArray
    b_ub: FloatArray
    lower_box: FloatArray
    upper_box: FloatArray
    parameter_names: tuple[str, ...]

    @property
    def success(self) -> bool:
        """Whether the polytope is nonempty."""
        return self.status is IdentificationStatus.SUCCESS

    @property
    def intervals(self) -> FloatArray:
        """``(lower, upper)`` per parameter, shape ``(m, 2)``."""
        return np.column_stack([self.lower, self.upper])

    @property
    def widths(self) -> FloatArray:
        """``upper − lower``, shape ``(m,)``."""
        return self.upper - self.lower

    def interval_of(self, direction: ArrayLike) -> tuple[float, float]:
        """Exact bounds of ``lᵀθ`` over the polytope (two LPs); NaN if it is empty."""
        l = as_vector(direction, "direction", self.lower_box.shape[0])
        if not self.success:
            return math.nan, math.nan
        _, x_lo = _solve(l, self.A_ub, self.b_ub, self.lower_box, self.upper_box)
        _, x_hi = _solve(-l, self.A_ub, self.b_ub, self.lower_box, self.upper_box)
        return float(l @ x_lo), float(l @ x_hi)

    def contains(self, theta: ArrayLike, *, atol: float = 1e-9) -> bool:
        """Whether ``θ`` satisfies every constraint (with an absolute tolerance)."""
        th = as_vector(theta, "theta", self.lower_box.shape[0])
        return bool(np.all(self.A_ub @ th <= self.b_ub + atol)
                    and np.all(th >= self.lower_box - atol)
                    and np.all(th <= self.upper_box + atol))

    def feasible_points(self, rng: np.random.Generator, size: int) -> FloatArray:
        """Points of the polytope: its bound-attaining vertices, random vertices, mixtures.

        Returns the ``2m`` points of ``argmin``/``argmax``, then vertices maximising random
        linear objectives, then random convex combinations of those, ``size`` rows in all
        (at least ``2m``). Empty polytope: shape ``(0, m)``.
        """
        m = self.lower_box.shape[0]
        if not self.success:
            return np.zeros((0, m))
        pts = [*self.argmin, *self.argmax]
        n_vert = max(0, (size - len(pts)) // 2)
        for _ in range(n_vert):
            c = np.asarray(rng.standard_normal(m), dtype=np.float64)
            pts.append(_solve(c, self.A_ub, self.b_ub, self.lower_box, self.upper_box)[1])
        base = np.asarray(pts)
        while len(pts) < size:
            w = rng.dirichlet(np.ones(min(3, base.shape[0])))
            idx = rng.choice(base.shape[0], size=w.shape[0], replace=False)
            pts.append(w @ base[idx])
        return np.asarray(pts, dtype=np.float64)


#: Above this many constraint rows an LP is solved by constraint generation.
_CG_ROWS = 20_000


def _solve(c: FloatArray, A: FloatArray, b: FloatArray, lo: FloatArray, hi: FloatArray
           ) -> tuple[int, FloatArray]:
    """``min cᵀθ`` over ``Aθ <= b`` and the box: ``(status, θ)``, status 2 if infeasible.

    With many rows, on a working set grown by the most violated rows: a subset that is
    infeasible proves the whole infeasible, and a subset optimum that violates no other
    row is the optimum of the whole (the same LP, to HiGHS's tolerance).
    """
    n = A.shape[0]
    if n <= _CG_ROWS:
        return _solve_all(c, A, b, lo, hi)
    rows = np.unique(np.linspace(0, n - 1, 4000).astype(np.int64))
    for _ in range(200):
        st, x = _solve_all(c, A[rows], b[rows], lo, hi)
        if st == 2:
            return st, x
        viol = A @ x - b
        tol = 1e-9 * (np.abs(b) + np.abs(A) @ np.abs(x) + 1.0)
        bad = np.setdiff1d(np.flatnonzero(viol > tol), rows, assume_unique=True)
        if bad.size == 0:
            return st, x
        rows = np.union1d(rows, bad[np.argsort(-viol[bad])[:4000]])
    raise SolverError("the membership LP did not converge by constraint generation in 200 "
                      "rounds; try rescaling the regressors")


def _solve_all(c: FloatArray, A: FloatArray, b: FloatArray, lo: FloatArray, hi: FloatArray
               ) -> tuple[int, FloatArray]:
    res = linprog(c, A_ub=A if A.size else None, b_ub=b if A.size else None,
                  bounds=list(zip(lo, hi, strict=True)), method="highs")
    if res.status == 2:
        return 2, np.full(lo.shape[0], np.nan)
    if res.status != 0:
        raise SolverError(f"HiGHS failed on the membership LP (status {res.status}: "
                          f"{res.message}); try rescaling the regressors")
    return 0, np.asarray(res.x, dtype=np.float64)


class ExactPolytopeIdentifier:
    r"""Exact set-membership identification by linear programming (SciPy HiGHS).

    Parameters
    ----------
    lower, upper : array_like, shape (m,)
        The prior box; the polytope is intersected with it (so it is bounded).
    parameter_names : sequence of str, optional

    Notes
    -----
    :meth:`update` only stores the constraint (``O(m)``); :meth:`result` solves ``2m``
    linear programs over all the samples so far, and if the polytope is empty finds the
    first contradicting sample by bisection over prefixes (``O(log n)`` more LPs).

    Examples
    --------
    >>> import numpy as np
    >>> ident = ExactPolytopeIdentifier([-10, -10], [10, 10])
    >>> Phi = np.array([[1.0, 0.0], [0.0, 1.0]])
    >>> res = ident.fit(Phi, [1.0, 2.0], 0.5)
    >>> res.intervals.round(6).tolist()
    [[0.5, 1.5], [1.5, 2.5]]
    """

    def __init__(self, lower: ArrayLike, upper: ArrayLike, *,
                 parameter_names: tuple[str, ...] | list[str] = ()) -> None:
        lo = as_vector(lower, "lower")
        hi = as_vector(upper, "upper", lo.shape[0])
        if np.any(hi <= lo):
            raise ParameterError(f"upper must exceed lower componentwise; got {lo}, {hi}")
        m = lo.shape[0]
        names = tuple(parameter_names)
        if names and len(names) != m:
            raise DimensionError(f"parameter_names must have {m} entries; got {len(names)}")
        self.parameter_names = names or tuple(f"theta{i + 1}" for i in range(m))
        self._lo, self._hi = lo, hi
        self._phi: list[FloatArray] = []
        self._y: list[float] = []
        self._g: list[float] = []

    @property
    def dim(self) -> int:
        """Number of parameters ``m``."""
        return int(self._lo.shape[0])

    def update(self, phi: ArrayLike, y: float, gamma: float) -> None:
        """Add the constraint ``|y − φᵀθ| <= γ`` of one sample."""
        self._phi.append(as_vector(phi, "phi", self.dim))
        self._y.append(float(as_vector(y, "y", 1)[0]))
        self._g.append(float(as_noise_bounds(gamma, 1)[0]))

    def fit(self, Phi: ArrayLike, y: ArrayLike, gamma: ArrayLike) -> PolytopeResult:
        """Add a batch of samples and return :meth:`result`."""
        ph = as_matrix(Phi, "Phi", (None, self.dim))
        yy = as_vector(y, "y", ph.shape[0])
        g = as_noise_bounds(gamma, ph.shape[0])
        for k in range(ph.shape[0]):
            self._phi.append(ph[k])
            self._y.append(float(yy[k]))
            self._g.append(float(g[k]))
        return self.result()

    def _constraints(self, n: int) -> tuple[FloatArray, FloatArray]:
        if n == 0:
            return np.zeros((0, self.dim)), np.zeros(0)
        Phi = np.asarray(self._phi[:n])
        y = np.asarray(self._y[:n])
        g = np.asarray(self._g[:n])
        return np.vstack([Phi, -Phi]), np.concatenate([y + g, g - y])

    def _feasible(self, n: int) -> bool:
        A, b = self._constraints(n)
        return _solve(np.zeros(self.dim), A, b, self._lo, self._hi)[0] == 0

    def result(self) -> PolytopeResult:
        """Solve the ``2m`` LPs over all the samples so far."""
        n, m = len(self._y), self.dim
        A, b = self._constraints(n)
        lower, upper = np.empty(m), np.empty(m)
        argmin, argmax = np.empty((m, m)), np.empty((m, m))
        failed: int | None = None
        status, message = IdentificationStatus.SUCCESS, f"{n} samples, polytope nonempty"
        for i in range(m):
            c = np.zeros(m)
            c[i] = 1.0
            st_lo, x_lo = _solve(c, A, b, self._lo, self._hi)
            st_hi, x_hi = _solve(-c, A, b, self._lo, self._hi)
            if st_lo == 2 or st_hi == 2:
                failed = self._first_infeasible(n)
                status = IdentificationStatus.EMPTY_INTERSECTION
                message = (f"samples 0..{failed} have no common parameter in the prior box: "
                           f"sample {failed} contradicts the noise bound. Enlarge gamma or "
                           "the box, or remove the outlier.")
                lower[:] = upper[:] = np.nan
                argmin[:] = argmax[:] = np.nan
                break
            lower[i], upper[i] = x_lo[i], x_hi[i]
            argmin[i], argmax[i] = x_lo, x_hi
        if n == 0:
            status, message = IdentificationStatus.NO_DATA, "no sample was given"
        return PolytopeResult(lower=lower, upper=upper, argmin=argmin, argmax=argmax,
                              status=status, message=message, failed_sample=failed, A_ub=A,
                              b_ub=b, lower_box=self._lo.copy(), upper_box=self._hi.copy(),
                              parameter_names=self.parameter_names)

    def _first_infeasible(self, n: int) -> int:
        lo, hi = 0, n  # prefix of length lo feasible, of length hi infeasible
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if self._feasible(mid):
                lo = mid
            else:
                hi = mid
        return hi - 1
