"""The laws without numba: the core imports and runs, on the Python form of law (17).

Oracle: the same law compiled by numba in this process. numba compiles it with IEEE
arithmetic (no fast-math), so the interpreter and the compiled code perform the same
operations in the same order: a short paper run (NumPy core) and a sampled controller give
bit-identical results with and without numba.
"""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

import pytest

from adaptive_hinf._jit import have_numba

CODE = textwrap.dedent("""
    import json, sys
    import numpy as np
    import scipy.linalg as sla
    from adaptive_hinf.control import AdaptiveLaw, FixedGainLaw, SampledController
    from adaptive_hinf.control.adaptive_law import (
        compiled_variable_gain_law, evaluate_variable_gain_law)
    from adaptive_hinf.models import augment_with_integrator
    from adaptive_hinf.plants import PAPER_GAINS, paper_yaw_ellipsoid, paper_yaw_system
    from adaptive_hinf.simulation import LinearUncertainPlant, simulate
    from adaptive_hinf.workflows import paper_scenario

    K0 = np.array([PAPER_GAINS["K0"]]); K = np.array(PAPER_GAINS["K"])[:, None, :]
    aug = augment_with_integrator(paper_yaw_system())
    P = sla.solve_continuous_lyapunov((aug.A0 + aug.B0 @ K0).T, -np.eye(3))
    out = {"python_form": compiled_variable_gain_law() is evaluate_variable_gain_law}
    for name, law in (("adaptive", AdaptiveLaw(aug, paper_yaw_ellipsoid(), K0, K, P)),
                      ("fixed", FixedGainLaw(K0, n_params=3))):
        res = simulate(LinearUncertainPlant(paper_yaw_system()), law,
                       paper_scenario(time_varying=True, t_final=0.5), backend="numpy")
        out[name] = [res.u.tobytes().hex(), res.theta_hat.tobytes().hex(),
                     res.x.tobytes().hex()]
        auto = simulate(LinearUncertainPlant(paper_yaw_system()), law,
                        paper_scenario(time_varying=True, t_final=0.5))  # backend="auto"
        out[name + "_auto_ok"] = bool(auto.success)
    ctrl = SampledController(AdaptiveLaw(aug, paper_yaw_ellipsoid(), K0, K, P), 0.01,
                             C1=[[1.0, 0.0]])
    us = [ctrl.step([0.3 * k, -0.1], [20.0]) for k in range(20)]
    out["sampled"] = np.array(us).tobytes().hex()
    out["numba_imported"] = sys.modules.get("numba") is not None
    print(json.dumps(out))
""")


def _run(hide_numba: bool) -> dict:
    code = ("import sys; sys.modules['numba'] = None\n" if hide_numba else "") + CODE
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=600, check=False)
    assert out.returncode == 0, out.stderr[-3000:]
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.mark.slow  # a subprocess with numba hidden, on the NumPy path
def test_laws_run_without_numba_and_match_the_compiled_law():
    plain = _run(hide_numba=True)
    assert plain["python_form"] is True and plain["numba_imported"] is False
    assert plain["adaptive_auto_ok"] and plain["fixed_auto_ok"]
    if not have_numba():
        pytest.skip("numba is not installed: nothing to compare with")
    compiled = _run(hide_numba=False)
    assert compiled["python_form"] is False
    for key in ("adaptive", "fixed", "sampled"):
        assert plain[key] == compiled[key], key  # bit for bit


def test_compile_once_falls_back_and_warns_once(monkeypatch):
    # Oracle: the documented contract of adaptive_hinf._jit.compile_once: no writable cache
    # -> built without cache, one warning per process (not one per function); a compiler
    # error -> None with a warning; every later call returns the first result.
    import warnings

    from adaptive_hinf import _jit

    monkeypatch.setattr(_jit, "_BUILT", {})
    monkeypatch.setattr(_jit, "_STATE", {"have": True})
    calls = []

    def no_cache(cache):
        calls.append(cache)
        if cache:
            raise RuntimeError("cannot cache function 'f': no locator available")
        return "built in memory"

    def broken(cache):
        raise TypeError("unsupported")

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert _jit.compile_once("a", no_cache, "a") == "built in memory"
        assert _jit.compile_once("b", no_cache, "b") == "built in memory"
        assert _jit.compile_once("a", no_cache, "a") == "built in memory"
        assert _jit.compile_once("c", broken, "c") is None
    assert calls == [True, False, True, False]
    messages = [str(w.message) for w in caught]
    assert sum("cannot cache" in m for m in messages) == 1
    assert sum("could not compile c" in m for m in messages) == 1
    monkeypatch.setattr(_jit, "_STATE", {"have": False})
    assert _jit.compile_once("d", no_cache, "d") is None  # without numba: nothing built
