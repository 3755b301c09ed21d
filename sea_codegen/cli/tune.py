"""``sea-codegen tune``: P, D for the impedance the user asked for (fidelity), stable and
passive over a box of model errors."""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

from sea_codegen.cli.inputs import check_out_design, check_plot_file
from sea_codegen.cli.options import (
    PROG,
    add_controller_options,
    add_design_options,
    add_json,
    controller_from_args,
    design_from_args,
    hardware_options,
    progress_printer,
    write_design,
)
from sea_codegen.cli.types import (
    parse_band,
    parse_budget,
    parse_radius,
    parse_tolerance,
    parse_uncertainty,
)
from sea_codegen.errors import CliError
from sea_codegen.kinds import unit_help

if TYPE_CHECKING:
    from collections.abc import Callable

    from sea_codegen.analysis.passivity import LoadDamping
    from sea_codegen.analysis.tuning import TuneResult
    from sea_codegen.analysis.tuning.fallback import Fallback
    from sea_codegen.design import Design

EPILOG = f"""\
Tunes P [N/m], D [N s/m] so that the implemented loop (the controller at Ts with its
Kalman filter or derivative filters, on the continuous plant) renders the impedance asked
for: it minimises the worst relative error |I - I_target| / |I_target| of the rendered
impedance against I_target = M_l s + b + k_des/s (b = b_des, or B_l for a spring) over the
task band (--band, default 0.1-10 Hz) and over the box of model errors (--uncertainty:
every corner and the nominal point), subject to
  stability   every mode decays at least half as fast as the target's load mode
              (M_l s^2 + b s + k_des, sampled) over the box;
  passivity   Re I(jw) >= 0 [N s/m] up to the Nyquist frequency over the box
              (on by default; --no-passive drops it, and the output says so);
  margin      the same with every gain scaled by 1.25 and by 1/1.25 (gain margin);
  noise       optional budgets: the RMS motor force from the sensor noises
              <= --u-noise-max N, the load's noise-driven jitter <= --x-noise-max m.
The search (a coarse grid, then bounded Nelder-Mead) covers the motor
mode M_m s^2 + (B_m + D) s + (k + P) from 1 Hz to 0.3/Ts and damping 0.1-10 (and, with
--tune-force-psd, the estimator's force_psd over 1e-3..1e3 of the design's); an answer on
a search bound is reported. An unreachable request is answered with the reason after
'error:' (exit code 2), not with a bad recommendation. --out writes the tuned design
(actuator, controller, the estimator specification it assumes, Ts) as TOML.

examples:
  {PROG} tune --params simulation --k-des 2k
  {PROG} tune --params my_sea.toml --k-des k --uncertainty 5% --out my_design.toml
  {PROG} tune --design my_design.toml --uncertainty k=10%,M_l=20% --json
  {PROG} tune --params simulation --k-des 0.5k --b-des 0.5Bl --band 0.5,5 --plot region.png
"""

ROBUST_BAND_TOLERANCE = 0.1
"""Default ``--band-tolerance`` of the free-gains fallback: 10 % over the task band (the
library's :data:`sea_codegen.analysis.tuning.fallback.BAND_TOLERANCE`, written here for
the help text without importing the analysis)."""


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``tune`` command."""
    p = sub.add_parser(
        "tune", help="P, D rendering the asked impedance, stable and passive over errors",
        description="Tune P, D for the fidelity of the rendered impedance (k_des, b_des), "
        "stable and passive over a box of parameter errors.",
        epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_design_options(p, params_default=None)
    add_controller_options(p, tuning=False)
    p.add_argument("--uncertainty", metavar="U", type=parse_uncertainty, default={},
                   help="relative error of the controller's parameters: 20%% (all five) "
                   "or per parameter k=10%%,M_l=30%% (default: none)")
    p.add_argument("--band", metavar="LOW,HIGH", type=parse_band, default=(0.1, 10.0),
                   help="task band of the objective in Hz (default 0.1,10)")
    p.add_argument("--no-passive", dest="passive", action="store_false",
                   help="do not require passivity (Re I >= 0 up to Nyquist)")
    p.add_argument("--u-noise-max", metavar="N", type=parse_budget, default=None,
                   help="budget of the RMS motor force (torque) from the sensor noises "
                   f"[{unit_help('force')}]")
    p.add_argument("--x-noise-max", metavar="M", type=parse_budget, default=None,
                   help="limit of the load's noise-driven jitter, RMS position "
                   f"[{unit_help('position')}]")
    p.add_argument("--rho-max", metavar="R", type=parse_radius, default=None,
                   help="largest spectral radius accepted, in (0, 1) (default: every mode "
                   "decays at least half as fast as the target's own load mode)")
    p.add_argument("--tune-force-psd", action="store_true",
                   help="also search the estimator's force_psd (SEFF)")
    p.add_argument("--no-robust", dest="robust", action="store_false",
                   help="when no P, D holds over a uniform --uncertainty, do not search "
                   "the free gains of `sea-codegen robustness --family paper+gains`")
    p.add_argument("--band-tolerance", metavar="PCT", type=parse_tolerance, default=None,
                   help="largest worst |I - I_t|/|I_t| over --band without model error that "
                   "the free-gains fallback may render (default "
                   f"{100 * ROBUST_BAND_TOLERANCE:g}%%; the search buys robustness with "
                   "rendered damping)")
    p.add_argument("--plot", metavar="FILE.png", type=Path, default=None,
                   help="also draw the search region (PNG) with the design returned marked "
                   "(the free-gains fallback's too, labelled: its law is not in the plane)")
    p.add_argument("--out", metavar="FILE.toml", type=Path, default=None,
                   help="write the tuned design (TOML) to this file (an existing one only if "
                   "sea-codegen wrote it: a file of yours is never replaced)")
    add_json(p)
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Tune and print the recommendation (exit 2 with the reason when refused)."""
    from sea_codegen.analysis.tuning import NoiseBudget, TuneOptions, tune_request

    if args.band_tolerance is not None and not args.robust:
        raise CliError("--band-tolerance holds the free-gains fallback, which --no-robust "
                       "turns off: drop one of them")
    tolerance_given = args.band_tolerance is not None
    tolerance = ROBUST_BAND_TOLERANCE if args.band_tolerance is None else args.band_tolerance
    design = design_from_args(args)
    ctrl, _ = controller_from_args(args, design, note_bic_above_k=False, retunes=True)
    design = design.with_controller(ctrl)
    check_plot_file(args.plot)
    check_out_design("--out", args.out)
    start = time.perf_counter()
    progress = progress_printer(start, quiet=args.json)
    options = TuneOptions(passive=args.passive, tune_force_psd=args.tune_force_psd,
                          rho_max=args.rho_max, progress=progress)
    answer = tune_request(design, args.uncertainty, args.band,
                          NoiseBudget(args.u_noise_max, args.x_noise_max), options,
                          robust=args.robust, band_tolerance=tolerance)
    result, found = answer.result, answer.fallback
    if found is None:
        _draw(args, result, answer.design, None, progress)
        if args.out is not None and result.accepted:
            write_design(result.design, args.out, args,
                         f"objective {100 * result.objective:.4g} % over "
                         f"{result.band_hz[0]:g}-{result.band_hz[1]:g} Hz, margin min Re I "
                         f"{result.margin:.4g} {design.sea.kind.damping}, spectral radius "
                         f"{result.rho_max:.7f}")
        return _report(args, result, tolerance_given)
    note = None if found.best is None else (
        f"free-gains fallback, {100 * found.band_error:.3g} % without model error")
    _draw(args, result, found.best, note, progress)
    return _report_fallback(args, result, found)


def _draw(args: argparse.Namespace, result: TuneResult, returned: Design | None,
          note: str | None, progress: Callable[[str], None]) -> None:
    """``--plot``: the search region with the design the command returns marked."""
    from sea_codegen.analysis.tuning.region import region_figure

    if args.plot is None:
        return
    try:
        region_figure(result, args.plot, args.uncertainty, progress=progress,
                      returned=returned, note=note)
    except OSError as exc:
        raise CliError(f"cannot write --plot {str(args.plot)!r}: {exc}") from None


def _files(args: argparse.Namespace) -> None:
    """The closing ``figure:`` and ``design:`` lines (what was written)."""
    if args.plot is not None:
        print(f"figure: {args.plot}")
    if args.out is not None:
        print(f"design: {args.out}")


def _report(args: argparse.Namespace, result: TuneResult, tolerance_given: bool) -> int:
    """Print the P, D tuner's answer (or its refusal); return the exit code."""
    if args.json:
        out = result.as_json_dict()
        if result.accepted and result.passive:
            out["load_damping"] = _budget_json(_budget(result.design))
        print(json.dumps(out))
        return 0 if result.accepted else 2
    if not result.accepted:
        if args.plot is not None:
            print(f"figure: {args.plot}")
        print(f"{PROG}: error: {result.reason}", file=sys.stderr)
        return 2
    c = result.design.require_controller()
    budget = _budget(result.design) if result.passive else None
    u = c.actuator
    _print_bench(result.design)
    print(f"P = {result.P:.6g} {u.stiffness}, D = {result.D:.6g} {u.damping} for {c.law}, "
          f"k_des = {result.k_des:g} {u.stiffness}"
          + ("" if c.b_des is None else f", b_des = {c.b_des:g} {u.damping}")
          + f" (motor mode {result.f_motor_hz:.4g} Hz, damping {result.zeta:.3g})"
          + _needs(budget))
    boxed = any(v > 0 for v in args.uncertainty.values())
    box = "" if not boxed else (
        f" over the box ({100 * result.nominal_objective:.3g} % without model error)")
    print(f"objective: worst |I - I_target|/|I_target| = {100 * result.objective:.3g} % "
          f"(at {result.objective_hz:.4g} Hz) over {result.band_hz[0]:g}-"
          f"{result.band_hz[1]:g} Hz{box}")
    # the radius with the digits that tell it from its limit (a design on the limit shows it)
    rho = f"largest spectral radius {result.rho_max:.7f} (limit {result.rho_limit:.7f})"
    where = "over the box" if boxed else "without model error (--uncertainty: over a box)"
    if result.passivity_required:
        print(f"stable and passive {where}: margin min Re I = {result.margin:.4g} "
              f"{u.damping} (at {result.margin_hz:.4g} Hz), {rho}")
    else:
        state = "passive" if result.passive else "NOT passive"
        print(f"stable {where}, passivity not required (--no-passive): {state}, min Re I "
              f"= {result.margin:.4g} {u.damping} (at {result.margin_hz:.4g} Hz), {rho}")
    budget_u = ("" if result.u_noise_max is None
                else f" (budget {result.u_noise_max:g} {u.force})")
    budget_x = ("" if result.x_noise_max is None
                else f" (limit {result.x_noise_max:g} {u.position})")
    sensors = result.design.estimator.sensors
    on = "" if sensors.is_paper or not c.is_seff else f" ({sensors.label})"
    print(f"sensor noise{on}: u RMS {result.u_noise:.3g} {u.force}{budget_u}, load jitter "
          f"{result.x_noise:.3g} {u.position} RMS{budget_x}; gain margin "
          f"{result.gain_margin:g}")
    if budget is not None:
        print(budget.sentence())
    if result.force_psd is not None and args.tune_force_psd:
        print(f"estimator: force_psd = {result.force_psd:.4g}")
    if result.on_boundary:
        print(f"note: the answer is on the search boundary ({', '.join(result.on_boundary)})")
    if tolerance_given:
        print("note: --band-tolerance not used: it holds the free-gains fallback, which runs "
              "only when no P, D tuning holds")
    _files(args)
    return 0


def _print_bench(design: Design) -> None:
    """The line ``actuator: a delay of 0.3 ms the step predicts over`` of a design whose
    bench is not the ideal actuator (none for it), as robustness and passive-limit begin:
    the tuning is for that bench (docs/hardware.md)."""
    from sea_codegen.analysis.tuning.outcome import bench_clause

    c = design.require_controller()
    bench = bench_clause(design.hardware, c.is_seff)
    if bench:
        print(f"actuator: {bench}")


def _report_fallback(args: argparse.Namespace, result: TuneResult, found: Fallback) -> int:
    """Print (and with --out write) the free-gains design, or the refusal; the exit code."""
    from sea_codegen.analysis.tuning.fallback import CHECK_DRAWS, FAMILY

    r, best = found.r, found.best
    if best is None:
        where = (f"--design {args.design}" if args.design is not None
                 else f"--params {args.params}") + hardware_options(args)
        message = found.refusal(result.reason, PROG, where)
        if args.json:
            out = result.as_json_dict()
            out.update(reason=message, robust_family=FAMILY,
                       robust_margin=r.score.margin)
            print(json.dumps(out))
        else:
            if args.plot is not None:
                print(f"figure: {args.plot}")
            print(f"{PROG}: error: {message}", file=sys.stderr)
        return 2
    c, cand = best.require_controller(), r.candidate
    u = c.actuator
    P, D, delta = float(c.P or 0.0), float(c.D or 0.0), found.delta
    if args.out is not None:
        write_design(best, args.out, args, u.words(
            "free gains on xdot_l and f_ext (robustness family paper+gains), worst-case "
            f"margin {found.margin:.4g} {u.damping}, objective {100 * found.box_error:.4g} % "
            "over the box"))
    budget = _budget(best)
    if args.json:
        print(json.dumps(found.as_json_dict() | {"load_damping": _budget_json(budget)}))
        return 0
    _print_bench(best)
    print(f"P = {P:.6g} {u.stiffness}, D = {D:.6g} {u.damping}, force_gain = "
          f"{cand.force_factor:.4g}, velocity_gain = {cand.velocity_offset:.4g} {u.damping} "
          f"for seff-spring, k_des = {c.k_des:g} {u.stiffness} (motor mode "
          f"{cand.f_motor_hz:.4g} Hz, damping {cand.zeta:.3g})" + _needs(budget))
    print(u.words(
        f"no P, D alone holds over ±{100 * delta:g} %; with the gains on xdot_l and f_ext "
        f"free (family paper+gains of sea-codegen robustness): stable and passive at "
        f"{found.n_pts} points of the box, margin min Re I = {found.margin:.4g} {u.damping}, "
        f"largest spectral radius {r.score.rho:.5f}; stiffness without error within "
        f"{100 * r.score.stiffness_error:.2g} %; "
        f"{found.fresh.margin:.4g} {u.damping} at the corners and {CHECK_DRAWS} fresh draws"))
    print(f"fidelity: worst |I - I_t|/|I_t| = {100 * found.box_error:.3g} % over the box, "
          f"{100 * found.band_error:.3g} % without error, over "
          f"{args.band[0]:g}-{args.band[1]:g} Hz (the latter held to --band-tolerance "
          f"{100 * found.band_tolerance:g} %; the P, D tuning of the first stage renders "
          f"{100 * result.nominal_objective:.3g} % without model error: robustness is bought "
          "with rendered damping; check the band you need, e.g. sea-codegen simulate "
          "--design FILE)")
    print(budget.sentence())
    _files(args)
    return 0


def _budget(design: Design) -> LoadDamping:
    from sea_codegen.analysis.passivity import load_damping_budget

    return load_damping_budget(design)


def _needs(budget: LoadDamping | None) -> str:
    """What the first line says of a design whose passivity needs the load's damping."""
    if budget is None or not budget.needed:
        return ""
    u = budget.units
    return (f"; passive only with the load's damping {u.name_of('B_l')} = {budget.B_l:.4g} "
            f"{u.damping} (load damping: below)")


def _budget_json(budget: LoadDamping) -> dict[str, Any]:
    def num(v: float) -> float | None:
        return v if math.isfinite(v) else None

    return {"B_l": budget.B_l, "margin": num(budget.margin),
            "margin_half": num(budget.margin_half), "margin_zero": num(budget.margin_zero),
            "needs_B_l": budget.needed}
