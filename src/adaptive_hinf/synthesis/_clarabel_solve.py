"""The Clarabel back-end of Step 2 (the default): the method's ``"conic"`` formulation,
built in NumPy, solved by Clarabel's Python API; without a certified answer, the cvxpy
back-end's diagnosis (``VariableGainOptions.diagnose``)."""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Any

from .._validation import FloatArray
from ._clarabel_backend import LMIFamily, solve_conic, with_gain_condition
from ._cvxpy_solve import solve_cvxpy
from ._method_base import GainCondition, PreparedProblem, RawSolution, SynthesisBackend
from .result import DesignStatus

if TYPE_CHECKING:
    from ..models import Ellipsoid, PerformanceWeights
    from .result import VariableGainDesign

__all__ = ["CLARABEL", "solve_clarabel"]


def solve_clarabel(problem: PreparedProblem, ellipsoid: Ellipsoid,
                   w: PerformanceWeights, k0: FloatArray | None, kk: FloatArray | None,
                   gain: GainCondition | None = None) -> VariableGainDesign:
    """Build the conic data, solve, finish; fall back to the cvxpy diagnosis."""
    opts, method = problem.options, problem.method_spec
    t0 = time.perf_counter()
    family: LMIFamily = method.build("conic", problem, ellipsoid, w, k0, kk)
    if gain is not None:
        family = with_gain_condition(family, gain)
    t_built = time.perf_counter()
    sol = solve_conic(family, settings=opts.solver_options)
    info: dict[str, Any] = {
        "method": method.name, "backend": "clarabel", "solver": "CLARABEL (direct)",
        "solver_status": sol.status, "iterations": sol.iterations,
        "time_solver": sol.solve_time, "time_setup": sol.setup_time,
        "time_build": t_built - t0, "n_lmis": family.n_lmis,
        "lmi_size": family.lmi_size, "fallback": None,
    }
    if not sol.solved:
        return _fallback(problem, ellipsoid, w, k0, kk, info, f"Clarabel ended {sol.status}",
                         gain)
    X, Yall, delta = family.unpack(sol.x)
    y0 = Yall[0] if k0 is None else None
    y = None if kk is not None else Yall[(1 if k0 is None else 0):]
    d = problem._finish(ellipsoid, w, k0, kk, RawSolution(0.5 * (X + X.T), y0, y, delta),
                        info)
    if not d.success and opts.certify:
        return _fallback(problem, ellipsoid, w, k0, kk, info,
                         "singular X" if d.certificate is None else "certificate failed",
                         gain)
    return d


def _fallback(problem: PreparedProblem, ellipsoid: Ellipsoid, w: PerformanceWeights,
              k0: FloatArray | None, kk: FloatArray | None, info: dict[str, Any], why: str,
              gain: GainCondition | None = None) -> VariableGainDesign:
    """The cvxpy formulation, for its diagnosis, when Clarabel has no certified answer."""
    info = {**info, "fallback": why}
    n_lmis = int(info.get("n_lmis", 0))
    if not problem.options.diagnose:
        return problem._failed(
            ellipsoid, w, k0, kk, DesignStatus.SOLVER_FAILED,
            f"the Clarabel back-end gave no certified design ({why}); rerun with "
            "VariableGainOptions(diagnose=True) for a diagnosis, or backend='cvxpy'",
            info, n_lmis)
    if "cvxpy" not in problem.method_spec.formulations:
        return problem._failed(
            ellipsoid, w, k0, kk, DesignStatus.SOLVER_FAILED,
            f"the Clarabel back-end gave no certified design ({why}); method="
            f"{problem.method!r} has no cvxpy formulation to diagnose it", info, n_lmis)
    return solve_cvxpy(problem, ellipsoid, w, k0, kk, gain, {"direct": info, "fallback": why})


CLARABEL = SynthesisBackend(name="clarabel", formulation="conic", solve=solve_clarabel,
                            summary="conic data built in NumPy, Clarabel called directly")
