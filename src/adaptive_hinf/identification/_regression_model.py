"""A linear-in-parameters regression the user writes: ``y_k = φ_kᵀϑ + e_k``, ``|e_k| <= γ``.

The output and every regressor are named signals (columns of a table or fields of a log)
taken at a lag: ``"r[k-1]"`` is ``r`` one sample before the output sample, ``"u[k-2]"`` an
input delayed by one more sample, ``"1"`` a constant (bias) term, ``"u[k-1]^2"`` a power,
``"u[k-1]*w[k-1]"`` a product. Known terms (offsets) are subtracted from the output with a
given coefficient. A yaw-rate model with a bias and a one-sample input delay,
``r[k+1] = a r[k] + b u[k-1] + c``, is written (shifting the index by one)::

    RegressionModel.parse("r", ["r[k-1]", "u[k-2]", "1"], names=["a", "b", "c"])

``form="continuous"`` identifies ``x' = φᵀϑ`` through the forward-Euler difference
``(x_{k+1} − x_k)/h`` with the regressors at ``k``; the truncation error that adds,
``h max|x''| / 2``, is estimated from the data's second differences around each step,
times 1.5 (an estimate, not a guarantee), and returned with the regression so that it
can be added to ``γ``.

The regression of eq (22) is one instance: its derived signals (``h θ``, ``h θ²``,
``Δφ``, ``h φ̄``, ``Δr``) are columns, the model their names at lag 0
(:func:`adaptive_hinf.plants.yaw_regression` builds the same matrix; a test checks it).
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike

from .._exceptions import DimensionError, NonFiniteError, ParameterError
from .._validation import FloatArray

__all__ = ["Factor", "Regression", "RegressionModel", "Term"]

Form = Literal["discrete", "continuous"]
_FACTOR = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_.]*)\s*(?:\[\s*k\s*(?:-\s*(\d+))?\s*\])?"
                     r"\s*(?:\^\s*(\d+))?\s*$")


@dataclass(frozen=True)
class Factor:
    """``signal[k − lag] ** power``."""

    signal: str
    lag: int = 0
    power: int = 1

    def __str__(self) -> str:
        s = self.signal + (f"[k-{self.lag}]" if self.lag else "[k]")
        return s + (f"^{self.power}" if self.power != 1 else "")


@dataclass(frozen=True)
class Term:
    """A regressor: a product of factors, or the constant ``1`` (no factors)."""

    factors: tuple[Factor, ...] = ()

    @property
    def is_constant(self) -> bool:
        """Whether the term is the bias ``1``."""
        return not self.factors

    @property
    def max_lag(self) -> int:
        """Largest lag of its factors (0 for the constant)."""
        return max((f.lag for f in self.factors), default=0)

    @property
    def signals(self) -> tuple[str, ...]:
        """Signals it reads."""
        return tuple(f.signal for f in self.factors)

    def __str__(self) -> str:
        return "1" if self.is_constant else "*".join(str(f) for f in self.factors)

    @classmethod
    def parse(cls, text: str) -> Term:
        """Parse ``"1"``, ``"u"``, ``"u[k-2]"``, ``"u[k-1]^2"`` or ``"u[k-1]*w[k]"``.

        Raises
        ------
        ParameterError
            For text that is none of these (the message shows the accepted forms).
        """
        s = str(text).strip()
        if s in ("1", "const", "bias"):
            return cls(())
        factors = []
        for part in s.split("*"):
            m = _FACTOR.match(part)
            if m is None:
                raise ParameterError(
                    f"cannot read the regressor {text!r}: write a signal at a lag, e.g. "
                    "'r[k-1]', 'u[k-2]', 'u[k-1]^2', 'u[k-1]*w[k-1]', or '1' for a bias")
            factors.append(Factor(m.group(1), int(m.group(2) or 0), int(m.group(3) or 1)))
        return cls(tuple(factors))

    def evaluate(self, columns: Mapping[str, FloatArray], start: int, stop: int,
                 n: int) -> FloatArray:
        """Values at output samples ``start..stop-1`` of a segment of length ``n``."""
        if self.is_constant:
            return np.ones(stop - start)
        out = np.ones(stop - start)
        for f in self.factors:
            out = out * columns[f.signal][start - f.lag: stop - f.lag] ** f.power
        return out


@dataclass(frozen=True, eq=False)
class Regression:
    """Rows of ``y = Φϑ + e`` built from data.

    Attributes
    ----------
    Phi : ndarray, shape (n, m)
    y : ndarray, shape (n,)
        Output minus the known offsets.
    t : ndarray, shape (n,)
        Time of each output sample (NaN without a time column).
    segment : ndarray of int, shape (n,)
        Segment each row came from (lags never cross a segment boundary).
    parameter_names : tuple of str
    discretisation_error : ndarray, shape (n,)
        Estimated truncation error of the continuous form per row (zeros when discrete).
    dropped : int
        Leading samples per segment the lags consumed, in total.
    """

    Phi: FloatArray
    y: FloatArray
    t: FloatArray
    segment: np.ndarray
    parameter_names: tuple[str, ...]
    discretisation_error: FloatArray
    dropped: int

    @property
    def n_samples(self) -> int:
        """Rows."""
        return int(self.y.shape[0])

    def subset(self, mask: ArrayLike) -> Regression:
        """Rows where ``mask`` is true (e.g. an estimation or a validation window)."""
        k = np.asarray(mask, dtype=bool)
        return Regression(self.Phi[k], self.y[k], self.t[k], self.segment[k],
                          self.parameter_names, self.discretisation_error[k], self.dropped)


@dataclass(frozen=True)
class RegressionModel:
    """``output[k] = Σ_j ϑ_j term_j[k] + Σ_i c_i offset_i[k] + e_k`` (see the module doc).

    Parameters
    ----------
    output : str
        The output signal.
    terms : tuple of Term
        The regressors, one parameter each.
    parameter_names : tuple of str, optional
        Defaults to the terms' text.
    offsets : tuple of (Term, float), optional
        Known terms and their coefficients, subtracted from the output.
    form : {"discrete", "continuous"}
        ``"continuous"``: the output is ``d output/dt`` by forward Euler (see module doc).
    """

    output: str
    terms: tuple[Term, ...]
    parameter_names: tuple[str, ...] = ()
    offsets: tuple[tuple[Term, float], ...] = ()
    form: Form = "discrete"

    def __post_init__(self) -> None:
        if not self.terms:
            raise ParameterError("the model needs at least one regressor")
        names = self.parameter_names or tuple(str(t) for t in self.terms)
        if len(names) != len(self.terms):
            raise DimensionError(f"parameter_names must have {len(self.terms)} entries; got "
                                 f"{len(names)}")
        if len(set(names)) != len(names):
            raise ParameterError(f"parameter names must be distinct; got {names}")
        if self.form not in ("discrete", "continuous"):
            raise ParameterError(f"form must be 'discrete' or 'continuous'; got {self.form!r}")
        for t in self.terms:
            for f in t.factors:
                if f.signal == self.output and f.lag == 0 and self.form == "discrete":
                    raise ParameterError(
                        f"the regressor {t} uses the output {self.output!r} at lag 0; the "
                        "output can only enter at a lag >= 1 (e.g. "
                        f"'{self.output}[k-1]')")
        object.__setattr__(self, "parameter_names", names)

    @classmethod
    def parse(cls, output: str, terms: Sequence[str], *, names: Sequence[str] = (),
              offsets: Mapping[str, float] | None = None, form: Form = "discrete"
              ) -> RegressionModel:
        """Build from text (see :meth:`Term.parse`); ``offsets`` maps a term to its known
        coefficient."""
        out = str(output).strip()
        m = re.match(r"^([A-Za-z_][A-Za-z0-9_.]*)\s*(?:\[\s*k\s*\])?$", out)
        if m is None:
            raise ParameterError(f"cannot read the output {output!r}: give a signal name")
        offs = tuple((Term.parse(k), float(v)) for k, v in (offsets or {}).items())
        return cls(m.group(1), tuple(Term.parse(t) for t in terms), tuple(names), offs, form)

    @classmethod
    def from_dict(cls, spec: Mapping[str, Any]) -> RegressionModel:
        """From a mapping (a ``[model]`` table of TOML): ``output``, ``terms``, optional
        ``names``, ``offsets`` (table term → coefficient) and ``form``."""
        known = {"output", "terms", "names", "offsets", "form"}
        unknown = set(spec) - known
        if unknown:
            raise ParameterError(f"[model] has unknown key(s) {sorted(unknown)}; known: "
                                 f"{sorted(known)}")
        if "output" not in spec or "terms" not in spec:
            raise ParameterError("[model] needs 'output' and 'terms'")
        terms = spec["terms"]
        if isinstance(terms, str) or not isinstance(terms, Sequence):
            raise ParameterError("[model] terms must be a list of strings")
        return cls.parse(spec["output"], list(terms), names=list(spec.get("names", ())),
                         offsets=dict(spec.get("offsets", {})), form=spec.get("form",
                                                                            "discrete"))

    # ------------------------------------------------------------------ properties
    @property
    def dim(self) -> int:
        """Number of parameters."""
        return len(self.terms)

    @property
    def max_lag(self) -> int:
        """Samples consumed at the start of each segment."""
        lags = [t.max_lag for t in self.terms] + [t.max_lag for t, _ in self.offsets]
        return max(lags, default=0)

    @property
    def signals(self) -> tuple[str, ...]:
        """Every signal the model reads, output first."""
        seen = [self.output]
        for t in (*self.terms, *(o for o, _ in self.offsets)):
            seen.extend(s for s in t.signals if s not in seen)
        return tuple(seen)

    def exogenous_terms(self) -> tuple[int, ...]:
        """Indices of the regressors that do not involve the output (inputs)."""
        return tuple(j for j, t in enumerate(self.terms)
                     if not t.is_constant and self.output not in t.signals)

    def __str__(self) -> str:
        lhs = f"d{self.output}/dt" if self.form == "continuous" else f"{self.output}[k]"
        rhs = " + ".join(f"{n}*{t}" if not t.is_constant else n
                         for n, t in zip(self.parameter_names, self.terms, strict=True))
        for t, c in self.offsets:
            rhs += f" + {c:g}*{t}"
        return f"{lhs} = {rhs} + e[k]"

    # ------------------------------------------------------------------ data
    def build(self, data: Mapping[str, ArrayLike] | Sequence[Mapping[str, ArrayLike]],
              ) -> Regression:
        """Regressor rows from one segment (a mapping of columns) or several.

        A ``"t"`` column, when present, gives each row's time (needed by
        ``form="continuous"``).

        Raises
        ------
        ParameterError
            A signal is missing (the message lists the columns there), or a lag is not
            shorter than every segment.
        NonFiniteError
            A NaN/inf value among the columns the model reads (segment and sample named).
        DimensionError
            Fewer rows than parameters.
        """
        segments = [data] if isinstance(data, Mapping) else list(data)
        if not segments:
            raise ParameterError("no data segment was given")
        blocks: list[tuple[FloatArray, ...]] = []
        dropped = 0
        lag = self.max_lag + (1 if self.form == "continuous" else 0)
        longest = 0
        for s_idx, seg in enumerate(segments):
            missing = [s for s in self.signals if s not in seg]
            if missing:
                raise ParameterError(
                    f"signal(s) {', '.join(map(repr, missing))} not in the data; there: "
                    f"{', '.join(sorted(map(str, seg)))}")
            cols = {s: np.asarray(seg[s], dtype=np.float64).reshape(-1) for s in self.signals}
            n = cols[self.output].shape[0]
            longest = max(longest, n)
            for s, v in cols.items():
                if v.shape[0] != n:
                    raise DimensionError(f"segment {s_idx}: column {s!r} has {v.shape[0]} "
                                         f"samples, {self.output!r} has {n}")
                bad = ~np.isfinite(v)
                if bad.any():
                    raise NonFiniteError(f"segment {s_idx}: column {s!r} is not finite at "
                                         f"sample {int(np.argmax(bad))} (drop NaN rows first)")
            t = (np.asarray(seg["t"], dtype=np.float64).reshape(-1) if "t" in seg
                 else np.full(n, math.nan))
            if n <= lag:
                dropped += n
                continue
            start, stop = self.max_lag, n - (1 if self.form == "continuous" else 0)
            Phi = np.column_stack([tm.evaluate(cols, start, stop, n) for tm in self.terms])
            off = np.zeros(stop - start)
            for tm, c in self.offsets:
                off += c * tm.evaluate(cols, start, stop, n)
            x = cols[self.output]
            if self.form == "continuous":
                if np.isnan(t).any():
                    raise ParameterError("form='continuous' needs a time column 't'")
                h = np.diff(t)[start:stop]
                y = (x[start + 1: stop + 1] - x[start:stop]) / h
                # h/2 |x''|, with x'' from second differences around each step.
                d2 = np.abs(np.diff(x, 2)) / np.maximum(np.diff(t)[1:] ** 2, 1e-300)
                d2 = np.concatenate([d2[:1], d2, d2[-1:]]) if d2.size else np.zeros(n)
                # The largest of the three estimates around the step, times 1.5 for the
                # variation of x'' within it (an estimate, not a bound).
                d2 = np.concatenate([d2, d2[-1:]])
                near = np.maximum(np.maximum(d2[start:stop], d2[start + 1: stop + 1]),
                                  d2[np.maximum(start - 1, 0) + np.arange(stop - start)])
                err = 0.75 * h * near
            else:
                y = x[start:stop].copy()
                err = np.zeros(stop - start)
            blocks.append((Phi, y - off, t[start:stop], np.full(stop - start, s_idx), err))
            dropped += n - (stop - start)
        if not blocks:
            raise ParameterError(
                f"the model's lags need more than {lag} samples per segment; the longest "
                f"segment has {longest}: shorten the delay or give a longer segment")
        Phi = np.concatenate([b[0] for b in blocks])
        if Phi.shape[0] < self.dim:
            raise DimensionError(f"the model has {self.dim} parameters but the data give only "
                                 f"{Phi.shape[0]} regression rows; give more data or fewer "
                                 "parameters")
        return Regression(Phi=Phi, y=np.concatenate([b[1] for b in blocks]),
                          t=np.concatenate([b[2] for b in blocks]),
                          segment=np.concatenate([b[3] for b in blocks]).astype(np.int64),
                          parameter_names=self.parameter_names,
                          discretisation_error=np.concatenate([b[4] for b in blocks]),
                          dropped=dropped)
