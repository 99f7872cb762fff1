"""The cvxpy back-end of Step 2: the method's ``"cvxpy"`` formulation solved by any cvxpy
SDP solver (``VariableGainOptions.solver``), with a retry and a phase-1 diagnosis of
infeasibility."""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Any

from .._validation import FloatArray
from ._cvxpy_backend import CvxpyLMIProblem, phase1_margin, solve_problem
from ._method_base import GainCondition, PreparedProblem, RawSolution, SynthesisBackend
from .result import DesignStatus

if TYPE_CHECKING:
    from ..models import Ellipsoid, PerformanceWeights
    from .result import VariableGainDesign

__all__ = ["CVXPY", "solve_cvxpy"]


def solve_cvxpy(problem: PreparedProblem, ellipsoid: Ellipsoid, w: PerformanceWeights,
                k0: FloatArray | None, kk: FloatArray | None,
                gain: GainCondition | None = None,
                extra: dict[str, Any] | None = None) -> VariableGainDesign:
    """Build, solve, diagnose a failure; ``extra`` is merged into ``info``."""
    aug, opts, method = problem.aug, problem.options, problem.method_spec
    t0 = time.perf_counter()
    built: CvxpyLMIProblem = method.build("cvxpy", problem, ellipsoid, w, k0, kk)
    if gain is not None:
        built = built.with_gain_condition(gain)
    t_built = time.perf_counter()
    status, message, info = solve_problem(built.problem, opts.solver, opts.solver_options)
    n_lmis = len(built.lmis)
    info = {"method": method.name, "backend": "cvxpy", "fallback": None, **info,
            "n_lmis": n_lmis, "lmi_size": built.lmi_size, "time_build": t_built - t0,
            **(extra or {})}
    if status is not None:
        infeasible = _diagnosed(problem, ellipsoid, w, k0, kk, built, status, info)
        return infeasible or problem._failed(ellipsoid, w, k0, kk, status, message, info,
                                             n_lmis)
    X, y0, y, delta = built.solution(aug.n_params)
    d = problem._finish(ellipsoid, w, k0, kk, RawSolution(X, y0, y, delta), info)
    if not d.success and d.certificate is not None:
        return _diagnosed(problem, ellipsoid, w, k0, kk, built, d.status, info) or d
    return d


def _diagnosed(problem: PreparedProblem, ellipsoid: Ellipsoid, w: PerformanceWeights,
               k0: FloatArray | None, kk: FloatArray | None, built: CvxpyLMIProblem,
               status: DesignStatus, info: dict[str, Any]) -> VariableGainDesign | None:
    """The INFEASIBLE design if the phase-1 margin proves it (or the solver said so);
    None when a failed solve was numerical (a strictly feasible point exists)."""
    n_lmis = len(built.lmis)
    relaxed = problem.method_spec.relaxation
    margin = phase1_margin(built.lmis, built.variables, problem.options.solver)
    info["phase1_margin"] = margin
    what = "the relaxed LMIs" if relaxed else f"LMI (16) at the {n_lmis} corner pairs"
    if status is DesignStatus.INFEASIBLE or (margin is not None and margin > 0):
        hint = " The vertex method (method='vertex') is less conservative." if relaxed else ""
        return problem._failed(
            ellipsoid, w, k0, kk, DesignStatus.INFEASIBLE,
            f"{what} {'are' if relaxed else 'is'} infeasible"
            + ("" if margin is None else
               f" (phase 1: no X, Y with trace X ≤ 1e6, γ² ≤ 1e8, ||Y_i|| ≤ 1e6 "
               f"satisfies it with a margin better than {margin:.2g})")
            + ": the uncertainty may be too large"
            + ("" if k0 is None else " for this K0")
            + ". Try a smaller Σ, a K0 with more stability margin (a suboptimal γ or a "
            "pole region in Step 1) or K0=None to co-design it, or other weights C, D."
            + hint, info, n_lmis)
    return None


CVXPY = SynthesisBackend(name="cvxpy", formulation="cvxpy", solve=solve_cvxpy,
                         summary="the problem written in cvxpy (any cvxpy SDP solver)")
