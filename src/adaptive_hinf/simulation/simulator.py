"""Fixed-step closed-loop simulation of a plant under a state-feedback law."""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any, Literal, get_args

import numpy as np

from .._exceptions import DimensionError, ParameterError
from .._validation import FloatArray, as_matrix, as_positive_scalar, as_vector
from ..control import StateFeedbackLaw
from ..control.actuator_model import DeviationActuator
from ..control.anti_windup import AntiWindup, IntegratorProtection, compile_anti_windup
from ..control.sampled import IntegralRule, check_integral_rule
from ..models import UncertainAffineSystem
from ..plants.actuator import ActuatorLimits
from .batch import (
    BACKENDS,
    Backend,
    as_plant_model,
    kernel_refusal,
    resolve_backend,
    simulate_batch,
)
from .engine import (
    DIVERGENCE_FACTOR,
    MEMORY_LIMIT,
    STEP_CHECKS,
    SimulationStatus,
    StepCheck,
    check_memory,
    check_step_size,
    linear_loop_modes,
    running_scale,
    step_count,
    time_grid,
)
from .integrators import METHODS, Method, get_integrator
from .metrics import TrackingMetrics, tracking_metrics
from .plant import LinearUncertainPlant, PlantModel
from .scenario import Scenario
from .signals import Signal

__all__ = [
    "ControllerUpdate",
    "ProgressCallback",
    "SimulationOptions",
    "SimulationResult",
    "SimulationStatus",
    "simulate",
]

# SimulationStatus is defined in .engine and re-exported here (its historical home).
SimulationStatus = SimulationStatus

logger = logging.getLogger(__name__)

#: ``"continuous"``: the law is evaluated at every stage of the integrator (the paper's
#: continuous-time law). ``"sampled"``: once per controller period (default: every step),
#: held (zero-order hold) in between, with a discrete integral of the tracking error (a
#: digital implementation).
ControllerUpdate = Literal["continuous", "sampled"]
_UPDATES: tuple[str, ...] = get_args(ControllerUpdate)

#: ``progress(t, t_final)``, called about a hundred times during a run.
ProgressCallback = Callable[[float, float], None]

# Largest number of entries of the tabulated linear dynamics (~ 80 MB of float64).
_LINEAR_TABLE_LIMIT = 10_000_000


@dataclass(frozen=True)
class SimulationOptions:
    """Numerical settings of :func:`simulate` (validated on construction).

    Attributes
    ----------
    dt : float
        Largest step (s); the grid is uniform with ``ceil(t_final/dt)`` steps.
    method : {"euler", "heun", "rk4"}
    controller_update : {"continuous", "sampled"}
    integral_rule : {"forward_euler", "trapezoid"}
        Discrete integral of the tracking error in ``"sampled"`` mode (as in
        :class:`~adaptive_hinf.control.SampledController`); unused in ``"continuous"``
        mode, where the integral is a state of the integrator.
    sample_time : float or None
        Controller period in ``"sampled"`` mode, an integer multiple of ``dt`` (within
        1e-9 relative); ``None`` samples at every step. Must be ``None`` in
        ``"continuous"`` mode.
    actuator : ActuatorLimits or None
        Limits on the absolute input (default ``None``: none), see :func:`simulate`.
    anti_windup : AntiWindup or None
        Protection of the integral state (default ``None``; needs ``actuator``).
    backend : {"auto", "numba", "numpy"}
        The engine's back-end (see :func:`simulate`).
    step_check : {"error", "warn", "off"}
        The step-size check before the run (see :func:`simulate`).
    memory_limit : float or None
        Largest estimated memory of the run in bytes (``None``: no limit).
    """

    dt: float = 1e-3
    method: Method = "rk4"
    controller_update: ControllerUpdate = "continuous"
    integral_rule: IntegralRule = "forward_euler"
    sample_time: float | None = None
    actuator: ActuatorLimits | None = None
    anti_windup: AntiWindup | None = None
    backend: Backend = "auto"
    step_check: StepCheck = "error"
    memory_limit: float | None = MEMORY_LIMIT

    def __post_init__(self) -> None:
        if self.backend not in BACKENDS:
            raise ParameterError(f"backend must be one of {BACKENDS}; got {self.backend!r}")
        if self.step_check not in STEP_CHECKS:
            raise ParameterError(
                f"step_check must be one of {STEP_CHECKS}; got {self.step_check!r}")
        if self.actuator is not None and not isinstance(self.actuator, ActuatorLimits):
            raise ParameterError(
                f"actuator must be an ActuatorLimits or None; got {type(self.actuator).__name__}")
        if self.anti_windup is not None:
            if not isinstance(self.anti_windup, AntiWindup):
                raise ParameterError("anti_windup must be an AntiWindup or None; got "
                                     f"{type(self.anti_windup).__name__}")
            if self.actuator is None:
                raise ParameterError(
                    "anti_windup needs an actuator: pass actuator=ActuatorLimits(...) too "
                    "(without limits the applied input is the command and there is no windup)")
        object.__setattr__(self, "dt", as_positive_scalar(self.dt, "dt"))
        if self.sample_time is not None:
            ts = as_positive_scalar(self.sample_time, "sample_time")
            if self.controller_update != "sampled":
                raise ParameterError(
                    "sample_time is only meaningful with controller_update='sampled'")
            ratio = ts / self.dt
            if round(ratio) < 1 or abs(ratio - round(ratio)) > 1e-9 * ratio:
                raise ParameterError(
                    f"sample_time must be an integer multiple of dt; got sample_time={ts:g}, "
                    f"dt={self.dt:g} (ratio {ratio:.12g})")
            object.__setattr__(self, "sample_time", ts)
        if self.method not in METHODS:
            raise ParameterError(f"method must be one of {METHODS}; got {self.method!r}")
        if self.controller_update not in _UPDATES:
            raise ParameterError(
                f"controller_update must be one of {_UPDATES}; got {self.controller_update!r}")
        check_integral_rule(self.integral_rule)

    @property
    def sample_steps(self) -> int:
        """The controller period in grid steps of ``"sampled"`` mode (``sample_time / dt``;
        1 without a ``sample_time``); 0 in ``"continuous"`` mode (the law at every stage)."""
        if self.controller_update != "sampled":
            return 0
        return 1 if self.sample_time is None else round(self.sample_time / self.dt)


@dataclass(frozen=True, eq=False)
class SimulationResult:
    r"""Trajectories of a run on the grid ``t`` (``K`` samples), NaN-free.

    Attributes
    ----------
    t : ndarray, shape (K,)
    x : ndarray, shape (K, n)
        Plant state, absolute coordinates.
    xbar : ndarray, shape (K, n̄)
        ``[∫e; x - x_trim]``; in ``"sampled"`` mode the integral is the discrete one,
        constant between samples.
    u : ndarray, shape (K, m)
        Commanded input (absolute, ``u_trim + u_law``), which is the applied input when
        there is no actuator. In ``"sampled"`` mode ``u[k]`` is the value held at ``t_k``
        (updated every controller period); in ``"continuous"`` mode it is the input at
        ``t_k``.
    y : ndarray, shape (K, p)
        ``C1 x``.
    reference : ndarray, shape (K, p)
    disturbance : ndarray, shape (K, l)
    theta : ndarray, shape (K, N)
        True parameter.
    theta_hat : ndarray, shape (K, law.n_params)
        The law's estimate at ``t_k`` (zero for :class:`FixedGainLaw`).
    exogenous : ndarray, shape (K, p + l)
        ``ω_a = [r_d - C1 x_trim; ω]`` (eq 10, deviation coordinates).
    z : ndarray, shape (K, q)
        Controlled output ``C x̄ + D u_law + Γ ω_a`` (eq 11); ``q = 0`` without weights.
    metrics : TrackingMetrics
        Default metrics of the run (:func:`tracking_metrics`, computed from the
        commanded ``u``).
    status : SimulationStatus
    message : str
    options : SimulationOptions
    u_applied : ndarray, shape (K, m)
        The input the plant receives (absolute): ``u`` through the actuator's position
        and rate limits. The same array as ``u`` without an actuator.
    saturated_fraction : float
        Fraction of the samples ``t_k`` at which some applied input differs from the
        command (a position or rate limit is active); 0 without an actuator.
    """

    t: FloatArray
    x: FloatArray
    xbar: FloatArray
    u: FloatArray
    y: FloatArray
    reference: FloatArray
    disturbance: FloatArray
    theta: FloatArray
    theta_hat: FloatArray
    exogenous: FloatArray
    z: FloatArray
    metrics: TrackingMetrics
    status: SimulationStatus
    message: str
    options: SimulationOptions
    # Defaults keep older call sites valid; __post_init__ fills u_applied with u.
    u_applied: FloatArray = None  # type: ignore[assignment]
    saturated_fraction: float = 0.0

    def __post_init__(self) -> None:
        if self.u_applied is None:
            object.__setattr__(self, "u_applied", self.u)

    @property
    def integral(self) -> FloatArray:
        """The integral state ``ξ = ∫e``, shape ``(K, p)`` (a view of ``xbar``)."""
        return self.xbar[:, : self.reference.shape[1]]

    @property
    def success(self) -> bool:
        """Whether the run reached ``t_final``."""
        return self.status is SimulationStatus.SUCCESS

    def relabel(self, status: SimulationStatus, message: str | None = None
                ) -> SimulationResult:
        """The same result with another status (and message)."""
        return replace(self, status=status,
                       message=self.message if message is None else message)


def _signal_or_zero(sig: Signal | None, size: int) -> Signal:
    return Signal.constant(np.zeros(size)) if sig is None else sig


def _check_size(sig: Signal, name: str, size: int, what: str) -> None:
    if sig.size != size:
        raise DimensionError(
            f"{name} must have size {size} ({what}); got a signal of size {sig.size}")


def _check_theta_in_set(scenario: Scenario, times: FloatArray, theta: FloatArray) -> None:
    ell = scenario.ellipsoid
    if ell is None:
        return
    if ell.dim != theta.shape[1]:
        raise DimensionError(
            f"scenario.ellipsoid has dimension {ell.dim}; theta has size {theta.shape[1]}")
    radius = np.linalg.norm(np.linalg.solve(ell.sigma, theta.T), axis=0)
    bad = radius > 1.0 + 1e-9
    if np.any(bad):
        order = np.argsort(times[bad], kind="stable")
        first = int(np.nonzero(bad)[0][order[0]])
        raise ParameterError(
            f"theta(t) leaves the ellipsoid at t = {times[first]:.6g} s: "
            f"sqrt(θᵀΣ⁻²θ) = {radius[first]:.6g} > 1. Theorem 1 covers θ ∈ Δ only; pass "
            "ellipsoid=None to the Scenario to simulate outside the set on purpose.")


def _linear_tables(
    plant: PlantModel, nbar: int, m: int, p: int, c1: FloatArray, sampled: bool,
    theta: FloatArray, ref: FloatArray, dist: FloatArray,
) -> tuple[FloatArray, FloatArray, FloatArray] | None:
    """Frozen closed-loop-free matrices ``F, G, c`` at every stage time (linear plants).

    ``ẏ = F y + G u + c`` with ``y = [ξ; x]``; in sampled mode the integral row is zero
    (it is updated discretely). ``None`` if the plant is not linear or the tables would
    exceed ``_LINEAR_TABLE_LIMIT`` entries.
    """
    if not isinstance(plant, LinearUncertainPlant):
        return None
    rows = theta.shape[0]
    if rows * nbar * (nbar + m + 1) > _LINEAR_TABLE_LIMIT:
        return None
    system = plant.system
    f = np.zeros((rows, nbar, nbar))
    f[:, p:, p:] = system.A0 + np.einsum("tk,kij->tij", theta, system.A)
    g = np.zeros((rows, nbar, m))
    g[:, p:] = system.B0 + np.einsum("tk,kij->tij", theta, system.B)
    c = np.zeros((rows, nbar))
    bw = system.Bw0 + np.einsum("tk,kij->tij", theta, system.Bw)
    c[:, p:] = np.einsum("tij,tj->ti", bw, dist)
    if not sampled:
        f[:, :p, p:] = -c1
        c[:, :p] = ref
    return f, g, c


def simulate(
    plant: PlantModel | UncertainAffineSystem,
    law: StateFeedbackLaw,
    scenario: Scenario,
    *,
    dt: float = 1e-3,
    method: Method = "rk4",
    controller_update: ControllerUpdate = "continuous",
    integral_rule: IntegralRule = "forward_euler",
    sample_time: float | None = None,
    actuator: ActuatorLimits | None = None,
    anti_windup: AntiWindup | None = None,
    progress: ProgressCallback | None = None,
    backend: Backend = "auto",
    step_check: StepCheck = "error",
    memory_limit: float | None = MEMORY_LIMIT,
) -> SimulationResult:
    r"""Simulate the closed loop ``u = u_trim + law(x̄)`` with ``x̄ = [∫e; x - x_trim]``.

    The loop is the augmented system (10) in closed loop with the law:
    ``d/dt ∫e = r_d - C1 x`` and ``ẋ = f(x, u, ω, θ)`` (``= A(θ)x + B(θ)u + B_ω(θ)ω`` for a
    linear plant), integrated with a fixed-step explicit Runge-Kutta method.

    Parameters
    ----------
    plant : PlantModel or UncertainAffineSystem
        :class:`LinearUncertainPlant` or :class:`NonlinearPlant`; an
        :class:`~adaptive_hinf.models.UncertainAffineSystem` is wrapped in
        :class:`LinearUncertainPlant`.
    law : StateFeedbackLaw
        :class:`~adaptive_hinf.control.AdaptiveLaw` or
        :class:`~adaptive_hinf.control.FixedGainLaw`.
    scenario : Scenario
    dt : float, optional
        Largest step, default ``1e-3``; the grid is uniform with ``ceil(t_final/dt)``
        steps.
    method : {"euler", "heun", "rk4"}, optional
    controller_update : {"continuous", "sampled"}, optional
        ``"continuous"`` (default) evaluates the law at every stage; the held value of
        law (17) is the memory at the start of the step. ``"sampled"`` evaluates it once
        per controller period (``sample_time``, default one step) and holds ``u`` in
        between; the tracking-error integral is then discrete (``integral_rule``), as in
        :class:`~adaptive_hinf.control.SampledController` with the same period.
    integral_rule : {"forward_euler", "trapezoid"}, optional
        Only for ``"sampled"``.
    sample_time : float, optional
        Only for ``"sampled"``: the controller period, an integer multiple ``s`` of
        ``dt``; the law and the discrete integral are updated every ``s`` steps and ``u``
        is held in between (default: every step). The period used is ``s`` times the grid
        step.
    actuator : ActuatorLimits, optional
        Limits on the *absolute* input ``u_trim + u_law`` (default ``None``: none, the
        paper's case, bit for bit). The command is saturated into ``[lower, upper]``
        and, with a finite ``rate``, slewed at most ``rate`` per second:

        * ``"continuous"``: the actuator position ``a`` is a state advanced with the
          plant. Within a step from ``t_k`` the input applied at the stage time
          ``t_k + c h`` is ``a_k + clip(sat(u_cmd) - a_k, -ρ c h, ρ c h)`` with ``u_cmd``
          the law at that stage (the ideal slew-rate limiter, first-order free, exact
          for a command held over the step), and ``a_{k+1}`` is the same expression at
          ``t_{k+1}`` with ``c = 1``. Every step of every integrator thus moves the
          input by at most ``ρ h``.
        * ``"sampled"``: a discrete slew-rate limiter on the held command, as in
          :class:`~adaptive_hinf.control.SampledController`:
          ``a_k = a_{k-1} + clip(sat(u_cmd,k) - a_{k-1}, -ρ T, ρ T)``, held over the period.

        The actuator starts at its first saturated command (at rest at ``t = 0``).
        ``u`` of the result stays the command; ``u_applied`` is what the plant receives.
    anti_windup : AntiWindup, optional
        Protection of the integral state (default ``None``; needs ``actuator`` and a law
        with ``K0``): in ``"continuous"`` mode
        ``ξ̇ = e + k_aw K_I⁺ (u_applied - u_cmd)`` (back-calculation) or ``ξ̇_i = 0``
        while the error drives a limited input further into its limit (conditional);
        in ``"sampled"`` mode the discrete laws of
        :class:`~adaptive_hinf.control.SampledController`.
    progress : callable, optional
        ``progress(t, t_final)``.
    backend : {"auto", "numba", "numpy"}, optional
        ``"numba"``: the compiled kernel of :func:`simulate_batch` (the linear plant, a
        :class:`~adaptive_hinf.control.AdaptiveLaw` or
        :class:`~adaptive_hinf.control.FixedGainLaw`, ``"continuous"`` mode, no actuator);
        ``"numpy"``: the NumPy stepping core (every plant, mode and option);
        ``"auto"`` (default): numba where it applies and is installed, once the kernel is
        built in the process or the work pays for getting it (the NumPy runs of this
        process reach 20,000 run-steps when numba's cache holds the kernel, 1,000,000,
        about 100 runs of 10 s at 1 kHz, when it must be compiled); NumPy otherwise. A
        compile is announced through :mod:`logging` (WARNING). The two agree to rounding
        (where law (17) switches, an estimate may flip one step apart; the tests state
        the tolerances).
    step_check : {"error", "warn", "off"}, optional
        Before running, the frozen loops (the linear plant at the samples of ``θ(t)``
        under ``K0`` and under the gains at the corners of the law's ellipsoid) are held
        against the integrator's stability region
        (:func:`~adaptive_hinf.simulation.engine.check_step_size`): ``"error"`` (default)
        refuses a ``dt`` with which the integration itself would blow up (the message
        gives the largest safe ``dt``), ``"warn"`` warns and runs (a run that then leaves
        the bound is ``NUMERICALLY_UNSTABLE``), ``"off"`` skips the check. Nonlinear
        plants are not checked.
    memory_limit : float or None, optional
        Refuse a run whose arrays would need more than this many bytes (default 2 GiB,
        e.g. ``t_final/dt > ~10⁷`` for the paper's sizes); ``None`` lifts the limit.

    Returns
    -------
    SimulationResult
        With ``status`` ``DIVERGED`` (arrays truncated) if the state becomes non-finite
        or exceeds ``DIVERGENCE_FACTOR = 1e5`` times the scale of the scenario
        (``max(1, |x0|, |x_trim|, |u_trim|)`` and the largest ``|r_d|``, ``|ω|`` so far),
        ``NUMERICALLY_UNSTABLE`` when the step-size check had flagged ``dt`` (also for a
        run that reaches ``t_final``: its numbers are not evidence either way).

    Raises
    ------
    DimensionError
        If sizes of plant, law and scenario disagree (e.g. a reference of the wrong size).
    ParameterError
        For a non-positive ``dt``, an unknown option string, ``θ(t)`` outside
        ``scenario.ellipsoid``, ``anti_windup`` without ``actuator``, or a trim input
        outside the actuator limits.
    NonFiniteError
        If a signal is NaN/inf at some evaluated time.

    Examples
    --------
    >>> from adaptive_hinf.control import FixedGainLaw
    >>> from adaptive_hinf.plants import PAPER_GAINS, paper_yaw_system
    >>> from adaptive_hinf.simulation import LinearUncertainPlant
    >>> from adaptive_hinf.workflows import paper_scenario
    >>> res = simulate(LinearUncertainPlant(paper_yaw_system()),
    ...                FixedGainLaw([PAPER_GAINS["K0"]], n_params=3), paper_scenario())
    >>> res.success, res.x.shape, round(float(res.y[-1, 0]), 3)
    (True, (10001, 2), 20.0)
    """
    opts = SimulationOptions(dt=dt, method=method, controller_update=controller_update,
                             integral_rule=integral_rule, sample_time=sample_time,
                             actuator=actuator, anti_windup=anti_windup, backend=backend,
                             step_check=step_check, memory_limit=memory_limit)
    plant = as_plant_model(plant)
    setup = _prepare(plant, law, scenario)
    why = kernel_refusal(plant, law, method=opts.method,
                         continuous=opts.controller_update == "continuous",
                         actuator=opts.actuator)
    compiled = resolve_backend(opts.backend, compiled_ok=not why, why=why,
                               work=step_count(scenario.t_final, opts.dt)) == "numba"
    unstable = _check_before_run(plant, law, scenario, setup, opts, check_step=not compiled)
    if compiled:  # simulate_batch runs the step-size check itself
        return _simulate_compiled(plant, law, scenario, setup, opts, progress)
    grid = _tabulate(plant, scenario, setup, opts)
    run = _integrate(plant, law, setup, grid, opts, progress, unstable)
    return _assemble(setup, grid, run, opts)


def _check_before_run(plant: PlantModel, law: StateFeedbackLaw, scenario: Scenario,
                      setup: _Setup, opts: SimulationOptions, *, check_step: bool) -> bool:
    """The size and step-size checks of :func:`simulate`; ``True`` if the step is unsafe."""
    if opts.sample_time is not None and opts.sample_time > scenario.t_final:
        raise ParameterError(
            f"sample_time = {opts.sample_time:g} s is longer than t_final = "
            f"{scenario.t_final:g} s: the controller would act once; give a period shorter "
            "than the run")
    n_steps = step_count(scenario.t_final, opts.dt)
    stages = len(get_integrator(opts.method).nodes)
    width = (2 * setup.nbar + 3 * setup.m + 3 * setup.p + 2 * setup.l + 2 * setup.big_n
             + setup.wc.shape[0] + stages * (setup.p + setup.l + setup.big_n))
    if isinstance(plant, LinearUncertainPlant):
        width += stages * min(setup.nbar * (setup.nbar + setup.m + 1),
                              _LINEAR_TABLE_LIMIT // max(1, n_steps * stages))
    check_memory(8.0 * (n_steps + 1) * width, opts.memory_limit,
                 f"simulate over {scenario.t_final:g} s at dt = {opts.dt:g} "
                 f"({n_steps} steps)")
    grid = time_grid(scenario.t_final, opts.dt)
    if not check_step or opts.step_check == "off" or not isinstance(plant, LinearUncertainPlant):
        return False
    sample_t = grid.t[:: max(1, grid.n_steps // 64)]
    thetas = setup.theta.sample(sample_t, name="theta")
    try:
        arrays = law.law_arrays()
    except ParameterError:
        arrays = None
    modes = linear_loop_modes(plant.system, arrays, thetas,
                              sampled=opts.controller_update == "sampled")
    report = check_step_size(get_integrator(opts.method), modes, grid, check=opts.step_check)
    return not report.safe


def _simulate_compiled(plant: PlantModel, law: StateFeedbackLaw, scenario: Scenario,
                       setup: _Setup, opts: SimulationOptions,
                       progress: ProgressCallback | None) -> SimulationResult:
    """The ``"numba"`` back-end: one run of :func:`simulate_batch`, recorded everywhere."""
    sc = scenario if scenario.x0 is not None else scenario.replace(x0=setup.x0)
    res = simulate_batch(plant, law, [sc], dt=opts.dt, method=opts.method, record_every=1,
                         backend="numba", step_check=opts.step_check,
                         memory_limit=opts.memory_limit)
    last = int(res.last[0])
    keep = slice(0, last + 1)
    status = res.status[0]
    message = "reached t_final"
    if status is SimulationStatus.NUMERICALLY_UNSTABLE and last == res.n_steps:
        message = _UNSTABLE_TO_THE_END
    elif status is not SimulationStatus.SUCCESS:
        message = _diverged_message(status, float(res.t[min(last + 1, res.n_steps)]),
                                    float(res.t[last]))
    grid = _Grid(t=res.t, h=float(res.t[1] - res.t[0]), reference=res.reference[0],
                 disturbance=res.disturbance[0], theta=res.theta[0], stages=[],
                 linear_stages=None)
    run = _Run(xbar=res.xbar[0, keep], u_dev=res.u[0, keep], theta_hat=res.theta_hat[0, keep],
               last=last, status=status, message=message)
    if progress is not None:
        progress(float(res.t[last]), float(res.t[-1]))
    return _assemble(setup, grid, run, opts)


#: The message of a run that reached ``t_final`` with a step the check found unsafe.
_UNSTABLE_TO_THE_END = (
    "reached t_final, but the integration is numerically unstable with this dt (see the "
    "step-size warning): a mode the integrator amplifies spuriously makes the numbers say "
    "nothing about the system, so the run is not a success")


def _diverged_message(status: SimulationStatus, t_out: float, t_last: float) -> str:
    what = ("the integration is numerically unstable with this dt (see the step-size "
            "warning); the numbers say nothing about the system"
            if status is SimulationStatus.NUMERICALLY_UNSTABLE else "the state diverged")
    msg = (f"{what}: |x̄| > {DIVERGENCE_FACTOR:g} × the scenario's scale, or non-finite, at "
           f"t = {t_out:.6g} s; arrays stop at t = {t_last:.6g} s")
    logger.warning("simulation stopped: %s", msg)
    return msg


@dataclass(frozen=True, eq=False)
class _Setup:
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
class _Grid:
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
class _Run:
    xbar: FloatArray
    u_dev: FloatArray
    theta_hat: FloatArray
    last: int
    status: SimulationStatus
    message: str
    u_applied_dev: FloatArray | None = None


def _prepare(plant: PlantModel, law: StateFeedbackLaw, scenario: Scenario) -> _Setup:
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
    return _Setup(n=n, m=m, p=p, l=l, big_n=big_n, c1=c1, x_trim=x_trim, u_trim=u_trim,
                  x0=x0, reference=scenario.reference, disturbance=dist, theta=theta,
                  wc=wc, wd=wd, wg=wg)


def _by_node(nodes: tuple[float, ...], interior: list[float], groups: list[FloatArray]
             ) -> list[tuple[FloatArray, int]]:
    """Map each stage node to (table, offset); groups[0] is on the grid."""
    table = {0.0: (groups[0], 0), 1.0: (groups[0], 1)}
    for i, c in enumerate(interior):
        table[c] = (groups[i + 1], 0)
    return [table[c] for c in nodes]


def _tabulate(plant: PlantModel, scenario: Scenario, setup: _Setup,
              opts: SimulationOptions) -> _Grid:
    nodes = get_integrator(opts.method).nodes
    t_final = scenario.t_final
    n_steps = max(1, math.ceil(t_final / opts.dt - 1e-9))
    h = t_final / n_steps
    t = np.arange(n_steps + 1, dtype=np.float64) * h
    t[-1] = t_final
    interior = sorted({c for c in nodes if 0.0 < c < 1.0})
    node_times = [t] + [t[:-1] + c * h for c in interior]
    all_times = np.concatenate(node_times)
    ref = setup.reference.sample(all_times, name="reference")
    dist = setup.disturbance.sample(all_times, name="disturbance")
    theta = setup.theta.sample(all_times, name="theta")
    _check_theta_in_set(scenario, all_times, theta)
    splits = np.cumsum([len(tt) for tt in node_times])[:-1]

    def staged(*arrays: FloatArray) -> list[tuple[tuple[FloatArray, ...], int]]:
        per_array = [_by_node(nodes, interior, np.split(a, splits)) for a in arrays]
        return [(tuple(pa[j][0] for pa in per_array), per_array[0][j][1])
                for j in range(len(nodes))]

    sampled = opts.controller_update == "sampled"
    linear = _linear_tables(plant, setup.nbar, setup.m, setup.p, setup.c1, sampled, theta,
                            ref, dist)
    grid_ref, grid_dist, grid_theta = (a[: t.shape[0]] for a in (ref, dist, theta))
    return _Grid(t=t, h=h, reference=grid_ref, disturbance=grid_dist, theta=grid_theta,
                 stages=staged(ref, dist, theta),
                 linear_stages=None if linear is None else staged(*linear))


def _derivative_function(
    plant: PlantModel, setup: _Setup, grid: _Grid, stage_c: Any, sampled: bool,
    step: list[int],
) -> Callable[[int, FloatArray, FloatArray], FloatArray]:
    """``derivative(j, y, u_dev)``: ẏ at stage ``j`` of the step ``step[0]``.

    Linear plants (trim at the origin) use the tabulated ``ẏ = F(t) y + G(t) u + c(t)``;
    other plants call ``plant.rhs`` in absolute coordinates. In ``"sampled"`` mode the
    integral's derivative is zero (the discrete integral is updated by the loop).
    """
    p, nbar, c1 = setup.p, setup.nbar, setup.c1
    t, h = grid.t, grid.h
    if grid.linear_stages is not None:
        lin = grid.linear_stages

        def linear(j: int, ys: FloatArray, u_dev: FloatArray) -> FloatArray:
            (f_tab, g_tab, c_tab), off = lin[j]
            i = step[0] + off
            return np.asarray(f_tab[i] @ ys + g_tab[i] @ u_dev + c_tab[i])

        return linear
    gen = grid.stages
    rhs = plant.rhs
    u_trim = setup.u_trim

    def general(j: int, ys: FloatArray, u_dev: FloatArray) -> FloatArray:
        (r_tab, w_tab, th_tab), off = gen[j]
        k = step[0]
        i = k + off
        x = ys[p:]
        out = np.empty(nbar)
        out[:p] = 0.0 if sampled else r_tab[i] - c1 @ x
        out[p:] = rhs(t[k] + stage_c[j] * h, x, u_trim + u_dev, w_tab[i], th_tab[i])
        return out

    return general


@dataclass
class _Loop:
    """The moving parts of the NumPy time loop at grid sample ``k``.

    ``memory`` is the law's memory, ``u`` the command and ``a`` the applied input at
    ``t_k`` (deviation coordinates; ``a`` is ``u`` without an actuator); ``xi``, ``e``,
    ``c``, ``v`` are the integral, error, command and applied input of the last sample
    (``"sampled"`` mode).
    """

    memory: FloatArray
    u: FloatArray
    a: FloatArray
    xi: FloatArray
    e: FloatArray
    c: FloatArray
    v: FloatArray


def _stage_function(law: StateFeedbackLaw, setup: _Setup, derivative: Any, loop: _Loop,
                    act: DeviationActuator | None, prot: IntegratorProtection | None,
                    sampled: bool, nodes: tuple[float, ...], h: float,
                    ) -> Callable[[int, FloatArray], FloatArray]:
    """``stage(j, y)``: the law (every stage unless sampled), the actuator, the plant and the
    anti-windup correction, in this order."""
    p = setup.p
    shift = np.concatenate([np.zeros(p), setup.x_trim])
    law_eval = law._evaluate

    def stage(j: int, ys: FloatArray) -> FloatArray:
        if sampled:
            return derivative(j, ys, loop.a)
        cmd = law_eval(ys - shift, loop.memory)[0]
        if act is None:
            return derivative(j, ys, cmd)
        target = act.saturate(cmd)
        applied = act.slew(loop.a, target, nodes[j] * h) if act.has_rate else target
        out = derivative(j, ys, applied)
        if prot is not None:
            out[:p] = prot.rate(out[:p], cmd, applied)
        return out

    return stage


def _integrate(plant: PlantModel, law: StateFeedbackLaw, setup: _Setup, grid: _Grid,
               opts: SimulationOptions, progress: ProgressCallback | None,
               unstable: bool) -> _Run:
    """The NumPy time loop: every plant, law, mode, actuator (a no-op without one)."""
    integrator = get_integrator(opts.method)
    p, m, nbar, c1 = setup.p, setup.m, setup.nbar, setup.c1
    t, h = grid.t, grid.h
    n_steps = t.shape[0] - 1
    shift = np.concatenate([np.zeros(p), setup.x_trim])
    sampled = opts.controller_update == "sampled"
    sub = max(1, opts.sample_steps)  # the law every sub-th step (1: continuous)
    ts = sub * h  # controller period
    act = None if opts.actuator is None else DeviationActuator(opts.actuator, setup.u_trim)
    prot: IntegratorProtection | None = None if act is None else compile_anti_windup(
        law, p, opts.anti_windup, actuator=opts.actuator, period=ts)
    xs, us, ths = np.empty((n_steps + 1, nbar)), np.empty((n_steps + 1, m)), \
        np.empty((n_steps + 1, law.n_params))
    uas = None if act is None else np.empty((n_steps + 1, m))
    zero_p, zero_m = np.zeros(p), np.zeros(m)
    loop = _Loop(law.initial_memory(), zero_m, zero_m, zero_p, zero_p, zero_m, zero_m)
    step = [0]  # the current step index, read by ``derivative``
    derivative = _derivative_function(plant, setup, grid, integrator.nodes, sampled, step)
    stage = _stage_function(law, setup, derivative, loop, act, prot, sampled,
                            integrator.nodes, h)
    bound = DIVERGENCE_FACTOR * running_scale(
        np.array([max(1.0, *np.abs(setup.x0), *np.abs(setup.x_trim), *np.abs(setup.u_trim))]),
        grid.reference[None], grid.disturbance[None])[0]
    y = np.concatenate([np.zeros(p), setup.x0])
    status, message = SimulationStatus.SUCCESS, "reached t_final"
    report_every = max(1, n_steps // 100)
    last = n_steps
    for k in range(n_steps + 1):
        step[0] = k
        if not sampled or k % sub == 0:
            _update_law(law, loop, y - shift, y, grid.reference[k], c1, act, k, ts, sampled)
        xs[k], us[k], ths[k] = y - shift, loop.u, law.theta_hat(loop.memory)
        if uas is not None:
            uas[k] = loop.a
        if k == n_steps:
            break
        y_next = _one_step(integrator, stage, derivative, y, h, loop, prot, sampled, p)
        if sampled:
            _integral_update(y, y_next, loop, prot, c1, grid.reference[k + 1], ts,
                             (k + 1) % sub != 0, opts.integral_rule == "trapezoid")
        if not float(np.max(np.abs(y_next))) <= bound[k + 1]:  # also catches NaN
            status = (SimulationStatus.NUMERICALLY_UNSTABLE if unstable
                      else SimulationStatus.DIVERGED)
            message = _diverged_message(status, float(t[k + 1]), float(t[k]))
            last = k
            break
        y = y_next
        if progress is not None and k % report_every == 0:
            progress(float(t[k]), float(t[-1]))
    if progress is not None:
        progress(float(t[last]), float(t[-1]))
    if unstable and status is SimulationStatus.SUCCESS:
        status, message = SimulationStatus.NUMERICALLY_UNSTABLE, _UNSTABLE_TO_THE_END
    keep = slice(0, last + 1)
    return _Run(xbar=xs[keep], u_dev=us[keep], theta_hat=ths[keep], last=last,
                status=status, message=message,
                u_applied_dev=None if uas is None else uas[keep])


def _update_law(law: StateFeedbackLaw, loop: _Loop, xbar: FloatArray, y: FloatArray,
                ref: FloatArray, c1: FloatArray, act: DeviationActuator | None, k: int,
                ts: float, sampled: bool) -> None:
    """Evaluate the law at a grid sample (every step, or every controller period)."""
    loop.u, loop.memory = law._evaluate(xbar, loop.memory)
    if act is None:
        loop.a = loop.u
    else:
        target = act.saturate(loop.u)
        loop.a = target if k == 0 or not act.has_rate else act.slew(loop.a, target, ts)
    if sampled:
        p = c1.shape[0]
        loop.xi, loop.e = y[:p].copy(), ref - c1 @ y[p:]
        loop.c, loop.v = loop.u, loop.a


def _one_step(integrator: Any, stage: Callable[[int, FloatArray], FloatArray],
              derivative: Any, y: FloatArray, h: float, loop: _Loop,
              prot: IntegratorProtection | None, sampled: bool, p: int) -> FloatArray:
    """One step of the integrator (NaN if the plant's right-hand side overflows)."""
    try:
        k1 = derivative(0, y, loop.a)
        if prot is not None and not sampled:
            k1[:p] = prot.rate(k1[:p], loop.u, loop.a)
        return integrator.step(stage, y, h, k1)
    except (OverflowError, FloatingPointError):
        # a plant whose right-hand side overflows has diverged: the caller says so
        return np.full_like(y, np.nan)


def _integral_update(y: FloatArray, y_next: FloatArray, loop: _Loop,
                     prot: IntegratorProtection | None, c1: FloatArray, ref_next: FloatArray,
                     ts: float, between: bool, trapezoid: bool) -> None:
    """The discrete integral of ``"sampled"`` mode, in place in ``y_next``."""
    p = c1.shape[0]
    if between:
        y_next[:p] = y[:p]  # the discrete integral changes at samples only
        return
    if trapezoid:
        delta = (0.5 * ts) * (loop.e + (ref_next - c1 @ y_next[p:]))
    else:
        delta = ts * loop.e
    y_next[:p] = loop.xi + (delta if prot is None else prot.increment(delta, loop.c, loop.v, ts))


def _assemble(setup: _Setup, grid: _Grid, run: _Run, opts: SimulationOptions
              ) -> SimulationResult:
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
