"""Statuses and the result of an optimal-bounding-ellipsoid (OBE) identification.

The result is plain data: the ellipsoid ``{θ : (θ − c)ᵀ S⁻¹ (θ − c) <= 1}`` (centre ``c``,
shape ``S``), its history over the samples, what happened to each sample, and conversions to
the ``Σ`` of the uncertain affine model of the paper (eqs 8-9).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._exceptions import DimensionError, ParameterError
from .._validation import FloatArray, as_matrix, as_vector
from ..models import Ellipsoid

__all__ = [
    "IdentificationStatus",
    "SampleStatus",
    "SetMembershipResult",
    "ellipsoid_log_volume",
    "log_unit_ball",
    "shift_ellipsoid_center",
    "symmetric_sqrt",
]


class SampleStatus(enum.IntEnum):
    """What one sample did to the membership set.

    Attributes
    ----------
    UPDATED
        The ellipsoid was replaced by a smaller bound of its intersection with the strip.
    UNINFORMATIVE
        The sample carries no information for the criterion (``λ = 0``): the strip contains
        the ellipsoid, or the selective-update test of Dasgupta-Huang says no update.
    DEGENERATE
        The regressor is (numerically) zero in the metric of the ellipsoid (``G ≈ 0``), or
        the intersection is a single point within round-off; no update, for safety.
    EMPTY
        The strip misses the ellipsoid: the sample contradicts the noise bound (or the
        prior set). The ellipsoid is left unchanged.
    NOT_PROCESSED
        The sample came after an empty intersection with ``on_empty="stop"``.
    """

    UPDATED = 0
    UNINFORMATIVE = 1
    DEGENERATE = 2
    EMPTY = 3
    NOT_PROCESSED = 4


class IdentificationStatus(enum.Enum):
    """Overall outcome of an identification run.

    Attributes
    ----------
    SUCCESS
        Every processed sample was consistent; the set is bounded by the data in every
        direction.
    EMPTY_INTERSECTION
        Some sample contradicts the noise bound; ``failed_sample`` names the first one.
    RANK_DEFICIENT
        The regressors do not span the parameter space: along ``unexcited_directions`` the
        set is only the prior. The ellipsoid is sound but says nothing there.
    NO_DATA
        No sample was given.
    """

    SUCCESS = "success"
    EMPTY_INTERSECTION = "empty_intersection"
    RANK_DEFICIENT = "rank_deficient"
    NO_DATA = "no_data"


def ellipsoid_log_volume(shape: FloatArray) -> float:
    """Natural log of the volume of ``{x : xᵀ S⁻¹ x <= 1}``, ``log(V_m sqrt(det S))``."""
    m = shape.shape[0]
    sign, logdet = np.linalg.slogdet(shape)
    if sign <= 0:
        return -math.inf
    return log_unit_ball(m) + 0.5 * float(logdet)


def log_unit_ball(m: int) -> float:
    """Natural log of the volume ``V_m`` of the unit ball of ``R^m``."""
    return 0.5 * m * math.log(math.pi) - math.lgamma(0.5 * m + 1.0)


def symmetric_sqrt(shape: FloatArray) -> FloatArray:
    """Symmetric positive definite square root ``S^{1/2}`` (so ``Σ² = S``)."""
    w, v = np.linalg.eigh(0.5 * (shape + shape.T))
    if w[0] <= 0:
        raise ParameterError(
            f"shape matrix must be positive definite; smallest eigenvalue {w[0]:.3g}"
        )
    out = (v * np.sqrt(w)) @ v.T
    return np.asarray(0.5 * (out + out.T), dtype=np.float64)


def shift_ellipsoid_center(center: FloatArray, shape: FloatArray, new_center: FloatArray
                           ) -> FloatArray:
    r"""Shape of a minimum-volume ellipsoid of the family below, centred at ``new_center``.

    The ellipsoid ``E(c, S)`` lies inside ``E(c0, (1 + t) S + (1 + 1/t) d dᵀ)`` for every
    ``t > 0`` with ``d = c − c0`` (outer bound of the Minkowski sum of ``E(0, S)`` and the
    segment ``{0, d}``). With ``q = dᵀ S⁻¹ d`` the determinant is
    ``(1 + t)^m (1 + q/t) det S``, minimised by the positive root of
    ``m t² + (m − 1) q t − q = 0``.

    Returns
    -------
    ndarray, shape (m, m)
        The shape about ``new_center``; ``S`` itself when the centres coincide.
    """
    d = center - new_center
    m = shape.shape[0]
    q = float(d @ np.linalg.solve(shape, d))
    if q <= 0.0:
        return shape.copy()
    t = (-(m - 1) * q + math.sqrt((m - 1) ** 2 * q * q + 4.0 * m * q)) / (2.0 * m)
    out = (1.0 + t) * shape + (1.0 + 1.0 / t) * np.outer(d, d)
    return np.asarray(0.5 * (out + out.T), dtype=np.float64)


@dataclass(frozen=True, eq=False)
class SetMembershipResult:
    r"""Outcome of an OBE identification: the ellipsoid and how it was obtained.

    The membership set is ``E = {θ : (θ − center)ᵀ shape⁻¹ (θ − center) <= 1}``; in the
    notation of the recursions ``shape = σ_k² P_k``.

    Attributes
    ----------
    center : ndarray, shape (m,)
    shape : ndarray, shape (m, m)
        Symmetric positive definite.
    status : IdentificationStatus
    message : str
        What happened, and what to try next when it is not a success.
    failed_sample : int or None
        Index of the first sample whose strip misses the ellipsoid.
    sample_status : ndarray of int8, shape (n,)
        A :class:`SampleStatus` code per sample.
    log_volumes : ndarray, shape (n + 1,)
        ``log`` of the ellipsoid's volume before any sample and after each one.
    centers : ndarray, shape (n + 1, m) or None
        History of the centre (``None`` when the identifier kept no history).
    shapes : ndarray, shape (n + 1, m, m) or None
        History of the shape matrix.
    unexcited_directions : ndarray, shape (m, r)
        Orthonormal directions the regressors do not reach (``r = 0`` when they span).
    running_intervals : ndarray, shape (m, 2)
        Intersection of the projections of every ellipsoid so far (prior included). Each
        ellipsoid contains the consistent set, so this is a valid and tighter bound than
        :attr:`intervals`: a minimum-volume update may widen some projection while the
        volume decreases.
    parameter_names : tuple of str
    method : str
        Name of the identifier and its criterion.
    """

    center: FloatArray
    shape: FloatArray
    status: IdentificationStatus
    message: str
    failed_sample: int | None
    sample_status: NDArray[np.int8]
    log_volumes: FloatArray
    centers: FloatArray | None
    shapes: FloatArray | None
    unexcited_directions: FloatArray
    running_intervals: FloatArray
    parameter_names: tuple[str, ...]
    method: str

    # ------------------------------------------------------------------ summaries
    @property
    def success(self) -> bool:
        """Whether ``status`` is :attr:`IdentificationStatus.SUCCESS`."""
        return self.status is IdentificationStatus.SUCCESS

    @property
    def dim(self) -> int:
        """Number of parameters ``m``."""
        return int(self.center.shape[0])

    @property
    def n_samples(self) -> int:
        """Number of samples offered to the identifier."""
        return int(self.sample_status.shape[0])

    @property
    def n_updates(self) -> int:
        """Samples that changed the ellipsoid."""
        return int(np.count_nonzero(self.sample_status == SampleStatus.UPDATED))

    @property
    def n_uninformative(self) -> int:
        """Samples that carried no information (uninformative or degenerate)."""
        return int(np.count_nonzero(
            (self.sample_status == SampleStatus.UNINFORMATIVE)
            | (self.sample_status == SampleStatus.DEGENERATE)))

    @property
    def used(self) -> NDArray[np.bool_]:
        """Mask of the samples that updated the ellipsoid, shape ``(n,)``."""
        return np.asarray(self.sample_status == SampleStatus.UPDATED)

    @property
    def volumes(self) -> FloatArray:
        """Volumes ``exp(log_volumes)`` (may underflow to 0 in high dimension)."""
        return np.exp(self.log_volumes)

    @property
    def half_widths(self) -> FloatArray:
        """Half widths of the projection on each axis, ``sqrt(S_ii)``, shape ``(m,)``."""
        return np.sqrt(np.diag(self.shape))

    @property
    def intervals(self) -> FloatArray:
        """Per-parameter intervals by projection, shape ``(m, 2)`` (lower, upper)."""
        h = self.half_widths
        return np.column_stack([self.center - h, self.center + h])

    def interval_history(self) -> FloatArray:
        """Intervals after each sample, shape ``(n + 1, m, 2)``; needs the history."""
        if self.centers is None or self.shapes is None:
            raise ParameterError("the identifier kept no history; use keep_history=True")
        h = np.sqrt(np.einsum("kii->ki", self.shapes))
        return np.stack([self.centers - h, self.centers + h], axis=-1)

    def interval_of(self, direction: ArrayLike) -> tuple[float, float]:
        """Bounds of ``lᵀθ`` over the ellipsoid: ``lᵀc ± sqrt(lᵀ S l)``."""
        l = as_vector(direction, "direction", self.dim)
        mid = float(l @ self.center)
        half = math.sqrt(max(float(l @ self.shape @ l), 0.0))
        return mid - half, mid + half

    def normalized_radius(self, theta: ArrayLike) -> float:
        """``sqrt((θ − c)ᵀ S⁻¹ (θ − c))``: at most 1 inside the set."""
        d = as_vector(theta, "theta", self.dim) - self.center
        return math.sqrt(max(float(d @ np.linalg.solve(self.shape, d)), 0.0))

    def contains(self, theta: ArrayLike, *, rtol: float = 1e-9) -> bool:
        """Whether ``θ`` lies in the ellipsoid (with a relative tolerance on the radius)."""
        return self.normalized_radius(theta) <= 1.0 + rtol

    # ------------------------------------------------------------------ conversions
    def shape_about(self, nominal: ArrayLike | None = None) -> FloatArray:
        """Shape of an ellipsoid centred at ``nominal`` that contains this one.

        ``nominal=None`` (the centre) returns ``shape`` itself; otherwise see
        :func:`shift_ellipsoid_center`.
        """
        if nominal is None:
            return self.shape.copy()
        c0 = as_vector(nominal, "nominal", self.dim)
        return shift_ellipsoid_center(self.center, self.shape, c0)

    def to_sigma(
        self,
        nominal: ArrayLike | None = None,
        *,
        relative: bool = False,
        transform: ArrayLike | None = None,
    ) -> FloatArray:
        r"""``Σ`` of the uncertain affine model (eqs 8-9), a symmetric positive definite matrix.

        The deviation ``δ = L(θ − θ_0)`` (``L = transform``, identity by default) lies in
        ``{δ : δᵀ Σ⁻² δ <= 1}``; with ``relative=True`` the deviation is divided by the
        nominal, ``δ_i = (Lθ − Lθ_0)_i / (Lθ_0)_i``, which is the paper's parameterisation
        ``A(δ) = A0 + Σ δ_i A_i`` with ``A_i`` the nominal's contribution.

        Parameters
        ----------
        nominal : array_like, shape (m,), optional
            ``θ_0``; the centre by default. Another nominal gives the minimum-volume
            enclosing ellipsoid of :func:`shift_ellipsoid_center`, which is larger.
        relative : bool
            Divide by the nominal (each ``(Lθ_0)_i`` must be nonzero).
        transform : array_like, shape (p, m), optional
            A full-row-rank linear map to the model's parameters (e.g. the input gain
            ``a = 2 k3 θ_tr0 + k2 + k4 Ω`` of eq 6 as one row).

        Returns
        -------
        ndarray, shape (p, p)
            ``Σ`` with ``Σ² = D⁻¹ L S_0 Lᵀ D⁻¹`` (``D = diag(Lθ_0)`` or the identity).
        """
        c0 = self.center if nominal is None else as_vector(nominal, "nominal", self.dim)
        s0 = self.shape_about(c0)
        L = np.eye(self.dim) if transform is None else as_matrix(transform, "transform",
                                                                 (None, self.dim))
        s = L @ s0 @ L.T
        if relative:
            scale = L @ c0
            if np.any(scale == 0):
                raise ParameterError(
                    f"relative uncertainty needs a nonzero nominal; L θ_0 = {scale}")
            s = s / np.outer(scale, scale)
        if np.linalg.matrix_rank(s) < s.shape[0]:
            raise DimensionError("transform must have full row rank to give a definite Σ")
        return symmetric_sqrt(s)

    def to_ellipsoid(
        self,
        nominal: ArrayLike | None = None,
        *,
        relative: bool = False,
        transform: ArrayLike | None = None,
    ) -> Ellipsoid:
        """The :class:`~adaptive_hinf.models.Ellipsoid` ``Δ`` with the ``Σ`` of :meth:`to_sigma`."""
        return Ellipsoid(self.to_sigma(nominal, relative=relative, transform=transform))
