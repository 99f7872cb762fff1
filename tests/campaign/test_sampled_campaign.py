"""Sampled campaigns: digital controllers held against the sampled-data certificate.

Oracles: the certificate itself (:func:`~adaptive_hinf.synthesis.certify_sampled` at the
campaign's ``sample_time``: no run of a certified controller may show an empirical L2 gain
above ``γ_h``), and the necessary check :func:`~adaptive_hinf.synthesis.frozen_sampled_check`
(at a rate where a frozen corner loop is unstable the certificate must not pass, and the
campaign must say there is no guarantee, never that a certificate is violated).
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np
import pytest

from adaptive_hinf import NonFiniteError, ParameterError
from adaptive_hinf.campaign import (
    CampaignDesign,
    InProcessExecutor,
    load_campaign,
    load_results,
    run_campaign,
    run_worst_cases,
)
from adaptive_hinf.campaign.results import controller_verdict
from adaptive_hinf.synthesis import certify_sampled, frozen_sampled_check
from adaptive_hinf.workflows import paper_design

from .conftest import write_campaign

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "campaigns" / "paper_sampled.toml"


def sampled_campaign(sample_time: float, controllers: tuple[str, ...], *, runs: int = 40,
                     search: bool = False) -> str:
    """A small campaign of the paper's families (θ switching on the corners of ∂Δ's box,
    constant at the corners and sinusoidal; pulses and steps; step references from t = 0,
    digital as the certificate assumes)."""
    ctrl = "".join(f'[[controllers]]\nname = "{c}"\nkind = "{c}"\n\n' for c in controllers)
    return textwrap.dedent(f"""
        [campaign]
        name = "sampled"
        runs = {runs}
        seed = 11
        t_final = 3.0
        dt = 2e-3
        chunk_size = 20
        trajectory_samples = 31
        controller_update = "sampled"
        sample_time = {sample_time}

        [design]
        source = "paper"

        """) + ctrl + textwrap.dedent(f"""
        [[theta]]
        family = "switching"
        rate = 3.0
        sampling = "corners"
        weight = 2

        [[theta]]
        family = "constant"
        sampling = "corners"

        [[theta]]
        family = "sinusoid"
        frequency = [0.1, 2.0]

        [[disturbance]]
        family = "pulse"
        amplitude = [-8.0, 8.0]
        start = [0.2, 2.0]
        width = [0.1, 1.0]

        [[disturbance]]
        family = "step"
        amplitude = [-4.0, 4.0]
        start = [0.2, 2.0]

        [[reference]]
        family = "step"
        amplitude = [5.0, 30.0]
        t_on = 0.0

        [worst_case]
        enabled = {"true" if search else "false"}
        controllers = ["{controllers[-1]}"]
        t_final = 2.0
        dt = 2e-3
        segments = 3
        disturbance_segments = 2
        reference_segments = 1
        maxiter = 2
        popsize = 2
        """)


@pytest.fixture(scope="module")
def design():
    return CampaignDesign.from_design(paper_design(), source="paper")


@pytest.mark.slow  # a sampled campaign end to end, with its sampled-data SDP
def test_sampled_campaign_at_a_certified_rate_stays_within_gamma_h(tmp_path: Path,
                                                                   design) -> None:
    # The rate of examples/campaigns/paper_sampled.toml (100 Hz), 40 runs per controller.
    h = load_campaign(EXAMPLE).sample_time
    assert h is not None
    spec = load_campaign(write_campaign(tmp_path, sampled_campaign(
        h, ("nominal", "adaptive"), search=True)))
    assert spec.worst_case.simulation_options()["sample_time"] == h
    run_campaign(spec, tmp_path / "out", executor=InProcessExecutor())
    run_worst_cases(spec, tmp_path / "out", executor=InProcessExecutor())
    results = load_results(tmp_path / "out")
    assert results.complete
    oracle = certify_sampled(design, h)  # the adaptive law's certificate, computed apart
    assert oracle.success
    for name in ("nominal", "adaptive"):
        cert = results.certificates[name]
        assert cert.certified and cert.sample_time == h and cert.method.startswith("sampled")
        v = controller_verdict(results, name)
        assert v.verdict == "within" and v.n_above == 0
        assert v.n_numerically_unstable == 0 and v.gains.size == 40
        assert np.all(np.isfinite(v.gains)) and v.run_max <= cert.gamma
    # the worst-case search flies the same sampled controller, against the same γ_h
    wc = results.worst_cases["adaptive"]
    cert = results.certificates["adaptive"]
    assert wc.gamma == cert.gamma and wc.gain <= cert.gamma and not wc.exceeds
    # the campaign holds the adaptive law against γ_h, not the continuous-time γ
    assert results.certificates["adaptive"].gamma == pytest.approx(oracle.gamma_certified,
                                                                   rel=1e-6)
    assert results.certificates["adaptive"].gamma != pytest.approx(design.gamma, rel=1e-4)
    from adaptive_hinf.cli._campaign import _summary
    from adaptive_hinf.report.campaign_html import write_campaign_report

    lines, exceeded = _summary(results)
    assert not exceeded and "sampled-data γ_h" in lines[0]
    html = write_campaign_report(results, tmp_path / "report.html").read_text("utf-8")
    assert "sampled-data certificate γ_h" in html
    assert "Every empirical L2 gain, of all runs and of the worst-case search, is within" in html


@pytest.mark.slow  # a sampled campaign end to end, with its sampled-data SDP
def test_sampled_campaign_at_an_unstable_rate_has_no_guarantee(tmp_path: Path,
                                                               design) -> None:
    # 50 Hz: the necessary check says the frozen corner loops of K0 are unstable, so no
    # sound certificate passes; the runs grow, and the verdict is "no guarantee", not a
    # violation of a certificate that does not exist.
    h = 0.02
    frozen = frozen_sampled_check(design, h)
    assert frozen.unstable
    spec = load_campaign(write_campaign(tmp_path, sampled_campaign(h, ("nominal",),
                                                                   runs=10)))
    run_campaign(spec, tmp_path / "out", executor=InProcessExecutor())
    results = load_results(tmp_path / "out")
    cert = results.certificates["nominal"]
    assert not cert.certified and cert.no_guarantee_at_rate and cert.sample_time == h
    assert cert.message.startswith("no guarantee at this rate") and "h₁" in cert.message
    v = controller_verdict(results, "nominal")
    assert v.verdict == "no guarantee" and not v.exceeded and v.n_above == 0
    assert v.run_max > 10 * 2.6  # the loop is unstable: far above any γ of the design
    from adaptive_hinf.cli._campaign import _summary

    lines, exceeded = _summary(results)
    assert not exceeded
    assert any("no guarantee at this rate" in line for line in lines)


def test_sample_time_not_a_multiple_of_dt(tmp_path: Path) -> None:
    text = sampled_campaign(0.003, ("nominal",))  # dt = 2e-3
    with pytest.raises(ParameterError, match=r"'campaign.sample_time'.*integer multiple of dt"):
        load_campaign(write_campaign(tmp_path, text))


@pytest.mark.parametrize("line, key, words", [
    ('sample_time = 0.01', "sample_time", 'only meaningful with controller_update = "sampled"'),
    ('integral_rule = "trapezoid"', "integral_rule",
     'only meaningful with controller_update = "sampled"'),
    ('controller_update = "digital"', "controller_update", "must be one of"),
    ('controller_update = "sampled"', "sample_time", "needs the controller period"),
    ('controller_update = "sampled"\nsample_time = -0.01', "sample_time", "must be > 0"),
    ('controller_update = "sampled"\nsample_time = 0.0', "sample_time", "must be > 0"),
    ('controller_update = "sampled"\nsample_time = inf', "sample_time", "must be finite"),
    ('controller_update = "sampled"\nsample_time = nan', "sample_time", "must be finite"),
    ('controller_update = "sampled"\nsample_time = "fast"', "sample_time",
     "must be a number"),
    ('controller_update = "sampled"\nsample_time = 0.0105', "sample_time",
     "integer multiple of dt"),
    ('controller_update = "sampled"\nsample_time = 0.01\nintegral_rule = "simpson"',
     "integral_rule", "must be one of"),
])
def test_bad_sampling_keys_name_the_key(tmp_path: Path, line: str, key: str,
                                        words: str) -> None:
    text = f"[campaign]\nruns = 4\nseed = 1\ndt = 1e-3\n{line}\n"
    with pytest.raises((ParameterError, NonFiniteError), match=f"campaign.{key}'.*{words}"):
        load_campaign(write_campaign(tmp_path, text))


def test_worst_case_step_must_carry_the_sample_time(tmp_path: Path) -> None:
    text = ("[campaign]\nruns = 4\nseed = 1\ndt = 1e-3\ncontroller_update = \"sampled\"\n"
            "sample_time = 0.01\n\n[worst_case]\ndt = 3e-3\n")
    with pytest.raises(ParameterError, match=r"worst_case.dt'.*integer multiple of dt"):
        load_campaign(write_campaign(tmp_path, text))


def test_sampling_settings_in_the_fingerprint_only_when_sampled(tmp_path: Path) -> None:
    base = "[campaign]\nruns = 4\nseed = 1\ndt = 1e-3\n"
    cont = load_campaign(write_campaign(tmp_path, base, "a.toml"))
    assert "controller_update" not in cont.to_dict() and cont.simulation_options() == {}
    s1 = load_campaign(write_campaign(
        tmp_path, base + 'controller_update = "sampled"\nsample_time = 0.01\n', "b.toml"))
    s2 = load_campaign(write_campaign(
        tmp_path, base + 'controller_update = "sampled"\nsample_time = 0.005\n', "c.toml"))
    assert s1.sampled and s1.to_dict()["sample_time"] == 0.01
    assert s1.simulation_options() == {"controller_update": "sampled", "sample_time": 0.01,
                                       "integral_rule": "forward_euler"}
    assert s1.worst_case.simulation_options() == s1.simulation_options()
    assert len({cont.fingerprint(), s1.fingerprint(), s2.fingerprint()}) == 3


def test_example_is_sampled_at_a_rate_the_frozen_check_allows() -> None:
    # The necessary condition only (cheap); the certificate at this rate is checked by the
    # campaign test above and measured in docs/deployment.md.
    spec = load_campaign(EXAMPLE)
    assert spec.sampled and spec.runs >= 1000 and spec.sample_time == 0.01
    assert not frozen_sampled_check(paper_design(), spec.sample_time).unstable
