"""``benchmarks/bench_simulate.py`` runs (a benchmark is not a timed test, but a broken one
measures nothing): the fast C path and the converting one give the same run bit for bit,
and every part of a tick is timed."""

from __future__ import annotations

import sys

import pytest

from tests._bench import load_bench


def test_the_benchmark_runs_and_its_c_paths_agree(monkeypatch: pytest.MonkeyPatch,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    mod = load_bench("bench_simulate")
    monkeypatch.setattr(sys, "argv", ["bench_simulate.py", "--repeat", "1"])
    assert mod.main() == 0
    out = capsys.readouterr().out
    assert "C paths bit-identical: True" in out
    for part in ("controller call", "plant update", "encoder quantisation", "rest of the loop"):
        assert part in out
