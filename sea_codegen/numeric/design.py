"""One design: the actuator, the controller and its tuning, the estimator's noise
specification and the sample time, held in one TOML file.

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
    encoder_step = 1e-7       # [m]
    accel_variance = 0.006    # [m^2/s^4]
    motor_force_psd = 1e-5    # [N^2 s]
    force_psd = 29.86         # [N^2/s] (order-0 force model) or [N^2/s^3] (Voigt)

    [sampling]       # optional
    Ts = 0.001                # [s]

A ``[sea]``-only file is a valid design (no controller). :func:`load_design` validates
every table, key and value and raises :class:`~sea_codegen.errors.ParameterError` with a
one-line message naming the table and key; :meth:`Design.to_toml` writes a file that
:func:`load_design` reads back to an equal design.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, get_args

import numpy as np

from sea_codegen.errors import EstimatorError, GainError, ParameterError
from sea_codegen.laws import Law, law_named, seff_law
from sea_codegen.numeric.estimator import NoiseSpec
from sea_codegen.numeric.gains import (
    bic_gains,
    bic_reference_gains,
    free_gains,
    reference_gains_for,
    seff_gains,
)
from sea_codegen.numeric.steps import BicDesign, StepDesign, design_bic_step, design_step
from sea_codegen.params import SeaParams, read_toml

BicLaw = Literal["ff_ref", "eq9", "ff_s"]
"""BIC variants: ``ff_ref`` :math:`f_m = f_{ref} + C(f_{ref} - f_s)` (static stiffness
k_des; the law Table 2 implies), ``eq9`` :math:`f_m = C(f_{ref} - f_s)` (the law of (9)),
``ff_s`` :math:`f_m = f_s + C(f_{ref} - f_s)`."""
BIC_LAWS: tuple[str, ...] = get_args(BicLaw)
FILTER_METHODS: tuple[str, ...] = ("bilinear", "zoh", "euler", "backward_diff", "foh", "impulse")
"""Discretisations of the BIC derivative filters (:func:`scipy.signal.cont2discrete`)."""
DEFAULT_TS = 1e-3
"""The paper's sample time [s] (1 kHz)."""


@dataclass(frozen=True)
class Controller:
    """A controller law and its tuning (SI units).

    Parameters
    ----------
    law : Law or {"seff-spring", "seff-voigt", "bic", "bic-af"}
        The law (:mod:`sea_codegen.laws`); a name is read with
        :func:`~sea_codegen.laws.law_named`.
    k_des : float
        Desired stiffness [N/m], > 0.
    b_des : float or None
        Desired damping [N s/m], >= 0: required by ``seff-voigt``, refused by
        ``seff-spring``; for BIC / BIC-AF a Voigt target when given.
    P, D : float or None
        Motor-mode tuning [N/m], [N s/m]: the motor-side closed-loop mode
        :math:`M_m s^2 + (B_m + D)s + (k + P)` (BIC / BIC-AF: :math:`\\Lambda_P = P/k`,
        :math:`\\Lambda_D = D/k`, and the mode is :math:`M_m s^2 + (B_m + D)s + (k + P -
        ff_s\\,k)`). None: not tuned yet (a tuner picks them).
    u_max : float
        Force limit [N], > 0 (``inf``: none).
    cutoff_hz : float
        BIC / BIC-AF: cut-off of every derivative filter [Hz], > 0 (100 Hz in Sec. 6).
    filter : str
        BIC / BIC-AF: discretisation of the derivative filters (:data:`FILTER_METHODS`).
    bic_law : {"ff_ref", "eq9", "ff_s"}
        BIC: the variant (:data:`BicLaw`).
    force_gain, velocity_gain : float
        seff-spring: a factor on the law's gain on :math:`\\hat f_{ext}` and an addition
        [N s/m] to its gain on :math:`\\hat{\\dot x}_l`, the gain on :math:`\\hat x_l` then
        keeping the static stiffness k_des (:func:`~sea_codegen.numeric.gains.free_gains`;
        ``sea-codegen robustness --family paper+gains``). Defaults 1 and 0: the law (15).

    Raises
    ------
    ParameterError
        For a value of the wrong type, non-finite or out of range; the message names it.
    """

    law: Law
    k_des: float
    b_des: float | None = None
    P: float | None = None
    D: float | None = None
    u_max: float = math.inf
    cutoff_hz: float = 100.0
    filter: str = "bilinear"
    bic_law: BicLaw = "ff_ref"
    force_gain: float = 1.0
    velocity_gain: float = 0.0

    def __post_init__(self) -> None:
        _set(self, "law", law_named(self.law))
        _set(self, "k_des", _real("k_des", self.k_des, "N/m", lower=0.0, strict=True))
        if self.b_des is not None:
            _set(self, "b_des", _real("b_des", self.b_des, "N s/m", lower=0.0))
        if self.law.b_des == "required" and self.b_des is None:
            raise ParameterError(f"law '{self.law}' needs b_des [N s/m] (the desired damping)")
        if self.law.b_des == "refused" and self.b_des is not None:
            raise ParameterError(f"law '{self.law}' renders a pure spring: drop b_des, or "
                                 f"use law '{seff_law(True)}'")
        for name in ("P", "D"):
            value = getattr(self, name)
            if value is not None:
                _set(self, name, _real(name, value, "N/m" if name == "P" else "N s/m"))
        u_max = _real("u_max", self.u_max, "N", lower=0.0, strict=True, allow_inf=True)
        _set(self, "u_max", u_max)
        _set(self, "cutoff_hz", _real("cutoff_hz", self.cutoff_hz, "Hz", lower=0.0, strict=True))
        if self.filter not in FILTER_METHODS:
            raise ParameterError(f"filter must be one of {', '.join(FILTER_METHODS)}, "
                                 f"got {self.filter!r}")
        _set(self, "force_gain", _real("force_gain", self.force_gain, "(a factor)"))
        _set(self, "velocity_gain", _real("velocity_gain", self.velocity_gain, "N s/m"))
        if self.free_gains and not self.law.free_gains:
            raise ParameterError("force_gain and velocity_gain are options of law "
                                 f"'{seff_law(False)}', not of {self.law.name!r}")
        if self.bic_law not in BIC_LAWS:
            raise ParameterError(f"bic_law must be one of {', '.join(BIC_LAWS)}, "
                                 f"got {self.bic_law!r}")

    @property
    def kind(self) -> str:
        """``"SEFF"``, ``"BIC"`` or ``"BIC-AF"``."""
        return self.law.kind

    @property
    def is_seff(self) -> bool:
        """True for the SEFF laws (the Kalman-filter step): ``law.estimator``."""
        return self.law.estimator

    @property
    def free_gains(self) -> bool:
        """True when force_gain or velocity_gain departs from the law (15)."""
        return self.force_gain != 1.0 or self.velocity_gain != 0.0

    @property
    def tuned(self) -> bool:
        """True when P and D are set."""
        return self.P is not None and self.D is not None

    def retuned(self, P: float, D: float) -> Controller:
        """A copy with the motor-mode tuning ``P`` [N/m], ``D`` [N s/m], validated as any
        :class:`Controller` (about 10 µs: nothing a tuner notices)."""
        return dataclasses.replace(self, P=float(P), D=float(D))

    def bic_tuning(self, params: SeaParams) -> tuple[float, ...]:
        """The run-time tuning vector of the BIC / BIC-AF step
        (:data:`~sea_codegen.derive.bic.BIC_TUNING`) for the actuator ``params``."""
        P, D = self.require_tuning()
        law = {"ff_ref": (1.0, 0.0), "eq9": (0.0, 0.0), "ff_s": (0.0, 1.0)}[self.bic_law]
        af = self.law.acceleration_feedforward
        if af:
            law = (0.0, 0.0)  # its u_ff already holds k_des x_l
        return (P / params.k, D / params.k, self.k_des, self.b_des or 0.0, *law,
                1.0 if af else 0.0)

    def require_tuning(self) -> tuple[float, float]:
        """(P [N/m], D [N s/m]), or a :class:`~sea_codegen.errors.GainError` saying how to
        give them."""
        if self.P is None or self.D is None:
            raise GainError(f"the {self.law} controller has no tuning: give P [N/m] and "
                            "D [N s/m] (or let a tuner pick them)")
        return self.P, self.D


@dataclass(frozen=True)
class Design:
    """One design: actuator + controller + estimator noise + sample time.

    Parameters
    ----------
    sea : SeaParams
        The actuator the controller and the Kalman filter are built for.
    controller : Controller or None
        The law and its tuning; None for an actuator-only design.
    estimator : NoiseSpec
        Noise specification of the Kalman filter (SEFF).
    Ts : float
        Sample time [s], finite and > 0.
    """

    sea: SeaParams
    controller: Controller | None = None
    estimator: NoiseSpec = field(default_factory=NoiseSpec)
    Ts: float = DEFAULT_TS

    def __post_init__(self) -> None:
        _set(self, "Ts", _real("Ts", self.Ts, "s", lower=0.0, strict=True))
        self.sea.check_sampling(self.Ts)

    # -- what the steps bake in -------------------------------------------------------
    def seff_step(self, voigt: bool | None = None) -> StepDesign:
        """The SEFF step this design generates: Kalman filter of ``estimator`` for ``sea``
        at ``Ts``; ``voigt`` defaults to the controller's law (spring without one)."""
        if voigt is None:
            voigt = self.controller is not None and self.controller.law.voigt
        return design_step(self.sea, seff_law(voigt), self.Ts, self.estimator)

    def bic_step(self) -> BicDesign:
        """The BIC / BIC-AF step: derivative filters of the controller's ``cutoff_hz``
        and ``filter`` (100 Hz Tustin without a controller)."""
        c = self.controller
        cutoff, method = (100.0, "bilinear") if c is None else (c.cutoff_hz, c.filter)
        return design_bic_step(self.sea, self.Ts, cutoff_hz=cutoff, method=method)

    def gains(self) -> np.ndarray:
        """The run-time gains ``K`` of the controller (``u = -K @ x_e`` for SEFF, on
        :data:`~sea_codegen.derive.bic.BIC_SIGNALS` for BIC / BIC-AF).

        Raises
        ------
        GainError
            Without a tuned controller, or (SEFF) for an unstable tuning.
        """
        c = self.require_controller()
        P, D = c.require_tuning()
        if c.is_seff:
            K = np.asarray(seff_gains(self.sea, c.k_des, P, D, c.b_des, reference=False).K,
                           dtype=np.float64)
            if c.free_gains:
                K = free_gains(K, self.sea, c.k_des, c.force_gain, c.velocity_gain)
            return K
        return bic_gains(self.sea, c.bic_tuning(self.sea))

    def all_gains(self) -> np.ndarray:
        """All the run-time gains, as the C's ``K[N_GAINS]``: :meth:`gains` (the
        feedback gains), then the reference gains :math:`K_r` of
        :mod:`sea_codegen.derive.tracking` (:attr:`n_ref` of them for SEFF, on ``r =
        [x_lr, xdot_lr, xddot_lr(, xdddot_lr)]``; the six on
        :data:`~sea_codegen.derive.tracking.BIC_REFERENCE_SIGNALS` for BIC / BIC-AF).

        Raises
        ------
        GainError
            As :meth:`gains`.
        """
        c = self.require_controller()
        P, D = c.require_tuning()
        if c.is_seff:
            g = seff_gains(self.sea, c.k_des, P, D, c.b_des)
            if c.free_gains:
                # the reference gains of the free K: K_r = K x_e,ref + u_ref on the
                # reference motion (derive/tracking.seff_reference_state), not (15)'s
                K = self.gains()
                return np.concatenate([K, reference_gains_for(self.sea, K, c.law.voigt)])
            return np.concatenate([np.asarray(g.K, dtype=np.float64),
                                   np.asarray(g.K_r, dtype=np.float64)])
        tuning = c.bic_tuning(self.sea)
        return np.concatenate([bic_gains(self.sea, tuning),
                               bic_reference_gains(self.sea, tuning)])

    @property
    def n_ref(self) -> int:
        """Length of the step's reference input ``r`` (``[x_lr, xdot_lr, xddot_lr]``, and
        ``xdddot_lr`` for SEFF Voigt)."""
        c = self.require_controller()
        return self.seff_step().n_ref if c.is_seff else self.bic_step().n_ref

    def require_controller(self) -> Controller:
        """The controller, or a :class:`~sea_codegen.errors.GainError` saying how to give
        one."""
        if self.controller is None:
            raise GainError("the design has no controller: give a [controller] table "
                            "(law, k_des, P, D) or the --k-des/--P/--D options")
        return self.controller

    def with_controller(self, controller: Controller | None) -> Design:
        """A copy with another controller (validated: ``replace(controller=...)``)."""
        return dataclasses.replace(self, controller=controller)

    def replace(self, **changes: Any) -> Design:
        """A copy with some fields changed (``sea``, ``controller``, ``estimator``,
        ``Ts``)."""
        return dataclasses.replace(self, **changes)

    # -- TOML -------------------------------------------------------------------------
    def to_toml(self, made_by: str | None = None) -> str:
        """The design as TOML text that :func:`load_design` reads back to an equal
        design (floats written with ``repr``, exactly; each value commented with its
        unit); ``made_by`` (e.g. the command that wrote it) is added as a comment."""
        lines = ["# A sea-codegen design, SI units: sea-codegen COMMAND --design FILE, or",
                 "# sea_codegen.load_design(FILE)."]
        lines += [("# Made by: " if i == 0 else "#   ") + line
                  for i, line in enumerate((made_by or "").splitlines())]
        lines.append("[sea]")
        lines += [_line(name, v) for name, v in self.sea.as_dict().items()]
        c = self.controller
        if c is not None:
            lines += ["", "[controller]", _line("law", c.law.name), _line("k_des", c.k_des)]
            for name in ("b_des", "P", "D"):
                value = getattr(c, name)
                if value is not None:
                    lines.append(_line(name, value))
            if math.isfinite(c.u_max):
                lines.append(_line("u_max", c.u_max))
            if c.free_gains:
                lines += [_line("force_gain", c.force_gain),
                          _line("velocity_gain", c.velocity_gain)]
            for name in ("cutoff_hz", "filter", "bic_law"):
                value = getattr(c, name)
                if not c.is_seff or value != _CONTROLLER_DEFAULTS[name]:
                    lines.append(_line(name, value))
        lines += ["", "[estimator]"]
        for f in dataclasses.fields(self.estimator):
            value = getattr(self.estimator, f.name)
            if value is not None:
                lines.append(_line(f.name, value))
        lines += ["", "[sampling]", _line("Ts", self.Ts)]
        return "\n".join(lines) + "\n"

    def write(self, path: str | Path, made_by: str | None = None) -> Path:
        """Write :meth:`to_toml` (with ``made_by``) to ``path``; return the path."""
        out = Path(path)
        out.write_text(self.to_toml(made_by), encoding="utf-8")
        return out


# ---------------------------------------------------------------------------------------
# Reading
# ---------------------------------------------------------------------------------------
_TABLES = ("sea", "controller", "estimator", "sampling")
_CONTROLLER_KEYS: dict[str, type | tuple[type, ...]] = {
    "law": str, "k_des": (int, float), "b_des": (int, float), "P": (int, float),
    "D": (int, float), "u_max": (int, float), "cutoff_hz": (int, float), "filter": str,
    "bic_law": str, "force_gain": (int, float), "velocity_gain": (int, float),
}
_CONTROLLER_DEFAULTS: dict[str, Any] = {f.name: f.default for f in dataclasses.fields(Controller)}
_ESTIMATOR_KEYS = tuple(f.name for f in dataclasses.fields(NoiseSpec))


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
        controller = _controller(data["controller"], source)
    estimator = NoiseSpec()
    if "estimator" in data:
        table = data["estimator"]
        _check_keys(table, _ESTIMATOR_KEYS, "estimator", source)
        for key, value in table.items():
            _check_number(value, "estimator", key, source)
        try:
            estimator = NoiseSpec(**table)
        except EstimatorError as exc:
            raise ParameterError(f"{source}: [estimator] {exc}") from None
    Ts = DEFAULT_TS
    if "sampling" in data:
        table = data["sampling"]
        _check_keys(table, ("Ts",), "sampling", source)
        if "Ts" in table:
            _check_number(table["Ts"], "sampling", "Ts", source)
            Ts = table["Ts"]
    try:
        return Design(sea=sea, controller=controller, estimator=estimator, Ts=Ts)
    except ParameterError as exc:
        where = "" if str(exc).startswith("[") else "[sampling] "  # [sea] check_sampling's
        raise ParameterError(f"{source}: {where}{exc}") from None


def _controller(table: dict[str, Any], source: str) -> Controller:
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
    try:
        return Controller(**table)
    except ParameterError as exc:
        raise ParameterError(f"{source}: [controller] {exc}") from None


def _check_keys(table: dict[str, Any], allowed: tuple[str, ...], name: str,
                source: str) -> None:
    unknown = sorted(set(table) - set(allowed))
    if unknown:
        raise ParameterError(f"{source}: unknown key(s) {', '.join(unknown)} in [{name}]; "
                             f"allowed: {', '.join(allowed)}")


def _check_number(value: Any, table: str, key: str, source: str) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(f"{source}: [{table}] {key} must be a number, got {value!r}")


def _real(name: str, value: Any, unit: str, lower: float | None = None,
          strict: bool = False, allow_inf: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(f"{name} must be a real number in {unit}, got {value!r}")
    v = float(value)
    if math.isnan(v) or (math.isinf(v) and not (allow_inf and v > 0)):
        raise ParameterError(f"{name} must be finite, got {value!r} {unit}")
    if lower is not None and (v <= lower if strict else v < lower):
        raise ParameterError(f"{name} must be {'>' if strict else '>='} {lower:g} {unit}, "
                             f"got {v!r}")
    return v


def _set(obj: object, name: str, value: Any) -> None:
    object.__setattr__(obj, name, value)


UNITS: dict[str, str] = {
    "M_m": "kg", "B_m": "N s/m", "M_l": "kg", "B_l": "N s/m", "k": "N/m",
    "k_des": "N/m", "b_des": "N s/m", "P": "N/m", "D": "N s/m", "u_max": "N",
    "cutoff_hz": "Hz", "velocity_gain": "N s/m", "encoder_step": "m", "accel_variance": "m^2/s^4",
    "support_accel_variance": "m^2/s^4", "motor_force_psd": "N^2 s",
    "gravity_psd": "(m/s^2)^2 s", "force_psd": "N^2/s (order 0) or N^2/s^3 (Voigt)",
    "Ts": "s",
}
"""Unit of every key of a design file (the comments :meth:`Design.to_toml` writes)."""


def _line(key: str, value: Any) -> str:
    text = f"{key} = {_num(value)}"
    unit = UNITS.get(key)
    return f"{text:<32s} # {unit}" if unit else text


def _num(value: Any) -> str:
    if isinstance(value, str):
        return f'"{value}"'
    return repr(float(value))


__all__ = ["Controller", "Design", "design_from_mapping", "load_design"]
