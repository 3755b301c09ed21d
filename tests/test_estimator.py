"""Discrete steady-state Kalman filter: ZOH, Van Loan, DARE, Monte-Carlo and bad inputs."""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np
import pytest
import scipy.integrate
import scipy.linalg

from sea_codegen import model as m
from sea_codegen.errors import EstimatorError, SeaCodegenError
from sea_codegen.numeric import estimator as est
from sea_codegen.params import SeaParams

TS = 1e-3
PARAMS = SeaParams.preset("simulation")

# Every combination augmented_model accepts (the unobservable ones raise ValueError there
# and are covered by test_unobservable_set_is_the_documented_one).
_ALL = list(itertools.product((0, 1), ("delta", "load"), ("input", "state", "none")))


def _unobservable() -> set[tuple[Any, ...]]:
    out = set()
    for fo, acc, grav in _ALL:
        try:
            m.augmented_model(fo, acc, grav)  # type: ignore[arg-type]
        except ValueError:
            out.add((fo, acc, grav))
    return out


def _variants() -> list[Any]:
    bad = _unobservable()
    return [pytest.param(*v, id="-".join(map(str, v))) for v in _ALL if v not in bad]


VARIANTS = _variants()
# Main variants of the paper: (8) and the first-order force model of Remark 1/3.
MAIN = [pytest.param(0, id="order0"), pytest.param(1, id="order1")]


def _dm(fo: Any = 0, acc: Any = "delta", grav: Any = "input",
        spec: est.NoiseSpec | None = None) -> est.DiscreteModel:
    return est.discretize(est.numeric_model(PARAMS, fo, acc, grav), TS, spec or est.NoiseSpec())


def _scaled_err(X: np.ndarray, Y: np.ndarray, ref: np.ndarray) -> float:
    """max |X - Y|_ij / sqrt(ref_ii ref_jj): relative error of a covariance-like matrix."""
    d = np.sqrt(np.diag(ref))
    return float(np.max(np.abs(X - Y) / np.outer(d, d)))


def _sqrtm_psd(S: np.ndarray) -> np.ndarray:
    """A factor F with F F^T = S, computed on the diagonally scaled matrix.

    The entries of S span ~20 decades (x_m vs fdot_ext); an unscaled eigh would bury the
    small-state block in rounding error.
    """
    d = np.sqrt(np.diag(S))
    w, V = np.linalg.eigh(S / np.outer(d, d))
    return np.asarray(d[:, None] * (V * np.sqrt(np.clip(w, 0.0, None))))


# --------------------------------------------------------------------------- model / names


def test_unobservable_set_is_the_documented_one() -> None:
    assert _unobservable() == {(0, "delta", "state"), (1, "delta", "state"), (1, "load", "state")}


@pytest.mark.parametrize(("fo", "acc", "grav"), VARIANTS)
def test_numeric_model_matches_symbolic(fo: Any, acc: Any, grav: Any) -> None:
    am = m.augmented_model(fo, acc, grav)
    nm = est.numeric_model(PARAMS, fo, acc, grav)
    subs = m.param_subs(PARAMS.as_dict())
    for name, sym in (("A", am.A_e), ("B", am.B_e), ("G", am.B_w), ("C", am.C_e), ("D", am.D_e)):
        num = getattr(nm, name)
        assert num.dtype == np.float64 and num.shape == sym.shape
        np.testing.assert_allclose(num, np.array(sym.subs(subs), dtype=float), rtol=1e-14)
    assert nm.state == am.state and nm.process_noise == am.process_noise
    assert nm.outputs == am.outputs and nm.inputs == am.inputs
    # Spot check against (2) of the paper: A[0, 1] = -k/M_m, C[1, 3] = -k/M_l.
    assert nm.A[0, 1] == pytest.approx(-PARAMS.k / PARAMS.M_m)
    assert nm.C[1, 3] == pytest.approx(-PARAMS.k / PARAMS.M_l)


# --------------------------------------------------------------------------- discretization


def _rk4(f: Any, y0: np.ndarray, T: float, steps: int) -> np.ndarray:
    h, y = T / steps, y0.copy()
    for _ in range(steps):
        k1 = f(y)
        k2 = f(y + h / 2 * k1)
        k3 = f(y + h / 2 * k2)
        k4 = f(y + h * k3)
        y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return y


@pytest.mark.parametrize("fo", MAIN)
def test_zoh_equals_fine_rk4(fo: Any) -> None:
    dm = _dm(fo)
    A, B = dm.model.A, dm.model.B
    n, nu = B.shape
    # X' = A X, X(0) = I gives Ad; Y' = A Y + B, Y(0) = 0 (u held) gives Bd.
    Ad = _rk4(lambda X: A @ X, np.eye(n), TS, 400)
    Bd = _rk4(lambda Y: A @ Y + B, np.zeros((n, nu)), TS, 400)
    np.testing.assert_allclose(dm.A, Ad, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(dm.B, Bd, rtol=1e-10, atol=1e-15)
    # The result must not be the first-order (Euler) approximation I + A Ts.
    assert np.max(np.abs(dm.A - (np.eye(n) + A * TS))) > 1e-3


@pytest.mark.parametrize("fo", MAIN)
def test_van_loan_equals_quadrature(fo: Any) -> None:
    dm = _dm(fo)
    A, GQG = dm.model.A, dm.G @ dm.Qc @ dm.G.T
    d = 1.0 / np.sqrt(np.diag(dm.Q))  # scale so every entry is O(1)

    def integrand(tau: float) -> np.ndarray:
        E = scipy.linalg.expm(A * tau)
        return np.asarray(d[:, None] * (E @ GQG @ E.T) * d[None, :])

    Qq, _err = scipy.integrate.quad_vec(integrand, 0.0, TS, epsabs=1e-13, epsrel=1e-12)
    np.testing.assert_allclose(d[:, None] * dm.Q * d[None, :], Qq, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(dm.Q, dm.Q.T, rtol=0, atol=0)
    assert np.min(np.linalg.eigvalsh(d[:, None] * dm.Q * d[None, :])) > -1e-12


def test_measurement_covariance_and_psd_mapping() -> None:
    spec = est.NoiseSpec(encoder_step=2e-7, accel_variance=0.01, support_accel_variance=0.002,
                         motor_force_psd=1.0, gravity_psd=2.0, force_psd=3.0)
    dm = _dm(0, "delta", "input", spec)
    np.testing.assert_allclose(dm.R, np.diag([(2e-7) ** 2 / 12, 0.012]), rtol=1e-15)
    np.testing.assert_array_equal(dm.Qc, np.diag([1.0, 2.0, 3.0]))  # w_p, w_g, w_ext
    dl = _dm(0, "load", "input", spec)  # the support accelerometer is not used
    np.testing.assert_allclose(dl.R, np.diag([(2e-7) ** 2 / 12, 0.01]), rtol=1e-15)
    dn = _dm(0, "delta", "none", spec)  # no w_g
    assert dn.model.process_noise == ("w_p", "w_ext")
    np.testing.assert_array_equal(dn.Qc, np.diag([1.0, 3.0]))


def test_default_noise_rule() -> None:
    s = est.NoiseSpec()
    assert s.encoder_step == 1e-7 and s.accel_variance == 0.006
    assert s.support_accel_variance == 0.0
    assert s.motor_force_psd == pytest.approx(0.1**2 * 1e-3)
    assert s.gravity_psd == pytest.approx(0.01**2 * 1e-3)
    w = 2 * math.pi * 5.5
    assert s.force_psd_for(0) == pytest.approx((w * 5.0) ** 2 * 1e-3)
    assert s.force_psd_for(1) == pytest.approx((w**2 * 5.0) ** 2 * 1e-3)
    assert est.NoiseSpec(force_psd=7.0).force_psd_for(1) == 7.0


# --------------------------------------------------------------------------- Kalman gain


def _riccati_residual(dm: est.DiscreteModel, P: np.ndarray) -> np.ndarray:
    A, C, Q, R = dm.A, dm.C, dm.Q, dm.R
    S = C @ P @ C.T + R
    return np.asarray(A @ P @ A.T - A @ P @ C.T @ np.linalg.solve(S, C @ P @ A.T) + Q - P)


@pytest.mark.parametrize(("fo", "acc", "grav"), VARIANTS)
def test_kalman_all_variants(fo: Any, acc: Any, grav: Any) -> None:
    dm = _dm(fo, acc, grav)
    kg = est.steady_state_kalman(dm)
    n, p = dm.C.shape[1], dm.C.shape[0]
    assert kg.L_p.shape == (n, p) and kg.M.shape == (n, p) and kg.P.shape == (n, n)
    # DARE residual ~ 0 (relative to the covariance scale of each entry).
    assert _scaled_err(_riccati_residual(dm, kg.P), 0 * kg.P, kg.P) < 1e-8
    # M = P C^T (C P C^T + R)^-1 and L_p = A M.
    np.testing.assert_allclose(kg.M @ (dm.C @ kg.P @ dm.C.T + dm.R), kg.P @ dm.C.T,
                               rtol=1e-9, atol=1e-300)
    np.testing.assert_allclose(kg.L_p, dm.A @ kg.M, rtol=1e-12, atol=0)
    # Stable filter, P symmetric positive definite, P_post <= P.
    poles = np.linalg.eigvals(dm.A - kg.L_p @ dm.C)
    assert np.max(np.abs(poles)) < 1.0
    np.testing.assert_allclose(np.sort_complex(poles), np.sort_complex(kg.poles), rtol=1e-9)
    np.testing.assert_array_equal(kg.P, kg.P.T)
    d = 1.0 / np.sqrt(np.diag(kg.P))
    assert np.min(np.linalg.eigvalsh(d[:, None] * kg.P * d[None, :])) > 0
    assert np.all(np.diag(kg.P_post) <= np.diag(kg.P) * (1 + 1e-12))


@pytest.mark.parametrize("fo", MAIN)
def test_gain_is_limit_of_riccati_recursion(fo: Any) -> None:
    dm = _dm(fo)
    kg = est.steady_state_kalman(dm)
    A, C, Q, R = dm.A, dm.C, dm.Q, dm.R
    n = A.shape[0]
    P = np.eye(n)
    for _ in range(3000):  # slowest pole ~0.96: 0.96**3000 ~ 1e-53
        S = C @ P @ C.T + R
        Mk = np.linalg.solve(S, C @ P).T
        IMC = np.eye(n) - Mk @ C
        Ppost = IMC @ P @ IMC.T + Mk @ R @ Mk.T  # Joseph form
        P = A @ Ppost @ A.T + Q
        P = 0.5 * (P + P.T)
    assert _scaled_err(P, kg.P, kg.P) < 1e-6
    Mk = np.linalg.solve(C @ P @ C.T + R, C @ P).T
    np.testing.assert_allclose(Mk, kg.M, rtol=1e-5, atol=1e-6 * np.max(np.abs(kg.M)))


@pytest.mark.parametrize("fo", MAIN)
def test_monte_carlo_error_covariance(fo: Any) -> None:
    dm = _dm(fo)
    kg = est.steady_state_kalman(dm)
    A, B, C, D = dm.A, dm.B, dm.C, dm.D
    n, nu, ny = A.shape[0], B.shape[1], C.shape[0]
    rng = np.random.default_rng(20240611 + int(fo))
    batch, steps = 8, 20000
    spec = est.NoiseSpec()
    q, sa = spec.encoder_step, math.sqrt(spec.accel_variance + spec.support_accel_variance)
    assert ny == 2 and dm.model.outputs[0] == "x_m_enc"
    Qh, Ph = _sqrtm_psd(dm.Q), _sqrtm_psd(kg.P)
    # Start in steady state: x - xhat[0|-1] ~ N(0, P).
    x = Ph @ rng.standard_normal((n, batch))
    xp = np.zeros((n, batch))  # xhat[k|k-1], predictor form
    xc = np.zeros((n, batch))  # xhat[k|k-1], current-estimate form
    sum_prior = np.zeros((n, n))
    sum_post = np.zeros((n, n))
    for _ in range(steps):
        u = rng.standard_normal((nu, batch)) * np.array([[5.0]] + [[1.0]] * (nu - 1))
        # Sensors simulated from the NoiseSpec itself, not from dm.R: a real quantizer on
        # the encoder (error ~ U(-q/2, q/2)) and white Gaussian accelerometer noise.
        y = C @ x + D @ u
        y[0] = q * np.round(y[0] / q)
        y[1] += sa * rng.standard_normal(batch)
        e_prior = x - xp
        sum_prior += e_prior @ e_prior.T
        # Current-estimate form: measurement update, then (u computed here), time update.
        xf = xc + kg.M @ (y - C @ xc - D @ u)
        e_post = x - xf
        sum_post += e_post @ e_post.T
        # Predictor form.
        xp = A @ xp + B @ u + kg.L_p @ (y - C @ xp - D @ u)
        xc = A @ xf + B @ u
        x = A @ x + B @ u + Qh @ rng.standard_normal((n, batch))
    # The two forms give the same one-step prediction (L_p = A M), up to the rounding
    # accumulated over 20000 steps (states of ~1e3 N/s, gains of ~1e7 on the encoder).
    d = np.sqrt(np.diag(kg.P))
    assert np.max(np.abs(xp - xc) / d[:, None]) < 1e-4
    P_emp = sum_prior / (steps * batch)
    P_post_emp = sum_post / (steps * batch)
    np.testing.assert_allclose(np.diag(P_emp), np.diag(kg.P), rtol=0.10)
    np.testing.assert_allclose(np.diag(P_post_emp), np.diag(kg.P_post), rtol=0.10)
    # The filtered estimate is better than the prediction on f_ext (uses y[k]).
    i = dm.model.state.index("f_ext")
    assert kg.P_post[i, i] < kg.P[i, i]


# --------------------------------------------------------------------------- bad inputs


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"encoder_step": 0.0}, "encoder_step must be > 0"),
        ({"encoder_step": -1e-7}, "encoder_step must be >= 0"),
        ({"accel_variance": math.nan}, "accel_variance must be finite"),
        ({"support_accel_variance": -1.0}, "support_accel_variance must be >= 0"),
        ({"motor_force_psd": math.inf}, "motor_force_psd must be finite"),
        ({"gravity_psd": "1"}, "gravity_psd must be a real number"),
        ({"force_psd": True}, "force_psd must be a real number"),
        ({"force_psd": -2.0}, "force_psd must be >= 0"),
        ({"motor_force_psd": 0.0, "gravity_psd": 0.0, "force_psd": 0.0},
         "at least one process noise"),
    ],
)
def test_noise_spec_validation(kwargs: dict[str, Any], match: str) -> None:
    with pytest.raises(EstimatorError, match=match):
        est.NoiseSpec(**kwargs)


def test_estimator_error_hierarchy() -> None:
    assert issubclass(EstimatorError, SeaCodegenError)
    assert issubclass(EstimatorError, ValueError)


@pytest.mark.parametrize("Ts", [0.0, -1e-3, math.inf, math.nan, "1e-3", True])
def test_bad_sample_time(Ts: Any) -> None:
    nm = est.numeric_model(PARAMS)
    with pytest.raises(EstimatorError, match="Ts must be"):
        est.discretize(nm, Ts, est.NoiseSpec())


def test_bad_force_order_for_psd() -> None:
    with pytest.raises(EstimatorError, match="force_order must be 0 or 1"):
        est.NoiseSpec().force_psd_for(2)


def test_unobservable_variant_raises_value_error() -> None:
    with pytest.raises(ValueError, match="not observable"):
        est.numeric_model(PARAMS, 0, "delta", "state")


@pytest.mark.parametrize(
    ("variant", "spec"),
    [
        ((0, "delta", "input"), est.NoiseSpec(force_psd=0.0)),
        ((1, "delta", "input"), est.NoiseSpec(force_psd=0.0)),
        ((0, "load", "state"), est.NoiseSpec(gravity_psd=0.0)),
    ],
    ids=["fext-walk-no-noise", "fdot-walk-no-noise", "ag-walk-no-noise"],
)
def test_random_walk_without_noise_is_refused(variant: Any, spec: est.NoiseSpec) -> None:
    with pytest.raises(EstimatorError, match="raise force_psd"):
        est.steady_state_kalman(_dm(*variant, spec=spec))


def test_zero_accelerometer_variance_is_refused() -> None:
    dm = _dm(spec=est.NoiseSpec(accel_variance=0.0))
    with pytest.raises(EstimatorError, match="accel_variance > 0"):
        est.steady_state_kalman(dm)


# --------------------------------------------------------------------------- sensor sets
SETS = [pytest.param(s, id="+".join(s)) for s in (
    ("motor_encoder",), ("motor_encoder", "load_encoder"), ("motor_encoder", "spring_torque"),
    ("motor_encoder", "load_accel", "load_encoder"),
    ("motor_encoder", "load_accel", "load_encoder", "spring_torque"),
    ("motor_encoder", "load_gyro"), ("motor_encoder", "load_accel", "load_gyro"))]


@pytest.mark.parametrize(("fo", "acc", "grav"), VARIANTS)
def test_every_sensors_rows_are_the_symbolic_ones(fo: Any, acc: Any, grav: Any) -> None:
    # issue 27: the rows of every sensor, derived in SymPy, evaluated by the generated
    # measurement_* of each variant; the paper's set gives the rows of (8) as before
    names = ("motor_encoder", "load_accel", "load_encoder", "spring_torque", "load_gyro")
    am = m.augmented_model(fo, acc, grav, sensors=names)
    nm = est.numeric_model(PARAMS, fo, acc, grav, est.SensorSet(names))
    subs = m.param_subs(PARAMS.as_dict())
    for name, sym in (("C", am.C_e), ("D", am.D_e)):
        np.testing.assert_allclose(getattr(nm, name), np.array(sym.subs(subs), dtype=float),
                                   rtol=1e-14)
    assert nm.outputs == am.outputs and nm.measurement_noise == am.measurement_noise
    assert nm.outputs[2:] == ("x_l_enc", "tau_s", "xdot_l_gyro")
    k = PARAMS.k
    np.testing.assert_array_equal(nm.C[2, :4], [0.0, 0.0, 0.0, 1.0])
    np.testing.assert_array_equal(nm.C[3, :4], [0.0, k, 0.0, -k])  # f_s = k (x_m - x_l)
    np.testing.assert_array_equal(nm.C[4], np.eye(nm.A.shape[0])[2])  # the gyro: xdot_l
    np.testing.assert_array_equal(nm.D[4], 0.0)
    paper = est.numeric_model(PARAMS, fo, acc, grav)
    np.testing.assert_array_equal(paper.C, nm.C[:2])
    np.testing.assert_array_equal(paper.A, nm.A)


@pytest.mark.parametrize("sensors", SETS)
@pytest.mark.parametrize("fo", MAIN)
def test_kalman_gain_of_each_set(sensors: tuple[str, ...], fo: Any) -> None:
    spec = est.NoiseSpec(sensors=sensors, load_encoder_step=3e-7, torque_variance=0.04)
    dm = est.discretize(est.numeric_model(PARAMS, fo, "load", "none", spec.sensors), TS, spec)
    q = {"motor_encoder": 1e-14 / 12, "load_accel": 0.006, "load_encoder": 9e-14 / 12,
         "spring_torque": 0.04, "load_gyro": 4e-6}
    np.testing.assert_allclose(np.diag(dm.R), [q[s] for s in spec.sensors.names], rtol=1e-15)
    kg = est.steady_state_kalman(dm)
    assert kg.M.shape == (len(dm.model.state), len(sensors))
    assert _scaled_err(_riccati_residual(dm, kg.P), 0 * kg.P, kg.P) < 1e-8
    np.testing.assert_allclose(kg.M @ (dm.C @ kg.P @ dm.C.T + dm.R), kg.P @ dm.C.T,
                               rtol=1e-9, atol=1e-300)
    assert np.max(np.abs(kg.poles)) < 1.0


def test_a_sensor_more_never_makes_the_estimate_worse() -> None:
    # P_post(set + a sensor) <= P_post(set) (Loewner order, scaled): the filter may ignore it
    def post(names: tuple[str, ...]) -> np.ndarray:
        spec = est.NoiseSpec(sensors=names)
        dm = est.discretize(est.numeric_model(PARAMS, 0, "load", "none", spec.sensors), TS,
                            spec)
        return est.steady_state_kalman(dm).P_post

    chain = [("motor_encoder",), ("motor_encoder", "load_accel"),
             ("motor_encoder", "load_accel", "load_encoder"),
             ("motor_encoder", "load_accel", "load_encoder", "spring_torque"),
             ("motor_encoder", "load_accel", "load_encoder", "spring_torque", "load_gyro")]
    for fewer, more in itertools.pairwise(chain):
        a, b = post(fewer), post(more)
        d = 1.0 / np.sqrt(np.diag(a))
        assert np.min(np.linalg.eigvalsh(d[:, None] * (a - b) * d[None, :])) > -1e-9
    # the load encoder sees x_l: its variance falls by orders of magnitude
    i = 3
    assert post(chain[2])[i, i] < 1e-3 * post(chain[1])[i, i]
    # the gyroscope sees xdot_l: beside the motor encoder and the accelerometer its
    # variance falls to 0.61 of it at the default 2 mrad/s
    gyro = post(("motor_encoder", "load_accel", "load_gyro"))[2, 2]
    assert gyro < 0.7 * post(chain[1])[2, 2]


def test_zero_torque_variance_is_refused_naming_the_sensor() -> None:
    spec = est.NoiseSpec(sensors=("motor_encoder", "spring_torque"), torque_variance=0.0)
    dm = est.discretize(est.numeric_model(PARAMS, 0, "load", "none", spec.sensors), TS, spec)
    with pytest.raises(EstimatorError, match=r"spring torque \(force\) sensor's noise is 0\): "
                       "give torque_variance > 0"):
        est.steady_state_kalman(dm)


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"load_encoder_step": 0.0}, "load_encoder_step must be > 0"),
    ({"torque_variance": -1.0}, "torque_variance must be >= 0"),
    ({"torque_variance": math.inf}, "torque_variance must be finite"),
    ({"sensors": ("load_accel",)}, "every sensor set holds motor_encoder"),
    ({"sensors": "motor_encoder"}, "sensors must be a list of sensor names"),
])
def test_sensor_settings_are_validated(kwargs: dict[str, Any], match: str) -> None:
    with pytest.raises(EstimatorError, match=match):
        est.NoiseSpec(**kwargs)


# ----------------------------------------------------------- a mounted accelerometer (issue 28)
JOINT = SeaParams.rotary(J_m=0.52, b_m=1.55, J_l=0.25, b_l=2.0, k=2300.0)


@pytest.mark.parametrize("fo", [0, 1])
def test_a_mounted_accelerometers_row(fo: Any) -> None:
    """Compensated: r times the load accelerometer's row, c0 = 0; linearised about
    theta_0: the entry -g sin(theta_0 - theta_g) on theta_l more, c0 the cosine's rest
    (the generated row against SymPy's)."""
    plain = est.numeric_model(JOINT, fo, "load", "none", est.SensorSet())
    comp = est.SensorSet(accel=est.AccelMount(0.3, 9.8, 0.2))  # gravity's slope left out
    nm = est.numeric_model(JOINT, fo, "load", "none", comp)
    assert nm.outputs == ("x_m_enc", "a_t")
    np.testing.assert_allclose(nm.C[1], 0.3 * plain.C[1], rtol=1e-15)
    np.testing.assert_array_equal(nm.C[0], plain.C[0])
    mount = est.AccelMount(0.3, 9.8, 0.2, -1.4)
    lin = est.numeric_model(JOINT, fo, "load", "none", est.SensorSet(accel=mount))
    slope = -9.8 * math.sin(-1.4 - 0.2)
    expect = 0.3 * plain.C[1] + slope * np.eye(plain.C.shape[1])[3]
    np.testing.assert_allclose(lin.C[1], expect, rtol=1e-14)
    c0 = est.tangential_row((fo, "load", "none"), JOINT.as_dict().values(), mount)[2]
    assert c0 == pytest.approx(9.8 * math.cos(-1.6) + 9.8 * math.sin(-1.6) * -1.4, rel=1e-14)
    C, _, c0_sym = m.tangential_row(fo)
    subs = {**m.param_subs(JOINT.as_dict()), m.r_a: 0.3, m.g_a: 9.8, m.theta_g: 0.2,
            m.theta_0: -1.4}
    np.testing.assert_allclose(lin.C[1], np.array(C.subs(subs), dtype=float)[0], rtol=1e-14)
    assert float(c0_sym.subs(subs)) == pytest.approx(c0, rel=1e-14)
    # the filter of each builds and is stable
    for sensors in (comp, est.SensorSet(accel=mount)):
        spec = est.NoiseSpec(sensors=sensors)
        kg = est.steady_state_kalman(est.discretize(
            est.numeric_model(JOINT, fo, "load", "none", spec.sensors), TS, spec))
        assert np.max(np.abs(kg.poles)) < 1.0


def test_a_mounted_accelerometer_is_the_load_accelerometer_without_gravity_input() -> None:
    mount = est.AccelMount(0.3)
    with pytest.raises(EstimatorError, match=r"mounted accelerometer .* model variant"):
        est.numeric_model(JOINT, 0, "delta", "input", est.SensorSet(accel=mount))


# ---------------------------------------------------------------------------------------
# The sample split by a delay (issue 26 item 3): the delay-aware step's model
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("delay", [1e-4, 4e-4, 9.3e-4])
def test_the_split_sample_is_the_sympy_derivation(delay: float) -> None:
    """est.split_sample against derive.hardware.delayed_input_split on the motor alone
    (M_m xddot_m = u - B_m xdot_m, the model SymPy exponentiates): the variation of
    constants over the two pieces of the sample, and its factored form, both symbolic."""
    import sympy as sp

    from sea_codegen.derive import hardware as act

    M, B = sp.symbols("M_m B_m", positive=True)
    A_s, B_s = sp.Matrix([[-B / M, 0], [1, 0]]), sp.Matrix([1 / M, 0])
    old, new = act.delayed_input_split(A_s, B_s)
    f_old, f_new = act.factored_split(A_s, B_s)
    assert sp.simplify(old - f_old) == sp.zeros(2, 1)
    assert sp.simplify(new - f_new) == sp.zeros(2, 1)
    # both pieces together are the ZOH of the whole sample (the impulse moves, not grows)
    whole = ((A_s * (act.T_s - act.t)).exp() * B_s).applyfunc(
        lambda e: sp.integrate(e, (act.t, 0, act.T_s)))
    assert sp.simplify(old + new - whole) == sp.zeros(2, 1)
    vals = {s: sp.Float(v, 40) for s, v in  # 40 digits: the closed forms cancel
            ((M, PARAMS.M_m), (B, PARAMS.B_m), (act.T_s, TS), (act.tau_d, delay))}
    A = np.array([[-PARAMS.B_m / PARAMS.M_m, 0.0], [1.0, 0.0]])
    split = est.split_sample(A, np.array([[1 / PARAMS.M_m], [0.0]]), TS, delay)
    np.testing.assert_allclose(split.B_old[:, 0], [float(e.evalf(40, subs=vals)) for e in old],
                               rtol=1e-12)
    np.testing.assert_allclose(split.B_new[:, 0], [float(e.evalf(40, subs=vals)) for e in new],
                               rtol=1e-12)


def _augmented(voigt: bool) -> est.DiscreteModel:
    nm = est.numeric_model(PARAMS, 1 if voigt else 0, "load", "none")
    return est.discretize(nm, TS)


@pytest.mark.parametrize(("voigt", "delay", "k"), [(False, 4e-4, 4), (True, 7e-4, 7),
                                                   (False, 1e-4, 1)])
def test_the_split_sample_is_the_substepped_simulation(voigt: bool, delay: float,
                                                       k: int) -> None:
    """The filter's model split by the delay against a simulation of the sample in ten
    ZOH sub-steps (the delay on the k-th boundary): u_old over the first k, u_new over the
    rest; the prediction is the state after the first k."""
    dm = _augmented(voigt)
    split = est.split_input(dm, delay)
    n = dm.A.shape[0]
    rng = np.random.default_rng(3)
    x0 = rng.normal(size=n) * np.r_[0.01, 1e-3, 0.01, 1e-3, 2.0, 20.0][:n]
    u_old, u_new = 3.0, -7.0
    big = np.zeros((n + 1, n + 1))
    big[:n, :n], big[:n, n:] = dm.model.A, dm.model.B
    E = scipy.linalg.expm(big * TS / 10)
    x, at_tau = x0.copy(), None
    for j in range(10):
        x = E[:n, :n] @ x + E[:n, n] * (u_old if j < k else u_new)
        if j == k - 1:
            at_tau = x.copy()
    model = dm.A @ x0 + split.B_old[:, 0] * u_old + split.B_new[:, 0] * u_new
    scale = np.abs(dm.A) @ np.abs(x0) + np.abs(dm.B[:, 0]) * 7.0
    assert np.all(np.abs(model - x) <= 1e-12 * scale)
    ahead = split.A_tau @ x0 + split.G_tau[:, 0] * u_old
    assert at_tau is not None and np.all(np.abs(ahead - at_tau) <= 1e-12 * scale)
    # a delay a sub-step off is seen (the test can fail)
    wrong = est.split_input(dm, delay + TS / 10)
    assert np.max(np.abs(dm.A @ x0 + wrong.B_old[:, 0] * u_old + wrong.B_new[:, 0] * u_new
                         - x) / scale) > 1e-4
    np.testing.assert_allclose(split.B_old + split.B_new, dm.B, rtol=1e-12, atol=1e-20)


def test_the_ends_of_the_split_are_exact() -> None:
    """No delay: B_new is B_d, nothing of the tick before; a whole tick: B_old is B_d and
    the prediction is the time update (A_tau = A_d), bit for bit."""
    dm = _augmented(False)
    none, whole = est.split_input(dm, 0.0), est.split_input(dm, TS)
    assert np.array_equal(none.B_new, dm.B) and not none.B_old.any()
    assert np.array_equal(none.A_tau, np.eye(5)) and not none.G_tau.any()
    assert np.array_equal(whole.B_old, dm.B) and not whole.B_new.any()
    assert np.array_equal(whole.A_tau, dm.A) and np.array_equal(whole.G_tau, dm.B)
    for bad in (-1e-6, TS * 1.001, math.nan):
        with pytest.raises(EstimatorError, match="delay"):
            est.split_input(dm, bad)
