r"""Search for the ``θ(t)`` and disturbance that maximise the empirical L2 gain.

The empirical gain of a run from zero initial state is ``‖z‖₂ / ‖ω_a‖₂`` over the horizon,
with ``ω_a = [r_d; ω]`` (eqs 10-11). Theorem 1 bounds it by the certified ``γ`` for every
``θ(t) ∈ Δ`` and every horizon (the dissipation inequality (20) with ``V >= 0``), so a
value above ``γ`` contradicts the certificate: it is reported with status
``EXCEEDS_CERTIFICATE``, logged as a warning, and its trajectory is kept.

The search space (all bounded, so :func:`scipy.optimize.differential_evolution` applies):

- ``θ(t)`` piecewise constant with ``segments`` pieces: ``segments - 1`` switching times
  (sorted fractions of the horizon) and, per piece, a direction ``d ∈ [-1, 1]^N`` mapped to
  the boundary of the ellipsoid, ``θ = Σ d/‖d‖`` (the corners are ``d ∈ {±1}^N``);
- a piecewise-constant reference on ``reference_segments`` equal pieces, each level in
  ``reference`` (a falling staircase is what hurts most in the paper's example: the
  integral state then unwinds while ``r_d`` is small);
- ``ω(t)`` piecewise constant on ``disturbance_segments`` equal pieces, each level in
  ``[-disturbance_bound, disturbance_bound]``.

Differential evolution evaluates a whole population per generation; each generation is one
call of the batched simulator. The search is seeded (``seed``) and therefore reproducible.
"""

from __future__ import annotations

import enum
import logging
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._validation import FloatArray
from ..simulation import Scenario, SimulationStatus, simulate_batch
from ..simulation.batch import pinned_backend
from ..simulation.signals import PiecewiseConstant
from .controllers import ControllerCertificate, ControllerSpec, build_law
from .design import CampaignDesign
from .spec import WorstCaseSpec

__all__ = ["WorstCaseResult", "WorstCaseStatus", "worst_case_search"]

logger = logging.getLogger(__name__)


class WorstCaseStatus(enum.Enum):
    """Outcome of a worst-case search, held against the certified ``γ``."""

    #: The largest gain found is at most the certified ``γ``.
    WITHIN_CERTIFICATE = "within_certificate"
    #: A gain above the certified ``γ`` was found: a finding, see the trajectory.
    EXCEEDS_CERTIFICATE = "exceeds_certificate"
    #: The controller has no certified ``γ`` to compare with.
    NO_CERTIFICATE = "no_certificate"


@dataclass(frozen=True, eq=False)
class WorstCaseResult:
    """The worst case found for one controller.

    Attributes
    ----------
    controller : str
    status : WorstCaseStatus
    message : str
    gain : float
        Largest empirical L2 gain found.
    gamma : float
        The certified ``γ`` (``nan`` without a certificate).
    evaluations : int
        Simulations run.
    history : ndarray, shape (generations,)
        Best gain after each generation.
    switch_times : ndarray, shape (segments,)
        Start times of the pieces of ``θ(t)`` (the first is 0).
    theta_levels : ndarray, shape (segments, N)
    reference_levels : ndarray, shape (reference_segments, p)
    disturbance_levels : ndarray, shape (disturbance_segments, l)
    t, theta, reference, disturbance, x, u, theta_hat : ndarray
        The worst trajectory, downsampled (``t`` has shape ``(T,)``, the others ``(T, ·)``).
    settings : dict
        The search settings (:meth:`WorstCaseSpec.to_dict`).
    """

    controller: str
    status: WorstCaseStatus
    message: str
    gain: float
    gamma: float
    evaluations: int
    history: FloatArray
    switch_times: FloatArray
    theta_levels: FloatArray
    reference_levels: FloatArray
    disturbance_levels: FloatArray
    t: FloatArray
    theta: FloatArray
    reference: FloatArray
    disturbance: FloatArray
    x: FloatArray
    u: FloatArray
    theta_hat: FloatArray
    settings: dict[str, Any]

    @property
    def exceeds(self) -> bool:
        """Whether the gain found is above the certified ``γ``."""
        return self.status is WorstCaseStatus.EXCEEDS_CERTIFICATE

    def to_json_dict(self) -> dict[str, Any]:
        """Everything but the trajectory arrays, JSON-serialisable."""
        return {
            "controller": self.controller, "status": self.status.value,
            "message": self.message, "gain": self.gain, "gamma": self.gamma,
            "evaluations": self.evaluations, "history": self.history.tolist(),
            "switch_times": self.switch_times.tolist(),
            "theta_levels": self.theta_levels.tolist(),
            "reference_levels": self.reference_levels.tolist(),
            "disturbance_levels": self.disturbance_levels.tolist(),
            "settings": self.settings,
        }

    def trajectory_arrays(self) -> dict[str, FloatArray]:
        """The worst trajectory as named arrays."""
        return {"t": self.t, "theta": self.theta, "reference": self.reference,
                "disturbance": self.disturbance, "x": self.x, "u": self.u,
                "theta_hat": self.theta_hat}

    @classmethod
    def from_json(cls, data: dict[str, Any], arrays: dict[str, FloatArray]
                  ) -> WorstCaseResult:
        """Rebuild from :meth:`to_json_dict` and :meth:`trajectory_arrays`."""
        return cls(
            controller=data["controller"], status=WorstCaseStatus(data["status"]),
            message=data["message"], gain=float(data["gain"]), gamma=float(data["gamma"]),
            evaluations=int(data["evaluations"]), history=np.asarray(data["history"]),
            switch_times=np.asarray(data["switch_times"]),
            theta_levels=np.asarray(data["theta_levels"]),
            reference_levels=np.asarray(data["reference_levels"]),
            disturbance_levels=np.asarray(data["disturbance_levels"]),
            settings=dict(data["settings"]), **{k: np.asarray(v) for k, v in arrays.items()})


class _Decoder:
    """Maps a search vector to ``(θ(t), ω(t), r_d)``."""

    def __init__(self, spec: WorstCaseSpec, design: CampaignDesign) -> None:
        self.spec = spec
        self.sigma = np.array(design.ellipsoid.sigma)
        self.n = design.aug.n_params
        self.l = design.system.n_disturbances
        self.p = design.system.n_outputs
        s, d, q = spec.segments, spec.disturbance_segments, spec.reference_segments
        self.sizes = (s - 1, s * self.n, q, d * self.l)
        b = spec.disturbance_bound
        self.bounds = ([(0.0, 1.0)] * (s - 1) + [(-1.0, 1.0)] * (s * self.n)
                       + [spec.reference] * q + [(-b, b)] * (d * self.l))
        # Degenerate (fixed) bounds are not allowed by differential_evolution.
        self.bounds = [(lo, hi) if hi > lo else (lo, lo + 1e-12) for lo, hi in self.bounds]

    @property
    def dim(self) -> int:
        return sum(self.sizes)

    def decode(self, x: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        s, d, big_t = self.spec.segments, self.spec.disturbance_segments, self.spec.t_final
        a, b, c, _ = np.cumsum(self.sizes)
        times = np.concatenate([[0.0], np.sort(x[:a]) * big_t])
        dirs = x[a:b].reshape(s, self.n)
        norms = np.linalg.norm(dirs, axis=1, keepdims=True)
        dirs = np.where(norms > 1e-12, dirs / np.maximum(norms, 1e-300),
                        np.eye(1, self.n)[0][None, :])
        levels = dirs @ self.sigma.T
        ref = x[b:c].reshape(-1, 1)
        dist = x[c:].reshape(d, self.l)
        return times, levels, ref, dist

    def scenario(self, x: FloatArray, design: CampaignDesign) -> Scenario:
        times, levels, ref, dist = self.decode(x)
        big_t, d = self.spec.t_final, self.spec.disturbance_segments
        theta = PiecewiseConstant("worst_case", times, levels)
        w = PiecewiseConstant("worst_case", np.arange(d, dtype=np.float64) * (big_t / d),
                              dist)
        q = self.spec.reference_segments
        r = PiecewiseConstant("worst_case", np.arange(q, dtype=np.float64) * (big_t / q),
                              np.repeat(ref, self.p, axis=1))
        # θ is on the boundary of Δ by construction (no ellipsoid check needed)
        return Scenario(big_t, r.as_signal(), disturbance=w.as_signal(),
                        theta=theta.as_signal(), x0=np.zeros(design.system.n_states),
                        weights=design.weights)


def _gains(bt: Any) -> FloatArray:
    """Empirical L2 gains: ``inf`` for a run that diverged, 0 for a numerically unstable
    one (it says nothing about the certificate, so the search does not chase it)."""
    gain = np.nan_to_num(np.asarray(bt.metrics.l2_gain, dtype=np.float64), nan=0.0)
    status = bt.status
    gain = np.where([s is SimulationStatus.DIVERGED for s in status], np.inf, gain)
    return np.asarray(np.where([s is SimulationStatus.NUMERICALLY_UNSTABLE for s in status],
                               0.0, gain), dtype=np.float64)


def worst_case_search(
    spec: WorstCaseSpec,
    design: CampaignDesign,
    controller: ControllerSpec,
    certificate: ControllerCertificate,
    *,
    method: str = "rk4",
    samples: int = 401,
) -> WorstCaseResult:
    """Maximise the empirical L2 gain of ``controller`` over ``θ(t)`` and ``ω(t)``.

    Parameters
    ----------
    spec : WorstCaseSpec
    design : CampaignDesign
    controller : ControllerSpec
    certificate : ControllerCertificate
        Its certified ``γ``, to hold the result against.
    method : {"euler", "heun", "rk4"}
    samples : int
        Samples of the stored worst trajectory.

    Returns
    -------
    WorstCaseResult
        ``EXCEEDS_CERTIFICATE`` when the gain found is above ``γ`` (also logged).
    """
    from scipy.optimize import differential_evolution

    dec = _Decoder(spec, design)
    law = build_law(design, controller)
    history: list[float] = []
    evaluations = 0

    def objective(xs: FloatArray) -> FloatArray:
        nonlocal evaluations
        pop = np.atleast_2d(xs.T)
        bt = simulate_batch(  # type: ignore[call-overload]
            design.system, law, [dec.scenario(x, design) for x in pop], dt=spec.dt,
            method=method, step_check="warn", backend=pinned_backend(),
            **spec.simulation_options())
        evaluations += pop.shape[0]
        gains = _gains(bt)
        history.append(float(np.max(gains)) if not history
                       else max(history[-1], float(np.max(gains))))
        return -gains

    # A first guess: the paper's kind of scenario (largest step, θ at a corner direction).
    x0 = np.array([0.5 * (lo + hi) for lo, hi in dec.bounds])
    a, b, c, _ = np.cumsum(dec.sizes)
    x0[:a] = np.linspace(0.2, 0.8, a) if a else x0[:a]
    x0[a:b] = 1.0
    x0[b:c] = spec.reference[1]
    x0[c:] = 0.0
    res = differential_evolution(objective, dec.bounds, maxiter=spec.maxiter,
                                 popsize=spec.popsize, rng=np.random.default_rng(spec.seed),
                                 polish=False, vectorized=True, updating="deferred", tol=0.0,
                                 x0=x0, init="latinhypercube")
    best = np.asarray(res.x)
    bt = simulate_batch(  # type: ignore[call-overload]
        design.system, law, [dec.scenario(best, design)], dt=spec.dt, method=method,
        record_every=1, step_check="warn", backend=pinned_backend(),
        **spec.simulation_options())
    gain = float(_gains(bt)[0])
    times, levels, ref, dist = dec.decode(best)
    gamma = certificate.gamma
    if not certificate.certified:
        status = WorstCaseStatus.NO_CERTIFICATE
        message = (f"{controller.name}: largest empirical L2 gain {gain:.6g}; no certified γ "
                   f"to compare ({certificate.message})")
    elif gain > gamma:
        status = WorstCaseStatus.EXCEEDS_CERTIFICATE
        message = (f"{controller.name}: EMPIRICAL L2 GAIN {gain:.6g} EXCEEDS THE CERTIFIED "
                   f"γ = {gamma:.6g} (ratio {gain / gamma:.4f}); θ(t) switches at "
                   f"{np.round(times, 4).tolist()} s. Check the integration step (dt = "
                   f"{spec.dt}) and the certificate")
        logger.warning("%s", message)
    else:
        status = WorstCaseStatus.WITHIN_CERTIFICATE
        message = (f"{controller.name}: largest empirical L2 gain {gain:.6g} <= certified "
                   f"γ = {gamma:.6g} (ratio {gain / gamma:.4f}) after {evaluations} runs")
    n_t = bt.t.shape[0]
    idx = np.unique(np.round(np.linspace(0, n_t - 1, samples)).astype(int))
    p, n = design.system.n_outputs, design.system.n_states
    return WorstCaseResult(
        controller=controller.name, status=status, message=message, gain=gain, gamma=gamma,
        evaluations=evaluations + 1, history=np.asarray(history), switch_times=times,
        theta_levels=levels, reference_levels=ref, disturbance_levels=dist,
        t=bt.t[idx], theta=bt.theta[0, idx], reference=bt.reference[0, idx],
        disturbance=bt.disturbance[0, idx], x=bt.xbar[0, idx, p:p + n], u=bt.u[0, idx],
        theta_hat=bt.theta_hat[0, idx], settings=spec.to_dict())
