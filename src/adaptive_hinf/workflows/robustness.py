"""Robustness margins of the paper's designs, for the report (issue 12, "what it must show").

For each design: the certified Σ scale ``α*`` (the design's gains with ``X`` re-solved, with
``X`` kept, and a Step 2 redesign on the same ``K0``), what it means in the yaw model's terms
(± per cent on k5, k1 and the input gain: the yaw model's ``θ_i`` are relative, each factor
is scaled by ``1 + θ_i``), the worst frozen corner pair with its H∞ gain and frequency, and
the nominal loop's disk/gain/phase margins. Data only; see
:func:`adaptive_hinf.report.study_plots.robustness_markdown` for a table.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ..models import augment_with_integrator
from ..plants import PAPER_GAINS, paper_yaw_ellipsoid, paper_yaw_system, paper_yaw_weights
from ..synthesis import (
    NominalHinfOptions,
    RobustnessSummary,
    UncertaintyMarginOptions,
    VariableGainDesign,
    evaluate_variable_gains,
    nominal_hinf_lmi,
    robustness_summary,
    variable_gain_synthesis,
)

__all__ = ["paper_designs", "paper_robustness"]


def paper_designs(*, step1: NominalHinfOptions | None = None) -> dict[str, VariableGainDesign]:
    """The paper's two designs as :func:`~adaptive_hinf.workflows.reproduce_paper` makes them.

    Returns
    -------
    dict
        ``"published"``: the published ``K0..K3`` with the best ``X`` of LMI (16);
        ``"ours"``: Step 1 (default 5 % above ``γ_min``) then Step 2.
    """
    aug = augment_with_integrator(paper_yaw_system())
    ell, w = paper_yaw_ellipsoid(), paper_yaw_weights()
    k0 = np.array([PAPER_GAINS["K0"]], dtype=np.float64)
    kk = np.array(PAPER_GAINS["K"], dtype=np.float64)[:, None, :]
    s1 = nominal_hinf_lmi(aug, w, options=step1 or NominalHinfOptions(suboptimality=0.05))
    return {"published": evaluate_variable_gains(aug, ell, w, k0, kk),
            "ours": variable_gain_synthesis(aug, ell, w, s1.K)}


def paper_robustness(
    designs: Mapping[str, VariableGainDesign] | None = None, *, redesign: bool = True,
    options: UncertaintyMarginOptions | None = None,
) -> dict[str, RobustnessSummary]:
    """:func:`~adaptive_hinf.synthesis.robustness_summary` of each of the paper's designs.

    Parameters
    ----------
    designs : mapping of str to VariableGainDesign, optional
        Default :func:`paper_designs`; from a reproduction pass
        ``{"published": repro.published, "ours": repro.ours}``.
    redesign : bool
        Also the α* of a Step 2 redesign on the same ``K0``.
    options : UncertaintyMarginOptions, optional

    Returns
    -------
    dict of str to RobustnessSummary
        ``summary.certified.percent_bounds`` gives the ± per cent on ``dk5``, ``dk1`` and
        ``dgain`` at ``α*``.
    """
    chosen = dict(designs) if designs is not None else paper_designs()
    return {name: robustness_summary(d, redesign=redesign, options=options)
            for name, d in chosen.items()}
