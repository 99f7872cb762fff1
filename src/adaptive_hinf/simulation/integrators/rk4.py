"""The classical fourth-order Runge-Kutta method."""

from __future__ import annotations

from typing import ClassVar

from .base import ButcherTableau, FixedStepIntegrator

__all__ = ["RK4"]


class RK4(FixedStepIntegrator):
    """Classical RK4 with nodes ``(0, 1/2, 1/2, 1)`` and weights ``(1, 2, 2, 1)/6``."""

    name: ClassVar[str] = "rk4"
    order: ClassVar[int] = 4
    tableau: ClassVar[ButcherTableau] = ButcherTableau(
        c=(0.0, 0.5, 0.5, 1.0), a=((), (0.5,), (0.0, 0.5), (0.0, 0.0, 1.0)),
        weights=(1.0, 2.0, 2.0, 1.0), denominator=6.0)
