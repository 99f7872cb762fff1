r"""Campaign definitions in TOML: schema, validation and a fingerprint.

A campaign file (see ``docs/campaigns.md`` and ``examples/campaigns/``)::

    [campaign]
    name = "demo"
    runs = 200            # scenarios; each is flown by every controller
    seed = 1
    t_final = 10.0
    dt = 1e-3
    chunk_size = 50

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
from ._schema import TableReader
from .controllers import CONTROLLER_KINDS, ControllerSpec
from .families import FamilyMixture, build_family

__all__ = [
    "CampaignSpec",
    "DesignSpec",
    "WorstCaseSpec",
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

    def to_dict(self) -> dict[str, Any]:
        """Normalised settings."""
        return {"enabled": self.enabled, "controllers": list(self.controllers),
                "t_final": self.t_final, "dt": self.dt, "segments": self.segments,
                "disturbance_segments": self.disturbance_segments,
                "reference_segments": self.reference_segments,
                "reference": list(self.reference), "disturbance_bound": self.disturbance_bound,
                "maxiter": self.maxiter, "popsize": self.popsize, "seed": self.seed}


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
    source : str
        The file it was read from (for messages).
    text : str
        The file's text, kept in the output manifest.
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
    source: str = ""
    text: str = field(default="", repr=False)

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

    def to_dict(self) -> dict[str, Any]:
        """Normalised settings: everything the results depend on."""
        return {
            "name": self.name, "runs": self.runs, "seed": self.seed, "t_final": self.t_final,
            "dt": self.dt, "method": self.method, "chunk_size": self.chunk_size,
            "trajectory_samples": self.trajectory_samples, "design": self.design.to_dict(),
            "controllers": [c.to_dict() for c in self.controllers],
            "theta": self.theta.to_dict(), "disturbance": self.disturbance.to_dict(),
            "reference": self.reference.to_dict(), "worst_case": self.worst_case.to_dict(),
        }

    def fingerprint(self, *, exclude: tuple[str, ...] = ()) -> str:
        """SHA-256 of :meth:`to_dict` (minus the top-level keys ``exclude``)."""
        d = {k: v for k, v in self.to_dict().items() if k not in exclude}
        return hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest()


def _read_design(top: TableReader, base_dir: Path) -> DesignSpec:
    if top.has("design") and isinstance(top.raw("design"), str):
        rel = top.string("design")
        path = (base_dir / rel).resolve()
        if not path.is_file():
            raise top.error("design", f"design file {str(path)!r} does not exist")
        return DesignSpec(source="file", path=path,
                          sha256=hashlib.sha256(path.read_bytes()).hexdigest())
    d = top.table("design", {})
    assert d is not None
    source = d.string("source", "paper", choices=("paper", "file"))
    if source == "file":
        rel = d.string("path")
        path = (base_dir / rel).resolve()
        if not path.is_file():
            raise d.error("path", f"design file {str(path)!r} does not exist")
        d.finish()
        return DesignSpec(source="file", path=path,
                          sha256=hashlib.sha256(path.read_bytes()).hexdigest())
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
        if not name or any(ch in name for ch in "/\\ \t\n"):
            raise r.error("name", f"must be a non-empty name without spaces or slashes; "
                          f"got {name!r}")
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


def _read_worst_case(top: TableReader, t_final: float, dt: float, seed: int,
                     names: tuple[str, ...]) -> WorstCaseSpec:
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
        segments=w.integer("segments", 4, minimum=1),
        disturbance_segments=w.integer("disturbance_segments", 5, minimum=1),
        reference_segments=w.integer("reference_segments", 4, minimum=1),
        reference=w.interval("reference", [0.0, 20.0], nonnegative=True),
        disturbance_bound=w.number("disturbance_bound", 5.0, nonnegative=True),
        maxiter=w.integer("maxiter", 20, minimum=1),
        popsize=w.integer("popsize", 6, minimum=1),
        seed=w.integer("seed", seed, minimum=0),
    )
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
    runs = c.integer("runs", minimum=1)
    seed = c.integer("seed", minimum=0)
    t_final = c.number("t_final", 10.0, positive=True)
    dt = c.number("dt", 1e-3, positive=True)
    if dt > t_final:
        raise c.error("dt", f"must not exceed t_final = {t_final}; got {dt}")
    method = c.string("method", "rk4", choices=BATCH_METHODS)
    chunk_size = c.integer("chunk_size", 250, minimum=1)
    samples = c.integer("trajectory_samples", 201, minimum=2)
    name = c.string("name", Path(source).stem or "campaign")
    c.finish()
    nbar = system.n_states + system.n_outputs
    controllers = _read_controllers(top, nbar, system.n_inputs)
    families = {kind: build_family(kind, top.tables(kind),
                                   n_disturbances=system.n_disturbances)
                for kind in ("theta", "disturbance", "reference")}
    worst = _read_worst_case(top, t_final, dt, seed, tuple(x.name for x in controllers))
    top.finish()
    return CampaignSpec(name=name, runs=runs, seed=seed, t_final=t_final, dt=dt,
                        method=method, chunk_size=chunk_size, trajectory_samples=samples,
                        design=design, controllers=controllers, theta=families["theta"],
                        disturbance=families["disturbance"], reference=families["reference"],
                        worst_case=worst, source=source, text=text)


def load_campaign(path: str | Path) -> CampaignSpec:
    """Read and validate a campaign file.

    Raises
    ------
    FileNotFoundError
    ParameterError
        If the TOML is malformed (with its line and column) or a key is bad (named).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "c.toml"
    >>> _ = p.write_text('[campaign]\\nruns = 4\\nseed = 1\\n')
    >>> spec = load_campaign(p)
    >>> spec.runs, [c.name for c in spec.controllers]
    (4, ['nominal', 'adaptive'])
    """
    path = Path(path)
    text = path.read_text(encoding="utf-8")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ParameterError(f"campaign {path.name!r}: not valid TOML: {err}") from err
    return parse_campaign(data, source=path.name, base_dir=path.parent, text=text)
