"""``benchmarks/bench_simulate.py`` runs (a benchmark is not a timed test, but a broken one
measures nothing): the fast C path and the converting one give the same run bit for bit,
and every part of a tick is timed."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parent.parent / "benchmarks" / "bench_simulate.py"


def test_the_benchmark_runs_and_its_c_paths_agree(monkeypatch: pytest.MonkeyPatch,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    spec = importlib.util.spec_from_file_location("bench_simulate", BENCH)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    monkeypatch.setattr(sys, "argv", ["bench_simulate.py", "--repeat", "1"])
    assert mod.main() == 0
    out = capsys.readouterr().out
    assert "C paths bit-identical: True" in out
    for part in ("controller call", "plant update", "encoder quantisation", "rest of the loop"):
        assert part in out
