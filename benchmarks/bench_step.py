"""Benchmark of the generated KF + SEFF step (run: ``.venv/bin/python benchmarks/bench_step.py``).

Prints, side by side in one run:

* ns per step on the host: the generated C (double, float32) per cffi call and per step
  of the batched ``run`` call, and the NumPy reference per step;
* callgrind instruction counts per step of the generated step against the hand-written
  baseline ``benchmarks/baseline_seff_spring.c`` compiled the same way (``-O2``), as
  (Ir(2N) - Ir(N)) / N so that start-up is excluded.

Goals (issue 3): generated step within 1.2x of the baseline's instructions; batched
simulation >= 5 million steps per second. Timings on a shared machine are noisy: compare
the ratios within one run.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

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


def _best(fn: object, repeat: int = 5) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()  # type: ignore[operator]
        times.append(time.perf_counter() - t0)
    return min(times)


def host_timings(design: StepDesign, n_calls: int, n_batch: int) -> dict[str, float]:
    """ns per step: cffi per call, cffi batched, NumPy reference."""
    from sea_codegen.codegen.cbuild import load_step
    from sea_codegen.reference import ReferenceStep

    p = design.params
    K = seff_gains(p, 2 * p.k, 4000.0, 60.0).K
    rng = np.random.default_rng(0)
    y = np.column_stack([rng.normal(0, 1e-4, n_batch), rng.normal(0, 0.1, n_batch)])
    out: dict[str, float] = {}
    for real, suffix, dtype in (("double", "", np.float64), ("float", "_f32", np.float32)):
        step = load_step(design.name + suffix)
        yk, Kk = y.astype(dtype), K.astype(dtype)

        def per_call(step: object = step, yk: np.ndarray = yk, Kk: np.ndarray = Kk) -> None:
            for i in range(n_calls):
                step.step(yk[i], Kk, 100.0)  # type: ignore[attr-defined]

        def batched(step: object = step, yk: np.ndarray = yk, Kk: np.ndarray = Kk) -> None:
            step.run(yk, Kk, 100.0)  # type: ignore[attr-defined]

        out[f"cffi per call, {real}"] = _best(per_call) / n_calls * 1e9
        out[f"cffi batched, {real}"] = _best(batched) / n_batch * 1e9
    ref = ReferenceStep(design)

    def numpy_ref() -> None:
        for i in range(n_calls):
            ref.step(y[i], K, 100.0)

    out["NumPy reference"] = _best(numpy_ref, 3) / n_calls * 1e9
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=20000, help="steps for per-call timings")
    ap.add_argument("--batch", type=int, default=1_000_000, help="steps for the batched run")
    ap.add_argument("--no-callgrind", action="store_true", help="skip instruction counts")
    args = ap.parse_args()
    design = design_step(SeaParams.preset("simulation"), "seff-spring")
    print(f"SEFF spring step, n = {design.n} states, simulation preset, Ts = {design.Ts} s\n")
    t = host_timings(design, args.calls, args.batch)
    print(f"{'host timing (best of 5)':34s} {'ns/step':>10s} {'steps/s':>14s}")
    for label, ns in t.items():
        print(f"{label:34s} {ns:10.1f} {1e9 / ns:14,.0f}")
    if not args.no_callgrind and shutil.which("valgrind"):
        with tempfile.TemporaryDirectory() as tmp:
            ir = instructions_per_step(design, Path(tmp))
        print(f"\n{'callgrind, -O2':34s} {'instr/step':>10s} {'vs baseline':>14s}")
        for label, v in ir.items():
            base = ir[f"baseline {label.split()[-1]}"]
            print(f"{label:34s} {v:10.1f} {v / base:13.2f}x")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
