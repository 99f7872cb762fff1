"""The HTML report: self-contained, and it renders its figures and tables in Chromium."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from pathlib import Path

import pytest

from adaptive_hinf.report.campaign_html import campaign_report_html, write_campaign_report

from .conftest import HOSTILE_NAMES, renamed_results

CHROMIUM = shutil.which("chromium") or ("/usr/bin/chromium"
                                        if Path("/usr/bin/chromium").exists() else None)

# Measures every top-level <svg>/<img> after layout and writes the result into the DOM.
PROBE = """<script>
window.addEventListener('load', function () {
  var figs = [];
  document.querySelectorAll('svg, img').forEach(function (e) {
    if (e.parentElement && e.parentElement.closest('svg')) { return; }
    var r = e.getBoundingClientRect();
    figs.push([e.tagName.toLowerCase(), r.width, r.height]);
  });
  var tables = [];
  document.querySelectorAll('table').forEach(function (t) {
    tables.push(t.querySelectorAll('tbody tr').length);
  });
  var p = document.createElement('pre');
  p.id = 'render-check';
  p.textContent = JSON.stringify({figures: figs, tables: tables});
  document.body.appendChild(p);
});
</script>"""


def test_report_is_self_contained(small_local_results) -> None:
    text = campaign_report_html(small_local_results)
    assert text.startswith("<!DOCTYPE html>")
    # no network assets: no http(s) src/href/url()/@import (SVG namespaces are not fetched)
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:)?//""", text)
    assert "url(http" not in text and "@import" not in text
    assert "<script" not in text
    for name in small_local_results.controllers:  # the gains beside γ, per controller
        gamma = small_local_results.certificates[name].gamma
        assert f"{gamma:.5g}" in text
        assert f"{small_local_results.worst_cases[name].gain:.5g}" in text
    assert "within the certified γ" in text


#: Columns that hold names, labels or statistics of the row's own unit (the metric table's
#: "unit" column), not a quantity of their own.
_NO_UNIT = {"controller", "certificate", "verdict", "status", "θ family", "ω family",
            "r family", "θ(t)", "ω(t)", "r_d(t)", "metric", "unit", "comparison", "mean",
            "std", "min", "p5", "median", "p95", "max"}


def test_every_quantity_column_has_a_unit(small_local_results) -> None:
    """Issue 16: units in every report table (``[unit]`` in the header, or the metric
    table's own unit column, whose entries are the units of campaign.chunk.METRIC_UNITS)."""
    from adaptive_hinf.campaign.chunk import METRIC_UNITS

    text = campaign_report_html(small_local_results)
    headers = [re.sub(r"<[^>]+>", "", h).strip()
               for h in re.findall(r"<th[^>]*>(.*?)</th>", text, re.S)]
    assert headers
    bare = [h for h in headers if h not in _NO_UNIT and not re.search(r"\[[^\]]+\]$", h)]
    assert bare == []
    assert "unit" in headers
    for unit in ("y²·s", "y·s", "%", "s", "u"):
        assert unit in METRIC_UNITS.values() and f">{unit}<" in text
    assert "Units: y is the unit of the tracked output" in text


@pytest.mark.slow  # a headless browser (the escaped text is checked in the fast tier)
@pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed (CI installs "
                                             "Debian's chromium package)")
def test_report_renders_in_headless_chromium(small_local_results, tmp_path: Path) -> None:
    path = write_campaign_report(small_local_results, tmp_path / "report.html")
    probe = tmp_path / "probe.html"
    probe.write_text(path.read_text(encoding="utf-8").replace("</body>", PROBE + "</body>"),
                     encoding="utf-8")
    cmd = [str(CHROMIUM), "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
           "--no-first-run", "--disable-background-networking", "--disable-component-update",
           "--disable-sync", f"--user-data-dir={tmp_path / 'profile'}",
           "--window-size=1200,900", "--dump-dom", probe.as_uri()]
    dom = subprocess.run(cmd, capture_output=True, text=True, timeout=120, check=True).stdout
    match = re.search(r'<pre id="render-check">(.*?)</pre>', dom, flags=re.S)
    assert match, dom[-2000:]
    check = json.loads(match.group(1).replace("&quot;", '"'))
    figures, tables = check["figures"], check["tables"]
    assert len(figures) >= 6  # gains, metrics, envelopes, worst runs, worst case, history
    assert all(w > 100 and h > 100 for _, w, h in figures), figures
    n_ctrl = len(small_local_results.controllers)
    assert len(tables) >= 3 + 2 * n_ctrl and all(rows >= 1 for rows in tables), tables
    assert tables[0] == n_ctrl  # the verdict table: one row per controller
    shot = tmp_path / "shot.png"
    subprocess.run([*cmd[:-2], f"--screenshot={shot}", path.as_uri()], capture_output=True,
                   timeout=120, check=True)
    assert shot.stat().st_size > 10_000


def test_hostile_names_are_escaped_in_the_text(small_local_results) -> None:
    """Plain-text oracle: no tag of a payload survives; each name appears escaped."""
    import html

    text = campaign_report_html(renamed_results(small_local_results))
    assert "<img" not in text and "<script" not in text
    for name in HOSTILE_NAMES:
        assert name not in text
        assert name in html.unescape(text)  # shown, as text


def test_names_are_plain_text_in_the_figures(small_local_results) -> None:
    """A name is drawn as written: "$$" used to fail the whole report (matplotlib's mathtext
    parse error), "$\\alpha$" would have shown α, a control character had no glyph (a
    warning per figure). Oracle: the report is written with no warning, and the label
    helper's text for each name (the figure code draws it unparsed)."""
    import warnings

    from adaptive_hinf.report.campaign_html import _label

    names = ("$$", "a\x01 $\\alpha$ 50%")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        text = campaign_report_html(renamed_results(small_local_results, names))
    assert "<svg" in text
    assert _label(names[0]) == r"\$\$"
    assert _label(names[1]) == r"a\x01 \$\alpha\$ 50%"


@pytest.mark.slow  # a headless browser (the escaped text is checked in the fast tier)
@pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed (CI installs "
                                             "Debian's chromium package)")
def test_hostile_names_do_not_run_in_headless_chromium(small_local_results,
                                                      tmp_path: Path) -> None:
    """Oracle: Chromium's DOM after load holds no <img> or <script> element (a payload that
    ran would have made one) and shows every hostile name as text."""
    path = write_campaign_report(renamed_results(small_local_results), tmp_path / "r.html")
    probe_js = """<script>
window.addEventListener('load', function () {
  var p = document.createElement('pre'); p.id = 'xss-check';
  p.textContent = JSON.stringify({img: document.querySelectorAll('img').length,
    script: document.querySelectorAll('script').length - 1,
    text: document.body.innerText});
  document.body.appendChild(p);
});
</script>"""
    probe = tmp_path / "probe.html"
    probe.write_text(path.read_text(encoding="utf-8").replace("</body>", probe_js + "</body>"),
                     encoding="utf-8")
    cmd = [str(CHROMIUM), "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
           "--disable-background-networking", f"--user-data-dir={tmp_path / 'profile'}",
           "--dump-dom", probe.as_uri()]
    dom = subprocess.run(cmd, capture_output=True, text=True, timeout=120, check=True).stdout
    match = re.search(r'<pre id="xss-check">(.*?)</pre>', dom, flags=re.S)
    assert match, dom[-2000:]
    import html

    check = json.loads(html.unescape(match.group(1)))
    assert check["img"] == 0 and check["script"] == 0, check
    for name in HOSTILE_NAMES:
        assert name.replace("\f", " ") in check["text"].replace("\f", " ") or \
            name in check["text"], name


def _with_unstable_runs(results, runs: tuple[int, ...], gain: float):
    """``results`` with ``runs`` (every controller) marked numerically unstable.

    Their ``l2_gain`` is set to ``gain``: NaN as the engine writes it, or a huge number as a
    numerically unstable RK4 would have produced before the status existed (issue 10: gains
    up to 2e40). Either way the status column must decide, not the number.
    """
    import dataclasses

    import numpy as np

    metrics = {k: v.copy() for k, v in results.metrics.items()}
    sel = np.isin(metrics["run_index"], runs)
    metrics["status"][sel] = "numerically_unstable"
    metrics["l2_gain"][sel] = gain
    return dataclasses.replace(results, metrics=metrics)


# Each case renders the report (seconds); the huge-gain case is the slow tier.
@pytest.mark.parametrize("gain", [float("nan"), pytest.param(2e40, marks=pytest.mark.slow)])
def test_numerically_unstable_runs_are_counted_apart(small_local_results, gain) -> None:
    from adaptive_hinf.campaign import controller_verdict
    from adaptive_hinf.cli._campaign import _summary

    res = _with_unstable_runs(small_local_results, (0, 2), gain)
    n_ctrl = len(res.controllers)
    for name in res.controllers:
        v = controller_verdict(res, name)
        assert v.n_numerically_unstable == 2 and v.gains.size == v.n_runs - 2
        assert v.verdict == "within" and not v.exceeded  # the rest are within γ (fixture)
    text = campaign_report_html(res)
    assert "EXCEEDS" not in text and "contradicts the certificate" not in text
    assert text.count("2 runs numerically unstable (integration step too large for the "
                      "loop): not evidence against the certificate") == n_ctrl
    lines, exceeded = _summary(res)
    assert not exceeded and not any("EXCEEDS" in ln for ln in lines)
    assert sum("2 runs numerically unstable" in ln for ln in lines) == n_ctrl


@pytest.mark.slow  # renders the report (seconds); [nan] above stays in the fast tier
def test_all_runs_numerically_unstable_is_no_evidence(small_local_results) -> None:
    import dataclasses

    from adaptive_hinf.cli._campaign import _summary

    res = dataclasses.replace(_with_unstable_runs(
        small_local_results, tuple(range(small_local_results.n_runs)), float("nan")),
        worst_cases={})
    text = campaign_report_html(res)
    assert "no evidence (every run numerically unstable)" in text
    assert "within the certified γ of its controller." not in text  # no false all-clear
    lines, exceeded = _summary(res)
    assert not exceeded and all("<= γ" not in ln for ln in lines)


def test_a_diverged_run_is_still_a_finding(small_local_results) -> None:
    """Counting unstable runs apart must not hide a real violation: a run that diverged
    with a stable step (l2_gain = inf, status "diverged") exceeds every finite γ."""
    import dataclasses

    from adaptive_hinf.cli._campaign import _summary

    metrics = {k: v.copy() for k, v in small_local_results.metrics.items()}
    metrics["status"][0] = "diverged"
    metrics["l2_gain"][0] = float("inf")
    res = dataclasses.replace(small_local_results, metrics=metrics)
    _, exceeded = _summary(res)
    assert exceeded
    assert "EXCEEDS the certified γ" in campaign_report_html(res)
