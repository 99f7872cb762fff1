"""The bisection of :func:`certify_max_sample_time` (issue 20, item 2).

Oracles: the bisection of the code before issue 20's change (the top ``h_max`` solved
first, the same midpoints), written out here and run on the same certified sets, and, on
the paper's published gains, the path solved to Clarabel's default tolerances 1e-8 against
the midpoints' 1e-6 (:data:`~adaptive_hinf.synthesis.sampled_data.BISECTION_SOLVER_DEFAULTS`):
the same ``h₁``, and γ_h within the tolerance stated there, away from the edge of
feasibility.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import pytest

import adaptive_hinf.synthesis.sampled_data as sd
from adaptive_hinf import certify_max_sample_time, certify_sampled
from adaptive_hinf.synthesis import SampledDataOptions, evaluate_variable_gains


@dataclass
class _Cert:
    """What the bisection reads of a :class:`SampledCertificate`."""

    success: bool
    sample_time: float
    info: dict[str, Any] = field(default_factory=dict)


H2 = 0.0171  # the stubbed min_unstable_sample_time


def _stub(monkeypatch, certified):
    """``certify_sampled`` replaced by ``certified(h)`` and ``min_unstable_sample_time`` by
    :data:`H2`; returns the list of calls ``(h, options)``."""
    calls: list[tuple[float, Any]] = []
    monkeypatch.setattr(sd, "min_unstable_sample_time", lambda design: H2)

    def fake(design, h, *, options=None):
        calls.append((h, options))
        return _Cert(success=bool(certified(h)), sample_time=h, info={"scaling_T": [1.0]})

    monkeypatch.setattr(sd, "certify_sampled", fake)
    return calls


def _old_bisection(certified, h_lo, h_hi, rtol):
    """The bisection before issue 20's change: ``h_min``, then ``h_max``, then midpoints;
    the returned sample time and the points solved."""
    solved = [h_lo]
    if not certified(h_lo):
        return h_lo, solved
    solved.append(h_hi)
    if certified(h_hi):
        return h_hi, solved
    lo, hi, best = h_lo, h_hi, h_lo
    while hi - lo > rtol * hi:
        mid = sd._bisection_point(lo, hi)
        solved.append(mid)
        if certified(mid):
            lo, best = mid, mid
        else:
            hi = mid
    return best, solved


@pytest.mark.parametrize("h1", [0.001, 0.0021, 0.004, 0.0123, 0.0156906, 0.0169, 0.0171, 0.5])
@pytest.mark.parametrize("rtol", [0.02, 0.05, 0.5])
@pytest.mark.parametrize("top", ["default h₂", "given"])
def test_same_answer_as_the_top_first_bisection(monkeypatch, h1, rtol, top):
    """On a certified set ``(0, h₁]`` (the bisection's assumption) the answer is the old
    order's. The default top h₂ is solved only when every midpoint passed (one SDP saved
    when one fails, never more SDPs); a given top is solved first, as before."""
    def certified(h):
        return h <= h1

    h_lo = 0.0021
    calls = _stub(monkeypatch, certified)
    got = certify_max_sample_time(object(), h_min=h_lo, rtol=rtol,
                                  h_max=None if top == "default h₂" else H2)
    want, old_solved = _old_bisection(certified, h_lo, H2, rtol)
    assert got.sample_time == want
    solved = [h for h, _ in calls]
    if top == "given":
        assert solved == old_solved
        return
    assert len(solved) <= 2 + sd._bisection_steps(h_lo, H2, rtol)  # the progress total
    if certified(h_lo) and not certified(H2):  # the expected case: one SDP fewer
        assert set(solved) <= set(old_solved)
        midpoints_failed = any(not certified(h) for h in solved[1:] if h != H2)
        assert (H2 in solved) == (not midpoints_failed)
        assert len(solved) == len(old_solved) - (1 if midpoints_failed else 0)
    # (h₂ certified: the midpoints are solved before it, the same answer)


def test_midpoints_get_the_bisection_tolerances_and_verdict_only_recentring(monkeypatch):
    calls = _stub(monkeypatch, lambda h: h <= 0.01)
    certify_max_sample_time(object(), h_min=0.005, rtol=0.1)
    (_, first), *inner = calls
    assert first is None  # h_min: the caller's options, as given
    assert inner
    for _, opts in inner:
        assert opts.solver_options == sd.BISECTION_SOLVER_DEFAULTS
        assert opts.solver_options["tol_gap_rel"] == 1e-6
        assert opts.recenter_passed is False and opts.diagnose is False
        assert opts.scaling == "balance"  # the coordinates that certified h_min


@pytest.mark.parametrize("given", [
    SampledDataOptions(solver_options={**sd.SAMPLED_SOLVER_DEFAULTS, "max_iter": 300}),
    SampledDataOptions(backend="cvxpy"),
])
def test_callers_solver_options_and_cvxpy_keep_their_own(monkeypatch, given):
    calls = _stub(monkeypatch, lambda h: h <= 0.01)
    certify_max_sample_time(object(), options=given, h_min=0.005, rtol=0.1)
    for _, opts in calls[1:]:
        assert opts.solver_options == given.solver_options


# ------------------------------------------------------------------ on the paper's problem
@pytest.fixture(scope="module")
def published(paper_problem, published_gains):
    aug, ell, w = paper_problem
    return evaluate_variable_gains(aug, ell, w, *published_gains)


@pytest.mark.slow  # two bisections of three sampled-data SDPs each
def test_looser_midpoints_keep_h1_and_gamma_within_the_stated_tolerance(published):
    """Bracket [10, 12.5] ms (certified at both ends, docs/results.md: 2.5405 at 100 Hz,
    2.5515 at 80 Hz): the midpoints at 1e-6 against the same path at 1e-8 (any
    ``solver_options`` other than the default keep their own tolerances). Same h₁; γ_h
    within 1e-3 relative (measured 1e-4 away from the edge of feasibility), and each side
    is a passed NumPy check at its own interval."""
    kw = {"h_min": 0.01, "h_max": 0.0125, "rtol": 0.1}
    loose = certify_max_sample_time(published, **kw)
    tight = certify_max_sample_time(published, options=SampledDataOptions(
        solver_options={**sd.SAMPLED_SOLVER_DEFAULTS, "max_iter": 201}), **kw)
    assert loose.success and tight.success
    assert loose.sample_time == tight.sample_time == 0.0125
    assert loose.gamma_certified == pytest.approx(tight.gamma_certified, rel=1e-3)
    assert loose.margin > 0 and tight.margin > 0


@pytest.mark.slow  # one sampled-data SDP at 100 Hz, and its recentring on one side
def test_recenter_passed_false_recentres_only_failed_answers(published, monkeypatch):
    """With the recentring forced (the margin declared unresolved without equilibration),
    ``recenter_passed=False`` keeps the minimum-γ answer that passed the check (the
    verdict cannot change: a passing answer is kept either way)."""
    monkeypatch.setattr(sd, "_margin_resolved_unequilibrated", lambda *a, **k: False)
    base = SampledDataOptions(diagnose=False)
    verdict = certify_sampled(published, 0.01, options=sd.replace(base,
                                                                   recenter_passed=False))
    assert verdict.success and "recentered" not in verdict.info
    both = certify_sampled(published, 0.01, options=base)
    assert both.success and both.info.get("recentered") is True
    # both are exact NumPy bounds for their own variables; the recentred point is raised
    # by recenter = 1e-3 in γ² but more interior, so its checked γ_h may be on either side
    # (measured: 2.54004 recentred, 2.54045 not)
    assert math.isclose(verdict.gamma_certified, both.gamma_certified, rel_tol=2e-3)
