"""One BLAS thread while the sampled-data computations run (issue 20).

Their linear algebra is on small matrices (the ZOH ``expm`` of stacks of 5 × 5 blocks, the
LMIs of sizes 3 to 17, Clarabel's per-cone LAPACK calls), where a second OpenBLAS thread has
nothing to share, and with the other core busy each call that wakes it waits for it to be
scheduled. Measured on the 2-core machine loaded by another job: one
:func:`~adaptive_hinf.synthesis.sampled_data.frozen_sampled_check` (scipy's batched ``expm``,
scipy's OpenBLAS) took 0.03-0.7 s with two threads against 4-7 ms with one, and the published
gains' ``certify_max_sample_time`` 34.0 s against 19.4 s, the same answers bit for bit
(docs/performance.md, "Sampled data").

:func:`single_blas_thread` sets every loaded BLAS library to one thread for the call it
wraps (``threadpoolctl``) and restores the previous counts on return; nested calls are
harmless. The setting is process-wide while the call runs: BLAS work in another thread of
the process runs single-threaded meanwhile (slower, never different).
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from functools import lru_cache
from typing import ParamSpec, TypeVar

from threadpoolctl import ThreadpoolController

__all__ = ["single_blas_thread"]

_P = ParamSpec("_P")
_R = TypeVar("_R")


@lru_cache(maxsize=1)
def _controller() -> ThreadpoolController:
    """The BLAS libraries of the process (numpy's and scipy's, both loaded on import)."""
    return ThreadpoolController()


def single_blas_thread(fn: Callable[_P, _R]) -> Callable[_P, _R]:
    """``fn`` run with one BLAS thread (module docstring)."""

    @functools.wraps(fn)
    def wrapper(*args: _P.args, **kwargs: _P.kwargs) -> _R:
        with _controller().limit(limits=1, user_api="blas"):
            return fn(*args, **kwargs)

    return wrapper
