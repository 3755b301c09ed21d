"""``sea-codegen tune``: SEFF P, D robust to parameter errors (stable and passive)."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from sea_codegen.cli.options import (
    PROG,
    STIFFNESS_HELP,
    add_design_options,
    add_json,
    design_from_args,
    parse_stiffness,
    parse_uncertainty,
    progress_printer,
    resolve,
)
from sea_codegen.errors import CliError

EPILOG = f"""\
Recommends the SEFF tuning P [N/m], D [N s/m] for k_des [N/m] that keeps the implemented
loop (1 kHz controller + Kalman filter on the continuous plant) stable and passive
(Re I(jw) >= 0 up to the Nyquist frequency) when the parameters the controller uses are
off by the given relative errors (every corner of the box and the nominal point are
checked). margin = the smallest Re I(jw) over box and frequency [N s/m]. An unreachable
request is answered with the reason (exit code 2), not with a bad recommendation.

examples:
  {PROG} tune --params simulation --k-des k --uncertainty 5%
  {PROG} tune --params my_sea.toml --k-des 2k --uncertainty k=10%,M_l=20% --json
  {PROG} tune --params simulation --k-des k --uncertainty 5% --plot region.png
  {PROG} tune --design my_design.toml --uncertainty 5% --out tuned.toml
"""


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``tune`` command."""
    p = sub.add_parser(
        "tune", help="recommend SEFF P, D robust to parameter errors (stable and passive)",
        description="Recommend the SEFF tuning P, D for a k_des and a parameter uncertainty.",
                       epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_design_options(p, params_default=None)
    p.add_argument("--k-des", metavar="K", type=parse_stiffness, default=None,
                   help=f"desired stiffness k_des > 0, {STIFFNESS_HELP}; overrides the "
                   "design's")
    p.add_argument("--uncertainty", metavar="U", type=parse_uncertainty, default={},
                   help="relative error of the controller's parameters: 20%% (all five) "
                   "or per parameter k=10%%,M_l=30%% (default: none)")
    p.add_argument("--plot", metavar="FILE.png", type=Path, default=None,
                   help="also draw the stable / passive region in the (P, D) plane")
    p.add_argument("--out", metavar="FILE.toml", type=Path, default=None,
                   help="write the tuned design (TOML) to this file")
    add_json(p)
    p.set_defaults(handler=run)


def _check_file(option: str, path: Path) -> None:
    folder = path.parent
    if not folder.is_dir():
        raise CliError(f"{option} {str(path)!r}: folder {str(folder)!r} does not exist; "
                       "create it or give another path")
    if path.is_dir():
        raise CliError(f"{option} {str(path)!r} is a folder; give a file")


def run(args: argparse.Namespace) -> int:
    """Tune and print the recommendation (exit 2 with the reason when none is passive)."""
    from sea_codegen.analysis.tuning import region_figure, tune
    from sea_codegen.numeric.design import Controller

    design = design_from_args(args)
    if args.k_des is not None:
        k_des = resolve(args.k_des, design.sea, "--k-des", "N/m")
        c = design.controller
        law = c.law if c is not None and c.is_seff else "seff-spring"
        design = design.with_controller(Controller(
            law=law, k_des=k_des, b_des=c.b_des if c is not None and law == "seff-voigt"
            else None))
    elif design.controller is None:
        raise CliError("give --k-des (e.g. 2k) or a design with a [controller] table")
    for option, path in (("--plot", args.plot), ("--out", args.out)):
        if path is not None:
            _check_file(option, path)
    start = time.perf_counter()
    progress = progress_printer(start, quiet=args.json)
    result = tune(design, args.uncertainty, progress=progress)
    if args.plot is not None:
        try:
            region_figure(design, args.uncertainty, args.plot, progress=progress)
        except OSError as exc:
            raise CliError(f"cannot write --plot {str(args.plot)!r}: {exc}") from None
    if args.out is not None and result.passive and result.design is not None:
        try:
            result.design.write(args.out)
        except OSError as exc:
            raise CliError(f"cannot write --out {str(args.out)!r}: {exc}") from None
    if args.json:
        print(json.dumps(result.as_json_dict()))
        return 0 if result.passive else 2
    if not result.passive:
        print(f"{PROG}: error: {result.reason}", file=sys.stderr)
        return 2
    k_des = result.k_des
    print(f"P = {result.P:.6g} N/m, D = {result.D:.6g} N s/m for k_des = {k_des:g} N/m "
          f"(motor mode {result.f_motor_hz:g} Hz, damping {result.zeta:g})")
    print(f"stable and passive over the box: margin min Re I = {result.margin:.4g} N s/m, "
          f"largest spectral radius {result.rho_max:.5f}")
    if args.plot is not None:
        print(f"region: {args.plot}")
    if args.out is not None:
        print(f"design: {args.out}")
    return 0
