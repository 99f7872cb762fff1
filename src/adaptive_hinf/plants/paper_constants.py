r"""Every number of the paper's yaw example, in one table, each with its source.

Zhao & Han, "Yaw Control of RUAVs: an Adaptive Robust H∞ Control Method", Section IV. The
models (:mod:`.paper_yaw`, :mod:`.yaw_identified`, :mod:`.yaw_uncertainty`), the
identification experiment (:mod:`.yaw_excitation`) and the studies under
:mod:`adaptive_hinf.workflows` read their numbers here and nowhere else. Values the paper
does not print (the trim, where ζ1 enters, Γ) are the project's readings, marked as such and
argued in docs/paper-errata.md.

============================  ==========================================  ================
name                          value                                       source
============================  ==========================================  ================
``PAPER_YAW_K``               k1..k5 = (-1.38, 63.09, 11.65, -0.14,       eq (22), Sec. IV
                              -3.33)
``PAPER_YAW_OMEGA``           Ω = 1200                                    eq (22), Sec. IV
``PAPER_INPUT_GAIN``          B0[1] = 72.32                               Sec. IV (B0)
``PAPER_YAW_TRIM``            θ_tr0 = 7.6064 (deg)                        reading: eq (6)
                                                                          with k4 Ω kept
``PAPER_SIGMA``               Σ = diag(0.5, 0.3, 0.2)                     Sec. IV
``PAPER_UNCERTAIN``           θ scales (k5, k1, input gain)               Sec. IV (A1..B3)
``PAPER_GAINS``               K0, K1..K3                                  Sec. IV
``PAPER_C``, ``PAPER_D``      diag(4, 1, 1), [0; 0; 1]                    Sec. IV (eq 11)
``PAPER_GAMMA_WEIGHT``        Γ = 0                                       reading (not
                                                                          printed)
``PAPER_BW``                  B_ω = [0; 1] (yaw acceleration, certain)    reading (not
                                                                          printed)
``PAPER_REFERENCE``           φ_d = 20 from t = 0                         Sec. IV, Fig. 5
``PAPER_DISTURBANCE``         ζ1 = 5                                      Sec. IV, Fig. 5
``PAPER_DISTURBANCE_WINDOW``  3 s <= t <= 4 s                             Sec. IV, Fig. 5
``PAPER_T_FINAL``             10 s                                        Figs 5-6 (axis)
``PAPER_X0``                  φ(0) = r(0) = 0                             Sec. IV
============================  ==========================================  ================
"""

from __future__ import annotations

__all__ = [
    "PAPER_BW",
    "PAPER_C",
    "PAPER_D",
    "PAPER_DISTURBANCE",
    "PAPER_DISTURBANCE_WINDOW",
    "PAPER_GAINS",
    "PAPER_GAMMA_WEIGHT",
    "PAPER_INPUT_GAIN",
    "PAPER_REFERENCE",
    "PAPER_SIGMA",
    "PAPER_T_FINAL",
    "PAPER_UNCERTAIN",
    "PAPER_X0",
    "PAPER_YAW_K",
    "PAPER_YAW_OMEGA",
    "PAPER_YAW_TRIM",
]

# ----------------------------------------------------------------------------- the plant
#: ``k1..k5`` of the identified yaw model, eq (22) (Section IV).
PAPER_YAW_K: tuple[float, float, float, float, float] = (-1.38, 63.09, 11.65, -0.14, -3.33)
#: Main-rotor speed ``Ω`` of eq (22) (Section IV).
PAPER_YAW_OMEGA = 1200.0
#: Input gain ``B0 = [0; 72.32]`` of the linearised model (Section IV).
PAPER_INPUT_GAIN = 72.32
#: Trim pitch at which eq (22) as printed (``k4 Ω`` kept) gives the printed input gain
#: ``72.32 = 2 k3 θ_tr0 + k2 + k4 Ω``: ``θ_tr0 = 7.6064`` (degrees). The project's reading
#: of eq (6); the paper prints no trim (docs/paper-errata.md, docs/plants.md).
PAPER_YAW_TRIM = ((PAPER_INPUT_GAIN - PAPER_YAW_K[1] - PAPER_YAW_K[3] * PAPER_YAW_OMEGA)
                  / (2 * PAPER_YAW_K[2]))
#: Where ζ1 enters: a certain yaw-acceleration input ``B_ω = [0; 1]``. Not printed; the
#: reading under which the published gains satisfy LMI (16) (docs/paper-errata.md).
PAPER_BW: tuple[tuple[float], tuple[float]] = ((0.0,), (1.0,))

# ----------------------------------------------------------------------------- uncertainty
#: ``Σ = diag(0.5, 0.3, 0.2)`` of the ellipsoid ``θᵀΣ⁻²θ <= 1`` (eqs 8-9, Section IV).
PAPER_SIGMA: tuple[float, float, float] = (0.5, 0.3, 0.2)
#: What ``θ_1..θ_3`` scale, by ``(1 + θ_i)``: ``k5``, ``k1`` and the input gain (the printed
#: ``A1 = [[0, 0], [k5, 0]]``, ``A2 = [[0, 0], [0, k1]]``, ``B3 = B0``, Section IV).
PAPER_UNCERTAIN: tuple[str, str, str] = ("k5", "k1", "gain")

# ----------------------------------------------------------------------------- design
#: Gains printed in Section IV: ``K0`` and ``K1..K3``, each acting on ``x̄ = [∫e, φ, r]``.
PAPER_GAINS: dict[str, tuple[float, ...] | tuple[tuple[float, ...], ...]] = {
    "K0": (39.18, -22.72, -1.29),
    "K": ((0.56, -0.31, -0.02), (-0.88, 0.54, 0.03), (-6.46, 3.75, 0.20)),
}
#: Controlled output weights of eq (11), ``C = diag(4, 1, 1)`` (Section IV).
PAPER_C: tuple[float, float, float] = (4.0, 1.0, 1.0)
#: ``D = [0; 0; 1]`` of eq (11) (Section IV).
PAPER_D: tuple[tuple[float], tuple[float], tuple[float]] = ((0.0,), (0.0,), (1.0,))
#: ``Γ`` of eq (11): not printed; ``0`` is the project's reading (docs/paper-errata.md).
PAPER_GAMMA_WEIGHT = 0.0

# ----------------------------------------------------------------------------- scenario
#: Command ``φ_d = 20`` from ``t = 0`` (Section IV, Fig. 5; held to the end, the paper's
#: ``t_off`` is not given). Units as printed (presumably degrees).
PAPER_REFERENCE = 20.0
#: Disturbance ``ζ1 = 5`` (Section IV, Fig. 5).
PAPER_DISTURBANCE = 5.0
#: ``ζ1`` acts on ``3 s <= t <= 4 s`` (Section IV, Fig. 5).
PAPER_DISTURBANCE_WINDOW: tuple[float, float] = (3.0, 4.0)
#: Duration of the simulation, 10 s (time axis of Figs 5-6).
PAPER_T_FINAL = 10.0
#: Initial state ``φ(0) = r(0) = 0`` (Section IV).
PAPER_X0: tuple[float, float] = (0.0, 0.0)
