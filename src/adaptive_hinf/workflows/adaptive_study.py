r"""Where the adaptive part pays: fixed robust gain against the variable gains of Theorem 1.

On the paper's example the adaptive gains buy almost nothing against ``K0`` alone. This
study asks *when* they do, against the fair baseline — the best single fixed gain for the
whole of ``Δ`` (quadratic H∞ state feedback over the corners, ``K0`` free, ``K_i = 0``,
:func:`~adaptive_hinf.synthesis.robust_state_feedback`) — over the scale ``α`` of ``Σ`` and
over which coordinates of ``θ`` are uncertain (the input gain, or the ``A``-matrix terms).

For every ``(structure, α)`` it reports the certified ``γ`` of

* the **fixed robust gain** (``K0`` free, ``K_i = 0``);
* **K0 alone**: the paper's Step 1 gain with ``K_i = 0`` (what the adaptive part is added to);
* **Step 1 + Step 2**: the paper's chain, Step 1 at 5 % above ``γ_min`` then Theorem 1;
* **Step 2 with K0 co-designed** (:func:`variable_gain_synthesis` with ``K0=None``);

and beside them the empirical L2 gains ``‖z‖₂/‖ω_a‖₂`` of a small Monte Carlo (constant
``θ`` on the boundary of ``αΔ`` and a time-varying ``θ(t)`` inside it) for the three
controllers that can be run: the fixed robust gain, Step 1 + Step 2 and the co-design.

The ``γ`` compared are the minimum ones (``VariableGainOptions(suboptimality=0)``, not the
library's default of 5 % above the minimum for a co-designed ``K0``), so that the designs
are compared at their infima. The minimum-``γ`` designs with ``K0`` free have gains of
order 1e8 (like the minimum-``γ`` Step 1 gain); they are not implementable and a
fixed-step simulation of them diverges. The *simulated* fixed robust gain and co-design
are therefore the designs with a bounded ``‖K0‖₂ <= gain_bound``
(``VariableGainOptions.gain_bound``), whose certified ``γ`` are reported too.

Data only: :mod:`adaptive_hinf.report.study_plots` draws and tabulates it.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from .._exceptions import ParameterError
from .._progress import Progress, as_progress
from .._validation import as_positive_scalar
from ..control import AdaptiveLaw, FixedGainLaw, StateFeedbackLaw
from ..models import (
    Ellipsoid,
    PerformanceWeights,
    UncertainAffineSystem,
    augment_with_integrator,
)
from ..plants import PAPER_SIGMA, paper_yaw_system, paper_yaw_weights
from ..simulation import (
    LinearUncertainPlant,
    Scenario,
    SimulationStatus,
    ellipsoid_trajectory,
    pulse_signal,
    simulate,
)
from ..synthesis import (
    NominalHinfOptions,
    VariableGainDesign,
    VariableGainOptions,
    evaluate_variable_gains,
    nominal_hinf_lmi,
    robust_state_feedback,
    variable_gain_synthesis,
)

_LOG = logging.getLogger(__name__)

__all__ = [
    "AdaptiveStudy",
    "AdaptiveStudySettings",
    "FeasibilityLimit",
    "StudyRow",
    "UncertaintyStructure",
    "adaptive_study",
    "restrict_parameters",
]

@dataclass(frozen=True)
class UncertaintyStructure:
    """Which coordinates of ``θ`` are uncertain in one arm of the study.

    Attributes
    ----------
    name : str
        Label for tables and plots.
    coordinates : tuple of int
        Indices into the full plant's parameters; the others are held at 0.
    """

    name: str
    coordinates: tuple[int, ...]


#: The paper's yaw model: all three, the A-matrix terms (k5, k1), the input gain.
PAPER_STRUCTURES: tuple[UncertaintyStructure, ...] = (
    UncertaintyStructure("all (k5, k1, gain)", (0, 1, 2)),
    UncertaintyStructure("A terms (k5, k1)", (0, 1)),
    UncertaintyStructure("input gain", (2,)),
)


@dataclass(frozen=True)
class AdaptiveStudySettings:
    """Settings of :func:`adaptive_study` (defaults: the paper's yaw problem).

    Attributes
    ----------
    alphas : tuple of float
        Scales ``α`` of ``Σ``.
    structures : tuple of UncertaintyStructure
    step1 : NominalHinfOptions
        Step 1 of the paper's chain (default 5 % above ``γ_min``).
    n_constant : int
        Constant ``θ`` on the boundary of ``αΔ`` per case (random directions, seeded), in
        addition to one time-varying ``θ(t)``; 0 disables the Monte Carlo.
    t_final, dt : float
        Simulation horizon and fixed step (RK4).
    seed : int
    pays_rtol : float
        The adaptive part "pays" when its certified ``γ`` is below the fixed robust gain's
        by more than this fraction (or when only it is feasible).
    gain_bound : float or None
        Also design the fixed robust gain and the co-design with ``‖K0‖₂ <= gain_bound``
        (``VariableGainOptions.gain_bound``, a conservative sufficient condition that bounds
        ``K0`` only); ``None`` skips these columns.
    limit_alpha_max, limit_rtol : float
        Search interval ``[1/limit_alpha_max, limit_alpha_max]`` (from ``α = 1`` outwards)
        and relative accuracy of the feasibility limits (:class:`FeasibilityLimit`).
    """

    alphas: tuple[float, ...] = (0.5, 1.0, 2.0, 3.0, 4.0, 4.5)
    structures: tuple[UncertaintyStructure, ...] = PAPER_STRUCTURES
    step1: NominalHinfOptions = field(
        default_factory=lambda: NominalHinfOptions(suboptimality=0.05))
    n_constant: int = 3
    t_final: float = 8.0
    dt: float = 1e-3
    seed: int = 0
    pays_rtol: float = 0.01
    limit_alpha_max: float = 128.0
    limit_rtol: float = 1e-3
    gain_bound: float | None = 100.0

    def __post_init__(self) -> None:
        as_positive_scalar(self.limit_alpha_max, "limit_alpha_max")
        as_positive_scalar(self.limit_rtol, "limit_rtol")
        if not self.alphas or not self.structures:
            raise ParameterError("alphas and structures must not be empty")
        for a in self.alphas:
            as_positive_scalar(a, "alphas")
        as_positive_scalar(self.pays_rtol, "pays_rtol", allow_zero=True)
        if self.n_constant < 0:
            raise ParameterError(f"n_constant must be >= 0; got {self.n_constant}")
        object.__setattr__(self, "alphas", tuple(float(a) for a in self.alphas))
        object.__setattr__(self, "structures", tuple(self.structures))


@dataclass(frozen=True, eq=False)
class StudyRow:
    """One ``(structure, α)`` case. ``inf`` marks an infeasible design, ``nan`` no run.

    Attributes
    ----------
    structure : str
    alpha : float
    gamma_fixed : float
        Certified ``γ*`` of the fixed robust gain (``K0`` free, ``K_i = 0``).
    gamma_k0_alone : float
        Certified ``γ`` of the Step 1 gain alone (``K_i = 0``, ``X`` re-solved).
    gamma_step12 : float
        Step 1 + Step 2.
    gamma_codesign : float
        Step 2 with ``K0`` co-designed.
    gamma_fixed_bounded, gamma_codesign_bounded : float
        The same two designs with ``‖K0‖₂ <= settings.gain_bound`` (``nan``: not run); these
        are the ones simulated.
    empirical_fixed, empirical_step12, empirical_codesign : float
        Largest empirical L2 gain over the Monte Carlo runs of the bounded fixed gain, Step
        1 + Step 2 and the bounded co-design (``nan`` if not run or a run
        did not finish).
    notes : tuple of str
    """

    structure: str
    alpha: float
    gamma_fixed: float
    gamma_k0_alone: float
    gamma_step12: float
    gamma_codesign: float
    empirical_fixed: float
    empirical_step12: float
    empirical_codesign: float
    notes: tuple[str, ...] = ()
    gamma_fixed_bounded: float = math.nan
    gamma_codesign_bounded: float = math.nan

    def pays(self, rtol: float, *, bounded: bool = False) -> bool:
        """Whether the co-designed adaptive gains beat the fixed robust gain by ``rtol``.

        ``bounded``: compare the designs with ``‖K0‖ <= gain_bound`` instead.
        """
        co = self.gamma_codesign_bounded if bounded else self.gamma_codesign
        fixed = self.gamma_fixed_bounded if bounded else self.gamma_fixed
        if not np.isfinite(co):
            return False
        if not np.isfinite(fixed):
            return True
        return bool(co < fixed * (1.0 - rtol))


@dataclass(frozen=True, eq=False)
class FeasibilityLimit:
    """Largest ``α`` for which each design exists (bisection on feasibility, one structure).

    Attributes
    ----------
    structure : str
    alpha_fixed, alpha_step12, alpha_codesign : float
        Largest feasible scale of the fixed robust gain, of Step 2 on the Step 1 ``K0`` and
        of the co-design (a lower end of a bracket of relative width ``limit_rtol``);
        ``>= limit_alpha_max`` is reported as that value with ``capped`` set.
    capped : tuple of str
        The designs still feasible at ``limit_alpha_max``.
    """

    structure: str
    alpha_fixed: float
    alpha_step12: float
    alpha_codesign: float
    capped: tuple[str, ...] = ()


@dataclass(frozen=True, eq=False)
class AdaptiveStudy:
    """The result of :func:`adaptive_study`.

    Attributes
    ----------
    rows : tuple of StudyRow
        In the order structures × alphas.
    limits : tuple of FeasibilityLimit
        One per structure.
    settings : AdaptiveStudySettings
    """

    rows: tuple[StudyRow, ...]
    limits: tuple[FeasibilityLimit, ...]
    settings: AdaptiveStudySettings

    def limit(self, name: str) -> FeasibilityLimit:
        """The feasibility limits of one structure."""
        for lim in self.limits:
            if lim.structure == name:
                return lim
        raise ParameterError(f"no structure named {name!r}; have "
                             f"{[x.structure for x in self.limits]}")

    def limits_markdown(self) -> str:
        """A Markdown table of the feasibility limits (``≥`` marks a capped search)."""
        lines = ["| uncertain | α limit fixed robust [–] | α limit Step 1+2 [–] "
                 "| α limit co-design [–] |",
                 "|---|---|---|---|"]
        for lim in self.limits:
            def f(key: str, value: float, lim: FeasibilityLimit = lim) -> str:
                return f"≥ {value:.4g}" if key in lim.capped else f"{value:.4g}"
            co = f("codesign", lim.alpha_codesign)
            if lim.alpha_codesign < lim.alpha_fixed and "fixed" not in lim.capped:
                co += (f" (a solver failure: every fixed robust gain is a co-design point, so "
                       f"≥ {lim.alpha_fixed:.4g})")
            lines.append(f"| {lim.structure} | {f('fixed', lim.alpha_fixed)} "
                         f"| {f('step12', lim.alpha_step12)} | {co} |")
        return "\n".join(lines) + "\n"

    def for_structure(self, name: str) -> tuple[StudyRow, ...]:
        """The rows of one structure, in increasing ``α``."""
        return tuple(sorted((r for r in self.rows if r.structure == name),
                            key=lambda r: r.alpha))

    def crossover(self, name: str, *, bounded: bool = False) -> float:
        """Smallest ``α`` from which on the adaptive part pays (``nan``: never).

        "Pays" is :meth:`StudyRow.pays` with ``settings.pays_rtol`` at this and every larger
        ``α`` of the grid at which any design is feasible; failing that, the feasibility
        limit of the fixed robust gain when the co-design's lies beyond it by more than
        ``limit_rtol`` (past it only the adaptive design exists). ``bounded``: the same
        for the designs with ``‖K0‖ <= gain_bound`` (grid only).
        """
        rtol = self.settings.pays_rtol
        if bounded:
            rows = [r for r in self.for_structure(name)
                    if np.isfinite(r.gamma_codesign_bounded)
                    or np.isfinite(r.gamma_fixed_bounded)]
        else:
            rows = [r for r in self.for_structure(name)
                    if np.isfinite(r.gamma_codesign) or np.isfinite(r.gamma_fixed)]
        for k, r in enumerate(rows):
            if all(s.pays(rtol, bounded=bounded) for s in rows[k:]):
                return r.alpha
        if bounded:
            return math.nan
        lim = self.limit(name)
        if lim.alpha_codesign > lim.alpha_fixed * (1 + 2 * self.settings.limit_rtol):
            return lim.alpha_fixed
        return math.nan

    def table_markdown(self) -> str:
        """A Markdown table of every row (γ to 4 decimals; ∞ infeasible, – not run)."""

        def f(x: float) -> str:
            return "∞" if x == math.inf else ("–" if not np.isfinite(x) else f"{x:.4f}")

        # α scales Σ, γ and the empirical L2 gains are ratios: all dimensionless
        head = ("| uncertain | α [–] | γ fixed robust [–] | γ K0 alone [–] | γ Step 1+2 [–] "
                "| γ co-design [–] | co-design vs fixed robust [%] | γ fixed, bounded K0 [–] "
                "| γ co-design, bounded K0 [–] | bounded: co-design vs fixed [%] "
                "| emp. fixed [–] | emp. Step 1+2 [–] | emp. co-design [–] |\n"
                "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n")

        def rel(co: float, fixed: float) -> str:
            if np.isfinite(fixed) and np.isfinite(co):
                return f"{100 * (co / fixed - 1):+.2f} %"
            return "only adaptive feasible" if np.isfinite(co) else "–"

        lines = []
        for r in self.rows:
            lines.append(
                f"| {r.structure} | {r.alpha:g} | {f(r.gamma_fixed)} | {f(r.gamma_k0_alone)} "
                f"| {f(r.gamma_step12)} | {f(r.gamma_codesign)} "
                f"| {rel(r.gamma_codesign, r.gamma_fixed)} | {f(r.gamma_fixed_bounded)} "
                f"| {f(r.gamma_codesign_bounded)} "
                f"| {rel(r.gamma_codesign_bounded, r.gamma_fixed_bounded)} "
                f"| {f(r.empirical_fixed)} | {f(r.empirical_step12)} "
                f"| {f(r.empirical_codesign)} |")
        return head + "\n".join(lines) + "\n"


def restrict_parameters(
    plant: UncertainAffineSystem, coordinates: Sequence[int]
) -> UncertainAffineSystem:
    """The plant with only the parameters ``coordinates`` uncertain (the others at 0)."""
    idx = [int(i) for i in coordinates]
    if not idx or any(not 0 <= i < plant.n_params for i in idx) or len(set(idx)) != len(idx):
        raise ParameterError(
            f"coordinates must be distinct indices in 0..{plant.n_params - 1}; got {idx}")
    names = tuple(plant.parameter_names[i] for i in idx) if plant.parameter_names else ()
    return UncertainAffineSystem(
        plant.A0, plant.A[idx], plant.B0, plant.Bw0, plant.C1, plant.B[idx], plant.Bw[idx],
        state_names=plant.state_names, input_names=plant.input_names,
        output_names=plant.output_names, parameter_names=names)


def _scenarios(ellipsoid: Ellipsoid, settings: AdaptiveStudySettings,
               weights: PerformanceWeights, rng: np.random.Generator) -> list[Scenario]:
    """The Monte Carlo: constant θ on ∂(αΔ) and one θ(t) inside; paper-like r_d and ζ1."""
    out: list[Scenario] = []
    if settings.n_constant == 0:
        return out
    ref, dist = [1.0], pulse_signal(5.0, 3.0, 4.0)
    for v in rng.standard_normal((settings.n_constant, ellipsoid.dim)):
        out.append(Scenario(settings.t_final, ref, disturbance=dist,
                            theta=ellipsoid.boundary_point(v), weights=weights,
                            ellipsoid=ellipsoid, name="constant"))
    out.append(Scenario(settings.t_final, ref, disturbance=dist,
                        theta=ellipsoid_trajectory(ellipsoid, radius=0.9), weights=weights,
                        ellipsoid=ellipsoid, name="time-varying"))
    return out


def _empirical(plant: UncertainAffineSystem, law: StateFeedbackLaw | None,
               scenarios: Sequence[Scenario], dt: float, notes: list[str], what: str) -> float:
    if law is None or not scenarios:
        return math.nan
    worst = 0.0
    for sc in scenarios:
        res = simulate(LinearUncertainPlant(plant), law, sc, dt=dt)
        if res.status is not SimulationStatus.SUCCESS:
            notes.append(f"{what}: {res.message}")
            return math.nan
        worst = max(worst, float(res.metrics.l2_gain))
    return worst


def _feasibility_limit(test: Callable[[float], bool], alpha_max: float, rtol: float
                       ) -> tuple[float, bool]:
    """Largest ``α`` in ``[1/alpha_max, alpha_max]`` with ``test(α)``, and whether capped.

    Brackets from ``α = 1`` outwards by factors of 2, then bisects (log scale). Starting at
    the design's own scale matters: a solve at a tiny ``Σ`` can fail numerically (the
    ``Y_i`` are multiplied by ``θ̂_i`` only), although feasibility is monotone in theory.
    """
    lo, hi = math.nan, math.inf
    if test(1.0):
        lo, a = 1.0, 2.0
        while a <= alpha_max:
            if not test(a):
                hi = a
                break
            lo, a = a, 2.0 * a
        if not np.isfinite(hi):
            return lo, True
    else:
        hi, a = 1.0, 0.5
        while a >= 1.0 / alpha_max:
            if test(a):
                lo = a
                break
            hi, a = a, 0.5 * a
        if not np.isfinite(lo):
            return 0.0, False
    while hi / lo - 1.0 > rtol:
        mid = math.sqrt(lo * hi)
        if test(mid):
            lo = mid
        else:
            hi = mid
    return lo, False


def _gamma(d: VariableGainDesign) -> float:
    return float(d.gamma) if d.success else math.inf


def adaptive_study(
    plant: UncertainAffineSystem | None = None,
    sigma: Sequence[float] | None = None,
    weights: PerformanceWeights | None = None,
    *,
    settings: AdaptiveStudySettings | None = None,
    progress: Progress | None = None,
) -> AdaptiveStudy:
    r"""Certified and empirical ``γ`` of fixed and adaptive designs over ``α`` and structure.

    Parameters
    ----------
    plant : UncertainAffineSystem, optional
        Default: the paper's yaw model (``θ = (dk5, dk1, dgain)``, relative).
    sigma : sequence of float, shape (N,), optional
        Diagonal of ``Σ`` for the full plant (default the paper's ``(0.5, 0.3, 0.2)``);
        each structure uses its coordinates' entries, scaled by ``α``.
    weights : PerformanceWeights, optional
        Default the paper's.
    settings : AdaptiveStudySettings, optional
    progress : Progress, optional
        One stage per uncertainty structure (its feasibility limits, then one step per
        ``α``; :mod:`adaptive_hinf._progress`). Each case's γ are logged at INFO level
        (``logging.getLogger("adaptive_hinf.workflows.adaptive_study")``). A callable of
        one message, the old form, is told each stage's label and deprecated.

    Returns
    -------
    AdaptiveStudy
    """
    cfg = settings or AdaptiveStudySettings()
    prog = as_progress(progress, where="adaptive_study")
    full = plant if plant is not None else paper_yaw_system()
    sig = np.asarray(PAPER_SIGMA if sigma is None else sigma, dtype=np.float64)
    if sig.shape != (full.n_params,):
        raise ParameterError(f"sigma must have {full.n_params} entries; got {sig.shape}")
    w = weights if weights is not None else paper_yaw_weights()
    rng = np.random.default_rng(cfg.seed)
    rows: list[StudyRow] = []
    limits: list[FeasibilityLimit] = []
    # default options: the diagnosis fallback (cvxpy) rescues Clarabel-back-end failures
    # at feasible points, which would otherwise break the bisection (measured: co-design
    # on the A terms at α = 1).
    quick = VariableGainOptions(suboptimality=0)  # the minimum γ (see the module's notes)
    for structure in cfg.structures:
        prog.start(total=len(cfg.alphas), done=0,
                   label=f"adaptive study, {structure.name}: feasibility limits, then α")
        sub = restrict_parameters(full, structure.coordinates)
        aug = augment_with_integrator(sub)
        step1 = nominal_hinf_lmi(aug, w, options=cfg.step1)
        sig_s = sig[list(structure.coordinates)]
        found: dict[str, float] = {}
        capped: list[str] = []
        tests: dict[str, Callable[[float], bool]] = {
            "fixed": lambda a: robust_state_feedback(
                aug, Ellipsoid(a * sig_s), w, options=quick).success,  # noqa: B023
            "step12": lambda a: step1.success and variable_gain_synthesis(  # noqa: B023
                aug, Ellipsoid(a * sig_s), w, step1.K, options=quick).success,  # noqa: B023
            "codesign": lambda a: variable_gain_synthesis(
                aug, Ellipsoid(a * sig_s), w, None, options=quick).success,  # noqa: B023
        }
        for key, test in tests.items():
            found[key], cap = _feasibility_limit(test, cfg.limit_alpha_max, cfg.limit_rtol)
            if cap:
                capped.append(key)
        limits.append(FeasibilityLimit(structure.name, found["fixed"], found["step12"],
                                       found["codesign"], tuple(capped)))
        for alpha in cfg.alphas:
            notes: list[str] = []
            ell = Ellipsoid(alpha * sig[list(structure.coordinates)])
            zero_k = np.zeros((aug.n_params, aug.n_inputs, aug.n_states))
            fixed = robust_state_feedback(aug, ell, w, options=quick)
            codesign = variable_gain_synthesis(aug, ell, w, None, options=quick)
            step12 = (variable_gain_synthesis(aug, ell, w, step1.K) if step1.success
                      else None)
            k0_alone = (evaluate_variable_gains(aug, ell, w, step1.K, zero_k)
                        if step1.success else None)
            # the simulated fixed gain and co-design: the designs with a bounded K0 (the
            # minimum-γ ones have gains of order 1e8 and diverge at any usable step)
            sims: dict[str, tuple[float, StateFeedbackLaw | None]] = {
                "fixed": (math.nan, None), "codesign": (math.nan, None)}
            if cfg.gain_bound is not None:
                gb = VariableGainOptions(gain_bound=cfg.gain_bound)
                fb = robust_state_feedback(aug, ell, w, options=gb)
                cb = variable_gain_synthesis(aug, ell, w, None, options=gb)
                sims["fixed"] = (_gamma(fb), FixedGainLaw(fb.K0) if fb.success else None)
                sims["codesign"] = (_gamma(cb),
                                    AdaptiveLaw.from_design(cb) if cb.success else None)
            scenarios = _scenarios(ell, cfg, w, rng)
            step12_law = (AdaptiveLaw.from_design(step12)
                          if step12 is not None and step12.success else None)
            row = StudyRow(
                structure=structure.name, alpha=alpha, gamma_fixed=_gamma(fixed),
                gamma_k0_alone=_gamma(k0_alone) if k0_alone is not None else math.inf,
                gamma_step12=_gamma(step12) if step12 is not None else math.inf,
                gamma_codesign=_gamma(codesign),
                empirical_fixed=_empirical(sub, sims["fixed"][1], scenarios, cfg.dt, notes,
                                           "fixed"),
                empirical_step12=_empirical(sub, step12_law, scenarios, cfg.dt, notes,
                                            "step12"),
                empirical_codesign=_empirical(sub, sims["codesign"][1], scenarios, cfg.dt,
                                              notes, "codesign"),
                notes=tuple(notes), gamma_fixed_bounded=sims["fixed"][0],
                gamma_codesign_bounded=sims["codesign"][0])
            rows.append(row)
            _LOG.info("%s α=%g: γ fixed %.4f, Step 1+2 %.4f, co-design %.4f", structure.name,
                      alpha, row.gamma_fixed, row.gamma_step12, row.gamma_codesign)
            prog.advance(1)
        prog.finish()
    return AdaptiveStudy(rows=tuple(rows), limits=tuple(limits), settings=cfg)
