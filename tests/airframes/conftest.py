"""The airframes of issue 17, from their raw data (shared by the tests and the docs table).

Quadrotor yaw: :func:`adaptive_hinf.plants.quadrotor_yaw.quadrotor_yaw` (rotorpy's
Hummingbird at hover, its one home, shared with the rotorpy flights). Servo:
``G = 10/(s(0.1 s + 1))``, gain ±30 %. Navion pitch: :func:`navion_pitch`. The helicopter's
yaw-rate model identified from its ULog: :func:`identified_helicopter_yaw`. The paper's
helicopter with its tail servo as a state: :func:`helicopter_tail_servo` (the plant
``examples/gallery/plot_helicopter_tail_servo.py`` builds inline, to stay a standalone
script).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from adaptive_hinf.models import (
    Ellipsoid,
    PerformanceWeights,
    UncertainAffineSystem,
    affine_model_from_ranges,
)
from adaptive_hinf.models.parameter_ranges import RangeModel
from adaptive_hinf.plants.quadrotor_yaw import quadrotor_yaw

__all__ = ["HELICOPTER_LOG", "NAVION", "NAVION_RANGES", "helicopter_tail_servo",
           "identified_helicopter_yaw", "navion_pitch", "quadrotor_yaw", "servo"]


def servo():
    """``(plant, ellipsoid, weights)``: ``ÿ = -10 ẏ + 100 (1 + 0.3 θ) u``, ``|θ| <= 1``."""
    plant = UncertainAffineSystem([[0, 1], [0, -10]], [np.zeros((2, 2))], [[0], [100]],
                                  [[0], [1]], [[1, 0]], B=[np.array([[0], [30.0]])])
    w = PerformanceWeights([[1, 0, 0], [0, 1, 0], [0, 0, 0.1], [0, 0, 0]],
                           [[0], [0], [0], [0.1]])
    return plant, Ellipsoid([1.0]), w


#: Navion (general-aviation airplane) longitudinal derivatives at sea level, u0 = 176 ft/s:
#: Nelson, *Flight Stability and Automatic Control*, 2nd ed. (McGraw-Hill, 1998), the
#: Navion data of ch. 4 and appendix B. Z in ft/s² (per rad), M in 1/s² (M_q, M_α̇ in 1/s).
NAVION = {"u0": 176.0, "z_alpha": -355.42, "z_de": -28.15, "m_alpha": -8.80,
          "m_alphadot": -0.97, "m_q": -2.05, "m_de": -11.87}
#: Relative ranges of the four uncertain derivatives (flight condition, centre of gravity,
#: elevator effectiveness); M_α̇, Z_δe and u0 held at their nominal values.
NAVION_RANGES: dict[str, tuple[float, float]] = {
    "z_alpha": (0.8, 1.2), "m_alpha": (0.7, 1.3), "m_q": (0.8, 1.2), "m_de": (0.75, 1.25)}


def navion_pitch() -> tuple[RangeModel, PerformanceWeights]:
    """``(RangeModel, weights)`` of the Navion's short-period pitch-rate loop (N = 4).

    States ``[α, q]`` (rad, rad/s), input the elevator ``δe`` (rad), the disturbance a
    pitching acceleration, the tracked output ``q``:
    ``α̇ = (Z_α/u0) α + q + (Z_δe/u0) δe``,
    ``q̇ = (M_α + M_α̇ Z_α/u0) α + (M_q + M_α̇) q + (M_δe + M_α̇ Z_δe/u0) δe + w``.
    The entries are affine in the four derivatives, so the model has N = 4 parameters and
    no approximation error. Weights: ``[∫e, α, q] → (4, 1, 1)`` and ``1·δe``.
    """
    n = NAVION

    def model(z_alpha: float, m_alpha: float, m_q: float, m_de: float):
        za, ma = n["z_alpha"] * z_alpha, n["m_alpha"] * m_alpha
        mq, md = n["m_q"] * m_q, n["m_de"] * m_de
        a = [[za / n["u0"], 1.0], [ma + n["m_alphadot"] * za / n["u0"], mq + n["m_alphadot"]]]
        b = [[n["z_de"] / n["u0"]], [md + n["m_alphadot"] * n["z_de"] / n["u0"]]]
        return a, b, [[0.0], [1.0]]

    rm = affine_model_from_ranges(model, dict(NAVION_RANGES), [[0.0, 1.0]])
    c = np.zeros((4, 3))
    c[:3, :3] = np.diag([4.0, 1.0, 1.0])
    d = np.zeros((4, 1))
    d[-1, 0] = 1.0
    return rm, PerformanceWeights(c, d)


#: The worked example of docs/identification.md (tests/data/README.md).
HELICOPTER_LOG = Path(__file__).resolve().parents[1] / "data" / "helicopter_yaw_flight.ulg"


def identified_helicopter_yaw():
    """``(plant, ellipsoid)``: the yaw-rate model ``r[k] = a r[k-1] + b u[k-2] + c``
    identified from the shipped helicopter ULog with the settings of the documented
    command (``--px4-yaw --dt 0.005 --flag armed=2 --holdout 0.3``, volume, 1.2 γ*), as
    the plant the ``design`` command reads (forward Euler at 5 ms, N = 2: ``a``, ``b``)."""
    from adaptive_hinf.identification import (
        PX4_YAW_FIELDS,
        LogIdentificationSpec,
        RegressionModel,
        identify_from_log,
    )

    model = RegressionModel.parse("r", ["r[k-1]", "u[k-2]", "1"], names=["a", "b", "c"])
    spec = LogIdentificationSpec.from_options(model, {
        "signals": dict(PX4_YAW_FIELDS), "dt": 0.005, "hold": ["u", "armed", "landed"],
        "flag": "armed", "flag_value": 2, "holdout": 0.3, "states": ["r"], "inputs": ["u"]})
    li = identify_from_log(HELICOPTER_LOG, spec)
    assert li.plant is not None
    return li.plant.system, li.plant.ellipsoid


#: Bandwidth of the tail servo ``θ̇_tr = ω_s (θ_cmd − θ_tr)`` (rad/s), a hobby servo's.
TAIL_SERVO_OMEGA = 20.0


def helicopter_tail_servo() -> tuple[UncertainAffineSystem, Ellipsoid, PerformanceWeights]:
    """``(plant, ellipsoid, weights)``: the paper's yaw model (eq 7) with the tail servo as a
    third state, the uncertain input gain ``72.32 (1 + θ3)`` moved into ``A`` (the entry from
    ``θ_tr`` to ``ṙ``); Σ of the paper; weights ``[∫e, φ, r, θ_tr] → (4, 1, 1, 0.1)``, ``D = 1``.
    """
    from adaptive_hinf.models import augment_with_integrator
    from adaptive_hinf.plants import paper_yaw_ellipsoid
    from adaptive_hinf.workflows import tracking_weights

    ws = TAIL_SERVO_OMEGA
    a0 = np.array([[0.0, 1.0, 0.0], [-3.33, -1.38, 72.32], [0.0, 0.0, -ws]])
    a = np.zeros((3, 3, 3))
    a[0, 1, 0], a[1, 1, 1], a[2, 1, 2] = -3.33, -1.38, 72.32  # δk5, δk1, δgain
    plant = UncertainAffineSystem(a0, a, [[0.0], [0.0], [ws]], [[0.0], [1.0], [0.0]],
                                  [[1.0, 0.0, 0.0]], B=np.zeros((3, 3, 1)))
    weights = tracking_weights(augment_with_integrator(plant), state=[4.0, 1.0, 1.0, 0.1],
                               input=1.0)
    return plant, paper_yaw_ellipsoid(), weights
