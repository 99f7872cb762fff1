"""The cvxpy back-end: Theorem 1 (LMI 16) as cvxpy expressions, solving cvxpy problems,
mapping their outcome to a status and a message, and the phase-1 infeasibility diagnosis."""

from __future__ import annotations

import logging
import time
import warnings
from dataclasses import dataclass
from typing import Any

import cvxpy as cp
import numpy as np

from .._validation import FloatArray
from ..models import AugmentedSystem, PerformanceWeights
from ._clarabel_backend import DEFAULT_SETTINGS
from ._method_base import MU_CAP, GainCondition
from .result import DesignStatus

__all__ = [
    "CLARABEL_DEFAULTS",
    "CvxpyLMIProblem",
    "lmi16_expression",
    "phase1_margin",
    "solve_problem",
    "theorem1_problem",
    "theorem1_variables",
    "value_of",
]

logger = logging.getLogger(__name__)

_OK = {cp.OPTIMAL, cp.OPTIMAL_INACCURATE}
_INFEASIBLE = {cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE}

#: Tight defaults for Clarabel (the direct back-end's): certificates are checked
#: afterwards, so accuracy matters.
CLARABEL_DEFAULTS: dict[str, Any] = dict(DEFAULT_SETTINGS)


def value_of(expr: cp.Expression) -> float:
    """The scalar value of a solved cvxpy expression (NaN if it has none)."""
    v = expr.value
    return float("nan") if v is None else float(np.asarray(v).reshape(()))


def _solve_once(problem: cp.Problem, solver: str, opts: dict[str, Any]) -> str | None:
    """Solve; return an error text if the solver raised."""
    try:
        with warnings.catch_warnings():
            # cvxpy warns on OPTIMAL_INACCURATE; we report it in ``info`` and certify anyway.
            warnings.filterwarnings("ignore", message="Solution may be inaccurate")
            problem.solve(solver=solver, **opts)
    except cp.error.SolverError as err:
        return str(err)
    return None


def solve_problem(
    problem: cp.Problem, solver: str, solver_options: dict[str, Any] | None
) -> tuple[DesignStatus | None, str, dict[str, Any]]:
    """Solve and return ``(None, "", info)`` on success or ``(status, message, info)``.

    ``None`` means the solver claims a solution; the caller still certifies it. With
    Clarabel, a failure at the tight default tolerances is retried once at Clarabel's own
    defaults (``info["retried"]``), since ill-posed minimum-γ problems (the infimum is
    approached with unbounded gains) sometimes stall at 1e-9.
    """
    user = dict(solver_options or {})
    tight = solver.upper() == "CLARABEL" and not user
    opts = dict(CLARABEL_DEFAULTS) if tight else user
    t0 = time.perf_counter()
    err = _solve_once(problem, solver, opts)
    retried = False
    if tight and (err is not None or problem.status not in _OK | _INFEASIBLE):
        retried = True
        err = _solve_once(problem, solver, {})
    info: dict[str, Any] = {"time_total": time.perf_counter() - t0, "solver": solver,
                            "solver_status": problem.status, "retried": retried}
    if err is not None:
        return (DesignStatus.SOLVER_FAILED,
                f"the solver {solver} failed ({err}); try another solver (e.g. SCS), "
                "rescale the plant, or pass solver_options={'verbose': True}", info)
    stats = problem.solver_stats
    if stats is not None:
        info.update(time_solver=stats.solve_time, iterations=stats.num_iters)
    logger.debug("solved %s: %s in %.3fs", solver, problem.status, info["time_total"])
    if problem.status in _OK:
        return None, "", info
    if problem.status in _INFEASIBLE:
        return DesignStatus.INFEASIBLE, "", info
    return (DesignStatus.SOLVER_FAILED,
            f"the solver ended with status {problem.status!r}; try another solver or "
            "rescale the plant", info)


#: Bounds of the phase-1 search box; documented in the infeasibility messages.
PHASE1_CAPS = {"trace_x": 1e6, "delta": 1e8, "gain_var": 1e6}


def phase1_margin(
    lmis: list[cp.Expression], variables: dict[str, cp.Expression], solver: str
) -> float | None:
    """Best margin ``s*`` of ``min s s.t. F_k ≼ sI`` over a bounded box of the variables.

    A positive ``s*`` proves there is no solution inside the box (``trace X <= 1e6``,
    ``δ <= 1e8``, ``||Y_i||_F <= 1e6``): the design is infeasible in that box. A negative one
    shows a strictly feasible point exists, so a failed main solve was numerical. Returns
    None if even phase 1 fails.

    Used because interior-point SDP solvers do not always certify infeasibility of
    ``min δ`` problems (Clarabel was seen to stall instead).
    """
    s = cp.Variable(name="s")
    cons: list[cp.Constraint] = [F << s * np.eye(F.shape[0]) for F in lmis]
    X = variables.get("X")
    if X is not None:
        cons += [-X << s * np.eye(X.shape[0]), cp.trace(X) <= PHASE1_CAPS["trace_x"]]
    if "delta" in variables:
        cons += [variables["delta"] <= PHASE1_CAPS["delta"]]
    for name, var in variables.items():
        if name.startswith("Y"):
            cons.append(cp.norm(var, "fro") <= PHASE1_CAPS["gain_var"])
    prob = cp.Problem(cp.Minimize(s), cons)
    if _solve_once(prob, solver, {}) is not None or prob.status not in _OK:
        return None
    return value_of(s)


@dataclass(frozen=True, eq=False)
class CvxpyLMIProblem:
    """A Theorem 1 problem in cvxpy: the problem, its LMIs and its named variables.

    Attributes
    ----------
    problem : cvxpy.Problem
        ``min δ`` subject to the LMIs ``≼ -strictness·I`` and ``X ≽ strictness·I``.
    lmis : list of cvxpy.Expression
        The symmetric LMI expressions (for :func:`phase1_margin`).
    variables : dict
        ``"X"``, ``"delta"``, ``"Y0"`` when ``K0`` is co-designed, ``"Y1".."YN"`` when the
        variable gains are free.
    lmi_size : int
    """

    problem: cp.Problem
    lmis: list[cp.Expression]
    variables: dict[str, cp.Expression]
    lmi_size: int

    def with_gain_condition(self, cond: GainCondition) -> CvxpyLMIProblem:
        """The problem with the gain condition ``X ≽ μI`` (replacing the strictness floor,
        the first constraint) and ``||Y_b||₂ <= κμ`` (:class:`~._method_base.GainCondition`:
        ``Y_b`` is ``Y0`` or every ``Y`` stacked; with ``cond.mu`` None, ``μ`` is a
        variable, ``δ <= cond.delta_max`` and the objective ``max μ``)."""
        v = self.variables
        X = v["X"]
        names = sorted((k for k in v if k[0] == "Y" and k[1:].isdigit()), key=_y_order)
        ys = [v[k] for k in (names if cond.all_gains else ["Y0"])]
        yb = ys[0] if len(ys) == 1 else cp.vstack(ys)
        rows, nbar = yb.shape
        extra: list[cp.Constraint] = []
        objective = self.problem.objective
        if cond.mu is None:
            assert cond.delta_max is not None, "a variable μ needs delta_max"
            mu: cp.Expression = cp.Variable(name="mu")
            extra = [v["delta"] <= cond.delta_max, mu <= MU_CAP]
            objective = cp.Maximize(mu)
        else:
            mu = cp.Constant(cond.mu)
        bound = cond.kappa * mu
        cons = [X >> mu * np.eye(nbar),
                cp.bmat([[bound * np.eye(rows), yb], [yb.T, bound * np.eye(nbar)]]) >> 0,
                *extra, *self.problem.constraints[1:]]
        return CvxpyLMIProblem(problem=cp.Problem(objective, cons),
                               lmis=self.lmis, variables=self.variables,
                               lmi_size=self.lmi_size)

    def solution(self, n_params: int) -> tuple[FloatArray, FloatArray | None,
                                               FloatArray | None, float]:
        """``(X, Y0, Y, δ)`` after a solve; ``Y0``/``Y`` are None when not variables."""
        v = self.variables
        X = np.asarray(v["X"].value, dtype=np.float64)
        y0 = None if "Y0" not in v else np.asarray(v["Y0"].value, dtype=np.float64)
        y = None if "Y1" not in v else np.stack(
            [np.asarray(v[f"Y{i + 1}"].value, dtype=np.float64) for i in range(n_params)])
        return 0.5 * (X + X.T), y0, y, value_of(v["delta"])


def _y_order(name: str) -> int:
    """``"Y3"`` -> 3 (the variables' order, not the dictionary's)."""
    return int(name[1:])


def lmi16_expression(
    aug: AugmentedSystem, w: PerformanceWeights, K0: FloatArray | None, X: cp.Expression,
    Y0: cp.Expression | None, Y: list[cp.Expression], delta: cp.Expression,
    theta: FloatArray, theta_hat: FloatArray,
) -> cp.Expression:
    """LMI (16) at one corner pair, as a symmetric cvxpy expression.

    ``K0 X`` is ``Y0`` when ``K0`` is None (co-design); ``Y`` holds ``Y_i = K_i X``.
    """
    Ah, Bh, _ = aug.at(theta_hat)
    _, Bt, Bwt = aug.at(theta)
    dY = sum((theta_hat[i] * Y[i] for i in range(len(Y)) if theta_hat[i] != 0),
             start=cp.Constant(np.zeros((aug.n_inputs, aug.n_states))))
    k0x = K0 @ X if Y0 is None else Y0
    M = Ah @ X + Bh @ k0x + Bt @ dY
    Z = w.C @ X + w.D @ k0x + w.D @ dY
    la, q = aug.n_exogenous, w.n_outputs
    F = cp.bmat([
        [M + M.T, Bwt, Z.T],
        [Bwt.T, -delta * np.eye(la), w.Gamma.T],
        [Z, w.Gamma, -np.eye(q)],
    ])
    return (F + F.T) / 2


def theorem1_variables(aug: AugmentedSystem, *, k0_free: bool, gains_free: bool
                       ) -> dict[str, cp.Expression]:
    """The decision variables of Theorem 1: ``X``, ``delta``, ``Y0`` (``K0 X``, when
    ``k0_free``) and ``Y1..YN`` (``K_i X``, when ``gains_free``), by name."""
    nbar, m = aug.n_states, aug.n_inputs
    variables: dict[str, cp.Expression] = {
        "X": cp.Variable((nbar, nbar), symmetric=True, name="X"),
        "delta": cp.Variable(name="delta")}
    if k0_free:
        variables["Y0"] = cp.Variable((m, nbar), name="Y0")
    if gains_free:
        variables.update({f"Y{i + 1}": cp.Variable((m, nbar), name=f"Y{i + 1}")
                          for i in range(aug.n_params)})
    return variables


def theorem1_problem(
    aug: AugmentedSystem, w: PerformanceWeights, K0: FloatArray | None,
    K: FloatArray | None, theta: FloatArray, theta_hat: FloatArray, *, strictness: float,
) -> CvxpyLMIProblem:
    """``min δ`` s.t. LMI (16) at the corner pairs ``(theta[p], theta_hat[p])``.

    Parameters
    ----------
    aug : AugmentedSystem
    w : PerformanceWeights
    K0 : ndarray, shape (m, n̄), or None
        None co-designs ``K0`` (``Y0 = K0 X`` is a variable).
    K : ndarray, shape (N, m, n̄), or None
        Fixed variable gains (``Y_i = K_i X``); None makes ``Y_1..Y_N`` variables.
    theta, theta_hat : ndarray, shape (P, N)
    strictness : float
    """
    nbar, n_par = aug.n_states, aug.n_params
    variables = theorem1_variables(aug, k0_free=K0 is None, gains_free=K is None)
    X, delta, Y0 = variables["X"], variables["delta"], variables.get("Y0")
    Y = ([variables[f"Y{i + 1}"] for i in range(n_par)] if K is None
         else [K[i] @ X for i in range(n_par)])
    size = nbar + aug.n_exogenous + w.n_outputs
    lmis = [lmi16_expression(aug, w, K0, X, Y0, Y, delta, theta[p], theta_hat[p])
            for p in range(theta.shape[0])]
    cons = [X >> strictness * np.eye(nbar),
            *[F << -strictness * np.eye(size) for F in lmis]]
    return CvxpyLMIProblem(problem=cp.Problem(cp.Minimize(delta), cons), lmis=lmis,
                           variables=variables, lmi_size=size)
