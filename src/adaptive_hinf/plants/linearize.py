r"""Linearisation of the nonlinear yaw models at a trim point (paper eqs 6-9).

* :func:`finite_difference_jacobians` — central differences of ``f(x, u, w, θ)``, the check
  of the analytic Jacobians the models provide.
* :func:`uncertain_linear_model` — from "k5 ±50 %, k1 ±30 %, input gain ±20 %" to
  ``A0, A_i, B0, B_i, B_ω0, B_ωi`` (eq 7) and ``Σ`` (eqs 8-9).
* :func:`linearization_error` — the nonlinear model against its linearisation for growing
  yaw-angle excursions.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike

from .._exceptions import NumericalError, ParameterError
from .._validation import FloatArray, as_vector
from ..models import Ellipsoid, UncertainAffineSystem
from .trim import TrimPoint

__all__ = [
    "LinearizationErrorStudy",
    "UncertainLinearization",
    "YawPlant",
    "finite_difference_jacobians",
    "linearization_error",
    "uncertain_linear_model",
]

Jacobians = tuple[FloatArray, FloatArray, FloatArray]


class YawPlant(Protocol):
    """What the linearisation needs from a plant: the yaw models of this package."""

    @property
    def n_states(self) -> int: ...

    @property
    def n_inputs(self) -> int: ...

    @property
    def n_disturbances(self) -> int: ...

    @property
    def n_params(self) -> int: ...

    def rhs(self, x: ArrayLike, u: ArrayLike, w: ArrayLike | None = None,
            theta: ArrayLike | None = None) -> FloatArray: ...

    def jacobians(self, x: ArrayLike, u: ArrayLike,
                  theta: ArrayLike | None = None) -> Jacobians: ...


class ScalablePlant(YawPlant, Protocol):
    """A :class:`YawPlant` whose uncertainty structure can be chosen by name."""

    @property
    def FACTORS(self) -> tuple[str, ...]: ...

    @property
    def C1(self) -> FloatArray: ...

    @property
    def state_names(self) -> tuple[str, ...]: ...

    @property
    def input_names(self) -> tuple[str, ...]: ...

    @property
    def parameter_names(self) -> tuple[str, ...]: ...

    def with_uncertain(self, names: tuple[str, ...]) -> ScalablePlant: ...


# ---------------------------------------------------------------------- Jacobians
def finite_difference_jacobians(model: YawPlant, x: ArrayLike, u: ArrayLike,
                                w: ArrayLike | None = None, theta: ArrayLike | None = None,
                                *, relative_step: float = 6e-6) -> Jacobians:
    r"""Central-difference ``(∂f/∂x, ∂f/∂u, ∂f/∂w)`` at ``(x, u, w, θ)``.

    Parameters
    ----------
    model : YawPlant
    x, u, w, theta : array_like
        The point (``w`` and ``θ`` zero if omitted).
    relative_step : float, optional
        ``h_j = relative_step · max(1, |z_j|)``. The default ``≈ ε^{1/3}`` balances the
        truncation error ``h² |f'''|/6`` against the round-off ``ε |f|/h``.

    Returns
    -------
    tuple of ndarray
        Shapes ``(n, n)``, ``(n, m)``, ``(n, l)``.
    """
    if not (0 < relative_step < 1):
        raise ParameterError(f"relative_step must be in (0, 1); got {relative_step}")
    xv = as_vector(x, "x", model.n_states)
    uv = as_vector(u, "u", model.n_inputs)
    wv = np.zeros(model.n_disturbances) if w is None else as_vector(w, "w", model.n_disturbances)
    z = np.concatenate([xv, uv, wv])
    n, m = xv.size, uv.size

    def f(zz: FloatArray) -> FloatArray:
        return np.asarray(model.rhs(zz[:n], zz[n:n + m], zz[n + m:], theta), dtype=np.float64)

    jac = np.empty((n, z.size))
    for j in range(z.size):
        h = relative_step * max(1.0, abs(float(z[j])))
        zp, zm = z.copy(), z.copy()
        zp[j] += h
        zm[j] -= h
        jac[:, j] = (f(zp) - f(zm)) / (zp[j] - zm[j])
    return jac[:, :n], jac[:, n:n + m], jac[:, n + m:]


# ---------------------------------------------------------------------- eq (7)
@dataclass(frozen=True, eq=False)
class UncertainLinearization:
    """The uncertain linear model (eq 7) and its parameter set (eqs 8-9) at a trim point.

    Attributes
    ----------
    system : UncertainAffineSystem
        ``A0 + Σ θ_i A_i`` etc., deviations from ``trim``.
    ellipsoid : Ellipsoid
        ``θᵀ Σ⁻² θ <= 1`` with ``Σ = diag(relative bounds)``.
    trim : TrimPoint
    relative_bounds : tuple of (str, float)
        The names and fractions the user gave, in ``θ`` order.
    """

    system: UncertainAffineSystem
    ellipsoid: Ellipsoid
    trim: TrimPoint
    relative_bounds: tuple[tuple[str, float], ...]

    @property
    def sigma(self) -> FloatArray:
        """``Σ`` as a matrix."""
        return self.ellipsoid.sigma


def _bounds(relative_bounds: Mapping[str, float] | Sequence[tuple[str, float]]
            ) -> tuple[tuple[str, float], ...]:
    items = list(relative_bounds.items() if isinstance(relative_bounds, Mapping)
                 else relative_bounds)
    if not items:
        raise ParameterError("relative_bounds must name at least one uncertain coefficient")
    out = []
    for name, frac in items:
        f = float(frac)
        if not (math.isfinite(f) and 0 < f < 1):
            raise ParameterError(
                f"relative bound of {name!r} must be in (0, 1) (a fraction: 0.5 for ±50 %); "
                f"got {frac!r}. At 100 % or more the coefficient may vanish or change sign."
            )
        out.append((str(name), f))
    return tuple(out)


def uncertain_linear_model(model: ScalablePlant, trim: TrimPoint,
                           relative_bounds: Mapping[str, float] | Sequence[tuple[str, float]],
                           *, trim_tolerance: float = 1e-9) -> UncertainLinearization:
    r"""Map relative coefficient uncertainties to the affine model of eq (7) and ``Σ``.

    Each named coefficient ``c`` becomes ``c (1 + θ_i)`` with ``|θ_i| <= σ_i``;
    ``A_i = ∂A/∂θ_i``, ``B_i = ∂B/∂θ_i``, ``B_ωi = ∂B_ω/∂θ_i``, all at ``θ = 0`` and the
    trim point, from the model's analytic Jacobians.

    Parameters
    ----------
    model : IdentifiedYawModel or FullYawModel
    trim : TrimPoint
        Must be an equilibrium of ``model`` at ``θ = 0``.
    relative_bounds : mapping or sequence of (name, fraction)
        In ``θ`` order, e.g. ``{'k5': 0.5, 'k1': 0.3, 'gain': 0.2}`` for the paper.
    trim_tolerance : float, optional
        Admissible ``max|f(x0, u0, w0, 0)|`` relative to the size of the terms.

    Returns
    -------
    UncertainLinearization

    Raises
    ------
    ParameterError
        An unknown name, a fraction outside (0, 1), a point that is not a trim, or a
        structure for which ``A(θ), B(θ)`` are not affine in ``θ`` (two scalings of the
        same term, such as ``'k2'`` with ``'gain'``).

    Notes
    -----
    The eq (7) model has no constant term: at ``θ != 0`` the nominal trim is not an
    equilibrium, and the offset ``f(x0, u0, w0, θ)`` (for eq 22:
    ``θ1 k5 φ0 + θ3 g(θ_tr0)`` in the ``ṙ`` row) is left out. It acts like a constant
    disturbance along ``[0; 1]``, which the integral action of the controller removes.

    Examples
    --------
    >>> from adaptive_hinf.plants import paper_identified_yaw_model, paper_trim
    >>> model = paper_identified_yaw_model()
    >>> lin = uncertain_linear_model(model, paper_trim(model),
    ...                              {"k5": 0.5, "k1": 0.3, "gain": 0.2})
    >>> lin.system.A[0].tolist(), lin.system.B[2].tolist()
    ([[0.0, 0.0], [-3.33, 0.0]], [[0.0], [72.32]])
    >>> np.diag(lin.sigma).tolist()
    [0.5, 0.3, 0.2]
    """
    bounds = _bounds(relative_bounds)
    names = tuple(n for n, _ in bounds)
    unknown = [n for n in names if n not in model.FACTORS]
    if unknown:
        raise ParameterError(f"unknown coefficient(s) {unknown}; this model can scale "
                             f"{model.FACTORS}")
    if len(set(names)) != len(names):
        raise ParameterError(f"relative_bounds names must be distinct; got {names}")
    m = model.with_uncertain(names)
    x0, u0, w0 = trim.x, trim.u, trim.w
    f0 = m.rhs(x0, u0, w0, None)
    a0, b0, bw0 = m.jacobians(x0, u0, None)
    scale = max(1.0, float(np.max(np.abs(a0))) * max(1.0, float(np.max(np.abs(x0))))
                + float(np.max(np.abs(b0))) * max(1.0, float(np.max(np.abs(u0)))))
    if float(np.max(np.abs(f0))) > trim_tolerance * scale:
        raise ParameterError(f"the point is not a trim of this model: f(x0, u0, w0, 0) = {f0}; "
                             "compute it with model.trim(...)")
    big_n = len(names)
    eye = np.eye(big_n)
    base = (a0, b0, bw0)
    dirs = [tuple(j - j0 for j, j0 in zip(m.jacobians(x0, u0, eye[i]), base, strict=True))
            for i in range(big_n)]
    # Affinity: J(e_i + e_j) must equal J0 + J_i + J_j (exact for the scalings here).
    for i in range(big_n):
        for k in range(i + 1, big_n):
            both = m.jacobians(x0, u0, eye[i] + eye[k])
            for j_both, j0, di, dk in zip(both, base, dirs[i], dirs[k], strict=True):
                tol = 1e-12 * max(1.0, float(np.max(np.abs(j_both))))
                if float(np.max(np.abs(j_both - j0 - di - dk))) > tol:
                    raise ParameterError(
                        f"{names[i]!r} and {names[k]!r} scale the same term, so the model is "
                        "not affine in θ (eq 7 needs affine); drop one of them")
    system = UncertainAffineSystem(
        A0=a0, A=[d[0] for d in dirs], B0=b0, B=[d[1] for d in dirs], Bw0=bw0,
        Bw=[d[2] for d in dirs], C1=m.C1, state_names=m.state_names,
        input_names=m.input_names, output_names=("phi",), parameter_names=m.parameter_names)
    return UncertainLinearization(system=system, ellipsoid=Ellipsoid([s for _, s in bounds]),
                                  trim=trim, relative_bounds=bounds)


# ---------------------------------------------------------------------- error study
@dataclass(frozen=True, eq=False)
class LinearizationErrorStudy:
    """Open-loop responses of a nonlinear model and its linearisation to input steps.

    For each yaw-angle excursion ``Δφ`` the input step ``Δu`` is the one that moves the
    *linear* model's equilibrium by ``Δφ``; both models start at the trim and get
    ``u0 + Δu``.

    Attributes
    ----------
    excursions : ndarray, shape (k,)
        ``Δφ`` (unit of the models' angle).
    input_steps : ndarray, shape (k,)
        ``Δu``.
    times : ndarray, shape (T,)
    phi_nonlinear, phi_linear : ndarray, shape (k, T)
        ``φ(t) - φ0`` of either model.
    peak_abs_error : ndarray, shape (k,)
        ``max_t |φ_nl - φ_lin|``.
    final_abs_error : ndarray, shape (k,)
        ``|φ_nl - φ_lin|`` at the end of the horizon (close to steady state).
    """

    excursions: FloatArray
    input_steps: FloatArray
    times: FloatArray
    phi_nonlinear: FloatArray
    phi_linear: FloatArray
    peak_abs_error: FloatArray
    final_abs_error: FloatArray

    @property
    def peak_relative_error(self) -> FloatArray:
        """``peak_abs_error / |Δφ|``."""
        return np.asarray(self.peak_abs_error / np.abs(self.excursions))


def linearization_error(nonlinear: YawPlant, linear: YawPlant, trim: TrimPoint,
                        excursions: ArrayLike, *, horizon: float = 20.0, n_times: int = 401,
                        theta: ArrayLike | None = None) -> LinearizationErrorStudy:
    r"""Compare ``nonlinear`` with ``linear`` for growing yaw-angle excursions.

    Parameters
    ----------
    nonlinear, linear : YawPlant
        Both in absolute coordinates about the same ``trim``.
    trim : TrimPoint
    excursions : array_like, shape (k,)
        Nonzero ``Δφ`` values.
    horizon : float, optional
        Simulated time; long enough for the transient to decay.
    n_times : int, optional
        Number of output samples.
    theta : array_like, optional
        Parameter value for both models (nominal if omitted).

    Returns
    -------
    LinearizationErrorStudy

    Raises
    ------
    NumericalError
        An integration failed.
    """
    exc = as_vector(excursions, "excursions")
    if np.any(exc == 0):
        raise ParameterError("excursions must be nonzero")
    horizon = float(horizon)
    if not (math.isfinite(horizon) and horizon > 0):
        raise ParameterError(f"horizon must be > 0; got {horizon}")
    a, b, _ = linear.jacobians(trim.x, trim.u, theta)
    e_phi = np.zeros(trim.x.size)
    e_phi[0] = 1.0
    b_pinv = np.linalg.pinv(b)
    times = np.linspace(0.0, horizon, n_times)
    steps = np.empty(exc.size)
    phis = {"nl": np.empty((exc.size, n_times)), "lin": np.empty((exc.size, n_times))}
    from scipy.integrate import solve_ivp  # imported here: 0.3-0.7 s, this function only

    for k, dphi in enumerate(exc):
        du = -(b_pinv @ (a @ e_phi)) * dphi
        steps[k] = float(du[0])
        u = trim.u + du
        for key, plant in (("nl", nonlinear), ("lin", linear)):
            sol = solve_ivp(lambda _t, x, p=plant, uu=u: p.rhs(x, uu, trim.w, theta),
                            (0.0, horizon), trim.x, t_eval=times, method="DOP853",
                            rtol=1e-10, atol=1e-12)
            if not sol.success:
                raise NumericalError(f"integration of the {key} model failed: {sol.message}")
            phis[key][k] = sol.y[0] - trim.x[0]
    err = np.abs(phis["nl"] - phis["lin"])
    return LinearizationErrorStudy(excursions=exc, input_steps=steps, times=times,
                                   phi_nonlinear=phis["nl"], phi_linear=phis["lin"],
                                   peak_abs_error=err.max(axis=1), final_abs_error=err[:, -1])
