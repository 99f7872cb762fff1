r"""Rotor thrust and torque from blade-element and momentum theory (paper eqs 2-3).

One model serves both rotors of the helicopter: the tail-rotor thrust ``T_tr(θ_tr)`` of
eq (2) (constants ``C1``, ``C2``) and the main-rotor torque ``Q_mr(θ_mr)`` of eq (3)
(constants ``C3``, ``C4``, which are ``C1``, ``C2`` of the main rotor).

Model (hover, no climb, small angles, uniform induced velocity ``v``, untwisted
rectangular blades from the root cut-out ``R0`` to the tip ``R``):

* blade element: the section at radius ``r`` sees the velocity ``Ωr``, the inflow angle
  ``φ = v/(Ωr)`` and the angle of attack ``α = θ - φ``; its lift per span is
  ``½ρ(Ωr)² c a α`` and its profile drag per span ``½ρ(Ωr)² c C_d(α)`` with
  ``C_d = C_d0 + C_d1 α + C_d2 α²``;
* momentum: ``T = 2ρπR² v|v|`` (the disc area is ``πR²``, as in eq 2).

Integrating the lift over ``b`` blades gives ``T = C1 θ - C2 √(2ρπR²) v`` and, with the
momentum balance, the closed form (see docs/plants.md for the derivation)

.. math:: T = C_1 θ + \tfrac12 C_2 \bigl(C_2 - \sqrt{C_2^2 + 4 C_1 θ}\bigr)
          = \Bigl(\frac{2 C_1 θ}{C_2 + \sqrt{C_2^2 + 4 C_1 θ}}\Bigr)^2 ,

which is eq (2) with the sign in front of the square root corrected. The torque is the
integral of ``r (dD + φ dL)`` over the blades (profile plus induced torque).

All quantities are SI: angles in rad, lengths in m, speeds in rad/s, thrust in N, torque
in N m.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass, fields
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from .._exceptions import NumericalError, ParameterError
from .._validation import FloatArray, as_finite_array, as_positive_scalar

__all__ = [
    "BladeElementSolution",
    "RotorParameters",
    "blade_element_quadrature",
    "check_pitch_range",
    "eq3_main_rotor_torque",
    "induced_velocity",
    "rotor_thrust",
    "rotor_thrust_slope",
    "rotor_torque",
    "small_electric_main_rotor",
    "small_electric_tail_rotor",
]

Branch = Literal["eq2", "signed"]


@dataclass(frozen=True)
class RotorParameters:
    r"""Geometry, speed and aerofoil data of one rotor.

    Parameters
    ----------
    air_density : float
        ``ρ`` in kg/m³, > 0.
    lift_slope : float
        Lift-curve slope ``a`` of the blade section in 1/rad, > 0.
    n_blades : int
        Number of blades ``b``, >= 1.
    chord : float
        Blade chord ``c`` in m, > 0.
    radius : float
        Tip radius ``R`` in m, > 0.
    root_cutout : float
        Radius ``R0`` in m where the aerofoil starts, ``0 <= R0 < R``.
    speed : float
        Rotor speed ``Ω`` in rad/s, > 0.
    cd0, cd1, cd2 : float
        Profile-drag polynomial ``C_d(α) = C_d0 + C_d1 α + C_d2 α²`` (α in rad);
        ``C_d0 >= 0`` and ``C_d2 >= 0`` (a drag that falls without bound is not physical).

    Raises
    ------
    ParameterError
        A non-physical value; the message names the parameter.

    Examples
    --------
    >>> tail = small_electric_tail_rotor()
    >>> round(tail.c1, 3), round(tail.c2, 4)
    (36.241, 2.1461)
    """

    air_density: float
    lift_slope: float
    n_blades: int
    chord: float
    radius: float
    root_cutout: float
    speed: float
    cd0: float = 0.0
    cd1: float = 0.0
    cd2: float = 0.0

    def __post_init__(self) -> None:
        for name in ("air_density", "lift_slope", "chord", "radius", "speed"):
            object.__setattr__(self, name, as_positive_scalar(getattr(self, name), name))
        r0 = as_positive_scalar(self.root_cutout, "root_cutout", allow_zero=True)
        if r0 >= self.radius:
            raise ParameterError(
                f"root_cutout must be smaller than radius (R0 < R); got R0 = {r0} m, "
                f"R = {self.radius} m"
            )
        object.__setattr__(self, "root_cutout", r0)
        nb = self.n_blades
        if isinstance(nb, bool) or not isinstance(nb, int | np.integer) or nb < 1:
            raise ParameterError(f"n_blades must be an integer >= 1; got {nb!r}")
        object.__setattr__(self, "n_blades", int(nb))
        for name in ("cd0", "cd2"):
            object.__setattr__(self, name, as_positive_scalar(getattr(self, name), name,
                                                              allow_zero=True))
        cd1 = float(self.cd1)
        if not math.isfinite(cd1):
            raise ParameterError(f"cd1 must be finite; got {cd1}")
        object.__setattr__(self, "cd1", cd1)

    # ------------------------------------------------------------------ constants
    @property
    def disc_area(self) -> float:
        """``A = πR²`` in m² (the momentum-theory disc of eq 2)."""
        return math.pi * self.radius**2

    @property
    def solidity_factor(self) -> float:
        """``ρ a b c``, the factor common to ``C1`` and ``C2``."""
        return self.air_density * self.lift_slope * self.n_blades * self.chord

    @property
    def c1(self) -> float:
        r"""``C1 = ρ a b c Ω² (R³ - R0³) / 6`` in N/rad (eq 2; ``C3`` of eq 3)."""
        return self.solidity_factor * self.speed**2 * (self.radius**3 - self.root_cutout**3) / 6

    @property
    def c2(self) -> float:
        r"""``C2 = ρ a b c Ω √(2/(ρπR²)) (R² - R0²) / 8`` in √N (eq 2; ``C4`` of eq 3).

        ``(R² - R0²)`` stands outside the root: only then does ``C2`` carry the unit √N
        that ``C2² + 4 C1 θ`` in eq (2) requires.
        """
        return (self.solidity_factor * self.speed
                * math.sqrt(2.0 / (self.air_density * self.disc_area))
                * (self.radius**2 - self.root_cutout**2) / 8)

    @property
    def min_pitch_eq2(self) -> float:
        """Smallest pitch at which the root of eq (2) is real: ``-C2² / (4 C1)``."""
        return -self.c2**2 / (4 * self.c1)

    def replace(self, **changes: float | int) -> RotorParameters:
        """A copy with some parameters changed (validated again)."""
        values = {f.name: getattr(self, f.name) for f in fields(self)}
        unknown = set(changes) - set(values)
        if unknown:
            raise ParameterError(f"unknown rotor parameter(s) {sorted(unknown)}; "
                                 f"expected some of {sorted(values)}")
        values.update(changes)
        return RotorParameters(**values)


def small_electric_tail_rotor() -> RotorParameters:
    """Tail rotor of a 600-size electric helicopter on the arm platform (assumed values).

    ``ρ = 1.225`` kg/m³ (ISA sea level), ``a = 5.73``/rad, ``b = 2``, ``c = 0.025`` m,
    ``R = 0.125`` m, ``R0 = 0.025`` m, ``Ω = 4.5 × 125.66`` rad/s (tail gear ratio 4.5 on a
    main rotor at 1200 rpm), ``C_d = 0.0087 - 0.0216 α + 0.400 α²``.

    Notes
    -----
    Only ``ρ`` is a standard value; every other number is an assumption of the order of
    magnitude of a 600-size electric helicopter, not a measurement of the paper's machine,
    which the paper does not describe. See the parameter table in docs/plants.md.
    """
    return RotorParameters(air_density=1.225, lift_slope=5.73, n_blades=2, chord=0.025,
                           radius=0.125, root_cutout=0.025, speed=4.5 * 1200 * math.pi / 30,
                           cd0=0.0087, cd1=-0.0216, cd2=0.400)


def small_electric_main_rotor() -> RotorParameters:
    """Main rotor of a 600-size electric helicopter on the arm platform (assumed values).

    ``ρ = 1.225`` kg/m³, ``a = 5.73``/rad, ``b = 2``, ``c = 0.055`` m, ``R = 0.675`` m,
    ``R0 = 0.1`` m, ``Ω = 1200`` rpm ``= 125.66`` rad/s (reading the paper's
    ``Ω = 1200`` as rpm), ``C_d = 0.0087 - 0.0216 α + 0.400 α²``.

    Notes
    -----
    As for :func:`small_electric_tail_rotor`: assumptions, see docs/plants.md.
    """
    return RotorParameters(air_density=1.225, lift_slope=5.73, n_blades=2, chord=0.055,
                           radius=0.675, root_cutout=0.1, speed=1200 * math.pi / 30,
                           cd0=0.0087, cd1=-0.0216, cd2=0.400)


# ---------------------------------------------------------------------- closed forms
def check_pitch_range(rotor: RotorParameters, pitch: ArrayLike, *,
                      name: str = "theta") -> FloatArray:
    """Return ``pitch`` as a finite array, rejecting values where eq (2) has no real root.

    Raises
    ------
    ParameterError
        Some pitch is below ``-C2²/(4 C1)``, where ``C2² + 4 C1 θ < 0``; the message names
        ``name`` and gives the bound.
    """
    th = as_finite_array(pitch, name)
    radicand = rotor.c2**2 + 4 * rotor.c1 * th
    if np.any(radicand < 0):
        worst = float(np.min(th))
        raise ParameterError(
            f"{name} = {worst:.6g} rad makes the square root of eq (2) imaginary "
            f"(C2² + 4 C1 θ < 0); the pitch must be >= {rotor.min_pitch_eq2:.6g} rad. "
            "For reversed thrust use branch='signed'."
        )
    return th


def _sqrt_t(c1: float, c2: float, theta: FloatArray) -> FloatArray:
    """``√T = 2 C1 θ / (C2 + √(C2² + 4 C1 θ))`` (cancellation-free root of eq 2)."""
    return np.asarray(2 * c1 * theta / (c2 + np.sqrt(c2**2 + 4 * c1 * theta)))


def _signed_sqrt_t(rotor: RotorParameters, pitch: ArrayLike, branch: Branch,
                   name: str) -> tuple[FloatArray, FloatArray]:
    if branch == "eq2":
        th = check_pitch_range(rotor, pitch, name=name)
        return th, _sqrt_t(rotor.c1, rotor.c2, th)
    if branch == "signed":
        th = as_finite_array(pitch, name)
        return th, np.sign(th) * _sqrt_t(rotor.c1, rotor.c2, np.abs(th))
    raise ParameterError(f"branch must be 'eq2' or 'signed'; got {branch!r}")


def rotor_thrust(pitch: ArrayLike, rotor: RotorParameters, *,
                 branch: Branch = "eq2") -> FloatArray:
    r"""Rotor thrust ``T(θ)`` in N, closed form of blade-element momentum theory (eq 2).

    Parameters
    ----------
    pitch : array_like
        Blade pitch ``θ`` in rad.
    rotor : RotorParameters
    branch : {'eq2', 'signed'}, optional
        ``'eq2'`` (default) evaluates eq (2) where its root is real,
        ``θ >= -C2²/(4 C1)``. For ``θ < 0`` this is the momentum branch with an upward
        inflow and a positive thrust, which is not consistent; the physical working range
        is ``θ >= 0``. ``'signed'`` uses ``T = 2ρA v|v|`` and returns the odd extension
        ``T(-θ) = -T(θ)`` (a symmetric aerofoil in hover blowing the other way).

    Returns
    -------
    ndarray
        Thrust, same shape as ``pitch``.

    Raises
    ------
    ParameterError
        With ``branch='eq2'``, a pitch where ``C2² + 4 C1 θ < 0``.

    Notes
    -----
    Eq (2) as printed reads ``C1 θ + ½ C2 (C2 + √(C2² + 4 C1 θ))``. With ``+`` the thrust
    at ``θ = 0`` would be ``C2² > 0`` and the inflow would *raise* the thrust above the
    blade-element value ``C1 θ``. The derivation (docs/plants.md) gives ``-``, and eq (3)
    of the paper uses ``-`` in the same expression; this function implements ``-``,
    evaluated as ``T = (2 C1 θ / (C2 + √(C2² + 4 C1 θ)))²`` to avoid cancellation.

    Examples
    --------
    >>> tail = small_electric_tail_rotor()
    >>> float(rotor_thrust(0.0, tail))
    0.0
    >>> round(float(rotor_thrust(0.2, tail)), 4)
    3.3312
    """
    th, s = _signed_sqrt_t(rotor, pitch, branch, "theta")
    del th
    return np.asarray(np.sign(s) * s**2)


def rotor_thrust_slope(pitch: ArrayLike, rotor: RotorParameters, *,
                       branch: Branch = "eq2") -> FloatArray:
    r"""``dT/dθ = C1 (1 - C2/√(C2² + 4 C1 |θ|))`` in N/rad, the derivative of eq (2)."""
    th, _ = _signed_sqrt_t(rotor, pitch, branch, "theta")
    arg = th if branch == "eq2" else np.abs(th)
    return np.asarray(rotor.c1 * (1 - rotor.c2 / np.sqrt(rotor.c2**2 + 4 * rotor.c1 * arg)))


def induced_velocity(pitch: ArrayLike, rotor: RotorParameters, *,
                     branch: Branch = "eq2") -> FloatArray:
    """Uniform induced velocity ``v = √T / √(2ρπR²)`` in m/s (signed with the thrust)."""
    _, s = _signed_sqrt_t(rotor, pitch, branch, "theta")
    return np.asarray(s / math.sqrt(2 * rotor.air_density * rotor.disc_area))


def rotor_torque(pitch: ArrayLike, rotor: RotorParameters, *,
                 branch: Branch = "eq2") -> FloatArray:
    r"""Rotor torque ``Q(θ)`` in N m, closed form of blade-element momentum theory (eq 3).

    .. math::
        Q = \tfrac12 ρ b c \bigl[C_{d0} Ω^2 I_3 + C_{d1}(Ω^2 θ I_3 - Ω v I_2)
            + C_{d2}(Ω^2 θ^2 I_3 - 2 Ω θ v I_2 + v^2 I_1) + a(Ω θ v I_2 - v^2 I_1)\bigr]

    with ``I_k = (R^{k+1} - R0^{k+1})/(k+1)`` and ``v`` from :func:`induced_velocity`.

    Parameters
    ----------
    pitch : array_like
        Collective pitch ``θ`` in rad.
    rotor : RotorParameters
    branch : {'eq2', 'signed'}, optional
        As for :func:`rotor_thrust`.

    Returns
    -------
    ndarray
        Torque of all ``b`` blades, same shape as ``pitch``.

    Notes
    -----
    Eq (3) of the paper is this expression divided by ``b`` (the torque of one blade),
    with ``C4`` printed where ``C4²`` belongs in five places; see
    :func:`eq3_main_rotor_torque` and docs/plants.md, "Errata and readings".
    """
    th, s = _signed_sqrt_t(rotor, pitch, branch, "theta")
    v = s / math.sqrt(2 * rotor.air_density * rotor.disc_area)
    big_r, r0, om, a = rotor.radius, rotor.root_cutout, rotor.speed, rotor.lift_slope
    i1 = (big_r**2 - r0**2) / 2
    i2 = (big_r**3 - r0**3) / 3
    i3 = (big_r**4 - r0**4) / 4
    bracket = (rotor.cd0 * om**2 * i3
               + rotor.cd1 * (om**2 * th * i3 - om * v * i2)
               + rotor.cd2 * (om**2 * th**2 * i3 - 2 * om * th * v * i2 + v**2 * i1)
               + a * (om * th * v * i2 - v**2 * i1))
    return np.asarray(0.5 * rotor.air_density * rotor.n_blades * rotor.chord * bracket)


def eq3_main_rotor_torque(pitch: ArrayLike, rotor: RotorParameters, *,
                          as_printed: bool = False) -> FloatArray:
    r"""Eq (3) of the paper transcribed term by term (torque of **one** blade).

    Parameters
    ----------
    pitch : array_like
        ``θ_mr`` in rad, ``>= -C4²/(4 C3)``.
    rotor : RotorParameters
        The main rotor (``C3 = rotor.c1``, ``C4 = rotor.c2``).
    as_printed : bool, optional
        ``False`` (default): with the reading that ``C4`` stands for ``C4²`` in
        ``2 C3 θ + C4 - C4 √(C4² + 4 C3 θ)`` (three times), in ``3 a C4 (R0² - R²)`` and in
        ``3 C_d2 C4 (R² - R0²)``; then ``b × eq3 == rotor_torque`` to round-off.
        ``True``: exactly as printed (dimensionally inconsistent, kept to measure the
        difference).

    Returns
    -------
    ndarray
        The value of eq (3), same shape as ``pitch`` (NaN where a printed root is
        imaginary).
    """
    th = check_pitch_range(rotor, pitch, name="theta_mr")
    c, big_r, r0 = rotor.chord, rotor.radius, rotor.root_cutout
    rho, a, om = rotor.air_density, rotor.lift_slope, rotor.speed
    c3, c4 = rotor.c1, rotor.c2
    c4k = c4 if as_printed else c4**2
    root = np.sqrt(c4**2 + 4 * c3 * th)
    with np.errstate(invalid="ignore"):
        s = np.sqrt(rho * math.pi * big_r**2 * (2 * c3 * th + c4k - c4 * root))
    pre = c / (48 * math.pi * big_r**2)
    first = (8 * rotor.cd2 * om * s * (r0**3 - big_r**3)
             + 4 * a * om * s * (big_r**3 - r0**3)
             + 6 * rotor.cd2 * c3 * (big_r**2 - r0**2)
             + 6 * a * c3 * (r0**2 - big_r**2)
             + 6 * rotor.cd1 * rho * math.pi * om**2 * big_r**2 * (big_r**4 - r0**4))
    second = (6 * rotor.cd0 * rho * math.pi * om**2 * big_r**2 * (big_r**4 - r0**4)
              + 3 * a * c4k * (r0**2 - big_r**2)
              + 3 * rotor.cd2 * c4 * root * (r0**2 - big_r**2)
              + 3 * a * c4 * root * (big_r**2 - r0**2)
              + 4 * rotor.cd1 * om * s * (r0**3 - big_r**3)
              + 3 * rotor.cd2 * c4k * (big_r**2 - r0**2))
    last = rotor.cd2 * rho * c * om**2 * (big_r**4 - r0**4) * th**2 / 8
    return np.asarray(pre * th * first + pre * second + last)


# ---------------------------------------------------------------------- quadrature
@dataclass(frozen=True)
class BladeElementSolution:
    """Numerical blade-element momentum solution at one pitch.

    Attributes
    ----------
    pitch : float
        ``θ`` in rad.
    inflow : float
        Induced velocity ``v`` in m/s that balances blade-element and momentum thrust.
    thrust : float
        ``T`` in N.
    torque : float
        ``Q`` in N m (all blades).
    """

    pitch: float
    inflow: float
    thrust: float
    torque: float


def blade_element_quadrature(pitch: float, rotor: RotorParameters, *,
                             rtol: float = 1e-13) -> BladeElementSolution:
    r"""Blade-element momentum solution by quadrature over the radius and root finding.

    The inflow ``v`` solves ``b ∫ ½ρ(Ωr)² c a (θ - v/(Ωr)) dr = 2ρπR² v|v|`` (Brent's
    method on a bracket), and the torque is ``b ∫ ½ρ(Ωr)² c r [C_d(α) + (v/(Ωr)) a α] dr``
    with ``α = θ - v/(Ωr)`` (``scipy.integrate.quad``). This is an implementation of the
    same model independent of the closed forms, used as their oracle.

    Parameters
    ----------
    pitch : float
        ``θ`` in rad (any sign; reversed flow uses the signed momentum balance).
    rotor : RotorParameters
    rtol : float, optional
        Relative tolerance of the quadratures and of the root.

    Returns
    -------
    BladeElementSolution

    Raises
    ------
    NumericalError
        The quadrature did not reach its tolerance.
    """
    from scipy import integrate, optimize  # imported here: 0.3-0.7 s, blade elements only

    th = float(as_finite_array(pitch, "pitch"))
    rho, a, b, c = rotor.air_density, rotor.lift_slope, rotor.n_blades, rotor.chord
    om, r0, big_r = rotor.speed, rotor.root_cutout, rotor.radius

    def quad(fun: Callable[[float], float]) -> float:
        # Tolerance relative to ∫|fun|: the integrand changes sign where α = 0, and the
        # integral can be far smaller than its parts (e.g. near zero thrust).
        # QUADPACK's round-off warning is superseded by the explicit check below.
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", integrate.IntegrationWarning)
            size, _ = integrate.quad(lambda r: abs(fun(r)), r0, big_r, epsrel=1e-6, limit=50)
            val, err = integrate.quad(fun, r0, big_r, epsabs=0.1 * rtol * size, epsrel=rtol,
                                      limit=200)
        if not math.isfinite(val) or err > 1e3 * rtol * max(abs(val), size, 1e-300):
            raise NumericalError(f"blade-element quadrature did not converge (error {err:.3g})")
        return float(val)

    def element_thrust(v: float) -> float:
        return b * quad(lambda r: 0.5 * rho * (om * r) ** 2 * c * a * (th - v / (om * r)))

    def imbalance(v: float) -> float:
        return element_thrust(v) - 2 * rho * rotor.disc_area * v * abs(v)

    t0 = element_thrust(0.0)
    if t0 == 0.0:
        v = 0.0
    else:
        v_max = math.copysign(math.sqrt(abs(t0) / (2 * rho * rotor.disc_area)), t0)
        lo, hi = sorted((0.0, v_max))
        try:
            v = float(optimize.brentq(imbalance, lo, hi, xtol=1e-16 * abs(v_max),
                                      rtol=4 * np.finfo(float).eps, maxiter=200))
        except RuntimeError as err:
            raise NumericalError(f"inflow root finding failed at pitch {th}: {err}") from err

    def drag(alpha: float) -> float:
        return rotor.cd0 + rotor.cd1 * alpha + rotor.cd2 * alpha**2

    def torque_density(r: float) -> float:
        phi = v / (om * r)
        alpha = th - phi
        return 0.5 * rho * (om * r) ** 2 * c * r * (drag(alpha) + phi * a * alpha)

    return BladeElementSolution(pitch=th, inflow=v, thrust=element_thrust(v),
                                torque=b * quad(torque_density))
