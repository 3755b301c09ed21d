"""Command-line interface ``sea-codegen``: one module per command.

Commands
--------
``derive``         write the SymPy derivations and errata to ``derivations/``
``report``         render ``derivations/`` into one offline HTML (MathML) file
``gains``          print the SEFF gains ``K`` of ``u = -K @ x_e`` for a design
``generate``       write the C of the 1 kHz steps of a design (``generated/``)
``simulate``       closed-loop simulation; ``--table2`` reproduces Table 2
``reproduce``      Table 2, Fig. 4 and the rendered impedance into ``results/``
``tune``           SEFF P, D that stay stable and passive over a box of model errors
``passive-limit``  the largest k_des each controller renders passively at 1 kHz
``robustness``     the largest model error a stable, passive SEFF design tolerates
``model-errors``   the Sec. 5 conditions against the numerical truth
``identify``       M_m, B_m, M_l, B_l, k with standard errors from an excitation log

Every stage that works on an actuator takes ``--design FILE`` (TOML, see
:mod:`sea_codegen.design`) or builds the design from its options, the options
overriding the file. Every error caused by the user's input (a bad number, a bad file,
gains that give an unstable loop, ...) is reported as one line ``sea-codegen: error: ...``
on stderr with exit code 2; no traceback.
"""

from __future__ import annotations

import argparse
import gc
import os
import sys
from collections.abc import Callable, Sequence

from sea_codegen.cli import (
    derive,
    gains,
    generate,
    identify,
    impedance,
    model_errors,
    passive_limit,
    report,
    reproduce,
    robustness,
    simulate,
    tune,
)
from sea_codegen.cli.options import PROG, Parser, UsageError, package_version
from sea_codegen.errors import SeaCodegenError

COMMANDS = (derive, report, gains, generate, simulate, reproduce, tune, robustness,
            passive_limit, model_errors, identify, impedance)
"""The command modules, in the order of ``--help``."""

_MAIN_EPILOG = f"""\
units: SI throughout - masses kg, damping N s/m, stiffness N/m, forces N.

examples:
  {PROG} derive                     # write derivations/ (Markdown, LaTeX, JSON)
  {PROG} generate                   # write generated/ (C of the KF + SEFF step)
  {PROG} simulate --table2          # reproduce Table 2 with the generated C in the loop
  {PROG} tune --params simulation --k-des k --uncertainty 5%
  {PROG} robustness --params simulation --k-des 2k   # largest model error tolerated
  {PROG} model-errors               # the Sec. 5 conditions against the numerical truth
  {PROG} reproduce --out results    # Table 2 (Markdown, JSON) + Fig. 4 + impedance Bode
  {PROG} report                     # derivations/ as one offline HTML (MathML) file
  {PROG} gains --params simulation --k-des 2k --P 4000 --D 60
  {PROG} gains --params experiment --k-des 0.5k --b-des 0.5Bl --P 4000 --D 60 --json
  {PROG} identify --log id.csv --out identified.toml   # [sea] from an excitation log
  {PROG} impedance --design my_design.toml --plot bode.png   # I(jw) vs target, Re I

Run '{PROG} COMMAND --help' for the options of a command.
"""


class _Version(argparse.Action):
    """``--version``: looked up only when asked for (the first importlib.metadata lookup
    takes about 40 ms, a fifth of ``--help``)."""

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace,
                 values: object, option_string: str | None = None) -> None:
        print(f"{PROG} {package_version()}")
        parser.exit()


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of ``sea-codegen`` (a new one on every call)."""
    parser = Parser(
        prog=PROG,
        description="Derive, check and generate embeddable C for SEFF impedance control "
        "of series elastic actuators.",
        epilog=_MAIN_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action=_Version, nargs=0,
                        help="print the installed version and exit")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    for command in COMMANDS:
        command.register(sub)
    return parser


def _fail(message: str) -> int:
    print(f"{PROG}: error: {message}", file=sys.stderr)
    return 2


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``sea-codegen`` with ``argv`` (default: ``sys.argv[1:]``).

    Parameters
    ----------
    argv : sequence of str, optional
        Command-line arguments without the program name.

    Returns
    -------
    int
        Exit code: 0 on success (and for ``--help``), 2 on bad input.
    """
    parser = build_parser()
    words = list(sys.argv[1:] if argv is None else argv)
    try:
        args = parser.parse_args(words)
    except UsageError as exc:
        message = str(exc)
        if "expected one argument" in message:
            message += " (write a negative value with '=', e.g. --P=-100)"
        prog = exc.prog
        commands = next(a.choices for a in parser._actions
                        if isinstance(a, argparse._SubParsersAction))
        if prog == PROG and words and words[0] in commands:  # an option the command lacks
            prog = f"{PROG} {words[0]}"
        return _fail(f"{message}; see '{prog} --help'")
    except SystemExit as exc:  # --help, --version
        return exc.code if isinstance(exc.code, int) else 0
    args.argv = words  # the provenance of --out files
    handler: Callable[[argparse.Namespace], int] | None = getattr(args, "handler", None)
    if handler is None:
        return _fail("choose a command: derive or report for the derivations; gains or "
                     "generate for a design's gains and C; simulate or reproduce for the "
                     "Sec. 6 simulations; tune, passive-limit or model-errors for robustness; "
                     "impedance for a design's rendered impedance; identify for an "
                     f"actuator's parameters from its logs; see '{PROG} --help'")
    try:
        return handler(args)
    except SeaCodegenError as exc:
        return _fail(" ".join(str(exc).split()))


def run() -> None:
    """The ``sea-codegen`` console script (and ``python -m sea_codegen.cli``): :func:`main`
    on ``sys.argv``, then exit with its code.

    The heap is frozen (:func:`gc.freeze`) before the interpreter shuts down: the garbage
    collections of the shutdown would otherwise walk every object a command leaves
    behind, about 0.2 s after ``simulate --table2`` (measured; 0.05 s frozen). Frozen
    objects are still freed, and exit handlers still run. A closed stdout (the reader of a
    pipe gone, as ``| head`` does) ends the command quietly with exit code 1.
    """
    try:
        code = main()
        sys.stdout.flush()
    except BrokenPipeError:  # `sea-codegen ... | head`: the reader left; no traceback
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        code = 1
    gc.freeze()
    sys.exit(code)


__all__ = ["build_parser", "main", "run"]
