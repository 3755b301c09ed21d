"""``benchmarks/bench_hardware.py``: docs/hardware.md's table of what a delay and a force
loop cost in k_des (passive-limit and tune, run as the command line runs them) is what
the script prints."""

from __future__ import annotations

from pathlib import Path
from types import ModuleType

import pytest

from tests._bench import load_bench

ROOT = Path(__file__).resolve().parent.parent
BENCH = ROOT / "benchmarks" / "bench_hardware.py"


@pytest.fixture(scope="module")
def bench() -> ModuleType:
    return load_bench("bench_hardware")


def table(bench: ModuleType) -> str:
    """docs/hardware.md from the script's table on."""
    text = (ROOT / "docs" / "hardware.md").read_text(encoding="utf-8")
    assert bench.HEADER in text
    return text[text.index(bench.HEADER):]


def documented(bench: ModuleType, name: str) -> list[str]:
    """The cells of the script's table's row of bench ``name`` in docs/hardware.md."""
    rows = [line for line in table(bench).splitlines() if line.startswith(f"| {name} |")]
    assert len(rows) == 1, (name, rows)
    return [c.strip() for c in rows[0].strip("|").split("|")]


def test_the_page_has_the_scripts_table(bench: ModuleType) -> None:
    """The table's head and one row per bench of the script, in its order."""
    text = table(bench)
    at = [text.index(f"| {name} |") for name in bench.BENCHES]
    assert at == sorted(at) and len(documented(bench, "ideal")) == 7


@pytest.mark.slow
@pytest.mark.parametrize("name", ["ideal", "delay 0.25 Ts", "delay 0.5 Ts", "delay 1 Ts",
                                  "force loop 2 kHz", "force loop 1 kHz",
                                  "force loop 500 Hz"])
def test_passive_limits_are_the_pages(bench: ModuleType, name: str) -> None:
    """Each bench's passive limits (BIC, BIC-AF, SEFF) as the page has them."""
    cells = bench.row(name, tune=False).strip("| ").split(" | ")
    assert cells == documented(bench, name)[:4]


@pytest.mark.slow
def test_tune_on_half_a_tick_of_delay_is_the_pages(bench: ModuleType) -> None:
    """The row of half a tick of delay whole: tune's verdicts at k, 1.5k and 2k too (the
    rest of the table is the script's run; each tune takes a minute or more)."""
    cells = bench.row("delay 0.5 Ts").strip("| ").split(" | ")
    assert cells == documented(bench, "delay 0.5 Ts")
