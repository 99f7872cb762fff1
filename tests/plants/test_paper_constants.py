"""The one table of the paper's numbers (plants/paper_constants.py) and what is built from it.

Oracle: the numbers as printed in Section IV of Zhao & Han (typed here from the paper, see
/work/shared/paper/NOTES.md item 7 and eq 22), compared exactly: the models must be built
from the table without any arithmetic that changes a printed value.
"""

from __future__ import annotations

import numpy as np
import pytest

from adaptive_hinf.plants import (
    PAPER_GAINS,
    PAPER_RELATIVE_BOUNDS,
    PAPER_YAW_K,
    PAPER_YAW_TRIM,
    paper_gains,
    paper_identified_yaw_model,
    paper_trim,
    paper_yaw_ellipsoid,
    paper_yaw_system,
    paper_yaw_weights,
    yaw_uncertain_system,
)
from adaptive_hinf.workflows import paper_scenario


def test_linear_model_is_the_printed_one() -> None:
    s = paper_yaw_system()
    np.testing.assert_array_equal(s.A0, [[0.0, 1.0], [-3.33, -1.38]])
    np.testing.assert_array_equal(s.A, [[[0, 0], [-3.33, 0]], [[0, 0], [0, -1.38]],
                                        [[0, 0], [0, 0]]])
    np.testing.assert_array_equal(s.B0, [[0.0], [72.32]])
    np.testing.assert_array_equal(s.B[2], [[0.0], [72.32]])
    np.testing.assert_array_equal(s.Bw0, [[0.0], [1.0]])
    np.testing.assert_array_equal(paper_yaw_ellipsoid().sigma, np.diag([0.5, 0.3, 0.2]))
    w = paper_yaw_weights()
    np.testing.assert_array_equal(w.C, np.diag([4.0, 1.0, 1.0]))
    np.testing.assert_array_equal(w.D, [[0.0], [0.0], [1.0]])
    # one structure: the identified-Σ model at the printed nominal is the printed model
    other = yaw_uncertain_system(-3.33, -1.38, 72.32)
    for name in ("A0", "A", "B0", "B", "Bw0", "Bw", "C1"):
        np.testing.assert_array_equal(getattr(other, name), getattr(s, name))


def test_gains_and_eq22() -> None:
    k0, k = paper_gains()
    np.testing.assert_array_equal(k0, [[39.18, -22.72, -1.29]])
    np.testing.assert_array_equal(k[:, 0, :], [[0.56, -0.31, -0.02], [-0.88, 0.54, 0.03],
                                               [-6.46, 3.75, 0.20]])
    assert PAPER_GAINS["K0"] == (39.18, -22.72, -1.29)
    m = paper_identified_yaw_model()
    assert (m.k1, m.k2, m.k3, m.k4, m.k5, m.omega) == (*PAPER_YAW_K[:5], 1200.0)
    assert PAPER_YAW_K == (-1.38, 63.09, 11.65, -0.14, -3.33)
    assert dict(PAPER_RELATIVE_BOUNDS) == {"k5": 0.5, "k1": 0.3, "gain": 0.2}


def test_trim_reading_gives_the_printed_input_gain() -> None:
    """Oracle: 2 k3 θ_tr0 + k2 + k4 Ω = 72.32 (eq 22 linearised, docs/paper-errata.md)."""
    _, k2, k3, k4, _ = PAPER_YAW_K
    assert 2 * k3 * PAPER_YAW_TRIM + k2 + k4 * 1200.0 == pytest.approx(72.32, rel=1e-12)
    assert float(paper_trim().u[0]) == pytest.approx(PAPER_YAW_TRIM, rel=1e-12)


def test_scenario_of_section_iv() -> None:
    s = paper_scenario()
    assert s.t_final == 10.0
    np.testing.assert_array_equal(s.x0, [0.0, 0.0])
    assert float(s.reference(0.0)[0]) == 20.0 and float(s.reference(9.9)[0]) == 20.0
    assert [float(s.disturbance(t)[0]) for t in (2.99, 3.0, 3.5, 4.0, 4.01)] == \
        [0.0, 5.0, 5.0, 5.0, 0.0]
