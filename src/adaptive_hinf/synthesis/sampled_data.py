r"""Sampled-data certificate of the adaptive controller (input-delay / descriptor method).

The controller that runs on a flight computer (:class:`~adaptive_hinf.control.SampledController`
with ``integral_rule="forward_euler"``) samples the plant state every ``h``, evaluates law (17)
at the sample, holds ``u_k = K(θ̂_k) x̄_k`` over ``[t_k, t_k + h)`` (zero-order hold) and
updates the discrete integral ``ξ_{k+1} = ξ_k + h (r_k - C1 x_k)``. This module certifies
that implementation, finds the longest interval it certifies, checks the necessary condition
(exact ZOH discretisation of the frozen loops) and designs gains for a given interval.

Model (exact for the implementation)
------------------------------------
With ``ξ(t) = ξ_k + (t - t_k)(r_k - C1 x_k)`` the controller's integral is the value at the
samples of a continuous state, and with ``x̄(t) = [ξ(t); x(t)]``, ``x̄_k = x̄(t_k)``:

.. math::

    \dot{\bar x}(t) = A_c(\theta)\,\bar x(t) + A_d(\theta, \hat\theta_k)\,\bar x_k
                      + \bar B_\omega(\theta)\,\omega_a(t), \qquad
    z(t) = C_c \bar x(t) + (C_s + D K(\hat\theta_k))\,\bar x_k + \Gamma \omega_a(t),

``A_c(θ) = Ā(θ) - A_I`` (the plant rows), ``A_d = A_I + B̄(θ)K(θ̂)`` where ``A_I`` is the
integrator row ``[0, -C1]`` of ``Ā_0``; ``C_s`` holds the columns of ``C`` that weight ``ξ``
(the simulator's ``z`` uses the held ``ξ_k``, as here) and ``C_c`` the others. The reference
enters as ``r_k``: the model is exact when the command is a digital signal held between
samples (``r_d(t) = r_k`` on ``[t_k, t_{k+1})``), the assumption of this certificate.

Certificate (Fridman 2010, refined input delay; descriptor method)
-----------------------------------------------------------------
With ``τ = t - t_k ∈ [0, h)`` and the functional

.. math::  V = \bar x^T P \bar x + (h - \tau)\int_{t_k}^{t} \dot{\bar x}^T U \dot{\bar x}\,ds

(continuous at the samples, ``V >= x̄ᵀPx̄``), the descriptor identity
``0 = 2(x̄ᵀP_2ᵀ + \dot{x̄}ᵀP_3ᵀ)(-\dot{x̄} + A_c x̄ + A_d x̄_k + B̄_ω ω_a)`` and the
free-weighting bound ``-∫ẋᵀUẋ <= τ ζᵀNU⁻¹Nᵀζ + 2ζᵀN(x̄ - x̄_k)`` give
``V̇ + zᵀz - γ²ω_aᵀω_a <= ζᵀΦ(τ)ζ`` with ``ζ = [x̄; \dot{x̄}; x̄_k; ω_a]`` and ``Φ`` affine in
``τ``: the two LMIs at ``τ = 0`` and ``τ = h`` (:func:`sampled_lmi_blocks`) prove stability
and ``‖z‖₂ <= γ ‖ω_a‖₂`` from rest for every ``θ(t) ∈ Δ`` (time-varying) and every held
``θ̂_k ∈ Δ``.

*What the law contributes.* The law picks ``θ̂_k`` maximising ``g_kᵀθ`` over ``Δ`` with
``g_k = (E1 + E2)ᵀ P_law x̄_k`` (eq 17), so ``x̄_kᵀ Q(θ, θ̂_k) x̄_k <= 0`` with
``Q = Σ_i (θ_i - θ̂_i) sym(P_law M_i) - c I``, ``M_i = Ā_i + B̄_i K0``, for every
``θ(t) ∈ Δ`` (``c`` covers the hold rule and the boundary layer, below). The S-procedure
adds ``-σ x̄_kᵀQx̄_k >= 0`` with a multiplier ``σ >= 0``: this is exactly the step of the
proof of Theorem 1 (there ``σ = 1``, ``P = P_law``, and it turns ``θ`` into ``θ̂`` in
``Ā + B̄K0``), now at the samples. With ``σ = 0`` the certificate is robust (``θ̂_k`` any
sequence in Δ).

*Vertices.* Every block is affine in ``θ`` for fixed ``θ̂`` and affine in ``θ̂`` for fixed
``θ`` (``B̄(θ)K(θ̂)`` is bilinear, exactly as in LMI (16)); the quadratic form in ``ζ`` is
multi-affine in the coordinates of ``(θ, θ̂)``, so negativity at the ``2^N × 2^N`` corner
pairs of the bounding box (Remark 2) implies it on the box, which contains ``Δ × Δ``.

*Cost of the hold rule and of the boundary layer* (:class:`~adaptive_hinf.control.AdaptiveLaw`).
With ``s`` = ``law.switching_scale``: when the law holds (``‖Σg‖ <= hold_tol·s‖x̄‖²``),
``gᵀθ - gᵀθ̂ <= 2‖Σg‖ <= 2·hold_tol·s‖x̄‖²``; inside a boundary layer of width ``β``,
``gᵀθ - gᵀθ̂ <= βs‖x̄‖²/4``. So ``c = max(2·hold_tol, β/4)·s``, and the certificate of a
smoothed law is a full certificate of that law, not a documented correction.

References
----------
E. Fridman, "A refined input delay approach to sampled-data control", Automatica 46(2),
421-427, 2010. E. Fridman, A. Seuret, J.-P. Richard, "Robust sampled-data stabilization of
linear systems: an input delay approach", Automatica 40(8), 1441-1446, 2004 (descriptor
method, polytopic uncertainty). P. Naghshtabrizi, J. Hespanha, A. Teel, "Exponential
stability of impulsive systems with application to uncertain sampled-data systems", Systems
& Control Letters 57(5), 378-385, 2008.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any, Literal, cast

import cvxpy as cp
import numpy as np
import scipy.linalg as sla

from .._deprecation import deprecated_alias
from .._exceptions import ParameterError
from .._jit import compile_once, njit
from .._progress import NullProgress, Progress
from .._validation import FloatArray, as_positive_scalar
from ..control.adaptive_law import AdaptiveLaw, evaluate_variable_gain_law
from ..models import AugmentedSystem, Ellipsoid, PerformanceWeights, VertexSet
from ._blas_threads import single_blas_thread
from ._cvxpy_backend import solve_problem, value_of
from .certificate import corner_pairs, vertex_pairs
from .result import DesignStatus

__all__ = [
    "FrozenPairs",
    "FrozenSampledCheck",
    "LawFrozenCheck",
    "SampledCertificate",
    "SampledDataOptions",
    "SampledLoopData",
    "certify_max_sample_time",
    "certify_sampled",
    "check_sample_time",
    "continuous_limit_gamma",
    "frozen_sampled_check",
    "law_frozen_check",
    "min_unstable_sample_time",
    "sampled_lmi_blocks",
    "sampled_loop_data",
    "sampled_split",
]


# ---------------------------------------------------------------------------- options
#: Clarabel settings of the sampled-data SDPs: the answer is verified afterwards, and near
#: the largest certifiable interval the SDP is nearly infeasible, where many iterations
#: only cost time.
SAMPLED_SOLVER_DEFAULTS: dict[str, Any] = {
    "tol_gap_abs": 1e-8, "tol_gap_rel": 1e-8, "tol_feas": 1e-8, "max_iter": 200,
}
#: Added by ``backend="clarabel"`` unless ``solver_options`` sets them: Clarabel's iterative
#: refinement and its second thread cost more than they give on these SDPs (measured on the
#: paper's problem: 29 iterations instead of 40, and less time per iteration), and the
#: answer is checked in NumPy anyway.
DIRECT_SOLVER_DEFAULTS: dict[str, Any] = {"iterative_refinement_enable": False,
                                          "max_threads": 1}
#: Clarabel tolerances of the midpoints of :func:`certify_max_sample_time`'s bisection (and of
#: its top) when the caller left ``solver_options`` at :data:`SAMPLED_SOLVER_DEFAULTS` with
#: ``backend="clarabel"``: a midpoint only needs "certified or not", and whatever it returns
#: passed the same NumPy check. Measured on the paper's published gains (issue 20): 310
#: Clarabel iterations instead of 505 over the default bisection (270 with the top solved
#: last and the verdict-only recentring), the same midpoints and verdicts (h₁ = 15.6906
#: ms), γ_h within 1e-4 relative of the 1e-8 solve away from the edge of feasibility
#: (2.5437 at 11.55 ms), 42.61 against 36.98 at h₁ itself, where the minimum γ is
#: ill-conditioned (docs/performance.md, "Sampled data"). Near the edge a verdict can
#: change either way: our Step 2 at 12.14 ms fails in the balanced coordinates (its retry
#: certifies it), paper_design() passes at 12.34 ms where 1e-8 failed (h₁ 12.64 ms, not
#: 11.15 ms); h₁ of the tail-servo helicopter 1.6 % lower. Each answer passed the check.
BISECTION_SOLVER_DEFAULTS: dict[str, Any] = {
    **SAMPLED_SOLVER_DEFAULTS, "tol_gap_abs": 1e-6, "tol_gap_rel": 1e-6, "tol_feas": 1e-6,
}

#: The SDP back-ends of the sampled-data certificate (:class:`SampledDataOptions`).
SampledBackend = Literal["clarabel", "cvxpy"]
_SAMPLED_BACKENDS: tuple[str, ...] = ("clarabel", "cvxpy")
#: The coordinates of the sampled-data SDPs (``SampledDataOptions.scaling``).
_SCALINGS: tuple[str, ...] = ("auto", "balance", "lyapunov", "none")
#: ``info["retry"]`` of a certificate solved in :func:`_lyapunov_scaling`'s coordinates.
_LYAPUNOV_RETRY = "the law's P coordinates, time in samples"


@dataclass(frozen=True)
class SampledDataOptions:
    """Options of :func:`certify_sampled` and the functions built on it.

    Attributes
    ----------
    boundary_layer : float
        Width ``β`` of the law's boundary layer (``AdaptiveLaw(boundary_layer=β)``); its
        cost enters the LMI. Default 0: the paper's law (17).
    hold_tol : float or None
        The law's hold threshold; ``None``: the :class:`AdaptiveLaw` default.
    adaptive : bool
        Use the maximisation property of law (17) (S-procedure multiplier ``σ >= 0``,
        default True). False certifies the robust loop (any ``θ̂_k`` in Δ).
    backend : {"clarabel", "cvxpy"}
        ``"clarabel"`` (default): the SDPs are assembled in NumPy as Clarabel conic data
        (:mod:`~adaptive_hinf.synthesis._sampled_conic`, the output block removed by an
        exact Schur complement); ``"cvxpy"``: the same LMIs as cvxpy expressions, solved
        by ``solver`` (slower; the reference the direct form is tested against). Either
        answer passes the same NumPy check.
    solver : str
        A cvxpy SDP solver (default ``"CLARABEL"``), used by ``backend="cvxpy"``.
    strictness : float
        ``LMI ≼ -strictness·I`` and ``P, U ≽ strictness·I`` in the SDP.
    certificate_rtol : float
        The assembled LMIs are checked at ``γ_checked = γ_certified (1 + certificate_rtol)``.
    eig_margin : float
        Every assembled LMI block, equilibrated by an exact power-of-2 diagonal congruence
        ``D F D`` (diagonal near -1; the inertia is that of ``F``), must have
        ``λ_max < -eig_margin · max(1, ‖DFD‖₂)`` (a margin against rounding in the check,
        ~25 times the eigenvalue error bound ``dim·ε·‖DFD‖`` of a symmetric eigensolver),
        and ``P, U`` (equilibrated alike) ``λ_min > eig_margin·‖·‖``.
    recenter : float
        If the minimum-γ solution fails the check, or passes it only thanks to the
        equilibration (it sits on the boundary of the LMIs), γ is raised by this relative
        amount and the LMI margin maximised instead, and that answer is kept unless it
        fails where the minimum-γ one passed (default 1e-3; 0 disables).
    recenter_passed : bool
        Recenter also an answer that passes the check only thanks to the equilibration
        (default True: the certificates keep the figures of the check before it
        equilibrated). False: recenter only an answer that fails the check, which never
        changes a verdict (a passing answer is kept either way); the midpoints of
        :func:`certify_max_sample_time` use it, as they need only "certified or not".
    solver_options : dict
        Clarabel settings (default :data:`SAMPLED_SOLVER_DEFAULTS`), passed to
        ``cvxpy.Problem.solve`` with ``backend="cvxpy"``.
    vertices : {"box", "polytope"} or None
        The polytope containing Δ at whose vertex pairs the LMIs are imposed and checked:
        ``None`` (default) the design's own vertex set
        (:func:`~adaptive_hinf.synthesis.design_file.design_vertices`: the one Theorem 1
        certified it at, ``"box"`` when unknown), ``"box"`` (Remark 2) or the tighter
        ``"polytope"`` of
        :meth:`~adaptive_hinf.models.Ellipsoid.circumscribing_vertices` (the LMIs are
        bi-affine in ``(θ, θ̂)``, so any polytope containing Δ is sound).
    scaling : {"auto", "balance", "lyapunov", "none"}
        ``"auto"`` (default): use the coordinates ``x̄ = T x̃`` with ``T`` the diagonal
        balancing of ``|Ā0 + B̄0K0|`` (powers of 2), a similarity under which the LMIs are
        congruent, the coordinates of the law's ``P`` with time measured in samples
        (``T ≈ diag(P_law⁻¹)^(1/2)`` and ``t' = t/h``, also exact; see ``_Coordinates``),
        and Clarabel's static regularisation at 1e-7 (its KKT factorisation is what fails
        on plants with fast actuators or high gains). ``backend="clarabel"`` solves in the
        balanced coordinates first, then (on a failure) in the user's, in the law's P
        coordinates, then balanced and regularised; ``backend="cvxpy"`` in the user's
        first, then regularised, balanced, the law's P coordinates. The answer is mapped
        back and checked in the user's coordinates (:func:`check_sampled_variables`);
        ``info["scaling_T"]``, ``info["time_scale"]`` and ``info["retry"]`` say which
        solve it came from. ``"none"``: one solve, in the user's coordinates.
        ``"balance"``: one solve, in the balanced coordinates; ``"lyapunov"``: one, in
        the law's P coordinates (the bisection of :func:`certify_max_sample_time` uses
        the one that certified its shortest interval). With ``"auto"``, when the direct
        form fails (not proved infeasible) in every coordinates tried, the cvxpy form is
        tried last, as Theorem 1 falls back to it.
    diagnose : bool
        When the certificate fails, run law (17) in the loop on frozen plants
        (:func:`law_frozen_check`) to say whether the deployed controller is unstable
        (default True; :func:`certify_max_sample_time` turns it off inside its bisection).
    """

    boundary_layer: float = 0.0
    hold_tol: float | None = None
    adaptive: bool = True
    backend: SampledBackend = "clarabel"
    solver: str = "CLARABEL"
    strictness: float = 1e-9
    certificate_rtol: float = 1e-6
    eig_margin: float = 1e-13
    recenter: float = 1e-3
    recenter_passed: bool = True
    solver_options: dict[str, Any] = field(default_factory=lambda: dict(SAMPLED_SOLVER_DEFAULTS))
    vertices: VertexSet | None = None
    scaling: Literal["auto", "balance", "lyapunov", "none"] = "auto"
    diagnose: bool = True

    def __post_init__(self) -> None:
        if self.vertices not in (None, "box", "polytope"):
            raise ParameterError(f"vertices must be 'box' or 'polytope'; got {self.vertices!r}")
        if self.backend not in _SAMPLED_BACKENDS:
            raise ParameterError(
                f"backend must be one of {_SAMPLED_BACKENDS}; got {self.backend!r}")
        if self.scaling not in _SCALINGS:
            raise ParameterError(
                f"scaling must be one of {_SCALINGS}; got {self.scaling!r}")
        as_positive_scalar(self.boundary_layer, "boundary_layer", allow_zero=True)
        if self.hold_tol is not None:
            as_positive_scalar(self.hold_tol, "hold_tol", allow_zero=True)
        as_positive_scalar(self.strictness, "strictness", allow_zero=True)
        as_positive_scalar(self.certificate_rtol, "certificate_rtol")
        as_positive_scalar(self.eig_margin, "eig_margin", allow_zero=True)
        as_positive_scalar(self.recenter, "recenter", allow_zero=True)


def check_sample_time(value: object, name: str = "sample_time") -> float:
    """A finite ``h > 0`` (``ParameterError``/``NonFiniteError`` otherwise)."""
    h = as_positive_scalar(value, name)
    if not math.isfinite(h):
        raise ParameterError(f"{name} must be finite; got {value!r}")
    return h


# ---------------------------------------------------------------------------- loop data
@dataclass(frozen=True, eq=False)
class SampledLoopData:
    """The matrices of the sampled loop at every corner pair, batched on the first axis.

    Attributes
    ----------
    theta, theta_hat : ndarray, shape (P, N)
        The ``4^N`` corner pairs of the bounding box.
    Ac, Ad : ndarray, shape (P, n̄, n̄)
        ``A_c(θ) = Ā(θ) - A_I`` (acts on ``x̄(t)``), ``A_d = A_I + B̄(θ)K(θ̂)`` (on ``x̄_k``).
    Bw : ndarray, shape (P, n̄, p + l)
    Cc : ndarray, shape (q, n̄)
        Columns of ``C`` on the plant state (the continuous part of ``z``).
    Dk : ndarray, shape (P, q, n̄)
        ``C_s + D K(θ̂)``: what ``z`` takes from ``x̄_k``.
    Gamma : ndarray, shape (q, p + l)
    Q : ndarray, shape (P, n̄, n̄)
        ``Σ_i (θ_i - θ̂_i) sym(P_law M_i) - c I``: ``x̄_kᵀQx̄_k <= 0`` along the law.
    switching_cost : float
        ``c = max(2·hold_tol, β/4)·s``.
    """

    theta: FloatArray
    theta_hat: FloatArray
    Ac: FloatArray
    Ad: FloatArray
    Bw: FloatArray
    Cc: FloatArray
    Dk: FloatArray
    Gamma: FloatArray
    Q: FloatArray
    switching_cost: float

    @property
    def n_pairs(self) -> int:
        return int(self.theta.shape[0])


def _design_parts(design: Any) -> tuple[AugmentedSystem, Ellipsoid, PerformanceWeights,
                                        FloatArray, FloatArray, FloatArray]:
    missing = [a for a in ("aug", "ellipsoid", "weights", "K0", "K", "P")
               if not hasattr(design, a)]
    if missing:
        raise ParameterError(
            "design must have attributes aug, ellipsoid, weights, K0, K, P (a "
            f"VariableGainDesign); missing {missing}")
    if getattr(design, "success", True) is False:
        raise ParameterError(
            f"the design did not succeed (status {getattr(design, 'status', '?')}): "
            "there are no gains to certify")
    aug, ell = design.aug, design.ellipsoid
    w = design.weights.checked_for(aug)
    return (aug, ell, w, np.asarray(design.K0, dtype=np.float64),
            np.asarray(design.K, dtype=np.float64), np.asarray(design.P, dtype=np.float64))


def resolved_options(design: Any, options: SampledDataOptions | None
                     ) -> SampledDataOptions:
    """``options`` (default :class:`SampledDataOptions`) with ``vertices=None`` replaced by
    the design's own vertex set (:func:`~.design_file.design_vertices`)."""
    opts = options or SampledDataOptions()
    if opts.vertices is not None:
        return opts
    from .design_file import design_vertices

    return replace(opts, vertices=cast(VertexSet, design_vertices(design)))


def sampled_split(aug: AugmentedSystem, weights: PerformanceWeights
                  ) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``A_I`` (the integrator rows of ``Ā_0``), ``C_c`` and ``C_s`` (the columns of ``C`` on
    the plant state and on ``ξ``), shapes ``(n̄, n̄)``, ``(q, n̄)``, ``(q, n̄)``.

    The sampled loop splits ``Ā_0`` and ``C`` this way: the integral is updated from the
    sampled state, and ``z`` weights the held ``ξ_k`` (module docstring).
    """
    n_int = aug.n_integrators
    a_int = np.zeros_like(aug.A0)
    a_int[:n_int] = aug.A0[:n_int]
    w = weights.checked_for(aug)
    cc = w.C.copy()
    cc[:, :n_int] = 0.0
    return a_int, cc, w.C - cc


def sampled_loop_data(design: Any, *, options: SampledDataOptions | None = None
                      ) -> SampledLoopData:
    """The matrices of the sampled-data LMIs at all ``4^N`` corner pairs.

    Parameters
    ----------
    design : VariableGainDesign or SampledDesign
        Anything with ``aug, ellipsoid, weights, K0, K, P``.
    options : SampledDataOptions, optional

    Returns
    -------
    SampledLoopData
    """
    opts = resolved_options(design, options)
    aug, ell, w, k0, k, p_law = _design_parts(design)
    law_kw: dict[str, float] = {"boundary_layer": opts.boundary_layer}
    if opts.hold_tol is not None:
        law_kw["hold_tol"] = opts.hold_tol
    law = AdaptiveLaw(aug, ell, k0, k, p_law, **law_kw)
    a_int, cc, cs = sampled_split(aug, w)
    theta, theta_hat = vertex_pairs(ell, cast(VertexSet, opts.vertices))  # resolved
    at = aug.A0 + np.einsum("pi,ijk->pjk", theta, aug.A)
    bt = aug.B0 + np.einsum("pi,ijk->pjk", theta, aug.B)
    bwt = aug.Bw0 + np.einsum("pi,ijk->pjk", theta, aug.Bw)
    kh = k0 + np.einsum("pi,ijk->pjk", theta_hat, k)
    cost = max(2.0 * law.hold_tol, 0.25 * law.boundary_layer) * law.switching_scale
    m_dirs = aug.A + aug.B @ k0
    sym = np.einsum("jk,ikl->ijl", p_law, m_dirs)
    sym = 0.5 * (sym + np.transpose(sym, (0, 2, 1)))  # sym(P_law M_i)
    q = np.einsum("pi,ijk->pjk", theta - theta_hat, sym) - cost * np.eye(aug.n_states)
    return SampledLoopData(
        theta=theta, theta_hat=theta_hat, Ac=at - a_int, Ad=a_int + bt @ kh, Bw=bwt, Cc=cc,
        Dk=cs + w.D @ kh, Gamma=w.Gamma, Q=q, switching_cost=float(cost))


# ---------------------------------------------------------------------------- the LMIs
Matrix = Any  # a NumPy array or a cvxpy expression


def sampled_lmi_blocks(
    loop: SampledLoopData, index: int, sample_time: float, variables: dict[str, Matrix],
    *, bmat: Callable[[list[list[Matrix]]], Matrix] = np.block,
) -> tuple[Matrix, Matrix]:
    r"""The two LMIs (``τ = 0`` and ``τ = h``) at one corner pair.

    Parameters
    ----------
    loop : SampledLoopData
    index : int
        The corner pair.
    sample_time : float
        ``h``.
    variables : dict
        ``P, U, P2, P3`` (n̄, n̄), ``N`` (3n̄ + p + l, n̄), ``sigma`` and ``delta`` (scalars):
        NumPy values to evaluate, cvxpy variables to build the SDP.
    bmat : callable
        ``np.block`` or ``cvxpy.bmat``.

    Returns
    -------
    F0, Fh : symmetric matrices of sizes ``3n̄ + p + l + q`` and that ``+ n̄``
        ``F0 ≺ 0`` and ``Fh ≺ 0`` prove the bound ``γ = sqrt(delta)`` (module docstring).
    """
    nb = loop.Ac.shape[1]
    la = loop.Bw.shape[2]
    q = loop.Cc.shape[0]
    P, U, P2, P3 = (variables[k] for k in ("P", "U", "P2", "P3"))
    N, sigma, delta = variables["N"], variables["sigma"], variables["delta"]
    h = sample_time
    ac, ad, bw, qm = loop.Ac[index], loop.Ad[index], loop.Bw[index], loop.Q[index]
    acl = ac + ad
    nx, nd, nv, nw = N[:nb], N[nb:2 * nb], N[2 * nb:3 * nb], N[3 * nb:]
    # ζ = [x̄; dx̄/dt; v; ω_a] with x̄_k = x̄ - h v. G = T L + N E_v with T = [P2ᵀ; P3ᵀ; 0; 0]
    # and L = [A_c + A_d, -I, -h A_d, B̄ω] (the descriptor equation); Φ = He(G) + ...
    z_nn, z_nw = np.zeros((nb, nb)), np.zeros((nb, la))
    g = [[P2.T @ acl, -P2.T, -h * (P2.T @ ad) + nx, P2.T @ bw],
         [P3.T @ acl, -P3.T, -h * (P3.T @ ad) + nd, P3.T @ bw],
         [z_nn, z_nn, nv, z_nw],
         [z_nw.T, z_nw.T, nw, np.zeros((la, la))]]
    G = bmat(g)
    # 2x̄ᵀP dx̄/dt, the law's inequality -σ x̄_kᵀQx̄_k (x̄_k = x̄ - h v) and -δ|ω_a|².
    extra = bmat([[-sigma * qm, P, (h * sigma) * qm, z_nw],
                  [P, z_nn, z_nn, z_nw],
                  [(h * sigma) * qm, z_nn, -(h * h * sigma) * qm, z_nw],
                  [z_nw.T, z_nw.T, z_nw.T, -delta * np.eye(la)]])
    phi = G + G.T + extra
    R = bmat([[loop.Cc + loop.Dk[index], np.zeros((q, nb)), -h * loop.Dk[index],
               loop.Gamma]])
    ud = bmat([[z_nn, z_nn, z_nn, z_nw],
               [z_nn, U, z_nn, z_nw],
               [z_nn, z_nn, z_nn, z_nw],
               [z_nw.T, z_nw.T, z_nw.T, np.zeros((la, la))]])
    f0 = bmat([[phi + ud, R.T], [R, -np.eye(q)]])
    fh = bmat([[phi, R.T, N],
               [R, -np.eye(q), np.zeros((q, nb))],
               [N.T, np.zeros((nb, q)), -U]])
    return (f0 + f0.T) / 2, (fh + fh.T) / 2


# ---------------------------------------------------------------------------- certificate
@dataclass(frozen=True, eq=False)
class SampledCertificate:
    """Outcome of :func:`certify_sampled`, checked with NumPy at all corner pairs.

    Attributes
    ----------
    success : bool
    status : DesignStatus
        ``OPTIMAL`` when the certificate passed; ``INFEASIBLE`` when the SDP has no solution
        (or the frozen check proves instability), ``SOLVER_FAILED``, or
        ``CERTIFICATE_FAILED`` when the solver's answer did not pass the NumPy check.
    message : str
    sample_time : float
    gamma_certified : float
        ``sqrt(max δ_min)`` over the corner pairs and both LMIs, computed by a Schur
        complement on the ``ω_a`` block from the solver's variables (``nan`` if none).
    gamma_checked : float
        ``gamma_certified (1 + rtol)``, the level at which the assembled LMIs were checked.
    lmi_max_eig : ndarray, shape (n_pairs, 2)
        ``λ_max`` of ``F0`` and ``Fh`` at ``gamma_checked`` per corner pair (must be < 0).
    theta, theta_hat : ndarray, shape (n_pairs, N)
    sigma : float
        The S-procedure multiplier of the law's inequality (0 when not adaptive).
    switching_cost : float
        ``c`` of the hold rule / boundary layer included in the LMI.
    boundary_layer, hold_tol : float
        The law the certificate is for.
    p_min_eig, u_min_eig : float
    frozen : FrozenSampledCheck
        The frozen loops at ``θ ∈ Δ`` and ``θ̂ ∈ ∂Δ`` (``pairs="reachable"``) at the same
        ``h``: necessary for the gains used with ``θ̂`` any signal on ∂Δ.
    law_frozen : LawFrozenCheck or None
        Law (17) in the loop on plants frozen at ``θ ∈ Δ``: necessary for the deployed
        controller (None when the solve did not get that far).
    info : dict
    """

    success: bool
    status: DesignStatus
    message: str
    sample_time: float
    gamma_certified: float
    gamma_checked: float
    lmi_max_eig: FloatArray
    theta: FloatArray
    theta_hat: FloatArray
    sigma: float
    switching_cost: float
    boundary_layer: float
    hold_tol: float
    p_min_eig: float
    u_min_eig: float
    frozen: FrozenSampledCheck
    info: dict[str, Any] = field(default_factory=dict)
    law_frozen: LawFrozenCheck | None = None

    @property
    def passed(self) -> bool:
        """Deprecated alias of :attr:`success` (removed in 0.3)."""
        from .._deprecation import warn_renamed

        warn_renamed("SampledCertificate.passed", "SampledCertificate.success")
        return self.success

    @property
    def margin(self) -> float:
        """``-max λ_max`` of the assembled LMIs at ``gamma_checked`` (> 0 when passed)."""
        if self.lmi_max_eig.size == 0 or not np.all(np.isfinite(self.lmi_max_eig)):
            return float("nan")
        return float(-np.max(self.lmi_max_eig))

    @property
    def sample_rate(self) -> float:
        """``1/h`` in Hz."""
        return 1.0 / self.sample_time


def _variables(nb: int, dz: int, adaptive: bool) -> dict[str, Any]:
    out: dict[str, Any] = {
        "P": cp.Variable((nb, nb), symmetric=True, name="P"),
        "U": cp.Variable((nb, nb), symmetric=True, name="U"),
        "P2": cp.Variable((nb, nb), name="P2"),
        "P3": cp.Variable((nb, nb), name="P3"),
        "N": cp.Variable((dz, nb), name="N"),
        "delta": cp.Variable(name="delta"),
    }
    out["sigma"] = cp.Variable(nonneg=True, name="sigma") if adaptive else cp.Constant(0.0)
    return out


def _equilibrated(F: FloatArray, keep: slice | None = None) -> FloatArray:
    """``D F D`` with ``D`` diagonal, ``D_ii`` the power of 2 nearest ``|F_ii|^(-1/2)`` (1 where
    ``F_ii`` is 0, and on the rows of ``keep``): a congruence, so the inertia is that of ``F``
    (Sylvester), and exact in floating point (powers of 2 only move exponents).

    Why: in badly scaled coordinates (a 5 ms actuator in mN m beside an integral state) the
    diagonal of an LMI block spans twelve orders of magnitude, and the eigenvalues of ``F``
    itself are known only to ``dim·ε·‖F‖``, which hides a negative definite direction of
    size ``|F_ii|``. Those of ``D F D`` (diagonal near -1) are resolved; a componentwise
    rounding error of ``F``'s entries is scaled with them, so the test is no weaker.
    """
    dg = np.abs(np.diag(F))
    ok = (dg > 0) & np.isfinite(dg)
    d = np.ones_like(dg)
    d[ok] = np.exp2(np.round(-0.5 * np.log2(dg[ok])))
    if keep is not None:
        d[keep] = 1.0
    return d[:, None] * F * d[None, :]


def _delta_min(F: FloatArray, w_idx: slice, delta_used: float) -> float:
    """Least ``δ`` with ``F(δ) ≺ 0`` given ``F`` assembled at ``delta_used`` (Schur on ω).

    Computed on :func:`_equilibrated` ``F`` with the ``ω`` rows unscaled: the Schur
    complement on ``ω`` is invariant under a congruence of the other rows."""
    F = _equilibrated(F, keep=w_idx)
    n = F.shape[0]
    rest = np.r_[0:w_idx.start, w_idx.stop:n]
    frr = F[np.ix_(rest, rest)]
    if np.linalg.eigvalsh(frr)[-1] >= 0:
        return float("inf")
    frw = F[np.ix_(rest, np.r_[w_idx])]
    fww = F[w_idx, w_idx] + delta_used * np.eye(w_idx.stop - w_idx.start)
    s = fww - frw.T @ np.linalg.solve(frr, frw)
    return float(np.linalg.eigvalsh(0.5 * (s + s.T))[-1])


def _numeric(variables: dict[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, var in variables.items():
        val = var.value
        if val is None:
            raise ValueError(key)
        out[key] = np.asarray(val, dtype=np.float64) if np.ndim(val) else float(val)
    for key in ("P", "U"):
        out[key] = 0.5 * (out[key] + out[key].T)
    return out


def check_sampled_variables(
    loop: SampledLoopData, sample_time: float, values: dict[str, Any], *, rtol: float,
    eig_margin: float,
) -> tuple[float, float, FloatArray, list[str]]:
    """Verify numerical LMI variables at all corner pairs (NumPy only).

    Every matrix is tested through its :func:`_equilibrated` form ``D F D`` (a power-of-2
    diagonal congruence computed from ``F`` alone, so nothing of the solver enters): ``P, U``
    need ``λ_min(DPD) > eig_margin·max(1, λ_max(DPD))``, each LMI block
    ``λ_max(DFD) < -eig_margin·max(1, ‖DFD‖₂)``.

    Returns
    -------
    gamma_certified, gamma_checked, lmi_max_eig (n_pairs, 2), messages
        ``lmi_max_eig`` holds ``λ_max(DFD)`` (its sign is that of ``λ_max(F)``).
    """
    msgs: list[str] = []
    nb = loop.Ac.shape[1]
    la = loop.Bw.shape[2]
    w_idx = slice(3 * nb, 3 * nb + la)
    for key in ("P", "U"):
        ev = np.linalg.eigvalsh(_equilibrated(values[key]))
        if not ev[0] > eig_margin * max(1.0, ev[-1]):
            msgs.append(f"{key} is not positive definite (λ_min = {ev[0]:.3g})")
    if values["sigma"] < 0:
        msgs.append(f"the multiplier σ = {values['sigma']:.3g} is negative")
    probe = dict(values, delta=0.0)
    deltas = np.empty((loop.n_pairs, 2))
    for p in range(loop.n_pairs):
        for j, F in enumerate(sampled_lmi_blocks(loop, p, sample_time, probe)):
            deltas[p, j] = _delta_min(F, w_idx, 0.0)
    dmax = float(np.max(deltas))
    gcert = math.sqrt(max(dmax, 0.0)) if math.isfinite(dmax) else float("inf")
    if not math.isfinite(gcert):
        worst = int(np.argmax(deltas))
        pw, jw = worst // 2, worst % 2
        msgs.append(f"the LMI at τ = {'0h'[jw]} fails outside the ω_a block at corner pair "
                    f"θ = {loop.theta[pw]}, θ̂ = {loop.theta_hat[pw]}: no γ works")
        return gcert, float("nan"), np.full((loop.n_pairs, 2), np.nan), msgs
    gchk = gcert * (1.0 + rtol) if gcert > 0 else rtol
    checked = dict(values, delta=gchk**2)
    lmax = np.empty((loop.n_pairs, 2))
    for p in range(loop.n_pairs):
        for j, F in enumerate(sampled_lmi_blocks(loop, p, sample_time, checked)):
            ev = np.linalg.eigvalsh(_equilibrated(F))
            lmax[p, j] = ev[-1]
            if not ev[-1] < -eig_margin * max(1.0, float(np.max(np.abs(ev)))):
                msgs.append(
                    f"the LMI at τ = {'0h'[j]} has λ_max = {ev[-1]:.3g} at corner pair "
                    f"θ = {loop.theta[p]}, θ̂ = {loop.theta_hat[p]} (γ = {gchk:.6g})")
    return gcert, gchk, lmax, msgs[:5]


@single_blas_thread
def certify_sampled(
    design: Any, sample_time: float, *, options: SampledDataOptions | None = None,
) -> SampledCertificate:
    r"""Sampled-data certificate of ``design`` run by a sampled controller with period ``h``.

    Solves for the variables of the input-delay LMIs (module docstring; Fridman 2010) at all
    ``4^N`` corner pairs and verifies them with NumPy: ``P, U ≻ 0``, ``σ >= 0`` and both
    assembled LMIs negative definite with a margin at ``γ_checked``.

    Parameters
    ----------
    design : VariableGainDesign or SampledDesign
        Gains ``K0, K1..KN`` and the law's ``P`` (eq 17).
    sample_time : float
        ``h > 0`` in seconds.
    options : SampledDataOptions, optional
        The law's ``boundary_layer``/``hold_tol`` and the solver settings.

    Returns
    -------
    SampledCertificate
        ``passed`` (status ``OPTIMAL``) means: :class:`~adaptive_hinf.control.SampledController`
        with this law and ``integral_rule="forward_euler"`` on the linear plant (eq 7, 10)
        is exponentially stable and, from rest, ``‖z‖₂ <= gamma_certified ‖ω_a‖₂`` for every
        ``θ(t) ∈ Δ`` and every reference held between samples.

    Raises
    ------
    ParameterError
        If ``sample_time`` is not a finite positive number or the design failed.

    Notes
    -----
    The trapezoid integral rule is not covered (its ``ξ_k`` depends on ``e_k``); use
    ``forward_euler``, the default of :class:`SampledController` and of
    :func:`~adaptive_hinf.simulation.simulate`.

    Examples
    --------
    >>> from adaptive_hinf.models import augment_with_integrator
    >>> from adaptive_hinf.plants import paper_yaw_ellipsoid, paper_yaw_system
    >>> from adaptive_hinf.plants import paper_gains, paper_yaw_weights
    >>> from adaptive_hinf.synthesis import evaluate_variable_gains
    >>> aug = augment_with_integrator(paper_yaw_system())
    >>> d = evaluate_variable_gains(aug, paper_yaw_ellipsoid(), paper_yaw_weights(),
    ...                             *paper_gains())
    >>> c = certify_sampled(d, 0.01)  # 100 Hz
    >>> c.success, round(c.gamma_certified, 2), c.frozen.unstable
    (True, 2.54, False)
    """
    h = check_sample_time(sample_time)
    opts = resolved_options(design, options)
    loop = sampled_loop_data(design, options=opts)
    frozen = frozen_sampled_check(design, h, pairs="reachable")
    # Necessary for the LMIs themselves: θ = θ̂ at the vertices (adaptive or not), every
    # vertex pair when robust (σ = 0). Not a statement on the deployed controller.
    verts = cast(VertexSet, opts.vertices)  # resolved above
    lmi_frozen = (frozen_sampled_check(design, h, pairs="vertices", vertices=verts)
                  if opts.adaptive else _frozen_at(design, h, loop.theta, loop.theta_hat,
                                                   verts))
    law_hold = (opts.hold_tol if opts.hold_tol is not None
                else AdaptiveLaw.from_design(design).hold_tol)
    law_box: list[LawFrozenCheck] = []

    def deployed() -> LawFrozenCheck:
        if not law_box:
            law_box.append(law_frozen_check(design, h, options=opts))
        return law_box[0]

    def result(status: DesignStatus, message: str, gcert: float = float("nan"),
               gchk: float = float("nan"), lmax: FloatArray | None = None,
               values: dict[str, Any] | None = None,
               info: dict[str, Any] | None = None) -> SampledCertificate:
        pmin = umin = float("nan")
        sig = float("nan")
        if values is not None:
            pmin = float(np.linalg.eigvalsh(values["P"])[0])
            umin = float(np.linalg.eigvalsh(values["U"])[0])
            sig = float(values["sigma"])
        return SampledCertificate(
            success=status is DesignStatus.OPTIMAL, status=status, message=message,
            sample_time=h, gamma_certified=gcert, gamma_checked=gchk,
            lmi_max_eig=np.full((loop.n_pairs, 2), np.nan) if lmax is None else lmax,
            theta=loop.theta, theta_hat=loop.theta_hat, sigma=sig,
            switching_cost=loop.switching_cost, boundary_layer=opts.boundary_layer,
            hold_tol=float(law_hold), p_min_eig=pmin, u_min_eig=umin, frozen=frozen,
            info=info or {}, law_frozen=law_box[0] if law_box else None)

    def deployed_text() -> str:
        if not opts.diagnose:
            return ("θ̂ held on ∂Δ: " + frozen.describe() if frozen.unstable
                    else "every frozen loop with θ̂ on ∂Δ is stable")
        law = deployed()
        if law.unstable:
            return ("the deployed controller is unstable there: " + law.describe()
                    + "; sample faster or design for this interval "
                    "(design_for_sample_time)")
        more = ("" if opts.vertices != "box" else
                "; try SampledDataOptions(vertices='polytope'), whose vertices are closer "
                "to Δ")
        return ("the deployed controller is not shown unstable (" + law.describe()
                + "; " + ("θ̂ held on ∂Δ: " + frozen.describe() if frozen.unstable
                          else "every frozen loop with θ̂ on ∂Δ is stable") + ")" + more)

    if lmi_frozen.unstable:
        return result(DesignStatus.INFEASIBLE,
                      f"the sampled-data LMIs on the {opts.vertices} vertices cannot hold at "
                      f"h = {h:.6g} s ({1 / h:.4g} Hz): {lmi_frozen.describe()}. "
                      + deployed_text())
    user = _Coordinates()
    balanced = user
    lyapunov = _Coordinates(alpha=h)
    if opts.scaling != "none":
        t_bal = _sampled_scaling(design)
        if not np.all(t_bal == 1.0):
            balanced = _Coordinates(t=t_bal)
        t_lyap = _lyapunov_scaling(design)
        lyapunov = _Coordinates(t=None if np.all(t_lyap == 1.0) else t_lyap, alpha=h)
    regularised = opts
    if (opts.backend == "clarabel" or opts.solver.upper() == "CLARABEL") and (
            "static_regularization_constant" not in opts.solver_options):
        regularised = replace(opts, solver_options={
            **opts.solver_options, "static_regularization_constant": 1e-7})
    # The coordinates of the law's P with time in samples (_lyapunov_scaling, _Coordinates):
    # what certifies the airframes with a fast actuator (a 5 ms motor beside an integral
    # state), where the balanced coordinates leave the KKT system singular.
    in_lyapunov = (_LYAPUNOV_RETRY, opts, lyapunov)
    retries: list[tuple[str, SampledDataOptions, _Coordinates]] = []
    # the earlier formulation, the last resort of the direct one (as for Theorem 1)
    as_cvxpy = ("the cvxpy form", replace(opts, backend="cvxpy"), user)
    if opts.scaling == "none":
        first = user
    elif opts.scaling == "balance":
        first = balanced
    elif opts.scaling == "lyapunov":
        first = lyapunov
    elif opts.backend == "clarabel" and balanced.t is not None:
        # The direct form is solved in the balanced coordinates first (its KKT system is
        # badly scaled in the user's on plants whose states differ by orders of magnitude,
        # the paper's among them); then in the user's, in the law's P coordinates with
        # time in samples, balanced and regularised, then as cvxpy (the law's P
        # coordinates after the user's: the paper's certificates keep their figures).
        first = balanced
        retries += [("the user's coordinates", opts, user), in_lyapunov,
                    ("Clarabel static regularisation 1e-7", regularised, balanced), as_cvxpy]
    else:
        # Retries when the solver fails: Clarabel's static regularisation raised (its KKT
        # factorisation is what breaks on these SDPs), then the balanced coordinates, then
        # the law's P coordinates with time in samples.
        first = user
        if regularised is not opts:
            retries.append(("Clarabel static regularisation 1e-7", regularised, user))
        if balanced.t is not None:
            retries.append(("balanced state scaling", regularised, balanced))
        retries.append(in_lyapunov)
    status, message, info, values, checked = _sampled_sdp(loop, h, opts, first)
    tried: list[str] = []
    for what, o2, coords in retries:
        if status is None or status is DesignStatus.INFEASIBLE:
            break  # solved, or infeasibility proved by the solver: nothing to retry
        status_r, message_r, info_r, values_r, checked_r = _sampled_sdp(loop, h, o2, coords)
        where = coords.describe()
        tried.append(what + (f" ({where})" if where else ""))
        if (status_r is None or status_r is DesignStatus.CERTIFICATE_FAILED
                or status_r is DesignStatus.INFEASIBLE):
            info_r = {**info_r, "retry": what, "first_attempt": message}
            status, message, info, values, checked = (status_r, message_r, info_r,
                                                      values_r, checked_r)
    if status is not None and tried:
        message += "; the retries (" + ", ".join(tried) + ") also failed"
    if status is not None and status is not DesignStatus.CERTIFICATE_FAILED:
        if opts.diagnose and deployed().unstable:
            return result(DesignStatus.INFEASIBLE,
                          f"not certifiable at h = {h:.6g} s ({1 / h:.4g} Hz): "
                          + deployed_text(), info=info)
        if status is DesignStatus.SOLVER_FAILED:
            message += "; " + deployed_text()
        if status is DesignStatus.INFEASIBLE:
            message = (f"the sampled-data LMIs on the {opts.vertices} vertices are "
                       f"infeasible at h = {h:.6g} s ({1 / h:.4g} Hz) for these gains; "
                       + deployed_text())
        return result(status, message, info=info)
    assert values is not None and checked is not None
    gcert, gchk, lmax, msgs = checked
    if msgs:
        if opts.diagnose and deployed().unstable:
            return result(DesignStatus.INFEASIBLE,
                          f"not certifiable at h = {h:.6g} s ({1 / h:.4g} Hz): "
                          + deployed_text(), info=info)
        return result(DesignStatus.CERTIFICATE_FAILED,
                      "the solver's answer failed the NumPy check: " + "; ".join(msgs)
                      + ". Try a shorter interval, tighter solver tolerances or another "
                      "solver; " + deployed_text(), gcert, gchk, lmax, values, info)
    return result(DesignStatus.OPTIMAL,
                  f"certified γ_h = {gcert:.6g} at h = {h:.6g} s ({1 / h:.4g} Hz) at all "
                  f"{loop.n_pairs} {opts.vertices} vertex pairs (σ = "
                  f"{values['sigma']:.3g}, switching cost c = {loop.switching_cost:.3g})"
                  + ("" if "retry" not in info else f"; solved after a retry: {info['retry']}"),
                  gcert, gchk, lmax, values, info)


def _sampled_scaling(design: Any) -> FloatArray:
    """Diagonal state scaling (powers of 2) balancing the nominal loop ``|Ā0 + B̄0K0|``."""
    aug, _, _, k0, _, _ = _design_parts(design)
    _, (t, _perm) = sla.matrix_balance(np.abs(aug.A0 + aug.B0 @ k0), permute=False,
                                       separate=True)
    return np.asarray(t, dtype=np.float64)


def _lyapunov_scaling(design: Any) -> FloatArray:
    """Diagonal state scaling (powers of 2) ``T ≈ diag(X)^(1/2)``, ``X = P_law⁻¹``: in
    ``x̄ = T x̃`` Theorem 1's ``X`` becomes ``T⁻¹XT⁻¹``, whose diagonal is within a factor 2
    of 1 (the state scaled by the size of the design's invariant ellipsoid on each axis).
    Ones if ``X`` has a diagonal entry that is not finite and positive."""
    _, _, _, _, _, p_law = _design_parts(design)
    x = np.linalg.inv(p_law)
    dx = np.abs(np.diag(x))
    if not (np.all(np.isfinite(dx)) and np.all(dx > 0)):
        return np.ones(p_law.shape[0])
    return np.exp2(np.round(0.5 * np.log2(dx)))


@dataclass(frozen=True, eq=False)
class _Coordinates:
    """Where a sampled-data SDP is solved: ``x̄ = diag(t) x̃`` and time in units of ``α``
    (``t' = t/α``, so ``h' = h/α``).

    Both are exact. The state change is a similarity (the LMIs congruent). The time change
    maps ``A_c, A_d, B̄ω`` to ``α A_c, α A_d, α B̄ω`` and ``h`` to ``h/α`` with ``C``, ``Γ``,
    ``Q`` and γ unchanged; the LMIs of the two problems are congruent by
    ``blockdiag(I, αI, αI, I)`` on ``ζ = [x̄; dx̄/dt; v; ω_a]`` (and ``α`` on the ``N``
    column of the ``τ = h`` block), so a solution maps back by ``P = αP̃``, ``U = α²Ũ``,
    ``P2 = αP̃2``, ``P3 = α²P̃3``, ``N = α·blockdiag(I, αI, αI, I) Ñ``, ``σ``, ``δ`` unchanged
    (:meth:`back`). Measuring time in samples (``α = h``) puts the derivative blocks
    on the scale of the state blocks, which the solver's KKT system needs on plants with a
    fast actuator.
    """

    t: FloatArray | None = None
    alpha: float = 1.0

    def loop(self, loop: SampledLoopData) -> SampledLoopData:
        scaled = loop if self.t is None else _scaled_loop(loop, self.t)
        if self.alpha == 1.0:
            return scaled
        a = self.alpha
        return replace(scaled, Ac=a * scaled.Ac, Ad=a * scaled.Ad, Bw=a * scaled.Bw)

    def sample_time(self, h: float) -> float:
        return h / self.alpha

    def back(self, values: dict[str, Any], nb: int, la: int) -> dict[str, Any]:
        """The solution in the user's coordinates and time."""
        out = dict(values)
        a = self.alpha
        if a != 1.0:
            n = np.asarray(values["N"])
            out.update(P=a * values["P"], U=a * a * values["U"], P2=a * values["P2"],
                       P3=a * a * values["P3"],
                       N=np.concatenate([a * n[:nb], a * a * n[nb:3 * nb], a * n[3 * nb:]]))
        return out if self.t is None else _unscale_values(out, self.t, la)

    def describe(self) -> str:
        parts = [] if self.t is None else [f"T = {self.t.tolist()}"]
        if self.alpha != 1.0:
            parts.append(f"time in units of {self.alpha:.6g} s")
        return ", ".join(parts)


def _scaled_loop(loop: SampledLoopData, t: FloatArray) -> SampledLoopData:
    """The loop in ``x̄ = diag(t) x̃``: ``T⁻¹(·)T`` for A_c, A_d, ``T⁻¹B̄ω``, ``C T``,
    ``T Q T`` (a similarity, so the LMIs are the same up to a congruence)."""
    ti = 1.0 / t
    return SampledLoopData(
        theta=loop.theta, theta_hat=loop.theta_hat, Ac=ti[None, :, None] * loop.Ac * t,
        Ad=ti[None, :, None] * loop.Ad * t, Bw=ti[None, :, None] * loop.Bw,
        Cc=loop.Cc * t, Dk=loop.Dk * t, Gamma=loop.Gamma,
        Q=t[None, :, None] * loop.Q * t, switching_cost=loop.switching_cost)


def _unscale_values(values: dict[str, Any], t: FloatArray, la: int) -> dict[str, Any]:
    """Variables of the scaled SDP in the user's coordinates: ``P = T⁻¹P̃T⁻¹`` (and U, P2,
    P3), ``N = blockdiag(T⁻¹, T⁻¹, T⁻¹, I) Ñ T⁻¹``."""
    ti = 1.0 / t
    out = dict(values)
    for key in ("P", "U", "P2", "P3"):
        out[key] = ti[:, None] * values[key] * ti[None, :]
    d = np.concatenate([ti, ti, ti, np.ones(la)])
    out["N"] = d[:, None] * values["N"] * ti[None, :]
    return out


#: What a back-end returns: ``(status, message, info, values, recenter)`` with ``status``
#: None when solved, ``values`` the variables in the coordinates of the loop it was given
#: and ``recenter(δ)`` the margin-maximising variables at ``δ`` fixed (None on failure).
_SDPOutcome = tuple[DesignStatus | None, str, dict[str, Any], dict[str, Any] | None,
                    Callable[[float], dict[str, Any] | None]]


def _sdp_cvxpy(loop: SampledLoopData, h: float, opts: SampledDataOptions) -> _SDPOutcome:
    """The sampled-data SDP as cvxpy expressions (``backend="cvxpy"``)."""
    nb = loop.Ac.shape[1]
    dz = 3 * nb + loop.Bw.shape[2]
    variables = _variables(nb, dz, opts.adaptive)
    eps = opts.strictness
    cons: list[cp.Constraint] = [variables["P"] >> eps * np.eye(nb),
                                 variables["U"] >> eps * np.eye(nb)]
    for p in range(loop.n_pairs):
        for F in sampled_lmi_blocks(loop, p, h, variables, bmat=cp.bmat):
            cons.append(F << -eps * np.eye(F.shape[0]))
    problem = cp.Problem(cp.Minimize(variables["delta"]), cons)
    status, message, info = solve_problem(problem, opts.solver, opts.solver_options)

    def recenter(delta: float) -> dict[str, Any] | None:
        tm = cp.Variable(name="t")
        fixed = dict(variables, delta=delta)
        cons2: list[cp.Constraint] = [variables["P"] >> tm * np.eye(nb),
                                      variables["U"] >> tm * np.eye(nb), tm <= 1.0]
        for p in range(loop.n_pairs):
            for F in sampled_lmi_blocks(loop, p, h, fixed, bmat=cp.bmat):
                cons2.append(F << -tm * np.eye(F.shape[0]))
        status2, _, _ = solve_problem(cp.Problem(cp.Maximize(tm), cons2), opts.solver,
                                      opts.solver_options)
        if status2 is not None:
            return None
        try:
            vals = _numeric({k: v for k, v in variables.items() if k != "delta"})
        except ValueError:
            return None
        vals["delta"] = delta
        return vals

    if status is not None:
        return status, message, info, None, recenter
    try:
        values = _numeric(variables)
    except ValueError:
        return (DesignStatus.SOLVER_FAILED, "the solver returned no values; try another "
                "solver", info, None, recenter)
    return None, "", info, values, recenter


def _sdp_clarabel(loop: SampledLoopData, h: float, opts: SampledDataOptions
                  ) -> _SDPOutcome:
    """The sampled-data SDP as Clarabel conic data (``backend="clarabel"``, the default)."""
    from . import _sampled_conic

    settings = {**DIRECT_SOLVER_DEFAULTS, **opts.solver_options}
    t0 = time.perf_counter()
    lmis, layout = _sampled_conic.certificate_lmis(loop, h, adaptive=opts.adaptive)
    t_build = time.perf_counter() - t0
    status, x, info = _sampled_conic.solve_affine(lmis, strictness=opts.strictness,
                                                  settings=settings)
    info = {**info, "backend": "clarabel", "time_build": t_build}

    def recenter(delta: float) -> dict[str, Any] | None:
        return _sampled_conic.recenter_certificate(lmis, layout, delta, settings=settings)

    if status in ("PrimalInfeasible", "AlmostPrimalInfeasible"):
        return (DesignStatus.INFEASIBLE, f"the solver reports the LMIs infeasible ({status})",
                info, None, recenter)
    if x is None:
        return (DesignStatus.SOLVER_FAILED, f"Clarabel stopped with status {status}; try "
                "SampledDataOptions(backend='cvxpy') or other solver_options", info, None,
                recenter)
    try:
        values = _sampled_conic.solution_values(layout, x)
    except ValueError:
        return (DesignStatus.SOLVER_FAILED, "the solver returned non-finite values", info,
                None, recenter)
    return None, "", info, values, recenter


#: The back-ends of :func:`_sampled_sdp`, by ``SampledDataOptions.backend``.
_SDP_BACKENDS: dict[str, Callable[[SampledLoopData, float, SampledDataOptions],
                                  _SDPOutcome]] = {
    "clarabel": _sdp_clarabel, "cvxpy": _sdp_cvxpy}


def _sampled_sdp(user: SampledLoopData, h: float, opts: SampledDataOptions,
                 coords: _Coordinates
                 ) -> tuple[DesignStatus | None, str, dict[str, Any], dict[str, Any] | None,
                            tuple[float, float, FloatArray, list[str]] | None]:
    """Solve the sampled-data SDP of the user's loop ``user`` in the coordinates ``coords``
    and check the answer, mapped back, on ``user``. Returns ``(status, message, info,
    values, (γ_cert, γ_checked, λ_max, messages))``; ``status`` None: solved."""
    nb, la = user.Ac.shape[1], user.Bw.shape[2]

    def back(vals: dict[str, Any]) -> dict[str, Any]:
        return coords.back(vals, nb, la)

    status, message, info, raw, recenter = _SDP_BACKENDS[opts.backend](
        coords.loop(user), coords.sample_time(h), opts)
    if coords.t is not None:
        info = {**info, "scaling_T": coords.t.tolist()}
    if coords.alpha != 1.0:
        info = {**info, "time_scale": coords.alpha}
    if status is not None or raw is None:
        return status or DesignStatus.SOLVER_FAILED, message, info, None, None
    values = back(raw)
    checked = check_sampled_variables(user, h, values, rtol=opts.certificate_rtol,
                                      eig_margin=opts.eig_margin)
    info["gamma_solver"] = math.sqrt(max(float(raw["delta"]), 0.0))
    if opts.recenter > 0 and (checked[3] or (
            opts.recenter_passed and not _margin_resolved_unequilibrated(
                user, h, values, checked[1], opts.eig_margin))):
        # The minimum-γ point sits on the boundary of the LMIs: back γ off by a relative
        # ``recenter`` and maximise the margin t (F ≼ -tI) instead. Tried whenever the
        # margin is not resolved without the check's equilibration (the criterion of the
        # check before it equilibrated, so that certificates keep their figures); the
        # recentred answer is kept unless it fails where the minimum-γ one passed.
        info["recentered"] = True
        centred = recenter((info["gamma_solver"] * (1 + opts.recenter)) ** 2)
        if centred is not None:
            c_values = back(centred)
            c_checked = check_sampled_variables(
                user, h, c_values, rtol=opts.certificate_rtol, eig_margin=opts.eig_margin)
            if checked[3] or not c_checked[3]:
                values, checked = c_values, c_checked
    status_out = DesignStatus.CERTIFICATE_FAILED if checked[3] else None
    return status_out, "", info, values, checked


def _margin_resolved_unequilibrated(loop: SampledLoopData, h: float, values: dict[str, Any],
                                    gamma_checked: float, eig_margin: float) -> bool:
    """Whether ``P, U`` and every LMI block at ``γ_checked`` pass the margins of
    :func:`check_sampled_variables` *without* its equilibration (``‖F‖`` for ``‖DFD‖``):
    only :func:`_sampled_sdp`'s choice to recenter reads it, never the verdict."""
    if not math.isfinite(gamma_checked):
        return False
    for key in ("P", "U"):
        ev = np.linalg.eigvalsh(values[key])
        if not ev[0] > eig_margin * max(1.0, ev[-1]):
            return False
    at = dict(values, delta=gamma_checked**2)
    for p in range(loop.n_pairs):
        for F in sampled_lmi_blocks(loop, p, h, at):
            ev = np.linalg.eigvalsh(F)
            if not ev[-1] < -eig_margin * max(1.0, float(np.max(np.abs(ev)))):
                return False
    return True


@single_blas_thread
def continuous_limit_gamma(design: Any, *, options: SampledDataOptions | None = None
                           ) -> float:
    r"""The ``h → 0`` limit of :func:`certify_sampled`: the same LMI family in continuous time.

    Minimises ``γ`` over ``P ≻ 0`` and ``σ >= 0`` subject to
    ``[[He(P(A_c + A_d)) - σQ, P B̄_ω, (C + DK)ᵀ], [*, -γ²I, Γᵀ], [*, *, -I]] ≺ 0`` at every
    corner pair (the law's inequality used at ``x̄(t)``). With ``P = P_law`` and ``σ = 1`` this
    is LMI (16) of Theorem 1 in P-form, so the value is at most the design's certified γ
    (plus the switching cost). Returns ``nan`` if the solver fails, ``inf`` if infeasible.
    """
    opts = resolved_options(design, options)
    loop = sampled_loop_data(design, options=opts)
    nb, la, q = loop.Ac.shape[1], loop.Bw.shape[2], loop.Cc.shape[0]
    P = cp.Variable((nb, nb), symmetric=True)
    sigma = cp.Variable(nonneg=True) if opts.adaptive else cp.Constant(0.0)
    delta = cp.Variable()
    eps = opts.strictness
    cons: list[cp.Constraint] = [P >> eps * np.eye(nb)]
    for p in range(loop.n_pairs):
        a = loop.Ac[p] + loop.Ad[p]
        c = loop.Cc + loop.Dk[p]
        F = cp.bmat([[P @ a + a.T @ P - sigma * loop.Q[p], P @ loop.Bw[p], c.T],
                     [loop.Bw[p].T @ P, -delta * np.eye(la), loop.Gamma.T],
                     [c, loop.Gamma, -np.eye(q)]])
        cons.append((F + F.T) / 2 << -eps * np.eye(nb + la + q))
    problem = cp.Problem(cp.Minimize(delta), cons)
    status, _, _ = solve_problem(problem, opts.solver, opts.solver_options)
    if status is DesignStatus.INFEASIBLE:
        return float("inf")
    if status is not None:
        return float("nan")
    return math.sqrt(max(value_of(delta), 0.0))


# ---------------------------------------------------------------------------- necessary check
#: Which frozen pairs :func:`frozen_sampled_check` examines (see there).
FrozenPairs = Literal["box", "reachable", "vertices"]
_PAIR_SETS = ("box", "reachable", "vertices")
#: What a frozen instability proves, per pair set (the text the reports print).
_PAIR_MEANING = {
    "box": "θ̂ held at a corner of the bounding box (outside Δ when N > 1: law (17) never "
           "produces it); necessary for the box LMIs with σ = 0 only",
    "reachable": "the gains K(θ̂) with θ̂ held on ∂Δ, where law (17) puts it, and θ ∈ Δ; "
                 "necessary for the robust certificate (adaptive=False)",
    "vertices": "θ = θ̂ at a vertex of the polytope the LMIs use; necessary for those LMIs "
                "(adaptive or not), not for the deployed controller",
}


def exceeds_one_text(value: float) -> str:
    """``value`` with enough digits to show on which side of 1 it is ("1 + 4.1e-05")."""
    if not math.isfinite(value) or abs(value - 1.0) >= 1e-3:
        return f"{value:.4g}"
    return f"1 {'+' if value >= 1 else '-'} {abs(value - 1.0):.2g}"


@dataclass(frozen=True, eq=False)
class FrozenSampledCheck:
    """Exact ZOH discretisation of frozen sampled loops at a set of pairs ``(θ, θ̂)``.

    For constant ``(θ, θ̂)`` the sampled loop is the linear recursion
    ``x̄_{k+1} = (Φ_d + Γ_d K(θ̂)) x̄_k`` with ``Φ_d = [[I, -hC1], [0, e^{A(θ)h}]]`` and
    ``Γ_d = [0; ∫_0^h e^{A(θ)s}ds B(θ)]`` (``scipy.linalg.expm`` of the block matrix
    ``[[A, B], [0, 0]] h``). A spectral radius above 1 at a pair means the sampled
    controller with ``θ̂`` held at that value diverges on the plant frozen at that ``θ``;
    what that proves depends on the pair set (``meaning``): a *necessary* condition, the
    converse does not hold.

    Attributes
    ----------
    sample_time : float
    spectral_radius : ndarray, shape (n_pairs,)
    theta, theta_hat : ndarray, shape (n_pairs, N)
    pairs : {"box", "reachable", "vertices"}
        The pair set (:func:`frozen_sampled_check`).
    """

    sample_time: float
    spectral_radius: FloatArray
    theta: FloatArray
    theta_hat: FloatArray
    pairs: str = "box"

    @property
    def meaning(self) -> str:
        """Which controller an instability found here belongs to."""
        return _PAIR_MEANING.get(self.pairs, self.pairs)

    @property
    def max_spectral_radius(self) -> float:
        return float(np.max(self.spectral_radius))

    @property
    def unstable(self) -> bool:
        """Whether some frozen loop has spectral radius >= 1 (certainly not stable)."""
        return bool(self.max_spectral_radius >= 1.0)

    @property
    def worst_theta(self) -> FloatArray:
        return self.theta[int(np.argmax(self.spectral_radius))]

    @property
    def worst_theta_hat(self) -> FloatArray:
        return self.theta_hat[int(np.argmax(self.spectral_radius))]

    def describe(self) -> str:
        """One line: the worst pair, its spectral radius with enough digits, the meaning."""
        return (f"spectral radius {exceeds_one_text(self.max_spectral_radius)} at "
                f"θ = {np.array2string(self.worst_theta, precision=4)}, θ̂ = "
                f"{np.array2string(self.worst_theta_hat, precision=4)} ({self.meaning})")


def _zoh_loop(aug: AugmentedSystem, theta: FloatArray, h: float
              ) -> tuple[FloatArray, FloatArray]:
    """``(Φ_d, Γ_d)`` of the augmented plant frozen at ``θ``, sampled with period ``h``;
    ``θ`` of shape ``(N,)`` or a stack ``(S, N)`` (one batched ``expm``)."""
    th = np.asarray(theta, dtype=np.float64)
    single = th.ndim == 1
    th = th.reshape(-1, aug.n_params)
    n_int, nb, m = aug.n_integrators, aug.n_states, aug.n_inputs
    n = nb - n_int
    c1 = -aug.A0[:n_int, n_int:]
    plant = aug.plant
    a = plant.A0 + np.einsum("si,ijk->sjk", th, plant.A)
    b = plant.B0 + np.einsum("si,ijk->sjk", th, plant.B)
    blk = np.zeros((th.shape[0], n + m, n + m))
    blk[:, :n, :n], blk[:, :n, n:] = a, b
    e = sla.expm(blk * h)
    phi_d = np.broadcast_to(np.eye(nb), (th.shape[0], nb, nb)).copy()
    phi_d[:, :n_int, n_int:] = -h * c1
    phi_d[:, n_int:, n_int:] = e[:, :n, :n]
    gam_d = np.zeros((th.shape[0], nb, m))
    gam_d[:, n_int:] = e[:, :n, n:]
    if not (np.all(np.isfinite(phi_d)) and np.all(np.isfinite(gam_d))):
        # an overflow of the discretisation is not a divergence of the loop: say so
        raise FloatingPointError(f"the ZOH discretisation at h = {h:.6g} s overflows")
    return (phi_d[0], gam_d[0]) if single else (phi_d, gam_d)


def _frozen_at(design: Any, h: float, theta: FloatArray, theta_hat: FloatArray,
               vertices: VertexSet) -> FrozenSampledCheck:
    """Frozen check at given pairs (every vertex pair of the LMIs of a robust certificate)."""
    aug, _, _, k0, k, _ = _design_parts(design)
    uniq, inverse = np.unique(theta, axis=0, return_inverse=True)
    phi_d, gam_d = _zoh_loop(aug, uniq, h)
    kk = k0 + np.einsum("pi,ijk->pjk", theta_hat, k)
    closed = phi_d[inverse.ravel()] + gam_d[inverse.ravel()] @ kk
    rho = np.max(np.abs(np.linalg.eigvals(closed)), axis=1)
    return FrozenSampledCheck(sample_time=h, spectral_radius=rho, theta=theta,
                              theta_hat=theta_hat, pairs="box" if vertices == "box"
                              else "vertices")


def frozen_pairs(ell: Ellipsoid, pairs: FrozenPairs, vertices: VertexSet = "box"
                 ) -> tuple[FloatArray, FloatArray]:
    """The pairs ``(θ, θ̂)`` of :func:`frozen_sampled_check`, shape (P, N) each."""
    if pairs not in _PAIR_SETS:
        raise ParameterError(f"pairs must be one of {_PAIR_SETS}; got {pairs!r}")
    if pairs == "box":
        return corner_pairs(ell.bounding_box())
    if pairs == "vertices":
        v = ell.circumscribing_vertices(vertices)
        return v, v.copy()
    th = ell.boundary_samples(interior=True)
    thh = ell.boundary_samples()
    return np.repeat(th, thh.shape[0], axis=0), np.tile(thh, (th.shape[0], 1))


@single_blas_thread
def frozen_sampled_check(design: Any, sample_time: float, *, pairs: FrozenPairs = "box",
                         vertices: VertexSet = "box") -> FrozenSampledCheck:
    """Spectral radii of the exactly discretised frozen loops at a set of pairs.

    Parameters
    ----------
    design : VariableGainDesign or SampledDesign
    sample_time : float
        ``h > 0``.
    pairs : {"box", "reachable", "vertices"}
        ``"box"`` (default, the figures of earlier versions): all ``4^N`` corner pairs of
        the bounding box; for ``N > 1`` the corners lie outside Δ (``θᵀΣ⁻²θ`` up to N),
        where law (17) never puts ``θ̂``, so an instability there says nothing about the
        deployed controller. ``"reachable"``: ``θ`` on the samples of Δ and ``θ̂`` on the
        samples of ∂Δ of :meth:`~adaptive_hinf.models.Ellipsoid.boundary_samples`; law (17)
        outputs ``θ̂`` on ∂Δ (Remark 1; its hold rule keeps a value of ∂Δ), so an
        instability here is one of the gains used with ``θ̂`` held on ∂Δ: necessary for the
        robust certificate. ``"vertices"``: ``θ = θ̂`` at each vertex of the polytope
        ``vertices``; necessary for the sampled LMIs on that polytope, adaptive or not
        (there the law's inequality adds ``σc|x̄_k|² >= 0``). For the deployed law (17)
        see :func:`law_frozen_check`.
    vertices : {"box", "polytope"}
        The polytope of ``pairs="vertices"``.

    Returns
    -------
    FrozenSampledCheck
    """
    h = check_sample_time(sample_time)
    _, ell, _, _, _, _ = _design_parts(design)
    theta, theta_hat = frozen_pairs(ell, pairs, vertices)
    chk = _frozen_at(design, h, theta, theta_hat, vertices)
    return FrozenSampledCheck(sample_time=h, spectral_radius=chk.spectral_radius,
                              theta=theta, theta_hat=theta_hat, pairs=pairs)


@dataclass(frozen=True, eq=False)
class LawFrozenCheck:
    """Law (17) in the loop, sampled with period ``h``, on plants frozen at ``θ ∈ Δ``.

    The deployed controller on a frozen plant is the homogeneous (degree one) map
    ``x̄_{k+1} = (Φ_d + Γ_d K(θ̂(x̄_k))) x̄_k``; ``growth`` is the per-step factor
    ``(‖x̄_K‖/‖x̄_{K/2}‖)^{2/K}`` over the second half of ``K`` steps, the worst over the
    initial directions. A value above 1 is a diverging trajectory of the controller that
    flies: a counterexample, so a *necessary* condition for every sound certificate of
    it. A value below 1 is evidence only (other directions, other θ(t)).

    Attributes
    ----------
    sample_time : float
    theta : ndarray, shape (S, N)
    growth : ndarray, shape (S,)
    n_steps : int
    """

    sample_time: float
    theta: FloatArray
    growth: FloatArray
    n_steps: int

    @property
    def max_growth(self) -> float:
        return float(np.max(self.growth))

    @property
    def unstable(self) -> bool:
        """Whether a trajectory grew over the second half of the run (diverging)."""
        return bool(self.max_growth > 1.0)

    @property
    def worst_theta(self) -> FloatArray:
        return self.theta[int(np.argmax(self.growth))]

    def describe(self) -> str:
        return (f"law (17) in the loop: per-step growth {exceeds_one_text(self.max_growth)} "
                f"at θ = {np.array2string(self.worst_theta, precision=4)} (the deployed "
                "controller on the plant frozen there)")


def _law_run_py(phi: FloatArray, gam: FloatArray, x: FloatArray, mem: FloatArray,
                adaptive: bool, G: FloatArray, Kall: FloatArray, sigma: FloatArray,
                hold: float, layer: float, n_steps: int, half: int, th: FloatArray,
                u: FloatArray, g: FloatArray, sg: FloatArray) -> float:
    """``log(‖x̄_K‖/‖x̄_{K/2}‖)`` of the sampled loop with law (17), normalising each step."""
    nb, m = x.shape[0], u.shape[0]
    xn = np.empty(nb)
    log_norm = 0.0
    log_half = 0.0
    for step in range(n_steps):
        _frozen_law(x, mem, adaptive, G, Kall, sigma, hold, layer, th, u, g, sg)
        for i in range(mem.shape[0]):
            mem[i] = th[i]
        ss = 0.0
        for r in range(nb):
            acc = 0.0
            for c in range(nb):
                acc += phi[r, c] * x[c]
            for c in range(m):
                acc += gam[r, c] * u[c]
            xn[r] = acc
            ss += acc * acc
        nx = math.sqrt(ss)
        if nx == 0.0:
            return -math.inf
        if not nx < math.inf:
            return math.inf
        log_norm += math.log(nx)
        for r in range(nb):
            x[r] = xn[r] / nx  # homogeneous of degree one: normalising changes nothing
        if step + 1 == half:
            log_half = log_norm
    return log_norm - log_half


_frozen_law: Callable[..., None] = evaluate_variable_gain_law


def _build_law_run(cache: bool) -> Callable[..., float]:
    global _frozen_law
    _frozen_law = njit(evaluate_variable_gain_law, cache=cache, inline="always")
    compiled: Callable[..., float] = njit(_law_run_py, cache=cache)
    return compiled


def _law_run() -> Callable[..., float]:
    built = compile_once("frozen law run", _build_law_run, "the law-in-the-loop check")
    return built if built is not None else _law_run_py


@single_blas_thread
def law_frozen_check(design: Any, sample_time: float, *, n_steps: int = 2000,
                     horizon: float | None = None, max_steps: int = 2_000_000,
                     n_random: int = 2, seed: int = 0,
                     options: SampledDataOptions | None = None) -> LawFrozenCheck:
    """Run the sampled law (17) on the plants frozen at the samples of Δ.

    Parameters
    ----------
    design : VariableGainDesign, SampledDesign or AdaptiveLaw
        An :class:`~adaptive_hinf.control.AdaptiveLaw` is run as it is (its own boundary
        layer and hold rule), and ``options`` is not used.
    sample_time : float
        ``h > 0``.
    n_steps : int
        Least number of samples per run (the growth is measured over the second half).
    horizon : float, optional
        Length of a run in seconds (default: 20 time constants of the slowest mode of the
        nominal continuous loop ``Ā0 + B̄0K0``, so that the second half starts after the
        transient); the run has ``max(n_steps, horizon/h)`` samples, at most ``max_steps``.
    max_steps : int
    n_random : int
        Random initial directions besides the unit vectors.
    seed : int
    options : SampledDataOptions, optional
        The law's ``boundary_layer`` and ``hold_tol``.

    Returns
    -------
    LawFrozenCheck
        ``θ`` on :meth:`~adaptive_hinf.models.Ellipsoid.boundary_samples` and the centre.
    """
    h = check_sample_time(sample_time)
    opts = resolved_options(design, options)
    if isinstance(design, AdaptiveLaw):
        # the controller itself (its boundary layer and hold rule), as export_c checks it
        aug, ell = design.aug, design.ellipsoid
        arrays = design.law_arrays()
    else:
        aug, ell, _, _, _, _ = _design_parts(design)
        law_kw: dict[str, float] = {"boundary_layer": opts.boundary_layer}
        if opts.hold_tol is not None:
            law_kw["hold_tol"] = opts.hold_tol
        arrays = AdaptiveLaw.from_design(design, **law_kw).law_arrays()
    run = _law_run()
    nb, m, big_n = aug.n_states, aug.n_inputs, aug.n_params
    if horizon is None:
        # 20 time constants of the slowest nominal closed-loop mode (continuous time)
        k0 = np.asarray(design.K0, dtype=np.float64)
        slow = float(-np.max(np.linalg.eigvals(aug.A0 + aug.B0 @ k0).real))
        horizon = 20.0 / slow if slow > 0 else 20.0
    steps = int(min(max(int(n_steps), math.ceil(as_positive_scalar(horizon, "horizon") / h)),
                    max_steps))
    rng = np.random.default_rng(seed)
    x0s = np.vstack([np.eye(nb), rng.standard_normal((int(n_random), nb))])
    thetas = np.vstack([ell.boundary_samples(), np.zeros((1, ell.dim))])
    half = steps // 2
    growth = np.empty(thetas.shape[0])
    th_out, u_out = np.empty(big_n), np.empty(m)
    g_work, sg_work = np.empty(big_n), np.empty(big_n)
    G, Kall, sig = (np.ascontiguousarray(a, dtype=np.float64)
                    for a in (arrays.G, arrays.Kall, arrays.sigma))
    for i, th in enumerate(thetas):
        phi_d, gam_d = (np.ascontiguousarray(a) for a in _zoh_loop(aug, th, h))
        worst = 0.0
        for x0 in x0s:
            x = np.ascontiguousarray(x0 / np.linalg.norm(x0), dtype=np.float64)
            mem = np.array(arrays.theta_hat0, dtype=np.float64)
            lg = run(phi_d, gam_d, x, mem, bool(arrays.adaptive), G, Kall, sig,
                     float(arrays.hold_factor), float(arrays.layer_factor), steps, half,
                     th_out, u_out, g_work, sg_work)
            rate = lg / max(steps - half, 1)
            worst = max(worst, math.exp(rate) if math.isfinite(rate) else
                        (math.inf if rate > 0 else 0.0))
        growth[i] = worst
    return LawFrozenCheck(sample_time=h, theta=thetas, growth=growth, n_steps=steps)


@single_blas_thread
def min_unstable_sample_time(
    design: Any, *, h_min: float = 1e-4, h_max: float = 0.1, n_grid: int = 200,
    rtol: float = 1e-4, pairs: FrozenPairs | Literal["law"] = "box",
) -> float:
    """Shortest ``h`` (h₂) at which a frozen loop is unstable (spectral radius >= 1).

    ``pairs`` names the controller the limit belongs to (:func:`frozen_sampled_check`):
    ``"box"`` (default; the figure of earlier versions) holds ``θ̂`` at the corners of the
    bounding box, outside Δ for ``N > 1``; ``"reachable"`` holds ``θ̂`` on ∂Δ, where law
    (17) puts it; ``"law"`` runs law (17) in the loop (:func:`law_frozen_check`; slower,
    ``rtol`` 1e-2 is plenty), the limit of the deployed controller.

    Scans a geometric grid of ``n_grid`` intervals on ``[h_min, h_max]`` for the first
    unstable one, then bisects between it and its stable predecessor to ``rtol``. Returns
    ``inf`` if every grid point is stable and ``h_min`` if the first one is not. An unstable
    window narrower than the grid spacing can be missed; beyond the returned h₂ the sampled
    loop is certainly unstable (at that interval).
    """
    lo_h = check_sample_time(h_min, "h_min")
    hi_h = check_sample_time(h_max, "h_max")
    grid = np.geomspace(lo_h, hi_h, n_grid)

    def unstable(h: float) -> bool:
        if pairs == "law":
            return law_frozen_check(design, h).unstable
        return frozen_sampled_check(design, h, pairs=pairs).unstable

    prev = None
    for h in grid:
        if unstable(float(h)):
            if prev is None:
                return float(h)
            lo, hi = prev, float(h)
            while hi - lo > rtol * hi:
                mid = 0.5 * (lo + hi)
                if unstable(mid):
                    hi = mid
                else:
                    lo = mid
            return hi
        prev = float(h)
    return float("inf")


@single_blas_thread
def certify_max_sample_time(
    design: Any, *, options: SampledDataOptions | None = None, h_min: float | None = None,
    h_max: float | None = None, rtol: float = 0.02, progress: Progress | None = None,
) -> SampledCertificate:
    """The certificate at the longest sample time ``h₁`` that :func:`certify_sampled`
    certifies, found by bisection.

    The bracket is ``[h_min, h_max]``; ``h_max`` defaults to the frozen instability
    sample time h₂ (:func:`min_unstable_sample_time`), beyond which no sound certificate
    can pass, and ``h_min`` to ``h_max / 8``. Bisection (geometric while the bracket is
    wider than a factor 4) assumes the certified set is an interval ``(0, h₁]``: the
    default ``h_max`` (h₂) is solved only when every midpoint was certified, a given one
    first. Whatever it returns was certified at its ``sample_time``. With the direct form
    and the default ``solver_options``, the midpoints are solved to Clarabel tolerances
    1e-6 (:data:`BISECTION_SOLVER_DEFAULTS`; 1e-8 for ``h_min``) and recentred only when
    they fail the check (``recenter_passed=False``): on the published gains the verdicts,
    hence h₁, are those of the 1e-8 solves, and γ_h moves by about 1e-4 relative but at
    the edge of feasibility (where the minimum γ is ill-conditioned); near the edge a
    verdict can change either way (docs/performance.md, "Sampled data").

    Parameters
    ----------
    design : VariableGainDesign or SampledDesign
    options : SampledDataOptions, optional
    h_min, h_max : float, optional
        The bracket in seconds (defaults above).
    rtol : float, optional
        Relative width of the final bracket. Default 0.02.
    progress : Progress, optional
        Told of each SDP solved (:mod:`adaptive_hinf._progress`), out of a total that
        bounds their number (the bar may end early).

    Returns
    -------
    SampledCertificate
        ``success`` at the longest certified sample time (``sample_time`` is h₁), or the
        failed certificate at ``h_min`` (its status says why; try a smaller ``h_min``).
        This function was called ``max_sample_interval`` before issue 16 (the old name
        warns and is removed in 0.3).
    """
    # h₂ as the top: solved last (below), as it is expected to fail
    top_last = h_max is None
    if h_max is None:
        h_max = min_unstable_sample_time(design)
        if not math.isfinite(h_max):
            h_max = 1.0
    h_hi = check_sample_time(h_max, "h_max")
    h_lo = check_sample_time(h_hi / 8.0 if h_min is None else h_min, "h_min")
    if not h_lo < h_hi:
        raise ParameterError(f"h_min = {h_lo:g} must be below h_max = {h_hi:g}")
    as_positive_scalar(rtol, "rtol")
    prog = progress or NullProgress()
    prog.start(total=2 + _bisection_steps(h_lo, h_hi, rtol), done=0,
               label="certify_max_sample_time")
    try:
        best = certify_sampled(design, h_lo, options=options)
        prog.advance(1)
        if not best.success:
            return best
        # Inside the bracket: no diagnosis of failures, and one solve per midpoint, in the
        # coordinates that certified h_min; the retries and the cvxpy fallback only if the
        # certificate at h_min needed one (near h₁ the SDP is at the edge of feasibility
        # and fails often; on the paper's gains the cvxpy form rescued none of the three
        # failed midpoints and took half of the bisection's time). A midpoint only needs
        # "certified or not": whatever is returned passed the NumPy check. So the
        # midpoints are solved to looser tolerances (_bisection_solver_options) and
        # recentred only when the minimum-γ answer fails the check (recenter_passed).
        base = options or SampledDataOptions()
        inner: Literal["auto", "balance", "lyapunov", "none"] = (
            "lyapunov" if best.info.get("retry") == _LYAPUNOV_RETRY
            else base.scaling if "retry" in best.info
            else "balance" if "scaling_T" in best.info else "none")
        quiet = replace(base, diagnose=False, scaling=inner, recenter_passed=False,
                        solver_options=_bisection_solver_options(base))
        # The default top h₂ is solved last, and only if every midpoint was certified: when
        # the certified set is an interval (the assumption of the bisection) that is the
        # same answer as solving it first, and it saves its SDP whenever a midpoint fails
        # (at h₂ the box corners' frozen loops are unstable). A top the caller gave is
        # solved first: it may be certified, which ends the search at once.
        if not top_last:
            top = certify_sampled(design, h_hi, options=quiet)
            prog.advance(1)
            if top.success:
                return top
        lo, hi = h_lo, h_hi
        while hi - lo > rtol * hi:
            mid = _bisection_point(lo, hi)
            cert = certify_sampled(design, mid, options=quiet)
            prog.advance(1)
            if cert.success:
                lo, best = mid, cert
            else:
                hi = mid
        if top_last and hi == h_hi:
            top = certify_sampled(design, h_hi, options=quiet)
            prog.advance(1)
            if top.success:
                return top
        return best
    finally:
        prog.finish()


def _bisection_solver_options(opts: SampledDataOptions) -> dict[str, Any]:
    """The solver options of the bisection's midpoints: :data:`BISECTION_SOLVER_DEFAULTS`
    when ``opts`` has the direct form and the default ``solver_options``, else its own."""
    if opts.backend == "clarabel" and opts.solver_options == SAMPLED_SOLVER_DEFAULTS:
        return dict(BISECTION_SOLVER_DEFAULTS)
    return opts.solver_options


def _bisection_point(lo: float, hi: float) -> float:
    return math.sqrt(lo * hi) if hi / lo > 4 else 0.5 * (lo + hi)


def _bisection_steps(lo: float, hi: float, rtol: float) -> int:
    """How many midpoints :func:`certify_max_sample_time` solves at most: the bracket
    shrinks alike on either outcome, and a failure (``hi`` moving down) lowers the
    stopping width ``rtol·hi``, so failing every time is the longest path."""
    steps = 0
    while hi - lo > rtol * hi:
        hi = _bisection_point(lo, hi)
        steps += 1
    return steps


@single_blas_thread
def certified_gamma_curve(
    design: Any, sample_times: Sequence[float], *, options: SampledDataOptions | None = None,
) -> list[SampledCertificate]:
    """:func:`certify_sampled` over a list of intervals (for tables and plots)."""
    return [certify_sampled(design, float(h), options=options) for h in sample_times]


# Deprecated names (issue 16: the sample period is ``sample_time`` everywhere; removed in 0.3)
max_sample_interval = deprecated_alias(certify_max_sample_time, "max_sample_interval")
min_unstable_sample_interval = deprecated_alias(min_unstable_sample_time,
                                                "min_unstable_sample_interval")
