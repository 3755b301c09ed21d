"""sea_codegen.sim.link: a rotary joint's link swinging under gravity, its accelerometer's
full reading against the step's model of it (issue 28 item 3; docs/sensors.md)."""

from __future__ import annotations

import dataclasses
import functools
import math

import pytest

from sea_codegen.design import Controller, Design, NoiseSpec
from sea_codegen.errors import SimulationError
from sea_codegen.gen import model_formulas
from sea_codegen.laws import SEFF_SPRING
from sea_codegen.params import SeaParams
from sea_codegen.sensors import AccelMount, SensorSet
from sea_codegen.sim.link import Swing, fed_reading, swing

JOINT = SeaParams.rotary(J_l=0.25, b_l=2.0, k=2300.0,
                         drive=SeaParams.preset("walkman-2300").drive)
HANGING = -math.pi / 2
SHORT = {"duration": 3.0, "settle": 1.0}
"""A short run (the measured part 2 s: a swing period at 0.5 Hz)."""


@functools.cache
def joint(operating_angle: float | None = None,
          sensors: tuple[str, ...] = ("motor_encoder", "load_accel")) -> Design:
    """examples/my_joint.toml's joint, the accelerometer at 0.3 m, 2k with the docs'
    tuning of the compensated design (P, D fixed: the runs differ in the sensor only)."""
    radius = 0.3 if "load_accel" in sensors else None
    est = NoiseSpec(sensors=SensorSet(sensors), accel_radius=radius,
                    operating_angle=operating_angle)
    return Design(JOINT, Controller(SEFF_SPRING, 2 * JOINT.k, P=78824.7, D=148.611,
                                    actuator=JOINT.kind), est)


def test_what_the_caller_feeds() -> None:
    comp, lin = AccelMount(0.3, 9.8, 0.1), AccelMount(0.3, 9.8, 0.1, -1.5)
    assert fed_reading(comp, 2.0, -1.0, 99.0) == pytest.approx(2.0 - 9.8 * math.cos(-1.1))
    assert fed_reading(lin, 2.0, -1.0, 3.5) == 2.0 - 3.5
    assert model_formulas.tangential_gravity(9.8, 0.1, -1.0) == 9.8 * math.cos(-1.1)


def test_the_compensated_gravity_leaves_no_error_at_45_degrees() -> None:
    """Compensated with the estimated angle, the full reading's torque error is the ideal
    reading's within 3 % at a ±45° swing about the hanging pose, and the stiffness within
    0.1 % of it."""
    run = Swing(math.radians(45.0), center=HANGING, **SHORT)
    full, ideal = swing(joint(), run), swing(joint(), dataclasses.replace(run, ideal=True))
    assert full.stable and ideal.stable and full.rejected == 0
    assert full.torque_rms == pytest.approx(ideal.torque_rms, rel=0.03)
    assert abs(full.k_error - ideal.k_error) < 1e-3
    assert abs(ideal.k_error) < 0.01


def test_the_linearised_gravity_is_good_for_small_swings_only() -> None:
    """Linearised about the hanging pose: at ±5° the torque error is the ideal reading's
    within 3 %; at ±45° the cosine's rest (g (A - sin A) on the tangential axis: up to
    0.77 m/s²) makes it over 8 times larger (13.6 times in the docs' 8 s run)."""
    lin = joint(HANGING)
    small = Swing(math.radians(5.0), center=HANGING, **SHORT)
    assert swing(lin, small).torque_rms == pytest.approx(
        swing(lin, dataclasses.replace(small, ideal=True)).torque_rms, rel=0.03)
    large = Swing(math.radians(45.0), center=HANGING, **SHORT)
    full, ideal = swing(lin, large), swing(lin, dataclasses.replace(large, ideal=True))
    assert full.torque_rms > 8 * ideal.torque_rms
    assert 0.3 < full.torque_max < 3.0


def test_a_misaligned_sensor_reads_gravitys_radial_part() -> None:
    """2° towards the radial axis at the hanging pose, where gravity lies along the link:
    sin 2° g = 0.34 m/s² of a_r leaks in; the torque error is over 0.5 N m RMS (0.68 in the
    docs' run) against under 0.1 aligned."""
    run = Swing(math.radians(5.0), center=HANGING, misalignment=math.radians(2.0), **SHORT)
    assert swing(joint(), run).torque_rms > 0.5
    assert swing(joint(), dataclasses.replace(run, misalignment=0.0)).torque_rms < 0.1


def test_a_gyroscope_bias_is_an_error_of_the_torque() -> None:
    """The gyroscope's bias is not estimated: 0.01 rad/s of it beside the mounted
    accelerometer raises the torque error from 0.06 to over 0.4 N m RMS (0.52 in the docs'
    run) and the stiffness error past 1.5 %; without a bias the set is as quiet as the
    accelerometer alone."""
    d = joint(None, ("motor_encoder", "load_accel", "load_gyro"))
    run = Swing(math.radians(20.0), center=HANGING, **SHORT)
    clean, biased = swing(d, run), swing(d, dataclasses.replace(run, gyro_bias=0.01))
    assert clean.stable and biased.stable
    assert clean.torque_rms < 0.08 < 0.4 < biased.torque_rms
    assert biased.k_error < -0.015


def test_swing_refuses_what_it_does_not_simulate() -> None:
    linear = Design(SeaParams.preset("simulation"),
                    Controller(SEFF_SPRING, 3858.0, P=4000.0, D=60.0))
    with pytest.raises(SimulationError, match="rotary joint's motor encoder, accelerometer"):
        swing(linear, Swing(0.1))
    unmounted = dataclasses.replace(joint(), estimator=NoiseSpec())
    with pytest.raises(SimulationError, match="accel_radius"):
        swing(unmounted, Swing(0.1))
