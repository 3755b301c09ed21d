"""``sea-codegen identify`` (:mod:`sea_codegen.analysis.identify` and its modules): round
trips through ``simulate --csv`` with the paper's sensor models, the calibration of the
stated intervals over random actuators, the figure, open-loop and load-driven logs, and the
motor-force excitation ``simulate --excite-u`` added for it.

The bad logs are in tests/test_identify_logs.py.
"""

from __future__ import annotations

import json
import math
import re
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from sea_codegen import designfile
from sea_codegen.analysis.identify.actuator import identify_file
from sea_codegen.analysis.identify.response import NAMES, frequency_response, response
from sea_codegen.analysis.identify.result import Z95
from sea_codegen.cli import main
from sea_codegen.params import SeaParams
from sea_codegen.plant import held_over_sample
from sea_codegen.sim.run import Scenario, simulate
from sea_codegen.sim.signals import multisine
from tests._idlogs import (
    BAND,
    SIM,
    excitation_run,
    identification_design,
    open_loop,
    random_actuator,
    read_columns,
    write_log,
    write_run,
)


def run_cli(capsys: pytest.CaptureFixture[str], argv: list[str]) -> tuple[int, str, str]:
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def errors_pct(params: dict[str, float], true: SeaParams) -> dict[str, float]:
    return {n: 100 * (params[n] - getattr(true, n)) / getattr(true, n) for n in NAMES}


# ---------------------------------------------------------------------------------------
# The round trip: simulate --csv -> identify
# ---------------------------------------------------------------------------------------
def test_round_trip_known_actuator(capsys: pytest.CaptureFixture[str], tmp_path: Path
                                   ) -> None:
    """The simulation preset under the recommended experiment, through both commands."""
    log, toml, png = tmp_path / "id.csv", tmp_path / "identified.toml", tmp_path / "fit.png"
    P, D = (identification_design(SIM).require_controller().P,
            identification_design(SIM).require_controller().D)
    code, out, err = run_cli(capsys, [
        "simulate", "--params", "simulation", "--k-des", "k", "--P", repr(P), "--D", repr(D),
        "--input", "none",
        "--excite-u", "multisine:5,0.5-50", "--duration", "20", "--backend", "numpy",
        "--csv", str(log)])
    assert code == 0, err
    assert "excite:   u += multisine 5 N RMS, 0.5-50 Hz (logged in u)" in out
    start = time.perf_counter()
    code, out, err = run_cli(capsys, ["identify", "--log", str(log), "--out", str(toml),
                                      "--plot", str(png), "--json"])
    seconds = time.perf_counter() - start
    assert code == 0, err
    assert err == ""  # --json: no progress; no warnings for a clean log
    r: dict[str, Any] = json.loads(out)
    assert set(r) >= {"params", "stderr", "fit"}
    err_pct = errors_pct(r["params"], SIM)
    with capsys.disabled():
        print("\nknown actuator (simulation preset): errors "
              + ", ".join(f"{n} {v:+.4f} %" for n, v in err_pct.items())
              + f"; identify {seconds:.1f} s")
    for name in ("M_m", "M_l"):
        assert abs(err_pct[name]) < 2.0
    assert abs(err_pct["k"]) < 1.0
    for name in NAMES:  # within 3 standard errors (one log: the 95 % intervals' coverage
        lo, hi = r["interval95"][name]  # over many is the calibration test's)
        assert abs(r["params"][name] - getattr(SIM, name)) < 3 * r["stderr"][name], (
            name, r["params"][name], r["stderr"][name])
        assert hi - lo == pytest.approx(2 * Z95 * r["stderr"][name])
    delay = r["hardware"]["delay"]  # the ideal actuator: no delay, within 3 std errors
    assert set(r["hardware"]) == {"delay"} and delay["unit"] == "s"
    assert abs(delay["estimate"]) < 3 * delay["stderr"] < 1e-6, delay
    for o in ("x_m", "a_l"):
        assert r["fit"][o]["vaf_fit"] > 95.0 and r["fit"][o]["vaf_holdout"] > 95.0
        assert r["fit"][o]["nrmse_holdout"] < 20.0
    assert r["fit"]["fit_samples"] == 15000 and r["fit"]["holdout_samples"] == 5000
    assert r["fit"]["x_m"]["noise"] == pytest.approx(1e-7 / math.sqrt(12), rel=0.1)
    assert r["fit"]["a_l"]["noise"] == pytest.approx(math.sqrt(0.006), rel=0.1)
    assert r["columns"]["x_m"] == "x_m_enc"  # the encoder, not the true position
    assert "x_l" not in r["columns"]  # the simulator's true load position is not read
    # --out: a [sea] file every command takes, the floats exact
    assert SeaParams.from_toml(toml).as_dict() == r["params"]
    code, out, err = run_cli(capsys, ["gains", "--params", str(toml), "--k-des", "2k",
                                      "--P", "4000", "--D", "60"])
    assert code == 0, err
    # --plot: a PNG
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000


def test_cli_on_a_damaged_log_warns_fits_and_plots(capsys: pytest.CaptureFixture[str],
                                                   tmp_path: Path) -> None:
    """A usable but damaged log (the accelerometer clipped at 80 % of its range, NaN
    samples of both outputs): one warning line each on stderr, the samples left out, the
    estimates still right; the text report; --plot draws measured and fitted responses u ->
    x_m and u -> a_l, magnitude and phase."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cols = read_columns(write_run(tmp_path / "id.csv", SIM, duration=5.0))
    rail = 0.8 * float(np.max(np.abs(cols["a_l"])))
    cols["a_l"] = np.clip(cols["a_l"], -rail, rail)
    cols["a_l"][2000:2030] = np.nan
    cols["x_m_enc"][3000:3010] = np.nan
    log = write_log(tmp_path / "damaged.csv", cols)
    drawn: list[Any] = []
    real_savefig = plt.Figure.savefig

    def keep(fig: Any, *a: Any, **kw: Any) -> None:
        drawn.append(fig)
        real_savefig(fig, *a, **kw)

    plt.Figure.savefig = keep  # type: ignore[method-assign]
    try:
        code, out, err = run_cli(capsys, ["identify", "--log", str(log), "--plot",
                                          str(tmp_path / "fit.png")])
    finally:
        plt.Figure.savefig = real_savefig  # type: ignore[method-assign]
    assert code == 0, err
    warnings = [ln for ln in err.splitlines() if not ln.startswith("[")]
    assert len(warnings) == 3 and all(w.startswith("sea-codegen: warning: ") for w in warnings)
    assert sum("a_l is clipped at" in w for w in warnings) == 1
    assert sum("30 sample(s) of a_l are NaN" in w for w in warnings) == 1
    assert sum("10 sample(s) of x_m are NaN" in w for w in warnings) == 1
    rows = [re.match(r"^\s+(\w+)\s+\[[^\]]*\]\s+(\S+)", ln) for ln in out.splitlines()]
    values = {m[1]: float(m[2]) for m in rows if m and m[1] in NAMES}
    assert set(values) == set(NAMES)
    e = errors_pct(values, SIM)
    assert abs(e["M_m"]) < 2 and abs(e["M_l"]) < 2 and abs(e["k"]) < 1, e
    assert "VAF fit" in out and "held out" in out and "x_m <- x_m_enc" in out
    assert f"figure:   {tmp_path / 'fit.png'}" in out
    assert "; 3 warnings on stderr)" in out
    axes = drawn[0].axes
    assert len(axes) == 4
    titles = [ax.get_title() for ax in axes]
    assert any("u → x_m" in s for s in titles) and any("u → a_l" in s for s in titles)
    for ax in axes:  # measured points (in and outside the band) and the fitted line
        assert len(ax.get_lines()) >= 3
    assert "dB" in axes[0].get_ylabel() and "phase" in axes[2].get_ylabel()


@pytest.mark.slow
def test_intervals_are_calibrated_over_random_actuators(capsys: pytest.CaptureFixture[str],
                                                        tmp_path: Path) -> None:
    """20 random actuators, the recommended experiment: about 95 % of the 100 estimates
    lie in their 95 % intervals (at least 85), and M_m, M_l, k come back within 2 % (k 1 %)."""
    rng = np.random.default_rng(2024)
    inside, worst = 0, {n: 0.0 for n in NAMES}
    start = time.perf_counter()
    for i in range(20):
        plant, guess = random_actuator(rng)
        path = write_run(tmp_path / f"a{i}.csv", plant, guess=guess, seed=i)
        r = identify_file(path)
        for n in NAMES:
            lo, hi = r.interval(n)
            inside += lo <= getattr(plant, n) <= hi
            worst[n] = max(worst[n], abs(getattr(r.params, n) / getattr(plant, n) - 1) * 100)
        path.unlink()
    with capsys.disabled():
        print(f"\ncalibration: {inside} of 100 true values inside their 95 % intervals "
              f"(20 random actuators, {time.perf_counter() - start:.0f} s); largest errors "
              + ", ".join(f"{n} {v:.3g} %" for n, v in worst.items()))
    assert inside >= 85
    assert worst["M_m"] < 2 and worst["M_l"] < 2 and worst["k"] < 1


# ---------------------------------------------------------------------------------------
# Other excitations: open loop, a load-driven closed loop, gravity with a support sensor
# ---------------------------------------------------------------------------------------
def test_open_loop_log_with_gravity_and_a_support_accelerometer(tmp_path: Path) -> None:
    """Open loop (the plant's own ZOH, not the simulator), a constant gravity a_g on both
    masses and the support accelerometer a_r: a_l - a_r is fitted, a_g absorbed."""
    p = SeaParams.preset("experiment")
    n, Ts = 4000, 1e-3
    u = multisine(3.0, 2.0, 60.0, n * Ts, seed=5)(np.arange(n) * Ts)
    cols = open_loop(p, u, Ts, seed=1, gravity=1.5)
    path = write_log(tmp_path / "open.csv", {k: cols[k] for k in ("t", "u", "x_m", "a_l",
                                                                  "a_r")})
    r = identify_file(path)
    assert "a_r: the fit uses a_l - a_r (5)" in r.notes
    e = errors_pct(r.params.as_dict(), p)
    assert abs(e["M_m"]) < 2 and abs(e["M_l"]) < 2 and abs(e["k"]) < 1, e
    for name in NAMES:
        lo, hi = r.interval(name)
        assert lo <= getattr(p, name) <= hi, (name, e)


def test_a_load_encoder_is_fitted_too(tmp_path: Path) -> None:
    n, Ts = 4000, 1e-3
    u = multisine(3.0, 1.0, 50.0, n * Ts, seed=2)(np.arange(n) * Ts)
    cols = open_loop(SIM, u, Ts, seed=3)
    cols["x_l"] = 1e-7 * np.round(cols["x_l"] / 1e-7) + 0.0123  # its own zero
    r = identify_file(write_log(tmp_path / "xl.csv", cols))
    assert [o.name for o in r.outputs] == ["x_m", "a_l", "x_l"]
    assert r.nuisance["x_l_offset"] == pytest.approx(0.0123, abs=1e-6)
    e = errors_pct(r.params.as_dict(), SIM)
    assert max(abs(v) for v in e.values()) < 1.0, e


@pytest.mark.parametrize("load", [("x_l",), ("tau_s",), ("x_l", "tau_s")])
def test_a_log_without_the_accelerometer_fits_its_load_sensors(tmp_path: Path,
                                                               load: tuple[str, ...]) -> None:
    """Issue 27: the sensor sets without the accelerometer (a load encoder, a torque sensor
    k (x_m - x_l) + noise) are identified from their own outputs: the initial guess from
    the load encoder's (-w^2 X_l) or the torque sensor's equations, then the fit."""
    n, Ts = 4000, 1e-3
    u = multisine(3.0, 1.0, 50.0, n * Ts, seed=2)(np.arange(n) * Ts)
    cols = open_loop(SIM, u, Ts, seed=3)
    rng = np.random.default_rng(4)
    cols["tau_s"] = SIM.k * (cols["x_m"] - cols["x_l"]) + rng.normal(0.0, 0.05, n) + 0.3
    cols["x_l"] = 1e-7 * np.round(cols["x_l"] / 1e-7)
    path = write_log(tmp_path / "load.csv", {k: cols[k] for k in ("t", "u", "x_m", *load)})
    r = identify_file(path)
    assert [o.name for o in r.outputs] == ["x_m", *load]
    if "tau_s" in load:
        assert r.nuisance["tau_s_offset"] == pytest.approx(0.3, abs=0.01)
    e = errors_pct(r.params.as_dict(), SIM)
    assert max(abs(v) for v in e.values()) < 2.0, e
    for name in NAMES:  # the stated standard errors hold the errors (4 sigma: one seed)
        lo, hi = r.interval(name)
        se = (hi - lo) / (2 * Z95)
        assert abs(getattr(r.params, name) - getattr(SIM, name)) < 4 * se, (name, e)


def test_a_simulated_two_encoder_run_is_identified(tmp_path: Path) -> None:
    """simulate --csv of a motor + load encoder design (its y columns x_m_enc, x_l_enc)
    reads back with those outputs."""
    from sea_codegen.analysis.traces import write_traces_csv
    from sea_codegen.design import NoiseSpec

    design = identification_design(SIM)
    design = design.replace(estimator=NoiseSpec(sensors=("motor_encoder", "load_encoder")))
    scenario = Scenario(duration=20.0, force=lambda t: np.zeros_like(t),
                        motor_force=multisine(5.0, *BAND, 20.0, 0))
    path = write_traces_csv(tmp_path / "two.csv", simulate(design, scenario, "numpy"), design)
    r = identify_file(path)
    assert r.columns["x_l"] == "x_l_enc" and [o.name for o in r.outputs] == ["x_m", "x_l"]
    e = errors_pct(r.params.as_dict(), SIM)
    assert max(abs(v) for v in e.values()) < 2.0, e


@pytest.mark.slow
def test_a_load_driven_closed_loop_log(tmp_path: Path) -> None:
    """simulate's default run: the Sec. 6 chirp on the load, SEFF at 2k closing the loop,
    f_ext logged (the fitted f_ext path takes the cubic between its samples)."""
    design, _ = excitation_run(SIM, duration=8.0)  # only for the loop's tuning
    c = design.require_controller()
    design = design.with_controller(type(c)(law="seff-spring", k_des=2 * SIM.k, P=c.P,
                                            D=c.D))
    run = simulate(design, Scenario(duration=8.0), "numpy")
    from sea_codegen.analysis.traces import write_traces_csv

    path = write_traces_csv(tmp_path / "chirp.csv", run, design)
    r = identify_file(path)
    assert r.columns.get("f_ext") == "f_ext"
    e = errors_pct(r.params.as_dict(), SIM)
    assert abs(e["M_m"]) < 2 and abs(e["M_l"]) < 2 and abs(e["k"]) < 1, e


# ---------------------------------------------------------------------------------------
# The model and the figure
# ---------------------------------------------------------------------------------------
def test_model_response_matches_the_plant_and_its_frequency_response() -> None:
    """The fit's sampled model against the plant's ZOH (exact), and its frequency response
    against a sine run to steady state."""
    p = SeaParams.preset("experiment")
    Ts, n = 1e-3, 4000
    u = np.random.default_rng(0).normal(size=n)
    cols = open_loop(p, u, Ts, encoder_step=0.0, accel_variance=0.0)
    y, basis = response([getattr(p, k) for k in NAMES], Ts, u, None, ["x_m", "a_l", "x_l"])
    assert np.max(np.abs(y[:, 0] - cols["x_m"])) < 1e-12 * np.max(np.abs(cols["x_m"]))
    assert np.max(np.abs(y[:, 1] - cols["a_l"])) < 1e-10 * np.max(np.abs(cols["a_l"]))
    assert basis.shape == (n, 3, 7)
    f = 13.0
    t = np.arange(n) * Ts
    ys, _ = response([getattr(p, k) for k in NAMES], Ts, np.sin(2 * np.pi * f * t), None,
                     ["x_m"])
    G, _ = frequency_response([getattr(p, k) for k in NAMES], Ts, np.array([f]), ["x_m"])
    tail = t > 2.0  # the transient (and the rigid-body drift's constant) left aside
    fitted = np.imag(G[0, 0] * np.exp(2j * np.pi * f * t[tail]))
    resid = ys[tail, 0] - fitted
    assert np.ptp(resid) < 1e-3 * np.ptp(fitted)
    held = held_over_sample(p, Ts, 1)
    assert held[0].shape == (4, 4)


# ---------------------------------------------------------------------------------------
# simulate --excite-u and Scenario.motor_force
# ---------------------------------------------------------------------------------------
def test_motor_force_is_added_to_the_command_and_logged() -> None:
    design = identification_design(SIM)
    base = Scenario(duration=0.5, seed=2)
    plain = simulate(design, base, "numpy")
    zero = simulate(design, Scenario(duration=0.5, seed=2,
                                     motor_force=lambda t: np.zeros_like(t)), "numpy")
    assert np.array_equal(plain.u, zero.u) and np.array_equal(plain.x, zero.x)  # bit for bit
    r = multisine(2.0, *BAND, 0.5, seed=1)
    ex = simulate(design, Scenario(duration=0.5, seed=2, motor_force=r), "numpy")
    assert not np.array_equal(ex.x, plain.x)
    # the step's own command plus r(t_k): rerun the step on the logged sensor values
    from sea_codegen.sim.run import make_stepper

    step, K = make_stepper(design, "numpy")
    own = np.array([float(step.step(tuple(y), K, math.inf)[1]) for y in ex.y])
    np.testing.assert_allclose(ex.u, own + r(ex.t), rtol=0, atol=1e-12)


def test_simulate_excite_u_options(capsys: pytest.CaptureFixture[str], tmp_path: Path
                                   ) -> None:
    base = ["simulate", "--params", "simulation", "--k-des", "k", "--P", "40000", "--D",
            "400", "--duration", "0.5", "--backend", "numpy"]
    code, out, err = run_cli(capsys, [*base, "--input", "none", "--excite-u",
                                      "chirp:2,1-40", "--json"])
    assert code == 0, err
    r = json.loads(out)
    assert r["excite_u"] == {"signal": "chirp", "amplitude": 2.0, "f0_hz": 1.0, "f1_hz": 40.0}
    assert r["input"]["signal"] == "none" and r["input"]["amplitude"] is None
    assert r["identified"] == {"k": None, "b": None, "M": None}  # no force: nothing rendered
    code, out, err = run_cli(capsys, [*base, "--json"])
    assert code == 0 and json.loads(out)["excite_u"] is None
    for bad, word in ((["--input", "none"], "--excite-u"),
                      (["--excite-u", "multisine:5,0.5-600"], "Nyquist"),
                      (["--excite-u", "sine:5,1-2"], "multisine:RMS,F0-F1"),
                      (["--excite-u", "multisine:-1,1-2"], "amplitude > 0"),
                      (["--excite-u", "multisine:5,20-10"], "F0 < F1"),
                      (["--input", "none", "--amplitude", "3", "--excite-u",
                        "chirp:1,1-2"], "--amplitude")):
        code, _, err = run_cli(capsys, [*base, *bad])
        assert code == 2, bad
        assert err.startswith("sea-codegen: error: ") and word in err, (bad, err)
    code, _, err = run_cli(capsys, ["simulate", "--table2", "--excite-u", "chirp:1,1-2"])
    assert code == 2 and "--excite-u" in err


def test_report_mentions_warnings_only_when_there_are_some() -> None:
    """The text report's last line says "warnings on stderr" only when some were printed
    (it said so for a clean log, whose --json has "warnings": [])."""
    from sea_codegen.cli.identify import format_report

    names = ("M_m", "B_m", "M_l", "B_l", "k")
    fit = {"fit_samples": 10, "holdout_samples": 5}
    r: dict[str, Any] = {
        "fit": fit, "columns": {"x_m": "x_m_enc"}, "notes": [], "Ts": 1e-3,
        "log": "id.csv", "band_hz": [0.5, 50.0], "interval95": {n: [0.9, 1.1] for n in names},
        "params": dict.fromkeys(names, 1.0), "stderr": dict.fromkeys(names, 0.05),
        "initial": dict.fromkeys(names, 1.0), "nuisance": {}, "out": None, "plot": None,
        "warnings": []}
    last = format_report(r, 1.0).splitlines()[-1]
    assert last == "(output-error fit of model (1) in 1.0 s; ± = 1.96 std err)"
    r["warnings"] = ["a_l is clipped"]
    assert format_report(r).splitlines()[-1].endswith("std err; 1 warning on stderr)")
    # --out: the tables the file holds (it said "[sea] and [hardware]" of a [sea]-only file)
    r["out"] = "id.toml"
    (wrote,) = [line for line in format_report(r, written=("sea",)).splitlines()
                if line.startswith("wrote:")]
    assert wrote == ("wrote:    id.toml (--params id.toml for tune, gains, simulate, generate: "
                     "its [sea]; no [hardware]: the fitted bench is the ideal actuator)")
    assert "its [sea] and [hardware]" in format_report(
        r, written=("sea", "sampling", "hardware"))


def test_out_never_replaces_a_design(capsys: pytest.CaptureFixture[str], tmp_path: Path
                                     ) -> None:
    """identify --out onto a full design file (or a non-TOML file) is refused before any
    work, and the file is left as it was; an earlier [sea]-only file is replaced (issue 24)."""
    from sea_codegen.design import Controller, Design

    design = designfile.save(Design(SIM, Controller("seff-spring", 2 * SIM.k, P=4000.0, D=60.0)),
        tmp_path / "design.toml")
    notes = tmp_path / "notes.toml"
    notes.write_text("my notes, not TOML\n", encoding="utf-8")
    for path, why in ((design, "holds a design ([controller]"),
                      (notes, "is not an actuator file")):
        before = path.read_bytes()
        code = main(["identify", "--log", str(tmp_path / "missing.csv"), "--out", str(path)])
        err = capsys.readouterr().err
        assert code == 2 and why in err and len(err.splitlines()) == 1, err
        assert path.read_bytes() == before
    sea_only = tmp_path / "sea.toml"
    sea_only.write_text("[sea]\nM_m = 1.0\nB_m = 1.0\nM_l = 1.0\nB_l = 1.0\nk = 1000.0\n",
                        encoding="utf-8")
    code = main(["identify", "--log", str(tmp_path / "missing.csv"), "--out", str(sea_only)])
    assert code == 2 and "missing.csv" in capsys.readouterr().err  # got as far as the log


def test_a_log_without_excitation_says_so(capsys: pytest.CaptureFixture[str],
                                          tmp_path: Path) -> None:
    """An all-zero u column (the wrong column logged while the motor was driven): the
    refusal names the missing excitation, not a clamped load or a missing accelerometer
    (issue 24)."""
    from tests._idlogs import open_loop, write_log

    n = 4000
    cols = open_loop(SIM, multisine(3.0, 1.0, 50.0, n * 1e-3, seed=2)(np.arange(n) * 1e-3))
    cols["u"] = np.zeros(n)
    path = write_log(tmp_path / "zero.csv", {k: cols[k] for k in ("t", "u", "x_m", "a_l")})
    assert main(["identify", "--log", str(path)]) == 2
    err = capsys.readouterr().err
    assert "no excitation: u is constant over the log" in err and "clamped" not in err, err


def test_long_fits_report_progress(monkeypatch: pytest.MonkeyPatch) -> None:
    """The fit's residuals, wrapped, say how far it got at most every every_s seconds
    (issue 24: 42 s without a line); they return the same numbers."""
    from sea_codegen.analysis.identify import fit as identfit

    clock = iter([0.0, 1.0, 6.0, 7.0, 12.5])
    monkeypatch.setattr(identfit.time, "perf_counter", lambda: next(clock))
    said: list[str] = []
    r = identfit.Reporting(lambda x: 2 * x, said.append, every_s=5.0)
    outs = [r(np.array([1.0, 2.0])) for _ in range(4)]
    assert all(np.array_equal(o, [2.0, 4.0]) for o in outs)
    assert said == ["identify: fitting, 2 model evaluations, cost 10",
                    "identify: fitting, 4 model evaluations, cost 10"]


def test_help_recipe_simulates_the_actuator_to_be_found(capsys: pytest.CaptureFixture[str]
                                                        ) -> None:
    """identify --help's simulated experiment runs on --plant (docs/identification.md: the
    log of the controller's own model identifies nothing new; issue 24)."""
    assert main(["identify", "--help"]) == 0
    text = capsys.readouterr().out
    recipe = text[text.index("simulate --params guess.toml"):].split("--csv id.csv")[0]
    assert "--plant true.toml" in recipe, recipe


def test_a_decimated_log_is_refused_not_fitted_wrongly(capsys: pytest.CaptureFixture[str],
                                                       tmp_path: Path) -> None:
    """A 500 Hz log of a 1 kHz loop (every other row): u is not held over the log's
    samples, and the fit put every estimate outside its interval (B_m +594 %) with only a
    warning; it is refused now with the residuals' evidence and the likely cause (issue
    24, item 10). The same log at its own 1 kHz is identified."""
    full = write_run(tmp_path / "full.csv", SIM, guess=SIM.scaled(M_m=1.05, k=0.95), seed=3,
                     duration=8.0)
    head, *rows = full.read_text(encoding="utf-8").splitlines()
    half = tmp_path / "half.csv"
    half.write_text("\n".join([head, *rows[::2]]) + "\n", encoding="utf-8")
    assert main(["identify", "--log", str(half)]) == 2
    err = capsys.readouterr().err
    assert re.search(r"the model does not fit this log: the residuals are correlated "
                     r"\(x_m (0\.9\d|1\.00) at lag 1", err), err
    assert "(Ts = 0.002 s)" in err and "decimated" in err, err
    r = identify_file(full)  # (its intervals' coverage is the calibration test's)
    assert abs(r.params.k / SIM.k - 1) < 0.01 and abs(r.params.M_l / SIM.M_l - 1) < 0.02
