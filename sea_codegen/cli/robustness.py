"""``sea-codegen robustness``: the largest model error a SEFF design tolerates in the
implemented loop, and that design (issue 14)."""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path
from typing import Any

from sea_codegen.cli.inputs import check_out_design
from sea_codegen.cli.options import (
    PROG,
    add_design_options,
    add_json,
    design_from_args,
    progress_printer,
    resolve,
    write_design,
)
from sea_codegen.cli.types import (
    parse_band,
    parse_resolution,
    parse_search_draws,
    parse_stiffness,
    parse_tolerance,
)
from sea_codegen.errors import CliError
from sea_codegen.kinds import LINEAR, ActuatorKind, unit_help
from sea_codegen.laws import SEFF_SPRING

FAMILY_NAMES = ("paper", "paper+noise", "paper+gains", "paper+noise+gains",
                "paper+gains+filter", "ramp+noise", "motor-disturbance+noise",
                "load-encoder+noise")
GENERATED = ("paper", "paper+noise", "paper+gains", "paper+noise+gains", "load-encoder+noise")
"""Families whose design a design file holds, ``--out`` (the paper's estimator model with the
design's Kalman gain, on the design's sensor set or, ``load-encoder+noise``, that set with a
load encoder; free gains in ``sea_design.h``); ``generate --design`` emits the C of the
paper's sensor set."""

EPILOG = f"""\
The controller (Kalman filter and gains) believes parameters within +-delta of the plant,
each of M_m, B_m, M_l, B_l, k independently; a design is robust at delta when at the 32
corners, the nominal point and random draws of that box the sampled loop is stable (every
mode decays at least half as fast as the target's load mode, as for tune) and passive
(Re I(jw) >= 0 up to Nyquist), and without error it renders k_des within 1 %. The command
searches the motor mode P, D (and, per --family, the estimator's noise specification or
two more gains) for the largest worst-case margin, climbs delta = 1, 2, 5, 10, 15, 20, 30,
40, 50 %, bisects to --resolution, and checks the answer at 200 fresh random draws.

families (docs/robustness.md has the measured delta of each), on the sensors of the
design's [estimator] (or --sensors; the paper's by default, docs/sensors.md):
  paper                    the paper's filter, P and D searched (the generated step)
  paper+noise              also its force_psd and motor_force_psd (the generated step)
  paper+gains              P, D and the gains on xdot_l and f_ext (the default; the
                           generated step, the design's K in sea_design.h)
  paper+noise+gains        both (slow)
  paper+gains+filter       paper+gains and a factor on every entry of the filter's gain
                           (the most general static filter gain; slow, analysis only)
  ramp+noise               first-order force model (analysis only)
  motor-disturbance+noise  extra motor-side disturbance state (analysis only)
  load-encoder+noise       the design's sensors and a load encoder, noise searched (a
                           sensor set: --out writes it into the design's [estimator])

examples:
  {PROG} robustness --params simulation --k-des 2k              # paper+gains
  {PROG} robustness --params simulation --k-des 2k --family paper
  {PROG} robustness --params experiment --k-des k --family paper+noise --json
  {PROG} robustness --params simulation --k-des k --out robust.toml
  {PROG} robustness --params simulation --k-des 2k --family paper \
      --sensors motor_encoder,load_accel,load_encoder
"""


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``robustness`` command."""
    p = sub.add_parser(
        "robustness", help="largest model error a stable, passive SEFF design tolerates",
        description="The largest relative error delta of the five parameters at which a "
        "SEFF design stays stable and passive in the implemented loop, and that design.",
        epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_design_options(p, params_default=None)
    p.add_argument("--k-des", metavar="K", type=parse_stiffness, required=True,
                   help=f"desired stiffness: {unit_help('stiffness')} or a multiple of k "
                   "(2k, 0.5k)")
    p.add_argument("--family", choices=FAMILY_NAMES, default="paper+gains",
                   help="design family searched (default: paper+gains, the best with the "
                   "paper's sensors; paper: P, D only)")
    p.add_argument("--draws", metavar="N", type=parse_search_draws, default=16,
                   help="random draws of the box in the search, besides the corners "
                   "(default 16; 0: the corners only)")
    p.add_argument("--resolution", metavar="PCT", type=parse_resolution, default=0.005,
                   help="resolution of delta (default 0.5%%)")
    p.add_argument("--band-tolerance", metavar="PCT", type=parse_tolerance, default=None,
                   help="also require the worst |I - I_t|/|I_t| over --band without model "
                   "error within PCT (default: only the stiffness within 1 %%)")
    p.add_argument("--band", metavar="LOW,HIGH", type=parse_band, default=(0.1, 10.0),
                   help="task band of --band-tolerance in Hz (default 0.1,10)")
    p.add_argument("--out", metavar="FILE.toml", type=Path, default=None,
                   help="write the design found (the families whose step is generated: "
                   f"{', '.join(GENERATED)}; an existing file only if sea-codegen wrote it)")
    add_json(p)
    p.set_defaults(handler=run)


def _fidelity(args: argparse.Namespace, Ts: float) -> Any:
    """The band requirement of ``--band`` / ``--band-tolerance`` (None without a
    tolerance), refused above Nyquist."""
    from sea_codegen.analysis.tuning.robust import BandFidelity

    nyquist = 0.5 / Ts
    if args.band[1] > nyquist:
        raise CliError(f"--band {args.band[0]:g},{args.band[1]:g}: the band must end at or "
                       f"below Nyquist, {nyquist:g} Hz")
    return (None if args.band_tolerance is None
            else BandFidelity(args.band_tolerance, args.band))


def run(args: argparse.Namespace) -> int:
    """Search and print the largest delta and its design: parse, call
    :func:`~sea_codegen.analysis.tuning.robust.largest_delta`, write, print."""
    from sea_codegen.analysis.tuning.robust import FAMILIES, largest_delta
    from sea_codegen.design import Controller

    design = design_from_args(args)
    u = design.sea.kind
    k_des = resolve(args.k_des, design.sea, "--k-des", u.stiffness)
    if args.out is not None:
        if args.family not in GENERATED:
            raise CliError(f"--out: the {args.family} family is analysis only (its step "
                           f"is not generated); use --family {' or '.join(GENERATED)}")
        check_out_design("--out", args.out)
    family = FAMILIES[args.family]
    progress = progress_printer(time.perf_counter(), quiet=args.json)
    fidelity = _fidelity(args, design.Ts)
    res = largest_delta(design.with_controller(Controller(SEFF_SPRING, k_des)), family,
                        resolution=args.resolution, draws=args.draws, progress=progress,
                        fidelity=fidelity)
    out = res.as_json_dict(design.sea)
    found = res.design(design)
    if args.out is not None and found is not None and res.result is not None:
        margins = [res.result.score.margin] + (
            [] if res.checked is None else [res.checked.margin])
        write_design(found, args.out, args, f"family {args.family}: largest uncertainty "
                     f"±{100 * res.delta:g} %, worst-case margin "
                     f"{min(margins):.4g} {u.damping}")
    if args.json:
        print(json.dumps(out))
        return 0 if res.result is not None else 2
    from sea_codegen.analysis.tuning.outcome import bench_clause

    bench = bench_clause(design.hardware, seff=True)  # the families are SEFF's
    if res.result is None:
        on = "" if not bench else f" on an actuator with {bench}"
        print(f"{PROG}: error: no {family.name} design renders k_des = {k_des:g} "
              f"{u.stiffness} stably and passively even without model error{on} (best "
              f"worst-case margin {res.failed.score.margin if res.failed else math.nan:.4g} "
              f"{u.damping})", file=sys.stderr)
        return 2
    if bench:
        print(f"actuator: {bench}")
    _print_text(out, args, design.sea.k, family.free_gains, fidelity is not None, u)
    return 0


def _print_text(out: dict[str, Any], args: argparse.Namespace, k: float, free_gains: bool,
                with_band: bool, u: ActuatorKind = LINEAR) -> None:
    """The text report of a found design (``out``: the JSON dict; ``k`` [N/m] the spring's
    stiffness), in the units of the actuator's kind ``u``."""
    delta, k_des = out["delta"], out["k_des"]
    print(f"{out['family']}, k_des = {k_des:g} {u.stiffness} ({k_des / k:.3g}k): largest "
          f"uncertainty ±{100 * delta:.3g} % (resolution {100 * args.resolution:g} %)"
          + ("; none tolerated: the design below holds without model error only"
             if delta == 0 else ""))
    print(f"design: P = {out['P']:.6g} {u.stiffness}, D = {out['D']:.6g} {u.damping} (motor "
          "mode "
          f"{out['f_motor_hz']:.4g} Hz, damping {out['zeta']:.3g}), force_psd = "
          f"{out['force_psd']:.4g}, motor_force_psd = {out['motor_force_psd']:.4g}"
          + ("" if not free_gains else
             u.words(f", f_ext gain x{out['force_factor']:.3g}, xdot_l gain "
                     f"{out['velocity_offset']:+.4g} {u.damping}")))
    where = ("without model error" if delta == 0 else
             f"over the corners {'only' if args.draws == 0 else f'and {args.draws} draws'} "
             f"on the search's grids, {out['checked_margin']:.4g} {u.damping} on dense "
             "grids at the corners and 200 fresh draws")
    print(f"worst-case margin min Re I = {out['margin']:.4g} {u.damping} {where}; "
          f"stiffness error {100 * out['stiffness_error']:.3g} %, largest spectral radius "
          f"{out['rho_max']:.5f}"
          + ("" if not with_band else
             f"; band error {100 * out['band_error']:.3g} % over {args.band[0]:g}-"
             f"{args.band[1]:g} Hz (tolerance {100 * args.band_tolerance:g} %)"))
    if "failed_at" in out:
        print(f"at ±{100 * out['failed_at']:.3g} % the best reaches "
              f"{out['failed_margin']:.4g} {u.damping}"
              + (" (unstable or too slow a mode)" if out["failed_margin"] < -1e3 else ""))
    if args.out is not None and delta > 0:
        print(f"design: {args.out}")
