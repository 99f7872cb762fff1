"""Time signals: references ``r_d(t)``, disturbances ``ω(t)`` and parameters ``θ(t)``."""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Literal, get_args

import numpy as np
from numpy.typing import ArrayLike

from .._exceptions import DimensionError, NonFiniteError, ParameterError
from .._validation import FloatArray, as_finite_array, as_positive_scalar, as_vector
from ..models import Ellipsoid

__all__ = [
    "DrawnSignal",
    "Interpolation",
    "PiecewiseConstant",
    "PiecewiseLinear",
    "Signal",
    "SignalLike",
    "Sinusoids",
    "Window",
    "as_signal",
    "ellipsoid_trajectory",
    "pulse_signal",
    "step_signal",
]

#: Interpolation between samples: linear, or zero-order hold (value of the last sample).
Interpolation = Literal["linear", "zoh"]
_INTERPOLATIONS: tuple[str, ...] = get_args(Interpolation)

_BatchFn = Callable[[FloatArray], FloatArray]


@dataclass(frozen=True, eq=False)
class Signal:
    """A vector signal of time, evaluated in batches.

    Build one with :meth:`constant`, :meth:`from_callable`, :meth:`from_samples` or the
    helpers :func:`step_signal`, :func:`pulse_signal`, :func:`ellipsoid_trajectory`;
    :func:`as_signal` converts any of the accepted specifications.

    Attributes
    ----------
    size : int
        Number of components.
    description : str
        Human-readable summary for reports.

    Examples
    --------
    >>> sig = Signal.from_samples([0.0, 1.0, 2.0], [0.0, 10.0, 10.0])
    >>> sig.sample([0.5, 3.0])
    array([[ 5.],
           [10.]])
    >>> Signal.from_samples([0.0, 1.0], [1.0, 2.0], interpolation="zoh")(0.99)
    array([1.])
    """

    size: int
    batch: _BatchFn
    description: str = ""

    # ------------------------------------------------------------------ constructors
    @classmethod
    def constant(cls, value: ArrayLike) -> Signal:
        """A constant signal, ``value`` of shape ``(size,)`` (a scalar has size 1)."""
        v = as_vector(value, "value")
        v.setflags(write=False)
        return cls(int(v.shape[0]), lambda t: np.broadcast_to(v, (t.shape[0], v.shape[0])),
                   f"constant {v.tolist()}")

    @classmethod
    def from_callable(cls, fn: Callable[[float], ArrayLike], *, size: int | None = None,
                      vectorized: bool = False) -> Signal:
        """A signal ``fn(t)``.

        Parameters
        ----------
        fn : callable
            ``fn(t) -> array_like, shape (size,)`` for a float ``t``; with ``vectorized``,
            ``fn(t) -> shape (K, size)`` for an array ``t`` of shape ``(K,)``.
        size : int, optional
            Expected size; inferred from ``fn(0.0)`` if omitted.
        vectorized : bool, optional
        """
        if not callable(fn):
            raise ParameterError(f"fn must be callable; got {fn!r}")
        if vectorized:
            def batch(t: FloatArray) -> FloatArray:
                out = np.asarray(fn(t), dtype=np.float64)  # type: ignore[arg-type]
                return out.reshape(t.shape[0], -1) if out.ndim <= 1 else out
        else:
            def batch(t: FloatArray) -> FloatArray:
                rows = [np.ravel(np.asarray(fn(float(ti)), dtype=np.float64)) for ti in t]
                sizes = {r.shape[0] for r in rows}
                if len(sizes) > 1:
                    first = rows[0].shape[0]
                    k = next(i for i, r in enumerate(rows) if r.shape[0] != first)
                    raise DimensionError(
                        f"fn returned size {first} at t = {t[0]:.6g} but size "
                        f"{rows[k].shape[0]} at t = {t[k]:.6g}")
                return np.array(rows).reshape(t.shape[0], -1)
        first = batch(np.zeros(1))
        inferred = int(first.shape[1])
        if size is not None and inferred != size:
            raise DimensionError(f"fn must return shape ({size},); got ({inferred},) at t = 0")
        return cls(inferred, batch, getattr(fn, "__name__", "callable"))

    @classmethod
    def from_samples(cls, t_grid: ArrayLike, values: ArrayLike, *,
                     interpolation: Interpolation = "linear") -> Signal:
        """A signal interpolated from samples.

        Parameters
        ----------
        t_grid : array_like, shape (K,)
            Strictly increasing sample times.
        values : array_like, shape (K,) or (K, size)
        interpolation : {"linear", "zoh"}
            Between samples: linear, or the value of the last sample (zero-order hold).
            Outside ``[t_grid[0], t_grid[-1]]`` the end values are held in both cases.
        """
        if interpolation not in _INTERPOLATIONS:
            raise ParameterError(
                f"interpolation must be one of {_INTERPOLATIONS}; got {interpolation!r}")
        tg = as_vector(t_grid, "t_grid")
        vals = as_finite_array(values, "values")
        if vals.ndim == 1:
            vals = vals[:, None]
        if vals.ndim != 2 or vals.shape[0] != tg.shape[0]:
            raise DimensionError(
                f"values must have shape ({tg.shape[0]},) or ({tg.shape[0]}, size) to match "
                f"t_grid; got {vals.shape}")
        if tg.shape[0] < 1 or np.any(np.diff(tg) <= 0):
            raise ParameterError("t_grid must be non-empty and strictly increasing")
        tg.setflags(write=False)
        vals.setflags(write=False)
        if interpolation == "linear":
            def batch(t: FloatArray) -> FloatArray:
                return np.stack([np.interp(t, tg, vals[:, j]) for j in range(vals.shape[1])],
                                axis=1)
        else:
            def batch(t: FloatArray) -> FloatArray:
                idx = np.clip(np.searchsorted(tg, t, side="right") - 1, 0, tg.shape[0] - 1)
                return vals[idx]
        return cls(int(vals.shape[1]), batch, f"{interpolation} samples ({tg.shape[0]})")

    # ------------------------------------------------------------------ evaluation
    def sample(self, t: ArrayLike, *, name: str = "signal") -> FloatArray:
        """Values at the times ``t``, shape ``(K, size)``, checked for shape and finiteness.

        Raises
        ------
        DimensionError
            If the underlying function returns the wrong shape.
        NonFiniteError
            If a value is NaN/inf (the message names the first such time).
        """
        tt = np.atleast_1d(np.asarray(t, dtype=np.float64))
        out = np.asarray(self.batch(tt), dtype=np.float64)
        if out.shape != (tt.shape[0], self.size):
            raise DimensionError(
                f"{name} must evaluate to shape ({tt.shape[0]}, {self.size}); got {out.shape}")
        if not np.isfinite(out).all():
            k = int(np.argmax(~np.all(np.isfinite(out), axis=1)))
            raise NonFiniteError(f"{name} is not finite at t = {tt[k]:.6g}: {out[k]}")
        return out

    def __call__(self, t: float) -> FloatArray:
        """Value at one time, shape ``(size,)``."""
        return self.sample([t])[0]


#: What :func:`as_signal` accepts.
SignalLike = Signal | Callable[[float], ArrayLike] | ArrayLike | tuple[ArrayLike, ArrayLike]


def as_signal(spec: SignalLike, name: str, size: int | None = None) -> Signal:
    """Convert a signal specification.

    Parameters
    ----------
    spec : Signal, callable, array_like or (t_grid, values)
        A :class:`Signal`; a callable of ``t``; a constant; or a pair of arrays of
        samples (linear interpolation; use :meth:`Signal.from_samples` for ZOH).
    name : str
        Used in error messages.
    size : int, optional
        Expected size.

    Raises
    ------
    DimensionError
        If the size is not ``size``.
    """
    if isinstance(spec, Signal):
        sig = spec
    elif callable(spec):
        sig = Signal.from_callable(spec)
    elif isinstance(spec, tuple) and len(spec) == 2 and np.ndim(spec[0]) == 1 \
            and np.size(spec[0]) > 1:
        sig = Signal.from_samples(spec[0], spec[1])
    else:
        sig = Signal.constant(as_vector(spec, name))  # type: ignore[arg-type]
    if size is not None and sig.size != size:
        raise DimensionError(f"{name} must have size {size}; got a signal of size {sig.size}")
    return sig


def step_signal(amplitude: ArrayLike, *, t_on: float = 0.0, t_off: float = np.inf) -> Signal:
    """``amplitude`` on ``t_on <= t < t_off``, zero elsewhere (a step command).

    Examples
    --------
    >>> step_signal(20.0, t_on=1.0).sample([0.0, 1.0, 5.0])[:, 0]
    array([ 0., 20., 20.])
    """
    amp = as_vector(amplitude, "amplitude")
    t0, t1 = float(t_on), float(t_off)
    if not t1 > t0:
        raise ParameterError(f"t_off must exceed t_on; got t_on={t0}, t_off={t1}")

    def batch(t: FloatArray) -> FloatArray:
        on = ((t >= t0) & (t < t1)).astype(np.float64)
        return on[:, None] * amp[None, :]

    return Signal(int(amp.shape[0]), batch, f"step {amp.tolist()} on [{t0:g}, {t1:g})")


def pulse_signal(amplitude: ArrayLike, t_start: float, t_end: float) -> Signal:
    """``amplitude`` on the closed interval ``t_start <= t <= t_end``, zero elsewhere.

    The paper's disturbance is ``pulse_signal(5.0, 3.0, 4.0)`` (ζ1 = 5 on 3 ≤ t ≤ 4 s).

    Examples
    --------
    >>> pulse_signal(5.0, 3.0, 4.0).sample([2.9, 3.0, 4.0, 4.1])[:, 0]
    array([0., 5., 5., 0.])
    """
    amp = as_vector(amplitude, "amplitude")
    t0, t1 = float(t_start), float(t_end)
    if not t1 >= t0:
        raise ParameterError(f"t_end must be >= t_start; got {t0}, {t1}")

    def batch(t: FloatArray) -> FloatArray:
        on = ((t >= t0) & (t <= t1)).astype(np.float64)
        return on[:, None] * amp[None, :]

    return Signal(int(amp.shape[0]), batch, f"pulse {amp.tolist()} on [{t0:g}, {t1:g}]")


def ellipsoid_trajectory(
    ellipsoid: Ellipsoid,
    *,
    radius: float = 0.9,
    frequencies: ArrayLike | None = None,
    phases: ArrayLike | None = None,
) -> Signal:
    r"""A smooth time-varying parameter ``θ(t) = Σ v(t)`` inside the ellipsoid.

    ``v_i(t) = radius · sin(ω_i t + φ_i) / sqrt(N)``, so ``‖v(t)‖ <= radius`` and
    ``θ(t)ᵀΣ⁻²θ(t) = ‖v(t)‖² <= radius² <= 1`` for all ``t``.

    Parameters
    ----------
    ellipsoid : Ellipsoid
    radius : float, optional
        In ``(0, 1]``; default 0.9.
    frequencies : array_like, shape (N,), optional
        ``ω_i`` in rad/s; default ``1, 2, ..., N`` times 0.7.
    phases : array_like, shape (N,), optional
        ``φ_i``; default ``π/2``, so that every ``|v_i|`` starts at its largest value.

    Examples
    --------
    >>> ell = Ellipsoid([0.5, 0.3, 0.2])
    >>> th = ellipsoid_trajectory(ell, radius=0.9).sample(np.linspace(0.0, 10.0, 101))
    >>> bool(max(ell.normalized_radius(row) for row in th) <= 0.9 + 1e-12)
    True
    """
    rad = as_positive_scalar(radius, "radius")
    if rad > 1.0:
        raise ParameterError(f"radius must be <= 1 to stay inside the ellipsoid; got {rad}")
    big_n = ellipsoid.dim
    om = (0.7 * np.arange(1, big_n + 1, dtype=np.float64) if frequencies is None
          else as_vector(frequencies, "frequencies", big_n))
    ph = (np.full(big_n, np.pi / 2) if phases is None else as_vector(phases, "phases", big_n))
    sigma = np.array(ellipsoid.sigma)
    scale = rad / np.sqrt(big_n)

    def batch(t: FloatArray) -> FloatArray:
        v = scale * np.sin(t[:, None] * om[None, :] + ph[None, :])
        return np.asarray(v @ sigma.T, dtype=np.float64)

    return Signal(big_n, batch, f"Σ·v(t), ‖v‖ <= {rad:g}, ω = {om.tolist()}")


# ====================================================================== drawn signals
class DrawnSignal(ABC):
    """One drawn signal: vectorised values and the parameters that fix it."""

    family: str

    @property
    @abstractmethod
    def size(self) -> int:
        """Number of channels."""

    @abstractmethod
    def values(self, t: FloatArray) -> FloatArray:
        """Values at the times ``t`` (shape ``(T,)``), shape ``(T, size)``."""

    @abstractmethod
    def params(self) -> dict[str, Any]:
        """The drawn parameters, JSON-serialisable."""

    def as_signal(self) -> Signal:
        """The same signal as a :class:`~adaptive_hinf.simulation.Signal` (for ``simulate``)."""
        return Signal(self.size, lambda t: self.values(np.asarray(t, dtype=np.float64)),
                      f"{self.family} {self.params()}")


@dataclass(frozen=True, eq=False)
class PiecewiseConstant(DrawnSignal):
    """``values[j]`` on ``times[j] <= t < times[j+1]`` (``times[0] = 0``)."""

    family: str
    times: FloatArray
    levels: FloatArray
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def size(self) -> int:
        return int(self.levels.shape[1])

    def values(self, t: FloatArray) -> FloatArray:
        # times[0] = 0 <= t, so the index is in range for t >= 0
        idx = np.maximum(np.searchsorted(self.times, t, side="right") - 1, 0)
        return self.levels[idx]

    def params(self) -> dict[str, Any]:
        return {**self.extra, "times": self.times.tolist(), "levels": self.levels.tolist()}


@dataclass(frozen=True, eq=False)
class PiecewiseLinear(DrawnSignal):
    """Linear interpolation through ``levels`` at ``times``, held outside."""

    family: str
    times: FloatArray
    levels: FloatArray

    @property
    def size(self) -> int:
        return int(self.levels.shape[1])

    def values(self, t: FloatArray) -> FloatArray:
        return np.stack([np.interp(t, self.times, self.levels[:, j])
                         for j in range(self.levels.shape[1])], axis=1)

    def params(self) -> dict[str, Any]:
        return {"times": self.times.tolist(), "levels": self.levels.tolist()}


@dataclass(frozen=True, eq=False)
class Sinusoids(DrawnSignal):
    r"""``offset + matrix · (a ⊙ sin(2π f t + φ))``."""

    family: str
    matrix: FloatArray  # (size, k)
    amplitudes: FloatArray  # (k,)
    frequencies: FloatArray  # (k,) Hz
    phases: FloatArray  # (k,)

    @property
    def size(self) -> int:
        return int(self.matrix.shape[0])

    def values(self, t: FloatArray) -> FloatArray:
        s = self.amplitudes * np.sin(2.0 * np.pi * t[:, None] * self.frequencies + self.phases)
        return np.asarray(s @ self.matrix.T, dtype=np.float64)

    def params(self) -> dict[str, Any]:
        return {"amplitudes": self.amplitudes.tolist(),
                "frequencies": self.frequencies.tolist(), "phases": self.phases.tolist()}


@dataclass(frozen=True, eq=False)
class Window(DrawnSignal):
    """``amplitude · direction`` on ``start <= t <= end`` (closed, as ``pulse_signal``)."""

    family: str
    direction: FloatArray
    amplitude: float
    start: float
    end: float

    @property
    def size(self) -> int:
        return int(self.direction.shape[0])

    def values(self, t: FloatArray) -> FloatArray:
        on = (t >= np.float64(self.start)) & (t <= np.float64(self.end))
        return np.outer(np.where(on, np.float64(self.amplitude), 0.0), self.direction)

    def params(self) -> dict[str, Any]:
        return {"amplitude": self.amplitude, "start": self.start, "end": self.end}
