"""``sea-codegen generate``: write the C of the 1 kHz steps of a design."""

from __future__ import annotations

import argparse
from pathlib import Path

from sea_codegen.cli.options import (
    PROG,
    add_design_options,
    check_out_folder,
    design_from_args,
    write_and_report,
)

EPILOG = f"""\
Generates, with CasADi, the C of the 1 kHz steps for the actuator, estimator and Ts of
--design or --params (baked in, SI units) and writes it to DIR (default: generated/):
the Kalman-filter + SEFF step (spring and Voigt) and the BIC / BIC-AF step, each in a
double and a float32 variant, each <name>.c/.h (CasADi) and <name>_api.c/.h
(init/reset/step/gains/run; arguments, units and array orders documented in the header).
A --design with a tuned controller also gets sea_design.h (its tuning, u_max and, for free
gains, SEA_DESIGN_K; firmware/build.sh then builds the example firmware with it). Ts is
the sample time in s (default 0.001). A file in DIR of those names that generate did not
write (no generator banner) is never replaced: the command refuses.

examples:
  {PROG} generate                                 # simulation preset into generated/
  {PROG} generate --params my_sea.toml --out firmware/sea --Ts 0.0005
  {PROG} generate --design examples/my_design.toml --out firmware/sea
"""


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``generate`` command."""
    p = sub.add_parser("generate", help="write the generated C of the KF + SEFF step to generated/",
                       description="Generate the C code of the Kalman-filter + SEFF and the "
                       "BIC steps.",
                       epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_design_options(p, params_default="simulation")
    p.add_argument("--out", metavar="DIR", type=Path, default=Path("generated"),
                   help="output folder (default: generated)")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Write the C of the design's steps."""
    from sea_codegen.codegen.emit import step_designs, write_generated

    check_out_folder(args.out)
    design = design_from_args(args)
    steps = step_designs(design)
    # the path as given: the banner's command then runs from where this one ran
    source = None if args.design is None else str(args.design)
    return write_and_report(
        args.out, lambda progress: write_generated(args.out, steps, progress, source=source,
                                                   design=design))

