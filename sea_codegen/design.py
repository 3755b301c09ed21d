"""One design as a value: the actuator, the controller and its tuning, the estimator's
noise specification and the sample time.

:class:`Design` holds its typed parts -- :class:`~sea_codegen.params.SeaParams` (the
actuator), :class:`Controller` (the law, :class:`~sea_codegen.laws.Law`, and its tuning),
:class:`NoiseSpec` (the Kalman filter's noises), ``Ts``, :class:`Hardware` (delay,
force loop, friction of the actuator on the bench) -- each validated when made: a
value of the wrong type, non-finite or out of range raises a typed error naming it, and
every copy (``dataclasses.replace``, :meth:`Design.with_controller`,
:meth:`Controller.retuned`) is validated again. Nothing here computes a step: what a design
bakes into its step and its gains is :mod:`sea_codegen.numeric.baked`; its TOML file is
read and written by :mod:`sea_codegen.designfile`.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any, Final, Literal, get_args

import numpy as np
import numpy.typing as npt

from sea_codegen.errors import EstimatorError, GainError, ParameterError
from sea_codegen.kinds import LINEAR, ActuatorKind
from sea_codegen.laws import Law, law_named, seff_law
from sea_codegen.params import SeaParams
from sea_codegen.sensors import PAPER_SENSORS, STANDARD_GRAVITY, AccelMount, SensorSet

Array = npt.NDArray[np.float64]
"""A float64 NumPy array."""

# ---------------------------------------------------------------------------------------
# Defaults of NoiseSpec (immutable module constants).
#
# Rule: the paper (Sec. 6) fixes the sensor noises (0.1 µm encoder step, 0.006 m²/s⁴
# accelerometer variance) but tunes the process noises "by trial and error". We derive them
# from the simulation scenario instead: a continuous white noise of PSD S acting for one
# sample T_ref = 1 ms has the variance of a per-sample noise of standard deviation σ when
# S = σ² T_ref. σ is the largest change per unit time that the driven quantity shows in
# the paper's simulation:
#
# * f_ext is the chirp of amplitude F = 5 N up to f = 5.5 Hz, so |d f_ext/dt| <= 2π f F
#   (zero-order model, random walk on f_ext) and |d² f_ext/dt²| <= (2π f)² F (first-order
#   model, random walk on fdot_ext);
# * the motor force is known up to σ_p = 0.1 N (2 % of F: friction, ripple, force constant);
# * the gravity input is known up to σ_g = 0.01 m/s² (≈ 0.1 % of g: tilt, calibration).
# ---------------------------------------------------------------------------------------
_T_REF: Final = 1e-3
"""Reference sample time of the paper [s]."""
_CHIRP_AMPLITUDE: Final = 5.0
"""Amplitude of the external-force chirp of Sec. 6 [N]."""
_CHIRP_MAX_FREQ: Final = 5.5
"""Highest frequency of the chirp of Sec. 6 [Hz]."""
_SIGMA_MOTOR_FORCE: Final = 0.1
"""Uncertainty of the applied motor force [N]."""
_SIGMA_GRAVITY: Final = 0.01
"""Uncertainty of the gravity input [m/s²]."""

DEFAULT_ENCODER_STEP: Final = 1e-7
"""Encoder quantization step of Sec. 6 [m] (0.1 µm)."""
DEFAULT_ACCEL_VARIANCE: Final = 0.006
"""Load-accelerometer noise variance of Sec. 6 [m²/s⁴]."""
DEFAULT_TORQUE_VARIANCE: Final = 2.5e-3
"""Spring torque (force) sensor noise variance [N²]: σ = 0.05 N, 1 % of the 5 N chirp of
Sec. 6 (a strain-gauge sensor's noise, docs/sensors.md; written as the decimal the design
file holds)."""
DEFAULT_GYRO_VARIANCE: Final = 4e-6
"""Load gyroscope noise variance [(rad/s)²; m²/s² for a linear actuator's velocity
sensor]: σ = 2 mrad/s (0.11 °/s), a MEMS gyroscope's 0.005 °/s/√Hz over the 500 Hz of a
1 kHz sample (docs/sensors.md)."""
DEFAULT_MOTOR_FORCE_PSD: Final = _SIGMA_MOTOR_FORCE**2 * _T_REF
"""Default PSD of w_p [N² s] (1e-5)."""
DEFAULT_GRAVITY_PSD: Final = _SIGMA_GRAVITY**2 * _T_REF
"""Default PSD of w_g [(m/s²)² s] (1e-7)."""
DEFAULT_FORCE_PSD_ORDER0: Final = (2 * math.pi * _CHIRP_MAX_FREQ * _CHIRP_AMPLITUDE) ** 2 * _T_REF
"""Default PSD of w_ext for the zero-order model [N²/s] (≈ 29.9)."""
DEFAULT_FORCE_PSD_ORDER1: Final = (
    (2 * math.pi * _CHIRP_MAX_FREQ) ** 2 * _CHIRP_AMPLITUDE
) ** 2 * _T_REF
"""Default PSD of w_ext for the first-order model [N²/s³] (≈ 3.56e4)."""


_OPTIONAL = ("force_psd", "accel_radius", "operating_angle")
"""The :class:`NoiseSpec` fields that may be None."""
_ANGLES = ("gravity_angle", "operating_angle")
"""The :class:`NoiseSpec` fields that may be negative (checked by the mount)."""


@dataclass(frozen=True)
class NoiseSpec:
    """Sensor and process noises of the Kalman filter.

    Defaults: the sensor values of Sec. 6 of the paper; the process noises follow the rule
    ``S = σ² · 1 ms`` with σ the largest per-second change of the driven quantity in the
    paper's simulation (see the module source): :data:`DEFAULT_MOTOR_FORCE_PSD`,
    :data:`DEFAULT_GRAVITY_PSD`, :data:`DEFAULT_FORCE_PSD_ORDER0`,
    :data:`DEFAULT_FORCE_PSD_ORDER1`.

    Parameters
    ----------
    encoder_step : float
        Motor encoder quantization step q [m], > 0; the measurement variance is q²/12 [m²].
        Default 1e-7 (0.1 µm).
    accel_variance : float
        Variance of the load accelerometer noise v_al [m²/s⁴], >= 0. Default 0.006.
    support_accel_variance : float
        Variance of the support accelerometer noise v_r [m²/s⁴], >= 0. Only used with
        ``accelerometer="delta"``, where the variance of Δa is the sum of the two.
        Default 0.
    motor_force_psd : float
        Two-sided PSD of the motor-force process noise w_p [N² s], >= 0. Default 1e-5.
    gravity_psd : float
        PSD of the gravity noise w_g [(m/s²)² s], >= 0 (a known-input error for
        ``gravity="input"``, the random-walk intensity for ``gravity="state"``, unused for
        ``gravity="none"``). Default 1e-7.
    force_psd : float or None
        PSD of w_ext, >= 0: for ``force_order=0`` the random walk of f_ext [N²/s], for
        ``force_order=1`` the noise driving d(fdot_ext)/dt [N²/s³]. ``None`` (default)
        picks the order's default, see :meth:`force_psd_for`.
    sensors : SensorSet or sequence of str
        The sensors the filter reads (:class:`~sea_codegen.sensors.SensorSet`; names are
        made one). Default: the paper's, motor encoder + load accelerometer.
    load_encoder_step : float
        Load encoder quantization step [m], > 0 (the ``load_encoder`` sensor). Default
        1e-7 (0.1 µm, as the motor encoder).
    torque_variance : float
        Variance of the spring torque (force) sensor's noise [N²], >= 0 (the
        ``spring_torque`` sensor). Default :data:`DEFAULT_TORQUE_VARIANCE`.
    gyro_variance : float
        Variance of the load gyroscope's noise [m²/s²; a rotary joint's (rad/s)²], >= 0
        (the ``load_gyro`` sensor). Default :data:`DEFAULT_GYRO_VARIANCE`. Its bias is not
        estimated (docs/sensors.md measures what it costs).
    accel_radius : float or None
        A rotary joint's load accelerometer on the link at this radius r [m], > 0, its
        axis tangential: it reads :math:`a_t = r\\ddot\\theta_l + g\\cos(\\theta_l -
        \\theta_g)` [m/s²] (``y`` entry ``a_t``; :class:`~sea_codegen.sensors.AccelMount`,
        which says how the filter takes the gravity term). None (default): the load
        accelerometer reads the model's load acceleration (4) (a rotary joint's
        :math:`\\ddot\\theta_l` [rad/s²], an idealised sensor).
    accel_gravity : float
        g [m/s²] >= 0 for the mounted accelerometer. Default 9.80665.
    gravity_angle : float
        :math:`\\theta_g` [rad]: the link angle at which gravity lies along the mounted
        accelerometer's tangential axis (the link horizontal). Default 0.
    operating_angle : float or None
        :math:`\\theta_0` [rad]: the filter linearises the gravity term about it; None
        (default): the caller compensates it with the estimated angle.

    Raises
    ------
    EstimatorError
        If a field is not a finite real number, is negative, ``encoder_step`` or
        ``load_encoder_step`` is not > 0, every process noise is zero, or ``sensors`` is
        no valid set; the message names the field.
    """

    encoder_step: float = DEFAULT_ENCODER_STEP
    accel_variance: float = DEFAULT_ACCEL_VARIANCE
    support_accel_variance: float = 0.0
    motor_force_psd: float = DEFAULT_MOTOR_FORCE_PSD
    gravity_psd: float = DEFAULT_GRAVITY_PSD
    force_psd: float | None = None
    sensors: SensorSet = PAPER_SENSORS
    load_encoder_step: float = DEFAULT_ENCODER_STEP
    torque_variance: float = DEFAULT_TORQUE_VARIANCE
    gyro_variance: float = DEFAULT_GYRO_VARIANCE
    accel_radius: float | None = None
    accel_gravity: float = STANDARD_GRAVITY
    gravity_angle: float = 0.0
    operating_angle: float | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.sensors, SensorSet):
            object.__setattr__(self, "sensors", SensorSet(self.sensors))
        mount = None
        if self.accel_radius is not None:
            mount = AccelMount(self.accel_radius, self.accel_gravity, self.gravity_angle,
                               self.operating_angle)
        elif self.operating_angle is not None:
            raise EstimatorError("operating_angle is given without accel_radius: the "
                                 "mounted accelerometer's radius")
        if mount != self.sensors.accel:  # the fields are the one source of the mount
            object.__setattr__(self, "sensors", SensorSet(self.sensors.names, mount))
        for f in fields(self):
            value = getattr(self, f.name)
            if (value is None and f.name in _OPTIONAL) or f.name == "sensors":
                continue
            if f.name in _ANGLES:
                object.__setattr__(self, f.name, float(value))
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise EstimatorError(f"{f.name} must be a real number, got {value!r}")
            value = float(value)
            if not math.isfinite(value):
                raise EstimatorError(f"{f.name} must be finite, got {value!r}")
            if value < 0:
                raise EstimatorError(f"{f.name} must be >= 0, got {value!r}")
            object.__setattr__(self, f.name, value)
        for name in ("encoder_step", "load_encoder_step"):
            if getattr(self, name) <= 0:
                raise EstimatorError(f"{name} must be > 0 m, got {getattr(self, name)!r}")
        if self.motor_force_psd == 0 and self.gravity_psd == 0 and self.force_psd == 0:
            raise EstimatorError(
                "motor_force_psd, gravity_psd and force_psd are all 0: at least one process "
                "noise must be > 0"
            )

    def measurement_variances(self, sensors: SensorSet | None = None,
                              accelerometer: str = "load") -> list[float]:
        """The measurement variances of ``sensors`` (default :attr:`sensors`), in the
        order of ``y``: an encoder's ``q²/12`` [m²], the accelerometer's
        ``accel_variance`` [m²/s⁴] (plus ``support_accel_variance`` for
        ``accelerometer="delta"``, Δa of (5)), the torque sensor's ``torque_variance``
        [N²]."""
        values = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "sensors"}
        if accelerometer == "delta":
            values["accel_variance"] = self.accel_variance + self.support_accel_variance
        return (self.sensors if sensors is None else sensors).variances(values)

    def force_psd_for(self, force_order: int) -> float:
        """Return the PSD of w_ext for a force model order.

        Parameters
        ----------
        force_order : {0, 1}
            Order of the external-force model.

        Returns
        -------
        float
            :attr:`force_psd` if set, else :data:`DEFAULT_FORCE_PSD_ORDER0` [N²/s] or
            :data:`DEFAULT_FORCE_PSD_ORDER1` [N²/s³].
        """
        if force_order not in (0, 1):
            raise EstimatorError(f"force_order must be 0 or 1, got {force_order!r}")
        if self.force_psd is not None:
            return self.force_psd
        return DEFAULT_FORCE_PSD_ORDER0 if force_order == 0 else DEFAULT_FORCE_PSD_ORDER1

    def process_psd(self, noise: tuple[str, ...], force_order: int) -> Array:
        """Return the diagonal continuous PSD matrix Qc for the named process noises.

        Parameters
        ----------
        noise : tuple of str
            Names of the process noises (``AugmentedModel.process_noise``), from
            ``"w_p"``, ``"w_g"``, ``"w_ext"``.
        force_order : {0, 1}
            Order of the external-force model (selects the default of ``force_psd``).

        Returns
        -------
        numpy.ndarray
            ``diag(PSD)`` in the order of ``noise``, units as the fields.
        """
        table = {
            "w_p": self.motor_force_psd,
            "w_g": self.gravity_psd,
            "w_ext": self.force_psd_for(force_order),
        }
        try:
            return np.diag([table[name] for name in noise]).astype(np.float64)
        except KeyError as exc:
            raise EstimatorError(f"unknown process noise {exc.args[0]!r}") from None


DEFAULT_GATE_LOAD_FORCE: Final = 100.0
"""Default unknown step of the external force the innovation gate explains [N]: 20 times
the chirp amplitude of Sec. 6, 5 times the 20 N push of the start-up tests."""
DEFAULT_GATE_MOTOR_FORCE: Final = 30.0
"""Default unknown step of a motor-side force the gate explains [N]: friction, cogging, a
force-constant error, and the spring force of a push the step starts under (not
observable at the start: ``_start`` takes the spring relaxed), 1.5 times the 20 N push of
the start-up tests."""
DEFAULT_GATE_SIGMAS: Final = 6.0
"""Default width of the gate's noise term, in standard deviations of the steady-state
innovation."""
DEFAULT_SATURATION_TICKS: Final = 50
"""Default consecutive ticks at the limit before the step reports SATURATED."""
DEFAULT_FAULT_TICKS: Final = 10
"""Default consecutive rejected ticks before the step latches FAULT."""


@dataclass(frozen=True)
class SafetySpec:
    """What the generated step checks beyond finiteness (issue 30): the innovation gate,
    sustained saturation and the latched fault (:mod:`sea_codegen.numeric.gate`).

    Parameters
    ----------
    gate_load_force : float
        The largest unknown step of the external force on the load [N], >= 0, that a
        reading may show and still be accepted (a push, an impact). Default 100 N.
    gate_motor_force : float
        The largest unknown step of a force on the motor side [N], >= 0 (friction,
        cogging, a drive that does not apply the command, the spring force of a push at
        power-up). Default 30 N.
    gate_sigmas : float
        Width of the noise term of the gate, in standard deviations of the steady-state
        innovation (SEFF) or of the encoder's quantisation (BIC), > 0. Default 6.
    saturation_ticks : int
        Consecutive ticks with the force at its limit after which the step returns
        SATURATED, >= 1. Default 50.
    fault_ticks : int
        Consecutive rejected ticks after which the step latches FAULT, >= 1. Default 10.

    Raises
    ------
    ParameterError
        For a value of the wrong type, non-finite or out of range; the message names it.
    """

    gate_load_force: float = DEFAULT_GATE_LOAD_FORCE
    gate_motor_force: float = DEFAULT_GATE_MOTOR_FORCE
    gate_sigmas: float = DEFAULT_GATE_SIGMAS
    saturation_ticks: int = DEFAULT_SATURATION_TICKS
    fault_ticks: int = DEFAULT_FAULT_TICKS

    def __post_init__(self) -> None:
        _set(self, "gate_load_force", _real("gate_load_force", self.gate_load_force, "N",
                                            lower=0.0))
        _set(self, "gate_motor_force", _real("gate_motor_force", self.gate_motor_force, "N",
                                             lower=0.0))
        _set(self, "gate_sigmas", _real("gate_sigmas", self.gate_sigmas, "(standard "
                                        "deviations)", lower=0.0, strict=True))
        for name in ("saturation_ticks", "fault_ticks"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or not (
                    1 <= value <= 2**31 - 1):
                raise ParameterError(f"{name} must be a whole number of ticks from 1 to "
                                     f"2^31 - 1, got {value!r}")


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
    actuator : ActuatorKind
        The kind of the actuator the controller is for, whose units its messages use (a
        rotary joint's: N m/rad, N m s/rad, N m); :class:`Design` sets it to its actuator's.
        Not compared: two controllers of equal values are equal.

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
    actuator: ActuatorKind = field(default=LINEAR, compare=False, repr=False)

    def __post_init__(self) -> None:
        units = self.actuator
        stiffness, damping = units.stiffness, units.damping
        _set(self, "law", law_named(self.law))
        _set(self, "k_des", _real("k_des", self.k_des, stiffness, lower=0.0, strict=True))
        if self.b_des is not None:
            _set(self, "b_des", _real("b_des", self.b_des, damping, lower=0.0))
        if self.law.b_des == "required" and self.b_des is None:
            raise ParameterError(f"law '{self.law}' needs b_des [{damping}] (the desired "
                                 "damping)")
        if self.law.b_des == "refused" and self.b_des is not None:
            raise ParameterError(f"law '{self.law}' renders a pure spring: drop b_des, or "
                                 f"use law '{seff_law(True)}'")
        for name in ("P", "D"):
            value = getattr(self, name)
            if value is not None:
                _set(self, name, _real(name, value, stiffness if name == "P" else damping))
        u_max = _real("u_max", self.u_max, units.force, lower=0.0, strict=True,
                      allow_inf=True)
        _set(self, "u_max", u_max)
        _set(self, "cutoff_hz", _real("cutoff_hz", self.cutoff_hz, "Hz", lower=0.0, strict=True))
        if self.filter not in FILTER_METHODS:
            raise ParameterError(f"filter must be one of {', '.join(FILTER_METHODS)}, "
                                 f"got {self.filter!r}")
        _set(self, "force_gain", _real("force_gain", self.force_gain, "(a factor)"))
        _set(self, "velocity_gain", _real("velocity_gain", self.velocity_gain, damping))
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
            u = self.actuator
            raise GainError(f"the {self.law} controller has no tuning: give P [{u.stiffness}] "
                            f"and D [{u.damping}] (or let a tuner pick them)")
        return self.P, self.D


HARDWARE_SCALED: tuple[str, ...] = ("delay", "force_bandwidth")
"""The :class:`Hardware` fields an uncertainty box can scale (``--uncertainty
delay=20%``): the linear loop's."""


@dataclass(frozen=True)
class Hardware:
    """What the actuator on the bench adds to the two-mass model (SI units).

    The default is the ideal actuator of the paper: the force computed from a tick's
    measurements acts at that very instant, the motor is an ideal force source and
    friction is viscous only. ``delay`` and ``force_bandwidth`` enter the linear sampled
    loop (:func:`sea_codegen.sim.loop.assemble_loop`); the Coulomb friction is not
    linear and enters the time simulation only (:func:`sea_codegen.sim.run.simulate`).
    A SEFF design's step knows its ``delay`` (it predicts over it:
    :attr:`sea_codegen.numeric.steps.StepDesign.split`); no step models the force loop
    or the friction.

    Parameters
    ----------
    delay : float
        Time from sampling the sensors to the force command taking effect [s],
        0 <= delay <= Ts (checked by :class:`Design`): over each sample the command of
        the tick before acts for ``delay``, then the new one. Default 0.
    force_bandwidth : float or None
        Bandwidth of the drive's force (current) loop [Hz], > 0: the motor force follows
        the command through :math:`\\omega_c/(s + \\omega_c)`, :math:`\\omega_c = 2\\pi`
        ``force_bandwidth``. None (default): an ideal force source.
    coulomb_m, coulomb_l : float
        Coulomb friction on the motor and on the load side [N], >= 0: a force of that
        size against the side's velocity. Default 0.
    stiction_m : float or None
        Breakaway (static) friction on the motor side [N], >= ``coulomb_m``, decaying to
        ``coulomb_m`` with the speed as :math:`e^{-(v/v_s)^2}` (Stribeck); None
        (default): none above the Coulomb level.
    stribeck_velocity : float
        :math:`v_s` of the Stribeck curve [m/s], > 0. Default 0.01.

    Raises
    ------
    ParameterError
        For a value of the wrong type, non-finite or out of range; the message names it.
    """

    delay: float = 0.0
    force_bandwidth: float | None = None
    coulomb_m: float = 0.0
    coulomb_l: float = 0.0
    stiction_m: float | None = None
    stribeck_velocity: float = 0.01

    def __post_init__(self) -> None:
        _set(self, "delay", _real("delay", self.delay, "s", lower=0.0))
        if self.force_bandwidth is not None:
            _set(self, "force_bandwidth", _real("force_bandwidth", self.force_bandwidth,
                                                "Hz", lower=0.0, strict=True))
        for name in ("coulomb_m", "coulomb_l"):
            _set(self, name, _real(name, getattr(self, name), "N", lower=0.0))
        _set(self, "stribeck_velocity", _real("stribeck_velocity", self.stribeck_velocity,
                                              "m/s", lower=0.0, strict=True))
        if self.stiction_m is not None:
            _set(self, "stiction_m", _real("stiction_m", self.stiction_m, "N",
                                           lower=self.coulomb_m))

    @property
    def linear_ideal(self) -> bool:
        """No delay and an ideal force source: the linear loop is the paper's."""
        return self.delay == 0.0 and self.force_bandwidth is None

    @property
    def frictionless(self) -> bool:
        """No Coulomb friction (nor stiction) on either side."""
        return self.coulomb_m == 0.0 and self.coulomb_l == 0.0 and not self.stiction_m

    @property
    def ideal(self) -> bool:
        """The paper's actuator: :attr:`linear_ideal` and :attr:`frictionless`."""
        return self.linear_ideal and self.frictionless

    @property
    def omega_c(self) -> float | None:
        """:math:`\\omega_c = 2\\pi` ``force_bandwidth`` [rad/s] (None: ideal)."""
        return None if self.force_bandwidth is None else 2 * math.pi * self.force_bandwidth

    def check_sampling(self, Ts: float) -> None:
        """Check ``delay <= Ts`` [s] (a longer delay is a firmware that writes its force
        more than a tick late: not modelled)."""
        if self.delay > Ts:
            raise ParameterError(f"[hardware] delay = {self.delay:g} s is longer than the "
                                 f"sample time Ts = {Ts:g} s: give 0 <= delay <= Ts (from "
                                 "sampling the sensors to the force acting)")

    def corners(self, uncertainty: Mapping[str, float], Ts: float = math.inf
                ) -> list[Hardware]:
        """The true actuators of a box of relative errors on :data:`HARDWARE_SCALED`
        (``{"delay": 0.2}``: ±20 %; other names are ignored, the five parameters' box is
        :func:`~sea_codegen.params.box_corners`'): this one first, then every corner (a
        zero delay or an ideal force loop has none; a delay is held to the sample time
        ``Ts`` [s], the longest the loop models; duplicates are dropped).

        Raises
        ------
        ParameterError
            For an uncertainty outside [0, 1).
        """
        names = [n for n in HARDWARE_SCALED if uncertainty.get(n, 0.0) > 0.0
                 and getattr(self, n) not in (None, 0.0)]
        out = [self]
        for name in HARDWARE_SCALED:
            u = uncertainty.get(name, 0.0)
            if not 0.0 <= u < 1.0:
                raise ParameterError(f"uncertainty of {name} must be in [0, 100) %, got "
                                     f"{100 * u:g} %")
        for signs in itertools.product((-1.0, 1.0), repeat=len(names)):
            corner = self.scaled(**{n: 1.0 + s * uncertainty[n]
                                    for n, s in zip(names, signs, strict=True)})
            corner = dataclasses.replace(corner, delay=min(corner.delay, Ts))
            if corner not in out:
                out.append(corner)
        return out

    def scaled(self, **factors: float) -> Hardware:
        """A copy with the named fields of :data:`HARDWARE_SCALED` multiplied by their
        factors (an ideal force loop stays ideal)."""
        changes: dict[str, Any] = {}
        for name, factor in factors.items():
            if name not in HARDWARE_SCALED:
                raise ParameterError(f"unknown hardware field {name!r} to scale; use "
                                     f"{', '.join(HARDWARE_SCALED)}")
            value = getattr(self, name)
            changes[name] = None if value is None else value * factor
        return dataclasses.replace(self, **changes)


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
    hardware : Hardware
        What the actuator on the bench adds: delay, force-loop bandwidth, Coulomb friction
        (default: the ideal actuator), with ``delay <= Ts``.
    safety : SafetySpec
        The step's innovation gate, saturation and fault counts.

    The controller is made to speak the actuator's units (``Controller.actuator``), and a
    drive's torque limit (:attr:`~sea_codegen.params.Drive.u_max`, at the joint) is its
    ``u_max`` unless it has a lower one; a higher one is refused.
    """

    sea: SeaParams
    controller: Controller | None = None
    estimator: NoiseSpec = field(default_factory=NoiseSpec)
    Ts: float = DEFAULT_TS
    hardware: Hardware = field(default_factory=Hardware)
    safety: SafetySpec = field(default_factory=SafetySpec)

    def __post_init__(self) -> None:
        _set(self, "Ts", _real("Ts", self.Ts, "s", lower=0.0, strict=True))
        self.sea.check_sampling(self.Ts)
        if not isinstance(self.hardware, Hardware):
            raise ParameterError(f"hardware must be a Hardware, got {self.hardware!r}")
        self.hardware.check_sampling(self.Ts)
        if self.estimator.sensors.accel is not None and self.sea.kind.linear:
            raise ParameterError("[estimator] accel_radius is a rotary joint's: the mounted "
                                 "accelerometer reads r theta_l'' plus gravity through the "
                                 "link angle; a linear actuator's reads its acceleration: "
                                 "drop accel_radius (or give [sea] kind = \"rotary\")")
        c = self.controller
        if c is not None:
            if c.actuator != self.sea.kind:
                c = dataclasses.replace(c, actuator=self.sea.kind)
            limit = math.inf if self.sea.drive is None else self.sea.drive.u_max
            if math.isfinite(limit) and not c.u_max <= limit:
                if math.isfinite(c.u_max):
                    raise ParameterError(
                        f"[controller] u_max = {c.u_max:g} {self.sea.kind.force} is more than "
                        f"the drive's limit {limit:g} {self.sea.kind.force} at the joint "
                        "([drive]: N eta motor_torque_max, or torque_max); give a lower u_max "
                        "or drop it (the drive's limit is the default)")
                c = dataclasses.replace(c, u_max=limit)
            _set(self, "controller", c)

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
        ``Ts``, ``hardware``, ``safety``)."""
        return dataclasses.replace(self, **changes)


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


__all__ = ["Controller", "Design", "Hardware", "NoiseSpec", "SafetySpec", "SensorSet"]
