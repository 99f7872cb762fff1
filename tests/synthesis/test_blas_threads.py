"""The one-BLAS-thread wrapper of the sampled-data entry points (issue 20).

Oracle: threadpoolctl's own report of each loaded BLAS library's thread count, read inside
and after a wrapped call (not the wrapper's code path).
"""

from __future__ import annotations

import pytest
from threadpoolctl import threadpool_info, threadpool_limits

from adaptive_hinf.synthesis import _blas_threads


def _blas_counts() -> dict[str, int]:
    return {d["filepath"]: d["num_threads"] for d in threadpool_info()
            if d["user_api"] == "blas"}


def test_one_thread_inside_and_restored_after() -> None:
    with threadpool_limits(limits=2, user_api="blas"):
        before = _blas_counts()
        if not before or max(before.values()) < 2:
            pytest.skip("no multi-threaded BLAS library loaded")
        seen: list[dict[str, int]] = []

        @_blas_threads.single_blas_thread
        def probe(x: int, *, y: int) -> int:
            seen.append(_blas_counts())
            return x + y

        assert probe(1, y=2) == 3
        assert seen == [dict.fromkeys(before, 1)]
        assert _blas_counts() == before


def test_restored_when_the_call_raises() -> None:
    with threadpool_limits(limits=2, user_api="blas"):
        before = _blas_counts()

        @_blas_threads.single_blas_thread
        def fails() -> None:
            raise ValueError("boom")

        with pytest.raises(ValueError, match="boom"):
            fails()
        assert _blas_counts() == before


def test_entry_points_are_wrapped() -> None:
    """The public sampled-data calls carry the wrapper (their own code is ``__wrapped__``)."""
    from adaptive_hinf.synthesis import sampled_data, sampled_design

    for fn in (sampled_data.certify_sampled, sampled_data.certify_max_sample_time,
               sampled_data.min_unstable_sample_time, sampled_data.frozen_sampled_check,
               sampled_data.law_frozen_check, sampled_data.continuous_limit_gamma,
               sampled_data.certified_gamma_curve, sampled_design.design_for_sample_time):
        assert hasattr(fn, "__wrapped__"), fn.__name__
