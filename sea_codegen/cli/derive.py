"""``sea-codegen derive``: write the SymPy derivations to derivations/."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path

from sea_codegen.cli.inputs import check_out_file
from sea_codegen.cli.options import PROG, write_and_report

EPILOG = f"""\
Derives every result of the paper with SymPy from the equations of motion and writes them
to DIR (default: derivations/): Markdown + LaTeX, and JSON of the expressions. Parameters
are symbols there (M_m, M_l in kg; B_m, B_l in N s/m; k, k_des, P in N/m; D, b_des in
N s/m). Progress goes to stderr; the written files and the elapsed time to stdout.
Sections 4-6 (KF-SEFF, model errors, noise sensitivity) and their cross-checks run in a
second process, alongside the rest (about 10 s in all on 2 quiet cores).

--formulas PATH also writes the SEFF gain formulas (15)/(17) as a Python module (the
committed sea_codegen/derive/seff_formulas.py that the tuner imports; `make derive` passes
it), from the derivation this run made.

example:
  {PROG} derive --out derivations
  {PROG} derive --out derivations --formulas sea_codegen/derive/seff_formulas.py
"""


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``derive`` command."""
    p = sub.add_parser("derive", help="write the SymPy derivations to derivations/",
                       description="Run the SymPy derivations and write them to a folder.",
                       epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", metavar="DIR", type=Path, default=Path("derivations"),
                   help="output folder (default: derivations)")
    p.add_argument("--formulas", metavar="PATH", type=Path, default=None,
                   help="also write the SEFF gain module (15)/(17) to PATH")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Write ``derivations/``."""
    from sea_codegen.errata.writer import write_derivations

    check_out_file("--formulas", args.formulas)

    def write(progress: Callable[[str], None]) -> list[Path]:
        written = write_derivations(args.out, progress)
        if args.formulas is not None:
            from sea_codegen.derive import formulas

            progress("derive: the SEFF gain module (15)/(17)")
            written.append(formulas.write_module(args.formulas))
        return written

    return write_and_report(args.out, write)
