r"""The compiled back-end: the closed loop "linear plant (7) + law (17)" for many runs.

One fused loop per group of up to 64 runs (one per lane, :data:`_LANES`) and block of
time steps, the groups one after the other (the caller runs slices of the runs on threads,
:func:`kernel_threads`; the kernel releases the GIL): the law
(:func:`~adaptive_hinf.control.evaluate_variable_gain_law`: its common path for all lanes
at once in its order of operations, the function itself for a lane off that path), the
explicit Runge-Kutta step of a :class:`~adaptive_hinf.simulation.ButcherTableau` (the law
evaluated at every stage with the memory of the start of the step, as the NumPy core
does), the divergence bound of :mod:`~adaptive_hinf.simulation.engine`, and the running
sums of :func:`~adaptive_hinf.simulation.tracking_metrics` on the grid. Each lane computes
exactly the operations its run alone would, so a run's result does not depend on its lane
or on the batch it is in.

Nothing is compiled at import: :func:`compiled_kernel` compiles on first use, with numba's
on-disk cache when a cache directory is writable and without it otherwise (one warning),
and returns ``None`` when numba is not installed or cannot compile (the caller then uses
the NumPy back-end). :func:`auto_compiles` is the ``backend="auto"`` choice: the kernel
when it is built in this process, else NumPy until the work would pay for loading it from
numba's cache or, when it is not there, for compiling it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from .._jit import cached_on_disk, compile_once, have_numba, is_built, njit
from ..control.adaptive_law import _SAFE_HIGH, _SAFE_LOW, evaluate_variable_gain_law

__all__ = ["BREAK_EVEN_STEPS", "COMPILE_SECONDS", "LOAD_BREAK_EVEN_STEPS", "auto_compiles",
           "compiled_kernel", "have_numba", "kernel_cached", "kernel_threads"]

_KEY = "simulation kernel"
#: CPU seconds numba takes to compile the kernel on an empty cache, for the compile notice:
#: the figure of docs/performance.md, "Cold start" (measured for the one-run loop with numba's
#: parallel pipeline before the lanes; the lanes measured 34-36 s against that loop's 36-37 s
#: side by side on the loaded machine, "Issue 20").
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


#: Runs advanced together (at most), one per lane: every array of the loop is
#: ``(..., lanes)``, the lane index innermost, so each scalar operation of a run is one of
#: ``lanes`` independent operations. The lane count is a run-time value (the arrays'
#: last axis, :func:`~._numba_backend.lane_count`), not a constant: with a constant 8, LLVM
#: unrolled every lane loop into scalar code (numba's SLP vectoriser is off by default);
#: with a run-time count its loop vectoriser turns each lane loop into packed arithmetic.
#: Measured side by side on one thread on the loaded machine (docs/performance.md,
#: "Issue 20"): the kernel's CPU for 3 chunks of the paper campaign 3.3-4.1 s with 8
#: constant lanes, 1.4-2.0 s with 64, 1.2-1.7 s with 128 (64 kept: less waste in the last
#: group of a chunk). Elementwise across lanes, no reassociation within one: a lane computes
#: exactly what the same run would compute alone, in the same order, so its result does not
#: depend on its lane, the lane count or the other runs of the batch.
_LANES = 64


def _law_lanes(x, prev, adaptive, G, Kall, sigma, hold, layer, th, u, g, sg, wk, x1, p1,
               t1, u1, g1, sg1):
    """Law (17) for every lane: the arithmetic of
    :func:`~adaptive_hinf.control.evaluate_variable_gain_law` on its common path (finite
    ``x̄`` with ``1e-100 < ‖x̄‖² < 1e100`` and a finite ``‖Σg‖²``), operation for operation
    in its order, for all lanes at once; a lane off that path (``x̄ = 0``, a huge or tiny
    or non-finite state) is then evaluated by that function itself on the lane's own
    numbers, so every lane gets its bits. ``wk`` is a ``(6, lanes)`` work array; ``x1``
    .. ``sg1`` are one lane's arrays for the call."""
    nbar, big_n, m, lanes = x.shape[0], prev.shape[0], u.shape[0], x.shape[1]
    for i in range(big_n):
        for q in range(lanes):
            th[i, q] = prev[i, q]
    off_path = False
    if adaptive:
        for q in range(lanes):
            wk[0, q] = 0.0
        for j in range(nbar):
            for q in range(lanes):
                wk[0, q] += x[j, q] * x[j, q]
        for i in range(big_n):  # g_i = Σ_j (G x̄)_{i n̄ + j} x̄_j
            for q in range(lanes):
                g[i, q] = 0.0
            for j in range(nbar):
                for q in range(lanes):
                    wk[1, q] = 0.0
                for c in range(nbar):
                    gc = G[i * nbar + j, c]
                    for q in range(lanes):
                        wk[1, q] += gc * x[c, q]
                for q in range(lanes):
                    g[i, q] += wk[1, q] * x[j, q]
        for q in range(lanes):
            wk[2, q] = 0.0
        for i in range(big_n):
            for q in range(lanes):
                sg[i, q] = 0.0
            for c in range(big_n):
                s_ic = sigma[i, c]
                for q in range(lanes):
                    sg[i, q] += s_ic * g[c, q]
            for q in range(lanes):
                wk[2, q] += sg[i, q] * sg[i, q]
        for q in range(lanes):  # wk[3]: the divisor; wk[4] = 1 keeps prev; wk[5] = 1 off path
            xx, ss = wk[0, q], wk[2, q]
            off = not (_SAFE_LOW < xx < _SAFE_HIGH and ss < math.inf)
            threshold = hold * xx
            keep = off or ss <= threshold * threshold
            wk[3, q] = 1.0 if keep else max(math.sqrt(ss), layer * xx)
            wk[4, q] = 1.0 if keep else 0.0
            wk[5, q] = 1.0 if off else 0.0
            off_path = off_path or off
        for i in range(big_n):  # θ̂ = Σ (Σg) / denom
            for q in range(lanes):
                wk[0, q] = 0.0
            for c in range(big_n):
                s_ic = sigma[i, c]
                for q in range(lanes):
                    wk[0, q] += s_ic * sg[c, q]
            for q in range(lanes):
                v = wk[0, q] / wk[3, q]
                th[i, q] = prev[i, q] if wk[4, q] != 0.0 else v
    for r in range(m):  # u = K0 x̄ + Σ θ̂_i K_i x̄
        for q in range(lanes):
            u[r, q] = 0.0
        for c in range(nbar):
            k_rc = Kall[r, c]
            for q in range(lanes):
                u[r, q] += k_rc * x[c, q]
        if adaptive:
            for i in range(big_n):
                for q in range(lanes):
                    wk[1, q] = 0.0
                for c in range(nbar):
                    k_rc = Kall[m + i * m + r, c]
                    for q in range(lanes):
                        wk[1, q] += k_rc * x[c, q]
                for q in range(lanes):
                    u[r, q] += th[i, q] * wk[1, q]
    if off_path:
        for q in range(lanes):
            if wk[5, q] != 0.0:
                for j in range(nbar):
                    x1[j] = x[j, q]
                for i in range(big_n):
                    p1[i] = prev[i, q]
                _law(x1, p1, adaptive, G, Kall, sigma, hold, layer, t1, u1, g1, sg1)
                for i in range(big_n):
                    th[i, q] = t1[i]
                for r in range(m):
                    u[r, q] = u1[r]


def _gather(sig, lane_run, row, n_slot, count, sv):
    """``sv[s, :, q]`` = the signal row ``row·n_slot + s`` of lane ``q``'s run for
    ``s < count`` (``s = 0``: grid sample ``row``; ``1 .. n_slot - 1``: its interior stage
    nodes; ``n_slot``: grid sample ``row + 1``)."""
    lanes = lane_run.shape[0]
    for s in range(count):
        at = row * n_slot + s
        for i in range(sig.shape[2]):
            for q in range(lanes):
                sv[s, i, q] = sig[lane_run[q], at, i]


def _error_lanes(y, sv, slot, C1, p, n, i, out):
    """``out[q] = r_i - (C1 x)_i`` for every lane (``sv[slot]`` holds ``[r; ω; θ]``)."""
    lanes = out.shape[0]
    for q in range(lanes):
        out[q] = sv[slot, i, q]
    for j in range(n):
        c_ij = C1[i, j]
        for q in range(lanes):
            out[q] -= c_ij * y[p + j, q]


def _derivative(y, u, sv, slot, F0, fd_idx, fd_val, C1, p, n, m, l, out, jo):
    """``out[jo] = [r - C1 x; (F0 + Σ θ_k F_k) [x; u; ω]]`` for every lane, with
    ``sv[slot] = [r; ω; θ]``; the directions ``F_k`` as their non-zero entries
    ``(k, i, j) -> fd_val``."""
    lanes = y.shape[1]
    for i in range(p):
        for q in range(lanes):
            out[jo, i, q] = sv[slot, i, q]
        for j in range(n):
            c_ij = C1[i, j]
            for q in range(lanes):
                out[jo, i, q] -= c_ij * y[p + j, q]
    for i in range(n):
        for q in range(lanes):
            out[jo, p + i, q] = 0.0
        for j in range(n):
            f = F0[i, j]
            for q in range(lanes):
                out[jo, p + i, q] += f * y[p + j, q]
        for j in range(m):
            f = F0[i, n + j]
            for q in range(lanes):
                out[jo, p + i, q] += f * u[j, q]
        for j in range(l):
            f = F0[i, n + m + j]
            for q in range(lanes):
                out[jo, p + i, q] += f * sv[slot, p + j, q]
    for e in range(fd_val.shape[0]):
        k, i, j = fd_idx[e, 0], fd_idx[e, 1], fd_idx[e, 2]
        fv = fd_val[e]
        if j < n:
            for q in range(lanes):
                out[jo, p + i, q] += (sv[slot, p + l + k, q] * fv) * y[p + j, q]
        elif j < n + m:
            for q in range(lanes):
                out[jo, p + i, q] += (sv[slot, p + l + k, q] * fv) * u[j - n, q]
        else:
            for q in range(lanes):
                out[jo, p + i, q] += (sv[slot, p + l + k, q] * fv) * sv[slot, p + j - n - m, q]


def _rk_step(y, y_next, mem, law, plant, sv, n_slot, h, tab, ks, ys, us, ths, g, sg, wk,
             one, zoh, part, total):
    """One explicit RK step of every lane from ``y`` (``ks[0]`` holds ``k1``) into
    ``y_next``; ``sv`` holds the step's signal rows (:func:`_gather`); with ``zoh`` the law
    is not evaluated at the stages (``us`` is the held input)."""
    adaptive, G, Kall, sigma, hold, layer = law
    F0, fd_idx, fd_val, C1, p, n, m, l = plant
    tab_a, tab_c, stage_mid, runs, denom = tab
    x1, p1, t1, u1, g1, sg1 = one
    nbar, lanes = y.shape
    for j in range(1, tab_c.shape[0]):
        for c in range(nbar):
            for q in range(lanes):
                ys[c, q] = y[c, q]
            for i in range(j):
                if tab_a[j, i] != 0.0:
                    ah = tab_a[j, i] * h
                    for q in range(lanes):
                        ys[c, q] += ah * ks[i, c, q]
        if not zoh:
            _law_lanes(ys, mem, adaptive, G, Kall, sigma, hold, layer, ths, us, g, sg, wk,
                       x1, p1, t1, u1, g1, sg1)
        cj = tab_c[j]
        slot = 0 if cj == 0.0 else (n_slot if cj == 1.0 else 1 + stage_mid[j])
        _derivative(ys, us, sv, slot, F0, fd_idx, fd_val, C1, p, n, m, l, ks, j)
    hd = h / denom
    for c in range(nbar):
        for r in range(runs.shape[0]):
            first, stop, w = int(runs[r, 1]), int(runs[r, 2]), runs[r, 0]
            for q in range(lanes):
                part[q] = ks[first, c, q]
            for i in range(first + 1, stop):
                for q in range(lanes):
                    part[q] += ks[i, c, q]
            if r == 0:
                for q in range(lanes):
                    total[q] = part[q] * w
            else:
                for q in range(lanes):
                    total[q] = total[q] + part[q] * w
        for q in range(lanes):
            y_next[c, q] = y[c, q] + hd * total[q]


def _metrics(k, n_steps, h, y, u, sv, W, C1, p, n, m, l, band, final_start, rf, size,
             live, sm, ov, lo, es, ei, yi, acc):
    """Add grid sample ``k`` to the running metric sums of the live lanes (trapezoid);
    ``rf``, ``size``: ``r(t_final)`` and ``r(t_final) - y(0)`` per output and lane;
    ``ei``, ``yi`` and ``acc`` (3, lanes) are work arrays."""
    lanes = y.shape[1]
    wk = 0.5 * h if (k == 0 or k == n_steps) else h
    final = k >= final_start
    e2, e1, zz = acc[0], acc[1], acc[2]
    for q in range(lanes):
        e2[q] = 0.0
        e1[q] = 0.0
        zz[q] = 0.0
    for i in range(p):
        for q in range(lanes):
            yi[q] = 0.0
        for j in range(n):
            c_ij = C1[i, j]
            for q in range(lanes):
                yi[q] += c_ij * y[p + j, q]
        for q in range(lanes):
            ei[q] = sv[0, i, q] - yi[q]
            e2[q] += ei[q] * ei[q]
            e1[q] += abs(ei[q])
        for q in range(lanes):
            if live[q]:
                sz = size[i, q]
                sgn = 1.0 if sz > 0 else (-1.0 if sz < 0 else 0.0)
                exc = (yi[q] - rf[i, q]) * sgn
                if exc > ov[i, q]:
                    ov[i, q] = exc
                if abs(yi[q] - rf[i, q]) > band * abs(sz):
                    lo[i, q] = k
                if final:
                    es[i, q] += ei[q]
    nbar = y.shape[0]
    for i in range(W.shape[0]):
        for q in range(lanes):
            yi[q] = 0.0
        for j in range(nbar):
            w_ij = W[i, j]
            for q in range(lanes):
                yi[q] += w_ij * y[j, q]
        for j in range(m):
            w_ij = W[i, nbar + j]
            for q in range(lanes):
                yi[q] += w_ij * u[j, q]
        for j in range(p + l):
            w_ij = W[i, nbar + m + j]
            for q in range(lanes):
                yi[q] += w_ij * sv[0, j, q]
        for q in range(lanes):
            zz[q] += yi[q] * yi[q]
    for q in range(lanes):
        if live[q]:
            if final:
                sm[6, q] += 1.0
            sm[0, q] += wk * e2[q]
            sm[1, q] += wk * e1[q]
            u2 = 0.0
            for j in range(m):
                if abs(u[j, q]) > sm[2, q]:
                    sm[2, q] = abs(u[j, q])
                u2 += u[j, q] * u[j, q]
            sm[3, q] += wk * u2
            sm[4, q] += wk * zz[q]
            ww = 0.0
            for j in range(p + l):
                ww += sv[0, j, q] * sv[0, j, q]
            sm[5, q] += wk * ww


def _sample(y, u, sv, C1, p, n, m, live, held, ei):
    """At a controller sample: ``held = [u; r_k - C1 x_k]`` of the live lanes."""
    lanes = y.shape[1]
    for i in range(p):
        _error_lanes(y, sv, 0, C1, p, n, i, ei)
        for q in range(lanes):
            if live[q]:
                held[m + i, q] = ei[q]
    for j in range(m):
        for q in range(lanes):
            if live[q]:
                held[j, q] = u[j, q]


def _discrete_integral(y, y_next, sv, n_slot, C1, p, n, m, held, ts, between, trapezoid,
                       ei):
    """The discrete integral of the sampled mode in ``y_next[:p]``: held between samples,
    ``ξ + T e_k`` (forward Euler) or ``ξ + T/2 (e_k + e_{k+1})`` (trapezoid) at a sample
    (``sv[n_slot]`` is ``t_{k+1}``'s row)."""
    lanes = y.shape[1]
    for i in range(p):
        if between:
            for q in range(lanes):
                y_next[i, q] = y[i, q]
        elif trapezoid:
            _error_lanes(y_next, sv, n_slot, C1, p, n, i, ei)
            for q in range(lanes):
                y_next[i, q] = y[i, q] + (0.5 * ts) * (held[m + i, q] + ei[q])
        else:
            for q in range(lanes):
                y_next[i, q] = y[i, q] + ts * held[m + i, q]


def _advance_lanes(b0, k0, k1, n_steps, h, law, plant, tab, sig, n_slot, W, band,
                   final_start, r_final, y_start, bound_grid, record_every, y_all, mem_all,
                   diverged_at, sums, over, lastout, esum, rec, sampling, held_all, lanes):
    """Advance runs ``b0 .. b0 + lanes - 1`` (those that exist and are live) over the grid
    samples ``k0 <= k < k1`` (records, metrics), one run per lane.

    ``sampling = (sub, trapezoid)``: ``sub = 0`` evaluates the law at every stage
    (``"continuous"``); ``sub >= 1`` at the grid samples ``k % sub == 0`` only, its ``u`` and
    ``θ̂`` held through the stages and steps until the next sample, the integral row frozen
    between samples and updated by the discrete rule at ``(k + 1) % sub == 0``, as
    ``simulate(..., controller_update="sampled")`` does. ``held_all[b] = [u; e_k]`` carries
    the held input and the sampled error from one block to the next (unused when
    ``sub = 0``). A lane without a live run computes a copy of the last run and stores
    nothing.
    """
    adaptive, G, Kall, sigma, hold, layer = law
    F0, fd_idx, fd_val, C1, p, n, m, l = plant
    tab_c = tab[1]
    nbar = p + n
    big_n = mem_all.shape[1]
    n_b = y_all.shape[0]
    lane_run = np.empty(lanes, dtype=np.int64)
    live = np.zeros(lanes, dtype=np.bool_)
    any_live = False
    for q in range(lanes):
        b = min(b0 + q, n_b - 1)
        lane_run[q] = b
        live[q] = b0 + q < n_b and diverged_at[b] < 0
        any_live = any_live or live[q]
    if not any_live:
        return
    owned = live.copy()  # the lanes whose run this call advances and stores
    y = np.empty((nbar, lanes))
    y_next = np.empty((nbar, lanes))
    mem = np.empty((big_n, lanes))
    th = np.empty((big_n, lanes))
    u = np.empty((m, lanes))
    held = np.empty((m + p, lanes))
    sm = np.empty((7, lanes))
    ov = np.empty((p, lanes))
    lo = np.empty((p, lanes), dtype=np.int64)
    es = np.empty((p, lanes))
    rf = np.empty((p, lanes))
    size = np.empty((p, lanes))
    for q in range(lanes):
        b = lane_run[q]
        for j in range(nbar):
            y[j, q] = y_all[b, j]
        for i in range(big_n):
            mem[i, q] = mem_all[b, i]
        for i in range(m + p):
            held[i, q] = held_all[b, i]
        for i in range(7):
            sm[i, q] = sums[b, i]
        for i in range(p):
            ov[i, q] = over[b, i]
            lo[i, q] = lastout[b, i]
            es[i, q] = esum[b, i]
            rf[i, q] = r_final[b, i]
            size[i, q] = r_final[b, i] - y_start[b, i]
    ks = np.empty((tab_c.shape[0], nbar, lanes))
    ys = np.empty((nbar, lanes))
    us = np.empty((m, lanes))
    ths = np.empty((big_n, lanes))
    g = np.empty((big_n, lanes))
    sg = np.empty((big_n, lanes))
    wk = np.empty((6, lanes))
    sv = np.empty((n_slot + 1, sig.shape[2], lanes))
    ei = np.empty(lanes)
    yi = np.empty(lanes)
    acc = np.empty((3, lanes))
    part = np.empty(lanes)
    total = np.empty(lanes)
    one = (np.empty(nbar), np.empty(big_n), np.empty(big_n), np.empty(m), np.empty(big_n),
           np.empty(big_n))
    x1, p1, t1, u1, g1, sg1 = one
    sub = sampling[0]
    if sub > 0:
        for q in range(lanes):
            for i in range(m):
                u[i, q] = held[i, q]
            for i in range(big_n):
                th[i, q] = mem[i, q]
    for k in range(k0, k1):
        row = k - k0
        _gather(sig, lane_run, row, n_slot, n_slot + 1 if k < n_steps else 1, sv)
        if sub == 0 or k % sub == 0:
            _law_lanes(y, mem, adaptive, G, Kall, sigma, hold, layer, th, u, g, sg, wk, x1,
                       p1, t1, u1, g1, sg1)
            for i in range(big_n):
                for q in range(lanes):
                    if live[q]:
                        mem[i, q] = th[i, q]
            if sub > 0:
                _sample(y, u, sv, C1, p, n, m, live, held, ei)
        _metrics(k, n_steps, h, y, u, sv, W, C1, p, n, m, l, band, final_start, rf, size,
                 live, sm, ov, lo, es, ei, yi, acc)
        if record_every > 0 and k % record_every == 0:
            idx = k // record_every
            for q in range(lanes):
                if live[q]:
                    b = lane_run[q]
                    for j in range(nbar):
                        rec[b, idx, j] = y[j, q]
                    for j in range(m):
                        rec[b, idx, nbar + j] = u[j, q]
                    for j in range(big_n):
                        rec[b, idx, nbar + m + j] = th[j, q]
        if k == n_steps:
            break
        _derivative(y, u, sv, 0, F0, fd_idx, fd_val, C1, p, n, m, l, ks, 0)
        _rk_step(y, y_next, mem, law, plant, sv, n_slot, h, tab, ks, ys,
                 u if sub > 0 else us, ths, g, sg, wk, one, sub > 0, part, total)
        if sub > 0:
            _discrete_integral(y, y_next, sv, n_slot, C1, p, n, m, held, sub * h,
                               (k + 1) % sub != 0, sampling[1], ei)
        any_live = False
        for q in range(lanes):
            if live[q]:
                big = 0.0
                for j in range(nbar):
                    a = abs(y_next[j, q])
                    if not a <= big:  # also catches NaN
                        big = a
                if not big <= bound_grid[lane_run[q], row + 1]:
                    diverged_at[lane_run[q]] = k + 1
                    live[q] = False
                else:
                    for j in range(nbar):
                        y[j, q] = y_next[j, q]
                    any_live = True
        if not any_live:
            break
    for q in range(lanes):
        if owned[q]:
            b = lane_run[q]
            for j in range(nbar):
                y_all[b, j] = y[j, q]
            for i in range(big_n):
                mem_all[b, i] = mem[i, q]
            for i in range(m + p):
                held_all[b, i] = held[i, q]
            for i in range(7):
                sums[b, i] = sm[i, q]
            for i in range(p):
                over[b, i] = ov[i, q]
                lastout[b, i] = lo[i, q]
                esum[b, i] = es[i, q]


def _advance(k0, k1, n_steps, h, law, plant, tab, sig, n_slot, W, band, final_start, r_final,
             y_start, bound_grid, record_every, y_all, mem_all, diverged_at, sums, over,
             lastout, esum, rec, sampling, held, lanes):
    """Advance every live run over the grid samples ``k0 <= k < k1``: :func:`_advance_lanes`
    for each group of ``lanes`` consecutive runs (a run's result does not depend on the
    others, so a caller may pass slices of the runs, each on its own thread)."""
    for gi in range((y_all.shape[0] + lanes - 1) // lanes):
        _advance_lanes(gi * lanes, k0, k1, n_steps, h, law, plant, tab, sig, n_slot, W, band,
                       final_start, r_final, y_start, bound_grid, record_every, y_all,
                       mem_all, diverged_at, sums, over, lastout, esum, rec, sampling, held,
                       lanes)


# The helpers, compiled and inlined into the lane loop (numba IR): no call with
# a dozen array arguments and reference counts per stage (for the one-run loop that was
# about 3.5x the throughput). The loop is compiled without numba's parallel pipeline
# (prange): that pipeline's passes over the inlined body are most of the compile (the lanes:
# 34-36 s of CPU without it, measured on the loaded machine, against 127-135 s with it, and
# 36-37 s for the one-run loop before them with it); threads are the caller's
# (:func:`kernel_threads`).
# (The one-run loop ran 1.7x slower without that pipeline; the lanes without it run 1.5x
# faster than the one-run loop with it, measured side by side on one thread.)
_PYTHON: dict[str, Callable[..., Any]] = {
    "_law_lanes": _law_lanes, "_gather": _gather, "_error_lanes": _error_lanes,
    "_derivative": _derivative, "_rk_step": _rk_step, "_metrics": _metrics,
    "_sample": _sample, "_discrete_integral": _discrete_integral,
    "_advance_lanes": _advance_lanes}


def _compile(cache: bool) -> Callable[..., Any]:
    """Compile the kernels (``cache``: with numba's on-disk cache; raises RuntimeError when
    numba finds no writable cache location)."""
    global _law
    # IEEE arithmetic, no fast-math (JIT_OPTIONS, the options of every compiled function).
    compiled = {name: njit(fn, cache=cache, inline="always") for name, fn in _PYTHON.items()
                if name != "_advance_lanes"}
    # The lane loop itself is a call (once per lane group and block, nothing to save by
    # inlining it): 25 % less compile than inlined into _advance, at the same speed
    # (32.5 against 43.1 CPU-s, measured side by side on the loaded machine).
    compiled["_advance_lanes"] = njit(_advance_lanes, cache=cache, nogil=True)
    # The one-lane law is the rare path of _law_lanes (a lane off its common path): a call,
    # not inlined, which keeps the kernel's compile shorter.
    law = njit(evaluate_variable_gain_law, cache=cache)
    globals().update(compiled)
    _law = law
    # nogil: the caller's threads run slices of the runs at once (no OpenMP or TBB pool in
    # the process, so a later fork() is safe).
    return njit(_advance, cache=cache, nogil=True)


def kernel_threads() -> int:
    """Threads the compiled back-end runs the kernel on: numba's configured thread count,
    ``NUMBA_NUM_THREADS`` (default: the number of CPUs; campaign workers set 1, their
    parallelism is the worker processes)."""
    import numba

    config: Any = numba.config
    return max(1, int(config.NUMBA_NUM_THREADS))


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
