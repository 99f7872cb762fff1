r"""What every time loop of the simulator shares: the grid, the divergence rule, the
step-size check, the size check and the run statuses (each written once, here).

The two back-ends of :func:`~adaptive_hinf.simulation.simulate` and
:func:`~adaptive_hinf.simulation.simulate_batch` (the NumPy stepping core and the compiled
kernel) take their grid from :func:`time_grid`, their divergence bound from
:func:`running_scale` (times ``DIVERGENCE_FACTOR``), and are refused or warned before they start by
:func:`check_step_size` and :func:`check_memory`.
"""

from __future__ import annotations

import itertools
import logging
import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from enum import Enum
from typing import Literal, get_args

import numpy as np

from .._exceptions import ParameterError
from .._validation import FloatArray
from ..control import LawArrays
from ..models import UncertainAffineSystem
from .integrators import FixedStepIntegrator

__all__ = [
    "DIVERGENCE_FACTOR",
    "MEMORY_LIMIT",
    "STEP_CHECKS",
    "SimulationStatus",
    "StepCheck",
    "StepSizeReport",
    "TimeGrid",
    "check_memory",
    "check_step_size",
    "corner_points",
    "linear_loop_modes",
    "running_scale",
    "step_count",
    "time_grid",
]

logger = logging.getLogger(__name__)

#: A run whose augmented state exceeds this factor times its scale
#: (:func:`running_scale`) is stopped as diverged: 10⁵ (100 dB) above the largest of its
#: initial state, reference and disturbance is no transient of a working loop (the
#: paper's loop, sampled at 50 Hz, peaks at 1.7 times it in its step scenario), and a
#: sampled loop that is unstable at its rate crosses it within the horizon instead of
#: ending as a "success" at 10⁷ (issue 19).
DIVERGENCE_FACTOR = 1e5

#: Default largest estimated memory of a run or batch (bytes, 2 GiB), see :func:`check_memory`.
MEMORY_LIMIT = 2.0 * 2**30

#: ``"error"``: refuse a step the integrator is unstable with (``ParameterError``);
#: ``"warn"``: warn and run, and call a run that then diverges ``NUMERICALLY_UNSTABLE``;
#: ``"off"``: no check.
StepCheck = Literal["error", "warn", "off"]
STEP_CHECKS: tuple[str, ...] = get_args(StepCheck)

# A mode whose numerical growth over the horizon exceeds this factor makes the step unsafe.
_SPURIOUS_GROWTH = 10.0


class SimulationStatus(Enum):
    """Outcome of a run."""

    SUCCESS = "success"
    #: The state left the divergence bound (:func:`running_scale`) or became
    #: non-finite while the step was one the integrator is stable with: the closed loop
    #: (or the sampled-data loop) itself is unstable. The arrays stop at the last sample
    #: inside the bound.
    DIVERGED = "diverged"
    #: The run left the bound and the step-size check had found a mode the integrator
    #: amplifies spuriously with this ``dt``: the numbers say nothing about the true
    #: system. Retry with the ``dt`` of the message.
    NUMERICALLY_UNSTABLE = "numerically_unstable"


@dataclass(frozen=True)
class TimeGrid:
    """The uniform grid ``t_k = k h``, ``h = t_final / ceil(t_final/dt)``, ``t_K = t_final``.

    Attributes
    ----------
    n_steps : int
    h : float
    t : ndarray, shape (n_steps + 1,)
    """

    n_steps: int
    h: float
    t: FloatArray

    def stage_times(self, nodes: Sequence[float]) -> tuple[tuple[float, ...], FloatArray]:
        """The interior nodes ``0 < c < 1`` (sorted) and their times, shape
        ``(n_steps, len(interior))``."""
        interior = tuple(sorted({float(c) for c in nodes if 0.0 < c < 1.0}))
        times = self.t[:-1, None] + np.asarray(interior, dtype=np.float64)[None, :] * self.h
        return interior, times


def step_count(t_final: float, dt: float) -> int:
    """``max(1, ceil(t_final/dt))``: the number of steps of :func:`time_grid` (no arrays)."""
    return max(1, math.ceil(t_final / dt - 1e-9))


def time_grid(t_final: float, dt: float) -> TimeGrid:
    """The grid of every simulation: :func:`step_count` uniform steps."""
    n_steps = step_count(t_final, dt)
    h = t_final / n_steps
    t = np.arange(n_steps + 1, dtype=np.float64) * h
    t[-1] = t_final
    return TimeGrid(n_steps=n_steps, h=h, t=t)


def running_scale(previous: FloatArray, *blocks: FloatArray) -> FloatArray:
    """The scale of a run along a block of grid samples: the largest ``|value|`` so far.

    A stable closed loop keeps ``|x̄|`` within a modest multiple (its gain) of the scale of
    its scenario: ``max(1, |x0|, |x_trim|)`` and the largest ``|r_d|`` and ``|ω|`` so far.
    A state beyond ``DIVERGENCE_FACTOR`` times this scale (or a non-finite one) has
    diverged: that is the divergence rule of every back-end.

    Parameters
    ----------
    previous : ndarray, shape (B,)
        Scale before the block (``max(1, |x0|∞)`` at the start).
    *blocks : ndarray, shape (B, K, ·)
        Signal values (reference, disturbance) at the block's grid samples.

    Returns
    -------
    ndarray, shape (B, K)
        ``max(previous, max_{i<=k} |values_i|∞)``.
    """
    scale = np.broadcast_to(np.asarray(previous, dtype=np.float64)[:, None],
                            blocks[0].shape[:2]).copy()
    for blk in blocks:
        if blk.shape[2]:
            scale = np.maximum(scale, np.max(np.abs(blk), axis=2))
    with np.errstate(invalid="ignore"):
        scale = np.where(np.isfinite(scale), scale, np.asarray(previous)[:, None])
    return np.asarray(np.maximum.accumulate(scale, axis=1))


def corner_points(sigma: FloatArray | None, dim: int) -> FloatArray:
    """``0`` and the vertices ``Σ s`` (``s ∈ {±1}^N``) of the box around the ellipsoid
    (its axes ``±Σ e_i`` when ``N > 8``)."""
    if dim == 0 or sigma is None:
        return np.zeros((1, dim))
    if dim <= 8:
        signs = np.array(list(itertools.product((-1.0, 1.0), repeat=dim)))
    else:
        signs = np.vstack([np.eye(dim), -np.eye(dim)])
    return np.vstack([np.zeros(dim), signs @ np.asarray(sigma).T])


def linear_loop_modes(system: UncertainAffineSystem, law: LawArrays | None,
                      thetas: FloatArray, *, sampled: bool) -> FloatArray:
    r"""Eigenvalues of the frozen loops the integrator sees, for the linear plant (7).

    ``"continuous"`` (``sampled`` false): the augmented closed loop
    ``[[0, -C1], [0, A(θ)]] + [0; B(θ)] K(θ̂)`` for every ``θ`` in ``thetas`` and every gain
    ``K0 + Σ θ̂_i K_i`` with ``θ̂`` at :func:`corner_points` of the law's ``Σ`` (``K0`` only
    for a fixed gain). ``"sampled"``: the input is held over a step, so the integrator
    sees ``A(θ)`` alone.

    Parameters
    ----------
    system : UncertainAffineSystem
    law : LawArrays or None
        ``None``: open loop.
    thetas : ndarray, shape (P, N)
    sampled : bool

    Returns
    -------
    ndarray of complex, flattened
    """
    th = np.asarray(thetas, dtype=np.float64).reshape(-1, system.n_params)
    a = system.A0[None] + np.einsum("pk,kij->pij", th, system.A)
    if sampled or law is None:
        return np.asarray(np.linalg.eigvals(a).ravel())
    n, m, p = system.n_states, system.n_inputs, system.n_outputs
    b = system.B0[None] + np.einsum("pk,kij->pij", th, system.B)
    big_n = law.theta_hat0.shape[0]
    hats = corner_points(law.sigma, big_n) if law.adaptive else np.zeros((1, big_n))
    gains = law.Kall[:m][None] + np.einsum(
        "gi,irc->grc", hats, law.Kall[m:].reshape(big_n, m, -1)) if law.adaptive else \
        law.Kall[:m][None]
    nbar = p + n
    acl = np.zeros((th.shape[0], gains.shape[0], nbar, nbar))
    acl[:, :, :p, p:] = -system.C1
    acl[:, :, p:, p:] = a[:, None]
    acl[:, :, p:, :] += np.einsum("pij,gjc->pgic", b, gains)
    return np.asarray(np.linalg.eigvals(acl).ravel())


@dataclass(frozen=True)
class StepSizeReport:
    """What :func:`check_step_size` found.

    Attributes
    ----------
    safe : bool
        Whether no mode of a frozen loop grows spuriously with this step.
    growth : float
        Largest spurious growth ``|R(hλ)|^{n_steps}`` over the stable modes (1 if none).
    worst_mode : complex
        The eigenvalue ``λ`` that attains it.
    dt_max : float
        The largest step with ``|R(hλ)| <= 1`` for every stable mode found.
    """

    safe: bool
    growth: float
    worst_mode: complex
    dt_max: float


def _stable_step(integrator: FixedStepIntegrator, modes: np.ndarray) -> float:
    """Largest ``h`` with ``|R(hλ)| <= 1`` for all ``λ`` in ``modes`` (bisection)."""
    if modes.size == 0:
        return math.inf
    tab = integrator.tableau
    scale = float(np.max(np.abs(modes)))
    if scale == 0.0:
        return math.inf
    lo, hi = 0.0, 8.0 / scale
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if np.all(np.abs(tab.stability_function(mid * modes)) <= 1.0 + 1e-12):
            lo = mid
        else:
            hi = mid
    return lo


def check_step_size(integrator: FixedStepIntegrator, modes: FloatArray, grid: TimeGrid, *,
                    check: StepCheck = "error", what: str = "the closed loop") -> StepSizeReport:
    r"""Hold the step against the fastest modes the integrator will see.

    A mode ``λ`` with ``Re λ <= 0`` is amplified by ``|R(hλ)|`` per step, ``R`` the
    stability function of the method (:meth:`ButcherTableau.stability_function`; for RK4
    the stability interval on the real axis is ``hλ >= -2.785`` and on the imaginary axis
    ``|hλ| <= 2.83``). If ``|R(hλ)|^{n_steps}`` exceeds 10 the integration itself blows
    up although the frozen system does not.

    Parameters
    ----------
    integrator : FixedStepIntegrator
    modes : ndarray of complex
        Eigenvalues of the frozen loops (:func:`frozen_modes`).
    grid : TimeGrid
    check : {"error", "warn", "off"}
    what : str
        Named in the message.

    Returns
    -------
    StepSizeReport

    Raises
    ------
    ParameterError
        With ``check="error"`` for an unsafe step, giving the mode and the step to use.
    """
    if check not in STEP_CHECKS:
        raise ParameterError(f"step_check must be one of {STEP_CHECKS}; got {check!r}")
    eigs = np.asarray(modes, dtype=np.complex128).ravel()
    stable = eigs[eigs.real <= 0.0]
    if check == "off" or stable.size == 0:
        return StepSizeReport(True, 1.0, 0j, math.inf)
    h = grid.h
    amp = np.abs(integrator.tableau.stability_function(h * stable))
    with np.errstate(over="ignore"):
        growth = np.where(amp > 1.0, amp ** grid.n_steps, 1.0)
    k = int(np.argmax(growth))
    worst = float(growth[k])
    safe = not worst > _SPURIOUS_GROWTH
    report = StepSizeReport(safe, worst, complex(stable[k]), _stable_step(integrator, stable))
    if safe:
        return report
    msg = (f"dt = {h:.6g} s is too large for {integrator.name} on {what}: its mode "
           f"λ = {report.worst_mode:.6g} (|hλ| = {abs(h * report.worst_mode):.3g}) grows by "
           f"a factor {worst:.3g} over {grid.n_steps} steps through the integrator alone. "
           f"Use dt <= {report.dt_max:.3g} s, or pass step_check='warn' to run anyway (a "
           "run that then diverges is NUMERICALLY_UNSTABLE)")
    if check == "error":
        raise ParameterError(msg)
    warnings.warn(msg, RuntimeWarning, stacklevel=3)
    logger.warning("%s", msg)
    return report


def check_memory(n_bytes: float, limit: float | None, what: str) -> None:
    """Refuse work whose estimated memory exceeds ``limit`` bytes (``None``: no limit)."""
    if limit is None or n_bytes <= limit:
        return
    raise ParameterError(
        f"{what} would need about {n_bytes / 2**30:.3g} GiB (limit {limit / 2**30:.3g} GiB). "
        "Shorten the horizon, use a larger dt, record less, or pass memory_limit=None to "
        "run it anyway")
