"""
The helicopter with its tail servo as a state, for a 50 Hz controller
=====================================================================

The paper's yaw model (eq 7) commands the tail-rotor pitch θ_tr directly. On a real
helicopter a servo moves it: ``θ̇_tr = ω_s (θ_cmd − θ_tr)``, here with a hobby servo's
``ω_s = 20 rad/s``, and the controller runs at the servo's 50 Hz frame rate (issue 17,
case 6(c)). The servo becomes a third state, the uncertain input gain of the paper
(``72.32 (1 + θ3)``) moves into the ``A`` entry from ``θ_tr`` to ``ṙ``, and the
design goes through :func:`adaptive_hinf.workflows.design_plant`: integral augmentation,
Step 1 with ``sample_time`` (which warns when the loop is too fast for it), Theorem 1 and
its certificate, beside the co-designed ``K0`` and the best fixed gain. Then law (17) in
the sampled loop on frozen plants (:func:`adaptive_hinf.synthesis.law_frozen_check`, the
exact ZOH discretisation) at 50 Hz and, for contrast, at 20 Hz.

Not run here (about a minute each on a loaded machine, see docs/airframes.md):
``certify_sampled(design, 0.02)`` returns ``INFEASIBLE``, the solver proving the
sampled-data LMIs infeasible at 50 Hz for these gains, so 50 Hz is shown stable on the
frozen plants law (17) reaches, which is necessary, not certified; the longest interval
certified is 14.6 ms (68 Hz, ``certify_max_sample_time``), where γ_h is large (the edge
of feasibility). Gains designed for the interval do certify it:
``design_for_sample_time(aug, ell, w, 0.02)`` returns ``OPTIMAL`` with γ_h = 2.732 at
50 Hz (25 s on a loaded machine; ``tests/airframes``, slow tier).
"""

# %%
# The plant with the servo state
# ------------------------------
import matplotlib.pyplot as plt
import numpy as np

import adaptive_hinf as ah
from adaptive_hinf.plants import paper_yaw_ellipsoid
from adaptive_hinf.synthesis import NominalHinfOptions, law_frozen_check
from adaptive_hinf.workflows import PlantDesignSettings, design_plant, tracking_weights

OMEGA_S, RATE = 20.0, 50.0  # servo bandwidth (rad/s), controller rate (Hz)
A0 = np.array([[0.0, 1.0, 0.0], [-3.33, -1.38, 72.32], [0.0, 0.0, -OMEGA_S]])
A = np.zeros((3, 3, 3))
A[0, 1, 0], A[1, 1, 1], A[2, 1, 2] = -3.33, -1.38, 72.32  # δk5, δk1, δgain
plant = ah.UncertainAffineSystem(
    A0, A, [[0.0], [0.0], [OMEGA_S]], [[0.0], [1.0], [0.0]], [[1.0, 0.0, 0.0]],
    B=np.zeros((3, 3, 1)), state_names=["phi", "r", "theta_tr"], input_names=["theta_cmd"],
    output_names=["phi"], parameter_names=["dk5", "dk1", "dgain"])
aug = ah.augment_with_integrator(plant)
# z weighs [∫e, φ, r, θ_tr] as the paper weighs [∫e, φ, r] (C = diag(4, 1, 1)), the servo
# position lightly, and the command with D = 1.
weights = tracking_weights(aug, state=[4.0, 1.0, 1.0, 0.1], input=1.0)

# %%
# Steps 1 and 2, certified
# ------------------------
res = design_plant(plant, paper_yaw_ellipsoid(), weights, settings=PlantDesignSettings(
    step1=NominalHinfOptions(sample_time=1 / RATE)))
print(res.message)
print("compared:", res.comparison.message)
for w in res.warnings:
    print("warning:", w)
design = res.design
print(f"certificate: {design.certificate.success}, γ = {design.gamma:.5f} at "
      f"{design.certificate.n_pairs} corner pairs; fastest closed-loop pole "
      f"{res.step1.bandwidth:.3g} rad/s, ω_max h = {res.step1.bandwidth / RATE:.3g}")

# %%
# Law (17) in the sampled loop, frozen plants
# -------------------------------------------
# The per-step growth of the exact ZOH loop with the adaptive law itself, on plants frozen
# at samples of Δ (a growth above 1 is a diverging trajectory: a counterexample).
fig, ax = plt.subplots(figsize=(6, 3))
for rate in (RATE, 20.0):
    chk = law_frozen_check(design, 1 / rate)
    print(f"{rate:g} Hz: largest per-step growth {chk.max_growth:.4f} "
          f"({'diverges' if chk.unstable else 'stable'} on the frozen plants)")
    ax.plot(np.sort(chk.growth), ".-", label=f"{rate:g} Hz")
ax.axhline(1.0, color="k", lw=0.8)
ax.set_xlabel("frozen plant θ ∈ Δ (sorted)")
ax.set_ylabel("per-step growth")
ax.set_title("law (17) in the sampled loop")
ax.legend()
fig.tight_layout()
