"""Identification of a user's :class:`RegressionModel` from data, with an honest status.

:func:`identify_model` builds the regression, finds the smallest admissible noise bound
``γ*`` (:func:`smallest_noise_bound`), runs the chosen identifier at the given ``γ`` (or at
``gamma_factor · γ*``), diagnoses the excitation, and returns a
:class:`ModelIdentification`: the set, its status (never ``SUCCESS`` when the data admit no
parameter at ``γ``), ``γ*``, the least-squares estimate for comparison, and warnings.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike

from .._exceptions import ParameterError
from .._validation import FloatArray, as_positive_scalar, as_vector
from ._base import OBEOptions
from ._dasgupta_huang import DasguptaHuangIdentifier
from ._exact_polytope import ExactPolytopeIdentifier, PolytopeResult
from ._excitation import ExcitationReport, excitation_diagnostics, set_shrinkage_warnings
from ._fogel_huang import FogelHuangIdentifier
from ._noise_bound import NoiseBound, smallest_noise_bound
from ._regression_model import Regression, RegressionModel
from ._result import IdentificationStatus, SetMembershipResult, symmetric_sqrt

__all__ = ["IdentificationMethod", "ModelIdentification", "identify_model"]

IdentificationMethod = Literal["volume", "trace", "dasgupta-huang", "exact"]
_METHODS: tuple[str, ...] = ("volume", "trace", "dasgupta-huang", "exact")


@dataclass(frozen=True, eq=False)
class ModelIdentification:
    """The identified set of a :class:`RegressionModel` and how far to trust it.

    Attributes
    ----------
    model : RegressionModel
    regression : Regression
        The estimation rows.
    method : str
    gamma : float
        The noise bound used (per row it is ``gamma + discretisation_error``).
    noise_bound : NoiseBound
        ``γ*`` and the Chebyshev estimate ``θ*`` of the estimation rows.
    result : SetMembershipResult or PolytopeResult
        The identifier's own result.
    status : IdentificationStatus
    message : str
    center : ndarray, shape (m,)
        The set's centre: the ellipsoid's, or the middle of the polytope's bounding box.
    shape : ndarray, shape (m, m) or None
        An ellipsoid ``{θ : (θ − c)ᵀ S⁻¹ (θ − c) <= 1}`` containing the set: the OBE's, or
        for the polytope the one through the corners of its bounding box,
        ``S = m · diag(half²)``. ``None`` when the set is empty.
    intervals : ndarray, shape (m, 2)
        Per-parameter bounds (the polytope's exact ones, the ellipsoid's running ones).
    prior_lower, prior_upper : ndarray, shape (m,)
    least_squares : ndarray, shape (m,)
    residual_std : float
        Standard deviation of the least-squares residual.
    excitation : ExcitationReport
    input_relevance : dict of str to float
        For each input regressor, ``γ*`` of the model without it divided by ``γ*``: near 1,
        the data do not show the input's effect (no excitation, or motors off).
    warnings : tuple of str
    """

    model: RegressionModel
    regression: Regression
    method: str
    gamma: float
    noise_bound: NoiseBound
    result: SetMembershipResult | PolytopeResult
    status: IdentificationStatus
    message: str
    center: FloatArray
    shape: FloatArray | None
    intervals: FloatArray
    prior_lower: FloatArray
    prior_upper: FloatArray
    least_squares: FloatArray
    residual_std: float
    excitation: ExcitationReport
    input_relevance: dict[str, float]
    warnings: tuple[str, ...]

    @property
    def success(self) -> bool:
        """Whether the status is ``SUCCESS`` (warnings may still apply)."""
        return self.status is IdentificationStatus.SUCCESS

    @property
    def gamma_star(self) -> float:
        """Smallest admissible noise bound ``γ*`` of the estimation rows."""
        return self.noise_bound.gamma_star

    @property
    def parameter_names(self) -> tuple[str, ...]:
        """Names of the parameters."""
        return self.model.parameter_names

    def as_dict(self) -> dict[str, Any]:
        """A JSON-ready summary."""
        return {
            "model": str(self.model),
            "parameter_names": list(self.parameter_names),
            "method": self.method,
            "status": self.status.value,
            "message": self.message,
            "n_samples": self.regression.n_samples,
            "gamma": self.gamma,
            "gamma_star": self.gamma_star,
            "gamma_over_gamma_star": self.gamma / self.gamma_star if self.gamma_star > 0
            else math.inf,
            "chebyshev_estimate": self.noise_bound.theta.tolist(),
            "center": self.center.tolist(),
            "shape": None if self.shape is None else self.shape.tolist(),
            "intervals": self.intervals.tolist(),
            "prior_box": [self.prior_lower.tolist(), self.prior_upper.tolist()],
            "least_squares": self.least_squares.tolist(),
            "residual_std": self.residual_std,
            "condition": self.excitation.condition,
            "input_r2": self.excitation.input_r2,
            "input_relevance": self.input_relevance,
            "warnings": list(self.warnings),
        }


def _prior(nb: NoiseBound, reg: Regression, scale: float) -> tuple[FloatArray, FloatArray]:
    rms = np.sqrt(np.mean(reg.Phi * reg.Phi, axis=0))
    reach = np.where(rms > 0, max(nb.gamma_star, 1e-12) / np.where(rms > 0, rms, 1.0), 1.0)
    half = scale * (np.abs(nb.theta) + reach)
    return nb.theta - half, nb.theta + half


def identify_model(
    model: RegressionModel,
    data: Mapping[str, ArrayLike] | Sequence[Mapping[str, ArrayLike]] | Regression,
    *,
    method: IdentificationMethod = "volume",
    gamma: float | None = None,
    gamma_factor: float = 1.2,
    prior_lower: ArrayLike | None = None,
    prior_upper: ArrayLike | None = None,
    prior_scale: float = 100.0,
    options: OBEOptions | None = None,
    alpha: float = 0.9,
    relevance_min: float = 1.25,
    weights: ArrayLike | None = None,
) -> ModelIdentification:
    r"""Identify the parameter set of ``model`` from ``data``.

    Parameters
    ----------
    model : RegressionModel
    data : mapping of columns, sequence of them (segments), or a built Regression
    method : {"volume", "trace", "dasgupta-huang", "exact"}
        Fogel-Huang minimum volume or trace, Dasgupta-Huang, or the exact polytope (LP).
    gamma : float, optional
        Bound on ``|e_k|``; default ``gamma_factor · γ*``. The estimated discretisation
        error of a continuous model is added per row.
    gamma_factor : float
        Multiple of ``γ*`` when ``gamma`` is not given (``> 0``; below 1 the set is empty
        and the status says so).
    prior_lower, prior_upper : array_like, shape (m,), optional
        Prior box (it must contain the true parameter). Default: ``θ* ± prior_scale ·
        (|θ*| + γ*/rms(φ))`` per parameter, wide around the Chebyshev estimate.
    prior_scale : float
    options : OBEOptions, optional
        For the OBE methods (``check_consistency`` stays as given, default on).
    alpha : float
        Dasgupta-Huang's bound on ``λ``.
    relevance_min : float
        Warn when removing an input regressor raises ``γ*`` by less than this factor.
    weights : array_like, shape (n,), optional
        Relative bounds per row, ``|e_k| <= γ w_k`` (a weighted sup norm; ``γ*`` is then
        of the weighted residual). All ones by default.

    Returns
    -------
    ModelIdentification

    Raises
    ------
    ParameterError, DimensionError, NonFiniteError
        Bad data or options (one line each; see :meth:`RegressionModel.build`).

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> u = rng.uniform(-1, 1, 400)
    >>> r = np.zeros(400)
    >>> for k in range(1, 400):
    ...     r[k] = 0.9 * r[k - 1] + 0.5 * u[k - 1] + rng.uniform(-0.01, 0.01)
    >>> m = RegressionModel.parse("r", ["r[k-1]", "u[k-1]"], names=["a", "b"])
    >>> res = identify_model(m, {"r": r, "u": u})
    >>> res.status.value, bool(res.gamma_star < 0.01)
    ('success', True)
    >>> bool(abs(res.center[0] - 0.9) < 0.01 and abs(res.center[1] - 0.5) < 0.01)
    True
    """
    if method not in _METHODS:
        raise ParameterError(f"method must be one of {_METHODS}; got {method!r}")
    reg = data if isinstance(data, Regression) else model.build(data)
    m = model.dim
    w = (np.ones(reg.n_samples) if weights is None
         else as_vector(weights, "weights", reg.n_samples))
    nb = smallest_noise_bound(reg.Phi, reg.y, weights=w)
    if gamma is None:
        factor = as_positive_scalar(gamma_factor, "gamma_factor")
        g = factor * nb.gamma_star
        if g <= 0:
            raise ParameterError("the data fit the model exactly (gamma* = 0): give a "
                                 "positive --gamma (the measurement resolution, say)")
    else:
        g = as_positive_scalar(gamma, "gamma")
    per_row = g * w + reg.discretisation_error
    if prior_lower is None or prior_upper is None:
        lo, hi = _prior(nb, reg, as_positive_scalar(prior_scale, "prior_scale"))
        if prior_lower is not None:
            lo = as_vector(prior_lower, "prior_lower", m)
        if prior_upper is not None:
            hi = as_vector(prior_upper, "prior_upper", m)
    else:
        lo = as_vector(prior_lower, "prior_lower", m)
        hi = as_vector(prior_upper, "prior_upper", m)
    names = model.parameter_names
    result: SetMembershipResult | PolytopeResult
    if method == "exact":
        result = ExactPolytopeIdentifier(lo, hi, parameter_names=names).fit(
            reg.Phi, reg.y, per_row)
    elif method == "dasgupta-huang":
        result = DasguptaHuangIdentifier.from_box(lo, hi, alpha=alpha, options=options,
                                                  parameter_names=names).fit(
            reg.Phi, reg.y, per_row)
    else:
        result = FogelHuangIdentifier.from_box(lo, hi, criterion=method, options=options,
                                               parameter_names=names).fit(
            reg.Phi, reg.y, per_row)
    status, message = result.status, result.message
    if status is IdentificationStatus.EMPTY_INTERSECTION and g < nb.gamma_star:
        message += (f" (gamma = {g:.6g} is below the smallest admissible bound gamma* = "
                    f"{nb.gamma_star:.6g})")
    exc = excitation_diagnostics(reg.Phi, names, model.exogenous_terms())
    warnings = list(exc.warnings)
    relevance: dict[str, float] = {}
    for j in model.exogenous_terms():
        others = [i for i in range(m) if i != j]
        if not others or nb.gamma_star <= 0:
            continue
        ratio = (smallest_noise_bound(reg.Phi[:, others], reg.y, weights=w).gamma_star
                 / nb.gamma_star)
        relevance[names[j]] = ratio
        if ratio < relevance_min:
            warnings.append(
                f"without the input regressor of {names[j]} the smallest admissible noise "
                f"bound grows by only {100 * (ratio - 1):.1f}%: the data barely show the "
                f"input's effect (no excitation, or motors off/disarmed), so the set of "
                f"{names[j]} does not measure a control effectiveness")
    center: FloatArray
    shape: FloatArray | None
    if isinstance(result, PolytopeResult):
        intervals = result.intervals
        center = 0.5 * (result.lower + result.upper)
        half = 0.5 * (result.upper - result.lower)
        shape = None if not result.success else m * np.diag(np.maximum(half, 1e-300) ** 2)
    else:
        intervals = result.running_intervals
        center = result.center
        half = 0.5 * (intervals[:, 1] - intervals[:, 0])
        shape = None if status is IdentificationStatus.EMPTY_INTERSECTION else result.shape
    if status is not IdentificationStatus.EMPTY_INTERSECTION:
        # The prior's own projection: the box, or the ellipsoid through its corners.
        prior_half = 0.5 * (hi - lo) * (1.0 if method == "exact" else math.sqrt(m))
        warnings.extend(set_shrinkage_warnings(prior_half, half, names))
    ls, *_ = np.linalg.lstsq(reg.Phi, reg.y, rcond=None)
    res = reg.y - reg.Phi @ ls
    dof = max(reg.n_samples - m, 1)
    return ModelIdentification(
        model=model, regression=reg, method=method, gamma=g, noise_bound=nb, result=result,
        status=status, message=message, center=np.asarray(center, dtype=np.float64),
        shape=shape, intervals=intervals, prior_lower=lo, prior_upper=hi,
        least_squares=np.asarray(ls, dtype=np.float64),
        residual_std=float(math.sqrt(float(res @ res) / dof)), excitation=exc,
        input_relevance=relevance, warnings=tuple(warnings))


def sigma_of(ident: ModelIdentification, selected: Sequence[int]) -> FloatArray:
    """``Σ`` of the projection of the identified ellipsoid on the ``selected`` parameters."""
    if ident.shape is None:
        raise ParameterError(f"the identification has no set ({ident.status.value}): "
                             f"{ident.message}")
    idx = list(selected)
    return symmetric_sqrt(ident.shape[np.ix_(idx, idx)])
