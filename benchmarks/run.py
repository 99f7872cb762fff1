"""Run every benchmark side by side with its baseline and regenerate docs/performance.md.

    python -m benchmarks            # everything (about 10-15 minutes on the 2-core machine,
                                    # the cold start: about 3 min of CPU, measured, and the
                                    # sampled-data section: about 10 min on a loaded machine)
    python -m benchmarks --quick    # smaller sizes, for a smoke run

Each benchmark times the fast path and its baseline in the same process, interleaved, and
reports the ratio of medians; absolute seconds are context only (the machines are noisy).
The generated section of docs/performance.md sits between the markers
``<!-- BEGIN GENERATED -->`` and ``<!-- END GENERATED -->``; the text around it is kept.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "performance.md"
IMG = ROOT / "docs" / "img"
BEGIN, END = "<!-- BEGIN GENERATED -->", "<!-- END GENERATED -->"


# ---------------------------------------------------------------------------- helpers
def median_time(fn: Callable[[], Any], repeat: int) -> tuple[float, Any]:
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def interleaved(fns: dict[str, Callable[[], Any]], repeat: int) -> dict[str, tuple[float, Any]]:
    """Median time of each function, run in turn ``repeat`` times (noise hits all alike)."""
    times: dict[str, list[float]] = {k: [] for k in fns}
    outs: dict[str, Any] = {}
    for _ in range(repeat):
        for k, fn in fns.items():
            t0 = time.perf_counter()
            outs[k] = fn()
            times[k].append(time.perf_counter() - t0)
    return {k: (statistics.median(v), outs[k]) for k, v in times.items()}


def machine() -> str:
    try:
        from threadpoolctl import threadpool_info
        blas = ", ".join(f"{i.get('internal_api')} {i.get('version')} "
                         f"({i.get('architecture')}, {i.get('num_threads')} threads)"
                         for i in threadpool_info() if i.get("user_api") == "blas")
    except ImportError:  # pragma: no cover
        try:
            cfg = np.show_config(mode="dicts")["Build Dependencies"]["blas"]
            blas = f"{cfg.get('name')} {cfg.get('version')}"
        except (KeyError, TypeError, AttributeError, ValueError):
            blas = "unknown BLAS"
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:  # pragma: no cover
        pass
    return (f"{cpu}, {os.cpu_count()} cores; Python {platform.python_version()}, "
            f"NumPy {np.__version__}, {blas}; "
            f"OPENBLAS_CORETYPE={os.environ.get('OPENBLAS_CORETYPE', '(unset)')}")


def fmt(x: float, digits: int = 3) -> str:
    if x != x:  # NaN
        return "—"
    if abs(x) >= 1e4 or (abs(x) < 1e-3 and x != 0):
        return f"{x:.{digits}g}"
    return f"{x:.{digits}g}"


def table(header: list[str], rows: list[list[Any]]) -> str:
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(out)


# ---------------------------------------------------------------------------- 1-2 design
def bench_design(repeat: int) -> dict[str, Any]:
    from adaptive_hinf.models import augment_with_integrator
    from adaptive_hinf.plants import (
        PAPER_GAINS,
        paper_yaw_ellipsoid,
        paper_yaw_system,
        paper_yaw_weights,
    )
    from adaptive_hinf.synthesis import (
        VariableGainProblem,
        nominal_hinf_riccati,
        variable_gain_synthesis,
    )
    from benchmarks.baselines.cvxpy_theorem1 import certificate_loop, theorem1_cvxpy

    aug = augment_with_integrator(paper_yaw_system())
    ell, w = paper_yaw_ellipsoid(), paper_yaw_weights().checked_for(aug)
    K0 = np.array([PAPER_GAINS["K0"]])

    def baseline() -> dict[str, Any]:
        r = theorem1_cvxpy(aug, ell, w, K0)
        c = certificate_loop(aug, ell, w, K0, r["K"], r["X"])
        return {**r, "gamma_cert": c["gamma"], "passed": c["passed"]}

    problem = VariableGainProblem(aug)

    def fast() -> Any:  # the default call a user makes (README): Clarabel back-end
        return variable_gain_synthesis(aug, ell, w, K0)

    def library_cvxpy() -> Any:
        return variable_gain_synthesis(aug, ell, w, K0, backend="cvxpy")

    # the full pipeline with Step 1 (Riccati γ-iteration at 1.1 γ_min)
    def pipeline_baseline() -> Any:
        k0 = nominal_hinf_riccati(aug, w, suboptimality=0.1).K
        r = theorem1_cvxpy(aug, ell, w, k0)
        c = certificate_loop(aug, ell, w, k0, r["K"], r["X"])
        return r["gamma"], c["gamma"]

    def pipeline_fast() -> Any:
        k0 = nominal_hinf_riccati(aug, w, suboptimality=0.1).K
        return variable_gain_synthesis(aug, ell, w, k0).gamma

    fast()  # warm-up (imports, caches)
    res = interleaved({"baseline": baseline, "fast": fast, "library_cvxpy": library_cvxpy,
                       "pipe_base": pipeline_baseline, "pipe_fast": pipeline_fast}, repeat)
    b, f = res["baseline"][1], res["fast"][1]
    # redesign loop: new Σ, new weights, new K0 on the same problem object
    scales = np.linspace(0.6, 1.2, 7)
    t_re, gam_re = median_time(lambda: [problem.solve(
        type(ell)(s * np.diag(ell.sigma)), w, K0).gamma for s in scales], repeat)
    t_re_base, gam_re_base = median_time(lambda: [theorem1_cvxpy(
        aug, type(ell)(s * np.diag(ell.sigma)), w, K0)["gamma"] for s in scales], 1)
    return {
        "t_baseline": res["baseline"][0], "t_fast": res["fast"][0],
        "t_library_cvxpy": res["library_cvxpy"][0],
        "baseline_solve": b["solve_time"], "baseline_iters": b["iterations"],
        "baseline_lmis": b["n_lmis"], "fast_lmis": f.n_lmis, "fast_iters": f.info["iterations"],
        "fast_solve": f.info["time_solver"], "fast_build": f.info["time_build"],
        "fast_setup": f.info["time_setup"], "fast_cert": f.info["time_certificate"],
        "gamma_baseline": b["gamma"], "gamma_fast": f.gamma, "gamma_fast_solver": f.gamma_solver,
        "gamma_library_cvxpy": res["library_cvxpy"][1].gamma,
        "t_pipe_base": res["pipe_base"][0], "t_pipe_fast": res["pipe_fast"][0],
        "gamma_pipe_base": res["pipe_base"][1][0], "gamma_pipe_fast": res["pipe_fast"][1],
        "t_redesign": t_re / len(scales), "t_redesign_base": t_re_base / len(scales),
        "redesign_max_rel": float(np.max(np.abs(np.array(gam_re) - np.array(gam_re_base))
                                         / np.array(gam_re_base))),
    }


def design_section(d: dict[str, Any]) -> str:
    ratio = d["t_baseline"] / d["t_fast"]
    vs_solve = d["t_fast"] / d["baseline_solve"]
    rel = abs(d["gamma_fast"] - d["gamma_baseline"]) / d["gamma_baseline"]
    rows = [
        ["cvxpy baseline (64 bmat LMIs) + looped certificate", fmt(d["t_baseline"]), "1",
         f"{d['baseline_lmis']}", d["baseline_iters"], f"{d['gamma_baseline']:.9f}"],
        ["`variable_gain_synthesis(..., backend=\"cvxpy\")` (pruned, incl. certificate)",
         fmt(d["t_library_cvxpy"]), fmt(d["t_baseline"] / d["t_library_cvxpy"]), "16", "—",
         f"{d['gamma_library_cvxpy']:.9f}"],
        ["**default call** `variable_gain_synthesis(aug, ell, w, K0)` (Clarabel back-end, "
         "incl. certificate)", fmt(d["t_fast"]), f"**{ratio:.1f}**", f"{d['fast_lmis']}",
         d["fast_iters"], f"{d['gamma_fast']:.9f}"],
    ]
    parts = [
        "### Design: Step 2 + certificate on the paper's problem",
        "",
        table(["path", "median s", "speed-up vs baseline", "LMIs", "IPM iters", "γ"], rows),
        "",
        f"- Goal: the default call ≥ 20× faster than the cvxpy baseline: **{ratio:.1f}×** — "
        f"{'met' if ratio >= 20 else 'NOT met'}.",
        f"- Goal ≤ 2× Clarabel's own solve time of the baseline problem "
        f"({fmt(d['baseline_solve'])} s, {d['baseline_iters']} iterations): the whole fast "
        f"design takes **{vs_solve:.2f}×** that — {'met' if vs_solve <= 2 else 'NOT met'}.",
        f"- γ: fast {d['gamma_fast']:.10g} vs baseline {d['gamma_baseline']:.10g}, relative "
        f"difference {rel:.1e} (goal 1e-6: {'met' if rel <= 1e-6 else 'NOT met'}).",
        f"- Default call breakdown (last run): build {fmt(d['fast_build'] * 1e3)} ms, Clarabel "
        f"setup {fmt(d['fast_setup'] * 1e3)} ms, Clarabel solve "
        f"{fmt(d['fast_solve'] * 1e3)} ms, certificate (64 pairs, incl. 64 frozen H∞ norms) "
        f"{fmt(d['fast_cert'] * 1e3)} ms.",
        f"- Full pipeline with Step 1 (Riccati γ-iteration at 1.1 γ_min) + Step 2 + "
        f"certificate: baseline {fmt(d['t_pipe_base'])} s, default call "
        f"{fmt(d['t_pipe_fast'])} s, "
        f"**{d['t_pipe_base'] / d['t_pipe_fast']:.1f}×**; γ {d['gamma_pipe_fast']:.9f} vs "
        f"{d['gamma_pipe_base']:.9f}.",
        f"- Redesign loop (7 new Σ on the same `VariableGainProblem`): "
        f"{fmt(d['t_redesign'] * 1e3)} ms per redesign vs {fmt(d['t_redesign_base'] * 1e3)} ms "
        f"with the baseline (**{d['t_redesign_base'] / d['t_redesign']:.1f}×**); largest "
        f"relative γ difference {d['redesign_max_rel']:.1e}.",
    ]
    return "\n".join(parts)


# ---------------------------------------------------------------------------- 3 scaling
_SCALING_CHILD = r"""
import json, resource, sys, time
sys.path.insert(0, {root!r})
import numpy as np
from benchmarks._family import random_plant, weights_for
from adaptive_hinf import augment_with_integrator
from adaptive_hinf.synthesis import nominal_hinf_riccati
from adaptive_hinf.synthesis import VariableGainOptions, variable_gain_synthesis
N, n, method, limit = {N}, {n}, {method!r}, {limit}
plant, ell = random_plant(N, n, N)
aug = augment_with_integrator(plant)
w = weights_for(aug.n_states, 1).checked_for(aug)
t0, c0 = time.perf_counter(), time.process_time()
k0 = nominal_hinf_riccati(aug, w, suboptimality=0.3).K
out = {{"N": N, "n": n, "method": method}}
if method == "vertex":
    opts = VariableGainOptions(solver_options={{"time_limit": limit}}, diagnose=False)
    d = variable_gain_synthesis(aug, ell, w, k0, options=opts)
    out.update(pairs_total=4**N, pairs_pruned=d.n_lmis)
elif method == "cvxpy":
    from benchmarks.baselines.cvxpy_theorem1 import theorem1_cvxpy
    r = theorem1_cvxpy(aug, ell, w, k0)
    d = None
    out.update(gamma=r["gamma"], status=str(r["status"]))
else:  # the scaled relaxation through the same entry point, default options
    d = variable_gain_synthesis(aug, ell, w, k0, method="scaled")
if d is not None:
    out.update(gamma=d.gamma, status=d.status.value, n_lmis=d.n_lmis,
               lmi_size=d.info.get("lmi_size"), solver_status=d.info.get("solver_status"),
               fallback=str(d.info.get("fallback")), time_build=d.info.get("time_build"),
               time_certificate=d.info.get("time_certificate"),
               time_solver=d.info.get("time_solver"), iterations=d.info.get("iterations"))
out["time"] = time.perf_counter() - t0
out["cpu"] = time.process_time() - c0
out["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print("RESULT" + json.dumps(out))
"""


def run_child(N: int, n: int, method: str, limit: float, timeout: float) -> dict[str, Any]:
    code = _SCALING_CHILD.format(root=str(ROOT), N=N, n=n, method=method, limit=limit)
    try:
        proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                              timeout=timeout, cwd=ROOT)
    except subprocess.TimeoutExpired:
        return {"N": N, "n": n, "method": method, "status": f"timeout > {timeout:g} s",
                "time": float("nan")}
    for line in proc.stdout.splitlines():
        if line.startswith("RESULT"):
            return dict(json.loads(line[6:]))
    return {"N": N, "n": n, "method": method, "status": "error: " + proc.stderr[-300:],
            "time": float("nan")}


def bench_scaling(max_n: int, vertex_limit: float, cvxpy_max: int) -> list[dict[str, Any]]:
    from benchmarks._family import family_sizes

    rows = []
    for N, n in family_sizes():
        if N > max_n:
            break
        rows.append(run_child(N, n, "vertex", vertex_limit, vertex_limit * 3 + 60))
        if N <= cvxpy_max:
            rows.append(run_child(N, n, "cvxpy", 0, 600))
        rows.append(run_child(N, n, "relaxed", 0, 600))
        print(f"  scaling N={N}: done", flush=True)
    return rows


def _t(row: dict[str, Any], key: str) -> str:
    value = row.get(key)
    return "—" if value is None else fmt(float(value))


def scaling_section(rows: list[dict[str, Any]]) -> str:
    by = {(r["N"], r["method"]): r for r in rows}
    ns = sorted({r["N"] for r in rows})
    out = []
    for N in ns:
        v, c, x = by.get((N, "vertex"), {}), by.get((N, "cvxpy"), {}), by.get((N, "relaxed"), {})
        gv, gx = v.get("gamma", float("nan")), x.get("gamma", float("nan"))
        vstat = v.get("status", "—")
        if v.get("solver_status"):
            vstat += f", Clarabel {v['solver_status']}"
        xstat = x.get("status", "—")
        if x.get("solver_status"):
            xstat += f", Clarabel {x['solver_status']}"
        out.append([N, v.get("n", "—"), v.get("pairs_total", "—"), v.get("pairs_pruned", "—"),
                    f"{fmt(v.get('time', float('nan')))} ({vstat})",
                    fmt(v.get("peak_rss_mb", float("nan"))),
                    fmt(c.get("time", float("nan"))) if c else "not run",
                    f"{fmt(x.get('time', float('nan')))} / {fmt(x.get('cpu', float('nan')))} "
                    f"({x.get('n_lmis', '—')} LMIs, {xstat})",
                    _t(x, "time_certificate"),
                    f"{gv:.6g}", f"{gx:.6g}",
                    f"{(gx / gv - 1) * 100:+.2f} %" if gv == gv and gx == gx else "—"])
    ok_v = [N for N in ns if by.get((N, "vertex"), {}).get("status") == "optimal"
            and by[(N, "vertex")]["time"] < 60]
    fail_v = [N for N in ns if N not in ok_v]
    x_ok = [N for N in ns if by.get((N, "relaxed"), {}).get("status") == "optimal"]
    x_fast = [N for N in x_ok if by[(N, "relaxed")]["time"] < 60]
    gaps = [abs(by[(N, "relaxed")]["gamma"] / by[(N, "vertex")]["gamma"] - 1) for N in x_ok
            if N in ok_v]
    big = [N for N in (7, 8) if N in ns]
    notes = [""] + ([] if not big else [
        "- Goal: the scaled method designs and certifies N = 7 and 8 in under 60 s each: "
        + ", ".join(f"N = {N}: {fmt(by.get((N, 'relaxed'), {}).get('time', float('nan')))} s "
                    f"({by.get((N, 'relaxed'), {}).get('status', 'not run')})" for N in big)
        + (" — met." if big and all(N in x_fast for N in big) else " — NOT met.")
        + " Times are wall clock on the shared machine; the CPU time of the process "
        "(second figure) is the less load-sensitive one."]) + [
        f"- The vertex method designs within a minute up to N = {max(ok_v) if ok_v else '—'}"
        + (f"; at N = {', '.join(map(str, fail_v))} it does not (2^N·2^G LMIs, G the number "
           "of groups of proportional θ directions, of size n̄ + l_a + q: Clarabel's KKT "
           "system holds one dense svec×svec block per cone)." if fail_v else "."),
        "- Corner pruning is exact: coordinates LMI (16) does not depend on are held at 0, "
        "and θ coordinates with proportional directions (B̄_j, B̄ωj) — here every θ_j scales "
        "the one input column — are merged to their two extreme corners "
        "(`certificate.collinear_groups`); the certificate still checks all 4^N pairs.",
        f"- The scaled relaxation (`variable_gain_synthesis(..., method=\"scaled\")`, 2^N "
        f"LMIs of size n̄ + l_a + q + G) is certified at all 4^N pairs; where both finish its "
        f"γ is within {max(gaps) if gaps else float('nan'):.1g} (relative) of the vertex γ. "
        "It is a sufficient condition, so in general its γ is an upper bound on the vertex "
        "γ. Clarabel may end it `AlmostSolved` (the reduced tolerances); the design is "
        "accepted only if the independent certificate passes.",
        "- The cvxpy baseline is run up to N = 3 only (its build alone grows with 4^N bmat "
        "expressions).",
    ]
    return "\n".join([
        "### Scaling with N",
        "",
        "Seeded random companion-form plants (`benchmarks/_family.py`: uncertainty in the "
        "last row of A and in the input gain, so every coordinate enters LMI (16)), "
        "n = min(N + 1, 6), K0 from the Riccati γ-iteration at 1.3 γ_min. Each cell is one "
        "design in a fresh process through `variable_gain_synthesis` (time includes Step 1, "
        "the build, the solve and the certificate at all 4^N pairs; peak memory is the "
        "process's peak RSS).",
        "",
        table(["N", "n", "pairs 4^N", "vertex LMIs", "vertex: s (status)",
               "vertex peak MB", "cvxpy baseline s", "scaled: wall s / CPU s (LMIs, status)",
               "scaled: certificate s", "γ vertex", "γ scaled", "scaled vs vertex"], out),
        "",
        *notes,
        "",
        "![design time against N](img/scaling.png)",
    ])


def scaling_plot(rows: list[dict[str, Any]]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    IMG.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(6, 4))
    for method, label in (("vertex", "vertex method, direct Clarabel"),
                          ("cvxpy", "vertex method, cvxpy baseline"),
                          ("relaxed", "scaled relaxation (2^N LMIs)")):
        pts = sorted((r["N"], r["time"]) for r in rows
                     if r["method"] == method and r.get("time", float("nan")) == r.get("time"))
        good = [(n_, t_) for n_, t_ in pts if any(
            r["N"] == n_ and r["method"] == method and r.get("status") in ("optimal",
                                                                              "optimal_inaccurate")
            for r in rows)]
        bad = [pt for pt in pts if pt not in good]
        if good:
            line = ax.semilogy(*zip(*good, strict=True), "o-", label=label)[0]
            if bad:
                ax.semilogy(*zip(*bad, strict=True), "x", color=line.get_color(), ms=9,
                            label=f"{label}: no certified design")
    ax.axhline(60.0, color="grey", ls="--", lw=0.8, label="1 minute")
    ax.set_xlabel("number of uncertain parameters N")
    ax.set_ylabel("design time (s)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(IMG / "scaling.png", dpi=120)
    plt.close(fig)


# ---------------------------------------------------------------------------- 4 one run
def paper_law() -> tuple[Any, Any, Any]:
    from adaptive_hinf.control import AdaptiveLaw
    from adaptive_hinf.models import augment_with_integrator
    from adaptive_hinf.plants import (
        PAPER_GAINS,
        paper_yaw_ellipsoid,
        paper_yaw_system,
        paper_yaw_weights,
    )
    from adaptive_hinf.simulation import LinearUncertainPlant
    from adaptive_hinf.synthesis import evaluate_variable_gains

    system = paper_yaw_system()
    aug = augment_with_integrator(system)
    K0 = np.array([PAPER_GAINS["K0"]])
    K = np.array(PAPER_GAINS["K"])[:, None, :]
    d = evaluate_variable_gains(aug, paper_yaw_ellipsoid(), paper_yaw_weights(), K0, K)
    return system, LinearUncertainPlant(system), AdaptiveLaw.from_design(d)


def bench_single(repeat: int) -> dict[str, Any]:
    from scipy.integrate import solve_ivp

    from adaptive_hinf.control import FixedGainLaw
    from adaptive_hinf.plants import paper_yaw_ellipsoid, paper_yaw_weights
    from adaptive_hinf.simulation import ParameterPaths, Scenario, simulate
    from adaptive_hinf.workflows import paper_scenario
    from benchmarks.baselines.pc_closed_loop import input_output_run

    system, plant, law = paper_law()
    sc = paper_scenario(time_varying=True)
    t = np.linspace(0.0, 10.0, 10001)
    r, wd = sc.reference.sample(t), sc.disturbance.sample(t)
    theta_sig = sc.theta

    def th_of_t(tt: float) -> np.ndarray:
        return theta_sig.batch(np.array([tt]))[0]

    fixed_step = {"max_step": 1e-3, "first_step": 1e-3, "rtol": 1e10, "atol": 1e10}
    # Compile / load the kernel: once it is built in the process, "auto" runs it (a small
    # run alone would stay on NumPy while the kernel is not loaded, see "Cold start").
    simulate(plant, law, paper_scenario(t_final=0.01), backend="numba")
    res = interleaved({
        "fast": lambda: simulate(plant, law, sc),  # the default call (backend="auto")
        "simulate": lambda: simulate(plant, law, sc, backend="numpy"),
    }, repeat)
    t_pc, pc = median_time(lambda: input_output_run(system, law, th_of_t, t, r, wd,
                                                    **fixed_step), 1)
    fast, slow = res["fast"][1], res["simulate"][1]
    x_pc = np.asarray(pc.outputs[:3]).T
    # smooth case: fixed gain, constant command, smooth θ, no pulse; tight DOP853 reference
    law_fg = FixedGainLaw(law.K0, n_params=3)
    ell = paper_yaw_ellipsoid()
    paths = ParameterPaths.sinusoids(ell, 1, np.random.default_rng(3), max_frequency=2.0)
    sm = Scenario(3.0, 20.0, theta=paths.signal(0), x0=[0.0, 0.0], weights=paper_yaw_weights(),
                  ellipsoid=ell)
    ts = np.linspace(0, 3.0, 3001)

    def rhs(tt: float, y: np.ndarray) -> np.ndarray:
        A, B, _ = system.at(paths.at(tt)[0])
        return np.concatenate([[20.0 - y[1]], A @ y[1:] + B @ (law_fg.K0 @ y)])

    ref = solve_ivp(rhs, (0, 3.0), np.zeros(3), method="DOP853", rtol=1e-12, atol=1e-12,
                    t_eval=ts).y.T
    sm_fast = simulate(plant, law_fg, sm).xbar
    sm_slow = simulate(plant, law_fg, sm, backend="numpy").xbar
    import control

    def fg_updfcn(tt: float, x: np.ndarray, u: np.ndarray, params: Any) -> np.ndarray:
        return rhs(tt, x)

    pc_sys = control.nlsys(fg_updfcn, None, states=3, inputs=1, outputs=3)
    sm_pc = np.asarray(control.input_output_response(
        pc_sys, ts, np.zeros((1, ts.size)), X0=np.zeros(3),
        solve_ivp_kwargs=fixed_step).states).T
    scale = float(np.max(np.abs(ref)))
    return {
        "t_fast": res["fast"][0], "t_simulate": res["simulate"][0], "t_pc": t_pc,
        "diff_fast_sim": float(np.max(np.abs(fast.xbar - slow.xbar))),
        "diff_pc_sim": float(np.max(np.abs(x_pc - slow.xbar))),
        "gain_fast": fast.metrics.l2_gain, "gain_sim": slow.metrics.l2_gain,
        "smooth_fast": float(np.max(np.abs(sm_fast - ref))) / scale,
        "smooth_sim": float(np.max(np.abs(sm_slow - ref))) / scale,
        "smooth_pc": float(np.max(np.abs(sm_pc - ref))) / scale,
    }


def single_section(s: dict[str, Any]) -> str:
    r = s["t_pc"] / s["t_fast"]
    rows = [["python-control `input_output_response` (nlsys, 1 ms fixed-step RK45)",
             fmt(s["t_pc"]), "1", fmt(s["diff_pc_sim"]), f"{s['smooth_pc']:.1e}"],
            ["`simulate(backend='numpy')` (the NumPy stepping core)", fmt(s["t_simulate"]),
             fmt(s["t_pc"] / s["t_simulate"]), "0", f"{s['smooth_sim']:.1e}"],
            ["**`simulate()`** (default: the compiled kernel)", fmt(s["t_fast"]),
             f"**{r:.0f}**", fmt(s["diff_fast_sim"]), f"{s['smooth_fast']:.1e}"]]
    return "\n".join([
        "### One 10 s paper run at 1 kHz with the adaptive law",
        "",
        table(["path", "median s", "speed-up vs python-control",
               "max |x̄ − x̄_numpy| (paper run)", "smooth case: max rel. error vs DOP853 "
               "(rtol 1e-12)"], rows),
        "",
        f"- Goal ≥ 100× faster than python-control: **{r:.0f}×** — "
        f"{'met' if r >= 100 else 'NOT met'}.",
        "- python-control's default adaptive RK45 does not finish the 10 s adaptive run in "
        "10 minutes: the switching law (17) chatters once the loop settles (θ̂ flips with the "
        "sign of g ≈ 0) and the step size collapses. The baseline therefore forces RK45 to "
        "the same 1 ms grid (`max_step = first_step = 1e-3` with tolerances that accept "
        "every step), which is the fair like-for-like comparison.",
        f"- Empirical L2 gain of the run: default {s['gain_fast']:.9f}, numpy "
        f"{s['gain_sim']:.9f}.",
        "- Smooth case (fixed gain, constant command, smooth θ(t), no pulse, 3 s): all three "
        "against a DOP853 solution at rtol = atol = 1e-12.",
    ])


# ---------------------------------------------------------------------------- 5 batch
def bench_batch(n_runs: int) -> dict[str, Any]:
    from adaptive_hinf.plants import paper_yaw_ellipsoid
    from adaptive_hinf.simulation import ParameterPaths, simulate, simulate_batch
    from adaptive_hinf.workflows import paper_scenario

    _, plant, law = paper_law()
    sc = paper_scenario(time_varying=True)
    ell = paper_yaw_ellipsoid()
    paths = ParameterPaths.sinusoids(ell, n_runs, np.random.default_rng(2026))
    runs = paths.scenarios(sc)
    simulate_batch(plant, law, paths.scenarios(paper_scenario(t_final=0.01))[:2],
                   backend="numba")  # compile / load, outside the timing
    t_one, one = median_time(lambda: simulate(plant, law, sc, backend="numpy"), 1)
    t_fast1, _ = median_time(lambda: simulate(plant, law, sc), 3)
    res = simulate_batch(plant, law, runs, record_every=100)  # the default call
    n_np = min(20, n_runs)
    res_np = simulate_batch(plant, law, runs[:n_np], backend="numpy")
    steps = one.t.shape[0] - 1
    return {
        "n_runs": n_runs, "elapsed": res.elapsed, "tps": res.trajectory_steps_per_second,
        "tps_simulate": steps / t_one, "tps_fast1": steps / t_fast1,
        "tps_numpy": res_np.trajectory_steps_per_second, "numpy_runs": n_np,
        "backend": res.backend, "diverged": int(res.diverged.sum()),
        "l2_max": float(np.nanmax(res.metrics.l2_gain)),
        "l2_median": float(np.nanmedian(res.metrics.l2_gain)),
        "record_mb": (res.xbar.nbytes + res.u.nbytes + res.theta_hat.nbytes
                      + res.theta.nbytes) / 2**20,
    }


def batch_section(b: dict[str, Any]) -> str:
    rows = [["`simulate(backend='numpy')` one trajectory at a time", fmt(b["tps_simulate"]),
             "1"],
            ["`simulate()` (default) one trajectory at a time", fmt(b["tps_fast1"]),
             fmt(b["tps_fast1"] / b["tps_simulate"])],
            [f"`simulate_batch(backend='numpy')`, {b['numpy_runs']} runs", fmt(b["tps_numpy"]),
             fmt(b["tps_numpy"] / b["tps_simulate"])],
            [f"**`simulate_batch(backend='{b['backend']}')`**, {b['n_runs']} runs",
             fmt(b["tps"]), f"**{b['tps'] / b['tps_simulate']:.0f}**"]]
    return "\n".join([
        "### Batched Monte Carlo",
        "",
        f"{b['n_runs']:,} trajectories × 10 s at 1 kHz (the paper's run, adaptive law, "
        "random smooth θ(t) paths inside the ellipsoid, `ParameterPaths.sinusoids`), records "
        f"kept every 100 samples ({fmt(b['record_mb'])} MB), per-run metrics including the "
        f"empirical L2 gain (median {b['l2_median']:.4f}, max {b['l2_max']:.4f}; "
        f"{b['diverged']} diverged).",
        "",
        table(["path", "trajectory-steps / s", "ratio to the one-trajectory loop"], rows),
        "",
        f"- Wall time for {b['n_runs']:,} runs: **{fmt(b['elapsed'])} s** (goal < 60 s: "
        f"{'met' if b['elapsed'] < 60 else 'NOT met'}).",
    ])


# ---------------------------------------------------------------------------- 5b campaign
CAMPAIGN = "examples/campaigns/paper_10k.toml"


def _timed_campaign(out: Path, extra: list[str], campaign: str = CAMPAIGN
                    ) -> tuple[float, float, int]:
    """Wall and CPU seconds (this process's children: the CLI and its Dask workers) of one
    ``adaptive-hinf campaign`` into a fresh ``out``; and its exit status."""
    import resource
    import shutil
    import subprocess
    import sys

    shutil.rmtree(out, ignore_errors=True)
    cmd = [sys.executable, "-m", "adaptive_hinf.cli", "campaign", campaign, "--out", str(out),
           "--no-worst-case", "--quiet", *extra]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if proc.returncode != 0:
        print(proc.stderr[-2000:], flush=True)
    return wall, cpu, proc.returncode


#: The two campaigns timed end to end, with their goal (issue 20): the paper's scenario
#: (law (17) at every RK4 stage) and the same families flown by a 100 Hz digital controller.
CAMPAIGNS = {"paper_10k": (CAMPAIGN, 15.0),
             "paper_sampled": ("examples/campaigns/paper_sampled.toml", 30.0)}
#: Estimated limit of the kernel (issue 20): one RK4 step of the 3-state loop with law (17)
#: is about 4 stages x 60 flops; at about 2.4·10⁹ such flops/s per core, about 10⁷ steps/s
#: per core (the 2·10⁸ steps of the paper campaign in about 10 s on 2 cores).
FLOOR_STEPS_PER_CORE = 1.0e7


def _campaign_steps(path: str) -> int:
    """Run-steps of a campaign file: runs x controllers x grid steps."""
    from adaptive_hinf.campaign import load_campaign
    from adaptive_hinf.simulation.engine import step_count

    spec = load_campaign(ROOT / path)
    return spec.runs * len(spec.controllers) * step_count(spec.t_final, spec.dt)


def bench_campaign(repeat: int) -> dict[str, Any]:
    """The 10,000-run campaigns end to end, as a user types them (start-up, Dask cluster,
    chunks, report): one warm-up run (it fills numba's cache, as any earlier run would),
    then ``repeat`` timed runs into fresh output directories, the campaigns interleaved."""
    import tempfile

    out: dict[str, Any] = {"repeat": repeat}
    with tempfile.TemporaryDirectory(prefix="ah-bench-campaign-") as tmp:
        _timed_campaign(Path(tmp) / "warmup", [], CAMPAIGN)
        runs: dict[str, list[tuple[float, float, int]]] = {k: [] for k in CAMPAIGNS}
        for i in range(repeat):
            for key, (path, _) in CAMPAIGNS.items():
                runs[key].append(_timed_campaign(Path(tmp) / f"{key}{i}", [], path))
    for key, (path, goal) in CAMPAIGNS.items():
        walls = sorted(r[0] for r in runs[key])
        cpu = float(np.median([r[1] for r in runs[key]]))
        steps = _campaign_steps(path)
        out[key] = {"path": path, "goal": goal, "wall": float(np.median(walls)),
                    "wall_min": walls[0], "wall_max": walls[-1], "cpu": cpu, "steps": steps,
                    "steps_per_core": steps / cpu if cpu > 0 else math.nan,
                    "ok": all(r[2] == 0 for r in runs[key])}
    return out


def campaign_section(c: dict[str, Any]) -> str:
    rows = [[f"`{v['path']}`", fmt(v["wall"]), fmt(v["wall_min"]), fmt(v["wall_max"]),
             fmt(v["cpu"]), fmt(v["steps"]), fmt(v["steps_per_core"]),
             fmt(v["steps_per_core"] / FLOOR_STEPS_PER_CORE),
             "yes" if v["ok"] else "NO"]
            for k, v in c.items() if k in CAMPAIGNS]
    goals = [f"- `{v['path']}`: goal under {v['goal']:g} s: **{fmt(v['wall'])} s** — "
             f"{'met' if v['wall'] < v['goal'] and v['ok'] else 'NOT met'}."
             for k, v in c.items() if k in CAMPAIGNS]
    return "\n".join([
        "### The 10,000-run campaigns end to end",
        "",
        "`adaptive-hinf campaign FILE --out DIR --no-worst-case` (10,000 runs × 2 "
        "controllers × 10 s at 1 kHz, RK4: 2·10⁸ steps; the paper campaign evaluates the law "
        "at every stage, the sampled one at 100 Hz; local Dask cluster of 2 worker "
        "processes; report included), numba's cache warm (one warm-up run), "
        f"{c['repeat']} runs of each into fresh directories, interleaved. Steps/s per core "
        "is the run-steps over the CPU seconds of all processes (start-up, certificates "
        "and report included), beside the kernel's estimated limit "
        f"({FLOOR_STEPS_PER_CORE:.0e} steps/s per core):",
        "",
        table(["campaign", "median wall s", "min", "max", "median CPU s (all processes)",
               "run-steps", "steps/s per core", "of the limit", "exit 0"], rows),
        "",
        *goals,
        "- A first run on a fresh install also compiles the kernel (numba, on each worker): "
        "see the campaign section above the generated part.",
    ])


# ---------------------------------------------------------------------------- 6 OBE
def bench_obe(ns: list[int], n_samples: int) -> list[dict[str, Any]]:
    from adaptive_hinf.identification import FogelHuangIdentifier, OBEOptions
    from benchmarks.baselines.obe_numpy_loop import fogel_huang_loop

    rows = []
    for N in ns:
        rng = np.random.default_rng(N)
        theta = rng.standard_normal(N)
        Phi = rng.standard_normal((n_samples, N))
        y = Phi @ theta + rng.uniform(-0.1, 0.1, n_samples)
        P0 = 100.0 * np.eye(N)

        def default(P0: np.ndarray = P0, Phi: np.ndarray = Phi, y: np.ndarray = y) -> Any:
            # the call a user makes: default options (history kept), default backend
            return FogelHuangIdentifier(np.zeros(P0.shape[0]), P0).fit(Phi, y, 0.1)

        def numpy_backend(P0: np.ndarray = P0, Phi: np.ndarray = Phi,
                          y: np.ndarray = y) -> Any:
            return FogelHuangIdentifier(np.zeros(P0.shape[0]), P0,
                                        backend="numpy").fit(Phi, y, 0.1)

        def no_history(P0: np.ndarray = P0, Phi: np.ndarray = Phi,
                       y: np.ndarray = y) -> Any:
            # as the plain loop: no per-sample history (O(n m²) memory) kept
            return FogelHuangIdentifier(np.zeros(P0.shape[0]), P0, options=OBEOptions(
                keep_history=False)).fit(Phi, y, 0.1)

        def recursion_only(P0: np.ndarray = P0, Phi: np.ndarray = Phi,
                           y: np.ndarray = y) -> Any:
            # the loop's work: no history, no data-consistency LP at the result
            return FogelHuangIdentifier(np.zeros(P0.shape[0]), P0, options=OBEOptions(
                keep_history=False, check_consistency=False)).fit(Phi, y, 0.1)

        default()  # compile / load
        res = interleaved({
            "loop": lambda P0=P0, Phi=Phi, y=y: fogel_huang_loop(np.zeros(P0.shape[0]), P0,
                                                                 Phi, y, 0.1),
            "numpy": numpy_backend, "default": default, "no_history": no_history,
            "recursion": recursion_only}, 5)
        c_loop = res["loop"][1][0]
        c_np = np.asarray(res["numpy"][1].center)
        s_np = np.asarray(res["numpy"][1].shape)
        d = res["default"][1]
        rows.append({"N": N, "sps_loop": n_samples / res["loop"][0],
                     "sps_numpy": n_samples / res["numpy"][0],
                     "sps_default": n_samples / res["default"][0],
                     "sps_no_history": n_samples / res["no_history"][0],
                     "sps_recursion": n_samples / res["recursion"][0],
                     "backend": FogelHuangIdentifier(np.zeros(N), P0).backend,
                     "center_diff": float(np.max(np.abs(c_loop - c_np))),
                     "default_diff": float(max(np.max(np.abs(d.center - c_np)),
                                               np.max(np.abs(d.shape - s_np))
                                               / np.max(np.abs(s_np))))})
    return rows


def obe_section(rows: list[dict[str, Any]]) -> str:
    out = [[r["N"], fmt(r["sps_loop"]), fmt(r["sps_numpy"]),
            fmt(r["sps_numpy"] / r["sps_loop"]), f"{fmt(r['sps_default'])} ({r['backend']})",
            f"**{fmt(r['sps_default'] / r['sps_loop'], 2)}**", fmt(r["sps_no_history"]),
            fmt(r["sps_no_history"] / r["sps_loop"], 2), fmt(r["sps_recursion"]),
            f"**{fmt(r['sps_recursion'] / r['sps_loop'], 2)}**",
            f"{r['center_diff']:.1e}", f"{r['default_diff']:.1e}"] for r in rows]
    worst = min(r["sps_default"] / r["sps_loop"] for r in rows)
    worst_rec = min(r["sps_recursion"] / r["sps_loop"] for r in rows)
    return "\n".join([
        "### Identification throughput",
        "",
        "Fogel-Huang minimum-volume OBE, 2,000 samples of a random regression with "
        "|v| ≤ 0.1. The default call is `FogelHuangIdentifier(c, P0).fit(Phi, y, 0.1)` "
        "(default options: history kept; `backend=\"auto\"`, numba when installed); the "
        "NumPy backend is the same class with `backend=\"numpy\"`.",
        "",
        table(["N", "plain NumPy loop samples/s", "`backend=\"numpy\"` samples/s",
               "numpy / loop", "**default call** samples/s (backend)", "default / loop",
               "default, `keep_history=False` samples/s", "no history / loop",
               "`keep_history=False, check_consistency=False` samples/s",
               "recursion only / loop", "loop vs numpy: max |Δ centre|",
               "default vs numpy: max |Δ| (centre, rel. shape)"], out),
        "",
        f"- Goal ≥ 20× over the plain loop: smallest ratio of the default call "
        f"**{fmt(worst, 2)}×** — {'met' if worst >= 20 else 'NOT met'}; of the recursion "
        f"alone (the loop's work) **{fmt(worst_rec, 2)}×** — "
        f"{'met' if worst_rec >= 20 else 'NOT met'}. The default call also keeps the "
        "per-sample history and, at `result()`, checks that the data admit a parameter at "
        "the given bound (`check_consistency`: the centre as a witness, else the linear "
        "program of `smallest_noise_bound` over all samples), which the plain loop does "
        "not do. Both backends return the same `SetMembershipResult` (history, volumes, "
        "running intervals, statuses); the compiled one runs the recursion and its "
        "bookkeeping in one numba loop.",
    ])


def _yaw_rate_rows(n: int, seed: int = 0) -> dict[str, np.ndarray]:
    """A yaw-rate log r[k] = 0.98 r[k-1] + 0.2 u[k-2] + 0.0015 + e, |e| <= 2e-3."""
    rng = np.random.default_rng(seed)
    u = np.repeat(rng.uniform(-1, 1, n // 50 + 1), 50)[:n]
    e = rng.uniform(-2e-3, 2e-3, n)
    r = np.zeros(n)
    for k in range(2, n):  # plain loop: data generation, not timed
        r[k] = 0.98 * r[k - 1] + 0.2 * u[k - 2] + 0.0015 + e[k]
    return {"r": r, "u": u}


def bench_identify_log(n: int, repeat: int) -> dict[str, Any]:
    """``identify_model`` on an n-sample log against the plain NumPy loop of the recursion.

    Time: medians of interleaved runs. Memory: peak of tracemalloc (NumPy reports its
    buffers to it) in a separate run of each, so that tracing does not slow the timings.
    """
    import tracemalloc

    from adaptive_hinf.identification import RegressionModel, identify_model, smallest_noise_bound
    from benchmarks.baselines.obe_numpy_loop import fogel_huang_loop

    data = _yaw_rate_rows(n)
    model = RegressionModel.parse("r", ["r[k-1]", "u[k-2]", "1"], names=["a", "b", "c"])
    reg = model.build(data)
    lo, hi = np.array([-10.0, -10.0, -1.0]), np.array([10.0, 10.0, 1.0])
    c0, P0 = 0.5 * (lo + hi), np.diag(3 * (0.5 * (hi - lo)) ** 2)
    gamma = 1.2 * smallest_noise_bound(reg.Phi, reg.y).gamma_star
    fns: dict[str, Callable[[], Any]] = {
        "identify_model": lambda: identify_model(model, reg, gamma=gamma, prior_lower=lo,
                                                 prior_upper=hi),
        "gamma_star": lambda: smallest_noise_bound(reg.Phi, reg.y),
        "loop": lambda: fogel_huang_loop(c0, P0, reg.Phi, reg.y, gamma),
    }
    fns["identify_model"]()  # compile the numba kernel
    res = interleaved(fns, repeat)
    peaks = {}
    for k, fn in fns.items():
        tracemalloc.start()
        fn()
        peaks[k] = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    ident = res["identify_model"][1]
    loop_c = res["loop"][1][0]
    return {"n": reg.n_samples, "seconds": {k: v[0] for k, v in res.items()},
            "peak_mb": {k: v / 2**20 for k, v in peaks.items()},
            "status": ident.status.value,
            "center_diff": float(np.max(np.abs(ident.center - loop_c)))}


def identify_log_section(b: dict[str, Any]) -> str:
    s, mb = b["seconds"], b["peak_mb"]
    rows = [["`identify_model` (volume, default options)", fmt(s["identify_model"]),
             fmt(mb["identify_model"])],
            ["of which γ* alone (`smallest_noise_bound`)", fmt(s["gamma_star"]),
             fmt(mb["gamma_star"])],
            ["plain NumPy loop of the recursion", fmt(s["loop"]), fmt(mb["loop"])]]
    return "\n".join([
        "### Identification of a long log",
        "",
        f"A yaw-rate model with bias and one-sample delay, {b['n']:,} regression rows. "
        "`identify_model` runs γ* (LP by constraint generation), the compiled Fogel-Huang "
        "recursion with its history, the data-consistency check, the input-relevance LP "
        "and the excitation diagnostics; the loop runs the bare recursion only.",
        "",
        table(["", "seconds (median)", "peak MB (tracemalloc)"], rows),
        "",
        f"- status {b['status']}; max |Δ centre| against the loop {b['center_diff']:.1e} "
        f"(the same recursion; the prior is the same box). `identify_model` is "
        f"{s['loop'] / s['identify_model']:.1f}× faster than the loop.",
    ])


# ---------------------------------------------------------------------------- 7 latency
def bench_latency(n_calls: int) -> dict[str, Any]:
    from adaptive_hinf.control import SampledController

    _, _, law = paper_law()
    ctrl = SampledController(law, 1e-3, C1=[[1.0, 0.0]])
    rng = np.random.default_rng(0)
    xs = rng.standard_normal((n_calls, 2))
    times = np.empty(n_calls)
    for i in range(n_calls):
        x = xs[i]
        t0 = time.perf_counter_ns()
        ctrl.step(x, [20.0])
        times[i] = time.perf_counter_ns() - t0
    times_law = np.empty(n_calls)
    mem = law.initial_memory()
    xb = rng.standard_normal((n_calls, 3))
    for i in range(n_calls):
        t0 = time.perf_counter_ns()
        _, mem = law._evaluate(xb[i], mem)
        times_law[i] = time.perf_counter_ns() - t0
    return {"median_us": float(np.median(times)) / 1e3,
            "p99_us": float(np.percentile(times, 99)) / 1e3,
            "law_median_us": float(np.median(times_law)) / 1e3,
            "law_p99_us": float(np.percentile(times_law, 99)) / 1e3, "n": n_calls}


def latency_section(lat: dict[str, Any]) -> str:
    return "\n".join([
        "### Controller latency",
        "",
        table(["call", "median µs", "99th percentile µs"], [
            ["`SampledController.step(x, r)` (validation, integral, law (17))",
             fmt(lat["median_us"]), fmt(lat["p99_us"])],
            ["`AdaptiveLaw._evaluate` (the maths only)", fmt(lat["law_median_us"]),
             fmt(lat["law_p99_us"])]]),
        "",
        f"{lat['n']:,} calls each on random states, paper gains; a 1 kHz loop has 1000 µs.",
    ])


# ---------------------------------------------------------------------------- main
def write_doc(body: str) -> None:
    DOC.parent.mkdir(parents=True, exist_ok=True)
    text = DOC.read_text() if DOC.exists() else "# Performance\n\n" + BEGIN + "\n" + END + "\n"
    if BEGIN not in text or END not in text:
        text = text.rstrip() + "\n\n" + BEGIN + "\n" + END + "\n"
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    DOC.write_text(head + BEGIN + "\n" + body.strip() + "\n" + END + tail)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small sizes (smoke run)")
    ap.add_argument("--no-write", action="store_true", help="print, do not touch the docs")
    args = ap.parse_args(argv)
    quick = args.quick
    started = _dt.datetime.now(_dt.UTC)
    print("design ...", flush=True)
    design = bench_design(repeat=3 if quick else 7)
    print("scaling ...", flush=True)
    scaling = bench_scaling(max_n=3 if quick else 8, vertex_limit=30 if quick else 240,
                            cvxpy_max=2 if quick else 3)
    scaling_plot(scaling)
    print("single run ...", flush=True)
    single = bench_single(repeat=3 if quick else 5)
    print("batch ...", flush=True)
    batch = bench_batch(n_runs=500 if quick else 10_000)
    print("campaign (end to end) ...", flush=True)
    campaign = bench_campaign(repeat=1 if quick else 3)
    print("identification ...", flush=True)
    obe = bench_obe([3, 5] if quick else [3, 4, 6, 8, 10], 500 if quick else 2000)
    print("identification of a long log ...", flush=True)
    long_log = bench_identify_log(20_000 if quick else 1_000_000, 1 if quick else 3)
    print("latency ...", flush=True)
    lat = bench_latency(2_000 if quick else 20_000)
    print("sampled-data certificates (direct against cvxpy) ...", flush=True)
    from benchmarks.sampled import bench_sampled, sampled_section

    sampled = bench_sampled(quick=quick)
    cmd = "python -m benchmarks" + (" --quick" if quick else "")
    header = "\n".join([
        f"_Generated by `{cmd}` on {started:%Y-%m-%d %H:%M} UTC; do not edit by hand._",
        "",
        f"Machine: {machine()}.",
        "",
        "Ratios are medians of interleaved runs in one process; absolute seconds are context "
        "only (the machine is shared and noisy).",
    ])
    body = "\n\n".join([header, design_section(design), scaling_section(scaling),
                        single_section(single), batch_section(batch),
                        campaign_section(campaign), obe_section(obe),
                        identify_log_section(long_log),
                        latency_section(lat), sampled_section(sampled)])
    if args.no_write:
        print(body)
    else:
        write_doc(body)
        print(f"wrote {DOC.relative_to(ROOT)} and {IMG.relative_to(ROOT)}/scaling.png")
    from benchmarks import cold_start  # its own section of the same document

    return cold_start.main((["--no-reproduce"] if quick else [])
                           + (["--no-write"] if args.no_write else []))


if __name__ == "__main__":
    raise SystemExit(main())
