"""Closed-loop simulation, identification, tuning rule and Table 2."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg
import sympy as sp

from sea_codegen import model as m
from sea_codegen.analysis.table2 import CONTROLLERS, TABLE2_CASES, case_controller
from sea_codegen.analysis.tuning import tuned, tuned_design
from sea_codegen.cli import main
from sea_codegen.codegen.backend import generated_dir_for
from sea_codegen.derive import bic
from sea_codegen.design import Design
from sea_codegen.errors import SimulationError
from sea_codegen.numeric.gains import default_tuning
from sea_codegen.params import SeaParams
from sea_codegen.plant import held_over_sample
from sea_codegen.sim import run as sim
from sea_codegen.sim.loop import Sensors, spectral_radius

P = SeaParams.preset("simulation")


def test_identify_recovers_a_known_impedance() -> None:
    rng = np.random.default_rng(0)
    n = 500
    x = np.zeros((n, 4))
    x[:, 3], x[:, 2] = rng.normal(size=n), rng.normal(size=n)
    xdd = rng.normal(size=n)
    f = -(3000.0 * x[:, 3] + 7.0 * x[:, 2] + 0.4 * xdd)
    res = sim.SimResult(t=np.arange(n) * 1e-3, x=x, xdd_l=xdd, f_ext=f, u=np.zeros(n),
                      status=np.zeros(n, dtype=np.int64), y=np.zeros((n, 2)))
    ident = sim.fit_impedance(res)
    assert (ident.k, ident.b, ident.M) == pytest.approx((3000.0, 7.0, 0.4), rel=1e-10)
    assert sim.percent_errors(ident, 1500.0, 7.0, 0.4) == pytest.approx((100.0, 0.0, 0.0),
                                                                      abs=1e-8)


def test_substeps_compose_to_the_sample() -> None:
    PhiS, Gu, Gf = held_over_sample(P, 1e-3, 10)
    pm = m.plant_model()
    subs = m.param_subs(P.as_dict())
    A = np.array(pm.A.subs(subs), dtype=float)
    B = np.array(pm.B.subs(subs), dtype=float)
    big = np.zeros((5, 5))
    big[:4, :4], big[:4, 4:] = A, B
    E = scipy.linalg.expm(big * 1e-3)
    assert np.allclose(PhiS, E[:4, :4], rtol=1e-10, atol=1e-13)
    assert np.allclose(Gu, E[:4, 4], rtol=1e-9, atol=1e-15)
    assert Gf.shape == (10, 4)


@pytest.mark.parametrize(("case", "kf", "bf"), TABLE2_CASES)
def test_tuning_rule_is_stable_for_every_case(case: str, kf: float, bf: float | None) -> None:
    for kind in CONTROLLERS:
        if kind == "BIC" and kf > 1:
            continue
        design = tuned_design(Design(P, case_controller(kind, P, kf, bf)))
        assert spectral_radius(design) < 1.0, (case, kind)


def test_unreachable_tuning_is_refused() -> None:
    with pytest.raises(SimulationError, match="cannot render"):
        tuned("bic", P, 40 * P.k)


@pytest.mark.parametrize("law", ["seff-spring", "bic-af"])
def test_c_and_numpy_backends_agree(law: str) -> None:
    """Same loop through the generated C and the NumPy reference. The encoders are ideal
    here: with 0.1 µm a rounding difference that crosses a quantisation
    boundary flips one reading, and at k_des = 2k the loop's response to such a flip grows
    for a while (the loop with a frozen encoder is unstable), so the runs part ways."""
    design = tuned(law, P, 2 * P.k)  # type: ignore[arg-type]
    sc = sim.Scenario(duration=1.0, sensors=Sensors(encoder_step=0.0, load_encoder_step=0.0))
    a, b = sim.simulate(design, sc, "c"), sim.simulate(design, sc, "numpy")
    assert a.stable and b.stable
    assert np.max(np.abs(a.u - b.u)) < 1e-9 * np.max(np.abs(b.u))
    assert np.max(np.abs(a.x - b.x)) < 1e-9 * np.max(np.abs(b.x))


def test_seff_renders_twice_the_spring() -> None:
    design = tuned("seff-spring", P, 2 * P.k)
    res = sim.simulate(design, sim.Scenario())
    k_err, _, _ = sim.percent_errors(sim.fit_impedance(res), 2 * P.k, P.B_l, P.M_l)
    assert res.stable and abs(k_err) < 2.0


@pytest.mark.parametrize("law", ["eq9", "ff_ref"])
def test_bic_static_stiffness_follows_the_derived_law(law: str) -> None:
    """At 0.3 Hz the BIC of (9) renders Λ_P k_des/(1 + Λ_P) (derived), the f_ref
    feedforward law k_des: the simulation agrees with the derivation."""
    kd = 0.5 * P.k
    design = tuned("bic", P, kd, bic_law=law)
    sc = sim.Scenario(duration=6.0, force=lambda t: 5.0 * np.sin(2 * np.pi * 0.3 * t))
    res = sim.simulate(design, sc)
    k_id = sim.fit_impedance(res).k
    dc = bic.stiffness_at_dc(bic.rendered_impedance_bic("spring"))
    assert design.controller is not None and design.controller.P is not None
    lam_p = design.controller.P / P.k
    want = float(dc.subs({m.Lambda_P: lam_p, m.k_des: kd})) if law == "eq9" else kd
    assert k_id == pytest.approx(want, rel=0.03)
    assert sp.simplify(dc - m.Lambda_P * m.k_des / (1 + m.Lambda_P)) == 0


def test_table2_rows_and_json(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["simulate", "--table2", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)["rows"]
    assert [(r["case"], r["controller"]) for r in rows] == [
        (c, k) for c, kf, _ in TABLE2_CASES for k in CONTROLLERS
        if not (k == "BIC" and kf > 1)]
    assert all(r["stable"] for r in rows)
    assert {"case", "controller", "k_err_pct", "b_err_pct", "M_err_pct", "stable", "u_rms",
            "law", "k_des", "b_des", "P", "D"} <= set(rows[0])
    by = {(r["case"], r["controller"]): r for r in rows}
    # the paper: BIC and BIC-AF coincide at k_des = k (with the f_ref feedforward law)
    for key in ("k_err_pct", "b_err_pct", "M_err_pct"):
        assert by[("k", "BIC")][key] == pytest.approx(by[("k", "BIC-AF")][key], rel=1e-9)
    # the default tuning renders what was asked for (issue 11): SEFF k within 1 % in all
    # five cases, SEFF Voigt b within 10 %, BIC-AF at k within 1 %
    seff = [r for r in rows if r["controller"] == "SEFF"]
    assert len(seff) == 5 and all(abs(r["k_err_pct"]) <= 1.0 for r in seff), seff
    assert all(abs(r["b_err_pct"]) <= 10.0 for r in seff if r["b_des"] is not None)
    assert abs(by[("k", "BIC-AF")]["k_err_pct"]) <= 1.0
    assert not any(math.isnan(r["k_err_pct"]) for r in rows)
    # every row carries the tuning it ran with; BIC / BIC-AF also as Lambda_P, Lambda_D
    for r in rows:
        assert math.isfinite(r["P"]) and math.isfinite(r["D"])
        if r["controller"] != "SEFF":
            assert r["Lambda_P"] == pytest.approx(r["P"] / P.k, rel=1e-12)
            assert r["Lambda_D"] == pytest.approx(r["D"] / P.k, rel=1e-12)
        else:
            assert "Lambda_P" not in r


def test_gravity_needs_the_support_accelerometer() -> None:
    """With gravity along the axis, the load accelerometer alone biases the SEFF estimate
    (the step has no gravity model) and the load sags further; the support accelerometer
    (Δa = a_l - a_r, (5)) removes it. How much further depends on the tuning: 2.6 times at
    a slow motor mode (8 Hz, used here), about 1.0 at the default (fidelity) tuning, whose
    fast motor mode holds the load whatever the estimate says."""
    base = tuned("seff-spring", P, P.k)
    design = base.with_controller(base.require_controller().retuned(
        *default_tuning(P, 8.0, 0.7)))
    quiet = dict(duration=2.0, force=lambda t: 0.0 * t)
    level = sim.simulate(design, sim.Scenario(**quiet))  # type: ignore[arg-type]
    alone = sim.simulate(design, sim.Scenario(gravity=9.81, **quiet))  # type: ignore[arg-type]
    support = sim.simulate(design, sim.Scenario(gravity=9.81, support_accelerometer=True,
                                                **quiet))  # type: ignore[arg-type]
    sag = lambda r: float(np.mean(r.x[-500:, 3]))  # noqa: E731
    # with Δa the rendered spring k_des carries the load's weight: sag M_l g / k_des; the
    # motor holds both weights; without the support accelerometer the sag is far larger
    assert abs(sag(level)) < 1e-5
    assert sag(support) == pytest.approx(-P.M_l * 9.81 / P.k, rel=0.05)
    assert float(np.mean(support.u[-500:])) == pytest.approx((P.M_m + P.M_l) * 9.81, rel=0.02)
    assert abs(sag(alone)) > 2 * abs(sag(support))
    assert all(r.stable for r in (level, alone, support))


def test_c_backend_uses_c_generated_for_the_actuator(tmp_path: Path) -> None:
    """For an actuator other than the preset, the C is generated for it (cached): the C
    loop equals the NumPy loop."""
    import os

    other = SeaParams(M_m=0.9, B_m=3.0, M_l=0.25, B_l=2.0, k=2500.0)
    os.environ["SEA_CODEGEN_CACHE"] = str(tmp_path)
    try:
        folder = generated_dir_for(Design(other, Ts=1e-3))
        assert folder.is_relative_to(tmp_path) and (folder / "seff_spring_api.h").exists()
        assert "k=2500" in (folder / "seff_spring.c").read_text().splitlines()[0]
        design = tuned("seff-spring", other, other.k)
        sc = sim.Scenario(duration=0.5, sensors=Sensors(encoder_step=0.0, load_encoder_step=0.0))
        a, b = sim.simulate(design, sc, "c"), sim.simulate(design, sc, "numpy")
        assert np.max(np.abs(a.u - b.u)) < 1e-9 * np.max(np.abs(b.u))
    finally:
        del os.environ["SEA_CODEGEN_CACHE"]


def test_cache_key_changes_with_the_generator(monkeypatch: pytest.MonkeyPatch,
                                              tmp_path: Path) -> None:
    """A cached generated folder written by another version of the generator is not
    reused: the key holds the generator's fingerprint."""
    from sea_codegen.codegen import backend, paths

    monkeypatch.setenv("SEA_CODEGEN_CACHE", str(tmp_path))
    design = Design(P.scaled(k=1.3))
    calls: list[Path] = []

    def fake_write(folder: Path, steps: object) -> list[Path]:
        calls.append(folder)
        (folder / "bic_f32_api.h").write_text("stub")
        return []

    import sea_codegen.codegen.emit as emit

    monkeypatch.setattr(emit, "write_generated", fake_write)
    a = backend.generated_dir_for(design)
    assert backend.generated_dir_for(design) == a and len(calls) == 1  # reused
    monkeypatch.setattr(paths, "generator_fingerprint", lambda: "another generator")
    b = backend.generated_dir_for(design)
    assert b != a and len(calls) == 2


def test_the_simulated_sensors_follow_the_designs_set() -> None:
    """Issue 27: a SEFF design on the motor + load encoder + torque sensor set reads, in
    the order of its y, the quantised motor and load encoders (the load encoder's own step)
    and the spring's force k (x_m - x_l) with the torque sensor's noise."""
    from sea_codegen.design import Controller, NoiseSpec

    names = ("motor_encoder", "load_encoder", "spring_torque")
    noise = NoiseSpec(sensors=names, load_encoder_step=2e-6, torque_variance=0.04)
    d = Design(P, Controller("seff-spring", P.k, P=8000.0, D=80.0), noise)
    s = Sensors.of(d)
    assert (s.load_encoder_step, s.torque_variance) == (2e-6, 0.04)
    res = sim.simulate(d, sim.Scenario(duration=2.0), "numpy")
    assert res.stable and res.outputs == ("x_m_enc", "x_l_enc", "tau_s")
    assert res.y.shape == (2000, 3)
    q = 1e-7
    np.testing.assert_array_equal(res.y[:, 0], q * np.round(res.x[:, 1] / q))
    np.testing.assert_array_equal(res.y[:, 1], 2e-6 * np.round(res.x[:, 3] / 2e-6))
    torque_noise = res.y[:, 2] - P.k * (res.x[:, 1] - res.x[:, 3])
    assert np.std(torque_noise) == pytest.approx(0.2, rel=0.05)
    assert abs(np.mean(torque_noise)) < 0.02
    # the paper's set reads as before: the motor encoder and the accelerometer
    paper = sim.simulate(Design(P, Controller("seff-spring", P.k, P=8000.0, D=80.0)),
                         sim.Scenario(duration=0.2), "numpy")
    assert paper.outputs == ("x_m_enc", "a_l") and paper.y.shape == (200, 2)


def test_the_simulated_gyroscope_reads_the_load_velocity_with_its_bias() -> None:
    """Issue 28: a set with the load gyroscope reads xdot_l plus white noise of its
    variance and the truth's bias (Sensors.gyro_bias; the design's filter knows none)."""
    import dataclasses

    from sea_codegen.design import Controller, NoiseSpec

    names = ("motor_encoder", "load_accel", "load_gyro")
    d = Design(P, Controller("seff-spring", P.k, P=8000.0, D=80.0),
               NoiseSpec(sensors=names, gyro_variance=1e-4))
    s = Sensors.of(d)
    assert (s.gyro_variance, s.gyro_bias) == (1e-4, 0.0)
    biased = dataclasses.replace(s, gyro_bias=0.05)
    res = sim.simulate(d, sim.Scenario(duration=2.0, sensors=biased), "numpy")
    assert res.stable and res.outputs == ("x_m_enc", "a_l", "xdot_l_gyro")
    noise = res.y[:, 2] - res.x[:, 2]
    assert np.std(noise) == pytest.approx(0.01, rel=0.05)
    assert np.mean(noise) == pytest.approx(0.05, abs=0.001)


@pytest.mark.parametrize("operating_angle", [None, -math.pi / 2])
def test_the_simulated_mounted_accelerometer_reads_the_steps_model(
        operating_angle: float | None) -> None:
    """Issue 28: a rotary joint's accelerometer at r = 0.3 m reads, as the step's model
    says, r alpha_l [m/s^2] plus its noise (0.006 m^2/s^4), and linearised about the
    hanging pose also g theta_l (the slope -g sin(theta_0 - theta_g) = g)."""
    from sea_codegen.design import Controller, NoiseSpec

    joint = SeaParams.rotary(J_l=0.25, b_l=2.0, k=2300.0,
                             drive=SeaParams.preset("walkman-2300").drive)
    d = Design(joint, Controller("seff-spring", 4600.0, P=78824.7, D=148.611),
               NoiseSpec(accel_radius=0.3, operating_angle=operating_angle))
    res = sim.simulate(d, sim.Scenario(duration=1.0), "numpy")
    assert res.stable and res.outputs == ("x_m_enc", "a_t")
    slope = 0.0 if operating_angle is None else 9.80665
    noise = res.y[:, 1] - (0.3 * res.xdd_l + slope * res.x[:, 3])
    assert np.std(noise) == pytest.approx(math.sqrt(0.006), rel=0.05)
    assert abs(np.mean(noise)) < 0.01


def test_a_set_runs_on_its_generated_c(capsys: pytest.CaptureFixture[str]) -> None:
    """Another sensor set than the paper's runs on its own generated C by default (issue
    27, item 3), and that C gives the NumPy reference's run."""
    from sea_codegen.design import Controller, NoiseSpec

    d = Design(P, Controller("seff-spring", P.k, P=8000.0, D=80.0),
               NoiseSpec(sensors=("motor_encoder", "load_encoder")))
    c = sim.simulate(d, sim.Scenario(duration=0.1), "c")
    ref = sim.simulate(d, sim.Scenario(duration=0.1), "numpy")
    assert c.outputs == ("x_m_enc", "x_l_enc") and c.y.shape == (100, 2)
    np.testing.assert_allclose(c.u, ref.u, rtol=0.0, atol=1e-9 * float(np.max(np.abs(ref.u))))
    assert main(["simulate", "--sensors", "motor_encoder,load_encoder", "--k-des", "k",
                 "--P", "8000", "--D", "80", "--duration", "0.5", "--json"]) == 0
    out = capsys.readouterr()
    assert "not generated" not in out.err and json.loads(out.out)["input"]["backend"] == "c"

