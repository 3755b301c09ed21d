"""The step definitions (before C): SEFF update/predict and the BIC filter bank + law."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from sea_codegen import model as m
from sea_codegen.codegen import functions
from sea_codegen.derive import bic
from sea_codegen.derive.laplace import X_l, X_m
from sea_codegen.numeric import steps
from sea_codegen.numeric.gains import seff_gains
from sea_codegen.params import SeaParams

PARAMS = SeaParams.preset("simulation")


@pytest.fixture(scope="module")
def spring() -> steps.StepDesign:
    return steps.design_step(PARAMS, "seff-spring")


def test_seff_functions_match_plain_numpy(spring: steps.StepDesign) -> None:
    tick, gains, ref_gains = functions.build_functions(spring)
    rng = np.random.default_rng(0)
    g = seff_gains(PARAMS, 2 * PARAMS.k, 4000.0, 60.0)
    K, K_r = g.K, g.K_r
    K_all = np.concatenate([K, K_r])
    tuning = [2 * PARAMS.k, 4000.0, 60.0]
    assert np.allclose(np.array(gains(tuning)).ravel(), K, rtol=1e-14)
    assert np.allclose(np.array(ref_gains(tuning)).ravel(), K_r, rtol=1e-14)
    limited = 0
    for i in range(40):
        xp = rng.normal(size=5) * 1e-3
        y = rng.normal(size=2) * [1e-4, 0.3]
        r = rng.normal(size=3) * [1e-3, 1e-2, 1e-1] if i % 2 else np.zeros(3)
        want = xp + spring.M @ (y - spring.C @ xp)
        u_want = -K @ want + K_r @ r
        u_max = abs(u_want) * float(rng.uniform(0.5, 1.5))
        x_post, u_raw, u, nxt, nu = (np.array(v).ravel()
                                     for v in tick(xp, y, K_all, u_max, r))
        assert np.allclose(nu, y - spring.C @ xp, rtol=1e-13, atol=1e-18)  # the gate's
        assert np.allclose(x_post, want, rtol=1e-13, atol=1e-18)
        assert u_raw[0] == pytest.approx(u_want, rel=1e-12)
        assert u[0] == pytest.approx(np.clip(u_want, -u_max, u_max), rel=1e-12)
        limited += abs(u_raw[0]) > u_max
        assert np.allclose(nxt, spring.A_d @ x_post + spring.B_d[:, 0] * u[0], rtol=1e-13,
                           atol=1e-18)
    assert 0 < limited < 40  # both branches of the limit were exercised


def test_supervision_functions_match_plain_numpy(spring: steps.StepDesign) -> None:
    """The rejected tick's time update alone, A_d x + B_d u, and the correction of
    _applied and the slew limit, x + B_d du, from the tick's expressions; BIC: the
    filters alone, A_z z + B_z y, and the reading check's full bound, the NumPy
    reference's (one SymPy source)."""
    from sea_codegen.numeric.gate import bic_bound_expressions

    time_update, correct = functions.build_supervision_functions(spring)
    rng = np.random.default_rng(4)
    for _ in range(10):
        x, u = rng.normal(size=5) * 1e-3, float(rng.normal() * 10.0)
        assert np.allclose(np.array(time_update(x, u)).ravel(),
                           spring.A_d @ x + spring.B_d[:, 0] * u, rtol=1e-13, atol=1e-18)
        assert np.allclose(np.array(correct(x, u)).ravel(), x + spring.B_d[:, 0] * u,
                           rtol=1e-15, atol=1e-18)
    bic = steps.design_bic_step(PARAMS)
    filters, bound = functions.build_bic_supervision_functions(bic)
    syms, exprs = bic_bound_expressions(bic.gate, PARAMS.k, PARAMS.B_m, PARAMS.B_l, bic.Ts)
    fn = sp.lambdify(syms, exprs, modules="math")
    for _ in range(10):
        z, y = rng.normal(size=4) * 1e-3, rng.normal(size=2) * 1e-3
        assert np.allclose(np.array(filters(z, y)).ravel(), bic.A_z @ z + bic.B_z @ y,
                           rtol=1e-12, atol=1e-15)
        h = rng.normal(size=6) * np.array([20.0, 20.0, 1e-3, 1e-3, 1e-5, 1e-5])
        assert np.allclose(np.array(bound(h)).ravel(), fn(*h), rtol=1e-14)
        assert np.all(np.array(bound(h)).ravel() >= bic.gate.bound)


def test_current_estimate_form_uses_this_ticks_measurement(spring: steps.StepDesign) -> None:
    """The chosen form: u_k reacts to y_k (no extra sample of delay)."""
    tick = functions.build_functions(spring)[0]
    g = seff_gains(PARAMS, PARAMS.k, 4000.0, 60.0)
    K = np.concatenate([g.K, g.K_r])
    xp, r = np.zeros(5), np.zeros(3)
    u0 = float(tick(xp, [0.0, 0.0], K, 1e3, r)[1])
    u1 = float(tick(xp, [1e-4, 0.0], K, 1e3, r)[1])
    assert u0 == 0.0 and abs(u1) > 1e-3


def test_bic_functions_match_plain_numpy() -> None:
    """The update of the BIC step: today's u on the signals, the reference term on the
    reference's filters (the load encoder's) and the exact derivatives."""
    d = steps.design_bic_step(PARAMS)
    update, ref_update, gains, ref_gains = functions.build_bic_functions(d)
    tuning = [1.5, 0.01, 2 * PARAMS.k, 2 * PARAMS.B_l, 0.0, 0.0, 1.0]
    K = np.concatenate([np.array(gains(tuning)).ravel(), np.array(ref_gains(tuning)).ravel()])
    assert K.shape == (12,)
    A_r, B_r, C_r, D_r, _ = d.reference_chain
    rng = np.random.default_rng(1)
    for _ in range(20):
        z, zr = rng.normal(size=4) * 1e-3, rng.normal(size=3) * 1e-3
        y, r = rng.normal(size=2) * 1e-3, rng.normal(size=3) * [1e-3, 1e-2, 1e-1]
        z_next, u = (np.array(v).ravel() for v in update(z, y, K[:6]))
        zr_next, u_ref = (np.array(v).ravel() for v in ref_update(zr, r, K[6:]))
        sigma = d.C_sig @ z + d.D_sig @ y
        rho = np.concatenate([[r[0]], C_r @ zr + D_r * r[0], r[1:]])
        assert u[0] == pytest.approx(-K[:6] @ sigma, rel=1e-12)
        assert u_ref[0] == pytest.approx(K[6:] @ rho, rel=1e-12)
        assert np.allclose(z_next, d.A_z @ z + d.B_z @ y, rtol=1e-13)
        assert np.allclose(zr_next, A_r @ zr + B_r * r[0], rtol=1e-13)


@pytest.mark.parametrize("order", [1, 2, 3])
def test_differentiator_chain_is_filtered_derivative(order: int) -> None:
    tau = 1.0 / (2 * np.pi * 100.0)
    A, B, C, D = steps._differentiator_chain(tau, order)
    for s in (3j, 100j + 5, 2000j):
        g = C @ np.linalg.solve(s * np.eye(order) - A, B) + D
        for i in range(order):
            assert g[i, 0] == pytest.approx((s / (tau * s + 1)) ** (i + 1), rel=1e-9)


def _ramp_signals(method: str) -> np.ndarray:
    d = steps.design_bic_step(PARAMS, method=method)
    z = np.zeros(d.n)
    v = 0.02  # m/s
    for i in range(400):
        y = np.array([v * i * d.Ts, -v * i * d.Ts])
        sig = d.C_sig @ z + d.D_sig @ y
        z = d.A_z @ z + d.B_z @ y
    return np.asarray(sig)


def test_bic_filters_track_a_ramp() -> None:
    sig = _ramp_signals("bilinear")
    assert sig[2] == pytest.approx(0.02, rel=1e-6)
    assert sig[3] == pytest.approx(-0.02, rel=1e-6)
    assert abs(sig[4]) < 1e-6 and abs(sig[5]) < 1e-3


def test_zoh_differentiator_is_biased_on_a_ramp() -> None:
    sig = _ramp_signals("zoh")
    x = 1e-3 * 2 * np.pi * 100.0  # Ts / tau
    assert sig[2] == pytest.approx(0.02 * x / (1 - np.exp(-x)), rel=1e-6)


def test_rest_state_is_a_fixed_point() -> None:
    d = steps.design_bic_step(PARAMS)
    y = np.array([0.003, -0.001])
    z = d.z_rest @ y
    scale = np.abs(d.A_z) @ np.abs(z) + np.abs(d.B_z) @ np.abs(y)
    assert np.all(np.abs(d.A_z @ z + d.B_z @ y - z) <= 1e-12 * scale)
    sig = d.C_sig @ z + d.D_sig @ y
    sig_scale = np.abs(d.C_sig) @ np.abs(z) + np.abs(d.D_sig) @ np.abs(y)
    assert np.all(np.abs(sig[2:]) <= 1e-12 * sig_scale[2:])
    assert np.array_equal(sig[:2], y)


@pytest.mark.parametrize(
    ("ff", "af", "target"),
    [(0, 0, "spring"), (1, 0, "spring"), (0, 1, "spring"), (0, 0, "voigt"), (0, 1, "voigt")],
)
def test_bic_gains_reproduce_the_derived_laws(ff: int, af: int, target: str) -> None:
    """With ideal derivatives (D = s) the run-time gains give the laws of derive.bic."""
    args, gains = bic.bic_gain_expressions()
    lp, ld, kd, bd, frs, ffs, afs = args
    vals = {frs: 0, ffs: ff, afs: af, bd: (m.b_des if target == "voigt" else 0),
            kd: m.k_des, lp: m.Lambda_P, ld: m.Lambda_D}
    K = gains.subs(vals)
    sig = [X_m, X_l, m.s * X_m, m.s * X_l, m.s**2 * X_l, m.s**3 * X_l]
    u = -sum((K[i] * sig[i] for i in range(6)), sp.Integer(0))
    if af:
        want = bic.bic_af_control(target)  # type: ignore[arg-type]
    else:
        want = bic.bic_control(target, feedforward=bool(ff))  # type: ignore[arg-type]
    assert sp.simplify(sp.expand(u - want)) == 0


# --------------------------------------------------------------------------- sensor sets
SETS = (("motor_encoder",), ("motor_encoder", "load_accel"), ("motor_encoder", "load_encoder"),
        ("motor_encoder", "spring_torque"),
        ("motor_encoder", "load_accel", "load_encoder", "spring_torque"))


def _rest_state(design: steps.StepDesign, x_m: float, x_l: float) -> np.ndarray:
    """The actuator at rest at (x_m, x_l): velocities 0, the external force holding the
    load where it is (the spring's force k (x_m - x_l))."""
    x = np.zeros(design.n)
    x[design.state.index("x_m")], x[design.state.index("x_l")] = x_m, x_l
    x[design.state.index("f_ext")] = PARAMS.k * (x_m - x_l)
    return x


@pytest.mark.parametrize("names", SETS, ids=["+".join(s) for s in SETS])
@pytest.mark.parametrize("law", ["seff-spring", "seff-voigt"])
def test_the_start_map_finds_the_rest_state_the_readings_show(names: tuple[str, ...],
                                                              law: str) -> None:
    d = steps.design_step(PARAMS, law, 1e-3, steps.NoiseSpec(sensors=names))
    assert d.outputs == steps.NoiseSpec(sensors=names).sensors.outputs
    assert d.rest.shape == (d.n, d.n_y) and d.M.shape == (d.n, d.n_y)
    deflected = _rest_state(d, 2e-3, 1.5e-3)
    y = d.C @ deflected  # noise-free readings at rest (the accelerometer reads 0)
    got = d.rest @ y
    if "load_encoder" in names or "spring_torque" in names:  # the deflection is seen
        np.testing.assert_allclose(got, deflected, rtol=1e-9, atol=1e-12)
    else:  # not seen: the spring relaxed where the motor is, no force
        np.testing.assert_array_equal(got, _rest_state(d, 2e-3, 2e-3))
    if names == ("motor_encoder", "load_accel"):  # the paper's: exactly the copy of x_m_enc
        want = np.zeros((d.n, 2))
        want[d.state.index("x_m"), 0] = want[d.state.index("x_l"), 0] = 1.0
        np.testing.assert_array_equal(d.rest, want)


def test_the_reference_step_reads_n_y_readings() -> None:
    from sea_codegen.reference import BAD_INPUT, OK, REJECT_Y1, REJECT_Y2, ReferenceStep

    names = ("motor_encoder", "load_encoder", "spring_torque")
    d = steps.design_step(PARAMS, "seff-spring", 1e-3, steps.NoiseSpec(sensors=names))
    ref = ReferenceStep(d)
    y0 = d.C @ _rest_state(d, 1e-3, 0.8e-3)
    assert d.n_y == 3 and ref.start(y0[:2]) == BAD_INPUT and ref.start(y0) == OK
    np.testing.assert_allclose(ref.state(), _rest_state(d, 1e-3, 0.8e-3), rtol=1e-9)
    K = seff_gains(PARAMS, 2 * PARAMS.k, 4000.0, 60.0).K
    x_pred = ref.state()
    status, _, x_post = ref.step(y0, K, 50.0)
    assert status == OK and np.all(np.isfinite(x_post))
    np.testing.assert_array_equal(x_post, x_pred + d.M @ (y0 - d.C @ x_pred))
    assert ref.step(np.append(y0[:2], np.nan), K, 50.0)[0] == REJECT_Y2  # the third's own
    assert ref.step([y0[0], np.nan, np.nan], K, 50.0)[0] == REJECT_Y1 | REJECT_Y2
    again = ReferenceStep(d)
    assert again.start(y0) == OK  # from the readings (from 0 they are outside the gate)
    bad, us, _ = again.run(np.tile(y0, (5, 1)), K, 50.0)
    assert bad == 0 and us.shape == (5,)
    tick = functions.build_functions(d)[0]
    assert tick.size1_in(1) == 3  # the CasADi step takes y of N_Y


def test_the_start_map_copies_the_encoders_exactly_on_any_actuator() -> None:
    """The encoders' readings go to x_m and x_l unchanged (1.0 and 0.0, not their rounded
    least-squares neighbours), whatever the actuator and the encoders' steps."""
    rng = np.random.default_rng(5)
    for _ in range(6):
        p = PARAMS.scaled(**{n: float(rng.uniform(0.3, 3.0))
                             for n in ("M_m", "B_m", "M_l", "B_l", "k")})
        noise = dict(encoder_step=float(rng.uniform(1e-8, 1e-5)),
                     load_encoder_step=float(rng.uniform(1e-8, 1e-5)))
        two = steps.design_step(p, "seff-spring", 1e-3, steps.NoiseSpec(
            sensors=("motor_encoder", "load_encoder"), **noise))
        np.testing.assert_array_equal(two.rest[[1, 3]], np.eye(2))
        paper = steps.design_step(p, "seff-spring", 1e-3, steps.NoiseSpec(**noise))
        np.testing.assert_array_equal(paper.rest[[1, 3]], [[1.0, 0.0], [1.0, 0.0]])
        np.testing.assert_array_equal(paper.rest[[0, 2, 4]], np.zeros((3, 2)))
