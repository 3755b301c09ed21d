"""``sea-codegen derive``: write the SymPy derivations to derivations/."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path

from sea_codegen.cli.options import PROG, write_and_report
from sea_codegen.errors import CliError

EPILOG = f"""\
Derives every result of the paper with SymPy from the equations of motion and writes them
to DIR (default: derivations/): Markdown + LaTeX, and JSON of the expressions. Parameters
are symbols there (M_m, M_l in kg; B_m, B_l in N s/m; k, k_des, P in N/m; D, b_des in
N s/m). Progress goes to stderr; the written files and the elapsed time to stdout.
Sections 4-6 (KF-SEFF, model errors, noise sensitivity) and their cross-checks run in a
second process, alongside the rest and the formula modules of --formulas (about 10 s in
all on 2 quiet cores).

--formulas DIR also writes the derived formulas the numeric code evaluates as Python
modules into the subpackage gen/ of the package folder DIR, from the derivation this run
made: gen/model_formulas.py (the model's matrices), gen/seff_formulas.py (the SEFF gains
(15)/(17)) and gen/law_formulas.py (reference gains, BIC / BIC-AF gains, target
impedance). They are committed in sea_codegen/gen/, so that simulating and tuning run
without SymPy; `make derive` passes --formulas sea_codegen.

example:
  {PROG} derive --out derivations
  {PROG} derive --out derivations --formulas sea_codegen
"""


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``derive`` command."""
    p = sub.add_parser("derive", help="write the SymPy derivations to derivations/",
                       description="Run the SymPy derivations and write them to a folder.",
                       epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", metavar="DIR", type=Path, default=Path("derivations"),
                   help="output folder (default: derivations)")
    p.add_argument("--formulas", metavar="DIR", type=Path, default=None,
                   help="also write the generated formula modules into the package folder "
                   "DIR (gen/model_formulas.py, gen/seff_formulas.py, gen/law_formulas.py)")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Write ``derivations/``."""
    from sea_codegen.errata.writer import write_derivations

    if args.formulas is not None and not (args.formulas / "gen").is_dir():
        raise CliError(f"--formulas {str(args.formulas)!r}: not a package folder (no "
                       "gen/ in it); give the sea_codegen source folder")

    def write(progress: Callable[[str], None]) -> list[Path]:
        if args.formulas is None:
            return write_derivations(args.out, progress)
        package = args.formulas

        def modules() -> list[Path]:  # from this process's derivation, while the second
            from sea_codegen.derive import formulas  # process derives Sections 4-6

            progress("derive: the generated formula modules")
            return formulas.write_modules(package)

        return write_derivations(args.out, progress, meanwhile=modules)

    return write_and_report(args.out, write)
