"""Per-call times of the machine-independent linear algebra (numeric/exact.py), old and new.

Run: ``.venv/bin/python benchmarks/bench_exact.py [--base REV] [--repeat N]``.

Side by side in one run, the old module (``git show REV:sea_codegen/numeric/exact.py``,
default 0ff4220: mpmath at 34 digits) loaded as a module and this checkout's:

* **per call** (warm, best of ``--repeat``, old and new alternately): :func:`expm` of the
  two matrices :func:`~sea_codegen.numeric.estimator.discretize` passes for the SEFF step
  designs (the ZOH block ``[[A, B], [0, 0]] Ts`` and the Van Loan block
  ``[[-A, G Qc G^T], [0, A^T]] Ts``; seff-spring: force model of order 0, seff-voigt:
  order 1), :func:`matmul` and :func:`symmetric_product` as discretize calls them, and
  :func:`refine_filter_dare` from SciPy's DARE solution as
  :func:`~sea_codegen.numeric.estimator.steady_state_kalman` calls it; each row says
  whether the two return the same doubles;
* **cold**: a fresh interpreter (as a worker process of ``simulate --table2`` pays it)
  importing :mod:`sea_codegen.numeric.steps` and calling
  :func:`~sea_codegen.numeric.steps.design_step` for seff-spring then seff-voigt
  (simulation preset), once with the old module put in place of the new one: the time of
  each call and, inside it, of ``discretize`` + ``steady_state_kalman`` (the rest is the
  model's SymPy evaluation, the same for both) and of that, the calls of exact.py (the
  rest is SciPy's DARE and NumPy).

Goal: 10x or more on expm and refine_filter_dare, the same doubles. Timings on a shared
machine are noisy: take the best of several.

Figures (2 cores shared with other work, best of 9, base 0ff4220), warm, old -> new: expm
ZOH 6x6 9.1 -> 0.93 ms (9.8x), 7x7 12.1 -> 1.09 ms (11x); Van Loan 10x10 28.9 -> 1.73 ms
(17x), 12x12 45 -> 2.3 ms (19.5x); refine_filter_dare 5x5 10.3 -> 1.00 ms (10x), 6x6
14.2 -> 1.28 ms (11x); matmul and symmetric_product 2-5x (they were cheap already).
Cold (best of 5): exact.py's share of design_step 68 -> 6 ms (seff-spring) and 122 -> 10
ms (seff-voigt); discretize + steady_state_kalman 82 -> 20 and 137 -> 29 ms, the rest
being mostly SciPy's solve_discrete_are, whose tiny LAPACK calls wait for OpenBLAS's
threads on the loaded cores: with ``OPENBLAS_NUM_THREADS=1`` the new figures are 8 and 7
ms (of which exact.py 6 and 6 ms).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
import types
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import scipy.linalg

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))  # this checkout's sea_codegen, whatever is installed

from sea_codegen.numeric import estimator as est  # noqa: E402
from sea_codegen.numeric import exact as new  # noqa: E402
from sea_codegen.params import SeaParams  # noqa: E402

_CHILD = """\
import json, sys, time, types
t0 = time.perf_counter()
if sys.argv[1] == "old":
    import sea_codegen.numeric
    old = types.ModuleType("sea_codegen.numeric.exact")
    old.__file__ = "old_exact.py"
    exec(compile(open(sys.argv[2]).read(), "old_exact.py", "exec"), old.__dict__)
    sys.modules["sea_codegen.numeric.exact"] = old
    sea_codegen.numeric.exact = old
from sea_codegen.numeric import estimator as est
from sea_codegen.numeric import steps
from sea_codegen.params import SeaParams
out = {"import": time.perf_counter() - t0}
inner = [0.0, 0.0]
def timer(mod, name, slot):
    fn = getattr(mod, name)
    def timed(*a, **k):
        t = time.perf_counter()
        try:
            return fn(*a, **k)
        finally:
            inner[slot] += time.perf_counter() - t
    setattr(mod, name, timed)
for name in ("discretize", "steady_state_kalman"):
    timer(est, name, 0)
for name in ("expm", "matmul", "symmetric_product", "refine_filter_dare"):
    timer(est.exact, name, 1)
p = SeaParams.preset("simulation")
for law in ("seff-spring", "seff-voigt"):
    inner[:] = [0.0, 0.0]
    t = time.perf_counter()
    d = steps.design_step(p, law)
    out[law] = (time.perf_counter() - t, *inner)
    out[law + " M"] = d.M.tolist()
print(json.dumps(out))
"""


def load_old(base: str) -> tuple[types.ModuleType, Path]:
    """The module ``exact.py`` of revision ``base``, and the file it was written to."""
    src = subprocess.run(["git", "-C", str(ROOT), "show",
                          f"{base}:sea_codegen/numeric/exact.py"],
                         check=True, capture_output=True, text=True).stdout
    path = Path(os.environ.get("TMPDIR", "/tmp")) / f"old_exact_{base}.py"
    path.write_text(src)
    mod = types.ModuleType("old_exact")
    exec(compile(src, str(path), "exec"), mod.__dict__)
    return mod, path


def cases() -> list[tuple[str, str, tuple[Any, ...]]]:
    """(label, function name, arguments) of the calls discretize and steady_state_kalman
    make for the two SEFF designs."""
    out: list[tuple[str, str, tuple[Any, ...]]] = []
    real = {name: getattr(new, name) for name in ("expm", "matmul", "symmetric_product")}
    for law, order in (("seff-spring", 0), ("seff-voigt", 1)):
        seen: list[tuple[str, tuple[Any, ...]]] = []

        def rec(name: str, seen: list[tuple[str, tuple[Any, ...]]] = seen
                ) -> Callable[..., Any]:
            def f(*fargs: Any) -> Any:
                seen.append((name, tuple(np.array(a, dtype=np.float64) for a in fargs)))
                return real[name](*fargs)
            return f

        for name in real:
            setattr(new, name, rec(name))
        try:
            dm = est.discretize(est.numeric_model(SeaParams.preset("simulation"), order,
                                                  "load", "none"), 1e-3)
        finally:
            for name, fn in real.items():
                setattr(new, name, fn)
        kinds = iter(("ZOH", "Van Loan"))
        for name, args in seen:
            what = f"{next(kinds)} " if name == "expm" else ""
            shape = "x".join(map(str, args[0].shape))
            out.append((f"{name} {what}{law} ({shape})", name, args))
        P0 = scipy.linalg.solve_discrete_are(dm.A.T, dm.C.T, dm.Q, dm.R)
        args = (dm.A, dm.C, dm.Q, dm.R, 0.5 * (P0 + P0.T))
        out.append((f"refine_filter_dare {law} ({dm.A.shape[0]}x{dm.A.shape[0]})",
                    "refine_filter_dare", args))
    return out


def best_of(fn: Callable[[], Any], repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def same(a: Any, b: Any) -> bool:
    a, b = (a if isinstance(a, tuple) else (a,)), (b if isinstance(b, tuple) else (b,))
    return all(x.shape == y.shape and np.array_equal(x, y) for x, y in zip(a, b, strict=True))


def cold(which: str, old_path: Path) -> dict[str, Any]:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.run([sys.executable, "-c", _CHILD, which, str(old_path)], cwd=ROOT,
                          env=env, check=True, capture_output=True, text=True)
    result: dict[str, Any] = json.loads(proc.stdout.strip().splitlines()[-1])
    return result


def main() -> int:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--base", default="0ff4220", help="revision of the old exact.py")
    ap.add_argument("--repeat", type=int, default=5, help="runs per figure (best of)")
    args = ap.parse_args()
    old, old_path = load_old(args.base)
    print(f"numeric/exact.py: old ({args.base}, mpmath) vs new (this checkout), per call, "
          f"warm, best of {args.repeat} [ms]")
    print(f"  {'call':44s}{'old':>9s}{'new':>9s}{'speed-up':>10s}  same doubles")
    for label, name, fargs in cases():
        f_old, f_new = getattr(old, name), getattr(new, name)
        t_old = t_new = float("inf")
        for _ in range(args.repeat):  # alternately
            t_old = min(t_old, best_of(lambda f=f_old, a=fargs: f(*a), 1))
            t_new = min(t_new, best_of(lambda f=f_new, a=fargs: f(*a), 1))
        ok = same(f_old(*fargs), f_new(*fargs))
        print(f"  {label:44s}{t_old * 1e3:9.2f}{t_new * 1e3:9.2f}{t_old / t_new:9.1f}x  "
              f"{'yes' if ok else 'NO'}")
    runs: dict[str, list[dict[str, Any]]] = {"old": [], "new": []}
    for _ in range(args.repeat):
        for which in runs:
            runs[which].append(cold(which, old_path))
    print(f"\ncold: a fresh process, design_step(SeaParams.preset('simulation'), law), "
          f"best of {args.repeat} [ms]")
    print(f"  {'':44s}{'old':>9s}{'new':>9s}{'speed-up':>10s}")
    rows = [("import sea_codegen.numeric.steps", lambda r: r["import"])]
    for law in ("seff-spring", "seff-voigt"):
        rows += [(f"design_step {law}", lambda r, law=law: r[law][0]),
                 ("  of which discretize + steady_state_kalman",
                  lambda r, law=law: r[law][1]),
                 ("    of which in exact.py", lambda r, law=law: r[law][2])]
    for label, get in rows:
        t_old, t_new = (min(get(r) for r in runs[w]) for w in ("old", "new"))
        print(f"  {label:44s}{t_old * 1e3:9.1f}{t_new * 1e3:9.1f}{t_old / t_new:9.1f}x")
    gains = all(r[f"{law} M"] == runs["old"][0][f"{law} M"] for w in runs for r in runs[w]
                for law in ("seff-spring", "seff-voigt"))
    print(f"  Kalman gains M of both designs {'identical' if gains else 'DIFFER'} "
          "(old and new, every run)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
