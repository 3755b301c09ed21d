"""Table 2 helpers: how much the errors depend on the tuning (:func:`tuning_ranges`)."""

from __future__ import annotations

import numpy as np

from sea_codegen.analysis.table2 import case_controller, tuning_ranges
from sea_codegen.analysis.tuning import default_tuning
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
