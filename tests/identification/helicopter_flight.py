"""A PX4-style ULog of the project's nonlinear helicopter yaw model flown with an excitation.

The shipped file ``tests/data/helicopter_yaw_flight.ulg`` (the worked example of
docs/identification.md) is what this module writes; regenerate it with::

    python tests/identification/helicopter_flight.py tests/data/helicopter_yaw_flight.ulg

The plant is :func:`adaptive_hinf.plants.small_electric_yaw_model` (eq (1): the
blade-element tail-rotor thrust ``T_tr(θ_tr)``, nonlinear in the pitch, the main-rotor
torque at its held collective, the damping ``b1 r`` and the arm's stiffness ``b2 φ``).
Between two controller samples the pitch is held, and with it held eq (1) is linear in
``x = [φ, r]`` with a constant forcing, so each step is the exact zero-order-hold solution
(``expm`` of the augmented matrix); :func:`simulate` is checked against ``solve_ivp``.

The vehicle is flown like a PX4 helicopter in a yaw-identification manoeuvre, at 200 Hz
(``H = 5 ms``): a heading loop (P) gives a rate setpoint, a rate loop (PI) the normalised
yaw torque command ``u`` (``vehicle_torque_setpoint.xyz[2]``), to which a ±0.05 PRBS
(:func:`adaptive_hinf.plants.prbs`, 40 ms bits) is added; the tail servo is mapped
``θ_tr = 0.15 + 0.1 u`` rad (assumed; the trim is 0.1659 rad, so the rate loop's integral
carries a bias) and applies the command one sample late. The heading setpoint steps every
3 s. The gyro (``vehicle_angular_velocity.xyz[2]``) has a uniform noise ``|n| <= 2e-3``
rad/s, the heading (``vehicle_attitude.q``, at 100 Hz) ``|n| <= 1e-3`` rad; both are stored as
float32 as PX4 logs them. The first ``DISARMED_S`` seconds are disarmed on the ground
(``vehicle_status.arming_state`` 1, ``vehicle_land_detected.landed``, rotors stopped,
``u = 0``); then armed (2).

No parameter of the yaw-rate model ``r[k] = a r[k-1] + b u[k-2] + c`` is "true" here: the
plant is not in the model class (the stiffness ``b2 φ``, the curvature of ``T_tr``), which is
the point of the example. :func:`linearised_rate_model` gives the linearisation at trim
(without the stiffness) for comparison.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
from scipy.linalg import expm
from ulog_writer import write_ulog

from adaptive_hinf.plants import prbs, small_electric_yaw_model

H = 0.005  # controller and log period, s
DURATION, DISARMED_S = 25.0, 3.0
THETA0, SPAN = 0.15, 0.1  # tail pitch θ_tr = THETA0 + SPAN·u, rad
KP_HEADING, KP_RATE, KI_RATE = 3.0, 0.5, 2.0
EXCITATION, BIT = 0.05, 0.04
NOISE_R, NOISE_PSI = 2e-3, 1e-3
SEED = 18


def _tail_pitch(u: float) -> float:
    return THETA0 + SPAN * float(np.clip(u, -1.0, 1.0))


def simulate(seed: int = SEED) -> dict[str, np.ndarray]:
    """Signals on the 5 ms grid: ``t``, true ``phi`` and ``r``, measured ``r_meas`` and
    ``psi_meas``, the command ``u``, the applied pitch ``theta_tr``, ``armed`` (1/2)."""
    rng = np.random.default_rng(seed)
    model = small_electric_yaw_model()
    n = round(DURATION / H) + 1
    t = np.arange(n) * H
    armed = np.where(t < DISARMED_S, 1, 2).astype(np.uint8)
    a_mat = model.jacobians([0.0, 0.0], [0.0])[0]  # eq (1) is linear in x: exact
    aug = np.zeros((3, 3))
    aug[:2, :2] = a_mat
    aug[1, 2] = 1.0
    step = expm(aug * H)
    heading_sp = np.repeat(rng.uniform(-0.3, 0.3, n // 600 + 1), 600)[:n]
    excitation = prbs(t, amplitude=EXCITATION, switch_time=BIT, seed=seed)
    n_r = rng.uniform(-NOISE_R, NOISE_R, n)
    n_psi = rng.uniform(-NOISE_PSI, NOISE_PSI, n)
    x = np.zeros(2)
    phi, r = np.zeros(n), np.zeros(n)
    u, theta = np.zeros(n), np.full(n, THETA0)
    integral = 0.0
    applied = THETA0  # the pitch held over [t_k, t_{k+1})
    for k in range(n):
        phi[k], r[k] = x
        if armed[k] == 2:
            r_m, psi_m = r[k] + n_r[k], phi[k] + n_psi[k]
            rate_sp = float(np.clip(KP_HEADING * (heading_sp[k] - psi_m), -2.0, 2.0))
            err = rate_sp - r_m
            integral += KI_RATE * H * err
            u[k] = KP_RATE * err + integral + excitation[k]
            theta[k] = applied
            forcing = model.rhs([0.0, 0.0], [applied])[1]
            x = step[:2, :2] @ x + step[:2, 2] * forcing
            applied = _tail_pitch(u[k])  # from the next sample on: one-sample delay
    return {"t": t, "phi": phi, "r": r, "r_meas": r + n_r, "psi_meas": phi + n_psi,
            "u": u, "theta_tr": theta, "armed": armed}


def linearised_rate_model() -> dict[str, float]:
    """The yaw-rate model of eq (1) linearised at trim, without the stiffness ``b2 φ``,
    discretised exactly on ``H`` with the mixer's gain: ``a``, ``b`` (per unit ``u``) and
    the bias ``c = −b u_trim`` (the command ``u_trim`` holds the trim pitch)."""
    model = small_electric_yaw_model()
    trim = model.trim()
    a_mat, b_mat, _ = model.jacobians(trim.x, trim.u)
    k1, gain = a_mat[1, 1], b_mat[1, 0] * SPAN
    a = math.exp(k1 * H)
    b = float(gain * (a - 1.0) / k1)
    u_trim = (float(trim.u[0]) - THETA0) / SPAN
    return {"a": a, "b": b, "c": -b * u_trim, "k1": float(k1), "gain": float(gain),
            "u_trim": u_trim}


def write_flight(path: str | Path, *, seed: int = SEED) -> Path:
    """Write the flight as a ULog with PX4's topic and field names."""
    s = simulate(seed)
    n = s["t"].size
    ts = (1_000_000 + np.round(s["t"] * 1e6)).astype(np.uint64)  # PX4's boot clock, µs
    zeros = np.zeros(n)
    xyz = np.column_stack([zeros, zeros, s["r_meas"]]).astype(np.float32)
    psi = s["psi_meas"]
    q = np.column_stack([np.cos(psi / 2), zeros, zeros, np.sin(psi / 2)]).astype(np.float32)
    torque = np.column_stack([zeros, zeros, s["u"]]).astype(np.float32)
    every = round(0.1 / H)  # vehicle_status at 10 Hz
    topics = {
        "vehicle_angular_velocity": ([("float[3]", "xyz")], {"timestamp": ts, "xyz": xyz}),
        "vehicle_torque_setpoint": ([("float[3]", "xyz")], {"timestamp": ts, "xyz": torque}),
        "vehicle_attitude": ([("float[4]", "q")], {"timestamp": ts[::2], "q": q[::2]}),
        "vehicle_status": ([("uint8_t", "arming_state")],
                           {"timestamp": ts[::every], "arming_state": s["armed"][::every]}),
        "vehicle_land_detected": ([("bool", "landed")],
                                  {"timestamp": ts[::every],
                                   "landed": (s["armed"][::every] == 1).astype(np.uint8)}),
    }
    return write_ulog(path, topics)


if __name__ == "__main__":
    print(write_flight(sys.argv[1] if len(sys.argv) > 1 else "helicopter_yaw_flight.ulg"))
