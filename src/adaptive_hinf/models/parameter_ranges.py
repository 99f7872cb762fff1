r"""Physical parameter ranges to the affine model of eq (7), with the error stated.

A vehicle's data sheet gives ranges of physical parameters (an inertia ``I_zz`` from -20 %
to +25 %, a moment coefficient ``k_m`` ±30 %, a payload), and its linear model depends on
them nonlinearly (``b = k_m / I_zz``). :func:`affine_model_from_ranges` turns such a model
into the affine structure ``A(θ) = A_c + Σ θ_j A_j`` (and ``B``, ``B_ω``) with ``θ`` in the
box ``[-1, 1]^k``:

* the model is evaluated on a grid of the physical box (``grid`` points per parameter, the
  corners included);
* every matrix entry that varies gets its range ``[min, max]`` over the grid, the
  *recentred* nominal is the middle of the ranges (not the nominal parameters), and each
  entry becomes ``c_e + h_e θ``;
* entries whose normalised deviations coincide (up to sign) at every grid point share one
  ``θ_j`` (``a`` and ``b`` both ``∝ 1/I_zz`` with nothing else varying give one parameter).

What the model covers: every grid point is an admissible ``θ`` (``|θ_j| <= 1``) at which the
affine model reproduces the physical matrices to within ``max_error`` (0 up to rounding
unless entries were merged whose relation is not exact). Between grid points the entry
ranges are exact when each entry is monotone in each parameter (products and quotients of
positive parameters are); ``extremes_at_corners`` reports whether the grid extremes sit at
corners, which is what that assumption predicts. The box in ``θ`` is larger than the image
of the physical box (the entries are treated as independent): that is the conservatism, and
:meth:`~adaptive_hinf.models.Ellipsoid.from_box` adds the ellipsoid's (Σ = sqrt(k) I).
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .._exceptions import ParameterError
from .._validation import FloatArray, as_matrix
from .parameter_sets import Ellipsoid
from .uncertain_system import UncertainAffineSystem

__all__ = ["RangeModel", "affine_model_from_ranges"]

ModelFunction = Callable[..., tuple[ArrayLike, ArrayLike, ArrayLike]]


@dataclass(frozen=True, eq=False)
class RangeModel:
    """Outcome of :func:`affine_model_from_ranges`.

    Attributes
    ----------
    system : UncertainAffineSystem
        The affine model, ``θ ∈ [-1, 1]^k`` (recentred nominal ``θ = 0``).
    ellipsoid : Ellipsoid
        ``Ellipsoid.from_box(ones(k))``: Σ = sqrt(k) I, through the corners of the box.
    entries : tuple of str
        For each ``θ_j``, the entries it moves, e.g. ``"A[1,1]"``, ``"-B[1,0]"``.
    entry_ranges : dict
        ``"A[1,1]" -> (min, max)`` over the grid.
    max_error : float
        ``max |M(p) - M_affine(θ(p))|`` over the grid points (absolute).
    extremes_at_corners : bool
        Whether every entry's extremes over the grid occur at corners of the box.
    n_grid_points : int
    """

    system: UncertainAffineSystem
    ellipsoid: Ellipsoid
    entries: tuple[str, ...]
    entry_ranges: dict[str, tuple[float, float]]
    max_error: float
    extremes_at_corners: bool
    n_grid_points: int

    def describe(self) -> str:
        """A few lines for a report: the parameters, the error, the conservatism."""
        lines = [f"θ_{j + 1}: {e}" for j, e in enumerate(self.entries)]
        lines.append(f"max error of the affine model on the {self.n_grid_points}-point grid: "
                     f"{self.max_error:.3g}")
        lines.append("entry extremes at the corners of the physical box: "
                     + ("yes" if self.extremes_at_corners else
                        "NO (an entry is not monotone: ranges are grid ranges only)"))
        lines.append(f"Δ = ellipsoid through the corners of [-1, 1]^{len(self.entries)} "
                     f"(Σ = sqrt({len(self.entries)}) I), "
                     f"{self.ellipsoid.box_volume_ratio(np.ones(len(self.entries))):.3g}× "
                     "the box's volume")
        return "\n".join(lines)


def affine_model_from_ranges(
    model: ModelFunction,
    ranges: Mapping[str, tuple[float, float]],
    C1: ArrayLike,
    *,
    grid: int = 5,
    rtol: float = 1e-9,
    state_names: Sequence[str] = (),
) -> RangeModel:
    r"""The affine model of eq (7) over physical parameter ranges (module docstring).

    Parameters
    ----------
    model : callable
        ``model(**params) -> (A, B, B_ω)``, the linear model at physical parameter values.
    ranges : mapping
        ``name -> (low, high)`` with ``low < high`` (the keyword arguments of ``model``).
    C1 : array_like, shape (p, n)
    grid : int
        Points per parameter (``>= 2``; the corners are always included).
    rtol : float
        Entries varying less than ``rtol`` times the largest entry are constant; merged
        deviations must agree to ``rtol``.
    state_names : sequence of str, optional

    Returns
    -------
    RangeModel

    Examples
    --------
    A yaw-rate loop ``ṙ = (−d r + k τ)/I`` with ``I`` from −20 % to +25 % and ``k`` ±30 %:

    >>> def yaw(I, k):
    ...     return [[-6.45e-3 / I]], [[k / I]], [[1.0]]
    >>> rm = affine_model_from_ranges(yaw, {"I": (0.8, 1.25), "k": (0.7, 1.3)}, [[1.0]])
    >>> rm.entries, rm.max_error < 1e-12, rm.extremes_at_corners
    (('A[0,0]', 'B[0,0]'), True, True)
    """
    if not ranges:
        raise ParameterError("ranges must name at least one parameter")
    names = list(ranges)
    bounds = []
    for name in names:
        lo, hi = (float(v) for v in ranges[name])
        if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
            raise ParameterError(f"ranges[{name!r}] must be (low, high) with low < high; "
                                 f"got {ranges[name]!r}")
        bounds.append((lo, hi))
    if int(grid) < 2:
        raise ParameterError(f"grid must be >= 2; got {grid}")
    axes = [np.linspace(lo, hi, int(grid)) for lo, hi in bounds]
    points = list(itertools.product(*axes))
    corner = np.array([all(v in (lo, hi) for v, (lo, hi) in zip(p, bounds, strict=True))
                       for p in points])
    mats = []
    for p in points:
        a, b, bw = model(**dict(zip(names, p, strict=True)))
        mats.append((as_matrix(a, "A"), as_matrix(b, "B"), as_matrix(bw, "Bw")))
    a0, b0, bw0 = mats[0]
    shapes = [a0.shape, b0.shape, bw0.shape]
    flat = np.array([np.concatenate([m.ravel() for m in trio]) for trio in mats])
    labels = [f"{key}[{i},{j}]" for key, shp in zip(("A", "B", "Bw"), shapes, strict=True)
              for i in range(shp[0]) for j in range(shp[1])]
    lo_e, hi_e = flat.min(axis=0), flat.max(axis=0)
    scale = max(float(np.max(np.abs(flat))), 1e-300)
    centre = 0.5 * (lo_e + hi_e)
    half = 0.5 * (hi_e - lo_e)
    varying = [e for e in range(flat.shape[1]) if half[e] > rtol * scale]
    if not varying:
        raise ParameterError("no matrix entry varies over the ranges: the model is certain")
    dev = {e: (flat[:, e] - centre[e]) / half[e] for e in varying}
    groups: list[tuple[int, list[tuple[int, float]]]] = []
    for e in varying:
        for lead, members in groups:
            for sign in (1.0, -1.0):
                if np.allclose(dev[e], sign * dev[lead], rtol=0.0, atol=1e6 * rtol):
                    members.append((e, sign))
                    break
            else:
                continue
            break
        else:
            groups.append((e, [(e, 1.0)]))
    k = len(groups)
    dirs = np.zeros((k, flat.shape[1]))
    theta = np.zeros((len(points), k))
    entries = []
    for j, (lead, members) in enumerate(groups):
        for e, sign in members:
            dirs[j, e] = sign * half[e]
        theta[:, j] = dev[lead]
        entries.append(", ".join(("" if s > 0 else "-") + labels[e] for e, s in members))
    approx = centre[None, :] + theta @ dirs
    max_error = float(np.max(np.abs(approx - flat)))
    at_corners = True
    for e in varying:
        for extreme in (lo_e[e], hi_e[e]):
            hit = np.isclose(flat[:, e], extreme, rtol=0.0, atol=rtol * scale)
            at_corners = at_corners and bool(np.any(hit & corner))
    sizes = [int(np.prod(s)) for s in shapes]
    offs = np.cumsum([0, *sizes])

    def unflat(vec: FloatArray, i: int) -> FloatArray:
        return np.asarray(vec[offs[i]:offs[i + 1]].reshape(shapes[i]), dtype=np.float64)

    system = UncertainAffineSystem(
        unflat(centre, 0), [unflat(dirs[j], 0) for j in range(k)], unflat(centre, 1),
        unflat(centre, 2), C1, B=[unflat(dirs[j], 1) for j in range(k)],
        Bw=[unflat(dirs[j], 2) for j in range(k)], state_names=tuple(state_names),
        parameter_names=tuple(f"θ{j + 1}" for j in range(k)))
    return RangeModel(system=system, ellipsoid=Ellipsoid.from_box(np.ones(k)),
                      entries=tuple(entries),
                      entry_ranges={labels[e]: (float(lo_e[e]), float(hi_e[e]))
                                    for e in varying},
                      max_error=max_error, extremes_at_corners=at_corners,
                      n_grid_points=len(points))
