"""``sea-codegen report``: derivations/ as one offline HTML (MathML) file."""

from __future__ import annotations

import argparse
from pathlib import Path

from sea_codegen.cli.options import PROG

EPILOG = f"""\
Renders DIR/derivations.md and DIR/errata.md (written by 'derive'; symbols in SI units:
masses kg, damping N s/m, stiffness N/m, forces N) into one HTML file that works offline:
every $$...$$ and $...$ formula becomes MathML (shown natively by browsers, no script, no
network). A formula that cannot be converted stays as LaTeX code; the counts are printed.

examples:
  {PROG} report                                   # build/derivations.html
  {PROG} report --derivations derivations --out /tmp/derivations.html
"""


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``report`` command."""
    p = sub.add_parser(
        "report", help="render derivations/ (Markdown + LaTeX) into one offline HTML file",
        description="Render derivations.md and errata.md into one self-contained HTML file.",
                       epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--derivations", metavar="DIR", type=Path, default=Path("derivations"),
                   help="folder written by 'derive' (default: derivations)")
    p.add_argument("--out", metavar="FILE.html", type=Path,
                   default=Path("build/derivations.html"),
                   help="output file (default: build/derivations.html)")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Write the HTML file."""
    from sea_codegen.errata.html import write_report

    result = write_report(args.derivations, args.out)
    print(args.out)
    print(f"{result.converted} formula(s) converted to MathML, {result.failed} kept as LaTeX "
          "code (not convertible)")
    return 0
