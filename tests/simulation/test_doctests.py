"""The Examples sections of the simulation modules run (docs must not drift from code)."""

from __future__ import annotations

import doctest
import importlib

import pytest

MODULES = [
    "adaptive_hinf.simulation.metrics",
    "adaptive_hinf.simulation.plant",
    "adaptive_hinf.simulation.scenario",
    "adaptive_hinf.simulation.signals",
    "adaptive_hinf.simulation.simulator",
]


@pytest.mark.kernel  # runs the compiled simulation kernel (tests/conftest.py)
@pytest.mark.parametrize("name", MODULES)
def test_examples_run(name):
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0
