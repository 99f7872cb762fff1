"""Simulation scenarios: reference, disturbance, parameter trajectory, initial state."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from numpy.typing import ArrayLike

from .._exceptions import ParameterError
from .._validation import FloatArray, as_positive_scalar, as_vector
from ..models import Ellipsoid, PerformanceWeights
from .signals import Signal, SignalLike, as_signal

__all__ = ["Scenario"]


@dataclass(frozen=True, eq=False)
class Scenario:
    r"""What a closed-loop run is driven by.

    Parameters
    ----------
    t_final : float
        Duration (s), ``> 0``; the run covers ``[0, t_final]``.
    reference : Signal, callable, array_like or (t_grid, values)
        ``r_d(t)`` in the plant's (absolute) output coordinates, size ``p``.
    disturbance : signal-like, optional
        ``ω(t)``, size ``l``; zero if omitted.
    theta : signal-like, optional
        The true parameter ``θ(t)``, size ``N``; zero if omitted.
    x0 : array_like, shape (n,), optional
        Initial plant state (absolute); the plant's trim if omitted. The integral starts
        at zero.
    weights : PerformanceWeights, optional
        If given, the controlled output ``z`` (eq 11) and the empirical L2 gain are
        computed.
    ellipsoid : Ellipsoid, optional
        If given, :func:`simulate` checks that ``θ(t)`` stays in it at every time the
        integrator evaluates and raises ``ParameterError`` naming the first time outside.
        Omit it to simulate outside the design set on purpose.
    name : str, optional

    Notes
    -----
    Sizes are checked against the plant by :func:`simulate`, which knows ``p``, ``l``,
    ``N`` and ``n``.

    Examples
    --------
    >>> import math
    >>> s = Scenario(5.0, [1.0], disturbance=lambda t: [math.sin(t)], theta=[0.1, 0.0, 0.0])
    >>> s.reference.size, s.disturbance.size, s.theta.size
    (1, 1, 3)
    """

    t_final: float
    reference: Signal
    disturbance: Signal | None
    theta: Signal | None
    x0: FloatArray | None
    weights: PerformanceWeights | None
    ellipsoid: Ellipsoid | None
    name: str

    def __init__(
        self,
        t_final: float,
        reference: SignalLike,
        *,
        disturbance: SignalLike | None = None,
        theta: SignalLike | None = None,
        x0: ArrayLike | None = None,
        weights: PerformanceWeights | None = None,
        ellipsoid: Ellipsoid | None = None,
        name: str = "scenario",
    ) -> None:
        if weights is not None and not isinstance(weights, PerformanceWeights):
            raise ParameterError(
                f"weights must be PerformanceWeights; got {type(weights).__name__}")
        if ellipsoid is not None and not isinstance(ellipsoid, Ellipsoid):
            raise ParameterError(f"ellipsoid must be an Ellipsoid; got {type(ellipsoid).__name__}")
        values = {
            "t_final": as_positive_scalar(t_final, "t_final"),
            "reference": as_signal(reference, "reference"),
            "disturbance": None if disturbance is None else as_signal(disturbance, "disturbance"),
            "theta": None if theta is None else as_signal(theta, "theta"),
            "x0": None if x0 is None else as_vector(x0, "x0"),
            "weights": weights,
            "ellipsoid": ellipsoid,
            "name": str(name),
        }
        for key, value in values.items():
            object.__setattr__(self, key, value)

    def replace(self, **changes: Any) -> Scenario:
        """A copy with some fields replaced (validated as by the constructor).

        Examples
        --------
        >>> Scenario(2.0, [1.0]).replace(theta=[0.5]).theta.size
        1
        """
        fields = ("reference", "disturbance", "theta", "x0", "weights", "ellipsoid", "name")
        unknown = set(changes) - {"t_final", *fields}
        if unknown:
            raise ParameterError(f"Scenario has no field(s) {sorted(unknown)}")
        values = {k: getattr(self, k) for k in fields}
        values.update({k: v for k, v in changes.items() if k != "t_final"})
        return Scenario(changes.get("t_final", self.t_final), **values)

