"""
Reproduce the paper (reduced)
=============================

Section IV of Zhao & Han on the linear yaw model: Step 1 (nominal H∞ gain ``K0``), Step 2
(the variable gains ``K1..K3`` of Theorem 1 with their certificate) and the three
simulation scenarios, for the published gains and for our own design.

This is :func:`adaptive_hinf.workflows.reproduce_paper` with the nonlinear model and the
identification chain switched off, so that it runs in a few seconds; the full run (with
figures, report, ``design.json`` and CSVs) is ``adaptive-hinf reproduce --out results``.
"""

# %%
# Designs and certificates
# ------------------------
import matplotlib.pyplot as plt

from adaptive_hinf.workflows import ReproductionSettings, reproduce_paper

settings = ReproductionSettings(nonlinear=False, identification=False)
rep = reproduce_paper(settings)

print(f"Step 1, minimum-γ LMI:        γ_min = {rep.step1_min.gamma:.4f}")
print(f"Step 1, our K0 (5 % above):   γ     = {rep.step1.gamma:.4f}")
for label, design in [("published K0..K3", rep.published),
                      ("Step 2 on the published K0", rep.ours_on_published_k0),
                      ("Step 2 on our K0", rep.ours)]:
    print(f"{label:28s} {design.status.value:8s} certified γ = {design.gamma:.4f}"
          f"  ({design.certificate.n_pairs} corner pairs checked)")

# %%
# The scenarios
# -------------
# Each scenario is simulated with the nominal gain ``K0`` alone and with the adaptive law
# (17); the metrics are those of :class:`adaptive_hinf.TrackingMetrics`.
print(f"{'design':10s} {'scenario':14s} {'ISE K0':>10s} {'ISE adaptive':>13s}")
for run in rep.runs:
    print(f"{run.design:10s} {run.name:14s} {run.nominal.metrics.ise:10.3f}"
          f" {run.adaptive.metrics.ise:13.3f}")

# %%
# Yaw angle and tail-rotor pitch (the paper's Figs 5–6) for the published design under
# the time-varying ``θ(t)``.
run = next(r for r in rep.runs if r.design == "published" and r.name == "time_varying")
fig, (ax_y, ax_u) = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
for res, label in [(run.nominal, "K0 only"), (run.adaptive, "adaptive law (17)")]:
    ax_y.plot(res.t, res.y[:, 0], label=label)
    ax_u.plot(res.t, res.u[:, 0], label=label)
ax_y.plot(run.adaptive.t, run.adaptive.reference[:, 0], "k--", lw=0.8, label="reference")
ax_y.set_ylabel("yaw angle φ [deg]")
ax_u.set_ylabel("tail pitch θ_tr [deg]")
ax_u.set_xlabel("t [s]")
ax_y.legend()
fig.tight_layout()
