"""Wall and CPU time of the test suite under two ways of handing the tests to the workers.

``make test`` runs pytest on every core (pytest-xdist). Two schedules are run here, one
after the other in this one process, each with a build cache of its own (so neither reuses
the other's compiled C):

* ``load``: every test handed out on its own (``--maxschedchunk=1``). A module fixture
  shared by many tests is then built on every worker that runs one of them.
* ``loadgroup``: the modules of ``tests/conftest.py``'s ``SHARED_FIXTURES`` go to one worker
  each (``--dist loadgroup --no-loadscope-reorder``), and the rest as above. This is what
  ``make test`` runs.

It prints the wall time and the CPU time (user + system, of the pytest processes) of each,
side by side. The machines are shared and noisy: compare the CPU times, and the ratio of the
wall times in one run, not against other runs.

Usage: ``.venv/bin/python benchmarks/bench_suite.py [-n N] [-k EXPR]`` (it takes about ten
minutes on two cores).
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SCHEDULES: dict[str, list[str]] = {
    "load": ["--maxschedchunk=1"],
    "loadgroup": ["--dist", "loadgroup", "--no-loadscope-reorder"],
}


def _children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run(schedule: str, jobs: str, select: str | None) -> tuple[float, float, int]:
    """(wall [s], CPU [s], exit code) of one pytest run of the suite."""
    with tempfile.TemporaryDirectory(prefix=f"bench-suite-{schedule}-") as cache:
        env = {**os.environ, "SEA_CODEGEN_CACHE": cache}
        cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-n", jobs,
               *SCHEDULES[schedule], *([] if select is None else ["-k", select])]
        cpu0, t0 = _children_cpu(), time.perf_counter()
        code = subprocess.run(cmd, cwd=ROOT, env=env, stdout=subprocess.DEVNULL,
                              check=False).returncode
        return time.perf_counter() - t0, _children_cpu() - cpu0, code


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-n", default="2", help="pytest-xdist workers (default 2)")
    parser.add_argument("-k", default=None, help="a pytest -k selection (default: all)")
    args = parser.parse_args()
    results = {}
    for schedule in SCHEDULES:
        print(f"running the suite, schedule {schedule} ...", flush=True)
        results[schedule] = run(schedule, args.n, args.k)
    print(f"{'schedule':10s} {'wall [s]':>9s} {'CPU [s]':>9s} {'exit':>5s}")
    for schedule, (wall, cpu, code) in results.items():
        print(f"{schedule:10s} {wall:9.1f} {cpu:9.1f} {code:5d}")
    (w0, c0, _), (w1, c1, _) = results["load"], results["loadgroup"]
    print(f"loadgroup / load: wall {w1 / w0:.3f}, CPU {c1 / c0:.3f}")
    return max(code for _, _, code in results.values())


if __name__ == "__main__":
    raise SystemExit(main())
