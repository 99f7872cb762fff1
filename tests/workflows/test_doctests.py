"""The Examples sections of the workflow modules and the design file run."""

from __future__ import annotations

import doctest
import importlib

import pytest

MODULES = [
    "adaptive_hinf.workflows.paper_scenario",
    "adaptive_hinf.synthesis.design_file",
]


@pytest.mark.parametrize("name", MODULES)
def test_examples_run(name):
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0
