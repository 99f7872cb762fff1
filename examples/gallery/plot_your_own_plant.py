"""
Your own plant, from a python-control model
===========================================

A mass-spring-damper with uncertain stiffness and input gain, given as a
``control.StateSpace``: through the integral augmentation, Step 1 (nominal H∞ gain), Step 2
(the variable gains of Theorem 1 with their certificate), the robustness margins, and back
to python-control for a Bode plot and a step response of the designed loop.
"""

# %%
# The plant and its uncertainty
# -----------------------------
# Inputs ``[u; ω]`` = ``[force; gust]``; ``θ1`` scales the stiffness, ``θ2`` the input
# gain, each given as its perturbation matrices ``(A_i, B_i)``.
import matplotlib.pyplot as plt
import numpy as np

import adaptive_hinf as ah
import control

G = control.ss([[0, 1], [-2.0, -0.5]], [[0, 0], [1.0, 1.0]], [[1, 0]], 0,
               states=["pos", "vel"], inputs=["force", "gust"], outputs=["pos"])
plant = ah.UncertainAffineSystem.from_statespace(
    G, n_controls=1,
    directions=[([[0, 0], [-2.0, 0]],), (None, [[0], [1.0]])],
    parameter_names=["dstiffness", "dgain"])
aug = ah.augment_with_integrator(plant)
weights = ah.PerformanceWeights(C=np.diag([2.0, 1.0, 0.5]), D=[[0], [0], [1.0]])
delta = ah.Ellipsoid([0.3, 0.2])

# %%
# Design and certificate
# ----------------------
step1 = ah.nominal_hinf_lmi(aug, weights, options=ah.NominalHinfOptions(suboptimality=0.1))
design = ah.variable_gain_synthesis(aug, delta, weights, step1.K)
cert = design.certificate
print(design.status.value, f"γ = {design.gamma:.4f}", f"checked at {cert.n_pairs} corner pairs")
fixed = ah.robust_state_feedback(aug, delta, weights)  # 5 % above its γ_min, least gain
print(f"best single robust gain over Δ: γ = {fixed.gamma:.4f} (its γ_min = "
      f"{fixed.info['gamma_min']:.4f}), ||K0||₂ = {fixed.gain_norm:.3g}")

# %%
# Margins
# -------
# How much more uncertainty the design's own gains take (α* scales Σ), the worst frozen
# corner pair, and the classical margins of the nominal loop broken at the plant input.
print(ah.uncertainty_scale_margin(design).message)
# Two views of the frozen corners: "lmi16" are the systems the certificate bounds (each
# H∞ norm ≤ γ); "plant" freezes the plant at θ and the estimate at an arbitrary corner θ̂,
# which law (17) would not choose, so its worst pair may exceed γ.
for form in ("lmi16", "plant"):
    worst = ah.worst_frozen_pair(design, form=form)
    print(f"{form:6s} worst frozen pair θ={worst.theta}, θ̂={worst.theta_hat}: "
          f"H∞ {worst.gain:.4f} at {worst.frequency:.3g} rad/s (γ = {design.gamma:.4f})")
for name, value in ah.loop_margins(design).table():
    print(f"{name:28s} {value}")

# %%
# Back to python-control
# ----------------------
# The nominal designed loop as a ``control.StateSpace`` with named inputs ``r``, ``ω`` and
# outputs ``z``, ``y``, ``u``: a Bode plot from the reference to the tracked output, and a
# step response at the worst frozen corner.
loop = design.nominal_closed_loop()
control.bode_plot(loop[loop.output_labels.index("y[0]"), loop.input_labels.index("r[0]")],
                  omega=np.logspace(-2, 2, 200))
plt.suptitle("nominal loop, r → y")

corner = design.closed_loop(theta=worst.theta, theta_hat=worst.theta_hat)
resp = control.step_response(corner, T=np.linspace(0, 15, 751),
                             input=corner.input_labels.index("r[0]"),
                             output=corner.output_labels.index("y[0]"))
fig, ax = plt.subplots(figsize=(6, 3))
ax.plot(resp.time, resp.outputs)
ax.set_xlabel("t [s]")
ax.set_ylabel("y")
ax.set_title("step on r at the worst frozen corner")
fig.tight_layout()
