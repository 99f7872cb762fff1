r"""Many closed-loop runs at once, each with its own ``θ(t)``, reference and disturbance.

:func:`simulate_batch` is the batch face of the one simulation core (:mod:`._core`) whose
batch of one is :func:`~adaptive_hinf.simulation.simulate`: the same grid, stages, law and
divergence rule. The ``"numba"`` back-end runs the compiled kernel (up to 64 runs per
lane group, slices of the runs on ``NUMBA_NUM_THREADS`` threads); the
``"numpy"`` back-end runs the NumPy stepping core run by run. Either way a run is computed
by the same code whatever the other runs of the batch, so its result is bit for bit
independent of its position in the batch and of how a campaign splits its runs.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import overload

import numpy as np
from numpy.typing import ArrayLike

from .._exceptions import DimensionError, ParameterError
from .._progress import NullProgress, Progress
from .._validation import FloatArray, as_finite_array
from ..control import StateFeedbackLaw
from ..control.sampled import IntegralRule
from ..models import Ellipsoid, UncertainAffineSystem
from ._core import as_plant_model, batch_fields, fly, pinned_backend, resolve_backend
from ._numba_backend import kernel_refusal
from .engine import MEMORY_LIMIT, StepCheck
from .integrators import FixedStepIntegrator, Method
from .options import (
    BACKENDS,
    Backend,
    ControllerUpdate,
    Record,
    SimulationOptions,
    options_from_keywords,
)
from .plant import PlantModel
from .results import BatchMetrics, BatchSimulationResult
from .scenario import Scenario
from .signals import Signal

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

# Re-exported here, their historical home (defined in ._core, ._numba_backend, .options
# and .results).
BACKENDS = BACKENDS
Backend = Backend
BatchMetrics = BatchMetrics
BatchSimulationResult = BatchSimulationResult
as_plant_model = as_plant_model
kernel_refusal = kernel_refusal
pinned_backend = pinned_backend
resolve_backend = resolve_backend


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


@overload
def simulate_batch(
    plant: PlantModel | UncertainAffineSystem, law: StateFeedbackLaw,
    scenarios: Sequence[Scenario], *, dt: float = ..., method: Method | FixedStepIntegrator = ...,
    record_every: int | None = ..., backend: Backend = ..., step_check: StepCheck = ...,
    memory_limit: float | None = ..., controller_update: ControllerUpdate = ...,
    integral_rule: IntegralRule = ..., sample_time: float | None = ...,
    options: SimulationOptions | None = ..., record: Record | None = ...,
    progress: Progress | None = ...
) -> BatchSimulationResult: ...


@overload
def simulate_batch(
    plant: PlantModel | UncertainAffineSystem, law: Sequence[StateFeedbackLaw],
    scenarios: Sequence[Scenario], *, dt: float = ..., method: Method | FixedStepIntegrator = ...,
    record_every: int | None = ..., backend: Backend = ..., step_check: StepCheck = ...,
    memory_limit: float | None = ..., controller_update: ControllerUpdate = ...,
    integral_rule: IntegralRule = ..., sample_time: float | None = ...,
    options: SimulationOptions | None = ..., record: Record | None = ...,
    progress: Progress | None = ...
) -> list[BatchSimulationResult]: ...


def simulate_batch(
    plant: PlantModel | UncertainAffineSystem,
    law: StateFeedbackLaw | Sequence[StateFeedbackLaw],
    scenarios: Sequence[Scenario],
    *,
    dt: float = 1e-3,
    method: Method | FixedStepIntegrator = "rk4",
    record_every: int | None = None,
    backend: Backend = "auto",
    step_check: StepCheck = "error",
    memory_limit: float | None = MEMORY_LIMIT,
    controller_update: ControllerUpdate = "continuous",
    integral_rule: IntegralRule = "forward_euler",
    sample_time: float | None = None,
    options: SimulationOptions | None = None,
    record: Record | None = None,
    progress: Progress | None = None,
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
    method : {"euler", "heun", "rk4"} or FixedStepIntegrator
    record_every : int, optional
        Keep every ``record_every``-th grid sample; by default nothing is recorded (only
        the per-run metrics), so memory stays ``O(B)``. The same as
        ``record=Record(every=record_every)``.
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
        (default: every step), at most ``t_final``. Validated as by ``simulate``
        (:class:`~adaptive_hinf.simulation.SimulationOptions`).
    options : SimulationOptions, optional
        Every setting above (``dt``, ``method``, ``backend``, ``step_check``,
        ``memory_limit``, the controller update) as one object instead of the keywords
        (``ParameterError`` if both are given). With an ``actuator`` the batch runs on
        NumPy (the kernel has no actuator model).
    record : Record, optional
        What to keep, as an object (instead of ``record_every``).
    progress : Progress, optional
        ``start(total=B·laws·n_steps, ...)``, then ``advance`` by the run-steps done.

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
    opts = options_from_keywords(
        options, "simulate_batch", dt=dt, method=method, controller_update=controller_update,
        integral_rule=integral_rule, sample_time=sample_time, backend=backend,
        step_check=step_check, memory_limit=memory_limit)
    if record is None:
        record = Record(every=record_every)
    elif record_every is not None:
        raise ParameterError("simulate_batch() got record= and record_every=: give one")
    if progress is not None and not isinstance(progress, Progress):
        raise ParameterError("progress must be a Progress object (start, advance, finish); "
                             f"got {type(progress).__name__}")
    flight = fly(plant, law, scenarios, opts, record, single=False,
                 progress=NullProgress() if progress is None else progress)
    results = [BatchSimulationResult(**fields, n_steps=flight.problem.grid.n_steps,
                                     backend=flight.backend, elapsed=flight.elapsed)
               for fields in batch_fields(flight)]
    return results[0] if isinstance(law, StateFeedbackLaw) else results
