r"""What a :class:`~adaptive_hinf.control.SampledController` computes, as plain numbers.

The C generator never touches the controller: :func:`controller_spec` reads it once,
through public properties only, into a frozen :class:`ControllerSpec` of arrays and flags,
and the renderer turns that into text. Every derived constant is computed here with the
*same NumPy expression* as in the controller (so the bits agree): the rows ``H_iᵀ`` of the
regressor of law (17), the hold threshold factor ``hold_tol·s`` and the boundary-layer
factor ``β·s``, the back-calculation matrix ``k_aw K_I⁺``, the deviation limits
``lower - u_trim``, ``upper - u_trim`` and the largest move per sample ``rate·T_s``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from .._exceptions import ParameterError
from .._validation import FloatArray, as_positive_scalar
from ..control import AdaptiveLaw, FixedGainLaw, SampledController
from ..control.anti_windup import IntegratorProtection, integral_gain_of

__all__ = ["SUPPORTED_LAWS", "ControllerSpec", "controller_spec"]

#: The law classes the generator can translate (exact types: a subclass may change the
#: maths, so it is refused).
SUPPORTED_LAWS: tuple[type, ...] = (AdaptiveLaw, FixedGainLaw)

# The rescaling range of AdaptiveLaw (‖x̄‖² outside it is rescaled to unit max-norm
# before ‖Σg‖² is formed). The value only moves where the rescaled branch is taken, and
# both branches give the same θ̂ up to rounding; in ``float`` a narrower range is used
# because 1e±100 are not representable.
SAFE_RANGE_DOUBLE = (1e-100, 1e100)
SAFE_RANGE_FLOAT = (1e-10, 1e10)


@dataclass(frozen=True, eq=False)
class ControllerSpec:
    """The numbers and options of one sampled controller (see :func:`controller_spec`).

    Attributes
    ----------
    n, p, m : int
        Plant states, tracked outputs (integrators) and inputs; ``n̄ = p + n``.
    n_params : int
        ``N``, the size of ``θ̂`` (0 for a fixed gain: nothing is generated for it).
    law : {"adaptive", "fixed"}
    sample_time, half_sample_time : float
        ``T_s`` and ``0.5·T_s`` (the trapezoid factor, computed as the controller does).
    integral_rule : {"forward_euler", "trapezoid"}
    C1 : ndarray, shape (p, n)
    x_trim : ndarray, shape (n,)
    u_trim : ndarray, shape (m,)
    K0 : ndarray, shape (m, n̄)
    K : ndarray, shape (N, m, n̄)
        Empty for a fixed gain.
    G : ndarray, shape (N·n̄, n̄)
        Row block ``i`` is ``H_iᵀ = (P M_i)ᵀ`` with ``M_i = Ā_i + B̄_i K0``, so that
        ``g_i = (H_iᵀ x̄)·x̄`` (eq 17 with eq 14). Empty for a fixed gain.
    sigma : ndarray, shape (N, N)
    sigma_diagonal : bool
        Whether ``Σ`` is diagonal (then only its diagonal is used, as the law does).
    theta_hat0 : ndarray, shape (N,)
    hold_factor, layer_factor : float
        ``hold_tol·s`` and ``β·s`` of :class:`~adaptive_hinf.control.AdaptiveLaw`.
    hold_tol, boundary_layer : float
    lower, upper : ndarray, shape (m,) or None
        Position limits in deviation coordinates; ``None`` where the side is unlimited.
    max_move : float or None
        ``rate·T_s``, the largest change of the applied input per sample; ``None``
        without a rate limit.
    has_actuator : bool
    anti_windup : {"back_calculation", "conditional"} or None
    anti_windup_gain : float
    integral_gain : ndarray, shape (m, p)
        ``K_I = K0[:, :p]`` (conditional integration).
    back_calculation : ndarray, shape (p, m)
        ``k_aw K_I⁺``.
    envelope : ndarray, shape (n,) or None
        The bound on ``|x - x_trim|`` of :attr:`SampledController.measurement_envelope`
        (``inf`` entries unbounded); ``None`` without one.
    """

    n: int
    p: int
    m: int
    n_params: int
    law: Literal["adaptive", "fixed"]
    sample_time: float
    half_sample_time: float
    integral_rule: str
    C1: FloatArray
    x_trim: FloatArray
    u_trim: FloatArray
    K0: FloatArray
    K: FloatArray
    G: FloatArray
    sigma: FloatArray
    sigma_diagonal: bool
    theta_hat0: FloatArray
    hold_factor: float
    layer_factor: float
    hold_tol: float
    boundary_layer: float
    lower: FloatArray | None
    upper: FloatArray | None
    max_move: float | None
    has_actuator: bool
    anti_windup: str | None
    anti_windup_gain: float
    integral_gain: FloatArray
    back_calculation: FloatArray
    envelope: FloatArray | None = None

    @property
    def nbar(self) -> int:
        """``n̄ = p + n``."""
        return self.p + self.n


def _supported_names() -> str:
    return ", ".join(cls.__name__ for cls in SUPPORTED_LAWS)


def controller_spec(controller: SampledController) -> ControllerSpec:
    """Read a sampled controller into a :class:`ControllerSpec`.

    Parameters
    ----------
    controller : SampledController
        With an :class:`~adaptive_hinf.control.AdaptiveLaw` or a
        :class:`~adaptive_hinf.control.FixedGainLaw` (exactly these classes).

    Raises
    ------
    ParameterError
        If ``controller`` is not a :class:`SampledController` or its law is of another
        class (the message lists the supported ones).
    """
    if not isinstance(controller, SampledController):
        hint = (" (a bare law has no sample time, C1 or trims: wrap it in "
                "SampledController(law, sample_time, C1=...))"
                if isinstance(controller, SUPPORTED_LAWS) else "")
        raise ParameterError(
            f"export_c needs a SampledController; got {type(controller).__name__}{hint}")
    law = controller.law
    if type(law) not in SUPPORTED_LAWS:
        raise ParameterError(
            f"cannot export a SampledController whose law is {type(law).__name__}: the C "
            f"generator translates these law classes only: {_supported_names()}")
    if not isinstance(law, AdaptiveLaw | FixedGainLaw):  # narrowing only: checked above
        raise ParameterError(f"unsupported law {type(law).__name__}")
    ts = as_positive_scalar(controller.sample_time, "sample_time")
    c1, x_trim, u_trim = controller.C1, controller.x_trim, controller.u_trim
    p, n = c1.shape
    m = law.n_inputs
    k0 = np.array(law.K0, dtype=np.float64)
    empty = np.zeros((0, 0))
    if isinstance(law, AdaptiveLaw):
        arrays = law.law_arrays()  # G, Σ and the factors of the law itself (eq 17)
        g_rows, sigma = np.array(arrays.G), np.array(arrays.sigma)
        kind: Literal["adaptive", "fixed"] = "adaptive"
        big_n = law.n_params
        k = np.array(law.K, dtype=np.float64)
        theta0 = np.array(law.theta_hat0, dtype=np.float64)
        hold_factor, layer_factor = arrays.hold_factor, arrays.layer_factor
        hold_tol, beta = law.hold_tol, law.boundary_layer
        diagonal = bool(law.ellipsoid.is_diagonal)
    else:
        kind, big_n = "fixed", 0
        g_rows, sigma, k, theta0 = empty, empty, np.zeros((0, m, p + n)), np.zeros(0)
        hold_factor = layer_factor = hold_tol = beta = 0.0
        diagonal = True

    limits = controller.actuator
    lower = upper = None
    max_move = None
    if limits is not None:
        if math.isfinite(limits.lower):
            lower = np.asarray(limits.lower - u_trim)
        if math.isfinite(limits.upper):
            upper = np.asarray(limits.upper - u_trim)
        if math.isfinite(limits.rate):
            max_move = float(limits.rate) * ts
    options = controller.anti_windup
    k_i = np.zeros((m, p))
    kaw_m = np.zeros((p, m))
    mode, aw_gain = None, 0.0
    if options is not None:
        k_i = integral_gain_of(law, p)
        protection = IntegratorProtection(options, k_i)
        k_i = protection.integral_gain
        kaw_m = np.asarray(options.gain * protection.M, dtype=np.float64)
        mode, aw_gain = options.mode, float(options.gain)
    return ControllerSpec(
        n=n, p=p, m=m, n_params=big_n, law=kind, sample_time=ts,
        half_sample_time=0.5 * ts, integral_rule=controller.integral_rule, C1=c1,
        x_trim=x_trim, u_trim=u_trim, K0=k0, K=k, G=g_rows, sigma=sigma,
        sigma_diagonal=diagonal, theta_hat0=theta0, hold_factor=float(hold_factor),
        layer_factor=float(layer_factor), hold_tol=float(hold_tol),
        boundary_layer=float(beta), lower=lower, upper=upper, max_move=max_move,
        has_actuator=limits is not None, anti_windup=mode, anti_windup_gain=aw_gain,
        integral_gain=k_i, back_calculation=kaw_m,
        envelope=controller.measurement_envelope)
