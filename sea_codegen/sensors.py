"""The sensors an SEA carries, and the set of them a design's Kalman filter reads (issue 27).

A sensor is one entry of the measurement vector ``y`` of the SEFF step. Five are known
(:data:`SENSORS`, in the order they take in ``y``; what each reads is derived in
:func:`sea_codegen.model.sensor_outputs`):

=================  ===============  ====  ===========================  =====================
name               ``y`` entry      unit  what it reads                its noise setting
=================  ===============  ====  ===========================  =====================
``motor_encoder``  ``x_m_enc``      m     the motor position x_m       ``encoder_step``
``load_accel``     ``a_l``          m/s²  the load acceleration (4)    ``accel_variance``
``load_encoder``   ``x_l_enc``      m     the load position x_l        ``load_encoder_step``
``spring_torque``  ``tau_s``        N     the spring force k(x_m-x_l)  ``torque_variance``
``load_gyro``      ``xdot_l_gyro``  m/s   the load velocity ẋ_l        ``gyro_variance``
=================  ===============  ====  ===========================  =====================

(the settings are fields of :class:`~sea_codegen.design.NoiseSpec`).
An encoder's setting is its quantisation step ``q`` (variance ``q²/12``), the others' their
noise variance. A rotary SEA reads the same with M → J, x → θ, f → τ (docs/sensors.md): its
``load_gyro`` is a gyroscope on the link, θ̇_l [rad/s] (``omega_l_gyro``), and its
``load_accel`` the angular acceleration θ̈_l [rad/s²] unless the design gives the
accelerometer's mounting radius (:class:`AccelMount`: a MEMS accelerometer's tangential
axis, r θ̈_l plus gravity, in m/s²).

:class:`SensorSet` is the set, a validated value: it holds the motor encoder (every set
does: the paper's estimator and every SEA read the motor's position) and any of the four
others; :data:`PAPER_SENSORS` is the paper's (motor encoder + load accelerometer, Sec. 4),
the default everywhere. A set without the motor encoder is refused, with the state the
remaining sensors cannot see when there is one (derived in SymPy:
``gen/model_formulas.UNOBSERVABLE``). Nothing here computes a filter:
:mod:`sea_codegen.numeric.estimator` builds the measurement model and the Kalman gain of a
set.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

from sea_codegen.errors import EstimatorError
from sea_codegen.gen import model_formulas
from sea_codegen.kinds import LINEAR, ActuatorKind


@dataclass(frozen=True)
class Sensor:
    """One sensor (see the module's table).

    Attributes
    ----------
    name : str
        Its name in a design file, e.g. ``"load_encoder"``.
    output : str
        Its entry of ``y`` (and its column of a log), e.g. ``"x_l_enc"``.
    unit : str
        The unit of its reading (SI).
    noise : str
        The name of its measurement noise in the model, e.g. ``"v_l"``.
    setting : str
        The :class:`~sea_codegen.design.NoiseSpec` field of its noise.
    quantised : bool
        True: ``setting`` is a quantisation step ``q`` [unit], the variance ``q²/12``;
        False: ``setting`` is the variance [unit²].
    label : str
        In words, for messages and headers.
    quantity : str
        What it reads: ``"position"``, ``"velocity"``, ``"acceleration"`` or ``"force"``
        (the attribute of
        an :class:`~sea_codegen.kinds.ActuatorKind` that gives its unit, ``unit`` being the
        linear one).
    """

    name: str
    output: str
    unit: str
    noise: str
    setting: str
    quantised: bool
    label: str
    quantity: str

    def variance(self, value: float) -> float:
        """The measurement variance [unit²] of the setting ``value``."""
        return value**2 / 12.0 if self.quantised else value


SENSORS: tuple[Sensor, ...] = (
    Sensor("motor_encoder", "x_m_enc", "m", "v_m", "encoder_step", True, "motor encoder",
           "position"),
    Sensor("load_accel", "a_l", "m/s^2", "v_al", "accel_variance", False,
           "load accelerometer", "acceleration"),
    Sensor("load_encoder", "x_l_enc", "m", "v_l", "load_encoder_step", True, "load encoder",
           "position"),
    Sensor("spring_torque", "tau_s", "N", "v_s", "torque_variance", False,
           "spring torque (force) sensor", "force"),
    Sensor("load_gyro", "xdot_l_gyro", "m/s", "v_w", "gyro_variance", False,
           "load gyroscope", "velocity"),
)
"""The known sensors, in the order of their entries of ``y``."""
SENSOR_NAMES: tuple[str, ...] = tuple(s.name for s in SENSORS)
"""Their names."""
REQUIRED = "motor_encoder"
"""The sensor every set holds."""
TANGENTIAL = "a_t"
"""The ``y`` entry of a mounted load accelerometer (:class:`AccelMount`) [m/s²]."""


def sensor_named(name: str) -> Sensor:
    """The :class:`Sensor` of ``name``.

    Raises
    ------
    EstimatorError
        For an unknown name (the message lists the known ones).
    """
    for s in SENSORS:
        if s.name == name:
            return s
    raise EstimatorError(f"unknown sensor {name!r}; the sensors are "
                         f"{', '.join(SENSOR_NAMES)}")


STANDARD_GRAVITY = 9.80665
"""g [m/s²], the default of :attr:`AccelMount.gravity`."""


@dataclass(frozen=True)
class AccelMount:
    r"""Where a rotary joint's load accelerometer sits: a MEMS accelerometer on the link at
    the radius ``radius`` from the joint's axis, its axis tangential (issue 28). It reads
    (derived in :func:`sea_codegen.model.tangential_acceleration`)

    .. math:: a_t = r\,\ddot\theta_l + g\cos(\theta_l - \theta_g) \quad [m/s^2],

    with :math:`\theta_g` the link angle at which gravity lies along the tangential axis
    (the link horizontal, the axis pointing up: the sensor at rest reads +g). The gravity
    term depends on the state; the filter takes it one of two ways:

    * ``operating_angle`` None (the default): **compensated by the caller**. The step is
      fed :math:`a_t - g\cos(\hat\theta_l - \theta_g)` with :math:`\hat\theta_l` the
      estimate (the previous tick's, advanced by one sample:
      :func:`sea_codegen.sim.link.fed_reading`); its row is
      :math:`r\,\ddot\theta_l`'s.
    * ``operating_angle`` :math:`\theta_0` [rad]: **linearised about it**. The step is fed
      :math:`a_t - c_0` with the constant :math:`c_0 = g\cos(\theta_0 - \theta_g) +
      g\sin(\theta_0 - \theta_g)\,\theta_0`, and its row has the entry
      :math:`-g\sin(\theta_0 - \theta_g)` on :math:`\theta_l` (the accelerometer an
      inclinometer too); away from :math:`\theta_0` the rest of the cosine is an error.

    What remains of either, and of the radial axis' :math:`-r\dot\theta_l^2 + g\sin(
    \theta_l - \theta_g)` on a misaligned sensor, is measured in docs/sensors.md
    (:mod:`sea_codegen.sim.link`).

    Parameters
    ----------
    radius : float
        r [m], finite and > 0.
    gravity : float
        g [m/s²], finite and >= 0 (0: a joint whose axis is vertical). Default
        :data:`STANDARD_GRAVITY`.
    gravity_angle : float
        :math:`\theta_g` [rad], finite. Default 0.
    operating_angle : float or None
        :math:`\theta_0` [rad], finite: linearised about it; None: compensated.

    Raises
    ------
    EstimatorError
        For a value out of range, naming its ``[estimator]`` key.
    """

    radius: float
    gravity: float = STANDARD_GRAVITY
    gravity_angle: float = 0.0
    operating_angle: float | None = None

    def __post_init__(self) -> None:
        for key, value, low in (("accel_radius", self.radius, "> 0"),
                                ("accel_gravity", self.gravity, ">= 0"),
                                ("gravity_angle", self.gravity_angle, None),
                                ("operating_angle", self.operating_angle, None)):
            if value is None and key == "operating_angle":
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not \
                    math.isfinite(value):
                raise EstimatorError(f"{key} must be a finite number, got {value!r}")
            if (low == "> 0" and value <= 0) or (low == ">= 0" and value < 0):
                raise EstimatorError(f"{key} must be {low}, got {value!r}")

    @property
    def linearised(self) -> bool:
        """True when the filter is linearised about :attr:`operating_angle`."""
        return self.operating_angle is not None

    @property
    def text(self) -> str:
        """In words, for ``y``'s documentation."""
        how = (f"linearised about {self.operating_angle:g} rad" if self.linearised
               else "gravity compensated by the caller")
        return (f"at r = {self.radius:g} m, g = {self.gravity:g} m/s^2, theta_g = "
                f"{self.gravity_angle:g} rad, {how}")


@dataclass(frozen=True)
class SensorSet:
    """The sensors a design's Kalman filter reads, in the order of ``y``.

    Parameters
    ----------
    names : iterable of str
        Sensor names (:data:`SENSOR_NAMES`), in any order, each at most once; kept in the
        order of :data:`SENSORS`. Default: the paper's, motor encoder + load accelerometer.
    accel : AccelMount or None
        A rotary joint's load accelerometer at a radius (its ``y`` entry ``a_t`` [m/s²]);
        None: the load accelerometer reads the model's load acceleration (4).

    Raises
    ------
    EstimatorError
        For a name that is no sensor, a name given twice, a set without the motor
        encoder (the message names what the other sensors cannot see, when they cannot
        see the whole state), or a mount without the load accelerometer.
    """

    names: tuple[str, ...] = ("motor_encoder", "load_accel")
    accel: AccelMount | None = None

    def __post_init__(self) -> None:
        given: Any = self.names
        if isinstance(given, str) or not isinstance(given, Iterable):
            raise EstimatorError(f"sensors must be a list of sensor names "
                                 f"({', '.join(SENSOR_NAMES)}), got {given!r}")
        names = list(given)
        for name in names:
            if not isinstance(name, str):
                raise EstimatorError(f"a sensor is named by a string ({', '.join(SENSOR_NAMES)}"
                                     f"), got {name!r}")
            sensor_named(name)
        twice = sorted({n for n in names if names.count(n) > 1})
        if twice:
            raise EstimatorError(f"sensors: {', '.join(twice)} given twice")
        ordered = tuple(n for n in SENSOR_NAMES if n in names)
        if REQUIRED not in ordered:
            raise EstimatorError(_without_motor_encoder(ordered))
        if self.accel is not None and "load_accel" not in ordered:
            raise EstimatorError(f"accel_radius is given but the sensors [{', '.join(ordered)}"
                                 "] hold no load_accel: add it, or drop accel_radius")
        object.__setattr__(self, "names", ordered)

    @classmethod
    def parse(cls, text: str) -> SensorSet:
        """The set of a comma-separated list, e.g. ``"motor_encoder,load_encoder"``."""
        return cls(tuple(part.strip() for part in text.split(",") if part.strip()))

    @property
    def sensors(self) -> tuple[Sensor, ...]:
        """Its :class:`Sensor` values, in the order of ``y``."""
        return tuple(sensor_named(n) for n in self.names)

    @property
    def outputs(self) -> tuple[str, ...]:
        """The names of the entries of ``y``, e.g. ``("x_m_enc", "a_l")``; a mounted
        accelerometer's is ``a_t``."""
        return tuple(TANGENTIAL if s.name == "load_accel" and self.accel is not None
                     else s.output for s in self.sensors)

    @property
    def n_y(self) -> int:
        """The length of ``y``."""
        return len(self.names)

    @property
    def is_paper(self) -> bool:
        """True for the paper's set (:data:`PAPER_SENSORS`; not with a mounted
        accelerometer, whose ``y[1]`` the templates do not document)."""
        return self.is_paper_names and self.accel is None

    @property
    def is_paper_names(self) -> bool:
        """True for the paper's sensors, mounted or not (:attr:`is_paper` without the
        mount)."""
        return self.names == PAPER_SENSORS.names

    def has(self, name: str) -> bool:
        """True when the set holds the sensor ``name``."""
        return sensor_named(name).name in self.names

    def index(self, name: str) -> int:
        """The entry of ``y`` of the sensor ``name`` (``ValueError`` when not held)."""
        return self.names.index(sensor_named(name).name)

    @property
    def label(self) -> str:
        """In words, e.g. ``"motor encoder + load accelerometer"`` (a mounted one's
        ``"load accelerometer at r = 0.3 m"``)."""
        return " + ".join(f"{s.label} at r = {self.accel.radius:g} m"
                          if s.name == "load_accel" and self.accel is not None else s.label
                          for s in self.sensors)

    @property
    def text(self) -> str:
        """The names, comma-separated (what :meth:`parse` reads)."""
        return ",".join(self.names)

    def y_doc(self, kind: ActuatorKind = LINEAR) -> str:
        """``y`` in words, in the names and units of an actuator of ``kind``, e.g.
        ``"x_m_enc [m] motor encoder, a_l [m/s^2] load accelerometer"``."""
        return ", ".join(
            f"{TANGENTIAL} [m/s^2] tangential load accelerometer {self.accel.text}"
            if s.name == "load_accel" and self.accel is not None
            else f"{kind.name_of(s.output)} [{getattr(kind, s.quantity)}] {s.label}"
            for s in self.sensors)

    def variances(self, values: dict[str, float]) -> list[float]:
        """The measurement variances, in the order of ``y``, of the noise settings
        ``values`` (:class:`~sea_codegen.design.NoiseSpec` field -> value)."""
        out = []
        for s in self.sensors:
            v = values[s.setting]
            if not math.isfinite(v):
                raise EstimatorError(f"{s.setting} must be finite, got {v!r}")
            out.append(s.variance(v))
        return out


PAPER_SENSORS = SensorSet()
"""The paper's sensors: the motor encoder and the load accelerometer (Sec. 4 and 6)."""


def _without_motor_encoder(names: tuple[str, ...]) -> str:
    """Why a set without the motor encoder is refused: every set holds it; and what the
    others cannot see, when they cannot see the whole state (the unobservable directions
    derived in SymPy, ``gen/model_formulas.UNOBSERVABLE``)."""
    shown = ", ".join(names) if names else "none"
    head = f"sensors [{shown}]: every sensor set holds motor_encoder (the motor's position)"
    directions = model_formulas.UNOBSERVABLE.get(names, ())
    if not names:
        return head
    if not directions:
        return (head + f"; [{shown}] alone would see the whole state, but a step without "
                "the motor encoder is not supported: add motor_encoder")
    seen = "; ".join(_direction(d) for d in directions)
    return (head + f"; [{shown}] alone cannot see the whole state (not observable: {seen} "
            "give the same readings): add motor_encoder")


def _direction(vector: tuple[str, ...]) -> str:
    """An unobservable direction in words: the states it moves and by how much."""
    state = model_formulas.AUGMENTED_NAMES[(0, "load", "none")][0]
    moved = [(name, v) for name, v in zip(state, vector, strict=True) if v != "0"]
    if len(moved) == 2 and all(v == "1" for _, v in moved):
        return f"{moved[0][0]} and {moved[1][0]} shifted together"
    return "a change of " + ", ".join(f"{name} by {v}" for name, v in moved)


__all__ = ["PAPER_SENSORS", "REQUIRED", "SENSORS", "SENSOR_NAMES", "STANDARD_GRAVITY",
           "TANGENTIAL", "AccelMount", "Sensor", "SensorSet", "sensor_named"]
