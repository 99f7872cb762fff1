"""The paper's uncertain linear yaw model (Section IV, eq 22 linearised), from the constants.

Every number comes from :mod:`.paper_constants`; :func:`yaw_uncertain_system` is the
model's structure at any nominal ``(k5, k1, a)`` (identification maps its ellipsoid onto
it), :func:`paper_yaw_system` the printed one. How the numbers follow from the rotor
physics and the identified model is the business of the other modules of
:mod:`adaptive_hinf.plants`.
"""

from __future__ import annotations

import numpy as np

from ..models import Ellipsoid, PerformanceWeights, UncertainAffineSystem
from .paper_constants import (
    PAPER_BW,
    PAPER_C,
    PAPER_D,
    PAPER_GAINS,
    PAPER_GAMMA_WEIGHT,
    PAPER_INPUT_GAIN,
    PAPER_SIGMA,
    PAPER_YAW_K,
)

__all__ = [
    "PAPER_GAINS",
    "PAPER_SIGMA",
    "paper_gains",
    "paper_yaw_ellipsoid",
    "paper_yaw_system",
    "paper_yaw_weights",
    "yaw_uncertain_system",
]


def yaw_uncertain_system(k5: float, k1: float, gain: float) -> UncertainAffineSystem:
    """The paper's uncertain linear yaw model (Section IV) at a given nominal.

    ``A0 = [[0, 1], [k5, k1]]``, ``A1 = [[0, 0], [k5, 0]]``, ``A2 = [[0, 0], [0, k1]]``,
    ``A3 = 0``, ``B0 = B3 = [0; a]``, ``B1 = B2 = 0``, ``B_ω = [0; 1]``, ``C1 = [1, 0]``:
    ``θ`` are relative deviations of ``(k5, k1, a)``. With ``(−3.33, −1.38, 72.32)`` this is
    :func:`paper_yaw_system`.

    Notes
    -----
    The paper does not say where the disturbance ζ1 enters. This reading takes it as a
    yaw-acceleration (torque per inertia) input, ``B_ω = [0; 1]``, not uncertain; see
    docs/paper-errata.md. With ``Γ = 0`` it makes the published gains satisfy LMI (16).
    """
    z = [[0.0, 0.0], [0.0, 0.0]]
    return UncertainAffineSystem(
        A0=[[0.0, 1.0], [k5, k1]],
        A=[[[0.0, 0.0], [k5, 0.0]], [[0.0, 0.0], [0.0, k1]], z],
        B0=[[0.0], [gain]],
        B=[[[0.0], [0.0]], [[0.0], [0.0]], [[0.0], [gain]]],
        Bw0=PAPER_BW,
        C1=[[1.0, 0.0]],
        state_names=("phi", "r"),
        input_names=("theta_tr",),
        output_names=("phi",),
        parameter_names=("dk5", "dk1", "dgain"),
    )


def paper_yaw_system() -> UncertainAffineSystem:
    r"""The uncertain linear yaw model of Section IV.

    ``x = [φ, r]``, ``u = θ_tr`` (deviation from trim), ``y = φ``.
    ``A0 = [[0, 1], [-3.33, -1.38]]``, ``A1 = [[0, 0], [-3.33, 0]]`` (``k5``),
    ``A2 = [[0, 0], [0, -1.38]]`` (``k1``), ``A3 = 0``; ``B0 = B3 = [0; 72.32]``
    (input gain), ``B1 = B2 = 0``; :func:`yaw_uncertain_system` at ``k5``, ``k1`` of
    eq (22) and the printed input gain.
    """
    k1, k5 = PAPER_YAW_K[0], PAPER_YAW_K[4]
    return yaw_uncertain_system(k5, k1, PAPER_INPUT_GAIN)


def paper_gains() -> tuple[np.ndarray, np.ndarray]:
    """The published gains as arrays: ``K0`` shape (1, 3) and ``K1..K3`` shape (3, 1, 3)."""
    return (np.array([PAPER_GAINS["K0"]], dtype=np.float64),
            np.array(PAPER_GAINS["K"], dtype=np.float64)[:, None, :])


def paper_yaw_ellipsoid() -> Ellipsoid:
    """``Δ = {θ : θᵀ Σ⁻² θ <= 1}`` with ``Σ = diag(0.5, 0.3, 0.2)``."""
    return Ellipsoid(PAPER_SIGMA)


def paper_yaw_weights() -> PerformanceWeights:
    """``C = diag(4, 1, 1)``, ``D = [0; 0; 1]``, ``Γ = 0`` (Γ is not printed; our reading)."""
    return PerformanceWeights(C=np.diag(PAPER_C), D=PAPER_D,
                              Gamma=np.full((3, 2), PAPER_GAMMA_WEIGHT))
