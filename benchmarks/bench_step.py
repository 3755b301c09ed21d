"""Benchmark of the generated KF + SEFF step (run: ``.venv/bin/python benchmarks/bench_step.py``).

Prints, side by side in one run:

* ns per step on the host, for the SEFF spring step (double, float32) and the BIC step
  (double): per cffi call the bare call on preallocated buffers (the floor), the
  converting :meth:`CStep.step` (NumPy in and out) and the bound fast path
  (:meth:`CStep.bind`: ``bound(y)`` and ``bound.step(y, K, u_max)``, ``y`` a tuple of
  floats as the simulation passes it); per step of the batched ``run``, into new arrays and
  into reused ones (``out=``); the NumPy reference per step;
* callgrind instruction counts per step of the generated step against the hand-written
  baseline ``benchmarks/baseline_seff_spring.c`` compiled the same way (``-O2``), as
  (Ir(2N) - Ir(N)) / N so that start-up is excluded.

Goals (issue 15): the fast per-call path <= 1 µs; the batched ``run`` >= 40 million steps
per second (issue 3: generated step within 1.2x of the baseline's instructions). Timings
on a shared machine are noisy: compare the ratios within one run.

Figures (issue 15 item 3; AMD EPYC Zen 3 at about 3.2 GHz, 2 cores shared with other
work, a million ticks, best of 5): SEFF spring double ``run`` about 19.5-20 ns a tick
into reused arrays (``out=``, 50 M/s) and 24.5 ns into new ones (40-41 M/s); float32 19
ns either way (52 M/s; its 24 MB of outputs stay under glibc's 32 MB mmap threshold, so
freed memory is reused); ``bound(y)`` about 0.84 µs. Under load from the other core all
of these rise by up to half. The tick is latency-bound (the chain from the state through
``u`` to the next state, in CasADi's order, which the bits fix: each sum added to it
costs 0.85 ns), so compiler flags and the inlined ``run`` (``HOST_CFLAGS``, 10 % fewer instructions)
change its time by a few per cent at most; except GCC's SLP vectoriser, which on the host
of 2026-12-18 made the float32 ``run`` 27.3 ns a tick (36.6 M/s, also at the commit of the
figures above) until ``HOST_CFLAGS`` got ``-fno-tree-vectorize``: 19.5 ns (51 M/s), the
double step's time, the same bits. New outputs cost the kernel's zeroing of 48
fresh bytes a tick (u and x_post, transparent huge pages): ``numpy.empty`` plus one write
of the same 48 MB takes 4.4-4.6 ns a tick more than writing reused arrays, which is the
gap between the two ``run`` rows; a thread populating the pages ahead
(``MADV_POPULATE_WRITE``) was slower, not faster.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from sea_codegen.numeric.gains import seff_gains
from sea_codegen.numeric.steps import StepDesign, design_step
from sea_codegen.params import SeaParams

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
GENERATED = ROOT / "generated"


def _matrices_header(design: StepDesign, real: str) -> str:
    f = "f" if real == "float" else ""

    def arr(a: np.ndarray) -> str:
        if a.ndim == 1:
            return "{" + ", ".join(f"{v:.17e}{f}" for v in a) + "}"
        return "{" + ", ".join(arr(r) for r in a) + "}"

    n = design.n
    return "\n".join([
        f"typedef {real} real;",
        f"#define BL_N {n}",
        f"static const real BL_A[{n}][{n}] = {arr(design.A_d)};",
        f"static const real BL_B[{n}] = {arr(design.B_d[:, 0])};",
        f"static const real BL_C[2][{n}] = {arr(design.C)};",
        f"static const real BL_M[{n}][2] = {arr(design.M)};",
        "",
    ])


def _callgrind_ir(exe: Path, n: int, work: Path) -> int:
    out = work / f"cg.{exe.name}.{n}"
    subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}",
                    str(exe), str(n)], check=True, capture_output=True)
    for line in out.read_text().splitlines():
        if line.startswith(("summary:", "totals:")):
            return int(line.split()[1])
    raise RuntimeError(f"no totals in {out}")


def instructions_per_step(design: StepDesign, work: Path, n: int = 2000) -> dict[str, float]:
    """Callgrind instructions per step: generated vs baseline, double and float."""
    results: dict[str, float] = {}
    for real, suffix in (("double", ""), ("float", "_f32")):
        (work / "baseline_matrices.h").write_text(_matrices_header(design, real))
        prefix = design.name + suffix
        builds = {
            f"baseline {real}": ["-DUSE_BASELINE", str(HERE / "baseline_seff_spring.c")],
            f"generated {real}": [
                f'-DAPI_HEADER="{prefix}_api.h"', f"-DSTATE_T={prefix}_state",
                f"-DINIT={prefix}_init", f"-DSTEP={prefix}_step",
                f"-DSTEP_N={prefix.upper()}_N", f"-DSTEP_N_GAINS={prefix.upper()}_N_GAINS",
                f"-Dreal={real}",
                str(GENERATED / f"{prefix}.c"), str(GENERATED / f"{prefix}_api.c"),
            ],
        }
        for label, extra in builds.items():
            exe = work / label.replace(" ", "_")
            subprocess.run(["gcc", "-std=c99", "-O2", "-I", str(work), "-I", str(GENERATED),
                            str(HERE / "driver.c"), *extra, "-o", str(exe), "-lm"], check=True)
            ir1, ir2 = _callgrind_ir(exe, n, work), _callgrind_ir(exe, 2 * n, work)
            results[label] = (ir2 - ir1) / n
    return results


def _best(fn: Callable[[], object], repeat: int = 5) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def _per_call_rows(step: Any, K: np.ndarray, ys: list[tuple[float, float]], label: str,
                   outputs: int, repeat: int) -> dict[str, float]:
    """ns per call of one compiled step: bare cffi call, ``step``, the bound fast path."""
    ffi, ct = step.ffi, step._ctype
    fn, st, null = step._fn["step"], step._s, ffi.NULL
    yb, Kb, ub = ffi.new(f"{ct}[2]"), ffi.new(f"{ct}[{step.n_gains}]"), ffi.new(f"{ct} *")
    Kb[0:len(K)] = K.tolist()
    extra = (ffi.new(f"{ct}[{step.n}]"),) if outputs == 3 else ()
    bound = step.bind(K, 100.0)
    n = len(ys)

    def bare() -> None:
        for _ in ys:
            fn(st, yb, null, Kb, 100.0, ub, *extra)

    def old() -> None:
        for y in ys[: n // 10]:
            step.step(y, K, 100.0)

    def fast() -> None:
        for y in ys:
            bound(y)

    def fast_step() -> None:
        for y in ys:
            bound.step(y, K, 100.0)

    return {f"{label}: bare cffi call": _best(bare, repeat) / n * 1e9,
            f"{label}: step (converting)": _best(old, repeat) / (n // 10) * 1e9,
            f"{label}: bound(y) (fast path)": _best(fast, repeat) / n * 1e9,
            f"{label}: bound.step(y, K, u_max)": _best(fast_step, repeat) / n * 1e9}


def _batched_rows(step: Any, y: np.ndarray, K: np.ndarray, label: str, repeat: int
                  ) -> dict[str, float]:
    """ns per step of ``run`` over the rows of ``y``: into new arrays, into reused ones."""
    n = len(y)
    reuse = (np.empty(n, step.dtype), np.empty((n, step.n), step.dtype))
    return {f"{label}: run, new arrays": _best(lambda: step.run(y, K, 100.0), repeat) / n * 1e9,
            f"{label}: run, out= reused": _best(lambda: step.run(y, K, 100.0, out=reuse),
                                                repeat) / n * 1e9}


def host_timings(design: StepDesign, n_calls: int, n_batch: int, repeat: int = 5
                 ) -> dict[str, float]:
    """ns per step: per cffi call (bare, converting ``step``, fast path) and batched
    (``run`` into new arrays, into reused ones), SEFF double and float, BIC double; the
    NumPy reference."""
    from sea_codegen.codegen.cbuild import load_bic_step, load_step
    from sea_codegen.numeric.gains import default_tuning
    from sea_codegen.reference import ReferenceStep

    p = design.params
    K = seff_gains(p, 2 * p.k, 4000.0, 60.0).K
    rng = np.random.default_rng(0)
    y = np.column_stack([rng.normal(0, 1e-4, n_batch), rng.normal(0, 0.1, n_batch)])
    ys = [(a, b) for a, b in y[:n_calls].tolist()]  # what the simulation passes
    out: dict[str, float] = {}
    for real, suffix, dtype in (("double", "", np.float64), ("float", "_f32", np.float32)):
        step = load_step(design.name + suffix)
        out |= _per_call_rows(step, K.astype(dtype), ys, f"SEFF {real}", 3, repeat)
        out |= _batched_rows(step, y.astype(dtype), K.astype(dtype), f"SEFF {real}", repeat)
    bic = load_bic_step("bic")
    P, D = default_tuning(p)
    K_bic = bic.gains((P / p.k, D / p.k, p.k, 0.0, 0.0, 0.0, 0.0))
    bic.init(0.0, 0.0)
    ys_bic = [(a * 1e-2, a * 1e-2) for a, _ in ys]
    out |= _per_call_rows(bic, K_bic, ys_bic, "BIC double", 2, repeat)
    ref = ReferenceStep(design)

    def numpy_ref() -> None:
        for yi in ys[: n_calls // 10]:
            ref.step(yi, K, 100.0)

    out["NumPy reference step"] = _best(numpy_ref, 3) / (n_calls // 10) * 1e9
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=100_000, help="steps for per-call timings")
    ap.add_argument("--batch", type=int, default=1_000_000, help="steps for the batched run")
    ap.add_argument("--repeat", type=int, default=5, help="best of this many runs")
    ap.add_argument("--no-callgrind", action="store_true", help="skip instruction counts")
    args = ap.parse_args()
    design = design_step(SeaParams.preset("simulation"), "seff-spring")
    print(f"SEFF spring step, n = {design.n} states, simulation preset, Ts = {design.Ts} s\n")
    t = host_timings(design, args.calls, args.batch, args.repeat)
    head = f"host timing (best of {args.repeat})"
    print(f"{head:40s} {'ns/step':>10s} {'steps/s':>14s}")
    for label, ns in t.items():
        print(f"{label:40s} {ns:10.1f} {1e9 / ns:14,.0f}")
    if not args.no_callgrind and shutil.which("valgrind"):
        with tempfile.TemporaryDirectory() as tmp:
            ir = instructions_per_step(design, Path(tmp))
        print(f"\n{'callgrind, -O2':40s} {'instr/step':>10s} {'vs baseline':>14s}")
        for label, v in ir.items():
            base = ir[f"baseline {label.split()[-1]}"]
            print(f"{label:40s} {v:10.1f} {v / base:13.2f}x")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
