"""The one closed-loop assembly (sea_codegen.sim.loop) against python-control."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import control
import numpy as np
import pytest

from sea_codegen.analysis.tuning import tuned
from sea_codegen.design import Controller, Design, Hardware
from sea_codegen.designfile import load_design
from sea_codegen.numeric import estimator as est
from sea_codegen.params import SeaParams
from sea_codegen.sim.loop import (
    OUTPUTS,
    Sensors,
    assemble_loop,
    closed_loop,
    loop_impedance,
    loop_radii,
    rendered_impedance,
    sampled_impedance,
)
from sea_codegen.sim.run import Backend, Scenario, simulate

SIM = SeaParams.preset("simulation")
CASES = [("seff-spring", 2.0, None), ("seff-voigt", 0.5, 0.5), ("bic-af", 1.0, None),
         ("bic", 0.5, None)]


@pytest.mark.parametrize(("force_order", "accelerometer", "gravity"),
                         [(0, "load", "none"), (1, "load", "none"), (0, "delta", "input")])
def test_kalman_gain_matches_python_control_dlqe(force_order: int, accelerometer: str,
                                                 gravity: str) -> None:
    """control.dlqe returns the predictor gain A P C^T (C P C^T + R)^-1 of
    x[k+1|k] = A x[k|k-1] + L (y - C x[k|k-1]); ours is L_p = A M with M the
    current-estimate gain, so M = A^-1 L_p."""
    nm = est.numeric_model(SIM, force_order, accelerometer, gravity)  # type: ignore[arg-type]
    dm = est.discretize(nm, 1e-3)
    kg = est.steady_state_kalman(dm)
    n = dm.A.shape[0]
    L, P, _ = control.dlqe(dm.A, np.eye(n), dm.C, dm.Q, dm.R)
    np.testing.assert_allclose(kg.L_p, L, rtol=1e-6, atol=1e-9 * np.max(np.abs(L)))
    np.testing.assert_allclose(kg.P, P, rtol=1e-6, atol=1e-9 * np.max(np.abs(P)))
    np.testing.assert_allclose(kg.M, np.linalg.solve(dm.A, L), rtol=1e-6,
                               atol=1e-9 * np.max(np.abs(kg.M)))
    # the filter (predictor) form is not the current-estimate form: they differ by A
    assert not np.allclose(kg.M, L, rtol=1e-3)


@pytest.mark.parametrize(("law", "kf", "bf"), CASES)
def test_closed_loop_is_the_assembled_loop(law: str, kf: float, bf: float | None) -> None:
    design = tuned(law, SIM, kf * SIM.k, None if bf is None else bf * SIM.B_l)  # type: ignore[arg-type]
    sys = closed_loop(design)
    loop = assemble_loop(design)
    assert isinstance(sys, control.StateSpace)
    assert sys.dt == design.Ts == 1e-3
    assert sys.ninputs == 1 and sys.noutputs == 3
    assert tuple(sys.output_labels) == OUTPUTS
    np.testing.assert_array_equal(sys.A, loop.A)
    poles = control.poles(sys)
    assert np.max(np.abs(poles)) == pytest.approx(loop.spectral_radius, rel=1e-12)
    assert loop.spectral_radius < 1.0


@pytest.mark.parametrize(("law", "kf", "bf"), CASES)
def test_frequency_response_matches_python_control(law: str, kf: float,
                                                   bf: float | None) -> None:
    """Our own evaluation of the loop's transfer function (a linear solve per frequency)
    against control.frequency_response of the StateSpace."""
    design = tuned(law, SIM, kf * SIM.k, None if bf is None else bf * SIM.B_l)  # type: ignore[arg-type]
    loop = assemble_loop(design)
    sys = closed_loop(design)
    w = np.logspace(-1, math.log10(0.99 * math.pi / design.Ts), 40)
    resp = control.frequency_response(sys, w)
    z = np.exp(1j * w * design.Ts)
    n = loop.A.shape[0]
    X = np.linalg.solve(z[:, None, None] * np.eye(n)[None] - loop.A[None],
                        np.tile(loop.b_f.astype(complex), (len(w), 1))[:, :, None])[:, :, 0]
    ours = {"xdot_l": X[:, 2], "x_l": X[:, 3], "u": X @ loop.C_u[0] + loop.d_f}
    for i, name in enumerate(OUTPUTS):
        theirs = np.asarray(resp.complex[i, 0])
        np.testing.assert_allclose(theirs, ours[name], rtol=1e-7,
                                   atol=1e-10 * np.max(np.abs(ours[name])))


@pytest.mark.parametrize(("law", "kf", "bf"), CASES)
def test_rendered_impedance_is_the_sampled_one_and_the_held_input_response_at_low_f(
        law: str, kf: float, bf: float | None) -> None:
    design = tuned(law, SIM, kf * SIM.k, None if bf is None else bf * SIM.B_l)  # type: ignore[arg-type]
    f = np.logspace(-1, 1, 30)
    frd = rendered_impedance(design, f)
    assert isinstance(frd, control.FrequencyResponseData)
    I = sampled_impedance(design, 2 * np.pi * f)
    np.testing.assert_array_equal(np.asarray(frd.complex).reshape(-1), I)
    np.testing.assert_array_equal(frd.omega, 2 * np.pi * f)
    # A force held over each sample is the sinusoid delayed by about Ts/2: the
    # sample-instant impedance of the StateSpace agrees with the inter-sample one to
    # O(w Ts) (measured: at most 3.3 w Ts at 0.1-10 Hz, SEFF at 2k).
    held = -1.0 / np.asarray(control.frequency_response(closed_loop(design)[0, 0],
                                                        2 * np.pi * f).complex).reshape(-1)
    rel = np.abs(held - I) / np.abs(I)
    wTs = 2 * np.pi * f * design.Ts
    assert np.all(rel <= 5.0 * wTs), np.max(rel / wTs)
    assert np.all(rel > 0.0)  # they are not the same computation


def test_model_error_changes_the_loop() -> None:
    """``plant=`` is the true actuator: a 10 % heavier motor is a different loop."""
    design = tuned("seff-spring", SIM, 2 * SIM.k)
    a = assemble_loop(design)
    b = assemble_loop(design, plant=SIM.scaled(M_m=1.1))
    assert a.A.shape == b.A.shape
    assert np.max(np.abs(a.A - b.A)) > 1e-3


def test_the_sensors_are_the_designs_estimators() -> None:
    """A design's [estimator] describes its sensors: the loop's noise (tune's u RMS
    prediction) and the simulation's quantisation and accelerometer noise use them, not
    the paper's (a new user's 17-bit rotary encoder got the paper's 0.1 µm: u RMS 31x
    low). The paper's NoiseSpec gives the paper's Sensors()."""
    from sea_codegen.design import Controller, Design
    from sea_codegen.sim.loop import Sensors, assemble_loop
    from sea_codegen.sim.loop_noise import predict_noise_and_jitter
    from sea_codegen.sim.run import Scenario, simulate

    sim = SeaParams.preset("simulation")
    assert Sensors.of(Design(sim)) == Sensors()
    noisy = est.NoiseSpec(encoder_step=5e-5, accel_variance=0.5)
    c = Controller("seff-spring", sim.k, P=7716.0, D=60.0)
    d, paper = Design(sim, c, estimator=noisy), Design(sim, c)
    s = Sensors.of(d)
    assert (s.encoder_step, s.load_encoder_step, s.accel_variance) == (5e-5, 5e-5, 0.5)
    loop = assemble_loop(d)
    assert np.array_equal(loop.V, np.diag([5e-5**2 / 12, 0.5]))
    # tune's noise figures: the loop without sensors predicts what the explicit ones do
    assert predict_noise_and_jitter(loop) == predict_noise_and_jitter(
        assemble_loop(d, sensors=s))
    assert predict_noise_and_jitter(loop)[0] > 10 * predict_noise_and_jitter(
        assemble_loop(d, sensors=Sensors()))[0]
    quiet = Scenario(duration=1.0, force=lambda t: 0.0 * t)
    u_noisy = simulate(d, quiet).u[200:]
    assert np.array_equal(u_noisy, simulate(d, Scenario(duration=1.0, force=lambda t: 0.0 * t,
                                                        sensors=s)).u[200:])
    u_paper = simulate(d, Scenario(duration=1.0, force=lambda t: 0.0 * t,
                                   sensors=Sensors())).u[200:]
    assert np.std(u_noisy) > 10 * np.std(u_paper)
    assert not np.array_equal(assemble_loop(paper).V, loop.V)


def test_closed_loop_holds_f_ext_so_its_impedance_is_not_the_rendered_one() -> None:
    """closed_loop's docstring (issue 24): -1/H(f_ext -> xdot_l) of the held-force system
    differs from rendered_impedance in the real part (17.5 against 4.3 N s/m at 1 Hz on the
    simulation preset at 2k), while the imaginary parts agree within 0.3 %."""
    d = tuned("seff-spring", SIM, 2 * SIM.k)
    loop = closed_loop(d)
    w = 2 * math.pi * 1.0
    held = -1 / complex(loop[0, 0](np.exp(1j * w * d.Ts)))
    rendered = complex(rendered_impedance(d, [1.0]).complex[0])
    assert held.real == pytest.approx(17.5, abs=0.05)
    assert rendered.real == pytest.approx(4.3, abs=0.05)
    assert held.imag == pytest.approx(rendered.imag, rel=3e-3)


# ---------------------------------------------------------------------------------------
# The actuator on the bench: delay and force loop (issue 26)
# ---------------------------------------------------------------------------------------
BENCH_2K = Path(__file__).parent / "data" / "sim_2k_4pct.toml"
"""``tune --params simulation --k-des 2k --uncertainty 4%`` (free gains, margin 0.40)."""


def _margin(design: Design, hardware: Hardware) -> tuple[float, float]:
    """(spectral radius, min Re I [N s/m] on 20000 points 0.1 Hz to Nyquist) as
    benchmarks/bench_delay.py computes them."""
    f = np.geomspace(0.1, 0.999 * 0.5 / design.Ts, 20000)
    loop = assemble_loop(design, hardware=hardware)
    return loop.spectral_radius, float(loop_impedance(loop, design.sea, 2 * np.pi * f).real.min())


@pytest.mark.parametrize(("hardware", "rho", "re_min"), [
    (Hardware(), 0.98647, 2.2366),
    (Hardware(delay=1e-4), 0.98604, 0.9808),  # passive at 0.1 ms
    (Hardware(delay=2e-4), 0.98604, -0.6765),  # not at 0.2 ms
    (Hardware(delay=5e-4), 0.98604, -10.006),
    (Hardware(delay=1e-3), 1.03075, -104.50),  # unstable at one tick
    (Hardware(force_bandwidth=2000.0), 0.98604, 1.2900),
    (Hardware(force_bandwidth=1000.0), 0.98604, 0.1230),  # passive at 1 kHz
    (Hardware(force_bandwidth=500.0), 0.98604, -3.0286),  # not at 500 Hz
    (Hardware(force_bandwidth=300.0), 0.98604, -10.228),
])
def test_the_issues_figures_of_the_2k_design_on_the_bench(hardware: Hardware, rho: float,
                                                          re_min: float) -> None:
    """Issue 26's figures of the 2k design with a delay and with a force loop."""
    got_rho, got_re = _margin(load_design(BENCH_2K), hardware)
    assert got_rho == pytest.approx(rho, abs=1e-5)
    assert got_re == pytest.approx(re_min, rel=1e-4)


def test_one_tick_late_is_benchmarks_bench_delay() -> None:
    """The delay of a full tick is the ad-hoc loop of benchmarks/bench_delay.py (one state
    holding u_k for the next sample), matrix for matrix."""
    spec = importlib.util.spec_from_file_location(
        "bench_delay", Path(__file__).parents[1] / "benchmarks" / "bench_delay.py")
    assert spec is not None and spec.loader is not None
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    design = load_design(BENCH_2K)
    theirs = bench.delayed(assemble_loop(design))
    ours = assemble_loop(design, hardware=Hardware(delay=design.Ts))
    np.testing.assert_allclose(ours.A, theirs.A, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(ours.direct, theirs.direct, rtol=1e-9, atol=1e-15)
    # (its b_f is left as the ideal loop's: the held force's plant columns, plus direct)
    ideal = assemble_loop(design)
    held = theirs.direct + np.pad(ideal.b_f[:4] - ideal.direct[:4], (0, len(theirs.direct) - 4))
    np.testing.assert_allclose(ours.b_f, held, rtol=1e-9, atol=1e-15)
    assert ours.spectral_radius == pytest.approx(1.0307495, abs=1e-7)


def test_the_design_declares_its_hardware_and_every_loop_function_uses_it() -> None:
    design = load_design(BENCH_2K)
    late = design.replace(hardware=Hardware(delay=5e-4, force_bandwidth=800.0))
    w = 2 * np.pi * np.array([1.0, 90.0])
    # a force loop declared is the plant's alone (no step models it) ...
    lag = design.replace(hardware=Hardware(force_bandwidth=800.0))
    np.testing.assert_array_equal(sampled_impedance(lag, w),
                                  sampled_impedance(design, w, hardware=lag.hardware))
    assert not np.allclose(sampled_impedance(lag, w), sampled_impedance(design, w))
    # ... a delay declared the step knows too (it predicts over it): not the same loop as
    # the delay on the plant alone
    assert not np.allclose(sampled_impedance(late, w),
                           sampled_impedance(design, w, hardware=late.hardware), rtol=1e-3)
    sys = closed_loop(late)
    assert sys.nstates == assemble_loop(design).A.shape[0] + 2  # f_m and u_{k-1}
    np.testing.assert_array_equal(sys.A, assemble_loop(late).A)
    np.testing.assert_array_equal(rendered_impedance(late, [90.0]).frdata[0, 0],
                                  sampled_impedance(late, w[1:]))
    assert loop_radii(late, gain_scales=(1.0,)) == [assemble_loop(late).spectral_radius]


def _sine_impedance(design: Design, fr: float, backend: Backend) -> complex:
    """The impedance a 2 s time run of ``design`` renders to a 1 N sine of ``fr`` [Hz] on
    the load (ideal sensors, 10 µs sub-steps; the second second) [N s/m]."""
    scenario = Scenario(duration=2.0, substeps=100,
                        sensors=Sensors(encoder_step=0.0, load_encoder_step=0.0,
                                        accel_variance=0.0),
                        force=lambda t: np.sin(2 * np.pi * fr * t))
    res = simulate(design, scenario, backend=backend)
    half = len(res.t) // 2
    e = np.exp(-2j * np.pi * fr * res.t[half:])
    return complex(-np.mean(res.f_ext[half:] * e) / np.mean(res.x[half:, 2] * e))


@pytest.mark.parametrize(("law", "kf", "hardware", "fr"), [
    ("seff-spring", 2.0, Hardware(delay=5e-4), 90.0),
    ("seff-spring", 2.0, Hardware(force_bandwidth=500.0), 100.0),
    ("bic-af", 1.0, Hardware(delay=2e-4, force_bandwidth=2000.0), 45.0),
])
def test_the_loop_on_the_bench_is_the_simulated_sine(law: str, kf: float, hardware: Hardware,
                                                     fr: float) -> None:
    """The sampled loop with a delay and a force loop against the time simulation of a
    sine (ideal sensors, NumPy step, 10 µs sub-steps), where the delay costs most."""
    base = load_design(BENCH_2K) if law == "seff-spring" else tuned(law, SIM, kf * SIM.k)  # type: ignore[arg-type]
    design = base.replace(hardware=hardware)
    measured = _sine_impedance(design, fr, "numpy")
    analytic = sampled_impedance(design, np.array([2 * np.pi * fr]))[0]
    ideal = sampled_impedance(base, np.array([2 * np.pi * fr]))[0]
    assert abs(measured - analytic) < 5e-5 * abs(analytic)  # (1e-6 to 2e-5 measured)
    assert abs(ideal - analytic) > 100 * abs(measured - analytic)  # the hardware is seen
    if law == "seff-spring":  # the bench costs damping there, in time as in the loop
        assert measured.real < ideal.real - 2.5


@pytest.mark.parametrize("delay", [4e-4, 1e-3])
def test_the_step_that_knows_the_delay_is_stable_by_separation(delay: float) -> None:
    """Issue 26 item 3: the 2k design is unstable one tick late when its step does not
    know the delay (1.0307); declared, the step predicts the state to the instant its
    force acts, and on the nominal plant the loop's eigenvalues are the ideal loop's and a
    zero (u_prev): the state at t_k + delay evolves as the ideal loop's state at t_k
    (separation). Not passive, though: the external force the step cannot predict acts
    unanswered for the delay (min Re I -24.2 N s/m at one tick, at 0.1 Hz)."""
    design = load_design(BENCH_2K)
    late = design.replace(hardware=Hardware(delay=delay))
    ideal = np.sort(np.abs(np.linalg.eigvals(assemble_loop(design).A)))
    knows = np.sort(np.abs(np.linalg.eigvals(assemble_loop(late).A)))
    assert knows.shape == (ideal.size + 1,) and knows[0] < 1e-9
    np.testing.assert_allclose(knows[1:], ideal, rtol=1e-7)
    unaware = assemble_loop(design, hardware=late.hardware).spectral_radius
    assert unaware == pytest.approx({4e-4: 0.9860372, 1e-3: 1.0307495}[delay], abs=1e-6)
    if delay == 1e-3:
        rho, re_min = _margin(late, late.hardware)
        assert rho < 0.99 and re_min == pytest.approx(-24.224, abs=2e-3)


def test_the_voigt_step_that_knows_the_delay_is_stable_by_separation() -> None:
    """The same separation for the Voigt step (its filter also estimates fdot_ext):
    0.6 ms declared, the ideal loop's eigenvalues and a zero."""
    design = Design(SIM, Controller("seff-voigt", 0.5 * SIM.k, P=4000.0, D=60.0,
                                    b_des=10.0))
    late = design.replace(hardware=Hardware(delay=6e-4))
    ideal = np.sort(np.abs(np.linalg.eigvals(assemble_loop(design).A)))
    knows = np.sort(np.abs(np.linalg.eigvals(assemble_loop(late).A)))
    assert knows[0] < 1e-9
    np.testing.assert_allclose(knows[1:], ideal, rtol=1e-9)


@pytest.mark.parametrize(("delay", "fr"), [(1e-3, 5.0), (1e-3, 68.0), (4e-4, 90.0)])
def test_the_c_step_that_knows_the_delay_renders_the_analysed_impedance(delay: float,
                                                                        fr: float) -> None:
    """The generated C step of a design that declares the delay, in closed loop with the
    delayed plant (``simulate(backend="c")``: the exact split sample, ideal sensors, a
    sine on the load): the impedance it renders is the sampled loop's of the delay-aware
    step (measured within 1e-5), not the loop of the step that does not know the delay
    (at 68 Hz one tick late: -0.86 + 166j against -101 + 442j N s/m)."""
    base = load_design(BENCH_2K)
    design = base.replace(hardware=Hardware(delay=delay))
    measured = _sine_impedance(design, fr, "c")
    w = np.array([2 * np.pi * fr])
    analytic = sampled_impedance(design, w)[0]
    unaware = sampled_impedance(base, w, hardware=design.hardware)[0]
    assert abs(measured - analytic) < 5e-5 * abs(analytic)
    assert abs(unaware - analytic) > 100 * abs(measured - analytic)


def test_the_papers_design_one_tick_late() -> None:
    """The paper's design (SEFF spring 2k, P = 4000, D = 60) one tick late: the figures of
    docs/embedding.md and issue 26 (spectral radius 0.9892974, min Re I -8.606 N s/m)."""
    design = Design(SIM, Controller("seff-spring", 2 * SIM.k, P=4000.0, D=60.0))
    rho, re_min = _margin(design, Hardware(delay=design.Ts))
    assert rho == pytest.approx(0.9892974, abs=5e-8)
    assert re_min == pytest.approx(-8.606, abs=5e-4)
    assert _margin(design, Hardware())[1] == pytest.approx(1.867, abs=5e-4)


def test_the_noise_of_a_sensor_set_predicted_is_what_a_run_measures() -> None:
    """Issue 27: the loop of the motor encoder + load accelerometer + torque sensor set (the
    torque sensor's row and noise in the loop's V, its readings in the time run): with ideal
    encoders the two white noises alone drive u; the Lyapunov prediction and a 20 s
    NumPy run agree within sampling error (RMS of ~20000 correlated samples: 5 %), and
    without the torque sensor's noise the prediction falls (the row is read)."""
    from sea_codegen.design import Controller, Design
    from sea_codegen.sim.loop import Sensors, assemble_loop
    from sea_codegen.sim.loop_noise import predict_noise
    from sea_codegen.sim.run import Scenario, simulate

    names = ("motor_encoder", "load_accel", "spring_torque")
    d = Design(SIM, Controller("seff-spring", 2 * SIM.k, P=60000.0, D=300.0),
               est.NoiseSpec(sensors=names, torque_variance=0.01))
    white = Sensors(encoder_step=0.0, load_encoder_step=0.0, accel_variance=0.006,
                    torque_variance=0.01)
    loop = assemble_loop(d, sensors=white)
    assert np.array_equal(loop.V, np.diag([0.0, 0.006, 0.01]))
    u_pred, du_pred = predict_noise(loop)
    res = simulate(d, Scenario(duration=20.0, force=lambda t: 0.0 * t, sensors=white),
                   "numpy")
    u = res.u[1000:]
    assert np.sqrt(np.mean(u**2)) == pytest.approx(u_pred, rel=0.05)
    assert np.sqrt(np.mean(np.diff(u) ** 2)) == pytest.approx(du_pred, rel=0.05)
    quieter = assemble_loop(d, sensors=Sensors(encoder_step=0.0, load_encoder_step=0.0,
                                                accel_variance=0.006, torque_variance=0.0))
    assert predict_noise(quieter)[0] < 0.9 * u_pred
