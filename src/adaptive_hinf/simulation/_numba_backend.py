"""The compiled (numba) back-end of the simulation core: the kernel of
:mod:`._kernels` over groups of runs and blocks of grid steps.

The linear plant (7) under a variable-gain law (:class:`~adaptive_hinf.control.AdaptiveLaw`,
:class:`~adaptive_hinf.control.FixedGainLaw`), any registered integrator (the kernel reads
its tableau), continuous or sampled (for a batch), no actuator. A run is computed by the
same scalar code whatever the other runs of its batch.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from contextlib import nullcontext
from typing import Any

import numpy as np

from .._exceptions import DimensionError, ParameterError
from .._progress import Progress
from .._validation import FloatArray
from ..control import StateFeedbackLaw
from . import _kernels
from ._run import Flown, Problem, signal_block, signal_parts
from .engine import DIVERGENCE_FACTOR, SimulationStatus, TimeGrid, running_scale
from .options import SimulationOptions
from .plant import LinearUncertainPlant, PlantModel
from .results import BatchMetrics
from .scenario import Scenario

__all__ = ["NumbaBackend", "kernel_refusal"]

logger = logging.getLogger(__name__)

_BAND, _FINAL_FRACTION = 0.02, 0.1
#: Grid steps per kernel call (signals are sampled per block; a constant, so that a run's
#: arithmetic does not depend on the batch).
BLOCK = 4096
#: Runs per kernel call (memory of the signal tables only; runs are independent).
GROUP = 256


class NumbaBackend:
    """The compiled kernel (numba), up to 64 runs per call of its lane loop, slices of the
    runs on threads."""

    name = "numba"

    def available(self) -> bool:
        return _kernels.have_numba()

    def refusal(self, plant: PlantModel, law: StateFeedbackLaw, options: SimulationOptions,
                *, single: bool) -> str:
        return kernel_refusal(plant, law, method=options.method,
                              continuous=not (single and options.sampled),
                              actuator=options.actuator)

    def run(self, problem: Problem, unstable: list[bool], progress: Progress) -> list[Flown]:
        plant = problem.plant
        if not isinstance(plant, LinearUncertainPlant):  # pragma: no cover - refusal checked
            raise ParameterError("the compiled kernel covers the linear plant (7) only")
        opts = problem.options
        scenarios = list(problem.scenarios)
        if problem.single and scenarios[0].x0 is None:
            scenarios = [scenarios[0].replace(x0=np.asarray(plant.x_trim).copy())]
        sampling = (opts.sample_steps, opts.integral_rule == "trapezoid")
        outs = _compiled_batch(plant, list(problem.laws), scenarios, problem.grid, opts,
                               problem.record.stride, unstable, sampling, progress)
        return [Flown(batch=out) for out in outs]


def kernel_refusal(plant: PlantModel, law: StateFeedbackLaw, *, method: object,
                   continuous: bool, actuator: object) -> str:
    """Why the compiled kernel cannot run this (``""`` if it can)."""
    if not isinstance(plant, LinearUncertainPlant):
        return "the compiled kernel covers the linear plant (7) only"
    if not continuous:
        return ("simulate's compiled path is continuous only (controller_update='sampled' "
                "runs on the NumPy core; simulate_batch flies it compiled)")
    if actuator is not None:
        return "the compiled kernel has no actuator model"
    try:
        law.law_arrays()
    except ParameterError as err:
        return str(err)
    return ""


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
    columns = np.ascontiguousarray(theta.T)  # θ_j as contiguous rows
    r2 = np.zeros(theta.shape[0])
    v, term = np.empty_like(r2), np.empty_like(r2)
    for i in range(inv.shape[0]):  # r2 += (Σ_j θ_j Σ⁻¹_ij)², in that order, no temporaries
        np.multiply(columns[0], inv[i, 0], out=v)
        for j in range(1, inv.shape[1]):
            np.add(v, np.multiply(columns[j], inv[i, j], out=term), out=v)
        r2 += np.multiply(v, v, out=term)
    radius = np.sqrt(r2, out=r2)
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


def _grid_magnitude(parts: tuple[FloatArray | None, ...], n_slot: int, out: FloatArray) -> None:
    """``out[i] = max_c |v_c|`` over the channels of every signal of ``parts`` (``None``:
    absent, zero) at the rows ``i·n_slot`` (a table's grid samples); what
    :func:`~adaptive_hinf.simulation.engine.running_scale` reduces the block to (a largest
    value of largest values: the same bits)."""
    out[:] = 0.0
    for values in parts:
        if values is not None:
            for c in range(values.shape[1]):
                np.maximum(out, np.abs(values[::n_slot, c]), out=out)


def lane_count(n_b: int) -> int:
    """Runs per lane group for a call of ``n_b`` runs: :data:`~._kernels._LANES`, or
    ``n_b`` when fewer (no lane computes a copy of another run for nothing). A run's result
    does not depend on it."""
    return max(1, min(_kernels._LANES, n_b))


def _slices(n_b: int, threads: int, lanes: int) -> list[slice]:
    """Consecutive slices of ``n_b`` runs, one per thread, each a whole number of the
    kernel's lane groups of ``lanes`` runs (so a run keeps its lane whatever the thread
    count)."""
    groups = -(-n_b // lanes)
    per = -(-groups // max(1, min(threads, groups)))
    return [slice(g * lanes, min(n_b, (g + per) * lanes)) for g in range(0, groups, per)]


#: The kernel's arguments indexed by run (axis 0): the table, r_final, y_start, the bound,
#: and the state arrays (y, memory, divergence step, sums, overshoot, last time out of the
#: band, error sum, records, held input).
_PER_RUN_ARGS = frozenset({7, 12, 13, 14, 16, 17, 18, 19, 20, 21, 22, 23, 25})


def _on_threads(kernel: Callable[..., None], args: tuple[Any, ...], n_b: int,
                pool: tuple[ThreadPoolExecutor, int] | None, lanes: int) -> None:
    """``kernel(*args)`` for all ``n_b`` runs: at once without a pool, else one call per
    slice of the runs (:func:`_slices`, views of the per-run arguments) on the threads of
    ``pool = (executor, threads)``; the kernel releases the GIL, and runs are independent."""
    if pool is None:
        kernel(*args)
        return
    executor, threads = pool
    futures = [executor.submit(kernel, *[a[s] if i in _PER_RUN_ARGS else a
                                         for i, a in enumerate(args)])
               for s in _slices(n_b, threads, lanes)]
    for future in futures:
        future.result()


def _compiled_batch(plant: LinearUncertainPlant, laws: list[StateFeedbackLaw],
                    scenarios: list[Scenario], grid: TimeGrid, opts: SimulationOptions,
                    rec: int, unstable: list[bool], sampling: tuple[int, bool],
                    progress: Progress) -> list[dict[str, Any]]:
    """The ``"numba"`` back-end: the kernel over groups of runs and blocks of steps, every
    law of ``laws`` on the same signal tables (one output per law); ``sampling`` is the
    kernel's ``(sub, trapezoid)`` (``sub = 0``: continuous)."""
    lanes = lane_count(min(len(scenarios), GROUP))
    threads = min(_kernels.kernel_threads(), -(-min(len(scenarios), GROUP) // lanes))
    with ThreadPoolExecutor(threads) if threads > 1 else nullcontext() as executor:
        pool = None if executor is None else (executor, threads)
        groups = [_compiled_group(plant, laws, scenarios[i:i + GROUP], grid, opts, rec,
                                  unstable, sampling, progress, pool)
                  for i in range(0, len(scenarios), GROUP)]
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
                    scenarios: list[Scenario], grid: TimeGrid, opts: SimulationOptions,
                    rec: int, unstable: list[bool], sampling: tuple[int, bool],
                    progress: Progress, pool: tuple[ThreadPoolExecutor, int] | None
                    ) -> list[dict[str, Any]]:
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
    tab = opts.integrator.tableau
    interior, mid_times = grid.stage_times(tab.c)
    stage_mid = np.array([interior.index(c) if 0.0 < c < 1.0 else -1 for c in tab.c],
                         dtype=np.int64)
    runs = np.array([[w, f, s] for w, f, s in tab.weight_runs()], dtype=np.float64)
    tab_t = (tab.matrix(), np.asarray(tab.c, dtype=np.float64), stage_mid, runs,
             float(tab.denominator))
    wmat = _weights_matrix(scenarios[0], nbar, m, p, l)
    n_b = len(scenarios)
    lanes = lane_count(n_b)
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
    table = np.empty((n_b, min(grid.n_steps, BLOCK) * n_slot + 1, p + l + big_n))
    for k0 in range(0, grid.n_steps + 1, BLOCK):
        k1 = min(grid.n_steps + 1, k0 + BLOCK)
        n_int = min(k1, grid.n_steps) - k0  # steps of the block
        slots = np.empty((n_int, n_slot))
        slots[:, 0] = t[k0:k0 + n_int]
        if n_slot > 1:
            slots[:, 1:] = mid_times[k0:k0 + n_int]
        times = np.concatenate([slots.ravel(), t[k0 + n_int:k0 + n_int + 1]])
        sig = table[:, :times.shape[0]]
        magnitude = np.empty((n_b, n_int + 1, 1))  # max(|r|, |ω|) at the block's grid samples
        for b, sc in enumerate(scenarios):
            # the samples themselves (contiguous), not the table's strided columns, are read
            # for the radius and the scale: the same values, fewer passes over memory
            parts = signal_parts(sc, times)
            signal_block(sc, times, sizes, out=sig[b], parts=parts)
            theta = sig[b, :, p + l:] if parts[2] is None else parts[2]
            radius[b] = max(radius[b], _radius(sc, times, theta, inverses))
            _grid_magnitude(parts[:2], n_slot, magnitude[b, :, 0])
        if k0 == 0:
            end = [signal_block(sc, t[-1:], sizes)[0, :p] for sc in scenarios]
            r_final = np.ascontiguousarray(np.array(end).reshape(n_b, p))
        run_scale = running_scale(scale, magnitude)  # r and ω at once
        scale = run_scale[:, -1]
        bound = np.ascontiguousarray(DIVERGENCE_FACTOR * run_scale)
        for law_t, (y_all, mem, div, sums, over, lastout, esum, recs, held) in per_law:
            _on_threads(kernel, (k0, k1, grid.n_steps, grid.h, law_t, plant_t, tab_t, table,
                                 n_slot, wmat, _BAND, final_start, r_final, y_start, bound,
                                 rec, y_all, mem, div, sums, over, lastout, esum, recs,
                                 sampling, held, lanes), n_b, pool, lanes)
            progress.advance(n_b * n_int)
    if first_call:
        logger.info("first call of the simulation kernel in this process (numba's compile "
                    "or cache load, and %d runs): %.1f s", n_b, time.perf_counter() - started)
    recorded = (np.stack([signal_block(sc, t[::rec], sizes) for sc in scenarios]) if rec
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
