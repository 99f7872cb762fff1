r"""The design a campaign flies: plant, ellipsoid, weights, ``K0``, ``K1..KN`` and ``P``.

Either the paper's (``[design] source = "paper"``: the published ``K0`` or a Step-1 LMI
design, then Step 2 by :func:`~adaptive_hinf.synthesis.variable_gain_synthesis`), or one
saved in a ``design.json``. The file format, its one writer and its one loader are
:mod:`adaptive_hinf.synthesis.design_file` (:func:`~adaptive_hinf.save_design`,
:func:`~adaptive_hinf.load_design`; docs/design-file.md); :meth:`CampaignDesign.from_design`
turns a loaded design into the campaign's view of it and refuses one that is not OPTIMAL.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from .._exceptions import ParameterError
from .._validation import FloatArray
from ..models import (
    AugmentedSystem,
    Ellipsoid,
    PerformanceWeights,
    UncertainAffineSystem,
    augment_with_integrator,
)
from ..synthesis import VariableGainDesign

__all__ = ["CampaignDesign", "paper_campaign_design"]

logger = logging.getLogger(__name__)


@dataclass(frozen=True, eq=False)
class CampaignDesign:
    """Everything a campaign needs from a design.

    Attributes
    ----------
    system : UncertainAffineSystem
    aug : AugmentedSystem
    ellipsoid : Ellipsoid
    weights : PerformanceWeights
        Checked against ``aug`` (``Γ`` filled in).
    K0 : ndarray, shape (m, n̄)
    K : ndarray, shape (N, m, n̄)
    P : ndarray, shape (n̄, n̄)
        The Lyapunov matrix of the adaptive law (17).
    gamma : float
        The level the design claims (Theorem 1); the campaign re-certifies it.
    source : str
        ``"paper"`` or the path of the JSON file.
    """

    system: UncertainAffineSystem
    aug: AugmentedSystem
    ellipsoid: Ellipsoid
    weights: PerformanceWeights
    K0: FloatArray
    K: FloatArray
    P: FloatArray
    gamma: float
    source: str

    @classmethod
    def from_design(cls, design: VariableGainDesign, *,
                    source: str | None = None) -> CampaignDesign:
        """The campaign's view of a (loaded or freshly synthesised) variable-gain design.

        Parameters
        ----------
        design : VariableGainDesign
            E.g. from :func:`~adaptive_hinf.load_design`.
        source : str, optional
            Default: ``design.info["source"]``, else ``"design"``.

        Raises
        ------
        ParameterError
            If the design's status is not OPTIMAL.
        """
        where = source or str(design.info.get("file") or design.info.get("source") or "design")
        if not design.success:
            raise ParameterError(f"{where}: the design has status {design.status.value!r}; "
                                 "a campaign needs a certified (optimal) design")
        return cls(system=design.aug.plant, aug=design.aug, ellipsoid=design.ellipsoid,
                   weights=design.weights, K0=design.K0, K=design.K, P=design.P,
                   gamma=float(design.gamma),
                   source=source or str(design.info.get("source", "design")))


def paper_campaign_design(*, k0: str = "published", gains: str = "synthesize",
                          suboptimality: float = 0.1) -> CampaignDesign:
    r"""The paper's design (Section IV).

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

    Raises
    ------
    SolverError, ParameterError
        If a step does not give a certified design.
    """
    from .._exceptions import SolverError
    from ..plants import PAPER_GAINS, paper_yaw_ellipsoid, paper_yaw_system, paper_yaw_weights
    from ..synthesis import (
        NominalHinfOptions,
        evaluate_variable_gains,
        nominal_hinf_lmi,
        variable_gain_synthesis,
    )

    system = paper_yaw_system()
    aug = augment_with_integrator(system)
    ell, weights = paper_yaw_ellipsoid(), paper_yaw_weights()
    if k0 == "published":
        k0_mat = np.array([PAPER_GAINS["K0"]], dtype=np.float64)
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
        d = evaluate_variable_gains(aug, ell, weights, k0_mat,
                                    np.array(PAPER_GAINS["K"], dtype=np.float64)[:, None, :])
    else:
        raise ParameterError(f"gains must be 'synthesize' or 'published'; got {gains!r}")
    if not d.success:
        raise SolverError(f"Step 2 failed: {d.message}")
    logger.info("paper design: %s", d.message)
    return CampaignDesign(system=system, aug=aug, ellipsoid=ell, weights=d.weights,
                          K0=d.K0, K=d.K, P=d.P, gamma=float(d.gamma), source="paper")
