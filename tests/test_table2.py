"""Table 2 helpers: how much the errors depend on the tuning (:func:`tuning_ranges`), and
the rows run in worker processes against the same rows in this one."""

from __future__ import annotations

import dataclasses
import json
import math
import multiprocessing
from pathlib import Path

import numpy as np
import pytest

from sea_codegen.analysis import table2 as t2
from sea_codegen.analysis.table2 import case_controller, tuning_ranges
from sea_codegen.analysis.tuning import default_tuning
from sea_codegen.cli import main
from sea_codegen.design import Design
from sea_codegen.errors import SimulationError
from sea_codegen.params import SeaParams
from sea_codegen.sim import run as sim
from sea_codegen.sim.loop import spectral_radius

P = SeaParams.preset("simulation")


def test_tuning_ranges_span_the_direct_runs() -> None:
    """One case, one controller, two motor-mode frequencies: each range is ordered and is
    exactly (min, max) of the errors of the runs at those frequencies, simulated here
    directly (same tuning, default scenario, generated C)."""
    freqs = (8.0, 16.0)
    ranges = tuning_ranges(Design(P), freqs_hz=freqs, cases=(("2k", 2.0, None),),
                           controllers=("SEFF",))
    assert set(ranges) == {("2k", "SEFF")}
    got = ranges[("2k", "SEFF")]
    assert set(got) == {"k", "b", "M"}
    ctrl = case_controller("SEFF", P, 2.0, None)
    errs = []
    for f in freqs:
        design = Design(P, ctrl.retuned(*default_tuning(P, f, 0.7)))
        assert spectral_radius(design) < 1.0, f
        res = sim.simulate(design)
        assert res.stable, f
        errs.append(sim.percent_errors(sim.fit_impedance(res), 2.0 * P.k, P.B_l, P.M_l))
    a = np.array(errs)
    for i, name in enumerate(("k", "b", "M")):
        lo, hi = got[name]
        assert lo <= hi
        assert all(lo <= e <= hi for e in a[:, i]), (name, got[name], a[:, i])
        assert (lo, hi) == (a[:, i].min(), a[:, i].max())
    # the two tunings give different errors: the range is not a single run repeated
    assert got["b"][0] < got["b"][1]


def test_worker_processes_give_the_same_table(monkeypatch: pytest.MonkeyPatch) -> None:
    """Two rows (a BIC-AF and a SEFF Voigt one) in two worker processes and in this one: the
    same tunings, errors and traces, bit for bit, in the table's order; progress counts the
    rows as they finish."""
    if "fork" not in multiprocessing.get_all_start_methods():
        pytest.skip("no fork: table2 runs in one process here")
    cases = [("2k,2Bl", 2.0, 2.0, "SEFF"), ("k", 1.0, None, "BIC-AF")]
    monkeypatch.setattr(t2, "_cases", lambda: cases)
    seen: list[str] = []
    rows1, runs1 = t2.table2(jobs=1)
    rows2, runs2 = t2.table2(jobs=2, progress=seen.append)
    assert [(r.case, r.controller) for r in rows2] == [(c[0], c[3]) for c in cases]
    for a, b in zip(rows1, rows2, strict=True):
        assert dataclasses.astuple(a)[:7] == dataclasses.astuple(b)[:7]
        assert a.design == b.design
    assert list(runs1) == list(runs2) == ["2k,2Bl/SEFF", "k/BIC-AF"]
    for key in runs1:
        np.testing.assert_array_equal(runs1[key].u, runs2[key].u)
        np.testing.assert_array_equal(runs1[key].x, runs2[key].x)
    assert sorted(seen[i][-5:] for i in range(2)) == ["(1/2)", "(2/2)"]


def test_jobs_must_be_positive() -> None:
    with pytest.raises(SimulationError, match="jobs must be >= 1"):
        t2.table2(jobs=0)
    assert 1 <= t2.default_jobs() <= 13
    assert t2.default_jobs(1) == 1



def _untunable_bic_af(monkeypatch: pytest.MonkeyPatch) -> None:
    """tuned_design failing for BIC-AF as when no tuning is stable (in the workers too)."""
    real = t2.tuned_design

    def tuned_or_fail(design: Design) -> Design:
        c = design.require_controller()
        if c.law.acceleration_feedforward:
            raise SimulationError(f"BIC-AF cannot render k_des = {c.k_des:g} N/m stably: no "
                                  "tuning keeps the sampled loop stable")
        return real(design)

    monkeypatch.setattr(t2, "tuned_design", tuned_or_fail)


def test_a_row_that_cannot_be_tuned_is_reported_and_not_run(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """One row no tuning makes stable aborted the whole table (BIC-AF at 2k on a user's
    actuator). Now it carries its reason, NaN numbers (null in JSON, strict JSON), stable
    False and its untuned controller, has no run; the other rows are as before."""
    if "fork" not in multiprocessing.get_all_start_methods():
        pytest.skip("no fork: table2 runs in one process here")
    cases = [("2k", 2.0, None, "BIC-AF"), ("k", 1.0, None, "SEFF")]
    monkeypatch.setattr(t2, "_cases", lambda: cases)
    alone, _ = t2.table2(jobs=1)
    _untunable_bic_af(monkeypatch)
    seen: list[str] = []
    rows, runs = t2.table2(jobs=2, progress=seen.append)
    bad, good = rows
    assert (bad.case, bad.controller, bad.tuned, bad.stable) == ("2k", "BIC-AF", False, False)
    assert bad.reason.startswith("BIC-AF cannot render k_des = 7716 N/m stably")
    assert all(math.isnan(v) for v in (bad.k_err_pct, bad.b_err_pct, bad.M_err_pct,
                                       bad.u_rms))
    assert not bad.design.require_controller().tuned

    def no_nan(name: str) -> None:
        raise AssertionError(f"{name} in the JSON")

    js = json.loads(json.dumps(bad.as_json_dict()), parse_constant=no_nan)
    assert js["reason"] == bad.reason and js["stable"] is False
    assert [js[k] for k in ("k_err_pct", "b_err_pct", "M_err_pct", "u_rms", "P", "D")] == [
        None] * 6
    assert dataclasses.astuple(good)[:8] == dataclasses.astuple(alone[1])[:8]
    assert good.tuned and "reason" not in good.as_json_dict()
    assert list(runs) == ["k/SEFF"]
    assert len(seen) == 2 and sum(m.endswith(": not tunable") for m in seen) == 1


def test_a_table_without_a_tunable_row_is_an_error(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every row untunable: the actuator is at fault, one error with the first reason."""
    monkeypatch.setattr(t2, "_cases", lambda: [("2k", 2.0, None, "BIC-AF")])
    _untunable_bic_af(monkeypatch)
    with pytest.raises(SimulationError, match="no row of Table 2 can be tuned on this "
                       "actuator: BIC-AF cannot render k_des = 7716 N/m stably"):
        t2.table2(jobs=1)


def test_a_failing_run_stops_the_table(monkeypatch: pytest.MonkeyPatch) -> None:
    """An error after the tuning (here the simulation) is not a row's verdict: it is
    raised, from the worker, in this process."""
    if "fork" not in multiprocessing.get_all_start_methods():
        pytest.skip("no fork: table2 runs in one process here")

    def fail(*args: object) -> object:
        raise SimulationError("the run broke")

    monkeypatch.setattr(t2, "_cases", lambda: [("k", 1.0, None, "BIC-AF"),
                                               ("k", 1.0, None, "SEFF")])
    monkeypatch.setattr(t2, "simulate", fail)
    with pytest.raises(SimulationError, match="the run broke"):
        t2.table2(jobs=2)


def test_table2_on_an_actuator_where_bic_af_2k_has_no_stable_tuning(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The user's actuator of the report: every row but BIC-AF at 2k runs (stable), that
    one is null with its reason (simulate --table2 --design FILE --json, ~2-6 s)."""
    path = tmp_path / "sea.toml"
    path.write_text("[sea]\nM_m = 0.5\nB_m = 20\nM_l = 1.2\nB_l = 3\nk = 8000\n")
    assert main(["simulate", "--table2", "--design", str(path), "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)["rows"]
    assert len(rows) == 13
    bad = [r for r in rows if "reason" in r]
    assert [(r["case"], r["controller"]) for r in bad] == [("2k", "BIC-AF")]
    assert bad[0]["k_err_pct"] is None and bad[0]["stable"] is False
    assert "BIC-AF cannot render k_des = 16000 N/m stably" in bad[0]["reason"]
    assert all(r["stable"] and math.isfinite(r["k_err_pct"]) for r in rows if r not in bad)


def test_compare_runs_the_three_controllers_at_the_designs_target(
        capsys: pytest.CaptureFixture[str]) -> None:
    """simulate --compare: BIC, BIC-AF and SEFF at the design's own k_des (and b_des), the
    Table 2 computation with other cases; at k_des = k its rows are Table 2's k rows bit
    for bit (a second path to the same numbers)."""
    from sea_codegen.design import Controller

    p = SeaParams.preset("simulation")
    d = Design(p, Controller("seff-spring", p.k))
    cases = t2.design_cases(d)
    assert [c[3] for c in cases] == ["BIC", "BIC-AF", "SEFF"] and cases[0][1] == 1.0
    assert [c[3] for c in t2.design_cases(d.with_controller(
        Controller("seff-voigt", 2 * p.k, 3.0)))] == ["BIC-AF", "SEFF"]
    assert main(["simulate", "--compare", "--params", "simulation", "--k-des", "k",
                 "--json", "--jobs", "1"]) == 0
    rows = json.loads(capsys.readouterr().out)["rows"]
    assert main(["simulate", "--table2", "--json", "--jobs", "1"]) == 0
    table = {(r["case"], r["controller"]): r for r in json.loads(capsys.readouterr().out)["rows"]}
    for r in rows:
        ref = table[("k", r["controller"])]
        assert {k: v for k, v in r.items() if k != "case"} == \
            {k: v for k, v in ref.items() if k != "case"}
    for bad, says in ((["--table2"], "--table2 and --compare are two different runs"),
                      (["--sec7"], "--compare and --sec7 are two different runs"),
                      (["--P", "1", "--D", "1"], "--P, --D: option(s) of a one-design run")):
        assert main(["simulate", "--compare", "--params", "simulation", "--k-des", "k",
                     *bad]) == 2
        assert says in capsys.readouterr().err
    with pytest.raises(SimulationError, match="needs the design's target"):
        t2.design_cases(Design(p))
