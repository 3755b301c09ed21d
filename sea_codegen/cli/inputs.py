"""Inputs of ``sea-codegen simulate`` for one design: what ``--input`` and ``--excite-u``
asked for (:class:`InputSpec`, :class:`ExciteSpec`; their parsers are
:mod:`sea_codegen.cli.types`) and the signals they become (:mod:`sea_codegen.sim.signals`),
a force file, the checks of a run, the design as a JSON-able dict and the output files'
checks."""

from __future__ import annotations

import csv
import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
import numpy.typing as npt

from sea_codegen.errors import CliError
from sea_codegen.kinds import LINEAR, ActuatorKind, unit_help
from sea_codegen.laws import Law
from sea_codegen.sim import signals

if TYPE_CHECKING:
    from sea_codegen.design import Design

Array = npt.NDArray[np.float64]
Signal = Literal["chirp", "step", "sine", "csv", "none"]

STEP_TIME = 0.5
"""[s] when ``--input step`` switches the force on."""
DEFAULT_AMPLITUDE = 5.0
"""[N] of the chirp, step and sine (5 N in Sec. 6)."""
DEFAULT_DURATION = 4.0
"""[s] of a run (4 s in Sec. 6)."""
MIN_TICKS = 10
"""The fewest controller ticks a run may have (the identification fits three numbers)."""
INPUT_HELP = ("the external force f_ext(t) [N] (a rotary joint's torque tau_ext(t) [N m]): "
              "chirp (the Sec. 6 chirp, 0.5-5.5 Hz over 2 s, rising on at the same 2.5 Hz/s "
              "after: 10.5 Hz at 4 s), step (a step at "
              f"t = {STEP_TIME:g} s), sine:F_HZ "
              "(e.g. sine:2), FILE.csv with columns t [s] and f_ext [N] (tau_ext [N m]) "
              "(linearly "
              "interpolated, 0 outside), or none (a free load; with --excite-u); default "
              "chirp")
INPUT_HINT = ("write chirp, step, sine:F_HZ (e.g. sine:2), none or a CSV file with columns "
               "t, f_ext")
EXCITE_HELP = ("a known motor force added to the controller's output, logged in u (an "
               "identification run, docs/identification.md): multisine:RMS,F0-F1 (random "
               "phases from --seed, lines F0..F1 Hz spaced 1/duration, RMS in "
               f"{unit_help('force')}) or "
               "chirp:AMPLITUDE,F0-F1 (one logarithmic sweep F0 -> F1 Hz over the run); "
               "e.g. multisine:5,0.5-50")


@dataclass(frozen=True)
class InputSpec:
    """What ``--input`` asked for: a signal kind, the sine's frequency [Hz], the file."""

    kind: Signal
    freq_hz: float | None = None
    path: Path | None = None

    def describe(self, duration: float) -> str:
        """A short text such as ``"sine 2 Hz"`` or ``"f.csv"``; the chirp's gives the
        frequencies it reaches over a run of ``duration`` [s]
        (:func:`~sea_codegen.sim.signals.chirp_label`)."""
        if self.kind == "chirp":
            from sea_codegen.sim.signals import chirp_label

            return chirp_label(duration)
        if self.kind == "step":
            return f"step at t = {STEP_TIME:g} s"
        if self.kind == "sine":
            return f"sine {self.freq_hz:g} Hz"
        if self.kind == "none":
            return "none (free load)"
        return f"file {self.path}"

    def as_json_dict(self) -> dict[str, Any]:
        return {"signal": self.kind, "freq_hz": self.freq_hz,
                "file": None if self.path is None else str(self.path)}


def read_force_csv(path: Path, value: tuple[str, str] = ("f_ext", "N"),
                   option: str = "--input", hint: str = INPUT_HINT) -> tuple[Array, Array]:
    """The samples (t [s], f_ext [N]) of a force file: a header line naming the columns
    ``t`` and ``f_ext`` (units in brackets allowed, ``t [s]``; other columns ignored), then
    at least two rows of finite numbers with t strictly increasing. ``value`` (name, unit)
    names another column (``("x_lr", "m")`` for ``--reference``), ``option`` and ``hint``
    the option in the messages.

    Raises
    ------
    CliError
        For a missing or unreadable file, missing columns, a bad or non-finite value, or
        t not increasing; the message names the file (and the line).
    """
    where = f"{option} {str(path)!r}"
    col, unit = value
    try:
        with path.open(encoding="utf-8", newline="") as fh:
            rows = [(line, r) for line, r in enumerate(csv.reader(fh), start=1)
                    if r and any(v.strip() for v in r)]
    except FileNotFoundError:
        raise CliError(f"{where}: no such file; {hint}") from None
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise CliError(f"{where}: cannot read it ({exc})") from None
    if not rows:
        raise CliError(f"{where} is empty; give a header line 't [s],{col} [{unit}]' and "
                       "rows")
    from sea_codegen.analysis.traces import column_name

    header = rows[0][1]
    names = [column_name(h)[0] for h in header]
    missing = [c for c in ("t", col) if c not in names]
    if missing:
        raise CliError(f"{where} has no column {' or '.join(missing)} (its header: "
                       f"{','.join(header)}); the first line must name the columns "
                       f"t [s] and {col} [{unit}]")
    it, jf = names.index("t"), names.index(col)
    for j, want in ((it, "s"), (jf, unit)):
        given = column_name(header[j])[1]
        if given is not None and given.replace(" ", "") != want.replace(" ", ""):
            raise CliError(f"{where}: column {names[j]} is in [{given}]; SI units are "
                           f"expected, {names[j]} [{want}]: convert the column (and its "
                           "header)")
    t: list[float] = []
    f: list[float] = []
    lines: list[int] = []
    for line, row in rows[1:]:
        lines.append(line)
        if len(row) != len(names):
            raise CliError(f"{where}: line {line} has {len(row)} fields, the header "
                           f"{len(names)}")
        for j, out in ((it, t), (jf, f)):
            try:
                v = float(row[j])
            except ValueError:
                raise CliError(f"{where}: line {line}: {row[j].strip()!r} is not a number"
                               ) from None
            if not math.isfinite(v):
                raise CliError(f"{where}: line {line}: {names[j]} must be finite, got "
                               f"{row[j].strip()!r}")
            out.append(v)
    if len(t) < 2:
        raise CliError(f"{where} needs at least two rows (t, {col}) to interpolate, "
                       f"has {len(t)}")
    ta = np.asarray(t, dtype=np.float64)
    bad = np.flatnonzero(np.diff(ta) <= 0)
    if bad.size:
        raise CliError(f"{where}: t must increase strictly; line {lines[bad[0] + 1]} has t = "
                       f"{float(ta[bad[0] + 1])!r} after {float(ta[bad[0]])!r}")
    return ta, np.asarray(f, dtype=np.float64)


def force_signal(spec: InputSpec, amplitude: float | None,
                 units: ActuatorKind = LINEAR) -> Callable[[Array], Array]:
    """``f_ext(t)`` [N] of ``spec``, vectorised over t [s] (``amplitude`` [N], default
    :data:`DEFAULT_AMPLITUDE`; refused for a file, which gives the force itself); for a
    rotary joint (``units``) the torque ``tau_ext`` [N m], a file's column named so.

    Raises
    ------
    CliError
        For ``--amplitude`` with a file, or a bad file (:func:`read_force_csv`).
    """
    if spec.kind == "none":
        if amplitude is not None:
            raise CliError("--amplitude does not apply to --input none (no external force); "
                           "drop it (--excite-u sets the motor excitation's amplitude)")
        return lambda t: np.zeros_like(np.asarray(t, dtype=np.float64))
    if spec.kind == "csv":
        if amplitude is not None:
            raise CliError("--amplitude does not apply to --input FILE.csv (the file gives "
                           "f_ext in N); drop it or scale the file")
        assert spec.path is not None
        col = units.name_of("f_ext")
        ts, fs = read_force_csv(spec.path, (col, units.force), hint=INPUT_HINT.replace(
            "f_ext", col))
        return lambda t: np.interp(t, ts, fs, left=0.0, right=0.0)
    a = DEFAULT_AMPLITUDE if amplitude is None else amplitude
    if spec.kind == "chirp":
        return lambda t: signals.chirp(t, amplitude=a)
    if spec.kind == "step":
        return signals.step(a, STEP_TIME)
    assert spec.freq_hz is not None
    return signals.sine(a, spec.freq_hz)


def check_run(spec: InputSpec, duration: float, Ts: float,
              force: Callable[[Array], Array], excite: ExciteSpec | None = None,
              reference: bool = False) -> None:
    """Refuse a run that is too short for its sample time, a sine or an excitation above
    the Nyquist frequency and a force that is zero over the whole run (unless ``excite``
    moves the motor or a position ``reference`` moves the load)."""
    n = round(duration / Ts)
    if n < MIN_TICKS:
        raise CliError(f"--duration {duration:g} s is {n} tick(s) of Ts = {Ts:g} s; give at "
                       f"least {MIN_TICKS * Ts:g} s")
    if spec.kind == "sine" and spec.freq_hz is not None and spec.freq_hz >= 0.5 / Ts:
        raise CliError(f"--input sine:{spec.freq_hz:g} is at or above the Nyquist frequency "
                       f"{0.5 / Ts:g} Hz of Ts = {Ts:g} s; give a lower frequency")
    if excite is not None:
        if excite.f1 >= 0.5 / Ts:
            raise CliError(f"--excite-u {excite.describe()} reaches the Nyquist frequency "
                           f"{0.5 / Ts:g} Hz of Ts = {Ts:g} s; give F1 below it")
        if excite.kind == "multisine" and excite.f1 < 1.0 / duration:
            raise CliError(f"--excite-u {excite.describe()}: the multisine's lines are "
                           f"spaced 1/duration = {1.0 / duration:g} Hz; give F1 above that "
                           "or a longer --duration")
        return
    if reference:
        return
    if not np.any(force(np.arange(n, dtype=np.float64) * Ts) != 0.0):
        hint = (f"the step comes at t = {STEP_TIME:g} s: give --duration > {STEP_TIME:g}"
                if spec.kind == "step" else "check the file's t column (seconds from 0)"
                if spec.kind == "csv" else "give --excite-u to move the motor instead"
                if spec.kind == "none" else "give another input")
        raise CliError(f"the external force is zero over the whole run of {duration:g} s, "
                       f"so there is nothing to identify; {hint}")


# ---------------------------------------------------------------------------------------
# The motor-force excitation of an identification run (--excite-u)
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ExciteSpec:
    """What ``--excite-u`` asked for: ``multisine`` (``amplitude`` its RMS [N]) or
    ``chirp`` (its amplitude [N]) over ``f0``-``f1`` [Hz]."""

    kind: Literal["multisine", "chirp"]
    amplitude: float
    f0: float
    f1: float

    def describe(self) -> str:
        """``"multisine:5,0.5-50"``: the option's text."""
        return f"{self.kind}:{self.amplitude:g},{self.f0:g}-{self.f1:g}"

    def as_json_dict(self) -> dict[str, Any]:
        return {"signal": self.kind, "amplitude": self.amplitude, "f0_hz": self.f0,
                "f1_hz": self.f1}


def excite_signal(spec: ExciteSpec, duration: float, seed: int
                  ) -> Callable[[Array], Array]:
    """The excitation ``r(t)`` [N] of ``spec`` for a run of ``duration`` [s]."""
    if spec.kind == "multisine":
        return signals.multisine(spec.amplitude, spec.f0, spec.f1, duration, seed)
    return signals.log_sweep(spec.amplitude, spec.f0, spec.f1, duration)


# ---------------------------------------------------------------------------------------
# The controller of one run
# ---------------------------------------------------------------------------------------
def _json_value(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value.name if isinstance(value, Law) else value


def design_dict(design: Design) -> dict[str, Any]:
    """The whole design as JSON-able dicts: ``sea``, ``controller`` (None without one;
    ``u_max`` None for no limit), ``estimator``, ``Ts`` [s], ``hardware`` (the bench's
    delay, force loop and friction; ``force_bandwidth`` None for an ideal force source);
    SI units as the TOML file. A rotary joint's ``sea`` holds its names (``J_m``, ...) and
    ``kind``, and the dict a ``drive`` (its ``[drive]``, None without one): every value is
    then in the rotary units (N m, rad, ...)."""
    c = design.controller
    sea: dict[str, Any] = design.sea.named()
    extra: dict[str, Any] = {}
    if not design.sea.kind.linear:
        sea["kind"] = design.sea.kind.name
        drive = design.sea.drive
        extra["drive"] = None if drive is None else drive.as_dict()
    return {
        "sea": sea, **extra,
        "controller": None if c is None else {
            f.name: _json_value(getattr(c, f.name)) for f in dataclasses.fields(c)
            if f.name != "actuator"},
        "estimator": {k: (list(design.estimator.sensors.names) if k == "sensors"
                          else _json_value(v))
                      for k, v in dataclasses.asdict(design.estimator).items()},
        "Ts": design.Ts,
        "hardware": dataclasses.asdict(design.hardware),
    }


def check_out_file(option: str, path: Path | None) -> None:
    """Refuse an output path whose folder does not exist or that is a folder."""
    if path is None:
        return
    if not path.parent.is_dir():
        raise CliError(f"{option} {str(path)!r}: folder {str(path.parent)!r} does not "
                       "exist; create it or give another path")
    if path.is_dir():
        raise CliError(f"{option} {str(path)!r} is a folder; give a file")


def check_out_design(option: str, path: Path | None) -> None:
    """:func:`check_out_file`, and refuse an existing file that is not a design
    sea-codegen wrote (:func:`sea_codegen.designfile.written_here`): a parameter or design
    file of the user's is never replaced."""
    from sea_codegen.designfile import BANNER, written_here

    check_out_file(option, path)
    if path is not None and path.exists() and not written_here(path):
        raise CliError(f"{option} {str(path)!r} exists and is not a design sea-codegen wrote "
                       f"(it does not begin with {BANNER!r}): it would be replaced; give "
                       "another path, or remove that file first")


def check_out_log(option: str, path: Path | None) -> None:
    """:func:`check_out_file`, and refuse an existing file that is not a log simulate wrote
    (:func:`sea_codegen.analysis.traces.is_trace_log`): a rig's log, or any other file of
    the user's, is never replaced by a simulated one."""
    from sea_codegen.analysis.traces import is_trace_log

    check_out_file(option, path)
    if path is not None and path.exists() and not is_trace_log(path):
        raise CliError(f"{option} {str(path)!r} exists and is not a log sea-codegen simulate "
                       "wrote (its header does not begin 't [s],f_ext [N],x_m [m],...'): it "
                       "would be replaced; give another path, or remove that file first")


def check_plot_file(path: Path | None, option: str = "--plot") -> None:
    """:func:`check_out_file`, and refuse a figure file whose extension matplotlib cannot
    write (it would fail only after all the work, with a traceback). matplotlib is
    imported only when a figure is asked for."""
    check_out_file(option, path)
    if path is None:
        return
    from matplotlib.backend_bases import FigureCanvasBase

    formats = sorted(FigureCanvasBase.get_supported_filetypes())
    ext = path.suffix[1:].lower()
    if ext not in formats:
        what = f"extension '.{ext}'" if ext else "no extension"
        raise CliError(f"{option} {str(path)!r}: {what} is not a figure format; give one of "
                       f"{', '.join('.' + f for f in formats)} (e.g. {path.stem}.png)")
