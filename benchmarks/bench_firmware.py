"""Cost per tick on an emulated Cortex-M4F (run: ``.venv/bin/python benchmarks/bench_firmware.py``;
``--generated DIR`` measures another ``sea-codegen generate`` folder, ``--help`` lists the
options).

For SEFF spring, SEFF Voigt, BIC and BIC-AF (float32 generated code), the old hand-written
baseline ``benchmarks/baseline_seff_spring.c`` (dense loops, no reference, no checks) and
the hand-written fused, unrolled step ``benchmarks/hand_seff_spring.c`` (the API and
semantics of the generated SEFF spring step: reference, run-time K, limit, finiteness
checks), all compiled the same way
(``-mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 -O2 -ffp-contract=fast``),
in one run:

* instructions per step, with the reference at 0 and moving (``fw_bench.c -DMOVING_REF``):
  QEMU ``mps2-an386`` runs ``fw_bench.c`` with one instruction per translation block
  (``-singlestep -d exec,nochain``); every executed instruction whose symbol belongs to
  the step (the API function and what it calls) is counted, divided by the number of
  calls;
* flash: ``.text`` + ``.rodata`` of the step's own functions and constants in the linked
  image (sizes from ``arm-none-eabi-nm -S``; the constants sit in the functions' literal
  pools, the old baseline's in its ``BL_*`` arrays, the zero reference in ``*_no_ref``;
  CasADi's metadata functions are dropped by --gc-sections);
* RAM: the state struct (sizeof) and the stack of the step from ``-fstack-usage`` (the
  step plus its callees);
* ``--sections``: where the instructions of the SEFF steps go, per section of the source
  (the last comment line at or above each instruction's line, from ``objdump -l`` of a
  ``-g`` build), from the same QEMU trace.

Goals (issue 15): SEFF spring <= 150 instructions per tick and Voigt <= 180, with run-time
gains and the reference (at 0 and moving), the float32 error bound of the tests, and
<= 1.5 KB of flash each; the generated step against the hand-written fused one as a ratio.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

from bench_step import _matrices_header  # noqa: E402

from sea_codegen.numeric.steps import StepDesign, design_step  # noqa: E402
from sea_codegen.params import SeaParams  # noqa: E402

FW = ROOT / "firmware"
GEN = Path(os.environ.get("SEA_BENCH_GENERATED", ROOT / "generated"))
"""The default generated folder (``--generated`` overrides it)."""
ARCH = ["-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16"]
CFLAGS = ["-std=c99", "-O2", "-ffp-contract=fast", "-Wall", "-Wextra", "-Werror",
          "-Wdouble-promotion", "-ffunction-sections", "-fdata-sections", "-fstack-usage"]
N_CALLS = 64
GOALS = {"SEFF spring": 150, "SEFF Voigt": 180}
FLASH_GOAL = 1536


@dataclass(frozen=True)
class Impl:
    define: str
    sources: tuple[str, ...]  # in the generated folder, or paths
    funcs: tuple[str, ...]  # the step's functions (instructions, flash, stack)
    data: tuple[str, ...]  # its constants outside the functions (flash)
    struct: str | None  # the state struct and its header
    header: str = ""
    reference: bool = True  # takes the reference input


SPRING = ("seff_spring_f32.c", "seff_spring_f32_api.c")
IMPLS = {
    "SEFF spring": Impl("IMPL_SEFF_SPRING", SPRING,
                        ("seff_spring_f32_step", "seff_spring_f32_all_finite"),
                        ("seff_spring_f32_no_ref",), "seff_spring_f32_state",
                        "seff_spring_f32_api.h"),
    "SEFF Voigt": Impl("IMPL_SEFF_VOIGT", ("seff_voigt_f32.c", "seff_voigt_f32_api.c"),
                       ("seff_voigt_f32_step", "seff_voigt_f32_all_finite"),
                       ("seff_voigt_f32_no_ref",), "seff_voigt_f32_state",
                       "seff_voigt_f32_api.h"),
    "BIC": Impl("IMPL_BIC", ("bic_f32.c", "bic_f32_api.c"),
                ("bic_f32_step", "bic_f32_update", "bic_f32_ref_update", "bic_f32_all_finite"),
                ("bic_f32_no_ref",), "bic_f32_state", "bic_f32_api.h"),
    "BIC-AF": Impl("IMPL_BIC", ("bic_f32.c", "bic_f32_api.c"),
                   ("bic_f32_step", "bic_f32_update", "bic_f32_ref_update",
                    "bic_f32_all_finite"),
                   ("bic_f32_no_ref",), "bic_f32_state", "bic_f32_api.h"),
    "old baseline (loops)": Impl("IMPL_BASELINE", (str(HERE / "baseline_seff_spring.c"),),
                                 ("baseline_step",), ("BL_A", "BL_B", "BL_C", "BL_M"), None,
                                 reference=False),
    "hand fused (SEFF spring)": Impl("IMPL_HAND", (str(HERE / "hand_seff_spring.c"), *SPRING),
                                     ("hand_step",), ("hand_no_ref",), "hand_state",
                                     str(HERE / "hand_seff_spring.h")),
}
"""What is measured; ``SEFF spring`` and ``hand fused`` give the generated/hand ratio."""


def check_hand_structure(design: StepDesign) -> None:
    """The structure ``hand_seff_spring.c`` relies on (its comment), on this design, in
    float32: refuse to measure a hand step that would compute another model."""
    f = np.float32
    A, B, C = design.A_d, design.B_d[:, 0], design.C
    facts = {
        "encoder row = unit vector on x_m": np.array_equal(C[0], [0, 1, 0, 0, 0]),
        "accelerometer row: c0 = 0, c3 = -c1": C[1, 0] == 0 and f(C[1, 3]) == -f(C[1, 1]),
        "A01 = -A03, A21 = -A23": f(A[0, 1]) == -f(A[0, 3]) and f(A[2, 1]) == -f(A[2, 3]),
        "A row 4 = unit vector, B4 = 0": np.array_equal(A[4], [0, 0, 0, 0, 1]) and B[4] == 0,
        "5 states": design.n == 5 and design.n_ref == 3,
    }
    bad = [k for k, ok in facts.items() if not ok]
    if bad:
        raise SystemExit(f"hand_seff_spring.c does not fit this design: {bad}")


def _build(label: str, work: Path, moving: bool, gen: Path,
           debug: bool = False) -> tuple[Path, Path]:
    impl = IMPLS[label]
    obj = work / (re.sub(r"\W+", "_", label) + ("_mov" if moving else "_rest")
                  + ("_g" if debug else ""))
    obj.mkdir()
    extra = ["-DTUNING_AF=1.0f" if label == "BIC-AF" else "-DTUNING_AF=0.0f",
             f"-DMOVING_REF={int(moving)}"] + (["-g"] if debug else [])
    srcs = [HERE / "fw_bench.c", FW / "startup_m4.c", FW / "semihost.c"]
    srcs += [gen / s if "/" not in s else Path(s) for s in impl.sources]
    objs = []
    for src in srcs:
        o = obj / (src.stem + ".o")
        subprocess.run(["arm-none-eabi-gcc", *ARCH, *CFLAGS, f"-D{impl.define}", *extra,
                        "-I", str(gen), "-I", str(FW), "-I", str(work), "-I", str(HERE),
                        "-c", str(src), "-o", str(o)], check=True, cwd=obj)
        objs.append(o)
    elf = work / f"{obj.name}.elf"
    subprocess.run(["arm-none-eabi-gcc", *ARCH, "-nostartfiles", "--specs=nano.specs",
                    "-T", str(FW / "mps2_an386.ld"), "-Wl,--gc-sections", "-o", str(elf),
                    *map(str, objs), "-lc", "-lgcc"], check=True)
    return elf, obj


def _trace(elf: Path, work: Path) -> Path:
    log = work / f"{elf.stem}.trace"
    subprocess.run(["qemu-system-arm", "-M", "mps2-an386", "-cpu", "cortex-m4", "-nographic",
                    "-monitor", "none", "-serial", "none", "-icount", "shift=0",
                    "-semihosting-config", "enable=on,target=native", "-singlestep",
                    "-d", "exec,nochain", "-D", str(log), "-kernel", str(elf)],
                   check=True, cwd=work, timeout=120)
    return log


# the API function, what it calls, and any libc/libgcc helper they use
CALLEES = ("memcpy", "memset", "__aeabi_memcpy", "__aeabi_memset")


def _instructions(elf: Path, funcs: tuple[str, ...], work: Path) -> float:
    counts: Counter[str] = Counter()
    with _trace(elf, work).open() as fh:
        for line in fh:
            counts[line.rsplit(None, 1)[-1]] += 1
    return sum(counts[f] for f in (*funcs, *CALLEES)) / N_CALLS


def _flash(elf: Path, symbols: tuple[str, ...]) -> int:
    out = subprocess.run(["arm-none-eabi-nm", "-S", str(elf)], capture_output=True, text=True,
                         check=True).stdout
    size = 0
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 4 and parts[3] in symbols:
            size += int(parts[1], 16)
    return size


def _stack(obj: Path, funcs: tuple[str, ...]) -> int:
    usage: dict[str, int] = {}
    for su in obj.glob("*.su"):
        for line in su.read_text().splitlines():
            name, n, _ = line.split("\t")
            usage[name.rsplit(":", 1)[-1]] = int(n)
    return sum(usage.get(f, 0) for f in funcs)


def _state_bytes(work: Path, impl: Impl, gen: Path) -> int:
    if impl.struct is None:
        return 4 * 5  # the old baseline keeps x_pred[5] in the caller
    src = work / "sz.c"
    src.write_text(f'#include "{impl.header}"\nint s = sizeof({impl.struct});\n')
    subprocess.run(["arm-none-eabi-gcc", *ARCH, "-O2", "-I", str(gen), "-I", str(work),
                    "-S", str(src), "-o", str(work / "sz.s")], check=True)
    m = re.search(r"\.word\s+(\d+)", (work / "sz.s").read_text())
    return int(m.group(1)) if m else -1


def sections(label: str, work: Path, gen: Path = GEN) -> list[tuple[str, float]]:
    """Instructions per tick of ``label`` (reference moving) per section of its source:
    the last comment line at or above each executed instruction's source line."""
    elf, _ = _build(label, work, moving=True, gen=gen, debug=True)
    funcs = IMPLS[label].funcs
    pcs: Counter[int] = Counter()
    with _trace(elf, work).open() as fh:
        for line in fh:
            if line.rsplit(None, 1)[-1] in funcs:
                m = re.search(r"/([0-9a-f]{8})/", line)
                if m:
                    pcs[int(m.group(1), 16)] += 1
    dis = subprocess.run(["arm-none-eabi-objdump", "-d", "-l", "--no-show-raw-insn", str(elf)],
                         capture_output=True, text=True, check=True).stdout
    where: tuple[str, int] | None = None
    per_line: Counter[tuple[str, int]] = Counter()
    for ln in dis.splitlines():
        m = re.match(r"^(/\S+):(\d+)", ln)
        if m:
            where = (m.group(1), int(m.group(2)))
            continue
        m = re.match(r"^\s+([0-9a-f]+):\s", ln)
        if m and where is not None and int(m.group(1), 16) in pcs:
            per_line[where] += pcs[int(m.group(1), 16)]
    out: Counter[str] = Counter()
    texts: dict[str, list[str]] = {}
    for (path, line), n in per_line.items():
        lines = texts.setdefault(path, Path(path).read_text().splitlines())
        out[_section_of(lines, line)] += n
    order = {name: i for i, name in enumerate(dict.fromkeys(
        _section_of(texts[p], ln) for p, ln in sorted(per_line)))}
    return sorted(((k, v / N_CALLS) for k, v in out.items()), key=lambda kv: order[kv[0]])


def _section_of(lines: list[str], line: int) -> str:
    """The section of 1-based ``line``: the last comment that starts a line inside the
    function, at or above it (its text up to a colon or a comma); before any, the
    entry."""
    for i in range(line - 1, -1, -1):
        text = lines[i].strip()
        if re.match(r"^\w.*\(.*$", lines[i]) and not lines[i].startswith(" "):
            return "entry, u_max and r tests, exit"  # the function's first line
        if text.startswith("/*"):
            label = text[2:].split(":")[0].split("*/")[0].split(",")[0].strip().rstrip(".")
            return {"K is not checked here": "entry, u_max and r tests, exit",
                    "One test for all": "finiteness test"}.get(label, label)
    return "entry, u_max and r tests, exit"


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="bench_firmware.py",
        description="Instructions per step, flash, state and stack of the float32 steps "
        "(SEFF spring, SEFF Voigt, BIC, BIC-AF) on QEMU's Cortex-M4F (mps2-an386), next to "
        "the old loop baseline and the hand-written fused SEFF spring step. Needs "
        "arm-none-eabi-gcc and qemu-system-arm; takes a few seconds.",
        epilog="The old baseline and the hand-written step always use the matrices of the "
        "simulation preset (they are written for it); the generated steps come from "
        "--generated, and so do the hand-written step's gains K (seff_spring_f32_gains of "
        "that folder, the K of the generated run): with the reference moving, how often u "
        "meets the limit, hence the hand step's count, follows the folder's design too.")
    parser.add_argument("--generated", metavar="DIR", type=Path, default=GEN,
                        help="the folder written by 'sea-codegen generate' to measure "
                        f"(default: {os.path.relpath(GEN, Path.cwd())}, the committed "
                        "generated/ unless SEA_BENCH_GENERATED says otherwise)")
    parser.add_argument("--sections", action="store_true",
                        help="also split the instructions of the SEFF, BIC and hand steps "
                        "by section of their source")
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    gen: Path = args.generated.resolve()
    needed = sorted({s for impl in IMPLS.values() for s in impl.sources if "/" not in s})
    missing = [s for s in needed if not (gen / s).is_file()]
    if missing:
        parser.error(f"{args.generated} has no {', '.join(missing)}; give a folder written "
                     "by 'sea-codegen generate'")
    design = design_step(SeaParams.preset("simulation"), "seff-spring")
    check_hand_structure(design)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        (work / "baseline_matrices.h").write_text(_matrices_header(design, "float"))
        for label, impl in IMPLS.items():
            counts = []
            for moving in (False, True) if impl.reference else (False,):
                elf, obj = _build(label, work, moving, gen)
                counts.append(_instructions(elf, impl.funcs, work))
            rows.append((label, counts, _flash(elf, impl.funcs + impl.data),
                         _state_bytes(work, impl, gen), _stack(obj, impl.funcs)))
        split = [(label, sections(label, work, gen)) for label in
                 ("SEFF spring", "SEFF Voigt", "BIC", "hand fused (SEFF spring)")
                 ] if args.sections else []
    print(f"generated steps from {gen}")
    print("Cortex-M4F (QEMU mps2-an386), float32, -O2 -ffp-contract=fast, per step\n")
    print(f"{'step':26s} {'instr r=0':>10s} {'r moving':>10s} {'flash [B]':>10s} "
          f"{'state [B]':>10s} {'stack [B]':>10s}")
    for label, counts, fl, st, sk in rows:
        moving = f"{counts[1]:10.1f}" if len(counts) > 1 else f"{'-':>10s}"
        print(f"{label:26s} {counts[0]:10.1f} {moving} {fl:10d} {st:10d} {sk:10d}")
    by = {r[0]: r for r in rows}
    gen, hand = by["SEFF spring"], by["hand fused (SEFF spring)"]
    print(f"\ngenerated / hand (SEFF spring): {gen[1][0] / hand[1][0]:.2f} instructions "
          f"(r = 0), {gen[1][1] / hand[1][1]:.2f} (r moving), {gen[2] / hand[2]:.2f} flash")
    for label, goal in GOALS.items():
        r = by[label]
        ok = max(r[1]) <= goal
        print(f"goal {label} <= {goal} instructions: {'met' if ok else 'missed'} "
              f"({max(r[1]):.0f}); <= {FLASH_GOAL} B flash: "
              f"{'met' if r[2] <= FLASH_GOAL else 'missed'} ({r[2]} B)")
    for label, parts in split:
        print(f"\n{label}: instructions per tick by section (r moving)")
        for name, n in parts:
            print(f"  {name:48s} {n:6.1f}")
        print(f"  {'total':48s} {sum(n for _, n in parts):6.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
