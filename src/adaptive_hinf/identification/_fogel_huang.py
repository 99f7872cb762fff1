"""Fogel-Huang optimal bounding ellipsoid, minimum-volume and minimum-trace criteria.

Fogel & Huang (1982), "On the value of information in system identification - bounded noise
case", Automatica 18(2); the recursions are those of /work/shared/paper/IDENTIFICATION.md,
re-checked in ``tests/identification`` against brute-force minimisation over ``λ``.

Two back-ends run the same per-sample logic in :meth:`FogelHuangIdentifier.fit`:
``"numpy"``, the template method of :class:`~adaptive_hinf.identification.OBEIdentifier`
(one Python call per sample), and ``"numba"``, the minimum-volume recursion with every
safeguard of the template (empty intersection, degenerate regressor, symmetrisation,
definiteness) and all its bookkeeping (history, volumes, running intervals, information)
in one compiled loop. ``"auto"`` (the default) takes numba when it is installed and the
problem is one it covers (``criterion="volume"``, ``m >= 2``). Both return the same
:class:`~adaptive_hinf.identification.SetMembershipResult`, equal to round-off (the tests
compare them).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from typing import Any, Literal, get_args

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import minimize_scalar

from .._exceptions import ParameterError
from .._jit import compile_once, have_numba, njit
from .._validation import FloatArray
from ._base import OBEIdentifier, OBEOptions, OBEStep
from ._result import SampleStatus, log_unit_ball

__all__ = [
    "HAVE_NUMBA",
    "FogelHuangBackend",
    "FogelHuangIdentifier",
    "fogel_huang_step",
    "min_trace_lambda",
    "min_volume_lambda",
]

logger = logging.getLogger(__name__)

Criterion = Literal["volume", "trace"]
_CRITERIA = ("volume", "trace")
#: ``"auto"``: numba when installed and applicable, else NumPy.
FogelHuangBackend = Literal["auto", "numpy", "numba"]
_BACKENDS: tuple[str, ...] = get_args(FogelHuangBackend)
#: Whether numba can be imported (it is imported, and the kernel compiled, on first use).
HAVE_NUMBA = have_numba()


def min_volume_lambda(G: float, e: float, gamma: float, sigma2: float, m: int) -> float:
    r"""``λ`` minimising ``σ_k^{2m} det P_k`` (volume of the outer bound), 0 if no update.

    Stationarity gives ``a λ² + b λ + c = 0`` with ``a = (m − 1) γ² G²``,
    ``b = G[(2m − 1) γ² − σ² G + e²]``, ``c = m(γ² − e²) − σ² G``. If ``c >= 0`` the
    volume does not decrease for any ``λ > 0``; otherwise the product of the roots is
    negative and the positive root is ``2c / (−b − sqrt(b² − 4ac))`` (no cancellation).
    """
    g2 = gamma * gamma
    c = m * (g2 - e * e) - sigma2 * G
    if c >= 0.0:
        return 0.0
    a = (m - 1) * g2 * G * G
    b = G * ((2 * m - 1) * g2 - sigma2 * G + e * e)
    disc = max(b * b - 4.0 * a * c, 0.0)
    return float(2.0 * c / (-b - math.sqrt(disc)))


def _trace_cost(lam: float, G: float, e: float, gamma: float, sigma2: float, T: float,
                H: float) -> float:
    s = sigma2 + lam * gamma * gamma - lam * e * e / (1.0 + lam * G)
    return s * (T - lam * H / (1.0 + lam * G))


def min_trace_lambda(G: float, e: float, gamma: float, sigma2: float, T: float, H: float
                     ) -> float:
    r"""``λ`` minimising ``σ_k² tr P_k`` (sum of squared semi-axes), 0 if no update.

    With ``T = tr P_{k−1}`` and ``H = φᵀP_{k−1}²φ`` the stationary points solve
    ``c3 λ³ + c2 λ² + c1 λ + c0 = 0``, ``c3 = G²γ²(GT − H)``, ``c2 = 3Gγ²(GT − H)``,
    ``c1 = G(3Tγ² − Te² − Hσ²) − 2H(γ² − e²)``, ``c0 = T(γ² − e²) − Hσ²``. The cost
    decreases at ``λ = 0`` iff ``c0 < 0``; then the positive real root of least cost is
    taken (a bounded scalar search on ``log λ`` is the fallback if round-off leaves none).
    """
    g2 = gamma * gamma
    c0 = T * (g2 - e * e) - H * sigma2
    if c0 >= 0.0:
        return 0.0
    gth = G * T - H
    c3 = G * G * g2 * gth
    c2 = 3.0 * G * g2 * gth
    c1 = G * (3.0 * T * g2 - T * e * e - H * sigma2) - 2.0 * H * (g2 - e * e)
    roots = np.roots([c3, c2, c1, c0])
    real = roots[np.abs(roots.imag) <= 1e-9 * np.maximum(1.0, np.abs(roots))].real
    pos = [float(r) for r in real if r > 0.0 and math.isfinite(r)]
    if pos:
        return min(pos, key=lambda lam: _trace_cost(lam, G, e, gamma, sigma2, T, H))
    res = minimize_scalar(lambda u: _trace_cost(math.exp(u), G, e, gamma, sigma2, T, H),
                          bounds=(-40.0, 40.0), method="bounded")
    return float(math.exp(res.x))


def fogel_huang_step(theta: FloatArray, P: FloatArray, sigma2: float, logdet: float,
                     phi: FloatArray, Pphi: FloatArray, G: float, e: float, gamma: float,
                     lam: float) -> OBEStep:
    r"""One Fogel-Huang update for a given ``λ > 0``, ``O(m²)``.

    The outer bound of ``E_{k−1} ∩ {θ : |y − φᵀθ| <= γ}``,
    ``(θ − θ_{k−1})ᵀP_{k−1}⁻¹(θ − θ_{k−1}) + λ(y − φᵀθ)² <= σ²_{k−1} + λγ²``, is
    ``θ_k = θ_{k−1} + λ P φ e / (1 + λG)``,
    ``σ_k² = σ²_{k−1} + λγ² − λe²/(1 + λG)`` and
    ``P_k = P − λ PφφᵀP/(1 + λG)``, computed in Joseph form
    ``(I − kφᵀ) P (I − kφᵀ)ᵀ + kkᵀ/λ`` with ``k = λPφ/(1 + λG)`` (a sum of positive
    semidefinite terms), as two rank-one products. ``det P_k = det P/(1 + λG)``.
    """
    d = 1.0 + lam * G
    k = (lam / d) * Pphi
    M = P - np.outer(k, Pphi)                 # (I − kφᵀ) P
    Mphi = Pphi - k * G                       # (I − kφᵀ) P φ
    P_new = M - np.outer(Mphi, k) + np.outer(k, k) / lam
    theta_new = theta + k * e
    sigma2_new = sigma2 + lam * gamma * gamma - lam * e * e / d
    return OBEStep(theta=theta_new, P=P_new, sigma2=sigma2_new,
                   logdet=logdet - math.log1p(lam * G))


def _volume_kernel(theta, P, Phi, y, gamma, inflation, degenerate_tol, stop_on_empty,
                   failed, state, status, information, run_lo, run_hi, log_volumes,
                   keep_history, centers, shapes, log_unit_ball):  # pragma: no cover
    """The minimum-volume recursion over samples, in place (compiled by numba).

    The same steps as ``OBEIdentifier._process`` with ``min_volume_lambda`` and
    ``fogel_huang_step``; ``state = [σ², log det P]``; ``failed`` whether a sample already
    missed the ellipsoid. Returns the new ``failed``.
    """
    m = theta.shape[0]
    n = Phi.shape[0]
    sigma2 = state[0]
    logdet = state[1]
    Pphi = np.empty(m)
    k_vec = np.empty(m)
    Mphi = np.empty(m)
    Pn = np.empty((m, m))
    for s in range(n):
        code = 0  # UPDATED
        if failed and stop_on_empty:
            code = 4  # NOT_PROCESSED
        else:
            g = gamma[s] * (1.0 + inflation)
            G = 0.0
            e = y[s]
            tr = 0.0
            pp = 0.0
            for i in range(m):
                acc = 0.0
                for j in range(m):
                    acc += P[i, j] * Phi[s, j]
                Pphi[i] = acc
                G += Phi[s, i] * acc
                e -= Phi[s, i] * theta[i]
                tr += P[i, i]
                pp += Phi[s, i] * Phi[s, i]
            if abs(e) > g + math.sqrt(max(sigma2 * G, 0.0)):
                code = 3  # EMPTY
                failed = True
            elif G <= degenerate_tol * pp * tr or G <= 0.0:
                code = 2  # DEGENERATE
            else:
                g2 = g * g
                c = m * (g2 - e * e) - sigma2 * G
                lam = 0.0
                if c < 0.0:
                    a = (m - 1) * g2 * G * G
                    b = G * ((2 * m - 1) * g2 - sigma2 * G + e * e)
                    disc = max(b * b - 4.0 * a * c, 0.0)
                    lam = 2.0 * c / (-b - math.sqrt(disc))
                if not lam > 0.0:
                    code = 1  # UNINFORMATIVE
                else:
                    d = 1.0 + lam * G
                    for i in range(m):
                        k_vec[i] = (lam / d) * Pphi[i]
                        Mphi[i] = Pphi[i] - k_vec[i] * G
                    ok = True
                    for i in range(m):
                        for j in range(m):
                            Pn[i, j] = ((P[i, j] - k_vec[i] * Pphi[j]) - Mphi[i] * k_vec[j]
                                        + k_vec[i] * k_vec[j] / lam)
                    for i in range(m):
                        for j in range(i + 1, m):
                            v = 0.5 * (Pn[i, j] + Pn[j, i])
                            Pn[i, j] = v
                            Pn[j, i] = v
                    for i in range(m):
                        if not Pn[i, i] > 0.0:
                            ok = False
                        for j in range(m):
                            if not math.isfinite(Pn[i, j]):
                                ok = False
                    s2 = sigma2 + lam * g2 - lam * e * e / d
                    ld = logdet - math.log1p(lam * G)
                    if not (ok and math.isfinite(s2) and s2 > 0.0 and math.isfinite(ld)):
                        code = 2  # DEGENERATE: keep the old, larger ellipsoid
                    else:
                        for i in range(m):
                            theta[i] += k_vec[i] * e
                            for j in range(m):
                                P[i, j] = Pn[i, j]
                        sigma2 = s2
                        logdet = ld
            if code != 3:  # as OBEIdentifier._process: information of every used sample
                w = 1.0 / (gamma[s] * gamma[s])
                for i in range(m):
                    for j in range(m):
                        information[i, j] += Phi[s, i] * Phi[s, j] * w
        status[s] = code
        log_volumes[s] = log_unit_ball + 0.5 * (m * math.log(sigma2) + logdet)
        for i in range(m):
            half = math.sqrt(sigma2 * P[i, i])
            run_lo[i] = max(run_lo[i], theta[i] - half)
            run_hi[i] = min(run_hi[i], theta[i] + half)
            if keep_history:
                centers[s, i] = theta[i]
                for j in range(m):
                    shapes[s, i, j] = sigma2 * P[i, j]
    state[0] = sigma2
    state[1] = logdet
    return failed


def _build_volume_kernel(cache: bool) -> Callable[..., Any]:
    compiled: Callable[..., Any] = njit(_volume_kernel, cache=cache)
    return compiled


def _compiled_volume_kernel() -> Callable[..., Any]:
    """numba's compilation of :func:`_volume_kernel`, on first use (:mod:`adaptive_hinf._jit`:
    cached on disk when it can be, one warning otherwise), or the Python function itself
    when numba cannot compile it."""
    built = compile_once("Fogel-Huang kernel", _build_volume_kernel, "the Fogel-Huang kernel",
                         entry=_volume_kernel, compile_seconds=3.0)
    return built if built is not None else _volume_kernel


def _resolve_backend(backend: object, criterion: str, m: int) -> str:
    if backend not in _BACKENDS:
        raise ParameterError(f"backend must be one of {_BACKENDS}; got {backend!r}")
    applicable = criterion == "volume" and m >= 2
    if backend == "numba":
        if not applicable:
            raise ParameterError(
                "the numba backend implements the minimum-volume recursion for m >= 2 "
                f"parameters (got criterion={criterion!r}, m = {m}); use backend='numpy' "
                "or 'auto'")
        if not HAVE_NUMBA:
            raise ParameterError("backend='numba' needs numba, which is not installed; "
                                 "use backend='numpy' or 'auto', or install numba")
        return "numba"
    if backend == "auto" and applicable and HAVE_NUMBA:
        return "numba"
    return "numpy"


class FogelHuangIdentifier(OBEIdentifier):
    r"""Fogel-Huang OBE identifier with the minimum-volume or minimum-trace criterion.

    Model ``y_k = φ_kᵀθ + v_k``, ``|v_k| <= γ_k``; each sample replaces the ellipsoid by the
    member of the Fogel-Huang family (see :func:`fogel_huang_step`) that minimises the
    criterion. Every member contains the intersection of the ellipsoid with the strip, so
    the result contains every parameter that is consistent with the data and the prior.

    Parameters
    ----------
    center : array_like, shape (m,)
        Centre of the prior ellipsoid.
    shape : array_like, shape (m, m)
        Shape of the prior ellipsoid, symmetric positive definite.
    criterion : {"volume", "trace"}
        ``"volume"`` minimises ``det(σ_k² P_k)``, ``"trace"`` minimises ``tr(σ_k² P_k)``.
    backend : {"auto", "numpy", "numba"}
        How :meth:`fit` runs the recursion (see the module docstring); ``"auto"`` (default)
        is numba for ``criterion="volume"`` with ``m >= 2`` when numba is installed, NumPy
        otherwise. :meth:`update` (one sample) always runs the NumPy step. The resolved
        choice is the attribute ``backend``.
    options : OBEOptions, optional
    parameter_names : sequence of str, optional

    Notes
    -----
    Each update is ``O(m²)``. For ``m = 1`` both criteria are replaced by the exact
    intersection of intervals. The minimum-volume criterion gives volumes that never
    increase (``λ = 0`` is admissible and gives the previous volume).

    Examples
    --------
    >>> import numpy as np
    >>> ident = FogelHuangIdentifier([0.0, 0.0], 100.0 * np.eye(2))
    >>> Phi = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    >>> res = ident.fit(Phi, Phi @ [1.0, 2.0], 0.1)
    >>> res.status.value, bool(res.contains([1.0, 2.0]))
    ('success', True)
    """

    def __init__(
        self,
        center: ArrayLike,
        shape: ArrayLike,
        *,
        criterion: Criterion = "volume",
        backend: FogelHuangBackend = "auto",
        options: OBEOptions | None = None,
        parameter_names: tuple[str, ...] | list[str] = (),
    ) -> None:
        if criterion not in _CRITERIA:
            raise ParameterError(f"criterion must be one of {_CRITERIA}; got {criterion!r}")
        self.criterion: Criterion = criterion
        super().__init__(center, shape, options=options, parameter_names=parameter_names)
        self.backend: Literal["numpy", "numba"] = _resolve_backend(  # type: ignore[assignment]
            backend, criterion, self._m)

    def _fit_batch(self, Phi: FloatArray, y: FloatArray, gamma: FloatArray) -> None:
        if self.backend == "numpy":
            super()._fit_batch(Phi, y, gamma)
            return
        n, m = Phi.shape
        opt = self.options
        keep = opt.keep_history
        status = np.zeros(n, dtype=np.int8)
        log_volumes = np.empty(n)
        centers = np.empty((n if keep else 0, m))
        shapes = np.empty((n if keep else 0, m, m))
        state = np.array([self._sigma2, self._logdet])
        theta, P = self._theta.copy(), np.ascontiguousarray(self._P)
        P = P.copy()
        _compiled_volume_kernel()(
            theta, P, np.ascontiguousarray(Phi), y, gamma, float(opt.noise_inflation),
            float(opt.degenerate_tol), opt.on_empty == "stop",
            self._failed_sample is not None, state, status, self._information,
            self._run_lo, self._run_hi, log_volumes, keep, centers, shapes,
            log_unit_ball(m))
        self._theta, self._P = theta, P
        self._sigma2, self._logdet = float(state[0]), float(state[1])
        empty = np.flatnonzero(status == SampleStatus.EMPTY)
        if empty.size:
            self._n_empty += int(empty.size)
            if self._failed_sample is None:
                self._failed_sample = self.n_samples + int(empty[0])
                logger.info("sample %d contradicts the noise bound", self._failed_sample)
        self._history.add(status.astype(np.int8), log_volumes, centers if keep else None,
                          shapes if keep else None)

    def _method(self) -> str:
        return f"fogel-huang/{self.criterion}"

    def _update_impl(self, phi: FloatArray, Pphi: FloatArray, G: float, e: float,
                     gamma: float) -> OBEStep | None:
        if self._m == 1:
            return self._interval_update(phi, e, gamma)
        if self.criterion == "volume":
            lam = min_volume_lambda(G, e, gamma, self._sigma2, self._m)
        else:
            lam = min_trace_lambda(G, e, gamma, self._sigma2, float(np.trace(self._P)),
                                   float(Pphi @ Pphi))
        if not lam > 0.0:
            return None
        return fogel_huang_step(self._theta, self._P, self._sigma2, self._logdet, phi, Pphi,
                                G, e, gamma, lam)

    def _interval_update(self, phi: FloatArray, e: float, gamma: float) -> OBEStep | None:
        # m = 1: E = [c - h, c + h], strip in θ - c: (e - γ)/φ .. (e + γ)/φ; intersect.
        f = float(phi[0])
        h = math.sqrt(self._sigma2 * float(self._P[0, 0]))
        lo_s, hi_s = sorted(((e - gamma) / f, (e + gamma) / f))
        lo, hi = max(-h, lo_s), min(h, hi_s)
        if lo <= -h and hi >= h:
            return None
        half = 0.5 * (hi - lo)
        if not half > 0.0:
            return OBEStep(self._theta, self._P, 0.0, self._logdet)  # rejected as degenerate
        return OBEStep(theta=self._theta + 0.5 * (lo + hi), P=np.array([[half * half]]),
                       sigma2=1.0, logdet=2.0 * math.log(half))

