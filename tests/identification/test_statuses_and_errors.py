"""Expected outcomes are statuses, bad input raises: contradictory data, NaN, a
non-positive noise bound, rank-deficient and zero regressors, bad options."""

from __future__ import annotations

import numpy as np
import pytest
from obe_helpers import METHODS, make_identifier, random_problem

from adaptive_hinf import DimensionError, NonFiniteError, ParameterError
from adaptive_hinf.identification import (
    DasguptaHuangIdentifier,
    FogelHuangIdentifier,
    IdentificationStatus,
    OBEOptions,
    SampleStatus,
)

LO, HI = -5.0 * np.ones(3), 5.0 * np.ones(3)


def _contradictory(rng, bad=25):
    _, Phi, y, g = random_problem(rng, 3, 60)
    Phi[bad] = Phi[3]
    y[bad] = y[3] + 3.0 * g[3]  # same regressor, outputs 3γ apart: no θ fits both
    return Phi, y, g


@pytest.mark.parametrize("method", METHODS)
def test_contradictory_data_is_a_status_naming_the_sample(method, rng):
    Phi, y, g = _contradictory(rng)
    res = make_identifier(method, LO, HI).fit(Phi, y, g)
    assert res.status is IdentificationStatus.EMPTY_INTERSECTION
    assert not res.success
    # The OBE set after sample 3 is larger than the exact one, so it may detect the
    # contradiction later than the polytope does, never earlier.
    assert res.failed_sample is not None and res.failed_sample >= 25
    assert f"sample {res.failed_sample}" in res.message
    assert res.sample_status[res.failed_sample] == SampleStatus.EMPTY
    assert np.all(res.sample_status[res.failed_sample + 1:] == SampleStatus.NOT_PROCESSED)
    assert np.all(np.isfinite(res.center)) and np.all(np.isfinite(res.shape))


def test_contradiction_detected_at_the_sample_with_a_thin_ellipsoid():
    # Oracle: hand computation. After θ1 ∈ [0.9, 1.1] (m=2 via two orthogonal samples
    # repeated), the sample φ=(1, 0), y=2 is at distance ≥ 0.8 from every consistent θ.
    Phi = np.array([[1.0, 0.0], [0.0, 1.0]] * 5 + [[1.0, 0.0]])
    y = np.array([1.0, 1.0] * 5 + [2.0])
    res = FogelHuangIdentifier.from_box([-5, -5], [5, 5]).fit(Phi, y, 0.1)
    assert res.status is IdentificationStatus.EMPTY_INTERSECTION
    assert res.failed_sample == 10


def test_skip_policy_goes_on_after_an_outlier(rng):
    Phi, y, g = _contradictory(rng)
    ident = FogelHuangIdentifier.from_box(LO, HI, options=OBEOptions(on_empty="skip"))
    res = ident.fit(Phi, y, g)
    assert res.status is IdentificationStatus.EMPTY_INTERSECTION
    assert not np.any(res.sample_status == SampleStatus.NOT_PROCESSED)
    assert res.n_updates > 3


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("where", ["Phi", "y", "gamma"])
def test_nan_input_raises(method, where, rng):
    _, Phi, y, g = random_problem(rng, 3, 10)
    {"Phi": Phi, "y": y, "gamma": g}[where][4] = np.nan
    with pytest.raises(NonFiniteError, match=where):
        make_identifier(method, LO, HI).fit(Phi, y, g)


@pytest.mark.parametrize("gamma", [0.0, -0.1, [0.1, 0.0, 0.1]])
def test_non_positive_noise_bound_raises(gamma):
    Phi = np.eye(3)
    with pytest.raises(ParameterError, match="noise bound"):
        FogelHuangIdentifier.from_box(LO, HI).fit(Phi, np.zeros(3), gamma)
    with pytest.raises(ParameterError, match="noise bound"):
        DasguptaHuangIdentifier.from_box(LO, HI).update(Phi[0], 0.0, float(np.min(gamma)))


@pytest.mark.parametrize("method", METHODS)
def test_rank_deficient_regressors_are_reported(method, rng):
    # Oracle: construction. φ_k ⟂ (1, -1, 0)/√2 for every k (third coordinate free).
    a, b = rng.standard_normal((2, 80))
    Phi = np.column_stack([a, a, b])
    y = Phi @ [0.3, -0.2, 0.5] + rng.uniform(-0.05, 0.05, 80)
    res = make_identifier(method, LO, HI).fit(Phi, y, 0.05)
    assert res.status is IdentificationStatus.RANK_DEFICIENT
    assert res.unexcited_directions.shape == (3, 1)
    d = res.unexcited_directions[:, 0]
    assert abs(abs(d @ np.array([1, -1, 0]) / np.sqrt(2)) - 1) < 1e-8
    assert "theta1" in res.message and "theta2" in res.message
    # The set stays sound: it contains the truth, and is wide along the null direction.
    assert res.contains([0.3, -0.2, 0.5], rtol=1e-7)
    assert res.interval_of(d)[1] - res.interval_of(d)[0] > 1.0


def test_zero_regressor_is_degenerate_unless_it_contradicts():
    ident = FogelHuangIdentifier.from_box(LO, HI)
    assert ident.update(np.zeros(3), 0.05, 0.1) is SampleStatus.DEGENERATE
    # φ = 0 and |y| > γ: the sample says v = y, which violates the bound.
    assert ident.update(np.zeros(3), 0.5, 0.1) is SampleStatus.EMPTY


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"criterion": "determinant"}, ParameterError, "criterion"),
        ({"shape": -np.eye(3)}, ParameterError, "positive definite"),
        ({"shape": np.ones((2, 2))}, DimensionError, "shape"),
        ({"parameter_names": ("a", "b")}, DimensionError, "parameter_names"),
    ],
)
def test_bad_options_raise(kwargs, error, match):
    args = {"center": np.zeros(3), "shape": np.eye(3)}
    args.update({k: v for k, v in kwargs.items() if k in args})
    opts = {k: v for k, v in kwargs.items() if k not in args}
    with pytest.raises(error, match=match):
        FogelHuangIdentifier(args["center"], args["shape"], **opts)


@pytest.mark.parametrize(
    ("settings", "match"),
    [({"on_empty": "ignore"}, "on_empty"), ({"noise_inflation": -1}, "noise_inflation"),
     ({"rank_rtol": 0.0}, "rank_rtol")],
)
def test_bad_settings_raise(settings, match):
    with pytest.raises(ParameterError, match=match):
        OBEOptions(**settings)


@pytest.mark.parametrize("alpha", [0.0, 1.0, 1.5])
def test_dasgupta_huang_alpha_range(alpha):
    with pytest.raises(ParameterError, match="alpha"):
        DasguptaHuangIdentifier(np.zeros(2), np.eye(2), alpha=alpha)


def test_no_data_status():
    res = FogelHuangIdentifier(np.zeros(2), np.eye(2)).result()
    assert res.status is IdentificationStatus.NO_DATA and res.n_samples == 0


def test_conversions_to_sigma_and_ellipsoid(rng):
    # Oracle: definitions. Σ² = shape about the centre; relative: divided by the nominal;
    # a shifted nominal gives an ellipsoid that contains the original's boundary points.
    theta, Phi, y, g = random_problem(rng, 3, 200)
    res = FogelHuangIdentifier.from_box(LO, HI).fit(Phi, y, g)
    sig = res.to_sigma()
    np.testing.assert_allclose(sig @ sig, res.shape, rtol=1e-10, atol=1e-14)
    nominal = theta + 0.5
    rel = res.to_sigma(nominal, relative=True)
    big = res.shape_about(nominal)
    np.testing.assert_allclose(rel @ rel, big / np.outer(nominal, nominal), rtol=1e-9)
    w, v = np.linalg.eigh(res.shape)
    pts = res.center + (v * np.sqrt(w)).T  # boundary points along the axes
    E = res.to_ellipsoid(nominal)
    assert all(E.contains(p - nominal, rtol=1e-9) for p in np.vstack([pts, 2 * res.center - pts]))
    L = np.array([[1.0, 1.0, 0.0]])
    lo, hi = res.interval_of(L[0])
    assert res.to_sigma(transform=L)[0, 0] == pytest.approx(0.5 * (hi - lo), rel=1e-12)
    with pytest.raises(ParameterError, match="nonzero nominal"):
        res.to_sigma(np.zeros(3), relative=True)
