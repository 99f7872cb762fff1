r"""Export a :class:`~adaptive_hinf.control.SampledController` as dependency-free C99 code."""

from __future__ import annotations

import keyword
import os
import re
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import get_args

from .._atomic import atomic_write_text
from .._exceptions import ParameterError
from .._validation import as_positive_scalar
from ..control import SampledController
from ._render_c import HeaderFacts, Precision, render_header, render_source
from ._spec import controller_spec

__all__ = ["ExportResult", "UncertifiedSampleTimeWarning", "export_c"]

PRECISIONS: tuple[str, ...] = get_args(Precision)

_IDENTIFIER = re.compile(r"[A-Za-z][A-Za-z0-9_]*\Z")
_C_KEYWORDS = frozenset("""
    auto break case char const continue default do double else enum extern float for goto
    if inline int long register restrict return short signed sizeof static struct switch
    typedef union unsigned void volatile while _Bool _Complex _Imaginary
    """.split())
# A file named like a standard header would shadow it for `#include <...>` under -I.
_STANDARD_HEADERS = frozenset("""
    assert complex ctype errno fenv float inttypes iso646 limits locale math setjmp signal
    stdarg stdbool stddef stdint stdio stdlib string tgmath time wchar wctype
    """.split())
_MAX_NAME = 31  # C99 5.2.4.1: 31 significant initial characters of an external identifier


class UncertifiedSampleTimeWarning(UserWarning):
    """The controller's sample time exceeds the certified sampled-data limit."""


@dataclass(frozen=True)
class ExportResult:
    """What :func:`export_c` wrote.

    Attributes
    ----------
    header, source : pathlib.Path
        ``<out_dir>/<name>.h`` and ``<out_dir>/<name>.c``.
    name : str
        The C prefix of every public symbol (``<name>_state``, ``<name>_init``,
        ``<name>_step``, ``<name>_applied_input``).
    precision : {"double", "float"}
    law : {"adaptive", "fixed"}
    n_states, n_outputs, n_inputs, n_params : int
        ``n``, ``p``, ``m`` and ``N`` (``N = 0`` for a fixed gain).
    sample_time : float
        ``T_s`` the code is written for.
    certified_sample_interval : float or None
        The sampled-data limit given to :func:`export_c`.
    certified : bool or None
        ``T_s <= certified_sample_interval``; ``None`` when no limit was given.
    needs_libm : bool
        Whether the code calls ``sqrt``/``sqrtf`` (the adaptive law does): link with
        ``-lm`` where the C library keeps it apart.
    """

    header: Path
    source: Path
    name: str
    precision: str
    law: str
    n_states: int
    n_outputs: int
    n_inputs: int
    n_params: int
    sample_time: float
    certified_sample_interval: float | None
    certified: bool | None
    needs_libm: bool

    @property
    def build_command(self) -> str:
        """A command that compiles the controller into an object file (GCC or clang)."""
        return f"cc -std=c99 -O2 -Wall -Wextra -pedantic -c {self.source.name}"


def check_c_identifier(name: object) -> str:
    """Validate the prefix of the generated symbols and files (``ParameterError``)."""
    if not isinstance(name, str) or not _IDENTIFIER.match(name):
        raise ParameterError(
            f"name must be a C identifier (a letter, then letters, digits or '_'); got "
            f"{name!r}")
    if len(name) > _MAX_NAME:
        raise ParameterError(f"name must have at most {_MAX_NAME} characters (C99 external "
                             f"identifiers); got {len(name)}")
    if name in _C_KEYWORDS or keyword.iskeyword(name):
        raise ParameterError(f"name must not be a C keyword; got {name!r}")
    if name.lower() in _STANDARD_HEADERS:
        raise ParameterError(f"name {name!r} would make {name}.h shadow the standard header "
                             f"<{name}.h>; choose another")
    return name


def _certificate_line(ts: float, limit: float | None) -> tuple[str, bool | None]:
    if limit is None:
        return ("Sampled-data: NO sampled-data certificate was given; gamma is that of the "
                "continuous-time loop and does not cover a sampled implementation "
                "(see certify_sampled/max_sample_interval, docs/deployment.md).", None)
    if ts <= limit:
        return (f"Sampled-data: CERTIFIED for sample intervals up to h = {limit!r} s "
                f"(T_s = {ts!r} s is within it).", True)
    return (f"NOT CERTIFIED for the sample time T_s = {ts!r} s: the certified limit is "
            f"{limit!r} s.", False)


def export_c(
    controller: SampledController,
    out_dir: str | os.PathLike[str],
    *,
    name: str = "ahinf",
    precision: Precision = "double",
    certified_sample_interval: float | None = None,
    gamma: float | None = None,
    design_source: str = "a SampledController built in Python",
) -> ExportResult:
    r"""Write a dependency-free C99 implementation of ``controller.step``.

    The generated ``<name>.h`` declares a state struct ``<name>_state``,
    ``<name>_init(state*)``, ``<name>_step(state*, const real x[n], const real r[p],
    real u[m])`` (returns ``<NAME>_OK`` or ``<NAME>_ERR_NONFINITE``) and
    ``<name>_applied_input``; ``<name>.c`` computes what
    :meth:`~adaptive_hinf.control.SampledController.step` computes, in the same order:
    the tracking error ``e = r_d - C1 x`` (eq 10), the integral (forward Euler or
    trapezoid), law (17) with its hold rule (and the boundary layer if configured),
    ``u = K(θ̂) x̄`` with ``K(θ̂) = K0 + Σ θ̂_i K_i`` (eqs 12-13), the trims, the actuator
    model (position and rate limits) and anti-windup. No dynamic memory; no header beyond
    ``<float.h>`` and ``<math.h>`` (for ``sqrt`` only, and only for the adaptive law).
    Every matrix is a ``static const`` array of literals that read back exactly.

    Parameters
    ----------
    controller : SampledController
        With an :class:`~adaptive_hinf.control.AdaptiveLaw` or a
        :class:`~adaptive_hinf.control.FixedGainLaw`.
    out_dir : path-like
        Directory to write into (created if missing; must not be a file).
    name : str, optional
        A C identifier: the prefix of every symbol and the file names. Default ``"ahinf"``.
    precision : {"double", "float"}, optional
        The ``typedef`` of ``<name>_real``. Default ``"double"``.
    certified_sample_interval : float, optional
        The longest sample interval a sampled-data certificate covers (for example from
        ``max_sample_interval``). Written into the header comment; when it is smaller than
        ``controller.sample_time`` the header says ``NOT CERTIFIED`` and an
        :class:`UncertifiedSampleTimeWarning` is issued.
    gamma : float, optional
        The design's certified level γ, for the header comment.
    design_source : str, optional
        Where the design came from, for the header comment.

    Returns
    -------
    ExportResult

    Raises
    ------
    ParameterError
        If ``controller`` cannot be exported (the message lists the supported laws), its
        sample time is not positive and finite, ``name`` is not a usable C identifier,
        ``precision`` is unknown, ``out_dir`` is an existing file, or a constant
        overflows ``float``.
    NonFiniteError
        If ``certified_sample_interval`` or ``gamma`` is NaN or infinite.

    Notes
    -----
    Agreement with the Python step (tests/codegen): ``double`` to ``1e-12`` absolute plus
    relative, ``float`` to ``1e-5`` relative; docs/c-export.md gives the measured
    figures. Agreement assumes IEEE-754 arithmetic without fused multiply-add contraction
    and without ``-ffast-math`` (which would also break the finiteness check).

    Examples
    --------
    >>> import tempfile
    >>> from adaptive_hinf.control import FixedGainLaw, SampledController
    >>> ctrl = SampledController(FixedGainLaw([[1.0, -2.0, -0.5]]), 0.01, C1=[[1.0, 0.0]])
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     res = export_c(ctrl, tmp, name="pid")
    >>> res.header.name, res.source.name, res.needs_libm
    ('pid.h', 'pid.c', False)
    """
    from .. import __version__

    spec = controller_spec(controller)
    ts = as_positive_scalar(spec.sample_time, "sample_time")
    check_c_identifier(name)
    if precision not in PRECISIONS:
        raise ParameterError(f"precision must be one of {PRECISIONS}; got {precision!r}")
    limit = (None if certified_sample_interval is None
             else as_positive_scalar(certified_sample_interval, "certified_sample_interval"))
    level = None if gamma is None else as_positive_scalar(gamma, "gamma")
    folder = Path(out_dir)
    if folder.exists() and not folder.is_dir():
        raise ParameterError(f"out_dir {str(folder)!r} exists and is not a directory")
    line, certified = _certificate_line(ts, limit)
    if certified is False:
        warnings.warn(f"the exported controller is {line} Choose a sample time at most the "
                      "limit, or a design certified for this rate.",
                      UncertifiedSampleTimeWarning, stacklevel=2)
    facts = HeaderFacts(version=__version__, source=str(design_source), gamma=level,
                        certificate_line=line)
    header_text = render_header(spec, name, precision, facts)
    source_text = render_source(spec, name, precision, facts)
    folder.mkdir(parents=True, exist_ok=True)
    header = atomic_write_text(folder / f"{name}.h", header_text)
    source = atomic_write_text(folder / f"{name}.c", source_text)
    return ExportResult(
        header=header, source=source, name=name, precision=precision, law=spec.law,
        n_states=spec.n, n_outputs=spec.p, n_inputs=spec.m, n_params=spec.n_params,
        sample_time=ts, certified_sample_interval=limit, certified=certified,
        needs_libm=spec.law == "adaptive")
