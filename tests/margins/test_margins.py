"""Robustness margins (synthesis/margins.py).

Oracles: the certificate re-run independently at the bracket ends; orderings that hold by
construction (a kept X is a feasible point of the re-solve, the design's gains are a feasible
point of the redesign); closed-form statuses of constructed problems; python-control's H∞
norm, ``disk_margins`` and ``stability_margins``; block-diagonal decoupling.
"""

from __future__ import annotations

import numpy as np
import pytest

from adaptive_hinf import (
    Ellipsoid,
    ParameterError,
    PerformanceWeights,
    UncertainAffineSystem,
    augment_with_integrator,
    certify_variable_gains,
    evaluate_variable_gains,
)
from adaptive_hinf.synthesis import (
    MarginStatus,
    UncertaintyMarginOptions,
    closed_loop_matrices,
    loop_margins,
    peak_frequency,
    uncertainty_scale_margin,
    worst_frozen_pair,
)

RTOL = 1e-2  # bracket width of the searches in these tests


@pytest.fixture(scope="module")
def published(paper_problem, published_gains):
    aug, ell, w = paper_problem
    K0, K = published_gains
    return evaluate_variable_gains(aug, ell, w, K0, K)


@pytest.fixture(scope="module")
def margins_three_ways(published):
    opts = UncertaintyMarginOptions(rtol=RTOL)
    return {
        "fixed": uncertainty_scale_margin(
            published, options=UncertaintyMarginOptions(rtol=RTOL, x_policy="fixed")),
        "resolve": uncertainty_scale_margin(published, options=opts),
        "redesign": uncertainty_scale_margin(
            published, options=UncertaintyMarginOptions(rtol=RTOL, redesign=True)),
    }


def test_fixed_x_bracket_is_confirmed_by_the_certificate(published, margins_three_ways):
    """Oracle: certify_variable_gains re-run at α (passes), at α/2 (passes: monotone) and at
    the upper end of the bracket (fails); bracket width <= rtol."""
    m = margins_three_ways["fixed"]
    assert m.status is MarginStatus.FOUND
    assert m.alpha_upper / m.alpha - 1 <= RTOL
    d = published

    def passes(alpha):
        return certify_variable_gains(d.aug, Ellipsoid(alpha * d.ellipsoid.sigma), d.weights,
                                      d.K0, d.K, d.X).success

    assert passes(m.alpha) and passes(0.5 * m.alpha) and not passes(m.alpha_upper)


def test_the_three_scales_are_ordered(margins_three_ways):
    """Oracle (by construction): α*(X kept) <= α*(X re-solved) <= α*(redesign), each up to the
    bracket width, since the kept X is feasible for the re-solve and the design's K_i for the
    redesign."""
    a = {k: v.alpha for k, v in margins_three_ways.items()}
    assert all(v.status is MarginStatus.FOUND for v in margins_three_ways.values())
    assert a["fixed"] <= a["resolve"] * (1 + RTOL)
    assert a["resolve"] <= a["redesign"] * (1 + RTOL)
    assert a["fixed"] > 1.0  # the published design passes at its own Σ, with room


def test_resolved_scale_is_below_the_frozen_stability_limit(published, margins_three_ways):
    """Oracle: LMI (16) needs every frozen corner system Hurwitz, so at α* all LMI-16 corner
    loops are stable (eigenvalues, NumPy)."""
    d = published
    m = margins_three_ways["resolve"]
    scaled = d.ellipsoid.bounding_box().half_widths * m.alpha
    for th in (scaled, -scaled, scaled * [1, -1, 1], scaled * [-1, 1, -1]):
        for thh in (scaled, -scaled):
            a = closed_loop_matrices(d.aug, d.weights, d.K0, d.K, th, thh, form="lmi16")[0]
            assert np.linalg.eigvals(a).real.max() < 0


def test_percent_bounds_are_the_scaled_box(margins_three_ways):
    """Oracle: α* · Σ's box half widths, in per cent, with the plant's parameter names."""
    m = margins_three_ways["resolve"]
    pb = m.percent_bounds
    assert list(pb) == ["dk5", "dk1", "dgain"]
    np.testing.assert_allclose(list(pb.values()), 100 * m.alpha * np.array([0.5, 0.3, 0.2]),
                               rtol=1e-12)


def _certain_plant_uncertain_disturbance():
    return UncertainAffineSystem(A0=[[-1.0]], A=[[[0.0]]], B0=[[1.0]], Bw0=[[1.0]],
                                 Bw=[[[1.0]]], C1=[[1.0]])


def test_unbounded_when_only_the_disturbance_gain_is_uncertain():
    """Derivation: with only B_ω uncertain, stability does not depend on θ and LMI (16) is
    feasible for every scale (γ grows with |θ|, stays finite): status UNBOUNDED."""
    plant = _certain_plant_uncertain_disturbance()
    aug = augment_with_integrator(plant)
    w = PerformanceWeights(C=np.eye(2), D=[[0.0], [0.0]])
    d = evaluate_variable_gains(aug, Ellipsoid([0.5]), w, [[1.0, -2.0]], [[[0.0, 0.0]]])
    assert d.success
    m = uncertainty_scale_margin(d, options=UncertaintyMarginOptions(alpha_max=8.0, rtol=0.1))
    assert m.status is MarginStatus.UNBOUNDED and m.alpha >= 8.0


def test_not_certified_below_the_nominal_level(published):
    """Derivation: γ(α) >= the nominal loop's H∞ norm for every α, so a cap below it fails at
    every scale: status NOT_CERTIFIED."""
    cap = 0.9 * published.certificate.nominal.hinf_norm
    m = uncertainty_scale_margin(published, options=UncertaintyMarginOptions(
        x_policy="fixed", gamma_max=cap, alpha_min=0.25))
    assert m.status is MarginStatus.NOT_CERTIFIED and np.isnan(m.alpha)
    assert "alpha_min" in m.message


def test_options_are_validated():
    with pytest.raises(ParameterError):
        UncertaintyMarginOptions(x_policy="other")  # type: ignore[arg-type]
    with pytest.raises(ParameterError):
        UncertaintyMarginOptions(redesign=True, x_policy="fixed")
    with pytest.raises(ParameterError):
        UncertaintyMarginOptions(alpha_min=2.0)


# --------------------------------------------------------------------- worst frozen pair
def test_worst_lmi16_pair_is_the_certificates(published, pc_hinf):
    """Oracle: certificate.frozen_hinf (batched, same corner order) and python-control's norm
    of the worst pair; σ_max at the peak frequency equals the norm (rtol 1e-6)."""
    d = published
    wp = worst_frozen_pair(d, form="lmi16")
    np.testing.assert_allclose(wp.gains, d.certificate.frozen_hinf, rtol=1e-9)
    assert wp.gain <= d.gamma * (1 + 1e-6)
    a, b, c, dd = closed_loop_matrices(d.aug, d.weights, d.K0, d.K, wp.theta, wp.theta_hat,
                                       form="lmi16")
    q = d.weights.n_outputs
    assert pc_hinf(a, b, c[:q], dd[:q]) == pytest.approx(wp.gain, rel=1e-6)
    g = c[:q] @ np.linalg.solve(1j * wp.frequency * np.eye(3) - a, b) + dd[:q]
    assert np.linalg.norm(g, 2) == pytest.approx(wp.gain, rel=1e-6)


def test_peak_frequency_of_a_resonance():
    """Oracle: |1/(s² + 2ζω_n s + ω_n²)| peaks at ω_n sqrt(1 - 2ζ²) with value
    1/(2ζ sqrt(1 - ζ²) ω_n²)."""
    wn, z = 7.0, 0.05
    A = np.array([[0.0, 1.0], [-wn**2, -2 * z * wn]])
    w, v = peak_frequency(A, np.array([[0.0], [1.0]]), np.array([[1.0, 0.0]]), np.zeros((1, 1)))
    assert w == pytest.approx(wn * np.sqrt(1 - 2 * z**2), rel=1e-6)
    assert v == pytest.approx(1 / (2 * z * np.sqrt(1 - z**2) * wn**2), rel=1e-9)


# --------------------------------------------------------------------- loop margins
def test_disk_margin_against_python_control(published):
    """Oracle: python-control's disk_margins on a dense grid (a minimum over grid points, so
    >= the exact margin, and within 1e-4 of it near the peak); the disk-based gain and phase
    margins bound the classical ones (stability_margins) from below."""
    control = pytest.importorskip("control")
    lm = loop_margins(published)
    assert lm.status is MarginStatus.FOUND
    aug, K0 = published.aug, published.K0
    L = control.ss(aug.A0, aug.B0, -K0, 0)
    grid = np.linspace(0.5, 2.0, 20001) * lm.disk_frequency
    dm, dgm_db, dpm = control.disk_margins(L, grid)
    assert dm >= lm.disk_margin * (1 - 1e-9)
    assert dm == pytest.approx(lm.disk_margin, rel=1e-4)
    assert dpm == pytest.approx(lm.disk_phase_margin, rel=1e-4)
    assert 20 * np.log10(lm.disk_gain_margin[1]) == pytest.approx(dgm_db, rel=1e-3)
    gm, pm, *_ = control.stability_margins(L)
    assert lm.phase_margin[0] == pytest.approx(pm, rel=1e-9)
    assert lm.disk_phase_margin <= pm
    assert lm.disk_gain_margin[1] <= gm


def test_two_decoupled_loops_have_the_siso_margins():
    """Oracle: a block-diagonal loop of two identical SISO loops has the SISO disk margin
    (S is block diagonal) and the SISO loop-at-a-time margins in each channel."""
    pytest.importorskip("control")
    one = dict(A0=[[0.0, 1.0], [-2.0, -0.5]], B0=[[0.0], [1.0]], Bw0=[[0.0], [1.0]],
               C1=[[1.0, 0.0]])
    z2, z1 = np.zeros((2, 2)), np.zeros((2, 1))
    two = UncertainAffineSystem(
        A0=np.block([[np.array(one["A0"]), z2], [z2, np.array(one["A0"])]]),
        A=[np.zeros((4, 4))], B0=np.block([[np.array(one["B0"]), z1], [z1, np.array(one["B0"])]]),
        Bw0=np.block([[np.array(one["Bw0"]), z1], [z1, np.array(one["Bw0"])]]),
        C1=np.block([[np.array(one["C1"]), np.zeros((1, 2))], [np.zeros((1, 2)),
                                                                np.array(one["C1"])]]))
    k1 = np.array([[2.0, -3.0, -1.5]])  # acts on [ξ, q, v]
    siso = UncertainAffineSystem(A=[np.zeros((2, 2))], **one)
    # augmented state of the 2-channel plant: [ξ1, ξ2, q1, v1, q2, v2]
    k2 = np.zeros((2, 6))
    k2[0, [0, 2, 3]] = k1[0]
    k2[1, [1, 4, 5]] = k1[0]
    designs = []
    for plant, k0 in ((siso, k1), (two, k2)):
        aug = augment_with_integrator(plant)
        nb = aug.n_states
        w = PerformanceWeights(C=np.eye(nb), D=np.zeros((nb, aug.n_inputs)))
        designs.append(evaluate_variable_gains(aug, Ellipsoid([0.1]), w, k0,
                                               np.zeros((1, aug.n_inputs, nb))))
    m1, m2 = (loop_margins(d) for d in designs)
    assert m2.disk_margin == pytest.approx(m1.disk_margin, rel=1e-8)
    np.testing.assert_allclose(m2.phase_margin, [m1.phase_margin[0]] * 2, rtol=1e-8)
    np.testing.assert_allclose(m2.gain_margin, [m1.gain_margin[0]] * 2, rtol=1e-8)


def test_unstable_frozen_loop_has_no_margins(published):
    """Derivation: θ_3 = -2 flips the sign of the input gain (B = -B0), positive feedback:
    A + BK has an eigenvalue near +107 (checked here with NumPy first)."""
    pytest.importorskip("control")
    theta = [0.0, 0.0, -2.0]
    a = closed_loop_matrices(published.aug, published.weights, published.K0, published.K,
                             theta, None)[0]
    assert np.linalg.eigvals(a).real.max() > 0
    lm = loop_margins(published, theta=theta)
    assert lm.status is MarginStatus.UNSTABLE and np.isnan(lm.disk_margin)


def test_robustness_summary_of_the_paper_designs():
    """Oracles: docs/results.md's certified γ of the published gains (2.53534, rtol 1e-5);
    each entry of the summary equals the function it collects; the Markdown table names
    every design."""
    from adaptive_hinf.report.study_plots import robustness_markdown
    from adaptive_hinf.workflows.robustness import paper_designs, paper_robustness

    designs = paper_designs()
    assert designs["published"].gamma == pytest.approx(2.53534, rel=1e-5)
    opts = UncertaintyMarginOptions(rtol=0.2)
    summaries = paper_robustness({"published": designs["published"]}, redesign=False,
                                 options=opts)
    s = summaries["published"]
    passed = [a for a, ok, _ in s.certified.evaluations if ok]
    failed = [a for a, ok, _ in s.certified.evaluations if not ok]
    assert s.certified.alpha == max(passed) and s.certified.alpha_upper == min(failed)
    assert s.certified_fixed_x.alpha <= s.certified.alpha * 1.2
    assert s.redesign is None
    np.testing.assert_array_equal(s.worst_lmi16.gains,
                                  worst_frozen_pair(designs["published"], form="lmi16").gains)
    text = robustness_markdown(summaries)
    assert "**published**" in text and "disk margin" in text and "% dgain" in text
