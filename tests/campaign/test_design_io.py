"""The campaign's design goes through the one design file (synthesis/design_file.py)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from adaptive_hinf import ParameterError, load_design, save_design
from adaptive_hinf.campaign import CampaignDesign
from adaptive_hinf.workflows import paper_design


@pytest.fixture(scope="module")
def design():
    return CampaignDesign.from_design(paper_design(), source="paper")


def test_round_trip_is_exact(design, tmp_path: Path) -> None:
    """Oracle: bit equality (``repr`` floats)."""
    save_design(design, tmp_path / "d.json")
    back = CampaignDesign.from_design(load_design(tmp_path / "d.json"))
    for name in ("K0", "K", "P"):
        np.testing.assert_array_equal(getattr(back, name), getattr(design, name))
    np.testing.assert_array_equal(back.system.A, design.system.A)
    np.testing.assert_array_equal(back.weights.Gamma, design.weights.Gamma)
    assert back.gamma == design.gamma and back.source == "paper"


def test_a_design_that_is_not_optimal_is_refused(design, tmp_path: Path) -> None:
    path = save_design(design, tmp_path / "design.json")
    data = json.loads(path.read_text())
    data["status"] = "infeasible"
    path.write_text(json.dumps(data))
    with pytest.raises(ParameterError, match="status 'infeasible'"):
        CampaignDesign.from_design(load_design(path))
