"""One run's frame, shared by the simulation core and both back-ends.

The validated set-up of a run (:class:`Setup`, from :func:`prepare`), its raw trajectories
(:class:`RawRun`), their assembly into a :class:`SimulationResult` (:func:`assemble`), the
messages of a stopped run, and the problem a back-end is handed (:class:`Problem`) with
what it returns (:class:`Flown`) and the interface it implements (:class:`EngineBackend`).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from .._exceptions import DimensionError, ParameterError
from .._progress import Progress
from .._validation import FloatArray, as_matrix, as_vector
from ..control import StateFeedbackLaw
from .engine import DIVERGENCE_FACTOR, SimulationStatus, TimeGrid
from .metrics import tracking_metrics
from .options import Record, SimulationOptions
from .plant import PlantModel
from .results import SimulationResult
from .scenario import Scenario
from .signals import Signal

__all__ = ["UNSTABLE_TO_THE_END", "EngineBackend", "Flown", "Problem", "RawRun", "RunGrid",
           "Setup", "assemble", "diverged_message", "prepare", "signal_block",
           "signal_parts"]

logger = logging.getLogger(__name__)


def _signal_or_zero(sig: Signal | None, size: int) -> Signal:
    return Signal.constant(np.zeros(size)) if sig is None else sig


def _check_size(sig: Signal, name: str, size: int, what: str) -> None:
    if sig.size != size:
        raise DimensionError(
            f"{name} must have size {size} ({what}); got a signal of size {sig.size}")


#: The message of a run that reached ``t_final`` with a step the check found unsafe.
UNSTABLE_TO_THE_END = (
    "reached t_final, but the integration is numerically unstable with this dt (see the "
    "step-size warning): a mode the integrator amplifies spuriously makes the numbers say "
    "nothing about the system, so the run is not a success")


def diverged_message(status: SimulationStatus, t_out: float, t_last: float) -> str:
    """The message of a run stopped at ``t_out`` (logged as a warning)."""
    what = ("the integration is numerically unstable with this dt (see the step-size "
            "warning); the numbers say nothing about the system"
            if status is SimulationStatus.NUMERICALLY_UNSTABLE else "the state diverged")
    msg = (f"{what}: |x̄| > {DIVERGENCE_FACTOR:g} × the scenario's scale, or non-finite, at "
           f"t = {t_out:.6g} s; arrays stop at t = {t_last:.6g} s")
    logger.warning("simulation stopped: %s", msg)
    return msg


@dataclass(frozen=True, eq=False)
class Setup:
    """Validated dimensions and constant matrices of one run."""

    n: int
    m: int
    p: int
    l: int
    big_n: int
    c1: FloatArray
    x_trim: FloatArray
    u_trim: FloatArray
    x0: FloatArray
    reference: Signal
    disturbance: Signal
    theta: Signal
    wc: FloatArray
    wd: FloatArray
    wg: FloatArray

    @property
    def nbar(self) -> int:
        return self.p + self.n


@dataclass(frozen=True, eq=False)
class RunGrid:
    """The time grid and the signals tabulated at every stage time.

    ``stages[j] = (tables, offset)``: the values at stage ``j`` of step ``k`` are
    ``tables[k + offset]`` (``offset = 1`` for a stage at the end of the step).
    """

    t: FloatArray
    h: float
    reference: FloatArray  # on the grid t
    disturbance: FloatArray
    theta: FloatArray
    stages: list[tuple[tuple[FloatArray, ...], int]]
    linear_stages: list[tuple[tuple[FloatArray, ...], int]] | None


@dataclass(frozen=True, eq=False)
class RawRun:
    """A back-end's trajectories of one run up to its sample ``last`` (deviation
    coordinates), with its status and message."""

    xbar: FloatArray
    u_dev: FloatArray
    theta_hat: FloatArray
    last: int
    status: SimulationStatus
    message: str
    u_applied_dev: FloatArray | None = None


def prepare(plant: PlantModel, law: StateFeedbackLaw, scenario: Scenario) -> Setup:
    """Validate one run (types, sizes of plant, law and scenario) and its constants."""
    if not isinstance(scenario, Scenario):
        raise ParameterError(f"scenario must be a Scenario; got {type(scenario).__name__}")
    if not isinstance(law, StateFeedbackLaw):
        raise ParameterError(f"law must be a StateFeedbackLaw; got {type(law).__name__}")
    if not isinstance(plant, PlantModel):
        raise ParameterError(f"plant must implement PlantModel; got {type(plant).__name__}")
    n, m, p = plant.n_states, plant.n_inputs, plant.n_outputs
    l, big_n = plant.n_disturbances, plant.n_params
    nbar = p + n
    if law.n_states != nbar:
        raise DimensionError(
            f"law acts on n̄ = {law.n_states} states; the plant gives p + n = {p} + {n} = "
            f"{nbar}")
    if law.n_inputs != m:
        raise DimensionError(f"law gives {law.n_inputs} inputs; the plant has m = {m}")
    c1 = as_matrix(plant.C1, "plant.C1", (p, n))
    x_trim = as_vector(plant.x_trim, "plant.x_trim", n)
    u_trim = as_vector(plant.u_trim, "plant.u_trim", m)
    _check_size(scenario.reference, "reference", p, "plant outputs p")
    dist = _signal_or_zero(scenario.disturbance, l)
    _check_size(dist, "disturbance", l, "plant disturbances l")
    theta = _signal_or_zero(scenario.theta, big_n)
    _check_size(theta, "theta", big_n, "plant parameters N")
    x0 = x_trim.copy() if scenario.x0 is None else as_vector(scenario.x0, "x0", n)
    weights = scenario.weights
    if weights is not None:
        wc = as_matrix(weights.C, "weights.C", (None, nbar))
        q = wc.shape[0]
        wd = as_matrix(weights.D, "weights.D", (q, m))
        wg = (np.zeros((q, p + l)) if weights.Gamma is None
              else as_matrix(weights.Gamma, "weights.Gamma", (q, p + l)))
    else:
        wc, wd, wg = np.zeros((0, nbar)), np.zeros((0, m)), np.zeros((0, p + l))
    return Setup(n=n, m=m, p=p, l=l, big_n=big_n, c1=c1, x_trim=x_trim, u_trim=u_trim,
                  x0=x0, reference=scenario.reference, disturbance=dist, theta=theta,
                  wc=wc, wd=wd, wg=wg)


def assemble(setup: Setup, grid: RunGrid, run: RawRun, opts: SimulationOptions
             ) -> SimulationResult:
    """The :class:`SimulationResult` of a run's raw trajectories (read-only arrays, the
    default metrics from the commanded input)."""
    keep = slice(0, run.last + 1)
    c1 = setup.c1
    xbar = run.xbar
    x = xbar[:, setup.p:] + setup.x_trim
    y = x @ c1.T
    ref = grid.reference[keep]
    dist = grid.disturbance[keep]
    exo = np.hstack([ref - c1 @ setup.x_trim, dist])
    z = xbar @ setup.wc.T + run.u_dev @ setup.wd.T + exo @ setup.wg.T
    u = run.u_dev + setup.u_trim
    has_z = z.shape[1] > 0
    # input metrics on the deviation from the trim input (the law's output), see metrics.py
    metrics = tracking_metrics(grid.t[keep], ref, y, run.u_dev, z=z if has_z else None,
                               exogenous=exo if has_z else None)
    out = {"t": grid.t[keep], "x": x, "xbar": xbar, "u": u, "y": y, "reference": ref,
           "disturbance": dist, "theta": grid.theta[keep], "theta_hat": run.theta_hat,
           "exogenous": exo, "z": z}
    saturated_fraction = 0.0
    if run.u_applied_dev is not None:
        out["u_applied"] = run.u_applied_dev + setup.u_trim
        limited = np.any(run.u_applied_dev != run.u_dev, axis=1)
        saturated_fraction = float(np.mean(limited))
    frozen = {}
    for name, arr in out.items():
        arr = np.ascontiguousarray(arr)
        arr.setflags(write=False)
        frozen[name] = arr
    return SimulationResult(**frozen, metrics=metrics, status=run.status,
                            message=run.message, options=opts,
                            saturated_fraction=saturated_fraction)


def signal_parts(sc: Scenario, times: FloatArray
                 ) -> tuple[FloatArray, FloatArray | None, FloatArray | None]:
    """``r``, ``ω`` and ``θ`` of one scenario at ``times``, shapes ``(T, p)``, ``(T, l)``,
    ``(T, N)`` (``None`` for an absent signal, zero); the columns of :func:`signal_block`."""
    return (sc.reference.sample(times, name="reference"),
            None if sc.disturbance is None else sc.disturbance.sample(times,
                                                                       name="disturbance"),
            None if sc.theta is None else sc.theta.sample(times, name="theta"))


def signal_block(sc: Scenario, times: FloatArray, sizes: tuple[int, int, int],
                 out: FloatArray | None = None,
                 parts: tuple[FloatArray, FloatArray | None, FloatArray | None] | None = None
                 ) -> FloatArray:
    """``[r; ω; θ]`` of one scenario at ``times``, shape ``(T, p + l + N)`` (written into
    ``out`` when given: one table per group of runs, reused block after block; from
    ``parts``, the scenario's :func:`signal_parts` at ``times``, when given)."""
    p, l, big_n = sizes
    if out is None:
        out = np.empty((times.shape[0], p + l + big_n))
    # column by column: a strided 1-D copy each, about twice as fast as a (T, k) block
    for start, values, size in zip((0, p, p + l), signal_parts(sc, times) if parts is None
                                   else parts, sizes, strict=True):
        for c in range(size):
            out[:, start + c] = 0.0 if values is None else values[:, c]
    return out


@dataclass(frozen=True, eq=False)
class Problem:
    """What the core hands a back-end: every law flown over every scenario on one grid.

    ``single`` marks :func:`simulate`'s call (one run, every sample recorded, a full
    :class:`SimulationResult` wanted).
    """

    plant: PlantModel
    laws: tuple[StateFeedbackLaw, ...]
    scenarios: tuple[Scenario, ...]
    options: SimulationOptions
    record: Record
    grid: TimeGrid
    single: bool


@dataclass(frozen=True, eq=False)
class Flown:
    """What a back-end returns for one law: the full per-run results (``runs``, the NumPy
    back-end) or the fields of a :class:`BatchSimulationResult` at the problem's
    :class:`Record` (``batch``, the compiled back-end). The core turns either into
    either face."""

    runs: list[SimulationResult] | None = None
    batch: dict[str, Any] | None = None


class EngineBackend(Protocol):
    """The interface of a back-end of the simulation core (NumPy, numba)."""

    name: str

    def refusal(self, plant: PlantModel, law: StateFeedbackLaw, options: SimulationOptions,
                *, single: bool) -> str:
        """Why this back-end cannot fly ``law`` on ``plant`` (``""`` if it can)."""
        ...

    def available(self) -> bool:
        """Whether the back-end can run in this process (its dependency is installed)."""
        ...

    def run(self, problem: Problem, unstable: list[bool], progress: Progress) -> list[Flown]:
        """Fly every law of ``problem`` (``unstable[i]``: the step check flagged law ``i``);
        report finished run-steps to ``progress.advance``."""
        ...
