"""The value types of the command line: the functions argparse calls as ``type=`` to turn
an option's text into a value.

Each returns the value in SI units (or the spec a command turns into one) and raises
:class:`argparse.ArgumentTypeError` with a one-line message that says what to write
instead; :class:`~sea_codegen.cli.options.Parser` prints it after the option's name (exit
code 2). Integers (``--seed``, ``--draws``, ``--jobs``), forces and times, amounts that may
be multiples of a model parameter (``--k-des 2k``), percentages, the inputs of a run
(``--input``, ``--excite-u``, ``--reference``, ``--environment``), the sensor set
(``--sensors``) and the options of ``identify`` and ``robustness``.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from sea_codegen.cli.inputs import INPUT_HINT, ExciteSpec, InputSpec
from sea_codegen.cli.motion import REFERENCE_HINT
from sea_codegen.errors import IdentificationError
from sea_codegen.kinds import ROTARY
from sea_codegen.params import FIELDS

if TYPE_CHECKING:
    from sea_codegen.params import SeaParams
    from sea_codegen.sensors import SensorSet
    from sea_codegen.sim.loop import Environment

MIN_DRAWS = 10
MAX_DRAWS = 1_000_000
MAX_DURATION = 600.0
"""[s]: the longest run (600 000 ticks at 1 kHz)."""
_MAX_TS = 0.1
"""[s]: the slowest sample time ``--Ts`` takes."""

_STIFFNESS_HINT = ("write N/m like 7716 (N m/rad for a rotary joint), or a multiple of the "
                   "spring stiffness k like 2k, 0.5k, k")
_DAMPING_HINT = ("write N s/m like 9.866 (N m s/rad for a rotary joint), or a multiple of the "
                 "load damping B_l like 2Bl, 0.5Bl, Bl")
_REAL_HINT = "write a finite number like 4000 (a negative one as --P=-100)"
_TS_HINT = "write the sample time in seconds like 0.001 (1 kHz) or 0.0005"
_EXCITE_HINT = "write multisine:RMS,F0-F1 or chirp:AMPLITUDE,F0-F1, e.g. multisine:5,0.5-50"


# ---------------------------------------------------------------------------------------
# Counts and the force limit
# ---------------------------------------------------------------------------------------
def _integer(text: str, low: int, high: int | None, example: str) -> int:
    """``text`` as an integer in [low, high] (no upper bound: None); ``example`` ends the
    messages ("write a seed like 0 or 3")."""
    try:
        value = int(text.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer; {example}") from None
    if high is None and value < low:
        raise argparse.ArgumentTypeError(f"must be >= {low}, got {text!r}; {example}")
    if high is not None and not low <= value <= high:
        raise argparse.ArgumentTypeError(
            f"must be between {low} and {high}, got {text!r}; {example}")
    return value


def parse_seed(text: str) -> int:
    """Parse ``--seed``: an integer >= 0.

    Raises
    ------
    argparse.ArgumentTypeError
        If ``text`` is not a non-negative integer.
    """
    return _integer(text, 0, None, "write a seed like 0 or 3")


def parse_jobs(text: str) -> int:
    """Parse ``--jobs``: an integer >= 1 (worker processes; 1: all in this process).

    Raises
    ------
    argparse.ArgumentTypeError
        If ``text`` is not a positive integer.
    """
    return _integer(text, 1, None, "write a number of processes like 2 (1: this process only)")


def parse_draws(text: str) -> int:
    """Parse ``--draws`` of a Monte Carlo estimate: an integer in [10, 1000000].

    Raises
    ------
    argparse.ArgumentTypeError
        If ``text`` is not an integer in that range.
    """
    return _integer(text, MIN_DRAWS, MAX_DRAWS, "write a count like 10000 (not 1e4)")


def parse_search_draws(text: str) -> int:
    """Parse ``--draws`` of a search over a box, besides its corners: an integer in
    [0, 1000000] (0: the corners and the nominal point only).

    Raises
    ------
    argparse.ArgumentTypeError
        If ``text`` is not an integer in that range.
    """
    return _integer(text, 0, MAX_DRAWS, "write a count like 16 (0: the corners only)")


def parse_force_limit(text: str) -> float:
    """``--u-max N``: a finite force limit > 0 [N], or ``none`` (no limit: inf)."""
    if text.strip().lower() == "none":
        return math.inf
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a force > 0 in N or 'none', got {text!r}")
    return value


# ---------------------------------------------------------------------------------------
# Numbers, amounts (SI or a multiple of a model parameter), percentages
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


def _parse_number(text: str, hint: str, typed: str | None = None) -> float:
    """``float(text)``, finite; a message quotes ``typed`` (what the user wrote, of which
    ``text`` may be the number part) or, without it, ``text``."""
    shown = text if typed is None else typed
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{shown!r} is not a number; {hint}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be finite, got {shown!r}; {hint}")
    return value


def _parse_amount(text: str, suffixes: tuple[str, ...], per: str, hint: str) -> Amount:
    stripped = text.strip()
    for suffix in suffixes:
        if stripped.endswith(suffix):
            factor_text = stripped[: -len(suffix)].strip().removesuffix("*").strip()
            if not factor_text:
                return Amount(1.0, per)
            return Amount(_parse_number(factor_text, hint, typed=text), per)
    return Amount(_parse_number(stripped, hint, typed=text))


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


def parse_percent(text: str, example: str) -> float:
    """``12.5%`` → 0.125 (any finite value; the caller checks its range); ``example`` is the
    percentage the message suggests."""
    v = text.strip()
    if not v.endswith("%"):
        raise argparse.ArgumentTypeError(f"{v!r}: give a percentage such as {example}")
    try:
        x = float(v[:-1]) / 100.0
    except ValueError:
        raise argparse.ArgumentTypeError(f"{v!r} is not a percentage") from None
    if not math.isfinite(x):
        raise argparse.ArgumentTypeError(f"{v!r} is not a finite percentage")
    return x


def parse_uncertainty(text: str) -> dict[str, float]:
    """``20%`` (the five parameters of ``[sea]``), ``k=10%,M_l=30%`` (per parameter), the
    actuator's ``delay=20%`` and ``force_bandwidth=30%`` (per name only), or a mix such as
    ``4%,delay=50%`` (a bare percentage: the five) → relative errors, in the package's
    names (a rotary joint's names too: ``J_m=5%`` is ``M_m=5%``)."""
    from sea_codegen.design import HARDWARE_SCALED

    rotary = dict(zip(ROTARY.params, FIELDS, strict=True))

    def pct(v: str) -> float:
        v = v.strip()
        x = parse_percent(v, "20%")
        if not 0.0 <= x < 1.0:
            raise argparse.ArgumentTypeError(f"{v!r}: must be in [0%, 100%)")
        return x

    names = (*FIELDS, *HARDWARE_SCALED)
    out: dict[str, float] = {}
    for part in text.split(","):
        if not part.strip():
            raise argparse.ArgumentTypeError(
                f"{text!r} has an empty entry; write k=10%,M_l=30% (no trailing comma)")
        if "=" not in part:
            out |= dict.fromkeys(FIELDS, pct(part))
            continue
        name, _, val = part.partition("=")
        name = rotary.get(name.strip(), name.strip())
        if name not in names:
            raise argparse.ArgumentTypeError(
                f"unknown parameter {name!r}; use {', '.join(names)} (e.g. k=10%,M_l=30%)")
        out[name] = pct(val)
    return out


_DELAY_HINT = ("write the delay in seconds like 0.0002, in ms or us like 0.2ms or 200us, or "
               "as a fraction of the sample time like 0.5Ts")


def parse_delay(text: str) -> Amount:
    """``--delay``: from sampling to the force acting, in s (``0.0002``), ``ms``, ``us``, or
    a multiple of the sample time (``0.5Ts``, ``Ts``: an :class:`Amount` per ``"Ts"``);
    >= 0 (``<= Ts`` is the design's check)."""
    stripped = text.strip()
    for suffix, scale in (("ms", 1e-3), ("us", 1e-6), ("µs", 1e-6)):
        if stripped.endswith(suffix):
            amount = Amount(scale * _parse_number(stripped[:-len(suffix)], _DELAY_HINT, text))
            break
    else:
        amount = _parse_amount(stripped, ("Ts",), "Ts", _DELAY_HINT)
    if amount.value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text!r}; {_DELAY_HINT}")
    return amount


_BANDWIDTH_HINT = ("write the force loop's bandwidth in Hz like 1000 or 1kHz, or none for an "
                   "ideal force source")


def parse_force_bandwidth(text: str) -> float | None:
    """``--force-bandwidth``: the drive's force-loop bandwidth in Hz (``1000``, ``1kHz``),
    > 0; ``none`` → None (an ideal force source)."""
    stripped = text.strip()
    if stripped.lower() in ("none", "ideal", "inf"):
        return None
    scale = 1e3 if stripped.endswith("kHz") else 1.0
    number = stripped.removesuffix("kHz").removesuffix("Hz")
    value = scale * _parse_number(number, _BANDWIDTH_HINT, text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be > 0 Hz, got {text!r}; {_BANDWIDTH_HINT}")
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


def parse_band(text: str) -> tuple[float, float]:
    """``--band LOW,HIGH`` [Hz]."""
    parts = text.split(",")
    if len(parts) != 2:
        raise argparse.ArgumentTypeError(f"{text!r}: write the band as LOW,HIGH in Hz, "
                                         "e.g. 0.1,10")
    lo, hi = (parse_real(p) for p in parts)
    if not 0 < lo < hi:
        raise argparse.ArgumentTypeError(f"{text!r}: need 0 < LOW < HIGH [Hz], e.g. 0.1,10")
    return lo, hi


def parse_tolerance(text: str) -> float:
    """``--band-tolerance 10%``: a relative error as a percentage, > 0."""
    x = parse_percent(text, "10%")
    if not x > 0.0:
        raise argparse.ArgumentTypeError(f"{text!r}: must be a percentage > 0%")
    return x


# ---------------------------------------------------------------------------------------
# The inputs of a run (simulate)
# ---------------------------------------------------------------------------------------
def parse_input(text: str, hint: str = INPUT_HINT) -> InputSpec:
    """Parse ``--input``: ``chirp``, ``step``, ``sine:F_HZ`` (F > 0, finite) or a CSV path
    (``hint``: what the message for none of them suggests).

    Raises
    ------
    argparse.ArgumentTypeError
        For a malformed ``sine:`` or a value that is none of them.
    """
    value = text.strip()
    if value in ("chirp", "step", "none"):
        return InputSpec(value)  # type: ignore[arg-type]
    if value.lower().startswith("sine"):
        _, sep, freq = value.partition(":")
        if not sep or not freq.strip():
            raise argparse.ArgumentTypeError(
                f"{text!r}: give the sine's frequency in Hz as sine:F_HZ, e.g. sine:2")
        try:
            f = float(freq)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{text!r}: {freq.strip()!r} is not a frequency; write sine:F_HZ, e.g. "
                "sine:2") from None
        if not (math.isfinite(f) and f > 0):
            raise argparse.ArgumentTypeError(
                f"{text!r}: the frequency must be finite and > 0 Hz, e.g. sine:2")
        return InputSpec("sine", freq_hz=f)
    if value.lower().endswith(".csv"):
        return InputSpec("csv", path=Path(value))
    raise argparse.ArgumentTypeError(f"{text!r} is not an input; {hint}")


def _positive(text: str, what: str, unit: str, example: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not a number; give {what} in {unit}, e.g. {example}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be finite, got {text!r}; e.g. {example}")
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be > 0 {unit}, got {text!r}; e.g. {example}")
    return value


def parse_amplitude(text: str) -> float:
    """Parse ``--amplitude``: a force in N, finite and > 0."""
    return _positive(text, "the force amplitude", "N", "5")


def parse_duration(text: str) -> float:
    """Parse ``--duration``: seconds, finite, > 0 and at most :data:`MAX_DURATION`."""
    value = _positive(text, "the duration", "s", "4")
    if value > MAX_DURATION:
        raise argparse.ArgumentTypeError(
            f"{value:g} s is longer than the {MAX_DURATION:g} s a run may take; e.g. 4")
    return value


def parse_excite(text: str) -> ExciteSpec:
    """Parse ``--excite-u KIND:AMPLITUDE,F0-F1`` (amplitude > 0 N, 0 < F0 < F1 Hz).

    Raises
    ------
    argparse.ArgumentTypeError
        For another kind or a malformed or out-of-range number.
    """
    kind, sep, rest = text.strip().partition(":")
    amp, comma, band = rest.partition(",")
    lo, dash, hi = band.partition("-")
    if kind not in ("multisine", "chirp") or not (sep and comma and dash):
        raise argparse.ArgumentTypeError(f"{text!r} is not an excitation; {_EXCITE_HINT}")
    try:
        a, f0, f1 = float(amp), float(lo), float(hi)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: not a number; {_EXCITE_HINT}") from None
    if not (all(math.isfinite(v) for v in (a, f0, f1)) and a > 0 and 0 < f0 < f1):
        raise argparse.ArgumentTypeError(
            f"{text!r}: needs an amplitude > 0 N and 0 < F0 < F1 Hz; {_EXCITE_HINT}")
    return ExciteSpec(kind, a, f0, f1)  # type: ignore[arg-type]


def parse_reference(text: str) -> InputSpec:
    """Parse ``--reference`` as ``--input`` (chirp, step, sine:F_HZ, FILE.csv).

    Raises
    ------
    argparse.ArgumentTypeError
        For ``none`` or a value that is none of them.
    """
    spec = parse_input(text, REFERENCE_HINT)
    if spec.kind == "none":
        raise argparse.ArgumentTypeError(f"{text!r}: drop --reference for none; "
                                         f"{REFERENCE_HINT}")
    return spec


def parse_ref_amplitude(text: str) -> float:
    """``--ref-amplitude`` [m] (a rotary joint's [rad]), finite and > 0, at most the
    longest travel of an actuator kind (10 turns of a rotary joint); the design's own
    travel (1 m for a linear actuator) is checked when the reference is made
    (:func:`sea_codegen.cli.motion.reference_trajectory`)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not a number; give the amplitude in metres, e.g. 0.003") from None
    if not (math.isfinite(value) and 0 < value <= 1.0):
        if math.isfinite(value) and 0 < value <= ROTARY.travel:
            return value  # a rotary joint's several turns; a linear design refuses it later
        raise argparse.ArgumentTypeError(
            f"{text!r}: the amplitude must be > 0 and at most 1 m (SI: 3 mm is 0.003; a "
            f"rotary joint's at most {ROTARY.travel_text})")
    return value


def parse_environment(text: str) -> Environment:
    """Parse ``--environment K_ENV,B_ENV`` (k_env > 0 N/m, b_env >= 0 N s/m).

    Raises
    ------
    argparse.ArgumentTypeError
        For a malformed or out-of-range value.
    """
    from sea_codegen.sim.loop import Environment

    k_txt, sep, b_txt = text.strip().partition(",")
    hint = "write K_ENV,B_ENV in N/m and N s/m, e.g. 1000,5"
    if not sep or "," in b_txt:
        raise argparse.ArgumentTypeError(f"{text!r}: give two values; {hint}")
    try:
        k_env, b_env = float(k_txt), float(b_txt)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: not a number; {hint}") from None
    if not (math.isfinite(k_env) and math.isfinite(b_env) and k_env > 0 and b_env >= 0):
        raise argparse.ArgumentTypeError(
            f"{text!r}: needs k_env > 0 N/m and b_env >= 0 N s/m; {hint}")
    return Environment(k_env=k_env, b_env=b_env)


# ---------------------------------------------------------------------------------------
# identify and robustness
# ---------------------------------------------------------------------------------------
def parse_estimate(text: str) -> tuple[str, ...]:
    """Parse ``identify --estimate force_bandwidth,coulomb_m``: the bench's quantities
    fitted beside the five parameters and the delay
    (:data:`sea_codegen.analysis.identify.space.OPTIONAL`).

    Raises
    ------
    argparse.ArgumentTypeError
        For a name that is not one of them, or none.
    """
    from sea_codegen.analysis.identify.space import OPTIONAL

    names = tuple(dict.fromkeys(n.strip() for n in text.split(",") if n.strip()))
    bad = [n for n in names if n not in OPTIONAL]
    if bad or not names:
        what = f"unknown {', '.join(repr(n) for n in bad)}" if bad else "nothing given"
        raise argparse.ArgumentTypeError(
            f"{what}: give one or both of {', '.join(OPTIONAL)} separated by a comma "
            "(the delay is always estimated; --delay gives it instead)")
    return names


def parse_log_columns(text: str) -> dict[str, str]:
    """Parse ``identify --columns QUANTITY=HEADER,...``
    (:func:`sea_codegen.analysis.identify.log.parse_columns`): the log's column of each quantity.

    Raises
    ------
    argparse.ArgumentTypeError
        With the message of the :class:`~sea_codegen.errors.IdentificationError` it raises.
    """
    from sea_codegen.analysis.identify.log import parse_columns

    try:
        return parse_columns(text)
    except IdentificationError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def parse_holdout(text: str) -> float:
    """Parse ``identify --holdout``: the fraction of the log held out of the fit, in [0, 0.5).

    Raises
    ------
    argparse.ArgumentTypeError
        If ``text`` is not a number in that range.
    """
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number; give a fraction such as "
                                         "0.25") from None
    if not (math.isfinite(value) and 0.0 <= value < 0.5):
        raise argparse.ArgumentTypeError(f"must be in [0, 0.5), got {text!r}; e.g. 0.25")
    return value


def parse_resolution(text: str) -> float:
    """``--resolution 0.5%``: a percentage in (0, 50)."""
    x = parse_percent(text, "0.5%")
    if not 0.0 < x < 0.5:
        raise argparse.ArgumentTypeError(f"{text!r}: must be in (0%, 50%)")
    return x


def parse_budget(text: str) -> float:
    """``--u-noise-max N``, ``--x-noise-max M``: a finite number > 0."""
    value = parse_real(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text!r}")
    return value


def parse_radius(text: str) -> float:
    """``--rho-max R``: a spectral radius in (0, 1)."""
    value = parse_real(text)
    if not 0.0 < value < 1.0:
        raise argparse.ArgumentTypeError(f"must be in (0, 1), got {text!r}")
    return value


def parse_sensors(text: str) -> SensorSet:
    """``--sensors motor_encoder,load_encoder``: the sensor set the SEFF step reads
    (:class:`~sea_codegen.sensors.SensorSet`; the motor encoder in every set)."""
    from sea_codegen.errors import EstimatorError
    from sea_codegen.sensors import SENSOR_NAMES, SensorSet

    try:
        return SensorSet.parse(text)
    except EstimatorError as exc:
        raise argparse.ArgumentTypeError(
            f"{exc}; write a comma-separated list of {', '.join(SENSOR_NAMES)}, e.g. "
            "motor_encoder,load_encoder") from None
