"""The compiled back-end's signal tables: what it reads from the samples equals what the
straightforward formulas give on the assembled table, bit for bit.

Oracles: ``np.hstack`` of the three :meth:`Signal.sample` arrays for the table's rows;
:func:`running_scale` on the table's own grid rows (``r`` and ``ω`` as they sit in the
table) for the divergence scale; the elementwise ``sqrt(Σ_i (Σ_j θ_j Σ⁻¹_ij)²)`` on the
table's ``θ`` columns for the radius (and ``Ellipsoid.normalized_radius``, a linear solve,
to 1e-12). Tolerance 0 wherever the same operations run in the same order.
"""

from __future__ import annotations

import numpy as np
import pytest

from adaptive_hinf import Ellipsoid
from adaptive_hinf.simulation import Scenario, Signal, ellipsoid_trajectory, pulse_signal
from adaptive_hinf.simulation._numba_backend import _grid_magnitude, _radius
from adaptive_hinf.simulation._run import signal_block, signal_parts
from adaptive_hinf.simulation.engine import running_scale

ELL = Ellipsoid([0.5, 0.3, 0.2])
N_SLOT = 2


def _times() -> np.ndarray:
    t = np.arange(0, 2001, dtype=np.float64) * 1e-3
    slots = np.stack([t[:-1], t[:-1] + 0.5e-3], axis=1)
    return np.concatenate([slots.ravel(), t[-1:]])


def _scenarios() -> list[Scenario]:
    reference = Signal.from_callable(lambda t: np.stack([20.0 * np.cos(3.0 * t)], axis=1),
                                     size=1, vectorized=True)
    return [
        Scenario(2.0, reference, disturbance=pulse_signal(-7.0, 0.5, 1.25),
                 theta=ellipsoid_trajectory(ELL, radius=0.97), ellipsoid=ELL),
        Scenario(2.0, 3.0, disturbance=None, theta=None, ellipsoid=ELL),  # zero ω and θ
        Scenario(2.0, reference, disturbance=pulse_signal(40.0, 1.0, 1.5),
                 theta=ellipsoid_trajectory(ELL, radius=1.0, frequencies=[5.0, 0.1, 2.0]),
                 ellipsoid=ELL),
    ]


@pytest.mark.parametrize("index", [0, 1, 2])
def test_signal_block_is_the_three_samples_side_by_side(index: int) -> None:
    sc, times = _scenarios()[index], _times()
    expected = np.hstack([
        sc.reference.sample(times),
        np.zeros((times.shape[0], 1)) if sc.disturbance is None
        else sc.disturbance.sample(times),
        np.zeros((times.shape[0], 3)) if sc.theta is None else sc.theta.sample(times)])
    out = np.full((times.shape[0], 5), np.nan)
    np.testing.assert_array_equal(signal_block(sc, times, (1, 1, 3), out=out), expected)
    np.testing.assert_array_equal(signal_block(sc, times, (1, 1, 3)), expected)


def test_grid_magnitude_and_radius_from_the_samples_equal_the_table_formulas() -> None:
    scenarios, times = _scenarios(), _times()
    table = np.stack([signal_block(sc, times, (1, 1, 3)) for sc in scenarios])
    on_grid = table[:, ::N_SLOT]
    magnitude = np.empty((len(scenarios), on_grid.shape[1], 1))
    inverse = np.linalg.inv(ELL.sigma)
    previous = np.array([1.0, 2.5, 1.0])
    for b, sc in enumerate(scenarios):
        parts = signal_parts(sc, times)
        _grid_magnitude(parts[:2], N_SLOT, magnitude[b, :, 0])
        theta = table[b, :, 2:] if parts[2] is None else parts[2]
        got = _radius(sc, times, theta, {})
        th = table[b, :, 2:]
        r2 = np.zeros(th.shape[0])
        for i in range(3):
            v = th[:, 0] * inverse[i, 0]
            for j in range(1, 3):
                v = v + th[:, j] * inverse[i, j]
            r2 += v * v
        assert got == float(np.max(np.sqrt(r2)))  # bit for bit
        assert got == pytest.approx(max(ELL.normalized_radius(row) for row in th), abs=1e-12)
    np.testing.assert_array_equal(running_scale(previous, magnitude),
                                  running_scale(previous, on_grid[:, :, :2]))
