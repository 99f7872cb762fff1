"""Step 2 of the paper's algorithm: the variable gains of Theorem 1 (LMI 16), one entry
point with the method (corner pairs or the scaled relaxation) and the back-end (Clarabel
called directly, or cvxpy) as arguments, and the prepared problem behind it."""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field, replace
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike

from .._exceptions import DimensionError, ParameterError
from .._validation import FloatArray, as_matrix, as_matrix_stack, as_positive_scalar
from ..models import AugmentedSystem, Ellipsoid, PerformanceWeights, VertexSet
from ._method_base import GainCondition, RawSolution, SynthesisBackend, SynthesisMethod
from ._nominal_finish import gain_report
from ._norms import is_hurwitz
from ._registry import synthesis_backend, synthesis_method
from ._vertex_method import lmi16_family
from .certificate import (
    certify_variable_gains,
    collinear_groups,
    corner_pairs,
    group_corners,
    relevant_coordinates,
    vertex_pairs,
)
from .nominal_lmi import DEFAULT_SUBOPTIMALITY, suboptimal_level
from .result import DesignStatus, VariableGainDesign

logger = logging.getLogger("adaptive_hinf.synthesis.variable_gain")

#: Sample time against which a co-designed ``K0`` is judged when the user gave none
#: (``VariableGainOptions.sample_time``): the fastest servo rate of the airframes this
#: package is for (1 kHz).
REFERENCE_SAMPLE_TIME = 1e-3

__all__ = [
    "Backend",
    "DesignComparison",
    "Method",
    "VariableGainOptions",
    "VariableGainProblem",
    "compare_designs",
    "evaluate_variable_gains",
    "lmi16_family",
    "robust_state_feedback",
    "variable_gain_synthesis",
]

#: The built-in methods: ``"vertex"``: LMI (16) at the corner pairs (Remark 2);
#: ``"scaled"``: the ``2^N``-LMI D-scaling relaxation (sufficient, for large ``N``). Every
#: method is registered in ``synthesis/_registry.py``, which is what is accepted.
Method = Literal["vertex", "scaled"]
#: The built-in back-ends: ``"clarabel"``: conic data built in NumPy, Clarabel called
#: directly (default); ``"cvxpy"``: the same problem written in cvxpy.
Backend = Literal["clarabel", "cvxpy"]


@dataclass(frozen=True)
class VariableGainOptions:
    """Options of :func:`variable_gain_synthesis` and :class:`VariableGainProblem`.

    Attributes
    ----------
    prune : bool
        Drop corner pairs on which LMI (16) does not depend (default True). The certificate
        always checks all ``4^N`` pairs.
    strictness : float
        ``LMI ≼ -strictness·I`` and ``X ≽ strictness·I`` stand in for the strict
        inequalities.
    certificate_rtol : float
        Relative slack between the certified γ and the level at which LMI (16) is checked.
    certify : bool
        Run the independent certificate (default True). Without it the status is
        ``OPTIMAL`` on the solver's word only, which the certificate exists to avoid; it is
        meant for inner loops that certify the final design themselves.
    diagnose : bool
        When the Clarabel back-end ends without a certified design, solve the cvxpy
        formulation of the same problem, with its retry at Clarabel's own tolerances and
        its phase-1 infeasibility diagnosis, and return that (default True);
        ``info["fallback"]`` says why it ran.
    solver : str
        The cvxpy solver of the cvxpy back-end and of the diagnosis (default
        ``"CLARABEL"``).
    solver_options : dict
        Clarabel settings for the Clarabel back-end (overriding the tight defaults, gap
        and feasibility tolerances 1e-9), or keyword arguments of ``cvxpy.Problem.solve``
        for the cvxpy back-end.
    gain_bound : float, optional
        Enforce ``||K0||₂ <= gain_bound`` on a co-designed ``K0`` (``K0=None``,
        :func:`robust_state_feedback`) through the sufficient condition ``X ≽ μI``,
        ``||Y0||₂ <= gain_bound·μ``, with ``μ`` searched on a log grid from 1e-6 to 1e3
        (as ``NominalHinfOptions.gain_bound``; conservative). Exclusive with a positive
        ``suboptimality``: with a bound, the design is the least γ under it.
    suboptimality : float, optional
        How a co-designed ``K0`` is sized when no ``gain_bound`` is given. The minimum-γ
        co-design of a plant whose output does not weigh ``u`` alone approaches its
        infimum with unbounded gains (on the paper's problem ``||K0||₂ = 2.6e8``, a
        nominal pole at 1.8e8 rad/s). So, as Step 1 does
        (:func:`~adaptive_hinf.synthesis.nominal_lmi.suboptimal_level`), the design is
        found in two stages: the minimum ``γ_min``, then, at ``γ <= (1 + suboptimality)
        γ_min``, the least ``κ`` of the sufficient condition ``X ≽ μI``,
        ``||[Y0; Y1; …]||₂ <= κμ`` (so ``||[K0; K1; …]||₂ <= κ``; ``μ`` a variable,
        quasi-convex in ``κ``, bisected on ``log κ`` to 10 %, about ten more solves).
        Default (None): :data:`~adaptive_hinf.synthesis.nominal_lmi.DEFAULT_SUBOPTIMALITY`
        (5 %) without ``gain_bound``, 0 with one. ``0``: the minimum-γ design itself
        (what earlier versions returned). ``info`` then holds ``gamma_min`` (the solver's
        minimum), ``suboptimality``, ``level``, ``kappa`` and ``minimum_gamma_design``
        (its ``gain_norm``, ``bandwidth``). A given ``K0`` is not affected (it is sized
        in Step 1).
    scaling : {"auto", "balance", "none"}
        Diagonal state and input scaling inside the solver, ``x̄ = T x̃``, ``u = S ũ``
        (powers of 2): ``T`` balances the closed loop ``|Ā0 + B̄0K0|`` (``|Ā0| + |B̄0|``
        when co-designing; ``scipy.linalg.matrix_balance``), ``S`` normalises the
        columns of ``T⁻¹B̄0``. LMI (16) is invariant under the congruence (``X = T X̃ T``,
        ``K_i = S K̃_i T⁻¹``), and the certificate is computed in the user's coordinates.
        ``"auto"`` (default) solves unscaled and retries scaled when the solver fails
        (the paper's figures are unchanged); ``"balance"`` always scales; ``"none"``
        never. Plants whose time scales differ by 10³ (a 5 ms actuator beside a 1 s mode)
        or whose inputs are in small units need it. Not applied with ``gain_bound``.
    sample_time : float, optional
        The period (s) the controller will run at: a co-designed ``K0`` warns (``info[
        "warnings"]``, the message and the log) when its nominal closed loop is too fast
        for it, ``ω_max h > 1`` (as ``NominalHinfOptions.sample_time``). Default:
        :data:`REFERENCE_SAMPLE_TIME` (1 ms).
    vertices : {"box", "polytope"}
        The polytope containing Δ whose vertex pairs carry LMI (16): ``"box"`` (default,
        Remark 2, the paper's 4^N corner pairs) or ``"polytope"``, the tighter
        circumscribing polytope of :meth:`~adaptive_hinf.models.Ellipsoid.circumscribing_vertices`
        (for N = 2 an octagon through radius 1.08 instead of the box corners at sqrt 2):
        less conservative where Σ makes the box much larger than Δ, more pairs. Sound
        either way (LMI (16) is bi-affine in ``(θ, θ̂)``); the certificate checks the same
        set. Both built-in methods implement both (the scaled method takes ``θ̂`` at the
        polytope's vertices and bounds ``θ`` on the box); a method that does not refuses
        the option.
    """

    prune: bool = True
    strictness: float = 1e-9
    certificate_rtol: float = 1e-6
    certify: bool = True
    diagnose: bool = True
    solver: str = "CLARABEL"
    solver_options: dict[str, Any] = field(default_factory=dict)
    gain_bound: float | None = None
    suboptimality: float | None = None
    sample_time: float | None = None
    vertices: VertexSet = "box"
    scaling: Literal["auto", "balance", "none"] = "auto"

    def __post_init__(self) -> None:
        if self.scaling not in ("auto", "balance", "none"):
            raise ParameterError(
                f"scaling must be 'auto', 'balance' or 'none'; got {self.scaling!r}")
        if self.vertices not in ("box", "polytope"):
            raise ParameterError(f"vertices must be 'box' or 'polytope'; got {self.vertices!r}")
        as_positive_scalar(self.strictness, "strictness", allow_zero=True)
        as_positive_scalar(self.certificate_rtol, "certificate_rtol")
        if self.gain_bound is not None:
            as_positive_scalar(self.gain_bound, "gain_bound")
        if self.sample_time is not None:
            as_positive_scalar(self.sample_time, "sample_time")
        if self.suboptimality is not None:
            as_positive_scalar(self.suboptimality, "suboptimality", allow_zero=True)
            if self.gain_bound is not None and self.suboptimality > 0:
                raise ParameterError(
                    "give either gain_bound or a positive suboptimality for a co-designed "
                    "K0, not both (with gain_bound the design is the least γ under it)")

    @property
    def co_design_suboptimality(self) -> float:
        """The ``suboptimality`` a co-designed ``K0`` is designed at (its default
        resolved: :data:`DEFAULT_SUBOPTIMALITY` without ``gain_bound``, 0 with one)."""
        if self.suboptimality is not None:
            return self.suboptimality
        return 0.0 if self.gain_bound is not None else DEFAULT_SUBOPTIMALITY


def _check_inputs(
    aug: AugmentedSystem, ellipsoid: Ellipsoid, weights: PerformanceWeights,
    K0: ArrayLike | None,
) -> tuple[PerformanceWeights, FloatArray | None]:
    if not isinstance(aug, AugmentedSystem):
        raise ParameterError("aug must be an AugmentedSystem (see augment_with_integrator)")
    if not isinstance(ellipsoid, Ellipsoid):
        raise ParameterError("ellipsoid must be an Ellipsoid")
    if ellipsoid.dim != aug.n_params:
        raise DimensionError(
            f"the ellipsoid has dimension {ellipsoid.dim} but the plant has "
            f"{aug.n_params} uncertain parameters"
        )
    w = weights.checked_for(aug)
    k0 = None if K0 is None else as_matrix(K0, "K0", (aug.n_inputs, aug.n_states))
    return w, k0


class VariableGainProblem:
    r"""Theorem 1 for one augmented plant, prepared once and solved for many ``Σ``, weights
    and ``K0``.

    With the default Clarabel back-end the pruned corner pattern is computed once per
    plant; each :meth:`solve` rebuilds the sparse conic data by vectorised index arithmetic
    (about a millisecond on the paper's problem) and calls Clarabel's Python API, so that
    the solver's own time dominates a redesign.

    Parameters
    ----------
    aug : AugmentedSystem
    method : {"vertex", "scaled"}
        ``"vertex"`` (default): LMI (16) at the corner pairs of the box (Remark 2).
        ``"scaled"``: the ``2^N``-LMI relaxation of ``_scaled_relaxation`` (a sufficient
        condition; its γ is an upper bound on the vertex γ), for large ``N``. Any other
        method registered in ``synthesis/_registry.py`` is accepted by its name.
    backend : {"clarabel", "cvxpy"}
        ``"clarabel"`` (default) builds the conic data in NumPy and calls Clarabel;
        ``"cvxpy"`` writes the same problem in cvxpy. Or another registered back-end.
    options : VariableGainOptions, optional

    Raises
    ------
    ParameterError
        For a method or back-end that is not registered, or a combination the method does
        not declare (a back-end whose formulation it does not build, ``vertices`` it does
        not implement).

    Notes
    -----
    Clarabel is an interior-point solver and takes no warm start; a redesign therefore
    reuses the structure (pruning, index patterns), not the previous iterate. Both
    back-ends solve the same problem (same variables, strictness and tolerances) and
    return the same ``γ`` (the tests compare them to ``1e-6`` relative).

    Examples
    --------
    >>> from adaptive_hinf.models import augment_with_integrator
    >>> from adaptive_hinf.plants import (PAPER_GAINS, paper_yaw_ellipsoid,
    ...     paper_yaw_system, paper_yaw_weights)
    >>> problem = VariableGainProblem(augment_with_integrator(paper_yaw_system()))
    >>> d = problem.solve(paper_yaw_ellipsoid(), paper_yaw_weights(), [PAPER_GAINS["K0"]])
    >>> d.success, d.n_lmis, round(d.gamma, 4)
    (True, 16, 2.5319)
    """

    def __init__(self, aug: AugmentedSystem, *, method: Method | str = "vertex",
                 backend: Backend | str = "clarabel",
                 options: VariableGainOptions | None = None) -> None:
        if not isinstance(aug, AugmentedSystem):
            raise ParameterError("aug must be an AugmentedSystem (see augment_with_integrator)")
        self._method_spec: SynthesisMethod = synthesis_method(method)
        self._backend_spec: SynthesisBackend = synthesis_backend(backend)
        self._aug = aug
        self._opts = options or VariableGainOptions()
        self._method_spec.check(self._backend_spec, self._opts)
        self._coords = (relevant_coordinates(aug, True) if self._opts.prune
                        else (tuple(range(aug.n_params)), tuple(range(aug.n_params))))

    @property
    def aug(self) -> AugmentedSystem:
        """The augmented plant."""
        return self._aug

    @property
    def method(self) -> str:
        """The method's name (``"vertex"``, ``"scaled"``, or another registered one)."""
        return self._method_spec.name

    @property
    def backend(self) -> str:
        """The back-end's name (``"clarabel"``, ``"cvxpy"``, or another registered one)."""
        return self._backend_spec.name

    @property
    def method_spec(self) -> SynthesisMethod:
        """The registered method: its formulations and what it supports."""
        return self._method_spec

    @property
    def options(self) -> VariableGainOptions:
        """The options."""
        return self._opts

    def corner_pairs(self, ellipsoid: Ellipsoid, K_fixed: FloatArray | None = None
                     ) -> tuple[FloatArray, FloatArray]:
        """The corner pairs of the vertex method.

        Unless ``prune=False``: the coordinates LMI (16) does not depend on are held at 0
        (:func:`~adaptive_hinf.synthesis.certificate.relevant_coordinates`), and
        coordinates of ``θ`` with proportional directions are merged to their two extreme
        corners
        (:func:`~adaptive_hinf.synthesis.certificate.collinear_groups`); both are exact.
        """
        box = ellipsoid.bounding_box()
        if self._opts.vertices != "box":
            return self._polytope_pairs(ellipsoid, K_fixed)
        if not self._opts.prune:
            return corner_pairs(box)
        t_coords, h_coords = self._coords if K_fixed is None else relevant_coordinates(
            self._aug, False, K_fixed)
        vt = group_corners(box, collinear_groups(self._aug, t_coords))
        vh = box.vertices(h_coords)
        return np.repeat(vt, vh.shape[0], axis=0), np.tile(vh, (vt.shape[0], 1))

    def _polytope_pairs(self, ellipsoid: Ellipsoid, K_fixed: FloatArray | None
                        ) -> tuple[FloatArray, FloatArray]:
        """Vertex pairs of the circumscribing polytope, pruned exactly: LMI (16) depends on
        ``θ`` (``θ̂``) only through its relevant coordinates, so the vertices are projected
        on them (others set to 0) and duplicates dropped; the projection of the polytope is
        the hull of the projected vertices."""
        theta, theta_hat = vertex_pairs(ellipsoid, self._opts.vertices)
        if not self._opts.prune:
            return theta, theta_hat
        t_coords, h_coords = self._coords if K_fixed is None else relevant_coordinates(
            self._aug, False, K_fixed)
        v = ellipsoid.circumscribing_vertices(self._opts.vertices)

        def project(coords: tuple[int, ...]) -> FloatArray:
            out = np.zeros_like(v)
            out[:, list(coords)] = v[:, list(coords)]
            return np.unique(out, axis=0)

        vt, vh = project(t_coords), project(h_coords)
        return np.repeat(vt, vh.shape[0], axis=0), np.tile(vh, (vt.shape[0], 1))

    def solve(self, ellipsoid: Ellipsoid, weights: PerformanceWeights,
              K0: ArrayLike | None, *, K: ArrayLike | None = None) -> VariableGainDesign:
        """Design (or, with ``K``, evaluate) the variable gains for ``Σ``, weights and ``K0``.

        Parameters
        ----------
        ellipsoid : Ellipsoid
        weights : PerformanceWeights
        K0 : array_like, shape (m, n̄), or None
            The nominal gain from Step 1, or None to co-design it (``Y0 = K0 X`` becomes a
            decision variable, ``K0 = Y0 X⁻¹``).
        K : array_like, shape (N, m, n̄), optional
            Given variable gains: find the ``X`` (and, with ``K0=None``, the ``K0``) of
            least ``γ`` for them (:func:`evaluate_variable_gains`; zeros give
            :func:`robust_state_feedback`).

        Returns
        -------
        VariableGainDesign
            ``info`` holds ``method``, ``backend``, ``n_lmis``, ``lmi_size``,
            ``solver_status``, ``iterations``, the times (``time_build``,
            ``time_solver``, ``time_certificate``, ``time_total``) and ``fallback``.
        """
        aug = self._aug
        t_start = time.perf_counter()
        w, k0 = _check_inputs(aug, ellipsoid, weights, K0)
        kk = None if K is None else as_matrix_stack(
            K, "K", aug.n_params, (aug.n_inputs, aug.n_states))
        if kk is not None and not self._method_spec.evaluates_given_gains:
            raise ParameterError(f"the {self.method} method designs the variable gains; "
                                 "evaluate given gains with method='vertex'")
        if k0 is not None and not is_hurwitz(aug.A0 + aug.B0 @ k0):
            return self._failed(
                ellipsoid, w, k0, kk, DesignStatus.INFEASIBLE,
                "K0 does not stabilise the nominal augmented plant, so LMI (16) cannot "
                "hold at θ = θ̂ = 0; design K0 first (nominal_hinf_lmi) and pass its K, or "
                "pass K0=None to co-design it", {}, 0)
        mu = None
        if self._opts.gain_bound is not None:
            if k0 is not None:
                raise ParameterError("gain_bound bounds a co-designed K0; pass K0=None "
                                     "(or bound K0 in Step 1, NominalHinfOptions.gain_bound)")
            mu = self._best_mu(ellipsoid, w, kk)
            if mu is None:
                return self._failed(
                    ellipsoid, w, k0, kk, DesignStatus.INFEASIBLE,
                    f"no K0 with ||K0||₂ ≤ {self._opts.gain_bound:g} satisfies the LMIs for "
                    "any μ of the grid (X ≽ μI, ||Y0|| ≤ κμ is sufficient only); raise the "
                    "gain bound or shrink Σ", {"method": self.method}, 0)
        d = self._solve_min_gamma(ellipsoid, w, k0, kk, mu)
        if mu is not None:
            d.info["mu"] = mu
        sub = self._opts.co_design_suboptimality
        if k0 is None and sub > 0 and d.success:
            d = self._least_gain(ellipsoid, w, kk, d, sub)
        for text in d.info.get("warnings", ()) if k0 is None else ():
            logger.warning("co-designed K0: %s", text)
        d.info["time_total"] = time.perf_counter() - t_start
        return d

    def _solve_min_gamma(self, ellipsoid: Ellipsoid, w: PerformanceWeights,
                         k0: FloatArray | None, kk: FloatArray | None, mu: float | None
                         ) -> VariableGainDesign:
        """``min γ`` (under the gain bound's floor ``mu``), retried in scaled coordinates
        when the solver fails (``VariableGainOptions.scaling``)."""
        gain = None if mu is None else GainCondition(
            kappa=float(self._opts.gain_bound or 0.0), mu=mu)
        scale = self._opts.scaling if mu is None else "none"
        if scale == "balance":
            d = self._solve_scaled(ellipsoid, w, k0, kk)
        else:
            d = self._backend_spec.solve(self, ellipsoid, w, k0, kk, gain)
        if scale == "auto" and d.status in (DesignStatus.SOLVER_FAILED,
                                            DesignStatus.CERTIFICATE_FAILED):
            scaled = self._solve_scaled(ellipsoid, w, k0, kk)
            scaled.info["unscaled"] = {"status": d.status.name, "message": d.message}
            if scaled.success:
                d = scaled
            else:
                d.info["scaled_retry"] = {"status": scaled.status.name,
                                          "message": scaled.message}
                d = replace(d, message=d.message + "; the retry with state/input scaling "
                            f"(T = {scaled.info.get('scaling_T')}) also failed: "
                            + scaled.message)
        return d

    def _least_gain(self, ellipsoid: Ellipsoid, w: PerformanceWeights,
                    kk: FloatArray | None, d_min: VariableGainDesign, sub: float,
                    rtol: float = 0.1) -> VariableGainDesign:
        """The least-gain stage of a co-designed ``K0`` (``VariableGainOptions.
        suboptimality``): at ``γ <= (1 + sub) γ_min`` the least ``κ`` (to ``rtol``) with
        ``X ≽ μI``, ``||[Y0; Y1; …]||₂ <= κμ`` feasible, by bisection on ``log κ`` over
        twelve decades below the minimum-γ design's own ``κ``, each step certified.
        Falls back to ``d_min`` (said in its message) when no ``κ`` of the search is."""
        aug = self._aug
        gmin = d_min.gamma_solver
        level = suboptimal_level(gmin, sub)
        assert level is not None

        def stacked(K0: FloatArray, K: FloatArray) -> FloatArray:
            return K0 if kk is not None else np.concatenate([K0, *K], axis=0)

        x_floor = float(np.linalg.eigvalsh(d_min.X)[0])
        k_min = stacked(d_min.K0, d_min.K)
        kappa_min = (float(np.linalg.norm(k_min @ d_min.X, 2)) / x_floor if x_floor > 0
                     else float("inf"))
        hi = kappa_min if np.isfinite(kappa_min) else 1e12
        lo = hi * 1e-12
        # each step certified (unless the user turned certificates off): a solver point
        # at an extreme κ can fail the certificate, and must then count as infeasible
        quick = VariableGainProblem(aug, method=self.method, backend=self.backend,
                                    options=replace(self._opts, diagnose=False,
                                                    scaling="none"))
        best: tuple[float, VariableGainDesign] | None = None
        n_solves = 0
        while hi / lo > 1 + rtol:
            kappa = float(np.sqrt(hi * lo))
            n_solves += 1
            d = quick._backend_spec.solve(quick, ellipsoid, w, None, kk, GainCondition(
                kappa=kappa, delta_max=level**2, all_gains=True))
            # feasible: solved (and certified), the gains meet the bound (checked in NumPy)
            if d.success and np.linalg.norm(stacked(d.K0, d.K), 2) <= kappa * (1 + 1e-6):
                hi, best = kappa, (kappa, d)
            else:
                lo = kappa
        minimum = {"gain_norm": d_min.info.get("gain_norm"),
                   "bandwidth": d_min.info.get("bandwidth"), "gamma": d_min.gamma}
        info = {"gamma_min": gmin, "suboptimality": sub, "level": level,
                "minimum_gamma_design": minimum, "least_gain_solves": n_solves}
        why = f"no κ of the search ({lo:.3g} .. {kappa_min:.3g}) was feasible"
        if best is not None:
            kappa, q = best
            raw = RawSolution(q.X, q.K0 @ q.X, None if kk is not None else q.K @ q.X,
                              q.gamma_solver ** 2)
            d = self._finish(ellipsoid, w, None, kk, raw,
                             {**q.info, **info, "kappa": kappa})
            if d.success or not self._opts.certify:
                return d
            why = f"its design failed: {d.message}"
        d_min.info.update(info, least_gain_failed=why)
        return replace(d_min, message=d_min.message + f"; the least-gain stage at γ <= "
                       f"{level:.6g} ({100 * sub:g} % above γ_min) failed ({why}), so this "
                       "is the minimum-γ design")

    def _solve_scaled(self, ellipsoid: Ellipsoid, w: PerformanceWeights,
                      k0: FloatArray | None, kk: FloatArray | None) -> VariableGainDesign:
        """Solve in the scaled coordinates of :func:`theorem1_scaling`, certify in the
        user's (the same LMI under a congruence)."""
        aug = self._aug
        t, sc = theorem1_scaling(aug, k0)
        ti, si = 1.0 / t, 1.0 / sc
        aug_s = replace(aug, A0=ti[:, None] * aug.A0 * t, A=ti[None, :, None] * aug.A * t,
                        B0=ti[:, None] * aug.B0 * sc, B=ti[None, :, None] * aug.B * sc,
                        Bw0=ti[:, None] * aug.Bw0, Bw=ti[None, :, None] * aug.Bw)
        w_s = PerformanceWeights(w.C * t, w.D * sc, w.Gamma)
        k0_s = None if k0 is None else si[:, None] * k0 * t
        kk_s = None if kk is None else si[None, :, None] * kk * t
        inner = VariableGainProblem(aug_s, method=self.method, backend=self.backend,
                                    options=replace(self._opts, scaling="none",
                                                    certify=False))
        d_s = inner.solve(ellipsoid, w_s, k0_s, K=kk_s)
        info = {**d_s.info, "scaling_T": t.tolist(), "scaling_S": sc.tolist()}
        if not d_s.success:
            return self._failed(ellipsoid, w, k0, kk, d_s.status,
                                d_s.message + f" (in scaled coordinates, T = {t.tolist()}, "
                                f"S = {sc.tolist()})", info, d_s.n_lmis)
        X = t[:, None] * d_s.X * t[None, :]
        k0v = sc[:, None] * d_s.K0 * ti
        kv = sc[None, :, None] * d_s.K * ti
        raw = RawSolution(X, None if k0 is not None else k0v @ X,
                   None if kk is not None else kv @ X, d_s.gamma_solver ** 2)
        return self._finish(ellipsoid, w, k0, kk, raw, info)

    def _best_mu(self, ellipsoid: Ellipsoid, w: PerformanceWeights, kk: FloatArray | None
                 ) -> float | None:
        """The grid ``μ`` of least solver γ for the gain-bound condition (None: none)."""
        quick = VariableGainProblem(self._aug, method=self.method, backend=self.backend,
                                    options=replace(self._opts, certify=False,
                                                    diagnose=False))
        best: tuple[float, float] | None = None
        for mu in np.logspace(-6, 3, 28):
            d = quick._backend_spec.solve(quick, ellipsoid, w, None, kk, GainCondition(
                kappa=float(self._opts.gain_bound or 0.0), mu=float(mu)))
            if d.success and (best is None or d.gamma_solver < best[0]):
                best = (d.gamma_solver, float(mu))
        return None if best is None else best[1]

    # ------------------------------------------------------------------ results
    def _finish(self, ellipsoid: Ellipsoid, w: PerformanceWeights, k0: FloatArray | None,
                kk: FloatArray | None, raw: RawSolution, info: dict[str, Any]
                ) -> VariableGainDesign:
        """Gains from ``(X, Y0, Y)``, the certificate, and the design (a back-end's last
        call on a solved problem)."""
        aug, opts = self._aug, self._opts
        n_lmis = int(info.get("n_lmis", 0))
        try:
            k0v = k0 if raw.Y0 is None else np.asarray(np.linalg.solve(raw.X, raw.Y0.T).T,
                                                         dtype=np.float64)
            kv = kk if raw.Y is None else np.asarray(
                np.linalg.solve(raw.X[None], raw.Y.transpose(0, 2, 1)).transpose(0, 2, 1),
                dtype=np.float64)  # K_i = Y_i X⁻¹ (X symmetric)
            pv = np.linalg.inv(raw.X)
        except np.linalg.LinAlgError:
            return self._failed(ellipsoid, w, k0, kk, DesignStatus.CERTIFICATE_FAILED,
                                "the solver returned a singular X; try a larger strictness",
                                info, n_lmis)
        assert k0v is not None and kv is not None
        pv = 0.5 * (pv + pv.T)
        g_solver = float(np.sqrt(max(raw.delta, 0.0)))
        common = {"aug": aug, "ellipsoid": ellipsoid, "weights": w, "K0": k0v, "K": kv,
                  "X": raw.X, "P": pv, "gamma_solver": g_solver, "n_lmis": n_lmis,
                  "n_pairs_total": 4**aug.n_params, "info": info}
        if not opts.certify:
            return VariableGainDesign(
                status=DesignStatus.OPTIMAL, gamma=g_solver, certificate=None,
                message=f"γ = {g_solver:.6g} on the solver's word ({n_lmis} LMIs; "
                        "not certified)", **common)
        t_cert = time.perf_counter()
        cert = certify_variable_gains(aug, ellipsoid, w, k0v, kv, raw.X,
                                      rtol=opts.certificate_rtol, gamma_claimed=g_solver,
                                      vertices=opts.vertices)
        info["time_certificate"] = time.perf_counter() - t_cert
        if self._method_spec.relaxation:
            info["gamma_relaxation"] = g_solver
        if opts.gain_bound is not None and k0 is None and not (
                np.linalg.norm(k0v, 2) <= opts.gain_bound * (1 + opts.certificate_rtol)):
            return VariableGainDesign(
                status=DesignStatus.CERTIFICATE_FAILED, gamma=float("nan"), certificate=cert,
                message=f"||K0||₂ = {np.linalg.norm(k0v, 2):.6g} exceeds the gain bound "
                        f"{opts.gain_bound:g}; try a larger strictness", **common)
        if not cert.success:
            return VariableGainDesign(
                status=DesignStatus.CERTIFICATE_FAILED, gamma=float("nan"), certificate=cert,
                message="the solver's answer failed the independent certificate: "
                + "; ".join(cert.messages)
                + ". Try tighter solver tolerances, another solver, or rescale the plant",
                **common)
        what = ("relaxed LMIs solved, relaxation bound " + f"{g_solver:.6g}"
                if self._method_spec.relaxation else "LMIs solved")
        tail = ""
        if k0 is None:  # a co-designed K0: its size and speed, said (as Step 1 does)
            h = REFERENCE_SAMPLE_TIME if opts.sample_time is None else opts.sample_time
            knorm, wmax, warns = gain_report(
                aug.A0 + aug.B0 @ k0v, k0v, h,
                advice="raise VariableGainOptions(suboptimality=...), bound the gain, "
                "VariableGainOptions(gain_bound=...) (the Step 1 gain's norm is a natural "
                "bound), or design Step 2 on a Step 1 K0")
            info.update(gain_norm=knorm, bandwidth=wmax, warnings=warns)
            tail = (f"; ||K0||₂ = {knorm:.4g}, fastest nominal closed-loop pole "
                    f"{wmax:.4g} rad/s" + "".join("; WARNING: co-designed K0: " + x
                                                  for x in warns))
        return VariableGainDesign(
            status=DesignStatus.OPTIMAL, gamma=cert.gamma_certified, certificate=cert,
            message=(f"certified γ = {cert.gamma_certified:.6g}"
                     + ("" if "kappa" not in info else
                        f" ({100 * info['suboptimality']:g} % above the minimum γ_min = "
                        f"{info['gamma_min']:.6g}, least-gain stage)")
                     + f" at all {cert.n_pairs} "
                     + ("corner" if opts.vertices == "box" else "polytope vertex")
                     + f" pairs ({n_lmis} {what})" + tail), **common)

    def _failed(self, ellipsoid: Ellipsoid, w: PerformanceWeights, k0: FloatArray | None,
                kk: FloatArray | None, status: DesignStatus, message: str,
                info: dict[str, Any], n_lmis: int) -> VariableGainDesign:
        """A design without gains, with its status and message (a back-end's call on a
        failed solve)."""
        aug = self._aug
        nan_x = np.full((aug.n_states, aug.n_states), np.nan)
        return VariableGainDesign(
            status=status, message=message, aug=aug, ellipsoid=ellipsoid, weights=w,
            K0=np.full((aug.n_inputs, aug.n_states), np.nan) if k0 is None else k0,
            K=np.full((aug.n_params, aug.n_inputs, aug.n_states), np.nan) if kk is None
            else kk, X=nan_x, P=nan_x, gamma=float("nan"), gamma_solver=float("nan"),
            n_lmis=n_lmis, n_pairs_total=4**aug.n_params, certificate=None, info=info)


def theorem1_scaling(aug: AugmentedSystem, K0: FloatArray | None
                     ) -> tuple[FloatArray, FloatArray]:
    """Diagonal scalings ``t`` (states, ``x̄ = diag(t) x̃``) and ``s`` (inputs), powers of 2.

    ``t`` balances ``|Ā0 + B̄0K0|`` (``|Ā0| + diag(Σ_j |B̄0|_{:,j}|)`` for a co-designed
    ``K0``) with ``scipy.linalg.matrix_balance``; ``s`` normalises the columns of
    ``diag(t)⁻¹B̄0``.
    """
    import scipy.linalg as sla

    a = (np.abs(aug.A0) + np.diag(np.sum(np.abs(aug.B0), axis=1)) if K0 is None
         else np.abs(aug.A0 + aug.B0 @ K0))
    _, (t, _perm) = sla.matrix_balance(a, permute=False, separate=True)
    t = np.asarray(t, dtype=np.float64)
    cols = np.linalg.norm(aug.B0 / t[:, None], axis=0)
    s = np.where(cols > 0, 2.0 ** -np.round(np.log2(np.where(cols > 0, cols, 1.0))), 1.0)
    return t, np.asarray(s, dtype=np.float64)


def variable_gain_synthesis(
    aug: AugmentedSystem,
    ellipsoid: Ellipsoid,
    weights: PerformanceWeights,
    K0: ArrayLike | None,
    *,
    method: Method = "vertex",
    backend: Backend = "clarabel",
    options: VariableGainOptions | None = None,
) -> VariableGainDesign:
    r"""Variable gains ``K1..KN`` of Theorem 1 (Step 2), for a fixed or a co-designed ``K0``.

    Minimises ``δ = γ²`` over ``X ≻ 0`` and ``Y_1..Y_N`` (and ``Y_0 = K0 X`` when ``K0``
    is None) subject to LMI (16) at every corner pair ``(θ, θ̂)`` of the bounding box of
    ``ellipsoid`` (Remark 2), and returns ``K_i = Y_i X⁻¹`` with ``P = X⁻¹`` for the
    adaptive law (17). The design is certified independently of the solver at all
    ``4^N`` corner pairs.

    Parameters
    ----------
    aug : AugmentedSystem
        From :func:`~adaptive_hinf.models.augment_with_integrator`.
    ellipsoid : Ellipsoid
        The uncertainty set ``Δ`` (eq 8).
    weights : PerformanceWeights
        ``C, D, Γ`` of eq (11).
    K0 : array_like, shape (m, n̄), or None
        The nominal gain from Step 1; None co-designs it with the variable gains (every
        feasible point for a fixed ``K0`` stays feasible, so its ``γ`` is no larger).
    method : {"vertex", "scaled"}
        ``"vertex"`` (default): ``4^N`` corner pairs (pruned). ``"scaled"``: the ``2^N``
        D-scaling relaxation, sufficient only; for large ``N``.
    backend : {"clarabel", "cvxpy"}
        ``"clarabel"`` (default): conic data built in NumPy, Clarabel called directly.
        ``"cvxpy"``: the same problem in cvxpy (any cvxpy SDP solver, ``options.solver``).
    options : VariableGainOptions, optional

    Returns
    -------
    VariableGainDesign
        ``status`` is ``OPTIMAL`` only if the independent certificate passed.

    Notes
    -----
    LMI (16) contains products ``θ_j θ̂_i`` (through ``B̄(θ) Y_i θ̂_i``); it is affine in each
    coordinate separately, so the ``2^N × 2^N`` corner pairs of the box suffice. Corners
    in coordinates the LMI does not depend on are pruned (in the paper ``B_1 = B_2 = 0`` and
    ``B_ω`` is certain, so 16 of the 64 pairs remain). The paper's "M > 0" constraint is read
    as ``X ≻ 0`` and its ``K_i = Y_i X`` as ``K_i = Y_i X⁻¹`` (docs/paper-errata.md). With
    ``K0`` co-designed, ``B̄(θ̂) K0 X = B̄(θ̂) Y_0`` keeps LMI (16) linear.

    Examples
    --------
    >>> from adaptive_hinf.models import augment_with_integrator
    >>> from adaptive_hinf.plants import (PAPER_GAINS, paper_yaw_ellipsoid,
    ...     paper_yaw_system, paper_yaw_weights)
    >>> aug = augment_with_integrator(paper_yaw_system())
    >>> d = variable_gain_synthesis(aug, paper_yaw_ellipsoid(), paper_yaw_weights(),
    ...                             [PAPER_GAINS["K0"]])
    >>> d.success, d.n_lmis, d.n_pairs_total
    (True, 16, 64)
    """
    return VariableGainProblem(aug, method=method, backend=backend,
                               options=options).solve(ellipsoid, weights, K0)


def evaluate_variable_gains(
    aug: AugmentedSystem,
    ellipsoid: Ellipsoid,
    weights: PerformanceWeights,
    K0: ArrayLike,
    K: ArrayLike,
    *,
    backend: Backend = "clarabel",
    options: VariableGainOptions | None = None,
) -> VariableGainDesign:
    """Best ``γ`` that LMI (16) certifies for *given* gains ``K0, K1..KN``.

    With the gains fixed, ``Y_i = K_i X`` and LMI (16) is linear in ``X`` and ``δ``; this
    finds the ``X`` of least ``γ`` and certifies it. Use it to check published gains.

    Parameters
    ----------
    aug, ellipsoid, weights
        As :func:`variable_gain_synthesis`.
    K0 : array_like, shape (m, n̄)
    K : array_like, shape (N, m, n̄)
    backend : {"clarabel", "cvxpy"}
    options : VariableGainOptions, optional

    Returns
    -------
    VariableGainDesign
    """
    if K0 is None:
        raise ParameterError("evaluate_variable_gains needs K0; robust_state_feedback "
                             "designs K0 with K_i = 0")
    return VariableGainProblem(aug, backend=backend, options=options).solve(
        ellipsoid, weights, K0, K=K)


def robust_state_feedback(
    aug: AugmentedSystem,
    ellipsoid: Ellipsoid,
    weights: PerformanceWeights,
    *,
    backend: Backend = "clarabel",
    options: VariableGainOptions | None = None,
) -> VariableGainDesign:
    r"""The best single fixed gain over the whole of ``Δ``: quadratic H∞ state feedback.

    Minimises ``γ`` over ``X ≻ 0`` and ``Y_0 = K0 X`` subject to LMI (16) with
    ``K_1 = … = K_N = 0`` at the corner pairs: the bounded-real LMI of
    ``Ā(θ) + B̄(θ) K0`` with one Lyapunov matrix for every ``θ`` of the box. It is the fair
    fixed baseline of the adaptive design: the same LMI, the same certificate, and every
    feasible point of it is feasible for the co-design ``variable_gain_synthesis(...,
    K0=None)``, whose ``γ`` is therefore no larger.

    Parameters
    ----------
    aug, ellipsoid, weights
        As :func:`variable_gain_synthesis`.
    backend : {"clarabel", "cvxpy"}
    options : VariableGainOptions, optional

    Returns
    -------
    VariableGainDesign
        With ``K`` all zeros, so that :class:`~adaptive_hinf.control.FixedGainLaw`-style
        use and the certificate (all ``4^N`` pairs) apply unchanged.

    Notes
    -----
    LMI (16) evaluates ``Ā, B̄`` at ``θ̂`` and ``B̄ω`` at ``θ``; with ``K_i = 0`` it
    depends on ``θ`` through ``B̄ω(θ)`` only, so the pairs reduce to the corners of the
    coordinates that enter ``Ā, B̄`` (times those that enter ``B̄ω``).

    Examples
    --------
    >>> from adaptive_hinf.models import augment_with_integrator
    >>> from adaptive_hinf.plants import paper_yaw_ellipsoid, paper_yaw_system, paper_yaw_weights
    >>> aug = augment_with_integrator(paper_yaw_system())
    >>> d = robust_state_feedback(aug, paper_yaw_ellipsoid(), paper_yaw_weights())
    >>> d.success, bool((d.K == 0).all())
    (True, True)
    """
    zeros = np.zeros((aug.n_params, aug.n_inputs, aug.n_states))
    return VariableGainProblem(aug, backend=backend, options=options).solve(
        ellipsoid, weights, None, K=zeros)


@dataclass(frozen=True, eq=False)
class DesignComparison:
    """Theorem 1 on a given ``K0`` against the alternatives (:func:`compare_designs`).

    Attributes
    ----------
    designs : dict
        ``"given K0"`` (Step 2 on the given ``K0``), ``"co-designed K0"``
        (``variable_gain_synthesis(..., K0=None)``) and ``"best fixed gain"``
        (:func:`robust_state_feedback`), each a certified or failed VariableGainDesign.
    best : str
        The key of the chosen design: least certified γ among the successful designs whose
        ``||K0||₂`` is at most ``gain_limit``.
    gain_limit : float
    message : str
        Every γ and ``||K0||₂`` side by side, and which design was chosen and why.
    """

    designs: dict[str, VariableGainDesign]
    best: str
    gain_limit: float
    message: str

    @property
    def design(self) -> VariableGainDesign:
        """The chosen design."""
        return self.designs[self.best]


def compare_designs(
    aug: AugmentedSystem, ellipsoid: Ellipsoid, weights: PerformanceWeights, K0: ArrayLike,
    *, gain_limit: float | None = None, options: VariableGainOptions | None = None,
) -> DesignComparison:
    """Step 2 on ``K0``, co-designed ``K0`` and the best fixed gain, side by side.

    Theorem 1 with ``K0`` fixed can be much worse than the best fixed robust gain or than
    co-designing ``K0`` (issue 17: on a quadrotor yaw loop 8.70 against 2.79). This solves
    the three and picks the least certified γ among those whose ``||K0||₂`` stays below
    ``gain_limit`` (default ``100·max(1, ||K0||₂)`` of the given ``K0``). The two
    co-designed ones are sized as ``options`` says: by default 5 % above their minimum γ
    at the least gain (``VariableGainOptions.suboptimality``; on the paper's plant
    ``||K0||₂`` 17.9 and 18.7 at γ = 2.333, where the minimum-γ ones, ``suboptimality=0``,
    are near-singular, 1.6e8 and 2.6e8 at γ = 2.222), or with ``||K0||₂`` bounded by
    ``VariableGainOptions(gain_bound=...)``.

    Returns
    -------
    DesignComparison
    """
    k0 = np.asarray(K0, dtype=np.float64)
    limit = (100.0 * max(1.0, float(np.linalg.norm(k0, 2))) if gain_limit is None
             else as_positive_scalar(gain_limit, "gain_limit"))
    fixed_opts = None if options is None else replace(options, gain_bound=None)
    designs = {
        "given K0": variable_gain_synthesis(aug, ellipsoid, weights, k0, options=fixed_opts),
        "co-designed K0": variable_gain_synthesis(aug, ellipsoid, weights, None,
                                                  options=options),
        "best fixed gain": robust_state_feedback(aug, ellipsoid, weights, options=options),
    }
    parts, best, best_g = [], "given K0", float("inf")
    for name, d in designs.items():
        if not d.success:
            parts.append(f"{name}: {d.status.name}")
            continue
        knorm = float(np.linalg.norm(d.K0, 2))
        ok = knorm <= limit * (1 + 1e-9)
        parts.append(f"{name}: γ = {d.gamma:.6g}, ||K0||₂ = {knorm:.3g}"
                     + ("" if ok else f" (above the gain limit {limit:.3g})"))
        if ok and d.gamma < best_g:
            best, best_g = name, d.gamma
    message = "; ".join(parts) + f". Best within the gain limit: {best}"
    given = designs["given K0"]
    if best != "given K0" and given.success:
        message += (f" (Theorem 1 on the given K0 certifies {given.gamma:.6g}, "
                    f"{best} {best_g:.6g})")
    return DesignComparison(designs=designs, best=best, gain_limit=limit, message=message)
