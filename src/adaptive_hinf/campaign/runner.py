r"""Running a campaign: chunking, Dask execution, atomic output and resumption.

:func:`run_campaign` prepares the output directory (manifest, design, certificates), finds
the chunks already finished, sends the others to an executor and writes each chunk as it
completes (:mod:`~adaptive_hinf.campaign.store`). Executors (:func:`open_executor`):

- the default: a :class:`distributed.LocalCluster` of local worker *processes* on
  ``127.0.0.1`` (one thread each);
- ``scheduler="tls://host:8786"``: an existing Dask cluster, through
  :class:`distributed.Client` (:func:`connect_scheduler`: a short connect timeout, and a
  warning for plain ``tcp://``);
- ``n_workers=0``: in this process, without Dask (debugging, small tests).

Workers return results to this process, which alone writes files, so a remote cluster
needs no shared file system. Results do not depend on the executor: every chunk is a pure
function of the settings, the design and its index.
"""

from __future__ import annotations

import contextlib
import functools
import io
import itertools
import json
import logging
import os
import signal
import threading
import time
import warnings
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

from .._exceptions import AdaptiveHinfError, ParameterError
from ..synthesis import load_design, save_design
from ..workflows import paper_design
from .chunk import compute_chunk
from .controllers import ControllerCertificate, certify_controller
from .design import CampaignDesign
from .progress import CampaignProgress, NullProgress
from .spec import CampaignSpec, estimate_campaign
from .store import (
    MANIFEST_NAME,
    atomic_write_bytes,
    atomic_write_text,
    campaign_lock,
    clean_temporaries,
    owned_file,
    read_json,
    refuse_output_links,
    sha256_file,
    verify_chunks,
    write_chunk,
)

__all__ = [
    "CampaignOutcome",
    "ChunkExecutor",
    "DaskExecutor",
    "InProcessExecutor",
    "LazyExecutor",
    "PreparedOutput",
    "SchedulerUnavailableError",
    "campaign_identity",
    "connect_scheduler",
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

    ``shared`` arguments are scattered once to every worker. At most ``max_in_flight``
    tasks are submitted at a time (default: 3 per worker thread, at least 4); the next is
    submitted as one completes, so a campaign of 10⁹ runs never holds millions of futures.
    """

    def __init__(self, client: Any, *, max_in_flight: int | None = None) -> None:
        self.client = client
        self.max_in_flight = max_in_flight
        self._warming: list[Any] = []

    def warm_up(self) -> None:
        """Queue one :func:`_warm_worker` task on each worker (not waited for): the worker
        imports the package and loads the compiled kernel while the caller prepares the
        campaign; its first chunk then starts at once. The futures are kept until the
        executor is dropped (a released future's task is cancelled)."""
        with contextlib.suppress(Exception):  # a warm-up is an optimisation only
            for addr in self.client.scheduler_info()["workers"]:
                self._warming.append(self.client.submit(
                    _warm_worker, workers=[addr], allow_other_workers=False, pure=False))

    def _in_flight(self) -> int:
        if self.max_in_flight is not None:
            return max(1, self.max_in_flight)
        with contextlib.suppress(Exception):
            threads = sum(self.client.nthreads().values())
            return max(4, 3 * threads)
        return 4

    def map_unordered(self, fn: Callable[..., Any], arg_lists: Sequence[tuple[Any, ...]],
                      *, shared: tuple[Any, ...] = ()) -> Iterator[Any]:
        from distributed import as_completed

        if not arg_lists:
            return
        handles = [self.client.scatter(s, broadcast=True, hash=False) for s in shared]
        todo = iter(arg_lists)
        limit = self._in_flight()
        first = [self.client.submit(fn, *handles, *args, pure=False)
                 for args in itertools.islice(todo, limit)]
        queue = as_completed(first, with_results=True, loop=self.client.loop)
        live = set(first)
        try:
            for future, result in queue:
                live.discard(future)
                future.release()
                nxt = next(todo, None)
                if nxt is not None:
                    f = self.client.submit(fn, *handles, *nxt, pure=False)
                    live.add(f)
                    queue.add(f)
                yield result
        finally:
            for f in live:
                f.cancel()
                f.release()


class SchedulerUnavailableError(AdaptiveHinfError, ConnectionError):
    """No Dask scheduler answered at the given address in time."""

    #: Exit status of the command line (``EX_UNAVAILABLE`` of sysexits.h).
    exit_status = 69


#: Seconds to wait for an existing scheduler before giving up (``--scheduler``).
CONNECT_TIMEOUT = 10.0


def connect_scheduler(address: str, *, timeout: float = CONNECT_TIMEOUT) -> Any:
    """A :class:`distributed.Client` of the scheduler at ``address``, or a clear error.

    A plain ``tcp://`` address draws a :class:`UserWarning` (loopback included: any local
    user can connect to it): the client unpickles what the workers send, so anyone who can
    reach the scheduler can run code in this process; use ``tls://`` with certificates
    (see ``docs/campaigns.md``).

    Raises
    ------
    ParameterError
        If the address is malformed.
    SchedulerUnavailableError
        If no scheduler answers within ``timeout`` seconds.
    """
    from distributed import Client

    scheme, sep, rest = address.partition("://")
    if not sep or scheme not in ("tcp", "tls", "inproc", "ucx", "ws", "wss") or not rest:
        raise ParameterError(f"--scheduler {address!r}: expected tls://HOST:PORT or "
                             "tcp://HOST:PORT")
    if scheme == "inproc":
        raise ParameterError(f"--scheduler {address!r}: an inproc:// address names a "
                             "scheduler inside one process and cannot be reached from "
                             "another; give tls://HOST:PORT or tcp://HOST:PORT")
    if scheme == "tcp":
        warnings.warn(f"--scheduler {address}: plain tcp:// is neither encrypted nor "
                      "authenticated, and the client unpickles what workers send (anyone "
                      "who can reach the cluster can run code here); prefer tls:// (see "
                      "docs/campaigns.md)", UserWarning, stacklevel=2)
    # Client's own timeout does not bound every stage (a listener that accepts and never
    # answers held it 94 s): connect in a daemon thread and stop waiting at the deadline.
    # Whatever the connection raises (a listener that is not Dask, tls:// without TLS
    # settings) is the one-line error, with distributed's own log of it kept quiet.
    outcome: dict[str, Any] = {}
    settled = threading.Event()

    def connect() -> None:
        try:
            outcome["client"] = Client(address, set_as_default=False, timeout=timeout)
        except BaseException as err:
            outcome["error"] = (type(err), str(err).splitlines()[0] if str(err) else "")
            settled.set()
            # The traceback holds the half-built Client; freeing it would run its __del__,
            # which waits 20 s to close and prints a traceback. This daemon thread keeps
            # it until the process ends (a failed connection ends the command).
            threading.Event().wait()
        settled.set()

    saved = {name: logging.getLogger(name).level for name in
             ("distributed", "tornado", *logging.root.manager.loggerDict)
             if name.split(".", 1)[0] in ("distributed", "tornado")}
    if logging.getLogger().getEffectiveLevel() > logging.DEBUG:
        raise_log_level(("distributed", "tornado"), logging.CRITICAL)
    thread = threading.Thread(target=connect, name="adaptive-hinf-connect", daemon=True)
    thread.start()
    settled.wait(timeout + 1.0)
    if "client" in outcome:
        for name, level in saved.items():  # a working connection logs as before
            logging.getLogger(name).setLevel(level)
        return outcome["client"]
    if "error" not in outcome:
        raise SchedulerUnavailableError(
            f"--scheduler {address}: no Dask scheduler answered within {timeout:g} s (a "
            "listener there accepted the connection but did not answer as a scheduler)")
    kind, first = outcome["error"]
    if issubclass(kind, KeyboardInterrupt):
        raise KeyboardInterrupt
    if issubclass(kind, OSError | TimeoutError):
        what = f"no Dask scheduler answered within {timeout:g} s"
    else:
        what = ("the connection failed; is it a Dask scheduler, and are its TLS settings "
                "(distributed.comm.tls.*) configured for tls://?")
    raise SchedulerUnavailableError(
        f"--scheduler {address}: {what} ({kind.__name__}: {first})") from None


@contextlib.contextmanager
def open_executor(*, scheduler: str | None = None, n_workers: int | None = None
                  ) -> Iterator[ChunkExecutor]:
    """An executor for :func:`run_campaign` (see the module docstring).

    Parameters
    ----------
    scheduler : str, optional
        Address of an existing Dask scheduler (``tls://host:8786``); see
        :func:`connect_scheduler`.
    n_workers : int, optional
        Local worker processes (default: the number of CPUs); 0 runs in this process.
    """
    if scheduler is not None:
        client = connect_scheduler(scheduler)
        try:
            yield DaskExecutor(client)
        finally:
            client.close()
        return
    if n_workers == 0:
        yield InProcessExecutor()
        return
    if n_workers is not None and n_workers < 0:
        raise ParameterError(f"n_workers must be >= 0; got {n_workers}")
    from distributed import Client, LocalCluster

    _quiet_dask_loggers()
    workers = n_workers or os.cpu_count() or 1
    # one thread per worker process: the workers already fill the cores, so neither BLAS
    # nor the compiled back-end (threads over slices of the runs) may start more threads
    single = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
              "NUMBA_NUM_THREADS": "1"}
    import dask

    # no statistical profiler in the workers (a stack sample every 10 ms of a compute-bound
    # kernel: overhead without a use here); the nannies pass this config to the workers.
    # The workers' own log lines (the tasks a closing cluster cancels, an event loop held
    # by the kernel) stay off the terminal unless debug logging is on: a task's failure
    # reaches this process as its exception.
    verbose = logging.getLogger().getEffectiveLevel() <= logging.DEBUG
    # Dask's nannies set MALLOC_TRIM_THRESHOLD_=65536 in the workers (to hand freed memory
    # back to the OS): every freed signal table and temporary above 64 KiB is then returned
    # and faulted in again by the next one. Measured on the 2,000-run paper and sampled
    # campaigns in one process, with and without it side by side: 0.8-1.0 s of system
    # CPU without, 1.4-3.1 s with (docs/performance.md, "Issue 20"). A worker's memory is
    # bounded by its chunk; glibc's own (dynamic) threshold is kept.
    spawn_env = {k: v for k, v in dask.config.get("distributed.nanny.pre-spawn-environ",
                                                  {}).items()
                 if k != "MALLOC_TRIM_THRESHOLD_"}
    cluster = None
    try:
        with dask.config.set({"distributed.worker.profile.enabled": False,
                              "distributed.nanny.pre-spawn-environ": spawn_env}), \
                _workers_ignore_sigint():
            # No dashboard. The scheduler still serves its HTTP routes (health, metrics)
            # and, given no address, takes 8787, warning "Port 8787 is already in use"
            # on the terminal when another cluster or campaign holds it: a free port on
            # the loopback instead.
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                   host="127.0.0.1", dashboard_address="127.0.0.1:0",
                                   scheduler_kwargs={"dashboard": False}, env=single,
                                   silence_logs=logging.WARNING if verbose else logging.ERROR)
        client = Client(cluster, set_as_default=False)
        try:
            yield DaskExecutor(client)
        finally:
            client.close()
    finally:
        if cluster is not None:
            cluster.close()


@contextlib.contextmanager
def _workers_ignore_sigint() -> Iterator[None]:
    """Start the local cluster with SIGINT blocked in every thread it creates.

    A terminal's Ctrl-C goes to the whole process group: without this, every worker process
    would get it too and die with a ``KeyboardInterrupt`` traceback while this process is
    still closing the cluster. The signal mask is inherited by threads and by the processes
    they spawn (kept across ``exec``), so blocking SIGINT in this thread while the cluster
    starts blocks it in the cluster's event-loop thread, in the nannies' threads that
    spawn (and later restart) the workers, and so in the workers themselves
    (``multiprocessing``'s resource tracker is started the same way). This thread's mask is
    restored on exit: a Ctrl-C pressed meanwhile was held pending, and is delivered then, to
    this process alone, which closes the cluster (the workers end when their nanny stops
    them, or when this process is gone).
    """
    if not hasattr(signal, "pthread_sigmask"):  # no POSIX signal masks (Windows)
        yield
        return
    # multiprocessing's resource tracker, started on the first semaphore, *unblocks* SIGINT
    # in the thread that starts it (CPython 3.11's ensure_running): start it first
    from multiprocessing import resource_tracker

    resource_tracker.ensure_running()
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


def raise_log_level(families: tuple[str, ...], level: int) -> None:
    """Raise every logger of ``families`` (``"distributed"`` and the loggers below it, …)
    to at least ``level``.

    The loggers below are raised too when they have a level of their own: Dask's logging
    config gives some of them one (e.g. ``"tornado.application": "error"``), which a
    parent's level does not override.
    """
    names = [n for n in list(logging.root.manager.loggerDict)
             if n.split(".", 1)[0] in families]
    for name in (*families, *names):
        log = logging.getLogger(name)
        if (name in families or log.level != logging.NOTSET) and log.level < level:
            log.setLevel(level)


def _quiet_dask_loggers() -> None:
    """Keep the local cluster's start and stop notices (INFO) off the terminal.

    Dask's loggers propagate to the root handler that the CLI installs; at INFO they would
    print a dozen lines about scheduler, nannies and connections around every campaign.
    Warnings still show; with debug logging (``-v``) nothing is changed.
    """
    if logging.getLogger().getEffectiveLevel() > logging.DEBUG:
        raise_log_level(("distributed", "bokeh", "tornado"), logging.WARNING)


class LazyExecutor:
    """An :func:`open_executor` that starts only when the first task arrives.

    A resumed campaign with nothing left to compute then starts no cluster. Use it as a
    context manager; it closes the executor (if started) on exit. Two calls overlap the
    cluster's own time with the caller's work: :meth:`start_in_background` (the workers
    start while the caller builds the design) and :meth:`close_in_background` (they stop
    while the caller writes the report); the first task, and the context's exit, wait for
    them.
    """

    def __init__(self, *, scheduler: str | None = None, n_workers: int | None = None) -> None:
        self._kwargs: dict[str, Any] = {"scheduler": scheduler, "n_workers": n_workers}
        self._stack = contextlib.ExitStack()
        self._executor: ChunkExecutor | None = None
        self._starting: threading.Thread | None = None
        self._start_error: BaseException | None = None
        self._closing: threading.Thread | None = None

    @property
    def started(self) -> bool:
        """Whether the underlying executor was started."""
        return self._executor is not None or self._starting is not None

    def start(self) -> ChunkExecutor:
        """Start the executor now (e.g. to fail fast on an unreachable scheduler)."""
        if self._closing is not None:
            raise RuntimeError("the executor was closed; no more tasks can run on it")
        if self._starting is not None:
            self._starting.join()
            self._starting = None
            if self._start_error is not None:
                err, self._start_error = self._start_error, None
                raise err
        if self._executor is None:
            self._executor = self._stack.enter_context(open_executor(**self._kwargs))
        return self._executor

    def start_in_background(self) -> None:
        """Start the executor in a thread (a local cluster's workers import the package and
        load the compiled kernel meanwhile); :meth:`start` waits for it and raises what it
        raised. A no-op once started."""
        if self.started or self._closing is not None:
            return

        def run() -> None:
            try:
                self._executor = self._stack.enter_context(open_executor(**self._kwargs))
                warm = getattr(self._executor, "warm_up", None)
                if warm is not None:
                    warm()
            except BaseException as err:  # re-raised by start(), in the caller's thread
                self._start_error = err

        self._starting = threading.Thread(target=run, name="start executor", daemon=True)
        self._starting.start()

    def close_in_background(self) -> None:
        """Close the executor in a thread: no task may follow (:meth:`start` then raises);
        the context's exit waits for the close."""
        if self._closing is not None:
            return
        if self._starting is not None:
            self._starting.join()
            self._starting = None
        self._executor = None
        self._closing = threading.Thread(target=self._close_quietly, name="close executor",
                                         daemon=True)
        self._closing.start()

    def _close_quietly(self) -> None:
        try:
            self._stack.close()
        except Exception:  # the work is done and written; a teardown error is not the user's
            logger.debug("closing the executor failed", exc_info=True)

    def map_unordered(self, fn: Callable[..., Any], arg_lists: Sequence[tuple[Any, ...]],
                      *, shared: tuple[Any, ...] = ()) -> Iterator[Any]:
        if not arg_lists:
            return iter(())
        return self.start().map_unordered(fn, arg_lists, shared=shared)

    def __enter__(self) -> LazyExecutor:
        return self

    def __exit__(self, *exc: object) -> None:
        if self._starting is not None:
            self._starting.join()
            self._starting = None
        if self._closing is not None:
            self._closing.join()
        else:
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
    rejected : dict of int to str
        Chunks found in the directory but not used (foreign or damaged), with the reason;
        they were recomputed (or are still missing after ``max_chunks``).
    notes : tuple of str
        Top-level files found but not used (:attr:`PreparedOutput.notes`).
    """

    out_dir: Path
    n_chunks: int
    computed: tuple[int, ...]
    resumed: int
    runs_computed: int
    elapsed: float
    rejected: dict[int, str] = field(default_factory=dict)
    notes: tuple[str, ...] = ()

    @property
    def runs_per_second(self) -> float:
        """Throughput of this call (scenarios per second)."""
        return self.runs_computed / self.elapsed if self.elapsed > 0 else float("nan")


def _build_design(spec: CampaignSpec) -> CampaignDesign:
    d = spec.design
    if d.source == "file":
        assert d.path is not None
        return CampaignDesign.from_design(load_design(d.path))
    return CampaignDesign.from_design(
        paper_design(k0=d.k0, gains=d.gains, suboptimality=d.suboptimality), source="paper")


@dataclass(frozen=True, eq=False)
class PreparedOutput:
    """An output directory ready for the runs (:func:`prepare_output`).

    Attributes
    ----------
    design : CampaignDesign
        The design flown, read back from the ``design.json`` the campaign wrote.
    certificates : dict of str to ControllerCertificate
    identity : dict of str to str
        What every chunk record of this campaign holds (fingerprint, design digest).
    notes : tuple of str
        Files found in the directory that the campaign did not write, and what was done.
    """

    design: CampaignDesign
    certificates: dict[str, ControllerCertificate]
    identity: dict[str, str]
    notes: tuple[str, ...] = ()
    #: Controllers whose certificate is still to compute (``prepare_output(certify=False)``;
    #: :func:`_write_certificates` records them).
    uncertified: tuple[str, ...] = ()


#: Top-level files a campaign writes (and trusts only with the digest it recorded).
_OWN_FILES = ("design.json", "certificates.json", "report.html")


def _write_manifest(out: Path, manifest: dict[str, Any]) -> None:
    atomic_write_text(out / MANIFEST_NAME, json.dumps(manifest, indent=1), root=out)


def _write_owned(out: Path, name: str, manifest: dict[str, Any],
                 write: Callable[[Path], object]) -> None:
    """``write(out/name)`` (atomically), then record the file's digest in the manifest."""
    write(out / name)
    manifest.setdefault("files", {})[name] = sha256_file(out / name)
    _write_manifest(out, manifest)


def _save_design(design: CampaignDesign, path: Path) -> None:
    save_design(design, path)


def campaign_identity(spec: CampaignSpec) -> str:
    """The fingerprint that an output directory and its chunks carry for ``spec``."""
    return spec.fingerprint(exclude=_NOT_IN_RUNS)


def prepare_output(spec: CampaignSpec, out_dir: str | Path, *,
                   certify: bool = True) -> PreparedOutput:
    """Create or check ``out_dir``: lock, manifest, design and certificates.

    ``certify=False`` leaves the certificates not yet recorded to the caller
    (:attr:`PreparedOutput.uncertified`; :func:`run_campaign` computes them as tasks beside
    the chunks, then :func:`_write_certificates`).

    On a fresh directory the manifest is written, the design is built (or loaded) from what
    the campaign file asks for and saved to ``design.json`` with its digest in the
    manifest, and the controllers are certified. On resume both are read back, so a resumed
    campaign flies bit-for-bit the same design; a file whose digest is not the recorded one
    is not used (it is rebuilt, and :attr:`PreparedOutput.notes` says so).

    Raises
    ------
    ParameterError
        If ``out_dir`` holds the results of a different campaign, or files a campaign
        writes (``design.json``, ``certificates.json``) but no manifest.
    CampaignLockedError
        If another process runs a campaign into ``out_dir``.
    """
    from .._version import __version__

    out = Path(out_dir)
    notes: list[str] = []
    with campaign_lock(out):
        refuse_output_links(out)
        for d in (out, out / "chunks", out / "worst_case"):
            clean_temporaries(d, root=out)
        manifest_path = out / MANIFEST_NAME
        fingerprint = campaign_identity(spec)
        if manifest_path.is_file():
            try:
                manifest = read_json(manifest_path)
                old = manifest.get("fingerprint")
            except (ValueError, AttributeError) as err:
                raise ParameterError(f"{manifest_path} is damaged ({err}); delete {out} to "
                                     "start again") from err
            if old != fingerprint:
                raise ParameterError(
                    f"{out} holds the results of a different campaign "
                    f"({manifest.get('name')!r}, fingerprint {str(old)[:12]}…, this one "
                    f"{fingerprint[:12]}…): the settings changed. Use another --out, or "
                    "delete the directory to start again")
        else:
            foreign = [n for n in _OWN_FILES if (out / n).exists()]
            if foreign:
                raise ParameterError(
                    f"{out} holds {', '.join(foreign)} but no {MANIFEST_NAME}: not written by "
                    "a campaign (e.g. left by `adaptive-hinf reproduce`). A campaign flies "
                    "only the design its file names: move them away or use another --out")
            manifest = {"name": spec.name, "fingerprint": fingerprint,
                        "settings": spec.to_dict(), "source": spec.source, "text": spec.text,
                        "package_version": __version__,
                        "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                        "files": {}}
            _write_manifest(out, manifest)
        design_path = out / "design.json"
        if not owned_file(out, "design.json", manifest):
            if design_path.exists():
                notes.append(f"{design_path} does not match the digest this campaign "
                             "recorded: not used; rebuilt from the campaign file")
            built = _build_design(spec)
            _write_owned(out, "design.json", manifest,
                         lambda path: _save_design(built, path))
            manifest.get("files", {}).pop("certificates.json", None)
        # the round trip is exact; fly the file
        design = CampaignDesign.from_design(load_design(design_path))
        identity = {"fingerprint": fingerprint,
                    "design_sha256": manifest["files"]["design.json"]}
        cert_path = out / "certificates.json"
        if owned_file(out, "certificates.json", manifest):
            certs = {k: ControllerCertificate(**v) for k, v in read_json(cert_path).items()}
        else:
            if cert_path.exists():
                notes.append(f"{cert_path} was not written for this design: recertified")
            if not certify:
                return PreparedOutput(design=design, certificates={}, identity=identity,
                                      notes=tuple(notes),
                                      uncertified=tuple(c.name for c in spec.controllers))
            certs = {c.name: _certify_task(spec, design, c.name) for c in spec.controllers}
            _write_certificates(out, certs)
    return PreparedOutput(design=design, certificates=certs, identity=identity,
                          notes=tuple(notes))


def _write_certificates(out_dir: str | Path,
                       certificates: dict[str, ControllerCertificate]) -> None:
    """Record the controllers' certificates in ``out_dir`` (``certificates.json``, its digest
    in the manifest), in the campaign's order of controllers as given."""
    out = Path(out_dir)
    with campaign_lock(out):
        manifest = read_json(out / MANIFEST_NAME)
        text = json.dumps({k: v.to_dict() for k, v in certificates.items()}, indent=1)
        _write_owned(out, "certificates.json", manifest,
                     lambda path: atomic_write_text(path, text, root=out))


def _certify_task(spec: CampaignSpec, design: CampaignDesign, name: str
                  ) -> ControllerCertificate:
    return certify_controller(design, spec.controller(name), sample_time=spec.sample_time,
                              integral_rule=spec.integral_rule)


def _warm_worker() -> None:
    """What a worker's first chunk would do before computing: load (or compile) the
    simulation kernel; importing this module imported the package."""
    from ..simulation._kernels import compiled_kernel

    compiled_kernel()


def _campaign_task(spec: CampaignSpec, design: CampaignDesign, kind: str, key: Any
                   ) -> tuple[str, Any, Any]:
    """One task of :func:`run_campaign`: ``("chunk", index)`` gives the chunk's columns and
    trajectories, ``("certify", name)`` the controller's certificate."""
    if kind == "certify":
        return kind, key, _certify_task(spec, design, key)
    result = compute_chunk(spec, design, key)
    return kind, result.chunk, (result.columns, result.trajectories)


def run_campaign(
    spec: CampaignSpec,
    out_dir: str | Path,
    *,
    executor: ChunkExecutor | None = None,
    progress: CampaignProgress | None = None,
    max_chunks: int | None = None,
    allow_large: bool = False,
) -> CampaignOutcome:
    """Run (or resume) the campaign ``spec`` into ``out_dir``.

    The directory is locked for the whole call (:func:`~.store.campaign_lock`); chunks
    found there are used only if their record names this campaign and their data match
    the digests recorded when they were written (the others are recomputed and listed in
    :attr:`CampaignOutcome.rejected`).

    Parameters
    ----------
    spec : CampaignSpec
    out_dir : path
    executor : ChunkExecutor, optional
        Default: :func:`open_executor` with local worker processes.
    progress : CampaignProgress, optional
    max_chunks : int, optional
        Compute at most this many of the missing chunks (then return; rerun to continue).
    allow_large : bool
        Run even if :func:`~.spec.estimate_campaign` exceeds its limits.

    Returns
    -------
    CampaignOutcome

    Raises
    ------
    ParameterError
        If ``out_dir`` holds another campaign, or the campaign is too large.
    CampaignLockedError
        If another process runs a campaign into ``out_dir``.
    """
    estimate_campaign(spec).check(allow_large=allow_large)
    out = Path(out_dir)
    with campaign_lock(out):
        prep = prepare_output(spec, out, certify=False)
        n_ctrl = len(spec.controllers)
        check = verify_chunks(out, identity=prep.identity, n_chunks=spec.n_chunks,
                              expected_rows=lambda c: len(spec.chunk_runs(c)) * n_ctrl)
        for chunk, reason in sorted(check.rejected.items()):
            logger.warning("chunk %d in %s not used (%s): recomputed", chunk, out, reason)
        done = check.done
        pending = [c for c in range(spec.n_chunks) if c not in done]
        if max_chunks is not None:
            pending = pending[:max_chunks]
        prog = progress or NullProgress()
        done_runs = sum(len(spec.chunk_runs(c)) for c in done)
        prog.start(total=spec.runs, done=done_runs, label=spec.name)
        logger.info("campaign %s: %d chunks finished, %d to compute", spec.name, len(done),
                    len(pending))
        t0 = time.monotonic()
        computed: list[int] = []
        runs_computed = 0
        ctx = (open_executor() if executor is None and pending
               else contextlib.nullcontext(executor))
        certs: dict[str, ControllerCertificate] = {}
        # The certificates (a sampled-data SDP each) are tasks too, queued first: they run
        # beside the chunks, which do not need them, instead of before any chunk. A chunk
        # done before the last certificate is held until certificates.json is written, so
        # that file is there before any chunk record (partial results load), as before.
        # Without a chunk to compute, they are computed here: no cluster for them alone.
        tasks = ([("certify", n) for n in prep.uncertified] + [("chunk", c) for c in pending]
                 if pending else [])
        if not pending and prep.uncertified:
            _write_certificates(out, {n: _certify_task(spec, prep.design, n)
                                      for n in prep.uncertified})
        held: list[tuple[int, Any]] = []
        with ctx as ex:
            if tasks:
                assert ex is not None
                for kind, key, value in ex.map_unordered(_campaign_task, tasks,
                                                         shared=(spec, prep.design)):
                    if kind == "certify":
                        certs[key] = value
                    else:
                        held.append((key, value))
                    if len(certs) < len(prep.uncertified):
                        continue
                    if kind == "certify":  # the last one
                        _write_certificates(out, {n: certs[n] for n in prep.uncertified})
                    for chunk, (columns, traj) in held:
                        write_chunk(out, chunk, columns, traj, identity=prep.identity)
                        computed.append(chunk)
                        n = len(spec.chunk_runs(chunk))
                        runs_computed += n
                        prog.advance(n)
                    held.clear()
        prog.finish()
    return CampaignOutcome(out_dir=out, n_chunks=spec.n_chunks, computed=tuple(computed),
                           resumed=len(done), runs_computed=runs_computed,
                           elapsed=time.monotonic() - t0, rejected=dict(check.rejected),
                           notes=prep.notes)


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
    progress: CampaignProgress | None = None,
) -> dict[str, Any]:
    """Run (or reload) the worst-case search of every controller in ``spec.worst_case``.

    Each controller's search is one task; its result is written atomically to
    ``worst_case/<name>.json`` and ``.npz`` (their digests recorded in the manifest) and
    reused while the settings are unchanged and the digests match. ``progress`` (the
    protocol of :class:`CampaignProgress`) counts the controllers searched, the reused
    ones as done.

    Returns
    -------
    dict of str to WorstCaseResult
    """
    import numpy as np

    from .worst_case import WorstCaseResult

    out = Path(out_dir)
    with campaign_lock(out):
        prep = prepare_output(spec, out)
        manifest = read_json(out / MANIFEST_NAME)
        settings = spec.worst_case.to_dict()
        results: dict[str, WorstCaseResult] = {}
        todo: list[str] = []
        for name in spec.worst_case.controllers:
            jname, nname = f"worst_case/{name}.json", f"worst_case/{name}.npz"
            if owned_file(out, jname, manifest) and owned_file(out, nname, manifest):
                data = read_json(out / jname)
                if data.get("settings") == settings:
                    with np.load(out / nname) as f:
                        results[name] = WorstCaseResult.from_json(
                            data, {k: f[k] for k in f.files})
                    continue
            todo.append(name)
        prog = progress or NullProgress()
        prog.start(total=len(spec.worst_case.controllers),
                   done=len(spec.worst_case.controllers) - len(todo),
                   label=f"{spec.name}: worst-case search")
        if todo:
            ctx = open_executor() if executor is None else contextlib.nullcontext(executor)
            with ctx as ex:
                for res in ex.map_unordered(_worst_case_task,
                                            [(n, prep.certificates[n]) for n in todo],
                                            shared=(spec, prep.design)):
                    buf = io.BytesIO()
                    np.savez(buf, **res.trajectory_arrays())
                    files = manifest.setdefault("files", {})
                    files[f"worst_case/{res.controller}.npz"] = atomic_write_bytes(
                        out / "worst_case" / f"{res.controller}.npz", buf.getvalue(),
                        root=out)
                    _write_owned(out, f"worst_case/{res.controller}.json", manifest,
                                 functools.partial(atomic_write_text,
                                                   text=json.dumps(res.to_json_dict(),
                                                                   indent=1), root=out))
                    results[res.controller] = res
                    prog.advance(1)
        prog.finish()
    return {n: results[n] for n in spec.worst_case.controllers}
