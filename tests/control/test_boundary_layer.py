"""The optional boundary layer of law (17): bounds, continuity, and its effect on chattering."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from adaptive_hinf import ParameterError
from adaptive_hinf.control import AdaptiveLaw, FixedGainLaw
from adaptive_hinf.models import augment_with_integrator
from adaptive_hinf.plants import PAPER_GAINS, paper_yaw_ellipsoid, paper_yaw_system
from adaptive_hinf.simulation import LinearUncertainPlant, simulate
from adaptive_hinf.workflows import paper_scenario


@pytest.fixture(scope="module")
def design(paper_problem):
    # the reproduction's own design: Step 1 at 5 % above γ_min, then Step 2
    from adaptive_hinf.synthesis import (
        NominalHinfOptions,
        nominal_hinf_lmi,
        variable_gain_synthesis,
    )

    aug, ell, w = paper_problem
    k0 = nominal_hinf_lmi(aug, w, options=NominalHinfOptions(suboptimality=0.05)).K
    d = variable_gain_synthesis(aug, ell, w, k0)
    assert d.success
    return d


def _law(beta, P=None):
    aug = augment_with_integrator(paper_yaw_system())
    K0 = np.array([PAPER_GAINS["K0"]])
    K = np.array(PAPER_GAINS["K"])[:, None, :]
    return AdaptiveLaw(aug, paper_yaw_ellipsoid(), K0, K, np.eye(3) if P is None else P,
                       boundary_layer=beta)


@given(st.lists(st.floats(-10, 10), min_size=3, max_size=3), st.floats(0.0, 0.5))
@settings(max_examples=200, deadline=None)
def test_estimate_stays_in_the_ellipsoid_and_the_cauchy_schwarz_gap_is_bounded(x, beta):
    # Oracle: the inequality of the Notes, gᵀθ* - gᵀθ̂ <= βs‖x̄‖²/4 with θ* the maximiser
    # of gᵀθ over Δ, and θ̂ ∈ Δ; where the hold rule applies (‖Σg‖ <= hold_tol·s·‖x̄‖²) the
    # held boundary point can lose up to 2‖Σg‖ <= 2·hold_tol·s·‖x̄‖².
    law = _law(beta)
    xb = np.asarray(x)
    th = law.update(xb, law.initial_memory())
    ell = paper_yaw_ellipsoid()
    assert ell.normalized_radius(th) <= 1 + 1e-12
    g = law.regressor(xb)
    best = float(np.linalg.norm(ell.sigma @ g))  # max of gᵀθ over Δ
    gap = best - float(g @ th)
    xx = float(xb @ xb)
    hold = 2 * law.hold_tol * law._scale * xx
    # round-off of the two inner products: 1e-12 relative to the size of gᵀθ
    assert gap <= beta * law._scale * xx / 4 * (1 + 1e-9) + hold + 1e-12 * (1 + best)


def test_zero_layer_is_the_paper_law():
    a, b = _law(0.0), _law(1e-300)
    x = np.array([0.3, -1.2, 0.7])
    np.testing.assert_array_equal(a.update(x, a.initial_memory()),
                                  b.update(x, b.initial_memory()))


def test_negative_layer_rejected():
    with pytest.raises(ParameterError, match="boundary_layer"):
        _law(-0.1)


@pytest.mark.kernel  # runs the compiled simulation kernel (tests/conftest.py)
def test_layer_removes_chattering_and_keeps_the_bound(design):
    # Measured (docs/results.md): with time-varying θ(t), after the transient (t > 5 s) the
    # exact law makes the yaw rate chatter with a peak-to-peak of 0.066 at dt = 1 ms and
    # 0.033 at 0.5 ms (proportional to the step: a discretisation artefact of a
    # discontinuous law); the nominal loop's yaw rate varies by 0.018 there (θ(t) itself).
    # A 1 % layer brings the adaptive loop back to that level. The L2 gain stays below γ.
    sc = paper_scenario(time_varying=True)
    plant = LinearUncertainPlant(paper_yaw_system())
    nominal = simulate(plant, FixedGainLaw(design.K0, n_params=3), sc)
    late = nominal.t > 5.0
    base = float(np.ptp(nominal.x[late, 1]))
    p2p = {}
    for beta in (0.0, 0.01):
        res = simulate(plant, AdaptiveLaw.from_design(design, boundary_layer=beta), sc)
        assert res.metrics.l2_gain <= design.gamma
        p2p[beta] = float(np.ptp(res.x[late, 1]))
    assert p2p[0.0] > 2.0 * base
    assert p2p[0.01] <= 1.1 * base
