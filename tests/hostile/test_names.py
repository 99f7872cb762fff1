"""Hostile controller names: refused where they would name files, escaped where they reach
HTML (issue 10, item 4; the Chromium check is in tests/campaign/test_report.py)."""

from __future__ import annotations

import html
from pathlib import Path

import pytest

from adaptive_hinf import ParameterError

from .conftest import TINY, campaign_args, run_cli, tiny_campaign

CONTROLLER = '\n[[controllers]]\nname = "{name}"\nkind = "nominal"\n'


@pytest.mark.parametrize("name", ["<img\\fsrc=x\\fonerror=alert(1)>", "</script>", "a b",
                                  "..", "x/../../etc", "tab\\there", "nul\\u0000", "",
                                  "n" * 65])
def test_names_that_would_name_files_badly_are_refused(tmp_path: Path, name: str) -> None:
    from adaptive_hinf.campaign import load_campaign

    path = tiny_campaign(tmp_path, text=TINY.format(seed=1) + CONTROLLER.format(name=name))
    with pytest.raises(ParameterError, match=r"controllers\[0\]\.name"):
        load_campaign(path)


@pytest.mark.slow  # a campaign and its report through the CLI, in a subprocess
def test_a_printable_payload_name_is_escaped_end_to_end(tmp_path: Path) -> None:
    """A name the parser allows (no whitespace or slash) but that is markup: the CLI writes a
    report in which it is text (plain-text oracle: no raw payload, the escaped one present)."""
    name = "\"'><b>x<"
    path = tiny_campaign(tmp_path, text=TINY.format(seed=1) + CONTROLLER.format(
        name=name.replace('"', '\\"')))
    out = tmp_path / "out"
    args = [a for a in campaign_args(path, out) if a != "--no-report"]
    proc = run_cli(*args)
    assert proc.returncode == 0, proc.stderr
    text = (out / "report.html").read_text(encoding="utf-8")
    assert name not in text and "<b>" not in text
    assert name in html.unescape(text)
