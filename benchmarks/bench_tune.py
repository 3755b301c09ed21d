"""Warm cost of one tuner evaluation: the 13 tunings of Table 2 in one process.

Run: ``.venv/bin/python benchmarks/bench_tune.py [--compare DIR] [--repeat N] [--rounds R]``.

Each of the 13 rows of ``simulate --table2`` tunes its controller
(:func:`sea_codegen.analysis.tuning.tune`: a brute grid and bounded Nelder-Mead, 3769
evaluations of :func:`~sea_codegen.analysis.fidelity.evaluate_loop` in all, a third of
them with the noise of :func:`~sea_codegen.analysis.fidelity.with_noise`). A fresh
interpreter tunes them once (the caches filled), then times them ``--repeat`` times: the
CPU time per evaluation (best of the repeats, the steadier figure on a shared machine)
and a warm ``table2(jobs=1)``. ``--compare DIR`` runs another checkout's
``sea_codegen`` (e.g. ``git archive`` of a base commit unpacked in DIR) alternately with
this one, ``--rounds`` times, and prints the best of each.

Measured on the shared 2-core machine (best of 3 x 3, alternately): 0.478 ms per
evaluation against 0.666 at 0ff4220 (13 tunings 1.80 s against 2.51, table2(jobs=1)
2.26 against 2.83); on top of main's generated formulas (22f4811) 0.468 against 0.622.
What is left is mostly LAPACK: the impedance's 120 complex solves (about 40 %), the
three eigenvalue problems and the Lyapunov solve.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

_WARM = """\
import json, time
import sea_codegen.analysis.table2 as T
from sea_codegen.analysis.tuning import tune
base = T.Design(T.SeaParams.preset("simulation"))
designs = [base.with_controller(T._case(base, kind, kf, bf, "ff_ref"))
           for _, kf, bf, kind in T._cases()]
T.table2(jobs=1) if "jobs" in T.table2.__code__.co_varnames else T.table2()
evals = sum(tune(d).evaluations for d in designs)
tune_cpu = table2_cpu = float("inf")
for _ in range({repeat}):
    c0 = time.process_time()
    for d in designs:
        tune(d)
    tune_cpu = min(tune_cpu, time.process_time() - c0)
    c0 = time.process_time()
    T.table2(jobs=1) if "jobs" in T.table2.__code__.co_varnames else T.table2()
    table2_cpu = min(table2_cpu, time.process_time() - c0)
print(json.dumps({{"evals": evals, "tune": tune_cpu, "table2": table2_cpu}}))
"""


def warm(src: Path, repeat: int) -> dict[str, float]:
    """CPU times [s] of the 13 tunings and of ``table2(jobs=1)`` in a fresh interpreter
    running ``src``'s sea_codegen, after a first (discarded) round."""
    env = dict(os.environ, PYTHONPATH=str(src))
    out = subprocess.run([sys.executable, "-c", _WARM.format(repeat=repeat)], cwd=src,
                         env=env, check=True, capture_output=True, text=True).stdout
    res: dict[str, float] = json.loads(out.strip().splitlines()[-1])
    return res


def main() -> int:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="timed repetitions per process")
    ap.add_argument("--rounds", type=int, default=2, help="processes per checkout")
    ap.add_argument("--compare", type=Path, metavar="DIR",
                    help="another checkout (its sea_codegen/) run alternately with this one")
    args = ap.parse_args()
    checkouts = [("this", ROOT)] + ([("compare", args.compare.resolve())]
                                    if args.compare else [])
    best: dict[str, dict[str, float]] = {}
    for _ in range(args.rounds):
        for label, src in checkouts:
            res = warm(src, args.repeat)
            old = best.setdefault(label, res)
            best[label] = {k: min(v, old[k]) for k, v in res.items()}
    labels = [label for label, _ in checkouts]
    print(f"Table 2's 13 tunings, warm, CPU time, best of {args.rounds} x {args.repeat}")
    print(f"  {'':30s}" + "".join(f"{label:>10s}" for label in labels))
    print(f"  {'evaluations':30s}" + "".join(f"{best[k]['evals']:10.0f}" for k in labels))
    print(f"  {'per evaluation [ms]':30s}"
          + "".join(f"{1e3 * best[k]['tune'] / best[k]['evals']:10.3f}" for k in labels))
    print(f"  {'13 tunings [s]':30s}" + "".join(f"{best[k]['tune']:10.2f}" for k in labels))
    print(f"  {'table2(jobs=1) [s]':30s}" + "".join(f"{best[k]['table2']:10.2f}"
                                                  for k in labels))
    return 0


if __name__ == "__main__":
    sys.exit(main())
