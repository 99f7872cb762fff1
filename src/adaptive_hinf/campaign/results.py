"""Reading a campaign's results back: metrics, trajectories, certificates, worst cases."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .._exceptions import ParameterError
from .controllers import ControllerCertificate
from .store import (
    MANIFEST_NAME,
    owned_file,
    read_json,
    read_metrics,
    read_trajectories,
    verify_chunks,
)
from .worst_case import WorstCaseResult

__all__ = ["CampaignResults", "load_results"]


@dataclass(frozen=True, eq=False)
class CampaignResults:
    """The contents of a campaign's output directory.

    Attributes
    ----------
    out_dir : Path
    manifest : dict
        ``campaign.json`` (name, fingerprint, settings, the TOML text).
    design : dict
        ``design.json``.
    certificates : dict of str to ControllerCertificate
    metrics : dict of str to ndarray
        One row per (run, controller), sorted by run index, then controller order.
    worst_cases : dict of str to WorstCaseResult
        Empty if the search has not been run.
    chunks : frozenset of int
        The chunks read: those whose record names this campaign and whose data match the
        recorded digests (others are left out, so the results are then incomplete).
    """

    out_dir: Path
    manifest: dict[str, Any]
    design: dict[str, Any]
    certificates: dict[str, ControllerCertificate]
    metrics: dict[str, np.ndarray]
    worst_cases: dict[str, WorstCaseResult] = field(default_factory=dict)
    chunks: frozenset[int] = frozenset()

    @property
    def controllers(self) -> tuple[str, ...]:
        """Controller names in the campaign's order."""
        return tuple(c["name"] for c in self.manifest["settings"]["controllers"])

    @property
    def n_runs(self) -> int:
        """Number of scenarios the campaign defines."""
        return int(self.manifest["settings"]["runs"])

    def trajectories(self) -> dict[str, np.ndarray]:
        """The downsampled trajectories of all finished chunks (read on demand)."""
        return read_trajectories(self.out_dir, self.chunks)

    def controller_metrics(self, controller: str) -> dict[str, np.ndarray]:
        """The rows of one controller."""
        sel = self.metrics["controller"] == controller
        return {k: v[sel] for k, v in self.metrics.items()}

    def missing_or_duplicated(self) -> tuple[list[tuple[int, str]], list[tuple[int, str]]]:
        """``(missing, duplicated)`` (run, controller) pairs; both empty when complete."""
        seen: dict[tuple[int, str], int] = {}
        for r, c in zip(self.metrics["run_index"].tolist(), self.metrics["controller"],
                        strict=True):
            seen[(int(r), str(c))] = seen.get((int(r), str(c)), 0) + 1
        missing = [(r, c) for r in range(self.n_runs) for c in self.controllers
                   if (r, c) not in seen]
        dup = [k for k, v in seen.items() if v > 1]
        return missing, dup

    @property
    def complete(self) -> bool:
        """Every (run, controller) exactly once."""
        missing, dup = self.missing_or_duplicated()
        return not missing and not dup


def load_results(out_dir: str | Path) -> CampaignResults:
    """Load the results in ``out_dir``: only what the campaign wrote, verified.

    Raises
    ------
    ParameterError
        If ``out_dir`` is not a campaign output (no ``campaign.json``), its design or
        certificates are not the files the campaign wrote (digests differ), or it holds no
        verified chunk.
    """
    out = Path(out_dir)
    if not (out / MANIFEST_NAME).is_file():
        raise ParameterError(f"{out} is not a campaign output directory (no {MANIFEST_NAME})")
    manifest = read_json(out / MANIFEST_NAME)
    for name in ("design.json", "certificates.json"):
        if not owned_file(out, name, manifest):
            raise ParameterError(f"{out / name} is missing or not the file the campaign "
                                 "wrote (its SHA-256 differs): rerun the campaign command "
                                 "to rebuild it")
    certs = {k: ControllerCertificate(**v)
             for k, v in read_json(out / "certificates.json").items()}
    settings = manifest["settings"]
    runs, size = int(settings["runs"]), int(settings["chunk_size"])
    n_ctrl = len(settings["controllers"])
    check = verify_chunks(
        out, identity={"fingerprint": manifest["fingerprint"],
                       "design_sha256": manifest["files"]["design.json"]},
        expected_rows=lambda c: (min(runs, (c + 1) * size) - c * size) * n_ctrl,
        n_chunks=-(-runs // size), remove=False)
    metrics = read_metrics(out, check.done)
    order = {name: i for i, name in enumerate(c["name"] for c in settings["controllers"])}
    rank = np.array([order.get(str(c), len(order)) for c in metrics["controller"]])
    perm = np.lexsort((rank, metrics["run_index"]))
    metrics = {k: v[perm] for k, v in metrics.items()}
    worst: dict[str, WorstCaseResult] = {}
    for name in order:
        jname, nname = f"worst_case/{name}.json", f"worst_case/{name}.npz"
        if owned_file(out, jname, manifest) and owned_file(out, nname, manifest):
            with np.load(out / nname) as f:
                worst[name] = WorstCaseResult.from_json(read_json(out / jname),
                                                        {k: f[k] for k in f.files})
    return CampaignResults(out_dir=out, manifest=manifest, design=read_json(out / "design.json"),
                           certificates=certs, metrics=metrics, worst_cases=worst,
                           chunks=check.done)
