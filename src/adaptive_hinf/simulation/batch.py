r"""Many closed-loop runs at once, each with its own ``θ(t)``, reference and disturbance.

:func:`simulate_batch` is the batch face of the simulation engine whose single-run face is
:func:`~adaptive_hinf.simulation.simulate`: the same grid, stages, law and divergence rule.
The ``"numba"`` back-end runs the compiled kernel, parallel over runs; the ``"numpy"``
back-end runs the NumPy stepping core of ``simulate`` run by run. Either way a run is
computed by the same code whatever the other runs of the batch, so its result is bit for
bit independent of its position in the batch and of how a campaign splits its runs.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal, get_args, overload

import numpy as np
from numpy.typing import ArrayLike

from .._exceptions import DimensionError, ParameterError
from .._validation import FloatArray, as_finite_array, as_positive_scalar
from ..control import StateFeedbackLaw
from ..control.sampled import IntegralRule
from ..models import Ellipsoid, UncertainAffineSystem
from . import _kernels
from .engine import (
    DIVERGENCE_FACTOR,
    MEMORY_LIMIT,
    SimulationStatus,
    StepCheck,
    TimeGrid,
    check_memory,
    check_step_size,
    corner_points,
    linear_loop_modes,
    running_scale,
    step_count,
    time_grid,
)
from .integrators import METHODS, Method, get_integrator
from .metrics import TrackingMetrics
from .plant import LinearUncertainPlant, PlantModel
from .scenario import Scenario
from .signals import Signal

if TYPE_CHECKING:  # simulator imports this module
    from .simulator import ControllerUpdate, SimulationOptions

__all__ = [
    "BACKENDS",
    "Backend",
    "BatchMetrics",
    "BatchSimulationResult",
    "ParameterPaths",
    "as_plant_model",
    "kernel_refusal",
    "pinned_backend",
    "resolve_backend",
    "simulate_batch",
]

#: ``"numba"``: the compiled kernel; ``"numpy"``: the NumPy stepping core; ``"auto"``:
#: numba when it is installed, the run is one the kernel covers (linear plant, a
#: variable-gain law, no actuator; simulate_batch also in "sampled" mode) and the kernel
#: needs no compile or the work pays for it (:func:`_kernels.auto_compiles`), NumPy
#: otherwise.
Backend = Literal["auto", "numba", "numpy"]
BACKENDS: tuple[str, ...] = get_args(Backend)

logger = logging.getLogger(__name__)

_BAND, _FINAL_FRACTION = 0.02, 0.1
#: Grid steps per kernel call (signals are sampled per block; a constant, so that a run's
#: arithmetic does not depend on the batch).
_BLOCK = 4096
#: Runs per kernel call (memory of the signal tables only; runs are independent).
_GROUP = 256
_METRIC_NAMES = ("ise", "iae", "overshoot_percent", "settling_time", "steady_state_error",
                 "peak_input", "rms_input", "l2_gain")


@dataclass(frozen=True, eq=False)
class ParameterPaths:
    r"""Parameter trajectories of a batch, ``θ_b(t) = S (a_b ⊙ sin(ω_b t + φ_b))``.

    Attributes
    ----------
    S : ndarray, shape (N, N)
    amplitude, frequency, phase : ndarray, shape (B, N)

    Notes
    -----
    A constant ``θ_b`` is ``S = I``, ``a_b = θ_b``, ``ω_b = 0``, ``φ_b = π/2``. Every path
    of :meth:`sinusoids` stays inside the ellipsoid (``‖a ⊙ sin(·)‖ <= radius <= 1``).
    """

    S: FloatArray
    amplitude: FloatArray
    frequency: FloatArray
    phase: FloatArray

    @property
    def n_runs(self) -> int:
        """``B``."""
        return int(self.amplitude.shape[0])

    @property
    def dim(self) -> int:
        """``N``."""
        return int(self.S.shape[0])

    @classmethod
    def constant(cls, theta: ArrayLike) -> ParameterPaths:
        """Constant parameters, ``theta`` of shape ``(B, N)``."""
        th = as_finite_array(theta, "theta")
        if th.ndim != 2:
            raise DimensionError(f"theta must have shape (B, N); got {th.shape}")
        return cls(np.eye(th.shape[1]), th, np.zeros_like(th), np.full(th.shape, np.pi / 2))

    @classmethod
    def sinusoids(cls, ellipsoid: Ellipsoid, n_runs: int, rng: np.random.Generator, *,
                  radius: float = 0.9, max_frequency: float = 5.0) -> ParameterPaths:
        """Random smooth paths inside ``ellipsoid``: frequencies uniform on
        ``[0, max_frequency]`` rad/s, phases uniform on ``[0, 2π)``."""
        big_n = ellipsoid.dim
        if not 0 < radius <= 1:
            raise ParameterError(f"radius must be in (0, 1]; got {radius}")
        amp = np.full((n_runs, big_n), radius / math.sqrt(big_n))
        freq = rng.uniform(0.0, max_frequency, (n_runs, big_n))
        phase = rng.uniform(0.0, 2 * np.pi, (n_runs, big_n))
        return cls(np.array(ellipsoid.sigma, dtype=np.float64), amp, freq, phase)

    def at(self, t: float) -> FloatArray:
        """``θ_b(t)`` for every run, shape ``(B, N)``."""
        v = self.amplitude * np.sin(self.frequency * t + self.phase)
        return np.asarray(v @ self.S.T, dtype=np.float64)

    def signal(self, run: int) -> Signal:
        """Path ``run`` as a :class:`Signal`."""
        a, w, ph, S = self.amplitude[run], self.frequency[run], self.phase[run], self.S

        def batch(t: FloatArray) -> FloatArray:
            return np.asarray((a * np.sin(np.outer(t, w) + ph)) @ S.T, dtype=np.float64)

        return Signal(self.dim, batch, f"path {run} of a batch")

    def scenarios(self, base: Scenario) -> list[Scenario]:
        """``base`` with each path as its ``theta`` (one scenario per run)."""
        return [base.replace(theta=self.signal(b)) for b in range(self.n_runs)]


@dataclass(frozen=True, eq=False)
class BatchMetrics:
    """:class:`TrackingMetrics` of every run as arrays of shape ``(B,)``, plus the two L2
    norms of the gain (NaN where a run did not reach ``t_final``)."""

    ise: FloatArray
    iae: FloatArray
    overshoot_percent: FloatArray
    settling_time: FloatArray
    steady_state_error: FloatArray
    peak_input: FloatArray
    rms_input: FloatArray
    l2_gain: FloatArray
    z_l2: FloatArray
    w_l2: FloatArray

    def run(self, b: int) -> TrackingMetrics:
        """The metrics of run ``b``."""
        return TrackingMetrics(**{k: float(getattr(self, k)[b]) for k in _METRIC_NAMES})


@dataclass(frozen=True, eq=False)
class BatchSimulationResult:
    """Outcome of :func:`simulate_batch`.

    Attributes
    ----------
    t : ndarray, shape (R,)
        Recorded times (every ``record_every``-th grid sample; empty without records).
    xbar, u, theta_hat : ndarray, shapes (B, R, n̄), (B, R, m), (B, R, N)
        Records of the state ``[∫e; x - x_trim]``, the law's output (deviation from trim)
        and the estimate; after a run's ``last`` sample the values are NaN.
    theta, reference, disturbance : ndarray, shapes (B, R, N), (B, R, p), (B, R, l)
        The run's signals at the recorded times.
    metrics : BatchMetrics
    status : ndarray of SimulationStatus, shape (B,)
    last : ndarray of int, shape (B,)
        Index of the last grid sample inside the divergence bound (``n_steps`` on success).
    diverged_time : ndarray, shape (B,)
        Time of the first grid sample outside the bound (NaN for a successful run).
    theta_radius_max : ndarray, shape (B,)
        Largest ``sqrt(θᵀΣ⁻²θ)`` on the grid (NaN without ``scenario.ellipsoid``).
    n_steps : int
    backend : str
    elapsed : float
        Wall time of the integration (s).
    """

    t: FloatArray
    xbar: FloatArray
    u: FloatArray
    theta_hat: FloatArray
    theta: FloatArray
    reference: FloatArray
    disturbance: FloatArray
    metrics: BatchMetrics
    status: np.ndarray
    last: np.ndarray
    diverged_time: FloatArray
    theta_radius_max: FloatArray
    n_steps: int
    backend: str
    elapsed: float

    @property
    def n_runs(self) -> int:
        """``B``."""
        return int(self.status.shape[0])

    @property
    def diverged(self) -> np.ndarray:
        """Whether each run stopped before ``t_final`` (either non-success status)."""
        return np.array([s is not SimulationStatus.SUCCESS for s in self.status], dtype=bool)

    @property
    def trajectory_steps_per_second(self) -> float:
        """Throughput: ``B · n_steps / elapsed``."""
        return self.n_runs * self.n_steps / self.elapsed if self.elapsed > 0 else math.inf


def resolve_backend(backend: str, *, compiled_ok: bool, why: str = "", work: int = 0) -> str:
    """``"numba"`` or ``"numpy"`` for a requested back-end (``ParameterError`` if the
    compiled kernel is requested but cannot serve: ``why`` says why not); ``work`` is the
    run-steps (runs x steps x laws) of the call, for ``"auto"``'s compile-or-not choice
    (:func:`~adaptive_hinf.simulation._kernels.auto_compiles`)."""
    if backend not in BACKENDS:
        raise ParameterError(f"backend must be one of {BACKENDS}; got {backend!r}")
    if backend == "numpy":
        return "numpy"
    if not compiled_ok:
        if backend == "numba":
            raise ParameterError(f"backend='numba' cannot run this: {why}; use "
                                 "backend='numpy' (or 'auto')")
        return "numpy"
    if not _kernels.have_numba():
        if backend == "numba":
            raise ParameterError("backend='numba' needs numba installed (pip install numba)")
        return "numpy"
    if backend == "auto" and not _kernels.auto_compiles(work):
        return "numpy"
    return "numba" if _kernels.compiled_kernel() is not None else "numpy"


def pinned_backend() -> Backend:
    """``"numba"`` when numba is installed, else ``"numpy"``, whatever numba's cache holds:
    the back-end of every run of a campaign, so that its rows are bit for bit the same
    whichever chunk, worker or resumption computes them (``"auto"`` may run small work on
    NumPy while the kernel is not compiled, and agrees with the kernel to rounding only)."""
    return "numba" if _kernels.have_numba() else "numpy"


def kernel_refusal(plant: PlantModel, law: StateFeedbackLaw, *, method: str,
                   continuous: bool, actuator: object) -> str:
    """Why the compiled kernel cannot run this (``""`` if it can)."""
    if not isinstance(plant, LinearUncertainPlant):
        return "the compiled kernel covers the linear plant (7) only"
    if not continuous:
        return ("simulate's compiled path is continuous only (controller_update='sampled' "
                "runs on the NumPy core; simulate_batch flies it compiled)")
    if actuator is not None:
        return "the compiled kernel has no actuator model"
    if method not in METHODS:
        return f"unknown method {method!r}"
    try:
        law.law_arrays()
    except ParameterError as err:
        return str(err)
    return ""


def as_plant_model(plant: PlantModel | UncertainAffineSystem) -> PlantModel:
    """``plant``, or an ``UncertainAffineSystem`` wrapped in :class:`LinearUncertainPlant`."""
    if isinstance(plant, UncertainAffineSystem):
        return LinearUncertainPlant(plant)
    if not isinstance(plant, PlantModel):
        raise ParameterError("plant must be a PlantModel or an UncertainAffineSystem; got "
                             f"{type(plant).__name__}")
    return plant


@overload
def simulate_batch(
    plant: PlantModel | UncertainAffineSystem, law: StateFeedbackLaw,
    scenarios: Sequence[Scenario], *, dt: float = ..., method: Method = ...,
    record_every: int | None = ..., backend: Backend = ..., step_check: StepCheck = ...,
    memory_limit: float | None = ..., controller_update: ControllerUpdate = ...,
    integral_rule: IntegralRule = ..., sample_time: float | None = ...
) -> BatchSimulationResult: ...


@overload
def simulate_batch(
    plant: PlantModel | UncertainAffineSystem, law: Sequence[StateFeedbackLaw],
    scenarios: Sequence[Scenario], *, dt: float = ..., method: Method = ...,
    record_every: int | None = ..., backend: Backend = ..., step_check: StepCheck = ...,
    memory_limit: float | None = ..., controller_update: ControllerUpdate = ...,
    integral_rule: IntegralRule = ..., sample_time: float | None = ...
) -> list[BatchSimulationResult]: ...


def simulate_batch(
    plant: PlantModel | UncertainAffineSystem,
    law: StateFeedbackLaw | Sequence[StateFeedbackLaw],
    scenarios: Sequence[Scenario],
    *,
    dt: float = 1e-3,
    method: Method = "rk4",
    record_every: int | None = None,
    backend: Backend = "auto",
    step_check: StepCheck = "error",
    memory_limit: float | None = MEMORY_LIMIT,
    controller_update: ControllerUpdate = "continuous",
    integral_rule: IntegralRule = "forward_euler",
    sample_time: float | None = None,
) -> BatchSimulationResult | list[BatchSimulationResult]:
    r"""Simulate ``B`` closed-loop runs, each :class:`Scenario` with its own signals.

    Each run is the run of :func:`~adaptive_hinf.simulation.simulate` with the same
    ``controller_update``, ``integral_rule`` and ``sample_time`` on the same grid.

    Parameters
    ----------
    plant : PlantModel or UncertainAffineSystem
        An ``UncertainAffineSystem`` is wrapped in :class:`LinearUncertainPlant`.
    law : StateFeedbackLaw or sequence of StateFeedbackLaw
        A sequence flies every law over the same runs: the signal tables are then sampled
        once for all the laws (a campaign's controllers), and a list of results is returned.
    scenarios : sequence of Scenario, length B
        One per run, all with the same ``t_final`` and ``weights``.
    dt : float
    method : {"euler", "heun", "rk4"}
    record_every : int, optional
        Keep every ``record_every``-th grid sample; by default nothing is recorded (only
        the per-run metrics), so memory stays ``O(B)``.
    backend : {"auto", "numba", "numpy"}
    step_check : {"error", "warn", "off"}
        The step-size check of :func:`~adaptive_hinf.simulation.engine.check_step_size`
        on the frozen loops at the corners of the law's (or the scenario's) ellipsoid.
    memory_limit : float or None
        Refuse a batch whose records would exceed this many bytes (``None``: no limit).
    controller_update : {"continuous", "sampled"}
        As in :func:`~adaptive_hinf.simulation.simulate`: ``"sampled"`` evaluates the law
        every controller period only and holds ``u`` (and ``θ̂``) in between (zero-order
        hold), with a discrete integral of the tracking error; both back-ends.
    integral_rule : {"forward_euler", "trapezoid"}
        The discrete integral of ``"sampled"`` mode.
    sample_time : float, optional
        The controller period of ``"sampled"`` mode, an integer multiple of ``dt``
        (default: every step). Validated as by ``simulate``
        (:class:`~adaptive_hinf.simulation.SimulationOptions`).

    Returns
    -------
    BatchSimulationResult, or list of BatchSimulationResult
        One per law when ``law`` is a sequence (each result equal to that of the law alone;
        ``elapsed`` is then the wall time of the whole call).

    Notes
    -----
    The metrics are the running sums of :func:`tracking_metrics` on the grid (trapezoid,
    default band and final window), equal to ``simulate(...).metrics`` of the same run up
    to round-off. A run that leaves the divergence bound stops there with status
    ``DIVERGED`` (``NUMERICALLY_UNSTABLE`` when the step-size check had flagged the step);
    its metrics are NaN.
    """
    from .simulator import SimulationOptions

    opts = SimulationOptions(dt=dt, method=method, controller_update=controller_update,
                             integral_rule=integral_rule, sample_time=sample_time,
                             backend=backend, step_check=step_check, memory_limit=memory_limit)
    sampled = opts.controller_update == "sampled"
    sub = opts.sample_steps
    plant = as_plant_model(plant)
    laws = [law] if isinstance(law, StateFeedbackLaw) else list(law)
    for one in laws:
        if not isinstance(one, StateFeedbackLaw):
            raise ParameterError(f"law must be a StateFeedbackLaw; got {type(one).__name__}")
    if not laws:
        raise ParameterError("law must be a StateFeedbackLaw or a non-empty sequence of them")
    scenarios = list(scenarios)
    if not scenarios or not all(isinstance(s, Scenario) for s in scenarios):
        raise ParameterError("scenarios must be a non-empty sequence of Scenario")
    t_final = scenarios[0].t_final
    if any(s.t_final != t_final for s in scenarios) or any(
            s.weights is not scenarios[0].weights for s in scenarios):
        raise ParameterError("the scenarios of a batch must share t_final and weights")
    get_integrator(method)
    why = "; ".join(w for w in (kernel_refusal(plant, one, method=method, continuous=True,
                                               actuator=None) for one in laws) if w)
    n_steps = step_count(t_final, as_positive_scalar(dt, "dt"))
    chosen = resolve_backend(backend, compiled_ok=not why, why=why,
                             work=len(scenarios) * len(laws) * n_steps)
    rec = 0 if record_every is None else int(record_every)
    if rec < 0:
        raise ParameterError(f"record_every must be a positive integer; got {record_every}")
    n_rec = n_steps // rec + 1 if rec else 0
    width = plant.n_outputs + plant.n_states + 2 * plant.n_inputs + 2 * plant.n_params + \
        plant.n_outputs + plant.n_disturbances
    check_memory(8.0 * len(scenarios) * max(n_rec, 1) * width, memory_limit,
                 f"simulate_batch of {len(scenarios)} runs with {n_rec} records each")
    check_memory(8.0 * min(len(scenarios), _GROUP) * (min(n_steps, _BLOCK) + 1) * 3 * width,
                 memory_limit, f"simulate_batch's signal tables ({n_steps} steps)")
    grid = time_grid(t_final, float(dt))
    unstable = [_step_unsafe(plant, one, scenarios, grid, method, step_check, sampled)
                for one in laws]
    t0 = time.perf_counter()
    if chosen == "numba" and isinstance(plant, LinearUncertainPlant):
        outs = _compiled_batch(plant, laws, scenarios, grid, method, rec, unstable,
                               (sub, opts.integral_rule == "trapezoid"))
    else:
        outs = [_numpy_batch(plant, one, scenarios, grid, method, rec, bad, step_check, opts)
                for one, bad in zip(laws, unstable, strict=True)]
    elapsed = time.perf_counter() - t0
    results = [BatchSimulationResult(**out, n_steps=grid.n_steps, backend=chosen,
                                     elapsed=elapsed) for out in outs]
    return results[0] if isinstance(law, StateFeedbackLaw) else results


def _step_unsafe(plant: PlantModel, law: StateFeedbackLaw, scenarios: list[Scenario],
                 grid: TimeGrid, method: str, step_check: StepCheck, sampled: bool) -> bool:
    """Run the step-size check on the frozen loops; ``True`` if the step is unsafe."""
    if step_check == "off" or not isinstance(plant, LinearUncertainPlant):
        return False
    try:
        arrays = law.law_arrays()
    except ParameterError:
        arrays = None
    ell = scenarios[0].ellipsoid
    sigma = arrays.sigma if arrays is not None and arrays.adaptive else (
        None if ell is None else ell.sigma)
    big_n = plant.n_params
    if sigma is None:
        thetas = np.vstack([s.theta.sample(grid.t[:: max(1, grid.n_steps // 16)],
                                           name="theta") if s.theta is not None
                            else np.zeros((1, big_n)) for s in scenarios[:64]])
    else:
        thetas = corner_points(sigma, big_n)
    modes = linear_loop_modes(plant.system, arrays, thetas, sampled=sampled)
    report = check_step_size(get_integrator(method), modes, grid, check=step_check)
    return not report.safe


def _signal_block(sc: Scenario, times: FloatArray, sizes: tuple[int, int, int],
                  out: FloatArray | None = None) -> FloatArray:
    """``[r; ω; θ]`` of one scenario at ``times``, shape ``(T, p + l + N)`` (written into
    ``out`` when given: one table per group of runs, reused block after block)."""
    p, l, big_n = sizes
    if out is None:
        out = np.empty((times.shape[0], p + l + big_n))
    out[:, :p] = sc.reference.sample(times, name="reference")
    if sc.disturbance is not None:
        out[:, p:p + l] = sc.disturbance.sample(times, name="disturbance")
    else:
        out[:, p:p + l] = 0.0
    if sc.theta is not None:
        out[:, p + l:] = sc.theta.sample(times, name="theta")
    else:
        out[:, p + l:] = 0.0
    return out


def _check_sizes(plant: PlantModel, law: StateFeedbackLaw, sc: Scenario) -> None:
    p, n, l, big_n = plant.n_outputs, plant.n_states, plant.n_disturbances, plant.n_params
    if law.n_states != p + n or law.n_inputs != plant.n_inputs:
        raise DimensionError(
            f"law acts on n̄ = {law.n_states} states with {law.n_inputs} inputs; the plant "
            f"gives n̄ = {p + n} and m = {plant.n_inputs}")
    for name, sig, size in (("reference", sc.reference, p), ("disturbance", sc.disturbance, l),
                            ("theta", sc.theta, big_n)):
        if sig is not None and sig.size != size:
            raise DimensionError(f"{name} must have size {size}; got a signal of size "
                                 f"{sig.size}")
    if sc.x0 is not None and np.shape(sc.x0) != (n,):
        raise DimensionError(f"x0 must have shape ({n},); got {np.shape(sc.x0)}")


def _radius(sc: Scenario, times: FloatArray, theta: FloatArray,
            inverses: dict[int, FloatArray]) -> float:
    """Largest ``sqrt(θᵀΣ⁻²θ)`` of ``theta`` rows (NaN without an ellipsoid); raises as
    ``simulate`` does if ``θ`` leaves the ellipsoid (``inverses`` caches ``Σ⁻¹``).

    Elementwise arithmetic (no BLAS), so that a row's value does not depend on the rows
    around it."""
    ell = sc.ellipsoid
    if ell is None or theta.shape[0] == 0:
        return math.nan
    if id(ell) not in inverses:
        inverses[id(ell)] = np.asarray(np.linalg.inv(ell.sigma), dtype=np.float64)
    inv = inverses[id(ell)]
    r2 = np.zeros(theta.shape[0])
    for i in range(inv.shape[0]):
        v = theta[:, 0] * inv[i, 0]
        for j in range(1, inv.shape[1]):
            v = v + theta[:, j] * inv[i, j]
        r2 += v * v
    radius = np.sqrt(r2)
    worst = float(np.max(radius))
    if worst > 1.0 + 1e-9:
        bad = np.nonzero(radius > 1.0 + 1e-9)[0]
        first = int(bad[np.argmin(times[bad])])
        raise ParameterError(
            f"theta(t) of scenario {sc.name!r} leaves the ellipsoid at t = "
            f"{times[first]:.6g} s: sqrt(θᵀΣ⁻²θ) = {radius[first]:.6g} > 1. Theorem 1 covers "
            "θ ∈ Δ only; pass ellipsoid=None to the Scenario to simulate outside the set on "
            "purpose.")
    return worst


def _compiled_batch(plant: LinearUncertainPlant, laws: list[StateFeedbackLaw],
                    scenarios: list[Scenario], grid: TimeGrid, method: str, rec: int,
                    unstable: list[bool], sampling: tuple[int, bool]) -> list[dict[str, Any]]:
    """The ``"numba"`` back-end: the kernel over groups of runs and blocks of steps, every
    law of ``laws`` on the same signal tables (one output per law); ``sampling`` is the
    kernel's ``(sub, trapezoid)`` (``sub = 0``: continuous)."""
    groups = [_compiled_group(plant, laws, scenarios[i:i + _GROUP], grid, method, rec,
                              unstable, sampling) for i in range(0, len(scenarios), _GROUP)]
    return [_concatenate([g[j] for g in groups]) for j in range(len(laws))]


def _concatenate(parts: list[dict[str, Any]]) -> dict[str, Any]:
    """The outputs of consecutive groups of runs as one."""
    out: dict[str, Any] = {"t": parts[0]["t"]}
    for key in parts[0]:
        if key != "t":
            out[key] = (BatchMetrics(**{f: np.concatenate([getattr(q[key], f) for q in parts])
                                        for f in BatchMetrics.__dataclass_fields__})
                        if key == "metrics" else np.concatenate([q[key] for q in parts]))
    return out


def _law_state(law: StateFeedbackLaw, y0: FloatArray, n_rec: int, p: int, m: int,
               big_n: int) -> tuple[tuple[Any, ...], list[Any]]:
    """The kernel's law tuple and the per-run state arrays of one law (see ``_advance``)."""
    a = law.law_arrays()
    # Writable C copies, whatever the law holds (read-only views, fresh arrays): one numba
    # type signature for every law, so one compile and one cache entry, not one per layout.
    law_t = (a.adaptive, np.array(a.G, dtype=np.float64, order="C"),
             np.array(a.Kall, dtype=np.float64, order="C"),
             np.array(a.sigma, dtype=np.float64, order="C"), float(a.hold_factor),
             float(a.layer_factor))
    n_b, nbar = y0.shape
    state = [y0.copy(), np.repeat(np.asarray(a.theta_hat0, np.float64)[None], n_b, axis=0),
             np.full(n_b, -1, dtype=np.int64), np.zeros((n_b, 7)), np.full((n_b, p), -np.inf),
             np.full((n_b, p), -1, dtype=np.int64), np.zeros((n_b, p)),
             np.full((n_b, max(n_rec, 1), nbar + m + big_n), np.nan), np.zeros((n_b, m + p))]
    return law_t, state


def _compiled_group(plant: LinearUncertainPlant, laws: list[StateFeedbackLaw],
                    scenarios: list[Scenario], grid: TimeGrid, method: str, rec: int,
                    unstable: list[bool], sampling: tuple[int, bool]) -> list[dict[str, Any]]:
    kernel = _kernels.compiled_kernel()
    if kernel is None:  # pragma: no cover - resolve_backend checked
        raise ParameterError("the compiled kernel is not available")
    first_call = not getattr(kernel, "signatures", ())  # compile or cache load follows
    started = time.perf_counter()
    system = plant.system
    n, m, p = system.n_states, system.n_inputs, system.n_outputs
    l, big_n, nbar = system.n_disturbances, system.n_params, p + n
    for sc in scenarios:
        for law in laws:
            _check_sizes(plant, law, sc)
    dirs = np.concatenate([system.A, system.B, system.Bw], axis=2)
    nz = np.argwhere(dirs != 0)  # the entries some direction F_k touches (3 of 24 here)
    plant_t = (np.ascontiguousarray(np.hstack([system.A0, system.B0, system.Bw0])),
               np.ascontiguousarray(nz, dtype=np.int64).reshape(-1, 3),
               np.ascontiguousarray(dirs[tuple(nz.T)], dtype=np.float64),
               np.array(system.C1, dtype=np.float64, order="C"), p, n, m, l)
    tab = get_integrator(method).tableau
    interior, mid_times = grid.stage_times(tab.c)
    stage_mid = np.array([interior.index(c) if 0.0 < c < 1.0 else -1 for c in tab.c],
                         dtype=np.int64)
    runs = np.array([[w, f, s] for w, f, s in tab.weight_runs()], dtype=np.float64)
    tab_t = (tab.matrix(), np.asarray(tab.c, dtype=np.float64), stage_mid, runs,
             float(tab.denominator))
    wmat = _weights_matrix(scenarios[0], nbar, m, p, l)
    n_b = len(scenarios)
    x0 = np.array([np.zeros(n) if sc.x0 is None else np.asarray(sc.x0, np.float64)
                   for sc in scenarios]).reshape(n_b, n)
    y0 = np.zeros((n_b, nbar))
    y0[:, p:] = x0
    n_rec = grid.n_steps // rec + 1 if rec else 0
    per_law = [_law_state(law, y0, n_rec, p, m, big_n) for law in laws]
    sizes = (p, l, big_n)
    t = grid.t
    r_final = np.zeros((n_b, p))
    y_start = np.ascontiguousarray(x0 @ system.C1.T)
    final_start = int(np.searchsorted(t, t[-1] - _FINAL_FRACTION * float(t[-1] - t[0]),
                                      side="left"))
    scale = np.maximum(1.0, np.max(np.abs(x0), axis=1, initial=0.0))
    radius = np.full(n_b, -np.inf)
    inverses: dict[int, FloatArray] = {}
    # One table per group, reused block after block: row ``i·S + q`` of run ``b`` holds the
    # signals at grid sample ``k0 + i`` (q = 0) and at its interior stage nodes (q >= 1).
    n_slot = 1 + len(interior)
    table = np.empty((n_b, min(grid.n_steps, _BLOCK) * n_slot + 1, p + l + big_n))
    for k0 in range(0, grid.n_steps + 1, _BLOCK):
        k1 = min(grid.n_steps + 1, k0 + _BLOCK)
        n_int = min(k1, grid.n_steps) - k0  # steps of the block
        slots = np.empty((n_int, n_slot))
        slots[:, 0] = t[k0:k0 + n_int]
        if n_slot > 1:
            slots[:, 1:] = mid_times[k0:k0 + n_int]
        times = np.concatenate([slots.ravel(), t[k0 + n_int:k0 + n_int + 1]])
        sig = table[:, :times.shape[0]]
        for b, sc in enumerate(scenarios):
            _signal_block(sc, times, sizes, out=sig[b])
            radius[b] = max(radius[b], _radius(sc, times, sig[b, :, p + l:], inverses))
        if k0 == 0:
            end = [_signal_block(sc, t[-1:], sizes)[0, :p] for sc in scenarios]
            r_final = np.ascontiguousarray(np.array(end).reshape(n_b, p))
        on_grid = sig[:, ::n_slot]
        run_scale = running_scale(scale, on_grid[:, :, :p + l])  # r and ω at once
        scale = run_scale[:, -1]
        bound = np.ascontiguousarray(DIVERGENCE_FACTOR * run_scale)
        for law_t, (y_all, mem, div, sums, over, lastout, esum, recs, held) in per_law:
            kernel(k0, k1, grid.n_steps, grid.h, law_t, plant_t, tab_t, table, n_slot,
                   wmat, _BAND, final_start, r_final, y_start, bound, rec, y_all, mem, div,
                   sums, over, lastout, esum, recs, sampling, held)
    if first_call:
        logger.info("first call of the simulation kernel in this process (numba's compile "
                    "or cache load, and %d runs): %.1f s", n_b, time.perf_counter() - started)
    recorded = (np.stack([_signal_block(sc, t[::rec], sizes) for sc in scenarios]) if rec
                else np.zeros((n_b, 0, p + l + big_n)))
    return [_finish(grid, rec, recs, nbar, m, p, l, div, sums, over, lastout, esum, r_final,
                    y_start, bad, radius, recorded, scenarios[0].weights is not None)
            for (_, (_, _, div, sums, over, lastout, esum, recs, _)), bad
            in zip(per_law, unstable, strict=True)]


def _weights_matrix(sc: Scenario, nbar: int, m: int, p: int, l: int) -> FloatArray:
    w = sc.weights
    if w is None:
        return np.zeros((0, nbar + m + p + l))
    q = w.C.shape[0]
    gamma = np.zeros((q, p + l)) if w.Gamma is None else np.asarray(w.Gamma)
    return np.ascontiguousarray(np.hstack([w.C, w.D, gamma]), dtype=np.float64)


def _finish(grid: TimeGrid, rec: int, recs: FloatArray, nbar: int, m: int, p: int, l: int,
            div: np.ndarray, sums: FloatArray, over: FloatArray, lastout: np.ndarray,
            esum: FloatArray, r_final: FloatArray, y_start: FloatArray, unstable: bool,
            radius: FloatArray, sig: FloatArray, has_z: bool) -> dict[str, Any]:
    """One law's outputs of a group; ``sig`` is ``[r; ω; θ]`` at the recorded samples
    (shared by the laws of the group)."""
    t = grid.t
    last = np.where(div >= 0, div - 1, grid.n_steps)
    # A step the check found unsafe taints every run, whether or not it left the bound.
    bad = SimulationStatus.NUMERICALLY_UNSTABLE if unstable else SimulationStatus.DIVERGED
    status = np.array([bad if d >= 0 or unstable else SimulationStatus.SUCCESS for d in div],
                      dtype=object)
    t_rec = t[::rec] if rec else np.zeros(0)
    if rec:
        recs[np.arange(recs.shape[1])[None, :] * rec > last[:, None]] = np.nan
    else:
        recs = recs[:, :0]
    metrics = _metrics_from_sums(sums, over, lastout, esum, div, r_final, y_start, t, has_z)
    if unstable:  # no metric of a run the integrator cannot resolve (as the numpy back-end)
        metrics = BatchMetrics(**{k: np.full(np.shape(v), np.nan)
                                  for k, v in vars(metrics).items()})
    return {"t": t_rec, "xbar": recs[:, :, :nbar], "u": recs[:, :, nbar:nbar + m],
            "theta_hat": recs[:, :, nbar + m:], "theta": sig[:, :, p + l:],
            "reference": sig[:, :, :p], "disturbance": sig[:, :, p:p + l], "metrics": metrics,
            "status": status, "last": last,
            "diverged_time": np.where(div >= 0, t[np.clip(div, 0, grid.n_steps)], np.nan),
            "theta_radius_max": radius}


def _metrics_from_sums(sums: FloatArray, over: FloatArray, lastout: np.ndarray,
                       esum: FloatArray, div: np.ndarray, r_final: FloatArray,
                       y_start: FloatArray, t: FloatArray, has_z: bool) -> BatchMetrics:
    """:class:`BatchMetrics` from the kernel's running sums (as :func:`tracking_metrics`)."""
    size = r_final - y_start
    with np.errstate(divide="ignore", invalid="ignore"):
        ovr = np.where(size != 0, np.maximum(0.0, over) / np.abs(size) * 100.0, np.nan)
        overshoot = np.where(np.all(np.isnan(ovr), axis=1), np.nan,
                             np.nanmax(np.where(np.isnan(ovr), -np.inf, ovr), axis=1))
        n_last = t.shape[0] - 1
        settle_j = np.where(lastout < 0, 0.0,
                            np.where(lastout >= n_last, np.nan,
                                     t[np.clip(lastout + 1, 0, n_last)] - t[0]))
        settle_j = np.where(size == 0, np.nan, settle_j)
        settling = np.where(np.any(np.isnan(settle_j), axis=1), np.nan,
                            np.max(np.nan_to_num(settle_j), axis=1))
        sse = np.max(np.abs(esum / np.maximum(sums[:, 6], 1)[:, None]), axis=1)
        duration = float(t[-1] - t[0])
        rms = np.sqrt(sums[:, 3] / duration) if duration > 0 else np.zeros(sums.shape[0])
        gain = (np.where(sums[:, 5] > 0, np.sqrt(sums[:, 4] / sums[:, 5]), np.nan)
                if has_z else np.full(sums.shape[0], np.nan))
    out = {"ise": sums[:, 0], "iae": sums[:, 1], "overshoot_percent": overshoot,
           "settling_time": settling, "steady_state_error": sse, "peak_input": sums[:, 2],
           "rms_input": rms, "l2_gain": gain, "z_l2": np.sqrt(sums[:, 4]),
           "w_l2": np.sqrt(sums[:, 5])}
    bad = div >= 0
    return BatchMetrics(**{k: np.where(bad, np.nan, np.asarray(v, dtype=np.float64))
                           for k, v in out.items()})


def _numpy_batch(plant: PlantModel, law: StateFeedbackLaw, scenarios: list[Scenario],
                 grid: TimeGrid, method: Method, rec: int, unstable: bool,
                 step_check: StepCheck, opts: SimulationOptions) -> dict[str, Any]:
    """The ``"numpy"`` back-end: the NumPy stepping core of ``simulate``, run by run."""
    from .simulator import simulate

    cols: dict[str, list[Any]] = {k: [] for k in ("xbar", "u", "theta_hat", "theta",
                                                  "reference", "disturbance")}
    mets: dict[str, list[float]] = {k: [] for k in BatchMetrics.__dataclass_fields__}
    status, last, radius = [], [], []
    idx = np.arange(0, grid.n_steps + 1, rec) if rec else np.zeros(0, dtype=int)
    for sc in scenarios:
        res = simulate(plant, law, sc, dt=grid.t[-1] / grid.n_steps if grid.n_steps else 1.0,
                       method=method, backend="numpy", step_check="off" if unstable else
                       step_check, memory_limit=None, controller_update=opts.controller_update,
                       integral_rule=opts.integral_rule, sample_time=opts.sample_time)
        if unstable and res.status is not SimulationStatus.NUMERICALLY_UNSTABLE:
            res = res.relabel(SimulationStatus.NUMERICALLY_UNSTABLE)
        ok = res.status is SimulationStatus.SUCCESS
        status.append(res.status)
        last.append(res.t.shape[0] - 1)
        for k, arr in (("xbar", res.xbar), ("u", res.u - plant.u_trim),
                       ("theta_hat", res.theta_hat), ("theta", res.theta),
                       ("reference", res.reference), ("disturbance", res.disturbance)):
            full = np.full((idx.shape[0], arr.shape[1]), np.nan)
            keep = idx[idx < arr.shape[0]]
            full[:keep.shape[0]] = arr[keep]
            if k in ("theta", "reference", "disturbance") and keep.shape[0] < idx.shape[0]:
                full = _signal_block(sc, grid.t[idx], (plant.n_outputs, plant.n_disturbances,
                                                       plant.n_params))[
                    :, {"reference": slice(0, plant.n_outputs),
                        "disturbance": slice(plant.n_outputs,
                                             plant.n_outputs + plant.n_disturbances),
                        "theta": slice(plant.n_outputs + plant.n_disturbances, None)}[k]]
            cols[k].append(full)
        for k in _METRIC_NAMES:
            mets[k].append(float(getattr(res.metrics, k)) if ok else math.nan)
        z2 = _l2(res.t, res.z) if ok else math.nan
        w2 = _l2(res.t, res.exogenous) if ok else math.nan
        mets["z_l2"].append(z2)
        mets["w_l2"].append(w2)
        ell = sc.ellipsoid
        radius.append(math.nan if ell is None else float(np.max(np.linalg.norm(
            np.linalg.solve(ell.sigma, res.theta.T), axis=0))))
    return {"t": grid.t[idx], **{k: np.stack(v) for k, v in cols.items()},
            "metrics": BatchMetrics(**{k: np.asarray(v) for k, v in mets.items()}),
            "status": np.array(status, dtype=object), "last": np.asarray(last),
            "diverged_time": np.array([math.nan if s is SimulationStatus.SUCCESS else
                                       float(grid.t[i + 1]) for s, i in zip(status, last,
                                                                            strict=True)]),
            "theta_radius_max": np.asarray(radius)}


def _l2(t: FloatArray, v: FloatArray) -> float:
    return float(np.sqrt(np.trapezoid(np.sum(v * v, axis=1), t))) if t.shape[0] > 1 else 0.0
