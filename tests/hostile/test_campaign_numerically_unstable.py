"""A campaign whose ``dt`` is too coarse for the loop: counted apart, never a violation.

Issue 10, item 3: at ``dt = 0.1`` RK4 itself is unstable on the paper's loop (its fastest
mode λ ≈ -93 s⁻¹ gives |hλ| ≈ 9.3, beyond RK4's stability interval of 2.785), and the
campaign used to report "AN EMPIRICAL L2 GAIN EXCEEDS ITS CERTIFIED γ". Oracle: the exit
status is 0 (not 3, a finding), the summary counts every run as numerically unstable and
the HTML report says so without a contradiction banner.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from .conftest import TINY, run_cli, tiny_campaign


@pytest.mark.slow  # a campaign with its report through the CLI, in a subprocess
def test_coarse_dt_runs_are_numerically_unstable_not_violations(tmp_path: Path) -> None:
    text = TINY.format(seed=1).replace("dt = 1e-2", "dt = 0.1").replace("t_final = 0.5",
                                                                         "t_final = 2.0")
    path = tiny_campaign(tmp_path, text=text)
    out = tmp_path / "out"
    proc = run_cli("campaign", path, "--out", out, "--workers", "0", "--quiet")
    assert proc.returncode == 0, proc.stderr
    assert "EXCEEDS" not in proc.stdout + proc.stderr
    assert proc.stdout.count("4 runs numerically unstable (integration step too large for "
                             "the loop): not evidence against the certificate") == 2
    html = (out / "report.html").read_text(encoding="utf-8")
    assert "contradicts the certificate" not in html
    assert "no evidence (every run numerically unstable)" in html
