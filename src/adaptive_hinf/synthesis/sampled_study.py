"""Rate limits of designs: certified h₁, frozen-instability h₂ and γ_h over sample rates."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._exceptions import ParameterError
from .._validation import FloatArray
from .sampled_data import (
    SampledDataOptions,
    certify_max_sample_time,
    certify_sampled,
    check_sample_time,
    min_unstable_sample_time,
)

__all__ = ["SampleRateLimits", "sample_rate_limits"]

#: Sample rates (Hz) of the default γ_h curve: from a fast loop down to an RC servo's 50 Hz.
DEFAULT_RATES_HZ: tuple[float, ...] = (1000.0, 250.0, 125.0, 100.0, 80.0, 70.0, 60.0, 50.0)


@dataclass(frozen=True, eq=False)
class SampleRateLimits:
    """What is guaranteed at which rate, for one design.

    Attributes
    ----------
    name : str
    h_certified : float
        h₁: the longest interval :func:`certify_sampled` certifies (``nan`` if none).
    gamma_at_h_certified : float
    h_unstable : float
        h₂: the shortest interval at which a frozen ZOH loop at the box corners is
        unstable (θ̂ held at a corner, outside Δ when N > 1): a limit of the box LMIs,
        not of the deployed law (17); ``min_unstable_sample_time(design,
        pairs="law")`` gives the deployed controller's.
    rates_hz : ndarray, shape (R,)
    gamma : ndarray, shape (R,)
        Certified ``γ_h`` at each rate (``nan`` where not certified).
    status : tuple of str
        The certificate's status at each rate.
    frozen_radius : ndarray, shape (R,)
        Largest spectral radius of the frozen ZOH loops at each rate, at the pairs law
        (17) reaches (``frozen_sampled_check(pairs="reachable")``, as ``certify_sampled``
        checks): not the box corners of ``h_unstable``.
    gamma_continuous : float
        The design's continuous-time certified γ (Theorem 1), for comparison.
    """

    name: str
    h_certified: float
    gamma_at_h_certified: float
    h_unstable: float
    rates_hz: FloatArray
    gamma: FloatArray
    status: tuple[str, ...]
    frozen_radius: FloatArray
    gamma_continuous: float
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def rate_certified_hz(self) -> float:
        """``1/h₁`` (the slowest certified rate)."""
        return 1.0 / self.h_certified if self.h_certified > 0 else float("nan")

    @property
    def rate_unstable_hz(self) -> float:
        """``1/h₂`` (below this rate a frozen loop is unstable)."""
        return 1.0 / self.h_unstable if math.isfinite(self.h_unstable) else 0.0

    @property
    def gap(self) -> float:
        """``h₂ / h₁``: the conservatism of the certificate (1 would be exact)."""
        return self.h_unstable / self.h_certified

    def as_dict(self) -> dict[str, Any]:
        return {
            "name": self.name, "h_certified": self.h_certified,
            "rate_certified_hz": self.rate_certified_hz,
            "gamma_at_h_certified": self.gamma_at_h_certified,
            "h_unstable": self.h_unstable, "rate_unstable_hz": self.rate_unstable_hz,
            "gap": self.gap, "gamma_continuous": self.gamma_continuous,
            "rates_hz": self.rates_hz.tolist(), "gamma": self.gamma.tolist(),
            "status": list(self.status), "frozen_radius": self.frozen_radius.tolist(),
        }


def sample_rate_limits(
    designs: Mapping[str, Any],
    *,
    rates_hz: Sequence[float] = DEFAULT_RATES_HZ,
    options: SampledDataOptions | None = None,
    rtol: float = 0.05,
) -> list[SampleRateLimits]:
    """h₁, h₂, their gap and ``γ_h`` over ``rates_hz`` for each design.

    Parameters
    ----------
    designs : mapping of str to design
        E.g. ``{"published gains": ..., "our Step 2": ...}`` (VariableGainDesign or
        SampledDesign).
    rates_hz : sequence of float
        Sample rates of the ``γ_h`` curve.
    options : SampledDataOptions, optional
    rtol : float
        Relative resolution of the bisection for h₁.

    Returns
    -------
    list of SampleRateLimits

    Examples
    --------
    The figures of docs/results.md, "Sampled-data control" (several minutes)::

        from adaptive_hinf.synthesis import sample_rate_limits
        rows = sample_rate_limits({"published gains": pub, "our Step 2": ours})
    """
    rates = np.array([check_sample_time(r, "rate") for r in rates_hz], dtype=np.float64)
    if rates.size == 0:
        raise ParameterError("rates_hz must hold at least one rate")
    out = []
    for name, design in designs.items():
        h2 = min_unstable_sample_time(design)
        # the default top, h₂ again (the same call): solved after the midpoints, where it
        # is expected to fail (certify_max_sample_time)
        best = certify_max_sample_time(design, options=options, rtol=rtol)
        certs = [certify_sampled(design, 1.0 / r, options=options) for r in rates]
        out.append(SampleRateLimits(
            name=name,
            h_certified=best.sample_time if best.success else float("nan"),
            gamma_at_h_certified=best.gamma_certified if best.success else float("nan"),
            h_unstable=h2, rates_hz=rates,
            gamma=np.array([c.gamma_certified if c.success else np.nan for c in certs]),
            status=tuple(c.status.value for c in certs),
            frozen_radius=np.array([c.frozen.max_spectral_radius for c in certs]),
            gamma_continuous=float(getattr(getattr(design, "design", design), "gamma",
                                           float("nan"))),
        ))
    return out
