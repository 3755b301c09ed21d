"""``benchmarks/bench_safety.py``: issue 30's scenarios of items 1, 4 and 5, the figures
docs/embedding.md quotes, before (API 2) and after, on the host's float32 step in closed
loop."""

from __future__ import annotations

from types import ModuleType
from typing import Any

import numpy as np
import pytest

from tests._bench import load_bench


@pytest.fixture(scope="module")
def bench() -> ModuleType:
    return load_bench("bench_safety")


@pytest.fixture(scope="module")
def steps(bench: ModuleType) -> dict[str, Any]:
    return bench.steps()  # type: ignore[no-any-return]


def test_an_unknown_drive_clamp_no_longer_winds_up(bench: ModuleType,
                                                   steps: dict[str, Any]) -> None:
    """Item 1: before, the 15 N clamp under a 5 N push ran the command to float overflow
    with every status OK (the load 225 mm off); after, the gate rejects the readings the
    model cannot explain within 15 ticks of the push and the fault latches: the command
    stays below 80 N and the load within 1 mm until then. Told the applied force
    (``_applied``) or given the drive's limit, the step renders the push (the estimate of
    f_ext within 0.3 N) with no rejected tick."""
    before = bench.drive_clamp("before", steps["before"], "unknown")
    assert before["max_u"] > 1e30 and before["first_bad"] > 500 and before["travel_mm"] > 200
    after = bench.drive_clamp("after", steps["after"], "unknown")
    assert after["fault"] and 200 < after["first_bad"] < 215
    assert after["max_u"] < 80.0 and after["travel_mm"] < 1.0
    for how in ("applied", "u_max"):
        told = bench.drive_clamp("after", steps["after"], how)
        assert told["first_bad"] is None and told["f_error"] < 0.3
        assert told["travel_mm"] < 1.5 and told["max_u"] < 21.0


def test_sustained_saturation_is_reported(bench: ModuleType, steps: dict[str, Any]) -> None:
    """Item 1: a 20 N push against u_max = 15 N saturates the force for good: the step
    says SATURATED from exactly the SATURATION_TICKS-th tick at the limit on (before: OK
    throughout), and the estimate stays right (the time update had the limited force)."""
    ticks = 600
    f = np.where(np.arange(ticks) >= 200, bench.HOLD, 0.0)
    for variant in ("before", "after"):
        r = bench.run(steps[variant], ticks, f, u_max=bench.DRIVE, drive=bench.DRIVE)
        limited = np.flatnonzero(np.abs(r.u) == bench.DRIVE)
        start = int(limited[0])
        assert np.all(np.abs(r.u[start:]) == bench.DRIVE)
        if variant == "before":
            assert np.all(r.status == 0)
            continue
        n = steps["after"].lib.SEFF_SPRING_F32_SATURATION_TICKS
        assert n == 50
        assert np.all(r.status[:start + n - 1] == 0)
        assert np.all(r.status[start + n - 1:] == 16)
        assert steps["after"].supervision()["n_sat"] == ticks - start
    assert bench.sustained("after", steps["after"])["f_error"] < 0.1


def test_nan_accelerometer_samples_hold_the_force(bench: ModuleType,
                                                  steps: dict[str, Any]) -> None:
    """Item 5: three NaN accelerometer samples holding 20 N: before (u = 0, state kept)
    29.5 N and 0.94 mm off the clean run, 3.9 N still 100 ms later; after (the held force,
    predicted with) within 0.25 N and 5 um; a firmware that applies 0 N instead and says
    so (``_applied``) drops the load by 0.3 mm and recovers."""
    before = bench.nan_accel(steps["before"], "step")
    assert before["max_du"] > 25.0 and before["max_dx_um"] > 800.0 and before["du_100ms"] > 3.0
    after = bench.nan_accel(steps["after"], "step")
    assert after["max_du"] < 0.25 and after["max_dx_um"] < 5.0 and after["du_100ms"] < 0.05
    zero = bench.nan_accel(steps["after"], "zero")
    assert 19.0 < zero["max_du"] < 21.0 and zero["max_dx_um"] < 400.0
    assert zero["du_100ms"] < before["du_100ms"]


def test_encoder_glitches_are_rejected(bench: ModuleType, steps: dict[str, Any]) -> None:
    """Item 4: a one-tick 100 um encoder error moved u by 56 N, a mishandled 16-bit wrap
    by 3678 N, every status OK; after, the glitch is rejected (REJECT_X_M_ENC at its tick,
    0.2 N off the clean run) and the wrap latches the fault after FAULT_TICKS rejected
    ticks (the held 20 N until then, then 0)."""
    g0, g1 = (bench.encoder(steps[v], "glitch") for v in ("before", "after"))
    assert g0["max_du"] > 50.0 and g0["first_bad"] is None
    assert g1["max_du"] < 0.25 and g1["first_bad"] == 1500 and g1["fault_tick"] is None
    w0, w1 = (bench.encoder(steps[v], "wrap") for v in ("before", "after"))
    assert w0["max_du"] > 3000.0 and w0["first_bad"] is None
    assert w1["first_bad"] == 1500
    assert w1["fault_tick"] == 1500 + steps["after"].lib.SEFF_SPRING_F32_FAULT_TICKS - 1
    assert w1["max_du"] < 21.0
