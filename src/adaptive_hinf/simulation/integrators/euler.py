"""The forward Euler method (order 1)."""

from __future__ import annotations

from typing import ClassVar

from .base import ButcherTableau, FixedStepIntegrator

__all__ = ["Euler"]


class Euler(FixedStepIntegrator):
    """Forward Euler: ``y⁺ = y + dt·f(t, y)``."""

    name: ClassVar[str] = "euler"
    order: ClassVar[int] = 1
    tableau: ClassVar[ButcherTableau] = ButcherTableau(c=(0.0,), a=((),), weights=(1.0,),
                                                       denominator=1.0)
