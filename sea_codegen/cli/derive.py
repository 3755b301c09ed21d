"""``sea-codegen derive``: write the SymPy derivations to derivations/."""

from __future__ import annotations

import argparse
from pathlib import Path

from sea_codegen.cli.options import PROG, write_and_report

EPILOG = f"""\
Derives every result of the paper with SymPy from the equations of motion and writes them
to DIR (default: derivations/): Markdown + LaTeX, and JSON of the expressions. Parameters
are symbols there (M_m, M_l in kg; B_m, B_l in N s/m; k, k_des, P in N/m; D, b_des in
N s/m). Progress goes to stderr; the written files and the elapsed time to stdout.

example:
  {PROG} derive --out derivations
"""


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``derive`` command."""
    p = sub.add_parser("derive", help="write the SymPy derivations to derivations/",
                       description="Run the SymPy derivations and write them to a folder.",
                       epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", metavar="DIR", type=Path, default=Path("derivations"),
                   help="output folder (default: derivations)")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Write ``derivations/``."""
    from sea_codegen.errata.writer import write_derivations

    return write_and_report(args.out, lambda progress: write_derivations(args.out, progress))
