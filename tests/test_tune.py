"""The gain tuner over a box of model errors (sampled-data passivity)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from sea_codegen.analysis import tuning as tune
from sea_codegen.cli import main
from sea_codegen.errors import GainError
from sea_codegen.numeric.design import Controller, Design
from sea_codegen.params import FIELDS, SeaParams
from sea_codegen.sim.loop import assemble_loop, sampled_impedance

P = SeaParams.preset("simulation")


def test_box_has_every_corner() -> None:
    corners = tune.box_corners(P, {"k": 0.2, "M_l": 0.1})
    assert len(corners) == 5
    ks = sorted({c.k for c in corners})
    assert ks == pytest.approx([0.8 * P.k, P.k, 1.2 * P.k])
    with pytest.raises(GainError, match="unknown parameter"):
        tune.box_corners(P, {"mass": 0.1})
    with pytest.raises(GainError, match=r"\[0, 100\)"):
        tune.box_corners(P, {"k": 1.5})


def test_recommendation_is_stable_and_passive_at_every_corner() -> None:
    unc = {n: 0.05 for n in FIELDS}
    r = tune.tune(Design(P, Controller("seff-spring", P.k)), unc)
    assert r.stable and r.passive and r.margin > 0 and r.reason == ""
    w = np.logspace(-1, math.log10(math.pi / 1e-3), 300)  # a denser grid than the tuner's
    for ctrl in tune.box_corners(P, unc):
        design = Design(ctrl, Controller("seff-spring", P.k, None, r.P, r.D))
        A = assemble_loop(design, plant=P).A
        assert np.max(np.abs(np.linalg.eigvals(A))) < 1
        assert np.min(sampled_impedance(design, w, plant=P).real) > 0


def test_unreachable_request_says_why(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["tune", "--params", "simulation", "--k-des", "2k", "--uncertainty",
                 "20%", "--json"]) == 2
    out = json.loads(capsys.readouterr().out)
    assert out["stable"] is False and out["passive"] is False and out["margin"] is None
    assert "lower k_des" in out["reason"]
    assert {"P", "D", "k_des", "margin", "stable", "passive"} <= set(out)


def test_cli_plot_and_bad_uncertainty(tmp_path: Path,
                                      capsys: pytest.CaptureFixture[str]) -> None:
    png = tmp_path / "region.png"
    assert main(["tune", "--params", "simulation", "--k-des", "k", "--uncertainty",
                 "k=3%", "--plot", str(png)]) == 0
    assert png.stat().st_size > 1000
    assert "passive over the box" in capsys.readouterr().out
    assert main(["tune", "--params", "simulation", "--k-des", "k", "--uncertainty",
                 "k=30"]) == 2
    assert "percentage" in capsys.readouterr().err


def test_sampled_loop_limits_passivity_more_for_bic_af_than_seff() -> None:
    """In continuous time both are passive for every k_des; in the 1 kHz loop SEFF keeps
    passivity to a higher k_des than BIC-AF (simulation preset)."""
    k_seff, _ = tune.max_passive_kdes(Design(P), "seff-spring", multiples=(1.0, 2.0, 3.0))
    k_af, trials = tune.max_passive_kdes(Design(P), "bic-af", multiples=(1.0, 2.0))
    assert k_seff >= 2 * P.k > k_af >= P.k
    assert trials[1]["min_re"] < 0


def test_refusal_in_text_is_one_error_line(monkeypatch: pytest.MonkeyPatch,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    """Without --json the refusal is the CLI's one line `sea-codegen: error: ...`, exit 2."""
    from sea_codegen.analysis import tuning

    refused = tuning.TuneResult(P=1.0, D=1.0, k_des=1.0, margin=-1.0, stable=True,
                                passive=False, rho_max=0.9, f_motor_hz=3.0, zeta=0.5,
                                reason="stable, but not passive: lower k_des")
    monkeypatch.setattr(tuning, "tune", lambda *a, **k: refused)
    assert main(["tune", "--params", "simulation", "--k-des", "k"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err == "sea-codegen: error: stable, but not passive: lower k_des\n"
