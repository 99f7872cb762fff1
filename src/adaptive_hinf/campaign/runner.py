r"""Running a campaign: chunking, Dask execution, atomic output and resumption.

:func:`run_campaign` prepares the output directory (manifest, design, certificates), finds
the chunks already finished, sends the others to an executor and writes each chunk as it
completes (:mod:`~adaptive_hinf.campaign.store`). Executors (:func:`open_executor`):

- the default: a :class:`distributed.LocalCluster` of local worker *processes* on
  ``127.0.0.1`` (one thread each);
- ``scheduler="tcp://host:8786"``: an existing Dask cluster, through
  :class:`distributed.Client`;
- ``n_workers=0``: in this process, without Dask (debugging, small tests).

Workers return results to this process, which alone writes files, so a remote cluster
needs no shared file system. Results do not depend on the executor: every chunk is a pure
function of the settings, the design and its index.
"""

from __future__ import annotations

import contextlib
import logging
import os
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

from .._exceptions import ParameterError
from ..synthesis import load_design, save_design
from .chunk import compute_chunk
from .controllers import ControllerCertificate, certify_controller
from .design import CampaignDesign, paper_campaign_design
from .progress import CampaignProgress, NullProgress
from .spec import CampaignSpec
from .store import (
    atomic_write,
    atomic_write_text,
    clean_temporaries,
    finished_chunks,
    read_json,
    write_chunk,
)

__all__ = [
    "CampaignOutcome",
    "ChunkExecutor",
    "DaskExecutor",
    "InProcessExecutor",
    "LazyExecutor",
    "open_executor",
    "prepare_output",
    "run_campaign",
    "run_worst_cases",
]

logger = logging.getLogger(__name__)

#: Settings excluded from the fingerprint of the runs (they do not change any run).
_NOT_IN_RUNS = ("worst_case",)


class ChunkExecutor(Protocol):
    """Runs independent tasks and yields their results as they finish."""

    def map_unordered(self, fn: Callable[..., Any], arg_lists: Sequence[tuple[Any, ...]],
                      *, shared: tuple[Any, ...] = ()) -> Iterator[Any]:
        """Yield ``fn(*shared, *args)`` for each ``args``, in completion order."""
        ...


class InProcessExecutor:
    """Run tasks one after the other in this process (no Dask)."""

    def map_unordered(self, fn: Callable[..., Any], arg_lists: Sequence[tuple[Any, ...]],
                      *, shared: tuple[Any, ...] = ()) -> Iterator[Any]:
        for args in arg_lists:
            yield fn(*shared, *args)


class DaskExecutor:
    """Run tasks on a Dask cluster through a :class:`distributed.Client`.

    ``shared`` arguments are scattered once to every worker.
    """

    def __init__(self, client: Any) -> None:
        self.client = client

    def map_unordered(self, fn: Callable[..., Any], arg_lists: Sequence[tuple[Any, ...]],
                      *, shared: tuple[Any, ...] = ()) -> Iterator[Any]:
        from distributed import as_completed

        if not arg_lists:
            return
        handles = [self.client.scatter(s, broadcast=True, hash=False) for s in shared]
        futures = [self.client.submit(fn, *handles, *args, pure=False) for args in arg_lists]
        try:
            for _future, result in as_completed(futures, with_results=True,
                                                loop=self.client.loop):
                yield result
        finally:
            for f in futures:
                f.release()


@contextlib.contextmanager
def open_executor(*, scheduler: str | None = None, n_workers: int | None = None
                  ) -> Iterator[ChunkExecutor]:
    """An executor for :func:`run_campaign` (see the module docstring).

    Parameters
    ----------
    scheduler : str, optional
        Address of an existing Dask scheduler (``tcp://127.0.0.1:8786``).
    n_workers : int, optional
        Local worker processes (default: the number of CPUs); 0 runs in this process.
    """
    if scheduler is not None:
        from distributed import Client

        client = Client(scheduler, set_as_default=False)
        try:
            yield DaskExecutor(client)
        finally:
            client.close()
        return
    if n_workers == 0:
        yield InProcessExecutor()
        return
    from distributed import Client, LocalCluster

    workers = n_workers or os.cpu_count() or 1
    single = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                           host="127.0.0.1", dashboard_address=None, env=single)
    client = Client(cluster, set_as_default=False)
    try:
        yield DaskExecutor(client)
    finally:
        client.close()
        cluster.close()


class LazyExecutor:
    """An :func:`open_executor` that starts only when the first task arrives.

    A resumed campaign with nothing left to compute then starts no cluster. Use it as a
    context manager; it closes the executor (if started) on exit.
    """

    def __init__(self, *, scheduler: str | None = None, n_workers: int | None = None) -> None:
        self._kwargs: dict[str, Any] = {"scheduler": scheduler, "n_workers": n_workers}
        self._stack = contextlib.ExitStack()
        self._executor: ChunkExecutor | None = None

    @property
    def started(self) -> bool:
        """Whether the underlying executor was started."""
        return self._executor is not None

    def map_unordered(self, fn: Callable[..., Any], arg_lists: Sequence[tuple[Any, ...]],
                      *, shared: tuple[Any, ...] = ()) -> Iterator[Any]:
        if not arg_lists:
            return iter(())
        if self._executor is None:
            self._executor = self._stack.enter_context(open_executor(**self._kwargs))
        return self._executor.map_unordered(fn, arg_lists, shared=shared)

    def __enter__(self) -> LazyExecutor:
        return self

    def __exit__(self, *exc: object) -> None:
        self._stack.close()


@dataclass(frozen=True)
class CampaignOutcome:
    """What :func:`run_campaign` did.

    Attributes
    ----------
    out_dir : Path
    n_chunks : int
    computed : tuple of int
        Chunks computed in this call.
    resumed : int
        Chunks found finished (not recomputed).
    runs_computed : int
        Runs (scenarios) computed in this call; each is flown by every controller.
    elapsed : float
        Wall time of the computation (s), excluding preparation.
    """

    out_dir: Path
    n_chunks: int
    computed: tuple[int, ...]
    resumed: int
    runs_computed: int
    elapsed: float

    @property
    def runs_per_second(self) -> float:
        """Throughput of this call (scenarios per second)."""
        return self.runs_computed / self.elapsed if self.elapsed > 0 else float("nan")


def _build_design(spec: CampaignSpec) -> CampaignDesign:
    d = spec.design
    if d.source == "file":
        assert d.path is not None
        return CampaignDesign.from_design(load_design(d.path))
    return paper_campaign_design(k0=d.k0, gains=d.gains, suboptimality=d.suboptimality)


def prepare_output(spec: CampaignSpec, out_dir: str | Path
                   ) -> tuple[CampaignDesign, dict[str, ControllerCertificate]]:
    """Create or check ``out_dir``: manifest, design and certificates.

    On a fresh directory the design is built (or loaded) and saved to ``design.json``, and
    the controllers are certified; on resume both are read back, so that a resumed
    campaign flies bit-for-bit the same design.

    Raises
    ------
    ParameterError
        If ``out_dir`` holds the results of a different campaign.
    """
    import json

    from .. import __version__

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    clean_temporaries(out)
    clean_temporaries(out / "chunks")
    manifest_path = out / "campaign.json"
    fingerprint = spec.fingerprint(exclude=_NOT_IN_RUNS)
    if manifest_path.is_file():
        old = read_json(manifest_path)
        if old.get("fingerprint") != fingerprint:
            raise ParameterError(
                f"{out} holds the results of a different campaign ({old.get('name')!r}, "
                f"fingerprint {str(old.get('fingerprint'))[:12]}…, this one "
                f"{fingerprint[:12]}…): the settings changed. Use another --out, or delete "
                "the directory to start again")
    else:
        manifest = {"name": spec.name, "fingerprint": fingerprint, "settings": spec.to_dict(),
                    "source": spec.source, "text": spec.text, "package_version": __version__,
                    "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
        atomic_write_text(manifest_path, json.dumps(manifest, indent=1))
    design_path = out / "design.json"
    if not design_path.is_file():
        design = _build_design(spec)
        save_design(design, design_path)
    # the round trip is exact; always fly the file
    design = CampaignDesign.from_design(load_design(design_path))
    cert_path = out / "certificates.json"
    if cert_path.is_file():
        certs = {k: ControllerCertificate(**v) for k, v in read_json(cert_path).items()}
    else:
        certs = {c.name: certify_controller(design, c) for c in spec.controllers}
        atomic_write_text(cert_path, json.dumps(
            {k: {"controller": v.controller, "gamma": v.gamma, "method": v.method,
                 "message": v.message} for k, v in certs.items()}, indent=1))
    missing = [c.name for c in spec.controllers if c.name not in certs]
    if missing:
        raise ParameterError(f"{cert_path} lacks controllers {missing}; delete it to recertify")
    return design, certs


def _chunk_task(spec: CampaignSpec, design: CampaignDesign, chunk: int) -> Any:
    result = compute_chunk(spec, design, chunk)
    return result.chunk, result.columns, result.trajectories


def run_campaign(
    spec: CampaignSpec,
    out_dir: str | Path,
    *,
    executor: ChunkExecutor | None = None,
    progress: CampaignProgress | None = None,
    max_chunks: int | None = None,
) -> CampaignOutcome:
    """Run (or resume) the campaign ``spec`` into ``out_dir``.

    Parameters
    ----------
    spec : CampaignSpec
    out_dir : path
    executor : ChunkExecutor, optional
        Default: :func:`open_executor` with local worker processes.
    progress : CampaignProgress, optional
    max_chunks : int, optional
        Compute at most this many of the missing chunks (then return; rerun to continue).

    Returns
    -------
    CampaignOutcome

    Raises
    ------
    ParameterError
        If ``out_dir`` holds another campaign.
    """
    out = Path(out_dir)
    design, _ = prepare_output(spec, out)
    n_ctrl = len(spec.controllers)
    done = finished_chunks(out, lambda c: len(spec.chunk_runs(c)) * n_ctrl)
    pending = [c for c in range(spec.n_chunks) if c not in done]
    if max_chunks is not None:
        pending = pending[:max_chunks]
    prog = progress or NullProgress()
    done_runs = sum(len(spec.chunk_runs(c)) for c in done if c < spec.n_chunks)
    prog.start(total=spec.runs, done=done_runs, label=spec.name)
    logger.info("campaign %s: %d chunks finished, %d to compute", spec.name, len(done),
                len(pending))
    t0 = time.monotonic()
    computed: list[int] = []
    runs_computed = 0
    ctx = open_executor() if executor is None and pending else contextlib.nullcontext(executor)
    with ctx as ex:
        if pending:
            assert ex is not None
            for chunk, columns, traj in ex.map_unordered(
                    _chunk_task, [(c,) for c in pending], shared=(spec, design)):
                write_chunk(out, chunk, columns, traj)
                computed.append(chunk)
                n = len(spec.chunk_runs(chunk))
                runs_computed += n
                prog.advance(n)
    prog.finish()
    return CampaignOutcome(out_dir=out, n_chunks=spec.n_chunks, computed=tuple(computed),
                           resumed=len(done), runs_computed=runs_computed,
                           elapsed=time.monotonic() - t0)


def _worst_case_task(spec: CampaignSpec, design: CampaignDesign, name: str,
                     certificate: ControllerCertificate) -> Any:
    from .worst_case import worst_case_search

    return worst_case_search(spec.worst_case, design, spec.controller(name), certificate,
                             method=spec.method)


def run_worst_cases(
    spec: CampaignSpec,
    out_dir: str | Path,
    *,
    executor: ChunkExecutor | None = None,
) -> dict[str, Any]:
    """Run (or reload) the worst-case search of every controller in ``spec.worst_case``.

    Each controller's search is one task; its result is written atomically to
    ``worst_case/<name>.json`` and ``.npz`` and reused while the settings are unchanged.

    Returns
    -------
    dict of str to WorstCaseResult
    """
    import json

    import numpy as np

    from .worst_case import WorstCaseResult

    out = Path(out_dir)
    design, certs = prepare_output(spec, out)
    wc_dir = out / "worst_case"
    clean_temporaries(wc_dir)
    settings = spec.worst_case.to_dict()
    results: dict[str, WorstCaseResult] = {}
    todo: list[str] = []
    for name in spec.worst_case.controllers:
        jpath, npath = wc_dir / f"{name}.json", wc_dir / f"{name}.npz"
        if jpath.is_file() and npath.is_file():
            data = read_json(jpath)
            if data.get("settings") == settings:
                with np.load(npath) as f:
                    results[name] = WorstCaseResult.from_json(data, {k: f[k] for k in f.files})
                continue
        todo.append(name)
    if todo:
        ctx = open_executor() if executor is None else contextlib.nullcontext(executor)
        with ctx as ex:
            for res in ex.map_unordered(_worst_case_task, [(n, certs[n]) for n in todo],
                                        shared=(spec, design)):
                npath = wc_dir / f"{res.controller}.npz"

                def write_npz(tmp: Path, res: WorstCaseResult = res) -> None:
                    with open(tmp, "wb") as fh:
                        np.savez(fh, **res.trajectory_arrays())  # type: ignore[arg-type]

                atomic_write(npath, write_npz)
                atomic_write_text(wc_dir / f"{res.controller}.json",
                                  json.dumps(res.to_json_dict(), indent=1))
                results[res.controller] = res
    return {n: results[n] for n in spec.worst_case.controllers}
