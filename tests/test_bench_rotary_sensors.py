"""benchmarks/bench_rotary_sensors.py: its designs and its table (the figures it prints are
held at their boundaries by tests/test_link.py; the whole run takes minutes)."""

from __future__ import annotations

import math
from types import ModuleType

import pytest

from tests._bench import load_bench


@pytest.fixture(scope="module")
def bench() -> ModuleType:
    return load_bench("bench_rotary_sensors")


def test_the_benchs_design_is_the_docs(bench: ModuleType) -> None:
    """The joint of examples/my_joint.toml at 2k, the accelerometer at 0.3 m, compensated,
    with the default tuning docs/sensors.md quotes (P = 78825 N m/rad, D = 148.6 N m s/rad);
    linearised about the hanging pose on request."""
    d = bench.design()
    assert d.estimator.sensors.accel.radius == 0.3
    assert not d.estimator.sensors.accel.linearised
    c = d.require_controller()
    assert c.k_des == 4600.0
    assert c.P == pytest.approx(78825, rel=1e-4) and c.D == pytest.approx(148.6, rel=1e-3)
    lin = bench.design(operating_angle=bench.HANGING)
    assert lin.estimator.sensors.accel.operating_angle == -math.pi / 2


def test_the_table(bench: ModuleType) -> None:
    row = {"case": "linearised", "amplitude": math.radians(45.0), "center": -math.pi / 2,
           "full": {"k_error": 0.0074, "torque_rms": 0.858, "torque_max": 1.675,
                    "stable": True},
           "ideal": {"k_error": -0.0008, "torque_rms": 0.063, "torque_max": 0.239,
                     "stable": True}}
    text = bench.table([row])
    assert text.splitlines()[2] == ("| linearised | -90 deg | ±45 deg | 0 deg | 0 | +0.74 % / "
                                    "-0.08 % | 0.858 / 0.063 | 1.675 / 0.239 |")
