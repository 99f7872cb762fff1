"""Parameter sets: the ellipsoid of eqs (8)-(9) and its bounding box (Remark 2)."""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from .._exceptions import DimensionError, ParameterError
from .._validation import FloatArray, as_finite_array, as_vector, check_symmetric

__all__ = ["Box", "Ellipsoid", "VertexSet"]

#: ``"box"``: the ``2^N`` corners of the bounding box (Remark 2, the paper's choice);
#: ``"polytope"``: the vertices of the tighter circumscribing polytope of
#: :meth:`Ellipsoid.circumscribing_vertices`.
VertexSet = Literal["box", "polytope"]
_VERTEX_SETS = ("box", "polytope")


def _unit_directions(dim: int) -> FloatArray:
    """The ``3^N - 1`` directions ``d ∈ {-1, 0, 1}^N, d ≠ 0``, normalised, shape (3^N-1, N)."""
    dirs = np.array([d for d in itertools.product((-1.0, 0.0, 1.0), repeat=dim) if any(d)])
    return np.asarray(dirs / np.linalg.norm(dirs, axis=1, keepdims=True), dtype=np.float64)



@dataclass(frozen=True, eq=False)
class Box:
    """Axis-aligned box ``{θ : |θ_i| <= h_i}`` centred at zero.

    Parameters
    ----------
    half_widths : array_like, shape (N,)
        Non-negative half widths ``h_i``.
    """

    half_widths: FloatArray

    def __init__(self, half_widths: ArrayLike) -> None:
        h = as_vector(half_widths, "half_widths")
        if np.any(h < 0):
            raise ParameterError(f"half_widths must be >= 0; got {h}")
        h.setflags(write=False)
        object.__setattr__(self, "half_widths", h)

    @property
    def dim(self) -> int:
        """Dimension ``N``."""
        return int(self.half_widths.shape[0])

    def vertices(self, coordinates: tuple[int, ...] | None = None) -> FloatArray:
        """Corners of the box, shape ``(2**k, N)``.

        Only the listed ``coordinates`` take the values ``±h_i``; the others are held at 0.
        The corners are ordered as ``itertools.product((-1, 1), repeat=k)``.
        """
        coords = tuple(range(self.dim)) if coordinates is None else tuple(coordinates)
        out = np.zeros((2 ** len(coords), self.dim))
        for row, signs in enumerate(itertools.product((-1.0, 1.0), repeat=len(coords))):
            out[row, list(coords)] = np.asarray(signs) * self.half_widths[list(coords)]
        return out

    def contains(self, theta: ArrayLike, *, rtol: float = 1e-9) -> bool:
        """Whether ``θ`` lies in the box (with a relative tolerance)."""
        th = as_vector(theta, "theta", self.dim)
        return bool(np.all(np.abs(th) <= self.half_widths * (1 + rtol) + rtol))


@dataclass(frozen=True, eq=False)
class Ellipsoid:
    r"""Ellipsoid ``Δ = {θ : θᵀ Σ⁻² θ <= 1}`` centred at zero (eqs 8-9).

    Parameters
    ----------
    sigma : array_like, shape (N,) or (N, N)
        The size ``Σ``: a vector of positive semi-axes (the paper's diagonal
        ``Σ = diag(σ_1..σ_N)``) or a symmetric positive definite matrix (an ellipsoid
        whose axes are not aligned, as set-membership identification produces).

    Notes
    -----
    With a full symmetric ``Σ`` the adaptive law (17) and the inequality behind Theorem 1,
    ``|gᵀθ| <= ||Σ g|| ||Σ⁻¹θ|| <= ||Σ g||``, hold unchanged.

    Examples
    --------
    >>> E = Ellipsoid([0.5, 0.3, 0.2])
    >>> E.bounding_box().half_widths
    array([0.5, 0.3, 0.2])
    >>> float(E.normalized_radius([0.5, 0, 0]))
    1.0
    """

    sigma: FloatArray

    def __init__(self, sigma: ArrayLike) -> None:
        s = as_finite_array(sigma, "Sigma")
        if s.ndim == 0:
            s = s.reshape(1)
        if s.ndim == 1:
            if s.size == 0:
                raise DimensionError("Sigma must have at least one entry")
            if np.any(s <= 0):
                raise ParameterError(
                    f"Sigma must be positive (semi-axes of the ellipsoid); got {s}. "
                    "A parameter that is known exactly should be removed from the model."
                )
            mat = np.diag(s)
        elif s.ndim == 2:
            mat = check_symmetric(s, "Sigma", rtol=1e-9)
            eig = np.linalg.eigvalsh(mat)
            if eig[0] <= 0:
                raise ParameterError(
                    f"Sigma must be positive definite; its smallest eigenvalue is {eig[0]:.3g}"
                )
        else:
            raise DimensionError(f"Sigma must be a vector or a square matrix; got {s.shape}")
        mat.setflags(write=False)
        object.__setattr__(self, "sigma", mat)

    @property
    def dim(self) -> int:
        """Dimension ``N``."""
        return int(self.sigma.shape[0])

    @property
    def is_diagonal(self) -> bool:
        """Whether ``Σ`` is diagonal (axis-aligned ellipsoid)."""
        return bool(np.all(self.sigma == np.diag(np.diag(self.sigma))))

    @property
    def sigma_squared(self) -> FloatArray:
        """``Σ²``, the shape matrix of the ellipsoid."""
        return self.sigma @ self.sigma

    def normalized_radius(self, theta: ArrayLike) -> float:
        """``sqrt(θᵀ Σ⁻² θ)``: at most 1 inside the set, exactly 1 on its boundary."""
        th = as_vector(theta, "theta", self.dim)
        return float(np.linalg.norm(np.linalg.solve(self.sigma, th)))

    def contains(self, theta: ArrayLike, *, rtol: float = 1e-9) -> bool:
        """Whether ``θᵀ Σ⁻² θ <= 1`` (with a relative tolerance)."""
        return self.normalized_radius(theta) <= 1.0 + rtol

    def bounding_box(self) -> Box:
        """Smallest axis-aligned box containing the ellipsoid (Remark 2).

        Half widths are ``sqrt((Σ²)_ii)``, which equal ``σ_i`` for a diagonal ``Σ``.
        """
        return Box(np.sqrt(np.diag(self.sigma_squared)))

    @classmethod
    def from_box(cls, half_widths: ArrayLike) -> Ellipsoid:
        r"""The smallest ellipsoid containing the box ``{θ : |θ_i| <= h_i}``.

        Its semi-axes are ``Σ = sqrt(N) diag(h)`` and it passes through the ``2^N``
        corners of the box (the Löwner-John ellipsoid of a box, by its symmetry).

        Parameters
        ----------
        half_widths : array_like, shape (N,)
            Positive half widths, e.g. the normalised ranges of a recentred model (1 each).

        Notes
        -----
        *Conservatism.* Δ is larger than the box: its volume is
        :meth:`box_volume_ratio` times the box's (1.57 for N = 2, 2.72 for N = 3), and it
        reaches ``sqrt(N) h_i`` along each axis, where the box stops at ``h_i``. The
        bounding box of Δ (Remark 2) is the box scaled by ``sqrt(N)``: its corners lie
        outside Δ (``θᵀΣ⁻²θ = N``), which is why vertex conditions on it are conservative
        (use ``vertices="polytope"``) and why the necessary checks of the sampled
        controller look at Δ and ∂Δ, the set law (17) reaches, not at those corners.

        Examples
        --------
        >>> E = Ellipsoid.from_box([1.0, 1.0])
        >>> E.sigma.diagonal().round(4), round(E.box_volume_ratio([1.0, 1.0]), 4)
        (array([1.4142, 1.4142]), 1.5708)
        """
        h = as_vector(half_widths, "half_widths")
        if np.any(h <= 0):
            raise ParameterError(f"half_widths must be positive; got {h}")
        return cls(math.sqrt(h.size) * h)

    def box_volume_ratio(self, half_widths: ArrayLike) -> float:
        """``vol(Δ) / vol(box)`` for the box of ``half_widths`` (Δ's excess over it)."""
        h = as_vector(half_widths, "half_widths", self.dim)
        n = self.dim
        ball = math.pi ** (n / 2) / math.gamma(n / 2 + 1)
        return float(ball * abs(np.linalg.det(self.sigma)) / np.prod(2.0 * h))

    def circumscribing_vertices(self, kind: VertexSet = "polytope") -> FloatArray:
        r"""Vertices of a polytope containing Δ, shape ``(V, N)``.

        ``"box"``: the ``2^N`` corners of :meth:`bounding_box` (Remark 2), at normalised
        radius up to ``sqrt(N)``. ``"polytope"``: ``Σ`` times the vertices of the
        intersection of the ``3^N - 1`` half-spaces tangent to the unit ball at the
        directions ``d/‖d‖``, ``d ∈ {-1, 0, 1}^N \ {0}`` (for ``N = 2`` the regular
        octagon, vertices at radius ``1/cos(π/8) = 1.082`` instead of ``sqrt 2``; for
        ``N = 1`` the interval itself). Both contain Δ (every facet is tangent to or
        outside ∂Δ; :func:`~adaptive_hinf.synthesis.certificate.check_vertices_contain`
        verifies it in NumPy). For a full (non-diagonal) ``Σ`` the box uses the axis
        widths of Δ; the polytope is built in Σ's whitened coordinates.

        Notes
        -----
        LMI (16) and the sampled-data LMIs are bi-affine in ``(θ, θ̂)`` (affine in ``θ``
        for fixed ``θ̂`` and conversely), so negativity at the pairs of vertices of any
        polytope containing Δ implies it on Δ × Δ: the box of Remark 2 is one choice and a
        tighter polytope is sound as well.
        """
        if kind not in _VERTEX_SETS:
            raise ParameterError(f"vertices must be one of {_VERTEX_SETS}; got {kind!r}")
        if kind == "box" or self.dim == 1:
            return self.bounding_box().vertices()
        from scipy.spatial import HalfspaceIntersection

        dirs = _unit_directions(self.dim)
        halfspaces = np.hstack([dirs, -np.ones((dirs.shape[0], 1))])  # d·u - 1 <= 0
        hs = HalfspaceIntersection(halfspaces, np.zeros(self.dim))
        u = np.asarray(hs.intersections, dtype=np.float64)
        u = np.unique(np.round(u, 12), axis=0)
        return np.asarray(u @ self.sigma.T, dtype=np.float64)

    def boundary_samples(self, *, interior: bool = False) -> FloatArray:
        """Points of ∂Δ (and, with ``interior``, of Δ) for the frozen necessary checks.

        The ``3^N - 1`` points ``Σ d/‖d‖``, ``d ∈ {-1, 0, 1}^N, d ≠ 0`` (for ``N = 1``:
        ``±σ``): the axis and diagonal directions of ∂Δ, where law (17) puts ``θ̂``. With
        ``interior`` the centre ``0`` and the same directions at half radius are added.
        Shape ``(S, N)``.
        """
        pts = _unit_directions(self.dim) @ self.sigma.T
        if interior:
            pts = np.vstack([pts, np.zeros((1, self.dim)), 0.5 * pts])
        return np.asarray(pts, dtype=np.float64)

    def boundary_point(self, direction: ArrayLike | None = None) -> FloatArray:
        """A point ``Σ v / ||v||`` on the boundary (default ``v = (1, ..., 1)``)."""
        v = np.ones(self.dim) if direction is None else as_vector(direction, "direction",
                                                                   self.dim)
        norm = float(np.linalg.norm(v))
        if norm == 0:
            raise ParameterError("direction must be nonzero")
        return np.asarray(self.sigma @ (v / norm), dtype=np.float64)

    def sample(self, rng: np.random.Generator, size: int, *, boundary: bool = False
               ) -> FloatArray:
        """Uniform samples in the ellipsoid (or on its boundary), shape ``(size, N)``."""
        g = rng.standard_normal((size, self.dim))
        g /= np.linalg.norm(g, axis=1, keepdims=True)
        if not boundary:
            g *= rng.random((size, 1)) ** (1.0 / self.dim)
        return np.asarray(g @ self.sigma.T, dtype=np.float64)
