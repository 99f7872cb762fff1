"""Fixtures of the campaign tests: a small campaign file and its results."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

#: A small campaign: every θ family, three disturbance families, two reference families,
#: a coarse step so that the whole folder stays fast.
SMALL_CAMPAIGN = textwrap.dedent("""
    [campaign]
    name = "small"
    runs = 12
    seed = 7
    t_final = 3.0
    dt = 5e-3
    chunk_size = 5
    trajectory_samples = 61

    [design]
    source = "paper"

    [[controllers]]
    name = "nominal"
    kind = "nominal"

    [[controllers]]
    name = "adaptive"
    kind = "adaptive"

    [[theta]]
    family = "constant"
    sampling = "corners"

    [[theta]]
    family = "sinusoid"

    [[theta]]
    family = "switching"
    rate = 3.0

    [[theta]]
    family = "drift"

    [[disturbance]]
    family = "pulse"
    amplitude = [-8.0, 8.0]
    start = [0.5, 2.0]
    width = [0.2, 1.0]

    [[disturbance]]
    family = "noise"
    std = 2.0
    hold = 0.2

    [[disturbance]]
    family = "none"

    [[reference]]
    family = "step"
    amplitude = [5.0, 30.0]

    [[reference]]
    family = "staircase"
    amplitude = [0.0, 20.0]
    hold = 1.0

    [worst_case]
    t_final = 3.0
    dt = 5e-3
    segments = 3
    disturbance_segments = 3
    reference_segments = 2
    maxiter = 2
    popsize = 2
    """)


def write_campaign(directory: Path, text: str = SMALL_CAMPAIGN, name: str = "small.toml"
                   ) -> Path:
    path = directory / name
    path.write_text(text, encoding="utf-8")
    return path


@pytest.fixture(scope="session")
def small_campaign_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_campaign(tmp_path_factory.mktemp("campaign-file"))


@pytest.fixture(scope="session")
def small_local_results(small_campaign_file: Path, tmp_path_factory: pytest.TempPathFactory):
    """The small campaign run in this process (no Dask), with its worst-case search."""
    from adaptive_hinf.campaign import (
        InProcessExecutor,
        load_campaign,
        load_results,
        run_campaign,
        run_worst_cases,
    )

    spec = load_campaign(small_campaign_file)
    out = tmp_path_factory.mktemp("small-local") / "out"
    run_campaign(spec, out, executor=InProcessExecutor())
    run_worst_cases(spec, out, executor=InProcessExecutor())
    return load_results(out)


#: Names a hostile user could give controllers or a campaign (an HTML payload each).
HOSTILE_NAMES = ("<img\fsrc=x\fonerror=alert(1)>", "\"'><script>alert(2)</script>")


def renamed_results(results, names: tuple[str, ...] = HOSTILE_NAMES):
    """``results`` with its controllers and campaign renamed to ``names`` (as a library
    user may build them, past the file parser's name check)."""
    import dataclasses

    import numpy as np

    old = results.controllers
    mapping = dict(zip(old, names, strict=True))
    manifest = dict(results.manifest)
    manifest["name"] = names[-1]
    manifest["text"] = "name = " + names[0]
    settings = dict(manifest["settings"])
    settings["controllers"] = [{**c, "name": mapping[c["name"]]}
                               for c in settings["controllers"]]
    manifest["settings"] = settings
    metrics = dict(results.metrics)
    metrics["controller"] = np.array([mapping[str(c)] for c in metrics["controller"]],
                                     dtype=object)
    return dataclasses.replace(
        results, manifest=manifest, metrics=metrics,
        certificates={mapping[k]: v for k, v in results.certificates.items()},
        worst_cases={mapping[k]: v for k, v in results.worst_cases.items()},
        design={**results.design, "source": names[0]})
