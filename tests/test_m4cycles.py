"""The Cortex-M4F timing model (sea_codegen.codegen.m4cycles) on small known sequences: the
examples the Technical Reference Manual gives for load/store pipelining, the FPU's
timings, branches taken or not, and the disassembly of real object code (assembled by
arm-none-eabi-as and read back with objdump)."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

from sea_codegen.codegen import m4cycles
from sea_codegen.codegen.m4cycles import Insn, sequence_cycles
from sea_codegen.errors import ConversionError


def seq(*lines: str) -> list[Insn]:
    """Instructions laid one after the other (4 bytes each), ``"mnemonic operands"``."""
    out = []
    for i, line in enumerate(lines):
        mnemonic, _, operands = line.partition(" ")
        out.append(Insn(0x100 + 4 * i, 4, mnemonic, operands.strip()))
    return out


def cycles(*lines: str) -> int:
    return sequence_cycles(seq(*lines), taken=[False] * len(lines)).cycles


@pytest.mark.parametrize(("lines", "expected"), [
    # the TRM's examples of pipelined loads and stores
    (("ldr r0, [r1]", "ldr r1, [r2]"), 3),
    (("ldr r0, [r1, r2]", "str r0, [r3, #20]"), 3),
    (("ldr r0, [r1, r2]", "str r1, [r3, r2]"), 3),
    (("ldr r0, [r1, r5]", "ldr r1, [r2]", "ldr r2, [r3, #4]"), 4),
    # a load whose address the load before produced is not pipelined
    (("ldr r1, [r2]", "ldr r5, [r1]"), 4),
    # an address computed just before: no forwarding path
    (("add r1, r2, r3", "ldr r0, [r1]"), 4),
    (("add r4, r2, r3", "ldr r0, [r1]"), 3),
    # nothing is pipelined behind a store
    (("str r0, [r1, #4]", "ldr r2, [r3]"), 3),
    (("vldr s0, [r0]", "vldr s1, [r0, #4]", "vldr s2, [pc, #8]"), 4),
    (("vstr s0, [r0]", "vstr s1, [r0, #4]"), 4),
    (("vldr d0, [r0]",), 3),
    (("vldmia r0, {s0-s4}",), 6),
    (("vpush {d8-d9}",), 5),
    (("push {r4, r5, lr}",), 4),
    # FPU: one cycle, one more when the next instruction reads the result
    (("vmul.f32 s0, s1, s2", "vadd.f32 s3, s4, s5"), 2),
    (("vmul.f32 s0, s1, s2", "vadd.f32 s3, s0, s5"), 3),
    (("vadd.f32 s0, s1, s2", "vstr s0, [r0]"), 4),
    (("vfma.f32 s0, s1, s2",), 3),
    (("vmla.f32 s0, s1, s2", "vmla.f32 s0, s3, s4"), 7),
    (("vdiv.f32 s0, s1, s2",), 14),
    (("vcmpe.f32 s0, s1", "vmrs APSR_nzcv, fpscr", "ite pl", "vmovpl.f32 s2, s0",
      "vmovmi.f32 s2, s1"), 5),
    (("vmov s0, r0",), 1),
    (("vmov s0, s1, r0, r1",), 2),
    (("movs r0, #1", "cmp r0, #0", "beq.w 200"), 3),
])
def test_known_sequences(lines: tuple[str, ...], expected: int) -> None:
    assert cycles(*lines) == expected


def test_a_taken_branch_pays_the_refill() -> None:
    s = seq("cmp r0, #0", "beq.n 200", "bx lr")
    assert sequence_cycles(s, taken=[False, False, True]).cycles == 3 + m4cycles.REFILL
    assert sequence_cycles(s, taken=[False, True, True]).cycles == 3 + 2 * m4cycles.REFILL
    # by default a branch is taken when the next address is not the one after it
    jump = [Insn(0x100, 2, "cmp", "r0, #0"), Insn(0x102, 2, "beq.n", "110"),
            Insn(0x110, 2, "bx", "lr")]
    assert sequence_cycles(jump).cycles == 3 + 2 * m4cycles.REFILL
    assert sequence_cycles([Insn(0x100, 2, "pop", "{r4, pc}")]).cycles == 3 + m4cycles.REFILL


def test_the_stalls_and_the_memory_share_are_reported() -> None:
    c = sequence_cycles(seq("vldr s0, [r0]", "vldr s1, [r0, #4]", "vmul.f32 s2, s0, s1",
                            "vadd.f32 s3, s2, s0"), taken=[False] * 4)
    assert (c.cycles, c.instructions, c.stalls, c.loads) == (6, 4, 1, 3)
    assert c.by_base == {"vldr": 3, "vmul": 1, "vadd": 2}


@pytest.mark.parametrize(("mnemonic", "base"), [
    ("beq.w", "b"), ("bls.n", "b"), ("ble", "b"), ("bl", "bl"), ("bics", "bic"),
    ("vmovpl.f32", "vmov"), ("movs", "mov"), ("movhi", "mov"), ("ite", "it"),
    ("vcmpe.f32", "vcmpe"), ("vsubmi.f32", "vsub"), ("lsls", "lsl"), ("cbz", "cbz"),
])
def test_mnemonics_are_read(mnemonic: str, base: str) -> None:
    assert Insn(0, 2, mnemonic).base == base


def test_an_unknown_instruction_is_refused() -> None:
    with pytest.raises(ConversionError, match="does not know 'sdiv r0, r1, r2'"):
        cycles("sdiv r0, r1, r2")


@pytest.mark.skipif(shutil.which("arm-none-eabi-as") is None
                    or shutil.which("arm-none-eabi-objdump") is None,
                    reason="needs arm-none-eabi-as and objdump (firmware/install-toolchain.sh)")
def test_object_code_is_read_back(tmp_path: Path) -> None:
    """Assembled Thumb-2 read back through objdump: sizes, operands, the literal pool
    left out; the same cycles as the sequence written by hand."""
    (tmp_path / "a.s").write_text(
        ".syntax unified\n.thumb\n.fpu fpv4-sp-d16\n.text\n"
        "f:\n cmp r0, #0\n vldr s0, [r0]\n vldr s1, [r0, #4]\n vmul.f32 s2, s0, s1\n"
        " vadd.f32 s3, s2, s0\n vfma.f32 s3, s0, s1\n vstr s3, [r1]\n bx lr\n"
        ".word 0x12345678\n")
    subprocess.run(["arm-none-eabi-as", "-mcpu=cortex-m4", str(tmp_path / "a.s"), "-o",
                    str(tmp_path / "a.o")], check=True)
    insns = m4cycles.disassemble(tmp_path / "a.o")
    order = sorted(insns)
    assert [insns[a].base for a in order] == [
        "cmp", "vldr", "vldr", "vmul", "vadd", "vfma", "vstr", "bx"]
    assert insns[order[0]].size == 2 and insns[order[1]].size == 4
    c = m4cycles.trace_cycles(order, insns, [True] * len(order))
    # cmp 1, vldr 2 + 1, vmul 1, vadd 1 + 1 stall, vfma 3 + 1 (its addend), vstr 2 + 1,
    # bx 1 + REFILL
    assert c.cycles == 15 + m4cycles.REFILL and c.stalls == 3


def test_the_cost_of_each_traced_instruction_sums_to_the_total() -> None:
    """trace_costs: each counted instruction's cycles in its context (the stall of a
    result read next, a pipelined load, a taken branch), 0 for one not counted; their sum
    is trace_cycles' total."""
    s = seq("vldr s0, [r0]", "vldr s1, [r0, #4]", "vmul.f32 s2, s0, s1",
            "vadd.f32 s3, s2, s0", "bx lr")
    insns = {i.address: i for i in s}
    addrs = [i.address for i in s] + [0x100]  # the branch taken back to the start
    counted = [True, True, True, True, True, False]
    costs = m4cycles.trace_costs(addrs, insns, counted)
    assert costs == [2, 1, 1, 2, 1 + m4cycles.REFILL, 0]
    assert sum(costs) == m4cycles.trace_cycles(addrs, insns, counted).cycles
