"""A cycle estimate of executed Cortex-M4F code from the Technical Reference Manual's timings.

QEMU counts instructions, not cycles (``benchmarks/bench_firmware.py`` counts them from its
execution trace). This module weights each executed instruction by the timings of the
Arm Cortex-M4 Processor Technical Reference Manual, r0p1 (ARM 100166_0001_00_en): Table 3-1
(processor instructions), the load/store pipelining rules below it, and the FPU's Table 7-1
with its notes. It is applied to the traced instruction sequence (:func:`trace_cycles`):
the addresses executed, in order, each looked up in the disassembly (:func:`disassemble`),
so branches are costed as taken or not as they were.

The model (:func:`cost`, one instruction given the one before and whether it branched):

* integer data processing, ``MUL``/``MLA``, ``IT``, FPU add/subtract/multiply/negate/abs/
  compare/convert/moves and ``VMRS``: 1 cycle; a write to ``pc``: 1 + P;
* a single load (``LDR*``, ``VLDR`` of an ``s`` register): 2 cycles, 1 when it directly
  follows a single load whose result is not its address ("neighbouring load and store
  single instructions can pipeline"; "LDR R0,[R1]; LDR R1,[R2] - normally three cycles");
  ``VLDR`` of a ``d`` register 3;
* a single store: ``STR Rx,[Ry,#imm]`` 1 ("always one cycle"); other stores (register
  offset, ``VSTR``) 2, 1 behind a single load; nothing is pipelined behind a store;
* a load or store whose address register the instruction just before (integer data
  processing) wrote: 1 more ("no forwarding path");
* ``LDM``/``STM``/``PUSH``/``POP``/``VLDM``/``VSTM``/``VPUSH``/``VPOP``: 1 + N (N words),
  ``POP`` with ``pc`` 1 + N + P; ``LDRD``/``STRD`` 3;
* ``VMLA``/``VMLS``/``VNMLA``/``VNMLS`` and the fused ``VFMA``/``VFMS``/``VFNMA``/``VFNMS``: 3;
  ``VDIV``/``VSQRT``: 14;
* an FPU arithmetic result (add, subtract, multiply, multiply-accumulate, divide, square
  root, convert) read by the very next instruction: 1 more (the note below Table 7-1:
  such instructions "take one cycle longer if their result is consumed by the following
  instruction"), counted apart as a stall;
* branches (``B``, ``BL``, ``BX``, ``CBZ``/``CBNZ``): 1 if not taken, 1 + P if taken, with
  the pipeline refill P = :data:`REFILL` (the TRM gives 1 to 3, by the target's alignment
  and width and whether the address was speculated early).

Left out, so that the figure is for an ideal memory system and may be low by these: wait
states (zero-wait-state memory, the TRM's assumption; flash at a high clock has more),
contention of ``LDR``/``VLDR [pc, #imm]`` literal loads with instruction fetch (the TRM:
"might add a cycle"), a full write buffer behind stores, the folding of ``IT`` onto a
16-bit instruction before it (which makes it 0 cycles: the model counts 1), a MAC that
reads the previous result only as its addend (stalled like any other consumer: an upper
bound for chained MACs),
integer work overlapped with ``VDIV``/``VSQRT``, the exception entry and return around an
interrupt handler (12 cycles each way and the FPU's lazy stacking) and the call into the
function (its ``BL`` is the caller's). An instruction the model does not know raises
:class:`~sea_codegen.errors.ConversionError` instead of guessing.
"""

from __future__ import annotations

import re
import subprocess
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from sea_codegen.errors import ConversionError

REFILL = 2
"""The pipeline refill P of a taken branch [cycles] (the TRM: 1 to 3)."""

_COND = "eq|ne|cs|hs|cc|lo|mi|pl|vs|vc|hi|ls|ge|lt|gt|le|al"
_INT_ALU = frozenset(
    "mov mvn movw movt add adc sub sbc rsb and orr orn eor bic cmp cmn tst teq lsl lsr asr "
    "ror rrx mul mla mls smull umull smlal umlal smul smla ubfx sbfx bfi bfc clz "
    "rbit rev rev16 revsh uxtb uxth sxtb sxth uxtab uxtah sxtab sxtah adr nop ssat usat sel "
    "qadd qsub".split())
_FP_ARITH = frozenset("vadd vsub vmul vnmul vcvt vcvtr vcvtb vcvtt".split())
_FP_MAC = frozenset("vmla vmls vnmla vnmls vfma vfms vfnma vfnms".split())
_FP_ONE = frozenset("vabs vneg vcmp vcmpe vmov vmrs vmsr".split())
_LOADS = frozenset("ldr ldrb ldrh ldrsb ldrsh ldrex vldr".split())
_STORES = frozenset("str strb strh strex vstr".split())
_MULTI = frozenset("ldm ldmia ldmdb stm stmia stmdb push pop vldmia vldmdb vstmia vstmdb "
                   "vpush vpop".split())
_BRANCH = frozenset("b bl blx bx cbz cbnz".split())
_BASES = sorted(_INT_ALU | _FP_ARITH | _FP_MAC | _FP_ONE | _LOADS | _STORES | _MULTI
                | {"ldrd", "strd", "it", "vdiv", "vsqrt"}, key=len, reverse=True)
_BASE = re.compile(rf"^({'|'.join(_BASES)})s?({_COND})?$")
_IT = re.compile(r"^it[te]{0,3}$")
_BRANCH_RE = re.compile(rf"^(bl|blx|bx|cbz|cbnz|b)({_COND})?$")
_REG = re.compile(r"\b([rs]\d+|d\d+|ip|lr|sp|pc|fp|sl|sb)\b")
_ALIASES = {"ip": "r12", "lr": "r14", "sp": "r13", "pc": "r15", "fp": "r11", "sl": "r10",
            "sb": "r9"}


@dataclass(frozen=True)
class Insn:
    """One disassembled Thumb-2 instruction.

    Attributes
    ----------
    address : int
        Its address.
    size : int
        Its length [bytes] (2 or 4).
    mnemonic : str
        As ``objdump`` prints it, lower case (``vldr``, ``vfma.f32``, ``beq.w``, ``vmovpl.f32``).
    operands : str
        Its operands as printed (without the trailing ``@`` comment).
    """

    address: int
    size: int
    mnemonic: str
    operands: str = ""

    @property
    def base(self) -> str:
        """The operation, without condition, flag-setting ``s``, width or type suffix
        (``beq.w`` -> ``b``, ``vmovpl.f32`` -> ``vmov``, ``movs`` -> ``mov``, ``ite`` ->
        ``it``)."""
        head = self.mnemonic.split(".")[0]
        if _IT.match(head):
            return "it"
        mb = _BRANCH_RE.match(head)
        if mb and head not in ("bic", "bics", "bfi", "bfc"):
            return mb.group(1)
        m = _BASE.match(head)
        if m is None:
            raise ConversionError(f"the Cortex-M4 timing model does not know "
                                  f"'{self.mnemonic} {self.operands}' at 0x{self.address:x}")
        return m.group(1)

    def registers(self) -> list[str]:
        """The registers named in the operands, in order (``ip`` as ``r12``, ...; ``d<k>``
        as the two ``s`` registers it holds)."""
        out: list[str] = []
        for r in _REG.findall(self.operands):
            r = _ALIASES.get(r, r)
            if r.startswith("d"):
                k = int(r[1:])
                out += [f"s{2 * k}", f"s{2 * k + 1}"]
            else:
                out.append(r)
        return out

    def written(self) -> list[str]:
        """The registers it writes (the first operand of a data-processing or load
        instruction; none for compares, stores and branches)."""
        base = self.base
        if base in ("cmp", "cmn", "tst", "teq", "vcmp", "vcmpe", "it") or base in _STORES \
                or base in _BRANCH or base in _MULTI or base in ("strd", "vmsr"):
            return []
        regs = self.registers()
        if base == "vmrs":
            return [] if "APSR" in self.operands else regs[:1]
        return regs[:1] if base != "ldrd" else regs[:2]

    def address_registers(self) -> list[str]:
        """For a load or store: the registers of its address (inside the brackets)."""
        inside = re.search(r"\[([^\]]*)\]", self.operands)
        if inside is None:
            return []
        return [_ALIASES.get(r, r) for r in _REG.findall(inside.group(1))]

    def words(self) -> int:
        """The number of 32-bit words a load/store-multiple or push/pop moves."""
        inside = re.search(r"\{([^}]*)\}", self.operands)
        if inside is None:
            return 1
        n = 0
        for part in inside.group(1).split(","):
            ends = [int(x[1:]) if x[1:].isdigit() else 0 for x in part.strip().split("-")]
            width = 2 if part.strip().startswith("d") else 1
            n += width * (ends[-1] - ends[0] + 1)
        return n


@dataclass(frozen=True)
class Cycles:
    """The estimate of one instruction sequence.

    Attributes
    ----------
    cycles : int
        Total [cycles].
    instructions : int
        Instructions executed.
    stalls : int
        Of the cycles, those of FPU results read by the next instruction [cycles].
    loads : int
        Of the cycles, those of loads and stores, single and multiple [cycles].
    by_base : Mapping[str, int]
        Cycles per operation (``vldr``, ``vmul``, ``b``, ...) [cycles].
    """

    cycles: int
    instructions: int
    stalls: int
    loads: int
    by_base: Mapping[str, int]


def _reads(insn: Insn) -> list[str]:
    """The registers ``insn`` reads: all it names, less its destination (a store, a
    compare and a multiply-accumulate, whose destination is its addend, read all)."""
    regs = insn.registers()
    if insn.base in _STORES or insn.base in _FP_MAC or not insn.written():
        return regs
    return regs[1:]


def _is_single_load(insn: Insn | None) -> bool:
    return insn is not None and insn.base in _LOADS


def _memory_cost(insn: Insn, prev: Insn | None) -> int:
    """A single load or store (the TRM's pipelining rules, the module's docstring)."""
    base = insn.base
    double = any(r.startswith("d") for r in _REG.findall(insn.operands.split(",")[0]))
    if base in _LOADS and "pc" in insn.operands.split(",")[0]:
        return 2 + REFILL  # LDR pc, [...]
    if double:
        return 3
    addr = insn.address_registers()
    after_load = _is_single_load(prev) and not (set(prev.written()) & set(addr)) \
        if prev is not None else False
    if base in _STORES and base != "vstr" and not re.search(r",\s*[rl]", insn.operands
                                                            .split("[", 1)[-1]):
        n = 1  # STR Rx, [Ry, #imm]: always one cycle
    else:
        n = 1 if after_load else 2
    if prev is not None and prev.base in _INT_ALU and set(prev.written()) & set(addr):
        n += 1  # address from the instruction just before: no forwarding path
    return n


def cost(insn: Insn, prev: Insn | None, taken: bool) -> tuple[int, int]:
    """The cycles of ``insn`` after ``prev`` (None: unknown), ``taken`` if the next
    instruction executed is not the one after it; returns ``(cycles, of which stall)``
    [cycles] (the rules in the module's docstring)."""
    base = insn.base
    stall = 0
    if prev is not None and (prev.base in _FP_ARITH or prev.base in _FP_MAC
                             or prev.base in ("vdiv", "vsqrt")):
        if set(prev.written()) & set(_reads(insn)):
            stall = 1
    if base in _BRANCH:
        return (1 + REFILL if taken else 1), stall
    if base in _LOADS or base in _STORES:
        return _memory_cost(insn, prev) + stall, stall
    if base in _MULTI:
        n = 1 + insn.words()
        if base == "pop" and "pc" in insn.operands:
            n += REFILL
        return n + stall, stall
    if base in ("ldrd", "strd"):
        return 3 + stall, stall
    if base in _FP_MAC:
        return 3 + stall, stall
    if base in ("vdiv", "vsqrt"):
        return 14 + stall, stall
    n = 1
    if base == "vmov" and len(insn.registers()) == 4:
        n = 2  # two core registers to/from two single registers
    if base in _INT_ALU and insn.written() == ["r15"]:
        n += REFILL
    return n + stall, stall


def disassemble(elf: Path, objdump: str = "arm-none-eabi-objdump") -> dict[int, Insn]:
    """Every instruction of ``elf``'s code, by address (``objdump -d``)."""
    out = subprocess.run([objdump, "-d", str(elf)], capture_output=True, text=True,
                         check=True).stdout
    return parse_objdump(out)


_LINE = re.compile(r"^\s*([0-9a-f]+):\s+((?:[0-9a-f]{4}\s)+)\s*(\S+)\s*(.*)$")


def parse_objdump(text: str) -> dict[int, Insn]:
    """The instructions of ``objdump -d`` output (with the raw bytes: their sizes), by
    address; data words (``.word``) are left out."""
    insns: dict[int, Insn] = {}
    for line in text.splitlines():
        m = _LINE.match(line)
        if m is None or m.group(3).startswith("."):
            continue
        size = 2 * len(m.group(2).split())
        operands = m.group(4).split("@")[0].split(";")[0].strip()
        insns[int(m.group(1), 16)] = Insn(int(m.group(1), 16), size, m.group(3).lower(),
                                          operands)
    return insns


def sequence_cycles(seq: Sequence[Insn], taken: Iterable[bool] | None = None) -> Cycles:
    """The estimate of ``seq`` executed in order; ``taken[i]``: instruction ``i`` branched
    (default: a branch is taken when the next instruction is not at the address after it,
    the last one is taken)."""
    flags = list(taken) if taken is not None else [
        i + 1 >= len(seq) or seq[i + 1].address != seq[i].address + seq[i].size
        for i in range(len(seq))]
    return _sum(seq, flags, [True] * len(seq))


def _sum(seq: Sequence[Insn], taken: Sequence[bool], counted: Sequence[bool]) -> Cycles:
    total = stalls = loads = n = 0
    by_base: dict[str, int] = {}
    for i, insn in enumerate(seq):
        if not counted[i]:
            continue
        c, s = cost(insn, seq[i - 1] if i else None, taken[i])
        total, stalls, n = total + c, stalls + s, n + 1
        base = insn.base
        if base in _LOADS or base in _STORES or base in _MULTI or base in ("ldrd", "strd"):
            loads += c - s
        by_base[base] = by_base.get(base, 0) + c
    return Cycles(total, n, stalls, loads, by_base)


def trace_costs(addresses: Sequence[int], insns: Mapping[int, Insn],
                counted: Sequence[bool]) -> list[int]:
    """The cycles of each executed instruction of ``addresses`` (in order, e.g. a QEMU
    trace) whose ``counted`` flag is set, in its context (the one before, where a branch
    went), 0 for the others [cycles]; their sum is :func:`trace_cycles`' total."""
    seq = [insns[a] for a in addresses]
    return [cost(insn, seq[i - 1] if i else None,
                 i + 1 >= len(seq) or addresses[i + 1] != insn.address + insn.size)[0]
            if counted[i] else 0 for i, insn in enumerate(seq)]


def trace_cycles(addresses: Sequence[int], insns: Mapping[int, Insn],
                 counted: Sequence[bool]) -> Cycles:
    """The estimate of the executed ``addresses`` (in order, e.g. a QEMU trace) whose
    ``counted`` flag is set; the instructions around them give the context (the one
    before, where a branch went)."""
    seq = [insns[a] for a in addresses]
    taken = [i + 1 >= len(seq) or addresses[i + 1] != seq[i].address + seq[i].size
             for i in range(len(seq))]
    return _sum(seq, taken, counted)
