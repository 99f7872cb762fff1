r"""From an uncertain plant and its ellipsoid to a certified design: Steps 1 and 2 in one call.

``plant, Δ, weights → integral augmentation (eq 10) → K0 (Step 1, nominal H∞) → K1..KN
(Step 2, Theorem 1) → certificate``, and beside it the alternatives of
:func:`~adaptive_hinf.synthesis.compare_designs` (the co-designed ``K0`` and the best fixed
robust gain): when Theorem 1 on the nominal ``K0`` certifies a much worse ``γ`` than one
of them (issue 17: 8.70 against 2.79 on a quadrotor yaw loop), the result says so and
names co-design as what to try. ``adaptive-hinf design PLANT.json`` is a thin layer over
:func:`design_plant`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any, Literal

import numpy as np

from .._exceptions import ParameterError
from .._progress import Progress, Stages, as_progress
from ..models import (
    AugmentedSystem,
    Ellipsoid,
    PerformanceWeights,
    UncertainAffineSystem,
    augment_with_integrator,
)
from ..synthesis import (
    DesignComparison,
    NominalDesign,
    NominalHinfOptions,
    VariableGainDesign,
    VariableGainOptions,
    compare_designs,
    nominal_hinf_lmi,
    variable_gain_synthesis,
)

__all__ = ["PlantDesign", "PlantDesignSettings", "design_plant", "tracking_weights"]

#: Theorem 1 on the nominal ``K0`` is reported as much worse than an alternative when its
#: certified ``γ`` exceeds the alternative's by this factor.
DEFAULT_WORSE_FACTOR = 1.25


def tracking_weights(aug: AugmentedSystem, *, state: Any = 1.0, input: Any = 0.1
                     ) -> PerformanceWeights:
    """Diagonal weights of eq (11): ``z = [W_x x̄; ρ u]``, ``Γ = 0``.

    Parameters
    ----------
    aug : AugmentedSystem
    state : float or array_like, shape (p + n,)
        Weights of the augmented state ``x̄ = [∫e; x]`` (a scalar for all of them).
    input : float or array_like, shape (m,)
        Weights ``ρ`` of the inputs (> 0, so that ``D`` has full column rank).

    Examples
    --------
    >>> from adaptive_hinf.models import augment_with_integrator
    >>> from adaptive_hinf.plants import paper_yaw_system
    >>> w = tracking_weights(augment_with_integrator(paper_yaw_system()), state=[4, 1, 1],
    ...                      input=1)
    >>> w.C.shape, w.D.ravel().tolist()
    ((4, 3), [0.0, 0.0, 0.0, 1.0])
    """
    nbar, m = aug.n_states, aug.n_inputs
    ws = np.broadcast_to(np.asarray(state, dtype=np.float64), (nbar,)) if np.ndim(state) == 0 \
        else np.asarray(state, dtype=np.float64)
    wu = np.broadcast_to(np.asarray(input, dtype=np.float64), (m,)) if np.ndim(input) == 0 \
        else np.asarray(input, dtype=np.float64)
    if ws.shape != (nbar,):
        raise ParameterError(f"state weights: {nbar} values expected (the augmented state "
                             f"[integrals; states]); got {ws.size}")
    if wu.shape != (m,):
        raise ParameterError(f"input weights: {m} values expected; got {wu.size}")
    if not (np.all(np.isfinite(ws)) and np.all(ws >= 0)):
        raise ParameterError("state weights must be finite and >= 0")
    if not (np.all(np.isfinite(wu)) and np.all(wu > 0)):
        raise ParameterError("input weights must be finite and > 0")
    c = np.vstack([np.diag(ws), np.zeros((m, nbar))])
    d = np.vstack([np.zeros((nbar, m)), np.diag(wu)])
    return PerformanceWeights(c, d)


@dataclass(frozen=True)
class PlantDesignSettings:
    """Options of :func:`design_plant`.

    Attributes
    ----------
    step1 : NominalHinfOptions
        Step 1 (default: 5 % above ``γ_min``, :data:`~adaptive_hinf.synthesis.nominal_lmi.
        DEFAULT_SUBOPTIMALITY`). Its ``sample_time`` makes Step 1 warn about a loop too
        fast for it, and the design run law (17) in the sampled loop on frozen plants at
        it (:func:`~adaptive_hinf.synthesis.law_frozen_check`), warning when one diverges.
    step2 : VariableGainOptions
        Theorem 1 (``vertices``, ``suboptimality`` or ``gain_bound`` of a co-designed
        ``K0``, ...).
    k0 : {"nominal", "codesign"}
        ``K0`` from Step 1 (the paper's method) or co-designed with ``K1..KN``
        (``variable_gain_synthesis(..., K0=None)``: by default 5 % above its minimum γ at
        the least gain, ``step2.suboptimality``; or bounded, ``step2.gain_bound``). Its
        loop is judged against ``step1.sample_time`` when ``step2.sample_time`` is unset.
    compare : bool
        With ``k0="nominal"``: also solve the co-design and the best fixed robust gain
        (:func:`~adaptive_hinf.synthesis.compare_designs`, two more SDPs), both with
        ``||K0||₂`` bounded by ``step2.gain_bound`` or, without one, by the nominal
        ``K0``'s (a comparison at equal gain size), and warn when Theorem 1 on the
        nominal ``K0`` is more than ``worse_factor`` times worse.
    worse_factor : float
    """

    step1: NominalHinfOptions = field(default_factory=NominalHinfOptions)
    step2: VariableGainOptions = field(default_factory=VariableGainOptions)
    k0: Literal["nominal", "codesign"] = "nominal"
    compare: bool = True
    worse_factor: float = DEFAULT_WORSE_FACTOR

    def __post_init__(self) -> None:
        if self.k0 not in ("nominal", "codesign"):
            raise ParameterError(f"k0 must be 'nominal' or 'codesign'; got {self.k0!r}")
        if not (math.isfinite(self.worse_factor) and self.worse_factor >= 1):
            raise ParameterError(f"worse_factor must be >= 1; got {self.worse_factor}")


@dataclass(frozen=True, eq=False)
class PlantDesign:
    """The result of :func:`design_plant`.

    Attributes
    ----------
    aug : AugmentedSystem
    weights : PerformanceWeights
        Checked for ``aug`` (``Γ`` filled in).
    step1 : NominalDesign or None
        ``None`` for a co-designed ``K0``.
    design : VariableGainDesign or None
        Theorem 1 (``None`` when Step 1 failed).
    comparison : DesignComparison or None
        The alternatives, when computed; its ``designs["given K0"]`` is ``design``.
    warnings : tuple of str
        Step 1's (a loop too fast for the sample time), the sampled loop's (law (17)
        diverging on a frozen plant at the sample time) and the comparison's.
    message : str
    """

    aug: AugmentedSystem
    weights: PerformanceWeights
    step1: NominalDesign | None
    design: VariableGainDesign | None
    comparison: DesignComparison | None
    warnings: tuple[str, ...]
    message: str

    @property
    def success(self) -> bool:
        """Whether Theorem 1 gave a certified design."""
        return self.design is not None and self.design.success

    def notes(self) -> dict[str, Any]:
        """JSON-ready summary for the ``notes`` of ``design.json``."""
        out: dict[str, Any] = {"message": self.message, "warnings": list(self.warnings)}
        d = self.design
        if d is not None:
            cert = d.certificate
            out["certificate"] = None if cert is None else {
                "success": bool(cert.success), "gamma_certified": float(cert.gamma_certified),
                "n_pairs": cert.n_pairs, "worst_margin": float(cert.worst_margin),
                "messages": list(cert.messages)}
        if self.step1 is not None:
            s1 = self.step1
            out["step1"] = {"status": s1.status.value, "message": s1.message,
                            "gamma": float(s1.gamma), "gamma_min": float(s1.gamma_min)}
        if self.comparison is not None:
            out["comparison"] = self.comparison.message
        return out


def design_plant(
    plant: UncertainAffineSystem,
    ellipsoid: Ellipsoid,
    weights: PerformanceWeights,
    *,
    settings: PlantDesignSettings | None = None,
    progress: Progress | None = None,
) -> PlantDesign:
    """Integral augmentation, ``K0`` and Theorem 1 for an uncertain plant, certified.

    Parameters
    ----------
    plant : UncertainAffineSystem
        The plant of eq (7) (not augmented), e.g. ``load_identified_plant(path)[0]``.
    ellipsoid : Ellipsoid
    weights : PerformanceWeights
        In augmented coordinates (eq 11); :func:`tracking_weights` builds diagonal ones.
    settings : PlantDesignSettings, optional
    progress : Progress, optional
        Told of each stage, labelled with what it computes, as one step
        (:mod:`adaptive_hinf._progress`; the CLI draws it with tqdm). A callable of one
        message, the old form, is told each label and deprecated.

    Returns
    -------
    PlantDesign
        Failures are statuses (``success`` false, ``message`` says which step and why).

    Raises
    ------
    DimensionError
        Weights of the wrong shape for the augmented plant, or an ellipsoid of the wrong
        dimension.
    """
    cfg = settings or PlantDesignSettings()
    stages = Stages(as_progress(progress, where="design_plant"))
    try:
        return _design(plant, ellipsoid, weights, cfg, stages.next)
    finally:
        stages.close()


def _design(plant: UncertainAffineSystem, ellipsoid: Ellipsoid, weights: PerformanceWeights,
            cfg: PlantDesignSettings, say: Callable[[str], None]) -> PlantDesign:
    aug = augment_with_integrator(plant)
    w = weights.checked_for(aug)
    if ellipsoid.dim != aug.n_params:
        from .._exceptions import DimensionError

        raise DimensionError(f"the ellipsoid has dimension {ellipsoid.dim}; the plant has "
                             f"N = {aug.n_params} uncertain parameters")
    warns: list[str] = []
    if cfg.k0 == "codesign":
        say("Theorem 1 with K0 co-designed")
        step2 = (cfg.step2 if cfg.step2.sample_time is not None or cfg.step1.sample_time
                 is None else replace(cfg.step2, sample_time=cfg.step1.sample_time))
        d = variable_gain_synthesis(aug, ellipsoid, w, None, options=step2)
        warns.extend(d.warnings)  # its loop too fast for the sample time
        warns.extend(_sampled_warnings(d, cfg.step1.sample_time, say))
        return PlantDesign(aug=aug, weights=w, step1=None, design=d, comparison=None,
                           warnings=tuple(warns),
                           message=f"Theorem 1, K0 co-designed: {d.message}")
    say("Step 1: nominal H∞ gain K0")
    s1 = nominal_hinf_lmi(aug, w, options=cfg.step1)
    warns.extend(s1.info.get("warnings", ()))
    if not s1.success:
        return PlantDesign(aug=aug, weights=w, step1=s1, design=None, comparison=None,
                           warnings=tuple(warns), message=f"Step 1 failed: {s1.message}")
    cmp: DesignComparison | None = None
    if cfg.compare:
        say("Step 2: Theorem 1 on K0, beside the co-designed K0 and the best fixed gain")
        # The alternatives with gains no larger than the nominal K0's (unless a bound is
        # given): compared at equal gain size, and each is one command away (the advice).
        bound = (cfg.step2.gain_bound if cfg.step2.gain_bound is not None
                 else float(np.linalg.norm(s1.K, 2)))
        cmp = compare_designs(aug, ellipsoid, w, s1.K, options=replace(
            cfg.step2, gain_bound=bound, suboptimality=None))
        d = cmp.designs["given K0"]
        warns.extend(_comparison_warnings(d, cmp, cfg.worse_factor, bound))
    else:
        say("Step 2: Theorem 1 on K0")
        d = variable_gain_synthesis(aug, ellipsoid, w, s1.K, options=cfg.step2)
    message = f"Step 1: {s1.message}. Step 2 (Theorem 1 on K0): {d.message}"
    warns.extend(_sampled_warnings(d, cfg.step1.sample_time, say))
    return PlantDesign(aug=aug, weights=w, step1=s1, design=d, comparison=cmp,
                       warnings=tuple(warns), message=message)


def _sampled_warnings(design: VariableGainDesign, sample_time: float | None,
                      say: Callable[[str], None]) -> list[str]:
    """Law (17) in the sampled loop on frozen plants at ``sample_time``
    (:func:`~adaptive_hinf.synthesis.law_frozen_check`, necessary for the controller that
    flies; ``adaptive-hinf export`` refuses a rate where it fails)."""
    if sample_time is None or not design.success:
        return []
    from ..synthesis import law_frozen_check
    from ..synthesis.sampled_data import exceeds_one_text

    say(f"law (17) in the sampled loop at {sample_time:g} s, frozen plants")
    chk = law_frozen_check(design, sample_time)
    if not chk.unstable:
        return []
    return [f"at T_s = {sample_time:g} s ({1 / sample_time:.4g} Hz) the sampled adaptive "
            "controller diverges on a frozen plant (law (17) in the loop, per-step growth "
            f"{exceeds_one_text(chk.max_growth)} > 1 at θ = "
            f"{np.round(chk.worst_theta, 4).tolist()}); export refuses it: sample faster, "
            "or slow the loop (a larger input weight or Step 1 suboptimality)"]


def _comparison_warnings(given: VariableGainDesign, cmp: DesignComparison,
                         factor: float, bound: float) -> list[str]:
    """What the comparison tells a user of Theorem 1 on the nominal ``K0`` (the
    alternatives were solved with ``gain_bound=bound``, which the advice repeats)."""
    best = cmp.designs[cmp.best]
    if cmp.best == "given K0" or not best.success:
        return []
    advice = (f"try co-design with the gain bound {bound:.6g} (PlantDesignSettings("
              f"k0='codesign', step2=VariableGainOptions(gain_bound={bound:.6g})); "
              f"adaptive-hinf design --k0 codesign --gain-bound {bound:.6g})")
    if not given.success:
        return [f"Theorem 1 on the nominal K0 does not certify ({given.status.name}), but "
                f"the {cmp.best} does (γ = {best.gamma:.6g}): {advice}"]
    if given.gamma > factor * best.gamma:
        return [f"Theorem 1 on the nominal K0 certifies γ = {given.gamma:.6g}, "
                f"{given.gamma / best.gamma:.3g} times the {cmp.best}'s γ = "
                f"{best.gamma:.6g}: {advice}"]
    return []
