"""``benchmarks/bench_firmware.py``'s command line: ``--help`` prints the options and
measures nothing; ``--generated`` refuses a folder without the generated steps before it
builds anything (the measurement itself, in QEMU, is not a test)."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

import pytest

BENCH = Path(__file__).resolve().parent.parent / "benchmarks" / "bench_firmware.py"


def _bench() -> ModuleType:
    spec = importlib.util.spec_from_file_location("bench_firmware", BENCH)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # its dataclasses look their module up
    spec.loader.exec_module(mod)
    return mod


def test_help_prints_the_options_and_runs_nothing(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        _bench().main(["--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert "--generated DIR" in out and "--sections" in out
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
    hand = bench.IMPLS["hand fused (SEFF spring)"]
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
