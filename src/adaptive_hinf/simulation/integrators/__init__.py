"""Fixed-step integrators, one per file, behind :class:`FixedStepIntegrator`."""

from __future__ import annotations

from typing import Literal, get_args

from ..._exceptions import ParameterError
from .base import ButcherTableau as ButcherTableau
from .base import FixedStepIntegrator as FixedStepIntegrator
from .base import StageFunction as StageFunction
from .euler import Euler as Euler
from .heun import Heun as Heun
from .rk4 import RK4 as RK4

#: Names accepted by ``simulate(method=...)``.
Method = Literal["euler", "heun", "rk4"]
METHODS: tuple[str, ...] = get_args(Method)

_REGISTRY: dict[str, type[FixedStepIntegrator]] = {"euler": Euler, "heun": Heun, "rk4": RK4}


def get_integrator(method: object) -> FixedStepIntegrator:
    """The integrator named ``method`` (``ParameterError`` for any other value)."""
    if isinstance(method, FixedStepIntegrator):
        return method
    if not isinstance(method, str) or method not in _REGISTRY:
        raise ParameterError(f"method must be one of {METHODS}; got {method!r}")
    return _REGISTRY[method]()


__all__ = [
    "METHODS",
    "RK4",
    "ButcherTableau",
    "Euler",
    "FixedStepIntegrator",
    "Heun",
    "Method",
    "StageFunction",
    "get_integrator",
]
