"""The γ_h-against-rate figure and the rate-limit record (no SDP: hand-built data)."""

from __future__ import annotations

import numpy as np
import pytest

from adaptive_hinf import ParameterError
from adaptive_hinf.report.sampled_plots import plot_certified_gamma_vs_rate
from adaptive_hinf.synthesis import SampleRateLimits


def _limits(name: str, h1: float, h2: float) -> SampleRateLimits:
    rates = np.array([1000.0, 100.0, 50.0])
    return SampleRateLimits(
        name=name, h_certified=h1, gamma_at_h_certified=2.6, h_unstable=h2, rates_hz=rates,
        gamma=np.array([2.54, 2.55, np.nan]), status=("optimal", "optimal", "infeasible"),
        frozen_radius=np.array([0.99, 0.98, 1.4]), gamma_continuous=2.535)


def test_rate_limits_record():
    r = _limits("a", 0.0125, 0.017)
    assert r.rate_certified_hz == pytest.approx(80.0)
    assert r.rate_unstable_hz == pytest.approx(1 / 0.017)
    assert r.gap == pytest.approx(0.017 / 0.0125)
    d = r.as_dict()
    assert d["gamma"][2] != d["gamma"][2]  # nan kept
    assert d["status"] == ["optimal", "optimal", "infeasible"]


def test_plot_draws_one_curve_per_design():
    fig = plot_certified_gamma_vs_rate([_limits("a", 0.0125, 0.017),
                                        _limits("b", 0.008, 0.0138)], title="t")
    (ax,) = fig.axes
    assert ax.get_xscale() == "log"
    curves = [ln for ln in ax.get_lines() if ln.get_marker() == "o"]
    assert len(curves) == 2
    np.testing.assert_allclose(curves[0].get_xdata(), [1000.0, 100.0, 50.0])


def test_plot_rejects_empty_input():
    with pytest.raises(ParameterError):
        plot_certified_gamma_vs_rate([])
