"""Hostile inputs to the simulation engine (issue 10 items 3, 6, 7): false verdicts, absurd
sizes, a read-only install.

Oracles: the RK4 stability region (a mode with |hλ| far outside [-2.785, 0] on the real
axis makes the integration itself blow up), the scale of the scenario (a run that grows by
many orders of magnitude has diverged), and the arithmetic of the memory estimate.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from adaptive_hinf import ParameterError
from adaptive_hinf.control import AdaptiveLaw, FixedGainLaw
from adaptive_hinf.models import augment_with_integrator
from adaptive_hinf.plants import (
    PAPER_GAINS,
    paper_yaw_ellipsoid,
    paper_yaw_system,
    paper_yaw_weights,
)
from adaptive_hinf.simulation import DIVERGENCE_FACTOR, Scenario, SimulationStatus, simulate
from adaptive_hinf.simulation._kernels import have_numba
from adaptive_hinf.workflows import paper_scenario

# They run the compiled simulation kernel: one xdist worker for all (tests/conftest.py).
pytestmark = pytest.mark.kernel

BACKENDS = ["numpy", pytest.param("numba", marks=pytest.mark.skipif(
    not have_numba(), reason="numba is not installed"))]
K0 = np.array([PAPER_GAINS["K0"]])


@pytest.fixture(scope="module")
def adaptive():
    from adaptive_hinf.synthesis import evaluate_variable_gains

    aug = augment_with_integrator(paper_yaw_system())
    d = evaluate_variable_gains(aug, paper_yaw_ellipsoid(), paper_yaw_weights(), K0,
                                np.array(PAPER_GAINS["K"])[:, None, :])
    return AdaptiveLaw.from_design(d)


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_step_rk4_is_unstable_with_is_refused_with_the_safe_step(backend):
    # dt = 20 on a 10 s horizon (issue 10: returned SUCCESS with |x| = 1.7e11).
    law = FixedGainLaw(K0, n_params=3)
    with pytest.raises(ParameterError, match=r"too large for rk4.*Use dt <= "):
        simulate(paper_yaw_system(), law, paper_scenario(), dt=20.0, backend=backend)


@pytest.mark.parametrize("backend", BACKENDS)
def test_an_unstable_integration_is_never_success(backend, adaptive):
    # dt = 0.1 (issue 10: the campaign then reported gains up to 2e40 as violations).
    with pytest.warns(RuntimeWarning, match="too large"):
        res = simulate(paper_yaw_system(), adaptive, paper_scenario(), dt=0.1,
                       backend=backend, step_check="warn")
    assert res.status is SimulationStatus.NUMERICALLY_UNSTABLE
    assert "numerically unstable" in res.message
    assert np.all(np.isfinite(res.x))
    # the relative bound held
    assert np.max(np.abs(res.xbar)) <= DIVERGENCE_FACTOR * 20.0 * 1.0000001


def test_a_growing_sampled_run_is_diverged_not_success():
    # A sampled controller at 40 Hz that the step resolves (dt = 1e-3 is safe for the plant
    # between samples) but whose loop is unstable at that rate: DIVERGED (a true
    # instability of the sampled-data loop), far below the old bound of 1e100.
    law = FixedGainLaw(K0 * 4.0, n_params=3)
    res = simulate(paper_yaw_system(), law, paper_scenario(t_final=10.0),
                   controller_update="sampled", sample_time=0.025)
    assert res.status is SimulationStatus.DIVERGED
    assert np.max(np.abs(res.xbar)) <= DIVERGENCE_FACTOR * 20.0 * 1.0000001


def test_an_absurd_horizon_is_refused_with_the_numbers_and_can_be_forced():
    law = FixedGainLaw(K0, n_params=3)
    with pytest.raises(ParameterError, match=r"GiB \(limit 2 GiB\).*memory_limit=None"):
        simulate(paper_yaw_system(), law, Scenario(1e6, [20.0]), dt=1e-3)
    with pytest.raises(ParameterError, match="memory_limit=None"):
        simulate(paper_yaw_system(), law, Scenario(1.0, [20.0]), dt=1e-12)
    # the override: a small limit refuses, no limit runs
    with pytest.raises(ParameterError, match="GiB"):
        simulate(paper_yaw_system(), law, Scenario(1.0, [20.0]), memory_limit=1e3)
    assert simulate(paper_yaw_system(), law, Scenario(0.01, [20.0]), memory_limit=None).success


@pytest.mark.slow  # numba compiles the kernels uncached, in a subprocess
def test_import_and_simulate_on_a_read_only_install(tmp_path: Path):
    """The whole package on a read-only install (see _read_only_run)."""
    _read_only_run(tmp_path)


def _read_only_run(tmp_path: Path) -> None:
    """numba cannot cache (no writable cache location: NUMBA_CACHE_DIR, HOME and the
    package's __pycache__ all unusable): import works, and the first compiled run warns
    once and compiles in memory. Runs in a subprocess on a copy of the package."""
    import shutil

    import adaptive_hinf

    src = Path(adaptive_hinf.__file__).parent
    site = tmp_path / "site"
    shutil.copytree(src, site / "adaptive_hinf",
                    ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc"))
    blocker = tmp_path / "not-a-dir"
    blocker.write_text("a file, so nothing can be created below it (even as root)")
    for d in (site / "adaptive_hinf").rglob("*"):
        if d.is_dir():
            (d / "__pycache__").write_text("blocked")
    (site / "adaptive_hinf" / "__pycache__").write_text("blocked")
    for d in (site / "adaptive_hinf").rglob("*"):
        if d.is_file():
            d.chmod(0o444)
    code = textwrap.dedent("""
        import warnings
        import adaptive_hinf
        from adaptive_hinf.control import FixedGainLaw
        from adaptive_hinf.plants import PAPER_GAINS, paper_yaw_system
        from adaptive_hinf.simulation import simulate
        from adaptive_hinf.workflows import paper_scenario
        with warnings.catch_warnings(record=True) as w:
            warnings.simplefilter("always")
            res = simulate(paper_yaw_system(), FixedGainLaw([PAPER_GAINS["K0"]], n_params=3),
                           paper_scenario(t_final=0.1))
            res2 = simulate(paper_yaw_system(), FixedGainLaw([PAPER_GAINS["K0"]], n_params=3),
                            paper_scenario(t_final=0.1))
        cache = [x for x in w if "cache" in str(x.message)]
        print(res.success, res2.success, len(cache), adaptive_hinf.__file__)
    """)
    env = {**os.environ, "PYTHONPATH": str(site), "NUMBA_CACHE_DIR": str(blocker / "numba"),
           "HOME": str(blocker / "home"), "PYTHONDONTWRITEBYTECODE": "1"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                         text=True, timeout=900, check=False)
    assert out.returncode == 0, out.stderr[-3000:]
    ok1, ok2, n_warn, path = out.stdout.split()
    assert (ok1, ok2) == ("True", "True")
    assert path.startswith(str(site))
    assert int(n_warn) == (1 if have_numba() else 0)
    # and the CLI's --help works there too
    helped = subprocess.run([sys.executable, "-m", "adaptive_hinf.cli._main", "--help"],
                            env=env, capture_output=True, text=True, timeout=300, check=False)
    assert helped.returncode == 0, helped.stderr[-2000:]
