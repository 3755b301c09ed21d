"""Wall time of the time simulation (run: ``.venv/bin/python benchmarks/bench_simulate.py``).

Prints, side by side in one run, :func:`sea_codegen.sim.run.simulate` on the default
scenario (the Sec. 6 chirp, 4 s at 1 kHz, sensors) of SEFF k_des = 2k:

* with the generated C through the bound fast path (what ``simulate`` uses,
  :meth:`sea_codegen.codegen.cwrap.CStep.bind`), through the converting
  :meth:`~sea_codegen.codegen.cwrap.CStep.step` (the path before issue 15), and the NumPy
  reference;
* what the loop's time is made of, per tick, each part timed alone: the controller call
  (replaying the run's readings), the plant update ``x = PhiS @ x + Gu*u + F[i]``, the
  true load acceleration the accelerometer reads, the divergence test, the encoder
  quantisation, the time before the loop (``simulate`` of one tick); the rest is the
  loop's other bookkeeping (row stores, indexing).

Goal (issue 15): the controller loop on the fast path. Timings on a shared machine are
noisy: compare the ratios within one run (best of ``--repeat``).
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from typing import Any
from unittest import mock

import numpy as np

from sea_codegen.analysis.tuning import tuned
from sea_codegen.gen import model_formulas
from sea_codegen.params import SeaParams
from sea_codegen.plant import held_over_sample
from sea_codegen.sim import run
from sea_codegen.sim.loop import Sensors


def _best(fn: Callable[[], object], repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


class _Converting:
    """The C step called through ``CStep.step`` (NumPy conversions every call)."""

    def __init__(self, bound: Any) -> None:
        self.step = bound.c.step


def _parts_of_a_tick(design: Any, sc: Any, a: Any, repeat: int) -> dict[str, float]:
    """The parts of one tick of the fast simulate, each timed alone over the run's ticks
    [s] (best of ``repeat``; ``a``: the run, whose readings the controller is fed)."""
    p = design.sea
    n = round(sc.duration / design.Ts)
    bound, K = run.make_stepper(design, "c")
    u_max = design.require_controller().u_max
    PhiS, Gu, _ = held_over_sample(p, design.Ts, sc.substeps)
    F = np.zeros((n, 4))
    x = np.zeros(4)
    ys = [(a, b) for a, b in a.y.tolist()]  # the run's own readings: every tick OK
    acc = model_formulas.load_acceleration
    pv = p.as_dict()
    pargs = (pv["M_m"], pv["B_m"], pv["M_l"], pv["B_l"], pv["k"])

    def controller() -> None:
        bound.c.init()
        for y in ys:
            bound.step(y, K, u_max)

    def plant() -> None:
        xx = x
        for i in range(n):
            xx = PhiS @ xx + Gu * 0.5 + F[i]

    def accel() -> None:
        for _ in range(n):
            float(acc(*pargs, x[0], x[1], x[2], x[3], 0.0))

    def guard() -> None:
        for _ in range(n):
            all(abs(v) < 1e6 for v in x.tolist())

    q = (Sensors.of(design) if sc.sensors is None else sc.sensors).encoder_step

    def encoder() -> None:
        for _ in range(n):
            q * round(x[1] / q)

    one = run.Scenario(duration=design.Ts)
    parts = {
        "controller call (bound step)": _best(controller, repeat),
        "plant update PhiS @ x + ...": _best(plant, repeat),
        "true load acceleration (SymPy fn)": _best(accel, repeat),
        "divergence test (plain floats)": _best(guard, repeat),
        "encoder quantisation (NumPy scalar)": _best(encoder, repeat),
        "before the loop (1-tick simulate)": _best(lambda: run.simulate(design, one),
                                                   repeat),
    }
    return parts


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    p = SeaParams.preset("simulation")
    design = tuned("seff-spring", p, 2 * p.k)
    sc = run.Scenario()
    n = round(sc.duration / design.Ts)
    fast_make = run.make_stepper

    def converting_make(d: Any, backend: Any = "c", reference: bool = False
                        ) -> tuple[Any, Any]:
        bound, K = fast_make(d, backend, reference)
        return _Converting(bound), K

    def converting() -> object:
        with mock.patch.object(run, "make_stepper", converting_make):
            return run.simulate(design, sc)

    a, b = run.simulate(design, sc), converting()
    same = all(np.array_equal(getattr(a, f), getattr(b, f), equal_nan=True)
               for f in ("x", "u", "status", "y", "x_hat"))
    rows = {
        "C, bound fast path (simulate)": _best(lambda: run.simulate(design, sc), args.repeat),
        "C, CStep.step (before)": _best(converting, args.repeat),
        "NumPy reference": _best(lambda: run.simulate(design, sc, "numpy"), args.repeat),
    }
    print(f"simulate, SEFF k_des = 2k, default scenario: {n} ticks, "
          f"{sc.substeps} plant sub-steps each; C paths bit-identical: {same}\n")
    print(f"{'':34s} {'ms':>8s} {'µs/tick':>8s}")
    for label, s in rows.items():
        print(f"{label:34s} {s * 1e3:8.1f} {s / n * 1e6:8.2f}")

    parts = _parts_of_a_tick(design, sc, a, args.repeat)
    total = rows["C, bound fast path (simulate)"]
    print(f"\n{'parts of the fast simulate':34s} {'ms':>8s} {'µs/tick':>8s} {'share':>6s}")
    for label, s in parts.items():
        print(f"{label:34s} {s * 1e3:8.1f} {s / n * 1e6:8.2f} {100 * s / total:5.0f}%")
    rest = total - sum(parts.values())
    print(f"{'rest of the loop (row stores, ...)':34s} {rest * 1e3:8.1f} {rest / n * 1e6:8.2f} "
          f"{100 * rest / total:5.0f}%")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
