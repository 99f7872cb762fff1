r"""The identified nonlinear yaw model (paper eqs 5 and 22).

.. math::
    \dot φ = r, \qquad
    \dot r = k_1 r + k_2 θ_{tr} + k_3 θ_{tr}^2 + k_4 Ω θ_{tr} + k_5 φ  (+ ζ)

with ``k1 = -1.38``, ``k2 = 63.09``, ``k3 = 11.65``, ``k4 = -0.14``, ``k5 = -3.33``,
``Ω = 1200`` (Section IV). ``ζ`` is a yaw-acceleration disturbance, ``B_ω = [0; 1]``, the
reading of :func:`adaptive_hinf.plants.paper_yaw_system`.

Uncertainty: ``θ_i`` scales one coefficient by ``(1 + θ_i)``. The paper's structure is
``k5 → k5 (1 + θ1)``, ``k1 → k1 (1 + θ2)`` and the whole input nonlinearity
``g(θ_tr) = k2 θ_tr + k3 θ_tr² + k4 Ω θ_tr → (1 + θ3) g``; linearised, it gives
``A1 = [[0, 0], [k5, 0]]``, ``A2 = [[0, 0], [0, k1]]``, ``A3 = 0``, ``B1 = B2 = 0``,
``B3 = B0`` as printed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import ClassVar, Literal

import numpy as np
from numpy.typing import ArrayLike

from .._exceptions import DimensionError, ParameterError
from .._validation import FloatArray
from ._arrays import shaped_vector
from ._relative_uncertainty import RelativeUncertainty
from .paper_constants import PAPER_INPUT_GAIN, PAPER_YAW_K, PAPER_YAW_OMEGA
from .trim import TrimPoint

__all__ = [
    "IdentifiedYawModel",
    "paper_identified_yaw_model",
    "paper_trim",
]


OmegaTerm = Literal["included", "dropped"]
AngleUnit = Literal["deg", "rad"]


@dataclass(frozen=True)
class IdentifiedYawModel(RelativeUncertainty):
    r"""Nonlinear yaw model of eq (22), a plant ``ẋ = f(x, u, w, θ)`` for the simulator.

    State ``x = [φ, r]``, input ``u = [θ_tr]``, disturbance ``w = [ζ]`` (yaw
    acceleration), output ``y = φ``; absolute coordinates.

    Parameters
    ----------
    k1, k2, k3, k4, k5 : float
        Coefficients of eq (22).
    omega : float
        Main-rotor speed ``Ω`` as it enters ``k4 Ω θ_tr``.
    uncertain : tuple of str, optional
        Which coefficients ``θ`` scales, in order; each of ``'k1'..'k5'`` and ``'gain'``
        (the whole input nonlinearity). Default ``('k5', 'k1', 'gain')``, the paper's.
    omega_term : {'included', 'dropped'}, optional
        ``'included'`` (default): eq (22) as printed. ``'dropped'``: without
        ``k4 Ω θ_tr``, the reading of docs/paper-errata.md under which
        ``B0 = 2 k3 θ_tr0 + k2`` (see Notes).
    angle_unit : {'deg', 'rad'}, optional
        The unit of ``φ``, ``r`` and ``θ_tr`` the coefficients refer to (metadata; the
        linear model does not depend on it, the ``θ_tr²`` term does).
    bias : float, optional
        Constant yaw acceleration (e.g. a net main-rotor torque), zero in the paper.

    Notes
    -----
    **Reading of B0 = 72.32 and the trim (eq 6).** ``a = ∂f₂/∂θ_tr = 2 k3 θ_tr0 + k2 +
    k4 Ω``. Both readings reproduce the printed ``B0`` exactly, with different trims:

    * ``omega_term='included'``: ``θ_tr0 = (72.32 - k2 - k4 Ω)/(2 k3) = 7.6064`` and
      ``φ0 = -g(θ_tr0)/k5 = -37.221``; plausible only in degrees (7.6° of tail pitch).
    * ``omega_term='dropped'``: ``θ_tr0 = (72.32 - k2)/(2 k3) = 0.39614`` and
      ``φ0 = 8.0542``; in radians this ``φ0`` would be 461°, so again degrees.

    Either way the angles are read in **degrees**, consistent with ``φ_d = 20``.

    Examples
    --------
    >>> model = paper_identified_yaw_model()
    >>> trim = model.trim(input_gain=72.32)
    >>> round(float(trim.u[0]), 4), round(float(trim.x[0]), 3)
    (7.6064, -37.221)
    >>> A, B, Bw = model.jacobians(trim.x, trim.u)
    >>> float(B[1, 0])
    72.32
    """

    k1: float
    k2: float
    k3: float
    k4: float
    k5: float
    omega: float
    uncertain: tuple[str, ...] = ("k5", "k1", "gain")
    omega_term: OmegaTerm = "included"
    angle_unit: AngleUnit = "deg"
    bias: float = 0.0

    #: Names of the coefficients that ``θ`` may scale.
    FACTORS: ClassVar[tuple[str, ...]] = ("k1", "k2", "k3", "k4", "k5", "gain")
    n_states: ClassVar[int] = 2
    n_inputs: ClassVar[int] = 1
    n_disturbances: ClassVar[int] = 1
    state_names: ClassVar[tuple[str, ...]] = ("phi", "r")
    input_names: ClassVar[tuple[str, ...]] = ("theta_tr",)

    def __post_init__(self) -> None:
        for name in ("k1", "k2", "k3", "k4", "k5", "omega", "bias"):
            value = float(getattr(self, name))
            if not math.isfinite(value):
                raise ParameterError(f"{name} must be finite; got {value}")
            object.__setattr__(self, name, value)
        self._check_uncertain("coefficients of eq (22)")
        if self.omega_term not in ("included", "dropped"):
            raise ParameterError(f"omega_term must be 'included' or 'dropped'; "
                                 f"got {self.omega_term!r}")
        if self.angle_unit not in ("deg", "rad"):
            raise ParameterError(f"angle_unit must be 'deg' or 'rad'; got {self.angle_unit!r}")

    @property
    def _k4_omega(self) -> float:
        return self.k4 * self.omega if self.omega_term == "included" else 0.0

    # ------------------------------------------------------------------ model
    def input_nonlinearity(self, theta_tr: ArrayLike) -> FloatArray:
        """``g(θ_tr) = k2 θ_tr + k3 θ_tr² + k4 Ω θ_tr`` (``k4 Ω`` per ``omega_term``)."""
        u = np.asarray(theta_tr, dtype=np.float64)
        return np.asarray((self.k2 + self._k4_omega) * u + self.k3 * u**2)

    def input_gain(self, theta_tr: float) -> float:
        """``a(θ_tr) = ∂g/∂θ_tr = 2 k3 θ_tr + k2 + k4 Ω`` (eq 6)."""
        return 2 * self.k3 * float(theta_tr) + self.k2 + self._k4_omega

    def rhs(self, x: ArrayLike, u: ArrayLike, w: ArrayLike | None = None,
            theta: ArrayLike | None = None) -> FloatArray:
        """``ẋ = f(x, u, w, θ)`` of eq (22) with the uncertainty scalings.

        Parameters
        ----------
        x : array_like, shape (2,)
            ``[φ, r]``.
        u : array_like, shape (1,)
            ``[θ_tr]`` (absolute, not a deviation).
        w : array_like, shape (1,), optional
            Yaw-acceleration disturbance; zero if omitted.
        theta : array_like, shape (N,), optional
            Uncertain parameters; zero (nominal) if omitted.

        Returns
        -------
        ndarray, shape (2,)
        """
        xv, uu, ww = self._check(x, u, w)
        s = self._scales(theta)
        phi, r = xv.tolist()  # Python floats: the same IEEE arithmetic, less overhead
        g = (s["k2"] * self.k2 * uu + s["k3"] * self.k3 * uu**2
             + (s["k4"] * self._k4_omega) * uu)
        rdot = s["k1"] * self.k1 * r + s["gain"] * g + s["k5"] * self.k5 * phi + self.bias + ww
        return np.array([r, rdot])

    def jacobians(self, x: ArrayLike, u: ArrayLike,
                  theta: ArrayLike | None = None) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Analytic ``(∂f/∂x, ∂f/∂u, ∂f/∂w)`` at ``(x, u)`` (eq 6), shapes (2,2), (2,1), (2,1)."""
        _, uu, _ = self._check(x, u, None)
        s = self._scales(theta)
        a_mat = np.array([[0.0, 1.0], [s["k5"] * self.k5, s["k1"] * self.k1]])
        gain = s["gain"] * (s["k2"] * self.k2 + 2 * s["k3"] * self.k3 * uu
                            + s["k4"] * self._k4_omega)
        return a_mat, np.array([[0.0], [gain]]), np.array([[0.0], [1.0]])

    def _check(self, x: ArrayLike, u: ArrayLike,
               w: ArrayLike | None) -> tuple[FloatArray, float, float]:
        xv = shaped_vector(x, "x", 2)
        uu = float(shaped_vector(u, "u", 1)[0])
        ww = 0.0 if w is None else float(shaped_vector(w, "w", 1)[0])
        return xv, uu, ww

    # ------------------------------------------------------------------ trim
    def trim(self, *, theta_tr: float | None = None, phi: float | None = None,
             input_gain: float | None = None) -> TrimPoint:
        r"""Equilibrium ``r0 = 0``, ``k5 φ0 + g(θ_tr0) + bias = 0`` at ``θ = 0``, ``w = 0``.

        Give exactly one of

        theta_tr : float
            The trim pitch; then ``φ0 = -(g(θ_tr0) + bias)/k5``.
        phi : float
            The trim yaw angle; then ``θ_tr0`` is the root of
            ``k3 θ² + (k2 + k4 Ω) θ + k5 φ0 + bias = 0`` with the larger input gain
            ``a(θ_tr0)`` (the branch on which more pitch gives more yaw acceleration).
        input_gain : float
            The slope ``a = 2 k3 θ_tr0 + k2 + k4 Ω`` wanted at trim, e.g. the paper's
            ``B0 = 72.32``; then ``θ_tr0 = (a - k2 - k4 Ω)/(2 k3)``.

        Returns
        -------
        TrimPoint

        Raises
        ------
        ParameterError
            Not exactly one option given, ``k5 = 0`` (no unique ``φ0``), ``k3 = 0`` with
            ``input_gain``, or no real root for ``phi``.
        """
        given = {k: v for k, v in (("theta_tr", theta_tr), ("phi", phi),
                                   ("input_gain", input_gain)) if v is not None}
        if len(given) != 1:
            raise ParameterError("trim needs exactly one of theta_tr, phi, input_gain; "
                                 f"got {sorted(given) or 'none'}")
        lin = self.k2 + self._k4_omega
        if input_gain is not None:
            if self.k3 == 0:
                raise ParameterError("k3 = 0: the input gain does not depend on the trim pitch, "
                                     "so input_gain cannot fix it; give theta_tr or phi")
            theta_tr = (float(input_gain) - lin) / (2 * self.k3)
        if theta_tr is not None:
            if self.k5 == 0:
                raise ParameterError("k5 = 0: the yaw angle has no restoring term, so a trim "
                                     "pitch fixes no trim angle; give a model with k5 != 0")
            u0 = float(theta_tr)
            phi0 = -(float(self.input_nonlinearity(u0)) + self.bias) / self.k5
        else:
            assert phi is not None
            phi0 = float(phi)
            u0 = self._solve_pitch(lin, self.k5 * phi0 + self.bias)
        x0 = np.array([phi0, 0.0])
        res = float(np.max(np.abs(self.rhs(x0, [u0]))))
        note = (f"eq (22), omega_term={self.omega_term!r}, angles in {self.angle_unit}; "
                f"a = {self.input_gain(u0):.6g}")
        return TrimPoint(x0, [u0], [0.0], residual=res, note=note)

    def _solve_pitch(self, lin: float, const: float) -> float:
        if self.k3 == 0:
            if lin == 0:
                raise ParameterError("k2 + k4 Ω = 0 and k3 = 0: θ_tr has no effect; no trim")
            return -const / lin
        disc = lin**2 - 4 * self.k3 * const
        if disc < 0:
            raise ParameterError(f"no real trim pitch for this phi: discriminant {disc:.4g} < 0 "
                                 "(the tail rotor cannot hold that yaw angle)")
        roots = ((-lin + math.sqrt(disc)) / (2 * self.k3),
                 (-lin - math.sqrt(disc)) / (2 * self.k3))
        return max(roots, key=self.input_gain)

    def in_units(self, unit: AngleUnit) -> IdentifiedYawModel:
        """The same model with angles in ``unit``: ``k3`` and ``bias`` change, the rest not.

        Scaling every angle by ``s`` (``s = 180/π`` from rad to deg) gives
        ``k3 → k3/s`` and ``bias → s·bias``; ``k1, k2, k4, k5`` are unchanged.
        """
        if unit not in ("deg", "rad"):
            raise ParameterError(f"unit must be 'deg' or 'rad'; got {unit!r}")
        if unit == self.angle_unit:
            return self
        s = 180 / math.pi if unit == "deg" else math.pi / 180
        return replace(self, k3=self.k3 / s, bias=self.bias * s, angle_unit=unit)


def paper_identified_yaw_model(*, omega_term: OmegaTerm = "included") -> IdentifiedYawModel:
    """Eq (22) with the coefficients of Section IV, angles in degrees.

    Parameters
    ----------
    omega_term : {'included', 'dropped'}, optional
        See :class:`IdentifiedYawModel`.
    """
    k1, k2, k3, k4, k5 = PAPER_YAW_K
    return IdentifiedYawModel(k1=k1, k2=k2, k3=k3, k4=k4, k5=k5, omega=PAPER_YAW_OMEGA,
                              omega_term=omega_term, angle_unit="deg")


def paper_trim(model: IdentifiedYawModel | None = None) -> TrimPoint:
    """The trim at which eq (22) linearises to the printed ``B0 = 72.32``.

    ``θ_tr0 = 7.6064`` (deg), ``φ0 = -37.221`` with ``omega_term='included'``;
    ``θ_tr0 = 0.39614``, ``φ0 = 8.0542`` with ``'dropped'``.
    """
    m = paper_identified_yaw_model() if model is None else model
    if m.n_states != 2:
        raise DimensionError("paper_trim expects a yaw model")
    return m.trim(input_gain=PAPER_INPUT_GAIN)
