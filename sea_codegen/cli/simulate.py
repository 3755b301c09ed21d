"""``sea-codegen simulate``: closed-loop simulation of one design; ``--table2`` reproduces
Table 2."""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from sea_codegen.cli.counts import parse_jobs
from sea_codegen.cli.inputs import (
    DEFAULT_AMPLITUDE,
    DEFAULT_DURATION,
    EXCITE_HELP,
    INPUT_HELP,
    InputSpec,
    check_out_file,
    check_plot_file,
    check_run,
    design_dict,
    excite_signal,
    force_signal,
    parse_amplitude,
    parse_duration,
    parse_excite,
    parse_input,
)
from sea_codegen.cli.motion import (
    DEFAULT_REF_AMPLITUDE,
    ENVIRONMENT_HELP,
    REF_CHIRP_DURATION,
    REFERENCE_HELP,
    check_reference_moves,
    parse_environment,
    parse_ref_amplitude,
    parse_reference,
    reference_trajectory,
)
from sea_codegen.cli.options import (
    PROG,
    add_controller_options,
    add_design_options,
    add_json,
    add_seed,
    controller_from_args,
    design_from_args,
    params_label,
    progress_printer,
)
from sea_codegen.errors import CliError

if TYPE_CHECKING:
    from sea_codegen.numeric.design import Design
    from sea_codegen.sim.run import SimResult
    from sea_codegen.sim.trajectory import Trajectory

EPILOG = f"""\
Closed-loop simulation (Sec. 6) with the generated C in the loop: plant (1) at 0.1 ms
sub-steps, the controller at the design's Ts (1 ms), 0.1 um encoders, accelerometer noise
0.006 m^2/s^4. It prints the rendered k [N/m], b [N s/m] and M [kg] identified by least
squares (-f_ext = k x_l + b xdot_l + M xddot_l, true states, whole run) with their % errors
against k_des, b_des (B_l for a pure spring) and M_l, whether the run is stable, the RMS
and peak motor force u [N], and the design used. Without P and D (options or the design's
[controller]) the default tuning picks them (sea_codegen.analysis.tuning.tuned_design).
An unstable loop, BIC above k and seff-voigt without b_des are refused (exit code 2).

--csv writes the traces at the controller ticks (header 't [s],f_ext [N],x_m [m],x_l [m],
xdot_l [m/s],u [N],x_m_enc [m],a_l [m/s^2],f_ext_hat [N]'; BIC / BIC-AF: x_l_enc [m]
instead of a_l, no f_ext_hat; docs/simulation.md).

--excite-u adds a known motor force to the controller's output (u logs the sum): the log of
an identification experiment for 'sea-codegen identify' (docs/identification.md), e.g.
--input none --excite-u multisine:5,0.5-50 --duration 20 (a free load, 5 N RMS).

--reference moves the virtual spring's equilibrium: the step gets x_lr and its derivatives
(r) and renders -f_ext = (M_l s + B_l) s X_l + Z(s) s (X_l - X_lr); k [and b for Voigt] are
then identified on x_l - x_lr, and the tracking error x_l - x_lr is printed. --environment
puts the load against a spring-damper to the ground (f_ext the contact force). Sec. 7:
--params experiment --reference chirp --environment 1000,5 (docs/simulation.md).

--sec7 re-runs Sec. 7: the experiment preset, the 3 mm 0.2-3 Hz reference chirp over 10 s,
the soft environment, BIC (up to k), BIC-AF and SEFF at 0.5k..2k, each with the default
tuning; it prints stability, passivity, the rendered k and the tracking error.

--table2 runs the paper's five cases instead (k_des = 0.5k, k, 2k; Voigt 0.5k,0.5Bl and
2k,2Bl) for BIC (k_des <= k), BIC-AF and SEFF over the 4 s chirp, each with the default
tuning, and prints the % errors next to the paper's Table 2 (a row with no stable tuning
on the actuator: n/a and the reason). Its 13 rows run in --jobs worker processes (default:
one per CPU; 1: all in this process; the table is the same).

examples:
  {PROG} simulate --design examples/my_design.toml
  {PROG} simulate --params simulation --law seff-spring --k-des 2k --json
  {PROG} simulate --law bic-af --k-des k --P 40000 --D 400 --input step --duration 2
  {PROG} simulate --law seff-voigt --k-des 0.5k --b-des 0.5Bl --input sine:2 --csv run.csv
  {PROG} simulate --design my_design.toml --input force.csv --plot run.png
  {PROG} simulate --params guess.toml --k-des k --input none \
      --excite-u multisine:5,0.5-50 --duration 20 --csv id.csv   # then: {PROG} identify
  {PROG} simulate --params experiment --k-des 2k --reference chirp --environment 1000,5
  {PROG} simulate --design my_design.toml --reference step --ref-amplitude 0.005 --plot s.png
  {PROG} simulate --sec7
  {PROG} simulate --table2
  {PROG} simulate --table2 --json --seed 3
  {PROG} simulate --table2 --bic-law eq9      # BIC as in eq. (9)
Negative values need '=': --P=-100.
"""

_SINGLE_OPTIONS = ("law", "k_des", "b_des", "P", "D", "input", "amplitude", "duration",
                   "excite_u", "reference", "ref_amplitude", "environment", "csv", "plot")
"""Options of a one-design run (refused with --table2)."""


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``simulate`` command."""
    p = sub.add_parser("simulate", help="closed-loop simulation of a design; --table2 "
                       "reproduces Table 2",
                       description="Simulate a design's controller (SEFF, BIC or BIC-AF) in "
                       "closed loop with the generated C, or the cases of Table 2.",
                       epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--table2", action="store_true",
                   help="run the five cases of the paper's Table 2 instead of one design")
    p.add_argument("--sec7", action="store_true",
                   help="re-run the experiments of Sec. 7 instead (experiment preset, 3 mm "
                   "0.2-3 Hz reference chirp over 10 s, soft environment 1000 N/m, 5 N s/m; "
                   "BIC, BIC-AF, SEFF at 0.5k-2k)")
    p.add_argument("--jobs", metavar="N", type=parse_jobs, default=None,
                   help="--table2: worker processes for its rows (default: one per CPU; at "
                   "most 13, one per row)")
    add_design_options(p, params_default="simulation")
    add_controller_options(p)
    p.add_argument("--input", metavar="chirp|step|sine:F_HZ|FILE.csv", type=parse_input,
                   default=None, help=INPUT_HELP)
    p.add_argument("--amplitude", metavar="N", type=parse_amplitude, default=None,
                   help="force amplitude [N] of the chirp, step or sine (default 5)")
    p.add_argument("--duration", metavar="S", type=parse_duration, default=None,
                   help="length of the run [s] (default 4)")
    p.add_argument("--excite-u", metavar="multisine:RMS,F0-F1|chirp:A,F0-F1",
                   type=parse_excite, default=None, help=EXCITE_HELP)
    p.add_argument("--reference", metavar="chirp|step|sine:F_HZ|FILE.csv",
                   type=parse_reference, default=None, help=REFERENCE_HELP)
    p.add_argument("--ref-amplitude", metavar="M", type=parse_ref_amplitude, default=None,
                   help="amplitude [m] of the reference chirp, step or sine (default 0.003)")
    p.add_argument("--environment", metavar="K_ENV,B_ENV", type=parse_environment,
                   default=None, help=ENVIRONMENT_HELP)
    add_seed(p)
    p.add_argument("--bic-law", choices=("ff_ref", "eq9", "ff_s"), default=None,
                   help="BIC law: f_ref fed forward (default; what Table 2 implies), "
                   "eq. (9) as printed, or f_s fed forward; overrides the design's")
    p.add_argument("--backend", choices=("c", "numpy"), default="c",
                   help="controller arithmetic: generated C (default) or NumPy")
    p.add_argument("--csv", metavar="FILE.csv", type=Path, default=None,
                   help="write the traces at the controller ticks to this CSV file")
    p.add_argument("--plot", metavar="FILE.png", type=Path, default=None,
                   help="draw the time traces and the force-displacement loop (PNG)")
    add_json(p)
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """``--table2``, ``--sec7``, or one design."""
    if args.table2 and args.sec7:
        raise CliError("--table2 and --sec7 are two different runs; give one")
    if args.jobs is not None and not args.table2:
        raise CliError("--jobs sets the worker processes of --table2; give --table2 or drop "
                       "--jobs")
    if args.sec7:
        given = [f"--{name.replace('_', '-')}" for name in _SINGLE_OPTIONS
                 if getattr(args, name) is not None]
        given += [f"--{name}" for name in ("design", "params", "Ts", "bic_law")
                  if getattr(args, name) is not None]
        if given:
            raise CliError(f"{', '.join(given).replace('_', '-')}: --sec7 runs its own "
                           "cases on the experiment preset at 1 kHz: drop them or --sec7")
        return run_sec7(args)
    if args.table2:
        given = [f"--{name.replace('_', '-')}" for name in _SINGLE_OPTIONS
                 if getattr(args, name) is not None]
        if given:
            raise CliError(f"{', '.join(given)}: option(s) of a one-design run; --table2 runs "
                           "its own cases over the Sec. 6 chirp: drop them or --table2")
        return run_table2(args)
    return run_one(args)


def run_table2(args: argparse.Namespace) -> int:
    """Run Table 2 and print it next to the paper's."""
    from sea_codegen.analysis.table2 import table2
    from sea_codegen.derive.tables import table2 as paper_table2
    from sea_codegen.params import SeaParams

    design = design_from_args(args)
    start = time.perf_counter()
    progress = progress_printer(start, quiet=args.json)
    rows, _ = table2(design, seed=args.seed, backend=args.backend,
                     bic_law=args.bic_law or "ff_ref", progress=progress, jobs=args.jobs)
    if args.json:
        print(json.dumps({"rows": [r.as_json_dict() for r in rows]}))
        return 0
    paper = paper_table2() if design.sea == SeaParams.preset("simulation") else {}
    print(f"{'case':11s} {'controller':10s} {'k err %':>8s} {'b err %':>8s} {'M err %':>8s}"
          f" {'u rms N':>8s} {'stable':>6s}   paper (k, b, M) %")
    for r in rows:
        ref = paper.get((r.case, r.controller))
        ref_txt = "" if ref is None else ", ".join(f"{v:.2f}" for v in ref)
        nums = (f"{r.k_err_pct:8.2f} {r.b_err_pct:8.2f} {r.M_err_pct:8.2f} {r.u_rms:8.3f}"
                if r.tuned else " ".join(f"{'n/a':>8s}" for _ in range(4)))
        print(f"{r.case:11s} {r.controller:10s} {nums} {'yes' if r.stable else 'no':>6s}   "
              f"{ref_txt}")
    untuned = [r for r in rows if not r.tuned]
    for r in untuned:
        print(f"{r.case} {r.controller}: not tunable, not simulated: {r.reason}")
    note = f", {len(untuned)} row(s) not tunable" if untuned else ""
    print(f"({len(rows) - len(untuned)} runs of 4 s in {time.perf_counter() - start:.1f} s"
          f"{note}; errors against k_des, the desired damping (B_l or b_des) and M_l)")
    return 0


def run_sec7(args: argparse.Namespace) -> int:
    """Re-run Sec. 7 (:func:`sea_codegen.analysis.experiments.sec7_table`) and print it."""
    import dataclasses

    from sea_codegen.analysis.experiments import sec7_table

    start = time.perf_counter()
    progress = progress_printer(start, quiet=args.json)
    rows = sec7_table(seed=args.seed, backend=args.backend, progress=progress)
    if args.json:
        print(json.dumps({"rows": [{k: (None if isinstance(v, float) and not math.isfinite(v)
                                        else v) for k, v in dataclasses.asdict(r).items()}
                                   for r in rows]}))
        return 0
    print(f"{'k_des':>6s} {'controller':10s} {'stable':>6s} {'passive':>7s} "
          f"{'min Re I':>9s} {'k err %':>8s} {'track mm':>9s} {'ideal mm':>9s} "
          f"{'u rms N':>8s} {'du rms N':>8s}")
    for r in rows:
        print(f"{r.k_multiple:5.3g}k {r.controller:10s} {'yes' if r.stable else 'no':>6s} "
              f"{'yes' if r.passive else 'no':>7s} {r.re_min:9.3g} {r.k_err_pct:8.2f} "
              f"{1e3 * r.tracking_rms:9.4f} {1e3 * r.tracking_target:9.4f} {r.u_rms:8.3f} "
              f"{r.du_rms:8.4f}")
    print(f"({len(rows)} runs of 10 s in {time.perf_counter() - start:.1f} s; k identified "
          "on x_l - x_lr; track = RMS of x_l - x_lr, ideal = the same for the desired "
          "spring rendered exactly; min Re I [N s/m] of the free port up to Nyquist)")
    return 0


# ---------------------------------------------------------------------------------------
# One design
# ---------------------------------------------------------------------------------------
def _pct(value: float, target: float) -> float | None:
    if target == 0 or not math.isfinite(value):
        return None
    return 100.0 * (value - target) / target


def _finite(value: float) -> float | None:
    return value if math.isfinite(value) else None


def run_one(args: argparse.Namespace) -> int:
    """Simulate the design of the command line and print what it rendered."""
    from sea_codegen.sim.loop import spectral_radius
    from sea_codegen.sim.run import Scenario, simulate

    design = design_from_args(args)
    ctrl, source = controller_from_args(args, design, usage="; or --table2")
    design = design.with_controller(ctrl)
    ref_spec = args.reference
    if ref_spec is None and args.ref_amplitude is not None:
        raise CliError("--ref-amplitude needs --reference (chirp, step or sine)")
    spec = args.input if args.input is not None else InputSpec(
        "chirp" if ref_spec is None else "none")
    amplitude = args.amplitude
    force = force_signal(spec, amplitude)
    duration = (args.duration if args.duration is not None
                else REF_CHIRP_DURATION if ref_spec is not None and ref_spec.kind == "chirp"
                else DEFAULT_DURATION)
    check_run(spec, duration, design.Ts, force, args.excite_u, reference=ref_spec is not None)
    reference = (None if ref_spec is None
                 else reference_trajectory(ref_spec, args.ref_amplitude, duration, design.Ts))
    if reference is not None:
        check_reference_moves(reference, duration, design.Ts, force)
    check_out_file("--csv", args.csv)
    check_plot_file(args.plot)
    start = time.perf_counter()
    progress = progress_printer(start, quiet=args.json)
    if source is None:
        from sea_codegen.analysis.tuning import tuned_design

        progress(f"simulate: default tuning of {ctrl.law}, k_des = {ctrl.k_des:g} N/m")
        design = tuned_design(design)
        tuning = "default"
    else:
        tuning = source
    rho = spectral_radius(design)
    if not rho < 1.0:
        c = design.require_controller()
        raise CliError(f"the loop of {c.law} with k_des = {c.k_des:g} N/m, P = {c.P:g} N/m, "
                       f"D = {c.D:g} N s/m is unstable (spectral radius {rho:.4g} >= 1); "
                       "change P, D, or drop them for the default tuning")
    progress(f"simulate: {duration:g} s, backend {args.backend}")
    excite = (None if args.excite_u is None
              else excite_signal(args.excite_u, duration, args.seed))
    res = simulate(design, Scenario(duration=duration, force=force, seed=args.seed,
                                    motor_force=excite, reference=reference,
                                    environment=args.environment), args.backend)
    report = _report(design, res, tuning, spec, amplitude, duration, args, reference)
    if args.csv is not None:
        from sea_codegen.analysis.traces import write_traces_csv

        try:
            write_traces_csv(args.csv, res, design)
        except OSError as exc:
            raise CliError(f"cannot write --csv {str(args.csv)!r}: {exc}") from None
    if args.plot is not None:
        from sea_codegen.analysis.traces import traces_figure

        ident = report["identified"]
        what = ("none applied (contact)" if spec.kind == "none" and args.environment
                is not None else spec.describe(duration))
        sub = f"input: {what}, {_amp_text(spec, amplitude)}{duration:g} s"
        if reference is not None:
            sub += f"; reference: {reference.description}"
        if ident["k"] is not None:
            sub += f"; identified k = {ident['k']:.6g} N/m"
        try:
            traces_figure(res, design, args.plot, subtitle=sub)
        except OSError as exc:
            raise CliError(f"cannot write --plot {str(args.plot)!r}: {exc}") from None
    if args.json:
        print(json.dumps(report))
    else:
        print(format_report(report, params_label(args)))
    return 0


def _amp_text(spec: InputSpec, amplitude: float | None) -> str:
    if spec.kind in ("csv", "none"):
        return ""
    return f"{DEFAULT_AMPLITUDE if amplitude is None else amplitude:g} N, "


def _report(design: Design, res: SimResult, tuning: str, spec: InputSpec,
            amplitude: float | None, duration: float, args: argparse.Namespace,
            reference: Trajectory | None = None) -> dict[str, Any]:
    from sea_codegen.sim.run import identify, tracking_error

    c = design.require_controller()
    p = design.sea
    assert c.P is not None and c.D is not None
    b_target = p.B_l if c.b_des is None else c.b_des
    target = {"k": c.k_des, "b": b_target, "M": p.M_l}
    stable = res.stable
    # a free load with no applied force carries no force: nothing to identify
    loaded = bool(np.any(res.f_ext[np.isfinite(res.f_ext)] != 0.0))
    if stable and loaded:
        ident = identify(res, relative_damping=c.law == "seff-voigt")
        identified: dict[str, float | None] = {"k": ident.k, "b": ident.b, "M": ident.M}
        errors = {name: _pct(getattr(ident, name), target[name]) for name in target}
    else:
        identified = {name: None for name in target}
        errors = {name: None for name in target}
    u = res.u[np.isfinite(res.u)]
    bic = not c.is_seff
    tracking = None
    if reference is not None:
        tr = tracking_error(res)
        tracking = {"rms": _finite(tr.rms), "peak": _finite(tr.peak),
                    "reference_rms": _finite(tr.reference_rms)}
    env = args.environment
    return {
        "law": c.law, "controller": c.kind, "k_des": c.k_des, "b_des": c.b_des,
        "P": c.P, "D": c.D,
        "Lambda_P": c.P / p.k if bic else None, "Lambda_D": c.D / p.k if bic else None,
        "tuning": tuning,
        "input": {**spec.as_json_dict(),
                  "amplitude": None if spec.kind in ("csv", "none") else (
                      DEFAULT_AMPLITUDE if amplitude is None else amplitude),
                  "duration": duration, "seed": args.seed, "backend": args.backend},
        "excite_u": None if args.excite_u is None else args.excite_u.as_json_dict(),
        "reference": None if reference is None else {
            "signal": reference.kind, "description": reference.description,
            "amplitude": None if reference.kind == "samples" else (
                args.ref_amplitude if args.ref_amplitude is not None else DEFAULT_REF_AMPLITUDE)},
        "environment": None if env is None else {"k_env": env.k_env, "b_env": env.b_env},
        "tracking": tracking,
        "stable": stable, "ticks": len(res.t),
        "identified": identified, "target": target, "error_pct": errors,
        "u_rms": _finite(float(np.sqrt(np.mean(u**2)))) if u.size else None,
        "u_peak": _finite(float(np.max(np.abs(u)))) if u.size else None,
        # ticks the step's output sat at the design's u_max (None: no limit, or an
        # excitation added to u hides it)
        "u_at_limit_ticks": (int(np.sum(np.abs(u) >= c.u_max * (1 - 1e-7)))
                             if math.isfinite(c.u_max) and args.excite_u is None else None),
        "design": design_dict(design),
        "csv": None if args.csv is None else str(args.csv),
        "plot": None if args.plot is None else str(args.plot),
    }


_TUNING_TEXT = {"options": "from --P/--D", "design": "from the design file",
                "default": "default tuning (sea_codegen.analysis.tuning.tuned_design)"}


def format_report(r: dict[str, Any], source: str = "") -> str:
    """The text ``simulate`` prints for one design (``r`` is its ``--json`` object)."""
    d = r["design"]
    b_des = "none (pure spring)" if r["b_des"] is None else f"{r['b_des']:.6g} N s/m"
    lines = [
        f"design:   {r['law']} ({r['controller']}), k_des = {r['k_des']:.6g} N/m, "
        f"b_des = {b_des}" + (f"  [{source}]" if source else ""),
        f"tuning:   P = {r['P']:.6g} N/m, D = {r['D']:.6g} N s/m, "
        f"{_TUNING_TEXT[r['tuning']]}",
    ]
    if r["Lambda_P"] is not None:
        lines.append(f"          Lambda_P = P/k = {r['Lambda_P']:.6g}, "
                     f"Lambda_D = D/k = {r['Lambda_D']:.6g} s")
    ctrl = d["controller"] or {}
    if ctrl.get("force_gain", 1.0) != 1.0 or ctrl.get("velocity_gain", 0.0) != 0.0:
        lines.append(f"          free gains: f_ext gain x{ctrl['force_gain']:.4g}, xdot_l gain "
                     f"{ctrl['velocity_gain']:+.4g} N s/m (not (15)'s)")
    sea = ", ".join(f"{k} = {v:g}" for k, v in d["sea"].items())
    lines.append(f"actuator: {sea} (SI), Ts = {d['Ts']:g} s")
    inp = r["input"]
    amp = "" if inp["amplitude"] is None else f", amplitude {inp['amplitude']:g} N"
    what = InputSpec(inp["signal"], inp["freq_hz"],
                     None if inp["file"] is None else Path(inp["file"])
                     ).describe(inp["duration"])
    if inp["signal"] == "none" and r.get("environment") is not None:
        what = "none applied (the contact's only)"
    lines.append(f"input:    f_ext = {what}{amp}, {inp['duration']:g} s ({r['ticks']} ticks), "
                 f"seed {inp['seed']}, backend {inp['backend']}")
    ex = r.get("excite_u")
    if ex is not None:
        lines.append(f"excite:   u += {ex['signal']} {ex['amplitude']:g} N"
                     f"{' RMS' if ex['signal'] == 'multisine' else ''}, "
                     f"{ex['f0_hz']:g}-{ex['f1_hz']:g} Hz (logged in u)")
    ref = r.get("reference")
    if ref is not None:
        lines.append(f"reference: x_lr = {ref['description']}")
    env = r.get("environment")
    if env is not None:
        lines.append(f"contact:  spring-damper to the ground, k_env = {env['k_env']:g} N/m, "
                     f"b_env = {env['b_env']:g} N s/m (f_ext = the contact force)")
    verdict = ("stable" if r["stable"] else
               "UNSTABLE or out of range (a tick failed or |x_l| >= 1 m)")
    lines.append(f"run:      {verdict}")
    lines.append("")
    lines.append(f"  {'':11s} {'identified':>12s} {'target':>12s} {'error':>10s}")
    for name, unit in (("k", "N/m"), ("b", "N s/m"), ("M", "kg")):
        value, err = r["identified"][name], r["error_pct"][name]
        v_txt = "-" if value is None else f"{value:.6g}"
        e_txt = ("n/a" if not r["stable"] or r["target"][name] == 0 else "-") \
            if err is None else f"{err:+.2f} %"
        lines.append(f"  {name} [{unit}]".ljust(13) + f" {v_txt:>12s} "
                     f"{r['target'][name]:>12.6g} {e_txt:>10s}")
    lines.append("")
    rms = "-" if r["u_rms"] is None else f"{r['u_rms']:.4g}"
    peak = "-" if r["u_peak"] is None else f"{r['u_peak']:.4g}"
    at_limit = r.get("u_at_limit_ticks")
    limit = "" if at_limit is None else (
        f"; at the limit u_max = {r['design']['controller']['u_max']:g} N in {at_limit} of "
        f"{r['ticks']} ticks" + (" (the rendered impedance is not the linear loop's)"
                                 if at_limit else ""))
    lines.append(f"u [N]:    rms {rms}, peak {peak}{limit}")
    tr = r.get("tracking")
    if tr is not None and tr["rms"] is not None:
        share = (f" ({100 * tr['rms'] / tr['reference_rms']:.3g} % of the reference's rms)"
                 if tr["reference_rms"] else "")
        lines.append(f"tracking: x_l - x_lr rms {1e3 * tr['rms']:.4g} mm, peak "
                     f"{1e3 * tr['peak']:.4g} mm{share}")
    for key, label in (("csv", "traces:   "), ("plot", "figure:   ")):
        if r[key] is not None:
            lines.append(f"{label}{r[key]}")
    if r["stable"] and r["identified"]["k"] is None:
        lines.append("(no external force over the run: nothing to identify; add "
                     "--environment or --input)")
    elif ref is None:
        lines.append("(least squares -f_ext = k x_l + b xdot_l + M xddot_l over the run)")
    else:
        rel = "(xdot_l - xdot_lr)" if r["law"] == "seff-voigt" else "xdot_l"
        lines.append(f"(least squares -f_ext = k (x_l - x_lr) + b {rel} + M xddot_l over "
                     "the run)")
    return "\n".join(lines)
