"""Table 2 helpers: how much the errors depend on the tuning (:func:`tuning_ranges`), and
the rows run in worker processes against the same rows in this one."""

from __future__ import annotations

import dataclasses
import multiprocessing

import numpy as np
import pytest

from sea_codegen.analysis import table2 as t2
from sea_codegen.analysis.table2 import case_controller, tuning_ranges
from sea_codegen.analysis.tuning import default_tuning
from sea_codegen.errors import SimulationError
from sea_codegen.numeric.design import Design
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
        errs.append(sim.percent_errors(sim.identify(res), 2.0 * P.k, P.B_l, P.M_l))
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



def test_a_failing_row_stops_the_table(monkeypatch: pytest.MonkeyPatch) -> None:
    """A row that cannot be tuned stably raises its SimulationError, from the worker, in
    this process."""
    if "fork" not in multiprocessing.get_all_start_methods():
        pytest.skip("no fork: table2 runs in one process here")

    def fail(design: object) -> object:
        raise SimulationError("SEFF cannot render k_des = 1 N/m stably")

    monkeypatch.setattr(t2, "tuned_design", fail)
    with pytest.raises(SimulationError, match="cannot render"):
        t2.table2(jobs=2)
