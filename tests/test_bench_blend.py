"""``benchmarks/bench_blend.py``, the figures of docs/embedding.md "Changing k_des at run
time": 0.5k -> 2k under a 20 N push as a step (the issue's 20 N -> 142 N in one tick) and as
a ramp of ``<prefix>_blend``, and what each does with the port's energy."""

from __future__ import annotations

from types import ModuleType

import pytest

from sea_codegen.params import SeaParams
from tests._bench import load_bench

K = SeaParams.preset("simulation").k


def _bench() -> ModuleType:
    return load_bench("bench_blend")


def test_a_ramp_removes_the_force_step_not_the_energy_a_stiffening_spring_makes() -> None:
    """The step: u 20.0 -> 142.2 N in one tick (issue 30), the energy the port could give
    back peaks at (k1 - k0) x0^2 / 2 = 0.311 J; a 64-tick ramp: no tick changes u by more
    than 2.7 N; a 2000-tick one 0.11 N, its peak the quasi-static F^2 (1/k0 - 1/k1) / 2 =
    0.078 J, and the target's balance holds (generated = 1/2 int kdot x^2 - int B_l v^2).
    Against the constant push every ramp ends with the same 0.078 J generated (the work of a
    constant force depends on the end points only). Softening absorbs it."""
    bench = _bench()
    F, k0, k1 = 20.0, 0.5 * K, 2 * K
    quasi = 0.5 * F**2 * (1 / k0 - 1 / k1)
    step, r64, slow = bench.change(1), bench.change(64), bench.change(2000)
    assert step.u_before == pytest.approx(20.0, abs=0.01)
    assert step.u_first == pytest.approx(142.2, abs=0.05) and step.du_max > 120.0
    assert step.peak == pytest.approx(0.5 * (k1 - k0) * step.x_before**2, rel=1e-3)
    assert r64.du_max < 2.7 and r64.u_first < 22.0 and r64.peak < 0.5 * step.peak
    assert slow.du_max < 0.12 and slow.peak == pytest.approx(quasi, rel=2e-3)
    assert slow.generated == pytest.approx(slow.ideal - slow.lost, rel=2e-2)
    for r in (step, r64, slow):
        assert r.generated == pytest.approx(quasi, rel=2e-3)
        assert r.x_after == pytest.approx(-F / k1, rel=1e-3)
    down = bench.change(64, k_from=2.0, k_to=0.5)
    assert down.generated == pytest.approx(-quasi, rel=2e-3) and down.peak < 1e-3
