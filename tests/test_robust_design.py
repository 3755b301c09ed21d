"""Robustness to model error (issue 14): the estimator variants, the worst-case margin over
the box and the design ``sea-codegen robustness`` recommends."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from sea_codegen import designfile
from sea_codegen.analysis.tuning import robust
from sea_codegen.cli import main
from sea_codegen.design import Controller, Design, NoiseSpec
from sea_codegen.designfile import load_design
from sea_codegen.errors import EstimatorError, GainError
from sea_codegen.numeric import baked
from sea_codegen.numeric.steps import design_step
from sea_codegen.numeric.variants import Variant, variant_gains, variant_step
from sea_codegen.params import FIELDS, SeaParams
from sea_codegen.sim.loop import assemble_loop, loop_impedance, sampled_impedance
from sea_codegen.sim.run import Scenario, simulate
from sea_codegen.sim.variant_loop import variant_loop

P = SeaParams.preset("simulation")
KD = 2 * P.k
# The paper-family design `robustness --k-des 2k` finds on the simulation preset and the
# uncertainty it claims for it (docs/robustness.md).
CLAIM_F_HZ, CLAIM_ZETA, CLAIM_DELTA = 12.7, 3.68, 0.015


def _limit(k_des: float) -> float:
    from sea_codegen.analysis.fidelity import rho_limit

    return rho_limit(Design(P, Controller("seff-spring", k_des)))


def test_paper_variant_is_the_generated_loop() -> None:
    believed = P.scaled(M_m=1.07, k=0.93, B_l=1.2)
    Pt, Dt = 9000.0, 80.0
    d = Design(believed, Controller("seff-spring", KD, P=Pt, D=Dt))
    ref = assemble_loop(d, plant=P)
    v = Variant()
    loop = variant_loop(variant_step(believed, v), variant_gains(believed, v, KD, Pt, Dt), P,
                        1e-3)
    np.testing.assert_array_equal(loop.A, ref.A)
    np.testing.assert_array_equal(loop.b_f, ref.b_f)
    w = np.logspace(0, 3, 7)
    np.testing.assert_allclose(loop_impedance(loop, P, w), sampled_impedance(d, w, P),
                               rtol=1e-12)


def test_variant_models_reduce_to_the_paper_filter() -> None:
    # the numeric augmented model (used by every variant) is the SymPy one of design_step
    tiny = variant_step(P, Variant(spring_psd=1e-300))
    ref = design_step(P, "seff-spring", 1e-3, NoiseSpec())
    np.testing.assert_allclose(tiny.M, ref.M, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(tiny.A_d, ref.A_d, rtol=1e-12, atol=1e-15)
    ramp = variant_step(P, Variant("ramp"))
    assert ramp.state[-1] == "fdot_ext" and ramp.M.shape == (6, 2)
    dist = variant_step(P, Variant("motor-disturbance"))
    assert dist.state[-1] == "d_m"
    # a load encoder is a sensor set of the noise specification (issue 27): the variants'
    # own model reads it as the generated step's does
    three = NoiseSpec(sensors=("motor_encoder", "load_accel", "load_encoder"))
    enc = variant_step(P, Variant(), noise=three)
    assert enc.outputs == ("x_m_enc", "a_l", "x_l_enc") and enc.M.shape == (5, 3)
    tiny_enc = variant_step(P, Variant(spring_psd=1e-300), noise=three)
    np.testing.assert_allclose(tiny_enc.M, enc.M, rtol=1e-9, atol=1e-12)
    np.testing.assert_array_equal(tiny_enc.C, enc.C)
    torque = variant_step(P, Variant("ramp"), noise=NoiseSpec(sensors=("motor_encoder",
                                                                      "spring_torque")))
    assert torque.outputs == ("x_m_enc", "tau_s") and torque.M.shape == (6, 2)
    np.testing.assert_allclose(torque.C[1], [0, P.k, 0, -P.k, 0, 0])
    assert variant_gains(P, Variant("motor-disturbance"), KD, 1e4, 50.0)[-1] == 1.0
    assert variant_gains(P, Variant("ramp"), KD, 1e4, 50.0)[-1] == 0.0


def test_bad_variants_are_refused() -> None:
    with pytest.raises(EstimatorError, match="must be one of"):
        Variant("magic")  # type: ignore[arg-type]
    with pytest.raises(EstimatorError, match="tau_d must be finite and > 0"):
        Variant("motor-disturbance", tau_d=0.0)
    with pytest.raises(EstimatorError, match="spring_psd"):
        Variant(spring_psd=-1.0)


def test_points_are_the_corners_and_draws_of_the_box() -> None:
    pts = robust.points(P, 0.1, draws=7, seed=3)
    assert len(pts) == 1 + 32 + 7 and pts[0] == P
    corners = {tuple(round(getattr(p, n) / getattr(P, n), 9) for n in FIELDS)
               for p in pts[1:33]}
    assert len(corners) == 32 and all(set(c) == {0.9, 1.1} or set(c) <= {0.9, 1.1}
                                      for c in corners)
    for p in pts[33:]:
        for n in FIELDS:
            assert 0.9 <= getattr(p, n) / getattr(P, n) <= 1.1
    assert robust.points(P, 0.0) == [P]
    with pytest.raises(GainError, match=r"\[0, 100\) %"):
        robust.points(P, 1.2)


def test_free_gains_keep_the_static_stiffness() -> None:
    cand = robust.Candidate(15.0, 1.0, NoiseSpec(), force_factor=2.0, velocity_offset=40.0)
    Pt, Dt = cand.tuning(P)
    K = cand.gains(P, KD, Pt, Dt)
    base = variant_gains(P, Variant(), KD, Pt, Dt)
    assert K[4] == pytest.approx(2 * base[4]) and K[2] == pytest.approx(base[2] + 40.0)
    loop = variant_loop(variant_step(P, Variant()), K, P, 1e-3)
    w = 2 * math.pi * np.array([0.003, 0.01])  # static: the formula holds
    assert robust.stiffness_error(loop_impedance(loop, P, w), w, P.M_l, KD) < 1e-3
    w = 2 * math.pi * np.array([0.1, 1.0])  # the band: the dynamics move away from it
    assert robust.stiffness_error(loop_impedance(loop, P, w), w, P.M_l, KD) > 0.01


def test_the_paper_law_loses_passivity_at_a_few_percent_at_2k() -> None:
    # issue 14: at 2k the paper's design stays passive only within about 2 %
    cand = robust.Candidate(CLAIM_F_HZ, CLAIM_ZETA, NoiseSpec())
    far = robust.score(P, KD, cand, robust.points(P, 0.05, 0), 1e-3, _limit(KD))
    assert far.margin < -1.0


def test_claimed_design_is_stable_and_passive_at_fresh_draws() -> None:
    cand = robust.Candidate(CLAIM_F_HZ, CLAIM_ZETA, NoiseSpec())
    # the corners and 100 random draws of seeds the search never used
    for seed in (101, 202):
        pts = robust.points(P, CLAIM_DELTA, draws=50, seed=seed)
        s = robust.score(P, KD, cand, pts, 1e-3, _limit(KD))
        assert s.margin >= 0.0 and s.rho <= _limit(KD), (seed, s)
        assert s.stiffness_error <= robust.STIFFNESS_TOLERANCE
    # denser frequencies at the worst corner than the search's grid
    pts = robust.points(P, CLAIM_DELTA, draws=0)
    worst = pts[robust.score(P, KD, cand, pts, 1e-3, _limit(KD)).worst]
    Pt, Dt = cand.tuning(P)
    d = Design(worst, Controller("seff-spring", KD, P=Pt, D=Dt))
    w = np.logspace(-1, math.log10(0.999 * math.pi / 1e-3), 800)
    assert float(np.min(sampled_impedance(d, w, P).real)) >= -1e-3


def test_claimed_design_is_stable_in_time_at_its_worst_corner() -> None:
    cand = robust.Candidate(CLAIM_F_HZ, CLAIM_ZETA, NoiseSpec())
    pts = robust.points(P, CLAIM_DELTA, draws=0)
    worst = pts[robust.score(P, KD, cand, pts, 1e-3, _limit(KD)).worst]
    Pt, Dt = cand.tuning(P)
    d = Design(worst, Controller("seff-spring", KD, P=Pt, D=Dt))
    res = simulate(d, Scenario(plant=P, duration=3.0), backend="numpy")
    x_l = res.x[:, 3]
    n = len(x_l)
    # the chirp (5 N) on a 2k spring moves the load by ~0.65 mm; no growth at the end
    assert np.all(np.isfinite(x_l)) and np.max(np.abs(x_l)) < 2e-3
    assert np.max(np.abs(x_l[-n // 6:])) < 1.5 * np.max(np.abs(x_l[n // 3: n // 2]))
    # beyond what it claims (5 %, the "-13 N s/m") the worst corner is not passive
    bad = robust.score(P, KD, cand, robust.points(P, 0.05, 0), 1e-3, _limit(KD))
    assert bad.margin < 0


@pytest.mark.slow
def test_robustness_command_finds_and_writes_a_design(tmp_path: Path,
                                                      capsys: pytest.CaptureFixture[str]
                                                      ) -> None:
    out = tmp_path / "robust.toml"
    assert main(["robustness", "--params", "simulation", "--k-des", "2k", "--family",
                 "paper", "--resolution", "1%", "--json", "--out", str(out)]) == 0
    data = json.loads(capsys.readouterr().out)
    assert 0.01 <= data["delta"] < 0.05 and data["margin"] >= 0
    # the file states the worst margin found, the dense check's when it is lower (here
    # 2.331 against the search grid's 2.333 N s/m; a knee joint's 0.1734 against 0.2305,
    # which impedance --uncertainty confirmed at a corner)
    assert data["checked_margin"] < data["margin"]
    assert f"worst-case margin {data['checked_margin']:.4g} N s/m" in out.read_text()
    d = load_design(out)
    c = d.require_controller()
    assert c.k_des == pytest.approx(KD) and c.P == pytest.approx(data["P"])
    cand = robust.Candidate(data["f_motor_hz"], data["zeta"], d.estimator)
    s = robust.score(P, KD, cand, robust.points(P, data["delta"], 40, seed=9), 1e-3,
                     _limit(KD))
    assert s.margin >= 0


def test_design_carries_the_free_gains(tmp_path: Path) -> None:
    from sea_codegen.errors import ParameterError

    c = Controller("seff-spring", KD, P=12000.0, D=50.0, force_gain=2.1, velocity_gain=30.0)
    d = Design(P, c)
    cand = robust.Candidate(15.0, 1.0, NoiseSpec(), force_factor=2.1, velocity_offset=30.0)
    np.testing.assert_allclose(baked.gains(d), cand.gains(P, KD, 12000.0, 50.0))
    back = load_design(designfile.save(d, tmp_path / "free.toml"))
    assert back == d
    plain = Design(P, Controller("seff-spring", KD, P=12000.0, D=50.0))
    assert "force_gain" not in designfile.dumps(plain)
    # the loop every analysis assembles uses them
    np.testing.assert_array_equal(
        assemble_loop(d).A, variant_loop(variant_step(P, Variant()), baked.gains(d), P, 1e-3).A)
    with pytest.raises(ParameterError, match="options of law 'seff-spring'"):
        Controller("bic", P.k, force_gain=2.0)
    with pytest.raises(ParameterError, match="velocity_gain must be finite"):
        Controller("seff-spring", KD, velocity_gain=math.inf)


FREE = Controller("seff-spring", KD, P=7893.13, D=234.0, force_gain=1.532,
                  velocity_gain=-4.843, u_max=60.0)  # `tune --k-des 2k --uncertainty 5%`


def test_design_header_carries_the_free_gains() -> None:
    from sea_codegen.codegen.emit import design_header

    d = Design(P, FREE)
    text = design_header(d, "free.toml")
    line = next(x for x in text.splitlines() if x.startswith("#define SEA_DESIGN_K "))
    values = [float(v.strip().rstrip("f")) for v in line.split("{")[1].split("}")[0].split(",")]
    np.testing.assert_allclose(values, baked.all_gains(d), rtol=1e-15)
    assert "SEA_DESIGN_FREE_GAINS" not in design_header(
        Design(P, Controller("seff-spring", KD, P=7893.13, D=234.0, u_max=60.0)))


def test_free_gains_design_runs_on_the_generated_c_as_the_reference() -> None:
    # the generated float32/double step is unchanged; it takes the design's K at run time
    d = Design(P.scaled(M_m=1.05, k=0.95), FREE)  # believed off by 5 %: the plant is P
    sc = Scenario(plant=P, duration=1.0)
    c = simulate(d, sc, backend="c")
    ref = simulate(d, sc, backend="numpy")
    # float32 C against the float64 reference through a 0.1 um encoder: the force differs
    # by quantisation-sized noise (as for the law (15)); the motion agrees
    assert np.all(np.isfinite(c.x))
    assert np.max(np.abs(c.x[:, 3] - ref.x[:, 3])) < 1e-3 * np.max(np.abs(ref.x[:, 3]))
    assert np.sqrt(np.mean((c.u - ref.u) ** 2)) < 0.05 * np.sqrt(np.mean(ref.u ** 2))


def test_generate_design_with_free_gains_compiles_and_gives_its_k(tmp_path: Path) -> None:
    """`tune` -> design.toml -> `generate --design`: the firmware's two lines (the step's
    _gains with SEA_DESIGN_TUNING, then SEA_DESIGN_K over all N_GAINS gains) give
    Design.all_gains() in float32: the free feedback gains and their reference gains."""
    import subprocess

    from sea_codegen.numeric.gains import seff_gains

    src = designfile.save(Design(P, FREE), tmp_path / "free.toml")
    out = tmp_path / "c"
    assert main(["generate", "--design", str(src), "--out", str(out)]) == 0
    prog = tmp_path / "main.c"
    prog.write_text('#include <stdio.h>\n#include <string.h>\n'
                    '#include "seff_spring_f32_api.h"\n#include "sea_design.h"\n'
                    "int main(void) { const float t[SEA_DESIGN_N_TUNING] = SEA_DESIGN_TUNING;"
                    " const float Kd[SEFF_SPRING_F32_N_GAINS] = SEA_DESIGN_K;"
                    " float K[SEFF_SPRING_F32_N_GAINS]; int i;"
                    " int s = seff_spring_f32_gains(t, K); memcpy(K, Kd, sizeof Kd);"
                    ' printf("%d", s); for (i = 0; i < SEFF_SPRING_F32_N_GAINS; ++i)'
                    ' printf(" %.9g", (double)K[i]); return s; }\n')
    exe = tmp_path / "main"
    subprocess.run(["cc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-I", str(out),
                    str(prog), str(out / "seff_spring_f32.c"),
                    str(out / "seff_spring_f32_api.c"), "-o", str(exe), "-lm"],
                   check=True, capture_output=True)
    run = subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout.split()
    assert run[0] == "0"
    d = load_design(src)
    c = d.require_controller()
    want = baked.all_gains(d)
    # ... which are not (15)'s reference gains: those would not track with the free K
    K_r15 = seff_gains(d.sea, c.k_des, *c.require_tuning()).K_r
    assert np.max(np.abs(want[5:] - K_r15)) > 1e-3 * np.max(np.abs(K_r15))
    got = np.array([float(v) for v in run[1:]])
    np.testing.assert_allclose(got, want, rtol=1e-6, atol=1e-6 * float(np.max(np.abs(want))))


@pytest.mark.slow
def test_robustness_default_family_writes_free_gains(tmp_path: Path,
                                                     capsys: pytest.CaptureFixture[str]
                                                     ) -> None:
    out = tmp_path / "free.toml"
    assert main(["robustness", "--params", "simulation", "--k-des", "3k", "--resolution",
                 "1%", "--json", "--out", str(out)]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["family"] == "paper+gains" and data["delta"] >= 0.01
    c = load_design(out).require_controller()
    assert c.force_gain == pytest.approx(data["force_factor"])
    assert c.velocity_gain == pytest.approx(data["velocity_offset"])


def test_band_error_is_the_tuners_objective_without_error() -> None:
    """The robust search's nominal band error (variant loop), checked densely as its second
    check does, and the tuner's objective (analysis/fidelity.worst_error, assemble_loop)
    are one number: two analyses agree."""
    from sea_codegen.analysis.fidelity import worst_error

    cand = robust.Candidate(17.2, 0.51, NoiseSpec(), force_factor=1.532,
                            velocity_offset=-4.843)
    for band in ((0.1, 10.0), (0.5, 5.0)):
        s = robust.score(P, KD, cand, [P], 1e-3, _limit(KD), band_hz=band, dense=True)
        Pt, Dt = cand.tuning(P)
        d = Design(P, Controller("seff-spring", KD, P=Pt, D=Dt, force_gain=1.532,
                                 velocity_gain=-4.843))
        assert s.band_error == pytest.approx(worst_error(d, band_hz=band), rel=1e-9)
    # the law (15) tuned for fidelity renders the band far better than the free gains
    plain = robust.score(P, KD, robust.Candidate(12.7, 3.68, NoiseSpec()), [P], 1e-3,
                         _limit(KD), band_hz=(0.1, 10.0))
    assert plain.band_error < s.band_error
    assert math.isnan(robust.score(P, KD, cand, [P], 1e-3, _limit(KD)).band_error)


def test_band_requirement_decides_robust() -> None:
    cand = robust.Candidate(17.2, 0.51, NoiseSpec())
    s = robust.Score(margin=1.0, rho=0.99, stiffness_error=0.001, worst=0, band_error=0.2)
    assert robust.SearchResult(0.05, cand, s, 1).robust  # no band requirement
    assert not robust.SearchResult(0.05, cand, s, 1, robust.BandFidelity(0.1)).robust
    assert robust.SearchResult(0.05, cand, s, 1, robust.BandFidelity(0.25)).robust
    nan = robust.Score(1.0, 0.99, 0.001, 0)  # a score without the band: not robust for it
    assert not robust.SearchResult(0.05, cand, nan, 1, robust.BandFidelity(0.25)).robust
    with pytest.raises(GainError, match="band tolerance must be finite and > 0"):
        robust.BandFidelity(0.0)
    with pytest.raises(GainError, match="0 < low < high"):
        robust.BandFidelity(0.1, (5.0, 1.0))


def test_filter_factors_scale_the_filter_gain() -> None:
    step = variant_step(P)
    plain = robust.Candidate(17.2, 0.51, NoiseSpec(), force_factor=1.5)
    assert plain.filter(step) is step
    ones = robust.Candidate(17.2, 0.51, NoiseSpec(), force_factor=1.5,
                            filter_log_factors=(0.0,) * step.M.size)
    np.testing.assert_array_equal(ones.filter(step).M, step.M)
    theta = np.linspace(-1.0, 1.0, step.M.size)
    got = robust.Candidate(17.2, 0.51, NoiseSpec(), filter_log_factors=tuple(theta))
    np.testing.assert_allclose(got.filter(step).M, step.M * np.exp(theta).reshape(5, 2))
    pts = robust.points(P, 0.05, 0)
    a = robust.score(P, KD, plain, pts, 1e-3, _limit(KD))
    b = robust.score(P, KD, ones, pts, 1e-3, _limit(KD))
    # factors of 1: the paper+gains candidate (to rounding: a new array of M)
    assert (b.margin, b.rho, b.worst) == (pytest.approx(a.margin, rel=1e-9),
                                          pytest.approx(a.rho, rel=1e-12), a.worst)
    c = robust.score(P, KD, got, pts, 1e-3, _limit(KD))
    assert c.margin != a.margin  # the factors reach the loop
    with pytest.raises(GainError, match="3 filter factors for a filter gain of 5 x 2"):
        robust.Candidate(17.2, 0.51, NoiseSpec(), filter_log_factors=(0.0,) * 3).filter(step)
    assert robust.FAMILIES["paper+gains+filter"].name == "paper+gains+filter"


@pytest.mark.slow
def test_tune_fallback_holds_the_band_tolerance(capsys: pytest.CaptureFixture[str],
                                                monkeypatch: pytest.MonkeyPatch,
                                                tmp_path: Path) -> None:
    """`tune --k-des 2k --uncertainty 5%`: no P, D holds; the free gains do only by
    rendering the band 16 % off (robustness bought with damping), so the default
    --band-tolerance 10 % refuses with both numbers, and 20 % accepts that design; its
    band error is the tuner's objective without model error (fidelity.worst_error)."""
    from sea_codegen.analysis.fidelity import worst_error
    from sea_codegen.analysis.tuning import region

    args = ["tune", "--params", "simulation", "--k-des", "2k", "--uncertainty", "5%",
            "--json"]
    assert main(args) == 2
    refused = json.loads(capsys.readouterr().out)
    assert "held to --band-tolerance 10 %" in refused["reason"]
    # the hint is a command that runs as printed (the actuator, the band requirement)
    assert ("robustness --params simulation --k-des 7716 --band-tolerance 10% "
            "--resolution 1%") in refused["reason"]
    marked: list[Any] = []
    real = region.region_figure

    def spy(*a: Any, **k: Any) -> Any:
        marked.append(real(*a, **k, n=3))  # a coarse region: the marks are the point
        return marked[-1]

    monkeypatch.setattr(region, "region_figure", spy)
    png = tmp_path / "region.png"
    assert main([*args, "--band-tolerance", "20%", "--plot", str(png)]) == 0
    out = json.loads(capsys.readouterr().out)
    # the figure marks the design returned (free gains), not the refused P, D (issue 24)
    (star,) = [ln for ln in marked[0].axes[0].get_lines() if ln.get_marker() == "*"]
    assert f"P = {out['P']:.4g} N/m, D = {out['D']:.4g} N s/m" in star.get_label()
    assert "force_gain" in star.get_label() and png.stat().st_size > 1000
    assert out["family"] == "paper+gains" and out["margin"] >= 0
    assert out["law"] == "seff-spring" and out["stable"] and out["passive"]  # as tune's
    assert out["checked_margin"] >= 0 and out["stiffness_error"] <= 0.01
    assert 0.1 < out["nominal_band_error"] <= 0.2
    # the error over the box is reported too (a new user took the nominal one for it)
    assert out["band_error"] >= out["nominal_band_error"]
    assert 0 <= out["margin"] <= out["checked_margin"]  # the least of the two checks
    d = Design(P, Controller("seff-spring", KD, P=out["P"], D=out["D"],
                             force_gain=out["force_gain"],
                             velocity_gain=out["velocity_gain"]))
    assert out["nominal_band_error"] == pytest.approx(worst_error(d), rel=1e-12)


# The free-filter-gain designs of docs/robustness.md (family paper+gains+filter, found by a
# continuation search from the paper+gains design): log10 f_motor, log10 zeta, the f_ext
# gain factor, the xdot_l gain offset [N s/m], then the 10 log factors on M.
FILTER_DESIGNS = {
    (2.0, 0.0925): [1.2425566899031173, -0.3625302602377809, 2.0170597507158226,
                    -18.78334979322952, 0.2794677753605266, 6.500347548287323,
                    0.43458784106358017, 4.2361923135876225, 0.11315204290389441,
                    -0.35743544038951214, 0.317197139670514, -257.6662018014366,
                    1.0045777343767073, 0.13798234784729502],
    (1.0, 0.25): [1.1490297343828009, 0.19422709805737448, 1.3355778340723217,
                  112.01419432711069, 0.4201733547315276, 2.355623534500678,
                  -0.9965548938842368, 3.661262866360043, -0.7150006766575994,
                  -0.5239131350489692, 1.0695020331145297, -29.630152301195388,
                  -2.5043997742400492, 0.15960263323617258],
}


@pytest.mark.slow
@pytest.mark.parametrize(("k_factor", "delta"), list(FILTER_DESIGNS))
def test_free_filter_gain_designs_hold_what_the_docs_claim(k_factor: float,
                                                           delta: float) -> None:
    x = FILTER_DESIGNS[(k_factor, delta)]
    cand = robust.Candidate(10.0 ** x[0], 10.0 ** x[1], NoiseSpec(), force_factor=x[2],
                            velocity_offset=x[3], filter_log_factors=tuple(x[4:]))
    kd = k_factor * P.k
    for pts in (robust.points(P, delta, 16), robust.points(P, delta, 50, seed=777)):
        s = robust.score(P, kd, cand, pts, 1e-3, _limit(kd))
        assert s.margin >= 0.0 and s.stiffness_error <= robust.STIFFNESS_TOLERANCE, s
    # ... and not with the Kalman gain: the filter factors carry it
    plain = robust.Candidate(10.0 ** x[0], 10.0 ** x[1], NoiseSpec(), force_factor=x[2],
                             velocity_offset=x[3])
    assert robust.score(P, kd, plain, robust.points(P, delta, 0), 1e-3,
                        _limit(kd)).margin < 0


def test_coordinates_invert_the_candidate() -> None:
    base = NoiseSpec()
    for name in ("paper", "paper+noise", "paper+gains", "paper+gains+filter",
                 "motor-disturbance+noise", "ramp+noise"):
        fam = robust.FAMILIES[name]
        n_filter = 10 if fam.free_filter else 0
        x = np.array([1.2, -0.3] + ([0.5, -1.0] if fam.tune_noise else [])
                     + ([2.0, -12.5] if fam.free_gains else [])
                     + list(np.linspace(-1, 1, n_filter)))
        cand = robust._candidate(x, base, fam)
        np.testing.assert_allclose(robust._coordinates(cand, fam, base), x, rtol=1e-12,
                                   atol=1e-12)


def test_a_failed_check_steps_down_to_a_delta_found_robust(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """The search finds robust designs up to ±2.75 % (ladder 1, 2 %, then bisection), the
    fresh check fails at 2.75 % and passes at 2 %: the answer is 2 % with the design found
    there, not 1.75 % (one resolution below 2.75 %, skipping the 2 % already found robust:
    a new user's report)."""
    searched: list[float] = []

    def score(margin: float) -> robust.Score:
        return robust.Score(margin, 0.5, 0.0, 0)

    def fake_search(design: Design, delta: float, *args: object,
                    **kwargs: object) -> tuple[robust.SearchResult, np.ndarray]:
        searched.append(delta)
        cand = robust.Candidate(10.0 + delta, 1.0, NoiseSpec())
        return (robust.SearchResult(delta, cand, score(1.0 if delta <= 0.028 else -1.0), 1),
                np.array([delta]))

    def fake_check(design: Design, result: robust.SearchResult,
                   **kwargs: object) -> robust.Score:
        return score(-1.0 if result.delta > 0.021 else 0.5)

    monkeypatch.setattr(robust, "search", fake_search)
    monkeypatch.setattr(robust, "check", fake_check)
    out = robust.largest_delta(Design(P, Controller("seff-spring", KD)), robust.FAMILIES["paper"],
                               resolution=0.01, ladder=(0.01, 0.02, 0.05))
    assert out.delta == 0.02
    assert out.result is not None and out.result.candidate.f_motor_hz == 10.02
    # 2 % searched once (the ladder; its design reused), nothing between 1 % and 2 %
    assert searched.count(0.02) == 1 and not any(0.01 < d < 0.02 for d in searched)
    assert out.checked is not None and out.checked.margin == 0.5


def test_the_refusal_suggests_a_tolerance_larger_than_the_one_given() -> None:
    """After --band-tolerance 20 % the advice is not 'e.g. 20%' again (issue 24)."""
    from types import SimpleNamespace

    from sea_codegen.analysis.tuning.fallback import BAND_TOLERANCE, Fallback, larger
    from sea_codegen.cli.tune import ROBUST_BAND_TOLERANCE

    assert ROBUST_BAND_TOLERANCE == BAND_TOLERANCE  # the help text's is the library's
    assert [larger(t) for t in (10, 20, 7.5, 35)] == ["20", "40", "15", "70"]
    score = SimpleNamespace(margin=-0.5, band_error=0.3)
    unstable = SimpleNamespace(margin=-1e4, band_error=math.inf)
    message = Fallback(SimpleNamespace(score=unstable), unstable, 33, 0.2, (0.1, 10.0), 0.1,
                       KD).refusal("no P, D", "sea-codegen", "--design d.toml")
    assert "the best reaches unstable or too slow a mode" in message
    assert "holds at ±20 %" in message and "robustness --design d.toml" in message
    for tol, hint in ((0.1, "e.g. 20%"), (0.2, "e.g. 40%")):
        found = Fallback(SimpleNamespace(score=score), score, 33, 0.05, (0.1, 10.0), tol, KD)
        message = found.refusal("no P, D", "sea-codegen", "--params simulation")
        assert f"A larger --band-tolerance ({hint})" in message, message
        assert f"--band-tolerance {100 * tol:g}% --resolution 1%" in message


def test_the_robust_score_runs_each_point_on_the_true_actuators() -> None:
    """score's hardware: every believed set on each actuator; the margin is the least."""
    from sea_codegen.analysis.tuning.families import Candidate, points
    from sea_codegen.analysis.tuning.robust import score
    from sea_codegen.design import Hardware, NoiseSpec

    sim = SeaParams.preset("simulation")
    cand = Candidate(14.0, 1.3, NoiseSpec(), force_factor=1.5, velocity_offset=8.0)
    believed = points(sim, 0.02, 0)
    args = (sim, 2 * sim.k, cand, believed, 1e-3, 0.999)
    ideal = score(*args)
    late = score(*args, hardware=(Hardware(delay=3e-4),))
    both = score(*args, hardware=(Hardware(), Hardware(delay=3e-4)))
    assert ideal.margin > 0 > late.margin
    assert both.margin == late.margin and both.stiffness_error == ideal.stiffness_error


def test_robustness_names_the_bench_it_searched_on(capsys: pytest.CaptureFixture[str]
                                                    ) -> None:
    """A full tick of delay at 2k: the paper's family holds not even without model error,
    and the refusal says on what actuator."""
    assert main(["robustness", "--params", "simulation", "--k-des", "2k", "--delay", "1ms",
                 "--family", "paper", "--resolution", "10%", "--draws", "0"]) == 2
    err = capsys.readouterr().err.splitlines()[-1]
    assert err.startswith("sea-codegen: error: no paper design renders k_des = 7716 N/m "
                          "stably and passively even without model error on an actuator "
                          "with a delay of 1 ms the step predicts over (best ")


@pytest.mark.parametrize(("name", "preset", "sensors", "least"), [
    ("sensors_2k_design.toml", "simulation", ("motor_encoder", "load_accel", "load_encoder"),
     0.5),
    ("sensors_2k_experiment_design.toml", "experiment", ("motor_encoder", "load_encoder"),
     0.02),
])
def test_the_two_encoder_design_at_2k_holds_at_every_corner_of_20_percent(
        name: str, preset: str, sensors: tuple[str, ...], least: float) -> None:
    """Issue 27's goal: examples/sensors_2k_design.toml (what `tune --params simulation
    --k-des 2k --uncertainty 20% --sensors motor_encoder,load_accel,load_encoder` writes;
    on the experiment preset the motor and load encoders alone suffice) is stable within
    the tuner's decay margin and passive up to Nyquist at all 32 corners of ±20 %
    (analysis, dense grids), and simulated (NumPy reference, the Sec. 6 chirp) at the
    corner of the least margin and at the one of the largest radius it stays stable, its
    port taking in energy; at ±25 % it no longer holds everywhere."""
    from pathlib import Path

    from sea_codegen.analysis.fidelity import DEFAULT_BAND_HZ, rho_limit, verify
    from sea_codegen.designfile import load_design
    from sea_codegen.params import box_corners
    from sea_codegen.sim.loop import spectral_radius
    from sea_codegen.sim.run import Scenario, port_energy, simulate

    root = Path(__file__).resolve().parent.parent
    d = load_design(root / "examples" / name)
    p = SeaParams.preset(preset)
    assert d.estimator.sensors.names == sensors
    assert d.require_controller().k_des == 2 * p.k and d.sea == p
    corners = box_corners(p, {f: 0.2 for f in FIELDS})[1:]
    assert len(corners) == 32
    limit = rho_limit(d)
    radii = [spectral_radius(d.replace(sea=c), p) for c in corners]
    margins = [verify(d, [c], DEFAULT_BAND_HZ).re_min for c in corners]
    assert max(radii) <= limit and min(margins) > least
    for i in (int(np.argmin(margins)), int(np.argmax(radii))):
        res = simulate(d.replace(sea=corners[i]), Scenario(plant=p, duration=2.0), "numpy")
        assert res.stable and port_energy(res).least >= 0.0
    wider = box_corners(p, {f: 0.25 for f in FIELDS})[1:]
    assert min(verify(d, wider, DEFAULT_BAND_HZ).re_min, 0.0) < 0.0 or max(
        spectral_radius(d.replace(sea=c), p) for c in wider) > limit


def test_the_load_encoder_family_is_the_designs_set_with_a_load_encoder() -> None:
    """Issue 27: robustness's load-encoder family, once an analysis-only variant, adds the
    load encoder to the design's sensor set; its design is written with that set."""
    fam = robust.FAMILIES["load-encoder+noise"]
    assert fam.name == "load-encoder+noise" and fam.tune_noise
    assert fam.noise(NoiseSpec()).sensors.names == ("motor_encoder", "load_accel",
                                                    "load_encoder")
    two = NoiseSpec(sensors=("motor_encoder", "load_encoder"), load_encoder_step=2e-7)
    assert fam.noise(two) == two  # already there
    assert robust.FAMILIES["paper"].noise(two) is two
    d = Design(P, Controller("seff-spring", KD))
    res = robust.largest_delta(d, replace(fam, tune_noise=False), resolution=0.2, draws=0,
                               ladder=(0.2,))
    assert res.delta == pytest.approx(0.2)
    written = res.design(d)
    assert written is not None
    assert written.estimator.sensors.names == ("motor_encoder", "load_accel", "load_encoder")


@pytest.mark.slow
@pytest.mark.parametrize(("name", "preset"), [("sensors_2k_design.toml", "simulation"),
                                              ("sensors_2k_experiment_design.toml",
                                               "experiment")])
def test_the_goal_holds_with_the_generated_c_on_every_corner_plant(name: str,
                                                                   preset: str) -> None:
    """Issue 27, item 5, verified by the generated C (item 3): the design's own C step
    (host, cffi; double), built once, in closed loop with each of the 32 corner plants of
    ±20 % (the Sec. 6 chirp, 2 s, the design's sensors simulated): every tick OK, stable,
    the load port never gives back more energy than it took in (least running energy 0),
    the rendered stiffness off by the k error only (within 25 % of k_des). About 7 s for
    the 32 runs once the C is built (the build, about 40 s, is cached)."""
    from sea_codegen.designfile import load_design
    from sea_codegen.params import box_corners
    from sea_codegen.sim.run import Scenario, fit_impedance, port_energy, simulate

    d = load_design(Path(__file__).resolve().parent.parent / "examples" / name)
    p = SeaParams.preset(preset)
    assert d.sea == p and not d.estimator.sensors.is_paper
    k_des = d.require_controller().k_des
    corners = box_corners(p, {f: 0.2 for f in FIELDS})[1:]
    assert len(corners) == 32
    for c in corners:
        res = simulate(d, Scenario(plant=c, duration=2.0), "c")
        assert res.stable and np.all(res.status == 0), c
        assert port_energy(res).least >= 0.0, c
        assert abs(fit_impedance(res).k / k_des - 1.0) < 0.25, c
