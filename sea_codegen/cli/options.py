"""Shared pieces of the command line: the options every stage takes
(``--design``, ``--params``, ``--Ts``, ``--seed``, ``--json``), the design they build,
progress lines and the write-and-report helper."""

from __future__ import annotations

import argparse
import dataclasses
import math
import shlex
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn

from sea_codegen.cli.types import (
    Amount,
    parse_damping,
    parse_delay,
    parse_force_bandwidth,
    parse_force_limit,
    parse_real,
    parse_sample_time,
    parse_seed,
    parse_sensors,
    parse_stiffness,
)
from sea_codegen.errors import CliError
from sea_codegen.kinds import LINEAR, ActuatorKind, unit_help
from sea_codegen.laws import BIC, LAW_NAMES, Law, law_named, seff_law
from sea_codegen.params import SeaParams, preset_names

if TYPE_CHECKING:  # the design (SymPy, SciPy) loads when a command runs, not for --help
    from sea_codegen.design import Controller, Design
    from sea_codegen.sensors import SensorSet

PROG = "sea-codegen"


STIFFNESS_HELP = (
    f"in {unit_help('stiffness')} (e.g. 7716), or a multiple of the spring stiffness k of "
    "--params written like 2k, 0.5k or k (2k means 2 x k, NOT 2000 N/m)"
)
DAMPING_HELP = (
    f"in {unit_help('damping')} (e.g. 9.866), or a multiple of the load damping B_l of "
    "--params written like 2Bl, 0.5Bl or Bl"
)


class UsageError(Exception):
    """Raised by :meth:`Parser.error` instead of printing usage and exiting."""

    def __init__(self, message: str, prog: str) -> None:
        super().__init__(message)
        self.prog = prog


class Parser(argparse.ArgumentParser):
    """An :class:`argparse.ArgumentParser` whose errors become one-line messages."""

    def error(self, message: str) -> NoReturn:
        raise UsageError(message, self.prog)


# ---------------------------------------------------------------------------------------
# Values given on the command line
# ---------------------------------------------------------------------------------------
# ---------------------------------------------------------------------------------------
# Parser
# ---------------------------------------------------------------------------------------


PARAMS_METAVAR = "simulation|experiment|walkman-2300|FILE.toml"
PARAMS_HELP = ("actuator parameters: a preset of Table 1, the rotary walkman-2300, or a TOML "
               "file with a [sea] table (SI units; a rotary joint's with kind = \"rotary\" and "
               "[drive]); overrides the design's [sea]")
DESIGN_HELP = ("a design file (TOML: [sea], [controller], [estimator], [sampling], [hardware], "
               "[drive]; a [sea]-only file is one too); the other options override it")


SENSORS_HELP = ("the sensors the SEFF step's Kalman filter reads, a comma-separated list of "
                "motor_encoder (always), load_accel, load_encoder, spring_torque, load_gyro; "
                "overrides "
                "the design's [estimator] sensors (default: motor_encoder,load_accel, the "
                "paper's); their noises are the design's [estimator] settings "
                "(docs/sensors.md)")


def add_design_options(parser: argparse.ArgumentParser, params_default: str | None,
                       ts: bool = True, sensors: bool = True) -> None:
    """``--design FILE``, ``--params`` (default ``params_default``; None: one of the two is
    needed), ``--Ts`` and (``sensors``) ``--sensors``."""
    parser.add_argument("--design", metavar="FILE.toml", type=Path, default=None,
                        help=DESIGN_HELP)
    default = "" if params_default is None else f" (default: {params_default})"
    parser.add_argument("--params", metavar=PARAMS_METAVAR, default=None,
                        help=PARAMS_HELP + default)
    parser.set_defaults(params_default=params_default)
    if ts:
        parser.add_argument("--Ts", metavar="SECONDS", type=parse_sample_time, default=None,
                            help="sample time in s, > 0 and <= 0.1; overrides the design's "
                            "[sampling] (default 0.001 = 1 kHz)")
        add_hardware_options(parser)
    if sensors:
        parser.add_argument("--sensors", metavar="SENSOR,...", type=parse_sensors,
                            default=None, help=SENSORS_HELP)


def add_hardware_options(parser: argparse.ArgumentParser) -> None:
    """``--delay`` and ``--force-bandwidth``: the actuator on the bench, overriding the
    design's ``[hardware]`` (docs/hardware.md)."""
    parser.add_argument("--delay", metavar="T", type=parse_delay, default=None,
                        help="from sampling the sensors to the force acting, 0 <= T <= Ts: "
                        "in s, ms or us (0.2ms) or a fraction of Ts (0.5Ts); overrides the "
                        "design's [hardware] delay (default 0)")
    parser.add_argument("--force-bandwidth", metavar="HZ", type=parse_force_bandwidth,
                        default=argparse.SUPPRESS, help="the drive's first-order force "
                        "(current) loop bandwidth in Hz (1000, 1kHz; none: ideal); overrides "
                        "the design's [hardware] force_bandwidth (default: an ideal force "
                        "source)")


def add_seed(parser: argparse.ArgumentParser, what: str = "the accelerometer noise") -> None:
    """``--seed N`` (default 0)."""
    parser.add_argument("--seed", type=parse_seed, default=0, metavar="N",
                        help=f"seed of {what} (default 0)")


def add_json(parser: argparse.ArgumentParser) -> None:
    """``--json``: one JSON object on stdout instead of text."""
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def design_from_args(args: argparse.Namespace) -> Design:
    """The design of a command line: ``--design`` (or the ``--params`` actuator alone),
    with ``--params``, ``--Ts`` and ``--sensors`` overriding the file; its estimator is
    checked at once (:func:`~sea_codegen.numeric.baked.check_estimator`).

    Raises
    ------
    CliError
        When the command needs an actuator and neither option gives one.
    ParameterError
        For a bad file.
    EstimatorError
        For a sensor set whose Kalman filter cannot be built (the reason).
    """
    from sea_codegen.design import Design
    from sea_codegen.designfile import load_design

    params_spec = args.params if args.params is not None else None
    if params_spec is not None:
        warn_sea_only(params_spec)
    if args.design is not None:
        design = load_design(args.design)
        if params_spec is not None:
            design = _with_actuator(design, SeaParams.load(params_spec),
                                    getattr(args, "u_max", None) is not None)
    else:
        if params_spec is None:
            params_spec = args.params_default
        if params_spec is None:
            raise CliError("give the actuator: --params (a preset: "
                           f"{', '.join(preset_names())}, or a TOML file) or --design FILE")
        design = Design(SeaParams.load(params_spec))
    Ts = getattr(args, "Ts", None)
    if Ts is not None:
        design = design.replace(Ts=Ts)
    design = _with_hardware_options(args, design)
    design = _with_sensors(design, getattr(args, "sensors", None),
                           f"--sensors {args.sensors.text}" if getattr(args, "sensors", None)
                           else str(args.design) if args.design is not None else None)
    for message in design.sea.plausibility(design.Ts):
        warn(message)
    return design


def warn_sea_only(spec: str, option: str = "--params") -> None:
    """Warn when a ``--params`` (or ``--plant``: ``option``) file holds a ``[hardware]``
    table (``identify --out`` writes one): the option takes the ``[sea]`` table alone."""
    import tomllib

    path = Path(spec)
    if spec in preset_names() or not path.is_file():
        return
    try:
        tables = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        return  # (SeaParams.load says what is wrong with it)
    if "hardware" in tables and option == "--plant":
        warn(f"--plant {spec} reads its [sea] only: its [hardware] is not taken (the run's "
             "bench is the design's: its delay, force loop and friction, or --delay, "
             "--force-bandwidth)")
    elif "hardware" in tables:
        warn(f"--params {spec} reads its [sea] only: its [hardware] is not taken (the "
             f"bench's delay, force loop, friction); --design {spec} takes it")


def hardware_options(args: argparse.Namespace) -> str:
    """`` --delay ... --force-bandwidth ...`` as given on the command line ("" without
    them), for a command a message suggests."""
    out = ""
    delay = getattr(args, "delay", None)
    if delay is not None:
        out += f" --delay {delay.value:g}" + ("Ts" if delay.per == "Ts" else "")
    if hasattr(args, "force_bandwidth"):
        bw = args.force_bandwidth
        out += f" --force-bandwidth {'none' if bw is None else f'{bw:g}'}"
    return out


def _with_hardware_options(args: argparse.Namespace, design: Design) -> Design:
    """``design`` with ``--delay`` and ``--force-bandwidth`` (those given) in its
    ``[hardware]``."""
    changes: dict[str, Any] = {}
    delay = getattr(args, "delay", None)
    if delay is not None:
        changes["delay"] = delay.value * (design.Ts if delay.per == "Ts" else 1.0)
    if hasattr(args, "force_bandwidth"):  # given (None: --force-bandwidth none)
        changes["force_bandwidth"] = args.force_bandwidth
    if not changes:
        return design
    hardware = dataclasses.replace(design.hardware, **changes)
    if hardware.delay > design.Ts:
        raise CliError(f"--delay {hardware.delay:g} s is longer than the sample time Ts = "
                       f"{design.Ts:g} s: give 0 <= delay <= Ts (e.g. --delay Ts)")
    return design.replace(hardware=hardware)


def _with_sensors(design: Design, sensors: SensorSet | None, where: str | None) -> Design:
    """``design`` with the ``--sensors`` set (None: its own), its estimator checked (the
    refusal names ``where`` the set came from, the option or the design file)."""
    from sea_codegen.errors import EstimatorError
    from sea_codegen.numeric.baked import check_estimator

    if sensors is not None:
        design = design.replace(estimator=dataclasses.replace(design.estimator,
                                                              sensors=sensors))
    try:
        check_estimator(design)
    except EstimatorError as exc:
        raise EstimatorError(f"{where}: {exc}" if where else str(exc)) from None
    return design


def warn(message: str) -> None:
    """One warning line on stderr, ``sea-codegen: warning: ...`` (the work goes on)."""
    print(f"{PROG}: warning: {message}", file=sys.stderr)


def params_label(args: argparse.Namespace) -> str:
    """Where the design came from (preset name or file; with ``--design`` and ``--params``
    both: ``"DESIGN, [sea] of PARAMS"``), for headers."""
    if args.params is not None and args.design is not None:
        return f"{args.design}, [sea] of {args.params}"
    if args.params is not None:
        return str(args.params)
    if args.design is not None:
        return str(args.design)
    return str(args.params_default or "")


def progress_printer(start: float, quiet: bool = False) -> Callable[[str], None]:
    """Progress lines ``[  1.2 s] message`` on stderr (none when ``quiet``)."""

    def progress(message: str) -> None:
        if not quiet:
            print(f"[{time.perf_counter() - start:6.1f} s] {message}", file=sys.stderr,
                  flush=True)

    return progress


def check_out_folder(out_dir: Path) -> None:
    """Refuse an ``--out`` folder that is an existing file (before any work is done)."""
    if out_dir.exists() and not out_dir.is_dir():
        raise CliError(f"--out {str(out_dir)!r} exists and is not a folder; give a folder")


def package_version() -> str:
    """The installed sea-codegen's version (``"not installed"`` when run from a source
    tree that pip has not installed)."""
    import importlib.metadata

    try:
        return importlib.metadata.version("sea-codegen")
    except importlib.metadata.PackageNotFoundError:
        return "not installed"


def write_design(design: Design, path: Path, args: argparse.Namespace,
                 what: str = "") -> None:
    """Write ``design`` to ``--out`` ``path``, commented with the command that made it
    (``args.argv``) and ``what`` (e.g. its figures of merit)."""
    command = (f"{PROG} {shlex.join(getattr(args, 'argv', []))} "
               f"(sea-codegen {package_version()})")
    from sea_codegen import designfile

    made_by = command + (f"\nwhich reported: {what}" if what else "")
    try:
        designfile.save(design, path, made_by=made_by)
    except OSError as exc:
        raise CliError(f"cannot write --out {str(path)!r}: {exc}") from None


def write_and_report(out_dir: Path, write: Callable[[Callable[[str], None]], list[Path]]
                      ) -> int:
    """Run ``write(progress)`` into ``out_dir``; print the files and the elapsed time."""
    check_out_folder(out_dir)
    start = time.perf_counter()
    try:
        written = write(progress_printer(start))
    except OSError as exc:
        raise CliError(f"cannot write to --out {str(out_dir)!r}: {exc}") from None
    for path in written:
        print(path)
    inside = sum(path.parent == out_dir for path in written)
    more = "" if inside == len(written) else f" and {len(written) - inside} elsewhere"
    print(f"wrote {inside} file(s) to {out_dir}{more} in {time.perf_counter() - start:.1f} s")
    return 0



def resolve(amount: Amount, params: SeaParams, option: str, unit: str) -> float:
    value = amount.resolve(params)
    if not math.isfinite(value):
        raise CliError(
            f"{option} {amount.describe()} is too large ({value} {unit}); give a smaller value"
        )
    return value




def add_controller_options(parser: argparse.ArgumentParser, law: bool = True,
                           tuning: bool = True, law_help: str = "",
                           u_max: bool = True) -> None:
    """``--law`` (optional), ``--k-des``, ``--b-des``, (``tuning``) ``--P``, ``--D`` and
    (``u_max``) ``--u-max``: the controller of the design, overriding its
    ``[controller]``."""
    if law:
        parser.add_argument("--law", choices=LAW_NAMES, default=None,
                            help="controller law; overrides the design's (default: the "
                            "design's, else seff-spring, seff-voigt with --b-des)"
                            + law_help)
    parser.add_argument("--k-des", metavar="K", type=parse_stiffness, default=None,
                        help=f"desired stiffness k_des > 0, {STIFFNESS_HELP}; overrides "
                        "the design's")
    parser.add_argument("--b-des", metavar="B", type=parse_damping, default=None,
                        help=f"desired damping b_des >= 0 (seff-voigt; a Voigt target for "
                        f"bic, bic-af), {DAMPING_HELP}")
    if tuning:
        parser.add_argument("--P", metavar="P", type=parse_real, default=None,
                            help=f"motor-mode tuning P [{unit_help('stiffness')}] (BIC: "
                            "Lambda_P = P/k); with --D; default: the design's")
        parser.add_argument("--D", metavar="D", type=parse_real, default=None,
                            help=f"motor-mode tuning D [{unit_help('damping')}] (BIC: "
                            "Lambda_D = D/k [s]); with --P")
    if u_max:
        parser.add_argument("--u-max", metavar="N", type=parse_force_limit, default=None,
                            help=f"the drive's force (torque) limit [{unit_help('force')}] "
                            "the step saturates u at (or none); overrides the design's "
                            "u_max, and goes into the design and sea_design.h")


K_DES_RATIO = 100.0
"""An absolute --k-des more than this factor away from the spring's k gets a warning."""


def _with_actuator(design: Design, sea: SeaParams, u_max_given: bool = False) -> Design:
    """``design`` with the ``--params`` actuator; its controller keeps its values, so a
    u_max above a new drive's limit is refused (:class:`~sea_codegen.design.Design`), and
    one that was the old drive's own limit gives way to the new drive's; an actuator
    without a drive drops that limit, with a warning (unless ``u_max_given``: --u-max)."""
    c = design.controller
    old = design.sea.drive
    if c is not None and old is not None and c.u_max == old.u_max:
        design = design.with_controller(dataclasses.replace(c, u_max=math.inf))
    if old is not None and sea.drive is None and math.isfinite(old.u_max) and (
            c is None or c.u_max == old.u_max) and not u_max_given:
        u = design.sea.kind
        warn(f"--params replaces the design's [sea] and its [drive]: the drive's limit u_max "
             f"= {old.u_max:g} {u.force} is dropped with it (no force limit now); give "
             f"--u-max {old.u_max:g} to keep it")
    return design.replace(sea=sea)


def _target(law: Law, k_des: float, b_des: float | None,
            units: ActuatorKind = LINEAR) -> str:
    return f"{law} k_des = {k_des:g} {units.stiffness}" + (
        "" if b_des is None else f", b_des = {b_des:g} {units.damping}")


def _check_target(c: Controller, law: Law, k_des: float, b_des: float | None,
                  own_tuning: bool, design_name: str) -> None:
    """Options that change the design's target (law, k_des, b_des) while its gains, tuned
    for that target, would stay: refused for free gains (force_gain, velocity_gain), which
    hold for the design's k_des only; a warning on stderr for its P, D."""
    if (law, k_des, b_des) == (c.law, c.k_des, c.b_des):
        return
    u = c.actuator
    old, new = _target(c.law, c.k_des, c.b_des, u), _target(law, k_des, b_des, u)
    dropped = ("; b_des is dropped (seff-spring renders a pure spring)"
               if c.b_des is not None and b_des is None else "")
    retune = (f"re-tune for it: {PROG} tune --design {design_name} "
              + " ".join(_target_options(c, law, k_des, b_des)))
    if c.free_gains:
        raise CliError(f"the design's free gains (force_gain = {c.force_gain:g}, "
                       f"velocity_gain = {c.velocity_gain:g} {u.damping}) were tuned for "
                       f"{old} only; the options ask for {new}{dropped}: {retune}")
    if c.P is not None and not own_tuning:
        warn(f"P = {c.P:g} {u.stiffness}, D = {c.D:g} {u.damping} are the design's, tuned "
             f"for {old}; the options ask for {new}{dropped}: give --P/--D, or {retune}")


def _target_options(c: Controller, law: Law, k_des: float, b_des: float | None) -> list[str]:
    """The options of ``tune`` that ask for the new target."""
    out = [] if law == c.law else [f"--law {law}"]
    out += [] if k_des == c.k_des else [f"--k-des {k_des:g}"]
    out += [] if b_des in (None, c.b_des) else [f"--b-des {b_des:g}"]
    return [*out, "--uncertainty 5%"]


def _tuning_fields(args: argparse.Namespace, c: Controller | None,
                   target: tuple[Law, float, float | None], retunes: bool
                   ) -> tuple[dict[str, Any], str | None]:
    """The Controller fields of the tuning (P, D; the free gains dropped for a caller that
    retunes a new target) and where P, D came from (:func:`controller_from_args`)."""
    law, k_des, b_des = target
    P_opt, D_opt = getattr(args, "P", None), getattr(args, "D", None)
    if (P_opt is None) != (D_opt is None):
        given, other = ("--P", "--D") if P_opt is not None else ("--D", "--P")
        raise CliError(f"{given} is given but not {other}: give both --P and --D (a tuning "
                       "is a pair: the design's were tuned together), or neither")
    new_target = c is not None and target != (c.law, c.k_des, c.b_des)
    if c is not None and not retunes:
        where = shlex.quote(str(getattr(args, "design", None) or "FILE.toml"))
        _check_target(c, law, k_des, b_des, P_opt is not None, where)
    P = P_opt if P_opt is not None else (None if c is None else c.P)
    D = D_opt if D_opt is not None else (None if c is None else c.D)
    if (P is None) != (D is None):
        given, other = ("P", "D") if P is not None else ("D", "P")
        raise CliError(f"{given} is given but not {other}: give both --P and --D, or "
                       "neither (a tuner picks them)")
    source = None if P is None else (
        "options" if P_opt is not None or D_opt is not None else "design")
    fields: dict[str, Any] = {"P": P, "D": D}
    if retunes and new_target and c is not None and c.free_gains:
        # a tuner searches P, D: the design's free gains, for its own target only, go
        u = c.actuator
        warn(f"the design's free gains (force_gain = {c.force_gain:g}, velocity_gain = "
             f"{c.velocity_gain:g} {u.damping}) were tuned for "
             f"{_target(c.law, c.k_des, c.b_des, u)} only: tuning "
             f"{_target(law, k_des, b_des, u)} from the law (15) without them")
        fields |= {"force_gain": 1.0, "velocity_gain": 0.0}
    return fields, source


def controller_from_args(args: argparse.Namespace, design: Design,
                         note_bic_above_k: bool = True, usage: str = "",
                         retunes: bool = False) -> tuple[Controller, str | None]:
    """The controller ``--law``, ``--k-des``, ``--b-des``, ``--P``, ``--D``, ``--u-max`` and
    ``--bic-law`` (those the command has, :func:`add_controller_options`) make of the
    design's, options overriding it, and where P, D came from (``"options"``,
    ``"design"``, or None: not tuned, a tuner is to pick them). Unless the caller
    ``retunes`` (``tune``; ``simulate --compare``), options that change the design's
    target keep none of its tuning silently: free gains are refused, P, D kept with a
    warning on stderr; a caller that retunes drops the free gains, with a warning.

    Without ``--law`` the design's law is kept; without either, ``--k-des`` means SEFF:
    ``seff-voigt`` with ``--b-des``, else ``seff-spring``. ``b_des`` of the file is kept
    unless ``--b-des`` replaces it or the law is ``seff-spring``. With ``note_bic_above_k``
    BIC above k gets a warning: its port is passive there only through the load's damping
    (Sec. 3.1), which the loop's own analysis (impedance, passive-limit, tune) weighs.

    Raises
    ------
    CliError
        Without a law or k_des; for seff-voigt without b_des, seff-spring with one, one of
        P, D without the other (``--P`` without ``--D``); for a new target with the
        design's free gains. ``usage`` is appended to the first message.
    """
    from sea_codegen.design import Controller

    c = design.controller
    sea = design.sea
    u = sea.kind
    law_opt = getattr(args, "law", None)
    law = law_named(law_opt) if law_opt is not None else (None if c is None else c.law)
    if law is None and args.k_des is not None:
        law = seff_law(args.b_des is not None)
    if law is None:
        raise CliError("give the controller: --k-des (the law defaults to seff-spring, "
                       "seff-voigt with --b-des; --law seff-spring, seff-voigt, bic or bic-af "
                       f"picks it), or a design with a [controller] table{usage}")
    if args.k_des is not None:
        k_des = resolve(args.k_des, sea, "--k-des", u.stiffness)
        ratio = k_des / sea.k
        if args.k_des.per is None and not 1 / K_DES_RATIO <= ratio <= K_DES_RATIO:
            warn(f"--k-des {args.k_des.value:g} is k_des = {k_des:g} {u.stiffness}, "
                 f"{ratio:.3g} x the spring's k = {sea.k:g} {u.stiffness}: meant "
                 f"{args.k_des.value:g}k (a multiple of k)? The value is used as given")
    elif c is not None:
        k_des = c.k_des
    else:
        raise CliError(f"give --k-des (e.g. 2k) for the {law} controller")
    b_des: float | None
    if args.b_des is not None:
        b_des = resolve(args.b_des, sea, "--b-des", u.damping)
        if law.b_des == "refused":
            raise CliError(f"--law {law} renders a pure spring: drop --b-des, or use "
                           f"--law {seff_law(True)}")
    else:
        b_des = None if c is None or law.b_des == "refused" else c.b_des
    if law.b_des == "required" and b_des is None:
        raise CliError(f"--law {law} needs --b-des (the desired damping in {u.damping}, "
                       f"or a multiple of {u.name_of('B_l')} like 2Bl)")
    if note_bic_above_k and law is BIC and k_des > sea.k:
        warn(f"BIC at k_des = {k_des:g} {u.stiffness} > k = {sea.k:g} {u.stiffness}: above "
             "the physical spring its port is passive only through the load's damping "
             f"{u.name_of('B_l')} (Sec. 3.1: active without it; Table 2 runs BIC only for "
             f"k_des <= k); `{PROG} impedance` gives its Re I, `{PROG} passive-limit` the "
             "largest k_des it renders passively")
    tuning, source = _tuning_fields(args, c, (law, k_des, b_des), retunes)
    fields: dict[str, Any] = {"law": law, "k_des": k_des, "b_des": b_des, **tuning}
    if getattr(args, "bic_law", None) is not None:
        fields["bic_law"] = args.bic_law
    if getattr(args, "u_max", None) is not None:
        fields["u_max"] = args.u_max
    ctrl = (Controller(**fields, actuator=u) if c is None
            else dataclasses.replace(c, **fields))
    return ctrl, source
