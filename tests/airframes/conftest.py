"""The airframes of issue 17, from their raw data (shared by the tests and the docs table).

Quadrotor yaw: the Hummingbird of the rotorpy simulator, ``I_zz = 7.03e-3 kg m²``, hover
linearisation ``ṙ = a r + b u`` with ``a = -0.918 1/s`` and ``b = 0.142`` per mN m
(``b = 1e-3 / I_zz``), yaw damping ``d = -a I_zz`` held fixed; ranges ``I_zz`` -20..+25 %,
``k_m`` ±30 % (the torque per command unit scales with it), payload inertia +0..20 %;
the motor lag (5 ms) optionally as a third state. Servo: ``G = 10/(s(0.1 s + 1))``, gain ±30 %.
"""

from __future__ import annotations

import numpy as np

from adaptive_hinf.models import (
    Ellipsoid,
    PerformanceWeights,
    UncertainAffineSystem,
    affine_model_from_ranges,
)

IZZ0, A0, MOTOR_LAG = 7.03e-3, -0.918, 0.005
DAMPING = -A0 * IZZ0  # N m s


def quadrotor_yaw(*, motor_lag: bool):
    """``(RangeModel, weights)`` of the yaw loop, states ``[ψ, r]`` or ``[ψ, r, τ]``."""
    def model(izz: float, km: float, payload: float):
        inertia = IZZ0 * izz * payload
        a, b = -DAMPING / inertia, 1e-3 * km / inertia
        if motor_lag:
            return ([[0, 1, 0], [0, a, b], [0, 0, -1 / MOTOR_LAG]], [[0], [0], [1 / MOTOR_LAG]],
                    [[0], [1], [0]])
        return [[0, 1], [0, a]], [[0], [b]], [[0], [1]]

    n = 3 if motor_lag else 2
    rm = affine_model_from_ranges(model, {"izz": (0.8, 1.25), "km": (0.7, 1.3),
                                          "payload": (1.0, 1.2)}, np.eye(1, n))
    c = np.zeros((n + 2, n + 1))
    c[:3, :3] = np.diag([4.0, 1.0, 1.0])
    d = np.zeros((n + 2, 1))
    d[-1, 0] = 0.01
    return rm, PerformanceWeights(c, d)


def servo():
    """``(plant, ellipsoid, weights)``: ``ÿ = -10 ẏ + 100 (1 + 0.3 θ) u``, ``|θ| <= 1``."""
    plant = UncertainAffineSystem([[0, 1], [0, -10]], [np.zeros((2, 2))], [[0], [100]],
                                  [[0], [1]], [[1, 0]], B=[np.array([[0], [30.0]])])
    w = PerformanceWeights([[1, 0, 0], [0, 1, 0], [0, 0, 0.1], [0, 0, 0]],
                           [[0], [0], [0], [0.1]])
    return plant, Ellipsoid([1.0]), w
