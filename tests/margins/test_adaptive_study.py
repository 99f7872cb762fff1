"""The adaptive-versus-fixed study (workflows/adaptive_study.py, report/study_plots.py).

Oracles: orderings that hold by construction of the LMIs (each design's feasible set contains
the next one's), Theorem 1's bound on the empirical L2 gain (zero initial state), the loss of
controllability when the input gain reaches zero, and the definition of the crossover on
hand-built rows.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from adaptive_hinf import ParameterError
from adaptive_hinf.plants import paper_yaw_system
from adaptive_hinf.workflows.adaptive_study import (
    AdaptiveStudy,
    AdaptiveStudySettings,
    FeasibilityLimit,
    StudyRow,
    UncertaintyStructure,
    adaptive_study,
    restrict_parameters,
)

RTOL = 1e-6  # solver-to-certificate slack on orderings of certified γ


@pytest.fixture(scope="module")
def small_study():
    settings = AdaptiveStudySettings(
        alphas=(1.0, 4.0), structures=(UncertaintyStructure("input gain", (2,)),),
        n_constant=1, t_final=5.0, limit_alpha_max=16.0, limit_rtol=1e-2)
    return adaptive_study(settings=settings)


@pytest.mark.kernel  # runs the compiled simulation kernel (tests/conftest.py)
def test_certified_levels_are_ordered(small_study):
    """By construction: a fixed robust gain is a co-design point with K_i = 0, and Step 2
    on the Step 1 K0 is a co-design with K0 fixed; K_i = 0 is a Step 2 point; likewise
    with the same bound on K0."""
    for r in small_study.rows:
        assert r.gamma_codesign <= r.gamma_fixed * (1 + RTOL)
        assert r.gamma_codesign <= r.gamma_step12 * (1 + RTOL)
        assert r.gamma_step12 <= r.gamma_k0_alone * (1 + RTOL)
        # the same K0 bound on both: the bounded fixed gain is a bounded co-design point,
        # and a bound can only raise the level
        assert r.gamma_codesign_bounded <= r.gamma_fixed_bounded * (1 + RTOL)
        assert r.gamma_fixed <= r.gamma_fixed_bounded * (1 + RTOL)


def test_empirical_gains_respect_the_certificates(small_study):
    """Theorem 1: from a zero initial state ‖z‖₂ <= γ‖ω_a‖₂ for every θ(t) in Δ."""
    for r in small_study.rows:
        assert np.isfinite(r.empirical_fixed) and np.isfinite(r.empirical_step12)
        assert r.empirical_fixed <= r.gamma_fixed_bounded
        assert r.empirical_step12 <= r.gamma_step12
        assert r.empirical_codesign <= r.gamma_codesign_bounded


def test_input_gain_limit_is_below_the_loss_of_control(small_study):
    """Derivation: with Σ = 0.2α on the relative input gain, α = 5 puts a corner at
    B(θ) = 0, where the integrator cannot be stabilised: every limit is below 5; the grid
    found all designs feasible at α = 4, so every limit is at least 4."""
    lim = small_study.limit("input gain")
    for value in (lim.alpha_fixed, lim.alpha_step12, lim.alpha_codesign):
        assert 4.0 <= value < 5.0
    assert lim.capped == ()
    assert lim.alpha_fixed <= lim.alpha_codesign * (1 + 1e-2)


def _row(alpha, fixed, codesign):
    nan = math.nan
    return StudyRow("s", alpha, fixed, nan, nan, codesign, nan, nan, nan)


@pytest.mark.parametrize(("fixed", "codesign", "limits", "expected"), [
    ((2.0, 2.0, 2.0), (2.0, 1.9, 1.5), (3.0, 3.0), 2.0),       # pays from α = 2 on
    ((2.0, 2.0, 2.0), (1.5, 2.0, 1.5), (3.0, 3.0), 3.0),       # must pay at every larger α
    ((2.0, 2.0, math.inf), (2.0, 2.0, 2.5), (2.5, 3.5), 3.0),  # only adaptive feasible at 3
    ((2.0, 2.0, 2.0), (2.0, 2.0, 2.0), (3.0, 4.0), 3.0),       # the feasibility gap
    ((2.0, 2.0, 2.0), (2.0, 2.0, 2.0), (3.0, 3.0), math.nan),  # never
])
def test_crossover_definition(fixed, codesign, limits, expected):
    """Oracle: the definition in AdaptiveStudy.crossover, on hand-built rows."""
    rows = tuple(_row(a, f, c) for a, f, c in zip((1.0, 2.0, 3.0), fixed, codesign,
                                                    strict=True))
    study = AdaptiveStudy(rows, (FeasibilityLimit("s", limits[0], limits[0], limits[1]),),
                          AdaptiveStudySettings(pays_rtol=0.01, limit_rtol=1e-3))
    got = study.crossover("s")
    assert (math.isnan(got) and math.isnan(expected)) or got == expected


def test_restrict_parameters_keeps_the_chosen_directions():
    """Oracle: the full plant's direction matrices, copied."""
    full = paper_yaw_system()
    sub = restrict_parameters(full, (2, 0))
    np.testing.assert_array_equal(sub.A, full.A[[2, 0]])
    np.testing.assert_array_equal(sub.B, full.B[[2, 0]])
    assert sub.parameter_names == ("dgain", "dk5")
    with pytest.raises(ParameterError):
        restrict_parameters(full, (0, 0))
    with pytest.raises(ParameterError):
        AdaptiveStudySettings(alphas=())


def test_tables_and_figure(small_study, tmp_path):
    """The writer produces the Markdown tables (one row per case) and a PNG."""
    pytest.importorskip("matplotlib")
    from adaptive_hinf.report.study_plots import write_adaptive_study

    paths = write_adaptive_study(small_study, tmp_path)
    text = paths["markdown"].read_text(encoding="utf-8")
    assert text.count("| input gain |") == len(small_study.rows) + 1  # + the limits row
    assert paths["figure"].stat().st_size > 1000
