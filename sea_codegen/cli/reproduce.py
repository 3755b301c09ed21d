"""``sea-codegen reproduce``: Table 2, Fig. 4 and the rendered impedance into results/.

The same thing as :mod:`sea_codegen.analysis.reproduce` one level up: the command that
writes what that module makes.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from sea_codegen.cli.options import (
    PROG,
    add_design_options,
    add_seed,
    design_from_args,
    write_and_report,
)
from sea_codegen.cli.types import parse_jobs
from sea_codegen.errors import CliError

EPILOG = f"""\
Runs Table 2 as 'simulate --table2' for the design's actuator, estimator and Ts (default:
the simulation preset; generated C in the loop, each case with the default tuning; 13 runs
of 4 s) and writes into DIR (default: results/):
  table2.md            our % errors of k [N/m], b [N s/m], M [kg] (next to the paper's
                       for the simulation preset)
  table2.json          the same JSON as 'simulate --table2 --json'
  fig4_ellipsoids.png  Fig. 4: f_ext [N] against x_l [mm] per case, desired k dashed
  bode_impedance.png   impedance |I| [dB re 1 N s/m] and phase [deg] of the sampled loop
                       vs the target M_l s + b + k_des/s, 0.1 Hz to Nyquist (1/(2 Ts))
Deterministic for a given --seed (accelerometer noise). Progress goes to stderr.

examples:
  {PROG} reproduce
  {PROG} reproduce --out results --seed 3
  {PROG} reproduce --design examples/my_design.toml --out results/my_sea
"""


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``reproduce`` command."""
    p = sub.add_parser(
        "reproduce", help="write Table 2, Fig. 4 and the rendered impedance to results/",
        description="Reproduce Sec. 6: Table 2 (Markdown, JSON) and the figures.",
                       epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_design_options(p, params_default="simulation")
    p.add_argument("--out", metavar="DIR", type=Path, default=Path("results"),
                   help="output folder (default: results)")
    add_seed(p)
    p.add_argument("--jobs", metavar="N", type=parse_jobs, default=None,
                   help="worker processes for Table 2's rows (default: one per CPU)")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Run Table 2 and write the files."""
    from sea_codegen.analysis.reproduce import foreign_files, write_reproduction

    design = design_from_args(args)
    foreign = foreign_files(args.out) if args.out.is_dir() else []
    if foreign:
        raise CliError(f"--out {str(args.out)!r} holds {foreign[0].name}, which reproduce did "
                       "not write and would replace: move it, or give another folder")
    return write_and_report(
        args.out, lambda progress: write_reproduction(args.out, seed=args.seed, design=design,
                                                      progress=progress, jobs=args.jobs))
