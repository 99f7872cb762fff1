"""The paper's design (Section IV) as the campaign flies it: Step 1 then Step 2."""

from __future__ import annotations

import logging

from .._exceptions import ParameterError, SolverError
from ..models import augment_with_integrator
from ..plants import paper_gains, paper_yaw_ellipsoid, paper_yaw_system, paper_yaw_weights
from ..synthesis import (
    NominalHinfOptions,
    VariableGainDesign,
    evaluate_variable_gains,
    nominal_hinf_lmi,
    variable_gain_synthesis,
)

__all__ = ["paper_design"]

logger = logging.getLogger(__name__)


def paper_design(*, k0: str = "published",
                 gains: str = "synthesize",
                 suboptimality: float = 0.1) -> VariableGainDesign:
    r"""The paper's design (Section IV), certified.

    Parameters
    ----------
    k0 : {"published", "lmi"}
        Step 1: the published ``K0 = [39.18, -22.72, -1.29]`` or
        :func:`~adaptive_hinf.synthesis.nominal_hinf_lmi` at ``(1 + suboptimality) γ_min``.
    gains : {"synthesize", "published"}
        Step 2: :func:`~adaptive_hinf.synthesis.variable_gain_synthesis` for ``K0``, or the
        published ``K1..K3`` with the best ``P`` of
        :func:`~adaptive_hinf.synthesis.evaluate_variable_gains`.
    suboptimality : float
        Used with ``k0 = "lmi"``.

    Returns
    -------
    VariableGainDesign
        OPTIMAL, with ``info["source"] = "paper"``.

    Raises
    ------
    SolverError, ParameterError
        If a step does not give a certified design, or for an unknown option.
    """
    system = paper_yaw_system()
    aug = augment_with_integrator(system)
    ell, weights = paper_yaw_ellipsoid(), paper_yaw_weights()
    k0_pub, k_pub = paper_gains()
    if k0 == "published":
        k0_mat = k0_pub
    elif k0 == "lmi":
        nom = nominal_hinf_lmi(aug, weights,
                               options=NominalHinfOptions(suboptimality=suboptimality))
        if not nom.success:
            raise SolverError(f"Step 1 failed: {nom.message}")
        k0_mat = nom.K
    else:
        raise ParameterError(f"k0 must be 'published' or 'lmi'; got {k0!r}")
    if gains == "synthesize":
        d = variable_gain_synthesis(aug, ell, weights, k0_mat)
    elif gains == "published":
        d = evaluate_variable_gains(aug, ell, weights, k0_mat, k_pub)
    else:
        raise ParameterError(f"gains must be 'synthesize' or 'published'; got {gains!r}")
    if not d.success:
        raise SolverError(f"Step 2 failed: {d.message}")
    logger.info("paper design: %s", d.message)
    d.info["source"] = "paper"
    return d
