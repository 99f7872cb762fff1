"""
Identification from a CSV file
==============================

From logged yaw measurements to the uncertainty set ``Σ`` of the paper's model, and on to
a Step 2 design on the identified set.

A real flight log would come from the helicopter; here the log is *simulated* with the
library's yaw experiment (eq 22 excited by a ±2° PRBS about trim, with bounded uniform
measurement noise of 0.05° on ``φ`` and 0.1°/s on ``r``), written to a CSV file in a
temporary directory, and read back exactly as a user's file would be.
"""

# %%
# Write a CSV log
# ---------------
# ``save_yaw_csv`` writes the columns ``t, phi, r, theta_tr, omega`` that ``load_yaw_csv``
# (and ``adaptive-hinf identify DATA.csv``) reads.
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import adaptive_hinf as ah
from adaptive_hinf import plants
from adaptive_hinf.plants import paper_yaw_weights

experiment = plants.yaw_identification_experiment(duration=30.0, dt=0.01)
workdir = Path(tempfile.mkdtemp(prefix="ahinf-ident-"))
csv_path = plants.save_yaw_csv(workdir / "yaw_log.csv", experiment.data)
print(csv_path.name, "-", len(csv_path.read_text().splitlines()), "lines")
print(csv_path.read_text().splitlines()[0])

# %%
# Load and identify
# -----------------
# The noise bounds are what the sensor data sheet guarantees; the identifier (Fogel–Huang,
# minimum volume) returns an ellipsoid over the regression parameters of eq (22), mapped to
# relative deviations of ``(k5, k1, a)`` — the ``Σ`` of the paper's model.
data = plants.load_yaw_csv(csv_path)
found = plants.identify_yaw_uncertainty(
    data, noise_phi=experiment.noise_phi, noise_r=experiment.noise_r)
print("status:", found.result.status.value, "-", found.result.message)
print("nominal (k5, k1, a):", np.round(found.nominal, 4))
print("relative half widths of (dk5, dk1, da):", np.round(found.sigma_diagonal, 4))

# %%
# The logged signals, and the volume of the parameter ellipsoid as samples arrive (the
# minimum-volume update shrinks it with every informative sample).
res = found.result
fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(10, 3))
ax0.plot(data.t, data.phi, lw=0.8, label="φ [deg]")
ax0.plot(data.t, data.theta_tr, lw=0.8, label="θ_tr [deg]")
ax0.set_xlabel("t [s]")
ax0.legend()
ax1.plot(res.log_volumes)
ax1.set_xlabel("sample")
ax1.set_ylabel("log volume")
fig.tight_layout()

print("final intervals of the regression parameters:")
for name, (lo, hi) in zip(res.parameter_names, res.running_intervals, strict=True):
    print(f"  {name:>12}: [{lo:.5g}, {hi:.5g}]")

# %%
# Design on the identified set
# ----------------------------
# The identified model and its ellipsoid go straight into Step 1 and Step 2.
plant = found.system()
aug = ah.augment_with_integrator(plant)
weights = paper_yaw_weights().checked_for(aug)
step1 = ah.nominal_hinf_lmi(aug, weights, options=ah.NominalHinfOptions(suboptimality=0.05))
step2 = ah.variable_gain_synthesis(aug, found.ellipsoid, weights, step1.K)
print("Step 1:", step1.status.value, "gamma =", round(step1.gamma, 4))
print("Step 2:", step2.status.value, "gamma =", round(step2.gamma, 4),
      "certificate pairs:", step2.certificate.n_pairs)
