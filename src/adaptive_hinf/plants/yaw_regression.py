"""The regression of the yaw model (eq 22) in discrete time, with an identifiability check.

Eq (22): ``φ' = r``, ``r' = k1 r + k2 θ + k3 θ² + k4 Ω θ + k5 φ`` (``θ = θ_tr``).
Integrating the second equation over one sampling interval ``[t_k, t_{k+1}]`` of length
``h_k``, with ``θ`` and ``Ω`` held (ZOH) and ``∫ r dt = φ_{k+1} − φ_k`` exactly:

``r_{k+1} − r_k = k1 (φ_{k+1} − φ_k) + k2 h_k θ_k + k3 h_k θ_k² + k4 h_k Ω_k θ_k
+ k5 h_k (φ_k + φ_{k+1})/2 + d_k``,

where only the trapezoidal rule for ``∫ φ dt`` leaves an error, ``|d_k| <= |k5| h_k³
max|r'| / 12``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from .._exceptions import ParameterError
from .._validation import FloatArray, as_positive_scalar
from .yaw_data import YawData

__all__ = [
    "YawRegression",
    "yaw_equation_error_bound",
    "yaw_regression",
]

Parameterisation = Literal["auto", "full", "lumped"]
_PARAMETERISATIONS = ("auto", "full", "lumped")
FULL_NAMES: tuple[str, ...] = ("k1", "k2", "k3", "k4", "k5")
LUMPED_NAMES: tuple[str, ...] = ("k1", "k2+k4*Omega", "k3", "k5")


@dataclass(frozen=True, eq=False)
class YawRegression:
    """Regressors and outputs of eq (22) and what the data can identify.

    Attributes
    ----------
    Phi : ndarray, shape (n - 1, p)
        One regressor per sampling interval.
    y : ndarray, shape (n - 1,)
        ``r_{k+1} − r_k``.
    h : ndarray, shape (n - 1,)
        Sampling intervals.
    parameter_names : tuple of str
        ``("k1", "k2", "k3", "k4", "k5")`` (full) or ``("k1", "k2+k4*Omega", "k3", "k5")``
        (lumped: Ω constant, ``b = k2 + k4 Ω``).
    parameterisation : {"full", "lumped"}
    omega : float or None
        ``Ω`` at which the input gain is evaluated: the constant ``Ω`` of the data, or its
        mean when it varies (``None`` if the data have no ``omega`` column).
    singular_values : ndarray, shape (p,)
        Of the column-normalised regressor matrix, largest first.
    unidentifiable : ndarray, shape (p, r)
        Parameter directions the data cannot distinguish (``Phi @ d ≈ 0``), one per column.
    message : str
        Which directions are not identifiable, and why; empty when all are.
    """

    Phi: FloatArray
    y: FloatArray
    h: FloatArray
    parameter_names: tuple[str, ...]
    parameterisation: Literal["full", "lumped"]
    omega: float | None
    singular_values: FloatArray
    unidentifiable: FloatArray
    message: str

    @property
    def identifiable(self) -> bool:
        """Whether every parameter direction is excited by the data."""
        return self.unidentifiable.shape[1] == 0

    def gain_direction(self, theta_trim: float, omega: float | None = None) -> FloatArray:
        """Row ``l`` with ``lᵀθ = a = 2 k3 θ_tr0 + k2 + k4 Ω`` (input gain of eq 6).

        ``omega`` (full form only) defaults to :attr:`omega`.
        """
        if self.parameterisation == "lumped":
            return np.array([0.0, 1.0, 2.0 * theta_trim, 0.0])
        om = self.omega if omega is None else float(omega)
        if om is None:
            raise ParameterError("the full parameterisation needs Omega for the input gain")
        return np.array([0.0, 1.0, 2.0 * theta_trim, om, 0.0])

    def paper_transform(self, theta_trim: float, omega: float | None = None) -> FloatArray:
        """Rows mapping the parameters to the paper's ``(k5, k1, a)``, shape ``(3, p)``."""
        p = len(self.parameter_names)
        L = np.zeros((3, p))
        L[0, p - 1] = 1.0  # k5 is last in both forms
        L[1, 0] = 1.0      # k1 is first
        L[2] = self.gain_direction(theta_trim, omega)
        return L


def _describe(direction: FloatArray, names: tuple[str, ...]) -> str:
    big = np.max(np.abs(direction))
    return " ".join(f"{direction[i]:+.4g}·{names[i]}" for i in np.argsort(-np.abs(direction))
                    if abs(direction[i]) > 1e-6 * big)


def yaw_regression(
    data: YawData,
    *,
    parameterisation: Parameterisation = "auto",
    rank_rtol: float = 1e-9,
) -> YawRegression:
    """Build the discrete-time regression of eq (22) and check what it identifies.

    Parameters
    ----------
    data : YawData
    parameterisation : {"auto", "full", "lumped"}
        ``"full"``: ``k1..k5`` (needs a varying ``Ω``, else ``k2`` and ``k4`` are
        collinear). ``"lumped"``: ``k1, b = k2 + k4 Ω, k3, k5`` (needs a constant ``Ω``
        or none). ``"auto"``: lumped when ``Ω`` is missing or constant, full otherwise.
    rank_rtol : float
        A singular value of the column-normalised regressor matrix below
        ``rank_rtol`` times the largest marks a direction as not identifiable.

    Returns
    -------
    YawRegression
        With ``identifiable`` False and a ``message`` naming the directions when the data
        cannot separate some parameters (for instance ``k2`` and ``k4`` at constant ``Ω``,
        or ``k2`` and ``k3`` when ``θ_tr`` takes a single value).
    """
    if parameterisation not in _PARAMETERISATIONS:
        raise ParameterError(
            f"parameterisation must be one of {_PARAMETERISATIONS}; got {parameterisation!r}")
    rank_rtol = as_positive_scalar(rank_rtol, "rank_rtol")
    om = data.omega
    constant_omega = om is None or float(np.ptp(om)) <= 1e-12 * max(1.0, float(np.max(np.abs(om))))
    if parameterisation == "auto":
        parameterisation = "lumped" if constant_omega else "full"
    if parameterisation == "lumped" and not constant_omega:
        raise ParameterError("the lumped parameterisation k2 + k4*Omega needs a constant Omega;"
                             " the data's Omega varies: use parameterisation='full'")
    if parameterisation == "full" and om is None:
        raise ParameterError("the full parameterisation needs an 'omega' column")
    h = np.diff(data.t)
    th = data.theta_tr[:-1]
    dphi = np.diff(data.phi)
    phibar = 0.5 * (data.phi[:-1] + data.phi[1:])
    y = np.diff(data.r)
    if parameterisation == "full":
        assert om is not None
        Phi = np.column_stack([dphi, h * th, h * th * th, h * om[:-1] * th, h * phibar])
        names = FULL_NAMES
        omega_value: float | None = float(np.mean(om))
    else:
        Phi = np.column_stack([dphi, h * th, h * th * th, h * phibar])
        names = LUMPED_NAMES
        omega_value = None if om is None else float(om[0])
    norms = np.linalg.norm(Phi, axis=0)
    safe = np.where(norms > 0, norms, 1.0)
    _, s, vt = np.linalg.svd(Phi / safe, full_matrices=False)
    top = float(s[0]) if s.size else 0.0
    weak = (s <= rank_rtol * top) if top > 0 else np.ones_like(s, dtype=bool)
    null = vt[weak].T / safe[:, None]
    zero_cols = np.flatnonzero(norms == 0)
    messages = []
    if null.shape[1]:
        null = null / np.linalg.norm(null, axis=0)
        dirs = "; ".join(_describe(null[:, j], names) for j in range(null.shape[1]))
        why = []
        if parameterisation == "full" and constant_omega:
            why.append("at constant Omega the k2 and k4*Omega columns are collinear, so only "
                       "k2 + k4*Omega is identifiable (use parameterisation='lumped', or vary "
                       "Omega)")
        if np.ptp(th) == 0:
            why.append("theta_tr takes a single value, so theta and theta^2 are collinear: "
                       "excite theta_tr")
        if zero_cols.size:
            why.append("column(s) " + ", ".join(names[i] for i in zero_cols) + " are zero")
        messages.append(f"the data cannot identify {null.shape[1]} direction(s) of "
                        f"({', '.join(names)}): {dirs}" + (". " + "; ".join(why) if why
                                                           else ""))
    return YawRegression(Phi=Phi, y=y, h=h, parameter_names=names,
                         parameterisation=parameterisation, omega=omega_value,
                         singular_values=s, unidentifiable=null, message=" ".join(messages))


def yaw_equation_error_bound(
    data: YawData,
    *,
    noise_phi: float,
    noise_r: float,
    k1_max: float,
    k5_max: float,
    rdot_max: float | None = None,
) -> FloatArray:
    r"""Bound ``γ_k`` on the equation error of the regression, per interval.

    With measurements ``φ̃ = φ + n_φ``, ``r̃ = r + n_r``, ``|n_φ| <= ε_φ``, ``|n_r| <= ε_r``
    (errors in the variables), the residual of the regression at the true parameter is
    ``Δn_r − k1 Δn_φ − k5 h n̄_φ + d_k``, hence

    ``γ_k = 2 ε_r + 2 |k1|_max ε_φ + |k5|_max h_k ε_φ + |k5|_max h_k³ max|r'| / 12``.

    Parameters
    ----------
    data : YawData
    noise_phi, noise_r : float
        Bounds ``ε_φ`` and ``ε_r`` of the measurement noise, ``>= 0`` (at least one
        ``> 0`` or a discretisation term to keep ``γ_k > 0``).
    k1_max, k5_max : float
        Prior bounds on ``|k1|`` and ``|k5|`` (from the prior box).
    rdot_max : float, optional
        Bound on ``|r'|`` for the trapezoidal error; by default twice the largest
        ``|Δr̃/h|`` in the data (an estimate, not a guarantee; the term is ``O(h³)``).

    Returns
    -------
    ndarray, shape (n - 1,)
    """
    ep = as_positive_scalar(noise_phi, "noise_phi", allow_zero=True)
    er = as_positive_scalar(noise_r, "noise_r", allow_zero=True)
    k1m = as_positive_scalar(k1_max, "k1_max", allow_zero=True)
    k5m = as_positive_scalar(k5_max, "k5_max", allow_zero=True)
    h = np.diff(data.t)
    if rdot_max is None:
        rd = 2.0 * float(np.max(np.abs(np.diff(data.r)) / h))
    else:
        rd = as_positive_scalar(rdot_max, "rdot_max", allow_zero=True)
    gamma = 2.0 * er + 2.0 * k1m * ep + k5m * h * ep + k5m * h**3 * rd / 12.0
    if np.any(gamma <= 0):
        raise ParameterError("the equation-error bound is zero: give a positive noise bound "
                             "(noise_phi or noise_r)")
    return np.asarray(gamma, dtype=np.float64)
