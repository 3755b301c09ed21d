"""Command-line interface ``sea-codegen``.

Subcommands
-----------
``derive``
    Run the SymPy derivations and write ``derivations/`` (Markdown + LaTeX, JSON).
``reproduce``
    Run Table 2 and write it with Fig. 4 and the rendered impedance into ``results/``.
``gains``
    Print the numeric SEFF gains ``K`` of the law ``u = -K @ x_e`` for a parameter set.

Every error caused by the user's input (a bad number, a bad parameter file, gains that give
an unstable loop, ...) is reported as one line ``sea-codegen: error: ...`` on stderr with
exit code 2; no traceback.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, NoReturn

from sea_codegen.errors import CliError, SeaCodegenError
from sea_codegen.params import FIELDS, PRESETS, UNITS, SeaParams

if TYPE_CHECKING:
    from sea_codegen.numeric.gains import SeffGains

PROG = "sea-codegen"

GAIN_UNITS: dict[str, str] = {
    "xdot_m": "N s/m",
    "x_m": "N/m",
    "xdot_l": "N s/m",
    "x_l": "N/m",
    "f_ext": "1",
    "fdot_ext": "s",
}
"""Unit of the gain multiplying each state entry of ``x_e`` (``u = f_m`` is in N)."""

STATE_UNITS: dict[str, str] = {
    "xdot_m": "m/s",
    "x_m": "m",
    "xdot_l": "m/s",
    "x_l": "m",
    "f_ext": "N",
    "fdot_ext": "N/s",
}
"""Unit of each state entry of ``x_e``."""

_STIFFNESS_HELP = (
    "in N/m (e.g. 7716), or a multiple of the spring stiffness k of --params written "
    "like 2k, 0.5k or k (2k means 2 x k, NOT 2000 N/m)"
)
_DAMPING_HELP = (
    "in N s/m (e.g. 9.866), or a multiple of the load damping B_l of --params written "
    "like 2Bl, 0.5Bl or Bl"
)
_STIFFNESS_HINT = "write N/m like 7716, or a multiple of the spring stiffness k like 2k, 0.5k, k"
_DAMPING_HINT = "write N s/m like 9.866, or a multiple of the load damping B_l like 2Bl, 0.5Bl, Bl"
_REAL_HINT = "write a finite number like 4000 (a negative one as --P=-100)"
_TS_HINT = "write the sample time in seconds like 0.001 (1 kHz) or 0.0005"
_MAX_TS = 0.1
_MIN_DRAWS = 10
_MAX_DRAWS = 1_000_000


class _UsageError(Exception):
    """Raised by :meth:`_Parser.error` instead of printing usage and exiting."""

    def __init__(self, message: str, prog: str) -> None:
        super().__init__(message)
        self.prog = prog


class _Parser(argparse.ArgumentParser):
    """An :class:`argparse.ArgumentParser` whose errors become one-line messages."""

    def error(self, message: str) -> NoReturn:
        raise _UsageError(message, self.prog)


# ---------------------------------------------------------------------------------------
# Values given on the command line
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Amount:
    """A command-line value: either absolute (SI) or a multiple of a model parameter.

    Parameters
    ----------
    value : float
        The number as written: SI value if ``per`` is None, else the factor.
    per : str or None
        Name of the parameter in :data:`sea_codegen.params.FIELDS` (``"k"`` or ``"B_l"``)
        that ``value`` multiplies, or None for an absolute value.
    """

    value: float
    per: str | None = None

    def resolve(self, params: SeaParams) -> float:
        """Return the value in SI units for the parameter set ``params``."""
        if self.per is None:
            return self.value
        return self.value * float(getattr(params, self.per))

    def describe(self) -> str:
        """Return a short text like ``"2 k"`` for a relative value, ``""`` otherwise."""
        if self.per is None:
            return ""
        return f"{self.value:g} {self.per}"


def _parse_number(text: str, hint: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number; {hint}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be finite, got {text!r}; {hint}")
    return value


def _parse_amount(text: str, suffixes: tuple[str, ...], per: str, hint: str) -> Amount:
    stripped = text.strip()
    for suffix in suffixes:
        if stripped.endswith(suffix):
            factor_text = stripped[: -len(suffix)].strip().removesuffix("*").strip()
            if not factor_text:
                return Amount(1.0, per)
            return Amount(_parse_number(factor_text, hint), per)
    return Amount(_parse_number(stripped, hint))


def parse_stiffness(text: str) -> Amount:
    """Parse ``--k-des``: N/m (``7716``) or a multiple of ``k`` (``2k``, ``0.5k``, ``k``).

    Parameters
    ----------
    text : str
        The command-line text.

    Returns
    -------
    Amount
        The value; resolve it with :meth:`Amount.resolve`.

    Raises
    ------
    argparse.ArgumentTypeError
        If ``text`` is not a finite number > 0 with an optional ``k`` suffix.
    """
    amount = _parse_amount(text, ("k",), "k", _STIFFNESS_HINT)
    if not amount.value > 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text!r}; {_STIFFNESS_HINT}")
    return amount


def parse_damping(text: str) -> Amount:
    """Parse ``--b-des``: N s/m (``9.866``) or a multiple of ``B_l`` (``2Bl``, ``Bl``).

    Parameters
    ----------
    text : str
        The command-line text.

    Returns
    -------
    Amount
        The value; resolve it with :meth:`Amount.resolve`.

    Raises
    ------
    argparse.ArgumentTypeError
        If ``text`` is not a finite number >= 0 with an optional ``Bl`` suffix.
    """
    amount = _parse_amount(text, ("B_l", "Bl"), "B_l", _DAMPING_HINT)
    if not amount.value >= 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text!r}; {_DAMPING_HINT}")
    return amount


def parse_uncertainty(text: str) -> dict[str, float]:
    """``20%`` (every parameter) or ``k=10%,M_l=30%`` (per parameter) → relative errors."""
    from sea_codegen.params import FIELDS

    def pct(v: str) -> float:
        v = v.strip()
        if not v.endswith("%"):
            raise argparse.ArgumentTypeError(f"{v!r}: give a percentage such as 20%")
        try:
            x = float(v[:-1]) / 100.0
        except ValueError:
            raise argparse.ArgumentTypeError(f"{v!r} is not a percentage") from None
        if not (math.isfinite(x) and 0.0 <= x < 1.0):
            raise argparse.ArgumentTypeError(f"{v!r}: must be in [0%, 100%)")
        return x

    if "=" not in text:
        u = pct(text)
        return {name: u for name in FIELDS}
    out: dict[str, float] = {}
    for part in text.split(","):
        if not part.strip():
            raise argparse.ArgumentTypeError(
                f"{text!r} has an empty entry; write k=10%,M_l=30% (no trailing comma)")
        name, _, val = part.partition("=")
        name = name.strip()
        if name not in FIELDS:
            raise argparse.ArgumentTypeError(
                f"unknown parameter {name!r}; use {', '.join(FIELDS)} (e.g. k=10%,M_l=30%)")
        out[name] = pct(val)
    return out


def parse_seed(text: str) -> int:
    """Parse ``--seed``: an integer >= 0.

    Raises
    ------
    argparse.ArgumentTypeError
        If ``text`` is not a non-negative integer.
    """
    try:
        value = int(text.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not an integer; write a seed >= 0 like 0 or 3") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text!r}; write a seed like 0 or 3")
    return value


def parse_draws(text: str) -> int:
    """Parse ``--draws``: an integer in [10, 1000000].

    Raises
    ------
    argparse.ArgumentTypeError
        If ``text`` is not an integer in that range.
    """
    try:
        value = int(text.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not an integer; write a count like 10000 (not 1e4)") from None
    if not _MIN_DRAWS <= value <= _MAX_DRAWS:
        raise argparse.ArgumentTypeError(
            f"must be between {_MIN_DRAWS} and {_MAX_DRAWS}, got {text!r}; e.g. 10000")
    return value


def parse_sample_time(text: str) -> float:
    """Parse ``--Ts``: a sample time in s, > 0 and <= 0.1 (e.g. ``0.001`` for 1 kHz).

    Raises
    ------
    argparse.ArgumentTypeError
        If ``text`` is not a finite number in (0, 0.1] s.
    """
    value = _parse_number(text, _TS_HINT)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be > 0 s, got {text!r}; {_TS_HINT}")
    if value > _MAX_TS:
        raise argparse.ArgumentTypeError(
            f"{value:g} s is too slow for the Kalman filter (the spring mode is ~15 Hz); "
            f"give a sample time of at most {_MAX_TS:g} s, e.g. 0.001")
    return value


def parse_real(text: str) -> float:
    """Parse a finite real number (``--P``, ``--D``).

    Raises
    ------
    argparse.ArgumentTypeError
        If ``text`` is not a finite number.
    """
    return _parse_number(text, _REAL_HINT)


# ---------------------------------------------------------------------------------------
# Parser
# ---------------------------------------------------------------------------------------
_MAIN_EPILOG = f"""\
units: SI throughout - masses kg, damping N s/m, stiffness N/m, forces N.

examples:
  {PROG} derive                     # write derivations/ (Markdown, LaTeX, JSON)
  {PROG} generate                   # write generated/ (C of the KF + SEFF step)
  {PROG} simulate --table2          # reproduce Table 2 with the generated C in the loop
  {PROG} tune --params simulation --k-des k --uncertainty 5%
  {PROG} model-errors               # the Sec. 5 conditions against the numerical truth
  {PROG} reproduce --out results    # Table 2 (Markdown, JSON) + Fig. 4 + impedance Bode
  {PROG} report                     # derivations/ as one offline HTML (MathML) file
  {PROG} gains --params simulation --k-des 2k --P 4000 --D 60
  {PROG} gains --params experiment --k-des 0.5k --b-des 0.5Bl --P 4000 --D 60 --json

Run '{PROG} COMMAND --help' for the options of a command.
"""

_DERIVE_EPILOG = f"""\
Derives every result of the paper with SymPy from the equations of motion and writes them
to DIR (default: derivations/): Markdown + LaTeX, and JSON of the expressions. Parameters
are symbols there (M_m, M_l in kg; B_m, B_l in N s/m; k, k_des, P in N/m; D, b_des in
N s/m). Progress goes to stderr; the written files and the elapsed time to stdout.

example:
  {PROG} derive --out derivations
"""

_GENERATE_EPILOG = f"""\
Generates, with CasADi, the C of the 1 kHz Kalman-filter + SEFF step (spring and Voigt) for
the actuator of --params (baked in, SI units) and writes it to DIR (default: generated/):
for each law a double and a float32 variant, each <name>.c/.h (CasADi) and
<name>_api.c/.h (init/reset/step/gains/run; arguments, units and array orders documented
in the header). Ts is the sample time in s (default 0.001).

examples:
  {PROG} generate                                 # simulation preset into generated/
  {PROG} generate --params my_sea.toml --out firmware/sea --Ts 0.0005
"""

_SIMULATE_EPILOG = f"""\
Closed-loop simulation (Sec. 6) with the generated C in the loop: plant (1) at 0.1 ms
sub-steps, controllers at 1 ms, 0.1 um encoders, accelerometer noise 0.006 m^2/s^4, a
5 N chirp 0.5-5.5 Hz over 4 s. --table2 runs the paper's five cases (k_des = 0.5k, k, 2k;
Voigt 0.5k,0.5Bl and 2k,2Bl) for BIC (k_des <= k), BIC-AF and SEFF, identifies k [N/m],
b [N s/m] and M [kg] by least squares, and prints the % errors next to the paper's
Table 2. Tuning: the rule of sea_codegen.sim.run (motor mode placed for the largest
stability margin of the sampled loop).

examples:
  {PROG} simulate --table2
  {PROG} simulate --table2 --json --seed 3
  {PROG} simulate --table2 --bic-law eq9      # BIC as in eq. (9)
"""

_REPRODUCE_EPILOG = f"""\
Runs Table 2 as 'simulate --table2' (simulation preset, generated C in the loop; 13 runs
of 4 s) and writes into DIR (default: results/):
  table2.md            our % errors of k [N/m], b [N s/m], M [kg] next to the paper's
  table2.json          the same JSON as 'simulate --table2 --json'
  fig4_ellipsoids.png  Fig. 4: f_ext [N] against x_l [mm] per case, desired k dashed
  bode_impedance.png   impedance |I| [dB re 1 N s/m] and phase [deg] of the sampled loop
                       vs the target M_l s + b + k_des/s, 0.1 Hz to Nyquist (500 Hz)
Deterministic for a given --seed (accelerometer noise). Progress goes to stderr.

examples:
  {PROG} reproduce
  {PROG} reproduce --out results --seed 3
"""

_TUNE_EPILOG = f"""\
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
"""

_MODEL_ERRORS_EPILOG = f"""\
Checks the model-error conditions of Sec. 5 ((21)-(25) as printed, and the derived full
Routh-Hurwitz and positive-real conditions) against the numerical truth (eigenvalues,
Re I(jw) on a dense grid) on random draws of the Delta factors, P, D, k_des and the
actuator parameters, and prints how often each agrees, with counterexamples. Each draw:
every Table-1 parameter and every Delta within a factor 2, k_des in 0.1k-4k [N/m],
P in [-k, 5k] [N/m], D in [0, 150] N s/m.

example:
  {PROG} model-errors --draws 10000 --seed 0
"""

_REPORT_EPILOG = f"""\
Renders DIR/derivations.md and DIR/errata.md (written by 'derive'; symbols in SI units:
masses kg, damping N s/m, stiffness N/m, forces N) into one HTML file that works offline:
every $$...$$ and $...$ formula becomes MathML (shown natively by browsers, no script, no
network). A formula that cannot be converted stays as LaTeX code; the counts are printed.

examples:
  {PROG} report                                   # build/derivations.html
  {PROG} report --derivations derivations --out /tmp/derivations.html
"""

_GAINS_EPILOG = f"""\
Prints the gains K of the SEFF law  u = -K @ x_e  (u = f_m, motor force in N) with
  x_e = [xdot_m, x_m, xdot_l, x_l, f_ext]            (pure spring, no --b-des)
  x_e = [xdot_m, x_m, xdot_l, x_l, f_ext, fdot_ext]  (Voigt model, with --b-des)
in m/s, m, m/s, m, N, N/s. Gain units: xdot_* N s/m, x_* N/m, f_ext 1 (N/N), fdot_ext s.

--params: a preset of Table 1 ({", ".join(sorted(PRESETS))}) or a TOML file with a
[sea] table holding exactly {", ".join(f"{n} [{UNITS[n]}]" for n in FIELDS)}.

examples:
  {PROG} gains --params simulation --k-des 2k --P 4000 --D 60
  {PROG} gains --params simulation --k-des 7716 --P 4000 --D 60 --json
  {PROG} gains --params my_sea.toml --k-des 0.5k --b-des 0.5Bl --P 4000 --D 60
Negative values need '=': --P=-100.
"""


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of ``sea-codegen`` (a new one on every call)."""
    parser = _Parser(
        prog=PROG,
        description="Derive, check and generate embeddable C for SEFF impedance control "
        "of series elastic actuators.",
        epilog=_MAIN_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    derive = sub.add_parser(
        "derive",
        help="write the SymPy derivations to derivations/",
        description="Run the SymPy derivations and write them to a folder.",
        epilog=_DERIVE_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    derive.add_argument(
        "--out",
        metavar="DIR",
        type=Path,
        default=Path("derivations"),
        help="output folder (default: derivations)",
    )
    derive.set_defaults(handler=_cmd_derive)

    generate = sub.add_parser(
        "generate",
        help="write the generated C of the KF + SEFF step to generated/",
        description="Generate the C code of the Kalman-filter + SEFF step.",
        epilog=_GENERATE_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    generate.add_argument(
        "--params",
        metavar="simulation|experiment|FILE.toml",
        default="simulation",
        help="actuator parameters: a preset of Table 1 or a TOML file (default: simulation)",
    )
    generate.add_argument(
        "--Ts", metavar="SECONDS", type=parse_sample_time, default=1e-3,
        help="sample time in s, > 0 and <= 0.1 (default 0.001 = 1 kHz)",
    )
    generate.add_argument(
        "--out", metavar="DIR", type=Path, default=Path("generated"),
        help="output folder (default: generated)",
    )
    generate.set_defaults(handler=_cmd_generate)

    simulate = sub.add_parser(
        "simulate",
        help="closed-loop simulation; --table2 reproduces Table 2",
        description="Simulate BIC, BIC-AF and SEFF in closed loop (generated C).",
        epilog=_SIMULATE_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    simulate.add_argument("--table2", action="store_true", required=True,
                          help="run the five cases of the paper's Table 2")
    simulate.add_argument(
        "--params", metavar="simulation|experiment|FILE.toml", default="simulation",
        help="actuator parameters (default: simulation, as the paper)",
    )
    simulate.add_argument("--seed", type=parse_seed, default=0, metavar="N",
                          help="seed of the accelerometer noise (default 0)")
    simulate.add_argument("--bic-law", choices=("ff_ref", "eq9", "ff_s"), default="ff_ref",
                          help="BIC law: f_ref fed forward (default; what Table 2 implies), "
                          "eq. (9) as printed, or f_s fed forward")
    simulate.add_argument("--backend", choices=("c", "numpy"), default="c",
                          help="controller arithmetic: generated C (default) or NumPy")
    simulate.add_argument("--json", action="store_true", help="print one JSON object")
    simulate.set_defaults(handler=_cmd_simulate)

    reproduce = sub.add_parser(
        "reproduce",
        help="write Table 2, Fig. 4 and the rendered impedance to results/",
        description="Reproduce Sec. 6: Table 2 (Markdown, JSON) and the figures.",
        epilog=_REPRODUCE_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    reproduce.add_argument("--out", metavar="DIR", type=Path, default=Path("results"),
                           help="output folder (default: results)")
    reproduce.add_argument("--seed", type=parse_seed, default=0, metavar="N",
                           help="seed of the accelerometer noise (default 0)")
    reproduce.set_defaults(handler=_cmd_reproduce)

    tune = sub.add_parser(
        "tune",
        help="recommend SEFF P, D robust to parameter errors (stable and passive)",
        description="Recommend the SEFF tuning P, D for a k_des and a parameter uncertainty.",
        epilog=_TUNE_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    tune.add_argument("--params", metavar="simulation|experiment|FILE.toml", required=True,
                      help="actuator parameters (SI units)")
    tune.add_argument("--k-des", metavar="K", type=parse_stiffness, required=True,
                      help=f"desired stiffness k_des > 0, {_STIFFNESS_HELP}")
    tune.add_argument("--uncertainty", metavar="U", type=parse_uncertainty, default={},
                      help="relative error of the controller's parameters: 20%% (all five) "
                      "or per parameter k=10%%,M_l=30%% (default: none)")
    tune.add_argument("--plot", metavar="FILE.png", type=Path, default=None,
                      help="also draw the stable / passive region in the (P, D) plane")
    tune.add_argument("--json", action="store_true", help="print one JSON object")
    tune.set_defaults(handler=_cmd_tune)

    plim = sub.add_parser(
        "passive-limit",
        help="largest k_des each controller renders passively in the 1 kHz loop",
        description="Largest k_des that BIC, BIC-AF and SEFF render passively (sampled loop).",
        epilog=f"""\
For each controller and k_des = 0.25k .. 6k, searches the motor-mode tuning grid for a
stable 1 kHz loop whose rendered impedance has Re I(jw) >= 0 [N s/m] up to the Nyquist
frequency (no model error; BIC and BIC-AF with 100 Hz Tustin derivative filters, SEFF with
its Kalman filter). In continuous time SEFF and BIC-AF are passive for every k_des.

example:
  {PROG} passive-limit --params experiment
""",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    plim.add_argument("--params", metavar="simulation|experiment|FILE.toml",
                      default="simulation", help="actuator parameters (default: simulation)")
    plim.set_defaults(handler=_cmd_passive_limit)

    merr = sub.add_parser(
        "model-errors",
        help="check the Sec. 5 conditions against the numerical truth",
        description="Check the model-error conditions of Sec. 5 on random draws.",
        epilog=_MODEL_ERRORS_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    merr.add_argument("--draws", type=parse_draws, default=10_000, metavar="N",
                      help=f"number of random draws, {_MIN_DRAWS} to {_MAX_DRAWS} "
                      "(default 10000)")
    merr.add_argument("--seed", type=parse_seed, default=0, metavar="N", help="seed (default 0)")
    merr.set_defaults(handler=_cmd_model_errors)

    report = sub.add_parser(
        "report",
        help="render derivations/ (Markdown + LaTeX) into one offline HTML file",
        description="Render derivations.md and errata.md into one self-contained HTML file.",
        epilog=_REPORT_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    report.add_argument("--derivations", metavar="DIR", type=Path, default=Path("derivations"),
                        help="folder written by 'derive' (default: derivations)")
    report.add_argument("--out", metavar="FILE.html", type=Path,
                        default=Path("build/derivations.html"),
                        help="output file (default: build/derivations.html)")
    report.set_defaults(handler=_cmd_report)

    gains = sub.add_parser(
        "gains",
        help="print the SEFF gains K of u = -K @ x_e",
        description="Print the numeric SEFF state and external-force feedback gains.",
        epilog=_GAINS_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    gains.add_argument(
        "--params",
        metavar="simulation|experiment|FILE.toml",
        required=True,
        help="actuator parameters: a preset of Table 1 or a TOML file (SI units)",
    )
    gains.add_argument(
        "--k-des",
        metavar="K",
        type=parse_stiffness,
        required=True,
        help=f"desired stiffness k_des > 0, {_STIFFNESS_HELP}",
    )
    gains.add_argument(
        "--b-des",
        metavar="B",
        type=parse_damping,
        default=None,
        help=f"desired damping b_des >= 0 of a Voigt model, {_DAMPING_HELP}; "
        "omit it for a pure spring",
    )
    gains.add_argument(
        "--P",
        metavar="P",
        type=parse_real,
        required=True,
        help="motor-side tuning P in N/m (same role as Lambda_P k), e.g. 4000",
    )
    gains.add_argument(
        "--D",
        metavar="D",
        type=parse_real,
        required=True,
        help="motor-side tuning D in N s/m (same role as Lambda_D k), e.g. 60",
    )
    gains.add_argument(
        "--json",
        action="store_true",
        help="print one line of JSON instead of a table",
    )
    gains.set_defaults(handler=_cmd_gains)
    return parser


# ---------------------------------------------------------------------------------------
# Commands
# ---------------------------------------------------------------------------------------
def _progress_printer(start: float, quiet: bool = False) -> Callable[[str], None]:
    """Progress lines ``[  1.2 s] message`` on stderr (none when ``quiet``)."""

    def progress(message: str) -> None:
        if not quiet:
            print(f"[{time.perf_counter() - start:6.1f} s] {message}", file=sys.stderr,
                  flush=True)

    return progress


def _check_out_folder(out_dir: Path) -> None:
    """Refuse an ``--out`` folder that is an existing file (before any work is done)."""
    if out_dir.exists() and not out_dir.is_dir():
        raise CliError(f"--out {str(out_dir)!r} exists and is not a folder; give a folder")


def _write_and_report(out_dir: Path, write: Callable[[Callable[[str], None]], list[Path]]
                      ) -> int:
    """Run ``write(progress)`` into ``out_dir``; print the files and the elapsed time."""
    _check_out_folder(out_dir)
    start = time.perf_counter()
    try:
        written = write(_progress_printer(start))
    except OSError as exc:
        raise CliError(f"cannot write to --out {str(out_dir)!r}: {exc}") from None
    for path in written:
        print(path)
    print(f"wrote {len(written)} file(s) to {out_dir} in {time.perf_counter() - start:.1f} s")
    return 0


def _cmd_derive(args: argparse.Namespace) -> int:
    from sea_codegen.errata.writer import write_derivations

    return _write_and_report(args.out, lambda progress: write_derivations(args.out, progress))


def _cmd_generate(args: argparse.Namespace) -> int:
    from sea_codegen.codegen.emit import default_designs, write_generated

    _check_out_folder(args.out)
    designs = default_designs(SeaParams.load(args.params), args.Ts)
    return _write_and_report(
        args.out, lambda progress: write_generated(args.out, designs, progress))


def _cmd_simulate(args: argparse.Namespace) -> int:
    from sea_codegen.derive.paper import table2 as paper_table2
    from sea_codegen.sim.run import table2

    params = SeaParams.load(args.params)
    start = time.perf_counter()

    progress = _progress_printer(start, quiet=args.json)

    rows, _ = table2(params, seed=args.seed, backend=args.backend, bic_law=args.bic_law,
                     progress=progress)
    if args.json:
        print(json.dumps({"rows": [r.as_json_dict() for r in rows]}))
        return 0
    paper = paper_table2() if args.params == "simulation" else {}
    print(f"{'case':11s} {'controller':10s} {'k err %':>8s} {'b err %':>8s} {'M err %':>8s}"
          f" {'u rms N':>8s}   paper (k, b, M) %")
    for r in rows:
        ref = paper.get((r.case, r.controller))
        ref_txt = "" if ref is None else ", ".join(f"{v:.2f}" for v in ref)
        stab = "" if r.stable else "  UNSTABLE"
        print(f"{r.case:11s} {r.controller:10s} {r.k_err_pct:8.2f} {r.b_err_pct:8.2f} "
              f"{r.M_err_pct:8.2f} {r.u_rms:8.3f}   {ref_txt}{stab}")
    print(f"({len(rows)} runs of 4 s in {time.perf_counter() - start:.1f} s; errors against "
          "k_des, the desired damping (B_l or b_des) and M_l)")
    return 0


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from sea_codegen.analysis.figures import write_reproduction

    return _write_and_report(
        args.out, lambda progress: write_reproduction(args.out, seed=args.seed,
                                                      progress=progress))


def _cmd_tune(args: argparse.Namespace) -> int:
    from sea_codegen.analysis.tuning import region_figure, tune

    params = SeaParams.load(args.params)
    k_des = _resolve(args.k_des, params, "--k-des", "N/m")
    if args.plot is not None:
        folder = args.plot.parent
        if not folder.is_dir():
            raise CliError(f"--plot {str(args.plot)!r}: folder {str(folder)!r} does not exist; "
                           "create it or give another path")
        if args.plot.is_dir():
            raise CliError(f"--plot {str(args.plot)!r} is a folder; give a file like region.png")
    start = time.perf_counter()

    progress = _progress_printer(start, quiet=args.json)

    result = tune(params, k_des, args.uncertainty, progress=progress)
    if args.plot is not None:
        try:
            region_figure(params, k_des, args.uncertainty, args.plot, progress=progress)
        except OSError as exc:
            raise CliError(f"cannot write --plot {str(args.plot)!r}: {exc}") from None
    if args.json:
        print(json.dumps(result.as_json_dict()))
        return 0 if result.passive else 2
    if not result.passive:
        print(f"{PROG}: {result.reason}", file=sys.stderr)
        return 2
    print(f"P = {result.P:.6g} N/m, D = {result.D:.6g} N s/m for k_des = {k_des:g} N/m "
          f"(motor mode {result.f_motor_hz:g} Hz, damping {result.zeta:g})")
    print(f"stable and passive over the box: margin min Re I = {result.margin:.4g} N s/m, "
          f"largest spectral radius {result.rho_max:.5f}")
    if args.plot is not None:
        print(f"region: {args.plot}")
    return 0


def _cmd_passive_limit(args: argparse.Namespace) -> int:
    from sea_codegen.analysis.tuning import max_passive_kdes

    params = SeaParams.load(args.params)
    print(f"{'controller':10s} {'max passive k_des':>18s}   min Re I(jw) [N s/m] per k_des/k")
    for kind in ("BIC", "BIC-AF", "SEFF"):
        k_max, trials = max_passive_kdes(kind, params)  # type: ignore[arg-type]
        detail = "  ".join(
            f"{t['multiple']:g}k:{t['min_re']:.3g}" if math.isfinite(t["min_re"])
            else f"{t['multiple']:g}k:unstable" for t in trials)
        print(f"{kind:10s} {k_max:12.6g} N/m ({k_max / params.k:g}k)   {detail}")
    return 0


def _cmd_model_errors(args: argparse.Namespace) -> int:
    from sea_codegen.analysis.modelerr import check_conditions, format_report

    reports, summary = check_conditions(args.draws, seed=args.seed)
    print(format_report(reports, summary))
    return 0


def _cmd_report(args: argparse.Namespace) -> int:
    from sea_codegen.errata.html import write_report

    result = write_report(args.derivations, args.out)
    print(args.out)
    print(f"{result.converted} formula(s) converted to MathML, {result.failed} kept as LaTeX "
          "code (not convertible)")
    return 0


def _resolve(amount: Amount, params: SeaParams, option: str, unit: str) -> float:
    value = amount.resolve(params)
    if not math.isfinite(value):
        raise CliError(
            f"{option} {amount.describe()} is too large ({value} {unit}); give a smaller value"
        )
    return value


def _cmd_gains(args: argparse.Namespace) -> int:
    params = SeaParams.load(args.params)
    k_des = _resolve(args.k_des, params, "--k-des", "N/m")
    b_des = None if args.b_des is None else _resolve(args.b_des, params, "--b-des", "N s/m")

    from sea_codegen.numeric.gains import seff_gains

    result = seff_gains(params, k_des, args.P, args.D, b_des=b_des)
    if args.json:
        print(json.dumps(result.as_json_dict()))
    else:
        print(format_gains(result, params_label=args.params))
    return 0


def format_gains(gains: SeffGains, params_label: str = "") -> str:
    """Return the human-readable table printed by ``sea-codegen gains``.

    Parameters
    ----------
    gains : SeffGains
        Result of :func:`sea_codegen.numeric.gains.seff_gains`.
    params_label : str
        Where the parameters came from (preset name or file), shown in the header.

    Returns
    -------
    str
        Several lines, no trailing newline.
    """
    lines = [
        f"law:        {gains.law}",
        "convention: u = -K @ x_e   (u = f_m [N])",
        "",
        f"  {'state':<10} {'[unit]':<7} {'gain':>16}  unit",
    ]
    for name, value in zip(gains.state, gains.K, strict=True):
        state_unit = f"[{STATE_UNITS.get(name, '?')}]"
        lines.append(
            f"  {name:<10} {state_unit:<7} {float(value):>16.10g}  {GAIN_UNITS.get(name, '?')}"
        )
    lines.append("")
    lines.append(f"k_des = {gains.k_des:.10g} N/m")
    b_des = "none (pure spring)" if gains.b_des is None else f"{gains.b_des:.10g} N s/m"
    lines.append(f"b_des = {b_des}")
    source = f" ({params_label})" if params_label else ""
    lines.append(f"params{source}:")
    for name, value in gains.params.as_dict().items():
        lines.append(f"  {name:<4} = {value:.10g} {UNITS[name]}")
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------
# Entry point
# ---------------------------------------------------------------------------------------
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
    try:
        args = parser.parse_args(argv)
    except _UsageError as exc:
        message = str(exc)
        if "expected one argument" in message:
            message += " (write a negative value with '=', e.g. --P=-100)"
        return _fail(f"{message}; see '{exc.prog} --help'")
    except SystemExit as exc:  # --help, --version
        return exc.code if isinstance(exc.code, int) else 0
    handler: Callable[[argparse.Namespace], int] | None = getattr(args, "handler", None)
    if handler is None:
        return _fail("choose a command: derive, generate or gains; simulate or reproduce "
                     "for the Sec. 6 simulations; tune or model-errors for robustness; "
                     f"see '{PROG} --help'")
    try:
        return handler(args)
    except SeaCodegenError as exc:
        return _fail(" ".join(str(exc).split()))


if __name__ == "__main__":
    sys.exit(main())
