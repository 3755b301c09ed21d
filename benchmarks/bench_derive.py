"""Wall time of ``sea-codegen derive``, per section and in total, from cold.

Run: ``.venv/bin/python benchmarks/bench_derive.py [--repeat N] [--compare DIR]``.

Each run is a fresh interpreter (no state from earlier runs: "cold") that imports
:mod:`sea_codegen.errata.writer` and calls
:func:`~sea_codegen.errata.writer.write_derivations` into a temporary folder; the
progress lines it reports (one per section) are timestamped, so a section's time is the
gap to the next line. The written files are compared byte for byte with the committed
``derivations/``.

``--compare DIR`` runs another checkout's ``sea_codegen`` (e.g. ``git archive`` of main
unpacked in DIR) in the same session, alternating with this one, and prints both side by
side (best of ``--repeat`` runs each). Goal: <= 15 s in total. Timings on a shared
machine are noisy: take the best.
"""

from __future__ import annotations

import argparse
import filecmp
import itertools
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

GOAL_S = 15.0
ROOT = Path(__file__).resolve().parent.parent

_CHILD = """\
import json, sys, time
t0, c0 = time.perf_counter(), time.process_time()
marks = []
def mark(msg):
    marks.append((msg, time.perf_counter() - t0, time.process_time() - c0))
from sea_codegen.errata.writer import write_derivations
mark("import")
write_derivations(__import__("pathlib").Path(sys.argv[1]), mark)
mark("end")
print(json.dumps(marks))
"""

Sections = dict[str, tuple[float, float]]


def run_once(src: Path, out: Path) -> tuple[float, float, Sections]:
    """(wall [s], CPU [s], {section: (wall, CPU)}) of one cold run of ``src``'s
    sea_codegen; the process's CPU time is the steadier figure on a loaded machine."""
    env = dict(os.environ, PYTHONPATH=str(src))
    proc = subprocess.run([sys.executable, "-c", _CHILD, str(out)], cwd=src, env=env,
                          check=True, capture_output=True, text=True)
    marks = json.loads(proc.stdout.strip().splitlines()[-1])
    sections: Sections = {"import": (marks[0][1], marks[0][2])}
    for (name, t, c), (_, t_next, c_next) in itertools.pairwise(marks[1:]):
        w0, c0 = sections.get(name, (0.0, 0.0))
        sections[name] = (w0 + t_next - t, c0 + c_next - c)
    return marks[-1][1], marks[-1][2], sections


def identical(out: Path, ref: Path) -> bool:
    """Every file of ``ref`` present in ``out`` with the same bytes."""
    names = sorted(p.name for p in ref.iterdir() if p.is_file())
    match, mismatch, errors = filecmp.cmpfiles(ref, out, names, shallow=False)
    return not mismatch and not errors and len(match) == len(names)


def main() -> int:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--repeat", type=int, default=1, help="cold runs per checkout (best of)")
    ap.add_argument("--compare", type=Path, metavar="DIR",
                    help="another checkout (its sea_codegen/) run alongside, e.g. main")
    args = ap.parse_args()
    checkouts = [("this", ROOT)] + ([("compare", args.compare.resolve())]
                                    if args.compare else [])
    best: dict[str, tuple[float, float, Sections]] = {}
    same: dict[str, bool] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.repeat):
            for label, src in checkouts:
                out = Path(tmp) / f"{label}{i}"
                run = run_once(src, out)
                same[label] = same.get(label, True) and identical(out, ROOT / "derivations")
                if label not in best or run[0] < best[label][0]:
                    best[label] = run
    labels = [label for label, _ in checkouts]
    names = list(best["this"][2])
    for label in labels[1:]:
        names += [n for n in best[label][2] if n not in names]
    print(f"sea-codegen derive, cold (fresh process), best of {args.repeat} by wall time; "
          "wall / CPU [s]")
    print(f"  {'section':54s}" + "".join(f"{label:>16s}" for label in labels))
    nan = (float("nan"), float("nan"))
    for name in names:
        cells = "".join("{:9.2f} /{:5.2f}".format(*best[label][2].get(name, nan))
                        for label in labels)
        print(f"  {name[:54]:54s}{cells}")
    print(f"  {'total':54s}" + "".join(f"{best[label][0]:9.2f} /{best[label][1]:5.2f}"
                                       for label in labels))
    for label in labels:
        total = best[label][0]
        verdict = "ok (<= 15 s)" if total <= GOAL_S else f"OVER the {GOAL_S:g} s goal"
        print(f"  {label}: {total:.2f} s wall, {best[label][1]:.2f} s CPU, {verdict}; output "
              f"{'byte-identical to' if same[label] else 'DIFFERS from'} derivations/")
    return 0


if __name__ == "__main__":
    sys.exit(main())
