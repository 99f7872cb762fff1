"""Heun's method, the explicit trapezoidal rule (order 2)."""

from __future__ import annotations

from typing import ClassVar

from .base import ButcherTableau, FixedStepIntegrator

__all__ = ["Heun"]


class Heun(FixedStepIntegrator):
    """Heun (RK2): ``k2 = f(t + dt, y + dt·k1)``, ``y⁺ = y + dt (k1 + k2)/2``."""

    name: ClassVar[str] = "heun"
    order: ClassVar[int] = 2
    tableau: ClassVar[ButcherTableau] = ButcherTableau(
        c=(0.0, 1.0), a=((), (1.0,)), weights=(1.0, 1.0), denominator=2.0)
