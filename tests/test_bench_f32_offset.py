"""``benchmarks/bench_f32_offset.py``, the figures of docs/embedding.md "Keep positions
near zero": the float32 error of the step grows with the absolute position, within the
one-step bound at every offset."""

from __future__ import annotations

from types import ModuleType

import numpy as np

from tests._bench import load_bench


def _bench() -> ModuleType:
    return load_bench("bench_f32_offset")


def test_float32_error_grows_with_the_offset_within_the_bound() -> None:
    bench = _bench()
    near, far = bench.measure(0.0, 300), bench.measure(1.0, 300)
    for m in (near, far):
        assert 0.0 < m["one_u"] <= m["bound_u"]
    assert far["one_u"] > 1000 * near["one_u"]
    assert far["loop_u"] > 1000 * near["loop_u"]


def test_rebasing_keeps_the_float32_error_of_the_first_centimetre_over_the_travel() -> None:
    """The load moved 0 -> 1 m (issue 30, item 7): without re-basing the float32 loop's
    force error grows with the position (over 20 times the first centimetre's beyond
    0.5 m); re-based with seff_spring_f32_shift at every 1 cm it stays within 2 times the
    first centimetre's, and so does the load's position error (within 0.1 um)."""
    bench = _bench()
    t = bench.travel(1.0, 0.01, move_s=4.0, hold_s=0.5)
    a, r = t["abs"], t["rebased"]
    assert 90 <= t["shifts"] <= 110  # one a cm
    assert a[-1, 0] > 20 * a[0, 0] and a[-1, 1] > 20 * a[0, 1]
    assert r[-1, 0] < 2 * r[0, 0] + 1e-4 and r[-1, 0] < a[-1, 0] / 20
    assert np.all(r[:, 1] < 1e-7)
