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
t0 = time.perf_counter()
marks = []
from sea_codegen.errata.writer import write_derivations
marks.append(("import", time.perf_counter() - t0))
write_derivations(__import__("pathlib").Path(sys.argv[1]),
                  lambda msg: marks.append((msg, time.perf_counter() - t0)))
marks.append(("end", time.perf_counter() - t0))
print(json.dumps(marks))
"""


def run_once(src: Path, out: Path) -> tuple[float, dict[str, float]]:
    """(total [s], {section: seconds}) of one cold run of ``src``'s sea_codegen."""
    env = dict(os.environ, PYTHONPATH=str(src))
    proc = subprocess.run([sys.executable, "-c", _CHILD, str(out)], cwd=src, env=env,
                          check=True, capture_output=True, text=True)
    marks = json.loads(proc.stdout.strip().splitlines()[-1])
    sections = {"import": marks[0][1]}
    for (name, t), (_, t_next) in itertools.pairwise(marks[1:]):
        sections[name] = sections.get(name, 0.0) + t_next - t
    return marks[-1][1], sections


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
    best: dict[str, tuple[float, dict[str, float]]] = {}
    same: dict[str, bool] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.repeat):
            for label, src in checkouts:
                out = Path(tmp) / f"{label}{i}"
                total, sections = run_once(src, out)
                same[label] = same.get(label, True) and identical(out, ROOT / "derivations")
                if label not in best or total < best[label][0]:
                    best[label] = (total, sections)
    labels = [label for label, _ in checkouts]
    names = list(best["this"][1])
    for label in labels[1:]:
        names += [n for n in best[label][1] if n not in names]
    print(f"sea-codegen derive, cold (fresh process), best of {args.repeat} [s]")
    print(f"  {'section':58s}" + "".join(f"{label:>10s}" for label in labels))
    for name in names:
        cells = "".join(f"{best[label][1].get(name, float('nan')):10.2f}" for label in labels)
        print(f"  {name[:58]:58s}{cells}")
    print(f"  {'total':58s}" + "".join(f"{best[label][0]:10.2f}" for label in labels))
    for label in labels:
        total = best[label][0]
        verdict = "ok (<= 15 s)" if total <= GOAL_S else f"OVER the {GOAL_S:g} s goal"
        print(f"  {label}: {total:.2f} s {verdict}; output "
              f"{'byte-identical to' if same[label] else 'DIFFERS from'} derivations/")
    return 0


if __name__ == "__main__":
    sys.exit(main())
