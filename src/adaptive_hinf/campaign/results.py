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

__all__ = ["NUMERICALLY_UNSTABLE", "CampaignResults", "ControllerVerdict", "controller_verdict",
           "load_results"]

#: The ``status`` of a run whose integration step was too large for its closed loop
#: (:func:`~adaptive_hinf.campaign.compute_chunk`): its ``l2_gain`` is NaN and it is no
#: evidence for or against the certificate.
NUMERICALLY_UNSTABLE = "numerically_unstable"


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


@dataclass(frozen=True)
class ControllerVerdict:
    """One controller's runs and worst-case search held against its certified ``γ``.

    Numerically unstable runs are counted apart and never compared with ``γ``; the gains,
    maxima and counts are over the other runs.

    Attributes
    ----------
    controller : str
    gamma : float
        Certified ``γ`` (``nan``: no certificate).
    gains : ndarray, shape (R,)
        Empirical L2 gains of the runs that count (``inf`` for a run that diverged).
    run_max : float
        Largest of ``gains`` (``nan`` when no run counts).
    run_argmax : int
        Its run index (``-1`` when no run counts).
    n_runs : int
        All runs of the controller, numerically unstable ones included.
    n_numerically_unstable : int
    n_above : int
        Runs whose gain exceeds ``γ`` (0 without a certificate).
    worst_case_gain : float
        Of the worst-case search (``nan`` if not run).
    verdict : str
        ``"exceeds"`` (a run or the search above ``γ``: a finding), ``"within"``,
        ``"no certificate"``, ``"no guarantee"`` (a sampled campaign at a rate its
        sampled-data certificate does not cover: nothing to violate) or ``"no evidence"``
        (every run numerically unstable and no search result). In a sampled campaign ``γ``
        is the certified ``γ_h`` at the campaign's ``sample_time``.
    """

    controller: str
    gamma: float
    gains: np.ndarray
    run_max: float
    run_argmax: int
    n_runs: int
    n_numerically_unstable: int
    n_above: int
    worst_case_gain: float
    verdict: str

    @property
    def exceeded(self) -> bool:
        """An empirical gain above the certified ``γ`` (a finding against the certificate)."""
        return self.verdict == "exceeds"

    @property
    def worst(self) -> float:
        """The larger of ``run_max`` and ``worst_case_gain`` (``nan`` if neither)."""
        vals = [v for v in (self.run_max, self.worst_case_gain) if not np.isnan(v)]
        return max(vals) if vals else float("nan")

    def unstable_note(self) -> str:
        """The sentence a report prints for the numerically unstable runs ('' if none)."""
        n = self.n_numerically_unstable
        if n == 0:
            return ""
        return (f"{n} run{'s' if n != 1 else ''} numerically unstable (integration step too "
                "large for the loop): not evidence against the certificate")


def controller_verdict(results: CampaignResults, controller: str) -> ControllerVerdict:
    """The :class:`ControllerVerdict` of ``controller`` in ``results``.

    A run counts as numerically unstable when its ``status`` column says so, or (chunks
    without the column) when its ``l2_gain`` is NaN.
    """
    m = results.controller_metrics(controller)
    gains_all = np.asarray(m["l2_gain"], dtype=np.float64)
    status = m.get("status")
    unstable = (np.asarray([s == NUMERICALLY_UNSTABLE for s in status], dtype=bool)
                if status is not None else np.zeros(gains_all.shape, dtype=bool))
    unstable |= np.isnan(gains_all)
    gains = gains_all[~unstable]
    runs = np.asarray(m["run_index"])[~unstable]
    cert = results.certificates[controller]
    gamma = float(cert.gamma)
    if gains.size:
        k = int(np.argmax(gains))
        run_max, run_argmax = float(gains[k]), int(runs[k])
    else:
        run_max, run_argmax = float("nan"), -1
    wc = results.worst_cases.get(controller)
    wc_gain = float(wc.gain) if wc is not None else float("nan")
    n_above = int(np.sum(gains > gamma)) if cert.certified else 0
    worst = max([v for v in (run_max, wc_gain) if not np.isnan(v)], default=float("nan"))
    if cert.no_guarantee_at_rate:
        verdict = "no guarantee"
    elif not cert.certified:
        verdict = "no certificate"
    elif np.isnan(worst):
        verdict = "no evidence"
    elif worst > gamma:
        verdict = "exceeds"
    else:
        verdict = "within"
    return ControllerVerdict(controller=controller, gamma=gamma, gains=gains, run_max=run_max,
                             run_argmax=run_argmax, n_runs=int(gains_all.size),
                             n_numerically_unstable=int(np.sum(unstable)), n_above=n_above,
                             worst_case_gain=wc_gain, verdict=verdict)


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
