"""The NumPy back-end of the simulation core: one time loop for every plant and option.

The loop's stages are the law (at every stage, or once per controller period in
``"sampled"`` mode), the actuator (a no-op without one), the plant and the anti-windup
correction. It runs every plant (:class:`NonlinearPlant` through its callback), every
registered integrator and every option; the core (:mod:`._core`) calls
:meth:`NumpyBackend.run`, never the public :func:`simulate`.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._exceptions import DimensionError, ParameterError
from .._progress import Progress
from .._validation import FloatArray
from ..control import StateFeedbackLaw
from ..control.actuator_model import DeviationActuator
from ..control.anti_windup import IntegratorProtection, compile_anti_windup
from ._run import (
    UNSTABLE_TO_THE_END,
    Flown,
    Problem,
    RawRun,
    RunGrid,
    Setup,
    assemble,
    diverged_message,
    prepare,
)
from .engine import (
    DIVERGENCE_FACTOR,
    SimulationStatus,
    StepCheck,
    check_memory,
    check_step_size,
    linear_loop_modes,
    running_scale,
    step_count,
    time_grid,
)
from .options import SimulationOptions
from .plant import LinearUncertainPlant, PlantModel
from .scenario import Scenario

__all__ = ["NumpyBackend"]

logger = logging.getLogger(__name__)

# Largest number of entries of the tabulated linear dynamics (~ 80 MB of float64).
_LINEAR_TABLE_LIMIT = 10_000_000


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


def run_memory_check(plant: PlantModel, scenario: Scenario, setup: Setup,
                     opts: SimulationOptions) -> None:
    """Refuse a run whose NumPy arrays (and full :class:`SimulationResult`) would exceed
    ``opts.memory_limit``."""
    n_steps = step_count(scenario.t_final, opts.dt)
    stages = len(opts.integrator.nodes)
    width = (2 * setup.nbar + 3 * setup.m + 3 * setup.p + 2 * setup.l + 2 * setup.big_n
             + setup.wc.shape[0] + stages * (setup.p + setup.l + setup.big_n))
    if isinstance(plant, LinearUncertainPlant):
        width += stages * min(setup.nbar * (setup.nbar + setup.m + 1),
                              _LINEAR_TABLE_LIMIT // max(1, n_steps * stages))
    check_memory(8.0 * (n_steps + 1) * width, opts.memory_limit,
                 f"simulate over {scenario.t_final:g} s at dt = {opts.dt:g} "
                 f"({n_steps} steps)")


def _own_step_unsafe(plant: PlantModel, law: StateFeedbackLaw, scenario: Scenario,
                     setup: Setup, opts: SimulationOptions, check: StepCheck) -> bool:
    """The step-size check of one NumPy run on the frozen loops along its own ``θ(t)``
    (64 samples); ``True`` if the step is unsafe."""
    if check == "off" or not isinstance(plant, LinearUncertainPlant):
        return False
    grid = time_grid(scenario.t_final, opts.dt)
    sample_t = grid.t[:: max(1, grid.n_steps // 64)]
    thetas = setup.theta.sample(sample_t, name="theta")
    try:
        arrays = law.law_arrays()
    except ParameterError:
        arrays = None
    modes = linear_loop_modes(plant.system, arrays, thetas, sampled=opts.sampled)
    report = check_step_size(opts.integrator, modes, grid, check=check)
    return not report.safe


class NumpyBackend:
    """The NumPy stepping core, run by run (every plant, integrator and option)."""

    name = "numpy"

    def available(self) -> bool:
        return True

    def refusal(self, plant: PlantModel, law: StateFeedbackLaw, options: SimulationOptions,
                *, single: bool) -> str:
        return ""

    def run(self, problem: Problem, unstable: list[bool], progress: Progress) -> list[Flown]:
        """Each run as :func:`simulate` runs it: a run of a law the batch's check flagged is
        not checked again and is ``NUMERICALLY_UNSTABLE``; otherwise its own check decides."""
        opts, plant = problem.options, problem.plant
        out = []
        for law, flagged in zip(problem.laws, unstable, strict=True):
            runs = []
            for sc in problem.scenarios:
                setup = prepare(plant, law, sc)
                bad = flagged or _own_step_unsafe(plant, law, sc, setup, opts,
                                                  "off" if flagged else opts.step_check)
                grid = _tabulate(plant, sc, setup, opts)
                raw = _integrate(plant, law, setup, grid, opts, progress, bad)
                runs.append(assemble(setup, grid, raw, opts))
            out.append(Flown(runs=runs))
        return out


def _by_node(nodes: tuple[float, ...], interior: list[float], groups: list[FloatArray]
             ) -> list[tuple[FloatArray, int]]:
    """Map each stage node to (table, offset); groups[0] is on the grid."""
    table = {0.0: (groups[0], 0), 1.0: (groups[0], 1)}
    for i, c in enumerate(interior):
        table[c] = (groups[i + 1], 0)
    return [table[c] for c in nodes]


def _tabulate(plant: PlantModel, scenario: Scenario, setup: Setup,
              opts: SimulationOptions) -> RunGrid:
    nodes = opts.integrator.nodes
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
    return RunGrid(t=t, h=h, reference=grid_ref, disturbance=grid_dist, theta=grid_theta,
                 stages=staged(ref, dist, theta),
                 linear_stages=None if linear is None else staged(*linear))


def _derivative_function(
    plant: PlantModel, setup: Setup, grid: RunGrid, stage_c: Any, sampled: bool,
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


def _trim_shift(setup: Setup) -> FloatArray | None:
    """``[0; x_trim]``, subtracted from ``y = [ξ; x]`` to give the law's ``x̄``; ``None``
    when it is +0 throughout (linear plants), where ``y - 0`` would give ``y``'s bits."""
    shift = np.concatenate([np.zeros(setup.p), setup.x_trim])
    return None if not np.any(shift) and not np.any(np.signbit(shift)) else shift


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


def _stage_function(law: StateFeedbackLaw, setup: Setup, derivative: Any, loop: _Loop,
                    act: DeviationActuator | None, prot: IntegratorProtection | None,
                    sampled: bool, nodes: tuple[float, ...], h: float,
                    ) -> Callable[[int, FloatArray], FloatArray]:
    """``stage(j, y)``: the law (every stage unless sampled), the actuator, the plant and the
    anti-windup correction, in this order."""
    p = setup.p
    shift = _trim_shift(setup)
    law_eval = law._evaluate

    def stage(j: int, ys: FloatArray) -> FloatArray:
        if sampled:
            return derivative(j, ys, loop.a)
        cmd = law_eval(ys if shift is None else ys - shift, loop.memory)[0]
        if act is None:
            return derivative(j, ys, cmd)
        target = act.saturate(cmd)
        applied = act.slew(loop.a, target, nodes[j] * h) if act.has_rate else target
        out = derivative(j, ys, applied)
        if prot is not None:
            out[:p] = prot.rate(out[:p], cmd, applied)
        return out

    return stage


def _integrate(plant: PlantModel, law: StateFeedbackLaw, setup: Setup, grid: RunGrid,
               opts: SimulationOptions, progress: Progress, unstable: bool) -> RawRun:
    """The NumPy time loop: every plant, law, mode, actuator (a no-op without one)."""
    integrator = opts.integrator
    p, m, nbar, c1 = setup.p, setup.m, setup.nbar, setup.c1
    t, h = grid.t, grid.h
    n_steps = t.shape[0] - 1
    shift = _trim_shift(setup)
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
    reported = 0
    last = n_steps
    for k in range(n_steps + 1):
        step[0] = k
        if not sampled or k % sub == 0:
            _update_law(law, loop, y if shift is None else y - shift, y, grid.reference[k],
                        c1, act, k, ts, sampled)
        xs[k], us[k], ths[k] = y if shift is None else y - shift, loop.u, \
            law.theta_hat(loop.memory)
        if uas is not None:
            uas[k] = loop.a
        if k == n_steps:
            break
        y_next = _one_step(integrator, stage, derivative, y, h, loop, prot, sampled, p)
        if sampled:
            _integral_update(y, y_next, loop, prot, c1, grid.reference[k + 1], ts,
                             (k + 1) % sub != 0, opts.integral_rule == "trapezoid")
        if not float(np.abs(y_next).max()) <= bound[k + 1]:  # also catches NaN
            status = (SimulationStatus.NUMERICALLY_UNSTABLE if unstable
                      else SimulationStatus.DIVERGED)
            message = diverged_message(status, float(t[k + 1]), float(t[k]))
            last = k
            break
        y = y_next
        if k % report_every == 0:
            progress.advance(k + 1 - reported)
            reported = k + 1
    progress.advance(n_steps - reported)  # a run that stopped early is done too
    if unstable and status is SimulationStatus.SUCCESS:
        status, message = SimulationStatus.NUMERICALLY_UNSTABLE, UNSTABLE_TO_THE_END
    keep = slice(0, last + 1)
    return RawRun(xbar=xs[keep], u_dev=us[keep], theta_hat=ths[keep], last=last,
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


