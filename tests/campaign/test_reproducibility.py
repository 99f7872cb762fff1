"""Same file and seed give identical results, whatever the chunking."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from adaptive_hinf.campaign import InProcessExecutor, load_campaign, load_results, run_campaign

from .conftest import SMALL_CAMPAIGN, write_campaign


def _same_metrics(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> None:
    for key in a:
        if key == "chunk":
            continue
        if a[key].dtype == object:
            assert list(a[key]) == list(b[key]), key
        else:  # bit-for-bit, NaN where NaN
            np.testing.assert_array_equal(a[key], b[key], err_msg=key)


@pytest.mark.kernel  # runs the compiled simulation kernel (tests/conftest.py)
def test_results_do_not_depend_on_the_chunk_size(tmp_path: Path, small_local_results) -> None:
    """Oracle: the same campaign with chunk_size 5 (fixture) and 3 (here), bit for bit."""
    spec = load_campaign(write_campaign(tmp_path, SMALL_CAMPAIGN.replace("chunk_size = 5",
                                                                         "chunk_size = 3")))
    assert spec.chunk_size == 3
    run_campaign(spec, tmp_path / "out", executor=InProcessExecutor())
    other = load_results(tmp_path / "out")
    assert other.complete and small_local_results.complete
    _same_metrics(small_local_results.metrics, other.metrics)
    ta, tb = small_local_results.trajectories(), other.trajectories()
    for key in ("run_index", "x", "u", "theta_hat", "theta", "reference", "disturbance"):
        np.testing.assert_array_equal(ta[key], tb[key], err_msg=key)


def test_every_run_once_and_theta_inside(small_local_results) -> None:
    r = small_local_results
    missing, dup = r.missing_or_duplicated()
    assert not missing and not dup
    assert len(r.metrics["run_index"]) == r.n_runs * len(r.controllers)
    assert np.all(r.metrics["theta_radius_max"] <= 1.0 + 1e-12)
    assert set(r.metrics["status"]) == {"success"}


def test_campaign_gains_within_the_certificate(small_local_results) -> None:
    """Oracle: Theorem 1 (and its fixed-gain reading) bounds every finite-horizon gain from
    zero initial state by the certified γ; RK4 at dt = 5e-3 is far more accurate than the
    margin (γ - max gain ≈ 0.1)."""
    r = small_local_results
    for name in r.controllers:
        gamma = r.certificates[name].gamma
        assert np.isfinite(gamma)
        assert np.nanmax(r.controller_metrics(name)["l2_gain"]) <= gamma


def test_rerun_of_a_finished_campaign_computes_nothing(small_local_results,
                                                       small_campaign_file: Path) -> None:
    spec = load_campaign(small_campaign_file)
    outcome = run_campaign(spec, small_local_results.out_dir, executor=InProcessExecutor())
    assert outcome.computed == () and outcome.resumed == spec.n_chunks


def test_a_different_campaign_in_the_same_directory_is_refused(
        tmp_path: Path, small_local_results) -> None:
    import pytest

    from adaptive_hinf import ParameterError

    spec = load_campaign(write_campaign(tmp_path, SMALL_CAMPAIGN.replace("seed = 7",
                                                                         "seed = 8")))
    with pytest.raises(ParameterError, match="different campaign"):
        run_campaign(spec, small_local_results.out_dir, executor=InProcessExecutor())
