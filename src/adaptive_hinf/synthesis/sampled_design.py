r"""Design for the sample interval you have: Step 1 + Step 2 with the sampled-data LMIs.

The LMIs of :mod:`~adaptive_hinf.synthesis.sampled_data` are linearised for synthesis by
the usual descriptor restriction ``P_3 = ε P_2`` (Fridman, Seuret & Richard 2004) and the
congruence with ``W = P_2^{-1}`` (symmetric, ``W ≻ 0``); with ``Y_0 = K_0 W``,
``Y_i = K_i W`` every block is linear in ``(W, P̃, Ũ, Ñ, Y, δ)``. The law's inequality
enters with ``P_law = W^{-1}`` and ``σ = 1``: after the congruence
``W sym(W^{-1} M_i) W = sym(M_i W)`` with ``M_i W = Ā_i W + B̄_i Y_0``, linear too. This is
the sampled-data counterpart of Theorem 1, where ``P_law = X^{-1}`` likewise.

Step 1 solves these LMIs at ``θ = θ̂ = 0`` (nominal sampled H∞, ``K_i = 0``) for ``K0``;
Step 2 solves them at all ``4^N`` corner pairs with ``K0`` fixed for ``K1..KN``; if that is
infeasible, Step 2 is repeated with ``K0`` free (a joint design). The result is certified
independently by :func:`~adaptive_hinf.synthesis.sampled_data.certify_sampled` (P-form,
free multiplier, NumPy check), and only a design whose certificate passes is ``OPTIMAL``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import cvxpy as cp
import numpy as np

from .._deprecation import deprecated_alias
from .._exceptions import DimensionError, ParameterError
from .._validation import FloatArray, as_positive_scalar
from ..models import AugmentedSystem, Ellipsoid, PerformanceWeights
from ._blas_threads import single_blas_thread
from ._cvxpy_backend import solve_problem, value_of
from .certificate import certify_variable_gains, corner_pairs
from .result import DesignStatus, VariableGainDesign
from .sampled_data import (
    _SAMPLED_BACKENDS,
    DIRECT_SOLVER_DEFAULTS,
    SampledBackend,
    SampledCertificate,
    SampledDataOptions,
    certify_sampled,
    check_sample_time,
    sampled_split,
)

__all__ = ["SampledDesign", "SampledDesignOptions", "design_for_sample_time"]


@dataclass(frozen=True)
class SampledDesignOptions:
    """Options of :func:`design_for_sample_time`.

    Attributes
    ----------
    descriptor_eps : tuple of float
        Values of ``ε`` in ``P_3 = ε P_2`` tried in turn (the first certified design wins).
    joint_fallback : bool
        If Step 2 with the Step-1 ``K0`` is infeasible, redo it with ``K0`` free.
    certificate : SampledDataOptions
        Options of the independent certificate (law's boundary layer, solver, margins).
    search_best_rate : bool
        When no design is certified at the requested interval, bisect for the longest
        interval at which one is (reported in the status message and ``best_sample_time``).
    strictness : float
    backend : {"clarabel", "cvxpy"}
        ``"clarabel"`` (default): the X-form LMIs assembled in NumPy as Clarabel conic data
        (:mod:`~adaptive_hinf.synthesis._sampled_conic`); ``"cvxpy"``: as cvxpy
        expressions solved by ``solver``. The certificate's back-end is
        ``certificate.backend``.
    solver : str
        The cvxpy solver of ``backend="cvxpy"``.
    solver_options : dict
        Clarabel settings (passed through cvxpy with ``backend="cvxpy"``).
    """

    descriptor_eps: tuple[float, ...] = (0.1, 0.3, 1.0, 0.03)
    joint_fallback: bool = True
    certificate: SampledDataOptions = field(default_factory=SampledDataOptions)
    search_best_rate: bool = True
    strictness: float = 1e-8
    backend: SampledBackend = "clarabel"
    solver: str = "CLARABEL"
    solver_options: dict[str, Any] = field(default_factory=lambda: {
        "tol_gap_abs": 1e-8, "tol_gap_rel": 1e-8, "tol_feas": 1e-8, "max_iter": 200})

    def __post_init__(self) -> None:
        if not self.descriptor_eps:
            raise ParameterError("descriptor_eps must hold at least one value")
        for e in self.descriptor_eps:
            as_positive_scalar(e, "descriptor_eps")
        as_positive_scalar(self.strictness, "strictness", allow_zero=True)
        if self.backend not in _SAMPLED_BACKENDS:
            raise ParameterError(
                f"backend must be one of {_SAMPLED_BACKENDS}; got {self.backend!r}")


@dataclass(frozen=True, eq=False)
class SampledDesign:
    """A design for a given sample interval with its sampled-data certificate.

    Attributes
    ----------
    status : DesignStatus
        ``OPTIMAL`` only if ``certificate`` passed.
    message : str
    sample_time : float
        The requested interval ``h``.
    design : VariableGainDesign
        The gains (``K0``, ``K``, ``P = W⁻¹`` for law (17)) with their continuous-time
        Theorem 1 certificate; usable wherever a design is (``AdaptiveLaw.from_design``).
    certificate : SampledCertificate or None
        :func:`certify_sampled` of the gains at ``sample_time``.
    best_sample_time : float
        The longest interval at which a design was certified (``sample_time`` when this
        one is; ``nan`` if none was found).
    info : dict
    """

    status: DesignStatus
    message: str
    sample_time: float
    design: VariableGainDesign
    certificate: SampledCertificate | None
    best_sample_time: float
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def success(self) -> bool:
        return self.status is DesignStatus.OPTIMAL

    @property
    def gamma(self) -> float:
        """The certified sampled-data level ``γ_h`` (``nan`` unless OPTIMAL)."""
        return self.certificate.gamma_certified if self.success and self.certificate else (
            float("nan"))

    # the attributes AdaptiveLaw.from_design and certify_sampled read
    @property
    def aug(self) -> AugmentedSystem:
        return self.design.aug

    @property
    def ellipsoid(self) -> Ellipsoid:
        return self.design.ellipsoid

    @property
    def weights(self) -> PerformanceWeights:
        return self.design.weights

    @property
    def K0(self) -> FloatArray:
        return self.design.K0

    @property
    def K(self) -> FloatArray:
        return self.design.K

    @property
    def P(self) -> FloatArray:
        return self.design.P


def _xform_lmis(
    aug: AugmentedSystem, w: PerformanceWeights, h: float, eps: float,
    theta: FloatArray, theta_hat: FloatArray, v: dict[str, Any],
) -> list[Any]:
    """The two X-form LMIs per corner pair (congruence of ``sampled_lmi_blocks``)."""
    nb, la, q = aug.n_states, aug.n_exogenous, w.n_outputs
    a_int, cc, cs = sampled_split(aug, w)
    W, Pt, Ut, N, Y0, Y, delta = (v[k] for k in ("W", "P", "U", "N", "Y0", "Y", "delta"))
    z_nn, z_nw = np.zeros((nb, nb)), np.zeros((nb, la))
    m_w = [aug.A[i] @ W + aug.B[i] @ Y0 for i in range(aug.n_params)]  # M_i W
    out = []
    for th, thh in zip(theta, theta_hat, strict=True):
        a_t = aug.A0 + np.tensordot(th, aug.A, axes=1)
        b_t = aug.B0 + np.tensordot(th, aug.B, axes=1)
        bw_t = aug.Bw0 + np.tensordot(th, aug.Bw, axes=1)
        yh = Y0 + sum((thh[i] * Y[i] for i in range(aug.n_params) if thh[i] != 0),
                      start=cp.Constant(np.zeros(Y0.shape)))
        adw = a_int @ W + b_t @ yh  # A_d W
        aclw = (a_t - a_int) @ W + adw  # (A_c + A_d) W
        qw = sum(((th[i] - thh[i]) * (m_w[i] + m_w[i].T) / 2
                  for i in range(aug.n_params) if th[i] != thh[i]),
                 start=cp.Constant(np.zeros((nb, nb))))
        nx, nd, nv, nw = N[:nb], N[nb:2 * nb], N[2 * nb:3 * nb], N[3 * nb:]
        g = cp.bmat([[aclw, -W, -h * adw + nx, bw_t],
                     [eps * aclw, -eps * W, -eps * h * adw + nd, eps * bw_t],
                     [z_nn, z_nn, nv, z_nw],
                     [z_nw.T, z_nw.T, nw, np.zeros((la, la))]])
        extra = cp.bmat([[-qw, Pt, h * qw, z_nw],
                         [Pt, z_nn, z_nn, z_nw],
                         [h * qw, z_nn, -h * h * qw, z_nw],
                         [z_nw.T, z_nw.T, z_nw.T, -delta * np.eye(la)]])
        phi = g + g.T + extra
        dk = cs @ W + w.D @ yh
        R = cp.bmat([[cc @ W + dk, np.zeros((q, nb)), -h * dk, w.Gamma]])
        ud = cp.bmat([[z_nn, z_nn, z_nn, z_nw], [z_nn, Ut, z_nn, z_nw],
                      [z_nn, z_nn, z_nn, z_nw], [z_nw.T, z_nw.T, z_nw.T, np.zeros((la, la))]])
        f0 = cp.bmat([[phi + ud, R.T], [R, -np.eye(q)]])
        fh = cp.bmat([[phi, R.T, N], [R, -np.eye(q), np.zeros((q, nb))],
                      [N.T, np.zeros((nb, q)), -Ut]])
        out += [(f0 + f0.T) / 2, (fh + fh.T) / 2]
    return out


def _solve_xform(
    aug: AugmentedSystem, w: PerformanceWeights, ell: Ellipsoid, h: float, eps: float,
    K0: FloatArray | None, nominal: bool, opts: SampledDesignOptions,
) -> tuple[FloatArray, FloatArray, FloatArray, dict[str, Any]] | None:
    """``(K0, K, P_law, info)`` of one X-form SDP, or None (infeasible or failed)."""
    if opts.backend == "clarabel":
        return _solve_xform_direct(aug, w, ell, h, eps, K0, nominal, opts)
    return _solve_xform_cvxpy(aug, w, ell, h, eps, K0, nominal, opts)


def _solve_xform_direct(
    aug: AugmentedSystem, w: PerformanceWeights, ell: Ellipsoid, h: float, eps: float,
    K0: FloatArray | None, nominal: bool, opts: SampledDesignOptions,
) -> tuple[FloatArray, FloatArray, FloatArray, dict[str, Any]] | None:
    """:func:`_solve_xform` with the LMIs as Clarabel conic data (the default back-end)."""
    from . import _sampled_conic

    n_par = aug.n_params
    a_int, cc, cs = sampled_split(aug, w)
    mats = {"A0": aug.A0, "A": aug.A, "B0": aug.B0, "B": aug.B, "Bw0": aug.Bw0,
            "Bw": aug.Bw, "a_int": a_int, "cc": cc, "cs": cs, "D": w.D, "Gamma": w.Gamma}
    if nominal:
        theta = theta_hat = np.zeros((1, n_par))
    else:
        theta, theta_hat = corner_pairs(ell.bounding_box())
    lmis, layout = _sampled_conic.design_lmis(mats, h, eps, theta, theta_hat, K0, nominal)
    status, x, info = _sampled_conic.solve_affine(
        lmis, strictness=opts.strictness,
        settings={**DIRECT_SOLVER_DEFAULTS, **opts.solver_options})
    if x is None:
        return None
    v = layout.unpack(x, K0)
    wv = 0.5 * (v["W"] + v["W"].T)
    try:
        winv = np.linalg.inv(wv)
    except np.linalg.LinAlgError:
        return None
    k0 = v["Y0"] @ winv if K0 is None else K0
    kk = np.stack([v["Y"][i] @ winv for i in range(n_par)])
    info = {**info, "backend": "clarabel", "status": status,
            "gamma_solver": math.sqrt(max(float(v["delta"]), 0.0))}
    return k0, kk, 0.5 * (winv + winv.T), info


def _solve_xform_cvxpy(
    aug: AugmentedSystem, w: PerformanceWeights, ell: Ellipsoid, h: float, eps: float,
    K0: FloatArray | None, nominal: bool, opts: SampledDesignOptions,
) -> tuple[FloatArray, FloatArray, FloatArray, dict[str, Any]] | None:
    nb, m, n_par, la = aug.n_states, aug.n_inputs, aug.n_params, aug.n_exogenous
    dz = 3 * nb + la
    W = cp.Variable((nb, nb), symmetric=True, name="W")
    v: dict[str, Any] = {
        "W": W, "P": cp.Variable((nb, nb), symmetric=True, name="P"),
        "U": cp.Variable((nb, nb), symmetric=True, name="U"),
        "N": cp.Variable((dz, nb), name="N"), "delta": cp.Variable(name="delta"),
    }
    v["Y0"] = cp.Variable((m, nb), name="Y0") if K0 is None else K0 @ W
    if nominal:
        v["Y"] = [cp.Constant(np.zeros((m, nb))) for _ in range(n_par)]
        theta = np.zeros((1, n_par))
        theta_hat = np.zeros((1, n_par))
    else:
        v["Y"] = [cp.Variable((m, nb), name=f"Y{i + 1}") for i in range(n_par)]
        theta, theta_hat = corner_pairs(ell.bounding_box())
    e = opts.strictness
    lmis = _xform_lmis(aug, w, h, eps, theta, theta_hat, v)
    cons = [W >> e * np.eye(nb), v["P"] >> e * np.eye(nb), v["U"] >> e * np.eye(nb),
            *[F << -e * np.eye(F.shape[0]) for F in lmis]]
    prob = cp.Problem(cp.Minimize(v["delta"]), cons)
    status, _, info = solve_problem(prob, opts.solver, opts.solver_options)
    if status is not None or W.value is None:
        return None
    wv = 0.5 * (W.value + W.value.T)
    try:
        winv = np.linalg.inv(wv)
    except np.linalg.LinAlgError:
        return None
    k0 = (np.asarray(v["Y0"].value) @ winv) if K0 is None else K0
    kk = np.stack([np.asarray(v["Y"][i].value) @ winv for i in range(n_par)])
    info["gamma_solver"] = math.sqrt(max(value_of(v["delta"]), 0.0))
    return k0, kk, 0.5 * (winv + winv.T), info


def _attempt(aug: AugmentedSystem, ell: Ellipsoid, w: PerformanceWeights, h: float,
             K0: FloatArray | None, opts: SampledDesignOptions
             ) -> tuple[SampledDesign | None, list[str]]:
    """One design at ``h``: Step 1 (unless K0 given), Step 2, joint fallback; certified."""
    notes: list[str] = []
    for eps in opts.descriptor_eps:
        k0 = K0
        if k0 is None:
            step1 = _solve_xform(aug, w, ell, h, eps, None, True, opts)
            if step1 is None:
                notes.append(f"ε = {eps:g}: Step 1 (nominal sampled H∞) infeasible")
                continue
            k0 = step1[0]
        tries: list[FloatArray | None] = [k0]
        if opts.joint_fallback:
            tries.append(None)
        for k0_try in tries:
            sol = _solve_xform(aug, w, ell, h, eps, k0_try, False, opts)
            label = "Step 2" if k0_try is not None else "joint Step 1+2"
            if sol is None:
                notes.append(f"ε = {eps:g}: {label} infeasible")
                continue
            k0s, kk, pp, info = sol
            xx = np.asarray(np.linalg.inv(pp), dtype=np.float64)
            xx = 0.5 * (xx + xx.T)
            ct = certify_variable_gains(aug, ell, w, k0s, kk, xx)
            base = VariableGainDesign(
                status=DesignStatus.OPTIMAL if ct.success else DesignStatus.CERTIFICATE_FAILED,
                message=("continuous-time Theorem 1 certificate: "
                         + (f"γ = {ct.gamma_certified:.6g}" if ct.success
                            else "; ".join(ct.messages))),
                aug=aug, ellipsoid=ell, weights=w, K0=k0s, K=kk, X=xx, P=pp,
                gamma=ct.gamma_certified if ct.success else float("nan"),
                gamma_solver=float("nan"), n_lmis=0, n_pairs_total=4 ** aug.n_params,
                certificate=ct, info=info)
            cert = certify_sampled(base, h, options=opts.certificate)
            if cert.success:
                return SampledDesign(
                    status=DesignStatus.OPTIMAL,
                    message=(f"{label} (ε = {eps:g}) certified at h = {h:.6g} s "
                             f"({1 / h:.4g} Hz): γ_h = {cert.gamma_certified:.6g}"),
                    sample_time=h, design=base, certificate=cert, best_sample_time=h,
                    info={"descriptor_eps": eps, "joint": k0_try is None,
                          "gamma_design": info["gamma_solver"]}), notes
            notes.append(f"ε = {eps:g}: {label} solved but its certificate failed "
                         f"({cert.message[:120]})")
    return None, notes


@single_blas_thread
def design_for_sample_time(
    aug: AugmentedSystem,
    ellipsoid: Ellipsoid,
    weights: PerformanceWeights,
    sample_time: float,
    *,
    K0: Any = None,
    options: SampledDesignOptions | None = None,
) -> SampledDesign:
    r"""Step 1 + Step 2 for a sampled controller with period ``h`` (module docstring).

    Parameters
    ----------
    aug : AugmentedSystem
    ellipsoid : Ellipsoid
        ``Δ`` (eq 8).
    weights : PerformanceWeights
        ``C, D, Γ`` of eq (11).
    sample_time : float
        ``h > 0`` in seconds (e.g. 0.02 for a 50 Hz servo loop).
    K0 : array_like, shape (m, n̄), optional
        A fixed nominal gain; default: Step 1 designs it for ``h``.
    options : SampledDesignOptions, optional

    Returns
    -------
    SampledDesign
        ``OPTIMAL`` with a passed :class:`SampledCertificate` at ``h``, or ``INFEASIBLE``
        with a message naming the longest interval at which a design was certified.

    Raises
    ------
    ParameterError
        For a non-positive or non-finite ``sample_time``.
    """
    h = check_sample_time(sample_time)
    opts = options or SampledDesignOptions()
    if not isinstance(aug, AugmentedSystem):
        raise ParameterError("aug must be an AugmentedSystem (see augment_with_integrator)")
    if ellipsoid.dim != aug.n_params:
        raise DimensionError(f"the ellipsoid has dimension {ellipsoid.dim} but the plant "
                             f"has {aug.n_params} uncertain parameters")
    w = weights.checked_for(aug)
    k0 = None if K0 is None else np.asarray(K0, dtype=np.float64).reshape(
        aug.n_inputs, aug.n_states)
    found, notes = _attempt(aug, ellipsoid, w, h, k0, opts)
    if found is not None:
        return found
    best = float("nan")
    best_design: SampledDesign | None = None
    if opts.search_best_rate:
        lo, hi = h / 16.0, h
        d_lo, _ = _attempt(aug, ellipsoid, w, lo, k0, opts)
        if d_lo is not None:
            best, best_design = lo, d_lo
            while hi / lo > 1.05:
                mid = math.sqrt(lo * hi)
                d_mid, _ = _attempt(aug, ellipsoid, w, mid, k0, opts)
                if d_mid is not None:
                    lo, best, best_design = mid, mid, d_mid
                else:
                    hi = mid
    nan_design = VariableGainDesign(
        status=DesignStatus.INFEASIBLE, message="no certified sampled-data design", aug=aug,
        ellipsoid=ellipsoid, weights=w,
        K0=np.full((aug.n_inputs, aug.n_states), np.nan) if k0 is None else k0,
        K=np.full((aug.n_params, aug.n_inputs, aug.n_states), np.nan),
        X=np.full((aug.n_states,) * 2, np.nan), P=np.full((aug.n_states,) * 2, np.nan),
        gamma=float("nan"), gamma_solver=float("nan"), n_lmis=0,
        n_pairs_total=4 ** aug.n_params, certificate=None)
    rate = ("" if not math.isfinite(best) else
            f"; the longest certified interval found is h = {best:.4g} s "
            f"({1 / best:.4g} Hz, design in info['best_design'])")
    return SampledDesign(
        status=DesignStatus.INFEASIBLE,
        message=(f"no design certified at h = {h:.6g} s ({1 / h:.4g} Hz): "
                 + "; ".join(notes[:6]) + rate
                 + ". Try a faster rate, a smaller Σ, other weights C, D, or other "
                 "descriptor_eps values"),
        sample_time=h, design=nan_design, certificate=None, best_sample_time=best,
        info={"attempts": notes, "best_design": best_design})


# Deprecated name (issue 16: the sample period is ``sample_time`` everywhere; removed in 0.3)
design_for_sample_interval = deprecated_alias(design_for_sample_time,
                                              "design_for_sample_interval")
