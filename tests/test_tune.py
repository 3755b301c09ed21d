"""The gain tuner over a box of model errors (sampled-data passivity)."""

from __future__ import annotations

import dataclasses
import json
import math
import shlex
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from sea_codegen import __version__, designfile
from sea_codegen.analysis import passivity
from sea_codegen.analysis import tuning as tune
from sea_codegen.cli import main
from sea_codegen.design import Controller, Design
from sea_codegen.designfile import load_design
from sea_codegen.errors import GainError
from sea_codegen.params import FIELDS, SeaParams, box_corners
from sea_codegen.sim.loop import assemble_loop, sampled_impedance

P = SeaParams.preset("simulation")


def test_box_has_every_corner() -> None:
    corners = box_corners(P, {"k": 0.2, "M_l": 0.1})
    assert len(corners) == 5
    ks = sorted({c.k for c in corners})
    assert ks == pytest.approx([0.8 * P.k, P.k, 1.2 * P.k])
    with pytest.raises(GainError, match="unknown parameter"):
        box_corners(P, {"mass": 0.1})
    with pytest.raises(GainError, match=r"\[0, 100\)"):
        box_corners(P, {"k": 1.5})


def test_recommendation_is_stable_and_passive_at_every_corner() -> None:
    unc = {n: 0.05 for n in FIELDS}
    r = tune.tune(Design(P, Controller("seff-spring", P.k)), unc)
    assert r.stable and r.passive and r.margin > 0 and r.reason == ""
    w = np.logspace(-1, math.log10(math.pi / 1e-3), 300)  # a denser grid than the tuner's
    for ctrl in box_corners(P, unc):
        design = Design(ctrl, Controller("seff-spring", P.k, None, r.P, r.D))
        A = assemble_loop(design, plant=P).A
        assert np.max(np.abs(np.linalg.eigvals(A))) < 1
        assert np.min(sampled_impedance(design, w, plant=P).real) > 0


def test_unreachable_request_says_why(capsys: pytest.CaptureFixture[str]) -> None:
    """The P, D stage's refusal (the free-gains fallback's own, which takes 13 s more here,
    is tests/test_robust_design.py's)."""
    assert main(["tune", "--params", "simulation", "--k-des", "2k", "--uncertainty",
                 "20%", "--json", "--no-robust"]) == 2
    out = json.loads(capsys.readouterr().out)
    assert out["stable"] is False and out["passive"] is False and out["margin"] is None
    assert "lower k_des" in out["reason"]
    assert {"P", "D", "k_des", "margin", "stable", "passive"} <= set(out)


def test_cli_plot_and_bad_uncertainty(tmp_path: Path,
                                      capsys: pytest.CaptureFixture[str]) -> None:
    png, toml = tmp_path / "region.png", tmp_path / "tuned.toml"
    argv = ["tune", "--params", "simulation", "--k-des", "k", "--uncertainty", "k=3%",
            "--plot", str(png), "--out", str(toml)]
    assert main(argv) == 0
    assert png.stat().st_size > 1000
    out = capsys.readouterr().out
    assert "passive over the box" in out
    assert out.splitlines()[-2:] == [f"figure: {png}", f"design: {toml}"]
    # the design file says how it was made, and reads back to the design tune recommends
    text = toml.read_text(encoding="utf-8")
    lines = text.splitlines()
    assert lines[2] == f"# Made by: sea-codegen {shlex.join(argv)} (sea-codegen {__version__})"
    assert lines[3].startswith("#   which reported: objective") and "margin min Re I" in lines[3]
    assert load_design(toml).require_controller().P is not None
    assert main(["tune", "--params", "simulation", "--k-des", "k", "--uncertainty",
                 "k=30"]) == 2
    assert "percentage" in capsys.readouterr().err


def test_bic_where_passive_limit_finds_it_passive_is_tuned_passive() -> None:
    """passive-limit finds BIC passive at 1.25k on the simulation preset (its grid's
    tuning: min Re I 1.82 N s/m); tune refused it ("no tuning keeps Re I >= 0", best
    -0.085): the dense check's frequencies made the first grid's neighbourhood
    infeasible, and the local search never left it. With the grid run again, tune returns
    a stable, passive BIC, and the sampled loop's impedance on a grid of its own (not the
    tuner's) agrees: Re I >= 0 up to Nyquist."""
    kd = passivity.max_passive_kdes(Design(P, Controller("bic", P.k)), "bic")[0]
    assert kd == pytest.approx(1.25 * P.k)
    r = tune.tune(Design(P, Controller("bic", kd)))
    assert r.accepted and r.stable and r.passive, r.reason
    w = 2 * np.pi * np.linspace(0.05, 0.5 / r.design.Ts, 20_001)
    assert float(np.min(sampled_impedance(r.design, w).real)) >= 0.0
    assert r.objective < 0.1  # within the default band tolerance


def test_sampled_loop_limits_passivity_more_for_bic_af_than_seff() -> None:
    """In continuous time both are passive for every k_des; in the 1 kHz loop SEFF keeps
    passivity to a higher k_des than BIC-AF (simulation preset)."""
    k_seff, _ = passivity.max_passive_kdes(Design(P), "seff-spring", multiples=(1.0, 2.0, 3.0))
    k_af, trials = passivity.max_passive_kdes(Design(P), "bic-af", multiples=(1.0, 2.0))
    assert k_seff >= 2 * P.k > k_af >= P.k
    assert trials[1]["min_re"] < 0


def test_refusal_in_text_is_one_error_line(monkeypatch: pytest.MonkeyPatch,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    """Without --json the refusal is the CLI's one line `sea-codegen: error: ...`, exit 2."""
    from sea_codegen.analysis import tuning

    best = tuning.tune(Design(P, Controller("seff-spring", P.k)))
    refused = dataclasses.replace(best, passive=False,
                                  reason="stable, but not passive: lower k_des")
    monkeypatch.setattr(tuning.Tuner, "run", lambda self: refused)
    assert main(["tune", "--params", "simulation", "--k-des", "k"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err == "sea-codegen: error: stable, but not passive: lower k_des\n"


def test_the_report_begins_with_the_bench_it_tuned_for(
        capsys: pytest.CaptureFixture[str]) -> None:
    """A declared delay: the report's first line says the step predicts over it (as
    robustness and passive-limit do; docs/hardware.md said tune's did, and it did not say
    the delay at all); the ideal actuator's report begins with P, D as before."""
    assert main(["tune", "--params", "simulation", "--k-des", "k", "--delay", "0.25Ts"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == "actuator: a delay of 0.25 ms the step predicts over"
    assert lines[1].startswith("P = ")
    assert main(["tune", "--params", "simulation", "--k-des", "k"]) == 0
    assert capsys.readouterr().out.startswith("P = ")


def test_the_command_does_not_change_its_arguments(monkeypatch: pytest.MonkeyPatch) -> None:
    """`tune`'s handler reads its Namespace and writes nothing into it (issue 25): the
    --band-tolerance default is a value passed on to the one library call, and the
    parsed options reach it as given."""
    import copy

    from sea_codegen.cli import build_parser
    from sea_codegen.cli.tune import run

    class CalledError(Exception):
        pass

    seen: dict[str, Any] = {}

    def stand_in(*args: Any, **kwargs: Any) -> None:
        seen.update(kwargs, args=args)
        raise CalledError

    monkeypatch.setattr(tune, "tune_request", stand_in)
    args = build_parser().parse_args(["tune", "--params", "simulation", "--k-des", "k",
                                      "--uncertainty", "5%", "--u-noise-max", "0.5"])
    before = copy.deepcopy(vars(args))
    with pytest.raises(CalledError):
        run(args)
    assert vars(args) == before
    assert seen["band_tolerance"] == 0.1 and seen["robust"] is True
    _, uncertainty, band, noise, options = seen["args"]
    assert uncertainty == dict.fromkeys(FIELDS, 0.05) and band == (0.1, 10.0)
    assert noise == tune.NoiseBudget(0.5, None) and options.passive


def test_reported_objective_is_the_recomputed_impedance_error() -> None:
    """The worst error and the margin the tuner reports are the sampled-impedance error and
    Re I of the design it returns, recomputed through the public loop and the target typed
    out here: at the frequency it names, and no grid, however dense, finds them worse."""

    def target_impedance(design: Design, w: np.ndarray) -> np.ndarray:
        c = design.require_controller()
        b = design.sea.B_l if c.b_des is None else c.b_des
        return np.asarray(design.sea.M_l * 1j * w + b + c.k_des / (1j * w))

    def error(design: Design, w: np.ndarray) -> np.ndarray:
        T = target_impedance(design, w)
        return np.asarray(np.abs(sampled_impedance(design, w) - T) / np.abs(T))

    for law, kf, bf in (("seff-spring", 2.0, None), ("seff-voigt", 0.5, 0.5), ("bic-af", 1.0,
                                                                            None)):
        c = Controller(law, kf * P.k, None if bf is None else bf * P.B_l)  # type: ignore[arg-type]
        r = tune.tune(Design(P, c), band_hz=(0.2, 8.0))
        assert r.objective == pytest.approx(float(error(r.design, np.array(
            [2 * np.pi * r.objective_hz]))[0]), rel=1e-9, abs=1e-15)
        assert r.margin == pytest.approx(float(sampled_impedance(
            r.design, np.array([2 * np.pi * r.margin_hz]))[0].real), rel=1e-9, abs=1e-12)
        for n in (30, 300, 3000):  # the tuner's grid, and denser ones
            wd = 2 * np.pi * np.logspace(math.log10(0.2), math.log10(8.0), n)
            assert float(np.max(error(r.design, wd))) <= r.objective * (1 + 1e-12)
        wn = np.logspace(-1, math.log10(0.999 * math.pi / r.design.Ts), 20000)
        assert float(np.min(sampled_impedance(r.design, wn).real)) >= r.margin - 1e-12
        assert r.stable and r.passive and r.accepted


def test_no_passive_drops_the_constraint_and_says_so(capsys: pytest.CaptureFixture[str]
                                                     ) -> None:
    """BIC-AF at 2k cannot be passive at 1 kHz (passive-limit: 1.25k); with --no-passive
    the tuner answers and says that passivity was not required."""
    assert main(["tune", "--params", "simulation", "--law", "bic-af", "--k-des", "2k"]) == 2
    assert "Re I(jw) >= 0" in capsys.readouterr().err
    assert main(["tune", "--params", "simulation", "--law", "bic-af", "--k-des", "2k",
                 "--no-passive"]) == 0
    out = capsys.readouterr().out
    assert "passivity not required (--no-passive): NOT passive" in out
    assert "objective: worst |I - I_target|/|I_target|" in out


def test_answer_on_a_search_bound_is_reported(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(tune.tuner, "ZETA_BOUNDS", (0.1, 0.12))
    r = tune.tune(Design(P, Controller("seff-spring", P.k)))
    assert any(b.startswith("zeta") for b in r.on_boundary), r.on_boundary
    monkeypatch.undo()
    free = tune.tune(Design(P, Controller("seff-spring", P.k)))
    assert free.on_boundary == () or "zeta" not in " ".join(free.on_boundary)


def test_noise_budget_and_force_psd_search() -> None:
    d = Design(P, Controller("seff-spring", 2 * P.k))
    free = tune.tune(d)
    budget = 0.5 * free.u_noise
    tight = tune.tune(d, u_noise_max=budget)
    assert (tight.accepted and tight.u_noise <= budget) or "noise-driven u RMS" in tight.reason
    assert tight.objective >= free.objective  # a budget can only cost fidelity
    psd = tune.tune(d, tune_force_psd=True)
    lo, hi = tune.PSD_FACTOR_BOUNDS
    default = d.estimator.force_psd_for(0)
    assert psd.force_psd is not None and lo * default <= psd.force_psd <= hi * default
    assert psd.objective <= free.objective * (1 + 1e-6)  # a superset of the search space
    assert psd.design.estimator.force_psd == psd.force_psd


@pytest.mark.slow
def test_random_actuators_render_k_within_1pct_when_stable() -> None:
    """Not tuned to the preset: 20 random actuators (masses 0.2-5 kg, k 1e3-3e4 N/m), SEFF
    at k_des = 0.5k, k, 2k; whenever the tuner says stable, the simulated run (Sec. 6 chirp,
    quantised encoder, accelerometer noise) renders k within 1 %."""
    from sea_codegen.sim.run import Scenario, fit_impedance, simulate

    rng = np.random.default_rng(2026)
    worst, stable, total = 0.0, 0, 0
    for _ in range(20):
        p = SeaParams(M_m=float(np.exp(rng.uniform(np.log(0.2), np.log(5)))),
                      B_m=float(rng.uniform(0, 30)),
                      M_l=float(np.exp(rng.uniform(np.log(0.2), np.log(5)))),
                      B_l=float(rng.uniform(0.5, 15)),
                      k=float(np.exp(rng.uniform(np.log(1e3), np.log(3e4)))))
        for kf in (0.5, 1.0, 2.0):
            total += 1
            r = tune.tune(Design(p, Controller("seff-spring", kf * p.k)))
            if not r.stable:
                continue
            stable += 1
            res = simulate(r.design, Scenario(), backend="numpy")
            assert res.stable
            err = abs(fit_impedance(res).k / (kf * p.k) - 1)
            worst = max(worst, err)
            assert err <= 0.01, (p, kf, r)
    assert stable >= 0.8 * total  # measured: 59 of 60, worst 0.73 %


def test_without_uncertainty_nothing_is_said_of_a_box(capsys: pytest.CaptureFixture[str]
                                                      ) -> None:
    """No --uncertainty: the report says the design holds without model error, not 'over
    the box' (a new user read a box into it)."""
    assert main(["tune", "--params", "simulation", "--k-des", "k"]) == 0
    out = capsys.readouterr().out
    assert "box" not in out.replace("--uncertainty: over a box", "")
    assert "stable and passive without model error (--uncertainty: over a box)" in out


def test_region_plot_covers_the_search_and_marks_the_answer(tmp_path: Path) -> None:
    from sea_codegen.analysis.tuning import ZETA_BOUNDS, f_motor_bounds
    from sea_codegen.analysis.tuning.region import region_figure

    unc = {"k": 0.03}
    r = tune.tune(Design(P, Controller("seff-spring", P.k)), unc)
    fig = region_figure(r, tmp_path / "r.png", unc, n=8)
    assert (tmp_path / "r.png").stat().st_size > 1000
    ax = fig.axes[0]
    assert ax.get_xlim() == pytest.approx(f_motor_bounds(1e-3))
    assert ax.get_ylim() == pytest.approx(ZETA_BOUNDS)
    stars = [ln for ln in ax.get_lines() if ln.get_marker() == "*"]
    assert len(stars) == 1
    assert stars[0].get_xdata()[0] == pytest.approx(r.f_motor_hz)
    assert stars[0].get_ydata()[0] == pytest.approx(r.zeta)
    title = ax.get_title()
    assert "k ±3 %" in title and "{" not in title and "':" not in title  # no dict repr
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any(lab.startswith("recommended: P = ") for lab in labels)
    assert any("unstable" in lab for lab in labels)
    assert not [ln for ln in ax.get_lines() if ln.get_marker() == "o"]  # no second mark


def test_region_plot_marks_a_free_gains_design_and_says_so(tmp_path: Path) -> None:
    """The star is the design the command returns: a free-gains one (the tune fallback's)
    sits at its own motor mode, with a label saying the plane cannot show its law, and
    the P, D tuner's best is marked hollow beside it; a refusal draws no star."""
    from sea_codegen.analysis.tuning.region import motor_mode, region_figure

    r = tune.tune(Design(P, Controller("seff-spring", P.k)), {"k": 0.03})
    free = r.design.with_controller(Controller("seff-spring", P.k, P=30000.0, D=4000.0,
                                               force_gain=0.7, velocity_gain=12.0))
    fig = region_figure(r, tmp_path / "f.png", {"k": 0.03}, n=6, returned=free,
                        note="free-gains fallback")
    ax = fig.axes[0]
    (star,) = [ln for ln in ax.get_lines() if ln.get_marker() == "*"]
    (hollow,) = [ln for ln in ax.get_lines() if ln.get_marker() == "o"]
    f, z = motor_mode(free)
    assert (star.get_xdata()[0], star.get_ydata()[0]) == pytest.approx((f, z))
    w = 2 * np.pi * f  # the inverse of default_tuning
    assert (P.M_m * w**2 - P.k, 2 * z * P.M_m * w - P.B_m) == pytest.approx((30000, 4000))
    assert (hollow.get_xdata()[0], hollow.get_ydata()[0]) == pytest.approx((r.f_motor_hz,
                                                                            r.zeta))
    assert star.get_label().startswith("recommended: P = 3e+04 N/m, D = 4000 N s/m "
                                       "(free-gains fallback)")
    assert "force_gain = 0.7" in star.get_label() and "cannot show" in star.get_label()
    assert hollow.get_label().startswith("best P, D alone: P = ")
    fig = region_figure(dataclasses.replace(r, reason="stable, but not passive: lower it"),
                        tmp_path / "g.png", n=4, returned=None)
    lines = fig.axes[0].get_lines()
    assert [ln.get_marker() for ln in lines] == ["o"]
    assert lines[0].get_label().startswith("best P, D alone (stable, but not passive): P = ")


# an actuator whose target resonance sqrt(k_des/M_l) = 9.19 Hz lies inside the 0.1-10 Hz
# band, between the tuner's 30 grid points (a new user's, whose report found the error
# there and a Re I < 0 between the passivity grid's points)
MINE = SeaParams(M_m=0.5, B_m=20.0, M_l=1.2, B_l=3.0, k=8000.0)


def test_verify_finds_the_extremes_between_the_grid_points() -> None:
    from sea_codegen.analysis.fidelity import target_resonance, verify

    d = Design(MINE, Controller("seff-spring", 4000.0, P=20000.0, D=60.0))
    v = verify(d, [MINE], (0.1, 10.0))
    w = 2 * np.pi * np.logspace(-1, 1, 50000)
    T = MINE.M_l * 1j * w + MINE.B_l + 4000.0 / (1j * w)
    err = np.abs(sampled_impedance(d, w) - T) / np.abs(T)
    assert float(err.max()) <= v.error * (1 + 1e-9)
    assert v.error == pytest.approx(float(err.max()), rel=1e-4)
    assert v.error_hz == pytest.approx(target_resonance(MINE.M_l, 4000.0) / (2 * np.pi),
                                       rel=0.05)
    wn = np.logspace(-1, math.log10(0.999 * math.pi / d.Ts), 50000)
    re = sampled_impedance(d, wn).real
    assert float(re.min()) >= v.re_min - 1e-12
    assert v.re_min == pytest.approx(float(re.min()), rel=1e-4, abs=1e-9)


def test_tune_reports_the_error_at_the_targets_resonance() -> None:
    r = tune.tune(Design(MINE, Controller("seff-spring", 4000.0)))
    w = 2 * np.pi * np.logspace(-1, 1, 20000)
    T = MINE.M_l * 1j * w + MINE.B_l + 4000.0 / (1j * w)
    dense = float(np.max(np.abs(sampled_impedance(r.design, w) - T) / np.abs(T)))
    assert dense <= r.objective * (1 + 1e-9) and r.objective == pytest.approx(dense, rel=1e-3)
    assert 8.5 < r.objective_hz < 10.0
    wn = np.logspace(-1, math.log10(0.999 * math.pi / r.design.Ts), 20000)
    assert float(np.min(sampled_impedance(r.design, wn).real)) >= r.margin - 1e-12
    assert r.passive == (r.margin >= 0)


def test_refusal_names_the_whole_request() -> None:
    r = tune.tune(Design(MINE, Controller("seff-voigt", 4000.0, 400.0)))
    assert not r.accepted
    assert "k_des = 4000 N/m, b_des = 400 N s/m, no model error" in r.reason
    assert "lower k_des or b_des" in r.reason and "uncertainty" not in r.reason


def test_u_max_option_goes_into_the_design_and_the_run(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "d.toml"
    assert main(["tune", "--params", "simulation", "--k-des", "k", "--u-max", "20",
                 "--out", str(out)]) == 0
    assert load_design(out).require_controller().u_max == 20.0
    capsys.readouterr()
    assert main(["simulate", "--design", str(out), "--u-max", "2"]) == 0
    assert "at the limit u_max = 2 N in " in capsys.readouterr().out
    assert main(["simulate", "--design", str(out), "--u-max", "-1"]) == 2
    assert "--u-max: must be a force > 0 in N or 'none'" in capsys.readouterr().err


def test_an_undamped_spring_target_is_refused_with_its_cause() -> None:
    """B_l = 0 and a spring target: the default decay margin was 1 and the tuner said
    "rho_max must be in (0, 1), got None" (an option nobody passed); robustness divided
    by zero. A Voigt target damps it and tunes."""
    from sea_codegen.analysis.fidelity import rho_limit

    bare = SeaParams(M_m=0.5, B_m=0.0, M_l=1.2, B_l=0.0, k=8000.0)
    spring = Design(bare, Controller("seff-spring", 4000.0))
    with pytest.raises(GainError, match=r"has no damping \(b = 0 N s/m, the load damping B_l\)"
                       r".*give the load damping B_l > 0 .*a damped target \(b_des > 0\)"):
        tune.tune(spring)
    assert 0.99 < rho_limit(Design(bare, Controller("seff-voigt", 4000.0, b_des=20.0))) < 1.0


def test_passive_limit_margins_are_the_dense_minimum() -> None:
    """passive-limit's margin of a passive trial is the least Re I of its tuning on any
    grid, however dense (the 150-point grid's alone overstates it between its points)."""
    _, trials = passivity.max_passive_kdes(Design(P), "bic-af", multiples=(0.25, 1.0))
    wn = np.logspace(-1, math.log10(0.999 * math.pi / 1e-3), 40000)
    for t in trials:
        assert t["passive"]
        d = Design(P, Controller("bic-af", t["k_des"], P=t["P"], D=t["D"]))
        dense = float(np.min(sampled_impedance(d, wn).real))
        assert t["min_re"] <= dense + 1e-6 * abs(dense)
        assert t["min_re"] == pytest.approx(dense, rel=1e-4)


def test_band_tolerance_unused_is_said(capsys: pytest.CaptureFixture[str]) -> None:
    """--band-tolerance holds only the free-gains fallback: when P, D hold, a note says the
    option was not used (it was silently accepted)."""
    assert main(["tune", "--params", "simulation", "--k-des", "k",
                 "--band-tolerance", "20%"]) == 0
    assert "note: --band-tolerance not used" in capsys.readouterr().out
    assert main(["tune", "--params", "simulation", "--k-des", "k"]) == 0
    assert "--band-tolerance" not in capsys.readouterr().out


def test_a_stable_but_slow_best_is_said_so_and_rho_max_relaxes_it(
        capsys: pytest.CaptureFixture[str]) -> None:
    """A stiff Voigt target on a light actuator (a new user's rotary joint in linear form):
    the best tuning is stable but a mode decays slower than the default margin asks. The
    refusal said 'no tuning keeps the sampled loop stable'; now it says stable but slower,
    with the --rho-max that accepts it; with that, the next constraint (passivity) speaks."""
    rot = SeaParams(M_m=0.012, B_m=0.4, M_l=0.03, B_l=0.08, k=350.0)
    r = tune.tune(Design(rot, Controller("seff-voigt", 150.0, 1.5)))
    assert not r.stable and r.rho_max < 1.0
    assert "the best is stable but slower" in r.reason and "--rho-max 0.98" in r.reason
    args = ["tune", "--params", "simulation", "--k-des", "k", "--json"]
    assert main([*args, "--rho-max", "0.999"]) == 0
    assert json.loads(capsys.readouterr().out)["rho_limit"] == 0.999
    assert main([*args, "--rho-max", "1.5"]) == 2
    assert "--rho-max: must be in (0, 1)" in capsys.readouterr().err


def test_values_far_from_the_actuator_get_a_warning(capsys: pytest.CaptureFixture[str],
                                                    tmp_path: Path) -> None:
    """Issue 24: `--k-des 1.5` (meant 1.5k) and masses typed in grams are used as given,
    with one warning line each naming the likely slip; plain values get none."""
    assert main(["gains", "--params", "simulation", "--k-des", "1.5", "--P", "4000",
                 "--D", "60"]) == 0
    err = capsys.readouterr().err
    assert err.startswith("sea-codegen: warning: --k-des 1.5 is k_des = 1.5 N/m, 0.000389 x "
                          "the spring's k = 3858 N/m: meant 1.5k (a multiple of k)?"), err
    # 100 k is refused as well (P = 4000, D = 60 make its sampled loop unstable: issue 30's
    # honest gain check); the warning comes first, on the value alone
    for k_des, warned, rc in (("38.6", False, 0), ("38.5", True, 0), ("385800", False, 2),
                              ("385900", True, 2), ("1.5k", False, 0)):
        assert main(["gains", "--params", "simulation", "--k-des", k_des, "--P", "4000",
                     "--D", "60"]) == rc, k_des
        err = capsys.readouterr().err
        assert ("warning" in err) == warned, k_des
        assert ("the sampled loop (Ts = 0.001 s) is unstable" in err) == (rc == 2), k_des
    # the actuator's spring mode (16.56 Hz here) against 250 Hz (half of Nyquist) and 0.3 Hz
    assert P.plausibility(1e-3) == [] and SeaParams.preset("experiment").plausibility(1e-3) == []
    assert P.scaled(M_m=0.0044, M_l=0.0044).plausibility(1e-3) == []  # 249.6 Hz
    (fast,) = P.scaled(M_m=0.0043, M_l=0.0043).plausibility(1e-3)  # 252.5 Hz
    assert "spring mode sqrt(k (1/M_m + 1/M_l))/2pi = 252.5 Hz is above 0.5 x" in fast
    assert "(masses typed in g?)" in fast
    assert P.scaled(M_m=3000, M_l=3000).plausibility(1e-3) == []  # 0.3023 Hz
    (slow,) = P.scaled(M_m=3100, M_l=3100).plausibility(1e-3)  # 0.2974 Hz
    assert "= 0.2974 Hz is below 0.3 Hz" in slow
    grams = tmp_path / "grams.toml"
    grams.write_text("[sea]\nM_m = 1.793e-3\nB_m = 2.008e-3\nM_l = 0.445e-3\n"
                     "B_l = 4.933e-3\nk = 3858\n", encoding="utf-8")
    # the warning, then the refusal: no sampled loop controls a mode above Nyquist
    assert main(["gains", "--params", str(grams), "--k-des", "k", "--P", "4000",
                 "--D", "60"]) == 2
    (line, refused) = capsys.readouterr().err.splitlines()
    assert line.startswith("sea-codegen: warning: the actuator's spring mode") and "523.6" in line
    assert refused.startswith("sea-codegen: error: k_des = 3858 N/m") and "unstable" in refused


def test_a_new_target_drops_the_designs_free_gains_with_a_warning(
        capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    """tune --design FREE --k-des OTHER: the free gains, tuned for the design's k_des only,
    are not carried into the new tuning silently (issue 24, item 4); for the design's own
    target they stay."""
    free = designfile.save(Design(P, Controller("seff-spring", 2 * P.k, P=7893.13, D=234.0,
                                                force_gain=1.5, velocity_gain=-4.8)),
                           tmp_path / "free.toml")
    out = tmp_path / "k.toml"
    assert main(["tune", "--design", str(free), "--k-des", "k", "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert ("warning: the design's free gains (force_gain = 1.5, velocity_gain = -4.8 N s/m) "
            "were tuned for seff-spring k_des = 7716 N/m only: tuning seff-spring k_des = "
            "3858 N/m from the law (15) without them") in err
    c = load_design(out).require_controller()
    assert (c.k_des, c.force_gain, c.velocity_gain) == (P.k, 1.0, 0.0)


# ---------------------------------------------------------------------------------------
# The actuator on the bench (issue 26)
# ---------------------------------------------------------------------------------------
def test_a_declared_delay_is_tuned_for() -> None:
    """The tuning of the ideal actuator at 2k is unstable with 0.5 ms between sampling and
    the force acting; told the delay, the step predicts over it and the tuner finds a
    passive one (no model error; margin 0.34 N s/m), whose gains need the step's
    prediction: on the same bench with a step not told the delay the loop is unstable
    (spectral radius 1.94)."""
    from sea_codegen.analysis.fidelity import verify
    from sea_codegen.design import Hardware

    base = Design(P, Controller("seff-spring", 2 * P.k))
    bench = Hardware(delay=5e-4)
    ideal = tune.tune(base)
    assert ideal.accepted
    assert assemble_loop(ideal.design, hardware=bench).spectral_radius > 1.0
    late = tune.tune(base.replace(hardware=bench))
    assert late.accepted and late.design.hardware == bench
    assert late.margin > 0.3
    assert assemble_loop(late.design).spectral_radius < late.rho_limit
    assert verify(late.design, [P], late.band_hz).re_min == pytest.approx(late.margin,
                                                                           abs=1e-6)
    # ... a tuning that needs the step to know the delay: declared, not only on the plant
    unaware = late.design.replace(hardware=Hardware())
    assert assemble_loop(unaware, hardware=bench).spectral_radius > 1.5


def test_one_tick_declared_at_2k_over_4_percent_is_refused_stable() -> None:
    """Issue 26 item 3: the 2k request over ±4 % one tick late, the delay declared: the
    tuner's P, D loops are stable (the step predicts a tick ahead; not told, the issue's
    free-gains design is unstable there) but none is passive, and the refusal says so and
    that the step predicts over the delay (docs/embedding.md "Timing": the external force
    the step cannot predict)."""
    from sea_codegen.design import Hardware

    design = Design(P, Controller("seff-spring", 2 * P.k), hardware=Hardware(delay=1e-3))
    r = tune.tune(design, dict.fromkeys(("M_m", "B_m", "M_l", "B_l", "k"), 0.04))
    assert not r.accepted and r.rho_max < r.rho_limit
    assert r.reason.startswith("stable, but no tuning keeps Re I(jw) >= 0 up to 500 Hz")
    assert "a delay of 1 ms the step predicts over)" in r.reason
    assert "the step predicts the state over the delay, not the external force" in r.reason
    assert -9.0 < r.margin < -7.0  # (-8.21 N s/m)


def test_the_box_covers_the_delay_and_the_refusal_names_it() -> None:
    from sea_codegen.analysis.fidelity import box, evaluate
    from sea_codegen.design import Hardware

    design = Design(P, Controller("seff-spring", 2 * P.k), hardware=Hardware(delay=5e-4))
    believed, hardware = box(design, {"k": 0.1, "delay": 0.2})
    assert [h.delay for h in hardware] == pytest.approx([5e-4, 4e-4, 6e-4])
    assert len(believed) == 3
    r = tune.tune(design, {"delay": 0.2})
    assert not r.accepted and r.margin < -0.1
    assert ("(SEFF for k_des = 7716 N/m, model errors delay ±20 %, a delay of 0.5 ms the "
            "step predicts over)") in r.reason
    assert "shorten the delay" in r.reason
    # the box's margin is the least of its actuators' (the step knows the declared delay,
    # the plant has each of the box's)
    parts = [evaluate(r.design, [P], r.band_hz, hardware=[h]).re_min for h in hardware]
    whole = evaluate(r.design, [P], r.band_hz, hardware=hardware).re_min
    assert whole == min(parts) < max(parts)
    with pytest.raises(GainError, match="uncertainty of B_l"):
        box(design, {"B_l": 1.2})


def test_tune_takes_the_delay_on_the_command_line(capsys: pytest.CaptureFixture[str]
                                                  ) -> None:
    assert main(["tune", "--params", "simulation", "--k-des", "2k", "--delay", "0.5ms",
                 "--uncertainty", "delay=20%", "--no-robust"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err[0].endswith("tune: grid of 63 motor modes, 2 parameter set(s) on 3 actuators "
                           "(delay, force loop)")
    assert err[-1].startswith("sea-codegen: error: stable, but no tuning keeps Re I(jw) >= 0 ")
    assert "a delay of 0.5 ms the step predicts over" in err[-1]


def test_with_half_a_tick_of_delay_tune_holds_1_5k_over_4_percent(
        capsys: pytest.CaptureFixture[str]) -> None:
    """docs/hardware.md: at 1.5k, ±4 %, a 0.5 ms delay declared: passive, by a hair."""
    assert main(["tune", "--params", "simulation", "--k-des", "1.5k", "--uncertainty", "4%",
                 "--delay", "0.5ms", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["passive"] and 0 < out["margin"] < 0.01
    assert out["load_damping"]["needs_B_l"] is True


def test_a_rotary_joint_with_a_gyroscope_tunes_like_the_other_sets() -> None:
    """Issue 28: the joint of examples/my_joint.toml at 2k with the motor encoder, the
    accelerometer at 0.3 m and a gyroscope: the tuner's loop on that set's filter, stable
    and passive (min Re I 0.41 N m s/rad), the gyroscope's noise in the loop's predicted u
    noise (the same filter, a gyroscope 100 times noisier: over 1.5 times the RMS u)."""
    from sea_codegen.analysis.tuning import tune
    from sea_codegen.design import Controller, NoiseSpec
    from sea_codegen.laws import SEFF_SPRING

    base = designfile.load_design(Path(__file__).resolve().parent.parent / "examples"
                                  / "my_joint.toml")
    names = ("motor_encoder", "load_accel", "load_gyro")
    d = dataclasses.replace(base, estimator=NoiseSpec(sensors=names, accel_radius=0.3),
                            controller=Controller(SEFF_SPRING, 2 * base.sea.k,
                                                  actuator=base.sea.kind))
    r = tune(d)
    assert r.stable and r.passive and r.margin > 0.3
    assert r.design.estimator.sensors.names == names
    # without the gyroscope the margin is a hundredth of it (docs/sensors.md: 0.004)
    pair = tune(dataclasses.replace(d, estimator=NoiseSpec(accel_radius=0.3)))
    assert pair.passive and pair.margin < 0.05 * r.margin
    from sea_codegen.sim.loop import Sensors, assemble_loop
    from sea_codegen.sim.loop_noise import predict_noise

    truth = Sensors.of(r.design)
    assert truth.gyro_variance == 4e-6
    louder = dataclasses.replace(truth, gyro_variance=4e-4)  # the same filter, a noisier gyro
    assert predict_noise(assemble_loop(r.design, sensors=louder))[0] > 1.5 * predict_noise(
        assemble_loop(r.design, sensors=truth))[0]


def test_one_tick_declared_tune_holds_1_5k_over_4_percent(tmp_path: Path,
                                                          capsys: pytest.CaptureFixture[str]
                                                          ) -> None:
    """Issue 26 item 3: one tick late, the delay declared, the tuner returns a design
    stable and passive over ±4 % at 1.5k (margin 0.0005 N s/m; refused while the step did
    not know the delay: best -0.73 N s/m); on the same bench its gains with a step not
    told are not passive."""
    from sea_codegen.design import Hardware
    from sea_codegen.sim.loop import loop_impedance

    out = tmp_path / "late.toml"
    assert main(["tune", "--params", "simulation", "--k-des", "1.5k", "--uncertainty", "4%",
                 "--delay", "1ms", "--json", "--out", str(out)]) == 0
    r = json.loads(capsys.readouterr().out)
    assert r["passive"] and 0 < r["margin"] < 0.01
    late = designfile.load_design(out)
    assert late.hardware.delay == 1e-3
    unaware = assemble_loop(late.replace(hardware=Hardware()), hardware=late.hardware)
    f = np.geomspace(0.1, 499.5, 2000)
    assert unaware.spectral_radius >= 1.0 or loop_impedance(
        unaware, late.sea, 2 * np.pi * f).real.min() < -1.0
