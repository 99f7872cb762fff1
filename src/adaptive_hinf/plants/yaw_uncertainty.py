"""From yaw measurements to the ``Σ`` of the paper's uncertain model (eqs 6-9, 22).

``identify_yaw_uncertainty`` builds the regression of eq (22), bounds its equation error
from the measurement-noise bounds and a prior box, runs an identifier, and maps the
ellipsoid to the relative deviations ``δ = (δk5, δk1, δa)`` of the paper's parameterisation
(``A1`` the ``k5`` direction, ``A2`` the ``k1`` direction, ``B3`` the input gain ``a``):
``Σ² = D⁻¹ L S Lᵀ D⁻¹`` with ``D = diag(k5, k1, a)`` at the centre.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike

from .._exceptions import ParameterError
from .._validation import FloatArray, as_positive_scalar, as_vector
from ..identification import (
    DasguptaHuangIdentifier,
    FogelHuangIdentifier,
    OBEIdentifier,
    OBEOptions,
    SetMembershipResult,
)
from ..identification._excitation import excitation_diagnostics, set_shrinkage_warnings
from ..models import Ellipsoid, UncertainAffineSystem
from .paper_constants import PAPER_SIGMA, PAPER_YAW_K, PAPER_YAW_OMEGA, PAPER_YAW_TRIM
from .paper_yaw import yaw_uncertain_system
from .yaw_data import YawData
from .yaw_regression import (
    Parameterisation,
    YawRegression,
    yaw_equation_error_bound,
    yaw_regression,
)

__all__ = ["YawUncertainty", "identify_yaw_uncertainty"]

Method = Literal["volume", "trace", "dasgupta-huang"]
_METHODS = ("volume", "trace", "dasgupta-huang")


@dataclass(frozen=True, eq=False)
class YawUncertainty:
    """Identified uncertainty of the yaw model in the paper's parameterisation.

    Attributes
    ----------
    result : SetMembershipResult
        The ellipsoid over the regression parameters.
    regression : YawRegression
    gamma : ndarray, shape (n - 1,)
        Equation-error bounds used.
    nominal : ndarray, shape (3,)
        ``(k5, k1, a)`` at the centre, ``a = 2 k3 θ_tr0 + k2 + k4 Ω``.
    sigma : ndarray, shape (3, 3)
        Full symmetric ``Σ`` of the relative deviations ``(δk5, δk1, δa)``.
    sigma_diagonal : ndarray, shape (3,)
        Half widths of the relative intervals, ``sqrt(diag(Σ²))`` (the projections).
    sigma_axis_aligned : ndarray, shape (3,)
        A diagonal ``Σ_d`` (the paper's form) whose ellipsoid contains the identified one:
        ``Σ_d = sqrt(κ) · sigma_diagonal`` with ``κ`` the largest eigenvalue of the
        correlation matrix of ``Σ²`` (``1 <= κ <= 3``; ``Σ_d² ⪰ Σ²``).
    theta_trim : float
    warnings : tuple of str
        Excitation diagnostics of the regression and parameters whose set keeps more than
        half of the prior box's width (see
        :func:`adaptive_hinf.identification.excitation_diagnostics`).
    """

    result: SetMembershipResult
    regression: YawRegression
    gamma: FloatArray
    nominal: FloatArray
    sigma: FloatArray
    sigma_diagonal: FloatArray
    sigma_axis_aligned: FloatArray
    theta_trim: float
    warnings: tuple[str, ...] = ()

    @property
    def ellipsoid(self) -> Ellipsoid:
        """``Δ = {δ : δᵀ Σ⁻² δ <= 1}`` (eqs 8-9)."""
        return Ellipsoid(self.sigma)

    def system(self) -> UncertainAffineSystem:
        """:func:`yaw_uncertain_system` at the identified nominal."""
        return yaw_uncertain_system(*(float(v) for v in self.nominal))

    def as_dict(self) -> dict[str, Any]:
        """A JSON-ready summary (lists and floats)."""
        res = self.result
        return {
            "status": res.status.value,
            "message": res.message,
            "failed_sample": res.failed_sample,
            "method": res.method,
            "parameterisation": self.regression.parameterisation,
            "parameter_names": list(res.parameter_names),
            "center": res.center.tolist(),
            "intervals": res.intervals.tolist(),
            "running_intervals": res.running_intervals.tolist(),
            "n_samples": res.n_samples,
            "n_updates": res.n_updates,
            "n_uninformative": res.n_uninformative,
            "theta_trim": self.theta_trim,
            "nominal_k5_k1_gain": self.nominal.tolist(),
            "sigma_relative": self.sigma.tolist(),
            "sigma_relative_half_widths": self.sigma_diagonal.tolist(),
            "sigma_axis_aligned": self.sigma_axis_aligned.tolist(),
            "paper_sigma": list(PAPER_SIGMA),
            "gamma_max": float(np.max(self.gamma)),
            "warnings": list(self.warnings),
        }


def identify_yaw_uncertainty(
    data: YawData,
    *,
    noise_phi: float,
    noise_r: float,
    theta_trim: float = PAPER_YAW_TRIM,
    prior_center: ArrayLike | None = None,
    prior_relative: float = 1.0,
    method: Method = "volume",
    parameterisation: Parameterisation = "auto",
    alpha: float = 0.9,
    options: OBEOptions | None = None,
) -> YawUncertainty:
    r"""Set-membership identification of eq (22) and the ``Σ`` of the paper's model.

    Parameters
    ----------
    data : YawData
        Measurements; ``θ_tr`` (and ``Ω``) held between samples.
    noise_phi, noise_r : float
        Bounds on the measurement noise of ``φ`` and ``r``, ``>= 0``.
    theta_trim : float
        Trim pitch ``θ_tr0`` of the linearisation (eq 6), for ``a = 2 k3 θ_tr0 + k2 + k4 Ω``;
        default :data:`PAPER_YAW_TRIM` (7.6064, at which the printed model gives 72.32).
    prior_center : array_like, shape (5,), optional
        Prior guess of ``k1..k5`` (default the printed values of eq 22).
    prior_relative : float
        The prior box is ``center ± prior_relative · |center|`` per parameter (for the
        lumped ``b = k2 + k4 Ω``: ``± prior_relative · (|k2| + |k4 Ω|)``). It must contain
        the true parameters, and its bounds on ``|k1|``, ``|k5|`` enter the noise bound.
    method : {"volume", "trace", "dasgupta-huang"}
        Fogel-Huang minimum volume / minimum trace, or Dasgupta-Huang.
    parameterisation : {"auto", "full", "lumped"}
        See :func:`yaw_regression`.
    alpha : float
        Dasgupta-Huang's bound on ``λ``.
    options : OBEOptions, optional

    Returns
    -------
    YawUncertainty
        Its ``result.status`` says whether the data contradicted the bounds.

    Raises
    ------
    ParameterError
        If the data cannot identify some parameter direction (the message names it), or on
        bad options.

    Notes
    -----
    The noise model is errors-in-variables, bounded as in :func:`yaw_equation_error_bound`.
    The ellipsoid is mapped to ``(k5, k1, a)`` by ``L`` and to relative deviations about its
    centre by ``D⁻¹``; ``Σ = (D⁻¹ L S Lᵀ D⁻¹)^{1/2}``.
    """
    if method not in _METHODS:
        raise ParameterError(f"method must be one of {_METHODS}; got {method!r}")
    rel = as_positive_scalar(prior_relative, "prior_relative")
    reg = yaw_regression(data, parameterisation=parameterisation)
    if not reg.identifiable:
        raise ParameterError(reg.message)
    k0 = as_vector(PAPER_YAW_K if prior_center is None else prior_center, "prior_center", 5)
    if reg.parameterisation == "full":
        center = k0.copy()
        half = rel * np.abs(k0)
    else:
        om = PAPER_YAW_OMEGA if reg.omega is None else reg.omega
        center = np.array([k0[0], k0[1] + k0[3] * om, k0[2], k0[4]])
        half = rel * np.array([abs(k0[0]), abs(k0[1]) + abs(k0[3] * om), abs(k0[2]),
                               abs(k0[4])])
    if np.any(half <= 0):
        raise ParameterError("the prior box has a zero width: give a nonzero prior_center")
    gamma = yaw_equation_error_bound(data, noise_phi=noise_phi, noise_r=noise_r,
                                     k1_max=abs(center[0]) + half[0],
                                     k5_max=abs(center[-1]) + half[-1])
    lo, hi = center - half, center + half
    ident: OBEIdentifier
    names = {"parameter_names": reg.parameter_names, "options": options}
    if method == "dasgupta-huang":
        ident = DasguptaHuangIdentifier.from_box(lo, hi, alpha=alpha, **names)
    else:
        ident = FogelHuangIdentifier.from_box(lo, hi, criterion=method, **names)
    result = ident.fit(reg.Phi, reg.y, gamma)
    L = reg.paper_transform(float(theta_trim))
    nominal = L @ result.center
    if np.any(nominal == 0):
        raise ParameterError(f"a nominal of (k5, k1, a) is zero ({nominal}); relative "
                             "uncertainty is undefined: choose another theta_trim")
    sigma = result.to_sigma(relative=True, transform=L)
    s2 = sigma @ sigma
    half = np.sqrt(np.diag(s2))
    kappa = float(np.linalg.eigvalsh(s2 / np.outer(half, half))[-1])
    # θ_tr enters through the columns h θ and h θ² (the second and third).
    exc = excitation_diagnostics(reg.Phi, reg.parameter_names, (1, 2))
    warnings = list(exc.warnings)
    if result.success:
        run = result.running_intervals
        # Against the prior ellipsoid's projections, sqrt(m) times the box's half widths.
        prior_half = 0.5 * (hi - lo) * np.sqrt(lo.shape[0])
        warnings += set_shrinkage_warnings(prior_half, 0.5 * (run[:, 1] - run[:, 0]),
                                           reg.parameter_names)
    return YawUncertainty(result=result, regression=reg, gamma=gamma, nominal=nominal,
                          sigma=sigma, sigma_diagonal=half,
                          sigma_axis_aligned=np.sqrt(kappa) * half,
                          theta_trim=float(theta_trim), warnings=tuple(warnings))
