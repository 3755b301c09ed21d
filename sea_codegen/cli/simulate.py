"""``sea-codegen simulate``: closed-loop simulation of one design; ``--table2`` reproduces
Table 2."""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from sea_codegen.cli.inputs import (
    DEFAULT_AMPLITUDE,
    DEFAULT_DURATION,
    EXCITE_HELP,
    INPUT_HELP,
    InputSpec,
    check_out_log,
    check_plot_file,
    check_run,
    excite_signal,
    force_signal,
)
from sea_codegen.cli.motion import (
    ENVIRONMENT_HELP,
    REF_CHIRP_DURATION,
    REFERENCE_HELP,
    check_reference_moves,
    reference_trajectory,
)
from sea_codegen.cli.options import (
    PARAMS_METAVAR,
    PROG,
    add_controller_options,
    add_design_options,
    add_json,
    add_seed,
    controller_from_args,
    design_from_args,
    params_label,
    progress_printer,
    warn_sea_only,
)
from sea_codegen.cli.simreport import (
    format_report,
    friction_report,
    report_kind,
    simulation_report,
)
from sea_codegen.cli.types import (
    parse_amplitude,
    parse_duration,
    parse_environment,
    parse_excite,
    parse_input,
    parse_jobs,
    parse_ref_amplitude,
    parse_reference,
)
from sea_codegen.errors import CliError, ParameterError
from sea_codegen.kinds import unit_help

if TYPE_CHECKING:
    from collections.abc import Callable

    import numpy as np
    import numpy.typing as npt

    from sea_codegen.design import Design
    from sea_codegen.params import SeaParams
    from sea_codegen.sim.run import SimResult
    from sea_codegen.sim.trajectory import Trajectory

    Array = npt.NDArray[np.float64]

EPILOG = f"""\
Closed-loop simulation (Sec. 6) with the generated C in the loop: plant (1) at 0.1 ms
sub-steps, the controller at the design's Ts (1 ms), 0.1 um encoders, accelerometer noise
0.006 m^2/s^4. It prints the rendered k [N/m], b [N s/m] and M [kg] identified by least
squares (-f_ext = k x_l + b xdot_l + M xddot_l, true states, whole run) with their % errors
against k_des, b_des (B_l for a pure spring) and M_l, whether the run is stable, the RMS
and peak motor force u [N], and the design used. Without P and D (options or the design's
[controller]) the default tuning picks them (sea_codegen.analysis.tuning.tuned_design).
An unstable loop, BIC above k and seff-voigt without b_des are refused (exit code 2).
A rotary joint ([sea] kind = "rotary") is reported in its own names and units: k
[N m/rad], b [N m s/rad], J [kg m^2], tau_ext [N m], theta_l [rad].

--csv writes the traces at the controller ticks (header 't [s],f_ext [N],x_m [m],x_l [m],
xdot_l [m/s],u [N],x_m_enc [m],a_l [m/s^2],f_ext_hat [N]'; BIC / BIC-AF: x_l_enc [m]
instead of a_l, no f_ext_hat; docs/simulation.md).

--excite-u adds a known motor force to the controller's output (u logs the sum): the log of
an identification experiment for 'sea-codegen identify' (docs/identification.md), e.g.
--input none --excite-u multisine:5,0.5-50 --duration 20 (a free load, 5 N RMS), with
--plant the actuator to be identified (without it the log only gives back --params).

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
  {PROG} simulate --params guess.toml --k-des k --input none --plant true.toml \\
      --excite-u multisine:5,0.5-50 --duration 20 --csv id.csv   # then: {PROG} identify
  {PROG} simulate --design my_design.toml --plant true.toml   # on another actuator
  {PROG} simulate --params experiment --k-des 2k --reference chirp --environment 1000,5
  {PROG} simulate --design my_design.toml --reference step --ref-amplitude 0.005 --plot s.png
  {PROG} simulate --sec7
  {PROG} simulate --table2
  {PROG} simulate --table2 --json --seed 3
  {PROG} simulate --table2 --bic-law eq9      # BIC as in eq. (9)
Negative values need '=': --P=-100.
"""

_SINGLE_OPTIONS = ("law", "k_des", "b_des", "P", "D", "u_max", "plant", "input", "amplitude",
                   "duration", "excite_u", "reference", "ref_amplitude", "environment", "csv",
                   "plot")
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
    p.add_argument("--compare", action="store_true",
                   help="BIC (k_des <= k), BIC-AF and SEFF at the design's own target "
                   "(--k-des, --b-des or its [controller]), each tuned by the default tuning, "
                   "in Table 2's columns")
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
                   help=f"force (torque) amplitude [{unit_help('force')}] of the chirp, "
                   "step or sine (default 5)")
    p.add_argument("--duration", metavar="S", type=parse_duration, default=None,
                   help="length of the run [s] (default 4)")
    p.add_argument("--excite-u", metavar="multisine:RMS,F0-F1|chirp:A,F0-F1",
                   type=parse_excite, default=None, help=EXCITE_HELP)
    p.add_argument("--reference", metavar="chirp|step|sine:F_HZ|FILE.csv",
                   type=parse_reference, default=None, help=REFERENCE_HELP)
    p.add_argument("--ref-amplitude", metavar="M", type=parse_ref_amplitude, default=None,
                   help=f"amplitude [{unit_help('position')}] of the reference chirp, step "
                   "or sine (default 0.003)")
    p.add_argument("--environment", metavar="K_ENV,B_ENV", type=parse_environment,
                   default=None, help=ENVIRONMENT_HELP)
    add_seed(p)
    p.add_argument("--bic-law", choices=("ff_ref", "eq9", "ff_s"), default=None,
                   help="BIC law: f_ref fed forward (default; what Table 2 implies), "
                   "eq. (9) as printed, or f_s fed forward; overrides the design's")
    p.add_argument("--plant", metavar=PARAMS_METAVAR, default=None,
                   help="the actuator the run simulates, when it is not the one the controller "
                   "is built (and tuned) for: a model error, or a simulated identification "
                   "experiment (default: the design's actuator)")
    p.add_argument("--backend", choices=("c", "c32", "numpy", "qemu"), default=None,
                   help="controller arithmetic: generated C (default; c32 its float32 step), "
                   "NumPy, or qemu: the design's float32 firmware on the emulated Cortex-M4F "
                   "in closed loop with the simulated plant, compared tick by tick with the "
                   "host's C (SEFF; needs the ARM toolchain and QEMU); every sensor set has "
                   "its generated C")
    p.add_argument("--csv", metavar="FILE.csv", type=Path, default=None,
                   help="write the traces at the controller ticks to this CSV file (an "
                   "existing one only if simulate wrote it: a rig's log is never replaced)")
    p.add_argument("--plot", metavar="FILE.png", type=Path, default=None,
                   help="draw the time traces and the force-displacement loop (PNG)")
    add_json(p)
    p.set_defaults(handler=run)


def default_backend(args: argparse.Namespace) -> str:
    """``--backend``, or by default the generated C (``"c"``) for every sensor set that has
    its C (all but one whose accelerometer at a radius is linearised about an operating
    angle: :func:`~sea_codegen.codegen.emit.c_generated`) and NumPy for that one, with a
    note on stderr."""
    if args.backend is not None:
        return str(args.backend)
    sensors = args.sensors
    if args.sec7 or (args.design is None and sensors is None):
        return "c"
    # only here: emit imports SymPy and CasADi (about 1.2 s), which --table2 never needs
    from sea_codegen.codegen.emit import c_generated
    from sea_codegen.designfile import load_design

    if args.design is not None:  # the design's set, or --sensors with its mount
        estimator = load_design(args.design).estimator
        sensors = (estimator if sensors is None
                   else dataclasses.replace(estimator, sensors=sensors)).sensors
    if c_generated(sensors):
        return "c"
    what = ("the paper's set with the accelerometer at a radius (a_t)"
            if sensors.is_paper_names else f"the sensor set {sensors.text}")
    print(f"{PROG}: note: the C of {what} linearised about an operating angle is not "
          "generated: backend numpy (the NumPy reference of the step)", file=sys.stderr)
    return "numpy"


def run(args: argparse.Namespace) -> int:
    """``--table2``, ``--sec7``, or one design."""
    args.backend = default_backend(args)
    if args.sec7 and (args.table2 or args.compare):
        raise CliError(f"{'--table2' if args.table2 else '--compare'} and --sec7 are two "
                       "different runs; give one")
    many = "--sec7" if args.sec7 else "--table2" if args.table2 else "--compare" if (
        args.compare) else None
    if args.backend == "qemu" and many is not None:
        raise CliError(f"--backend qemu runs one SEFF design's firmware; {many} runs many "
                       "(BIC too): use --backend c, c32 or numpy for it")
    if args.jobs is not None and not (args.table2 or args.compare):
        raise CliError("--jobs sets the worker processes of --table2 / --compare; give one "
                       "or drop --jobs")
    if args.sec7:
        given = [f"--{name.replace('_', '-')}" for name in _SINGLE_OPTIONS
                 if getattr(args, name) is not None]
        given += [f"--{name}" for name in ("design", "params", "Ts", "bic_law")
                  if getattr(args, name) is not None]
        if given:
            raise CliError(f"{', '.join(given).replace('_', '-')}: --sec7 runs its own "
                           "cases on the experiment preset at 1 kHz: drop them or --sec7")
        return run_sec7(args)
    if args.table2 or args.compare:
        if args.table2 and args.compare:
            raise CliError("--table2 and --compare are two different runs; give one")
        target = ("k_des", "b_des") if args.compare else ()
        given = [f"--{name.replace('_', '-')}" for name in _SINGLE_OPTIONS
                 if getattr(args, name) is not None and name not in target]
        if given:
            what = "--compare" if args.compare else "--table2"
            raise CliError(f"{', '.join(given)}: option(s) of a one-design run; {what} runs "
                           f"its own rows over the Sec. 6 chirp: drop them or {what}")
        return run_table2(args, compare=args.compare)
    return run_one(args)


def _compare_args(args: argparse.Namespace, design: Design) -> argparse.Namespace:
    """``args`` for the target of ``--compare``, which runs its own laws: a ``--b-des`` on
    a design whose law renders a pure spring (seff-spring) asks for a Voigt target, so the
    target's law is seff-voigt (``--law``, which would say so, is refused with
    ``--compare``)."""
    from sea_codegen.laws import seff_law

    c = design.controller
    if args.b_des is None or c is None or c.law.b_des != "refused":
        return args
    return argparse.Namespace(**{**vars(args), "law": str(seff_law(True))})


def run_table2(args: argparse.Namespace, compare: bool = False) -> int:
    """Run Table 2 and print it next to the paper's; ``compare``: the three controllers at
    the design's own target instead (:func:`~sea_codegen.analysis.table2.design_cases`)."""
    from sea_codegen.analysis.table2 import design_cases, table2
    from sea_codegen.derive.tables import table2 as paper_table2
    from sea_codegen.params import SeaParams

    design = design_from_args(args)
    cases = None
    if compare:
        ctrl, _ = controller_from_args(_compare_args(args, design), design,
                                       note_bic_above_k=False, retunes=True)
        design = design.with_controller(ctrl)
        cases = design_cases(design)
    start = time.perf_counter()
    progress = progress_printer(start, quiet=args.json)
    rows, _ = table2(design, seed=args.seed, backend=args.backend,
                     bic_law=args.bic_law or "ff_ref", progress=progress, jobs=args.jobs,
                     cases=cases)
    if args.json:
        print(json.dumps({"rows": [r.as_json_dict() for r in rows]}))
        return 0
    paper = ({} if compare or design.sea != SeaParams.preset("simulation")
             else paper_table2())
    u = design.sea.kind
    mass = "M err %" if u.linear else "J err %"
    print(f"{'case':11s} {'controller':10s} {'k err %':>8s} {'b err %':>8s} {mass:>8s}"
          f" {'u rms ' + u.force:>8s} {'stable':>6s}   paper (k, b, M) %")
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
    print(u.words(f"({len(rows) - len(untuned)} runs of 4 s in "
                  f"{time.perf_counter() - start:.1f} s{note}; errors against k_des, the "
                  "desired damping (B_l or b_des) and M_l)"))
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
def run_one(args: argparse.Namespace) -> int:
    """Simulate the design of the command line and print what it rendered."""
    from sea_codegen.sim.run import Scenario, host_differences, simulate

    design, plant, source = _one_design(args)
    run = _one_run(args, design)
    check_out_log("--csv", args.csv)
    check_plot_file(args.plot)
    start = time.perf_counter()
    progress = progress_printer(start, quiet=args.json)
    if source is None:
        from sea_codegen.analysis.tuning import tuned_design

        c = design.require_controller()
        progress(f"simulate: default tuning of {c.law}, k_des = {c.k_des:g} "
                 f"{c.actuator.stiffness}")
        design = tuned_design(design)
    _check_stable(design, plant)
    progress(f"simulate: {run.duration:g} s, backend {args.backend}")
    excite = (None if args.excite_u is None
              else excite_signal(args.excite_u, run.duration, args.seed))
    scenario = Scenario(duration=run.duration, force=run.force, seed=args.seed,
                        motor_force=excite, reference=run.reference,
                        environment=args.environment, plant=plant)
    res = simulate(design, scenario, args.backend)
    report = simulation_report(design, res, "default" if source is None else source,
                               run.spec, run.amplitude, run.duration, args, run.reference,
                               plant)
    if args.backend == "qemu":  # the firmware against the host's steps, tick by tick
        progress("simulate: the same run on the host (float32 and double C) to compare")
        report["firmware"] = host_differences(design, scenario, res)
    if not design.hardware.frictionless:  # what the friction changed
        progress("simulate: the same run without friction, to compare")
        frictionless = dataclasses.replace(design.hardware, coulomb_m=0.0, coulomb_l=0.0,
                                           stiction_m=None)
        ideal = simulate(design.replace(hardware=frictionless), scenario,
                         "c32" if args.backend == "qemu" else args.backend)
        report["friction"] = friction_report(res, ideal, design.require_controller().law.voigt)
    _write_outputs(args, res, design, run, report["identified"]["k"])
    _print_one(args, report)
    return 0


@dataclass(frozen=True)
class _OneRun:
    """What the command line asks one run to apply: the input (``spec``, ``amplitude``
    [N] or None for the default), the force ``f_ext(t)`` [N] it gives, the run's
    ``duration`` [s] and the load-position reference."""

    spec: InputSpec
    amplitude: float | None
    force: Callable[[Array], Array]
    duration: float
    reference: Trajectory | None


def _one_design(args: argparse.Namespace) -> tuple[Design, SeaParams | None, str | None]:
    """The design of the command line with its controller, the ``--plant`` actuator
    (None: the design's) and where the controller's tuning came from (None: the default
    tuning is to pick it)."""
    from sea_codegen.params import SeaParams

    design = design_from_args(args)
    if args.plant is not None:
        warn_sea_only(args.plant, "--plant")
    plant = None if args.plant is None else SeaParams.load(args.plant)
    if plant is not None:
        if plant.kind != design.sea.kind:
            raise CliError(f"--plant {args.plant} is a {plant.kind.name} actuator, the design's "
                           f"a {design.sea.kind.name} one: give a plant of the design's kind")
        try:
            plant.check_sampling(design.Ts)
        except ParameterError as exc:
            raise CliError(f"--plant {args.plant}: {exc}") from None
    ctrl, source = controller_from_args(args, design, usage="; or --table2")
    return design.with_controller(ctrl), plant, source


def _one_run(args: argparse.Namespace, design: Design) -> _OneRun:
    """The input, duration and reference of the command line, checked against the
    design's sample time ``Ts`` [s] (:func:`~sea_codegen.cli.inputs.check_run`)."""
    ref_spec = args.reference
    if ref_spec is None and args.ref_amplitude is not None:
        raise CliError("--ref-amplitude needs --reference (chirp, step or sine)")
    spec = args.input if args.input is not None else InputSpec(
        "chirp" if ref_spec is None else "none")
    units = design.sea.kind
    force = force_signal(spec, args.amplitude, units)
    duration = (args.duration if args.duration is not None
                else REF_CHIRP_DURATION if ref_spec is not None and ref_spec.kind == "chirp"
                else DEFAULT_DURATION)
    check_run(spec, duration, design.Ts, force, args.excite_u, reference=ref_spec is not None)
    reference = (None if ref_spec is None
                 else reference_trajectory(ref_spec, args.ref_amplitude, duration, design.Ts,
                                           units))
    if reference is not None:
        check_reference_moves(reference, duration, design.Ts, force)
    return _OneRun(spec, args.amplitude, force, duration, reference)


def _check_stable(design: Design, plant: SeaParams | None) -> None:
    """Refuse a loop whose spectral radius is >= 1 (on ``plant``, None: the design's)."""
    from sea_codegen.sim.loop import spectral_radius

    rho = spectral_radius(design, plant)
    if rho < 1.0:
        return
    c = design.require_controller()
    u = c.actuator
    on, fix = (("", "change P, D, or drop them for the default tuning") if plant is None
               else (" on the --plant actuator", "the controller's model is too far from "
                     "it: tune for the error (sea-codegen tune --uncertainty) or "
                     "identify the actuator (sea-codegen identify)"))
    raise CliError(f"the loop of {c.law} with k_des = {c.k_des:g} {u.stiffness}, P = {c.P:g} "
                   f"{u.stiffness}, D = {c.D:g} {u.damping} is unstable{on} (spectral radius "
                   f"{rho:.4g} >= 1); {fix}")


def _write_outputs(args: argparse.Namespace, res: SimResult, design: Design, run: _OneRun,
                   k_identified: float | None) -> None:
    """``--csv`` (the traces) and ``--plot`` (their figure, its subtitle the input, the
    reference and the identified ``k`` [N/m])."""
    if args.csv is not None:
        from sea_codegen.analysis.traces import write_traces_csv

        try:
            write_traces_csv(args.csv, res, design)
        except OSError as exc:
            raise CliError(f"cannot write --csv {str(args.csv)!r}: {exc}") from None
    if args.plot is None:
        return
    from sea_codegen.analysis.traces import traces_figure

    spec, duration = run.spec, run.duration
    u = design.sea.kind
    what = ("none applied (contact)" if spec.kind == "none" and args.environment
            is not None else spec.describe(duration))
    sub = f"input: {what}, {_amp_text(spec, run.amplitude, u.force)}{duration:g} s"
    if run.reference is not None:
        sub += f"; reference: {run.reference.description}"
    if k_identified is not None:
        sub += f"; identified k = {k_identified:.6g} {u.stiffness}"
    try:
        traces_figure(res, design, args.plot, subtitle=sub)
    except OSError as exc:
        raise CliError(f"cannot write --plot {str(args.plot)!r}: {exc}") from None


def _print_one(args: argparse.Namespace, report: dict[str, Any]) -> None:
    """The report of one run: one JSON object, or the text and the firmware's comparison."""
    if args.json:
        print(json.dumps(report))
        return
    print(format_report(report, params_label(args)))
    u = report_kind(report)
    for name, d in report.get("firmware", {}).items():
        host = {"c32": "host float32 C", "c": "host double C"}[name]
        same = ("bit for bit" if d["first_tick"] is None else
                f"first difference at tick {d['first_tick']}")
        print(u.words(f"firmware on QEMU vs {host}, {d['ticks']} ticks: {same}; max |du| = "
                      f"{d['max_du']:.3g} {u.force} (RMS {d['rms_du']:.3g} {u.force}, u RMS "
                      f"{d['rms_u']:.3g} {u.force}), max |d{u.name_of('x_l')}| = "
                      f"{d['max_dx_l']:.3g} {u.position}"))


def _amp_text(spec: InputSpec, amplitude: float | None, force: str = "N") -> str:
    if spec.kind in ("csv", "none"):
        return ""
    return f"{DEFAULT_AMPLITUDE if amplitude is None else amplitude:g} {force}, "
