"""``adaptive-hinf campaign FILE.toml --out DIR``: a robustness campaign.

A thin layer over :mod:`adaptive_hinf.campaign`: read and validate the campaign file, run
(or resume) the runs on local worker processes or an existing Dask cluster
(``--scheduler``), run the worst-case search, write the HTML report and print the
empirical L2 gains beside the certified γ.

Exit status: 0 on success; 2 on bad input (the message names the bad key); 3 when an
empirical L2 gain (of a run or of the worst-case search) exceeds its certified γ — a
finding, reported loudly, with the run or trajectory that produced it; 1 when the campaign
is not complete (``--max-chunks``); 75 when another campaign runs into the same ``--out``;
130 on Ctrl-C (rerun the same command to resume); the file-system codes of
:mod:`adaptive_hinf.cli._main` otherwise. ``--out`` is checked and locked before any
computation.

Also runnable as ``python -m adaptive_hinf.cli._campaign FILE.toml --out DIR``.
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import signal
import sys
import threading
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ._main import (
    EXIT_FINDING,
    EXIT_INCOMPLETE,
    add_common_options,
    check_output_directory,
    nonnegative_int,
    positive_int,
    run_guarded,
)
from ._progress import progress_for

if TYPE_CHECKING:
    from ..campaign.spec import CampaignSpec

__all__ = ["add_parser", "main", "run"]


def _configure(p: argparse.ArgumentParser, *, top: bool = False) -> argparse.ArgumentParser:
    p.add_argument("campaign", type=Path, help="the campaign file (TOML)")
    p.add_argument("--out", type=Path, required=True, metavar="DIR",
                   help="output directory; rerun the same command to resume")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="address of an existing Dask scheduler (tls://host:8786; plain "
                        "tcp:// draws a warning, see docs/campaigns.md); default: a local "
                        "cluster of worker processes")
    p.add_argument("--workers", type=nonnegative_int, default=None, metavar="N",
                   help="local worker processes (default: the number of CPUs; 0 runs in "
                        "this process without Dask)")
    p.add_argument("--max-chunks", type=positive_int, default=None, metavar="N",
                   help="compute at most N missing chunks, then stop (rerun to continue)")
    p.add_argument("--allow-large", action="store_true",
                   help="run even if the estimated memory, disk or CPU time exceeds the "
                        "limits (the estimate is printed when it does)")
    p.add_argument("--no-worst-case", action="store_true",
                   help="skip the worst-case search")
    p.add_argument("--no-report", action="store_true", help="do not write report.html")
    add_common_options(p, top=top)
    p.set_defaults(func=run)
    return p


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``campaign`` subcommand to an ``argparse`` subparsers object."""
    p: argparse.ArgumentParser = subparsers.add_parser(
        "campaign",
        help="run a robustness campaign (Monte Carlo over θ(t), disturbances, references)",
        description=(
            "Fly the controllers of a campaign file over many scenarios (families of θ(t) "
            "in the ellipsoid, disturbances, references), chunked on Dask, resumable; "
            "search for the worst-case θ(t) and disturbance; write an HTML report with the "
            "empirical L2 gains beside the certified γ."),
    )
    return _configure(p)


def _summary(results: Any) -> tuple[list[str], bool]:
    """The verdict table; numerically unstable runs are counted apart, never as a finding."""
    from ..campaign.results import controller_verdict

    lines: list[str] = []
    notes: list[str] = []
    exceeded = False
    labels = {"exceeds": "EXCEEDS γ", "within": "<= γ", "no certificate": "no certificate",
              "no guarantee": "no guarantee at this rate",
              "no evidence": "no evidence (no run counts)"}
    lines.append(f"{'controller':>12s}  {'certified γ':>11s}  {'max run gain':>12s}  "
                 f"{'(run)':>7s}  {'worst case':>10s}  verdict")
    for name in results.controllers:
        v = controller_verdict(results, name)
        exceeded |= v.exceeded
        lines.append(f"{name:>12s}  {v.gamma:11.5f}  {v.run_max:12.5f}  {v.run_argmax:7d}  "
                     f"{v.worst_case_gain:10.5f}  {labels[v.verdict]}")
        if v.n_numerically_unstable:
            notes.append(f"{name}: {v.unstable_note()}")
        cert = results.certificates[name]
        if cert.no_guarantee_at_rate:
            notes.append(f"{name}: {cert.message}")
    rates = {c.sample_time for c in results.certificates.values()} - {None}
    if rates:
        h = min(r for r in rates if r is not None)
        lines.insert(0, f"sampled controllers, h = {h:.6g} s ({1 / h:.4g} Hz): certified γ is "
                        "the sampled-data γ_h (certify_sampled)")
    return lines + notes, exceeded


_TEARDOWN_LOGGERS = ("distributed", "tornado", "asyncio")


def _silence_teardown_loggers() -> None:
    from ..campaign.runner import raise_log_level

    raise_log_level(_TEARDOWN_LOGGERS, logging.CRITICAL + 1)


@contextlib.contextmanager
def _quiet_teardown_on_interrupt() -> Iterator[None]:
    """On Ctrl-C, silence Dask's loggers while the cluster is torn down.

    Closing a cluster in the middle of a computation makes ``distributed`` (and tornado's
    callbacks on its event-loop thread) log the closed connections with their tracebacks;
    they say nothing the user needs (the interruption is reported in one line) and would
    hide that line. The terminal's SIGINT reaches the worker processes too, so their
    connections may close before the main thread sees the interrupt: the loggers are
    silenced in the signal handler itself, before anything is torn down.
    """
    previous = None
    if threading.current_thread() is threading.main_thread():
        def _handler(signum: int, frame: object) -> None:
            _silence_teardown_loggers()
            raise KeyboardInterrupt

        previous = signal.signal(signal.SIGINT, _handler)
    try:
        yield
    except KeyboardInterrupt:
        _silence_teardown_loggers()
        raise
    finally:
        if previous is not None:
            signal.signal(signal.SIGINT, previous)


@contextlib.contextmanager
def _clean_temporaries_at_exit(out: Path) -> Iterator[None]:
    """After the executor is closed (its workers gone) and while the lock is still held,
    remove the temporaries of writes that an interruption cut short (issue 10, item 8)."""
    from ..campaign.store import clean_temporaries

    try:
        yield
    finally:
        for d in (out, out / "chunks", out / "worst_case"):
            clean_temporaries(d, root=out)


def _chunks_to_compute(spec: CampaignSpec, out: Path) -> bool:
    """Whether ``out`` lacks a record for some chunk of ``spec`` (then the campaign will
    need its workers; a record's validity is checked later, with the design)."""
    from ..campaign.store import chunk_paths

    return not all(chunk_paths(out, c)[2].is_file() for c in range(spec.n_chunks))


def run(args: argparse.Namespace) -> int:
    """Run the ``campaign`` subcommand; returns the exit status.

    Errors propagate to :func:`~adaptive_hinf.cli._main.run_guarded` (one line, an exit
    status).
    """
    from ..campaign import LazyExecutor, load_campaign, run_campaign
    from ..campaign.results import load_results
    from ..campaign.runner import run_worst_cases
    from ..campaign.spec import estimate_campaign
    from ..campaign.store import campaign_lock

    spec = load_campaign(args.campaign)
    estimate_campaign(spec).check(allow_large=args.allow_large)
    check_output_directory(args.out)
    progress = progress_for(args, unit="run")
    with campaign_lock(args.out), _clean_temporaries_at_exit(args.out), \
            LazyExecutor(scheduler=args.scheduler, n_workers=args.workers) as ex, \
            _quiet_teardown_on_interrupt():
        if args.scheduler is not None:  # connect (or fail) before any computation
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always", UserWarning)
                try:
                    ex.start()
                finally:
                    for w in caught:
                        print(f"warning: {w.message}", file=sys.stderr)
        elif args.workers != 0 and _chunks_to_compute(spec, args.out):
            # the local workers start (and load the kernel) while the design is built
            ex.start_in_background()
        outcome = run_campaign(spec, args.out, executor=ex, progress=progress,
                               max_chunks=args.max_chunks, allow_large=args.allow_large)
        for note in outcome.notes:
            print(f"note: {note}", file=sys.stderr)
        for chunk, reason in sorted(outcome.rejected.items()):
            done = "recomputed" if chunk in outcome.computed else "still to compute"
            print(f"note: chunk {chunk} found in {args.out} was not used ({reason}); {done}",
                  file=sys.stderr)
        results = load_results(args.out)
        if not results.complete:
            missing, dup = results.missing_or_duplicated()
            print(f"{len(missing)} (run, controller) pairs still to compute"
                  + (f"; {len(dup)} DUPLICATED" if dup else "") + f"; rerun to resume "
                  f"into {args.out}", file=sys.stderr)
            return EXIT_INCOMPLETE
        if spec.worst_case.enabled and not args.no_worst_case:
            search = spec.worst_case
            if not args.quiet:
                print(f"worst-case search for {', '.join(search.controllers)} "
                      f"(differential evolution, {search.maxiter} generations, "
                      f"{search.t_final:g} s at dt = {search.dt:g}; reused if already "
                      "done) ...", file=sys.stderr)
            run_worst_cases(spec, args.out, executor=ex,
                            progress=progress_for(args, unit="search"))
            results = load_results(args.out)
        ex.close_in_background()  # no task follows: the workers stop while the report is written
        print(f"campaign {spec.name!r}: {spec.runs} runs × {len(spec.controllers)} "
              f"controllers in {args.out} ({len(outcome.computed)} chunks computed now, "
              f"{outcome.resumed} resumed"
              + (f", {outcome.runs_per_second:.1f} runs/s" if outcome.computed else "") + ")")
        lines, exceeded = _summary(results)
        print("\n".join(lines))
        for wc in results.worst_cases.values():
            print(wc.message)
        if not args.no_report:
            from ..report.campaign_html import write_campaign_report

            path = write_campaign_report(results, args.out / "report.html")
            print(f"wrote {path}")
    if exceeded:
        banner = "!" * 78
        print(f"{banner}\n!!! AN EMPIRICAL L2 GAIN EXCEEDS ITS CERTIFIED γ — see the table above "
              f"and {args.out / 'report.html'}\n{banner}", file=sys.stderr)
        return EXIT_FINDING
    return 0


def main(argv: list[str] | None = None) -> int:
    """Stand-alone entry point (``python -m adaptive_hinf.cli._campaign``)."""
    from ._main import exit_codes_epilog

    parser = _configure(argparse.ArgumentParser(
        prog="adaptive-hinf campaign", description="Run a robustness campaign.",
        epilog=exit_codes_epilog(), formatter_class=argparse.RawDescriptionHelpFormatter),
        top=True)
    return run_guarded(run, parser.parse_args(argv), prog="adaptive-hinf campaign")


if __name__ == "__main__":
    sys.exit(main())
