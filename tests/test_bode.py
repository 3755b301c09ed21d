"""``sea-codegen impedance`` and :mod:`sea_codegen.analysis.bode`: the rendered impedance of
one's own design against its target (issue 24, item 11)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import control
import numpy as np
import pytest

from sea_codegen import designfile
from sea_codegen.analysis.bode import frequencies, impedance_curves
from sea_codegen.analysis.fidelity import target_impedance
from sea_codegen.cli import main
from sea_codegen.design import Controller, Design
from sea_codegen.params import SeaParams, box_corners
from sea_codegen.sim.loop import rendered_impedance, sampled_impedance

SIM = SeaParams.preset("simulation")
DESIGN = Design(SIM, Controller("seff-spring", 2 * SIM.k, P=4000.0, D=60.0))


def test_curves_are_the_sampled_loops_impedance_and_its_target() -> None:
    """The nominal curve is rendered_impedance's (python-control FRD) at the same points;
    each corner's is the loop of the controller built for that corner on the nominal
    plant; the grid holds the band's edges and the target's resonance, up to Nyquist."""
    c = impedance_curves(DESIGN, {"k": 0.05}, (0.5, 5.0))
    f = c.f_hz
    assert f[0] == pytest.approx(0.05) and f[-1] < 500.0 < f[-1] * (1 + 1e-8)
    resonance = math.sqrt(2 * SIM.k / SIM.M_l) / (2 * math.pi)
    assert {0.5, 5.0, resonance} <= set(f.tolist())
    frd = rendered_impedance(DESIGN, f)
    np.testing.assert_allclose(c.curves[0].I, frd.complex, rtol=1e-12)
    np.testing.assert_allclose(c.target, target_impedance(DESIGN, 2 * np.pi * f), rtol=0)
    assert [x.label for x in c.curves] == ["nominal", "k x0.95", "k x1.05"]
    corner = box_corners(SIM, {"k": 0.05})[1]
    np.testing.assert_allclose(
        c.curves[1].I, sampled_impedance(DESIGN.replace(sea=corner), 2 * np.pi * f, SIM),
        rtol=1e-12)
    assert isinstance(c.frd(), control.FrequencyResponseData)
    # the band error and min Re I are those of the arrays, at their frequencies
    err, f_err = c.band_error(c.curves[0])
    inside = (f >= 0.5) & (f <= 5.0)
    rel = np.abs(c.curves[0].I - c.target) / np.abs(c.target)
    assert err == pytest.approx(rel[inside].max()) and 0.5 <= f_err <= 5.0
    assert rel[~inside].max() > err  # the band limits it: outside is worse
    low, f_low = c.min_real(c.curves[0])
    assert low == c.curves[0].I.real.min() and f_low == f[np.argmin(c.curves[0].I.real)]


def test_command_prints_and_draws(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path = designfile.save(DESIGN, tmp_path / "d.toml")
    png = tmp_path / "bode.png"
    assert main(["impedance", "--design", str(path), "--uncertainty", "5%", "--plot",
                 str(png)]) == 0
    out = capsys.readouterr().out
    lines = out.splitlines()
    assert lines[0].startswith("seff-spring, k_des = 7716 N/m, P = 4000 N/m, D = 60 N s/m")
    assert lines[2].startswith("nominal ") and len(lines) == 2 + 33 + 2
    assert lines[-2].startswith(("passive over the box", "NOT passive over the box",
                                 "unstable somewhere"))
    assert lines[-1] == f"figure: {png}" and png.stat().st_size > 10_000
    assert main(["impedance", "--design", str(path), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    (row,) = report["loops"]
    c = impedance_curves(DESIGN)
    assert row["min_re"] == pytest.approx(c.min_real(c.curves[0])[0], rel=1e-12)
    assert report["nyquist_hz"] == 500.0
    verdict = "passive" if row["min_re"] >= 0 else "NOT passive"
    assert main(["impedance", "--design", str(path)]) == 0
    assert capsys.readouterr().out.splitlines()[-1].startswith(
        f"{verdict} without model error")


def test_untuned_or_unwritable_is_one_line(capsys: pytest.CaptureFixture[str],
                                           tmp_path: Path) -> None:
    assert main(["impedance", "--params", "simulation", "--k-des", "2k"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no tuning" in err
    assert main(["impedance", "--params", "simulation", "--k-des", "2k", "--P", "4000",
                 "--D", "60", "--plot", str(tmp_path / "no" / "b.png")]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_grid_is_increasing_and_unique() -> None:
    f = frequencies(DESIGN, (0.1, 10.0))
    assert np.all(np.diff(f) > 0) and len(f) >= 1200


def test_what_impedance_reports_is_what_tune_promised() -> None:
    """Two analyses of one design: tune's margin (min Re I over the box, refined at the
    extremes) and objective (worst band error over the box) are impedance's, found on its
    own grid: the margin to 1e-6 (tune's refined one the lower), the error to 1e-9."""
    from sea_codegen.analysis import tuning

    unc = {"k": 0.03}
    r = tuning.tune(Design(SIM, Controller("seff-spring", SIM.k)), unc)
    c = impedance_curves(r.design, unc)
    low = min(c.min_real(x)[0] for x in c.curves)
    assert r.margin <= low <= r.margin * (1 + 1e-6), (r.margin, low)
    err = max(c.band_error(x)[0] for x in c.curves)
    assert err == pytest.approx(r.objective, rel=1e-9)
