"""Vectorised impedance evaluations per second.

Run: ``.venv/bin/python benchmarks/bench_impedance.py``.

Two evaluators side by side:

* the continuous-time model-error impedance :math:`I_\\Delta(j\\omega)` of Sec. 5 (SymPy
  expression lambdified to NumPy, :func:`sea_codegen.analysis.modelerr.check_conditions`), evaluated
  on (parameter sets × frequency points) at once;
* the sampled-data impedance of the implemented loop
  (:func:`sea_codegen.sim.loop.sampled_impedance`, one design, batched over
  frequencies: a 9×9 complex solve per point).

Goal (issue 6): at least 10^6 evaluations per second.
"""

from __future__ import annotations

import time

import numpy as np

from sea_codegen.analysis import modelerr as robust
from sea_codegen.analysis.tuning import tuned
from sea_codegen.derive.modelerr import sample_draws
from sea_codegen.params import SeaParams
from sea_codegen.sim.loop import sampled_impedance


def main() -> int:
    rng = np.random.default_rng(0)
    n_sets, n_freq = 10_000, 500
    draws = sample_draws(rng, n_sets)
    args = [np.asarray(draws[s], dtype=float)[:, None] for s in robust.SYMBOLS]
    fn = robust._fns()["impedance"]
    s = 1j * np.logspace(-2, 5, n_freq)[None, :]
    fn(*[a[:10] for a in args], s)  # warm-up
    t0 = time.perf_counter()
    vals = fn(*args, s)
    dt = time.perf_counter() - t0
    assert vals.shape == (n_sets, n_freq)
    rate = n_sets * n_freq / dt
    print(f"{'evaluator':44s} {'points':>10s} {'seconds':>8s} {'evals/s':>14s}")
    print(f"{'I_Delta(jw), Sec. 5 (vectorised NumPy)':44s} {n_sets * n_freq:10d} {dt:8.3f} "
          f"{rate:14,.0f}")
    p = SeaParams.preset("simulation")
    design = tuned("seff-spring", p, 2 * p.k)
    w = np.logspace(-1, np.log10(np.pi / design.Ts), 2000)
    sampled_impedance(design, w[:10])
    t0 = time.perf_counter()
    sampled_impedance(design, w)
    dt2 = time.perf_counter() - t0
    print(f"{'sampled-data I(jw), implemented loop':44s} {len(w):10d} {dt2:8.3f} "
          f"{len(w) / dt2:14,.0f}")
    print(f"\ngoal >= 1e6 evaluations/s (Sec. 5 evaluator): "
          f"{'met' if rate >= 1e6 else 'missed'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
