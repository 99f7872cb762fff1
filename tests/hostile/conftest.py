"""Shared pieces of the hostile-input tests: a tiny campaign and a CLI driver.

The campaign is tiny on purpose (4 runs of 0.5 s at dt = 0.01, the published gains, no
worst-case search) so that races, kills and corruption can be tried many times.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

TINY = textwrap.dedent("""
    [campaign]
    name = "tiny"
    runs = 4
    seed = {seed}
    t_final = 0.5
    dt = 1e-2
    chunk_size = 1
    trajectory_samples = 11

    [design]
    source = "paper"
    gains = "published"

    [worst_case]
    enabled = false
    """)

#: Runs the package's CLI in a fresh interpreter (the tree under test is on PYTHONPATH).
CLI = [sys.executable, "-c", "import sys; from adaptive_hinf.cli import main; sys.exit(main())"]

IS_ROOT = hasattr(os, "geteuid") and os.geteuid() == 0


def tiny_campaign(directory: Path, *, seed: int = 1, text: str | None = None,
                  name: str = "tiny.toml") -> Path:
    """Write the tiny campaign (or ``text``) to ``directory/name``."""
    path = directory / name
    path.write_text(TINY.format(seed=seed) if text is None else text, encoding="utf-8")
    return path


def run_cli(*args: str | Path, timeout: float = 300, **kw: object
            ) -> subprocess.CompletedProcess[str]:
    """``adaptive-hinf ARGS`` in a subprocess; asserts that no traceback reached stderr."""
    proc = subprocess.run([*CLI, *map(str, args)], capture_output=True, text=True,
                          timeout=timeout, check=False, **kw)  # type: ignore[call-overload]
    assert "Traceback" not in proc.stderr, proc.stderr
    return proc


def one_line_error(proc: subprocess.CompletedProcess[str], code: int, *words: str) -> None:
    """Assert exit status ``code`` and exactly one ``error:`` line on stderr, holding
    each of ``words``."""
    assert proc.returncode == code, (proc.returncode, proc.stderr)
    errors = [ln for ln in proc.stderr.splitlines() if "error:" in ln]
    assert len(errors) == 1, proc.stderr
    for w in words:
        assert w in errors[0], errors[0]


def campaign_args(path: Path, out: Path, *extra: str) -> list[str]:
    """The arguments of a quick in-process campaign run."""
    return ["campaign", str(path), "--out", str(out), "--workers", "0", "--quiet",
            "--no-report", *extra]


@pytest.fixture(scope="session")
def reference_metrics(tmp_path_factory: pytest.TempPathFactory):
    """The tiny campaign's metrics for seeds 1 and 2, run once in this process (the oracle
    of every 'nothing lost, nothing mixed' check)."""
    from adaptive_hinf.campaign import InProcessExecutor, load_campaign, load_results, run_campaign

    refs = {}
    base = tmp_path_factory.mktemp("reference")
    for seed in (1, 2):
        spec = load_campaign(tiny_campaign(base, seed=seed, name=f"s{seed}.toml"))
        out = base / f"out{seed}"
        run_campaign(spec, out, executor=InProcessExecutor())
        refs[seed] = load_results(out).metrics
    return refs


def assert_same_metrics(got: dict, want: dict) -> None:
    """Bit-for-bit equality of two metrics tables (except the chunk column)."""
    import numpy as np

    assert set(got) == set(want)
    for key, values in want.items():
        if key == "chunk":
            continue
        if values.dtype == object:
            assert list(values) == list(got[key]), key
        else:
            np.testing.assert_array_equal(values, got[key], err_msg=key)
