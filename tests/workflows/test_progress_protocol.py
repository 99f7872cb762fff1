"""One progress protocol for the workflows (issue 20 item 4): ``reproduce_paper``,
``adaptive_study`` and ``design_plant`` report to an ``adaptive_hinf._progress.Progress``
as the campaign and the sampled-data bisection do; the old ``progress(message)`` callable
still works for one release, with a DeprecationWarning.

Oracle: the sequence of calls a recorder sees, against the stages the job runs (each
stage one start, its steps, one finish; nothing left open).
"""

from __future__ import annotations

import logging

import pytest

from adaptive_hinf import ParameterError
from adaptive_hinf._progress import NullProgress, Progress, Stages, as_progress
from adaptive_hinf.plants import paper_yaw_ellipsoid, paper_yaw_system, paper_yaw_weights
from adaptive_hinf.synthesis import NominalHinfOptions
from adaptive_hinf.workflows import (
    AdaptiveStudySettings,
    PlantDesignSettings,
    ReproductionSettings,
    UncertaintyStructure,
    adaptive_study,
    design_plant,
    reproduce_paper,
)

SMALL_STUDY = AdaptiveStudySettings(
    alphas=(0.5, 1.0), structures=(UncertaintyStructure("input gain", (2,)),), n_constant=0,
    limit_alpha_max=2.0, limit_rtol=0.5, gain_bound=None)


class Recorder:
    def __init__(self) -> None:
        self.events: list[tuple] = []

    def start(self, *, total: int, done: int, label: str) -> None:
        self.events.append(("start", total, done, label))

    def advance(self, runs: int) -> None:
        self.events.append(("advance", runs))

    def finish(self) -> None:
        self.events.append(("finish",))


def _well_formed(events):
    """Each start is followed by advances and one finish before the next start."""
    open_ = False
    for e in events:
        if e[0] == "start":
            assert not open_, events
            open_ = True
        elif e[0] == "advance":
            assert open_, events
        else:
            assert open_, events
            open_ = False
    assert not open_, events


def test_the_study_reports_one_stage_per_structure(caplog):
    rec = Recorder()
    with caplog.at_level(logging.INFO, logger="adaptive_hinf.workflows.adaptive_study"):
        study = adaptive_study(settings=SMALL_STUDY, progress=rec)
    _well_formed(rec.events)
    assert rec.events[0][:3] == ("start", 2, 0) and "input gain" in rec.events[0][3]
    assert [e[0] for e in rec.events] == ["start", "advance", "advance", "finish"]
    assert len(study.rows) == 2
    assert sum("input gain α=" in r.getMessage() for r in caplog.records) == 2


def test_the_old_message_callable_is_deprecated_but_told_the_stages():
    said = []
    with pytest.warns(DeprecationWarning, match=r"adaptive_study\(progress=<a callable"):
        adaptive_study(settings=SMALL_STUDY, progress=said.append)
    assert len(said) == 1 and "input gain" in said[0]


@pytest.mark.kernel  # runs the compiled simulation kernel (tests/conftest.py)
def test_reproduce_reports_its_stages():
    rec = Recorder()
    rep = reproduce_paper(ReproductionSettings(nonlinear=False, identification=False,
                                               t_final=0.2, dt=0.01), progress=rec)
    assert rep.published.success
    _well_formed(rec.events)
    labels = [e[3] for e in rec.events if e[0] == "start"]
    assert labels[0].startswith("certifying the published gains")
    assert labels[1].startswith("Step 1") and labels[2].startswith("Step 2")
    assert sum(lab.startswith("simulating") for lab in labels) == 6  # 2 designs × 3
    assert all(e[1:3] == (1, 0) for e in rec.events if e[0] == "start")


def test_design_plant_reports_its_stages():
    rec = Recorder()
    settings = PlantDesignSettings(step1=NominalHinfOptions(suboptimality=0.05),
                                   compare=False)
    res = design_plant(paper_yaw_system(), paper_yaw_ellipsoid(), paper_yaw_weights(),
                       settings=settings, progress=rec)
    assert res.success, res.message
    _well_formed(rec.events)
    assert [e[3] for e in rec.events if e[0] == "start"] == [
        "Step 1: nominal H∞ gain K0", "Step 2: Theorem 1 on K0"]
    said = []
    with pytest.warns(DeprecationWarning, match=r"design_plant\(progress=<a callable"):
        design_plant(paper_yaw_system(), paper_yaw_ellipsoid(), paper_yaw_weights(),
                     settings=settings, progress=said.append)
    assert said == ["Step 1: nominal H∞ gain K0", "Step 2: Theorem 1 on K0"]


def test_as_progress():
    assert isinstance(as_progress(None, where="f"), NullProgress)
    rec = Recorder()
    assert as_progress(rec, where="f") is rec and isinstance(rec, Progress)
    with pytest.raises(ParameterError, match="start, advance and finish"):
        as_progress(3, where="f")


def test_stages_close_what_they_open():
    rec = Recorder()
    st = Stages(rec)
    st.close()  # nothing open: nothing reported
    st.next("a")
    st.next("b")
    st.close()
    st.close()
    assert rec.events == [("start", 1, 0, "a"), ("advance", 1), ("finish",),
                          ("start", 1, 0, "b"), ("advance", 1), ("finish",)]
