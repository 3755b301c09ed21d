"""A design's TOML file (:class:`~sea_codegen.design.Design`), read and written in one
place.

.. code-block:: toml

    [sea]            # the actuator (SI): M_m [kg], B_m [N s/m], M_l [kg], B_l [N s/m], k [N/m]
    M_m = 1.793
    B_m = 2.008
    M_l = 0.445
    B_l = 4.933
    k = 3858.0

    [controller]     # optional
    law = "seff-spring"   # "seff-spring" | "seff-voigt" | "bic" | "bic-af"
    k_des = 7716.0        # desired stiffness [N/m]
    # b_des = 9.866       # desired damping [N s/m] (seff-voigt; a Voigt target for bic/bic-af)
    P = 4000.0            # motor-mode tuning [N/m]
    D = 60.0              # motor-mode tuning [N s/m]
    # u_max = 50.0        # force limit [N] (default: none)
    # cutoff_hz = 100.0   # bic/bic-af: derivative-filter cut-off [Hz]
    # filter = "bilinear" # bic/bic-af: discretisation of the derivative filters
    # bic_law = "ff_ref"  # bic: "ff_ref" | "eq9" | "ff_s"

    [estimator]      # optional, defaults of NoiseSpec
    # sensors = ["motor_encoder", "load_encoder"]  # default: motor_encoder, load_accel
    encoder_step = 1e-7       # [m]
    accel_variance = 0.006    # [m^2/s^4]
    motor_force_psd = 1e-5    # [N^2 s]
    force_psd = 29.86         # [N^2/s] (order-0 force model) or [N^2/s^3] (Voigt)
    # load_encoder_step = 1e-7  # [m]   (load_encoder)
    # torque_variance = 0.0025  # [N^2] (spring_torque)
    # gyro_variance = 4e-6      # [(m/s)^2] (load_gyro; a rotary joint's (rad/s)^2)
    # accel_radius = 0.3        # [m] a rotary joint's accelerometer on the link (a_t)
    # accel_gravity = 9.80665   # [m/s^2]
    # gravity_angle = 0.0       # [rad] link angle with gravity along the tangential axis
    # operating_angle = 0.0     # [rad] linearise gravity about it (absent: compensated)

    [sampling]       # optional
    Ts = 0.001                # [s]

    [hardware]       # optional; absent: the ideal actuator (no delay, ideal force source)
    delay = 0.0002            # from sampling to the force acting [s], 0 <= delay <= Ts
    force_bandwidth = 1000.0  # first-order force/current loop [Hz] (absent: ideal)
    # coulomb_m = 0.5         # motor-side Coulomb friction [N]
    # coulomb_l = 0.0         # load-side Coulomb friction [N]
    # stiction_m = 0.8        # motor-side breakaway friction [N] (Stribeck; >= coulomb_m)
    # stribeck_velocity = 0.01  # [m/s]

    [safety]         # optional, defaults of SafetySpec (the step's gate and fault counts)
    gate_load_force = 100.0   # unknown push step a reading may show [N]
    gate_motor_force = 30.0   # unknown motor-side force step [N]
    gate_sigmas = 6.0         # noise term of the gate [standard deviations]
    saturation_ticks = 50     # ticks at the limit before SATURATED
    fault_ticks = 10          # rejected ticks in a row before the latched FAULT

A rotary joint's ``[sea]`` holds ``kind = "rotary"`` and ``J_m, b_m, J_l, b_l, k`` [kg m^2,
N m s/rad, N m/rad], or leaves ``J_m, b_m`` to a ``[drive]`` table (the motor and gearbox,
:class:`~sea_codegen.params.Drive`); every unit of the file is then the rotary one (N m, rad,
...), and the comments :func:`dumps` writes say so.

A ``[sea]``-only file is a valid design (no controller). :func:`load_design` validates
every table, key and value and raises :class:`~sea_codegen.errors.ParameterError` with a
one-line message naming the table and key; :meth:`Design.to_toml` writes a file that
:func:`load_design` reads back to an equal design.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

from sea_codegen.design import DEFAULT_TS, Controller, Design, Hardware, NoiseSpec, SafetySpec
from sea_codegen.errors import EstimatorError, ParameterError
from sea_codegen.kinds import LINEAR, ActuatorKind
from sea_codegen.params import DRIVE_UNITS, FIELDS, SeaParams, read_toml
from sea_codegen.sensors import SENSOR_NAMES, sensor_named

_T = TypeVar("_T")

# ---------------------------------------------------------------------------------------
# Reading
# ---------------------------------------------------------------------------------------
_TABLES = ("sea", "controller", "estimator", "sampling", "hardware", "drive", "safety")
_CONTROLLER_KEYS: dict[str, type | tuple[type, ...]] = {
    "law": str, "k_des": (int, float), "b_des": (int, float), "P": (int, float),
    "D": (int, float), "u_max": (int, float), "cutoff_hz": (int, float), "filter": str,
    "bic_law": str, "force_gain": (int, float), "velocity_gain": (int, float),
}
_CONTROLLER_DEFAULTS: dict[str, Any] = {f.name: f.default
                                        for f in dataclasses.fields(Controller)
                                        if f.name in _CONTROLLER_KEYS}
_ESTIMATOR_KEYS = tuple(f.name for f in dataclasses.fields(NoiseSpec))
_HARDWARE_KEYS = tuple(f.name for f in dataclasses.fields(Hardware))
_SAFETY_KEYS = tuple(f.name for f in dataclasses.fields(SafetySpec))


def load_design(path: str | Path) -> Design:
    """Read a design from a TOML file (see the module for its tables).

    Raises
    ------
    ParameterError
        If the file cannot be read or is not TOML, or for an unknown table or key, a
        missing key, a value of the wrong type, non-finite or out of range; the one-line
        message names the file, the table and the key.
    """
    return design_from_mapping(read_toml(path, "design file"), source=str(path))


def design_from_mapping(data: dict[str, Any], source: str = "input") -> Design:
    """Build a :class:`Design` from a mapping of tables (as read from TOML)."""
    unknown = sorted(set(data) - set(_TABLES))
    if unknown:
        raise ParameterError(f"{source}: unknown table(s) {', '.join(f'[{u}]' for u in unknown)}"
                             f"; allowed: {', '.join(f'[{t}]' for t in _TABLES)}")
    for name in _TABLES:
        if name in data and not isinstance(data[name], dict):
            raise ParameterError(f"{source}: {name} must be a table [{name}], got a "
                                 f"{type(data[name]).__name__}")
    sea = SeaParams.from_mapping(data, source=source)
    controller = None
    if "controller" in data:
        controller = _controller(data["controller"], source, sea.kind)
    estimator = NoiseSpec()
    if "estimator" in data:
        estimator = _estimator(data["estimator"], source)
    Ts = DEFAULT_TS
    if "sampling" in data:
        table = data["sampling"]
        _check_keys(table, ("Ts",), "sampling", source)
        if "Ts" in table:
            _check_number(table["Ts"], "sampling", "Ts", source)
            Ts = table["Ts"]
    hardware = _hardware(data["hardware"], source) if "hardware" in data else Hardware()
    safety = _safety(data.get("safety"), source)
    try:
        return Design(sea=sea, controller=controller, estimator=estimator, Ts=Ts,
                      hardware=hardware, safety=safety)
    except ParameterError as exc:
        where = "" if str(exc).startswith("[") else "[sampling] "  # [sea] check_sampling's
        raise ParameterError(f"{source}: {where}{exc}") from None


def _hardware(table: dict[str, Any], source: str) -> Hardware:
    _check_keys(table, _HARDWARE_KEYS, "hardware", source)
    for key, value in table.items():
        _check_number(value, "hardware", key, source)
    try:
        return Hardware(**table)
    except ParameterError as exc:
        raise ParameterError(f"{source}: [hardware] {exc}") from None


def _estimator(table: dict[str, Any], source: str) -> NoiseSpec:
    """The ``[estimator]`` table: its numbers, and ``sensors`` a list of sensor names."""
    _check_keys(table, _ESTIMATOR_KEYS, "estimator", source)
    for key, value in table.items():
        if key == "sensors":
            if not (isinstance(value, list) and all(isinstance(v, str) for v in value)):
                raise ParameterError(f"{source}: [estimator] sensors must be a list of sensor "
                                     f"names ({', '.join(SENSOR_NAMES)}), got {value!r}")
        else:
            _check_number(value, "estimator", key, source)
    return _made(NoiseSpec, table, "estimator", source, EstimatorError)


def _controller(table: dict[str, Any], source: str, kind: ActuatorKind) -> Controller:
    _check_keys(table, tuple(_CONTROLLER_KEYS), "controller", source)
    for key in ("law", "k_des"):
        if key not in table:
            raise ParameterError(f"{source}: missing key {key} in [controller]")
    for key, value in table.items():
        want = _CONTROLLER_KEYS[key]
        if want is str:
            if not isinstance(value, str):
                raise ParameterError(f"{source}: [controller] {key} must be a string, got "
                                     f"{value!r}")
        else:
            _check_number(value, "controller", key, source)
    return _made(Controller, {**table, "actuator": kind}, "controller", source,
                 ParameterError)


def _safety(table: dict[str, Any] | None, source: str) -> SafetySpec:
    """The ``[safety]`` table (absent: the defaults)."""
    if table is None:
        return SafetySpec()
    _check_keys(table, _SAFETY_KEYS, "safety", source)
    for key, value in table.items():
        _check_number(value, "safety", key, source)
    return _made(SafetySpec, table, "safety", source, ParameterError)


def _made(make: Callable[..., _T], table: dict[str, Any], name: str, source: str,
          error: type[Exception]) -> _T:
    """``make(**table)``, its ``error`` one line naming the file and the table."""
    try:
        return make(**table)
    except error as exc:
        raise ParameterError(f"{source}: [{name}] {exc}") from None


def _check_keys(table: dict[str, Any], allowed: tuple[str, ...], name: str,
                source: str) -> None:
    unknown = sorted(set(table) - set(allowed))
    if unknown:
        raise ParameterError(f"{source}: unknown key(s) {', '.join(unknown)} in [{name}]; "
                             f"allowed: {', '.join(allowed)}")


def _check_number(value: Any, table: str, key: str, source: str) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(f"{source}: [{table}] {key} must be a number, got {value!r}")


def units(kind: ActuatorKind = LINEAR) -> dict[str, str]:
    """The unit of every key of a design file for an actuator of ``kind`` (the comments
    :func:`dumps` writes): the rotary kind's in N m, rad, kg m^2."""
    k = kind
    f2 = k.squared(k.force)
    return {
        **{k.name_of(n): k.param_unit(n) for n in FIELDS},
        "k_des": k.stiffness, "b_des": k.damping, "P": k.stiffness, "D": k.damping,
        "u_max": k.force, "cutoff_hz": "Hz", "velocity_gain": k.damping,
        "encoder_step": k.position, "load_encoder_step": k.position,
        "accel_variance": f"{k.position}^2/s^4", "torque_variance": f2,
        "gyro_variance": f"({k.velocity})^2", "accel_radius": "m",
        "accel_gravity": "m/s^2", "gravity_angle": "rad", "operating_angle": "rad",
        "support_accel_variance": f"{k.position}^2/s^4", "motor_force_psd": f"{f2} s",
        "gravity_psd": f"({k.acceleration})^2 s",
        "force_psd": f"{f2}/s (order 0) or {f2}/s^3 (Voigt)", "Ts": "s",
        "delay": "s", "force_bandwidth": "Hz", "coulomb_m": k.force, "coulomb_l": k.force,
        "stiction_m": k.force, "stribeck_velocity": k.velocity,
        "gate_load_force": k.force, "gate_motor_force": k.force,
        "gate_sigmas": "standard deviations", "saturation_ticks": "ticks",
        "fault_ticks": "ticks",
        **({} if k.linear else DRIVE_UNITS),
    }


UNITS: dict[str, str] = units(LINEAR)
"""Unit of every key of a linear actuator's design file (:func:`units`)."""


def _line(key: str, value: Any, unit_of: dict[str, str] = UNITS) -> str:
    text = f"{key} = {_num(value)}"
    unit = unit_of.get(key)
    return f"{text:<32s} # {unit}" if unit else text


def _num(value: Any) -> str:
    if isinstance(value, tuple):
        return "[" + ", ".join(_num(v) for v in value) + "]"
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, int) and not isinstance(value, bool):
        return str(value)
    return repr(float(value))


_NOISE_DEFAULTS: dict[str, Any] = {f.name: f.default for f in dataclasses.fields(NoiseSpec)}


def _estimator_lines(noise: NoiseSpec, unit_of: dict[str, str] = UNITS) -> list[str]:
    """The ``[estimator]`` lines: ``sensors`` first unless it is the paper's set, then
    every noise field, except the settings of the sensors the set does not hold at their
    defaults (a file of the paper's set is then the one of before the sensor sets)."""
    s = noise.sensors
    lines = [] if s.is_paper else [_line("sensors", s.names, unit_of)]
    held = {sensor_named(n).setting for n in s.names}
    if s.accel is not None:  # a mounted accelerometer reads m/s^2, whatever the kind
        unit_of = {**unit_of, "accel_variance": "m^2/s^4"}
    for f in dataclasses.fields(noise):
        value = getattr(noise, f.name)
        if f.name == "sensors" or value is None:
            continue
        optional = f.name in ("load_encoder_step", "torque_variance", "gyro_variance")
        if optional and f.name not in held and value == _NOISE_DEFAULTS[f.name]:
            continue
        if f.name in _MOUNT and s.accel is None:
            continue
        lines.append(_line(f.name, value, unit_of))
    return lines


BANNER = "# A sea-codegen design"
"""How the text of :func:`dumps` begins: a file that does is one sea-codegen wrote."""


def written_here(path: str | Path) -> bool:
    """Whether the file at ``path`` begins with :data:`BANNER` (a design :func:`save`
    wrote, which a command's ``--out`` may replace; a file of the user's it may not)."""
    try:
        with Path(path).open(encoding="utf-8") as f:
            return f.readline().startswith(BANNER)
    except (OSError, UnicodeDecodeError):
        return False


_MOUNT = ("accel_gravity", "gravity_angle")
"""The mounted accelerometer's settings written only with its ``accel_radius``."""


def dumps(design: Design, made_by: str | None = None) -> str:
    """``design`` as TOML text that :func:`load_design` reads back to an equal
    design (floats written with ``repr``, exactly; each value commented with its
    unit); ``made_by`` (e.g. the command that wrote it) is added as a comment."""
    lines = [f"{BANNER}, SI units: sea-codegen COMMAND --design FILE, or",
             "# sea_codegen.load_design(FILE)."]
    lines += [("# Made by: " if i == 0 else "#   ") + line
              for i, line in enumerate((made_by or "").splitlines())]
    u = units(design.sea.kind)
    lines += _sea_lines(design.sea, u)
    c = design.controller
    if c is not None:
        lines += ["", "[controller]", _line("law", c.law.name, u), _line("k_des", c.k_des, u)]
        for name in ("b_des", "P", "D"):
            value = getattr(c, name)
            if value is not None:
                lines.append(_line(name, value, u))
        drive_limit = math.inf if design.sea.drive is None else design.sea.drive.u_max
        if math.isfinite(c.u_max) and c.u_max != drive_limit:
            lines.append(_line("u_max", c.u_max, u))
        if c.free_gains:
            lines += [_line("force_gain", c.force_gain, u),
                      _line("velocity_gain", c.velocity_gain, u)]
        for name in ("cutoff_hz", "filter", "bic_law"):
            value = getattr(c, name)
            if not c.is_seff or value != _CONTROLLER_DEFAULTS[name]:
                lines.append(_line(name, value, u))
    lines += ["", "[estimator]", *_estimator_lines(design.estimator, u)]
    lines += ["", "[sampling]", _line("Ts", design.Ts)]
    lines += _hardware_lines(design.hardware, u)
    if design.safety != SafetySpec():  # only when set: files without it stay as they were
        lines += ["", "[safety]"] + [_line(f.name, getattr(design.safety, f.name), u)
                                     for f in dataclasses.fields(design.safety)]
    return "\n".join(lines) + "\n"


def _hardware_lines(hardware: Hardware, u: dict[str, str] = UNITS) -> list[str]:
    """The ``[hardware]`` table of what departs from the ideal actuator (none for it: a
    design without one is written as before)."""
    if hardware.ideal:
        return []
    ideal = Hardware()
    return ["", "[hardware]"] + [
        _line(f.name, getattr(hardware, f.name), u) for f in dataclasses.fields(hardware)
        if getattr(hardware, f.name) is not None
        and getattr(hardware, f.name) != getattr(ideal, f.name)]


def _sea_lines(sea: SeaParams, u: dict[str, str]) -> list[str]:
    """``[sea]`` (with ``kind`` for a rotary joint) and its ``[drive]``, when it has one
    (the motor side then left to it, its reflected values in a comment)."""
    kind = sea.kind
    named = sea.named()
    lines = ["[sea]"] + ([] if kind.linear else [_line("kind", kind.name, u)])
    if sea.drive is None:
        return lines + [_line(name, v, u) for name, v in named.items()]
    motor = kind.params[:2]
    lines += [_line(name, v, u) for name, v in named.items() if name not in motor]
    lines.append("# " + ", ".join(f"{n} = {named[n]!r} {u[n]}" for n in motor)
                 + " (from [drive])")
    lines += ["", "[drive]"] + [_line(k, v, u) for k, v in sea.drive.as_dict().items()]
    return lines


def save(design: Design, path: str | Path, made_by: str | None = None) -> Path:
    """Write :func:`dumps` of ``design`` (with ``made_by``) to ``path``; return the path.
    (It writes what it is given: refusing to overwrite a user's file is the caller's.)"""
    out = Path(path)
    out.write_text(dumps(design, made_by), encoding="utf-8")
    return out


save_design = save
"""The package face's name of :func:`save` (``sea_codegen.save_design``)."""

__all__ = ["design_from_mapping", "dumps", "load_design", "save", "save_design", "units"]
