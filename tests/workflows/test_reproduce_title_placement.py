"""The reproduction's figures with titles placed at the top of their axes (``axes.titley``).

Oracle: matplotlib's automatic title placement on the same figures; every PNG must be byte
for byte the same (the fixed placement only skips the search).
"""

from __future__ import annotations

import matplotlib
import pytest

from adaptive_hinf.report import paper_plots
from adaptive_hinf.workflows import ReproductionSettings, reproduce_paper

pytestmark = pytest.mark.slow


def test_fixed_title_placement_draws_the_same_pngs(tmp_path, monkeypatch):
    rep = reproduce_paper(ReproductionSettings(t_final=3.0, identification=False))
    fixed = paper_plots.plot_reproduction(rep, tmp_path / "fixed")
    # the automatic placement: the same drawing without the rc setting
    monkeypatch.setattr(matplotlib, "rc_context", lambda rc: _NoContext())
    auto = paper_plots.plot_reproduction(rep, tmp_path / "auto")
    pngs = [(p, q) for k in fixed for p, q in zip(fixed[k], auto[k], strict=True)
            if p.suffix == ".png"]
    assert len(pngs) >= 15
    for p, q in pngs:
        assert p.read_bytes() == q.read_bytes(), p.name


class _NoContext:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False
