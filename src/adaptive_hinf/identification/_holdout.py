"""Validation of an identified set on held-out data: prediction intervals and violations.

For a regressor ``φ`` the set predicts ``φᵀθ`` within ``φᵀc ± sqrt(φᵀSφ)`` (the ellipsoid
``S`` of :class:`ModelIdentification`, which for the exact polytope is the one through its
bounding box's corners; for the polytope itself the box bound ``φᵀc ± |φ|ᵀh`` is used,
tighter). The measured output must lie within that interval widened by ``γ``; a row outside
is a violation. The comparison is least squares ``φᵀθ_LS ± k σ`` with ``σ`` the residual
standard deviation of the estimation rows.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._exceptions import ParameterError
from .._validation import FloatArray
from ._exact_polytope import PolytopeResult
from ._model_identification import ModelIdentification
from ._regression_model import Regression

__all__ = ["PredictionCheck", "validate_prediction"]


@dataclass(frozen=True, eq=False)
class PredictionCheck:
    """Prediction bounds on held-out rows and how often the measurement leaves them.

    Attributes
    ----------
    t, y : ndarray, shape (n,)
        Time and measured output (minus known offsets) of the held-out rows.
    lower, upper : ndarray, shape (n,)
        Bounds of the set's prediction, widened by the noise bound.
    ls_lower, ls_upper : ndarray, shape (n,)
        Least squares ``± k σ``.
    k_sigma : float
    violations, ls_violations : int
        Rows outside the set's (least squares') bounds.
    """

    t: FloatArray
    y: FloatArray
    lower: FloatArray
    upper: FloatArray
    ls_lower: FloatArray
    ls_upper: FloatArray
    k_sigma: float
    violations: int
    ls_violations: int

    @property
    def n_samples(self) -> int:
        """Held-out rows."""
        return int(self.y.shape[0])

    def as_dict(self) -> dict[str, Any]:
        """A JSON-ready summary (counts and mean widths)."""
        return {"n_samples": self.n_samples, "violations": self.violations,
                "ls_violations": self.ls_violations, "k_sigma": self.k_sigma,
                "mean_width": float(np.mean(self.upper - self.lower)) if self.n_samples
                else math.nan,
                "ls_mean_width": float(np.mean(self.ls_upper - self.ls_lower))
                if self.n_samples else math.nan}


def validate_prediction(ident: ModelIdentification, holdout: Regression, *,
                        k_sigma: float = 3.0, weights: FloatArray | None = None
                        ) -> PredictionCheck:
    """Prediction intervals of ``ident``'s set on ``holdout`` rows and violation counts.

    ``weights`` are the held-out rows' relative bounds (``|e_k| <= γ w_k``), ones by
    default.

    Raises
    ------
    ParameterError
        If the identification has no set (its status is an empty set) or the held-out rows
        have another number of parameters.
    """
    if ident.shape is None:
        raise ParameterError(f"no set to validate ({ident.status.value}): {ident.message}")
    Phi = holdout.Phi
    if Phi.shape[1] != ident.center.shape[0]:
        raise ParameterError(f"held-out rows have {Phi.shape[1]} regressors; the set has "
                             f"{ident.center.shape[0]} parameters")
    mid = Phi @ ident.center
    if isinstance(ident.result, PolytopeResult):
        half = np.abs(Phi) @ (0.5 * (ident.intervals[:, 1] - ident.intervals[:, 0]))
    else:
        half = np.sqrt(np.maximum(np.einsum("ij,jk,ik->i", Phi, ident.shape, Phi), 0.0))
    w = np.ones(holdout.n_samples) if weights is None else np.asarray(weights, dtype=float)
    g = ident.gamma * w + holdout.discretisation_error
    lower, upper = mid - half - g, mid + half + g
    ls_mid = Phi @ ident.least_squares
    band = k_sigma * ident.residual_std
    y = holdout.y
    return PredictionCheck(
        t=holdout.t, y=y, lower=lower, upper=upper, ls_lower=ls_mid - band,
        ls_upper=ls_mid + band, k_sigma=float(k_sigma),
        violations=int(np.count_nonzero((y < lower) | (y > upper))),
        ls_violations=int(np.count_nonzero((y < ls_mid - band) | (y > ls_mid + band))))
