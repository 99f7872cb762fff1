"""The seam of Step 2: what a synthesis method and an LMI back-end of
:class:`~adaptive_hinf.synthesis.VariableGainProblem` are.

A *method* says which LMIs stand for Theorem 1 (the corner pairs of Remark 2, a
relaxation, ...) and builds them in one or more *formulations* (``"conic"``: the NumPy
conic data of :class:`~._clarabel_backend.LMIFamily`; ``"cvxpy"``: a
:class:`~._cvxpy_backend.CvxpyLMIProblem`). A *back-end* solves one formulation and hands
the raw solution back to the problem, which turns it into gains and certifies it. Each
declares what it supports, and :class:`VariableGainProblem` refuses any other combination
with a :class:`~adaptive_hinf.ParameterError` before it solves anything.

A new method or back-end is one module that defines a :class:`SynthesisMethod` or
:class:`SynthesisBackend` and one line in :mod:`._registry` (cvxpy's solver list is the
model). The problem code never names a method or a back-end.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol

from .._exceptions import ParameterError
from .._validation import FloatArray

if TYPE_CHECKING:
    from ..models import AugmentedSystem, Ellipsoid, PerformanceWeights, VertexSet
    from .result import DesignStatus, VariableGainDesign

__all__ = ["Formulation", "GainCondition", "PreparedProblem", "RawSolution",
           "SynthesisBackend", "SynthesisMethod", "SynthesisOptions"]


class SynthesisOptions(Protocol):
    """What methods and back-ends read of ``VariableGainOptions``."""

    @property
    def strictness(self) -> float: ...
    @property
    def vertices(self) -> VertexSet: ...
    @property
    def gain_bound(self) -> float | None: ...
    @property
    def certify(self) -> bool: ...
    @property
    def diagnose(self) -> bool: ...
    @property
    def solver(self) -> str: ...
    @property
    def solver_options(self) -> dict[str, Any]: ...


class PreparedProblem(Protocol):
    """What methods and back-ends use of a ``VariableGainProblem`` (so that they depend
    on this interface, not on the module that dispatches to them)."""

    @property
    def aug(self) -> AugmentedSystem: ...
    @property
    def options(self) -> SynthesisOptions: ...
    @property
    def method(self) -> str: ...
    @property
    def method_spec(self) -> SynthesisMethod: ...

    def corner_pairs(self, ellipsoid: Ellipsoid, K_fixed: FloatArray | None = None
                     ) -> tuple[FloatArray, FloatArray]: ...

    def _finish(self, ellipsoid: Ellipsoid, w: PerformanceWeights, k0: FloatArray | None,
                kk: FloatArray | None, raw: RawSolution, info: dict[str, Any]
                ) -> VariableGainDesign: ...

    def _failed(self, ellipsoid: Ellipsoid, w: PerformanceWeights, k0: FloatArray | None,
                kk: FloatArray | None, status: DesignStatus, message: str,
                info: dict[str, Any], n_lmis: int) -> VariableGainDesign: ...

#: Builds one formulation of a method's LMIs: ``(problem, ellipsoid, weights, K0, K)``
#: with ``K0`` None when co-designed and ``K`` None when the variable gains are free.
Formulation = Callable[
    ["PreparedProblem", "Ellipsoid", "PerformanceWeights", "FloatArray | None",
     "FloatArray | None"], Any]

#: Solves: ``(problem, ellipsoid, weights, K0, K, gain)``, ``gain`` the gain condition
#: added to the LMIs (:class:`GainCondition`; None without one). Returns the problem's
#: finished design (``problem._finish``) or its failed design (``problem._failed``).
Solver = Callable[
    ["PreparedProblem", "Ellipsoid", "PerformanceWeights", "FloatArray | None",
     "FloatArray | None", "GainCondition | None"], "VariableGainDesign"]

#: Cap on ``μ`` when it is a variable (:class:`GainCondition` with ``mu=None``): the top of
#: the ``μ`` grid of the gain bound, so that ``max μ`` stays bounded.
MU_CAP = 1e3


@dataclass(frozen=True)
class GainCondition:
    """The sufficient condition ``X ≽ μI``, ``||Y_b||₂ <= κμ`` on a co-designed gain
    (so ``||K_b||₂ = ||Y_b X⁻¹||₂ <= κ``), added to Theorem 1's LMIs by a back-end.

    Attributes
    ----------
    kappa : float
        ``κ``.
    mu : float, optional
        A fixed floor ``μ`` (the gain bound's grid, objective ``min δ`` kept). None: ``μ``
        is a decision variable (``0 <= μ <= MU_CAP``), the objective ``max μ`` and
        ``δ <= delta_max``: the feasibility test of the least-gain stage (convex for fixed
        ``κ``; its least ``κ`` is found by bisection).
    delta_max : float, optional
        ``δ = γ² <= delta_max`` (with ``mu=None``).
    all_gains : bool
        ``Y_b`` is ``Y0`` alone (False: ``VariableGainOptions.gain_bound``) or every ``Y``
        variable stacked, ``[Y0; Y1; …]`` (True: the least-gain stage bounds ``K0`` and
        the co-designed ``K1..KN`` together).
    """

    kappa: float
    mu: float | None = None
    delta_max: float | None = None
    all_gains: bool = False


@dataclass(frozen=True)
class RawSolution:
    """A back-end's answer before certification: ``X``, ``Y0 = K0 X`` (None when ``K0``
    was given), ``Y_i = K_i X`` (None when the gains were given) and ``δ = γ²``."""

    X: FloatArray
    Y0: FloatArray | None
    Y: FloatArray | None
    delta: float


@dataclass(frozen=True)
class SynthesisMethod:
    """A way of writing Theorem 1 as LMIs.

    Attributes
    ----------
    name : str
        The ``method=`` value.
    summary : str
        One line for error messages and docs.
    formulations : mapping of str to callable
        ``{"conic": build, "cvxpy": build}`` (either may be missing): each builds the
        method's LMIs for the back-ends that solve that formulation (:data:`Formulation`).
    vertex_sets : frozenset of str
        The ``VariableGainOptions.vertices`` it implements (``"box"``, ``"polytope"``).
    evaluates_given_gains : bool
        Whether it can find ``X`` for given gains ``K`` (``evaluate_variable_gains``).
    relaxation : bool
        A sufficient relaxation of the vertex LMIs: its level is an upper bound, said so
        in the design's message and ``info["gamma_relaxation"]``.
    """

    name: str
    summary: str
    formulations: Mapping[str, Formulation]
    vertex_sets: frozenset[str] = frozenset({"box"})
    evaluates_given_gains: bool = False
    relaxation: bool = False

    def check(self, backend: SynthesisBackend, options: SynthesisOptions) -> None:
        """Refuse a back-end or options this method does not implement.

        Raises
        ------
        ParameterError
            The back-end's formulation is not built, or ``options.vertices`` is not
            supported.
        """
        if backend.formulation not in self.formulations:
            have = sorted(self.formulations)
            raise ParameterError(
                f"method={self.name!r} ({self.summary}) has no {backend.formulation!r} "
                f"formulation for backend={backend.name!r}; it is built for "
                f"{', '.join(have)}")
        if options.vertices not in self.vertex_sets:
            raise ParameterError(
                f"method={self.name!r} ({self.summary}) does not implement "
                f"VariableGainOptions(vertices={options.vertices!r}); it supports "
                + ", ".join(repr(v) for v in sorted(self.vertex_sets))
                + " (method='vertex' implements every vertex set)")

    def build(self, formulation: str, problem: PreparedProblem, ellipsoid: Ellipsoid,
              weights: PerformanceWeights, K0: FloatArray | None, K: FloatArray | None
              ) -> Any:
        """The LMIs in ``formulation`` (checked by :meth:`check` first)."""
        return self.formulations[formulation](problem, ellipsoid, weights, K0, K)


@dataclass(frozen=True)
class SynthesisBackend:
    """A solver for one formulation of a method's LMIs.

    Attributes
    ----------
    name : str
        The ``backend=`` value.
    formulation : str
        The formulation it solves (``"conic"``, ``"cvxpy"``).
    solve : callable
        :data:`Solver`.
    summary : str
    """

    name: str
    formulation: str
    solve: Solver
    summary: str = ""
