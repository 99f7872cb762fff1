"""The nominal (fixed-gain) H∞ state feedback ``u = K0 x̄``, Step 1 of the Algorithm."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._exceptions import DimensionError, ParameterError
from .._validation import FloatArray, as_matrix
from .adaptive_law import compiled_variable_gain_law
from .base import LawArrays, StateFeedbackLaw

__all__ = ["FixedGainLaw"]


class FixedGainLaw(StateFeedbackLaw):
    r"""Fixed state feedback ``u = K0 x̄``.

    The nominal controller the paper compares against (Figs 5-6). It is the variable-gain
    law ``K(θ̂) = K0 + Σ θ̂_i K_i`` frozen at ``θ̂ = 0``, so its logged estimate is the
    zero vector of length ``n_params``; that keeps result arrays of the nominal and the
    adaptive controller the same shape.

    Parameters
    ----------
    K0 : array_like, shape (m, n̄)
        The gain acting on ``x̄ = [∫e; x]``.
    n_params : int, optional
        Length of the logged (zero) estimate ``θ̂``; default 0.
    C1 : array_like, shape (p, n), optional
        The plant's tracked output, for :class:`SampledController` (``p + n = n̄``);
        :meth:`from_design` sets it from the design. Default ``None`` (unknown).

    Examples
    --------
    >>> law = FixedGainLaw([[39.18, -22.72, -1.29]], n_params=3)
    >>> u, memory = law([1.0, 0.0, 0.0], law.initial_memory())
    >>> u, memory
    (array([39.18]), array([0., 0., 0.]))
    """

    def __init__(self, K0: ArrayLike, *, n_params: int = 0,
                 C1: ArrayLike | None = None) -> None:
        k0 = as_matrix(K0, "K0")
        if isinstance(n_params, bool) or not isinstance(n_params, int | np.integer) \
                or n_params < 0:
            raise ParameterError(f"n_params must be a non-negative integer; got {n_params!r}")
        k0.setflags(write=False)
        self._K0 = k0
        self._n_params = int(n_params)
        self._C1 = None if C1 is None else as_matrix(C1, "C1")
        if self._C1 is not None and sum(self._C1.shape) != k0.shape[1]:
            raise DimensionError(f"C1 has shape {self._C1.shape}, so x̄ = [∫e; x] has "
                                 f"{sum(self._C1.shape)} entries; K0 acts on {k0.shape[1]}")
        self._arrays = self.law_arrays()
        for arr in self._arrays[1:4]:
            arr.setflags(write=False)

    @classmethod
    def from_design(cls, design: Any) -> FixedGainLaw:
        """The nominal law of a design: ``K0 = design.K0``, ``n_params = len(design.K)``,
        and the plant's ``C1`` when the design has its ``aug``."""
        k = np.asarray(design.K)
        aug = getattr(design, "aug", None)
        return cls(design.K0, n_params=int(k.shape[0]) if k.ndim == 3 else 0,
                   C1=None if aug is None else aug.plant.C1)

    @property
    def C1(self) -> FloatArray | None:
        """The plant's tracked output ``C1`` if known (see :meth:`from_design`)."""
        return self._C1

    @property
    def K0(self) -> FloatArray:
        """The gain, shape ``(m, n̄)``."""
        return self._K0

    @property
    def n_states(self) -> int:
        return int(self._K0.shape[1])

    @property
    def n_inputs(self) -> int:
        return int(self._K0.shape[0])

    @property
    def n_params(self) -> int:
        return self._n_params

    def initial_memory(self) -> FloatArray:
        return np.zeros(self._n_params)

    def _evaluate(self, xbar: FloatArray, memory: FloatArray) -> tuple[FloatArray, FloatArray]:
        # The variable-gain law with adaptive=False: u = K0 x̄, the memory unchanged.
        a, big_n = self._arrays, self._n_params
        u = np.empty(self._K0.shape[0])
        compiled_variable_gain_law()(
            xbar, memory, False, a.G, a.Kall, a.sigma, 0.0, 0.0, np.empty(big_n), u,
            np.empty(big_n), np.empty(big_n))
        return u, memory

    def law_arrays(self) -> LawArrays:
        """``K0`` as :class:`LawArrays` (not adaptive, ``θ̂ ≡ 0``)."""
        nbar, big_n = self.n_states, self._n_params
        return LawArrays(False, np.zeros((big_n * nbar, nbar)),
                         np.ascontiguousarray(self._K0, dtype=np.float64), np.eye(big_n),
                         0.0, 0.0, np.zeros(big_n))

    def __repr__(self) -> str:
        return f"FixedGainLaw(m={self.n_inputs}, n̄={self.n_states}, N={self.n_params})"
