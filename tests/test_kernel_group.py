"""The tests marked ``kernel`` share one pytest-xdist worker (tests/conftest.py).

With ``-n 2`` each worker used to compile the simulation kernel itself on an empty numba
cache (about 55 s of CPU each, docs/contributing.md); grouped, one worker compiles it.
Oracle: the worker names pytest-xdist prints with ``-v``.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_load_becomes_loadgroup_and_workers_are_told() -> None:
    from tests import conftest

    config = SimpleNamespace(option=SimpleNamespace(dist="load"))
    conftest.pytest_configure(config)
    assert config.option.dist == "loadgroup"
    node = SimpleNamespace(config=config, workerinput={})
    conftest.pytest_configure_node(node)
    worker = SimpleNamespace(option=SimpleNamespace(dist="no"), workerinput=node.workerinput)
    conftest.pytest_configure(worker)
    assert worker.option.loadgroup is True
    other = SimpleNamespace(option=SimpleNamespace(dist="worksteal"))
    conftest.pytest_configure(other)
    assert other.option.dist == "worksteal"


@pytest.mark.slow  # two xdist workers started (and the kernel loaded from numba's cache)
def test_marked_tests_run_on_one_worker() -> None:
    pytest.importorskip("xdist")
    out = subprocess.run(
        [sys.executable, "-m", "pytest", "-n", "2", "-v", "-p", "no:cacheprovider",
         "-m", "", "tests/campaign/test_worst_case.py", "tests/models/test_models.py"],
        cwd=ROOT, capture_output=True, text=True, timeout=900, check=False)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    workers: dict[str, set[str]] = {"worst_case": set(), "models": set()}
    for m in re.finditer(r"\[(gw\d+)\].*?PASSED tests/\w+/test_(worst_case|models)\.py",
                         out.stdout):
        workers[m.group(2)].add(m.group(1))
    assert workers["models"], out.stdout[-3000:]  # the pattern reads xdist's lines
    assert len(workers["worst_case"]) == 1, workers  # the group: one worker
