"""``backend="auto"``: no compile that costs more than it saves, and numba's cache read right.

Oracles: the policy's own statement (the kernel once built in the process; before, NumPy
until the NumPy work of the process reaches ``LOAD_BREAK_EVEN_STEPS`` when numba's cache
holds the kernel, ``BREAK_EVEN_STEPS`` when it does not, then the kernel); numba itself
for the cache (a function compiled with ``cache=True`` in one process is found by
:func:`~adaptive_hinf._jit.cached_on_disk` in the next, not before, not after its source
changed, not without a cache locator); the NumPy back-end, bit for bit, for the result of
an ``"auto"`` run sent to NumPy.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from adaptive_hinf import _jit
from adaptive_hinf.control import FixedGainLaw
from adaptive_hinf.plants import PAPER_GAINS, paper_yaw_system
from adaptive_hinf.simulation import LinearUncertainPlant, _kernels, simulate, simulate_batch
from adaptive_hinf.simulation.batch import pinned_backend, resolve_backend
from adaptive_hinf.workflows import paper_scenario

needs_numba = pytest.mark.skipif(not _jit.have_numba(), reason="numba is not installed")


@pytest.fixture
def cold(monkeypatch):
    """A process where the kernel is neither built nor cached, and nothing ran on NumPy."""
    monkeypatch.setattr(_kernels, "is_built", lambda key: False)
    monkeypatch.setattr(_kernels, "kernel_cached", lambda: False)
    monkeypatch.setattr(_kernels, "_NUMPY_STEPS", [0])
    monkeypatch.setattr(_kernels, "compiled_kernel", lambda: "the kernel")


@pytest.mark.parametrize("cached", [False, True])
def test_auto_rents_numpy_until_the_kernel_pays(cold, monkeypatch, cached):
    monkeypatch.setattr(_kernels, "kernel_cached", lambda: cached)
    cost = _kernels.LOAD_BREAK_EVEN_STEPS if cached else _kernels.BREAK_EVEN_STEPS
    step = cost // 4 + 1
    assert [_kernels.auto_compiles(step) for _ in range(4)] == [False, False, False, True]
    assert _kernels._NUMPY_STEPS == [3 * step]  # the NumPy runs are counted, not the kernel's
    monkeypatch.setattr(_kernels, "is_built", lambda key: True)
    assert _kernels.auto_compiles(1)  # built: always the kernel


def test_break_evens_are_ordered():
    # A compile costs more than a cache load; the README's one 10 s run at 1 kHz stays on
    # NumPy either way.
    assert 10_001 < _kernels.LOAD_BREAK_EVEN_STEPS < _kernels.BREAK_EVEN_STEPS


@needs_numba
def test_resolve_backend_on_a_cold_cache(cold):
    small, large = 10_000, _kernels.BREAK_EVEN_STEPS
    assert resolve_backend("auto", compiled_ok=True, work=small) == "numpy"
    assert resolve_backend("auto", compiled_ok=True, work=large) == "numba"
    # An explicit choice is obeyed and not counted.
    before = list(_kernels._NUMPY_STEPS)
    assert resolve_backend("numba", compiled_ok=True, work=small) == "numba"
    assert resolve_backend("numpy", compiled_ok=True, work=small) == "numpy"
    assert _kernels._NUMPY_STEPS == before
    assert pinned_backend() == "numba"  # a campaign's back-end, whatever the cache


def test_cold_auto_simulate_is_the_numpy_run(cold):
    # Oracle: simulate(backend="numpy"), bit for bit; simulate_batch reports the back-end.
    plant = LinearUncertainPlant(paper_yaw_system())
    law = FixedGainLaw([PAPER_GAINS["K0"]], n_params=3)
    sc = paper_scenario(time_varying=True, t_final=0.5)
    auto = simulate(plant, law, sc)
    ref = simulate(plant, law, sc, backend="numpy")
    assert auto.x.tobytes() == ref.x.tobytes() and auto.u.tobytes() == ref.u.tobytes()
    assert simulate_batch(plant, law, [sc, sc]).backend == "numpy"


_MODULE = "def bump(x):\n    return x + 1.0\n"
_PROBE = textwrap.dedent("""
    import json, logging, sys
    sys.path.insert(0, sys.argv[1])
    logging.basicConfig(level=logging.INFO, format="%(levelname)s:%(message)s")
    from adaptive_hinf import _jit
    import tiny
    before = _jit.cached_on_disk(tiny.bump)
    f = _jit.compile_once("bump", lambda cache: _jit.njit(tiny.bump, cache=cache), "bump",
                          entry=tiny.bump, compile_seconds=9.0)
    print(json.dumps({"before": before, "value": f(1.0)}))
""")


def _probe(folder: Path, cache: Path, **env: str) -> tuple[dict[str, object], str]:
    run_env = {**os.environ, "NUMBA_CACHE_DIR": str(cache), **env}
    out = subprocess.run([sys.executable, "-c", _PROBE, str(folder)], capture_output=True,
                         text=True, check=True, env=run_env, timeout=300)
    return json.loads(out.stdout.strip().splitlines()[-1]), out.stderr


@needs_numba
def test_cached_on_disk_reads_numbas_own_index(tmp_path):
    src, cache = tmp_path / "src", tmp_path / "cache"
    src.mkdir()
    (src / "tiny.py").write_text(_MODULE)
    first, log = _probe(src, cache)
    assert first == {"before": False, "value": 2.0}
    assert "WARNING:numba is compiling bump" in log  # compile_seconds >= 5: told loudly
    second, log = _probe(src, cache)
    assert second["before"] is True and "compiling" not in log
    # A changed source makes numba's index stale: a compile follows, and is announced.
    (src / "tiny.py").write_text(_MODULE.replace("1.0", "2.0"))
    third, log = _probe(src, cache)
    assert third == {"before": False, "value": 3.0} and "compiling bump" in log


@needs_numba
def test_no_cache_locator_is_not_cached(tmp_path):
    # A read-only install without NUMBA_CACHE_DIR: numba finds no locator (forced here with
    # NUMBA_CACHE_LOCATOR_CLASSES, since root can write anywhere): never "cached", compiled
    # in memory with the one warning of adaptive_hinf._jit.
    src = tmp_path / "src"
    src.mkdir()
    (src / "tiny.py").write_text(_MODULE)
    for _ in range(2):
        got, log = _probe(src, tmp_path / "cache", NUMBA_CACHE_LOCATOR_CLASSES="ZipCacheLocator")
        assert got == {"before": False, "value": 2.0}
        assert "numba cannot cache its compiled code" in log
    assert not (tmp_path / "cache").exists()
