"""The optional parts of ``reproduce`` (``--sampled``, ``--robustness``, ``--study``): wiring.

The computations themselves are tested where they live (tests/synthesis/test_sampled_*.py,
tests/margins, tests/interop); here a short reproduction (linear model only, 1 s) is given
small or hand-made results and the report writer must put each where it belongs. The
full-size runs take minutes and are measured, not tested (README, docs/results.md).
"""

from __future__ import annotations

import dataclasses
import itertools
import re

import numpy as np
import pytest

from adaptive_hinf.cli import main
from adaptive_hinf.cli._main import build_parser
from adaptive_hinf.report.paper_report import write_reproduction
from adaptive_hinf.synthesis import SampleRateLimits
from adaptive_hinf.workflows import (
    AdaptiveStudySettings,
    ReproductionSettings,
    UncertaintyStructure,
    adaptive_study,
    reproduce_paper,
)


@pytest.fixture(scope="module")
def short_reproduction():
    # the designs of the paper (the SDPs, ~5 s) with 1 s of simulation and no nonlinear or
    # identification parts: enough to write a report
    return reproduce_paper(ReproductionSettings(nonlinear=False, identification=False,
                                                t_final=1.0, dt=0.002))


def _limits(name: str, h1: float, h2: float) -> SampleRateLimits:
    # hand-made rate limits (the numbers are the report's input, not a result)
    rates = np.array([1000.0, 100.0, 50.0])
    return SampleRateLimits(
        name=name, h_certified=h1, gamma_at_h_certified=2.5, h_unstable=h2, rates_hz=rates,
        gamma=np.array([2.4, 2.45, np.nan]), status=("optimal", "optimal", "infeasible"),
        frozen_radius=np.array([0.99, 0.98, 1.4]), gamma_continuous=2.3)


class _FakeSummary:
    """Stands in for a RobustnessSummary: the report uses its ``table()`` only."""

    def table(self):
        return [("α* (design's gains, X re-solved)", "4.4 (±222 % dk5); found"),
                ("worst frozen pair (plant)", "θ = [0.5], θ̂ = [-0.5]: H∞ 2.5 at 0 rad/s")]


@pytest.mark.parametrize("flag, field", [("--sampled", "sampled"),
                                         ("--robustness", "robustness"),
                                         ("--study", "study")])
def test_each_flag_reaches_the_settings(monkeypatch, tmp_path, flag, field):
    seen = {}

    class Stop(Exception):
        pass

    def fake(settings, *, progress=None):
        seen["settings"] = settings
        raise Stop

    monkeypatch.setattr("adaptive_hinf.workflows.reproduce_paper", fake)
    args = build_parser().parse_args(["reproduce", "--out", str(tmp_path), flag, "-q"])
    with pytest.raises(Stop):
        args.func(args)
    s = seen["settings"]
    flags = {"sampled": s.sampled, "robustness": s.robustness, "study": s.study}
    assert flags.pop(field) is True
    assert not any(flags.values())  # the others stay off


def test_default_settings_leave_the_slow_parts_off():
    s = ReproductionSettings()
    assert not (s.sampled or s.robustness or s.study or s.saturation)


@pytest.mark.kernel  # runs the compiled simulation kernel (tests/conftest.py)
def test_default_report_has_no_optional_sections(short_reproduction, tmp_path):
    paths = write_reproduction(short_reproduction, tmp_path, plots=False)
    text = paths["report"].read_text(encoding="utf-8")
    assert "Sampled-data control" not in text and "Robustness margins" not in text
    assert not (tmp_path / "sampled_gamma.png").exists()


@pytest.mark.slow  # writes the reproduction's report with every figure
def test_sampled_table_and_plot(short_reproduction, tmp_path):
    pytest.importorskip("matplotlib")
    limits = (_limits("published gains", 0.0125, 0.0171), _limits("our Step 2", 0.0096, 0.0138))
    rep = dataclasses.replace(short_reproduction, sample_rates=limits)
    paths = write_reproduction(rep, tmp_path, plots=True)
    text = paths["report"].read_text(encoding="utf-8")
    assert "certified up to h₁ [ms (Hz)]" in text and "beyond h₂ [ms (Hz)]" in text
    # 1/h: 1/0.0125 s = 80 Hz certified, 1/0.0171 s = 58.48 Hz frozen-unstable, gap 1.368
    assert "(80 Hz and faster)" in text and "below 58.48 Hz" in text and "| 1.37 |" in text
    assert "— (infeasible)" in text  # the uncertified rate names its status
    assert (tmp_path / "sampled_gamma.png").stat().st_size > 0
    assert "![sampled_gamma](sampled_gamma.png)" in text


def test_robustness_section(short_reproduction, tmp_path):
    rep = dataclasses.replace(short_reproduction,
                              robustness={"published": _FakeSummary(), "ours": _FakeSummary()})
    text = write_reproduction(rep, tmp_path, plots=False)["report"].read_text(encoding="utf-8")
    assert "## Robustness margins of the paper's designs" in text
    assert "**published**" in text and "**ours**" in text
    assert "| α* (design's gains, X re-solved) | 4.4 (±222 % dk5); found |" in text


@pytest.fixture(scope="module")
def small_study():
    # the smallest real study: one structure, one α, no simulations (about 3 s)
    return adaptive_study(settings=AdaptiveStudySettings(
        alphas=(1.0,), structures=(UncertaintyStructure("input gain", (2,)),), n_constant=0,
        limit_alpha_max=2.0, limit_rtol=0.5, gain_bound=None))


def test_study_section_and_files(short_reproduction, small_study, tmp_path):
    pytest.importorskip("matplotlib")
    rep = dataclasses.replace(short_reproduction, adaptive_study=small_study)
    text = write_reproduction(rep, tmp_path, plots=True)["report"].read_text(encoding="utf-8")
    assert "## Where the adaptive part pays" in text and "| input gain | 1 |" in text
    assert (tmp_path / "adaptive_study.md").read_text(encoding="utf-8").startswith("| uncertain")
    assert (tmp_path / "adaptive_study.png").stat().st_size > 0
    assert not list(tmp_path.glob(".*.tmp"))


#: Header cells that hold names, labels, verdicts or counts, not a quantity with a unit.
_NO_UNIT = {"gain", "quantity", "unit", "design", "status", "pairs checked", "certificate",
            "scenario", "controller", "≤ γ", "stage", "uncertain", "Σ"}


def _table_headers(text: str) -> list[list[str]]:
    """The header cells of every Markdown table (a row followed by a |---| row)."""
    lines = text.splitlines()
    return [[c.strip() for c in re.split(r"(?<!\\)\|", row.strip())[1:-1]]
            for row, rule in itertools.pairwise(lines)
            if row.startswith("|") and re.fullmatch(r"\|(:?-+:?\|)+", rule.strip())]


def test_every_report_table_column_has_a_unit(short_reproduction, small_study, tmp_path):
    """Every quantity column of report.md and of the time-series CSV names its unit:
    ``[unit]`` at the end of the header, or a table's own ``unit`` column. Oracle for the
    metric columns: campaign.chunk.METRIC_UNITS with the paper's y = u = deg."""
    pytest.importorskip("jinja2")  # campaign.chunk (the oracle) needs the campaign extra
    from adaptive_hinf.campaign.chunk import METRIC_UNITS

    limits = (_limits("published gains", 0.0125, 0.0171),)
    rep = dataclasses.replace(short_reproduction, sample_rates=limits,
                              robustness={"ours": _FakeSummary()}, adaptive_study=small_study)
    paths = write_reproduction(rep, tmp_path, plots=False)
    text = paths["report"].read_text(encoding="utf-8")
    tables = _table_headers(text)
    assert len(tables) >= 9  # gains, γ, certificates, runs, 2 sampled, robustness, 2 study
    for header in tables:
        bare = [h for h in header
                if h not in _NO_UNIT and not re.search(r"\[[^\]]+\]$", h)]
        assert bare == [] or "unit" in header, (header, bare)
    metrics = next(h for h in tables if "controller" in h)
    deg = {k: v.replace("y", "deg").replace("u", "deg") for k, v in METRIC_UNITS.items()}
    for column, key in (("ISE", "ise"), ("IAE", "iae"), ("overshoot", "overshoot_percent"),
                        ("settling", "settling_time"), ("ss error", "steady_state_error"),
                        (r"peak \|u\|", "peak_input"), ("RMS u", "rms_input"),
                        ("L2 gain", "l2_gain")):
        assert f"{column} [{deg[key]}]" in metrics, (column, metrics)
    assert "Units: φ, φ_d and u = θ_tr in deg" in text
    for csv in paths["csv"]:
        header = csv.read_text(encoding="utf-8").splitlines()[0].split(",")
        assert all(re.fullmatch(r"\w+ \[[^\]]+\]", h) for h in header), header


def test_out_is_checked_before_any_computation(tmp_path, monkeypatch, capsys):
    def must_not_run(*a, **k):  # pragma: no cover - reached only if the check is missing
        raise AssertionError("reproduce computed before checking --out")

    monkeypatch.setattr("adaptive_hinf.workflows.reproduce_paper", must_not_run)
    target = tmp_path / "a_file"
    target.write_text("x")
    assert main(["reproduce", "--out", str(target), "-q"]) == 73
    assert "exists and is not a directory" in capsys.readouterr().err
