"""Dasgupta-Huang optimal bounding ellipsoid: selective update minimising ``σ_k²``.

Dasgupta & Huang (1987), "Asymptotically convergent modified recursive least-squares with
data-dependent updating and forgetting factor for systems with bounded noise", IEEE Trans.
Inf. Theory 33(3). Recursions of /work/shared/paper/IDENTIFICATION.md, checked in
``tests/identification`` against brute-force minimisation of ``σ_k²`` over ``[0, α]``.
"""

from __future__ import annotations

import math

from numpy.typing import ArrayLike

from .._exceptions import ParameterError
from .._validation import FloatArray
from ._base import OBEIdentifier, OBEOptions, OBEStep
from ._fogel_huang import fogel_huang_step

__all__ = ["DasguptaHuangIdentifier", "dasgupta_huang_lambda"]


def dasgupta_huang_lambda(G: float, e: float, gamma: float, sigma2: float, alpha: float
                          ) -> float:
    r"""``λ ∈ [0, α]`` minimising ``σ_k² = (1−λ)σ² + λγ² − λ(1−λ)e²/(1 − λ + λG)``.

    ``λ = 0`` (no update) if ``σ² + e² <= γ²``; else ``λ = min(α, ν)`` with
    ``β = (γ² − σ²)/e²`` and ``ν = α`` if ``e = 0``, ``ν = (1 − β)/2`` if ``G = 1``,
    ``ν = [1 − sqrt(G/ω)]/(1 − G)`` with ``ω = 1 + β(G − 1)`` if ``ω > 0``, else
    ``ν = α``.
    """
    g2 = gamma * gamma
    if sigma2 + e * e <= g2:
        return 0.0
    if e == 0.0:
        return alpha
    beta = (g2 - sigma2) / (e * e)
    if abs(G - 1.0) <= 1e-12:
        nu = 0.5 * (1.0 - beta)
    else:
        omega = 1.0 + beta * (G - 1.0)
        nu = (1.0 - math.sqrt(G / omega)) / (1.0 - G) if omega > 0.0 else alpha
    return float(min(alpha, max(nu, 0.0)))


class DasguptaHuangIdentifier(OBEIdentifier):
    r"""Dasgupta-Huang OBE identifier (selective update with the ``σ²`` recursion).

    For ``λ ∈ [0, α]``:
    ``P_k = [P − λ PφφᵀP/(1 − λ + λG)]/(1 − λ)``, ``θ_k = θ_{k−1} + λ P_k φ e``,
    ``σ_k² = (1 − λ)σ² + λγ² − λ(1 − λ)e²/(1 − λ + λG)``; ``λ`` minimises ``σ_k²``
    (:func:`dasgupta_huang_lambda`).

    Parameters
    ----------
    center : array_like, shape (m,)
    shape : array_like, shape (m, m)
        Prior ellipsoid (``P_0 = shape``, ``σ_0² = 1``).
    alpha : float
        Upper bound of ``λ``, in ``(0, 1)``. Default 0.9: with 0.99 and noise at its
        bound, ``cond(P)`` grows by 100 per update and round-off carries the true
        parameter out of the ellipsoid (47 of 750 random cases, against 0 with 0.9).
    rescale_prior : bool
        Before the first update, split the prior shape as ``σ_0² = γ_0²``,
        ``P_0 = S_0/γ_0²`` (same ellipsoid) instead of ``σ_0² = 1``. The criterion ``σ_k²``
        depends on this split: with ``σ_0² ≫ γ²`` the first updates take ``λ ≈ α`` and
        inflate the ellipsoid across the strip by ``≈ 1 + αγ²/((1 − α)σ²)`` while
        ``cond(P)`` grows by ``1/(1 − α)`` per sample, which loses soundness to round-off
        when the noise reaches its bound. Default True.
    options : OBEOptions, optional
    parameter_names : sequence of str, optional

    Notes
    -----
    The ellipsoid ``σ_k² P_k`` is the Fogel-Huang member with ``λ_FH = λ/(1 − λ)``; it is
    computed that way (Joseph form, ``O(m²)``) and rescaled, ``P_k = P_FH/(1 − λ)``,
    ``σ_k² = (1 − λ) σ²_FH``. Only the criterion differs from Fogel-Huang: ``σ_k²``, not the
    volume, so volumes need not decrease.
    """

    def __init__(
        self,
        center: ArrayLike,
        shape: ArrayLike,
        *,
        alpha: float = 0.9,
        rescale_prior: bool = True,
        options: OBEOptions | None = None,
        parameter_names: tuple[str, ...] | list[str] = (),
    ) -> None:
        a = float(alpha)
        if not (math.isfinite(a) and 0.0 < a < 1.0):
            raise ParameterError(f"alpha must be in (0, 1); got {alpha}")
        self.alpha = a
        self._pending_rescale = bool(rescale_prior)
        super().__init__(center, shape, options=options, parameter_names=parameter_names)

    def _method(self) -> str:
        return "dasgupta-huang"

    def _update_impl(self, phi: FloatArray, Pphi: FloatArray, G: float, e: float,
                     gamma: float) -> OBEStep | None:
        if self._pending_rescale:
            # Same ellipsoid, σ² = γ²: P ← P σ²/γ² (and Pφ, G, log det P with it).
            f = self._sigma2 / (gamma * gamma)
            self._P = self._P * f
            self._logdet += self._m * math.log(f)
            self._sigma2 = gamma * gamma
            Pphi, G = Pphi * f, G * f
            self._pending_rescale = False
        lam = dasgupta_huang_lambda(G, e, gamma, self._sigma2, self.alpha)
        if not lam > 0.0:
            return None
        fh = fogel_huang_step(self._theta, self._P, self._sigma2, self._logdet, phi, Pphi,
                              G, e, gamma, lam / (1.0 - lam))
        scale = 1.0 - lam
        return OBEStep(theta=fh.theta, P=fh.P / scale, sigma2=fh.sigma2 * scale,
                       logdet=fh.logdet - self._m * math.log(scale))
