"""Figure of the sampled-data guarantee: certified ``γ_h`` against the sample rate.

Draws the data of :func:`~adaptive_hinf.synthesis.sample_rate_limits`; computes nothing.
Returns the :class:`matplotlib.figure.Figure` it drew on (not registered with pyplot; save
it with ``fig.savefig(path)``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from .._exceptions import ParameterError

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ..synthesis.sampled_study import SampleRateLimits

__all__ = ["plot_certified_gamma_vs_rate"]


def plot_certified_gamma_vs_rate(limits: Sequence[SampleRateLimits], *, title: str = "",
                                 figure: Figure | None = None) -> Figure:
    """Certified ``γ_h`` of each design against the sample rate ``1/h`` (log axis).

    Each design is a line through its certified rates (markers; uncertified rates leave a
    gap), a dashed horizontal line at its continuous-time γ, a dotted vertical line at its
    slowest certified rate ``1/h₁`` and a shaded band below its frozen-instability rate
    ``1/h₂`` (certainly unstable there).

    Parameters
    ----------
    limits : sequence of SampleRateLimits
    title : str, optional
    figure : Figure, optional
        Drawn on if given (cleared first), else a new figure.

    Returns
    -------
    Figure
    """
    from matplotlib.figure import Figure as _Figure

    rows = list(limits)
    if not rows:
        raise ParameterError("limits must hold at least one SampleRateLimits")
    fig = figure if figure is not None else _Figure(figsize=(7.0, 4.2))
    fig.clear()
    ax = fig.add_subplot(1, 1, 1)
    lo = min(float(np.min(r.rates_hz)) for r in rows)
    for i, r in enumerate(rows):
        color = f"C{i}"
        ax.plot(r.rates_hz, r.gamma, "o-", color=color, label=f"{r.name}: certified γ_h")
        if np.isfinite(r.gamma_continuous):
            ax.axhline(r.gamma_continuous, color=color, ls="--", lw=0.8)
        if np.isfinite(r.h_certified):
            ax.axvline(r.rate_certified_hz, color=color, ls=":", lw=1.0)
        if r.rate_unstable_hz > 0:
            ax.axvspan(min(lo, r.rate_unstable_hz) * 0.9, r.rate_unstable_hz, color=color,
                       alpha=0.12, label=f"{r.name}: frozen loop unstable")
    ax.set_xscale("log")
    ax.set_xlabel("sample rate 1/h (Hz)")
    ax.set_ylabel("certified L2 gain bound γ_h")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    if title:
        ax.set_title(title)
    fig.tight_layout()
    return fig
