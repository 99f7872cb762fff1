"""What the generated text contains: exact constants, headers, comments, symbols.

Oracles: the controller's own arrays (the literals must read back to the same bits; in
``float`` to NumPy's nearest ``float32``), the C standard's list of headers, and ``nm``
for the exported symbols.
"""

from __future__ import annotations

import re
import shutil
import subprocess

import numpy as np
import pytest

from adaptive_hinf import export_c
from adaptive_hinf.codegen import UncertifiedSampleTimeWarning, UnstableSampleTimeWarning
from adaptive_hinf.control import AntiWindup, SampledController
from adaptive_hinf.plants import ActuatorLimits

ARRAY = re.compile(r"static const \w+ (\w+)((?:\[\d+\])+) = \{(.*?)\};", re.S)
DEFINE = re.compile(r"^#define (\w+) (\S+)", re.M)
NUMBER = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?f?")


def _arrays(text: str) -> dict[str, list[str]]:
    return {m.group(1): NUMBER.findall(re.sub(r"/\*.*?\*/", "", m.group(3), flags=re.S))
            for m in ARRAY.finditer(text)}


def _paper_controller(laws, kind="adaptive", **kw):
    return SampledController(laws["paper_law"](kind), 0.01, C1=[[1.0, 0.0]], **kw)


@pytest.mark.parametrize("precision", ["double", "float"])
def test_constants_read_back_exactly(laws, tmp_path, precision):
    ctrl = SampledController(laws["paper_law"]("adaptive"), 0.01, C1=[[1.0, 0.0]],
                             u_trim=[0.123456789012345], x_trim=[1 / 3, -2 / 7])
    res = export_c(ctrl, tmp_path, precision=precision)
    text = res.source.read_text()
    arrays = _arrays(text)
    law = ctrl.law
    expected = {
        "C1": ctrl.C1, "X_TRIM": ctrl.x_trim, "U_TRIM": ctrl.u_trim,
        "W": np.vstack([law.law_arrays().G, law.law_arrays().Kall]),  # [G; K0; K_1; …]
        "SIGMA_DIAG": np.diag(law.ellipsoid.sigma), "THETA_HAT0": law.theta_hat0,
    }
    for cname, values in expected.items():
        lits = arrays[cname]
        if precision == "float":
            assert all(v.endswith("f") for v in lits), cname
            got = np.array([np.float32(v[:-1]) for v in lits])
            want = np.asarray(values, dtype=np.float64).ravel().astype(np.float32)
        else:
            assert not any(v.endswith("f") for v in lits), cname
            got = np.array([float(v) for v in lits])
            want = np.asarray(values, dtype=np.float64).ravel()
        np.testing.assert_array_equal(got, want, err_msg=cname)
    defines = dict(DEFINE.findall(text))
    hold = defines["HOLD_FACTOR"]
    value = float(hold.rstrip("f"))
    # the hold threshold factor hold_tol·s of AdaptiveLaw, same bits
    if precision == "double":
        assert value == law.law_arrays().hold_factor
    else:
        assert np.float32(value) == np.float32(law.law_arrays().hold_factor)
    assert f"typedef {precision} ahinf_real;" in res.header.read_text()


def test_no_dynamic_memory_and_only_sqrt_from_libm(laws, tmp_path):
    ctrl = _paper_controller(laws, actuator=ActuatorLimits(-3.0, 4.0, rate=100.0),
                             anti_windup=AntiWindup("back_calculation"))
    res = export_c(ctrl, tmp_path)
    text = res.source.read_text() + res.header.read_text()
    assert set(re.findall(r"#include\s*[<\"]([^>\"]+)[>\"]", text)) == {
        "ahinf.h", "float.h", "math.h"}
    code = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    called = set(re.findall(r"\b([A-Za-z_]\w*)\s*\(", code))
    defined = set(re.findall(r"\b([A-Za-z_]\w*)\s*\([^;{]*\)\s*\{", code))
    c_words = {"if", "for", "while", "return", "sizeof", "defined"}
    assert called - defined - c_words == {"sqrt"}
    for word in ("malloc", "calloc", "realloc", "free", "printf", "static ahinf_real *"):
        assert word not in code


def test_fixed_gain_includes_no_libm(laws, tmp_path):
    res = export_c(_paper_controller(laws, "fixed"), tmp_path)
    text = res.source.read_text()
    assert "<math.h>" not in text and "sqrt" not in text
    assert not res.needs_libm
    assert "theta_hat[" not in res.header.read_text()  # no estimate in the state


def test_float_uses_sqrtf(laws, tmp_path):
    res = export_c(_paper_controller(laws), tmp_path, precision="float")
    code = re.sub(r"/\*.*?\*/", "", res.source.read_text(), flags=re.S)
    assert "sqrtf(" in code and not re.search(r"\bsqrt\(", code)
    # no double literal left in float code (a literal without f would promote to double)
    lits = [t for t in NUMBER.findall(re.sub(r"\[\d+\]|\b\d+\b(?![.eE])", "", code))
            if ("." in t or "e" in t.lower())]
    assert lits and all(t.endswith("f") for t in lits)


def test_header_comment_names_gamma_equations_and_certificate(laws, tmp_path):
    from adaptive_hinf.control import AdaptiveLaw
    from adaptive_hinf.synthesis.certificate import certify_variable_gains
    from adaptive_hinf.workflows import paper_design

    design = paper_design(gains="published")
    cert = certify_variable_gains(design.aug, design.ellipsoid, design.weights, design.K0,
                                  design.K, design.X)  # the oracle of the stated gamma
    assert cert.success
    res = export_c(SampledController(AdaptiveLaw.from_design(design), 0.01), tmp_path,
                   design=design, certified_sample_time=0.0125, design_source="design.json")
    head = res.header.read_text()
    assert f"gamma:       {cert.gamma_certified!r}" in head
    assert "CERTIFIED for sample intervals up to h = 0.0125 s" in head
    assert "NOT CERTIFIED" not in head and "NOT VERIFIED" not in head
    assert "certify_sampled at h = 0.0125 s passed (gamma_h =" in " ".join(
        ln.lstrip(" *") for ln in head.splitlines())  # the note, unwrapped
    assert res.certified is True
    src = res.source.read_text()
    for eq in ("(eq 10)", "(17)", "(eq 14)", "(eq 8)", "(eqs 12-13)", "Theorem 1"):
        assert eq in src, eq
    res = export_c(_paper_controller(laws), tmp_path / "none")
    assert "NO sampled-data certificate" in res.header.read_text()
    assert res.certified is None


def test_uncertified_sample_time_warns_and_says_so(tmp_path):
    from adaptive_hinf.control import AdaptiveLaw
    from adaptive_hinf.workflows import paper_design

    design = paper_design(gains="published")
    ctrl = SampledController(AdaptiveLaw.from_design(design), 0.01)
    # 4 ms verifies (certify_sampled passes there: the published gains are certified at
    # 10 ms, docs/results.md) but is shorter than T_s: the header says NOT CERTIFIED
    with pytest.warns(UncertifiedSampleTimeWarning, match="certified limit is 0.004"):
        res = export_c(ctrl, tmp_path, design=design, certified_sample_time=0.004)
    line = ("NOT CERTIFIED for the sample time T_s = 0.01 s: the certified limit is "
            "0.004 s.")
    assert line in res.header.read_text() and line in res.source.read_text()
    assert res.certified is False


def test_a_claimed_sample_time_is_verified_before_it_is_written(laws, tmp_path):
    """export_c repeats a sampled-data limit only when certify_sampled passes at it, as the
    CLI does (one check): without design= nothing can verify it, and at 50 ms the published
    gains' frozen loops are unstable (docs/results.md: h₂ = 17.07 ms), so no certificate."""
    from adaptive_hinf.codegen import UnverifiedSampleTimeWarning
    from adaptive_hinf.control import AdaptiveLaw
    from adaptive_hinf.workflows import paper_design

    with pytest.warns(UnverifiedSampleTimeWarning, match="no design= was given"):
        res = export_c(_paper_controller(laws), tmp_path / "a", certified_sample_time=0.01)
    head = res.header.read_text()
    assert "NO sampled-data certificate" in head and "NOT VERIFIED" in head
    assert res.certified is None and res.certified_sample_time is None
    design = paper_design(gains="published")
    ctrl = SampledController(AdaptiveLaw.from_design(design), 0.05)
    # 20 Hz also fails the frozen-plant check, exported because of force=True: both warn
    with pytest.warns(UnverifiedSampleTimeWarning, match="certify_sampled at h = 0.05 s "
                                                         "does not pass"), \
            pytest.warns(UnstableSampleTimeWarning, match="diverges on a frozen plant"):
        res = export_c(ctrl, tmp_path / "b", design=design, certified_sample_time=0.05,
                       force=True)
    head = res.header.read_text()
    assert "CERTIFIED for sample intervals" not in head and "NOT VERIFIED" in head
    assert res.certified is None


def test_exported_symbols_are_the_public_api(laws, tmp_path, c_compiler):
    nm = shutil.which("nm")
    if nm is None:
        pytest.skip("nm (binutils) not on PATH")
    res = export_c(_paper_controller(laws, anti_windup=AntiWindup("conditional"),
                                     actuator=ActuatorLimits(-1.0, 1.0)), tmp_path, name="yaw")
    obj = tmp_path / "yaw.o"
    subprocess.run([c_compiler, "-std=c99", "-O2", "-c", str(res.source), "-o", str(obj)],
                   check=True)
    out = subprocess.run([nm, "-g", "--defined-only", str(obj)], capture_output=True,
                         text=True, check=True).stdout
    names = {line.split()[-1] for line in out.splitlines() if line.strip()}
    assert names == {"yaw_init", "yaw_step", "yaw_applied_input"}


def test_rewrite_is_atomic_and_leaves_no_temporary_files(laws, tmp_path):
    ctrl = _paper_controller(laws)
    export_c(ctrl, tmp_path, precision="float")
    res = export_c(ctrl, tmp_path)
    assert "typedef double" in res.header.read_text()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ahinf.c", "ahinf.h"]


def test_header_compiles_as_cpp(laws, tmp_path):
    # Oracle: a C++ compiler (the header declares extern "C" for C++ callers).
    cxx = shutil.which("g++") or shutil.which("clang++")
    if cxx is None:
        pytest.skip("no C++ compiler (g++ or clang++) on PATH")
    export_c(_paper_controller(laws), tmp_path)
    main = tmp_path / "use.cpp"
    main.write_text('#include "ahinf.h"\nint main() { ahinf_state s; ahinf_init(&s); '
                    "return 0; }\n")
    subprocess.run([cxx, "-std=c++11", "-Wall", "-Wextra", "-Werror", "-pedantic",
                    f"-I{tmp_path}", "-fsyntax-only", str(main)], check=True)
