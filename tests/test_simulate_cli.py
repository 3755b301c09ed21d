"""``sea-codegen simulate`` for one design (:mod:`sea_codegen.cli.simulate`,
:mod:`sea_codegen.cli.inputs`), its CSV log and figure (:mod:`sea_codegen.analysis.traces`)
and the SEFF estimates of :class:`sea_codegen.sim.run.SimResult` (``x_hat``).

Every run is short (0.3 s) with a fixed tuning; the default tuning is a stand-in here
(its choice is the tuner's business, tested in tests/test_tune.py), except where noted.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from sea_codegen import designfile, load_design
from sea_codegen.analysis.traces import BIC_COLUMNS, SEFF_COLUMNS, is_trace_log, read_traces
from sea_codegen.cli import main
from sea_codegen.design import Controller, Design
from sea_codegen.numeric import baked
from sea_codegen.params import SeaParams
from sea_codegen.reference import ReferenceStep
from sea_codegen.sim.run import Scenario, fit_impedance, simulate
from sea_codegen.sim.signals import chirp

SIM = SeaParams.preset("simulation")  # k = 3858 N/m, B_l = 4.933 N s/m, M_l = 0.445 kg
Q = 1e-7  # the encoders' quantisation [m] (Sensors default)


def motor_mode(params: SeaParams, f_hz: float, zeta: float = 0.7) -> tuple[float, float]:
    """(P, D) placing the motor mode at ``f_hz``: a fixed, stable tuning for the tests."""
    w = 2 * math.pi * f_hz
    return params.M_m * w**2 - params.k, 2 * zeta * params.M_m * w - params.B_m


P10, D10 = motor_mode(SIM, 10.0)
FAST = ["--duration", "0.3"]
SEFF_ARGS = ["simulate", "--law", "seff-spring", "--k-des", "2k", "--P", f"{P10!r}",
             "--D", f"{D10!r}", *FAST]


def run_cli(capsys: pytest.CaptureFixture[str], argv: list[str]) -> tuple[int, str, str]:
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def run_json(capsys: pytest.CaptureFixture[str], argv: list[str]) -> dict[str, Any]:
    code, out, err = run_cli(capsys, [*argv, "--json"])
    assert code == 0, err
    assert err == ""  # --json: no progress lines
    result: dict[str, Any] = json.loads(out)
    return result


def single_error_line(err: str) -> str:
    assert "Traceback" not in err
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("sea-codegen: error: "), err
    return lines[0]


def header_and_rows(path: Path) -> tuple[list[str], np.ndarray]:
    with path.open(newline="") as fh:
        rows = list(csv.reader(fh))
    return rows[0], np.array([[float(v) for v in r] for r in rows[1:]])


# ---------------------------------------------------------------------------------------
# The CSV log
# ---------------------------------------------------------------------------------------
def test_seff_csv_has_the_documented_columns_and_the_values_the_step_read(
        capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path = tmp_path / "run.csv"
    code, out, err = run_cli(capsys, [*SEFF_ARGS, "--seed", "4", "--csv", str(path)])
    assert code == 0, err
    assert f"traces:   {path}" in out
    header, data = header_and_rows(path)
    assert header == ["t [s]", "f_ext [N]", "x_m [m]", "x_l [m]", "xdot_l [m/s]", "u [N]",
                      "x_m_enc [m]", "a_l [m/s^2]", "f_ext_hat [N]"]
    assert header == [f"{n} [{u}]" for n, u in SEFF_COLUMNS]
    assert data.shape == (300, 9)
    col = {name: data[:, j] for j, (name, _) in enumerate(SEFF_COLUMNS)}
    assert np.array_equal(col["t"], np.arange(300) * 1e-3)
    assert np.array_equal(col["f_ext"], chirp(col["t"]))
    assert np.array_equal(col["x_m_enc"], Q * np.round(col["x_m"] / Q))  # quantised x_m
    # the same run through the API: a_l is what the step read, f_ext_hat its estimate
    design = Design(SIM, Controller("seff-spring", 2 * SIM.k, P=P10, D=D10))
    res = simulate(design, Scenario(duration=0.3, seed=4))
    assert res.x_hat is not None
    assert np.array_equal(col["a_l"], res.y[:, 1])
    assert np.array_equal(col["f_ext_hat"], res.x_hat[:, 4])
    assert np.array_equal(col["x_l"], res.x[:, 3])
    assert np.array_equal(col["xdot_l"], res.x[:, 2])
    assert np.array_equal(col["u"], res.u)
    # the accelerometer: true acceleration + white noise of variance 0.006 m^2/s^4
    noise = col["a_l"] - res.xdd_l
    assert np.std(noise) == pytest.approx(math.sqrt(0.006), rel=0.15)
    # the Kalman filter tracks the force
    assert np.max(np.abs(col["f_ext_hat"][100:] - col["f_ext"][100:])) < 0.5
    read = read_traces(path)
    assert list(read) == [n for n, _ in SEFF_COLUMNS]
    assert np.array_equal(read["a_l"], col["a_l"])


def test_csv_replaces_its_own_log_and_never_a_users_file(
        capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    """--csv over a log simulate wrote (linear or rotary) replaces it; over a rig's log or
    any other file it is refused in one line before the run (both were overwritten)."""
    path = tmp_path / "run.csv"
    for _ in range(2):
        code, _, err = run_cli(capsys, [*SEFF_ARGS, "--csv", str(path)])
        assert code == 0, err
    assert is_trace_log(path)
    rotary = tmp_path / "joint.csv"
    rotary.write_text("t [s],tau_ext [N m],theta_m [rad],theta_l [rad],omega_l [rad/s],"
                      "u [N m],theta_m_enc [rad],alpha_l [rad/s^2],tau_ext_hat [N m]\n")
    assert is_trace_log(rotary)
    rig = tmp_path / "rig.csv"
    for text in ("t [s],u [N],x_m [m],a_l [m/s^2]\n0,0,0,0\n",
                 "t [s],f_ext [N],x_m [m],x_l [m],xdot_l [m/s],a_l [m/s^2]\n", "notes\n"):
        rig.write_text(text)
        assert not is_trace_log(rig)
        code, _, err = run_cli(capsys, [*SEFF_ARGS, "--csv", str(rig)])
        assert code == 2
        assert "exists and is not a log sea-codegen simulate wrote" in single_error_line(err)
        assert rig.read_text() == text
    assert not is_trace_log(tmp_path / "missing.csv")


def test_bic_csv_has_the_load_encoder_and_no_estimate(
        capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path = tmp_path / "bic.csv"
    code, _, err = run_cli(capsys, ["simulate", "--law", "bic-af", "--k-des", "k", "--P",
                                    f"{P10!r}", "--D", f"{D10!r}", *FAST, "--backend",
                                    "numpy", "--csv", str(path)])
    assert code == 0, err
    header, data = header_and_rows(path)
    assert header == ["t [s]", "f_ext [N]", "x_m [m]", "x_l [m]", "xdot_l [m/s]", "u [N]",
                      "x_m_enc [m]", "x_l_enc [m]"]
    assert header == [f"{n} [{u}]" for n, u in BIC_COLUMNS]
    col = {name: data[:, j] for j, (name, _) in enumerate(BIC_COLUMNS)}
    assert data.shape == (300, 8)
    assert np.array_equal(col["x_m_enc"], Q * np.round(col["x_m"] / Q))
    assert np.array_equal(col["x_l_enc"], Q * np.round(col["x_l"] / Q))


def test_inputs_step_sine_and_file(capsys: pytest.CaptureFixture[str], tmp_path: Path
                                   ) -> None:
    t = np.arange(600) * 1e-3
    traces = {}
    for name, extra in (("step", ["--input", "step", "--amplitude", "2"]),
                        ("sine", ["--input", "sine:3", "--amplitude", "1.5"])):
        path = tmp_path / f"{name}.csv"
        code, _, err = run_cli(capsys, [*SEFF_ARGS[:-2], "--duration", "0.6", *extra,
                                        "--backend", "numpy", "--csv", str(path)])
        assert code == 0, err
        traces[name] = read_traces(path)
    assert np.array_equal(traces["step"]["f_ext"], np.where(t >= 0.5, 2.0, 0.0))
    np.testing.assert_allclose(traces["sine"]["f_ext"], 1.5 * np.sin(2 * np.pi * 3 * t),
                               atol=1e-12)
    force = tmp_path / "force.csv"
    force.write_text("t [s],f_ext [N],note\n0.1,0,a\n0.2,4,b\n0.4,-2,c\n")
    path = tmp_path / "file.csv"
    report = run_json(capsys, [*SEFF_ARGS[:-2], "--duration", "0.6", "--input", str(force),
                               "--backend", "numpy", "--csv", str(path)])
    assert report["input"] == {"signal": "csv", "freq_hz": None, "file": str(force),
                               "amplitude": None, "duration": 0.6, "seed": 0,
                               "backend": "numpy"}
    expected = np.interp(t, [0.1, 0.2, 0.4], [0.0, 4.0, -2.0], left=0.0, right=0.0)
    np.testing.assert_allclose(read_traces(path)["f_ext"], expected, atol=1e-12)


# ---------------------------------------------------------------------------------------
# TOML round trip: API and command line give the same numbers
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("controller", [
    Controller("seff-voigt", 0.5 * SIM.k, b_des=0.5 * SIM.B_l, P=P10, D=D10),
    Controller("bic", 0.5 * SIM.k, P=P10, D=D10, cutoff_hz=80.0, bic_law="eq9"),
], ids=["seff-voigt", "bic"])
def test_design_file_round_trip_api_and_cli_agree(
        capsys: pytest.CaptureFixture[str], tmp_path: Path, controller: Controller) -> None:
    design = Design(SIM, controller)
    path = designfile.save(design, tmp_path / "design.toml")
    loaded = load_design(path)
    assert loaded == design
    res = simulate(loaded, Scenario(duration=0.3, seed=2))
    ident = fit_impedance(res)
    report = run_json(capsys, ["simulate", "--design", str(path), *FAST, "--seed", "2"])
    assert report["stable"] is res.stable is True
    assert report["identified"] == {"k": ident.k, "b": ident.b, "M": ident.M}
    assert report["tuning"] == "design"
    assert report["u_rms"] == float(np.sqrt(np.mean(res.u**2)))
    assert report["u_peak"] == float(np.max(np.abs(res.u)))
    b_target = controller.b_des if controller.b_des is not None else SIM.B_l
    assert report["target"] == {"k": controller.k_des, "b": b_target, "M": SIM.M_l}
    assert report["error_pct"]["k"] == pytest.approx(
        100 * (ident.k - controller.k_des) / controller.k_des)
    d = report["design"]
    assert d["sea"] == SIM.as_dict()
    assert d["Ts"] == design.Ts
    assert d["controller"]["law"] == controller.law.name
    assert d["controller"]["cutoff_hz"] == controller.cutoff_hz
    assert d["controller"]["u_max"] is None  # no limit (inf is not JSON)
    assert d["estimator"]["accel_variance"] == design.estimator.accel_variance
    assert Controller(**{**d["controller"], "u_max": math.inf}) == controller
    if controller.is_seff:
        assert report["Lambda_P"] is None
    else:
        assert report["Lambda_P"] == P10 / SIM.k and report["Lambda_D"] == D10 / SIM.k
    # options override the file
    over = run_json(capsys, ["simulate", "--design", str(path), *FAST, "--seed", "2",
                             "--k-des", "0.8k", "--P", "5000", "--D", "150"])
    assert (over["k_des"], over["P"], over["D"]) == (0.8 * SIM.k, 5000.0, 150.0)
    assert over["tuning"] == "options"
    assert over["law"] == controller.law.name and over["b_des"] == controller.b_des


def test_text_output_names_the_design_and_the_errors(capsys: pytest.CaptureFixture[str]
                                                      ) -> None:
    code, out, err = run_cli(capsys, ["simulate", "--law", "bic", "--k-des", "0.5k",
                                      "--P", "4000", "--D", "100", *FAST])
    assert code == 0, err
    assert "design:   bic (BIC), k_des = 1929 N/m, b_des = none (pure spring)" in out
    assert "P = 4000 N/m, D = 100 N s/m, from --P/--D" in out
    assert f"Lambda_P = P/k = {4000 / SIM.k:.6g}, Lambda_D = D/k = {100 / SIM.k:.6g} s" in out
    assert "run:      stable" in out
    # the frequencies the run applies (it said "chirp 0.5-5.5 Hz (Sec. 6)" for any duration)
    assert ("input:    f_ext = chirp 0.5-1.25 Hz (Sec. 6: 0.5-5.5 Hz in 2 s, rising on at "
            "2.5 Hz/s), amplitude 5 N, 0.3 s (300 ticks)") in out
    for label in ("k [N/m]", "b [N s/m]", "M [kg]", "u [N]:    rms "):
        assert label in out
    assert out.count(" %") == 3


def test_the_design_line_names_both_files_when_params_replaces_the_sea(
        capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    """--design D --params P: the report's design line names D and the [sea] of P (it
    named P alone, as if P were the design the controller came from)."""
    design = designfile.save(Design(SIM, Controller("seff-spring", 2 * SIM.k, P=P10, D=D10)),
                             tmp_path / "d.toml")
    sea = designfile.save(Design(SIM), tmp_path / "p.toml")
    code, out, err = run_cli(capsys, ["simulate", "--design", str(design), "--params",
                                      str(sea), *FAST])
    assert code == 0, err
    assert out.splitlines()[0].endswith(f"[{design}, [sea] of {sea}]")
    code, out, err = run_cli(capsys, ["simulate", "--design", str(design), *FAST])
    assert out.splitlines()[0].endswith(f"[{design}]")


def test_default_tuning_is_tuned_design(capsys: pytest.CaptureFixture[str],
                                        monkeypatch: pytest.MonkeyPatch) -> None:
    import sea_codegen.analysis.tuning as tuning

    seen: list[Design] = []

    def stand_in(design: Design) -> Design:
        seen.append(design)
        return design.with_controller(design.require_controller().retuned(P10, D10))

    monkeypatch.setattr(tuning, "tuned_design", stand_in)
    report = run_json(capsys, ["simulate", "--law", "seff-spring", "--k-des", "k", *FAST])
    assert len(seen) == 1 and seen[0].controller is not None
    assert not seen[0].controller.tuned
    assert (report["P"], report["D"], report["tuning"]) == (P10, D10, "default")


def test_an_unstable_run_is_reported_not_identified(
        capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch,
        tmp_path: Path) -> None:
    import dataclasses

    import sea_codegen.sim.run as run

    real = run.simulate

    def diverging(*args: Any, **kw: Any) -> run.SimResult:
        res = real(*args, **kw)
        status, x = res.status.copy(), res.x.copy()
        status[150:], x[151:] = -1, np.nan  # what simulate() leaves after a divergence
        return dataclasses.replace(res, status=status, x=x)

    monkeypatch.setattr(run, "simulate", diverging)
    path = tmp_path / "diverged.csv"
    report = run_json(capsys, [*SEFF_ARGS, "--backend", "numpy", "--csv", str(path)])
    assert report["stable"] is False
    assert report["identified"] == {"k": None, "b": None, "M": None}
    assert report["error_pct"] == {"k": None, "b": None, "M": None}
    assert np.isnan(read_traces(path)["x_l"][151:]).all()
    code, out, err = run_cli(capsys, [*SEFF_ARGS, "--backend", "numpy",
                                      "--plot", str(tmp_path / "diverged.png")])
    assert code == 0, err
    assert "run:      UNSTABLE" in out
    assert out.count("n/a") == 3


# ---------------------------------------------------------------------------------------
# --plot
# ---------------------------------------------------------------------------------------
def test_plot_writes_a_png(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    import matplotlib.image

    path = tmp_path / "run.png"
    code, out, err = run_cli(capsys, [*SEFF_ARGS, "--backend", "numpy", "--plot", str(path)])
    assert code == 0, err
    assert f"figure:   {path}" in out
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    image = matplotlib.image.imread(path)
    assert image.shape[0] > 400 and image.shape[1] > 800


# ---------------------------------------------------------------------------------------
# Refusals: one line, exit code 2
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize(("argv", "words"), [
    (["--law", "seff-spring", "--k-des", "k", "--P=-1e9", "--D", "60"], "unstable"),
    (["--law", "bic-af", "--k-des", "k", "--P=-1e9", "--D", "60"], "unstable"),
    (["--law", "seff-voigt", "--k-des", "k", "--P", "4000", "--D", "60"], "--b-des"),
    (["--law", "seff-spring", "--k-des", "k", "--b-des", "Bl", "--P", "4000", "--D", "60"],
     "pure spring"),
    (["--law", "seff-spring", "--k-des", "k", "--P", "4000"], "both --P and --D"),
    ([], "give the controller: --k-des"),
    (["--law", "bic"], "--k-des"),
    (["--table2", "--law", "bic", "--input", "step"], "--table2"),
    (["--law", "seff-spring", "--k-des", "k", "--jobs", "2"], "--jobs sets the worker"),
    (["--table2", "--jobs", "0"], "must be >= 1"),
    (["--table2", "--jobs", "two"], "is not an integer"),
], ids=["seff-unstable", "bic-af-unstable", "voigt-no-b", "spring-with-b",
        "P-without-D", "no-controller", "no-k-des", "table2-and-one-design",
        "jobs-without-table2", "jobs-zero", "jobs-not-a-number"])
def test_bad_designs_are_refused(capsys: pytest.CaptureFixture[str], argv: list[str],
                                 words: str) -> None:
    code, out, err = run_cli(capsys, ["simulate", *argv, *FAST])
    assert code == 2
    assert out == ""
    assert words in single_error_line(err)


BIC_125K = ("--law", "bic", "--k-des", "1.25k", "--P", "21695.313798025243", "--D",
            "854.1890954387477")  # passive-limit's tuning of BIC at 1.25k (min Re I 1.82)


def test_bic_above_k_runs_with_a_warning_where_the_loop_is_passive(
        capsys: pytest.CaptureFixture[str]) -> None:
    """BIC above k: passive only through the load's damping (Sec. 3.1), which the loop's
    analysis weighs: passive-limit finds it passive up to 1.25k on the simulation preset and
    tune --law bic writes such designs, so simulate and impedance take them with a warning
    (they refused any BIC above k as "active", a design tune had just written among them);
    an unstable one is still refused as unstable."""
    warning = ("sea-codegen: warning: BIC at k_des = 4822.5 N/m > k = 3858 N/m: above the "
               "physical spring its port is passive only through the load's damping B_l")
    code, out, err = run_cli(capsys, ["simulate", *BIC_125K, *FAST])
    assert code == 0, err
    assert err.startswith(warning) and "run:      stable" in out
    code, out, err = run_cli(capsys, ["impedance", "--params", "simulation", *BIC_125K])
    assert code == 0, err
    assert err.startswith(warning) and "passive without model error" in out
    code, out, err = run_cli(capsys, ["simulate", "--law", "bic", "--k-des", "2k", "--P",
                                      "4000", "--D", "60", *FAST])
    assert code == 2 and err.splitlines()[-1].startswith("sea-codegen: error: the loop of bic")
    assert "is unstable" in err


def test_bad_design_file_is_refused(capsys: pytest.CaptureFixture[str], tmp_path: Path
                                    ) -> None:
    path = tmp_path / "voigt.toml"
    path.write_text('[sea]\nM_m = 1.0\nB_m = 2.0\nM_l = 0.5\nB_l = 5.0\nk = 4000.0\n\n'
                    '[controller]\nlaw = "seff-voigt"\nk_des = 4000.0\n')
    code, _, err = run_cli(capsys, ["simulate", "--design", str(path), *FAST])
    assert code == 2
    assert "b_des" in single_error_line(err)


def _csv(tmp_path: Path, name: str, text: str) -> str:
    path = tmp_path / name
    path.write_text(text)
    return str(path)


@pytest.mark.parametrize(("extra", "words"), [
    (["--input", "sine:abc"], "not a frequency"),
    (["--input", "sine:"], "sine:F_HZ"),
    (["--input", "sine:0"], "> 0 Hz"),
    (["--input", "sine:nan"], "finite"),
    (["--input", "sine:600"], "Nyquist"),
    (["--input", "square"], "not an input"),
    (["--input", "{tmp}/missing.csv"], "no such file"),
    (["--input", "{cols}"], "no column f_ext"),
    (["--input", "{nonfinite}"], "finite"),
    (["--input", "{text}"], "not a number"),
    (["--input", "{ragged}"], "fields"),
    (["--input", "{backwards}"], "increase"),
    (["--input", "{one_row}"], "two rows"),
    (["--input", "{late}"], "zero over the whole run"),
    (["--input", "{late}", "--amplitude", "2"], "--amplitude"),
    (["--input", "step", "--duration", "0.4"], "zero over the whole run"),
    (["--amplitude", "inf"], "finite"),
    (["--amplitude", "0"], "> 0"),
    (["--amplitude", "x"], "not a number"),
    (["--duration", "0"], "> 0"),
    (["--duration", "-2"], "> 0"),
    (["--duration", "nan"], "finite"),
    (["--duration", "1e6"], "longer"),
    (["--duration", "0.005"], "tick"),
    (["--seed", "-1"], "seed"),
    (["--backend", "fortran"], "invalid choice"),
    (["--k-des", "1e400"], "finite"),
    (["--P", "inf"], "finite"),
    (["--csv", "{tmp}/no/such/folder/x.csv"], "does not exist"),
    (["--plot", "{tmp}"], "is a folder"),
])
def test_bad_values_are_refused(capsys: pytest.CaptureFixture[str], tmp_path: Path,
                                extra: list[str], words: str) -> None:
    files = {
        "tmp": str(tmp_path),
        "cols": _csv(tmp_path, "cols.csv", "t [s],force [N]\n0,1\n1,2\n"),
        "nonfinite": _csv(tmp_path, "nonfinite.csv", "t,f_ext\n0,1\n0.1,inf\n"),
        "text": _csv(tmp_path, "text.csv", "t,f_ext\n0,1\n0.1,one\n"),
        "ragged": _csv(tmp_path, "ragged.csv", "t,f_ext\n0,1\n0.1\n"),
        "backwards": _csv(tmp_path, "backwards.csv", "t,f_ext\n0,1\n0.2,2\n0.1,3\n"),
        "one_row": _csv(tmp_path, "one_row.csv", "t,f_ext\n0,1\n"),
        "late": _csv(tmp_path, "late.csv", "t,f_ext\n10,1\n11,2\n"),
    }
    argv = [a.format(**files) for a in extra]
    base = [a for a in SEFF_ARGS if a not in ("--duration", "0.3")]
    if "--duration" not in argv:
        argv += FAST
    code, out, err = run_cli(capsys, [*base, *argv])
    assert code == 2
    assert out == ""
    assert words in single_error_line(err)


# ---------------------------------------------------------------------------------------
# --table2 (its run is the business of tests/test_table2.py: a stand-in here)
# ---------------------------------------------------------------------------------------
def test_table2_text_has_a_stable_column(capsys: pytest.CaptureFixture[str],
                                         monkeypatch: pytest.MonkeyPatch) -> None:
    import sea_codegen.analysis.table2 as t2

    design = Design(SIM, Controller("seff-spring", SIM.k, P=P10, D=D10))
    rows = [t2.Table2Row("k", "SEFF", -0.1, 2.0, 3.0, True, 4.5, design),
            t2.Table2Row("2k", "BIC-AF", math.nan, math.nan, math.nan, False, 9.0, design),
            t2.Table2Row("2k", "BIC", math.nan, math.nan, math.nan, False, math.nan,
                         design, reason="BIC cannot render k_des = 7716 N/m stably: why")]
    seen: dict[str, Any] = {}

    def stand_in(design: Design, **kw: Any) -> tuple[list[t2.Table2Row], dict[str, Any]]:
        seen.update(kw)
        return rows, {}

    monkeypatch.setattr(t2, "table2", stand_in)
    code, out, err = run_cli(capsys, ["simulate", "--table2"])
    assert code == 0, err
    lines = out.splitlines()
    assert lines[0].split()[:9] == ["case", "controller", "k", "err", "%", "b", "err", "%",
                                    "M"]
    assert "stable" in lines[0].split()
    assert lines[1].split()[:7] == ["k", "SEFF", "-0.10", "2.00", "3.00", "4.500", "yes"]
    assert lines[2].split()[:7] == ["2k", "BIC-AF", "nan", "nan", "nan", "9.000", "no"]
    # a row that could not be tuned: n/a, not stable, and its reason below the table
    assert lines[3].split() == ["2k", "BIC", "n/a", "n/a", "n/a", "n/a", "no"]
    assert lines[4] == ("2k BIC: not tunable, not simulated: BIC cannot render k_des = "
                        "7716 N/m stably: why")
    assert lines[5].startswith("(2 runs of 4 s in ") and ", 1 row(s) not tunable; " in lines[5]
    assert seen["bic_law"] == "ff_ref" and seen["seed"] == 0


def test_table2_command_loads_no_sympy_or_casadi() -> None:
    """`simulate --table2` around its rows (the arguments, the backend, the printing)
    loads neither SymPy nor CasADi (about 1.2 s of imports in a fresh process; the rows
    themselves: tests/test_formulas.py's test_a_table2_row_runs_without_sympy)."""
    import subprocess
    import sys

    code = ("import sys\n"
            "import sea_codegen.analysis.table2 as t2\n"
            "from sea_codegen.cli import main\n"
            "t2.table2 = lambda design, **kw: ([], {})\n"
            "assert main(['simulate', '--table2']) == 0\n"
            "print(sorted(m for m in ('sympy', 'casadi') if m in sys.modules))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip().splitlines()[-1] == "[]", out


def test_compare_takes_a_voigt_target_on_a_spring_design(
        capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch,
        tmp_path: Path) -> None:
    """--compare --b-des on a seff-spring design (as tune --out writes one) compares at the
    Voigt target; it was refused with "use --law seff-voigt", and --law is refused with
    --compare: no way round but a new design file."""
    import sea_codegen.analysis.table2 as t2

    path = tmp_path / "spring.toml"
    designfile.save(Design(SIM, Controller("seff-spring", SIM.k, P=P10, D=D10)), path)
    seen: list[Any] = []

    def stand_in(design: Design, **kw: Any) -> tuple[list[t2.Table2Row], dict[str, Any]]:
        seen.extend(kw["cases"])
        return [], {}

    monkeypatch.setattr(t2, "table2", stand_in)
    code, _, err = run_cli(capsys, ["simulate", "--compare", "--design", str(path),
                                    "--k-des", "0.5k", "--b-des", "0.5Bl"])
    assert code == 0, err
    assert [(c[1], c[2], c[3]) for c in seen] == [(0.5, 0.5, kind)
                                                  for kind in ("BIC", "BIC-AF", "SEFF")]
    code, _, err = run_cli(capsys, ["simulate", "--compare", "--design", str(path)])
    assert code == 0, err
    assert [c[2] for c in seen[3:]] == [None] * 3  # without --b-des: the design's spring


# ---------------------------------------------------------------------------------------
# SimResult.x_hat
# ---------------------------------------------------------------------------------------
def test_x_hat_is_the_steps_a_posteriori_estimate() -> None:
    design = Design(SIM, Controller("seff-voigt", SIM.k, b_des=SIM.B_l, P=P10, D=D10))
    scenario = Scenario(duration=0.2, seed=1)
    res = simulate(design, scenario, backend="numpy")
    assert res.x_hat is not None and res.x_hat.shape == (200, 6)
    # replaying what the step read through a fresh reference step gives the same estimates
    _, u, x_post = ReferenceStep(baked.seff_step(design)).run(res.y, baked.gains(design), math.inf)
    assert np.array_equal(res.x_hat, x_post)
    assert np.array_equal(res.u, u)
    c_res = simulate(design, scenario, backend="c")
    assert c_res.x_hat is not None
    np.testing.assert_allclose(c_res.x_hat, res.x_hat, rtol=1e-9, atol=1e-9)
    bic = simulate(Design(SIM, Controller("bic-af", SIM.k, P=P10, D=D10)),
                   Scenario(duration=0.05), backend="numpy")
    assert bic.x_hat is None


def test_k_des_alone_means_seff(capsys: pytest.CaptureFixture[str]) -> None:
    """As in gains and tune: --k-des without --law is SEFF (Voigt with --b-des), tuned by
    the default tuning."""
    code, out, _ = run_cli(capsys, ["simulate", "--k-des", "k", "--json", *FAST])
    assert code == 0
    r = json.loads(out)
    assert r["law"] == "seff-spring" and r["tuning"] == "default" and r["stable"]


def test_free_gains_are_shown(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    """A design with free gains (robustness family paper+gains) says so in the text, not
    only in --json; a plain one does not."""
    P = SeaParams.preset("simulation")
    free = designfile.save(Design(P, Controller("seff-spring", 2 * P.k, P=7893.13, D=234.0,
                                                force_gain=1.5, velocity_gain=-4.8)),
                           tmp_path / "free.toml")
    code, out, _ = run_cli(capsys, ["simulate", "--design", str(free), *FAST])
    assert code == 0
    assert "free gains: f_ext gain x1.5, xdot_l gain -4.8 N s/m" in out
    plain = designfile.save(Design(P, Controller("seff-spring", 2 * P.k, P=7893.13, D=234.0)),
        tmp_path / "plain.toml")
    code, out, _ = run_cli(capsys, ["simulate", "--design", str(plain), *FAST])
    assert code == 0 and "free gains" not in out


def test_plant_option_runs_the_controller_on_another_actuator(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """--plant: the controller built for the design's actuator, the run on another one;
    the same as Scenario(plant=...) bit for bit, and different from the design's own run."""
    true = SeaParams(M_m=1.9, B_m=2.2, M_l=0.6, B_l=4.5, k=3700.0)
    f = tmp_path / "true.toml"
    f.write_text("[sea]\n" + "".join(f"{k} = {v!r}\n" for k, v in true.as_dict().items()))
    args = ["simulate", "--params", "simulation", "--k-des", "k", "--P", "7716", "--D",
            "60", "--duration", "0.5"]
    assert main([*args, "--plant", str(f), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["plant"] == true.as_dict() and out["stable"]
    d = Design(SIM, Controller("seff-spring", SIM.k, P=7716.0, D=60.0))
    ref = simulate(d, Scenario(duration=0.5, plant=true))
    assert out["u_rms"] == float(np.sqrt(np.mean(ref.u ** 2)))
    own = simulate(d, Scenario(duration=0.5))
    assert out["u_rms"] != float(np.sqrt(np.mean(own.u ** 2)))
    assert main([*args, "--plant", str(f)]) == 0
    captured = capsys.readouterr()
    assert "plant:    M_m = 1.9, B_m = 2.2, M_l = 0.6" in captured.out
    assert "warning" not in captured.err
    # an identified bench's file (its [hardware]): the delay is not the plant's, and it
    # says so (it was dropped silently; the run's bench is the design's)
    bench = tmp_path / "bench.toml"
    bench.write_text(f.read_text() + "\n[hardware]\ndelay = 0.0006\n")
    assert main([*args, "--plant", str(bench)]) == 0
    assert (f"warning: --plant {bench} reads its [sea] only: its [hardware] is not taken"
            in capsys.readouterr().err)
    assert main(["simulate", "--table2", "--plant", str(f)]) == 2
    assert "--plant: option(s) of a one-design run" in capsys.readouterr().err
    unstable = tmp_path / "far.toml"
    unstable.write_text("[sea]\nM_m = 6.0\nB_m = 2.0\nM_l = 0.445\nB_l = 4.9\nk = 3858.0\n")
    assert main([*args, "--plant", str(unstable)]) == 2
    err = capsys.readouterr().err
    assert "unstable on the --plant actuator" in err and "--uncertainty" in err
    tiny = tmp_path / "tiny.toml"
    tiny.write_text("[sea]\nM_m = 5e-9\nB_m = 20.0\nM_l = 0.445\nB_l = 4.9\nk = 3858.0\n")
    assert main([*args, "--plant", str(tiny)]) == 2
    assert f"--plant {tiny}: [sea] M_m = 5e-09 kg is too small" in capsys.readouterr().err


def test_a_new_target_keeps_no_tuning_silently(capsys: pytest.CaptureFixture[str],
                                               tmp_path: Path) -> None:
    """Options that change the design's target (issue 24): its free gains, tuned for its
    k_des only, are refused; its P, D are kept with a warning naming both targets (and the
    b_des --law seff-spring drops); --P alone is refused, not paired with the file's D."""
    free = designfile.save(Design(SIM, Controller("seff-spring", 2 * SIM.k, P=7893.13, D=234.0,
                                  force_gain=1.5, velocity_gain=-4.8)),
        tmp_path / "spring2.toml")
    code, out, err = run_cli(capsys, ["simulate", "--design", str(free), "--k-des", "1.5k",
                                      *FAST])
    assert code == 2 and out == "" and len(err.splitlines()) == 1
    assert "free gains (force_gain = 1.5, velocity_gain = -4.8 N s/m) were tuned for " \
           "seff-spring k_des = 7716 N/m only" in err
    assert f"tune --design {free} --k-des 5787 --uncertainty 5%" in err
    code, _, err = run_cli(capsys, ["simulate", "--design", str(free), "--P", "4000", *FAST])
    assert code == 2 and "--P is given but not --D" in err
    code, _, err = run_cli(capsys, ["simulate", "--design", str(free), "--D", "60", *FAST])
    assert code == 2 and "--D is given but not --P" in err
    # the same target again: no word
    code, _, err = run_cli(capsys, ["simulate", "--design", str(free), "--k-des", "7716",
                                    *FAST])
    assert code == 0 and "warning" not in err
    voigt = designfile.save(Design(SIM, Controller("seff-voigt", 1.5 * SIM.k, b_des=2 * SIM.B_l,
                                                   P=P10, D=D10)), tmp_path / "voigt15.toml")
    code, out, err = run_cli(capsys, ["simulate", "--design", str(voigt), "--law",
                                      "seff-spring", *FAST])
    assert code == 0 and "pure spring" in out
    (warning,) = [ln for ln in err.splitlines() if "warning" in ln]
    assert "are the design's, tuned for seff-voigt k_des = 5787 N/m, b_des = 9.866 N s/m; " \
           "the options ask for seff-spring k_des = 5787 N/m; b_des is dropped" in warning
    assert "--law seff-spring --uncertainty 5%" in warning
    # with its own --P/--D the user has chosen the tuning: no warning
    code, _, err = run_cli(capsys, ["simulate", "--design", str(voigt), "--law",
                                    "seff-spring", "--P", f"{P10!r}", "--D", f"{D10!r}",
                                    *FAST])
    assert code == 0 and "warning" not in err


# ---------------------------------------------------------------------------------------
# A rotary joint: the same run, in the joint's names and units
# ---------------------------------------------------------------------------------------
JOINT_FILE = Path(__file__).resolve().parent.parent / "examples" / "my_joint.toml"
JOINT = SeaParams.from_toml(JOINT_FILE)
PJ, DJ = motor_mode(JOINT, 10.0)
JOINT_ARGS = ["simulate", "--params", str(JOINT_FILE), "--k-des", "k", "--P", f"{PJ!r}",
              "--D", f"{DJ!r}", *FAST]


def test_rotary_run_speaks_the_joints_units(capsys: pytest.CaptureFixture[str],
                                            tmp_path: Path) -> None:
    path = tmp_path / "joint.csv"
    code, out, err = run_cli(capsys, [*JOINT_ARGS, "--seed", "4", "--csv", str(path)])
    assert code == 0, err
    for line in (f"design:   seff-spring (SEFF), k_des = {JOINT.k:g} N m/rad",
                 "actuator: rotary joint: J_m = 0.51904, b_m = 1.54739, J_l = 0.25, b_l = 2, "
                 "k = 2300 (SI)",
                 "drive:    gear ratio 80, J_m = N^2 (rotor + gearbox inertia), b_m = N^2 "
                 "rotor_damping, u_max = 72.48 N m at the joint",
                 "input:    tau_ext = chirp", "  k [N m/rad]", "  J [kg m^2]", "u [N m]:  rms",
                 "(least squares -tau_ext = k theta_l + b omega_l + J alpha_l over the run)"):
        assert line in out, (line, out)
    assert "N/m" not in out.replace("N m/rad", "") and " mm" not in out
    header, data = header_and_rows(path)
    assert header == ["t [s]", "tau_ext [N m]", "theta_m [rad]", "theta_l [rad]",
                      "omega_l [rad/s]", "u [N m]", "theta_m_enc [rad]", "alpha_l [rad/s^2]",
                      "tau_ext_hat [N m]"]
    # the numbers are the linear model's: the same run as the same numbers taken as linear
    linear = Design(SeaParams(**JOINT.as_dict()), Controller("seff-spring", JOINT.k, P=PJ,
                                                            D=DJ))
    res = simulate(linear, Scenario(duration=0.3, seed=4))
    assert np.array_equal(data[:, 2], res.x[:, 1]) and np.array_equal(data[:, 5], res.u)
    assert list(read_traces(path))[1] == "tau_ext"


def test_rotary_json_names_the_kind_and_the_drive(capsys: pytest.CaptureFixture[str]) -> None:
    r = run_json(capsys, JOINT_ARGS)
    sea = r["design"]["sea"]
    assert sea == {"J_m": JOINT.M_m, "b_m": JOINT.B_m, "J_l": 0.25, "b_l": 2.0, "k": 2300.0,
                   "kind": "rotary"}
    assert r["design"]["drive"]["gear_ratio"] == 80.0
    assert r["design"]["controller"]["u_max"] == pytest.approx(80 * 0.906)
    assert "actuator" not in r["design"]["controller"]
    linear = run_json(capsys, SEFF_ARGS)
    assert "drive" not in linear["design"] and "kind" not in linear["design"]["sea"]


def test_rotary_reference_spans_turns_where_a_linear_one_is_capped(
        capsys: pytest.CaptureFixture[str]) -> None:
    turns = ["--reference", "step", "--ref-amplitude", "12.5", "--duration", "1.2"]
    code, out, err = run_cli(capsys, [*JOINT_ARGS[:-2], *turns])
    assert code == 0, err
    assert "reference: theta_lr = min-jerk 0 -> 12.5 rad over 0.2 s at 0.5 s" in out
    assert "run:      stable" in out
    # 12.5 rad is two turns: a linear design refuses 12.5 m, with the 1 m message
    code, _, err = run_cli(capsys, [*SEFF_ARGS[:-2], *turns])
    assert code == 2
    assert "the amplitude must be > 0 and at most 1 m" in single_error_line(err)
    # beyond 10 turns the joint refuses too
    code, _, err = run_cli(capsys, [*JOINT_ARGS[:-2], "--reference", "step",
                                    "--ref-amplitude", "63", "--duration", "1.2"])
    assert code == 2 and "at most 1 m" in single_error_line(err) and "10 turns" in err
    code, _, err = run_cli(capsys, [*JOINT_ARGS, "--plant", "simulation"])
    assert code == 2 and "a linear actuator, the design's a rotary one" in err


def test_the_report_says_the_seff_step_predicts_over_the_declared_delay(
        capsys: pytest.CaptureFixture[str]) -> None:
    """Issue 26 item 3: with a delay declared the SEFF step knows it, and the report's
    bench line says so (a force loop it still does not model); BIC's does not."""
    code, out, err = run_cli(capsys, [*SEFF_ARGS, "--delay", "0.5ms", "--backend", "numpy"])
    assert code == 0, err
    bench = [line for line in out.splitlines() if line.startswith("bench:")]
    assert bench == ["bench:    delay 0.5 ms ([hardware]; the SEFF step predicts over the "
                     "delay, the rest the controller does not model)"]
    code, out, err = run_cli(capsys, ["simulate", "--law", "bic", "--k-des", "k", *FAST,
                                      "--delay", "0.5ms", "--backend", "numpy"])
    assert code == 0, err
    assert ("bench:    delay 0.5 ms ([hardware]; the controller does not model it)"
            in out.splitlines())
