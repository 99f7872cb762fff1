"""``adaptive-hinf design PLANT.json --out DIR``: Steps 1 and 2 on an identified plant.

A thin layer over :func:`adaptive_hinf.workflows.design_plant`: read the uncertain plant
that ``adaptive-hinf identify ... --plant-out PLANT.json`` wrote
(:func:`~adaptive_hinf.identification.load_identified_plant`), augment it with the
integral of the tracking error, design ``K0`` (Step 1) and ``K1..KN`` (Theorem 1), certify
them, and write ``DIR/design.json`` (:func:`~adaptive_hinf.save_design`) with the status
and the certificate, ready for ``adaptive-hinf export``. Exit status 0 for a certified
design, 1 when a step has a non-success status (no design.json is written), and the
statuses of :mod:`adaptive_hinf.cli._main` for bad input (2), a missing plant file (66)
or an ``--out`` that cannot be created (73).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from ._argtypes import comma_floats
from ._main import add_common_options, check_input_file, check_output_directory, exit_codes_epilog
from ._progress import progress_for

__all__ = ["add_parser", "run"]

PROG = "adaptive-hinf design"

_EPILOG = """\
examples:
  # log -> identify -> design -> export, in the CLI alone:
  adaptive-hinf identify flight.ulg --px4-yaw --dt 0.005 --flag armed=2 \\
      --output-signal r --term 'r[k-1]' --term 'u[k-2]' --term 1 --names a,b,c \\
      --states r --inputs u --plant-out plant.json
  adaptive-hinf design plant.json --out design --sample-time 0.0025
  adaptive-hinf export design/design.json --out c
  # heavier weight on the integral, lighter on the input, tighter vertex set:
  adaptive-hinf design plant.json --out design --state-weights 4,1 --input-weight 0.05 \\
      --vertices polytope
"""


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``design`` subcommand to an ``argparse`` subparsers object."""
    p: argparse.ArgumentParser = subparsers.add_parser(
        "design",
        help="design and certify K0 and K1..KN for an identified plant (plant.json)",
        description=(
            "Augment the identified plant with the integral of the tracking error (eq 10), "
            "design the nominal H-infinity gain K0 (Step 1) and the variable gains K1..KN "
            "of Theorem 1 (Step 2), certify them with NumPy at every vertex pair, compare "
            "with the co-designed K0 and the best fixed robust gain, and write "
            "DIR/design.json. See docs/identification.md."),
        epilog=_EPILOG + "\n" + exit_codes_epilog(),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("plant", type=Path,
                   help="PLANT.json, as `adaptive-hinf identify ... --plant-out` writes it")
    p.add_argument("--out", type=Path, required=True, metavar="DIR",
                   help="directory to write design.json into (created if missing)")
    p.add_argument("--state-weights", type=comma_floats, default=None, metavar="W1,..",
                   help="weights of the augmented state [integrals of the tracking errors; "
                        "states] in z (default 1 each)")
    p.add_argument("--input-weight", type=comma_floats, default=None, metavar="RHO,..",
                   help="weights of the inputs in z, > 0 (default 0.1 each)")
    p.add_argument("--suboptimality", type=float, default=None,
                   help="design level as a fraction above gamma_min: of Step 1, or with "
                        "--k0 codesign of the co-designed K0, sized at the least gain "
                        "(default 0.05; 0: the minimum-gamma design, near-singular)")
    p.add_argument("--k0", choices=("nominal", "codesign"), default="nominal",
                   help="K0 from Step 1 (the paper's method, default) or co-designed with "
                        "K1..KN")
    p.add_argument("--gain-bound", type=float, default=None, metavar="G",
                   help="with --k0 codesign: ||K0||_2 <= G instead of the default sizing "
                        "(exclusive with --suboptimality; also bounds the compared "
                        "co-design and robust gain)")
    p.add_argument("--vertices", choices=("box", "polytope"), default="box",
                   help="vertex set of Theorem 1: the box around the ellipsoid (the "
                        "paper's, default) or the tighter polytope (recorded in design.json)")
    p.add_argument("--no-compare", action="store_true",
                   help="skip the co-designed K0 and the best fixed gain (two SDPs)")
    p.add_argument("--sample-time", type=float, default=None, metavar="H",
                   help="the controller's sample time (s): Step 1 (or the co-designed K0) "
                        "warns when its loop is too fast for it, and design.json's "
                        "deployment block states it")
    add_common_options(p)
    p.set_defaults(func=run)
    return p


def run(args: argparse.Namespace) -> int:
    """Run the ``design`` subcommand; returns the exit status.

    The plant file and ``--out`` are checked before any computation; errors propagate to
    :func:`~adaptive_hinf.cli._main.run_guarded` (one line on stderr, its exit status).
    """
    from .._validation import as_positive_scalar
    from ..identification import load_identified_plant
    from ..models import augment_with_integrator
    from ..synthesis import NominalHinfOptions, VariableGainOptions, save_design
    from ..synthesis.design_file import DeploymentOptions
    from ..workflows import PlantDesignSettings, design_plant, tracking_weights

    check_input_file(args.plant, kind="plant.json")
    check_output_directory(args.out)
    if args.gain_bound is not None:
        as_positive_scalar(args.gain_bound, "--gain-bound")
    if args.sample_time is not None:
        as_positive_scalar(args.sample_time, "--sample-time")
    if args.suboptimality is not None:
        as_positive_scalar(args.suboptimality, "--suboptimality", allow_zero=True)
    system, ellipsoid, data = load_identified_plant(args.plant)
    aug = augment_with_integrator(system)
    weights = tracking_weights(
        aug, state=1.0 if args.state_weights is None else args.state_weights,
        input=0.1 if args.input_weight is None else args.input_weight)
    settings = PlantDesignSettings(
        step1=NominalHinfOptions(suboptimality=args.suboptimality,
                                 sample_time=args.sample_time),
        step2=VariableGainOptions(
            vertices=args.vertices, gain_bound=args.gain_bound, sample_time=args.sample_time,
            suboptimality=args.suboptimality if args.k0 == "codesign" else None),
        k0=args.k0, compare=not args.no_compare)

    res = design_plant(system, ellipsoid, weights, settings=settings,
                       progress=progress_for(args, unit="stage"))
    names = ", ".join(system.parameter_names) or f"{aug.n_params} parameters"
    print(f"plant: {system.n_states} state(s), {system.n_inputs} input(s), uncertain {names}"
          f" ({args.plant.name})")
    print(res.message)
    if res.comparison is not None:
        print(f"compared: {res.comparison.message}")
        if res.comparison.best != "given K0":  # what is written is Theorem 1 on Step 1's K0
            print(f"written: Theorem 1 on the nominal K0, not the {res.comparison.best} "
                  "(--k0 codesign designs K0 and its gains together)")
    for w in res.warnings:
        print(f"{PROG}: warning: {w}", file=sys.stderr)
    d = res.design
    if d is None or not d.success:
        print(f"{PROG}: no design.json written: the design is not certified", file=sys.stderr)
        return 1
    deployment = (None if args.sample_time is None
                  else DeploymentOptions(sample_time=args.sample_time))
    notes = {"plant_file": str(args.plant.name), "identification": data.get("notes", {}),
             "plant_bias": data.get("bias"), "dropped_delay": data.get("dropped_delay"),
             "design": res.notes()}
    path = save_design(d, args.out / "design.json", source=f"design {args.plant.name}",
                       deployment=deployment, notes=notes, vertices=args.vertices)
    assert d.certificate is not None
    print(f"certificate: {'passed' if d.certificate.success else 'FAILED'} at "
          f"{d.certificate.n_pairs} {args.vertices} vertex pairs, gamma = {d.gamma:.6g}")
    print(f"wrote {path}")
    return 0
