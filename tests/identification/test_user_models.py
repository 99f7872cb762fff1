"""A model the user writes, gamma*, honest empty sets, excitation warnings, validation, plant.

Oracles: the truth of simulated data (a set at a bound the noise respects contains it), a
direct HiGHS LP over every row for gamma* (and the residuals of its minimiser, by NumPy),
hand-built lag matrices, the regression of eq (22) built by ``yaw_regression``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import linprog

from adaptive_hinf import DimensionError, NonFiniteError, ParameterError
from adaptive_hinf.identification import (
    IdentificationStatus,
    OBEOptions,
    RegressionModel,
    Term,
    identified_plant,
    identify_model,
    load_identified_plant,
    smallest_noise_bound,
    validate_prediction,
)

MODEL = RegressionModel.parse("r", ["r[k-1]", "u[k-2]", "1"], names=["a", "b", "c"])
TRUE = np.array([0.95, 0.2, 0.01])
EPS = 1e-3


def _yaw_rate_data(n: int = 2000, seed: int = 0, excite: bool = True):
    """r[k] = a r[k-1] + b u[k-2] + c + e[k], |e| <= EPS (uniform)."""
    rng = np.random.default_rng(seed)
    u = np.repeat(rng.uniform(-1, 1, n // 20 + 1), 20)[:n] if excite else np.full(n, 0.3)
    r = np.zeros(n)
    for k in range(2, n):
        r[k] = TRUE[0] * r[k - 1] + TRUE[1] * u[k - 2] + TRUE[2] + rng.uniform(-EPS, EPS)
    return {"t": 0.005 * np.arange(n), "r": r, "u": u}


# ---------------------------------------------------------------------------- the model
def test_build_matches_hand_built_lags():
    d = _yaw_rate_data(50)
    reg = MODEL.build(d)
    k = np.arange(2, 50)
    expected = np.column_stack([d["r"][k - 1], d["u"][k - 2], np.ones(k.size)])
    np.testing.assert_array_equal(reg.Phi, expected)
    np.testing.assert_array_equal(reg.y, d["r"][k])
    assert reg.dropped == 2 and reg.parameter_names == ("a", "b", "c")


def test_lags_do_not_cross_segments_and_offsets_subtract():
    d = _yaw_rate_data(40)
    first = {c: v[:20] for c, v in d.items()}
    second = {c: v[20:] for c, v in d.items()}
    model = RegressionModel.parse("r", ["r[k-1]"], offsets={"u[k-2]": 0.2})
    reg = model.build([first, second])
    assert reg.n_samples == 2 * 18 and reg.dropped == 4
    np.testing.assert_array_equal(reg.segment, np.repeat([0, 1], 18))
    np.testing.assert_allclose(reg.y[:18], first["r"][2:] - 0.2 * first["u"][:-2])


def test_parse_forms_and_errors():
    t = Term.parse("u[k-1]^2*w[k]")
    assert [(f.signal, f.lag, f.power) for f in t.factors] == [("u", 1, 2), ("w", 0, 1)]
    assert Term.parse("1").is_constant
    with pytest.raises(ParameterError, match="cannot read the regressor"):
        Term.parse("u(k-1)")
    with pytest.raises(ParameterError, match="lag >= 1"):
        RegressionModel.parse("r", ["r[k]"])
    with pytest.raises(DimensionError, match="parameter_names"):
        RegressionModel.parse("r", ["r[k-1]"], names=["a", "b"])


def test_build_errors_are_one_line():
    d = _yaw_rate_data(30)
    with pytest.raises(ParameterError, match=r"signal\(s\) 'w' not in the data; there: r, t, u"):
        RegressionModel.parse("r", ["w[k-1]"]).build(d)
    with pytest.raises(ParameterError, match="longest segment has 30"):
        RegressionModel.parse("r", ["u[k-40]"]).build(d)
    with pytest.raises(DimensionError, match="3 parameters but the data give only 2"):
        MODEL.build({c: v[:4] for c, v in d.items()})
    bad = dict(d, u=d["u"].copy())
    bad["u"][7] = np.nan
    with pytest.raises(NonFiniteError, match="'u' is not finite at sample 7"):
        MODEL.build(bad)


def test_eq22_regression_is_an_instance_of_the_model():
    """The paper's regression (lumped, eq 22) from derived columns at lag 0."""
    from adaptive_hinf.plants import yaw_identification_experiment, yaw_regression

    data = yaw_identification_experiment(duration=5.0).data
    ref = yaw_regression(data)
    h = np.diff(data.t)
    th = data.theta_tr[:-1]
    cols = {"dr": np.diff(data.r), "dphi": np.diff(data.phi), "h_th": h * th,
            "h_th2": h * th * th, "h_phibar": h * 0.5 * (data.phi[:-1] + data.phi[1:])}
    model = RegressionModel.parse("dr", ["dphi", "h_th", "h_th2", "h_phibar"],
                                  names=list(ref.parameter_names))
    reg = model.build(cols)
    np.testing.assert_array_equal(reg.Phi, ref.Phi)
    np.testing.assert_array_equal(reg.y, ref.y)


def test_continuous_form_recovers_a_first_order_system():
    """x' = -2 x + 3 u with u held: forward Euler's rows, truth inside the set at the
    estimated truncation error (the oracle: exact ZOH samples)."""
    h, n = 0.001, 3000
    rng = np.random.default_rng(3)
    u = np.repeat(rng.uniform(-1, 1, n // 100 + 1), 100)[:n]
    x = np.zeros(n)
    ad = math.exp(-2 * h)
    for k in range(1, n):
        x[k] = ad * x[k - 1] + 1.5 * (1 - ad) * u[k - 1]
    model = RegressionModel.parse("x", ["x", "u"], names=["A", "B"], form="continuous")
    reg = model.build({"t": h * np.arange(n), "x": x, "u": u})
    assert reg.discretisation_error.max() > 0
    res = identify_model(model, reg, method="exact", gamma=1e-9)
    assert res.success
    lo, hi = res.intervals.T
    assert np.all(lo <= [-2, 3]) and np.all([-2, 3] <= hi), res.intervals


# ---------------------------------------------------------------------------- gamma*
def test_smallest_noise_bound_matches_the_full_lp():
    d = _yaw_rate_data(3000, seed=1)
    reg = MODEL.build(d)
    nb = smallest_noise_bound(reg.Phi, reg.y, working_set=200)
    A = np.block([[reg.Phi, -np.ones((reg.n_samples, 1))],
                  [-reg.Phi, -np.ones((reg.n_samples, 1))]])
    full = linprog([0, 0, 0, 1], A_ub=A, b_ub=np.concatenate([reg.y, -reg.y]),
                   bounds=[(None, None)] * 3 + [(0, None)], method="highs")
    assert nb.gamma_star == pytest.approx(full.x[-1], rel=1e-7)
    resid = np.abs(reg.y - reg.Phi @ nb.theta)
    assert resid.max() == pytest.approx(nb.gamma_star, rel=1e-7)
    assert nb.gamma_star <= EPS  # the truth admits EPS


@pytest.mark.parametrize("method", ["volume", "trace", "dasgupta-huang", "exact"])
def test_below_gamma_star_every_method_reports_an_empty_set(method):
    d = _yaw_rate_data(60, seed=2)
    res = identify_model(MODEL, d, method=method, gamma_factor=0.9)
    assert res.status is IdentificationStatus.EMPTY_INTERSECTION
    assert not res.success and res.shape is None
    with pytest.raises(ParameterError, match="no set"):
        validate_prediction(res, MODEL.build(d))


@pytest.mark.parametrize("method", ["volume", "trace", "dasgupta-huang"])
def test_the_ellipsoid_alone_does_not_see_the_empty_set(method):
    """Without the data check the OBE says success at 0.9 gamma* (the issue's report):
    the check is what makes the status honest."""
    d = _yaw_rate_data(60, seed=2)
    res = identify_model(MODEL, d, method=method, gamma_factor=0.9,
                         options=OBEOptions(check_consistency=False))
    assert res.status is IdentificationStatus.SUCCESS


@pytest.mark.parametrize("method", ["volume", "trace", "dasgupta-huang", "exact"])
def test_set_at_the_true_bound_contains_the_truth(method):
    d = _yaw_rate_data(1500, seed=4)
    res = identify_model(MODEL, d, method=method, gamma=EPS * (1 + 1e-9))
    assert res.success, res.message
    assert res.gamma_star <= EPS
    lo, hi = res.intervals.T
    assert np.all(lo <= TRUE) and np.all(TRUE <= hi)
    if res.shape is not None and method != "exact":
        d_ = TRUE - res.center
        assert d_ @ np.linalg.solve(res.shape, d_) <= 1 + 1e-9


# ---------------------------------------------------------------------------- warnings
def test_unexcited_input_warns():
    d = _yaw_rate_data(800, excite=False)
    res = identify_model(MODEL, d)
    text = " ".join(res.warnings)
    assert "ill conditioned" in text or "R^2" in text
    assert "barely show the input's effect" in text


def test_excited_input_has_no_warning():
    res = identify_model(MODEL, _yaw_rate_data(2000))
    assert res.warnings == ()
    assert res.input_relevance["b"] > 2


def test_closed_loop_without_excitation_warns():
    """u = -K r exactly: the input is a function of the output's history."""
    rng = np.random.default_rng(5)
    n = 1000
    r, u = np.zeros(n), np.zeros(n)
    for k in range(2, n):
        r[k] = 0.95 * r[k - 1] + 0.2 * u[k - 2] + rng.uniform(-0.05, 0.05)
        u[k] = -0.8 * r[k]
    model = RegressionModel.parse("r", ["r[k-1]", "u[k-1]"], names=["a", "b"])
    res = identify_model(model, {"r": r, "u": u})
    assert any("closed-loop" in w for w in res.warnings)


# ---------------------------------------------------------------------------- validation
def test_validation_counts_match_a_direct_count():
    d = _yaw_rate_data(3000, seed=6)
    est = {c: v[:2000] for c, v in d.items()}
    val = MODEL.build({c: v[2000:] for c, v in d.items()})
    res = identify_model(MODEL, est, method="volume")
    chk = validate_prediction(res, val, k_sigma=1.0)
    half = np.sqrt(np.einsum("ij,jk,ik->i", val.Phi, res.shape, val.Phi)) + res.gamma
    mid = val.Phi @ res.center
    assert chk.violations == int(np.sum(np.abs(val.y - mid) > half))
    ls_mid = val.Phi @ res.least_squares
    assert chk.ls_violations == int(np.sum(np.abs(val.y - ls_mid) > res.residual_std))
    assert chk.violations == 0  # 1.2 gamma* on the same process
    assert chk.ls_violations > 0  # least squares ± 1 sigma is not a bound


# ---------------------------------------------------------------------------- plant
def test_plant_is_the_euler_map_of_the_set(tmp_path):
    d = _yaw_rate_data(2000)
    res = identify_model(MODEL, d)
    h = 0.005
    plant = identified_plant(res, states=["r"], inputs=["u"], dt=h,
                             kinematics=None)
    s = plant.system
    a, b, c = res.center
    np.testing.assert_allclose(s.A0, [[(a - 1) / h]], rtol=1e-12)
    np.testing.assert_allclose(s.B0, [[b / h]], rtol=1e-12)
    assert plant.bias == pytest.approx(c / h)
    assert plant.dropped_delay == pytest.approx(h)
    assert plant.conversion_error == pytest.approx(abs((a - 1) / h - math.log(a) / h))
    # A point on the boundary of the set maps to A(δ), B(δ) of the plant.
    np.testing.assert_allclose(plant.ellipsoid.sigma @ plant.ellipsoid.sigma,
                               res.shape[:2, :2], rtol=1e-10, atol=1e-15)
    delta = plant.ellipsoid.boundary_point()
    A, B, _ = s.at(delta)
    np.testing.assert_allclose(A, [[(a + delta[0] - 1) / h]], rtol=1e-12)
    np.testing.assert_allclose(B, [[(b + delta[1]) / h]], rtol=1e-12)
    system, ell, data = load_identified_plant(plant.save(tmp_path / "plant.json"))
    np.testing.assert_array_equal(system.A0, s.A0)
    np.testing.assert_array_equal(ell.sigma, plant.ellipsoid.sigma)
    assert data["nominal_parameters"]["c"] == pytest.approx(c)


def test_plant_errors():
    res = identify_model(MODEL, _yaw_rate_data(500))
    with pytest.raises(ParameterError, match="enters neither A nor B"):
        identified_plant(res, states=["r"], inputs=["u"], uncertain=["c"])
    with pytest.raises(ParameterError, match="neither a state"):
        identified_plant(res, states=["r"], inputs=[])
    with pytest.raises(ParameterError, match="has no equation"):
        identified_plant(res, states=["psi", "r"], inputs=["u"])


def test_identified_plant_goes_through_the_design(tmp_path):
    """identify -> plant file -> Step 1 and Step 2 of the synthesis, certified."""
    from adaptive_hinf.models import PerformanceWeights, augment_with_integrator
    from adaptive_hinf.synthesis import (
        NominalHinfOptions,
        nominal_hinf_lmi,
        variable_gain_synthesis,
    )

    res = identify_model(MODEL, _yaw_rate_data(2000))
    path = identified_plant(res, states=["psi", "r"], inputs=["u"], dt=0.005,
                            outputs=["psi"], kinematics={"psi": "r"}).save(tmp_path / "p.json")
    system, ell, _ = load_identified_plant(path)
    aug = augment_with_integrator(system)
    weights = PerformanceWeights(np.diag([4.0, 1.0, 1.0]), [[0.0], [0.0], [1.0]])
    nominal = nominal_hinf_lmi(aug, weights, options=NominalHinfOptions(suboptimality=1.5))
    assert nominal.success, nominal.message
    design = variable_gain_synthesis(aug, ell, weights, nominal.K)
    assert design.success, design.message
    assert design.certificate is not None and design.certificate.success


def test_weighted_bound_scales_gamma_star():
    """|e_k| <= gamma w_k: gamma* of the weighted residual; doubling every weight halves it
    (oracle: the definition, max |r|/w at the minimiser)."""
    reg = MODEL.build(_yaw_rate_data(800, seed=7))
    w = np.linspace(1.0, 2.0, reg.n_samples)
    one = identify_model(MODEL, reg, weights=w, method="exact")
    two = identify_model(MODEL, reg, weights=2 * w, method="exact")
    assert two.gamma_star == pytest.approx(one.gamma_star / 2, rel=1e-7)
    r = np.abs(reg.y - reg.Phi @ one.noise_bound.theta) / w
    assert r.max() == pytest.approx(one.gamma_star, rel=1e-12)
    np.testing.assert_allclose(one.intervals, two.intervals, rtol=1e-6, atol=1e-9)


def test_polytope_by_constraint_generation_matches_the_full_lp(monkeypatch):
    """Oracle: the same LPs over every row at once (HiGHS); both directions of status."""
    from adaptive_hinf.identification import ExactPolytopeIdentifier
    from adaptive_hinf.identification import _exact_polytope as ep

    reg = MODEL.build(_yaw_rate_data(6000, seed=8))
    lo, hi = [-10, -10, -1], [10, 10, 1]
    full = ExactPolytopeIdentifier(lo, hi).fit(reg.Phi, reg.y, 1.1 * EPS)
    monkeypatch.setattr(ep, "_CG_ROWS", 500)
    cg = ExactPolytopeIdentifier(lo, hi).fit(reg.Phi, reg.y, 1.1 * EPS)
    assert full.success and cg.success
    width = full.upper - full.lower
    np.testing.assert_allclose(cg.lower, full.lower, atol=1e-4 * width.min())
    np.testing.assert_allclose(cg.upper, full.upper, atol=1e-4 * width.min())
    gs = smallest_noise_bound(reg.Phi, reg.y).gamma_star
    empty = ExactPolytopeIdentifier(lo, hi).fit(reg.Phi, reg.y, 0.9 * gs)
    assert empty.status is IdentificationStatus.EMPTY_INTERSECTION


def test_eq22_path_warns_when_the_prior_decides():
    """The issue's case: noise bounds so large that the set is the prior. Oracle: the
    running intervals equal the prior ellipsoid's projections (nothing learnt)."""
    from adaptive_hinf.plants import identify_yaw_uncertainty, yaw_identification_experiment

    data = yaw_identification_experiment(duration=20.0).data
    fine = identify_yaw_uncertainty(data, noise_phi=0.05, noise_r=0.1)
    assert fine.result.success and fine.warnings == ()
    coarse = identify_yaw_uncertainty(data, noise_phi=0.5, noise_r=1.0)
    assert coarse.result.success
    assert any("prior decides" in w for w in coarse.warnings)
    assert coarse.as_dict()["warnings"] == list(coarse.warnings)
