"""The compiled kernel's lanes: law (17) for eight runs at once gives each run the bits of
the one implementation of the law, :func:`evaluate_variable_gain_law`, whatever the other
lanes hold."""

from __future__ import annotations

import numpy as np
import pytest

from adaptive_hinf.control import AdaptiveLaw, FixedGainLaw, evaluate_variable_gain_law
from adaptive_hinf.models import augment_with_integrator
from adaptive_hinf.plants import (
    PAPER_GAINS,
    paper_yaw_ellipsoid,
    paper_yaw_system,
    paper_yaw_weights,
)
from adaptive_hinf.simulation import _kernels
from adaptive_hinf.synthesis import evaluate_variable_gains

LANES = _kernels._LANES
# The interpreted form of the lane law (what numba compiles, IEEE arithmetic, no fast-math).
LAW_LANES = _kernels._PYTHON["_law_lanes"]


def _paper_laws() -> dict[str, object]:
    aug = augment_with_integrator(paper_yaw_system())
    K0 = np.array([PAPER_GAINS["K0"]])
    K = np.array(PAPER_GAINS["K"])[:, None, :]
    d = evaluate_variable_gains(aug, paper_yaw_ellipsoid(), paper_yaw_weights(), K0, K)
    return {"fixed": FixedGainLaw(K0, n_params=3), "adaptive": AdaptiveLaw.from_design(d)}


LAWS = _paper_laws()


def _states(kind: str, nbar: int, rng: np.random.Generator) -> np.ndarray:
    """A state x̄ per lane: the common path, or some lanes off it."""
    x = rng.standard_normal((nbar, LANES)) * 10.0 ** rng.uniform(-3, 2, LANES)
    if kind == "zero":
        x[:, ::2] = 0.0
    elif kind == "tiny":
        x[:, 1::3] *= 1e-60  # ‖x̄‖² below 1e-100: the scaled attempt of the law
    elif kind == "huge":
        x[:, ::3] *= 1e60  # ‖x̄‖² above 1e100
    elif kind == "nonfinite":
        x[0, 0], x[1, 3], x[2, 5] = np.nan, np.inf, -np.inf
    return x


@pytest.mark.parametrize("name", ["fixed", "adaptive"])
@pytest.mark.parametrize("kind", ["common", "zero", "tiny", "huge", "nonfinite", "hold"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_each_lane_is_the_scalar_law_bit_for_bit(name: str, kind: str, seed: int) -> None:
    """Oracle: evaluate_variable_gain_law on the lane's own x̄ and held θ̂, exactly
    (equal bits, NaN where the law gives NaN)."""
    a = LAWS[name].law_arrays()
    G, Kall, sigma = (np.ascontiguousarray(v, dtype=np.float64) for v in (a.G, a.Kall, a.sigma))
    # "hold": a hold tolerance large enough that ‖Σg‖ <= hold·‖x̄‖² in every lane.
    hold = 1e4 if kind == "hold" else float(a.hold_factor)
    rng = np.random.default_rng(seed)
    nbar, big_n, m = Kall.shape[1], sigma.shape[0], Kall.shape[0] // (1 + sigma.shape[0])
    if not a.adaptive:
        m = Kall.shape[0]
    x = _states(kind, nbar, rng)
    prev = rng.uniform(-0.3, 0.3, (big_n, LANES))
    th, u = np.empty((big_n, LANES)), np.empty((m, LANES))
    g, sg, wk = np.empty((big_n, LANES)), np.empty((big_n, LANES)), np.empty((6, LANES))
    one = (np.empty(nbar), np.empty(big_n), np.empty(big_n), np.empty(m), np.empty(big_n),
           np.empty(big_n))
    with np.errstate(invalid="ignore", over="ignore"):
        LAW_LANES(x, prev, a.adaptive, G, Kall, sigma, hold,
                  float(a.layer_factor), th, u, g, sg, wk, *one)
    if a.adaptive:  # the case reaches the path it is named after (wk: see _law_lanes)
        off_path, kept = wk[5] != 0.0, wk[4] != 0.0
        assert off_path.any() == (kind in ("zero", "tiny", "huge", "nonfinite"))
        assert kept.any() == (kind != "common")
    for q in range(LANES):
        t1, u1 = np.empty(big_n), np.empty(m)
        with np.errstate(invalid="ignore", over="ignore"):
            evaluate_variable_gain_law(x[:, q].copy(), prev[:, q].copy(), a.adaptive, G,
                                       Kall, sigma, hold,
                                       float(a.layer_factor), t1, u1, np.empty(big_n),
                                       np.empty(big_n))
        np.testing.assert_array_equal(th[:, q], t1, err_msg=f"lane {q}, θ̂")
        np.testing.assert_array_equal(u[:, q], u1, err_msg=f"lane {q}, u")


@pytest.mark.kernel
@pytest.mark.skipif(not _kernels.have_numba(), reason="numba is not installed")
def test_a_run_has_its_bits_whatever_the_lane_count() -> None:
    """70 runs make lane groups of 64 and 6; each run alone is a group of one lane.
    Oracle: the same run alone, bit for bit (states, θ̂, every metric)."""
    from adaptive_hinf.simulation import Scenario, simulate_batch

    ell, law = paper_yaw_ellipsoid(), LAWS["adaptive"]
    rng = np.random.default_rng(20)
    weights = paper_yaw_weights()
    runs = []
    for i in range(70):
        v = rng.standard_normal(3)
        theta = ell.sigma @ (v / np.linalg.norm(v) * rng.uniform(0.0, 1.0))
        runs.append(Scenario(0.5, [20.0], disturbance=[float(rng.uniform(-5, 5))],
                             theta=theta, x0=np.zeros(2), weights=weights,
                             ellipsoid=ell, name=f"run {i}"))
    kw = {"dt": 1e-3, "record_every": 10, "backend": "numba"}
    full = simulate_batch(paper_yaw_system(), law, runs, **kw)
    for i in (0, 63, 64, 69):
        alone = simulate_batch(paper_yaw_system(), law, [runs[i]], **kw)
        np.testing.assert_array_equal(alone.xbar[0], full.xbar[i])
        np.testing.assert_array_equal(alone.theta_hat[0], full.theta_hat[i])
        for name in ("ise", "iae", "peak_input", "l2_gain"):
            np.testing.assert_array_equal(getattr(alone.metrics, name)[0],
                                          getattr(full.metrics, name)[i])
