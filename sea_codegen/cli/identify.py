"""``sea-codegen identify``: the five parameters of the two-mass model (1) from the log of an
excitation experiment (:mod:`sea_codegen.analysis.identify`)."""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
import tomllib
from pathlib import Path
from typing import Any

from sea_codegen.cli.inputs import check_out_file, check_plot_file
from sea_codegen.cli.options import PROG, add_json, progress_printer
from sea_codegen.cli.types import (
    parse_delay,
    parse_estimate,
    parse_force_bandwidth,
    parse_holdout,
    parse_log_columns,
    parse_real,
)
from sea_codegen.errors import CliError
from sea_codegen.kinds import kind_named
from sea_codegen.sensors import STANDARD_GRAVITY, AccelMount

EPILOG = f"""\
The log (CSV, a header line naming the columns, one row per sample, SI units;
docs/identification.md):
  required  t [s, uniform], u [N, the motor force applied], x_m [m, motor encoder],
            and one or more load-side sensors (the sensor set, docs/sensors.md):
            a_l [m/s^2, load accelerometer], x_l [m, load encoder],
            tau_s [N, spring torque/force sensor, k (x_m - x_l)]
  optional  f_ext [N, load cell; absent or 0: a free load],
            a_r [m/s^2, support accelerometer: a_l - a_r is fitted]
A rotary joint's log (--kind rotary, or found from its header) has t [s], u [N m, the
torque at the joint], theta_m [rad], alpha_l [rad/s^2] or a_t [m/s^2, an accelerometer on
the link at --accel-radius, its gravity term removed at the logged angle] and optionally
theta_l [rad], omega_l [rad/s, a gyroscope], tau_ext [N m], alpha_r [rad/s^2]; the
estimates are then J_m, b_m, J_l, b_l, k.
A log of 'sea-codegen simulate --csv' is read as it is (x_m_enc, not the true x_m).
Any excitation in which u is logged works, in open loop or under a stabilising controller;
recommended: a free load and a random motor force over 0.5-50 Hz (5 N RMS, 20 s) added to a
gentle stabilising loop. On the rig that is your loop, logged; simulated, --plant is the
actuator to be found (without it the log is of guess.toml itself, the controller's model):
  {PROG} simulate --params guess.toml --k-des k --input none --excite-u multisine:5,0.5-50 \\
      --duration 20 --plant true.toml --csv id.csv

Method: output-error fit of the sampled model (1) to x_m and the load-side sensors logged,
over the first 75 % of the log (scipy.optimize.least_squares, initial guess from Welch
spectra), the last 25 % held out. The delay from a sample to the logged u acting is fitted
with the five parameters (--delay gives it instead); --estimate force_bandwidth,coulomb_m
fits the drive's force loop and the motor's Coulomb friction too (docs/hardware.md). It
prints each estimate with its standard error and 95 % interval, the fit of each output
(VAF and normalised RMS error, fitted and held out), and refuses (exit code 2) a log that
cannot identify the actuator, or that the model does not fit, saying why with the
residuals' evidence; usable problems are warnings.

examples:
  {PROG} identify --log id.csv
  {PROG} identify --log id.csv --out identified.toml --plot fit.png
  {PROG} identify --log rig.csv --columns u=motor_force,x_m=enc0,a_l=acc1 --json
  {PROG} identify --log rig.csv --estimate coulomb_m --out identified.toml
  {PROG} identify --log rig.csv --delay 0.25ms --estimate force_bandwidth
  {PROG} tune --design identified.toml --k-des 2k --out my_design.toml
"""


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``identify`` command."""
    p = sub.add_parser("identify", help="identify M_m, B_m, M_l, B_l, k from the log of an "
                       "excitation experiment",
                       description="Estimate the five parameters of the two-mass model (1) "
                       "with standard errors, and the bench's delay (on request its force loop "
                       "and motor friction), from a log of u, x_m and a_l, x_l or tau_s; --out "
                       "writes them as a design file ([sea], [hardware]) every other command "
                       "takes.",
                       epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--log", metavar="FILE.csv", type=Path, required=True,
                   help="the log: a CSV file with a header line (see below)")
    p.add_argument("--columns", metavar="QUANTITY=HEADER,...", type=parse_log_columns,
                   default=None,
                   help="read quantities from other header names, e.g. "
                   "u=motor_force,x_m=enc0,a_l=acc1 (quantities: t, u, x_m, a_l, x_l, tau_s, "
                   "xdot_l, a_t, f_ext, a_r)")
    p.add_argument("--kind", choices=("linear", "rotary"), default=None,
                   help="the actuator's kind, whose names and units the log uses (default: "
                   "rotary when the header has theta_m and alpha_l, a_t or omega_l, else "
                   "linear)")
    p.add_argument("--accel-radius", metavar="R", type=parse_real, default=None,
                   help="a rotary joint's accelerometer on the link: its radius [m] from the "
                   "axis, its axis tangential; the log's a_t [m/s^2] is read (docs/sensors.md)")
    p.add_argument("--gravity-angle", metavar="RAD", type=parse_real, default=0.0,
                   help="with --accel-radius: the link angle [rad] at which gravity lies "
                   "along the accelerometer's axis (the link horizontal; default 0)")
    p.add_argument("--accel-gravity", metavar="G", type=parse_real, default=STANDARD_GRAVITY,
                   help="with --accel-radius: g [m/s^2] (0: a joint whose axis is vertical; "
                   f"default {STANDARD_GRAVITY:g})")
    p.add_argument("--holdout", metavar="FRACTION", type=parse_holdout, default=None,
                   help="the fraction of the log, at its end, kept out of the fit to judge "
                   "it (default 0.25)")
    p.add_argument("--delay", metavar="T", type=parse_delay, default=None,
                   help="the delay from a sample to the logged u acting, if measured on the "
                   "bench (s, ms, us or a fraction of Ts: 0.25ms, 0.5Ts): not fitted then "
                   "(default: fitted)")
    p.add_argument("--force-bandwidth", metavar="HZ", type=parse_force_bandwidth,
                   default=None, help="a known first-order force (current) loop of the drive "
                   "in Hz (1000, 1kHz): not fitted then (default: an ideal force source, or "
                   "--estimate force_bandwidth)")
    p.add_argument("--estimate", metavar="NAME,...", type=parse_estimate, default=(),
                   help="fit these too: force_bandwidth (the drive's first-order force loop; "
                   "it needs a band well above the spring, or --delay, to be told from a "
                   "delay), coulomb_m (Coulomb friction on the motor)")
    p.add_argument("--out", metavar="FILE.toml", type=Path, default=None,
                   help="write the estimates as a design file: [sea], and with the bench's "
                   "delay, force loop or friction [hardware] and [sampling] (--design FILE; "
                   "--params FILE reads [sea] only); an existing file holding more (a design "
                   "with a controller, ...) is never replaced")
    p.add_argument("--plot", metavar="FILE.png", type=Path, default=None,
                   help="draw the measured against the fitted frequency responses u -> x_m "
                   "and u -> a_l (x_l, tau_s without it) (magnitude and phase)")
    add_json(p)
    p.set_defaults(handler=run)


WRITES = frozenset({"sea", "sampling", "hardware"})
"""The tables identify's ``--out`` holds."""


def _check_replaceable(path: Path | None) -> None:
    """Refuse an existing ``--out`` that holds more than the tables identify writes
    (:data:`WRITES`; a design's controller, estimator, ...) or is not TOML: identify would
    lose the rest. A file of those alone (an earlier identification) is replaced."""
    import tomllib

    if path is None or not path.is_file():
        return
    try:
        tables = set(tomllib.loads(path.read_text(encoding="utf-8")))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        raise CliError(f"--out {str(path)!r} exists and is not an actuator file (TOML with "
                       "[sea]); identify would replace it: give another path") from None
    extra = sorted(tables - WRITES)
    if extra:
        held = ", ".join(f"[{t}]" for t in extra)
        raise CliError(f"--out {str(path)!r} holds a design ({held}) that identify's file "
                       "([sea], [hardware]) would replace: give another path (then "
                       "`sea-codegen tune --design NEW.toml ...`), or remove that file first")


def run(args: argparse.Namespace) -> int:
    """Identify, print, write."""
    from sea_codegen.analysis.identify.actuator import HOLDOUT, identify_log
    from sea_codegen.analysis.identify.log import read_log

    check_out_file("--out", args.out)
    _check_replaceable(args.out)
    check_plot_file(args.plot)
    start = time.perf_counter()
    progress = progress_printer(start, quiet=args.json)
    accel = None if args.accel_radius is None else AccelMount(
        args.accel_radius, args.accel_gravity, args.gravity_angle)
    log = read_log(args.log, args.columns,
                   None if args.kind is None else kind_named(args.kind), accel)
    if args.force_bandwidth is not None and "force_bandwidth" in args.estimate:
        raise CliError("--force-bandwidth gives the force loop and --estimate "
                       "force_bandwidth fits it: give one of the two")
    delay = None if args.delay is None else args.delay.value * (
        log.Ts if args.delay.per == "Ts" else 1.0)
    result = identify_log(log, HOLDOUT if args.holdout is None else args.holdout, progress,
                          delay=delay, force_bandwidth=args.force_bandwidth,
                          estimate=args.estimate)
    for w in result.warnings:
        print(f"{PROG}: warning: {w}", file=sys.stderr)
    if args.out is not None:
        result.hardware()  # a delay the tools cannot take is refused before writing
        try:
            result.write(args.out)
        except OSError as exc:
            raise CliError(f"cannot write --out {str(args.out)!r}: {exc}") from None
    if args.plot is not None:
        from sea_codegen.analysis.identify.figure import fit_figure

        try:
            fit_figure(log, result, args.plot)
        except OSError as exc:
            raise CliError(f"cannot write --plot {str(args.plot)!r}: {exc}") from None
    report = result.as_json_dict()
    report["out"] = None if args.out is None else str(args.out)
    report["plot"] = None if args.plot is None else str(args.plot)
    if args.json:
        print(json.dumps(report))
    else:
        print(format_report(report, time.perf_counter() - start,
                            written=tuple(tomllib.loads(result.to_toml()))))
    return 0


def format_report(r: dict[str, Any], seconds: float | None = None,
                  written: tuple[str, ...] = ("sea", "sampling", "hardware")) -> str:
    """The text ``identify`` prints (``r`` is its ``--json`` object), in the units of the
    actuator's kind (``r["kind"]``, linear without); ``written``: the tables of the
    ``--out`` file (``[sea]`` alone for an ideal bench)."""
    k = kind_named(r.get("kind", "linear"))
    nm = k.name_of
    fit = r["fit"]
    cols = ", ".join(q if v == q else f"{q} <- {v}" for q, v in r["columns"].items())
    lines = [f"log:      {r['log']}: {fit['fit_samples'] + fit['holdout_samples']} samples at "
             f"Ts = {r['Ts']:g} s ({fit['fit_samples']} fitted, {fit['holdout_samples']} held "
             "out)", f"columns:  {cols}"]
    lines += [f"          {n}" for n in r["notes"]]
    lo, hi = r["band_hz"]
    lines.append(f"band:     {lo:.3g}-{hi:.3g} Hz ({nm('x_m')} and {nm('a_l')} coherent with "
                 "the inputs)")
    lines.append("")
    pad, wide = (14, 5) if k.linear else (19, 7)
    lines.append(f"  {'':{pad}s} {'estimate':>12s} {'std err':>10s}   {'95 % interval':<27s}"
                 f" {'initial':>9s}")
    for field, unit in k.units.items():
        name = nm(field)
        a, b = r["interval95"][name]
        lines.append(f"  {name:{wide}s} [{unit}]".ljust(pad + 2)
                     + f" {r['params'][name]:12.6g} "
                     f"{r['stderr'][name]:10.3g}   {f'{a:.6g} .. {b:.6g}':<27s} "
                     f"{r['initial'][name]:9.4g}")
    for name, e in r.get("hardware", {}).items():
        a, b, v, s = (math.inf if q is None else q
                      for q in (*e["interval95"], e["estimate"], e["stderr"]))
        label = "force_bw" if name == "force_bandwidth" else name
        lines.append(f"  {label:{wide}s} [{e['unit']}]".ljust(pad + 2)
                     + f" {v:12.6g} {s:10.3g}   {f'{a:.6g} .. {b:.6g}':<27s}".rstrip())
    for name, v in r.get("given", {}).items():
        unit = "s" if name == "delay" else "Hz"
        lines.append(f"  {name} = {v:.6g} {unit} given (not fitted)")
    lines.append("")
    lines.append(f"  {'output':{pad}s} {'noise':>10s} {'VAF fit':>9s} {'held out':>9s}"
                 f" {'NRMSE fit':>10s} {'held out':>9s}")
    for name in (nm("x_m"), nm("a_l"), nm("x_l")):
        o = fit.get(name)
        if o is None:
            continue
        lines.append(f"  {name:{wide}s} [{o['unit']}]".ljust(pad + 2) + f" {o['noise']:10.3g} "
                     f"{o['vaf_fit']:8.4f}% {o['vaf_holdout']:8.4f}% "
                     f"{o['nrmse_fit']:9.4f}% {o['nrmse_holdout']:8.4f}%")
    nuisance = ", ".join(f"{k} = {v:.4g}" for k, v in r["nuisance"].items())
    lines.append(f"nuisance: {nuisance} (fitted along: constant motor {k.force_word} "
                 f"[{k.force}], offsets)")
    if r["out"] is not None:
        if "hardware" in written:
            lines.append(f"wrote:    {r['out']} (--design {r['out']} for tune, simulate, "
                         f"robustness, generate: its [sea] and [hardware]; --params reads "
                         "[sea] only)")
        else:  # an ideal bench: [sea] alone
            lines.append(f"wrote:    {r['out']} (--params {r['out']} for tune, gains, "
                         "simulate, generate: its [sea]; no [hardware]: the fitted bench is "
                         "the ideal actuator)")
    if r["plot"] is not None:
        lines.append(f"figure:   {r['plot']}")
    done = "" if seconds is None else f" in {seconds:.1f} s"
    n_warn = len(r.get("warnings", []))
    warned = "" if not n_warn else f"; {n_warn} warning{'s' if n_warn > 1 else ''} on stderr"
    bench = ", ".join(r.get("hardware", {}))
    also = f" with {bench}" if bench else ""
    lines.append(f"(output-error fit of model (1){also}{done}; ± = 1.96 std err{warned})")
    return "\n".join(lines)
