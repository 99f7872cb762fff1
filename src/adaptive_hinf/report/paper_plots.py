"""Figures of the paper's reproduction (Figs 5-6 and the control input)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, BinaryIO

import numpy as np

from .._atomic import atomic_write

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ..simulation import SimulationResult
    from ..workflows.paper import PaperReproduction, ScenarioRun

__all__ = ["plot_reproduction", "save_figure"]

_STYLE = {"nominal": dict(color="tab:blue", ls="--", lw=1.4),
          "adaptive": dict(color="tab:red", ls="-", lw=1.4)}


def save_figure(fig: Figure, stem: Path, formats: tuple[str, ...] = ("png", "svg")) -> list[Path]:
    """Save ``fig`` as ``stem.<fmt>`` for each format, atomically."""
    out = []
    for fmt in formats:
        path = stem.with_suffix(f".{fmt}")
        def write(fh: BinaryIO, f: str = fmt) -> None:
            fig.savefig(fh, format=f, dpi=130)  # layout fixed by _fixed_layout

        atomic_write(path, write)
        out.append(path)
    return out


def _fixed_layout(fig: Figure, *, left: float = 0.8, right: float = 0.22,
                  bottom: float = 0.62, top: float = 0.72, wgap: float = 0.8,
                  hgap: float = 0.45) -> None:
    """Margins and gaps in inches, for a grid of axes with a suptitle, axis titles and
    labels: what ``tight_layout`` finds for these figures (0.54-0.68 in left, 0.19 right,
    0.59 bottom, 0.65-0.68 top, gaps of 0.39-0.68 in) with room to spare, without its
    cost (it lays out every tick label once more before the figure is drawn, about 0.5 s
    of CPU a figure, half the drawing)."""
    w, h = fig.get_size_inches()
    spec = fig.axes[0].get_subplotspec()
    assert spec is not None
    rows, cols = spec.get_gridspec().get_geometry()
    inner_w, inner_h = w - left - right, h - bottom - top
    mean_w = (inner_w - (cols - 1) * wgap) / cols
    mean_h = (inner_h - (rows - 1) * hgap) / rows
    # matplotlib's wspace/hspace are fractions of the mean axes width/height
    fig.subplots_adjust(left=left / w, right=1 - right / w, bottom=bottom / h,
                        top=1 - top / h, wspace=wgap / mean_w, hspace=hgap / mean_h)


def _runs(rep: PaperReproduction, design: str, plant: str) -> list[ScenarioRun]:
    return [r for r in rep.runs if r.design == design and r.plant == plant]


def _series(run: ScenarioRun, res: SimulationResult, what: str, zoom: bool) -> np.ndarray:
    """Yaw (deviation from trim, or the tracking error in the zoom), yaw rate, or input."""
    if what == "yaw":
        return (res.reference[:, 0] - res.x[:, 0]) if zoom else res.x[:, 0] - run.phi_offset
    if what == "rate":
        return res.x[:, 1]
    return res.u[:, 0] - run.u_offset


def _plot_index(t: np.ndarray, *, zoom: bool, max_points: int = 2500) -> np.ndarray:
    """Samples to draw: the zoom window at full rate, the whole run thinned to
    ``max_points`` (the curves are smooth at that density; SVG files stay small)."""
    if zoom:
        return np.flatnonzero((t >= 2.4) & (t <= 7.1))
    return np.arange(0, t.size, max(1, t.size // max_points))


def _figure(rep: PaperReproduction, design: str, plant: str, what: str, ylabel: str,
            title: str) -> Figure:
    """Left: the whole run; right: a zoom on the disturbance window (2.5-7 s)."""
    import matplotlib.pyplot as plt

    runs = _runs(rep, design, plant)
    fig, axes = plt.subplots(len(runs), 2, figsize=(11, 2.6 * len(runs)), sharex="col",
                             squeeze=False, gridspec_kw={"width_ratios": [1.4, 1]})
    for row, run in enumerate(runs):
        for col in range(2):
            ax = axes[row, col]
            for key, res in (("nominal", run.nominal), ("adaptive", run.adaptive)):
                label = "nominal H∞ (K0)" if key == "nominal" else "adaptive K(θ̂)"
                idx = _plot_index(res.t, zoom=col == 1)
                ax.plot(res.t[idx], _series(run, res, what, col == 1)[idx], label=label,
                        **_STYLE[key])
            if what == "yaw" and col == 0:
                idx = _plot_index(run.nominal.t, zoom=False)
                ax.plot(run.nominal.t[idx], run.nominal.reference[idx, 0] - run.phi_offset,
                        color="0.5", lw=0.8, label="command φ_d")
            ax.axvspan(3.0, 4.0, color="0.9", zorder=0,
                       label="disturbance ζ1 = 5" if col == 0 else None)
            ax.grid(alpha=0.3)
            if col == 1:
                ax.set_xlim(2.5, 7.0)
                t = run.nominal.t
                sel = (t >= 2.5) & (t <= 7.0)
                vals = np.concatenate([_series(run, r, what, True)[sel]
                                       for r in (run.nominal, run.adaptive)])
                if vals.size:  # a run shorter than 2.5 s has nothing in the zoom window
                    lo, hi = float(np.min(vals)), float(np.max(vals))
                    pad = 0.1 * (hi - lo) if hi > lo else 1e-6
                    ax.set_ylim(lo - pad, hi + pad)
                ax.set_title("zoom: " + ("tracking error φ_d − φ" if what == "yaw"
                                         else ylabel), fontsize=9)
            else:
                ax.set_ylabel(ylabel)
                ax.set_title(run.description, fontsize=9)
    axes[0, 0].legend(fontsize=8, loc="best")
    axes[-1, 0].set_xlabel("time [s]")
    axes[-1, 1].set_xlabel("time [s]")
    fig.suptitle(title, fontsize=11)
    _fixed_layout(fig)
    return fig


def plot_reproduction(rep: PaperReproduction, out_dir: Path) -> dict[str, list[Path]]:
    """Write Fig 5 (yaw), Fig 6 (yaw rate), the control input and θ̂(t) for each design.

    Returns a mapping from figure name to the files written.
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    # Titles at the top of their axes, where matplotlib's automatic placement puts them on
    # these figures (no top ticks; every PNG is byte for byte the same) without its
    # search, which lays out each y axis once more per drawing (about 10 % of the time).
    with matplotlib.rc_context({"axes.titley": 1.0}):
        return _plot_reproduction(rep, out_dir)


def _plot_reproduction(rep: PaperReproduction, out_dir: Path) -> dict[str, list[Path]]:
    import matplotlib.pyplot as plt

    written: dict[str, list[Path]] = {}
    groups = sorted({(r.design, r.plant) for r in rep.runs})
    for design, plant in groups:
        label = {"published": "published gains", "ours": "our design",
                 "identified": "our design, identified Σ"}.get(design, design)
        suffix = "" if plant == "linear" else "_nonlinear"
        model = "linear model" if plant == "linear" else "nonlinear model (22)"
        yname = "φ" if plant == "linear" else "φ − φ0"
        uname = "θ_tr (deviation)" if plant == "linear" else "θ_tr − θ_tr0"
        for name, what, ylabel, title in (
            ("fig5_yaw", "yaw", yname, f"Fig. 5 — yaw response ({label}, {model})"),
            ("fig6_yaw_rate", "rate", "r", f"Fig. 6 — yaw rate ({label}, {model})"),
            ("control_input", "u", uname, f"Control input ({label}, {model})"),
        ):
            fig = _figure(rep, design, plant, what, ylabel, title)
            key = f"{name}_{design}{suffix}"
            # SVG for the paper's own figures (linear model); PNG for the rest (time)
            formats = ("png", "svg") if plant == "linear" else ("png",)
            written[key] = save_figure(fig, out_dir / key, formats)
            plt.close(fig)
        if plant != "linear":
            continue
        runs = _runs(rep, design, plant)
        fig, axes = plt.subplots(len(runs), 1, figsize=(7.5, 2.4 * len(runs)), sharex=True,
                                 squeeze=False)
        for ax, run in zip(axes[:, 0], runs, strict=True):
            res = run.adaptive
            idx = _plot_index(res.t, zoom=False)
            for i in range(res.theta.shape[1]):
                line, = ax.plot(res.t[idx], res.theta_hat[idx, i], lw=1.0,
                                label=f"θ̂{i + 1}")
                ax.plot(res.t[idx], res.theta[idx, i], lw=0.8, ls=":", color=line.get_color(),
                        label=f"θ{i + 1}")
            ax.set_title(run.description, fontsize=9)
            ax.grid(alpha=0.3)
        axes[0, 0].legend(fontsize=7, ncol=6)
        axes[-1, 0].set_xlabel("time [s]")
        fig.suptitle(f"Adaptive estimate θ̂ (law 17) and true θ ({label})", fontsize=11)
        _fixed_layout(fig)
        key = f"theta_hat_{design}"
        written[key] = save_figure(fig, out_dir / key, ("png",))
        plt.close(fig)
    if rep.saturation is not None:
        from .saturation_plots import save_saturation_figures

        for key, path in save_saturation_figures(rep.saturation, out_dir).items():
            written[f"saturation_{key}"] = [Path(path)]
    if rep.sample_rates is not None:
        from .sampled_plots import plot_certified_gamma_vs_rate

        fig = plot_certified_gamma_vs_rate(
            rep.sample_rates, title="Sampled-data certificate: γ_h against the sample rate")
        written["sampled_gamma"] = save_figure(fig, out_dir / "sampled_gamma", ("png",))
    if rep.chain is not None:
        from .plant_plots import save_plant_figures

        for key, path in save_plant_figures(rep.chain, out_dir).items():
            written[f"plant_{key}"] = [Path(path)]
    return written
