"""The README's library example runs as printed.

Extracts every ```python block of README.md and executes it in a fresh namespace; the
blocks' own prints state what they claim (the certified bound holds, tracking), and the
assertions here check those claims on the namespace the block leaves behind.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

README = Path(__file__).resolve().parents[2] / "README.md"


def _python_blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), flags=re.S)


def test_readme_keeps_its_two_commands():
    """The two commands on a fresh machine stay exactly as they are."""
    text = README.read_text(encoding="utf-8")
    assert ("python3 -m pip install '.[all]' && adaptive-hinf reproduce --out results"
            in text)
    assert "python3 -m pip install -e '.[test]' && python3 -m pytest -q -n 2" in text


@pytest.mark.kernel  # runs the compiled simulation kernel (tests/conftest.py)
def test_readme_library_example_runs(capsys):
    """Oracles: the design's own certificate (status, γ bound on the simulated L2 gain),
    integral action (y → r = 1 at 10 s, to 1e-2) and the margin table's presence."""
    pytest.importorskip("control")
    blocks = _python_blocks()
    assert blocks, "README.md has no python block"
    namespace: dict[str, object] = {}
    for block in blocks:
        exec(compile(block, str(README), "exec"), namespace)
    out = capsys.readouterr().out
    design = namespace["design"]
    assert design.success  # type: ignore[attr-defined]
    y = np.asarray(namespace["y"])
    assert abs(float(y[-1]) - 1.0) < 1e-2
    assert "OPTIMAL" in out and out.rstrip().endswith("True")
    assert "disk margin" in out and "phase margin" in out
    assert np.isfinite(namespace["worst"].gain)  # type: ignore[attr-defined]
