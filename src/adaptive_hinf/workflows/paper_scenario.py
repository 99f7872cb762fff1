"""The simulation of Section IV, built from the table of the paper's constants."""

from __future__ import annotations

from numpy.typing import ArrayLike

from .._exceptions import ParameterError
from ..models import Ellipsoid
from ..plants import (
    PAPER_DISTURBANCE,
    PAPER_DISTURBANCE_WINDOW,
    PAPER_REFERENCE,
    PAPER_T_FINAL,
    PAPER_X0,
    paper_yaw_ellipsoid,
    paper_yaw_weights,
)
from ..simulation import Scenario
from ..simulation.signals import SignalLike, ellipsoid_trajectory, pulse_signal, step_signal

__all__ = ["paper_scenario"]


def paper_scenario(
    *,
    theta: SignalLike | None = None,
    time_varying: bool = False,
    t_final: float = PAPER_T_FINAL,
    reference_amplitude: float = PAPER_REFERENCE,
    disturbance_amplitude: float = PAPER_DISTURBANCE,
    disturbance_window: tuple[float, float] = PAPER_DISTURBANCE_WINDOW,
    radius: float = 0.9,
    ellipsoid: Ellipsoid | None = None,
    x0: ArrayLike | None = None,
    reference_offset: float = 0.0,
) -> Scenario:
    r"""The simulation of Section IV.

    ``φ(0) = r(0) = 0``, command ``φ_d = 20`` from ``t = 0`` (the paper's ``t_off`` is not
    given; the command is held to the end), disturbance ``ζ1 = 5`` on
    ``3 <= t <= 4`` s, 10 s, weights ``C = diag(4, 1, 1)``, ``D = [0; 0; 1]``, ``Γ = 0``
    and the ellipsoid ``Σ = diag(0.5, 0.3, 0.2)``; every number from
    :mod:`adaptive_hinf.plants.paper_constants`.

    Parameters
    ----------
    theta : signal-like, optional
        The true parameter; ``θ ≡ 0`` (nominal plant) by default.
    time_varying : bool, optional
        If true (and ``theta`` is not given), ``θ(t)`` is
        :func:`~adaptive_hinf.simulation.signals.ellipsoid_trajectory` of the ellipsoid
        with ``radius``.
    t_final, reference_amplitude, disturbance_amplitude, disturbance_window, radius
        Overrides of the paper's numbers.
    ellipsoid : Ellipsoid, optional
        In place of the paper's (e.g. an identified one).
    x0 : array_like, shape (n,), optional
        Initial state; default ``φ(0) = r(0) = 0``.
    reference_offset : float, optional
        Added to the command: the trim yaw ``φ0`` for the nonlinear model (22) in absolute
        coordinates (command ``φ0 + 20``).

    Notes
    -----
    Units: the linear model is unit-agnostic; ``φ_d = 20`` is used as printed
    (presumably degrees), see docs/paper-errata.md.

    Examples
    --------
    >>> s = paper_scenario()
    >>> s.t_final, float(s.reference(1.0)[0]), float(s.disturbance(3.5)[0])
    (10.0, 20.0, 5.0)
    """
    ell = paper_yaw_ellipsoid() if ellipsoid is None else ellipsoid
    if theta is not None and time_varying:
        raise ParameterError("give either theta or time_varying=True, not both")
    th: SignalLike | None = theta
    if time_varying:
        th = ellipsoid_trajectory(ell, radius=radius)
    t0, t1 = disturbance_window
    return Scenario(
        t_final,
        step_signal([reference_offset + reference_amplitude]),
        disturbance=pulse_signal(disturbance_amplitude, t0, t1),
        theta=th,
        x0=list(PAPER_X0) if x0 is None else x0,
        weights=paper_yaw_weights(),
        ellipsoid=ell,
        name="paper Section IV" + (" (time-varying θ)" if time_varying else ""),
    )
