"""Oracle of the adaptive law (17): the NumPy form the library used until it had one form.

:class:`NumpyAdaptiveLaw` is the vectorised NumPy implementation of
:class:`~adaptive_hinf.control.AdaptiveLaw` that the library ran before law (17) was
written once (as loops, :func:`~adaptive_hinf.control.evaluate_variable_gain_law`, compiled
by numba). It builds its own constants from the law's public inputs (``aug``, ``ellipsoid``,
``K0``, ``K``, ``P``, ``hold_tol``, ``boundary_layer``, ``theta_hat0``) with the expressions
of the docstring of :class:`~adaptive_hinf.control.AdaptiveLaw`:

``g = (E1 + E2)ᵀ P x̄``, hold when ``‖Σg‖ <= hold_tol · s · ‖x̄‖²``,
``θ̂ = Σ²g / max(‖Σg‖, β s ‖x̄‖²)`` else, evaluated on ``x̄ / max|x̄_j|`` when ``‖x̄‖²`` is
outside ``(1e-100, 1e100)`` or ``‖Σg‖²`` overflows, and ``u = (K0 + Σ θ̂_i K_i) x̄``.

It sums in NumPy's order (matrix products), the library in loops: the two agree to
rounding, not bit for bit. The paper-run digests recorded before the change
(tests/simulation/test_actuator.py) are digests of this oracle's runs.
"""

from __future__ import annotations

import math

import numpy as np

from adaptive_hinf.control import AdaptiveLaw, FixedGainLaw, StateFeedbackLaw

_SAFE_LOW, _SAFE_HIGH = 1e-100, 1e100


class NumpyAdaptiveLaw(StateFeedbackLaw):
    """The NumPy form of law (17) with the settings of ``law`` (see the module docstring).

    Parameters
    ----------
    law : AdaptiveLaw
        Gives the inputs (its public properties) only; none of its arithmetic is used.
    """

    def __init__(self, law: AdaptiveLaw) -> None:
        aug, ell = law.aug, law.ellipsoid
        k0, k, p = np.asarray(law.K0), np.asarray(law.K), np.asarray(law.P)
        nbar, m, big_n = aug.n_states, aug.n_inputs, aug.n_params
        sigma = np.array(ell.sigma, dtype=np.float64)
        m_dirs = aug.A + aug.B @ k0  # M_i = Ā_i + B̄_i K0 (eq 14)
        h = np.einsum("jk,ikl->ijl", p, m_dirs)  # H_i = P M_i
        self._G = np.ascontiguousarray(np.transpose(h, (0, 2, 1)).reshape(big_n * nbar, nbar))
        scale = float(np.linalg.norm(sigma, 2)) * math.sqrt(
            sum(float(np.linalg.norm(h[i], 2)) ** 2 for i in range(big_n)))
        self.scale = scale
        self._hold_factor = law.hold_tol * scale
        self._layer_factor = law.boundary_layer * scale
        self._sigma = sigma
        self._diag_sigma = np.diag(sigma).copy() if ell.is_diagonal else None
        k_all = np.vstack([k0, k.reshape(big_n * m, nbar)])
        self._W = np.ascontiguousarray(np.vstack([self._G, k_all]))
        self._n_g = big_n * nbar
        self._nbar, self._m, self._N = nbar, m, big_n
        self._theta_hat0 = np.array(law.theta_hat0, dtype=np.float64)

    @property
    def n_states(self) -> int:
        return self._nbar

    @property
    def n_inputs(self) -> int:
        return self._m

    @property
    def n_params(self) -> int:
        return self._N

    def initial_memory(self) -> np.ndarray:
        return self._theta_hat0.copy()

    def regressor(self, xbar: np.ndarray) -> np.ndarray:
        """``g = (E1 + E2)ᵀ P x̄``, by two matrix products."""
        return np.asarray((self._G @ xbar).reshape(self._N, self._nbar) @ xbar)

    def update(self, xbar: np.ndarray, prev: np.ndarray) -> np.ndarray:
        """``θ̂`` of eq (17) (``prev`` itself where the hold rule applies)."""
        return self._theta_from(self._G @ xbar, xbar, prev)

    def _theta_from(self, gx: np.ndarray, xbar: np.ndarray, prev: np.ndarray) -> np.ndarray:
        xx = float(xbar @ xbar)
        if not _SAFE_LOW < xx < _SAFE_HIGH:
            return self._update_scaled(xbar, prev)
        g = gx.reshape(self._N, self._nbar) @ xbar
        ds = self._diag_sigma
        sg = ds * g if ds is not None else self._sigma @ g
        ss = float(sg @ sg)
        if not ss < math.inf:
            return self._update_scaled(xbar, prev)
        threshold = self._hold_factor * xx
        if ss <= threshold * threshold:
            return prev
        denom = max(math.sqrt(ss), self._layer_factor * xx)
        return np.asarray((ds * sg if ds is not None else self._sigma @ sg) / denom)

    def _update_scaled(self, xbar: np.ndarray, prev: np.ndarray) -> np.ndarray:
        amax = float(np.abs(xbar).max())
        if amax == 0.0 or not math.isfinite(amax):
            return prev
        xs = xbar / amax
        g = (self._G @ xs).reshape(self._N, self._nbar) @ xs
        ds = self._diag_sigma
        sg = ds * g if ds is not None else self._sigma @ g
        norm = math.sqrt(float(sg @ sg))
        xx = float(xs @ xs)
        if norm <= self._hold_factor * xx:
            return prev
        return np.asarray((ds * sg if ds is not None else self._sigma @ sg)
                          / max(norm, self._layer_factor * xx))

    def _evaluate(self, xbar: np.ndarray, memory: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        wx = self._W @ xbar  # one product: [H_iᵀx̄ ...; K0 x̄; K_1 x̄; ...; K_N x̄]
        ng, m = self._n_g, self._m
        th = self._theta_from(wx[:ng], xbar, memory)
        if m == 1:
            return wx[ng:ng + 1] + th @ wx[ng + 1:], th
        return wx[ng:ng + m] + th @ wx[ng + m:].reshape(self._N, m), th


class NumpyFixedGainLaw(FixedGainLaw):
    """The NumPy form of ``u = K0 x̄`` (one matrix product), memory unchanged."""

    def _evaluate(self, xbar: np.ndarray, memory: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return self.K0 @ xbar, memory
