"""``sea-codegen model-errors``: the Sec. 5 conditions against the numerical truth."""

from __future__ import annotations

import argparse

from sea_codegen.cli.options import PROG, add_seed
from sea_codegen.cli.types import MAX_DRAWS, MIN_DRAWS, parse_draws

EPILOG = f"""\
Checks the model-error conditions of Sec. 5 ((21)-(25) as printed, and the derived full
Routh-Hurwitz and positive-real conditions) against the numerical truth (eigenvalues,
Re I(jw) on a dense grid) on random draws of the Delta factors, P, D, k_des and the
actuator parameters, and prints how often each agrees, with counterexamples. Each draw:
every Table-1 parameter and every Delta within a factor 2, k_des in 0.1k-4k [N/m],
P in [-k, 5k] [N/m], D in [0, 150] N s/m.

example:
  {PROG} model-errors --draws 10000 --seed 0
"""


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``model-errors`` command."""
    p = sub.add_parser(
        "model-errors", help="check the Sec. 5 conditions against the numerical truth",
        description="Check the model-error conditions of Sec. 5 on random draws.",
                       epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--draws", type=parse_draws, default=10_000, metavar="N",
                   help=f"number of random draws, {MIN_DRAWS} to {MAX_DRAWS} (default 10000)")
    add_seed(p, "the random draws")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Print the agreement table."""
    from sea_codegen.analysis.modelerr import check_conditions, format_report

    reports, summary = check_conditions(args.draws, seed=args.seed)
    print(format_report(reports, summary))
    return 0
