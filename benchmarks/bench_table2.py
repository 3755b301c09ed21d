"""Wall time of the whole Table 2 reproduction.

Run: ``.venv/bin/python benchmarks/bench_table2.py``.

13 closed-loop runs of 4 s (4000 ticks at 1 kHz, plant at 0.1 ms sub-steps), tuning rule
and identification included, as ``sea-codegen simulate --table2``:

* **cold, C**: a fresh interpreter (``sys.executable -c ...``) importing sea_codegen and
  running :func:`sea_codegen.analysis.table2.table2` once — the process wall time and, inside it,
  the time from before the import to the end of the call;
* **warm, C**: the second call in this process (designs, tuning caches and the compiled
  steps already loaded);
* **warm, NumPy**: the same with the NumPy reference of the step (comparison).

Goal: <= 5 s for the reproduction. Timings on a shared machine are noisy.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time

from sea_codegen.analysis.table2 import table2
from sea_codegen.sim.run import Backend

GOAL_S = 5.0

_COLD = """\
import time
t0 = time.perf_counter()
from sea_codegen.analysis.table2 import table2
rows, _ = table2(backend={backend!r})
print(time.perf_counter() - t0, len(rows))
"""


def cold(backend: str) -> tuple[float, float]:
    """(process wall time, import + table2 time inside it) [s] of a fresh interpreter."""
    start = time.perf_counter()
    out = subprocess.run([sys.executable, "-c", _COLD.format(backend=backend)],
                         check=True, capture_output=True, text=True).stdout.split()
    wall = time.perf_counter() - start
    if int(out[1]) != 13:
        raise SystemExit(f"expected 13 rows, got {out[1]}")
    return wall, float(out[0])


def warm(backend: Backend, repeat: int) -> float:
    """Best of ``repeat`` in-process calls after a first (discarded) one [s]."""
    table2(backend=backend)
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        table2(backend=backend)
        best = min(best, time.perf_counter() - start)
    return best


def main() -> int:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--repeat", type=int, default=2, help="warm repetitions (best of)")
    ap.add_argument("--no-numpy", action="store_true", help="skip the NumPy backend")
    args = ap.parse_args()
    results: list[tuple[str, float, str]] = []
    wall, inner = cold("c")
    results.append(("cold, C (fresh process, wall)", wall, "goal"))
    results.append(("cold, C (import + table2 inside)", inner, ""))
    results.append(("warm, C (in-process)", warm("c", args.repeat), "goal"))
    if not args.no_numpy:
        results.append(("warm, NumPy (in-process)", warm("numpy", args.repeat), ""))
    print("Table 2 reproduction: 13 runs x 4 s (4000 ticks each)")
    for label, seconds, goal in results:
        mark = ""
        if goal:
            mark = "  ok (<= 5 s)" if seconds <= GOAL_S else f"  OVER the {GOAL_S:g} s goal"
        print(f"  {label:34s} {seconds:7.2f} s{mark}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
