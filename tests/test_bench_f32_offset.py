"""``benchmarks/bench_f32_offset.py``, the figures of docs/embedding.md "Keep positions
near zero": the float32 error of the step grows with the absolute position, within the
one-step bound at every offset."""

from __future__ import annotations

import importlib.util
from pathlib import Path
from types import ModuleType

BENCH = Path(__file__).resolve().parent.parent / "benchmarks" / "bench_f32_offset.py"


def _bench() -> ModuleType:
    spec = importlib.util.spec_from_file_location("bench_f32_offset", BENCH)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_float32_error_grows_with_the_offset_within_the_bound() -> None:
    bench = _bench()
    near, far = bench.measure(0.0, 300), bench.measure(1.0, 300)
    for m in (near, far):
        assert 0.0 < m["one_u"] <= m["bound_u"]
    assert far["one_u"] > 1000 * near["one_u"]
    assert far["loop_u"] > 1000 * near["loop_u"]
