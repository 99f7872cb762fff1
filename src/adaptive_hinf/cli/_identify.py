"""``adaptive-hinf identify DATA.csv``: set-membership identification of the yaw model.

A thin layer over :func:`adaptive_hinf.plants.identify_yaw_uncertainty`: parse,
load, identify, print a summary, optionally write JSON and figures. With ``--design
design.json`` (the file :func:`~adaptive_hinf.load_design` reads), Step 2 of Theorem 1 is
redone on the identified plant and ellipsoid with the file's ``K0`` and weights, and with
``--design-out`` the new design is written by :func:`~adaptive_hinf.save_design` (its
deployment block carried over). Exit status 0 on success, 1 when the identification or the
redesign has a non-success status (e.g. the data contradict the noise bounds); bad input
and OS errors get the exit statuses of :mod:`adaptive_hinf.cli._main` (2 bad input, 66 a
missing or directory input, 73 an output that cannot be created, ...).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np

from .._atomic import atomic_write_text
from .._exceptions import ParameterError
from ..identification import OBEOptions
from ..models import PerformanceWeights
from ..plants import PAPER_YAW_TRIM, YawUncertainty, identify_yaw_uncertainty, load_yaw_csv
from ..synthesis import VariableGainDesign, load_design, save_design
from ._argtypes import comma_floats
from ._main import check_output_directory, check_output_file

__all__ = ["add_parser", "run"]


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``identify`` subcommand to an ``argparse`` subparsers object."""
    p: argparse.ArgumentParser = subparsers.add_parser(
        "identify",
        help="set-membership identification of the yaw model (eq 22) from a CSV file",
        description=(
            "Identify k1..k5 of eq (22) by optimal bounding ellipsoids from measurements "
            "t, phi, r, theta_tr[, omega] with bounded noise, and print the Sigma of the "
            "paper's uncertain model (relative deviations of k5, k1 and the input gain)."),
    )
    p.add_argument("data", type=Path, help="CSV with header t,phi,r,theta_tr[,omega]")
    p.add_argument("--noise-phi", type=float, required=True,
                   help="bound on the measurement noise of phi (same unit as phi)")
    p.add_argument("--noise-r", type=float, required=True,
                   help="bound on the measurement noise of r")
    p.add_argument("--theta-trim", type=float, default=PAPER_YAW_TRIM,
                   help="trim pitch theta_tr0 of the linearisation (default "
                        f"{PAPER_YAW_TRIM:.4f}, where eq 22 gives the printed B0 = 72.32)")
    p.add_argument("--method", choices=("volume", "trace", "dasgupta-huang"),
                   default="volume", help="OBE criterion (default: Fogel-Huang volume)")
    p.add_argument("--parameterisation", choices=("auto", "full", "lumped"), default="auto",
                   help="full k1..k5 or lumped k2+k4*Omega (default: auto from the data)")
    p.add_argument("--prior-center", type=comma_floats, default=None, metavar="K1,..,K5",
                   help="prior guess of k1..k5 (default: the values printed with eq 22)")
    p.add_argument("--prior-relative", type=float, default=1.0,
                   help="prior box half width relative to |prior center| (default 1.0)")
    p.add_argument("--noise-inflation", type=float, default=0.0,
                   help="relative inflation of the equation-error bound (default 0)")
    p.add_argument("--output", type=Path, default=None, help="write a JSON summary here")
    p.add_argument("--design", type=Path, default=None, metavar="DESIGN.json",
                   help="redo Step 2 with this design's K0 and weights on the identified "
                        "plant and ellipsoid")
    p.add_argument("--design-out", type=Path, default=None, metavar="FILE",
                   help="with --design: write the redesigned design.json here")
    p.add_argument("--plots", type=Path, default=None, metavar="DIR",
                   help="write figures of the identification to this directory")
    p.set_defaults(func=run)
    return p


def _summary(report: dict[str, Any]) -> str:
    lines = [f"status: {report['status']} ({report['method']}, "
             f"{report['parameterisation']} parameterisation)", report["message"], ""]
    lines.append("parameter intervals (final ellipsoid; running intersection of projections):")
    for name, (lo, hi), (rlo, rhi), c in zip(report["parameter_names"], report["intervals"],
                                             report["running_intervals"], report["center"],
                                             strict=True):
        lines.append(f"  {name:>12s}: [{lo:+.5g}, {hi:+.5g}]  [{rlo:+.5g}, {rhi:+.5g}]"
                     f"  centre {c:+.5g}")
    k5, k1, a = report["nominal_k5_k1_gain"]
    lines.append("")
    lines.append(f"nominal (k5, k1, a) = ({k5:.4g}, {k1:.4g}, {a:.4g}) "
                 f"at theta_tr0 = {report['theta_trim']}")
    sig = np.asarray(report["sigma_relative"])
    lines.append("Sigma (relative deviations of k5, k1, a):")
    lines.extend("  [" + "  ".join(f"{v:+.4f}" for v in row) + "]" for row in sig)
    hw = report["sigma_relative_half_widths"]
    lines.append("relative half widths: " + ", ".join(f"{v:.4f}" for v in hw))
    ax = report["sigma_axis_aligned"]
    lines.append("axis-aligned Sigma containing it: diag(" + ", ".join(f"{v:.4f}" for v in ax)
                 + f")   (paper: diag{tuple(report['paper_sigma'])})")
    return "\n".join(lines)


def _redesign(ident: YawUncertainty, base: VariableGainDesign, data: Path) -> VariableGainDesign:
    """Step 2 (Theorem 1) with ``base``'s ``K0`` and weights on the identified problem."""
    from ..models import augment_with_integrator
    from ..synthesis import variable_gain_synthesis

    if ident.ellipsoid is None:
        raise ParameterError("the identification gave no ellipsoid to design for")
    aug = augment_with_integrator(ident.system())
    weights = PerformanceWeights(base.weights.C, base.weights.D, base.weights.Gamma)
    design = variable_gain_synthesis(aug, ident.ellipsoid, weights.checked_for(aug), base.K0)
    design.info.update(source=f"identify {data.name}", deployment=base.info.get("deployment"),
                       notes={"redesigned_from": str(base.info.get("file", "")),
                              "identification": ident.as_dict()})
    return design


def run(args: argparse.Namespace) -> int:
    """Run the ``identify`` subcommand; returns the exit status.

    Every output path is checked before the data are read, so a bad ``--output`` costs a
    second, not the identification; errors propagate to
    :func:`~adaptive_hinf.cli._main.run_guarded` (one line on stderr, its exit status).
    """
    if args.design_out is not None and args.design is None:
        raise ParameterError("--design-out needs --design (the design whose K0 and weights "
                             "to use)")
    if args.output is not None:
        check_output_file(args.output, option="--output")
    if args.design_out is not None:  # its directory is created, as save_design would
        check_output_directory(args.design_out.parent, option="--design-out")
        check_output_file(args.design_out, option="--design-out")
    if args.plots is not None:
        check_output_directory(args.plots, option="--plots")
    base = None if args.design is None else load_design(args.design)
    data = load_yaw_csv(args.data)
    options = OBEOptions(noise_inflation=args.noise_inflation)
    ident = identify_yaw_uncertainty(
        data, noise_phi=args.noise_phi, noise_r=args.noise_r, theta_trim=args.theta_trim,
        prior_center=args.prior_center, prior_relative=args.prior_relative,
        method=args.method, parameterisation=args.parameterisation, options=options)
    report = ident.as_dict()
    print(_summary(report))
    ok = ident.result.success
    if args.output is not None:
        atomic_write_text(args.output, json.dumps(report, indent=2) + "\n")
        print(f"wrote {args.output}")
    if base is not None and ok:
        design = _redesign(ident, base, args.data)
        print(f"Step 2 on the identified plant with {args.design.name}'s K0: "
              f"{design.status.value}, gamma = {design.gamma:.6g} (the file's: "
              f"{base.gamma:.6g}); {design.message}")
        ok = design.success
        if args.design_out is not None and design.success:
            print(f"wrote {save_design(design, args.design_out)}")
    if args.plots is not None:
        from ..report.identification_plots import save_identification_figures

        for path in save_identification_figures(ident.result, args.plots):
            print(f"wrote {path}")
    return 0 if ok else 1
