"""Wall time of ``make derive``, per section and in total, from cold.

Run: ``.venv/bin/python benchmarks/bench_derive.py [--repeat N] [--compare DIR]``.

Two figures per run, each a fresh interpreter (no state from earlier runs: "cold"):

* **make derive**: the whole command ``make derive`` runs (since issue 15: ``sea-codegen
  derive --out D --formulas F``, one process; before: ``sea-codegen derive`` and then
  ``python -m sea_codegen.derive.formulas F``, two; since the run-time formula modules,
  ``--formulas DIR`` writes three modules into a package folder), from process start to
  exit, and the CPU time of all its processes (the steadier figure on a loaded machine);
* **sections**: a process that imports :mod:`sea_codegen.errata.writer` and calls
  :func:`~sea_codegen.errata.writer.write_derivations` into a temporary folder; the
  progress lines it reports (one per section) are timestamped, so a section's time is the
  gap to the next line. Since the split of issue 15 these are the first process's
  sections; the second process's CPU time is given apart (``derive: waiting ...`` is the
  first process waiting for it).

The written files are compared byte for byte with the committed ``derivations/`` and
generated formula modules (``sea_codegen/gen/model_formulas.py``, ``gen/seff_formulas.py``
and ``gen/law_formulas.py``; an older checkout wrote them elsewhere, or only the SEFF one).

``--compare DIR`` runs another checkout's ``sea_codegen`` (e.g. ``git archive`` of main
unpacked in DIR) in the same session, alternating with this one, and prints both side by
side (best of ``--repeat`` runs each). Goal: ``make derive`` <= 15 s. Timings on a shared
machine are noisy: take the best.
"""

from __future__ import annotations

import argparse
import filecmp
import itertools
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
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
import os
times = os.times()
print(json.dumps(marks + [["children", times.children_user + times.children_system, 0.0]]))
"""

Sections = dict[str, tuple[float, float]]


def run_once(src: Path, out: Path) -> tuple[float, float, Sections]:
    """(wall [s], CPU [s], {section: (wall, CPU)}) of one cold run of ``src``'s
    sea_codegen; the process's CPU time is the steadier figure on a loaded machine."""
    env = dict(os.environ, PYTHONPATH=str(src))
    proc = subprocess.run([sys.executable, "-c", _CHILD, str(out)], cwd=src, env=env,
                          check=True, capture_output=True, text=True)
    marks = json.loads(proc.stdout.strip().splitlines()[-1])
    children = marks.pop()[1]
    sections: Sections = {"import": (marks[0][1], marks[0][2])}
    for (name, t, c), (_, t_next, c_next) in itertools.pairwise(marks[1:]):
        w0, c0 = sections.get(name, (0.0, 0.0))
        sections[name] = (w0 + t_next - t, c0 + c_next - c)
    sections["(second process, CPU)"] = (float("nan"), children)
    return marks[-1][1], marks[-1][2] + children, sections


def _children_cpu() -> float:
    """CPU time [s] of the waited-for child processes so far (theirs included)."""
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def run_make_derive(src: Path, out: Path) -> tuple[float, float]:
    """(wall, CPU of all its processes) [s] of what ``make derive`` runs in ``src``,
    writing into ``out``; the CPU time is the steadier figure on a loaded machine."""
    env = dict(os.environ, PYTHONPATH=str(src))
    cli = [sys.executable, "-m", "sea_codegen.cli", "derive", "--out", str(out)]
    formulas = out / "seff_formulas.py"
    source = (src / "sea_codegen/cli/derive.py").read_text()
    if "write_modules" in source:  # --formulas DIR: a package folder
        for sub in ("derive", "gen"):  # the folder older checkouts wrote into, and gen/
            (out / "pkg" / sub).mkdir(parents=True)
        commands = [[*cli, "--formulas", str(out / "pkg")]]
    elif "--formulas" in source:
        commands = [[*cli, "--formulas", str(formulas)]]
    else:
        commands = [cli, [sys.executable, "-m", "sea_codegen.derive.formulas", str(formulas)]]
    start, cpu = time.perf_counter(), _children_cpu()
    for command in commands:
        subprocess.run(command, cwd=src, env=env, check=True, capture_output=True)
    return time.perf_counter() - start, _children_cpu() - cpu


def identical(out: Path, ref: Path) -> bool:
    """Every file of ``ref`` present in ``out`` with the same bytes (and the gain module,
    if ``out`` has one)."""
    names = sorted(p.name for p in ref.iterdir() if p.is_file())
    match, mismatch, errors = filecmp.cmpfiles(ref, out, names, shallow=False)
    written = [(out / "seff_formulas.py", "gen/seff_formulas.py")] + [
        (out / "pkg" / rel, rel) for rel in ("gen/model_formulas.py", "gen/seff_formulas.py",
                                             "gen/law_formulas.py")]
    same_formulas = all(filecmp.cmp(path, ROOT / "sea_codegen" / rel, shallow=False)
                        for path, rel in written if path.exists())
    return not mismatch and not errors and len(match) == len(names) and same_formulas


def main() -> int:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--repeat", type=int, default=1, help="cold runs per checkout (best of)")
    ap.add_argument("--compare", type=Path, metavar="DIR",
                    help="another checkout (its sea_codegen/) run alongside, e.g. main")
    args = ap.parse_args()
    checkouts = [("this", ROOT)] + ([("compare", args.compare.resolve())]
                                    if args.compare else [])
    best: dict[str, tuple[float, float, Sections]] = {}
    whole: dict[str, float] = {}
    whole_cpu: dict[str, float] = {}
    same: dict[str, bool] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.repeat):
            for label, src in checkouts:
                out = Path(tmp) / f"{label}{i}"
                run = run_once(src, out)
                same[label] = same.get(label, True) and identical(out, ROOT / "derivations")
                if label not in best or run[0] < best[label][0]:
                    best[label] = run
                out = Path(tmp) / f"make-{label}{i}"
                wall, cpu = run_make_derive(src, out)
                same[label] = same[label] and identical(out, ROOT / "derivations")
                whole[label] = min(wall, whole.get(label, wall))
                whole_cpu[label] = min(cpu, whole_cpu.get(label, cpu))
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
    print(f"  {'write_derivations, total':54s}"
          + "".join(f"{best[label][0]:9.2f} /{best[label][1]:5.2f}" for label in labels))
    print(f"  {'make derive (the whole command), wall':54s}"
          + "".join(f"{whole[label]:16.2f}" for label in labels))
    print(f"  {'make derive, CPU of all its processes (best)':54s}"
          + "".join(f"{whole_cpu[label]:16.2f}" for label in labels))
    for label in labels:
        total = whole[label]
        verdict = "ok (<= 15 s)" if total <= GOAL_S else f"OVER the {GOAL_S:g} s goal"
        print(f"  {label}: make derive {total:.2f} s wall ({best[label][0]:.2f} s in "
              f"write_derivations, {best[label][1]:.2f} s CPU of all processes), {verdict}; "
              f"output {'byte-identical to' if same[label] else 'DIFFERS from'} "
              "derivations/ and seff_formulas.py")
    return 0


if __name__ == "__main__":
    sys.exit(main())
