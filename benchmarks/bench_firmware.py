"""Cost per tick on an emulated Cortex-M4F (run: ``.venv/bin/python benchmarks/bench_firmware.py``;
``--generated DIR`` measures another ``sea-codegen generate`` folder, ``--help`` lists the
options).

For SEFF spring, SEFF Voigt, BIC and BIC-AF (float32 generated code), the old hand-written
baseline ``benchmarks/baseline_seff_spring.c`` (dense loops, no reference, no checks), the
hand-written unrolled step ``benchmarks/hand_seff_spring.c`` (the API of the generated
SEFF spring step with API 2's checks: reference, run-time K, limit, finiteness) and the
like-for-like one ``benchmarks/hand_seff_spring_api3.c`` (the same arithmetic with the
generated step's contract, API 3's supervision, on its state struct), all compiled the
same way (``-mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 -O2
-ffp-contract=off``), in one run:

* instructions per step, with the reference at 0 and moving (``fw_bench.c -DMOVING_REF``):
  QEMU ``mps2-an386`` runs ``fw_bench.c`` with one instruction per translation block
  (``-singlestep -d exec,nochain``); every executed instruction whose symbol belongs to
  the step (the API function and what it calls) is counted, divided by the number of
  calls;
* cycles per step: the same traced sequence weighted by the Cortex-M4 TRM's timings
  (:mod:`sea_codegen.codegen.m4cycles`: zero wait states, pipelined neighbouring loads,
  taken branches, FPU result stalls; what it leaves out is in its docstring). QEMU counts
  no cycles;
* flash: ``.text`` + ``.rodata`` of the step's own functions and constants in the linked
  image (sizes from ``arm-none-eabi-nm -S``; the constants sit in the functions' literal
  pools, the old baseline's in its ``BL_*`` arrays, the zero reference in ``*_no_ref``;
  CasADi's metadata functions are dropped by --gc-sections);
* RAM: the state struct (sizeof) and the worst-case stack of ``<step>_step`` and
  ``<step>_gains``: each function's frame from GCC's ``-fcallgraph-info=su`` plus the
  deepest chain of its callees' (no recursion, no call through a pointer);
* the same for the SEFF steps with ``-ffp-contract=fast``: GCC then fuses a multiply and
  an add into ``VFMA`` (3 cycles against 1 + 1), fewer instructions but more cycles;
* ``--sensors SET ...``: the SEFF steps of other sensor sets (issue 27), e.g.
  ``motor_encoder,load_encoder`` (``y = {x_m_enc, x_l_enc}``), generated from the
  simulation preset (``fw_bench.c`` gives each reading near its prediction, so every tick
  passes the gate);
* ``--sections``: where the instructions and cycles of the SEFF steps go, per section of the source
  (the last comment line at or above each instruction's line, from ``objdump -l`` of a
  ``-g`` build), from the same QEMU trace.

Goals (issue 29): SEFF spring <= 150 cycles per call and Voigt <= 175, with run-time gains
and the reference (at 0 and moving), the float32 error bound of the tests, and <= 1.5 KB
of flash each; the generated step against the two hand-written ones, side by side and as
ratios.
``bench_realisation.py`` measures what another realisation of the filter and the
supervision's share give (docs/embedding.md, "The issue-29 goal").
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

from sea_codegen.codegen import m4cycles  # noqa: E402
from sea_codegen.numeric.steps import StepDesign, design_step  # noqa: E402
from sea_codegen.params import SeaParams  # noqa: E402
from sea_codegen.sensors import SensorSet  # noqa: E402

FW = ROOT / "firmware"
GEN = Path(os.environ.get("SEA_BENCH_GENERATED", ROOT / "generated"))
"""The default generated folder (``--generated`` overrides it)."""
ARCH = ["-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16"]
CFLAGS = ["-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-Wdouble-promotion",
          "-ffunction-sections", "-fdata-sections", "-fcallgraph-info=su"]
CONTRACT = "off"
"""The -ffp-contract of the measurement: no fused multiply-add (3 cycles on the FPU
against 1 + 1 for a multiply and an add; the same bits as the host build)."""
N_CALLS = 64
GOALS = {"SEFF spring": 150, "SEFF Voigt": 175}
"""Cycle goals per call (issue 29)."""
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
    gains: str | None = None  # the gain function (worst-case stack)


SPRING = ("seff_spring_f32.c", "seff_spring_f32_api.c")
SEFF_HELPERS = ("all_finite", "finite", "abs", "bad_tick", "reject", "count_rejected", "latch",
                "time_update", "correct", "slewed")
"""The static functions of a SEFF step (issue 30's rejected tick, slew limit and fault),
counted with it: on a good tick none runs."""
BIC_HELPERS = ("update", "ref_update", "all_finite", "finite", "abs", "check", "history", "latch",
               "count_rejected", "held", "slewed", "rejected_tick")
"""The same for the BIC step."""


def _funcs(prefix: str, helpers: tuple[str, ...]) -> tuple[str, ...]:
    return (f"{prefix}_step", *(f"{prefix}_{h}" for h in helpers))


IMPLS = {
    "SEFF spring": Impl("IMPL_SEFF_SPRING", SPRING, _funcs("seff_spring_f32", SEFF_HELPERS),
                        ("seff_spring_f32_no_ref",), "seff_spring_f32_state",
                        "seff_spring_f32_api.h", gains="seff_spring_f32_gains"),
    "SEFF Voigt": Impl("IMPL_SEFF_VOIGT", ("seff_voigt_f32.c", "seff_voigt_f32_api.c"),
                       _funcs("seff_voigt_f32", SEFF_HELPERS),
                       ("seff_voigt_f32_no_ref",), "seff_voigt_f32_state",
                       "seff_voigt_f32_api.h", gains="seff_voigt_f32_gains"),
    "BIC": Impl("IMPL_BIC", ("bic_f32.c", "bic_f32_api.c"), _funcs("bic_f32", BIC_HELPERS),
                ("bic_f32_no_ref",), "bic_f32_state", "bic_f32_api.h", gains="bic_f32_gains"),
    "BIC-AF": Impl("IMPL_BIC", ("bic_f32.c", "bic_f32_api.c"), _funcs("bic_f32", BIC_HELPERS),
                   ("bic_f32_no_ref",), "bic_f32_state", "bic_f32_api.h",
                   gains="bic_f32_gains"),
    "old baseline (loops)": Impl("IMPL_BASELINE", (str(HERE / "baseline_seff_spring.c"),),
                                 ("baseline_step",), ("BL_A", "BL_B", "BL_C", "BL_M"), None,
                                 reference=False),
    "hand-written (SEFF spring)": Impl("IMPL_HAND",
                                       (str(HERE / "hand_seff_spring.c"), *SPRING),
                                       ("hand_step",), ("hand_no_ref",), "hand_state",
                                       str(HERE / "hand_seff_spring.h"),
                                       gains="seff_spring_f32_gains"),
    "hand-written, API 3 checks": Impl("IMPL_HAND3",
                                       (str(HERE / "hand_seff_spring_api3.c"), *SPRING),
                                       ("hand3_step", "hand3_reject", "hand3_bad_tick",
                                        "hand3_latch", "hand3_clamp"), ("hand3_no_ref",),
                                       "seff_spring_f32_state", "seff_spring_f32_api.h",
                                       gains="seff_spring_f32_gains"),
}
"""What is measured; ``SEFF spring`` and the two hand-written steps give the
generated/hand ratios."""
HAND = "hand-written (SEFF spring)"
"""The hand-written SEFF spring step with API 2's checks (``hand_seff_spring.c``)."""
HAND3 = "hand-written, API 3 checks"
"""The hand-written SEFF spring step with API 3's supervision, the generated step's
contract (``hand_seff_spring_api3.c``, on the generated state struct)."""
FUSED_CHECK = ("SEFF spring", "SEFF Voigt", HAND3, HAND)
"""Measured again with -ffp-contract=fast, to show the choice of CONTRACT."""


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


def _build(label: str, work: Path, moving: bool, gen: Path, debug: bool = False,
           contract: str = CONTRACT, bench: Path = HERE,
           cflags: tuple[str, ...] = tuple(CFLAGS)) -> tuple[Path, Path]:
    """The ELF of ``label``'s ``fw_bench.c`` (from the folder ``bench``) and its objects'
    folder."""
    impl = IMPLS[label]
    obj = work / (re.sub(r"\W+", "_", label) + ("_mov" if moving else "_rest")
                  + ("_g" if debug else "") + f"_{contract}")
    obj.mkdir()
    extra = ["-DTUNING_AF=1.0f" if label == "BIC-AF" else "-DTUNING_AF=0.0f",
             f"-DMOVING_REF={int(moving)}"] + (["-g"] if debug else [])
    srcs = [bench / "fw_bench.c", FW / "startup_m4.c", FW / "semihost.c"]
    srcs += [gen / s if "/" not in s else Path(s) for s in impl.sources]
    objs = []
    for src in srcs:
        o = obj / (src.stem + ".o")
        subprocess.run(["arm-none-eabi-gcc", *ARCH, *cflags, f"-ffp-contract={contract}",
                        f"-D{impl.define}", *extra,
                        "-I", str(gen), "-I", str(FW), "-I", str(work), "-I", str(bench),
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


def _measure(elf: Path, funcs: tuple[str, ...], work: Path) -> tuple[float, float]:
    """Instructions and cycles (sea_codegen.codegen.m4cycles on the traced sequence) per
    call of the step's functions."""
    insns = m4cycles.disassemble(elf)
    addrs: list[int] = []
    counted: list[bool] = []
    mine = set(funcs) | set(CALLEES)
    with _trace(elf, work).open() as fh:
        for line in fh:
            m = re.search(r"/([0-9a-f]{8})/", line)
            if m is None or int(m.group(1), 16) not in insns:
                continue
            addrs.append(int(m.group(1), 16))
            counted.append(_ours(line.rsplit(None, 1)[-1], mine))
    c = m4cycles.trace_cycles(addrs, insns, counted)
    return c.instructions / N_CALLS, c.cycles / N_CALLS


def _ours(symbol: str, funcs: set[str] | tuple[str, ...]) -> bool:
    """``symbol`` is one of ``funcs`` or a GCC clone of one (``f.part.0``, ``f.isra.0``,
    ``f.constprop.0``: GCC may split a function into a header and its body)."""
    return symbol in funcs or symbol.split(".", 1)[0] in funcs


def _flash(elf: Path, symbols: tuple[str, ...]) -> int:
    out = subprocess.run(["arm-none-eabi-nm", "-S", str(elf)], capture_output=True, text=True,
                         check=True).stdout
    size = 0
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 4 and _ours(parts[3], symbols):
            size += int(parts[1], 16)
    return size


def call_graph(texts: list[str]) -> tuple[dict[str, int], dict[str, set[str]]]:
    """The stack frame of every function [bytes] and its callees, from GCC's
    ``-fcallgraph-info=su`` files (``.ci``, one per object); a function declared but not
    defined in them (a library's) has no frame."""
    frames: dict[str, int] = {}
    calls: dict[str, set[str]] = {}
    for text in texts:
        for m in re.finditer(r'node: \{ title: "(\w+)" label: "[^"]*?\\n(\d+) bytes', text):
            frames[m.group(1)] = int(m.group(2))
        for m in re.finditer(r'edge: \{ sourcename: "(\w+)" targetname: "(\w+)"', text):
            calls.setdefault(m.group(1), set()).add(m.group(2))
    return frames, calls


def worst_stack(root: str, frames: dict[str, int], calls: dict[str, set[str]]) -> int:
    """The worst-case stack of ``root`` [bytes]: its frame plus the deepest chain of its
    callees' frames. A callee of unknown frame (not compiled with ``-fcallgraph-info``) or
    a cycle in the graph (recursion, unbounded) raises ``ValueError``."""
    def depth(f: str, path: tuple[str, ...]) -> int:
        if f in path:
            raise ValueError(f"recursion through {f}: no stack bound")
        if f not in frames:
            raise ValueError(f"no stack figure for {f} (called from {path[-1]})")
        return frames[f] + max((depth(g, (*path, f)) for g in calls.get(f, ())), default=0)
    return depth(root, ())


def _stack(obj: Path, root: str | None) -> int | None:
    """The worst-case stack of ``root`` in the objects of ``obj`` [bytes] (None: none)."""
    if root is None:
        return None
    frames, calls = call_graph([ci.read_text() for ci in obj.glob("*.ci")])
    return worst_stack(root, frames, calls)


def _state_bytes(work: Path, impl: Impl, gen: Path) -> int:
    if impl.struct is None:
        return 4 * 5  # the old baseline keeps x_pred[5] in the caller
    src = work / "sz.c"
    src.write_text(f'#include "{impl.header}"\nint s = sizeof({impl.struct});\n')
    subprocess.run(["arm-none-eabi-gcc", *ARCH, "-O2", "-I", str(gen), "-I", str(work),
                    "-S", str(src), "-o", str(work / "sz.s")], check=True)
    m = re.search(r"\.word\s+(\d+)", (work / "sz.s").read_text())
    return int(m.group(1)) if m else -1


KINDS = ("constant loads (literal pool)", "loads of the state, y, r, K", "FPU arithmetic",
         "stores", "compares, moves, IT, integer", "branches", "push, pop (saves, return)")
"""The kinds of instruction :func:`sections` also splits the cycles by."""


def _kind(insn: m4cycles.Insn) -> str:
    """The :data:`KINDS` entry of ``insn``."""
    base = insn.base
    if base in ("vldr", "ldr") and "[pc" in insn.operands:
        return KINDS[0]
    if base in ("vldr", "ldr", "ldrb", "ldrh", "ldrd"):
        return KINDS[1]
    if base.startswith("v") and base not in ("vstr", "vcmp", "vcmpe", "vmov", "vmrs",
                                             "vpush", "vpop", "vldmia", "vstmia"):
        return KINDS[2]
    if base in ("str", "strb", "strh", "strd", "vstr", "vstmia", "stm", "stmia"):
        return KINDS[3]
    if base in ("b", "bl", "bx", "cbz", "cbnz", "blx"):
        return KINDS[5]
    if base in ("push", "pop", "vpush", "vpop", "ldm", "ldmia"):
        return KINDS[6]
    return KINDS[4]


def sections(label: str, work: Path, gen: Path = GEN
             ) -> tuple[list[tuple[str, float, float]], list[tuple[str, float, float]]]:
    """Instructions and cycles (the model, each instruction in its traced context) per
    tick of ``label`` (reference moving) per section of its source (the last comment line
    at or above each executed instruction's source line), and per kind of instruction
    (:data:`KINDS`)."""
    elf, _ = _build(label, work, moving=True, gen=gen, debug=True)
    funcs = IMPLS[label].funcs
    insns = m4cycles.disassemble(elf)
    addrs: list[int] = []
    mine: list[bool] = []
    with _trace(elf, work).open() as fh:
        for line in fh:
            m = re.search(r"/([0-9a-f]{8})/", line)
            if m is not None and int(m.group(1), 16) in insns:
                addrs.append(int(m.group(1), 16))
                mine.append(_ours(line.rsplit(None, 1)[-1], funcs))
    pcs: Counter[int] = Counter()
    cyc: Counter[int] = Counter()
    kind_n: Counter[str] = Counter()
    kind_c: Counter[str] = Counter()
    for a, ours, c in zip(addrs, mine, m4cycles.trace_costs(addrs, insns, mine),
                          strict=True):
        if ours:
            pcs[a] += 1
            cyc[a] += c
            kind_n[_kind(insns[a])] += 1
            kind_c[_kind(insns[a])] += c
    kinds = [(k, kind_n[k] / N_CALLS, kind_c[k] / N_CALLS) for k in KINDS if kind_n[k]]
    return _by_section(elf, pcs, cyc), kinds


def _by_section(elf: Path, pcs: Counter[int], cyc: Counter[int]
                ) -> list[tuple[str, float, float]]:
    """:func:`sections`' split by section of the executed instructions ``pcs`` (counts)
    and their cycles ``cyc``, by address."""
    dis = subprocess.run(["arm-none-eabi-objdump", "-d", "-l", "--no-show-raw-insn", str(elf)],
                         capture_output=True, text=True, check=True).stdout
    where: tuple[str, int] | None = None
    per_line: Counter[tuple[str, int]] = Counter()
    cyc_line: Counter[tuple[str, int]] = Counter()
    for ln in dis.splitlines():
        m = re.match(r"^(/\S+):(\d+)", ln)
        if m:
            where = (m.group(1), int(m.group(2)))
            continue
        m = re.match(r"^\s+([0-9a-f]+):\s", ln)
        if m and where is not None and int(m.group(1), 16) in pcs:
            per_line[where] += pcs[int(m.group(1), 16)]
            cyc_line[where] += cyc[int(m.group(1), 16)]
    out: Counter[str] = Counter()
    out_c: Counter[str] = Counter()
    texts: dict[str, list[str]] = {}
    for (path, lineno), n in per_line.items():
        lines = texts.setdefault(path, Path(path).read_text().splitlines())
        out[_section_of(lines, lineno)] += n
        out_c[_section_of(lines, lineno)] += cyc_line[(path, lineno)]
    order = {name: i for i, name in enumerate(dict.fromkeys(
        _section_of(texts[p], ln) for p, ln in sorted(per_line)))}
    return sorted(((k, v / N_CALLS, out_c[k] / N_CALLS) for k, v in out.items()),
                  key=lambda kv: order[kv[0]])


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


API_STEPS = {"SEFF spring": ("IMPL_SEFF_SPRING", "seff_spring_f32"),
             "SEFF Voigt": ("IMPL_SEFF_VOIGT", "seff_voigt_f32"),
             "BIC": ("IMPL_BIC", "bic_f32")}
"""The steps whose run-time helpers (issue 30) ``fw_api_bench.c`` measures."""
N_API = 16


def api_costs(work: Path, gen: Path = GEN) -> dict[str, dict[str, float]]:
    """Instructions per call of ``_gains`` (with everything it calls: the gain functions,
    the sampled-loop test), ``_blend``, ``_shift``, ``_applied`` and ``_predict`` (with the
    helpers they call) of each step (``fw_api_bench.c``, the
    instructions of the QEMU trace by the function they run in); ``loop test``: what
    ``_gains`` costs more than the same step with the test taken out (the compiler inlines
    it into ``_gains``)."""
    untested = work / "api_untested"
    untested.mkdir()
    for f in gen.glob("*_f32*"):
        text = f.read_text()
        if f.name.endswith("_api.c"):
            prefix = f.name.removesuffix("_api.c")
            text = text.replace(f"if (!{prefix}_loop_stable(g)) {{",
                                f"if (!{prefix}_loop_stable(g) && 0) {{")
        (untested / f.name).write_text(text)
    out = {label: _api_run(work, define, prefix, gen, "") for label, (define, prefix)
           in API_STEPS.items()}
    for label, (define, prefix) in API_STEPS.items():
        out[label]["loop test"] = (out[label]["gains"] - _api_run(
            work, define, prefix, untested, "_untested")["gains"])
    return out


def _api_run(work: Path, define: str, prefix: str, gen: Path, tag: str) -> dict[str, float]:
    """:func:`api_costs` of one step from the folder ``gen``."""
    obj = work / ("api_" + define + tag)
    obj.mkdir()
    base = prefix.removesuffix("_f32")
    srcs = [HERE / "fw_api_bench.c", FW / "startup_m4.c", FW / "semihost.c",
            gen / f"{base}_f32.c", gen / f"{base}_f32_api.c"]
    objs = []
    for src in srcs:
        o = obj / (src.stem + ".o")
        subprocess.run(["arm-none-eabi-gcc", *ARCH, *CFLAGS, f"-D{define}", "-I", str(gen),
                        "-I", str(FW), "-c", str(src), "-o", str(o)], check=True, cwd=obj)
        objs.append(o)
    elf = work / f"api_{define}{tag}.elf"
    subprocess.run(["arm-none-eabi-gcc", *ARCH, "-nostartfiles", "--specs=nano.specs",
                    "-T", str(FW / "mps2_an386.ld"), "-Wl,--gc-sections", "-o", str(elf),
                    *map(str, objs), "-lc", "-lgcc"], check=True)
    counts: Counter[str] = Counter()
    with _trace(elf, work).open() as fh:
        for line in fh:
            counts[line.rsplit(None, 1)[-1]] += 1
    gains = (f"{prefix}_gains", f"{prefix}_gains_eval", f"{prefix}_ref_gains_eval",
             f"{prefix}_loop_stable", f"{prefix}_all_finite")
    # _applied and _predict with the static helpers they call (GCC may inline some)
    applied = (f"{prefix}_applied", f"{prefix}_correct")
    predict = (f"{prefix}_predict", f"{prefix}_time_update", f"{prefix}_count_rejected",
               f"{prefix}_latch", f"{prefix}_history")
    return {"gains": sum(counts[f] for f in gains) / N_API,
            "blend": counts[f"{prefix}_blend"] / N_API,
            "shift": counts[f"{prefix}_shift"] / N_API,
            "applied": sum(counts[f] for f in applied) / N_API,
            "predict": sum(counts[f] for f in predict) / N_API}


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="bench_firmware.py",
        description="Instructions and cycles per step, flash, state and stack of the "
        "float32 steps "
        "(SEFF spring, SEFF Voigt, BIC, BIC-AF) on QEMU's Cortex-M4F (mps2-an386), next to "
        "the old loop baseline and the hand-written SEFF spring step. Needs "
        "arm-none-eabi-gcc and qemu-system-arm; takes about 15 s.",
        epilog="The old baseline and the hand-written step always use the matrices of the "
        "simulation preset (they are written for it); the generated steps come from "
        "--generated, and so do the hand-written step's gains K (seff_spring_f32_gains of "
        "that folder, the K of the generated run): with the reference moving, how often u "
        "meets the limit, hence the hand step's count, follows the folder's design too.")
    parser.add_argument("--generated", metavar="DIR", type=Path, default=GEN,
                        help="the folder written by 'sea-codegen generate' to measure "
                        f"(default: {os.path.relpath(GEN, Path.cwd())}, the committed "
                        "generated/ unless SEA_BENCH_GENERATED says otherwise)")
    parser.add_argument("--api", action="store_true",
                        help="also count the instructions of _gains (with its sampled-loop "
                        "test), _blend, _shift, _applied and _predict (issue 30) per call")
    parser.add_argument("--sensors", metavar="SET", nargs="+", default=[],
                        help="also measure the SEFF steps of the simulation preset with these "
                        "sensor sets (each a comma-separated list, e.g. "
                        "motor_encoder,load_encoder; issue 27), generated into a temporary "
                        "folder")
    parser.add_argument("--sections", action="store_true",
                        help="also split the instructions of the SEFF, BIC and hand steps "
                        "by section of their source")
    return parser


@dataclass
class Row:
    """The figures of one step (per call; the last two per function of the API)."""

    label: str
    instructions: list[float]  # r = 0, r moving
    cycles: list[float]
    flash: int
    state: int
    stack_step: int | None
    stack_gains: int | None


def _measure_impl(label: str, work: Path, gen: Path, contract: str) -> Row:
    impl = IMPLS[label]
    instr, cyc = [], []
    for moving in (False, True) if impl.reference else (False,):
        elf, obj = _build(label, work, moving, gen, contract=contract)
        n, c = _measure(elf, impl.funcs, work)
        instr.append(n)
        cyc.append(c)
    return Row(label, instr, cyc, _flash(elf, impl.funcs + impl.data),
               _state_bytes(work, impl, gen), _stack(obj, impl.funcs[0]),
               _stack(obj, impl.gains))


SHORT = {"motor_encoder": "ME", "load_accel": "LA", "load_encoder": "LE",
         "spring_torque": "ST"}
"""The sensors' short names (docs/sensors.md)."""


def sensor_set_rows(work: Path, sensors: SensorSet, params: SeaParams | None = None,
                    laws: tuple[str, ...] = ("SEFF spring", "SEFF Voigt")) -> list[Row]:
    """The SEFF steps (``laws``) of the actuator ``params`` (default: the simulation
    preset) with the sensor set ``sensors`` (issue 27), generated into ``work`` (a new
    folder) and measured as the others: rows ``SEFF spring (ME+LE)``, ... (``fw_bench.c``
    gives each reading near its prediction, so that every tick passes the gate). The
    count does not depend on the tuning (the gains are run-time inputs)."""
    from dataclasses import replace

    from sea_codegen.codegen.emit import step_designs, write_generated
    from sea_codegen.design import Design, NoiseSpec

    gen = work / "generated"
    design = Design(SeaParams.preset("simulation") if params is None else params,
                    estimator=NoiseSpec(sensors=sensors))
    write_generated(gen, step_designs(design))
    tag = "+".join(SHORT[n] for n in sensors.names)
    return [replace(_measure_impl(label, work, gen, CONTRACT), label=f"{label} ({tag})")
            for label in laws]


def _print_rows(rows: list[Row]) -> None:
    def two(v: list[float]) -> str:
        return f"{v[0]:8.1f} {v[1]:8.1f}" if len(v) > 1 else f"{v[0]:8.1f} {'-':>8s}"

    def opt(v: int | None) -> str:
        return f"{'-':>6s}" if v is None else f"{v:6d}"
    print(f"{'':28s} {'instructions':>17s} {'cycles (model)':>17s} {'flash':>6s} "
          f"{'state':>6s} {'stack [B]':>13s}")
    print(f"{'step':28s} {'r=0':>8s} {'moving':>8s} {'r=0':>8s} {'moving':>8s} {'[B]':>6s} "
          f"{'[B]':>6s} {'step':>6s} {'gains':>6s}")
    for r in rows:
        print(f"{r.label:28s} {two(r.instructions)} {two(r.cycles)} {r.flash:6d} "
              f"{r.state:6d} {opt(r.stack_step)} {opt(r.stack_gains)}")


SIDE_BY_SIDE = (("SEFF spring", "generated (API 3)"),
                (HAND3, "hand-written, API 3's checks"),
                (HAND, "hand-written, API 2's checks"))
"""The SEFF spring rows printed side by side, with their names there."""


def _print_side_by_side(by: dict[str, Row]) -> None:
    """The generated SEFF spring step next to the two hand-written ones (instructions and
    cycles, r = 0 and moving), and the generated / hand-written ratios."""
    print("\nSEFF spring side by side, per call: instructions and cycles (model), "
          "r = 0 / r moving")
    for label, name in SIDE_BY_SIDE:
        r = by[label]
        print(f"  {name:30s} {r.instructions[0]:6.1f} / {r.instructions[1]:6.1f} "
              f"instructions  {r.cycles[0]:6.1f} / {r.cycles[1]:6.1f} cycles  "
              f"{r.flash:5d} B flash")
    g = by["SEFF spring"]
    for label, name in SIDE_BY_SIDE[1:]:
        h = by[label]
        print(f"generated / {name}: {g.cycles[0] / h.cycles[0]:.2f} cycles (r = 0), "
              f"{g.cycles[1] / h.cycles[1]:.2f} (r moving), "
              f"{g.instructions[0] / h.instructions[0]:.2f} instructions (r = 0), "
              f"{g.flash / h.flash:.2f} flash")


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
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        (work / "baseline_matrices.h").write_text(_matrices_header(design, "float"))
        rows = [_measure_impl(label, work, gen, CONTRACT) for label in IMPLS]
        fused = [_measure_impl(label, work, gen, "fast") for label in FUSED_CHECK]
        split = [(label, sections(label, work, gen)) for label in
                 ("SEFF spring", "SEFF Voigt", "BIC", HAND3, HAND)] if args.sections else []
        api = api_costs(work, gen) if args.api else {}
        for i, text in enumerate(args.sensors):
            (work / f"set{i}").mkdir()
            rows += sensor_set_rows(work / f"set{i}", SensorSet.parse(text))
    print(f"generated steps from {gen}")
    print(f"Cortex-M4F (QEMU mps2-an386), float32, -O2 -ffp-contract={CONTRACT}, per call; "
          f"cycles: the TRM timing model (sea_codegen.codegen.m4cycles, zero wait states, "
          f"taken branch 1 + {m4cycles.REFILL})\n")
    _print_rows(rows)
    print("\nthe same with -ffp-contract=fast (VFMA: 3 cycles for a multiply and an add)")
    _print_rows(fused)
    by = {r.label: r for r in rows}
    _print_side_by_side(by)
    for label, goal in GOALS.items():
        r = by[label]
        ok = max(r.cycles) <= goal
        print(f"goal {label} <= {goal} cycles: {'met' if ok else 'missed'} "
              f"({max(r.cycles):.0f}); <= {FLASH_GOAL} B flash: "
              f"{'met' if r.flash <= FLASH_GOAL else 'missed'} ({r.flash} B)")
    if api:
        print("\nAPI functions (issue 30), instructions per call (the loop test: what _gains "
              "costs more than without it)")
        print(f"{'step':14s} {'_gains':>8s} {'of it the loop test':>20s} {'_blend':>8s} "
              f"{'_shift':>8s} {'_applied':>9s} {'_predict':>9s}")
        for label, c in api.items():
            print(f"{label:14s} {c['gains']:8.1f} {c['loop test']:20.1f} {c['blend']:8.1f} "
                  f"{c['shift']:8.1f} {c['applied']:9.1f} {c['predict']:9.1f}")
    for label, (parts, kinds) in split:
        for title, rows_ in (("section", parts), ("kind of instruction", kinds)):
            print(f"\n{label}: per tick by {title} (r moving)")
            print(f"  {'':48s} {'instr.':>6s} {'cycles':>8s}")
            for name, n, cy in rows_:
                print(f"  {name:48s} {n:6.1f} {cy:8.1f}")
            print(f"  {'total':48s} {sum(p[1] for p in rows_):6.1f} "
                  f"{sum(p[2] for p in rows_):8.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
