r"""Campaign definitions in TOML: schema, validation and a fingerprint.

A campaign file (see ``docs/campaigns.md`` and ``examples/campaigns/``)::

    [campaign]
    name = "demo"
    runs = 200            # scenarios; each is flown by every controller
    seed = 1
    t_final = 10.0
    dt = 1e-3
    chunk_size = 50
    # controller_update = "sampled"   # a digital controller: law every sample_time, ZOH
    # sample_time = 0.01              # s, an integer multiple of dt

    [design]
    source = "paper"      # or: design = "design.json" at the top level

    [[controllers]]
    name = "nominal"
    kind = "nominal"

    [[theta]]
    family = "switching"
    rate = 1.0

    [[disturbance]]
    family = "pulse"
    amplitude = [-10.0, 10.0]

    [[reference]]
    family = "step"
    amplitude = [5.0, 40.0]

Every key is checked; an unknown key, a wrong type or a bad range raises
:class:`~adaptive_hinf.ParameterError` whose message names the key
(``campaign 'demo.toml': key 'theta[0].rat': unknown key (did you mean 'rate'?)``).

A campaign is reproducible from its file alone: the runs depend on the normalised settings
and the seed (:meth:`CampaignSpec.fingerprint`), not on chunking or the number of workers.
"""

from __future__ import annotations

import hashlib
import json
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from .._exceptions import ParameterError
from ._schema import TableReader, spec_error
from .controllers import CONTROLLER_KINDS, ControllerSpec
from .families import FamilyMixture, build_family

__all__ = [
    "LIMITS",
    "CampaignEstimate",
    "CampaignLimits",
    "CampaignSpec",
    "DesignSpec",
    "WorstCaseSpec",
    "estimate_campaign",
    "load_campaign",
    "parse_campaign",
]

#: Integrators of the batched simulator.
BATCH_METHODS = ("euler", "heun", "rk4")


@dataclass(frozen=True)
class DesignSpec:
    """Where the design comes from.

    Attributes
    ----------
    source : {"paper", "file"}
    path : Path, optional
        The ``design.json`` (``source = "file"``), resolved against the campaign file.
    k0 : {"published", "lmi"}
        Step 1 of the paper's design.
    gains : {"synthesize", "published"}
        Step 2 of the paper's design.
    suboptimality : float
        Step 1 LMI level ``(1 + suboptimality) γ_min`` (``k0 = "lmi"``).
    sha256 : str
        Digest of the design file ("" for the paper's design).
    """

    source: Literal["paper", "file"] = "paper"
    path: Path | None = None
    k0: str = "published"
    gains: str = "synthesize"
    suboptimality: float = 0.1
    sha256: str = ""

    def to_dict(self) -> dict[str, Any]:
        """Normalised settings (the path itself is not part of them, its digest is)."""
        return {"source": self.source, "k0": self.k0, "gains": self.gains,
                "suboptimality": self.suboptimality, "sha256": self.sha256}


@dataclass(frozen=True)
class WorstCaseSpec:
    """Settings of the worst-case search (:mod:`adaptive_hinf.campaign.worst_case`).

    Attributes
    ----------
    enabled : bool
    controllers : tuple of str
        Names of the controllers to search (default all).
    t_final, dt : float
        Horizon and step of the search's simulations.
    segments : int
        Pieces of the piecewise-constant ``θ(t)`` (``segments - 1`` switching times).
    disturbance_segments : int
        Pieces of the piecewise-constant ``ω(t)``.
    reference_segments : int
        Pieces of the piecewise-constant reference.
    reference : (float, float)
        Range of each reference level.
    disturbance_bound : float
        ``|ω| <= disturbance_bound`` on each piece.
    maxiter, popsize : int
        Of :func:`scipy.optimize.differential_evolution`.
    seed : int
    controller_update, sample_time, integral_rule
        The campaign's (the search flies the controllers as the runs do).
    """

    enabled: bool = True
    controllers: tuple[str, ...] = ()
    t_final: float = 10.0
    dt: float = 1e-3
    segments: int = 4
    disturbance_segments: int = 5
    reference_segments: int = 4
    reference: tuple[float, float] = (0.0, 20.0)
    disturbance_bound: float = 5.0
    maxiter: int = 20
    popsize: int = 6
    seed: int = 0
    controller_update: str = "continuous"
    sample_time: float | None = None
    integral_rule: str = "forward_euler"

    def simulation_options(self) -> dict[str, Any]:
        """The ``controller_update``/``sample_time``/``integral_rule`` keywords of
        :func:`~adaptive_hinf.simulation.simulate_batch`."""
        return _sampling_options(self)

    def to_dict(self) -> dict[str, Any]:
        """Normalised settings."""
        return {"enabled": self.enabled, "controllers": list(self.controllers),
                "t_final": self.t_final, "dt": self.dt, "segments": self.segments,
                "disturbance_segments": self.disturbance_segments,
                "reference_segments": self.reference_segments,
                "reference": list(self.reference), "disturbance_bound": self.disturbance_bound,
                "maxiter": self.maxiter, "popsize": self.popsize, "seed": self.seed,
                **_sampling_options(self)}


def _sampling_options(spec: Any) -> dict[str, Any]:
    """The sampling settings of a spec (none for a continuous one, so that the fingerprints
    of continuous campaigns are those they always had)."""
    if spec.controller_update == "continuous":
        return {}
    return {"controller_update": spec.controller_update, "sample_time": spec.sample_time,
            "integral_rule": spec.integral_rule}


@dataclass(frozen=True)
class CampaignSpec:
    """A validated campaign.

    Attributes
    ----------
    name : str
    runs : int
        Number of scenarios; run ``i`` is flown by every controller.
    seed : int
    t_final, dt : float
    method : {"euler", "heun", "rk4"}
    chunk_size : int
        Runs per chunk (the unit of work, of atomic output and of resumption).
    trajectory_samples : int
        Samples of the stored (downsampled) trajectories.
    design : DesignSpec
    controllers : tuple of ControllerSpec
    theta, disturbance, reference : FamilyMixture
    worst_case : WorstCaseSpec
    controller_update : {"continuous", "sampled"}
        ``"sampled"``: the controllers run as digital controllers (law (17) every
        ``sample_time``, zero-order hold, discrete integral), as
        ``simulate(..., controller_update="sampled")``; they are then held against the
        sampled-data certificate :func:`~adaptive_hinf.synthesis.certify_sampled` at
        ``sample_time``.
    sample_time : float or None
        The controller period (s) of a sampled campaign, an integer multiple of ``dt``.
    integral_rule : {"forward_euler", "trapezoid"}
        The discrete integral of a sampled campaign (the certificate covers
        ``"forward_euler"`` only).
    source : str
        The file it was read from (for messages).
    text : str
        The file's text, kept in the output manifest.
    dimensions : (int, int, int, int, int)
        ``(n, m, N, p, l)`` of the design's plant (states, inputs, uncertain parameters,
        outputs, disturbances), for :func:`estimate_campaign`.
    """

    name: str
    runs: int
    seed: int
    t_final: float
    dt: float
    method: str
    chunk_size: int
    trajectory_samples: int
    design: DesignSpec
    controllers: tuple[ControllerSpec, ...]
    theta: FamilyMixture
    disturbance: FamilyMixture
    reference: FamilyMixture
    worst_case: WorstCaseSpec
    controller_update: str = "continuous"
    sample_time: float | None = None
    integral_rule: str = "forward_euler"
    source: str = ""
    text: str = field(default="", repr=False)
    dimensions: tuple[int, int, int, int, int] = (2, 1, 3, 1, 1)

    @property
    def n_chunks(self) -> int:
        """Number of chunks."""
        return -(-self.runs // self.chunk_size)

    def chunk_runs(self, chunk: int) -> range:
        """Run indices of chunk ``chunk``."""
        start = chunk * self.chunk_size
        return range(start, min(self.runs, start + self.chunk_size))

    def controller(self, name: str) -> ControllerSpec:
        """The controller called ``name``."""
        for c in self.controllers:
            if c.name == name:
                return c
        raise ParameterError(f"no controller named {name!r}; have "
                             f"{[c.name for c in self.controllers]}")

    @property
    def sampled(self) -> bool:
        """Whether the controllers run sampled (``controller_update = "sampled"``)."""
        return self.controller_update == "sampled"

    def simulation_options(self) -> dict[str, Any]:
        """The ``controller_update``/``sample_time``/``integral_rule`` keywords of
        :func:`~adaptive_hinf.simulation.simulate_batch` (none for a continuous campaign)."""
        return _sampling_options(self)

    def to_dict(self) -> dict[str, Any]:
        """Normalised settings: everything the results depend on."""
        return {
            "name": self.name, "runs": self.runs, "seed": self.seed, "t_final": self.t_final,
            "dt": self.dt, "method": self.method, "chunk_size": self.chunk_size,
            "trajectory_samples": self.trajectory_samples, "design": self.design.to_dict(),
            "controllers": [c.to_dict() for c in self.controllers],
            "theta": self.theta.to_dict(), "disturbance": self.disturbance.to_dict(),
            "reference": self.reference.to_dict(), "worst_case": self.worst_case.to_dict(),
            **_sampling_options(self),
        }

    def fingerprint(self, *, exclude: tuple[str, ...] = ()) -> str:
        """SHA-256 of :meth:`to_dict` (minus the top-level keys ``exclude``)."""
        d = {k: v for k, v in self.to_dict().items() if k not in exclude}
        return hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest()


@dataclass(frozen=True)
class CampaignLimits:
    """Bounds on a campaign file.

    The ``max_*`` values are refused at parse time (absurd, never meant); the
    ``budget_*`` values are refused by :meth:`CampaignEstimate.check` unless the caller
    allows a large campaign (``--allow-large``).
    """

    max_runs: int = 100_000_000
    max_steps: int = 10_000_000
    min_dt: float = 1e-6
    max_chunk_size: int = 100_000
    max_trajectory_samples: int = 100_000
    max_segments: int = 1_000
    max_search_iterations: int = 10_000
    max_search_population: int = 1_000
    budget_chunk_bytes: float = 4 * 2.0**30
    budget_stored_bytes: float = 50 * 2.0**30
    budget_cpu_seconds: float = 48 * 3600.0


#: The limits in force.
LIMITS = CampaignLimits()

#: Simulated (run, controller, step) triples per second and core, measured on the paper's
#: plant with RK4 (``compute_chunk`` of a 200-run chunk of tests/campaign's small campaign:
#: 4.5e5 on a loaded 2-core machine, 2.8e4 for a 5-run chunk); used only for the order of
#: magnitude of :attr:`CampaignEstimate.cpu_seconds`.
RUN_STEPS_PER_SECOND = 3e5


def _check_step(r: TableReader, t_final: float, dt: float) -> None:
    if dt > t_final:
        raise r.error("dt", f"must not exceed t_final = {t_final}; got {dt}")
    if dt < LIMITS.min_dt:
        raise r.error("dt", f"must be >= {LIMITS.min_dt:g} s; got {dt:g} (the closed loop's "
                      "modes are slower by orders of magnitude; such a step only adds "
                      "round-off and time)")
    steps = t_final / dt
    if steps > LIMITS.max_steps:
        raise r.error("dt", f"t_final / dt = {steps:.3g} steps per run exceeds "
                      f"{LIMITS.max_steps:.0e}; use a larger dt or a shorter t_final")


def _check_family_rates(top: TableReader, kind: str, mixture: FamilyMixture, dt: float
                        ) -> None:
    """Refuse signal parameters that the step ``dt`` cannot resolve (per member)."""
    for i, member in enumerate(mixture.members):
        d = member.to_dict()
        key = f"{kind}[{i}]"
        rate = d.get("rate")
        if isinstance(rate, float) and rate * dt > 1.0:
            raise spec_error(top.source, f"{key}.rate",
                             f"{rate:g} switches/s is more than one per step (dt = {dt:g} s);"
                             f" must be <= {1.0 / dt:g}")
        freq = d.get("frequency")
        if isinstance(freq, list) and freq and max(freq) * 2.0 * dt > 1.0:
            raise spec_error(top.source, f"{key}.frequency",
                             f"{max(freq):g} Hz is above the Nyquist frequency "
                             f"{0.5 / dt:g} Hz of the step dt = {dt:g} s")
        hold = d.get("hold")
        if isinstance(hold, float) and hold < dt:
            raise spec_error(top.source, f"{key}.hold",
                             f"{hold:g} s is shorter than the step dt = {dt:g} s")


@dataclass(frozen=True)
class CampaignEstimate:
    """The size of a campaign, computed from its settings before any work.

    Attributes
    ----------
    run_steps : float
        ``runs × controllers × steps`` of the Monte Carlo part.
    search_steps : float
        Simulated steps of the worst-case search: controllers × ``(maxiter + 1) ×
        popsize × dimension × steps`` (SciPy's differential evolution).
    chunk_bytes : float
        Peak memory of one chunk on a worker: the float64 trajectories of one controller,
        ``chunk_size × (steps + 1) × (n̄ + m + 2N + p + l) × 8``, twice (temporaries).
    stored_bytes : float
        The downsampled float32 trajectories written: ``runs × samples × (controllers ×
        (n + m + N) + N + p + l) × 4``.
    cpu_seconds : float
        ``(run_steps + search_steps) / RUN_STEPS_PER_SECOND`` (order of magnitude, one core).
    """

    run_steps: float
    search_steps: float
    chunk_bytes: float
    stored_bytes: float
    cpu_seconds: float

    def problems(self) -> list[str]:
        """The budgets of :data:`LIMITS` exceeded, each with the numbers."""
        out = []
        if self.chunk_bytes > LIMITS.budget_chunk_bytes:
            out.append(f"one chunk needs ~{self.chunk_bytes / 2**30:.3g} GiB of memory per "
                       f"worker (budget {LIMITS.budget_chunk_bytes / 2**30:.3g} GiB; lower "
                       "chunk_size)")
        if self.stored_bytes > LIMITS.budget_stored_bytes:
            out.append(f"the trajectories take ~{self.stored_bytes / 2**30:.3g} GiB on disk "
                       f"(budget {LIMITS.budget_stored_bytes / 2**30:.3g} GiB; lower "
                       "trajectory_samples or runs)")
        if self.cpu_seconds > LIMITS.budget_cpu_seconds:
            out.append(f"~{self.run_steps:.3g} run-steps + {self.search_steps:.3g} search "
                       f"steps ≈ {self.cpu_seconds / 3600:.3g} CPU-hours (budget "
                       f"{LIMITS.budget_cpu_seconds / 3600:.3g} h)")
        return out

    def check(self, *, allow_large: bool = False) -> None:
        """Raise :class:`~adaptive_hinf.ParameterError` if a budget is exceeded.

        Parameters
        ----------
        allow_large : bool
            Accept anyway (the ``--allow-large`` flag).
        """
        problems = self.problems()
        if problems and not allow_large:
            raise ParameterError("campaign too large: " + "; ".join(problems)
                                 + ". Shrink it, or pass --allow-large (allow_large=True) "
                                 "to run it anyway")


def estimate_campaign(spec: CampaignSpec) -> CampaignEstimate:
    """Memory, disk and time of ``spec``, from runs × steps × states (no simulation).

    Returns
    -------
    CampaignEstimate
    """
    n, m, big_n, p, ell = spec.dimensions
    n_ctrl = len(spec.controllers)
    steps = spec.t_final / spec.dt
    per_sample = (n + p) + m + 2 * big_n + p + ell
    chunk_bytes = 2.0 * 8.0 * min(spec.chunk_size, spec.runs) * (steps + 1) * per_sample
    stored = 4.0 * spec.runs * spec.trajectory_samples * (n_ctrl * (n + m + big_n)
                                                          + big_n + p + ell)
    run_steps = float(spec.runs) * n_ctrl * steps
    wc = spec.worst_case
    search = 0.0
    if wc.enabled:
        dim = (wc.segments * (big_n + 1) + wc.disturbance_segments * ell
               + wc.reference_segments * p)
        search = (len(wc.controllers) * (wc.maxiter + 1) * wc.popsize * dim
                  * wc.t_final / wc.dt)
    return CampaignEstimate(run_steps=run_steps, search_steps=search, chunk_bytes=chunk_bytes,
                            stored_bytes=stored,
                            cpu_seconds=(run_steps + search) / RUN_STEPS_PER_SECOND)


def _design_digest(path: Path) -> str:
    """SHA-256 of a design file named by a campaign (a regular file of bounded size)."""
    from .._input_files import read_input_bytes
    from ..synthesis.design_file import MAX_DESIGN_BYTES

    return hashlib.sha256(read_input_bytes(path, "design.json",
                                           limit=MAX_DESIGN_BYTES)).hexdigest()


def _read_design(top: TableReader, base_dir: Path) -> DesignSpec:
    if top.has("design") and isinstance(top.raw("design"), str):
        rel = top.string("design")
        path = (base_dir / rel).resolve()
        if not path.exists():
            raise top.error("design", f"design file {str(path)!r} does not exist")
        return DesignSpec(source="file", path=path, sha256=_design_digest(path))
    d = top.table("design", {})
    assert d is not None
    source = d.string("source", "paper", choices=("paper", "file"))
    if source == "file":
        rel = d.string("path")
        path = (base_dir / rel).resolve()
        if not path.exists():
            raise d.error("path", f"design file {str(path)!r} does not exist")
        d.finish()
        return DesignSpec(source="file", path=path, sha256=_design_digest(path))
    spec = DesignSpec(source="paper",
                      k0=d.string("k0", "published", choices=("published", "lmi")),
                      gains=d.string("gains", "synthesize", choices=("synthesize", "published")),
                      suboptimality=d.number("suboptimality", 0.1, positive=True))
    d.finish()
    return spec


def _read_controllers(top: TableReader, nbar: int, m: int) -> tuple[ControllerSpec, ...]:
    tables = top.tables("controllers")
    if not tables:
        return (ControllerSpec("nominal", "nominal"), ControllerSpec("adaptive", "adaptive"))
    out: list[ControllerSpec] = []
    for r in tables:
        kind = r.string("kind", choices=CONTROLLER_KINDS)
        name = r.string("name", kind)
        if (not name or len(name) > 64 or not name.isprintable()
                or any(ch.isspace() or ch in "/\\" for ch in name) or name in (".", "..")):
            raise r.error("name", "must be a name of 1 to 64 printable characters without "
                          f"spaces or slashes (it names files); got {name!r}")
        if any(c.name == name for c in out):
            raise r.error("name", f"duplicate controller name {name!r}")
        k = None
        hold = None
        if kind == "gain":
            mat = r.matrix("K")
            assert mat is not None
            if (len(mat), len(mat[0])) != (m, nbar):
                raise r.error("K", f"must have shape ({m}, {nbar}) (m × n̄, acting on "
                              f"x̄ = [∫e; x]); got ({len(mat)}, {len(mat[0])})")
            k = tuple(tuple(row) for row in mat)
        if kind == "adaptive" and r.has("hold_tol"):
            hold = r.number("hold_tol", nonnegative=True)
        r.finish()
        out.append(ControllerSpec(name, kind, k, hold))  # type: ignore[arg-type]
    return tuple(out)


def _read_sampling(c: TableReader, dt: float, t_final: float) -> dict[str, Any]:
    """``controller_update``, ``sample_time``, ``integral_rule`` of ``[campaign]``, checked by
    :class:`~adaptive_hinf.simulation.SimulationOptions` (the one validation of ``simulate``)."""
    from ..simulation import SimulationOptions

    update = c.string("controller_update", "continuous", choices=("continuous", "sampled"))
    if update == "continuous":
        for key in ("sample_time", "integral_rule"):
            if c.has(key):
                raise c.error(key, "is only meaningful with controller_update = \"sampled\"")
        return {}
    if not c.has("sample_time"):
        raise c.error("sample_time", "controller_update = \"sampled\" needs the controller "
                      "period sample_time (s), an integer multiple of dt")
    ts = c.number("sample_time", positive=True)
    if ts > t_final:
        raise c.error("sample_time", f"{ts:g} s is longer than t_final = {t_final:g} s: the "
                      "controller would act once per run; give a period shorter than the run")
    rule = c.string("integral_rule", "forward_euler", choices=("forward_euler", "trapezoid"))
    try:
        SimulationOptions(dt=dt, controller_update="sampled", sample_time=ts,
                          integral_rule=rule)  # type: ignore[arg-type]
    except ParameterError as err:
        raise c.error("sample_time", str(err)) from err
    return {"controller_update": update, "sample_time": ts, "integral_rule": rule}


def _read_worst_case(top: TableReader, t_final: float, dt: float, seed: int,
                     names: tuple[str, ...], sampling: dict[str, Any]) -> WorstCaseSpec:
    w = top.table("worst_case", {})
    assert w is not None
    controllers = w.raw("controllers", list(names))
    if not isinstance(controllers, list) or not all(isinstance(c, str) for c in controllers):
        raise w.error("controllers", f"must be a list of controller names; got {controllers!r}")
    for c in controllers:
        if c not in names:
            raise w.error("controllers", f"no controller named {c!r}; have {list(names)}")
    spec = WorstCaseSpec(
        enabled=w.boolean("enabled", True),
        controllers=tuple(controllers),
        t_final=w.number("t_final", t_final, positive=True),
        dt=w.number("dt", dt, positive=True),
        segments=w.integer("segments", 4, minimum=1, maximum=LIMITS.max_segments),
        disturbance_segments=w.integer("disturbance_segments", 5, minimum=1,
                                       maximum=LIMITS.max_segments),
        reference_segments=w.integer("reference_segments", 4, minimum=1,
                                     maximum=LIMITS.max_segments),
        reference=w.interval("reference", [0.0, 20.0], nonnegative=True),
        disturbance_bound=w.number("disturbance_bound", 5.0, nonnegative=True),
        maxiter=w.integer("maxiter", 20, minimum=1, maximum=LIMITS.max_search_iterations),
        popsize=w.integer("popsize", 6, minimum=1, maximum=LIMITS.max_search_population),
        seed=w.integer("seed", seed, minimum=0),
        **sampling,
    )
    _check_step(w, spec.t_final, spec.dt)
    if sampling and spec.enabled:
        from ..simulation import SimulationOptions

        try:
            SimulationOptions(dt=spec.dt, **sampling)
        except ParameterError as err:
            raise w.error("dt", f"the search flies the campaign's sampled controllers: {err}"
                          ) from err
    if spec.reference[1] == 0 and spec.disturbance_bound == 0:
        raise w.error("disturbance_bound", "reference and disturbance are both zero: the "
                      "L2 gain is undefined")
    w.finish()
    return spec


def parse_campaign(data: dict[str, Any], *, source: str = "<campaign>",
                   base_dir: str | Path = ".", text: str = "") -> CampaignSpec:
    """Validate a parsed campaign (a dict as :func:`tomllib.loads` returns).

    Parameters
    ----------
    data : dict
    source : str
        Name used in messages.
    base_dir : path
        Relative paths (``design = "design.json"``) are resolved against it.
    text : str
        The file's text, kept for the manifest.

    Raises
    ------
    ParameterError
        Naming the offending key.
    """
    from ..synthesis import load_design

    top = TableReader(data, "", source)
    base = Path(base_dir)
    design = _read_design(top, base)
    if design.source == "file":
        assert design.path is not None
        system = load_design(design.path).aug.plant
    else:
        from ..plants import paper_yaw_system

        system = paper_yaw_system()
    c = top.table("campaign")
    assert c is not None
    runs = c.integer("runs", minimum=1, maximum=LIMITS.max_runs)
    seed = c.integer("seed", minimum=0)
    t_final = c.number("t_final", 10.0, positive=True)
    dt = c.number("dt", 1e-3, positive=True)
    _check_step(c, t_final, dt)
    method = c.string("method", "rk4", choices=BATCH_METHODS)
    chunk_size = c.integer("chunk_size", 250, minimum=1, maximum=LIMITS.max_chunk_size)
    samples = c.integer("trajectory_samples", 201, minimum=2,
                        maximum=LIMITS.max_trajectory_samples)
    name = c.string("name", Path(source).stem or "campaign")
    sampling = _read_sampling(c, dt, t_final)
    c.finish()
    nbar = system.n_states + system.n_outputs
    controllers = _read_controllers(top, nbar, system.n_inputs)
    families = {kind: build_family(kind, top.tables(kind),
                                   n_disturbances=system.n_disturbances)
                for kind in ("theta", "disturbance", "reference")}
    for kind, mixture in families.items():
        _check_family_rates(top, kind, mixture, dt)
    worst = _read_worst_case(top, t_final, dt, seed, tuple(x.name for x in controllers),
                             sampling)
    top.finish()
    dims = (system.n_states, system.n_inputs, system.n_params, system.n_outputs,
            system.n_disturbances)
    return CampaignSpec(name=name, runs=runs, seed=seed, t_final=t_final, dt=dt,
                        method=method, chunk_size=chunk_size, trajectory_samples=samples,
                        design=design, controllers=controllers, theta=families["theta"],
                        disturbance=families["disturbance"], reference=families["reference"],
                        worst_case=worst, source=source, text=text, dimensions=dims,
                        **sampling)


#: Largest campaign file read (bytes): a campaign is a few dozen lines of TOML.
MAX_CAMPAIGN_BYTES = 2**20


def load_campaign(path: str | Path) -> CampaignSpec:
    """Read and validate a campaign file.

    Raises
    ------
    OSError
        If the file cannot be read (missing, a directory, no permission).
    ParameterError
        If the file is not a regular file (a FIFO, ``/dev/zero``), is larger than
        ``MAX_CAMPAIGN_BYTES``, is not UTF-8, the TOML is malformed (with its line and
        column) or a key is bad (named).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "c.toml"
    >>> _ = p.write_text('[campaign]\\nruns = 4\\nseed = 1\\n')
    >>> spec = load_campaign(p)
    >>> spec.runs, [c.name for c in spec.controllers]
    (4, ['nominal', 'adaptive'])
    """
    from .._input_files import read_input_bytes

    path = Path(path)
    raw = read_input_bytes(path, "campaign", limit=MAX_CAMPAIGN_BYTES)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as err:
        raise ParameterError(f"campaign {path.name!r}: not UTF-8 text (byte "
                             f"0x{raw[err.start]:02x} at offset {err.start})") from err
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ParameterError(f"campaign {path.name!r}: not valid TOML: {err}") from err
    return parse_campaign(data, source=path.name, base_dir=path.parent, text=text)
