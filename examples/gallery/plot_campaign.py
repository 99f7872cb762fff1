"""
A Monte Carlo campaign
======================

A campaign draws many scenarios (parameter paths ``θ(t)``, disturbances, references) from
families, simulates every controller on every scenario, and stores the metrics in chunks
that a rerun resumes. Here a small campaign is given in memory (the same TOML as a file
like ``examples/campaigns/demo.toml``, which ``adaptive-hinf campaign FILE.toml`` runs),
executed in this process and written to a temporary directory.

Its 24 runs take a second or two. The first campaign after an install takes longer: numba
compiles the simulation kernel once (about two minutes of CPU time) and keeps it in its
on-disk cache for every later run.
"""

# %%
# The campaign
# ------------
import tempfile
import tomllib
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from adaptive_hinf import campaign

TEXT = """
[campaign]
name = "gallery"
runs = 24
seed = 2026
t_final = 10.0
dt = 2e-3
chunk_size = 8

[design]
source = "paper"     # the published K0, Step 2 synthesised
k0 = "published"
gains = "synthesize"

[[controllers]]
name = "nominal"
kind = "nominal"

[[controllers]]
name = "adaptive"
kind = "adaptive"

[[theta]]
family = "switching"
rate = 2.0
sampling = "corners"

[[theta]]
family = "sinusoid"
radius = [0.5, 1.0]
frequency = [0.05, 2.0]

[[disturbance]]
family = "pulse"
amplitude = [-10.0, 10.0]
start = [1.0, 7.0]
width = [0.2, 2.0]

[[reference]]
family = "step"
amplitude = [5.0, 40.0]
t_on = [0.0, 1.0]
"""

spec = campaign.parse_campaign(tomllib.loads(TEXT), source="gallery", text=TEXT)
out_dir = Path(tempfile.mkdtemp(prefix="ahinf-campaign-")) / "gallery"
outcome = campaign.run_campaign(spec, out_dir, executor=campaign.InProcessExecutor())
print(f"{outcome.runs_computed} runs in {outcome.n_chunks} chunks")

# %%
# Results
# -------
# Every controller carries its certificate (the γ that Theorem 1 guarantees over the whole
# of ``Δ``); the empirical L2 gain of each run, ``‖z‖₂ / ‖w‖₂``, must stay below it.
results = campaign.load_results(out_dir)
m = results.metrics
for name in results.controllers:
    sel = m["controller"] == name
    cert = results.certificates[name]
    print(f"{name:9s} certified γ = {cert.gamma:.4f}; empirical L2 gain: "
          f"max {np.max(m['l2_gain'][sel]):.4f}, median {np.median(m['l2_gain'][sel]):.4f};"
          f" ISE median {np.median(m['ise'][sel]):.2f}")

# %%
fig, ax = plt.subplots(figsize=(7, 3.2))
for name in results.controllers:
    sel = m["controller"] == name
    ax.hist(m["l2_gain"][sel], bins=12, alpha=0.6, label=name)
    ax.axvline(results.certificates[name].gamma, ls="--", color="k", lw=0.8)
ax.set_xlabel("empirical L2 gain of a run (dashed: certified γ)")
ax.set_ylabel("runs")
ax.legend()
fig.tight_layout()
