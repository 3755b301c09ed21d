"""Wall time of the whole Table 2 reproduction, and where a cold run spends it.

Run: ``.venv/bin/python benchmarks/bench_table2.py [--compare DIR] [--repeat N]``.

13 closed-loop runs of 4 s (4000 ticks at 1 kHz, plant at 0.1 ms sub-steps), tuning rule
and identification included, as ``sea-codegen simulate --table2``:

* **the command**: ``sea-codegen simulate --table2`` as a whole process (``python -m
  sea_codegen.cli``), from start to exit: the goal's figure; in the environment as it is
  (this machine sets ``PYTHONDONTWRITEBYTECODE=1``: every process compiles sea_codegen's
  sources again, about 0.08 s) and with the bytecode cached, as on a usual installation
  (``PYTHONPYCACHEPREFIX``, warmed by an untimed first run); the CPU time of all its
  processes next to it (the steadier figure on a loaded machine). "Cold" is a fresh
  process: the build cache of the compiled steps (``$SEA_CODEGEN_CACHE``, as the
  environment sets it) is warmed by that untimed first run too, so no figure here
  includes compiling the C but one: the command with an empty ``$SEA_CODEGEN_CACHE`` (a
  fresh folder each run: the steps' C compiled in the run, as on a first use);
* **cold, C**: a fresh interpreter (``sys.executable -c ...``) importing sea_codegen and
  running :func:`sea_codegen.analysis.table2.table2` once, with its default worker
  processes (:func:`~sea_codegen.analysis.table2.default_jobs`) and with ``jobs=1`` (all
  rows in one process; a checkout without ``jobs`` runs so anyway): the process wall time
  and, for the one-process run, the split inside it: imports, the tunings
  (:func:`~sea_codegen.analysis.tuning.tuned_design`, the SymPy derivations they still
  trigger at first use included: the plant, the Kalman filter's model, the BIC law), the
  time simulations (:func:`~sea_codegen.sim.run.simulate`, the C build/load included) and
  the rest; the CPU time of the process and its workers next to it (the steadier figure
  on a loaded machine);
* **warm, C**: the second call in this process (designs, tuning caches and the compiled
  steps already loaded);
* **warm, NumPy**: the same with the NumPy reference of the step (comparison).

``--compare DIR`` runs the cold cases of another checkout's ``sea_codegen`` (e.g. ``git
archive`` of main unpacked in DIR) alternately with this one and prints both side by side
(best of ``--repeat``). Goal: ``simulate --table2`` <= 2 s cold. Timings on a shared
machine are noisy.

Where a one-process cold run went in session 4 (best of 3 side by side on a loaded 2-core
machine, base = 1284b03): wall 4.74 s vs 5.95 s, imports 0.97 vs 0.91, tunings 3.14 vs
4.21, simulations 0.42 vs 0.62. Of the tunings about half is LAPACK the numbers depend on
(the impedance's 120 complex solves per candidate, the eigenvalues, the Lyapunov solves of
the noise stage), the rest NumPy overhead per candidate and the first-use SymPy above.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from sea_codegen.analysis.table2 import table2
from sea_codegen.sim.run import Backend

GOAL_S = 2.0
ROOT = Path(__file__).resolve().parent.parent

_COLD = """\
import json, time
t0, c0 = time.perf_counter(), time.process_time()
import sea_codegen.analysis.table2 as T
t_import = time.perf_counter() - t0
split = {{"tuning": 0.0, "simulation": 0.0}}
def timed(name, fn):
    def run(*args, **kwargs):
        start = time.perf_counter()
        try:
            return fn(*args, **kwargs)
        finally:
            split[name] += time.perf_counter() - start
    return run
T.tuned_design = timed("tuning", T.tuned_design)
T.simulate = timed("simulation", T.simulate)
import inspect, os
jobs = {{"jobs": {jobs!r}}} if "jobs" in inspect.signature(T.table2).parameters else {{}}
rows, _ = T.table2(backend={backend!r}, **jobs)
total = time.perf_counter() - t0
times = os.times()
print(json.dumps({{"rows": len(rows), "inside": total, "imports": t_import, **split,
                  "rest": total - t_import - sum(split.values()),
                  "cpu": time.process_time() - c0
                         + times.children_user + times.children_system}}))
"""


def _children_cpu() -> float:
    """CPU time [s] of the waited-for child processes so far (theirs included)."""
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def command(src: Path = ROOT, pycache: Path | None = None,
            build_cache: Path | None = None) -> tuple[float, float]:
    """(wall, CPU of all its processes) [s] of ``sea-codegen simulate --table2`` run from
    ``src``, start to exit; with ``pycache``, bytecode is cached there
    (``PYTHONPYCACHEPREFIX``, and ``PYTHONDONTWRITEBYTECODE`` unset) as it is on a usual
    installation; with ``build_cache``, ``$SEA_CODEGEN_CACHE`` is that folder (give an
    empty one: the compiled steps are built in the run)."""
    env = dict(os.environ, PYTHONPATH=str(src))
    if build_cache is not None:
        env["SEA_CODEGEN_CACHE"] = str(build_cache)
    if pycache is not None:
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        env["PYTHONPYCACHEPREFIX"] = str(pycache)
    start, cpu = time.perf_counter(), _children_cpu()
    subprocess.run([sys.executable, "-m", "sea_codegen.cli", "simulate", "--table2"],
                   cwd=src, env=env, check=True, capture_output=True)
    return time.perf_counter() - start, _children_cpu() - cpu


def cold(backend: str, src: Path = ROOT, jobs: int | None = None) -> dict[str, float]:
    """Process wall time and the split inside a fresh interpreter [s] (``jobs`` worker
    processes; None: the default)."""
    start = time.perf_counter()
    env = dict(os.environ, PYTHONPATH=str(src))
    code = _COLD.format(backend=backend, jobs=jobs)
    out = subprocess.run([sys.executable, "-c", code], cwd=src,
                         env=env, check=True, capture_output=True, text=True).stdout
    wall = time.perf_counter() - start
    res: dict[str, float] = json.loads(out.strip().splitlines()[-1])
    if int(res["rows"]) != 13:
        raise SystemExit(f"expected 13 rows, got {res['rows']}")
    res["wall"] = wall
    return res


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
    ap.add_argument("--repeat", type=int, default=2, help="repetitions (best of)")
    ap.add_argument("--compare", type=Path, metavar="DIR",
                    help="another checkout (its sea_codegen/) run cold alongside, e.g. main")
    ap.add_argument("--no-warm", action="store_true", help="skip the in-process runs")
    ap.add_argument("--no-numpy", action="store_true", help="skip the NumPy backend")
    args = ap.parse_args()
    checkouts = [("this", ROOT)] + ([("compare", args.compare.resolve())]
                                    if args.compare else [])
    best: dict[str, dict[str, float]] = {}
    one: dict[str, dict[str, float]] = {}
    whole: dict[str, float] = {}
    whole_cpu: dict[str, float] = {}
    empty: dict[str, float] = {}
    cached: dict[str, float] = {}
    with tempfile.TemporaryDirectory(prefix="bench_table2_pyc_") as tmp:
        caches = Path(tmp)
        for label, src in checkouts:
            command(src, caches / label)  # writes the bytecode cache (not timed)
        for _ in range(args.repeat):
            for label, src in checkouts:
                wall, cpu = command(src)
                whole[label] = min(wall, whole.get(label, wall))
                whole_cpu[label] = min(cpu, whole_cpu.get(label, cpu))
                wall, _ = command(src, caches / label)
                cached[label] = min(wall, cached.get(label, wall))
                with tempfile.TemporaryDirectory(prefix="bench_table2_cache_") as build:
                    wall, _ = command(src, build_cache=Path(build))
                empty[label] = min(wall, empty.get(label, wall))
                for table, jobs in ((best, None), (one, 1)):
                    res = cold("c", src, jobs)
                    if label not in table or res["wall"] < table[label]["wall"]:
                        table[label] = res
    labels = [label for label, _ in checkouts]
    print("Table 2 reproduction: 13 runs x 4 s (4000 ticks each); cold, C, best of "
          f"{args.repeat} [s]")
    print(f"  {'':34s}" + "".join(f"{label:>10s}" for label in labels))
    print(f"  {'sea-codegen simulate --table2':34s}"
          + "".join(f"{whole[label]:10.2f}" for label in labels))
    print(f"  {'  CPU time, all its processes':34s}"
          + "".join(f"{whole_cpu[label]:10.2f}" for label in labels))
    print(f"  {'  the same, empty build cache':34s}"
          + "".join(f"{empty[label]:10.2f}" for label in labels))
    print(f"  {'  the same, bytecode cached':34s}"
          + "".join(f"{cached[label]:10.2f}" for label in labels))
    for key, name in (("wall", "table2(), default jobs, wall"),
                      ("cpu", "  CPU time, all processes")):
        print(f"  {name:34s}" + "".join(f"{best[label][key]:10.2f}" for label in labels))
    for key, name in (("wall", "table2(jobs=1), wall"),
                      ("inside", "  import + table2 inside"),
                      ("imports", "    imports"), ("tuning", "    tuning (13 tunings)"),
                      ("simulation", "    simulation (13 runs)"), ("rest", "    rest"),
                      ("cpu", "  CPU time")):
        print(f"  {name:34s}" + "".join(f"{one[label][key]:10.2f}" for label in labels))
    for label in labels:
        wall = whole[label]
        mark = "ok" if wall <= GOAL_S else "OVER"
        print(f"  {label}: simulate --table2 {wall:.2f} s cold, {mark} (goal <= {GOAL_S:g} s)"
              f"; {cached[label]:.2f} s with cached bytecode")
    if not args.no_warm:
        print(f"  {'warm, C (in-process)':34s}{warm('c', args.repeat):10.2f}")
        if not args.no_numpy:
            print(f"  {'warm, NumPy (in-process)':34s}{warm('numpy', args.repeat):10.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
