"""The quick start (docs/quickstart.md) runs as printed.

Every ```python block of the page is executed, in order, in one namespace and in a temporary
working directory; the ``adaptive-hinf export`` command of its bash blocks is then run through
the CLI's ``main`` on the design file the blocks wrote. Oracles: the design's own certificate
(success, the simulated L2 gain below the certified γ), integral action (y(10 s) within 2e-2
of the step r = 1, with the disturbance pulse and θ(t) moving inside Δ), the design file
loading back with the same γ (to 1e-12 relative) and the exported C files existing.
"""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import numpy as np
import pytest

import adaptive_hinf as ah
from adaptive_hinf.cli import main

PAGE = Path(__file__).resolve().parents[2] / "docs" / "quickstart.md"


def _blocks(language: str) -> list[str]:
    return re.findall(rf"```{language}\n(.*?)```", PAGE.read_text(encoding="utf-8"), flags=re.S)


def test_quickstart_keeps_the_readme_commands() -> None:
    text = PAGE.read_text(encoding="utf-8")
    assert "python3 -m pip install '.[all]' && adaptive-hinf reproduce --out results" in text
    assert "python3 -m pip install -e '.[test]' && python3 -m pytest -q" in text


@pytest.mark.kernel  # runs the compiled simulation kernel (tests/conftest.py)
def test_quickstart_runs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                         capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.chdir(tmp_path)
    blocks = _blocks("python")
    assert len(blocks) >= 4, "the quick start lost its python blocks"
    namespace: dict[str, object] = {}
    for block in blocks:
        exec(compile(block, str(PAGE), "exec"), namespace)
    out = capsys.readouterr().out
    design = namespace["design"]
    result = namespace["result"]
    assert design.success  # type: ignore[attr-defined]
    assert "DesignStatus.OPTIMAL True" in out
    assert out.rstrip().endswith("True")
    assert result.metrics.l2_gain <= design.gamma  # type: ignore[attr-defined]
    assert abs(float(np.asarray(result.y)[-1, 0]) - 1.0) < 2e-2  # type: ignore[attr-defined]

    loaded = ah.load_design("my_design.json")
    assert loaded.gamma == pytest.approx(design.gamma, rel=1e-12)  # type: ignore[attr-defined]

    commands = [line for block in _blocks("bash") for line in block.splitlines()
                if line.startswith("adaptive-hinf export")]
    assert len(commands) == 1
    argv = shlex.split(commands[0].split("#")[0])[1:]
    assert main(argv) == 0
    assert sorted(p.name for p in (tmp_path / "c").iterdir()) == ["ahinf.c", "ahinf.h"]
