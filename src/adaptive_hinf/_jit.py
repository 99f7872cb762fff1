"""numba compilation on first use, shared by every compiled function of the package.

Nothing is imported or compiled at import: :func:`compile_once` builds a compiled object
the first time it is asked for, with numba's on-disk cache when a cache location is
writable and in memory otherwise (one warning per process, whichever function meets it
first), and gives ``None`` when numba is not installed or cannot compile it (the caller
then runs the plain Python or NumPy form). Every function is compiled with the same
floating-point options, :data:`JIT_OPTIONS`.

:func:`cached_on_disk` says, without compiling, whether numba's cache holds a compilation
of a function that this process can load: the back-ends' ``"auto"`` choice uses it to
avoid a compile that costs more than it saves, and :func:`compile_once` to tell the user
(through :mod:`logging`) when a compile does happen.
"""

from __future__ import annotations

import hashlib
import importlib.util
import logging
import threading
import warnings
from collections.abc import Callable
from typing import Any, TypeVar

__all__ = ["JIT_OPTIONS", "cached_on_disk", "compile_once", "have_numba", "is_built",
           "njit"]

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
_ON_DISK: dict[Callable[..., Any], bool] = {}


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


def cached_on_disk(py_func: Callable[..., Any]) -> bool:
    """Whether numba's on-disk cache holds a compilation of ``py_func`` this process can load.

    Reads the cache index numba itself would read (the directory its locators choose:
    ``NUMBA_CACHE_DIR`` when set, else ``__pycache__`` beside the source when writable,
    else the user-wide cache directory) and looks for an entry for the current source file,
    numba version, bytecode and CPU (numba's index key). Nothing is compiled; numba is
    imported. The answer is kept for the process (:func:`compile_once` sets it once it has
    compiled).

    Returns
    -------
    bool
        ``False`` without numba, without a writable cache location (a read-only install
        without ``NUMBA_CACHE_DIR``: numba then compiles in memory at every start), for a
        stale or foreign index, and whenever numba's cache layout is not the one expected
        (its index is private API): the caller then assumes a compile.
    """
    if py_func not in _ON_DISK:
        _ON_DISK[py_func] = have_numba() and _index_has_entry(py_func)
    return _ON_DISK[py_func]


def _index_has_entry(py_func: Callable[..., Any]) -> bool:
    try:
        from numba.core.caching import FunctionCache
        from numba.core.registry import cpu_target

        index = FunctionCache(py_func)._cache_file._load_index()
        if not index:
            return False
        magic = cpu_target.target_context.codegen().magic_tuple()
        code = hashlib.sha256(py_func.__code__.co_code).hexdigest()
        return any(key[1] == magic and key[2][0] == code for key in index)
    except Exception as err:  # no locator (RuntimeError), unreadable index, layout changed
        logger.debug("numba cache index of %s not readable (%s)", py_func.__qualname__, err)
        return False


def compile_once(key: str, build: Callable[[bool], T], what: str, *,
                 entry: Callable[..., Any] | None = None,
                 compile_seconds: float = 0.0) -> T | None:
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
    entry : callable, optional
        The Python function whose compilation ``build`` returns: when numba's cache holds
        none (:func:`cached_on_disk`), the user is told that a compile follows, at WARNING
        level when ``compile_seconds >= 5`` and at INFO otherwise.
    compile_seconds : float
        About how long the compile takes on an empty cache (CPU seconds on the 2-core
        machine, docs/performance.md), for the message.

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
            if entry is not None and not cached_on_disk(entry):
                _announce(what, compile_seconds)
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


def is_built(key: str) -> bool:
    """Whether :func:`compile_once` has built ``key`` in this process (``None`` included)."""
    return key in _BUILT


def _announce(what: str, seconds: float) -> None:
    level = logging.WARNING if seconds >= 5.0 else logging.INFO
    logger.log(level, "numba is compiling %s (not in its cache): about %.0f s of CPU, "
               "once while the cache stays (numba's cache directory, or NUMBA_CACHE_DIR)",
               what, max(seconds, 1.0))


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
