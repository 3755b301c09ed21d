"""The log an actuator is identified from (``sea-codegen identify --log``): reading and
checking it.

A log is a CSV file: one header line naming the columns (``name`` or ``name [unit]``), then
one row per sample. The columns read (:data:`REQUIRED`, :data:`OPTIONAL`), SI units (the
rotary units of the same model are accepted too: rad, N m, rad/s²):

==========  ==========  ====================================================================
column      unit        what
==========  ==========  ====================================================================
``t``       s           time, uniform and strictly increasing
``u``       N           the motor force applied (the commanded force, if the drive follows it)
``x_m``     m           the motor encoder (``x_m_enc`` is read instead where both exist)
``a_l``     m/s²        the load accelerometer
``x_l``     m           a load encoder (``x_l_enc`` where both exist)
``tau_s``   N           a spring torque (force) sensor, :math:`k(x_m - x_l)`
``xdot_l``  m/s         a load velocity sensor (a rotary joint's gyroscope ``omega_l``)
``a_t``     m/s²        a rotary joint's accelerometer at a radius (with ``accel``)
``f_ext``   N           optional: a load cell (absent or all zero: the load is free)
``a_r``     m/s²        optional: the support accelerometer; ``a_l - a_r`` (5) is then fitted
==========  ==========  ====================================================================

A log needs ``t``, ``u``, ``x_m`` and at least one load-side sensor (:data:`LOAD`: the
accelerometer, a load encoder, a torque sensor, a gyroscope, the sensor sets of
docs/sensors.md); each
of them present is fitted.

A rotary joint's log (:data:`~sea_codegen.kinds.ROTARY`) names its columns in the joint's
names and units: ``t`` [s], ``u`` [N m] (the torque at the joint), ``theta_m`` [rad]
(``theta_m_enc``), ``alpha_l`` [rad/s²] (the load's angular acceleration: the stand-in the
model (1) measures) or ``a_t`` [m/s²], optionally ``theta_l`` [rad], ``omega_l``
[rad/s] (a gyroscope), ``tau_ext`` [N m], ``alpha_r`` [rad/s²]. ``a_t`` is a real
accelerometer on the link, its axis tangential at the radius r
(:class:`~sea_codegen.sensors.AccelMount`, ``identify --accel-radius``): it is read as
:math:`\\alpha_l = (a_t - g\\cos(\\theta - \\theta_g)) / r`, the gravity term taken at the
logged load angle ``theta_l``, or at ``theta_m`` without one (off by the spring's
deflection: :math:`g\\,\\delta` at most, 0.02 m/s² per 2 mrad). :func:`read_log` reads a
log as rotary when its kind is given, or when the header has ``theta_m`` (or
``theta_m_enc``) and one of ``alpha_l``, ``a_t``, ``omega_l`` but not ``x_m`` and ``a_l``;
the identified actuator is then a rotary joint.

A log of ``sea-codegen simulate --csv`` is read as it is: its encoder columns end in
``_enc`` and its plain ``x_m``, ``x_l`` are the simulator's true positions, which a real
log does not have, so they are not read (``--columns`` maps any header explicitly).

:func:`read_log` refuses (:class:`~sea_codegen.errors.IdentificationError`, one line) a
missing file or column, a malformed row, t that is not increasing or not uniform (or in ms),
a log that is too short, an encoder in counts or a unit in the header that is not SI; it
warns (:attr:`IdLog.warnings`) and goes on where the data stay usable: rows with NaN (the
inputs: the longest finite stretch is used; the outputs: those samples are left out),
clipped sensor signals (the samples at the rail are left out), a motor force that sits at
its extremes, timing jitter, positions that span more than 10 m.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from sea_codegen.analysis.traces import column_name
from sea_codegen.errors import IdentificationError
from sea_codegen.gen import model_formulas
from sea_codegen.kinds import LINEAR, ROTARY, ActuatorKind
from sea_codegen.sensors import AccelMount

Array = npt.NDArray[np.float64]

REQUIRED: tuple[str, ...] = ("t", "u", "x_m")
"""The columns every log needs (and one of :data:`LOAD`)."""
LOAD: tuple[str, ...] = ("a_l", "x_l", "tau_s", "xdot_l", "a_t")
"""The load-side sensors, at least one in every log (each present is fitted)."""
OPTIONAL: tuple[str, ...] = (*LOAD, "f_ext", "a_r")
"""The columns used when present."""
UNITS: dict[str, str] = {"t": "s", "u": "N", "x_m": "m", "a_l": "m/s^2", "x_l": "m",
                         "tau_s": "N", "xdot_l": "m/s", "a_t": "m/s^2", "f_ext": "N",
                         "a_r": "m/s^2"}
"""The SI unit of each column (a linear actuator's; :func:`units_for`)."""


def units_for(kind: ActuatorKind) -> dict[str, str]:
    """The SI unit of each column of a log of an actuator of ``kind``."""
    k = kind
    return {"t": "s", "u": k.force, "x_m": k.position, "a_l": k.acceleration,
            "x_l": k.position, "tau_s": k.force, "xdot_l": k.velocity, "a_t": "m/s^2",
            "f_ext": k.force, "a_r": k.acceleration}


_ACCEPTED: dict[str, frozenset[str]] = {
    "N m": frozenset({"nm", "n m", "n*m", "n.m", "n·m"}),
    "rad": frozenset({"rad"}),
    "rad/s^2": frozenset({"rad/s^2", "rad/s²", "rad/s2", "rad s^-2", "rad s-2"}),
    "s": frozenset({"s", "sec"}),
    "N": frozenset({"n", "nm", "n m", "n*m", "n.m"}),
    "m": frozenset({"m", "rad"}),
    "rad/s": frozenset({"rad/s", "rad s^-1", "rad s-1"}),
    "m/s": frozenset({"m/s", "m s^-1", "m s-1", "rad/s"}),
    "m/s^2": frozenset({"m/s^2", "m/s²", "m/s2", "m s^-2", "m s-2", "rad/s^2", "rad/s²",
                        "rad/s2"}),
}
_WRONG: dict[str, str] = {
    "ms": "ms (divide by 1000 for s)", "us": "us (divide by 1e6 for s)",
    "mm": "mm (divide by 1000 for m)", "um": "um (divide by 1e6 for m)",
    "µm": "µm (divide by 1e6 for m)", "cm": "cm (divide by 100 for m)",
    "counts": "encoder counts (multiply by the metres per count)",
    "cnt": "encoder counts (multiply by the metres per count)",
    "deg": "degrees (multiply by pi/180 for rad)", "g": "g (multiply by 9.81 for m/s^2)",
    "mn": "mN (divide by 1000 for N)", "kn": "kN (multiply by 1000 for N)",
    "a": "A (a current: multiply by the motor's force constant for N)",
    "mm/s^2": "mm/s^2 (divide by 1000 for m/s^2)",
}
MIN_SAMPLES = 1000
"""The fewest samples a log may have."""
MIN_DURATION = 2.0
"""[s] the shortest log."""
MAX_TS = 0.1
"""[s] the longest sample time accepted (a larger step is t in ms or in ticks)."""
JITTER_WARN = 1e-6
"""Relative deviation of a time step from the median above which a warning is given."""
JITTER_MAX = 0.01
"""Relative deviation of a time step from the median above which the log is refused."""
MAX_EXCLUDED = 0.2
"""The largest fraction of the samples of an output that may be left out (NaN, clipped)."""


@dataclass(frozen=True)
class IdLog:
    """A checked log, ready for :func:`sea_codegen.analysis.identify.identify_log`.

    Attributes
    ----------
    path : str
        Where it was read from.
    Ts : float
        [s] the sample time (the median step of t).
    t : numpy.ndarray
        (n,) [s] the samples used.
    u : numpy.ndarray
        (n,) [N] the motor force, finite.
    f_ext : numpy.ndarray or None
        (n,) [N] the external force, finite; None for a free load (absent or zero).
    outputs : dict of str to numpy.ndarray
        ``"x_m"`` [m] and those logged of ``"a_l"`` [m/s²] (``a_l - a_r`` with a support
        accelerometer), ``"x_l"`` [m] (a load encoder) and ``"tau_s"`` [N] (a torque
        sensor); NaN marks a sample left out of the fit.
    columns : dict of str to str
        The header each quantity was read from (``"x_m": "x_m_enc"``, ...).
    first_line : int
        The file line of the first sample used (the header is line 1).
    notes : tuple of str
        What was read and what not, and why (no problem).
    warnings : tuple of str
        Problems of the data that the fit works around (one line each).
    kind : ActuatorKind
        The actuator's kind, whose names the header used (the quantities above are in the
        package's names whatever the kind: ``x_m`` for ``theta_m``).
    """

    path: str
    Ts: float
    t: Array
    u: Array
    f_ext: Array | None
    outputs: dict[str, Array]
    columns: dict[str, str]
    first_line: int
    notes: tuple[str, ...] = ()
    warnings: tuple[str, ...] = ()
    kind: ActuatorKind = LINEAR

    @property
    def n(self) -> int:
        """The number of samples."""
        return len(self.t)


def parse_columns(text: str) -> dict[str, str]:
    """Parse ``--columns u=motor_force,x_m=enc0``: quantity → header name (a rotary
    joint's quantities by either name: ``theta_m=enc0`` is ``x_m=enc0``).

    Raises
    ------
    IdentificationError
        For an entry without ``=``, an unknown quantity or a repeated one.
    """
    known = (*REQUIRED, *OPTIONAL)
    rotary = {ROTARY.name_of(k): k for k in known}
    out: dict[str, str] = {}
    for part in text.split(","):
        if not part.strip():
            continue
        key, sep, header = part.partition("=")
        key, header = key.strip(), header.strip()
        key = rotary.get(key, key)
        if not sep or not header:
            raise IdentificationError(f"--columns {text!r}: write QUANTITY=HEADER entries "
                                      "separated by commas, e.g. u=motor_force,x_m=enc0")
        if key not in known:
            raise IdentificationError(f"--columns: unknown quantity {key!r}; the log's "
                                      f"quantities are {', '.join(known)}")
        if key in out:
            raise IdentificationError(f"--columns: {key} is mapped twice")
        out[key] = header
    return out


def _read_rows(path: Path) -> tuple[list[str], list[str], Array, list[int]]:
    try:
        with path.open(encoding="utf-8", newline="") as fh:
            rows = [(i, r) for i, r in enumerate(csv.reader(fh), start=1)
                    if r and any(v.strip() for v in r)]
    except FileNotFoundError:
        raise IdentificationError(f"--log {str(path)!r} does not exist") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise IdentificationError(f"cannot read --log {str(path)!r}: {exc}") from None
    if not rows:
        raise IdentificationError(f"{path}: empty file; a log has a header line and rows")
    header = [h.strip() for h in rows[0][1]]
    names = [column_name(h)[0] for h in header]
    lines = [i for i, _ in rows[1:]]
    data = np.empty((len(rows) - 1, len(header)))
    for j, (line, r) in enumerate(rows[1:]):
        if len(r) != len(header):
            raise IdentificationError(f"{path}: line {line} has {len(r)} fields, the header "
                                      f"{len(header)}")
        for c, v in enumerate(r):
            text = v.strip()
            try:
                data[j, c] = float(text) if text else math.nan
            except ValueError:
                raise IdentificationError(
                    f"{path}: line {line}, column {header[c]!r}: {text!r} is not a number"
                ) from None
    return header, names, data, lines


def _kind_of(names: list[str]) -> ActuatorKind:
    """A rotary joint's log has ``theta_m`` (or ``theta_m_enc``) and ``alpha_l`` but not
    ``x_m`` (``x_m_enc``) and ``a_l``; every other log is read as a linear actuator's."""
    has = set(names)
    rotary = {"theta_m", "theta_m_enc"} & has and {"alpha_l", "a_t", "omega_l"} & has
    linear = {"x_m", "x_m_enc"} & has or "a_l" in has
    return ROTARY if rotary and not linear else LINEAR


def _select(header: list[str], names: list[str], columns: Mapping[str, str],
            path: Path, kind: ActuatorKind = LINEAR) -> tuple[dict[str, int], list[str]]:
    """Column index of each quantity read (in the package's names), and notes; the
    header's names are ``kind``'s (``theta_m`` for ``x_m``)."""
    notes: list[str] = []
    units = units_for(kind)
    nm = kind.name_of

    def find(name: str) -> int | None:
        for i, (h, n) in enumerate(zip(header, names, strict=True)):
            if name in (h, n):
                return i
        return None

    chosen: dict[str, int] = {}
    for key, name in columns.items():
        i = find(name)
        if i is None:
            raise IdentificationError(f"{path}: --columns {key}={name}: no column {name!r}; "
                                      f"the header has {', '.join(names)}")
        chosen[key] = i
    simulator = find(nm("x_m_enc")) is not None
    for key in (*REQUIRED, *OPTIONAL):
        if key in chosen:
            continue
        enc = find(nm(f"{key}_enc")) if key in ("x_m", "x_l") else None
        plain = find(nm(key))
        if enc is not None:
            chosen[key] = enc
            if plain is not None:
                notes.append(f"{nm(key)}: read {names[enc]} (the encoder), not {names[plain]} "
                             "(the simulator's true position)")
        elif plain is not None:
            if key == "x_l" and simulator:
                notes.append(kind.words(
                    "x_l: not read: next to x_m_enc it is the simulator's true load "
                    "position, not a load encoder (--columns x_l=x_l reads it)"))
                continue
            if key == "xdot_l" and simulator:
                notes.append(kind.words(
                    "xdot_l: not read: next to x_m_enc it is the simulator's true load "
                    "velocity, not a gyroscope (--columns xdot_l=xdot_l reads it)"))
                continue
            chosen[key] = plain
    missing = [nm(k) for k in REQUIRED if k not in chosen]
    if not any(k in chosen for k in LOAD):
        missing.append(" or ".join(nm(k) for k in LOAD))
    if missing:
        need = ", ".join(f"{nm(k)} [{units[k]}]" for k in REQUIRED)
        raise IdentificationError(
            f"{path}: missing column(s) {', '.join(missing)}; the header has "
            f"{', '.join(names)}. A log needs {need} and a load-side sensor: "
            + " or ".join(f"{nm(k)} [{units[k]}]" for k in LOAD)
            + " (--columns u=NAME,... maps other names)")
    for key, i in chosen.items():
        _check_unit(header[i], nm(key), units[key], path)
    return chosen, notes


def _check_unit(header: str, key: str, want: str, path: Path) -> None:
    """Refuse a column whose ``[unit]`` is not ``want`` (SI; a known wrong one named with
    its conversion)."""
    unit = column_name(header)[1]
    if unit is None:
        return
    u = unit.strip().lower()
    if u in _WRONG:
        raise IdentificationError(f"{path}: column {header!r} ({key}) is in "
                                  f"{_WRONG[u]}; give SI units ({want})")
    if u not in _ACCEPTED[want]:
        raise IdentificationError(f"{path}: column {header!r} ({key}): unit {unit!r} "
                                  f"is not {want}; give SI units")


def _check_time(t: Array, lines: list[int], path: Path) -> tuple[float, list[str]]:
    if not np.all(np.isfinite(t)):
        j = int(np.argmax(~np.isfinite(t)))
        raise IdentificationError(f"{path}: line {lines[j]}: t is not a number; every row "
                                  "needs its time")
    dt = np.diff(t)
    bad = np.flatnonzero(dt <= 0)
    if bad.size:
        j = int(bad[0])
        raise IdentificationError(f"{path}: t must increase strictly; line {lines[j + 1]} has "
                                  f"t = {t[j + 1]!r} after {t[j]!r}")
    Ts = float(np.median(dt))
    if Ts > MAX_TS:
        raise IdentificationError(f"{path}: t steps by {Ts:g} (> {MAX_TS:g} s): t must be in "
                                  "seconds (is it in ms, or the tick number?)")
    dev = np.abs(dt - Ts) / Ts
    j = int(np.argmax(dev))
    if dev[j] > JITTER_MAX:
        raise IdentificationError(
            f"{path}: t is not uniform: the step before line {lines[j + 1]} is {dt[j]:.6g} s, "
            f"the median {Ts:.6g} s (dropped samples or jitter); resample the log to a "
            "uniform time grid")
    warnings = []
    if dev[j] > JITTER_WARN:
        warnings.append(f"t jitters by up to {100 * dev[j]:.3g} % of Ts = {Ts:.6g} s; the "
                        "fit assumes a uniform grid")
    return Ts, warnings


def _finite_stretch(ok: npt.NDArray[np.bool_]) -> tuple[int, int]:
    """[start, stop) of the longest run of True."""
    best, start, best_span = (0, 0), None, -1
    for i, v in enumerate([*ok.tolist(), False]):
        if v and start is None:
            start = i
        elif not v and start is not None:
            if i - start > best_span:
                best, best_span = (start, i), i - start
            start = None
    return best


def clipped(v: Array) -> tuple[npt.NDArray[np.bool_], list[float]]:
    """The samples of ``v`` that sit at a rail (clipped or saturated), and the rails.

    A rail is the largest or the smallest value when at least 10 samples hold it exactly,
    and more than twice as many as hold the three resolution steps next to it (a quantised
    signal dwells at its extremes too, but not that long; a noisy one never repeats)."""
    finite = v[np.isfinite(v)]
    mask = np.zeros(len(v), dtype=bool)
    rails: list[float] = []
    if finite.size < 2:
        return mask, rails
    levels = np.unique(finite)
    steps = np.diff(levels)
    q = float(np.min(steps)) if steps.size else 0.0
    for level, sign in ((float(levels[-1]), -1.0), (float(levels[0]), 1.0)):
        at = v == level
        count = int(np.sum(at))
        lo, hi = sorted((level, level + sign * 3 * q))
        near = int(np.sum((finite >= lo) & (finite <= hi))) - count
        if count >= 10 and count > 2 * near:
            mask |= at
            rails.append(level)
    return mask, rails


def read_log(path: str | Path, columns: Mapping[str, str] | None = None,
             kind: ActuatorKind | None = None, accel: AccelMount | None = None) -> IdLog:
    """Read and check the log at ``path`` (see the module).

    Parameters
    ----------
    path : str or Path
        The CSV file.
    columns : mapping, optional
        Quantity → header name (:func:`parse_columns`), overriding the default names.
    kind : ActuatorKind, optional
        The actuator's kind, whose names and units the header uses; None: rotary when the
        header has a rotary joint's names (see the module), else linear.
    accel : AccelMount, optional
        A rotary joint's accelerometer on the link: its ``a_t`` column is read (as the
        load's angular acceleration, its gravity term removed: see the module).

    Returns
    -------
    IdLog
        The samples to fit, with notes and warnings.

    Raises
    ------
    IdentificationError
        For a log that cannot be used (see the module); the message says why.
    """
    path = Path(path)
    header, names, data, lines = _read_rows(path)
    kind = _kind_of(names) if kind is None else kind
    chosen, notes = _select(header, names, dict(columns or {}), path, kind)
    raw = {key: data[:, i] for key, i in chosen.items()}
    if len(lines) < MIN_SAMPLES:
        raise IdentificationError(f"{path}: too short: {len(lines)} sample(s); a log needs at "
                                  f"least {MIN_SAMPLES} samples and {MIN_DURATION:g} s "
                                  "(20 s or more recommended, docs/identification.md)")
    Ts, warnings = _check_time(raw["t"], lines, path)
    f = raw.get("f_ext")
    if f is not None and not np.any(np.abs(f[np.isfinite(f)]) > 0):
        notes.append(kind.words("f_ext: zero throughout: a free load"))
        f = None
    start, stop = _usable_stretch(raw["u"], f, lines, Ts, path, warnings)
    n = stop - start
    cut = {key: v[start:stop].copy() for key, v in raw.items()}
    if f is not None:
        f = cut["f_ext"]
    _check_positions(cut, header, chosen, path, warnings, kind)
    umask, urails = clipped(cut["u"])
    if urails:
        warnings.append(f"u sits at {', '.join(f'{r:.6g}' for r in urails)} {kind.force} on "
                        f"{int(np.sum(umask))} samples (saturated?); the fit takes the logged "
                        f"u as the {kind.force_word} applied: log the limited "
                        f"{kind.force_word}, not the command")
    _tangential(cut, accel, kind, path, notes)
    outputs = _outputs(cut, n, path, notes, warnings)
    return IdLog(path=str(path), Ts=Ts, t=cut["t"], u=cut["u"], f_ext=f, outputs=outputs,
                 columns={key: names[i] for key, i in chosen.items()},
                 first_line=lines[start], notes=tuple(map(kind.words, notes)),
                 warnings=tuple(map(kind.words, warnings)), kind=kind)


def _tangential(cut: dict[str, Array], accel: AccelMount | None, kind: ActuatorKind,
                path: Path, notes: list[str]) -> None:
    """A rotary joint's accelerometer at a radius: ``a_t`` [m/s²] replaced in ``cut`` by
    the load's angular acceleration ``a_l`` [rad/s²] it shows, its gravity term (the
    generated ``tangential_gravity``) at the logged load angle, else the motor's."""
    if "a_t" not in cut:
        return
    a_t = cut.pop("a_t")
    if accel is None or kind.linear:
        raise IdentificationError(f"{path}: a_t (a rotary joint's accelerometer at a radius) "
                                  "needs its radius: --accel-radius R (and --gravity-angle)")
    if "a_l" in cut:
        notes.append("a_t: not read beside alpha_l (the load's angular acceleration)")
        return
    angle = cut["x_l"] if "x_l" in cut else cut["x_m"]
    g = np.array([model_formulas.tangential_gravity(accel.gravity, accel.gravity_angle, a)
                  for a in angle.tolist()])
    cut["a_l"] = (a_t - g) / accel.radius
    notes.append(f"a_t: read as alpha_l = (a_t - g cos(theta - theta_g)) / r, r = "
                 f"{accel.radius:g} m, g = {accel.gravity:g} m/s^2, theta_g = "
                 f"{accel.gravity_angle:g} rad, theta the logged "
                 + ("load angle" if "x_l" in cut else "motor angle (no theta_l logged)"))


def _usable_stretch(u: Array, f: Array | None, lines: list[int], Ts: float, path: Path,
                    warnings: list[str]) -> tuple[int, int]:
    """The longest stretch [start, stop) of rows where the inputs (``u`` [N], ``f`` [N])
    are finite, with a warning when rows are left out; refused when too short."""
    inputs = [("u", u)] + ([("f_ext", f)] if f is not None else [])
    ok = np.logical_and.reduce([np.isfinite(v) for _, v in inputs])
    start, stop = _finite_stretch(ok)
    if stop - start < len(ok):
        bad = [name for name, v in inputs if not np.all(np.isfinite(v))]
        warnings.append(f"{len(ok) - int(np.sum(ok))} row(s) with NaN or inf in "
                        f"{' and '.join(bad)}: the fit uses the longest finite stretch, "
                        f"lines {lines[start]}-{lines[stop - 1]} ({(stop - start) * Ts:.3g} s)")
    n = stop - start
    if n < MIN_SAMPLES or n * Ts < MIN_DURATION:
        raise IdentificationError(
            f"{path}: too short: {n} usable sample(s) over {n * Ts:.3g} s; a log needs at "
            f"least {MIN_SAMPLES} samples and {MIN_DURATION:g} s (20 s or more recommended, "
            "docs/identification.md)")
    return start, stop


def _check_positions(cut: dict[str, Array], header: list[str], chosen: dict[str, int],
                     path: Path, warnings: list[str], kind: ActuatorKind = LINEAR) -> None:
    """Encoder counts (integers up to 100 or more) refused, a span over 10 m (a rotary
    joint's: over its travel, 10 turns) warned, for ``x_m`` and ``x_l`` [m]."""
    span_max = 10.0 if kind.linear else kind.travel
    for key in ("x_m", "x_l"):
        v = cut.get(key)
        if v is None:
            continue
        name = kind.name_of(key)
        fin = v[np.isfinite(v)]
        if fin.size and np.all(fin == np.round(fin)) and float(np.max(np.abs(fin))) >= 100:
            per = "metres" if kind.linear else "rad"
            raise IdentificationError(
                f"{path}: {name} ({header[chosen[key]]!r}) holds integers up to "
                f"{float(np.max(np.abs(fin))):g}: encoder counts? give {per} (multiply by "
                f"the {per} per count)")
        if fin.size and float(np.ptp(fin)) > span_max:
            warnings.append(f"{key} spans {float(np.ptp(fin)):.4g} m: metres (or rad) "
                            "expected; is it in mm or counts?" if kind.linear else
                            f"{name} spans {float(np.ptp(fin)):.4g} rad, more than "
                            f"{kind.travel_text}: rad expected; is it in degrees or counts?")


def _outputs(cut: dict[str, Array], n: int, path: Path, notes: list[str],
             warnings: list[str]) -> dict[str, Array]:
    """The fitted outputs (``x_m`` [m], and of ``a_l`` [m/s²] or ``a_l - a_r``, ``x_l``
    [m], ``tau_s`` [N] those logged) with NaN where a sample is not finite or clipped
    (warned); refused when more than ``MAX_EXCLUDED`` of one output is left out."""
    outputs: dict[str, Array] = {"x_m": cut["x_m"]}
    if "a_l" in cut:
        outputs["a_l"] = cut["a_l"]
        if "a_r" in cut:
            outputs["a_l"] = cut["a_l"] - cut["a_r"]
            notes.append("a_r: the fit uses a_l - a_r (5)")
    elif "a_r" in cut:
        notes.append("a_r: not used without a_l (the support accelerometer corrects a_l)")
    for key in ("x_l", "tau_s", "xdot_l"):
        if key in cut:
            outputs[key] = cut[key]
    for key in list(outputs):
        v = np.where(np.isfinite(outputs[key]), outputs[key], np.nan)
        nan = int(np.sum(np.isnan(v)))
        if nan:
            warnings.append(f"{nan} sample(s) of {key} are NaN or inf: left out of the fit")
        for src in (["a_l", "a_r"] if key == "a_l" and "a_r" in cut else [key]):
            mask, rails = clipped(cut[src])
            if rails:
                warnings.append(f"{src} is clipped at {', '.join(f'{r:.6g}' for r in rails)} "
                                f"on {int(np.sum(mask))} samples (sensor full scale?): they "
                                "are left out; lower the excitation amplitude")
                v = np.where(mask, np.nan, v)
        excluded = int(np.sum(~np.isfinite(v)))
        if excluded > MAX_EXCLUDED * n:
            raise IdentificationError(
                f"{path}: {excluded} of {n} samples of {key} are NaN, inf or clipped (more "
                f"than {100 * MAX_EXCLUDED:g} %); record it again within the sensor's range")
        outputs[key] = v
    return outputs

__all__ = ["LOAD", "OPTIONAL", "REQUIRED", "IdLog", "clipped", "parse_columns", "read_log",
           "units_for"]
