"""What Step 1's methods share once they have a gain: the certificate, the gain and
bandwidth report, and the :class:`~adaptive_hinf.synthesis.NominalDesign` (the LMI method
and the Riccati method both end here, so neither imports the other for it)."""

from __future__ import annotations

import logging
from typing import Any

import numpy as np

from .._validation import FloatArray
from ..models import AugmentedSystem, PerformanceWeights
from .certificate import certify_nominal
from .regions import PoleRegion
from .result import DesignStatus, NominalDesign

__all__ = ["STEP1_ADVICE", "finish_nominal", "gain_report"]

logger = logging.getLogger("adaptive_hinf.synthesis.nominal_lmi")  # the name users filter


#: What Step 1's warning of a loop too fast for its sample time advises.
STEP1_ADVICE = ("raise the suboptimality, bound the gain (gain_bound) or add a pole region "
                "(Disk)")


def gain_report(A_cl: FloatArray, K: FloatArray, sample_time: float | None = None,
                advice: str = STEP1_ADVICE) -> tuple[float, float, list[str]]:
    """``(||K||₂, ω_max, warnings)`` of a closed loop ``A_cl`` with gain ``K``.

    ``ω_max`` is the largest closed-loop pole modulus (rad/s): a sampled implementation
    needs ``ω_max h`` well below 1 and a fixed-step simulation ``dt`` below ``~2/ω_max``.
    A warning, ending with ``advice``, is given when ``ω_max h > 1`` for the given
    ``sample_time`` (the one home of that test and its text: Step 1 and a co-designed
    ``K0`` of Step 2).
    """
    knorm = float(np.linalg.norm(K, 2))
    poles = np.linalg.eigvals(A_cl)
    wmax = float(np.max(np.abs(poles))) if poles.size else 0.0
    warns: list[str] = []
    if sample_time is not None and wmax * sample_time > 1.0:
        warns.append(
            f"the closed loop has a pole at {wmax:.4g} rad/s, too fast for h = "
            f"{sample_time:.4g} s (ω_max h = {wmax * sample_time:.3g} > 1; a sampled "
            f"controller needs about {wmax / 0.2 / (2 * np.pi):.4g} Hz and a simulation "
            f"dt below {2 / wmax:.3g} s): " + advice)
    return knorm, wmax, warns


def finish_nominal(aug: AugmentedSystem, w: PerformanceWeights, K: FloatArray, *,
                   X: FloatArray | None, gamma_min: float, level: float | None,
                   regions: tuple[PoleRegion, ...], gain_bound: float | None,
                   info: dict[str, Any], method: str,
                   sample_time: float | None = None) -> NominalDesign:
    """Certify a nominal gain and wrap it as a :class:`NominalDesign`."""
    cert = certify_nominal(aug, w, K, X=X, regions=regions, gamma=level,
                           gain_bound=gain_bound)
    knorm, wmax, warns = gain_report(aug.A0 + aug.B0 @ K, K, sample_time)
    info = {**info, "gain_norm": knorm, "bandwidth": wmax, "warnings": warns}
    if warns:
        logger.warning("Step 1: %s", warns[0])
    if cert.success:
        status, msg = DesignStatus.OPTIMAL, (
            f"γ = {cert.hinf_norm:.6g} (γ_min = {gamma_min:.6g}), ||K||₂ = "
            f"{knorm:.4g}, fastest closed-loop pole {wmax:.4g} rad/s"
            + ("" if level is None or "level" not in info or gamma_min <= 0 else
               f" ({100 * (level / gamma_min - 1):.3g} % above γ_min)")
            + ("" if "stage2_fallback" not in info else "; central Riccati gain (the LMI's "
               "max-trace stage failed)")
            + "".join("; WARNING: " + x for x in warns))
    else:
        status, msg = DesignStatus.CERTIFICATE_FAILED, (
            "the gain failed the independent certificate: " + "; ".join(cert.messages)
            + ". Try a suboptimal level (suboptimality=0.05) or another solver")
    return NominalDesign(status=status, message=msg, K=K, gamma=cert.hinf_norm,
                         gamma_min=gamma_min, X=X,
                         P=None if X is None else np.asarray(np.linalg.inv(X), np.float64),
                         method=method,
                         certificate=cert, info=info)
