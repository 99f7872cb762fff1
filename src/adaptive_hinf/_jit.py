"""numba compilation on first use, shared by every compiled function of the package.

Nothing is imported or compiled at import: :func:`compile_once` builds a compiled object
the first time it is asked for, with numba's on-disk cache when a cache location is
writable and in memory otherwise (one warning per process, whichever function meets it
first), and gives ``None`` when numba is not installed or cannot compile it (the caller
then runs the plain Python or NumPy form). Every function is compiled with the same
floating-point options, :data:`JIT_OPTIONS`.
"""

from __future__ import annotations

import importlib.util
import logging
import threading
import warnings
from collections.abc import Callable
from typing import Any, TypeVar

__all__ = ["JIT_OPTIONS", "compile_once", "have_numba", "njit"]

logger = logging.getLogger(__name__)

#: IEEE arithmetic, no fast-math, NumPy's error model (a division by zero gives inf, not an
#: exception). With "reassoc"/"contract" LLVM may reorder or fuse differently for each
#: compiled specialisation (array layout, process), and a campaign's result must be bit for
#: bit the same whichever process or executor computes it.
JIT_OPTIONS: dict[str, Any] = {"error_model": "numpy", "fastmath": False}

T = TypeVar("T")

_LOCK = threading.RLock()
_BUILT: dict[str, Any] = {}
_STATE: dict[str, bool] = {}


def have_numba() -> bool:
    """Whether numba can be imported (nothing is imported or compiled)."""
    if "have" not in _STATE:
        try:
            _STATE["have"] = importlib.util.find_spec("numba") is not None
        except (ImportError, ValueError):  # a module entry of None (numba hidden)
            _STATE["have"] = False
    return _STATE["have"]


def njit(fn: Callable[..., Any], *, cache: bool, **options: Any) -> Any:
    """``numba.njit(fn)`` with :data:`JIT_OPTIONS`, ``cache`` and ``options``.

    Raises
    ------
    ImportError
        Without numba.
    RuntimeError
        With ``cache=True`` when numba finds no writable cache location.
    """
    import numba

    return numba.njit(cache=cache, **{**JIT_OPTIONS, **options})(fn)


def compile_once(key: str, build: Callable[[bool], T], what: str) -> T | None:
    """The object ``build(cache)`` compiles, built on the first call for ``key``.

    Parameters
    ----------
    key : str
        Names the compiled object; later calls return the same object.
    build : callable
        ``build(cache)`` compiles (``cache``: with numba's on-disk cache) and returns the
        compiled object; it raises RuntimeError when numba finds no writable cache.
    what : str
        What is compiled, for the messages.

    Returns
    -------
    object or None
        ``None`` without numba, or when numba cannot compile it (with a warning): the
        caller falls back on its Python form.
    """
    with _LOCK:
        if key in _BUILT:
            return _BUILT[key]
        built: T | None = None
        if have_numba():
            try:
                try:
                    built = build(True)
                except RuntimeError as err:  # "cannot cache function ...: no locator"
                    _warn_no_cache(err)
                    built = build(False)
                except ImportError:
                    raise
                except Exception as err:  # e.g. a cache file truncated by a killed process
                    logger.warning("numba could not load its cached %s (%s); compiling it "
                                   "in memory", what, err)
                    built = build(False)
            except Exception as err:
                msg = f"numba could not compile {what} ({err}); running it uncompiled"
                warnings.warn(msg, RuntimeWarning, stacklevel=3)
                logger.warning("%s", msg)
                built = None
        _BUILT[key] = built
        return built


def _warn_no_cache(err: Exception) -> None:
    if _STATE.get("warned_cache"):
        logger.info("numba cannot cache (%s); compiling in memory", err)
        return
    _STATE["warned_cache"] = True
    msg = (f"numba cannot cache its compiled code ({err}); it is compiled in memory at "
           "every start (read-only install?). Set NUMBA_CACHE_DIR to a writable directory "
           "to keep it")
    warnings.warn(msg, RuntimeWarning, stacklevel=4)
    logger.warning("%s", msg)
