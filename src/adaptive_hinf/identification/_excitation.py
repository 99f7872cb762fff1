"""Excitation diagnostics of a regression: is there information for every parameter?

Three checks, each a warning in plain words when it fails:

* the condition number of the column-normalised information matrix ``Φᵀ Φ`` (directions
  the data barely see);
* per parameter, how much of the prior's width the set keeps (computed by the caller from
  the set; see :func:`set_shrinkage_warnings`);
* for each input regressor (a term without the output), the squared multiple correlation
  ``R²`` with the regressors that are not inputs (the output's lags, the constant): close
  to 1, the input is (nearly) a linear function of
  the output's own history, the signature of closed-loop data without an external
  excitation (a controller answering disturbances, or motors off and the vehicle moved by
  hand), and its parameter cannot be separated from the others.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .._validation import FloatArray

__all__ = ["ExcitationReport", "excitation_diagnostics"]


@dataclass(frozen=True, eq=False)
class ExcitationReport:
    """What the regressors tell about each parameter.

    Attributes
    ----------
    condition : float
        Condition number of the column-normalised ``ΦᵀΦ`` (``inf`` if singular).
    column_rms : ndarray, shape (m,)
        Root mean square of each regressor column.
    input_r2 : dict of str to float
        ``R²`` of each input regressor on the regressors that are not inputs.
    warnings : tuple of str
    """

    condition: float
    column_rms: FloatArray
    input_r2: dict[str, float]
    warnings: tuple[str, ...]


def excitation_diagnostics(
    Phi: FloatArray,
    names: Sequence[str],
    inputs: Sequence[int] = (),
    *,
    condition_max: float = 1e6,
    r2_max: float = 0.95,
) -> ExcitationReport:
    """Diagnose a regressor matrix (see the module doc).

    Parameters
    ----------
    Phi : ndarray, shape (n, m)
    names : sequence of str, length m
    inputs : sequence of int
        Columns that carry an input (their ``R²`` on the others is checked).
    condition_max : float
        Warn above this condition number.
    r2_max : float
        Warn when an input's ``R²`` exceeds it.
    """
    n, m = Phi.shape
    rms = np.sqrt(np.mean(Phi * Phi, axis=0)) if n else np.zeros(m)
    warnings: list[str] = []
    safe = np.where(rms > 0, rms, 1.0)
    s = np.linalg.svd(Phi / safe, compute_uv=False) if n else np.zeros(m)
    cond = float(s[0] ** 2 / s[-1] ** 2) if s.size and s[-1] > 0 else float("inf")
    for j in (int(i) for i in np.flatnonzero(rms == 0)):
        warnings.append(f"the regressor of {names[j]} is zero throughout: {names[j]} is not "
                        "identified")
    if cond > condition_max:
        warnings.append(f"the information matrix is ill conditioned (condition {cond:.3g} > "
                        f"{condition_max:.0e}): some combination of parameters is barely "
                        "excited; excite the system or lump parameters")
    r2: dict[str, float] = {}
    own = [i for i in range(m) if i not in set(int(k) for k in inputs)]
    for j in (int(i) for i in inputs):
        others = own  # the output's history and the constant: feedback shows there
        col = Phi[:, j]
        if not others or rms[j] == 0:
            continue
        X = Phi[:, others]
        coef, *_ = np.linalg.lstsq(X, col, rcond=None)
        res = col - X @ coef
        ss = float(col @ col) if not np.any(np.all(X == X[:1], axis=0)) else float(
            np.sum((col - col.mean()) ** 2))
        val = 1.0 - float(res @ res) / ss if ss > 0 else 1.0
        r2[names[j]] = val
        if val > r2_max:
            warnings.append(
                f"the input regressor of {names[j]} is explained to R^2 = {val:.3f} by the "
                "output's own history: closed-loop data without external excitation (or motors "
                f"off); {names[j]} cannot be separated from the others, so a set excluding "
                "0 says nothing about control effectiveness. Add an excitation signal "
                "(a chirp or steps on the setpoint) or use open-loop data")
    return ExcitationReport(condition=cond, column_rms=rms, input_r2=r2,
                            warnings=tuple(warnings))


def set_shrinkage_warnings(prior_half: FloatArray, set_half: FloatArray,
                           names: Sequence[str], *, keep_max: float = 0.5) -> list[str]:
    """Warnings for parameters whose set keeps more than ``keep_max`` of the prior width."""
    out = []
    for j, name in enumerate(names):
        ratio = float(set_half[j] / prior_half[j]) if prior_half[j] > 0 else 0.0
        if ratio > keep_max:
            out.append(f"the set of {name} keeps {100 * ratio:.0f}% of the prior's width: "
                       "the data barely inform it and the prior decides its bounds")
    return out
