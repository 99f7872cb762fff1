"""Scenarios, and the paper's Section IV scenario."""

from __future__ import annotations

import numpy as np
import pytest

from adaptive_hinf import ParameterError
from adaptive_hinf.simulation import Scenario
from adaptive_hinf.workflows import paper_scenario


def test_paper_scenario_has_the_published_numbers():
    # Oracle: Section IV: φ(0) = r(0) = 0, φ_d = 20, ζ1 = 5 on 3 <= t <= 4 s, 10 s,
    # Σ = diag(0.5, 0.3, 0.2), C = diag(4, 1, 1), D = [0; 0; 1].
    s = paper_scenario()
    assert s.t_final == 10.0
    np.testing.assert_array_equal(s.x0, [0.0, 0.0])
    np.testing.assert_array_equal(s.reference.sample([0.0, 5.0, 10.0])[:, 0], 20.0)
    np.testing.assert_array_equal(s.disturbance.sample([2.9, 3.0, 4.0, 4.1])[:, 0],
                                  [0.0, 5.0, 5.0, 0.0])
    assert s.theta is None
    np.testing.assert_array_equal(s.ellipsoid.sigma, np.diag([0.5, 0.3, 0.2]))
    np.testing.assert_array_equal(s.weights.C, np.diag([4.0, 1.0, 1.0]))
    np.testing.assert_array_equal(s.weights.D, [[0.0], [0.0], [1.0]])


def test_time_varying_paper_scenario_stays_in_the_ellipsoid():
    s = paper_scenario(time_varying=True)
    th = s.theta.sample(np.linspace(0, 10, 1001))
    r = np.linalg.norm(np.linalg.solve(s.ellipsoid.sigma, th.T), axis=0)
    assert np.all(r <= 0.9 + 1e-12) and np.max(r) > 0.5


def test_paper_scenario_rejects_two_thetas():
    with pytest.raises(ParameterError, match="either theta or time_varying"):
        paper_scenario(theta=[0.1, 0.0, 0.0], time_varying=True)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [({"t_final": 0.0}, "t_final must be > 0"), ({"weights": np.eye(3)}, "PerformanceWeights"),
     ({"ellipsoid": [0.5]}, "Ellipsoid")],
)
def test_bad_scenario(kwargs, message):
    kw = {"t_final": 1.0, "reference": [1.0]}
    kw.update(kwargs)
    with pytest.raises(ParameterError, match=message):
        Scenario(kw.pop("t_final"), kw.pop("reference"), **kw)
