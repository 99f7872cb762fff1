"""Campaign files: validation errors name the bad key; the examples are valid."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

from adaptive_hinf import ParameterError
from adaptive_hinf.campaign import load_campaign

from .conftest import SMALL_CAMPAIGN, write_campaign

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "campaigns"

MINIMAL = "[campaign]\nruns = 4\nseed = 1\n"


@pytest.mark.parametrize("name", ["demo.toml", "paper_10k.toml", "paper_sampled.toml"])
def test_examples_are_valid(name: str) -> None:
    spec = load_campaign(EXAMPLES / name)
    assert spec.runs >= 200
    assert [c.name for c in spec.controllers][:2] == ["nominal", "adaptive"]


def test_paper_campaign_is_the_papers_scenario() -> None:
    spec = load_campaign(EXAMPLES / "paper_10k.toml")
    assert spec.runs == 10_000 and spec.dt == 1e-3 and spec.t_final == 10.0
    (pulse,) = spec.disturbance.members
    (step,) = spec.reference.members
    assert pulse.to_dict()["amplitude"] == [5.0, 5.0] and step.to_dict()["amplitude"] == [
        20.0, 20.0]


def test_defaults_of_a_minimal_file(tmp_path: Path) -> None:
    spec = load_campaign(write_campaign(tmp_path, MINIMAL))
    assert (spec.dt, spec.t_final, spec.method, spec.chunk_size) == (1e-3, 10.0, "rk4", 250)
    assert spec.worst_case.controllers == ("nominal", "adaptive")


BAD = [
    # (snippet appended or replacing, expected key in the message, expected words)
    (MINIMAL + "[[theta]]\nfamily = 'switching'\nrat = 2.0\n", "theta[0].rat",
     "did you mean 'rate'"),
    (MINIMAL + "[[theta]]\nfamily = 'switchin'\n", "theta[0].family", "did you mean"),
    (MINIMAL + "[[theta]]\nfamily = 'constant'\nradius = 1.5\n", "theta[0].radius", "<= 1"),
    (MINIMAL + "[[disturbance]]\nfamily = 'pulse'\nwidth = [2.0, 1.0]\n",
     "disturbance[0].width", "low <= high"),
    (MINIMAL + "[[disturbance]]\nfamily = 'pulse'\ndirection = [1.0, 0.0]\n",
     "disturbance[0].direction", "1 entries"),
    (MINIMAL + "[[reference]]\nfamily = 'step'\namplitude = 'big'\n", "reference[0].amplitude",
     "number"),
    ("[campaign]\nruns = 0\nseed = 1\n", "campaign.runs", ">= 1"),
    ("[campaign]\nseed = 1\n", "campaign.runs", "required"),
    ("[campaign]\nruns = 3\nseed = 1\ndt = 0.0\n", "campaign.dt", "> 0"),
    ("[campaign]\nruns = 3\nseed = 1\nmethod = 'rk45'\n", "campaign.method", "one of"),
    (MINIMAL + "[campain]\nx = 1\n", "campain", "unknown key"),
    (MINIMAL + "[[controllers]]\nkind = 'gain'\nname = 'mine'\nK = [1.0, 2.0]\n",
     "controllers[0].K", "shape (1, 3)"),
    (MINIMAL + "[[controllers]]\nkind = 'adaptiv'\n", "controllers[0].kind", "one of"),
    (MINIMAL + "[worst_case]\ncontrollers = ['robust']\n", "worst_case.controllers",
     "no controller named"),
    (MINIMAL + "[design]\nsource = 'paper'\nk0 = 'riccati'\n", "design.k0", "one of"),
    ("design = 'missing.json'\n" + MINIMAL, "design", "does not exist"),
]


@pytest.mark.parametrize(("text", "key", "words"), BAD)
def test_errors_name_the_bad_key(tmp_path: Path, text: str, key: str, words: str) -> None:
    path = write_campaign(tmp_path, text)
    with pytest.raises(ParameterError) as info:
        load_campaign(path)
    msg = str(info.value)
    assert f"key {key!r}" in msg, msg
    assert words in msg, msg
    assert "small.toml" in msg


def test_malformed_toml_is_a_parameter_error(tmp_path: Path) -> None:
    with pytest.raises(ParameterError, match="not valid TOML"):
        load_campaign(write_campaign(tmp_path, "[campaign\nruns = 3"))


def test_fingerprint_depends_on_settings_not_on_comments(tmp_path: Path) -> None:
    a = load_campaign(write_campaign(tmp_path, SMALL_CAMPAIGN, "a.toml"))
    b = load_campaign(write_campaign(tmp_path, "# a comment\n" + SMALL_CAMPAIGN, "b.toml"))
    c = load_campaign(write_campaign(tmp_path, SMALL_CAMPAIGN.replace("seed = 7", "seed = 8"),
                                     "c.toml"))
    assert a.fingerprint() == b.fingerprint() != c.fingerprint()


def test_chunk_ranges_cover_every_run_once(tmp_path: Path) -> None:
    spec = load_campaign(write_campaign(tmp_path, textwrap.dedent("""
        [campaign]
        runs = 11
        seed = 0
        chunk_size = 4
        """)))
    runs = [i for c in range(spec.n_chunks) for i in spec.chunk_runs(c)]
    assert spec.n_chunks == 3 and runs == list(range(11))
