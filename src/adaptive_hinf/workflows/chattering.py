"""Chattering of the sampled law (17) against its smoothed (boundary-layer) version, at a
sample interval: a simulation study on the paper's scenario (issue 11, item 3). Lives in
workflows because it flies a design through the simulator on the paper's scenario."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..control import AdaptiveLaw
from ..simulation import LinearUncertainPlant, simulate
from ..synthesis import SampledDataOptions, certify_sampled
from ..synthesis.sampled_data import check_sample_time
from .paper_scenario import paper_scenario

__all__ = ["ChatteringMeasurement", "measure_chattering"]


@dataclass(frozen=True, eq=False)
class ChatteringMeasurement:
    """Chattering of the sampled law after the transient, exact law against a smoothed one.

    Attributes
    ----------
    sample_time : float
    boundary_layer : float
        ``β`` of the law (0: the exact law 17).
    rate_peak_to_peak : float
        Peak-to-peak of the yaw rate (state ``rate_index``) on ``t >= t_settled``.
    n_switches : int
        Samples on ``t >= t_settled`` at which ``θ̂`` changed by more than ``1e-9``.
    l2_gain : float
        Empirical L2 gain of the run from ω_a to z.
    gamma_certified : float
        ``certify_sampled`` of this law at this interval (``nan`` if not certified).
    """

    sample_time: float
    boundary_layer: float
    rate_peak_to_peak: float
    n_switches: int
    l2_gain: float
    gamma_certified: float


def measure_chattering(
    design: Any, sample_time: float, boundary_layers: Sequence[float], *,
    scenario: Any = None, t_settled: float = 6.0, rate_index: int = 1,
    certify: bool = True, options: SampledDataOptions | None = None,
) -> list[ChatteringMeasurement]:
    """Simulate the sampled controller with each boundary layer and measure its chattering.

    Parameters
    ----------
    design : VariableGainDesign or SampledDesign
    sample_time : float
        ``h``; the simulation uses ``dt = h/10`` (rk4) and ``controller_update="sampled"``.
    boundary_layers : sequence of float
        ``β`` values (include 0 for the exact law 17).
    scenario : Scenario, optional
        Default :func:`~adaptive_hinf.workflows.paper_scenario` (nominal plant).
    t_settled : float
        Start of the window in which chattering is measured (after the command step and
        the disturbance pulse on 3-4 s of the paper's scenario).
    rate_index : int
        Index of the yaw rate in the plant state (1 for the paper's ``x = [φ, r]``).
    certify : bool
        Also run :func:`certify_sampled` with each ``β`` (its cost included).
    options : SampledDataOptions, optional
        Solver settings of the certificate; ``boundary_layer`` is overridden.
    """
    h = check_sample_time(sample_time)
    scen = paper_scenario() if scenario is None else scenario
    base = options or SampledDataOptions()
    out = []
    for beta in boundary_layers:
        law = AdaptiveLaw.from_design(design, boundary_layer=float(beta))
        res = simulate(LinearUncertainPlant(design.aug.plant), law, scen, dt=h / 10,
                       controller_update="sampled", sample_time=h)
        sel = res.t >= t_settled
        rate = res.x[sel, rate_index]
        th = res.theta_hat[sel]
        n_sw = int(np.sum(np.any(np.abs(np.diff(th, axis=0)) > 1e-9, axis=1)))
        gam = float("nan")
        if certify:
            c = certify_sampled(design, h, options=dataclasses.replace(
                base, boundary_layer=float(beta)))
            gam = c.gamma_certified if c.success else float("nan")
        out.append(ChatteringMeasurement(
            sample_time=h, boundary_layer=float(beta),
            rate_peak_to_peak=float(rate.max() - rate.min()) if rate.size else float("nan"),
            n_switches=n_sw, l2_gain=float(res.metrics.l2_gain), gamma_certified=gam))
    return out
