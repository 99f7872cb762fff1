"""Sampled measurements of the yaw experiment: the container and its validation."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .._exceptions import DimensionError, NonFiniteError, ParameterError
from .._validation import FloatArray

__all__ = ["YawData"]


def _column(value: ArrayLike, name: str) -> FloatArray:
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise DimensionError(f"{name} must be a real numeric array; got {value!r}") from err
    if arr.ndim != 1:
        raise DimensionError(f"{name} must be 1-D; got shape {arr.shape}")
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        raise NonFiniteError(f"{name} must be finite; found {arr[bad[0]]} at sample {bad[0]}"
                             f" ({bad.size} non-finite value(s) in all)")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class YawData:
    r"""Sampled yaw measurements for the regression of eq (22).

    Parameters
    ----------
    t : array_like, shape (n,)
        Sample times, strictly increasing (not necessarily uniform).
    phi : array_like, shape (n,)
        Measured yaw angle ``φ``.
    r : array_like, shape (n,)
        Measured yaw rate ``r``.
    theta_tr : array_like, shape (n,)
        Tail-rotor pitch command ``θ_tr``, held constant on ``[t_k, t_{k+1})`` (ZOH).
    omega : array_like, shape (n,), optional
        Main-rotor speed ``Ω`` (ZOH as well). Omitted: unknown and constant, so only
        ``k2 + k4 Ω`` can be identified.

    Raises
    ------
    DimensionError
        Columns of different lengths, or fewer than 3 samples.
    NonFiniteError
        NaN or inf in a column (the message names the column and the sample).
    ParameterError
        Time not strictly increasing (the message names the first offending sample).
    """

    t: FloatArray
    phi: FloatArray
    r: FloatArray
    theta_tr: FloatArray
    omega: FloatArray | None = None

    def __init__(self, t: ArrayLike, phi: ArrayLike, r: ArrayLike, theta_tr: ArrayLike,
                 omega: ArrayLike | None = None) -> None:
        cols = {"t": _column(t, "t"), "phi": _column(phi, "phi"), "r": _column(r, "r"),
                "theta_tr": _column(theta_tr, "theta_tr")}
        if omega is not None:
            cols["omega"] = _column(omega, "omega")
        n = cols["t"].shape[0]
        for name, arr in cols.items():
            if arr.shape[0] != n:
                raise DimensionError(f"{name} must have {n} samples like t; got {arr.shape[0]}")
        if n < 3:
            raise DimensionError(f"need at least 3 samples; got {n}")
        dt = np.diff(cols["t"])
        if np.any(dt <= 0):
            k = int(np.argmax(dt <= 0)) + 1
            raise ParameterError(
                f"time must be strictly increasing; t[{k}] = {cols['t'][k]} follows "
                f"t[{k - 1}] = {cols['t'][k - 1]}. Sort the samples or remove duplicates.")
        for name in ("t", "phi", "r", "theta_tr"):
            object.__setattr__(self, name, cols[name])
        object.__setattr__(self, "omega", cols.get("omega"))

    @property
    def n_samples(self) -> int:
        """Number of samples ``n``."""
        return int(self.t.shape[0])
