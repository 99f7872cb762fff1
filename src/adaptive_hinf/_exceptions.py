"""Exception classes of adaptive-hinf.

Bad input, numerical breakdown and solver failure stay distinct, and each subclasses the
matching builtin so that ``except ValueError`` keeps working for callers that do not know
this package. Expected outcomes of a computation (an infeasible LMI, an empty membership
set) are *statuses* on result objects, not exceptions.
"""

from __future__ import annotations

__all__ = [
    "AdaptiveHinfError",
    "DimensionError",
    "MeasurementError",
    "NonFiniteError",
    "NotStabilizableError",
    "NumericalError",
    "ParameterError",
    "SolverError",
]


class AdaptiveHinfError(Exception):
    """Base class of every exception raised on purpose by adaptive-hinf."""


class DimensionError(AdaptiveHinfError, ValueError):
    """An array has the wrong shape or inconsistent dimensions."""


class NonFiniteError(AdaptiveHinfError, ValueError):
    """An array holds NaN or infinite entries."""


class MeasurementError(AdaptiveHinfError, ValueError):
    """A controller refused a measurement: outside its envelope, or one whose step would
    overflow to NaN/inf. The controller's state is unchanged.

    ``reason`` is ``"envelope"`` or ``"overflow"`` (the generated C step's
    ``ERR_ENVELOPE`` and ``ERR_OVERFLOW``).
    """

    def __init__(self, message: str, *, reason: str = "envelope") -> None:
        super().__init__(message)
        self.reason = reason


class ParameterError(AdaptiveHinfError, ValueError):
    """A value is out of its admissible range (a non-positive size, a bad option, ...)."""


class NotStabilizableError(AdaptiveHinfError, ValueError):
    """The plant has an uncontrollable mode that is not asymptotically stable."""


class NumericalError(AdaptiveHinfError, ArithmeticError):
    """A numerical computation broke down (singular matrix, loss of definiteness)."""


class SolverError(AdaptiveHinfError, RuntimeError):
    """The conic solver failed in a way that is not an answer (crash, missing solver)."""
