"""Absurd sizes are refused at parse time, large ones by the estimate before any work
(issue 10, item 6, campaign part), and Dask never holds more than a few futures per worker."""

from __future__ import annotations

from pathlib import Path

import pytest

from adaptive_hinf import ParameterError

from .conftest import TINY, campaign_args, run_cli, tiny_campaign

BASE = TINY.format(seed=1)


@pytest.mark.parametrize(("old", "new", "key", "words"), [
    ("runs = 4", "runs = 1_000_000_000", "campaign.runs", "must be <="),
    ("dt = 1e-2", "dt = 1e-12", "campaign.dt", "must be >= 1e-06"),
    ("t_final = 0.5", "t_final = 1e6", "campaign.dt", "steps per run"),
    ("chunk_size = 1", "chunk_size = 10_000_000", "campaign.chunk_size", "must be <="),
    ("trajectory_samples = 11", "trajectory_samples = 1_000_000",
     "campaign.trajectory_samples", "<="),
    ("[worst_case]\nenabled = false", "[[theta]]\nfamily = \"switching\"\nrate = 1e9",
     "theta[0].rate", "more than one per step"),
    ("[worst_case]\nenabled = false", "[[theta]]\nfamily = \"sinusoid\"\n"
     "frequency = [1.0, 1e6]", "theta[0].frequency", "Nyquist"),
    ("[worst_case]\nenabled = false", "[[disturbance]]\nfamily = \"noise\"\nhold = 1e-5",
     "disturbance[0].hold", "shorter than the step"),
    ("enabled = false", "maxiter = 10_000_000", "worst_case.maxiter", "must be <="),
    ("enabled = false", "dt = 1e-12", "worst_case.dt", "must be >="),
])
def test_absurd_values_are_refused_at_parse_time(tmp_path: Path, old: str, new: str, key: str,
                                                 words: str) -> None:
    from adaptive_hinf.campaign import load_campaign

    assert old in BASE
    path = tiny_campaign(tmp_path, text=BASE.replace(old, new))
    with pytest.raises(ParameterError, match=words) as info:
        load_campaign(path)
    assert f"key {key!r}" in str(info.value)


def test_absurd_value_on_the_command_line(tmp_path: Path) -> None:
    path = tiny_campaign(tmp_path, text=BASE.replace("runs = 4", "runs = 1_000_000_000"))
    proc = run_cli(*campaign_args(path, tmp_path / "out"))
    assert proc.returncode == 2 and "'campaign.runs'" in proc.stderr, proc.stderr
    assert not (tmp_path / "out").exists()


def test_estimate_is_runs_times_steps_times_states(tmp_path: Path) -> None:
    """Oracle: the formulas of CampaignEstimate's docstring evaluated by hand for the tiny
    campaign (paper plant: n = 2, m = 1, N = 3, p = 1, l = 1; 2 controllers; 50 steps)."""
    from adaptive_hinf.campaign import estimate_campaign, load_campaign

    spec = load_campaign(tiny_campaign(tmp_path))
    assert spec.dimensions == (2, 1, 3, 1, 1)
    e = estimate_campaign(spec)
    steps = 0.5 / 1e-2
    assert e.run_steps == pytest.approx(4 * 2 * steps)
    assert e.chunk_bytes == pytest.approx(2 * 8 * 1 * (steps + 1) * (3 + 1 + 6 + 1 + 1))
    assert e.stored_bytes == pytest.approx(4 * 4 * 11 * (2 * (2 + 1 + 3) + 3 + 1 + 1))
    assert e.search_steps == 0.0
    assert e.problems() == []


def test_large_campaign_refused_with_numbers_unless_allowed(tmp_path: Path) -> None:
    from adaptive_hinf.campaign import estimate_campaign, load_campaign

    text = (BASE.replace("runs = 4", "runs = 50_000_000")
            .replace("t_final = 0.5", "t_final = 100.0")
            .replace("chunk_size = 1", "chunk_size = 50_000"))
    path = tiny_campaign(tmp_path, text=text)
    est = estimate_campaign(load_campaign(path))
    with pytest.raises(ParameterError, match="allow-large") as info:
        est.check()
    assert "GiB" in str(info.value) and "CPU-hours" in str(info.value)
    est.check(allow_large=True)
    proc = run_cli(*campaign_args(path, tmp_path / "out"))
    assert proc.returncode == 2 and "campaign too large" in proc.stderr, proc.stderr
    assert not (tmp_path / "out").exists()  # refused before anything was written


def test_dask_keeps_few_futures_in_flight() -> None:
    """200 tasks through a limit of 3: at each submit, at most 3 + 1 futures submitted and not
    yet handed to the caller (the executor submits the replacement of a finished future
    before yielding its result), and every result arrives exactly once."""
    distributed = pytest.importorskip("distributed")
    from adaptive_hinf.campaign import DaskExecutor

    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster, set_as_default=False) as client:
        ex = DaskExecutor(client, max_in_flight=3)
        state = {"submitted": 0, "read": 0, "peak": 0}
        real = client.submit

        def counting(*a: object, **k: object) -> object:
            state["submitted"] += 1
            state["peak"] = max(state["peak"], state["submitted"] - state["read"])
            return real(*a, **k)

        client.submit = counting  # type: ignore[method-assign]
        seen = []
        for r in ex.map_unordered(_square, [(i,) for i in range(200)]):
            state["read"] += 1
            seen.append(r)
    assert sorted(seen) == [i * i for i in range(200)]
    assert state["peak"] <= 3 + 1


def _square(x: int) -> int:
    return x * x
