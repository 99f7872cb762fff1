"""``adaptive-hinf reproduce``: the paper's Section IV from scratch."""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

from ._main import add_common_options, check_output_directory
from ._progress import progress_for

__all__ = ["add_parser", "run"]


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``reproduce`` subcommand."""
    p: argparse.ArgumentParser = subparsers.add_parser(
        "reproduce",
        help="reproduce the paper's Section IV (designs, certificates, Figs 5-6, report)",
        description="Design K0 and K1..K3 for the paper's yaw system, certify them and the "
        "published gains, simulate Section IV with the nominal and the adaptive controller "
        "and write figures, report.md, design.json and CSV time series to --out.",
    )
    p.add_argument("--out", required=True, help="output folder (created if missing)")
    p.add_argument("--dt", type=float, default=1e-3, help="simulation step [s] (default 1e-3)")
    p.add_argument("--suboptimality", type=float, default=0.05,
                   help="Step 1 level as a fraction above γ_min (default 0.05)")
    p.add_argument("--saturation", action="store_true",
                   help="also run the tail-pitch saturation study on eq (22) (about 1 min)")
    p.add_argument("--sampled", action="store_true",
                   help="also compute the sample-rate limits of both designs: certified up "
                   "to h1, frozen ZOH loop unstable beyond h2, certified γ_h against the "
                   "rate (about 30 SDPs, 2-4 min)")
    p.add_argument("--robustness", action="store_true",
                   help="also compute the robustness margins of both designs: certified Σ "
                   "scale α*, worst frozen corner pair, loop margins (2-4 min)")
    p.add_argument("--study", action="store_true",
                   help="also run the adaptive-versus-fixed study over the Σ scale α "
                   "(adaptive_study.md/.png; several minutes)")
    p.add_argument("--no-plots", action="store_true", help="skip the figures")
    add_common_options(p)
    p.set_defaults(func=run)
    return p


def run(args: argparse.Namespace) -> int:
    """Run the reproduction; returns the exit status (1 if a design failed)."""
    from ..report.paper_report import write_reproduction
    from ..synthesis import NominalHinfOptions
    from ..workflows import ReproductionSettings, reproduce_paper

    check_output_directory(args.out)  # before any computation: fail in a second, not a minute
    t0 = time.perf_counter()

    def say(msg: str) -> None:
        if not args.quiet:
            print(f"[{time.perf_counter() - t0:6.1f} s] {msg}", file=sys.stderr, flush=True)

    settings = ReproductionSettings(step1=NominalHinfOptions(suboptimality=args.suboptimality),
                                    dt=args.dt, saturation=args.saturation,
                                    sampled=args.sampled, robustness=args.robustness,
                                    study=args.study,
                                    second_process=True)
    rep = reproduce_paper(settings, progress=progress_for(args, unit="stage"))
    say(f"writing outputs to {args.out}")
    paths = write_reproduction(rep, args.out, plots=not args.no_plots)
    ok = rep.published.success and rep.ours.success and rep.step1.success
    print(f"published K0..K3: γ = {rep.published.gamma:.6g} ({rep.published.status.value})")
    print(f"our design:       γ = {rep.ours.gamma:.6g} ({rep.ours.status.value}); "
          f"K0 = {rep.ours.K0.round(3).tolist()}")
    print(f"report: {paths['report']}")
    say("done")
    if not ok:
        for d in (rep.step1, rep.published, rep.ours):
            if not d.success:
                print(f"design failed: {d.message}", file=sys.stderr)
    return 0 if ok else 1
