"""A self-contained HTML report of a campaign (inline CSS and SVG, no network assets).

Sections: the verdict (empirical L2 gains of all runs and of the worst-case search beside
the certified γ of each controller), histograms and tables of the metrics per controller,
envelopes of the state (φ and r for the paper's plant) over all runs, the worst runs, the
worst-case search, and the campaign file.

Every string reaches the page through a Jinja2 template with autoescape on, so a
controller name such as ``<img src=x onerror=...>`` is shown, never run. The only markup
inserted as is are the SVG figures that matplotlib writes (it escapes their text itself;
comments are removed).
"""

from __future__ import annotations

import io
import json
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from jinja2 import Environment
from markupsafe import Markup
from matplotlib.figure import Figure

from .._atomic import atomic_write_text
from ..campaign.chunk import METRIC_NAMES, METRIC_UNITS
from ..campaign.results import CampaignResults, controller_verdict

__all__ = ["campaign_report_html", "write_campaign_report"]

_COLORS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b")

_CSS = """
body { font-family: system-ui, -apple-system, "Segoe UI", sans-serif; margin: 2em auto;
       max-width: 1100px; color: #222; line-height: 1.4; }
h1 { font-size: 1.6em; } h2 { border-bottom: 1px solid #ccc; margin-top: 2em; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.9em; }
th, td { border: 1px solid #bbb; padding: 0.25em 0.6em; text-align: right; }
th { background: #f0f0f0; } td.l, th.l { text-align: left; }
td.s { text-align: left; font-family: monospace; font-size: 0.75em; max-width: 16em;
       word-break: break-all; }
.ok { background: #e8f5e9; } .bad { background: #ffebee; font-weight: bold; }
.banner { padding: 1em; margin: 1em 0; border-radius: 6px; font-size: 1.1em; }
.banner.bad { background: #c62828; color: white; } .banner.ok { background: #2e7d32; color: white; }
figure { margin: 1em 0; } figure svg { max-width: 100%; height: auto; }
figcaption { font-size: 0.9em; color: #555; }
pre { background: #f7f7f7; padding: 0.8em; overflow-x: auto; font-size: 0.85em; }
"""


def _svg(fig: Figure) -> str:
    # Every figure is laid out by tight_layout before it comes here; bbox_inches="tight"
    # would draw it once more to crop (about half the report's time for 10,000 runs).
    buf = io.StringIO()
    fig.savefig(buf, format="svg")
    text = buf.getvalue()
    start = text.find("<svg")
    return re.sub(r"<!--.*?-->", "", text[start:], flags=re.S)


@dataclass(frozen=True)
class _Block:
    """One piece of the page; the template renders it by ``kind`` (text always escaped)."""

    kind: str  # "table", "figure", "p", "h3", "banner"
    text: str = ""
    cls: str = ""
    svg: str = ""  # a Markup (matplotlib SVG) for figures
    header: list[str] = field(default_factory=list)
    rows: list[list[dict[str, str]]] = field(default_factory=list)
    row_classes: list[str] = field(default_factory=list)


def _label(text: str) -> str:
    """A user's name (a controller's, a state's) as plain figure text: matplotlib reads
    ``$...$`` as mathtext (a lone ``$$`` fails the whole figure, ``$\\alpha$`` would show
    α) and has no glyph for a control character (shown as its escape, ``\\x01``)."""
    shown = "".join(c if c.isprintable() else repr(c)[1:-1] for c in str(text))
    return shown.replace("$", r"\$")


def _figure(fig: Figure, caption: str) -> _Block:
    # matplotlib's SVG escapes its own text; it is the only markup inserted as is
    return _Block("figure", text=caption, svg=Markup(_svg(fig)))


def _table(header: list[str], rows: list[list[Any]], *, classes: list[str] | None = None,
           left: int = 1, small_from: int | None = None) -> _Block:
    def cell(v: Any, i: int) -> dict[str, str]:
        cls = "l" if i < left else ""
        if small_from is not None and i >= small_from:
            cls = "s"
        if isinstance(v, float):
            text = "—" if np.isnan(v) else f"{v:.5g}"
        else:
            text = str(v)
        return {"text": text, "cls": cls}

    return _Block("table", header=[str(h) for h in header],
                  rows=[[cell(v, i) for i, v in enumerate(row)] for row in rows],
                  row_classes=list(classes) if classes else [""] * len(rows),
                  cls=str(left))


def _p(text: str) -> _Block:
    return _Block("p", text=text)


def _h3(text: str) -> _Block:
    return _Block("h3", text=text)


def _finite(v: np.ndarray) -> np.ndarray:
    return v[np.isfinite(v)]


def _stats(v: np.ndarray) -> list[float]:
    f = _finite(v)
    if f.size == 0:
        return [float("nan")] * 7
    q = np.percentile(f, [5, 50, 95])
    return [float(f.mean()), float(f.std()), float(f.min()), float(q[0]), float(q[1]),
            float(q[2]), float(f.max())]


def _verdict(results: CampaignResults) -> tuple[list[_Block], bool]:
    """Banner and table; numerically unstable runs are counted apart, never as a finding."""
    rows, classes, notes = [], [], []
    exceeded = False
    labels = {"exceeds": "EXCEEDS the certified γ", "within": "within the certified γ",
              "no certificate": "no certificate",
              "no guarantee": "no guarantee at this rate",
              "no evidence": "no evidence (every run numerically unstable)"}
    rates = {c.sample_time for c in results.certificates.values()} - {None}
    rate_note: list[_Block] = []
    row_cls = {"exceeds": "bad", "within": "ok"}
    for name in results.controllers:
        v = controller_verdict(results, name)
        cert = results.certificates[name]
        exceeded |= v.exceeded
        g = _finite(v.gains)
        rows.append([name, v.gamma, cert.method, float(np.mean(g)) if g.size else float("nan"),
                     float(np.percentile(g, 99)) if g.size else float("nan"), v.run_max,
                     v.run_argmax, v.n_above, v.n_numerically_unstable, v.worst_case_gain,
                     (v.worst / v.gamma) if cert.certified else float("nan"),
                     labels[v.verdict]])
        classes.append(row_cls.get(v.verdict, ""))
        if v.n_numerically_unstable:
            notes.append(_p(f"{name}: {v.unstable_note()}. They are left out of the gains "
                            "above; a smaller dt in the campaign file integrates them."))
        if cert.no_guarantee_at_rate:
            notes.append(_p(f"{name}: {cert.message} Its gains are reported, not held "
                            "against anything."))
    if rates:
        h = min(r for r in rates if r is not None)
        rate_note.append(_p(f"The controllers run sampled every h = {h:.6g} s ({1 / h:.4g} "
                            "Hz, zero-order hold, discrete integral): γ is the sampled-data "
                            "certificate γ_h (certify_sampled) at that interval, not the "
                            "continuous-time γ of Theorem 1."))
    table = _table(["controller", "certified γ [–]", "certificate", "mean run gain [–]",
                    "p99 run gain [–]", "max run gain [–]", "argmax run [#]",
                    "runs above γ [runs]", "numerically unstable runs [runs]",
                    "worst-case search gain [–]", "max / γ [–]", "verdict"], rows,
                   classes=classes)
    if exceeded:
        banner = _Block("banner", cls="bad", text=(
            "An empirical L2 gain EXCEEDS its certified γ. This contradicts the certificate: "
            "see the worst runs and the worst-case search below for the trajectory that "
            "produced it."))
    elif any(c.no_guarantee_at_rate for c in results.certificates.values()):
        banner = _Block("banner", cls="", text=(
            "No guarantee at this sample rate for some controllers (below): their gains are "
            "no test of any certificate. The others are within their certified γ_h."))
    elif notes:
        banner = _Block("banner", cls="ok", text=(
            "Every empirical L2 gain that counts, of the runs and of the worst-case search, "
            "is within the certified γ of its controller; some runs were numerically "
            "unstable (see below) and are no evidence either way."))
    else:
        banner = _Block("banner", cls="ok", text=(
            "Every empirical L2 gain, of all runs and of the worst-case search, is within "
            "the certified γ of its controller."))
    return [banner, *rate_note, table, *notes], exceeded


def _gain_histogram(results: CampaignResults) -> _Block:
    fig = Figure(figsize=(9, 3.6))
    ax = fig.add_subplot(1, 1, 1)
    allg = _finite(results.metrics["l2_gain"])
    bins: Any = (np.linspace(allg.min(), allg.max(), 60).tolist()
                 if allg.size and allg.max() > allg.min() else 30)
    for i, name in enumerate(results.controllers):
        g = _finite(results.controller_metrics(name)["l2_gain"])
        color = _COLORS[i % len(_COLORS)]
        ax.hist(g, bins=bins, alpha=0.5, color=color, label=f"{_label(name)} runs",
                histtype="stepfilled")  # one patch, not one per bar
        gamma = results.certificates[name].gamma
        if np.isfinite(gamma):
            ax.axvline(gamma, color=color, ls="--", lw=1.5, label=f"{_label(name)} certified γ")
        wc = results.worst_cases.get(name)
        if wc is not None:
            ax.axvline(wc.gain, color=color, ls=":", lw=2,
                       label=f"{_label(name)} worst-case search")
    ax.set_xlabel("empirical L2 gain ‖z‖₂ / ‖ω_a‖₂")
    ax.set_ylabel("runs")
    ax.legend(fontsize=7, ncols=2)
    fig.tight_layout()
    return _figure(fig, "Empirical L2 gains of all runs per controller, with the certified γ "
                        "(dashed) and the gain of the worst-case search (dotted).")


#: What the units in the tables mean (the units themselves: ``campaign.chunk.METRIC_UNITS``).
UNITS_NOTE = ("Units: y is the unit of the tracked output and u of the input, as the plant "
              "defines them (the paper's yaw model: y = φ, the yaw angle, u = θ_tr, the tail-"
              "rotor pitch); s seconds; – a ratio "
              "(an L2 gain ‖z‖₂/‖ω_a‖₂); # a run's index.")


def _metric_section(results: CampaignResults) -> list[_Block]:
    parts: list[_Block] = []
    names = [n for n in METRIC_NAMES if n not in ("z_l2", "w_l2")]
    for name in results.controllers:
        m = results.controller_metrics(name)
        rows = [[k, METRIC_UNITS[k], *_stats(m[k])] for k in names]
        status = m["status"]
        n_div = int(np.sum(status == "diverged"))
        parts += [_h3(name), _p(f"{len(status)} runs, {n_div} diverged."),
                  _table(["metric", "unit", "mean", "std", "min", "p5", "median", "p95",
                          "max"], rows, left=2)]
    parts.insert(0, _p(UNITS_NOTE))
    shown = ("ise", "overshoot_percent", "settling_time", "peak_input", "rms_input",
             "steady_state_error")
    fig = Figure(figsize=(10, 5.5))
    for j, key in enumerate(shown):
        ax = fig.add_subplot(2, 3, j + 1)
        for i, name in enumerate(results.controllers):
            v = _finite(results.controller_metrics(name)[key])
            if v.size:
                ax.hist(v, bins=40, alpha=0.5, color=_COLORS[i % len(_COLORS)], label=_label(name),
                        histtype="stepfilled")
        ax.set_title(key, fontsize=9)
        ax.tick_params(labelsize=7)
    if fig.axes[0].get_legend_handles_labels()[0]:  # none when no run has a finite metric
        fig.axes[0].legend(fontsize=7)
    fig.tight_layout()
    parts.append(_figure(fig, "Histograms of the metrics per controller."))
    # per family
    rows = []
    fams = sorted(set(results.metrics["theta_family"]))
    for fam in fams:
        row: list[Any] = [fam]
        for name in results.controllers:
            m = results.controller_metrics(name)
            g = _finite(m["l2_gain"][m["theta_family"] == fam])
            row += [int(g.size), float(g.mean()) if g.size else float("nan"),
                    float(g.max()) if g.size else float("nan")]
        rows.append(row)
    header = ["θ family"]
    for name in results.controllers:
        header += [f"{name} runs [runs]", f"{name} mean gain [–]", f"{name} max gain [–]"]
    parts += [_h3("L2 gain by family of θ(t)"), _table(header, rows)]
    return parts


def _paired(results: CampaignResults) -> list[_Block]:
    """Run-by-run comparison with the first controller (every run flies the same scenario)."""
    names = results.controllers
    if len(names) < 2:
        return []
    base = results.controller_metrics(names[0])
    keys = ("l2_gain", "ise", "iae", "overshoot_percent", "settling_time", "peak_input",
            "rms_input")
    rows = []
    for other in names[1:]:
        m = results.controller_metrics(other)
        if not np.array_equal(m["run_index"], base["run_index"]):
            continue
        row: list[Any] = [f"{other} vs {names[0]}"]
        for k in keys:
            a, b = base[k], m[k]
            ok = np.isfinite(a) & np.isfinite(b)
            row.append(100.0 * float(np.mean(b[ok] < a[ok])) if ok.any() else float("nan"))
        rows.append(row)
    table = _table(["comparison", *[f"{k}: runs lower [%]" for k in keys]], rows)
    fig = Figure(figsize=(4.2 * (len(names) - 1), 3.8))
    for i, other in enumerate(names[1:]):
        ax = fig.add_subplot(1, len(names) - 1, i + 1)
        a, b = base["l2_gain"], results.controller_metrics(other)["l2_gain"]
        ok = np.isfinite(a) & np.isfinite(b)
        # one marker per run: drawn as an image inside the SVG (10⁴ runs would be 10⁴
        # elements for the browser to lay out)
        ax.plot(a[ok], b[ok], ".", ms=2, alpha=0.5, color=_COLORS[(i + 1) % len(_COLORS)],
                rasterized=True)
        if ok.any():
            lo, hi = float(min(a[ok].min(), b[ok].min())), float(max(a[ok].max(), b[ok].max()))
            ax.plot([lo, hi], [lo, hi], "k--", lw=0.8)
        ax.set_xlabel(f"L2 gain, {_label(names[0])}", fontsize=8)
        ax.set_ylabel(f"L2 gain, {_label(other)}", fontsize=8)
        ax.tick_params(labelsize=7)
    fig.tight_layout()
    return [_h3("Run by run (the same scenarios)"), table,
            _figure(fig, f"Empirical L2 gain of each run against {names[0]}'s on the same "
                         "scenario; below the diagonal is better.")]


def _envelopes(results: CampaignResults, traj: dict[str, np.ndarray]) -> _Block:
    t = traj["t"]
    names = results.design.get("state_names") or []
    x = traj["x"]  # (C, R, T, n)
    n = x.shape[3]
    labels = list(names) if len(names) == n else (["φ", "r"] if n == 2 else
                                                  [f"x{i + 1}" for i in range(n)])
    ctrl = list(traj["controllers"])
    fig = Figure(figsize=(10, 3.4 * n))
    for j in range(n):
        for c, name in enumerate(ctrl):
            ax = fig.add_subplot(n, len(ctrl), j * len(ctrl) + c + 1)
            v = x[c, :, :, j].astype(np.float64)
            ok = np.all(np.isfinite(v), axis=1)
            v = v[ok]
            if v.shape[0]:
                lo, q05, med, q95, hi = np.percentile(v, [0, 5, 50, 95, 100], axis=0)
                color = _COLORS[c % len(_COLORS)]
                ax.fill_between(t, lo, hi, color=color, alpha=0.15, lw=0, label="min–max")
                ax.fill_between(t, q05, q95, color=color, alpha=0.35, lw=0, label="5–95 %")
                ax.plot(t, med, color=color, lw=1.2, label="median")
            ax.set_title(f"{_label(labels[j])} — {_label(name)}", fontsize=9)
            ax.set_xlabel("t [s]", fontsize=8)
            ax.tick_params(labelsize=7)
            if j == 0 and c == 0 and v.shape[0]:
                ax.legend(fontsize=7)
    fig.tight_layout()
    return _figure(fig, f"Envelopes of {', '.join(labels)} over all {x.shape[1]} runs "
                        "(downsampled trajectories): min–max, 5–95 % and the median.")


def _brief(params: dict[str, Any], limit: int = 70) -> str:
    """A short text of drawn parameters (numbers to 3 digits)."""
    def fmt(v: Any) -> Any:
        if isinstance(v, float):
            return float(f"{v:.3g}")
        if isinstance(v, list):
            return [fmt(x) for x in v]
        return v

    text = json.dumps({k: fmt(v) for k, v in params.items()})
    return text if len(text) <= limit else text[:limit - 1] + "…"


def _worst_runs(results: CampaignResults, traj: dict[str, np.ndarray], count: int = 10
                ) -> list[_Block]:
    parts: list[_Block] = []
    run_pos = {int(r): i for i, r in enumerate(traj["run_index"])}
    ctrl = list(traj["controllers"])
    fig = Figure(figsize=(10, 3.2))
    for c, name in enumerate(results.controllers):
        m = results.controller_metrics(name)
        gains = np.where(np.isnan(m["l2_gain"]), -np.inf, m["l2_gain"])
        order = np.argsort(-gains, kind="stable")[:count]
        rows = []
        for k in order:
            scen = json.loads(str(m["scenario"][k]))
            rows.append([int(m["run_index"][k]), float(m["l2_gain"][k]), str(m["status"][k]),
                         str(m["theta_family"][k]), str(m["disturbance_family"][k]),
                         str(m["reference_family"][k]), float(m["ise"][k]),
                         float(m["overshoot_percent"][k]), float(m["peak_input"][k]),
                         _brief(scen["theta"]), _brief(scen["disturbance"]),
                         _brief(scen["reference"])])
        parts += [_h3(f"{name}: the {len(order)} runs of largest L2 gain"),
                  _table(["run [#]", "L2 gain [–]", "status", "θ family", "ω family",
                          "r family", f"ISE [{METRIC_UNITS['ise']}]", "overshoot [%]",
                          f"peak |u| [{METRIC_UNITS['peak_input']}]", "θ(t)", "ω(t)",
                          "r_d(t)"],
                         rows, left=0, small_from=9)]
        ax = fig.add_subplot(1, len(results.controllers), c + 1)
        if name in ctrl:
            ci = ctrl.index(name)
            for k in order[:5]:
                pos = run_pos.get(int(m["run_index"][k]))
                if pos is not None:
                    ax.plot(traj["t"], traj["x"][ci, pos, :, 0], lw=1,
                            label=f"run {int(m['run_index'][k])}")
        ax.set_title(f"worst runs — {_label(name)}", fontsize=9)
        ax.set_xlabel("t [s]", fontsize=8)
        ax.tick_params(labelsize=7)
        if ax.get_legend_handles_labels()[0]:  # none without a stored trajectory
            ax.legend(fontsize=6)
    fig.tight_layout()
    parts.append(_figure(fig, "First state (φ) of the five runs of largest gain per "
                              "controller."))
    return parts


def _worst_case_section(results: CampaignResults) -> list[_Block]:
    if not results.worst_cases:
        return [_p("The worst-case search was not run.")]
    rows, classes = [], []
    for name, wc in results.worst_cases.items():
        rows.append([name, wc.gain, wc.gamma, wc.gain / wc.gamma if np.isfinite(wc.gamma)
                     else float("nan"), wc.status.value, wc.evaluations,
                     ", ".join(f"{v:.3g}" for v in wc.switch_times),
                     ", ".join(f"{v:.3g}" for v in np.ravel(wc.reference_levels))])
        classes.append("bad" if wc.exceeds else "ok")
    parts = [_p("Differential evolution over piecewise-constant θ(t) on the boundary of the "
                "ellipsoid (switching times and directions, corners included), a piecewise-"
                "constant reference and disturbance, maximising ‖z‖₂/‖ω_a‖₂."),
             _table(["controller", "best gain [–]", "certified γ [–]", "gain / γ [–]",
                     "status", "simulations [runs]", "θ switching times [s]",
                     "reference levels [y]"], rows,
                    classes=classes)]
    for wc in results.worst_cases.values():
        parts.append(_p(wc.message))
    k = len(results.worst_cases)
    fig = Figure(figsize=(10, 2.6 * 4))
    for c, (name, wc) in enumerate(results.worst_cases.items()):
        color = _COLORS[c % len(_COLORS)]
        panels = [("θ(t)", wc.theta), ("ω(t)", wc.disturbance),
                  ("state (φ, r)", wc.x), ("u", wc.u)]
        for j, (title, arr) in enumerate(panels):
            ax = fig.add_subplot(4, k, j * k + c + 1)
            ax.plot(wc.t, arr, lw=1, color=None if arr.ndim > 1 and arr.shape[1] > 1
                    else color)
            if j == 2:
                ax.plot(wc.t, wc.reference, "k--", lw=0.8)
            ax.set_title(f"{title} — {_label(name)} (gain {wc.gain:.4g})", fontsize=8)
            ax.tick_params(labelsize=7)
    fig.tight_layout()
    parts.append(_figure(fig, "The worst case found for each controller."))
    fig2 = Figure(figsize=(6, 3))
    ax = fig2.add_subplot(1, 1, 1)
    for c, (name, wc) in enumerate(results.worst_cases.items()):
        color = _COLORS[c % len(_COLORS)]
        ax.plot(np.arange(1, wc.history.size + 1), wc.history, "o-", color=color,
                label=_label(name))
        if np.isfinite(wc.gamma):
            ax.axhline(wc.gamma, color=color, ls="--", lw=1)
    ax.set_xlabel("generation")
    ax.set_ylabel("best gain")
    ax.legend(fontsize=7)
    fig2.tight_layout()
    parts.append(_figure(fig2, "Best gain per generation of the search, with the certified γ "
                               "(dashed)."))
    return parts


_TEMPLATE = """<!DOCTYPE html>
<html lang='en'><head><meta charset='utf-8'><title>{{ title }}</title>
<style>{{ css }}</style></head><body>
<h1>{{ title }}</h1>
<p>{{ settings.runs }} runs × {{ controllers | length }} controllers
({{ controllers | join(', ') }}), seed {{ settings.seed }}, t_final = {{ settings.t_final }} s,
dt = {{ settings.dt }} s ({{ settings.method }}), design: {{ design_source }}.
Fingerprint <code>{{ fingerprint }}</code>.</p>
{% for id, heading, blocks in sections %}
<h2 id='{{ id }}'>{{ heading }}</h2>
{% for b in blocks %}
{%- if b.kind == "table" -%}
<table><thead><tr>{% for h in b.header %}<th{% if loop.index0 < b.cls | int %} class="l"{%
 endif %}>{{ h }}</th>{% endfor %}</tr></thead><tbody>
{%- for row in b.rows %}<tr{% if b.row_classes[loop.index0] %} class="{{
 b.row_classes[loop.index0] }}"{% endif %}>{% for c in row %}<td{% if c.cls %} class="{{
 c.cls }}"{% endif %}>{{ c.text }}</td>{% endfor %}</tr>{% endfor %}</tbody></table>
{%- elif b.kind == "figure" -%}
<figure>{{ b.svg }}<figcaption>{{ b.text }}</figcaption></figure>
{%- elif b.kind == "banner" -%}
<div class="banner {{ b.cls }}">{{ b.text }}</div>
{%- elif b.kind == "h3" -%}
<h3>{{ b.text }}</h3>
{%- else -%}
<p>{{ b.text }}</p>
{%- endif %}
{% endfor %}
{% endfor %}
<h2 id='file'>Campaign file</h2>
<pre>{{ campaign_text }}</pre>
</body></html>
"""

_ENV = Environment(autoescape=True, keep_trailing_newline=True)


def campaign_report_html(results: CampaignResults) -> str:
    """The report of ``results`` as one self-contained HTML string.

    Rendered by a Jinja2 template with autoescape: every name, message and the campaign
    file are escaped.
    """
    man = results.manifest
    traj = results.trajectories()
    verdict, _ = _verdict(results)
    sections = [
        ("verdict", "Empirical L2 gains against the certified γ",
         [*verdict, _gain_histogram(results)]),
        ("metrics", "Metrics per controller", [*_metric_section(results), *_paired(results)]),
        ("envelopes", "Envelopes over all runs", [_envelopes(results, traj)]),
        ("worst-runs", "Worst runs", _worst_runs(results, traj)),
        ("worst-case", "Worst-case search", _worst_case_section(results)),
    ]
    return _ENV.from_string(_TEMPLATE).render(
        title=f"Campaign {man['name']}", css=Markup(_CSS),
        settings=man["settings"], controllers=list(results.controllers),
        design_source=str(results.design.get("source", "?")),
        fingerprint=str(man["fingerprint"])[:16], sections=sections,
        campaign_text=str(man.get("text", "")))


def write_campaign_report(results: CampaignResults, path: str | Path) -> Path:
    """Write :func:`campaign_report_html` to ``path`` (atomically); returns the path."""
    p = Path(path)
    atomic_write_text(p, campaign_report_html(results))
    return p
