"""Cost per tick on an emulated Cortex-M4F (run: ``.venv/bin/python benchmarks/bench_firmware.py``).

For SEFF spring, SEFF Voigt, BIC and BIC-AF (float32 generated code) and the hand-written
baseline ``benchmarks/baseline_seff_spring.c``, all compiled the same way
(``-mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 -O2 -ffp-contract=fast``):

* instructions per step: QEMU ``mps2-an386`` runs ``fw_bench.c`` with one instruction per
  translation block (``-singlestep -d exec,nochain``); every executed instruction whose
  symbol belongs to the step (the API function and what it calls) is counted, divided by
  the number of calls;
* flash: ``.text`` + ``.rodata`` of the step's own functions in the linked image (sizes
  from ``arm-none-eabi-nm -S``; the generated code keeps its constants in the functions'
  literal pools, the baseline in its ``BL_*`` arrays, both counted; CasADi's metadata
  functions are dropped by --gc-sections);
* RAM: the state struct (``.bss``/``.data`` of the application, sizeof the struct) and the
  stack of the step from ``-fstack-usage`` (the step plus the deepest callee).

Goal (issue 4): SEFF spring <= 200 instructions per tick and <= 1.5 KB of flash.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import tempfile
from collections import Counter
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

from bench_step import _matrices_header  # noqa: E402

from sea_codegen.numeric.steps import design_step  # noqa: E402
from sea_codegen.params import SeaParams  # noqa: E402

FW = ROOT / "firmware"
GEN = Path(os.environ.get("SEA_BENCH_GENERATED", ROOT / "generated"))
ARCH = ["-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16"]
CFLAGS = ["-std=c99", "-O2", "-ffp-contract=fast", "-Wall", "-Wextra", "-Werror",
          "-Wdouble-promotion", "-ffunction-sections", "-fdata-sections", "-fstack-usage"]
N_CALLS = 64

IMPLS = {
    "SEFF spring": ("IMPL_SEFF_SPRING", ["seff_spring_f32.c", "seff_spring_f32_api.c"],
                    ("seff_spring_f32_step", "seff_spring_f32_tick"), "seff_spring_f32_state"),
    "SEFF Voigt": ("IMPL_SEFF_VOIGT", ["seff_voigt_f32.c", "seff_voigt_f32_api.c"],
                   ("seff_voigt_f32_step", "seff_voigt_f32_tick"), "seff_voigt_f32_state"),
    "BIC": ("IMPL_BIC", ["bic_f32.c", "bic_f32_api.c"],
            ("bic_f32_step", "bic_f32_update", "bic_f32_ref_update"), "bic_f32_state"),
    "BIC-AF": ("IMPL_BIC", ["bic_f32.c", "bic_f32_api.c"],
               ("bic_f32_step", "bic_f32_update", "bic_f32_ref_update"), "bic_f32_state"),
    "baseline (hand-written)": ("IMPL_BASELINE", [str(HERE / "baseline_seff_spring.c")],
                                ("baseline_step",), None),
}


def _build(label: str, work: Path) -> tuple[Path, Path]:
    define, sources, _, _ = IMPLS[label]
    obj = work / re.sub(r"\W+", "_", label)
    obj.mkdir()
    extra = ["-DTUNING_AF=1.0f" if label == "BIC-AF" else "-DTUNING_AF=0.0f"]
    srcs = [HERE / "fw_bench.c", FW / "startup_m4.c", FW / "semihost.c"]
    srcs += [GEN / s if "/" not in s else Path(s) for s in sources]
    objs = []
    for src in srcs:
        o = obj / (src.stem + ".o")
        subprocess.run(["arm-none-eabi-gcc", *ARCH, *CFLAGS, f"-D{define}", *extra,
                        "-I", str(GEN), "-I", str(FW), "-I", str(work), "-c", str(src),
                        "-o", str(o)], check=True, cwd=obj)
        objs.append(o)
    elf = work / f"{obj.name}.elf"
    subprocess.run(["arm-none-eabi-gcc", *ARCH, "-nostartfiles", "--specs=nano.specs",
                    "-T", str(FW / "mps2_an386.ld"), "-Wl,--gc-sections", "-o", str(elf),
                    *map(str, objs), "-lc", "-lgcc"], check=True)
    return elf, obj


def _instructions(elf: Path, funcs: tuple[str, ...], work: Path) -> float:
    log = work / f"{elf.stem}.trace"
    subprocess.run(["qemu-system-arm", "-M", "mps2-an386", "-cpu", "cortex-m4", "-nographic",
                    "-monitor", "none", "-serial", "none", "-icount", "shift=0",
                    "-semihosting-config", "enable=on,target=native", "-singlestep",
                    "-d", "exec,nochain", "-D", str(log), "-kernel", str(elf)],
                   check=True, cwd=work, timeout=120)
    counts: Counter[str] = Counter()
    with log.open() as fh:
        for line in fh:
            counts[line.rsplit(None, 1)[-1]] += 1
    # the API function, the CasADi function it calls, and any libc/libgcc helper they use
    callees = {"memcpy", "memset", "__aeabi_memcpy", "__aeabi_memset"}
    total = sum(counts[f] for f in (*funcs, *callees))
    calls_gains = 0  # gains / init run once, outside the loop: not in funcs
    return (total - calls_gains) / N_CALLS


def _flash(elf: Path, funcs: tuple[str, ...]) -> int:
    out = subprocess.run(["arm-none-eabi-nm", "-S", str(elf)], capture_output=True, text=True,
                         check=True).stdout
    size = 0
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 4 and parts[3] in funcs:
            size += int(parts[1], 16)
    return size


def _stack(obj: Path, funcs: tuple[str, ...]) -> int:
    usage: dict[str, int] = {}
    for su in obj.glob("*.su"):
        for line in su.read_text().splitlines():
            name, n, _ = line.split("\t")
            usage[name.rsplit(":", 1)[-1]] = int(n)
    # the API function calls the CasADi function: stack = caller frame + callee frame
    return sum(usage.get(f, 0) for f in funcs)


def _state_bytes(work: Path, struct: str | None) -> int:
    if struct is None:
        return 4 * 5  # the baseline keeps x_pred[5] in the caller
    src = work / "sz.c"
    hdr = struct.replace("_state", "_api.h")
    src.write_text(f'#include "{hdr}"\nint s = sizeof({struct});\n')
    subprocess.run(["arm-none-eabi-gcc", *ARCH, "-O2", "-I", str(GEN), "-S", str(src), "-o",
                    str(work / "sz.s")], check=True)
    m = re.search(r"\.word\s+(\d+)", (work / "sz.s").read_text())
    return int(m.group(1)) if m else -1


def main() -> int:
    design = design_step(SeaParams.preset("simulation"), "seff-spring")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        (work / "baseline_matrices.h").write_text(_matrices_header(design, "float"))
        for label, (_, _, funcs, struct) in IMPLS.items():
            elf, obj = _build(label, work)
            data = ("BL_A", "BL_B", "BL_C", "BL_M") if struct is None else ()
            rows.append((label, _instructions(elf, funcs, work), _flash(elf, funcs + data),
                         _state_bytes(work, struct), _stack(obj, funcs)))
    print("Cortex-M4F (QEMU mps2-an386), float32, -O2 -ffp-contract=fast, per step\n")
    print(f"{'step':26s} {'instr/tick':>10s} {'flash [B]':>10s} {'state [B]':>10s} "
          f"{'stack [B]':>10s}")
    for label, ins, fl, st, sk in rows:
        print(f"{label:26s} {ins:10.1f} {fl:10d} {st:10d} {sk:10d}")
    base = rows[-1]
    spring = rows[0]
    print(f"\nSEFF spring vs baseline: {spring[1] / base[1]:.2f}x instructions, "
          f"{spring[2] / base[2]:.2f}x flash")
    print(f"goal SEFF spring <= 200 instructions: {'met' if spring[1] <= 200 else 'missed'};"
          f" <= 1536 B flash: {'met' if spring[2] <= 1536 else 'missed'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
