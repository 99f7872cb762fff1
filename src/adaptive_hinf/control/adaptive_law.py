"""The adaptive variable-gain law of Theorem 1 (paper eq 17)."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._exceptions import DimensionError, NumericalError, ParameterError
from .._jit import compile_once, njit
from .._validation import (
    FloatArray,
    as_matrix,
    as_matrix_stack,
    as_positive_scalar,
    as_vector,
    check_symmetric,
)
from ..models import AugmentedSystem, Ellipsoid
from .base import LawArrays, StateFeedbackLaw

__all__ = ["AdaptiveLaw", "compiled_variable_gain_law", "evaluate_variable_gain_law"]

#: Default relative threshold of the hold rule, see :class:`AdaptiveLaw`.
DEFAULT_HOLD_TOL = 1e-10
# A state with ‖x̄‖² outside this range is rescaled first (‖Σg‖² ~ ‖x̄‖⁴ would under- or
# overflow). Module constants are compile-time constants of the compiled law.
_SAFE_LOW, _SAFE_HIGH = 1e-100, 1e100
#: Default tolerance on ``|sqrt(θ̂ᵀΣ⁻²θ̂) - 1|`` for a user-supplied initial estimate.
DEFAULT_BOUNDARY_TOL = 1e-8


#: Largest entry of the design's matrices the law evaluates: ``g = x̄ᵀ H x̄`` and
#: ``‖Σg‖²`` are formed in double (products of up to four such numbers), so a matrix
#: beyond ``10^50`` cannot be evaluated reliably (issue 19: ``P·1e150`` gave a bare
#: ``OverflowError`` or an SVD that did not converge).
MAX_DESIGN_ENTRY = 1e50


def _check_magnitudes(aug: AugmentedSystem, k0: FloatArray, k: FloatArray,
                      p: FloatArray) -> None:
    """Refuse matrices too large for the law's arithmetic (``ParameterError``)."""
    for name, arr in (("P", p), ("K0", k0), ("K", k), ("the plant's A_i", aug.A),
                      ("the plant's B_i", aug.B)):
        big = float(np.max(np.abs(arr), initial=0.0))
        if big > MAX_DESIGN_ENTRY:
            raise ParameterError(
                f"{name} has an entry of magnitude {big:.3g}, beyond {MAX_DESIGN_ENTRY:.0e}: "
                "law (17) cannot be evaluated in double precision with such numbers; "
                "rescale the design (P is defined up to a positive factor)")


class AdaptiveLaw(StateFeedbackLaw):
    r"""Adaptive law (17) with the variable gain ``K(θ̂) = K0 + Σ θ̂_i K_i``.

    .. math::

        g = (E_1 + E_2)^T P \bar x, \qquad
        \hat\theta = \frac{\Sigma^2 g}{\|\Sigma g\|} \ (g \ne 0), \qquad
        \hat\theta = \hat\theta(t^-) \ (g = 0), \qquad
        u = K(\hat\theta)\,\bar x,

    with ``E1 = [Ā_1x̄ | … | Ā_Nx̄]`` and ``E2 = [B̄_1K0x̄ | … | B̄_NK0x̄]`` (eq 14).

    Parameters
    ----------
    aug : AugmentedSystem
        The augmented plant (eq 10); its directions ``Ā_i, B̄_i`` build the regressor.
    ellipsoid : Ellipsoid
        The parameter set ``Δ`` (eq 8); ``Σ`` may be a full symmetric positive definite
        matrix.
    K0 : array_like, shape (m, n̄)
        The fixed gain (Step 1).
    K : array_like, shape (N, m, n̄)
        The variable gains ``K_1..K_N`` (Step 2).
    P : array_like, shape (n̄, n̄)
        A symmetric positive definite Lyapunov matrix (``X⁻¹`` of Theorem 1).
    theta_hat0 : array_like, shape (N,), optional
        The initial estimate, which must lie on the boundary of ``Δ`` (Theorem 1); default
        ``ellipsoid.boundary_point()``. It is the value held while ``g = 0``.
    hold_tol : float, optional
        Relative threshold of the hold rule (default ``1e-10``); 0 holds only when
        ``Σg`` is exactly zero.
    boundary_tol : float, optional
        Admissible ``|sqrt(θ̂0ᵀΣ⁻²θ̂0) - 1|`` of a user ``theta_hat0`` (default ``1e-8``).
    boundary_layer : float, optional
        Relative width ``β`` of a boundary layer that smooths the switching of law (17)
        (default 0: the paper's law). See Notes.

    Raises
    ------
    DimensionError
        If a shape disagrees with ``aug``/``ellipsoid``.
    NonFiniteError
        If an array holds NaN or inf.
    ParameterError
        If ``P`` is not symmetric positive definite, or ``theta_hat0`` is off the boundary.

    Notes
    -----
    *Hold rule.* The paper holds ``θ̂`` when ``g = 0``. In floating point the direction of
    ``g`` is meaningless well before ``g`` is exactly zero, because ``g`` is quadratic in
    ``x̄`` and computed with rounding errors of relative size ``~ n̄ ε`` of its largest
    possible value. The law therefore holds when

    .. math:: \|\Sigma g\| \le \mathrm{hold\_tol} \cdot s \cdot \|\bar x\|^2,
       \qquad s = \|\Sigma\|_2 \Big(\sum_i \|P(\bar A_i + \bar B_i K_0)\|_2^2\Big)^{1/2},

    where ``s ‖x̄‖²`` bounds ``‖Σg‖`` over all ``x̄`` of that norm. The test is invariant to
    the scaling of ``x̄``, ``P`` and ``Σ``; it is evaluated on ``x̄/max|x̄_j|`` (``θ̂`` depends
    only on the direction of ``g``, which is quadratic in ``x̄``), so that very small or
    very large states do not underflow or overflow. ``x̄ = 0`` holds.

    *Why it works* (proof of Theorem 1): ``x̄ᵀP(E1+E2)θ = gᵀθ``, and for every ``θ ∈ Δ``,
    ``gᵀθ = (Σg)ᵀ(Σ⁻¹θ) <= ‖Σg‖ = gᵀθ̂``. So ``θ̂`` maximises ``gᵀθ`` over ``Δ`` and lies on
    its boundary, ``θ̂ᵀΣ⁻²θ̂ = 1`` (Remark 1). This holds for any symmetric positive
    definite ``Σ`` and any ``P`` (symmetry of ``P`` is not even needed for the inequality).

    *Boundary layer* (not in the paper). Law (17) is discontinuous where ``g`` changes
    sign, and a fixed-step or sampled implementation chatters there (the amplitude scales
    with the step). With ``β > 0`` the law becomes
    ``θ̂ = Σ²g / max(‖Σg‖, β s ‖x̄‖²)``, continuous away from ``x̄ = 0``, with ``θ̂`` inside
    ``Δ`` (on its boundary outside the layer). Inside the layer
    ``gᵀθ - gᵀθ̂ <= ‖Σg‖ - ‖Σg‖²/(βs‖x̄‖²) <= βs‖x̄‖²/4``, so the proof of Theorem 1 goes
    through with ``M + Mᵀ`` replaced by ``M + Mᵀ + (βs/2) X²`` (in the X-form): the
    guarantee is kept when LMI (16) has that much margin, and is exact only for ``β = 0``.

    *Reading of the augmented directions*: ``Ā_i`` carry no ``-C1`` block
    (docs/paper-errata.md); this class uses ``aug.A`` and ``aug.B`` as they are.

    Examples
    --------
    >>> import numpy as np
    >>> from adaptive_hinf.models import augment_with_integrator
    >>> from adaptive_hinf.plants import PAPER_GAINS, paper_yaw_ellipsoid, paper_yaw_system
    >>> aug = augment_with_integrator(paper_yaw_system())
    >>> law = AdaptiveLaw(aug, paper_yaw_ellipsoid(), [PAPER_GAINS["K0"]],
    ...                   np.array(PAPER_GAINS["K"])[:, None, :], np.eye(3))
    >>> th = law.update([0.1, -0.2, 0.3], law.initial_memory())
    >>> bool(np.isclose(paper_yaw_ellipsoid().normalized_radius(th), 1.0))
    True
    """

    def __init__(
        self,
        aug: AugmentedSystem,
        ellipsoid: Ellipsoid,
        K0: ArrayLike,
        K: ArrayLike,
        P: ArrayLike,
        *,
        theta_hat0: ArrayLike | None = None,
        hold_tol: float = DEFAULT_HOLD_TOL,
        boundary_tol: float = DEFAULT_BOUNDARY_TOL,
        boundary_layer: float = 0.0,
    ) -> None:
        if not isinstance(aug, AugmentedSystem):
            raise ParameterError(f"aug must be an AugmentedSystem; got {type(aug).__name__}")
        if not isinstance(ellipsoid, Ellipsoid):
            raise ParameterError(
                f"ellipsoid must be an Ellipsoid; got {type(ellipsoid).__name__}")
        nbar, m, big_n = aug.n_states, aug.n_inputs, aug.n_params
        if ellipsoid.dim != big_n:
            raise DimensionError(
                f"ellipsoid must have dimension N = {big_n} (aug.n_params); got {ellipsoid.dim}")
        k0 = as_matrix(K0, "K0", (m, nbar))
        k = as_matrix_stack(K, "K", big_n, (m, nbar))
        p = check_symmetric(as_matrix(P, "P", (nbar, nbar)), "P", rtol=1e-9)
        _check_magnitudes(aug, k0, k, p)
        eig = np.linalg.eigvalsh(p)
        if eig[0] <= 0:
            raise ParameterError(
                f"P must be positive definite; its smallest eigenvalue is {eig[0]:.3g}. "
                "Use the Lyapunov matrix P = X⁻¹ certified by Theorem 1.")
        self._hold_tol = as_positive_scalar(hold_tol, "hold_tol", allow_zero=True)
        btol = as_positive_scalar(boundary_tol, "boundary_tol", allow_zero=True)

        sigma = np.array(ellipsoid.sigma, dtype=np.float64)
        # M_i = Ā_i + B̄_i K0, so that column i of E1 + E2 is M_i x̄ (eq 14).
        m_dirs = aug.A + aug.B @ k0
        # g_i = (M_i x̄)ᵀ P x̄ = x̄ᵀ H_i x̄ with H_i = P M_i (transposed below).
        h = np.einsum("jk,ikl->ijl", p, m_dirs)  # H_i = P M_i
        self._G = np.ascontiguousarray(np.transpose(h, (0, 2, 1)).reshape(big_n * nbar, nbar))
        self._scale = float(np.linalg.norm(sigma, 2)) * math.sqrt(
            sum(float(np.linalg.norm(h[i], 2)) ** 2 for i in range(big_n)))
        if not (np.all(np.isfinite(h)) and math.isfinite(self._scale)):
            raise NumericalError(
                "the law's regressor H_i = P (A_i + B_i K0) overflows for these numbers; "
                "rescale the design (P is defined up to a positive factor)")
        self._hold_factor = self._hold_tol * self._scale
        self._boundary_layer = as_positive_scalar(boundary_layer, "boundary_layer",
                                                  allow_zero=True)
        self._layer_factor = self._boundary_layer * self._scale
        self._sigma = sigma
        self._zero_sigma = np.zeros_like(sigma)
        # [K0; K_1; …; K_N], shape ((N + 1) m, n̄)
        self._Kall = np.ascontiguousarray(np.vstack([k0, k.reshape(big_n * m, nbar)]))
        self._aug, self._ellipsoid = aug, ellipsoid
        self._K0, self._K, self._P, self._M = k0, k, p, m_dirs
        self._nbar, self._m, self._N = nbar, m, big_n

        if theta_hat0 is None:
            th0 = ellipsoid.boundary_point()
        else:
            th0 = as_vector(theta_hat0, "theta_hat0", big_n)
            radius = ellipsoid.normalized_radius(th0)
            if abs(radius - 1.0) > btol:
                raise ParameterError(
                    "theta_hat0 must lie on the boundary of the ellipsoid (Theorem 1): "
                    f"sqrt(θ̂0ᵀΣ⁻²θ̂0) = {radius:.12g}, expected 1 within {btol:g}. "
                    "Use ellipsoid.boundary_point(direction).")
        for arr in (k0, k, p, m_dirs, th0, self._G, self._Kall, sigma, self._zero_sigma):
            arr.setflags(write=False)
        self._theta_hat0 = th0

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_design(cls, design: Any, **options: Any) -> AdaptiveLaw:
        """Build the law from a design object.

        Parameters
        ----------
        design : object
            Anything with attributes ``aug``, ``ellipsoid``, ``K0``, ``K`` and ``P`` (the
            synthesis result of Theorem 1 has them).
        **options
            Keyword options of the constructor (``theta_hat0``, ``hold_tol``,
            ``boundary_tol``, ``boundary_layer``).
        """
        missing = [a for a in ("aug", "ellipsoid", "K0", "K", "P") if not hasattr(design, a)]
        if missing:
            raise ParameterError(
                f"design must have attributes aug, ellipsoid, K0, K, P; missing {missing}")
        return cls(design.aug, design.ellipsoid, design.K0, design.K, design.P, **options)

    # ------------------------------------------------------------------ properties
    @property
    def C1(self) -> FloatArray:
        """The plant's tracked output ``C1``, shape ``(p, n)`` (from :attr:`aug`)."""
        return np.asarray(self._aug.plant.C1, dtype=np.float64)

    @property
    def aug(self) -> AugmentedSystem:
        """The augmented plant."""
        return self._aug

    @property
    def ellipsoid(self) -> Ellipsoid:
        """The parameter set ``Δ``."""
        return self._ellipsoid

    @property
    def K0(self) -> FloatArray:
        """Fixed gain, shape ``(m, n̄)``."""
        return self._K0

    @property
    def K(self) -> FloatArray:
        """Variable gains, shape ``(N, m, n̄)``."""
        return self._K

    @property
    def P(self) -> FloatArray:
        """Lyapunov matrix, shape ``(n̄, n̄)``."""
        return self._P

    @property
    def boundary_layer(self) -> float:
        """Relative width ``β`` of the smoothing boundary layer (0: the paper's law)."""
        return self._boundary_layer

    @property
    def switching_scale(self) -> float:
        r"""``s = ‖Σ‖₂ (Σ_i ‖P(Ā_i + B̄_i K0)‖₂²)^{1/2}``, the bound ``‖Σg‖ <= s ‖x̄‖²``.

        The hold rule and the boundary layer are relative to ``s ‖x̄‖²`` (see Notes); a
        certificate that accounts for their cost (``gᵀθ - gᵀθ̂ <= c ‖x̄‖²`` with
        ``c = max(2·hold_tol, β/4)·s``) needs it.
        """
        return self._scale

    @property
    def hold_tol(self) -> float:
        """Relative threshold of the hold rule."""
        return self._hold_tol

    @property
    def theta_hat0(self) -> FloatArray:
        """The initial estimate (on the boundary of ``Δ``)."""
        return self._theta_hat0

    @property
    def n_states(self) -> int:
        return self._nbar

    @property
    def n_inputs(self) -> int:
        return self._m

    @property
    def n_params(self) -> int:
        return self._N

    def initial_memory(self) -> FloatArray:
        return self._theta_hat0.copy()

    # ------------------------------------------------------------------ the law
    # Every evaluation below runs evaluate_variable_gain_law, compiled by numba on first use
    # (compiled_variable_gain_law): the NumPy simulation back-end, the sampled controller,
    # the campaign and the compiled kernel evaluate the same code.
    def regressor(self, xbar: ArrayLike) -> FloatArray:
        """``g = (E1 + E2)ᵀ P x̄`` of eq (17), shape ``(N,)``.

        Parameters
        ----------
        xbar : array_like, shape (n̄,)

        Notes
        -----
        Computed by the law itself (:func:`evaluate_variable_gain_law` with ``Σ = 0``
        holds and leaves ``g`` in its work array) on ``x̄ 2⁻ᵉ``, ``2ᵉ⁻¹ <= max|x̄_j| < 2ᵉ``,
        then scaled by ``4ᵉ``: both scalings are exact, so tiny and huge states neither
        underflow nor overflow before the result does.
        """
        xb = as_vector(xbar, "xbar", self._nbar)
        big_n = self._N
        g = np.zeros(big_n)
        amax = float(np.abs(xb).max())
        if amax == 0.0:
            return g
        e = math.frexp(amax)[1]
        xs = np.ldexp(xb, -e)
        compiled_variable_gain_law()(
            xs, self._theta_hat0, True, self._G, self._Kall, self._zero_sigma, 0.0, 0.0,
            np.empty(big_n), np.empty(self._m), g, np.empty(big_n))
        return np.ldexp(g, 2 * e)

    def update(self, xbar: ArrayLike, theta_hat_prev: ArrayLike) -> FloatArray:
        """The estimate ``θ̂(t)`` of eq (17) given ``x̄(t)`` and the held ``θ̂(t⁻)``.

        Parameters
        ----------
        xbar : array_like, shape (n̄,)
        theta_hat_prev : array_like, shape (N,)
            Returned (as a copy) when the hold rule applies.

        Returns
        -------
        ndarray, shape (N,)
        """
        xb = as_vector(xbar, "xbar", self._nbar)
        prev = as_vector(theta_hat_prev, "theta_hat_prev", self._N)
        return self._evaluate(xb, prev)[1]

    def gain(self, theta_hat: ArrayLike) -> FloatArray:
        """``K(θ̂) = K0 + Σ θ̂_i K_i``, shape ``(m, n̄)``."""
        th = as_vector(theta_hat, "theta_hat", self._N)
        return self._K0 + np.tensordot(th, self._K, axes=1)

    def _evaluate(self, xbar: FloatArray, memory: FloatArray) -> tuple[FloatArray, FloatArray]:
        big_n = self._N
        th, u = np.empty(big_n), np.empty(self._m)
        compiled_variable_gain_law()(
            xbar, memory, True, self._G, self._Kall, self._sigma, self._hold_factor,
            self._layer_factor, th, u, np.empty(big_n), np.empty(big_n))
        return u, th

    def law_arrays(self) -> LawArrays:
        """The law as :class:`~adaptive_hinf.control.LawArrays`, for
        :func:`evaluate_variable_gain_law` and the compiled simulation back-end."""
        return LawArrays(True, self._G, self._Kall, self._sigma, self._hold_factor,
                         self._layer_factor, self._theta_hat0)

    def __repr__(self) -> str:
        return f"AdaptiveLaw(m={self._m}, n̄={self._nbar}, N={self._N})"


def evaluate_variable_gain_law(
    xbar: FloatArray, prev: FloatArray, adaptive: bool, G: FloatArray, Kall: FloatArray,
    sigma: FloatArray, hold_factor: float, layer_factor: float, th_out: FloatArray,
    u_out: FloatArray, g: FloatArray, sg: FloatArray,
) -> None:
    r"""Law (17) on plain arrays, in loops: the one implementation of the law.

    ``θ̂ = Σ²g / max(‖Σg‖, β s ‖x̄‖²)``, ``g = (E1 + E2)ᵀ P x̄``, with the hold rule and the
    scaled fallback of :class:`AdaptiveLaw` (``θ̂ = prev`` where it holds), then
    ``u = (K0 + Σ θ̂_i K_i) x̄``; for a fixed gain (``adaptive`` false) ``θ̂ = prev`` and
    ``u = K0 x̄``. :class:`AdaptiveLaw` and :class:`~adaptive_hinf.control.FixedGainLaw`
    call it compiled (:func:`compiled_variable_gain_law`); the compiled simulation kernel
    inlines it into its loop. Plain scalar arithmetic in a fixed order, so the interpreter
    and numba (no fast-math) give the same bits.

    Parameters
    ----------
    xbar : ndarray, shape (n̄,)
    prev : ndarray, shape (N,)
        The held estimate.
    adaptive : bool
    G, Kall, sigma : ndarray
    hold_factor, layer_factor : float
        See :class:`~adaptive_hinf.control.LawArrays` (:meth:`AdaptiveLaw.law_arrays`).
    th_out : ndarray, shape (N,)
        Output ``θ̂``.
    u_out : ndarray, shape (m,)
        Output ``u`` (deviation from trim).
    g, sg : ndarray, shape (N,)
        Work arrays.
    """
    big_n, nbar, m = prev.shape[0], xbar.shape[0], u_out.shape[0]
    for i in range(big_n):
        th_out[i] = prev[i]
    if adaptive:
        xx = 0.0
        amax = 0.0
        for j in range(nbar):
            xx += xbar[j] * xbar[j]
            amax = max(amax, abs(xbar[j]))
        # θ̂ depends on the direction of g only and g is quadratic in x̄: for very small or
        # very large states (or an overflowing ‖Σg‖²) use x̄ / max|x̄_j| (attempt 1).
        scaled = not (_SAFE_LOW < xx < _SAFE_HIGH)
        for attempt in range(2):
            if scaled and (amax == 0.0 or not math.isfinite(amax)):
                break  # x̄ = 0 (or non-finite): hold
            if attempt == 1 and not scaled:
                break
            # x̄_j / max|x̄_j| is a division, not a product with 1/max|x̄_j|, which overflows
            # for a subnormal max|x̄_j|.
            for i in range(big_n):  # g_i = Σ_j (G x̄)_{i n̄ + j} x̄_j
                acc = 0.0
                for j in range(nbar):
                    row = 0.0
                    for c in range(nbar):
                        row += G[i * nbar + j, c] * (xbar[c] / amax if scaled else xbar[c])
                    acc += row * (xbar[j] / amax if scaled else xbar[j])
                g[i] = acc
            ss = 0.0
            for i in range(big_n):
                acc = 0.0
                for c in range(big_n):
                    acc += sigma[i, c] * g[c]
                sg[i] = acc
                ss += acc * acc
            if not scaled and not ss < math.inf:
                scaled = True
                continue
            if scaled:
                xs2 = 0.0
                for j in range(nbar):
                    xs2 += (xbar[j] / amax) * (xbar[j] / amax)
                norm = math.sqrt(ss)
                if norm <= hold_factor * xs2:
                    break
                denom = max(norm, layer_factor * xs2)
            else:
                threshold = hold_factor * xx
                if ss <= threshold * threshold:
                    break
                denom = max(math.sqrt(ss), layer_factor * xx)
            for i in range(big_n):  # θ̂ = Σ (Σg) / denom
                acc = 0.0
                for c in range(big_n):
                    acc += sigma[i, c] * sg[c]
                th_out[i] = acc / denom
            break
    for r in range(m):  # u = K0 x̄ + Σ θ̂_i K_i x̄
        acc = 0.0
        for c in range(nbar):
            acc += Kall[r, c] * xbar[c]
        if adaptive:
            for i in range(big_n):
                kx = 0.0
                for c in range(nbar):
                    kx += Kall[m + i * m + r, c] * xbar[c]
                acc += th_out[i] * kx
        u_out[r] = acc


def _build_law(cache: bool) -> Callable[..., None]:
    compiled: Callable[..., None] = njit(evaluate_variable_gain_law, cache=cache)
    return compiled


_COMPILED: list[Callable[..., None]] = []


def compiled_variable_gain_law() -> Callable[..., None]:
    """:func:`evaluate_variable_gain_law` compiled by numba, compiled on the first call.

    The one form of law (17) that every caller runs (:class:`AdaptiveLaw`,
    :class:`~adaptive_hinf.control.FixedGainLaw`, hence the NumPy simulation back-end and
    :class:`~adaptive_hinf.control.SampledController`); the compiled simulation kernel
    inlines the same Python function into its loop. Compiled with numba's on-disk cache when
    a cache location is writable, in memory otherwise (one warning); without numba, or if
    numba cannot compile it, the Python function itself (same arithmetic, slower).

    Returns
    -------
    callable
        With the signature of :func:`evaluate_variable_gain_law`.
    """
    if not _COMPILED:
        built = compile_once("variable-gain law", _build_law, "the adaptive law (17)",
                             entry=evaluate_variable_gain_law, compile_seconds=2.0)
        _COMPILED.append(built if built is not None else evaluate_variable_gain_law)
    return _COMPILED[0]
