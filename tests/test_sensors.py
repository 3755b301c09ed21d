"""The sensor sets (issue 27): the validated value, and why a set is refused."""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np
import pytest
import sympy as sp

from sea_codegen import model as m
from sea_codegen.errors import EstimatorError
from sea_codegen.gen import model_formulas
from sea_codegen.params import SeaParams
from sea_codegen.sensors import (
    PAPER_SENSORS,
    SENSOR_NAMES,
    SENSORS,
    AccelMount,
    SensorSet,
    sensor_named,
)

PARAMS = SeaParams.preset("simulation")


def test_the_default_is_the_papers_set() -> None:
    assert SensorSet() == PAPER_SENSORS and PAPER_SENSORS.is_paper
    assert PAPER_SENSORS.names == ("motor_encoder", "load_accel")
    assert PAPER_SENSORS.outputs == ("x_m_enc", "a_l") and PAPER_SENSORS.n_y == 2
    assert PAPER_SENSORS.label == "motor encoder + load accelerometer"


def test_a_set_is_kept_in_the_order_of_y() -> None:
    s = SensorSet(["spring_torque", "load_encoder", "motor_encoder"])
    assert s.names == ("motor_encoder", "load_encoder", "spring_torque")
    assert s.outputs == ("x_m_enc", "x_l_enc", "tau_s") and not s.is_paper
    assert s == SensorSet.parse(" load_encoder , motor_encoder,spring_torque ")
    assert s.index("spring_torque") == 2 and s.has("load_encoder") and not s.has("load_accel")
    assert s.text == "motor_encoder,load_encoder,spring_torque"
    assert s.y_doc().startswith("x_m_enc [m] motor encoder, x_l_enc [m] load encoder")


def test_variances_follow_each_sensors_setting() -> None:
    s = SensorSet(SENSOR_NAMES)
    values = {"encoder_step": 2e-7, "accel_variance": 0.5, "load_encoder_step": 4e-7,
              "torque_variance": 0.25, "gyro_variance": 3e-6}
    assert s.variances(values) == [2e-7**2 / 12, 0.5, 4e-7**2 / 12, 0.25, 3e-6]
    assert [x.quantised for x in SENSORS] == [True, False, True, False, False]


@pytest.mark.parametrize(("names", "match"), [
    (("motor_encoder", "magic"), "unknown sensor 'magic'"),
    (("motor_encoder", "load_accel", "load_accel"), "load_accel given twice"),
    ("motor_encoder", "must be a list of sensor names"),
    (("motor_encoder", 3), "a sensor is named by a string"),
    ((), r"sensors \[none\]: every sensor set holds motor_encoder"),
])
def test_bad_sets_are_refused(names: Any, match: str) -> None:
    with pytest.raises(EstimatorError, match=match):
        SensorSet(names)


def test_a_set_without_the_motor_encoder_is_refused_with_what_it_misses() -> None:
    with pytest.raises(EstimatorError, match=r"\[spring_torque\] alone cannot see the whole "
                       r"state \(not observable: x_m and x_l shifted together"):
        SensorSet(("spring_torque",))
    with pytest.raises(EstimatorError, match=r"x_m and x_l shifted together; a change of "
                       r"xdot_m by -1/\(B_l \+ B_m\)"):
        SensorSet(("load_accel",))
    # observable, but not a set the step supports
    with pytest.raises(EstimatorError, match=r"\[load_encoder, spring_torque\] alone would "
                       "see the whole state"):
        SensorSet(("load_encoder", "spring_torque"))


def test_the_unobservable_sets_are_those_sympy_derives() -> None:
    every = {names for r in range(1, len(SENSOR_NAMES) + 1)
             for names in itertools.combinations(SENSOR_NAMES, r)}
    # the gyroscope reads a velocity: with it, as with the accelerometer and the torque
    # sensor, the common shift of both positions stays unseen
    blind = ("load_accel", "spring_torque", "load_gyro")
    assert set(model_formulas.UNOBSERVABLE) == {
        names for r in range(1, 4) for names in itertools.combinations(blind, r)}
    assert model_formulas.UNOBSERVABLE[("load_gyro",)] == (("0", "1", "0", "1", "0"),)
    assert set(model_formulas.UNOBSERVABLE) < every
    # each direction is one the sensors cannot see: O v = 0 (O the observability matrix)
    subs = m.param_subs(PARAMS.as_dict())
    by_name = {sp.Symbol(k): v for k, v in PARAMS.as_dict().items()}  # the printed names
    for names, basis in model_formulas.UNOBSERVABLE.items():
        am = m.augmented_model(0, "load", "none", sensors=names)
        A = np.array(am.A_e.subs(subs), dtype=float)
        C = np.array(am.C_e.subs(subs), dtype=float)
        O = np.vstack([C @ np.linalg.matrix_power(A, i) for i in range(A.shape[0])])
        assert np.linalg.matrix_rank(O) == A.shape[0] - len(basis)
        for v in basis:
            vec = np.array([float(sp.sympify(e).subs(by_name)) for e in v])
            assert np.max(np.abs(O @ vec)) < 1e-9 * np.max(np.abs(O)), names


def test_the_motor_encoder_alone_sees_the_whole_state_of_both_force_models() -> None:
    # observability only grows with the sensors: every set (each holds the motor encoder)
    # is observable when the motor encoder alone is
    for order in (0, 1):
        assert m.unobservable_directions(("motor_encoder",), order) == []  # type: ignore[arg-type]
    assert m.unobservable_directions(("load_accel",), 0)


def test_sensor_named() -> None:
    assert sensor_named("spring_torque").output == "tau_s"
    with pytest.raises(EstimatorError, match="the sensors are motor_encoder, load_accel"):
        sensor_named("x")


# --------------------------------------------------------- a mounted accelerometer (issue 28)
@pytest.mark.parametrize(("kwargs", "match"), [
    ({"radius": 0.0}, "accel_radius must be > 0"),
    ({"radius": -0.1}, "accel_radius must be > 0"),
    ({"radius": math.inf}, "accel_radius must be a finite number"),
    ({"radius": 0.3, "gravity": -1e-9}, "accel_gravity must be >= 0"),
    ({"radius": 0.3, "gravity_angle": math.nan}, "gravity_angle must be a finite number"),
    ({"radius": 0.3, "operating_angle": math.inf}, "operating_angle must be a finite"),
    ({"radius": True}, "accel_radius must be a finite number"),
])
def test_a_mount_out_of_range_is_refused(kwargs: dict[str, Any], match: str) -> None:
    with pytest.raises(EstimatorError, match=match):
        AccelMount(**kwargs)


def test_a_mount_at_the_boundaries_and_its_set() -> None:
    AccelMount(1e-300, 0.0, -7.0, 3.0)  # the smallest radius, no gravity, any angles
    mount = AccelMount(0.3)
    assert not mount.linearised and AccelMount(0.3, operating_angle=0.0).linearised
    s = SensorSet(("motor_encoder", "load_accel"), mount)
    assert s.outputs == ("x_m_enc", "a_t") and not s.is_paper
    assert "a_t [m/s^2] tangential load accelerometer at r = 0.3 m" in s.y_doc()
    assert "gravity compensated by the caller" in s.y_doc()
    assert s.label == "motor encoder + load accelerometer at r = 0.3 m"
    with pytest.raises(EstimatorError, match="accel_radius is given but the sensors "
                       r"\[motor_encoder, load_gyro\] hold no load_accel"):
        SensorSet(("motor_encoder", "load_gyro"), mount)


def test_y_doc_in_each_kinds_names_and_units() -> None:
    from sea_codegen.kinds import ROTARY

    s = SensorSet(("motor_encoder", "load_encoder", "load_gyro"))
    assert s.y_doc() == ("x_m_enc [m] motor encoder, x_l_enc [m] load encoder, "
                         "xdot_l_gyro [m/s] load gyroscope")
    assert s.y_doc(ROTARY) == ("theta_m_enc [rad] motor encoder, theta_l_enc [rad] load "
                               "encoder, omega_l_gyro [rad/s] load gyroscope")
    assert SensorSet(("motor_encoder", "spring_torque")).y_doc(ROTARY).endswith(
        "tau_s [N m] spring torque (force) sensor")
