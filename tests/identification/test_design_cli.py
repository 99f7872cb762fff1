"""``adaptive-hinf design PLANT.json``: log -> identify -> design -> export in the CLI alone.

Oracles: the NumPy certificate of Theorem 1 recomputed from the written design.json at its
recorded vertex set (``certify_variable_gains``), whose γ must equal the file's (rel 1e-9);
the plant of plant.json against the plant stored in design.json (bit equality); the exit
statuses of the CLI's table; the file system (nothing written on failure).
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from synthetic_flight import simulate

from adaptive_hinf.cli import main

IDENTIFY = ["--time", "time", "--signal", "r=yaw_rate", "--signal", "u=torque",
            "--output-signal", "r", "--term", "r[k-1]", "--term", "u[k-2]", "--term", "1",
            "--names", "a,b,c", "--states", "r", "--inputs", "u"]


@pytest.fixture(scope="module")
def plant_file(tmp_path_factory):
    """plant.json of the synthetic yaw-rate flight (armed part, as a CSV), by the CLI."""
    tmp = tmp_path_factory.mktemp("design")
    sim = simulate()
    k = sim["armed"] == 2
    rows = "\n".join(f"{float(t)!r},{float(r)!r},{float(u)!r}"
                     for t, r, u in zip(sim["t"][k], sim["r"][k], sim["u"][k], strict=True))
    data = tmp / "log.csv"
    data.write_text("time,yaw_rate,torque\n" + rows + "\n")
    plant = tmp / "plant.json"
    assert main(["-q", "identify", str(data), *IDENTIFY, "--plant-out", str(plant)]) == 0
    return plant


def test_log_to_identify_to_design_to_export(plant_file, tmp_path, capsys):
    from adaptive_hinf import load_design
    from adaptive_hinf.identification import load_identified_plant
    from adaptive_hinf.synthesis import certify_variable_gains

    capsys.readouterr()
    out = tmp_path / "d"
    assert main(["design", str(plant_file), "--out", str(out), "--sample-time", "0.001",
                 "-q"]) == 0
    text = capsys.readouterr().out
    assert "certificate: passed" in text and "compared: given K0" in text
    data = json.loads((out / "design.json").read_text())
    assert data["status"] == "optimal" and data["vertices"] == "box"
    assert data["deployment"]["sample_time"] == 0.001
    assert data["notes"]["design"]["certificate"]["success"] is True
    design = load_design(out / "design.json")
    system, ell, _ = load_identified_plant(plant_file)
    for name in ("A0", "A", "B0", "B", "Bw0", "C1"):
        np.testing.assert_array_equal(getattr(design.aug.plant, name), getattr(system, name))
    np.testing.assert_array_equal(design.ellipsoid.sigma, ell.sigma)
    cert = certify_variable_gains(design.aug, design.ellipsoid, design.weights, design.K0,
                                  design.K, design.X, vertices=design.info["vertices"])
    assert cert.success and cert.gamma_certified == pytest.approx(design.gamma, rel=1e-9)
    assert np.all(np.linalg.eigvals(design.aug.A0 + design.aug.B0 @ design.K0).real < 0)
    # ... and the design file is what export takes, with its deployment block
    assert main(["export", str(out / "design.json"), "--out", str(tmp_path / "c")]) == 0
    assert (tmp_path / "c" / "ahinf.c").is_file()


def test_polytope_design_is_recorded_and_exported(plant_file, tmp_path, capsys):
    """--vertices polytope: design.json says so, and export certifies at the polytope."""
    out = tmp_path / "p"
    assert main(["-q", "design", str(plant_file), "--out", str(out), "--vertices",
                 "polytope", "--no-compare", "--sample-time", "0.001"]) == 0
    assert "at 64 polytope vertex pairs" in capsys.readouterr().out
    assert json.loads((out / "design.json").read_text())["vertices"] == "polytope"
    assert main(["export", str(out / "design.json"), "--out", str(tmp_path / "c")]) == 0
    header = (tmp_path / "c" / "ahinf.h").read_text()
    assert "NO continuous-time certificate" not in header


def test_codesign_respects_the_gain_bound(plant_file, tmp_path, capsys):
    out = tmp_path / "k"
    assert main(["-q", "design", str(plant_file), "--out", str(out), "--k0", "codesign",
                 "--gain-bound", "50"]) == 0
    k0 = np.array(json.loads((out / "design.json").read_text())["gains"]["K0"])
    assert np.linalg.norm(k0, 2) <= 50 * (1 + 1e-6)
    assert "K0 co-designed" in capsys.readouterr().out


def test_codesign_is_sized_by_default_and_warns_when_too_fast(plant_file, tmp_path, capsys):
    """Issue 17 item 3: --k0 codesign without a bound is 5 % above its minimum γ at the
    least gain; --suboptimality 0 gives the minimum-γ K0, whose loop is too fast for
    --sample-time (the warning on stderr). Oracles: ||K0||₂ and the poles of Ā0 + B̄0K0
    from numpy.linalg on the written gains; the certified γ of the files."""
    from adaptive_hinf import load_design

    def design(*extra):
        out = tmp_path / f"c{len(extra)}"
        assert main(["-q", "design", str(plant_file), "--out", str(out), "--k0", "codesign",
                     "--sample-time", "0.001", *extra]) == 0
        d = load_design(out / "design.json")
        wmax = float(np.max(np.abs(np.linalg.eigvals(d.aug.A0 + d.aug.B0 @ d.K0))))
        return d, wmax, capsys.readouterr()

    capsys.readouterr()
    sane, w_sane, io_sane = design()
    low, w_low, io_low = design("--suboptimality", "0")
    assert sane.gamma <= 1.05 * low.gamma * (1 + 1e-6)
    assert np.linalg.norm(sane.K0, 2) <= 1e-3 * np.linalg.norm(low.K0, 2)
    assert w_sane * 1e-3 < 1 and "too fast" not in io_sane.err
    assert w_low * 1e-3 > 1 and "too fast for h = 0.001" in io_low.err
    assert "above the minimum γ_min" in io_sane.out
    assert main(["-q", "design", str(plant_file), "--out", str(tmp_path / "x"), "--k0",
                 "codesign", "--gain-bound", "50", "--suboptimality", "0.1"]) == 2
    assert "either gain_bound or a positive suboptimality" in capsys.readouterr().err


def test_a_design_that_does_not_certify_exits_1_and_writes_nothing(plant_file, tmp_path,
                                                                   capsys):
    """An input gain whose ellipsoid reaches through zero (Σ_b = 100 × b0): the plant is not
    stabilisable at every corner, Theorem 1 has no solution."""
    data = json.loads(plant_file.read_text())
    data["Sigma"] = [[1e-4, 0.0], [0.0, 100.0]]
    bad = tmp_path / "plant.json"
    bad.write_text(json.dumps(data))
    out = tmp_path / "d"
    assert main(["-q", "design", str(bad), "--out", str(out), "--no-compare"]) == 1
    err = capsys.readouterr().err
    assert "no design.json written" in err
    assert not (out / "design.json").exists()


@pytest.mark.parametrize(("argv", "status", "match"), [
    (["design", "{tmp}/missing.json", "--out", "{tmp}/o"], 66, "no such file"),
    (["design", "{tmp}", "--out", "{tmp}/o"], 66, "is a directory"),
    (["design", "{plant}", "--out", "{plant}"], 73, "exists and is not a directory"),
    (["design", "{tmp}/other.json", "--out", "{tmp}/o"], 2, "not an identified-plant file"),
    (["design", "{plant}", "--out", "{tmp}/o", "--input-weight", "0"], 2,
     "input weights must be finite and > 0"),
    (["design", "{plant}", "--out", "{tmp}/o", "--state-weights", "1,2,3"], 2,
     "state weights: 2 values expected"),
    (["design", "{plant}", "--out", "{tmp}/o", "--sample-time", "-1"], 2, "--sample-time"),
])
def test_bad_input_is_one_line(plant_file, tmp_path, capsys, argv, status, match):
    (tmp_path / "other.json").write_text('{"schema": "adaptive-hinf/design"}')
    argv = [a.format(tmp=tmp_path, plant=plant_file) for a in argv]
    assert main(argv) == status
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and match in err, err
    assert not (tmp_path / "o" / "design.json").exists()


def test_a_rate_the_sampled_loop_does_not_take_is_said_at_design_time(plant_file, tmp_path,
                                                                      capsys):
    """At 400 Hz the default design's 394 rad/s loop diverges with law (17) in the sampled
    loop on a frozen plant (oracle: the exact ZOH run of law_frozen_check, growth 1.8 > 1);
    design says so, and export refuses the same file; at 1 kHz neither complains."""
    out = tmp_path / "d"
    assert main(["-q", "design", str(plant_file), "--out", str(out), "--sample-time",
                 "0.0025", "--no-compare"]) == 0
    err = capsys.readouterr().err
    assert "diverges on a frozen plant" in err and "export refuses it" in err
    assert main(["export", str(out / "design.json"), "--out", str(tmp_path / "c")]) == 2
    assert "refused" in capsys.readouterr().err
    assert main(["-q", "design", str(plant_file), "--out", str(tmp_path / "e"),
                 "--sample-time", "0.001", "--no-compare"]) == 0
    assert "diverges" not in capsys.readouterr().err
