"""The whole plant chain of Section II in one data object, for reports (issue #3, item 5).

``rotor geometry → T_tr, Q_mr (eqs 2-3) → quadratic fits (eq 4) → yaw models (eqs 1/4, 22)
→ trim → eq (6)/(7) and Σ → linearisation error``. :func:`build_plant_chain` runs it with
the defaults of this package; the report module draws the result.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from .linearize import (
    LinearizationErrorStudy,
    UncertainLinearization,
    linearization_error,
    uncertain_linear_model,
)
from .paper_constants import PAPER_SIGMA, PAPER_UNCERTAIN
from .rotor import RotorParameters, small_electric_main_rotor, small_electric_tail_rotor
from .rotor_fits import QuadraticFit, fit_main_rotor_torque, fit_tail_rotor_thrust
from .trim import TrimPoint
from .yaw_full import FullYawModel, small_electric_yaw_model
from .yaw_identified import IdentifiedYawModel, OmegaTerm, paper_identified_yaw_model, paper_trim
from .yaw_linear import LinearYawModel

__all__ = ["PAPER_RELATIVE_BOUNDS", "PlantChain", "build_plant_chain"]

#: "k5 ±50 %, k1 ±30 %, input gain ±20 %" (Section IV, Σ = diag(0.5, 0.3, 0.2)).
PAPER_RELATIVE_BOUNDS: tuple[tuple[str, float], ...] = tuple(zip(PAPER_UNCERTAIN, PAPER_SIGMA,
                                                                 strict=True))


@dataclass(frozen=True, eq=False)
class PlantChain:
    """Every intermediate result from rotor geometry to the uncertain linear model.

    Attributes
    ----------
    main_rotor, tail_rotor : RotorParameters
    torque_fit, thrust_fit : QuadraticFit
        Eq (4) fits of ``Q_mr(θ_mr)`` and ``T_tr(θ_tr)`` (Figs 2-3).
    physical : FullYawModel
        Eq (1) with the blade-element rotor (SI units).
    physical_trim : TrimPoint
        Its trim at ``φ0 = 0``.
    identified : IdentifiedYawModel
        Eq (22) with the paper's coefficients (degrees).
    trim : TrimPoint
        The trim at which eq (22) linearises to the printed ``B0 = 72.32``.
    linearization : UncertainLinearization
        Eq (7) and ``Σ`` at ``trim``.
    linear : LinearYawModel
        Eq (6) about ``trim`` as a plant.
    error_study : LinearizationErrorStudy
        Eq (22) against eq (6) for growing yaw excursions.
    """

    main_rotor: RotorParameters
    tail_rotor: RotorParameters
    torque_fit: QuadraticFit
    thrust_fit: QuadraticFit
    physical: FullYawModel
    physical_trim: TrimPoint
    identified: IdentifiedYawModel
    trim: TrimPoint
    linearization: UncertainLinearization
    linear: LinearYawModel
    error_study: LinearizationErrorStudy

    def summary(self) -> dict[str, float]:
        """Scalar results for a report table (names carry their unit)."""
        sys = self.linearization.system
        err = self.error_study
        return {
            "torque_fit_r2": self.torque_fit.r_squared,
            "torque_fit_max_abs_residual_Nm": self.torque_fit.max_abs_residual,
            "thrust_fit_r2": self.thrust_fit.r_squared,
            "thrust_fit_max_abs_residual_N": self.thrust_fit.max_abs_residual,
            "physical_trim_theta_tr_rad": float(self.physical_trim.u[0]),
            "physical_input_gain_per_s2": float(
                self.physical.jacobians(self.physical_trim.x, self.physical_trim.u)[1][1, 0]),
            "trim_theta_tr_deg": float(self.trim.u[0]),
            "trim_phi_deg": float(self.trim.x[0]),
            "B0": float(sys.B0[1, 0]),
            "max_excursion_deg": float(abs(err.excursions).max()),
            "linearization_peak_relative_error": float(err.peak_relative_error[
                abs(err.excursions).argmax()]),
        }


def build_plant_chain(
    *,
    omega_term: OmegaTerm = "included",
    relative_bounds: Mapping[str, float] | Sequence[tuple[str, float]] = PAPER_RELATIVE_BOUNDS,
    excursions: Sequence[float] = (1.0, 2.0, 5.0, 10.0, 20.0),
    horizon: float = 25.0,
) -> PlantChain:
    """Run the chain with the default rotors and the paper's eq (22).

    Parameters
    ----------
    omega_term : {'included', 'dropped'}, optional
        Reading of eq (22), see :class:`IdentifiedYawModel`.
    relative_bounds : mapping or sequence of (name, fraction), optional
        The uncertainty structure; the paper's by default.
    excursions : sequence of float, optional
        Yaw-angle excursions (deg) of the linearisation-error study.
    horizon : float, optional
        Simulated time of each excursion (s).

    Returns
    -------
    PlantChain
    """
    main, tail = small_electric_main_rotor(), small_electric_tail_rotor()
    physical = small_electric_yaw_model()
    identified = paper_identified_yaw_model(omega_term=omega_term)
    trim = paper_trim(identified)
    lin = uncertain_linear_model(identified, trim, relative_bounds)
    linear = LinearYawModel(lin.system, trim)
    return PlantChain(
        main_rotor=main, tail_rotor=tail,
        torque_fit=fit_main_rotor_torque(main), thrust_fit=fit_tail_rotor_thrust(tail),
        physical=physical, physical_trim=physical.trim(phi=0.0),
        identified=identified, trim=trim, linearization=lin, linear=linear,
        error_study=linearization_error(identified, linear, trim, list(excursions),
                                        horizon=horizon),
    )
