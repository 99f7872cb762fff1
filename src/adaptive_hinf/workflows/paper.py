"""The paper's Section IV from scratch: Step 1, Step 2, certificates and simulations.

Data flows one way: plant → augmentation → synthesis → controllers → simulation. This module
returns data; :mod:`adaptive_hinf.report.paper_report` turns it into files.
"""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._progress import Progress, Stages, as_progress
from ..control import AdaptiveLaw, FixedGainLaw
from ..models import AugmentedSystem, Ellipsoid, PerformanceWeights, augment_with_integrator
from ..models.uncertain_system import UncertainAffineSystem
from ..plants import (
    PAPER_T_FINAL,
    PlantChain,
    YawUncertainty,
    build_plant_chain,
    identify_yaw_uncertainty,
    paper_gains,
    paper_identified_yaw_model,
    paper_trim,
    paper_yaw_ellipsoid,
    paper_yaw_system,
    paper_yaw_weights,
    yaw_identification_experiment,
)
from ..simulation import LinearUncertainPlant, NonlinearPlant, SimulationResult, simulate
from ..synthesis import (
    NominalDesign,
    NominalHinfOptions,
    RobustnessSummary,
    SampleRateLimits,
    VariableGainDesign,
    evaluate_variable_gains,
    nominal_hinf_lmi,
    nominal_hinf_riccati,
    sample_rate_limits,
    variable_gain_synthesis,
)
from .adaptive_study import AdaptiveStudy, adaptive_study
from .paper_scenario import paper_scenario
from .robustness import paper_robustness
from .saturation_study import SaturationStudy, paper_saturation_study

__all__ = ["PaperReproduction", "ReproductionSettings", "ScenarioRun", "reproduce_paper"]

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class ReproductionSettings:
    """Settings of :func:`reproduce_paper` (defaults: the paper's Section IV).

    Attributes
    ----------
    step1 : NominalHinfOptions
        Step 1 for our own ``K0``. Default: 5 % above the LMI infimum (the minimum-γ gain
        has entries of order 1e5 and is not usable).
    dt : float
        Simulation step (fixed-step RK4, controller evaluated at every stage).
    t_final : float
    tv_radius : float
        Normalised radius of the time-varying ``θ(t)`` inside the ellipsoid.
    corner_direction : tuple of float
        Direction ``v`` of the constant boundary parameter ``θ = Σ v/||v||`` of the third
        scenario (default: every parameter at its lower side, the weakest plant).
    nonlinear : bool
        Also run the scenarios on the identified nonlinear model (22) about its trim, and
        build the plant chain (rotor fits, trim, linearisation error).
    identification : bool
        Also run the chain excite → identify (Fogel–Huang, minimum volume) → Σ → Step 2 →
        simulate, on a simulated experiment with eq (22) and bounded measurement noise.
    saturation : bool
        Also run the tail-pitch saturation study on eq (22) (limits ±1° and ±0.5° about the
        trim, command stepped back at 5 s, anti-windup off / back-calculation /
        conditional; see docs/actuators.md). Off by default: it takes about a minute.
    sampled : bool
        Also compute the sample-rate limits of the published gains and of our Step 2
        (:func:`~adaptive_hinf.synthesis.sample_rate_limits`: certified up to h₁, frozen
        ZOH loop unstable beyond h₂, certified γ_h over a grid of rates; issue 11). Off by
        default: about 30 SDPs, 2-4 minutes.
    robustness : bool
        Also compute the robustness margins of both designs
        (:func:`~adaptive_hinf.workflows.paper_robustness`: certified Σ scale α*, the worst
        frozen corner pair, the nominal loop's margins). Off by default: 2-4 minutes.
    study : bool
        Also run the adaptive-versus-fixed study over the Σ scale
        (:func:`~adaptive_hinf.workflows.adaptive_study`). Off by default: several minutes.
    second_process : bool
        Run the nonlinear runs in a second process (``multiprocessing``'s ``spawn``) while
        this one runs the linear runs, the plant chain and the identification: the same
        runs, bit for bit, in about 5 s less on two cores. Off by default, because a
        spawned process imports the caller's main module again: a script that calls
        :func:`reproduce_paper` must then do so under ``if __name__ == "__main__":``.
        ``adaptive-hinf reproduce`` sets it. On a one-core machine the runs stay in this
        process.
    """

    step1: NominalHinfOptions = field(default_factory=lambda: NominalHinfOptions(
        suboptimality=0.05))
    dt: float = 1e-3
    t_final: float = PAPER_T_FINAL
    tv_radius: float = 0.9
    corner_direction: tuple[float, ...] = (-1.0, -1.0, -1.0)
    nonlinear: bool = True
    identification: bool = True
    saturation: bool = False
    sampled: bool = False
    robustness: bool = False
    study: bool = False
    second_process: bool = False


@dataclass(frozen=True, eq=False)
class ScenarioRun:
    """One scenario simulated with the nominal and the adaptive controller of one design.

    ``plant`` is ``"linear"`` (the printed model, deviation coordinates) or ``"nonlinear"``
    (eq 22 about its trim, absolute coordinates: ``phi_offset`` and ``u_offset`` are the trim
    yaw angle and tail pitch, subtracted for plots).
    """

    name: str
    description: str
    design: str
    nominal: SimulationResult
    adaptive: SimulationResult
    plant: str = "linear"
    phi_offset: float = 0.0
    u_offset: float = 0.0


@dataclass(frozen=True, eq=False)
class PaperReproduction:
    """Everything :func:`reproduce_paper` computed.

    Attributes
    ----------
    plant, aug, ellipsoid, weights
        The paper's problem under our reading (B_ω = [0; 1], Γ = 0).
    step1_min : NominalDesign
        Minimum-γ LMI design (γ_min and its huge gain).
    step1_riccati : NominalDesign
        Riccati γ-iteration (γ_min to compare) and its central gain at the Step 1 level.
    step1 : NominalDesign
        Our ``K0`` (``settings.step1``).
    ours : VariableGainDesign
        Step 2 on our ``K0``.
    ours_on_published_k0 : VariableGainDesign
        Step 2 on the published ``K0`` (comparable with the published ``K1..K3``).
    published : VariableGainDesign
        The published ``K0..K3`` with the best ``X`` LMI (16) admits (their certificate).
    runs : tuple of ScenarioRun
    chain : PlantChain or None
        Rotor physics → fits → eq (22) → trim → linearisation (``settings.nonlinear``).
    identification : YawUncertainty or None
        The identified parameter set (``settings.identification``).
    identified : VariableGainDesign or None
        Step 2 on our ``K0`` with the identified ellipsoid in place of the paper's Σ.
    saturation : SaturationStudy or None
        The saturation study (``settings.saturation``).
    sample_rates : tuple of SampleRateLimits or None
        Rate limits of the published gains and of our Step 2 (``settings.sampled``).
    robustness : dict of str to RobustnessSummary or None
        Margins of ``"published"`` and ``"ours"`` (``settings.robustness``).
    adaptive_study : AdaptiveStudy or None
        The adaptive-versus-fixed study (``settings.study``).
    timings : dict of str to float
    """

    settings: ReproductionSettings
    plant: UncertainAffineSystem
    aug: AugmentedSystem
    ellipsoid: Ellipsoid
    weights: PerformanceWeights
    step1_min: NominalDesign
    step1_riccati: NominalDesign
    step1: NominalDesign
    ours: VariableGainDesign
    ours_on_published_k0: VariableGainDesign
    published: VariableGainDesign
    runs: tuple[ScenarioRun, ...]
    chain: PlantChain | None
    identification: YawUncertainty | None
    identified: VariableGainDesign | None
    saturation: SaturationStudy | None
    timings: dict[str, float]
    sample_rates: tuple[SampleRateLimits, ...] | None = None
    robustness: dict[str, RobustnessSummary] | None = None
    adaptive_study: AdaptiveStudy | None = None


def reproduce_paper(
    settings: ReproductionSettings | None = None,
    *,
    progress: Progress | None = None,
) -> PaperReproduction:
    """Reproduce Section IV: designs, certificates and the Figs 5-6 simulations.

    Parameters
    ----------
    settings : ReproductionSettings, optional
    progress : Progress, optional
        Told of each stage, labelled with what it computes, as one step
        (:mod:`adaptive_hinf._progress`; the CLI draws it with tqdm). A callable of one
        message, the old form, is told each label and deprecated.

    Returns
    -------
    PaperReproduction
    """
    s = settings or ReproductionSettings()
    prog = as_progress(progress, where="reproduce_paper")
    stages = Stages(prog)
    say = stages.next
    timings: dict[str, float] = {}

    def timed(key: str, fn: Callable[..., Any], *a: Any, **kw: Any) -> Any:
        t0 = time.perf_counter()
        out = fn(*a, **kw)
        timings[key] = time.perf_counter() - t0
        return out

    plant = paper_yaw_system()
    aug = augment_with_integrator(plant)
    ell = paper_yaw_ellipsoid()
    w = paper_yaw_weights().checked_for(aug)
    k0_pub, k_pub = paper_gains()

    say("certifying the published gains (Theorem 1, 64 corner pairs)")
    published = timed("published_certificate", evaluate_variable_gains, aug, ell, w, k0_pub,
                      k_pub)
    say("Step 1: nominal H∞ (LMI minimum γ, Riccati γ-iteration, suboptimal K0)")
    step1_min = timed("step1_lmi_min", nominal_hinf_lmi, aug, w)
    step1 = timed("step1_lmi", nominal_hinf_lmi, aug, w, options=s.step1)
    level = step1.gamma if step1.success else None
    step1_riccati = timed("step1_riccati", nominal_hinf_riccati, aug, w, gamma=level)
    say("Step 2: variable gains K1..K3 (LMI 16)")
    ours = timed("step2", variable_gain_synthesis, aug, ell, w,
                 step1.K if step1.success else k0_pub)
    ours_pub = timed("step2_published_k0", variable_gain_synthesis, aug, ell, w, k0_pub)

    # The nonlinear runs need only the two designs: a second core computes them while this
    # process runs the linear ones, the plant chain and the identification.
    pair = (("published", published), ("ours", ours))
    background = (_start_nonlinear_runs(s, ell, pair) if s.nonlinear and s.second_process
                  else None)
    try:
        corner = ell.boundary_point(s.corner_direction)
        scenarios = [
            ("nominal", "θ ≡ 0 (nominal plant)", paper_scenario(t_final=s.t_final)),
            ("time_varying", f"time-varying θ(t) inside Δ (radius {s.tv_radius:g})",
             paper_scenario(time_varying=True, radius=s.tv_radius, t_final=s.t_final)),
            ("corner", f"constant θ = {np.round(corner, 3).tolist()} on ∂Δ",
             paper_scenario(theta=corner, t_final=s.t_final)),
        ]
        runs: list[ScenarioRun] = []
        lin = LinearUncertainPlant(plant)
        t0 = time.perf_counter()
        for label, design in pair:
            if not design.success:
                continue
            for name, desc, sc in scenarios:
                say(f"simulating {label} gains, {desc}")
                nominal = simulate(lin, FixedGainLaw(design.K0, n_params=aug.n_params), sc, dt=s.dt)
                adaptive = simulate(lin, AdaptiveLaw.from_design(design), sc, dt=s.dt)
                runs.append(ScenarioRun(name=name, description=desc, design=label,
                                        nominal=nominal, adaptive=adaptive))
        timings["simulations"] = time.perf_counter() - t0
        chain = None
        if s.nonlinear:
            say("plant chain: rotor physics, quadratic fits, trim, linearisation error")
            chain = timed("plant_chain", build_plant_chain)
            t0 = time.perf_counter()
            if background is None:
                runs += _nonlinear_runs(s, ell, pair, say)
                timings["nonlinear_simulations"] = time.perf_counter() - t0
            else:
                say("the nonlinear model (22): waiting for its runs (a second process)")
                runs += background.result(say)
                timings["nonlinear_simulations (second process, wait)"] = (
                    time.perf_counter() - t0)
        ident, identified = None, None
        if s.identification:
            say("identification: PRBS experiment on eq (22), Fogel–Huang OBE, Σ, Step 2")
            t0 = time.perf_counter()
            ex = yaw_identification_experiment()
            ident = identify_yaw_uncertainty(ex.data, noise_phi=ex.noise_phi, noise_r=ex.noise_r)
            timings["identification"] = time.perf_counter() - t0
            if ident.ellipsoid is not None:
                k0 = step1.K if step1.success else k0_pub
                identified = timed("step2_identified", variable_gain_synthesis, aug,
                                   ident.ellipsoid, w, k0)
                if identified.success:
                    ell_id = ident.ellipsoid
                    for name, desc, varying in (
                        ("nominal", "θ ≡ 0 (nominal plant)", False),
                        ("time_varying", f"time-varying θ(t) inside the identified Δ (radius "
                         f"{s.tv_radius:g})", True),
                    ):
                        sc = paper_scenario(time_varying=varying, radius=s.tv_radius,
                                            t_final=s.t_final, ellipsoid=ell_id)
                        runs.append(ScenarioRun(
                            name=name, description=desc, design="identified",
                            nominal=simulate(lin, FixedGainLaw(identified.K0, n_params=3), sc,
                                             dt=s.dt),
                            adaptive=simulate(lin, AdaptiveLaw.from_design(identified), sc,
                                              dt=s.dt)))
        study = None
        if s.saturation:
            say("saturation study on eq (22): ±1° and ±0.5° pitch limits, anti-windup off/on")
            study = timed("saturation_study", paper_saturation_study, (1.0, 0.5),
                          command_off=5.0, dt=s.dt, t_final=s.t_final)
        designs = {"published": published, "ours": ours}
        passed = {k: d for k, d in designs.items() if d.success}
        rates = None
        if s.sampled and passed:
            say("sampled data: certified h₁, frozen-unstable h₂ and γ_h over rates (SDPs)")
            names = {"published": "published gains", "ours": "our Step 2"}
            rates = tuple(timed("sample_rate_limits", sample_rate_limits,
                                {names[k]: d for k, d in passed.items()}))
        margins = None
        if s.robustness and passed:
            say("robustness: certified Σ scale α*, worst frozen pair, loop margins")
            margins = timed("robustness", paper_robustness, passed)
        study_result = None
        if s.study:
            say("adaptive-versus-fixed study over the Σ scale α")
            stages.close()  # the study reports its own stages
            study_result = timed("adaptive_study", adaptive_study, progress=prog)
        stages.close()
        return PaperReproduction(
            settings=s, plant=plant, aug=aug, ellipsoid=ell, weights=w, step1_min=step1_min,
            step1_riccati=step1_riccati, step1=step1, ours=ours, ours_on_published_k0=ours_pub,
            published=published, runs=tuple(runs), chain=chain, identification=ident,
            identified=identified, saturation=study, timings=timings, sample_rates=rates,
            robustness=margins, adaptive_study=study_result)
    finally:
        if background is not None:
            background.close()


class _SecondProcess:
    """:func:`_nonlinear_runs` in a spawned worker process, its result sent back through a
    pipe. :meth:`result` waits for it (or, if the process ended without one, runs them in
    this process); :meth:`close` ends the process whatever happened. The same code on the
    same inputs: the same runs, bit for bit."""

    def __init__(self, s: ReproductionSettings, ell: Ellipsoid,
                 designs: tuple[tuple[str, VariableGainDesign], ...]) -> None:
        import multiprocessing

        ctx = multiprocessing.get_context("spawn")
        self._args = (s, ell, designs)
        self._recv, send = ctx.Pipe(duplex=False)
        self._proc = ctx.Process(target=_nonlinear_child, args=(send, *self._args),
                                 name="adaptive-hinf nonlinear runs", daemon=True)
        try:
            self._proc.start()
        finally:
            send.close()

    def result(self, say: Callable[[str], None]) -> list[ScenarioRun]:
        try:
            kind, value = self._recv.recv()
        except (EOFError, OSError):
            self._proc.join()
            logger.warning("the worker process of the nonlinear runs ended without a result "
                           "(exit code %s): running them in this process", self._proc.exitcode)
            return _nonlinear_runs(*self._args, say)
        self._proc.join()
        if kind == "error":
            raise value
        runs: list[ScenarioRun] = value
        return runs

    def close(self) -> None:
        if self._proc.is_alive():
            self._proc.terminate()
        self._proc.join()
        self._recv.close()


def _nonlinear_child(conn: Any, s: ReproductionSettings, ell: Ellipsoid,
                     designs: tuple[tuple[str, VariableGainDesign], ...]) -> None:
    """The worker process of :class:`_SecondProcess`: the runs, or the exception raised."""
    try:
        runs = _nonlinear_runs(s, ell, designs, None)
    except BaseException as exc:  # every failure (an interrupt too) goes to the parent
        conn.send(("error", exc))
    else:
        conn.send(("ok", runs))
    finally:
        conn.close()


def _start_nonlinear_runs(
    s: ReproductionSettings, ell: Ellipsoid,
    designs: tuple[tuple[str, VariableGainDesign], ...],
) -> _SecondProcess | None:
    """The nonlinear runs started in a second process; ``None`` (the caller runs them
    itself) on a one-core machine, without a successful design, or where no process can
    be started."""
    if (os.cpu_count() or 1) < 2 or not any(d.success for _, d in designs):
        return None
    try:
        return _SecondProcess(s, ell, designs)
    except (OSError, RuntimeError, ImportError) as exc:  # no second process here
        logger.info("nonlinear runs in this process (no worker process: %s)", exc)
        return None


def _nonlinear_runs(
    s: ReproductionSettings, ell: Ellipsoid,
    designs: tuple[tuple[str, VariableGainDesign], ...],
    say: Callable[[str], None] | None,
) -> list[ScenarioRun]:
    """The Section IV scenario on eq (22) about its trim (absolute coordinates, degrees).

    The command is ``φ0 + 20`` from the trim ``(φ0, θ_tr0)`` of
    :func:`~adaptive_hinf.plants.paper_trim`; ``θ`` scales ``k5``, ``k1`` and the input
    nonlinearity as in the linear model.
    """
    model = paper_identified_yaw_model()
    trim = paper_trim(model)
    nl = NonlinearPlant.from_model(model, trim=trim, name="eq (22)")
    phi0 = float(trim.x[0])
    cases = [
        ("nominal", "eq (22), θ ≡ 0", False),
        ("time_varying", f"eq (22), time-varying θ(t) (radius {s.tv_radius:g})", True),
    ]
    out = []
    for label, design in designs:
        if not design.success:
            continue
        for name, desc, varying in cases:
            if say is not None:
                say(f"simulating {label} gains on the nonlinear model, {desc}")
            sc = paper_scenario(time_varying=varying, radius=s.tv_radius, t_final=s.t_final,
                                ellipsoid=ell, x0=trim.x, reference_offset=phi0)
            nominal = simulate(nl, FixedGainLaw(design.K0, n_params=ell.dim), sc, dt=s.dt)
            adaptive = simulate(nl, AdaptiveLaw.from_design(design), sc, dt=s.dt)
            out.append(ScenarioRun(name=name, description=desc, design=label,
                                   nominal=nominal, adaptive=adaptive, plant="nonlinear",
                                   phi_offset=phi0, u_offset=float(trim.u[0])))
    return out
