"""Step 1 by LMIs: nominal H∞ state feedback with a suboptimal level, a gain bound and pole
regions (the options of MATLAB's ``msfsyn``)."""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from typing import Any

import cvxpy as cp
import numpy as np

from .._exceptions import ParameterError
from .._validation import as_positive_scalar
from ..models import AugmentedSystem, PerformanceWeights
from ._cvxpy_backend import phase1_margin, solve_problem, value_of
from ._nominal_finish import finish_nominal
from ._stabilizability import check_stabilizable
from .regions import PoleRegion
from .result import DesignStatus, NominalDesign

logger = logging.getLogger(__name__)

__all__ = ["DEFAULT_SUBOPTIMALITY", "NominalHinfOptions", "nominal_hinf_lmi",
           "suboptimal_level"]

#: The default distance above ``γ_min`` of Step 1 and of a co-designed ``K0``
#: (``VariableGainOptions.suboptimality``) (issue 17: the minimum-γ gain is near-singular,
#: ``||K|| ~ 1e5..1e10`` on the paper's plant and on a quadrotor yaw loop).
DEFAULT_SUBOPTIMALITY = 0.05


def suboptimal_level(gamma_min: float, suboptimality: float | None) -> float | None:
    """The design level ``(1 + s) γ_min``, ``s`` :data:`DEFAULT_SUBOPTIMALITY` when None;
    None for ``s = 0`` (the minimum-γ design itself). The one rule of Step 1 and of a
    co-designed ``K0``."""
    sub = DEFAULT_SUBOPTIMALITY if suboptimality is None else suboptimality
    return None if sub == 0 else (1 + sub) * gamma_min


@dataclass(frozen=True)
class NominalHinfOptions:
    """Options of :func:`nominal_hinf_lmi`.

    Attributes
    ----------
    gamma : float, optional
        Design for this attenuation level instead of the smallest one.
    suboptimality : float, optional
        Design for ``γ = (1 + suboptimality) γ_min``. The minimum-γ gain of a plant like the
        paper's is enormous (entries of order 1e5); a few per cent to tens of per cent above
        the infimum gives usable gains. Exclusive with ``gamma``. Default (None, no
        ``gamma``): :data:`DEFAULT_SUBOPTIMALITY` (5 %); ``0`` asks for the minimum-γ
        gain itself (near-singular, high gain: what earlier versions returned by default).
    gain_bound : float, optional
        Enforce ``||K||₂ <= gain_bound`` through the sufficient condition ``X ≽ μI``,
        ``||Y||₂ <= κμ`` (so ``||K|| <= ||Y|| ||X⁻¹|| <= κ``), with ``μ`` searched on a log
        grid from 1e-6 to 1e3 (the condition is convex only for fixed ``μ``); conservative.
    regions : tuple of PoleRegion
        LMI pole regions sharing the H∞ Lyapunov matrix (``DecayRate``, ``Disk``,
        ``DampingCone``).
    solver : str
    strictness : float
    solver_options : dict
    sample_time : float, optional
        The period the controller will run at (seconds): the result warns when the
        closed loop is too fast for it (``ω_max h > 1``, ``ω_max`` the largest closed-loop
        pole modulus, :attr:`NominalDesign.bandwidth`).
    """

    gamma: float | None = None
    suboptimality: float | None = None
    gain_bound: float | None = None
    regions: tuple[PoleRegion, ...] = ()
    solver: str = "CLARABEL"
    strictness: float = 1e-9
    solver_options: dict[str, Any] = field(default_factory=dict)
    sample_time: float | None = None

    def __post_init__(self) -> None:
        if self.sample_time is not None:
            as_positive_scalar(self.sample_time, "sample_time")
        if self.gamma is not None and self.suboptimality is not None:
            raise ParameterError("give either gamma or suboptimality, not both")
        if self.gamma is not None:
            as_positive_scalar(self.gamma, "gamma")
        if self.suboptimality is not None:
            as_positive_scalar(self.suboptimality, "suboptimality", allow_zero=True)
        if self.gain_bound is not None:
            as_positive_scalar(self.gain_bound, "gain_bound")
        object.__setattr__(self, "regions", tuple(self.regions))


def _brl(aug: AugmentedSystem, w: PerformanceWeights, X: cp.Variable, Y: cp.Variable,
         delta: cp.Expression | float) -> cp.Expression:
    """X-form bounded-real LMI of the nominal closed loop (LMI 16 with θ = θ̂ = 0)."""
    M = aug.A0 @ X + aug.B0 @ Y
    Z = w.C @ X + w.D @ Y
    F = cp.bmat([
        [M + M.T, aug.Bw0, Z.T],
        [aug.Bw0.T, -delta * np.eye(aug.n_exogenous), w.Gamma.T],
        [Z, w.Gamma, -np.eye(w.n_outputs)],
    ])
    return (F + F.T) / 2


def _constraints(aug: AugmentedSystem, w: PerformanceWeights, opts: NominalHinfOptions,
                 X: cp.Variable, Y: cp.Variable, mu: float | None) -> list[cp.Constraint]:
    eps = opts.strictness
    cons: list[cp.Constraint] = []
    for region in opts.regions:
        expr = region.constraint(X, aug.A0 @ X + aug.B0 @ Y)
        cons.append(expr << -eps * np.eye(expr.shape[0]))
    nbar, m = aug.n_states, aug.n_inputs
    if mu is not None and opts.gain_bound is not None:
        bound = opts.gain_bound * mu
        cons += [X >> mu * np.eye(nbar),
                 cp.bmat([[bound * np.eye(m), Y], [Y.T, bound * np.eye(nbar)]]) >> 0]
    else:
        cons.append(X >> eps * np.eye(nbar))
    return cons


def _bisect_delta(aug: AugmentedSystem, w: PerformanceWeights, opts: NominalHinfOptions,
                  X: cp.Variable, Y: cp.Variable, delta_feasible: float, size: int,
                  info: dict[str, Any], rtol: float = 1e-7
                  ) -> tuple[float, float | None, dict[str, Any]] | None:
    """Smallest feasible δ by bisection on ``log δ`` (fallback when ``min δ`` stalls)."""
    eps = opts.strictness

    def feasible(d: float) -> bool:
        prob = cp.Problem(cp.Minimize(0), [*_constraints(aug, w, opts, X, Y, None),
                                           _brl(aug, w, X, Y, d) << -eps * np.eye(size)])
        return solve_problem(prob, opts.solver, opts.solver_options)[0] is None

    hi = delta_feasible * (1 + 1e-6)
    if not feasible(hi):
        return None
    lo = hi
    while lo > 1e-12 * hi and feasible(lo):
        lo /= 4.0
    if lo <= 1e-12 * hi:
        return lo, None, {**info, "bisection": True}
    while hi / lo - 1 > rtol:
        mid = float(np.sqrt(hi * lo))
        hi, lo = (mid, lo) if feasible(mid) else (hi, mid)
    return hi, None, {**info, "bisection": True}


def nominal_hinf_lmi(
    aug: AugmentedSystem,
    weights: PerformanceWeights,
    *,
    options: NominalHinfOptions | None = None,
) -> NominalDesign:
    r"""Nominal H∞ state-feedback gain ``K0`` for ``(Ā0, B̄0, B̄ω0)`` by the bounded-real LMI.

    Finds ``X ≻ 0``, ``Y`` with ``K0 = Y X⁻¹`` such that
    ``[[Ā0X + XĀ0ᵀ + B̄0Y + YᵀB̄0ᵀ, B̄ω0, (CX + DY)ᵀ], [*, -γ²I, Γᵀ], [*, *, -I]] ≺ 0``
    (LMI 16 at ``θ = θ̂ = 0``), together with the requested pole regions.

    Without a level the smallest ``γ`` is sought (its gain is usually huge). With
    ``gamma`` or ``suboptimality`` the level is fixed and ``trace X`` is maximised: without
    regions the largest ``X`` is the inverse of the stabilising Riccati solution, so the
    gain approaches the central controller of :func:`nominal_hinf_riccati`.

    Parameters
    ----------
    aug : AugmentedSystem
    weights : PerformanceWeights
    options : NominalHinfOptions, optional

    Returns
    -------
    NominalDesign
        ``gamma`` is the closed-loop H∞ norm of the returned gain, computed independently
        of the solver; ``gamma_min`` the solver's infimum under the same constraints.

    Raises
    ------
    NotStabilizableError
        If ``(Ā0, B̄0)`` has an uncontrollable mode in the closed right half-plane.

    Examples
    --------
    >>> from adaptive_hinf.models import augment_with_integrator
    >>> from adaptive_hinf.plants import paper_yaw_system, paper_yaw_weights
    >>> aug = augment_with_integrator(paper_yaw_system())
    >>> d = nominal_hinf_lmi(aug, paper_yaw_weights(),
    ...                      options=NominalHinfOptions(suboptimality=0.1))
    >>> d.success, round(d.gamma_min, 3), bool(d.gamma <= 1.1 * d.gamma_min)
    (True, 2.173, True)
    """
    opts = options or NominalHinfOptions()
    w = weights.checked_for(aug)
    check_stabilizable(aug.A0, aug.B0)
    nbar, m = aug.n_states, aug.n_inputs
    size = nbar + aug.n_exogenous + w.n_outputs
    eps = opts.strictness
    X = cp.Variable((nbar, nbar), symmetric=True, name="X")
    Y = cp.Variable((m, nbar), name="Y")
    delta = cp.Variable(name="delta")
    nan_k = np.full((m, nbar), np.nan)

    def fail(status: DesignStatus, message: str, info: dict[str, Any],
             gmin: float = float("nan")) -> NominalDesign:
        return NominalDesign(status=status, message=message, K=nan_k, gamma=float("nan"),
                             gamma_min=gmin, X=None, P=None, method="lmi", certificate=None,
                             info=info)

    # The gain bound X ≽ μI, ||Y|| ≤ κμ is convex for fixed μ only: search μ on a grid.
    mus: list[float | None] = [None] if opts.gain_bound is None else list(
        np.logspace(-6, 3, 28))
    best: tuple[float, float | None, dict[str, Any]] | None = None
    last_info: dict[str, Any] = {}
    for mu in mus:
        prob = cp.Problem(cp.Minimize(delta), [
            *_constraints(aug, w, opts, X, Y, mu),
            _brl(aug, w, X, Y, delta) << -eps * np.eye(size)])
        status, message, last_info = solve_problem(prob, opts.solver, opts.solver_options)
        if status is None and (best is None or value_of(delta) < best[0]):
            best = (value_of(delta), mu, last_info)
    if best is None and opts.gain_bound is None:
        lmis = [_brl(aug, w, X, Y, delta)] + [
            r.constraint(X, aug.A0 @ X + aug.B0 @ Y) for r in opts.regions]
        margin = phase1_margin(lmis, {"X": X, "delta": delta, "Y": Y}, opts.solver)
        if margin is not None and margin < 0:
            # Strictly feasible, but min δ stalled (typically: the infimum is approached with
            # unbounded gains). Bisect on δ with feasibility problems instead.
            best = _bisect_delta(aug, w, opts, X, Y, value_of(delta), size, last_info)
            if best is None:
                return fail(DesignStatus.SOLVER_FAILED,
                            "a strictly feasible point exists but the solver failed on the "
                            "minimum-γ problem and on the bisection; try a fixed level "
                            "(gamma=...) or another solver", last_info)
    if best is None:
        what = []
        if opts.regions:
            what.append("the pole regions")
        if opts.gain_bound is not None:
            what.append(f"the gain bound {opts.gain_bound:g}")
        return fail(DesignStatus.INFEASIBLE,
                    "no gain satisfies " + " and ".join(what or ["the bounded-real LMI"])
                    + "; relax the regions or raise the gain bound", last_info)
    gmin = float(np.sqrt(max(best[0], 0.0)))
    mu_best = best[1]
    info: dict[str, Any] = {"stage1": best[2], "mu": mu_best}
    level = (opts.gamma if opts.gamma is not None
             else suboptimal_level(gmin, opts.suboptimality))
    info["level"] = level
    if level is None:
        # re-solve at the best μ to recover its X, Y
        prob = cp.Problem(cp.Minimize(delta), [
            *_constraints(aug, w, opts, X, Y, mu_best),
            _brl(aug, w, X, Y, delta) << -eps * np.eye(size)])
        status, message, _ = solve_problem(prob, opts.solver, opts.solver_options)
    else:
        if level < gmin * (1 - 1e-7):
            return fail(DesignStatus.INFEASIBLE,
                        f"the requested γ = {level:.6g} is below the smallest achievable "
                        f"γ_min = {gmin:.6g} under these constraints; ask for γ > γ_min",
                        info, gmin)
        prob = cp.Problem(cp.Maximize(cp.trace(X)), [
            *_constraints(aug, w, opts, X, Y, mu_best),
            _brl(aug, w, X, Y, level**2) << -eps * np.eye(size)])
        status, message, info["stage2"] = solve_problem(prob, opts.solver, opts.solver_options)
    if (status is not None and level is not None and not opts.regions
            and opts.gain_bound is None and not np.any(w.Gamma)
            and np.linalg.matrix_rank(w.D) == aug.n_inputs):
        # max trace X is unbounded when the stabilising Riccati solution is singular (a
        # state z does not see, e.g. an unweighted actuator state), and the solver fails.
        # Its supremum is the central controller at that level: take it (certified below).
        from .nominal_riccati import hinf_riccati_solution

        p_ric = hinf_riccati_solution(aug.A0, aug.B0, aug.Bw0, w.C, w.D, level)
        if p_ric is not None:
            r_inv = np.linalg.inv(w.D.T @ w.D)
            K = -r_inv @ (aug.B0.T @ p_ric + w.D.T @ w.C)
            info["stage2_fallback"] = ("the LMI's max trace X failed (" + message + "); "
                                       "the central Riccati controller at the same level")
            return finish_nominal(aug, w, K, X=None, gamma_min=gmin, level=level,
                                  regions=opts.regions, gain_bound=None, info=info,
                                  method="lmi", sample_time=opts.sample_time)
    if status is not None:
        return fail(status if status is not DesignStatus.INFEASIBLE
                    else DesignStatus.SOLVER_FAILED,
                    message or "the second stage failed numerically; try another solver",
                    info, gmin)
    xv = np.asarray(X.value, dtype=np.float64)
    xv = 0.5 * (xv + xv.T)
    K = np.linalg.solve(xv.T, np.asarray(Y.value).T).T
    return finish_nominal(aug, w, K, X=xv, gamma_min=gmin, level=level, regions=opts.regions,
                          gain_bound=opts.gain_bound, info=info, method="lmi",
                          sample_time=opts.sample_time)
