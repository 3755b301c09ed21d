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
