"""The worked example of docs/identification.md, on the shipped helicopter ULog.

The two ``$`` commands of the documented block are run verbatim (in a directory holding a
copy of ``tests/data/helicopter_yaw_flight.ulg``), and what they print is checked against
what this file computes without the package's identification code: the log read with
pyulog itself, the regression rows built by hand, γ* by one ``scipy.optimize.linprog``
(HiGHS) over every estimation row, least squares by ``numpy.linalg.lstsq``, the held-out
counts by a NumPy count. Tolerances: the printed figures have 6 significant digits, so
``rtol = 1e-5`` (HiGHS's own tolerance is 1e-7 relative); row counts exact.

The file itself: the generator (``helicopter_flight.py``) writes the shipped file again
(decoded values equal, timestamps exact), and its simulation is the solution of eq (1),
checked against ``solve_ivp`` (DOP853, rtol 1e-12) with the pitch held between samples.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import re
import shlex
import shutil
from pathlib import Path

import numpy as np
import pytest
from helicopter_flight import H, linearised_rate_model, simulate, write_flight
from scipy.integrate import solve_ivp
from scipy.optimize import linprog

from adaptive_hinf.plants import small_electric_yaw_model

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "identification.md"
LOG = ROOT / "tests" / "data" / "helicopter_yaw_flight.ulg"
MARK = "tests/identification/test_helicopter_log.py runs the two $ commands"
RTOL = 1e-5


def _documented_block() -> list[str]:
    text = DOC.read_text(encoding="utf-8")
    assert MARK in text, "the worked example's command block is not marked in the docs"
    return text.split(MARK, 1)[1].split("```", 2)[1].splitlines()


def _commands() -> list[list[str]]:
    return [shlex.split(line[2:]) for line in _documented_block() if line.startswith("$ ")]


def _ulog(path: Path) -> dict[str, dict[str, np.ndarray]]:
    from pyulog import ULog

    return {d.name: d.data for d in ULog(str(path)).data_list}


def _number(pattern: str, text: str) -> float:
    m = re.search(pattern, text)
    assert m, f"{pattern!r} not in the output:\n{text}"
    return float(m.group(1))


@pytest.fixture(scope="module")
def example(tmp_path_factory):
    """Run the documented commands; return their outputs, the directory, the commands."""
    pytest.importorskip("pyulog", reason="reading ULog needs the optional pyulog "
                                         "(extra 'ulog')")
    from adaptive_hinf.cli import main

    cmds = _commands()
    assert [c[:2] for c in cmds] == [["adaptive-hinf", "identify"],
                                     ["adaptive-hinf", "design"]]
    work = tmp_path_factory.mktemp("example")
    (work / "tests" / "data").mkdir(parents=True)
    shutil.copy(LOG, work / "tests" / "data" / LOG.name)
    outputs = []
    old = Path.cwd()
    os.chdir(work)
    try:
        for cmd in cmds:
            buf = io.StringIO()
            with contextlib.redirect_stdout(buf):
                code = main(cmd[1:])
            assert code == 0, buf.getvalue()
            outputs.append(buf.getvalue())
    finally:
        os.chdir(old)
    return {"identify": outputs[0], "design": outputs[1], "dir": work, "cmds": cmds}


@pytest.fixture(scope="module")
def rows():
    """The regression rows built from the log by hand (no package code)."""
    pytest.importorskip("pyulog", reason="reading ULog needs the optional pyulog")
    log = _ulog(LOG)
    av, tq, st = (log["vehicle_angular_velocity"], log["vehicle_torque_setpoint"],
                  log["vehicle_status"])
    t = av["timestamp"]
    np.testing.assert_array_equal(t, tq["timestamp"])  # one 5 ms grid: nothing to resample
    assert np.all(np.diff(t) == round(H * 1e6))
    r, u = av["xyz[2]"].astype(float), tq["xyz[2]"].astype(float)
    status = st["arming_state"][np.searchsorted(st["timestamp"], t, side="right") - 1]
    armed = np.flatnonzero(status == 2)
    assert np.all(np.diff(armed) == 1)  # one armed segment
    ts, rs, us = t[armed] / 1e6, r[armed], u[armed]
    cut = np.quantile(ts, 0.7)  # the documented split: the last 30 % of the time held out

    def build(k):
        rr, uu = rs[k], us[k]
        return np.column_stack([rr[1:-1], uu[:-2], np.ones(rr.size - 2)]), rr[2:]

    est = ts <= cut
    return {"est": build(est), "val": build(~est), "n_armed": armed.size,
            "est_signals": {"r": rs[est], "u": us[est]}}


def _gamma_star_lp(Phi, y):
    n, m = Phi.shape
    ones = np.ones((n, 1))
    res = linprog(np.r_[np.zeros(m), 1.0], A_ub=np.block([[Phi, -ones], [-Phi, -ones]]),
                  b_ub=np.r_[y, -y], bounds=[(None, None)] * m + [(0, None)],
                  method="highs")
    assert res.status == 0, res.message
    return float(res.x[-1])


def test_documented_output_is_what_the_commands_print(example):
    # Oracle: the run itself. The figures the docs show must be the ones printed now.
    shown = [line for line in _documented_block() if not line.startswith("$ ")]
    printed = (example["identify"] + example["design"]).splitlines()
    for key in ("selected armed", "estimation:", "validation", "smallest admissible",
                "status:", "certificate:", "Step 1:"):
        doc_lines = [line for line in shown if line.startswith(key)]
        assert doc_lines, key
        for line in doc_lines:
            assert line in printed, f"the docs show {line!r}; the command printed:\n" + \
                "\n".join(printed)


def test_gamma_star_and_the_set_at_1_2_gamma_star(example, rows):
    Phi, y = rows["est"]
    out = example["identify"]
    assert _number(r"estimation: (\d+) rows", out) == y.size
    assert _number(r"kept (\d+) of", out) == rows["n_armed"]
    lp = _gamma_star_lp(Phi, y)
    assert _number(r"gamma\* = ([-+.\deE]+)", out) == pytest.approx(lp, rel=RTOL)
    assert _number(r"set at gamma = ([-+.\deE]+) \(1\.2 gamma\*\)", out) == \
        pytest.approx(1.2 * lp, rel=RTOL)
    ls = np.linalg.lstsq(Phi, y, rcond=None)[0]
    for name, value in zip("abc", ls, strict=True):
        assert _number(rf"{name}: \[.*LS ([-+.\deE]+)", out) == pytest.approx(value, rel=RTOL)
    rep = json.loads((example["dir"] / "identification.json").read_text())
    assert rep["identification"]["gamma_star"] == pytest.approx(lp, rel=1e-7)


def test_held_out_counts(example, rows):
    Phi, y = rows["val"]
    Pe, ye = rows["est"]
    out = example["identify"]
    ident = json.loads((example["dir"] / "identification.json").read_text())["identification"]
    c, S, g = np.array(ident["center"]), np.array(ident["shape"]), ident["gamma"]
    half = np.sqrt(np.einsum("ij,jk,ik->i", Phi, S, Phi)) + g
    outside = int(np.count_nonzero(np.abs(y - Phi @ c) > half))
    ls = np.linalg.lstsq(Pe, ye, rcond=None)[0]
    sigma = np.sqrt(np.sum((ye - Pe @ ls) ** 2) / (ye.size - 3))
    ls_outside = int(np.count_nonzero(np.abs(y - Phi @ ls) > 3 * sigma))
    m = re.search(r"validation on (\d+) held-out rows: (\d+) outside the set's bounds, (\d+) "
                  r"outside least squares", out)
    assert m, out
    assert [int(v) for v in m.groups()] == [y.size, outside, ls_outside]


def test_plant_file_and_design(example, rows):
    from adaptive_hinf.identification import load_identified_plant

    d = example["dir"]
    ident = json.loads((d / "identification.json").read_text())["identification"]
    a, b, c = ident["center"]
    system, ell, data = load_identified_plant(d / "plant.json")
    # Forward Euler of the centre: A = (a - 1)/h, B = b/h, bias c/h.
    np.testing.assert_allclose(system.A0, [[(a - 1) / H]], rtol=1e-12)
    np.testing.assert_allclose(system.B0, [[b / H]], rtol=1e-12)
    assert data["bias"] == pytest.approx(c / H, rel=1e-12)
    # Σ² is the set's shape projected on (a, b).
    np.testing.assert_allclose(ell.sigma @ ell.sigma, np.array(ident["shape"])[:2, :2],
                               rtol=1e-8, atol=1e-15)
    design = json.loads((d / "design" / "design.json").read_text())
    out = example["design"]
    assert "certificate: passed" in out
    assert design["gamma"] == pytest.approx(_number(r"gamma = ([-+.\deE]+)\n", out),
                                            rel=RTOL)
    assert design["deployment"]["sample_time"] == H
    assert design["notes"]["identification"]["gamma_star"] == pytest.approx(
        _gamma_star_lp(*rows["est"]), rel=1e-7)


def test_documented_reference_is_inside_the_sets(example, rows):
    # The docs compare the set with eq (1) linearised at trim: inside the OBE intervals and
    # the exact polytope's; least squares' b outside the latter. Checked here, not copied.
    from adaptive_hinf.identification import RegressionModel, identify_model

    ref = linearised_rate_model()
    ident = json.loads((example["dir"] / "identification.json").read_text())["identification"]
    Phi, y = rows["est"]
    model = RegressionModel.parse("r", ["r[k-1]", "u[k-2]", "1"], names=["a", "b", "c"])
    exact = identify_model(model, rows["est_signals"], method="exact", gamma=ident["gamma"])
    np.testing.assert_array_equal(exact.regression.Phi, Phi)  # the same rows
    assert exact.status.value == "success"
    ls = np.linalg.lstsq(Phi, y, rcond=None)[0]
    for i, name in enumerate("abc"):
        lo, hi = ident["intervals"][i]
        assert lo <= ref[name] <= hi, name
        assert exact.intervals[i, 0] <= ref[name] <= exact.intervals[i, 1], name
    assert not exact.intervals[1, 0] <= ls[1] <= exact.intervals[1, 1]


def test_shipped_log_is_what_the_generator_writes(tmp_path):
    pytest.importorskip("pyulog", reason="reading ULog needs the optional pyulog")
    fresh, shipped = _ulog(write_flight(tmp_path / "again.ulg")), _ulog(LOG)
    assert fresh.keys() == shipped.keys()
    for topic, cols in shipped.items():
        assert fresh[topic].keys() == cols.keys(), topic
        for name, values in cols.items():
            if name == "timestamp":
                np.testing.assert_array_equal(fresh[topic][name], values)
            else:  # float32 as logged: one unit in the last place of round-off at most
                np.testing.assert_allclose(fresh[topic][name], values, rtol=2e-7,
                                           atol=1e-9, err_msg=f"{topic}.{name}")


def test_simulation_is_eq_1_with_the_pitch_held():
    model = small_electric_yaw_model()
    s = simulate()
    k0 = int(np.flatnonzero(s["armed"] == 2)[0]) + 200  # 1 s into the armed flight
    x = np.array([s["phi"][k0], s["r"][k0]])
    for k in range(k0, k0 + 100):
        theta = s["theta_tr"][k]
        sol = solve_ivp(lambda _t, z, th=theta: model.rhs(z, [th]), (0.0, H), x,
                        method="DOP853", rtol=1e-12, atol=1e-14)
        x = sol.y[:, -1]
        np.testing.assert_allclose(x, [s["phi"][k + 1], s["r"][k + 1]], rtol=1e-9,
                                   atol=1e-11, err_msg=f"step {k}")


def test_design_says_which_design_it_wrote(example, tmp_path):
    """With the input weight 1 the comparison's least γ is not Theorem 1 on Step 1's K0;
    the design written still is, and the output says so (it printed "Chosen: co-designed
    K0" above a design.json of the given K0). Oracle: design.json's γ against the
    comparison's given-K0 γ as printed."""
    from adaptive_hinf.cli import main

    out_dir = tmp_path / "w1"
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = main(["-q", "design", str(example["dir"] / "plant.json"), "--out",
                     str(out_dir), "--input-weight", "1"])
    text = buf.getvalue()
    assert code == 0, text
    best = re.search(r"Best within the gain limit: ([\w -]+?K0|best fixed gain)", text)
    assert best is not None, text
    given = _number(r"compared: given K0: γ = ([-+.\deE]+),", text)
    written = json.loads((out_dir / "design.json").read_text())["gamma"]
    assert written == pytest.approx(given, rel=RTOL)
    assert best.group(1) == "co-designed K0"  # 2.05 against 2.31 (measured)
    assert "written: Theorem 1 on the nominal K0, not the co-designed K0" in text
