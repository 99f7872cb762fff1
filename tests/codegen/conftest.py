"""Fixtures of the C-export tests: a C compiler, controllers to export, a C runner.

The runner compiles the generated ``<name>.c`` with the flags the issue asks for
(``-std=c99 -Wall -Wextra -Werror -pedantic -O2``), links it with a small driver into a
shared library, and runs a whole input sequence through ``<name>_step`` in one ``ctypes``
call, returning the inputs, the estimates ``θ̂``, the integrals and the applied inputs of
every step, side by side with :class:`~adaptive_hinf.control.SampledController` run on
the same sequence.
"""

from __future__ import annotations

import ctypes
import os
import shutil
import subprocess
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla

from adaptive_hinf import MeasurementError, NonFiniteError, augment_with_integrator, export_c
from adaptive_hinf.codegen import UnstableSampleTimeWarning
from adaptive_hinf.control import AdaptiveLaw, FixedGainLaw, SampledController
from adaptive_hinf.models import Ellipsoid, UncertainAffineSystem
from adaptive_hinf.plants import PAPER_GAINS, paper_yaw_ellipsoid, paper_yaw_system

#: The warning flags of the issue; -O2 as a flight build would use.
STRICT_FLAGS = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2")


def find_c_compiler() -> str | None:
    """``$CC`` if set, else the first of cc, gcc, clang on PATH."""
    env = os.environ.get("CC")
    if env and shutil.which(env):
        return env
    for cand in ("cc", "gcc", "clang"):
        if shutil.which(cand):
            return cand
    return None


@pytest.fixture(scope="session")
def c_compiler() -> str:
    cc = find_c_compiler()
    if cc is None:
        pytest.skip("no C compiler (cc, gcc or clang) on PATH; .ci/run installs gcc")
    return cc


def compile_strict(cc: str, source: Path, obj: Path, *extra: str) -> None:
    """Compile one file with :data:`STRICT_FLAGS`; fail the test with the compiler's text."""
    cmd = [cc, *STRICT_FLAGS, *extra, "-c", str(source), "-o", str(obj)]
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        pytest.fail(f"{' '.join(cmd)} failed:\n{proc.stdout}\n{proc.stderr}")


# ---------------------------------------------------------------------- controllers
PAPER_K0 = np.array([PAPER_GAINS["K0"]], dtype=float)
PAPER_K = np.array(PAPER_GAINS["K"], dtype=float)[:, None, :]


def _nominal_p(aug, k0):
    """An SPD P for the law's algebra: the nominal closed-loop Lyapunov solution."""
    return sla.solve_continuous_lyapunov((aug.A0 + aug.B0 @ k0).T, -np.eye(aug.n_states))


def paper_law(kind: str, **options):
    """The published gains on the paper's plant (P: nominal Lyapunov solution)."""
    if kind == "fixed":
        return FixedGainLaw(PAPER_K0, n_params=3)
    aug = augment_with_integrator(paper_yaw_system())
    return AdaptiveLaw(aug, paper_yaw_ellipsoid(), PAPER_K0, PAPER_K,
                       _nominal_p(aug, PAPER_K0), **options)


def mimo_law(kind: str, **options):
    """A seeded 3-state, 2-input, 2-output plant with N = 2 and a full (rotated) Σ.

    Exercises what the paper's SISO case does not: several inputs and integrators, a
    non-diagonal Σ, a non-trivial ``K_I`` for anti-windup.
    """
    rng = np.random.default_rng(2026)
    n, m, p, big_n = 3, 2, 2, 2
    a0 = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-1.0, -2.0, -1.5]])
    b0 = np.array([[0.0, 0.0], [1.0, 0.2], [0.3, 2.0]])
    a = 0.3 * rng.standard_normal((big_n, n, n))
    b = 0.2 * rng.standard_normal((big_n, n, m))
    c1 = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.5]])
    sys = UncertainAffineSystem(A0=a0, A=a, B0=b0, B=b, Bw0=np.eye(n)[:, :1], C1=c1)
    aug = augment_with_integrator(sys)
    nbar = aug.n_states
    k0 = -rng.uniform(0.5, 2.0, (m, nbar)) * np.sign(rng.standard_normal((m, nbar)))
    k0[:, :p] = np.array([[3.0, 0.5], [-0.4, 2.5]])  # a well-conditioned integral block
    k = 0.2 * rng.standard_normal((big_n, m, nbar))
    q = np.linalg.qr(rng.standard_normal((big_n, big_n)))[0]
    sigma = q @ np.diag([0.5, 0.2]) @ q.T
    p_mat = rng.standard_normal((nbar, nbar))
    p_mat = p_mat @ p_mat.T + nbar * np.eye(nbar)
    if kind == "fixed":
        return FixedGainLaw(k0, n_params=big_n), c1
    return AdaptiveLaw(aug, Ellipsoid(sigma), k0, k, p_mat, **options), c1


# ---------------------------------------------------------------------- the runner
@dataclass
class Trace:
    """Per-step outputs of one run: status, command, θ̂, integral seen, applied input."""

    rc: np.ndarray
    u: np.ndarray
    theta: np.ndarray
    integral: np.ndarray
    applied: np.ndarray


def run_python(ctrl: SampledController, xs: np.ndarray, rs: np.ndarray) -> Trace:
    """The reference: ``SampledController.step`` on every sample (NaN where it refuses,
    with the C step's return code: 1 non-finite, 2 outside the envelope, 3 overflow)."""
    ctrl.reset()
    steps, m = xs.shape[0], ctrl.law.n_inputs
    big_n = ctrl.law.n_params if isinstance(ctrl.law, AdaptiveLaw) else 0
    out = Trace(np.zeros(steps, dtype=int), np.full((steps, m), np.nan),
                np.full((steps, big_n), np.nan), np.full((steps, len(ctrl.integral)), np.nan),
                np.full((steps, m), np.nan))
    for k in range(steps):
        try:
            out.u[k] = ctrl.step(xs[k], rs[k])
        except NonFiniteError:
            out.rc[k] = 1
        except MeasurementError as err:  # the C step's ERR_ENVELOPE / ERR_OVERFLOW
            out.rc[k] = {"envelope": 2, "overflow": 3}[err.reason]
        out.theta[k] = ctrl.theta_hat[:big_n]
        out.integral[k] = ctrl.integral
        out.applied[k] = ctrl.applied_input
    return out


_SHIM = """\
#include "{name}.h"

void drv_run(int steps, const {name}_real *xs, const {name}_real *rs, {name}_real *us,
             {name}_real *th, {name}_real *xi, {name}_real *ap, int *rc)
{{
    {name}_state s;
    int k, i;
    {name}_init(&s);
    for (k = 0; k < steps; ++k) {{
        rc[k] = {name}_step(&s, xs + k * {n}, rs + k * {p}, us + k * {m});
        {theta_copy}
        for (i = 0; i < {p}; ++i) {{
            xi[k * {p} + i] = s.last_integral[i];
        }}
        {name}_applied_input(&s, ap + k * {m});
    }}
}}
"""


class CController:
    """A generated controller compiled into a shared library."""

    def __init__(self, ctrl: SampledController, folder: Path, cc: str, *, name: str = "ahinf",
                 precision: str = "double", **export_options) -> None:
        # The agreement tests compare the C and the Python step on any loop, also one that
        # is unstable at its rate (the made-up MIMO plant): force the export; the refusal
        # itself is tested in test_bad_input.py.
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UnstableSampleTimeWarning)
            self.result = export_c(ctrl, folder, name=name, precision=precision,
                                   **{"force": True, **export_options})
        r = self.result
        self.dtype = np.float64 if precision == "double" else np.float32
        theta_copy = (f"for (i = 0; i < {r.n_params}; ++i) {{ th[k * {r.n_params} + i] = "
                      "s.theta_hat[i]; }" if r.n_params else "(void)th;")
        shim = folder / "drv_shim.c"
        shim.write_text(_SHIM.format(name=name, n=r.n_states, p=r.n_outputs, m=r.n_inputs,
                                     theta_copy=theta_copy), encoding="utf-8")
        objs = []
        for src in (r.source, shim):
            obj = src.with_suffix(".o")
            compile_strict(cc, src, obj, "-fPIC")
            objs.append(str(obj))
        self.library = folder / f"lib{name}_drv.so"
        proc = subprocess.run([cc, "-shared", "-o", str(self.library), *objs, "-lm"],
                              capture_output=True, text=True, check=False)
        if proc.returncode != 0:
            pytest.fail(f"linking failed:\n{proc.stderr}")
        self._lib = ctypes.CDLL(str(self.library))

    def run(self, xs: np.ndarray, rs: np.ndarray) -> Trace:
        r, dt = self.result, self.dtype
        steps = xs.shape[0]
        x = np.ascontiguousarray(xs, dtype=dt)
        rr = np.ascontiguousarray(rs, dtype=dt)
        u = np.full((steps, r.n_inputs), np.nan, dtype=dt)
        th = np.zeros((steps, max(r.n_params, 1)), dtype=dt)
        xi = np.zeros((steps, r.n_outputs), dtype=dt)
        ap = np.zeros((steps, r.n_inputs), dtype=dt)
        rc = np.zeros(steps, dtype=np.intc)

        def ptr(a):
            return a.ctypes.data_as(ctypes.c_void_p)

        self._lib.drv_run(ctypes.c_int(steps), ptr(x), ptr(rr), ptr(u), ptr(th), ptr(xi),
                          ptr(ap), ptr(rc))
        u[rc != 0] = np.nan
        return Trace(rc.astype(int), u.astype(np.float64),
                     th[:, :r.n_params].astype(np.float64), xi.astype(np.float64),
                     ap.astype(np.float64))


@pytest.fixture
def build_c(c_compiler, tmp_path):
    """``build_c(ctrl, precision=..., **export_options)`` → :class:`CController`."""
    counter = iter(range(1000))

    def build(ctrl: SampledController, **options) -> CController:
        folder = tmp_path / f"build{next(counter)}"
        return CController(ctrl, folder, c_compiler, **options)

    return build


@pytest.fixture(scope="session")
def laws():
    return {"paper_law": paper_law, "mimo_law": mimo_law}


@pytest.fixture(scope="session")
def python_trace():
    """``python_trace(ctrl, xs, rs)`` → :class:`Trace` of ``SampledController.step``."""
    return run_python


# ---------------------------------------------------------------------- measured figures
_AGREEMENT: list[dict[str, float | str]] = []


@pytest.fixture(scope="session")
def agreement_log():
    """``agreement_log(precision, c_trace, py_trace)``: keep the disagreement of a run.

    The maxima over all runs are printed at the end of the session (the figures of
    docs/c-export.md).
    """

    def log(precision: str, c: Trace, py: Trace) -> None:
        ok = py.rc == 0
        du = np.abs(c.u[ok] - py.u[ok])
        au = np.abs(py.u[ok])
        big = au > 1e-3
        _AGREEMENT.append({
            "precision": precision,
            "steps": float(ok.sum()),
            "u_abs": float(du.max()),
            "u_mixed": float(np.max(du / (1.0 + au))),
            "u_rel_big": float(np.max(du[big] / au[big])),
            "u_rel_peak": float(du.max() / au.max()),
            "theta_abs": float(np.max(np.abs(c.theta - py.theta), initial=0.0)),
            "integral_abs": float(np.max(np.abs(c.integral - py.integral))),
        })

    return log


def pytest_terminal_summary(terminalreporter):
    if not _AGREEMENT:
        return
    terminalreporter.section("C/Python agreement (max over runs)")
    for precision in dict.fromkeys(str(r["precision"]) for r in _AGREEMENT):
        rows = [r for r in _AGREEMENT if r["precision"] == precision]
        keys = ("u_abs", "u_mixed", "u_rel_big", "u_rel_peak", "theta_abs", "integral_abs")
        worst = {k: max(float(r[k]) for r in rows) for k in keys}
        steps = int(sum(float(r["steps"]) for r in rows))
        terminalreporter.write_line(
            f"{precision}: {len(rows)} runs, {steps} steps; "
            + ", ".join(f"{k} {v:.2e}" for k, v in worst.items()))
