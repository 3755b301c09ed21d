"""``benchmarks/bench_firmware.py``'s command line: ``--help`` prints the options and
measures nothing; ``--generated`` refuses a folder without the generated steps before it
builds anything; and the hand-written steps' figures of docs/embedding.md are what it
measures in QEMU (the generated steps' measurement is not a test: their figures move
with the generated C)."""

from __future__ import annotations

from pathlib import Path
from types import ModuleType

import pytest

from sea_codegen.codegen import emulator
from tests._bench import load_bench

BENCH = Path(__file__).resolve().parent.parent / "benchmarks" / "bench_firmware.py"


def _bench() -> ModuleType:
    return load_bench("bench_firmware")


def test_help_prints_the_options_and_runs_nothing(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        _bench().main(["--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert "--generated DIR" in out and "--sections" in out and "--sensors SET" in out
    assert "instr r=0" not in out


def test_a_folder_without_the_generated_steps_is_refused(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        _bench().main(["--generated", str(tmp_path)])
    assert exc.value.code == 2
    assert "has no bic_f32.c" in capsys.readouterr().err


def test_the_hand_step_takes_its_gains_from_the_folder_measured(
        capsys: pytest.CaptureFixture[str]) -> None:
    """The hand-written step links the --generated folder's SEFF spring API (its K), so its
    moving-reference count follows that design; --help and docs/embedding.md say so
    (issue 24: they said only the generated rows change)."""
    bench = _bench()
    hand = bench.IMPLS[bench.HAND]
    assert set(bench.SPRING) <= set(hand.sources)
    fw = (BENCH.parent / "fw_bench.c").read_text(encoding="utf-8")
    assert "seff_spring_f32_gains(tuning, K)" in fw.split("IMPL_HAND", 2)[2]
    with pytest.raises(SystemExit):
        bench.main(["--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "so do the hand-written step's gains K" in text
    docs = (BENCH.parent.parent / "docs" / "embedding.md").read_text(encoding="utf-8")
    assert "Only the generated rows change" not in docs
    assert "takes its gains K from the\nfolder's `seff_spring_f32_gains`" in docs


CI = '''graph: { title: "a.c"
node: { title: "step" label: "step\\na.c:1:5\\n8 bytes (static)" }
node: { title: "gains" label: "gains\\na.c:9:5\\n72 bytes (static)" }
node: { title: "ok" label: "ok\\na.c:5:5\\n16 bytes (static)" }
node: { title: "eval" label: "eval\\na.h:2:5" shape : ellipse }
edge: { sourcename: "gains" targetname: "eval" label: "a.c:12:5" }
edge: { sourcename: "gains" targetname: "ok" label: "a.c:11:5" }
}
'''
CI_EVAL = '''graph: { title: "b.c"
node: { title: "eval" label: "eval\\nb.c:3:5\\n24 bytes (static)" }
node: { title: "f0" label: "f0\\nb.c:1:12\\n40 bytes (static)" }
edge: { sourcename: "eval" targetname: "f0" label: "b.c:4:3" }
}
'''


def test_the_worst_stack_is_the_deepest_chain_of_frames() -> None:
    bench = _bench()
    frames, calls = bench.call_graph([CI, CI_EVAL])
    assert frames == {"step": 8, "gains": 72, "ok": 16, "eval": 24, "f0": 40}
    assert bench.worst_stack("step", frames, calls) == 8
    assert bench.worst_stack("gains", frames, calls) == 72 + 24 + 40  # not the 16 of ok
    with pytest.raises(ValueError, match="no stack figure for eval"):
        bench.worst_stack("gains", *bench.call_graph([CI]))
    frames["f0"], calls["f0"] = 4, {"gains"}
    with pytest.raises(ValueError, match="recursion through gains"):
        bench.worst_stack("gains", frames, calls)


@pytest.mark.parametrize(("mnemonic", "operands", "kind"), [
    ("vldr", "s1, [pc, #940]", 0), ("ldr", "r5, [pc, #176]", 0), ("vldr", "s9, [r5]", 1),
    ("ldrd", "r6, r2, [sp, #24]", 1), ("vmul.f32", "s1, s12, s1", 2),
    ("vabs.f32", "s17, s5", 2), ("vstr", "s6, [r2]", 3), ("str", "r0, [r4, #28]", 3),
    ("vcmpe.f32", "s0, #0.0", 4), ("vmrs", "APSR_nzcv, fpscr", 4), ("ite", "pl", 4),
    ("vmovpl.f32", "s11, s9", 4), ("beq.w", "36a", 5), ("cbz", "r2, 2fc", 5),
    ("vpush", "{d8}", 6), ("pop", "{r4, r5, r6, pc}", 6),
])
def test_the_kinds_of_instruction(mnemonic: str, operands: str, kind: int) -> None:
    """--sections' split of the cycles by kind: a literal-pool load is a constant's, a load
    from a register the state's or an input's."""
    bench = _bench()
    insn = bench.m4cycles.Insn(0, 4, mnemonic, operands)
    assert bench._kind(insn) == bench.KINDS[kind]


DOCS = BENCH.parent.parent / "docs" / "embedding.md"


def _docs_row(start: str) -> list[str]:
    """The cells after the first of the docs' table row that starts with ``start``."""
    rows = [ln for ln in DOCS.read_text(encoding="utf-8").splitlines() if ln.startswith(start)]
    assert len(rows) == 1, start
    return [c.strip() for c in rows[0].strip("|").split("|")][1:]


@pytest.mark.embedded
def test_the_docs_hand_written_figures_are_the_benchs(tmp_path: Path) -> None:
    """docs/embedding.md "Cost per tick": the two hand-written SEFF spring steps' rows of
    the main table (instructions, cycles, r = 0 and moving, flash, state, stack), of the
    side-by-side table and of the -ffp-contract=fast table are what bench_firmware
    measures (the generated rows move with the generated step and are not checked
    here)."""
    if not emulator.toolchain_available():
        pytest.fail("arm-none-eabi-gcc / qemu-system-arm missing: `make toolchain`")
    bench = _bench()
    design = bench.design_step(bench.SeaParams.preset("simulation"), "seff-spring")
    (tmp_path / "baseline_matrices.h").write_text(bench._matrices_header(design, "float"))
    rows = {label: bench._measure_impl(label, tmp_path, bench.GEN, bench.CONTRACT)
            for label in (bench.HAND, bench.HAND3)}
    main = {bench.HAND: "| hand-written step (SEFF spring, `benchmarks/hand_seff_spring.c`",
            bench.HAND3: "| hand-written step with API 3's checks (SEFF spring,"}
    side = {bench.HAND: "| hand-written, API 2's checks (`benchmarks/hand_seff_spring.c`)",
            bench.HAND3: "| hand-written, API 3's checks (`benchmarks/hand_seff_spring_api3.c`)"}
    fused = {bench.HAND: "| hand-written step, API 2's checks |",
             bench.HAND3: "| hand-written step, API 3's checks |"}
    for label, r in rows.items():
        measured = [*(f"{v:.0f}" for v in r.instructions), *(f"{v:.0f}" for v in r.cycles),
                    str(r.flash), str(r.state), str(r.stack_step)]
        assert _docs_row(main[label])[:7] == measured, label
        assert _docs_row(side[label]) == [measured[0], measured[2], measured[4], measured[6]]
        f = bench._measure_impl(label, tmp_path, bench.GEN, "fast")
        assert [f.instructions[1], f.cycles[1]] == [f.instructions[0], f.cycles[0]]
        assert _docs_row(fused[label]) == [f"{f.instructions[0]:.0f}", f"{f.cycles[0]:.0f}",
                                           str(f.flash)], label
