"""``adaptive-hinf export``: end to end, and its refusals (exit 2, a message, no traceback).

Oracle for the end-to-end case: the C code the CLI writes is compiled and run on a
random sequence against ``SampledController.step`` of the controller built from the same
design file in Python (``double``, ``1e-12 + 1e-12·|u|``).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from adaptive_hinf import load_design, save_design
from adaptive_hinf.cli._main import main
from adaptive_hinf.control import AdaptiveLaw, AntiWindup, FixedGainLaw, SampledController
from adaptive_hinf.plants import ActuatorLimits
from adaptive_hinf.workflows import paper_design


def _code(text):
    return text.split("*/", 1)[1].rsplit("/* adaptive-hinf export: sha256", 1)[0]


@pytest.fixture(scope="module")
def design_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("design") / "design.json"
    save_design(paper_design(gains="published"), path)
    return path


def test_export_writes_code_that_matches_the_design(design_file, tmp_path, capsys, build_c,
                                                    python_trace):
    out = tmp_path / "gen"
    status = main(["export", str(design_file), "--out", str(out), "--name", "yaw",
                   "--sample-time", "0.01", "--integral-rule", "trapezoid", "--lower", "-3",
                   "--upper", "4", "--rate", "150", "--anti-windup", "back_calculation",
                   "--u-trim", "0.25"])
    assert status == 0
    printed = capsys.readouterr().out
    assert "wrote" in printed and "yaw.h" in printed and "-lm" in printed
    head = (out / "yaw.h").read_text()
    design = load_design(design_file)
    assert f"gamma:       {design.gamma!r}" in head
    assert "Design:      design.json" in head
    # the same controller, built in Python from the same file
    ctrl = SampledController(AdaptiveLaw.from_design(design), 0.01, C1=design.aug.plant.C1,
                             integral_rule="trapezoid", u_trim=[0.25],
                             actuator=ActuatorLimits(-3.0, 4.0, rate=150.0),
                             anti_windup=AntiWindup("back_calculation"))
    c = build_c(ctrl, name="yaw")  # rebuilt in its own folder, compared with the CLI text
    # the code between the header comment and the closing digest line is the same
    assert _code(c.result.source.read_text()) == _code((out / "yaw.c").read_text())
    rng = np.random.default_rng(4)
    xs, rs = 0.3 * rng.standard_normal((2000, 2)), 0.3 * rng.standard_normal((2000, 1))
    got, want = c.run(xs, rs), python_trace(ctrl, xs, rs)
    assert np.all(np.abs(got.u - want.u) <= 1e-12 + 1e-12 * np.abs(want.u))


def test_fixed_law_and_float(design_file, tmp_path):
    out = tmp_path / "gen"
    assert main(["export", str(design_file), "--out", str(out), "--sample-time", "0.02",
                 "--law", "fixed", "--float"]) == 0
    text = (out / "ahinf.c").read_text()
    assert "typedef float ahinf_real;" in (out / "ahinf.h").read_text()
    assert "fixed gain" in text and "<math.h>" not in text
    k0 = FixedGainLaw.from_design(load_design(design_file)).K0
    assert str(np.float32(k0[0, 0])) + "f" in text


def test_uncertified_sample_time_warns_on_stderr(design_file, tmp_path, capsys):
    # 15 ms: beyond the certified 12.5 ms, short of the published gains' frozen
    # instability at 17.07 ms (docs/results.md), so it is written with a warning
    assert main(["export", str(design_file), "--out", str(tmp_path), "--sample-time", "0.015",
                 "--certified-sample-time", "0.0125"]) == 0
    err = capsys.readouterr().err
    assert "warning" in err and "NOT CERTIFIED for the sample time T_s = 0.015 s" in err
    assert "the certified limit is 0.0125 s" in (tmp_path / "ahinf.h").read_text()


def _refused(argv, capsys, status=2):
    got = main(argv)
    err = capsys.readouterr().err
    assert got == status
    assert "Traceback" not in err
    return err


@pytest.mark.parametrize("content", [
    {"kind": "campaign", "runs": 3},
    [1, 2, 3],
    {"K0": "abc", "K": [], "P": [], "Sigma": [], "C": [], "D": []},
    {"K0": [[1, 2]], "K": [[1, 2]], "P": [[1]], "Sigma": [0.5], "C": [[1]], "D": [[1]]},
])
def test_a_design_file_of_another_layout(tmp_path, capsys, content):
    path = tmp_path / "other.json"
    path.write_text(json.dumps(content))
    err = _refused(["export", str(path), "--out", str(tmp_path / "o"), "--sample-time",
                    "0.01"], capsys)
    assert "not a design file of the expected layout" in err or "expected a JSON object" in err
    assert not (tmp_path / "o").exists()


def test_not_json_or_missing(tmp_path, capsys):
    bad = tmp_path / "bad.json"
    bad.write_bytes(b"\x89PNG\r\n")
    assert "expected layout" in _refused(["export", str(bad), "--out", str(tmp_path),
                                          "--sample-time", "0.01"], capsys)
    # a missing input is EX_NOINPUT (66), as documented in adaptive_hinf.cli._main
    assert "no such file" in _refused(["export", str(tmp_path / "nope.json"), "--out",
                                       str(tmp_path), "--sample-time", "0.01"], capsys, 66)
    assert "is a directory" in _refused(["export", str(tmp_path), "--out",
                                         str(tmp_path / "o"), "--sample-time", "0.01"],
                                        capsys, 66)


@pytest.mark.parametrize("value", ["0", "-0.01", "nan", "inf"])
def test_bad_sample_time(design_file, tmp_path, capsys, value):
    err = _refused(["export", str(design_file), "--out", str(tmp_path), "--sample-time",
                    value], capsys)
    assert "sample_time" in err


def test_missing_sample_time_and_bad_name(design_file, tmp_path, capsys):
    assert "--sample-time" in _refused(["export", str(design_file), "--out", str(tmp_path)],
                                       capsys)
    assert "C identifier" in _refused(["export", str(design_file), "--out", str(tmp_path),
                                       "--sample-time", "0.01", "--name", "9lives"], capsys)


def test_out_is_a_file(design_file, tmp_path, capsys):
    target = tmp_path / "taken"
    target.write_text("")
    # an output that cannot be created is EX_CANTCREAT (73), as for the other subcommands
    assert "not a directory" in _refused(["export", str(design_file), "--out", str(target),
                                          "--sample-time", "0.01"], capsys, 73)


def test_anti_windup_without_limits(design_file, tmp_path, capsys):
    assert "actuator" in _refused(["export", str(design_file), "--out", str(tmp_path),
                                   "--sample-time", "0.01", "--anti-windup", "conditional"],
                                  capsys)


def test_deployment_block_fills_the_options(tmp_path, capsys):
    """The design file's deployment block is what is exported when the command line is
    silent (oracle: the generated text equals that of the same options given as flags)."""
    from adaptive_hinf.synthesis import DeploymentOptions

    path = tmp_path / "design.json"
    dep = DeploymentOptions(sample_time=0.01, integral_rule="trapezoid", u_trim=(0.25,),
                            actuator=ActuatorLimits(-3.0, 4.0, rate=150.0),
                            anti_windup=AntiWindup("back_calculation"))
    # 10 ms: the published gains' frozen ZOH loops are stable there (unstable from 17 ms)
    save_design(paper_design(gains="published"), path, deployment=dep)
    assert main(["export", str(path), "--out", str(tmp_path / "a"), "--name", "yaw"]) == 0
    assert main(["export", str(path), "--out", str(tmp_path / "b"), "--name", "yaw",
                 "--sample-time", "0.01", "--integral-rule", "trapezoid", "--u-trim", "0.25",
                 "--lower", "-3", "--upper", "4", "--rate", "150",
                 "--anti-windup", "back_calculation"]) == 0
    a = (tmp_path / "a" / "yaw.c").read_text().split("*/", 1)[1]
    b = (tmp_path / "b" / "yaw.c").read_text().split("*/", 1)[1]
    assert a == b
    assert "sample time 0.01 s" in capsys.readouterr().out


def test_frozen_unstable_sample_time_is_refused_unless_forced(design_file, tmp_path, capsys):
    """At 50 Hz the published gains with law (17) diverge on a frozen plant (oracle: the
    exact ZOH loop run with the law, growth > 1, computed here independently of the CLI)."""
    from adaptive_hinf.synthesis import law_frozen_check

    assert law_frozen_check(load_design(design_file), 0.02).unstable
    err = _refused(["export", str(design_file), "--out", str(tmp_path / "o"),
                    "--sample-time", "0.02"], capsys)
    assert "refused" in err and "50 Hz" in err and "--force" in err
    assert not (tmp_path / "o").exists()
    assert main(["export", str(design_file), "--out", str(tmp_path / "o"), "--sample-time",
                 "0.02", "--force"]) == 0
    assert "exported because of --force" in capsys.readouterr().err
    assert (tmp_path / "o" / "ahinf.h").exists()


@pytest.mark.slow  # max_sample_interval: a bisection of sampled-data SDPs
def test_certify_writes_the_computed_interval(design_file, tmp_path, capsys):
    """``--certify``: the header holds the h1 that certify_max_sample_time found (oracle: the
    sampled-data certificate, run again here, passes at that h, and h >= T_s = 10 ms,
    which the published gains are certified for; docs/results.md: h1 = 12.6 ms)."""
    import re

    from adaptive_hinf import certify_sampled

    assert main(["export", str(design_file), "--out", str(tmp_path), "--sample-time", "0.01",
                 "--certify"]) == 0
    printed = capsys.readouterr().out
    h1 = float(re.search(r"certified up to h1 = (\S+) s", printed).group(1))
    assert h1 >= 0.01
    head = (tmp_path / "ahinf.h").read_text()
    limit = float(re.search(r"CERTIFIED for sample intervals up to h = (\S+) s", head).group(1))
    assert limit == pytest.approx(h1, rel=1e-5)  # printed with 6 digits
    assert certify_sampled(load_design(design_file), limit).success
