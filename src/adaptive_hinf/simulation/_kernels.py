r"""The compiled back-end: the closed loop "linear plant (7) + law (17)" for many runs.

One fused loop per run and block of time steps, parallel over runs (``prange``): the law
(:func:`~adaptive_hinf.control.evaluate_variable_gain_law`, compiled as it is), the
explicit Runge-Kutta step of a :class:`~adaptive_hinf.simulation.ButcherTableau` (the law
evaluated at every stage with the memory of the start of the step, as the NumPy core
does), the divergence bound of :mod:`~adaptive_hinf.simulation.engine`, and the running
sums of :func:`~adaptive_hinf.simulation.tracking_metrics` on the grid. Each run is
computed by the same scalar code whatever its position in the batch, so its result does
not depend on the batch it is in.

Nothing is compiled at import: :func:`compiled_kernel` compiles on first use, with numba's
on-disk cache when a cache directory is writable and without it otherwise (one warning),
and returns ``None`` when numba is not installed or cannot compile (the caller then uses
the NumPy back-end). :func:`auto_compiles` is the ``backend="auto"`` choice: the kernel
when it is built in this process, else NumPy until the work would pay for loading it from
numba's cache or, when it is not there, for compiling it.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import Any

import numpy as np

from .._jit import cached_on_disk, compile_once, have_numba, is_built, njit
from ..control.adaptive_law import evaluate_variable_gain_law

__all__ = ["BREAK_EVEN_STEPS", "COMPILE_SECONDS", "LOAD_BREAK_EVEN_STEPS", "auto_compiles",
           "compiled_kernel", "have_numba", "kernel_cached"]

_KEY = "simulation kernel"
#: CPU seconds numba takes to compile the kernel on an empty cache (2-core machine;
#: docs/performance.md, "Cold start"), for the compile notice.
COMPILE_SECONDS = 55.0
#: Run-steps (runs x time steps) the NumPy back-end does in about the time of that compile
#: (about 52 µs of CPU per RK4 step of the paper's loop with the adaptive law): the
#: break-even of ``backend="auto"`` on an empty cache.
BREAK_EVEN_STEPS = 1_000_000
#: The same for a kernel in numba's cache: importing numba and loading the kernel take
#: about 1 s of CPU, some 20,000 NumPy steps (the README's one 10 s run stays on NumPy).
LOAD_BREAK_EVEN_STEPS = 20_000
_NUMPY_STEPS = [0]  # run-steps "auto" sent to NumPy in this process, kernel not compiled

# Module globals the kernels call; replaced by their compiled versions in compiled_kernel().
_law: Callable[..., Any] = evaluate_variable_gain_law


def _error(y, sig, at, C1, p, n, i):
    """Tracking error ``e_i = r_i - (C1 x)_i`` of ``y = [ξ; x]`` with ``r = sig[at, :p]``."""
    acc = sig[at, i]
    for j in range(n):
        acc -= C1[i, j] * y[p + j]
    return acc


def _derivative(y, u, sig, at, F0, fd_idx, fd_val, C1, p, n, m, l, out, jo):
    """``out[jo] = [r - C1 x; (F0 + Σ θ_k F_k) [x; u; ω]]`` with ``sig[at] = [r; ω; θ]``;
    the directions ``F_k`` as their non-zero entries ``(k, i, j) -> fd_val``. Rows are
    passed as (array, index), never as views: a view costs two atomic reference-count
    updates, which at four stages per step dominated the step."""
    for i in range(p):
        out[jo, i] = _error(y, sig, at, C1, p, n, i)
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += F0[i, j] * y[p + j]
        for j in range(m):
            acc += F0[i, n + j] * u[j]
        for j in range(l):
            acc += F0[i, n + m + j] * sig[at, p + j]
        out[jo, p + i] = acc
    for e in range(fd_val.shape[0]):
        k, i, j = fd_idx[e, 0], fd_idx[e, 1], fd_idx[e, 2]
        if j < n:
            v = y[p + j]
        elif j < n + m:
            v = u[j - n]
        else:
            v = sig[at, p + j - n - m]
        out[jo, p + i] += (sig[at, p + l + k] * fd_val[e]) * v


def _rk_step(y, y_next, mem, law, plant, sig, row, n_slot, h, tab, ks, ys, us, ths, g, sg,
             zoh):
    """One explicit RK step from ``y`` (``ks[0]`` holds ``k1``) into ``y_next``; ``sig`` is
    the run's signal table (row ``i·n_slot + q``: grid sample ``i`` for ``q = 0``, its
    interior stage node ``q - 1`` otherwise); with ``zoh`` the law is not evaluated at the
    stages (``us`` is the held input)."""
    adaptive, G, Kall, sigma, hold, layer = law
    F0, fd_idx, fd_val, C1, p, n, m, l = plant
    tab_a, tab_c, stage_mid, runs, denom = tab
    nbar = y.shape[0]
    for j in range(1, tab_c.shape[0]):
        for c in range(nbar):
            acc = y[c]
            for i in range(j):
                if tab_a[j, i] != 0.0:
                    acc += (tab_a[j, i] * h) * ks[i, c]
            ys[c] = acc
        if not zoh:
            _law(ys, mem, adaptive, G, Kall, sigma, hold, layer, ths, us, g, sg)
        cj = tab_c[j]
        if cj == 0.0:
            at = row * n_slot
        elif cj == 1.0:
            at = (row + 1) * n_slot
        else:
            at = row * n_slot + 1 + stage_mid[j]
        _derivative(ys, us, sig, at, F0, fd_idx, fd_val, C1, p, n, m, l, ks, j)
    for c in range(nbar):
        total = 0.0
        for r in range(runs.shape[0]):
            part = ks[int(runs[r, 1]), c]
            for i in range(int(runs[r, 1]) + 1, int(runs[r, 2])):
                part += ks[i, c]
            total = part * runs[r, 0] if r == 0 else total + part * runs[r, 0]
        y_next[c] = y[c] + (h / denom) * total


def _metrics(b, k, n_steps, h, y, u, sig, at, W, C1, p, n, m, l, band, final_start, r_final,
             y_start, sums, over, lastout, esum):
    """Add grid sample ``k`` to the running metric sums of run ``b`` (trapezoid)."""
    wk = 0.5 * h if (k == 0 or k == n_steps) else h
    e2 = 0.0
    e1 = 0.0
    final = k >= final_start
    for i in range(p):
        yi = 0.0
        for j in range(n):
            yi += C1[i, j] * y[p + j]
        ei = sig[at, i] - yi
        e2 += ei * ei
        e1 += abs(ei)
        size = r_final[b, i] - y_start[b, i]
        sgn = 1.0 if size > 0 else (-1.0 if size < 0 else 0.0)
        exc = (yi - r_final[b, i]) * sgn
        if exc > over[b, i]:
            over[b, i] = exc
        if abs(yi - r_final[b, i]) > band * abs(size):
            lastout[b, i] = k
        if final:
            esum[b, i] += ei
    if final:
        sums[b, 6] += 1.0
    sums[b, 0] += wk * e2
    sums[b, 1] += wk * e1
    u2 = 0.0
    for j in range(m):
        if abs(u[j]) > sums[b, 2]:
            sums[b, 2] = abs(u[j])
        u2 += u[j] * u[j]
    sums[b, 3] += wk * u2
    nbar = y.shape[0]
    zz = 0.0
    for i in range(W.shape[0]):
        acc = 0.0
        for j in range(nbar):
            acc += W[i, j] * y[j]
        for j in range(m):
            acc += W[i, nbar + j] * u[j]
        for j in range(p + l):
            acc += W[i, nbar + m + j] * sig[at, j]
        zz += acc * acc
    sums[b, 4] += wk * zz
    ww = 0.0
    for j in range(p + l):
        ww += sig[at, j] * sig[at, j]
    sums[b, 5] += wk * ww


def _advance_run(b, k0, k1, n_steps, h, law, plant, tab, sig, n_slot, W, band, final_start,
                 r_final, y_start, bound, record_every, y_all, mem_all, diverged_at, sums, over,
                 lastout, esum, rec, sampling, held):
    """Advance run ``b`` over the grid samples ``k0 <= k < k1`` (records, metrics);
    ``sig``, ``bound`` and ``held`` are the run's own rows.

    ``sampling = (sub, trapezoid)``: ``sub = 0`` evaluates the law at every stage
    (``"continuous"``); ``sub >= 1`` at the grid samples ``k % sub == 0`` only, its ``u`` and
    ``θ̂`` held through the stages and steps until the next sample, the integral row frozen
    between samples and updated by the discrete rule at ``(k + 1) % sub == 0``, as
    ``simulate(..., controller_update="sampled")`` does. ``held = [u; e_k]`` carries the
    held input and the sampled error from one block to the next (unused when ``sub = 0``).
    """
    adaptive, G, Kall, sigma, hold, layer = law
    F0, fd_idx, fd_val, C1, p, n, m, l = plant
    tab_c = tab[1]
    nbar = p + n
    big_n = mem_all.shape[1]
    y = y_all[b].copy()
    y_next = np.empty(nbar)
    mem = mem_all[b].copy()
    th = np.empty(big_n)
    u = np.empty(m)
    ks = np.empty((tab_c.shape[0], nbar))
    ys = np.empty(nbar)
    us = np.empty(m)
    ths = np.empty(big_n)
    g = np.empty(big_n)
    sg = np.empty(big_n)
    sub = sampling[0]
    if sub > 0:
        for i in range(m):
            u[i] = held[i]
        for i in range(big_n):
            th[i] = mem[i]
    for k in range(k0, k1):
        row = k - k0
        at = row * n_slot
        if sub == 0 or k % sub == 0:
            _law(y, mem, adaptive, G, Kall, sigma, hold, layer, th, u, g, sg)
            for i in range(big_n):
                mem[i] = th[i]
            if sub > 0:
                _sample(y, u, sig, at, C1, p, n, m, held)
        _metrics(b, k, n_steps, h, y, u, sig, at, W, C1, p, n, m, l, band, final_start, r_final,
                 y_start, sums, over, lastout, esum)
        if record_every > 0 and k % record_every == 0:
            idx = k // record_every
            for j in range(nbar):
                rec[b, idx, j] = y[j]
            for j in range(m):
                rec[b, idx, nbar + j] = u[j]
            for j in range(big_n):
                rec[b, idx, nbar + m + j] = th[j]
        if k == n_steps:
            break
        _derivative(y, u, sig, at, F0, fd_idx, fd_val, C1, p, n, m, l, ks, 0)
        _rk_step(y, y_next, mem, law, plant, sig, row, n_slot, h, tab, ks, ys,
                 u if sub > 0 else us, ths, g, sg, sub > 0)
        if sub > 0:
            _discrete_integral(y, y_next, sig, at + n_slot, C1, p, n, m, held, sub * h,
                               (k + 1) % sub != 0, sampling[1])
        big = 0.0
        for j in range(nbar):
            a = abs(y_next[j])
            if not a <= big:  # also catches NaN
                big = a
        if not big <= bound[row + 1]:
            diverged_at[b] = k + 1
            break
        for j in range(nbar):
            y[j] = y_next[j]
    for j in range(nbar):
        y_all[b, j] = y[j]
    for i in range(big_n):
        mem_all[b, i] = mem[i]


def _advance(k0, k1, n_steps, h, law, plant, tab, sig, n_slot, W, band, final_start, r_final,
             y_start, bound_grid, record_every, y_all, mem_all, diverged_at, sums, over,
             lastout, esum, rec, sampling, held):
    """Advance every live run over the grid samples ``k0 <= k < k1``: :func:`_advance_run`
    for each run, in parallel over runs (a run's result does not depend on the others)."""
    for b in _prange(y_all.shape[0]):
        if diverged_at[b] < 0:
            _advance_run(b, k0, k1, n_steps, h, law, plant, tab, sig[b], n_slot, W, band,
                         final_start, r_final, y_start, bound_grid[b], record_every, y_all,
                         mem_all, diverged_at, sums, over, lastout, esum, rec, sampling,
                         held[b])


def _sample(y, u, sig, at, C1, p, n, m, held):
    """At a controller sample: ``held = [u; r_k - C1 x_k]`` (``sig[at]`` is ``t_k``'s row)."""
    for i in range(m):
        held[i] = u[i]
    for i in range(p):
        held[m + i] = _error(y, sig, at, C1, p, n, i)


def _discrete_integral(y, y_next, sig, at, C1, p, n, m, held, ts, between, trapezoid):
    """The discrete integral of the sampled mode in ``y_next[:p]``: held between samples,
    ``ξ + T e_k`` (forward Euler) or ``ξ + T/2 (e_k + e_{k+1})`` (trapezoid) at a sample
    (``sig[at]`` is ``t_{k+1}``'s row)."""
    for i in range(p):
        if between:
            y_next[i] = y[i]
        elif trapezoid:
            y_next[i] = y[i] + (0.5 * ts) * (held[m + i] + _error(y_next, sig, at, C1, p, n, i))
        else:
            y_next[i] = y[i] + ts * held[m + i]


_prange: Callable[..., Any] = range
# The helpers, compiled and inlined into the parallel loop over runs (numba IR): no call
# with a dozen array arguments and reference counts per stage, about 3.5x the throughput.
# The run loop is inlined too: compiled on its own and called once per run and block it ran
# at half the speed unless it was compiled with the parallel pipeline as well, which took
# longer to compile.
_PYTHON: dict[str, Callable[..., Any]] = {
    "_error": _error, "_derivative": _derivative, "_rk_step": _rk_step, "_metrics": _metrics,
    "_sample": _sample, "_discrete_integral": _discrete_integral, "_advance_run": _advance_run}


def _compile(cache: bool) -> Callable[..., Any]:
    """Compile the kernels (``cache``: with numba's on-disk cache; raises RuntimeError when
    numba finds no writable cache location)."""
    import numba

    global _law, _prange
    # IEEE arithmetic, no fast-math (JIT_OPTIONS, the options of every compiled function).
    compiled = {name: njit(fn, cache=cache, inline="always") for name, fn in _PYTHON.items()}
    law = njit(evaluate_variable_gain_law, cache=cache, inline="always")
    globals().update(compiled)
    _law = law
    # Parallel over runs on numba's own "workqueue" threads unless the user chose a layer:
    # the PyPI wheels bring GNU OpenMP as the default pool, after which a fork() of the
    # process aborts it ("fork() called from a process already using GNU OpenMP"), e.g. a
    # multiprocessing pool started after an in-process Monte Carlo. Campaign workers run it
    # on one thread (NUMBA_NUM_THREADS=1): their parallelism is the worker processes.
    config: Any = numba.config
    if "NUMBA_THREADING_LAYER" not in os.environ and config.THREADING_LAYER == "default":
        config.THREADING_LAYER = "workqueue"
    _prange = numba.prange
    return njit(_advance, cache=cache, parallel=True)


def compiled_kernel() -> Callable[..., Any] | None:
    """The compiled block kernel (compiled on first call), or ``None`` without numba.

    Uses numba's on-disk cache when a cache location is writable; otherwise compiles
    without it and warns once (a read-only install: neither the package directory, nor
    ``NUMBA_CACHE_DIR``, nor the home directory is writable).
    """
    kernel: Callable[..., Any] | None = compile_once(
        _KEY, _compile, "the simulation kernel", entry=_advance,
        compile_seconds=COMPILE_SECONDS)
    return kernel


def kernel_cached() -> bool:
    """Whether numba's on-disk cache holds the kernel
    (:func:`~adaptive_hinf._jit.cached_on_disk`: read, nothing compiled)."""
    return cached_on_disk(_advance)


def auto_compiles(work: int) -> bool:
    """The ``backend="auto"`` choice for ``work`` run-steps the kernel could run.

    ``True`` (run the kernel) when it is built in this process, or when the run-steps
    ``"auto"`` has already sent to NumPy in this process plus ``work`` reach the cost of
    getting the kernel: :data:`LOAD_BREAK_EVEN_STEPS` when it is in numba's cache
    (:func:`kernel_cached`), :data:`BREAK_EVEN_STEPS` when it must be compiled. Rent until
    the rent would pay for the purchase: at most about twice the time of the better
    choice made knowing the future. ``False`` (run NumPy) otherwise, and ``work`` is
    counted.
    """
    if is_built(_KEY):
        return True
    cost = LOAD_BREAK_EVEN_STEPS if kernel_cached() else BREAK_EVEN_STEPS
    if _NUMPY_STEPS[0] + work >= cost:
        return True
    _NUMPY_STEPS[0] += work
    return False
