"""examples/c builds with the README's command (and make) and computes the loop Python does.

Oracle: the same closed loop written in Python: the plant matrices of
:func:`~adaptive_hinf.plants.paper_yaw_system` (not main.c's copy), the same RK4 step at
1 ms, :meth:`SampledController.step` every 10 steps. Tolerance: every printed column
within ``1e-9`` of its peak (the two loops differ only in the summation order of small
products, and the sampled closed loop is stable, so rounding does not grow).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from adaptive_hinf import load_design, save_design
from adaptive_hinf.control import AdaptiveLaw, SampledController
from adaptive_hinf.plants import paper_yaw_system
from adaptive_hinf.workflows import paper_design

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "c"


@pytest.fixture(scope="module")
def design_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("example") / "design.json"
    save_design(paper_design(gains="published"), path)
    return path


def _env() -> dict[str, str]:
    env = dict(os.environ)
    src = str(Path(__file__).resolve().parents[2] / "src")
    env["PYTHONPATH"] = src + os.pathsep + env.get("PYTHONPATH", "")
    return env


def python_loop(design_path: Path) -> np.ndarray:
    plant = paper_yaw_system()
    a0, b0, bw0 = plant.A0, plant.B0[:, 0], plant.Bw0[:, 0]
    design = load_design(design_path)
    ctrl = SampledController(AdaptiveLaw.from_design(design), 0.01, C1=plant.C1)
    dt = 0.001

    def f(x, u, t):
        w = 5.0 if 3.0 <= t <= 4.0 else 0.0
        return a0 @ x + b0 * u + bw0 * w

    x, u, rows = np.zeros(2), 0.0, []
    for k in range(10000):
        t = k * dt
        if k % 10 == 0:
            u = float(ctrl.step(x, [20.0])[0])
            rows.append((t, x[0], x[1], u))
        k1 = f(x, u, t)
        k2 = f(x + 0.5 * dt * k1, u, t + 0.5 * dt)
        k3 = f(x + 0.5 * dt * k2, u, t + 0.5 * dt)
        k4 = f(x + dt * k3, u, t + dt)
        x = x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return np.array(rows)


def _check_output(csv_text: str, expected: np.ndarray) -> None:
    lines = csv_text.strip().splitlines()
    assert lines[0] == "t,phi,r,u"
    got = np.array([[float(v) for v in line.split(",")] for line in lines[1:]])
    assert got.shape == expected.shape
    peak = np.max(np.abs(expected), axis=0)
    assert np.all(np.abs(got - expected) <= 1e-9 * peak)
    assert abs(got[-1, 1] - 20.0) < 0.1  # and it tracks phi_d = 20


def test_readme_command_builds_and_matches_python(design_file, tmp_path, c_compiler):
    work = tmp_path / "c"
    shutil.copytree(EXAMPLE, work)
    shutil.copy(design_file, work / "design.json")
    # the README's one-line command, with this interpreter for `adaptive-hinf`
    export = [sys.executable, "-m", "adaptive_hinf", "export", "design.json", "--out",
              "build", "--sample-time", "0.01"]
    build = [c_compiler, "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-pedantic",
             "-Ibuild", "main.c", "build/ahinf.c", "-lm", "-o", "build/yaw_loop"]
    for cmd in (export, build):
        proc = subprocess.run(cmd, cwd=work, env=_env(), capture_output=True, text=True,
                              check=False)
        assert proc.returncode == 0, f"{' '.join(cmd)}:\n{proc.stdout}\n{proc.stderr}"
    run = subprocess.run([str(work / "build" / "yaw_loop")], capture_output=True, text=True,
                         check=True)
    _check_output(run.stdout, python_loop(design_file))
    readme = (EXAMPLE / "README.md").read_text()
    assert " ".join(export[3:]) in readme and " ".join(build[1:]) in readme


def test_makefile(design_file, tmp_path, c_compiler):
    make = shutil.which("make")
    if make is None:
        pytest.skip("make not on PATH (the README's one-line command is tested above)")
    work = tmp_path / "c"
    shutil.copytree(EXAMPLE, work)
    proc = subprocess.run([make, f"DESIGN={design_file}", f"PYTHON={sys.executable}",
                           f"CC={c_compiler}", "run"], cwd=work, env=_env(),
                          capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stderr
    csv = proc.stdout[proc.stdout.index("t,phi,r,u"):]
    _check_output(csv, python_loop(design_file))
