"""CSV loading errors, the ``identify`` subcommand, and the figures (Agg backend)."""

from __future__ import annotations

import argparse
import json

import matplotlib
import numpy as np
import pytest

from adaptive_hinf import NonFiniteError, ParameterError
from adaptive_hinf.identification import ExactPolytopeIdentifier, FogelHuangIdentifier
from adaptive_hinf.plants import load_yaw_csv, save_yaw_csv, yaw_identification_experiment

matplotlib.use("Agg")


@pytest.fixture(scope="module")
def experiment():
    return yaw_identification_experiment(duration=20.0)


def _write(path, text):
    path.write_text(text, encoding="utf-8")
    return path


def test_round_trip(tmp_path, experiment):
    p = save_yaw_csv(tmp_path / "d.csv", experiment.data)
    d = load_yaw_csv(p)
    np.testing.assert_array_equal(d.phi, experiment.data.phi)
    assert d.omega is not None


@pytest.mark.parametrize(
    ("text", "error", "match"),
    [
        ("t,phi,theta_tr\n0,0,0\n", ParameterError, "missing column"),
        ("t,phi,r,theta_tr\n0,0,0,0\n0.1,nan,0,0\n0.2,0,0,0\n", NonFiniteError, "line 3"),
        ("t,phi,r,theta_tr\n0,0,0,0\n0.1,,0,0\n0.2,0,0,0\n", NonFiniteError, "empty"),
        ("t,phi,r,theta_tr\n0,0,0,0\n0.2,0,0,0\n0.1,0,0,0\n", ParameterError,
         "strictly increasing"),
        ("t,phi,r,theta_tr\n0,0,0,0\n0.1,abc,0,0\n0.2,0,0,0\n", ParameterError,
         "not a number"),
        ("", ParameterError, "empty"),
    ],
)
def test_csv_errors(tmp_path, text, error, match):
    with pytest.raises(error, match=match):
        load_yaw_csv(_write(tmp_path / "bad.csv", text))


def _args(argv):
    from adaptive_hinf.cli._identify import add_parser

    parser = argparse.ArgumentParser(prog="adaptive-hinf")
    add_parser(parser.add_subparsers())
    return parser.parse_args(argv)


def test_cli_identify(tmp_path, experiment, capsys):
    from adaptive_hinf.cli._identify import run

    data = save_yaw_csv(tmp_path / "d.csv", experiment.data)
    out = tmp_path / "r.json"
    args = _args(["identify", str(data), "--noise-phi", "0.05", "--noise-r", "0.1",
                  "--output", str(out), "--plots", str(tmp_path / "figs")])
    assert run(args) == 0
    text = capsys.readouterr().out
    assert "status: success" in text and "Sigma" in text
    report = json.loads(out.read_text())
    assert report["parameterisation"] == "lumped"
    assert len(list((tmp_path / "figs").glob("*.png"))) == 3


def test_cli_errors(tmp_path, experiment, capsys):
    from adaptive_hinf.cli import main
    from adaptive_hinf.cli._identify import run

    bad = _write(tmp_path / "bad.csv", "t,phi\n0,0\n")
    assert main(["identify", str(bad), "--noise-phi", "1e-3", "--noise-r", "1e-3"]) == 2
    assert "missing column" in capsys.readouterr().err
    missing = tmp_path / "nope.csv"
    # exit statuses of cli._main: 66 = an input file is missing (EX_NOINPUT)
    assert main(["identify", str(missing), "--noise-phi", "1", "--noise-r", "1"]) == 66
    # Noise bounds far too small: the data contradict them -> status, exit code 1.
    data = save_yaw_csv(tmp_path / "d.csv", experiment.data)
    assert run(_args(["identify", str(data), "--noise-phi", "1e-7", "--noise-r",
                      "1e-7"])) == 1
    assert "contradicts" in capsys.readouterr().out


def test_plots_write_files(tmp_path, rng):
    from adaptive_hinf.report.identification_plots import (
        plot_projection_history,
        save_identification_figures,
    )

    theta = np.array([0.5, -0.3, 0.2])
    Phi = rng.standard_normal((100, 3))
    y = Phi @ theta + rng.uniform(-0.1, 0.1, 100)
    res = FogelHuangIdentifier.from_box(-2 * np.ones(3), 2 * np.ones(3)).fit(Phi, y, 0.1)
    lp = ExactPolytopeIdentifier(-2 * np.ones(3), 2 * np.ones(3)).fit(Phi, y, 0.1)
    paths = save_identification_figures(res, tmp_path, true_values=theta, exact=lp)
    assert [p.name for p in paths] == ["identification_projections.png",
                                       "identification_intervals.png",
                                       "identification_volume.png"]
    assert all(p.stat().st_size > 1000 for p in paths)
    with pytest.raises(ValueError, match="pair"):
        plot_projection_history(res, pair=(0, 0))


def test_cli_identify_redesigns_through_the_design_file(tmp_path, experiment, capsys):
    """``--design``/``--design-out``: read a design.json, redo Step 2 on the identified
    problem, write a design.json. Oracle: the written file, loaded, passes the independent
    Theorem 1 certificate at its own γ (rel 1e-6), on the identified plant and ellipsoid."""
    from adaptive_hinf import DeploymentOptions, load_design, save_design
    from adaptive_hinf.cli._identify import run
    from adaptive_hinf.synthesis import certify_variable_gains
    from adaptive_hinf.workflows import paper_design

    base = save_design(paper_design(gains="published"), tmp_path / "design.json",
                       deployment=DeploymentOptions(sample_time=0.01))
    data = save_yaw_csv(tmp_path / "d.csv", experiment.data)
    out = tmp_path / "new" / "design.json"
    code = run(_args(["identify", str(data), "--noise-phi", "0.05", "--noise-r", "0.1",
                      "--design", str(base), "--design-out", str(out)]))
    text = capsys.readouterr().out
    assert "Step 2 on the identified plant" in text
    assert code == 0, text
    d = load_design(out)
    assert d.info["deployment"] == DeploymentOptions(sample_time=0.01)
    np.testing.assert_array_equal(d.K0, load_design(base).K0)
    cert = certify_variable_gains(d.aug, d.ellipsoid, d.weights, d.K0, d.K, d.X)
    assert cert.success and cert.gamma_certified == pytest.approx(d.gamma, rel=1e-6)


def test_cli_identify_refuses_a_bad_design_file(tmp_path, experiment, capsys):
    from adaptive_hinf.cli import main

    data = save_yaw_csv(tmp_path / "d.csv", experiment.data)
    bad = _write(tmp_path / "design.json", '{"K0": [[1, 2, 3]]}')
    assert main(["identify", str(data), "--noise-phi", "0.05", "--noise-r", "0.1",
                 "--design", str(bad)]) == 2
    assert "rerun `adaptive-hinf reproduce" in capsys.readouterr().err
    assert main(["identify", str(data), "--noise-phi", "0.05", "--noise-r", "0.1",
                 "--design-out", str(tmp_path / "x.json")]) == 2
    assert "--design-out needs --design" in capsys.readouterr().err
