"""The passive limit and what of it the load's damping pays for
(sea_codegen.analysis.passivity; ``sea-codegen passive-limit``, ``tune``)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from sea_codegen.analysis.passivity import (
    B_L_FACTORS,
    best_nominal,
    load_damping_budget,
    max_passive_kdes,
    passive_limit_budget,
    with_load_damping,
)
from sea_codegen.cli import main
from sea_codegen.design import Controller, Design, Hardware
from sea_codegen.designfile import load_design
from sea_codegen.laws import SEFF_SPRING
from sea_codegen.params import SeaParams

SIM = SeaParams.preset("simulation")
BENCH_2K = Path(__file__).parent / "data" / "sim_2k_4pct.toml"


def test_seffs_passive_stiffness_above_k_is_bought_with_the_load_damping() -> None:
    """Issue 26: SEFF passive to 3k on the simulation preset, 2k with B_l halved, 0.75k
    with B_l -> 0 (1 % of it): every bit of the passive stiffness above k is B_l's."""
    k_max, k_half, k_zero = passive_limit_budget(Design(SIM), SEFF_SPRING)
    assert (k_max, k_half, k_zero) == (3 * SIM.k, 2 * SIM.k, 0.75 * SIM.k)
    # with more load damping the limit moves up (issue 26: 6k with B_l = 20 N s/m)
    damped = with_load_damping(Design(SIM), 20.0 / SIM.B_l)
    assert max_passive_kdes(damped, SEFF_SPRING)[0] == 6 * SIM.k
    assert with_load_damping(Design(SIM), 0.5).sea.B_l == SIM.B_l / 2
    assert B_L_FACTORS == (0.5, 0.01)


def test_the_budget_of_the_2k_design() -> None:
    """The 2k design's nominal margin (2.24 N s/m) falls by about the load damping taken
    away: -0.22 with B_l halved, -2.64 with B_l -> 0."""
    budget = load_damping_budget(load_design(BENCH_2K))
    assert budget.B_l == SIM.B_l
    assert budget.margin == pytest.approx(2.2366, abs=1e-3)
    assert budget.margin_half == pytest.approx(-0.224, abs=2e-3)
    assert budget.margin_zero == pytest.approx(-2.64, abs=1e-2)
    assert budget.needed
    assert budget.sentence().startswith(
        "load damping: B_l = 4.933 N s/m, min Re I 2.24 N s/m; with B_l x0.5 -0.224 N s/m, "
        "with B_l -> 0 (x0.01) -2.64 N s/m (same tuning, no model error): its passivity "
        "rests on the load's damping")
    # with a delay the budget is spent: not passive even with all of B_l
    late = load_damping_budget(load_design(BENCH_2K).replace(hardware=Hardware(delay=5e-4)))
    assert late.margin < 0 and not late.needed
    assert late.sentence().endswith("not passive (docs/passivity.md)")


def test_a_tuning_passive_without_the_load_damping_is_not_said_to_need_it() -> None:
    """The grid's best tuning at 0.5k for a load without damping stays passive with it."""
    import numpy as np

    base = Design(SIM, Controller(SEFF_SPRING, 0.5 * SIM.k))
    re, _, P, D = best_nominal(with_load_damping(base, 0.01), np.logspace(-1, 3.49, 150))
    assert re > 0
    budget = load_damping_budget(base.with_controller(base.require_controller().retuned(P, D)))
    assert budget.margin_zero >= 0 and not budget.needed
    assert "passive without the load's damping" in budget.sentence()


def test_passive_limit_prints_the_load_damping_budget(
        capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["passive-limit", "--params", "simulation"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[-4] == ("load damping B_l = 4.933 N s/m: the limit with B_l x0.5 and with "
                         "B_l -> 0 (x0.01), the rest of the actuator as it is")
    assert lines[-1] == ("SEFF       2k with B_l x0.5, 0.75k with B_l -> 0: 100 % of the "
                         "passive stiffness above k rests on B_l")


def test_tunes_first_line_says_the_design_needs_the_load_damping(
        capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["tune", "--params", "simulation", "--k-des", "k"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].endswith("; passive only with the load's damping B_l = 4.933 N s/m "
                             "(load damping: below)")
    assert lines[-1].startswith("load damping: B_l = 4.933 N s/m, min Re I 4.8 N s/m; ")
    assert main(["tune", "--params", "simulation", "--k-des", "k", "--json"]) == 0
    budget = json.loads(capsys.readouterr().out)["load_damping"]
    assert budget["needs_B_l"] is True and budget["margin_zero"] < 0 < budget["margin"]


def test_passive_limit_on_the_bench(capsys: pytest.CaptureFixture[str]) -> None:
    """With a 0.5 ms delay declared SEFF's limit falls from 3k to 2k (the step predicts
    over the delay; 1.5k when it did not, issue 26 item 3)."""
    assert main(["passive-limit", "--params", "simulation", "--delay", "0.5ms"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == ("actuator: a delay of 0.5 ms (the SEFF step predicts over the delay, "
                        "BIC / BIC-AF do not model it)")
    assert lines[4].startswith("SEFF               7716 N/m (2k)   ")


@pytest.mark.parametrize(("hardware", "multiple"), [
    # a declared delay: the SEFF step predicts over it (before it did not: 2.5, 2, 1.5)
    (Hardware(delay=1e-4), 3.0), (Hardware(delay=2e-4), 2.5), (Hardware(delay=1e-3), 1.5),
    (Hardware(force_bandwidth=1000.0), 2.5), (Hardware(force_bandwidth=500.0), 2.0),
    (Hardware(force_bandwidth=300.0), 1.5), (Hardware(delay=2e-4, force_bandwidth=1000.0), 2.0),
])
def test_what_the_bench_costs_in_passive_stiffness(hardware: Hardware, multiple: float) -> None:
    """What the bench costs SEFF in passive stiffness (simulation preset; ideal: 3k):
    between and beyond the points of docs/hardware.md's table (benchmarks/bench_hardware.py,
    held by tests/test_bench_hardware.py)."""
    k_max, _ = max_passive_kdes(Design(SIM, hardware=hardware), SEFF_SPRING)
    assert k_max == multiple * SIM.k
