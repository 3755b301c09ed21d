"""Noise sensitivity (predicted vs measured) and the experimental conditions of Sec. 7.

1. :func:`noise_table` -- for each controller and Table-2 case (tuning of
   :func:`sea_codegen.sim.run.tuned_spec`), the RMS of the motor force ``u`` and of its
   tick-to-tick change ``Δu`` caused by the sensor noises, *predicted* from the linear
   sampled loop (plant ZOH at Ts, the controller's linear step, ``f_ext = 0``) by a
   discrete Lyapunov equation, and *measured* in simulation twice:

   * ``*_meas``: :func:`sea_codegen.sim.run.simulate` (generated C) with ``f_ext = 0``
     and quantised encoders (0.1 µm). Quantisation of a signal that barely moves is not
     white noise: the reading sticks, so for BIC / BIC-AF (encoders only, plant at rest)
     ``u`` is exactly 0 and the prediction does not apply. For SEFF the accelerometer noise
     moves the motor by far less than one step too, so the measured values are those of the
     accelerometer noise alone.
   * ``*_dith``: this module's loop (:func:`closed_loop`, NumPy reference steps) with the
     quantisers replaced by additive uniform white noise of the same variance ``q²/12``:
     the situation the prediction models; the two must agree to sampling error.

   Noise model of the prediction: motor encoder white, variance ``q²/12`` (q = 0.1 µm);
   load encoder the same (BIC / BIC-AF); load accelerometer white, 0.006 m²/s⁴ (SEFF).

2. :func:`experiment_run`, :func:`max_stable_kdes` -- the conditions of Sec. 7 simulated:
   the ``experiment`` preset of Table 1, motor encoder 0.1 µm, load encoder 1 µm, load
   accelerometer variance 0.0006 m²/s⁴ (the larger of the two ADXL335 values of Sec. 7; the
   Kalman filter is designed for it), 50 Hz derivative filters for BIC / BIC-AF. The load
   is in contact with a spring-damper environment whose far end follows the position
   chirp :math:`x_r(t)` (0.2-3 Hz, 3 mm, 10 s):

   .. math:: f_{ext} = k_{env}(x_l - x_r) + b_{env}(\\dot x_l - \\dot x_r)

   (:math:`f_{ext}` positive against :math:`x_l`, the convention of (1)), with
   :math:`k_{env} = 1000` N/m, :math:`b_{env} = 5` N s/m. "Soft": k_env is 0.19 k of the
   experimental spring (5299 N/m) and 0.09-0.38 of the rendered k_des = 0.5k..2k, so the
   controller, not the environment, sets the load's stiffness; b_env is a third of B_l.
   ``f_ext`` is evaluated at every 0.1 ms sub-step from the sub-step state (held over the
   sub-step). The generated C (``generated/``) is built for the simulation preset with
   100 Hz filters, so Sec. 7 runs the NumPy reference steps
   (:class:`~sea_codegen.reference.ReferenceStep`, :class:`~sea_codegen.reference.BicReference`)
   with designs for the experiment preset (and 50 Hz filters).

   Tuning rule (:func:`tuned_experiment_spec`): the rule of
   :func:`~sea_codegen.sim.run.tuned_spec` -- the motor mode of
   :func:`~sea_codegen.sim.run.default_tuning` at the frequency of
   :data:`~sea_codegen.sim.run.TUNING_GRID_HZ` with damping 0.7 that minimises the
   spectral radius -- applied to the Sec. 7 loop (50 Hz filters, experiment preset, the
   environment included in the plant).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
import scipy.linalg

from sea_codegen import model as m
from sea_codegen.errors import SimulationError
from sea_codegen.numeric.estimator import NoiseSpec
from sea_codegen.numeric.gains import seff_gains
from sea_codegen.numeric.steps import BicDesign, StepDesign, design_bic_step, design_step
from sea_codegen.params import SeaParams
from sea_codegen.reference import BicReference, ReferenceStep
from sea_codegen.sim.run import (
    CONTROLLERS,
    TABLE2_CASES,
    ControllerKind,
    ControllerSpec,
    Scenario,
    _bic_tuning,
    simulate,
    tuned_spec,
)

Array = npt.NDArray[np.float64]

ENCODER_STEP = 1e-7
"""Encoder quantisation of Sec. 6 [m] (0.1 µm)."""
ACCEL_VARIANCE = 0.006
"""Load-accelerometer noise variance of Sec. 6 [m²/s⁴]."""
EXP_LOAD_ENCODER_STEP = 1e-6
"""Load encoder of Sec. 7 (RGH24X) [m]."""
EXP_ACCEL_VARIANCE = 0.0006
"""Load-accelerometer noise variance used for Sec. 7 [m²/s⁴]."""
EXP_CUTOFF_HZ = 50.0
"""Derivative-filter cut-off of Sec. 7 [Hz]."""
KDES_MULTIPLES: tuple[float, ...] = (0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0)
"""k_des / k searched by :func:`max_stable_kdes`."""


# =======================================================================================
# Plant, environment and the linear sampled loop
# =======================================================================================


@dataclass(frozen=True)
class Environment:
    """Spring-damper contact whose far end follows ``x_r(t)`` (see module).

    Attributes
    ----------
    k_env : float [N/m]; b_env : float [N s/m]
    """

    k_env: float = 1000.0
    b_env: float = 5.0


@functools.cache
def _continuous(params: SeaParams) -> tuple[Array, Array, Array]:
    """(A, B_u, B_f) of (1), no gravity; state [ẋ_m, x_m, ẋ_l, x_l]."""
    pm = m.plant_model()
    subs = m.param_subs(params.as_dict())
    A = np.array(pm.A.subs(subs), dtype=float)
    Bu = np.array(pm.B.subs(subs), dtype=float)[:, 0]
    Bf = np.array(pm.B_f.subs(subs), dtype=float)[:, 0]
    return A, Bu, Bf


def _env_row(env: Environment | None) -> Array:
    """f_ext = row @ x (x_r = 0)."""
    row = np.zeros(4)
    if env is not None:
        row[2], row[3] = env.b_env, env.k_env
    return row


@functools.cache
def _zoh(params: SeaParams, h: float, env: Environment | None) -> tuple[Array, Array, Array]:
    """(Φ, Γ_u, Γ_f) over h of the plant with the environment (x_r = 0) in A."""
    A, Bu, Bf = _continuous(params)
    A = A + np.outer(Bf, _env_row(env))
    big = np.zeros((6, 6))
    big[:4, :4], big[:4, 4], big[:4, 5] = A, Bu, Bf
    E = scipy.linalg.expm(big * h)
    return E[:4, :4], E[:4, 4], E[:4, 5]


@dataclass(frozen=True)
class LinearLoop:
    """Sampled closed loop driven by the sensor noises ``v`` (one value per tick).

    :math:`w_{k+1} = A w_k + B_v v_k`, :math:`u_k = C_u w_k + D_u v_k`, ``V`` the noise
    covariance; w = [plant x (4), controller state]. ``v`` is [motor encoder, accelerometer]
    for SEFF and [motor encoder, load encoder] for BIC / BIC-AF.
    """

    A: Array
    B_v: Array
    C_u: Array
    D_u: Array
    V: Array

    @property
    def spectral_radius(self) -> float:
        """Largest |eigenvalue| of A."""
        return float(np.max(np.abs(np.linalg.eigvals(self.A))))


def linear_loop(spec: ControllerSpec, params: SeaParams, Ts: float = 1e-3, *,
                seff_design: StepDesign | None = None, bic_design: BicDesign | None = None,
                env: Environment | None = None, encoder_var: float = ENCODER_STEP**2 / 12,
                load_encoder_var: float = ENCODER_STEP**2 / 12,
                accel_var: float = ACCEL_VARIANCE) -> LinearLoop:
    """The linear loop of ``spec`` with its noise inputs.

    Designs default to those :func:`~sea_codegen.sim.run.simulate` uses (100 Hz filters);
    ``env`` adds the environment (x_r = 0) to the plant, also to the accelerometer's
    reading.
    """
    Phi, Gu, _ = _zoh(params, Ts, env)
    Gu = Gu[:, None]
    A_c, _, Bf = _continuous(params)
    if spec.kind == "SEFF":
        d = seff_design if seff_design is not None else design_step(
            params, "seff-voigt" if spec.b_des is not None else "seff-spring", Ts)
        Cp = np.zeros((2, 4))
        Cp[0, 1] = 1.0
        Cp[1] = A_c[2] + Bf[2] * _env_row(env)  # a_l (f_ext from the environment)
        K = seff_gains(params, spec.k_des, spec.P, spec.D, spec.b_des).K[None, :]
        G = np.eye(d.n) - d.M @ d.C
        H = d.M @ Cp
        AK = d.A_d - d.B_d @ K
        A = np.block([[Phi - Gu @ K @ H, -Gu @ K @ G], [AK @ H, AK @ G]])
        B_v = np.vstack([-Gu @ K @ d.M, AK @ d.M])
        C_u = np.hstack([-K @ H, -K @ G])
        D_u = -K @ d.M
        V = np.diag([encoder_var, accel_var])
    else:
        bd = bic_design if bic_design is not None else design_bic_step(params, Ts)
        Kb = BicReference(bd).gains(_bic_tuning(spec, params))[None, :]
        Cy = np.zeros((2, 4))
        Cy[0, 1] = Cy[1, 3] = 1.0
        A = np.block([[Phi - Gu @ Kb @ bd.D_sig @ Cy, -Gu @ Kb @ bd.C_sig],
                      [bd.B_z @ Cy, bd.A_z]])
        B_v = np.vstack([-Gu @ Kb @ bd.D_sig, bd.B_z])
        C_u = np.hstack([-Kb @ bd.D_sig @ Cy, -Kb @ bd.C_sig])
        D_u = -Kb @ bd.D_sig
        V = np.diag([encoder_var, load_encoder_var])
    return LinearLoop(A=A, B_v=B_v, C_u=C_u, D_u=D_u, V=V)


def predict_noise(loop: LinearLoop) -> tuple[float, float]:
    """(RMS u, RMS Δu) [N] in steady state, from :math:`P = APA^T + B_vVB_v^T`.

    :math:`\\mathrm{var}\\,u = C_uPC_u^T + D_uVD_u^T`,
    :math:`E[u_ku_{k-1}] = C_uAPC_u^T + C_uB_vVD_u^T`,
    :math:`\\mathrm{var}\\,\\Delta u = 2(\\mathrm{var}\\,u - E[u_ku_{k-1}])`.
    """
    if loop.spectral_radius >= 1.0:
        raise SimulationError("the loop is unstable: no stationary noise")
    # balance the states first (metres next to filter states of m/s³): the Kronecker
    # solve is then well conditioned
    _, (scale, _perm) = scipy.linalg.matrix_balance(loop.A, permute=False, separate=True)
    Ti = 1.0 / scale
    Ab = loop.A * Ti[:, None] * scale[None, :]
    Bb = loop.B_v * Ti[:, None]
    Pb = scipy.linalg.solve_discrete_lyapunov(Ab, Bb @ loop.V @ Bb.T)
    P = Pb * scale[:, None] * scale[None, :]
    var_u = float((loop.C_u @ P @ loop.C_u.T + loop.D_u @ loop.V @ loop.D_u.T)[0, 0])
    cov1 = float((loop.C_u @ loop.A @ P @ loop.C_u.T
                  + loop.C_u @ loop.B_v @ loop.V @ loop.D_u.T)[0, 0])
    return math.sqrt(max(var_u, 0.0)), math.sqrt(max(2.0 * (var_u - cov1), 0.0))


# =======================================================================================
# Own closed loop: state-dependent external force, additive sensor noise
# =======================================================================================


@dataclass(frozen=True)
class LoopRun:
    """Samples at the controller ticks: t (n,), x (n, 4) [ẋ_m, x_m, ẋ_l, x_l], u (n,) [N],
    f_ext (n,) [N] (at the tick), x_r (n,) [m]; ``stable`` as in SimResult."""

    t: Array
    x: Array
    u: Array
    f_ext: Array
    x_r: Array
    stable: bool


def chirp_position(t: Array, f0: float = 0.2, f1: float = 3.0, amplitude: float = 3e-3,
                   sweep_time: float = 10.0) -> tuple[Array, Array]:
    """Position chirp x_r [m] and its derivative [m/s] (linear sweep f0 → f1 [Hz])."""
    rate = (f1 - f0) / sweep_time
    ph = 2 * np.pi * (f0 * t + 0.5 * rate * t**2)
    return (np.asarray(amplitude * np.sin(ph)),
            np.asarray(amplitude * np.cos(ph) * 2 * np.pi * (f0 + rate * t)))


def closed_loop(kind: ControllerKind, stepper: Any, K: Array, params: SeaParams, *,
                duration: float, Ts: float = 1e-3, substeps: int = 10,
                env: Environment | None = None,
                reference: Callable[[Array], tuple[Array, Array]] | None = None,
                encoder_step: float = 0.0, load_encoder_step: float = 0.0,
                encoder_noise_var: float = 0.0, load_encoder_noise_var: float = 0.0,
                accel_variance: float = 0.0, seed: int = 0,
                x0: Sequence[float] = (0.0, 0.0, 0.0, 0.0),
                controller_on: bool = True, u_max: float = math.inf) -> LoopRun:
    """Plant sub-stepped exactly (ZOH at ``Ts/substeps``) with ``f_ext`` from the
    environment evaluated at every sub-step from the sub-step state; the controller
    (``stepper.step(y, K, u_max)``) at every tick.

    Sensors: encoders quantised with ``*_step`` (0: none) plus additive uniform white
    noise of variance ``*_noise_var`` (the dither of the noise check); accelerometer the
    true load acceleration (from the tick's state and f_ext) plus Gaussian white noise of
    ``accel_variance``. ``controller_on=False`` applies u = 0 (the controller still runs).
    """
    h = Ts / substeps
    Phi, Gu, Gf = _zoh(params, h, None)
    A_c, _, Bf = _continuous(params)
    n = round(duration / Ts)
    t = np.arange(n, dtype=np.float64) * Ts
    ts = (t[:, None] + np.arange(substeps)[None, :] * h).ravel()
    if reference is not None:
        xr_s, vr_s = reference(ts)
    else:
        xr_s, vr_s = np.zeros_like(ts), np.zeros_like(ts)
    k_env, b_env = (env.k_env, env.b_env) if env is not None else (0.0, 0.0)
    rng = np.random.default_rng(seed)
    half_m = math.sqrt(3.0 * encoder_noise_var)
    half_l = math.sqrt(3.0 * load_encoder_noise_var)
    n_m = rng.uniform(-half_m, half_m, n) if half_m > 0 else np.zeros(n)
    n_l = rng.uniform(-half_l, half_l, n) if half_l > 0 else np.zeros(n)
    n_a = rng.normal(0.0, math.sqrt(accel_variance), n) if accel_variance > 0 else np.zeros(n)
    x = np.array(x0, dtype=float)
    xs = np.full((n, 4), np.nan)
    us, fs = np.zeros(n), np.zeros(n)
    ok = True
    for i in range(n):
        xs[i] = x
        f = k_env * (x[3] - xr_s[i * substeps]) + b_env * (x[2] - vr_s[i * substeps])
        fs[i] = f  # f_ext at the tick (the first sub-step's value)
        xm = x[1] if encoder_step <= 0 else encoder_step * round(x[1] / encoder_step)
        if kind == "SEFF":
            y = (xm + n_m[i], float(A_c[2] @ x + Bf[2] * f) + n_a[i])
        else:
            xl = x[3] if load_encoder_step <= 0 else load_encoder_step * round(
                x[3] / load_encoder_step)
            y = (xm + n_m[i], xl + n_l[i])
        out = stepper.step(y, K, u_max)
        u = float(out[1]) if controller_on else 0.0
        if out[0] != 0:
            ok = False
        us[i] = u
        for j in range(substeps):
            s = i * substeps + j
            f = k_env * (x[3] - xr_s[s]) + b_env * (x[2] - vr_s[s])
            x = Phi @ x + Gu * u + Gf * f
        if not np.all(np.abs(x) < 1e3):
            ok = False
            break
    stable = ok and bool(np.all(np.isfinite(xs)) and np.max(np.abs(xs[:, 3])) < 1.0)
    xr_t = xr_s[::substeps]
    return LoopRun(t=t, x=xs, u=us, f_ext=fs, x_r=xr_t, stable=stable)


# =======================================================================================
# 1. Noise table
# =======================================================================================


def _rms(a: Array) -> float:
    return float(np.sqrt(np.mean(a**2)))


def noise_table(params: SeaParams | None = None, seed: int = 0, duration: float = 10.0,
                transient: float = 1.0,
                cases: Sequence[tuple[str, float, float | None]] = TABLE2_CASES,
                controllers: Sequence[ControllerKind] = CONTROLLERS,
                backend: str = "c") -> list[dict[str, Any]]:
    """Noise-driven RMS of u and Δu [N]: predicted, measured (quantised, :func:`simulate`),
    measured with dither (``*_dith``, :func:`closed_loop`); see the module docstring.

    Keys: case, controller, u_rms_pred, u_rms_meas, du_rms_pred, du_rms_meas, u_rms_dith,
    du_rms_dith, rho. BIC only for k_des <= k (as Table 2). RMS over the run after
    ``transient`` [s].
    """
    p = SeaParams.preset("simulation") if params is None else params
    var_q = ENCODER_STEP**2 / 12
    rows: list[dict[str, Any]] = []
    skip = round(transient / 1e-3)
    for case, kf, bf in cases:
        k_des, b_des = kf * p.k, None if bf is None else bf * p.B_l
        for kind in controllers:
            if kind == "BIC" and kf > 1.0:
                continue
            spec = tuned_spec(kind, p, k_des, b_des)
            loop = linear_loop(spec, p)
            u_pred, du_pred = predict_noise(loop)
            scen = Scenario(p, duration=duration, force=lambda t: 0.0 * t, seed=seed)
            res = simulate(spec, scen, backend)
            u_q = res.u[skip:]
            stepper, K = _stepper(spec, p, 1e-3)
            run = closed_loop(kind, stepper, K, p, duration=duration,
                              encoder_noise_var=var_q, load_encoder_noise_var=var_q,
                              accel_variance=ACCEL_VARIANCE if kind == "SEFF" else 0.0,
                              seed=seed)
            u_d = run.u[skip:]
            rows.append({
                "case": case, "controller": kind, "rho": loop.spectral_radius,
                "u_rms_pred": u_pred, "u_rms_meas": _rms(u_q),
                "du_rms_pred": du_pred, "du_rms_meas": _rms(np.diff(u_q)),
                "u_rms_dith": _rms(u_d), "du_rms_dith": _rms(np.diff(u_d)),
            })
    return rows


def _stepper(spec: ControllerSpec, params: SeaParams, Ts: float,
             seff_design: StepDesign | None = None,
             bic_design: BicDesign | None = None) -> tuple[Any, Array]:
    """NumPy reference step and gains for ``spec`` (designs default as in simulate)."""
    if spec.kind == "SEFF":
        d = seff_design if seff_design is not None else design_step(
            params, "seff-voigt" if spec.b_des is not None else "seff-spring", Ts)
        K = np.asarray(seff_gains(params, spec.k_des, spec.P, spec.D, spec.b_des).K,
                       dtype=np.float64)
        return ReferenceStep(d), K
    bd = bic_design if bic_design is not None else design_bic_step(params, Ts)
    r = BicReference(bd)
    r.init(0.0, 0.0)
    return r, r.gains(_bic_tuning(spec, params))


# =======================================================================================
# 2. Sec. 7 conditions
# =======================================================================================


@dataclass(frozen=True)
class ExperimentSetup:
    """Sec. 7 conditions (see module): preset, sensors, filters, environment, chirp."""

    params: SeaParams
    Ts: float = 1e-3
    encoder_step: float = ENCODER_STEP
    load_encoder_step: float = EXP_LOAD_ENCODER_STEP
    accel_variance: float = EXP_ACCEL_VARIANCE
    cutoff_hz: float = EXP_CUTOFF_HZ
    env: Environment = Environment()
    duration: float = 10.0

    @staticmethod
    def default() -> ExperimentSetup:
        return ExperimentSetup(SeaParams.preset("experiment"))


@functools.cache
def _exp_designs(setup: ExperimentSetup) -> tuple[StepDesign, StepDesign, BicDesign]:
    noise = NoiseSpec(encoder_step=setup.encoder_step, accel_variance=setup.accel_variance)
    p, Ts = setup.params, setup.Ts
    return (design_step(p, "seff-spring", Ts, noise), design_step(p, "seff-voigt", Ts, noise),
            design_bic_step(p, Ts, cutoff_hz=setup.cutoff_hz))


def experiment_loop(spec: ControllerSpec, setup: ExperimentSetup) -> LinearLoop:
    """The Sec. 7 linear loop (designs of ``setup``, environment in the plant)."""
    spring, voigt, bic = _exp_designs(setup)
    return linear_loop(spec, setup.params, setup.Ts,
                       seff_design=voigt if spec.b_des is not None else spring,
                       bic_design=bic, env=setup.env,
                       encoder_var=setup.encoder_step**2 / 12,
                       load_encoder_var=setup.load_encoder_step**2 / 12,
                       accel_var=setup.accel_variance)


def tuned_experiment_spec(kind: ControllerKind, setup: ExperimentSetup, k_des: float,
                          b_des: float | None = None, zeta: float = 0.7
                          ) -> tuple[ControllerSpec, float]:
    """(spec, spectral radius) by the rule of tuned_spec on the Sec. 7 loop.

    Raises SimulationError if no motor mode of the grid gives a stable loop.
    """
    spec = tuned_spec(kind, setup.params, k_des, b_des, zeta,
                      radius=lambda sp: experiment_loop(sp, setup).spectral_radius)
    return spec, experiment_loop(spec, setup).spectral_radius


def experiment_run(spec: ControllerSpec, setup: ExperimentSetup, seed: int = 0,
                   controller_on: bool = True, with_reference: bool = True,
                   x0: Sequence[float] = (0.0, 0.0, 0.0, 0.0),
                   duration: float | None = None) -> LoopRun:
    """One Sec. 7 run: chirp reference through the environment, quantised encoders,
    accelerometer noise, NumPy reference step with the Sec. 7 designs."""
    spring, voigt, bic = _exp_designs(setup)
    stepper, K = _stepper(spec, setup.params, setup.Ts,
                          seff_design=voigt if spec.b_des is not None else spring,
                          bic_design=bic)
    return closed_loop(
        spec.kind, stepper, K, setup.params,
        duration=setup.duration if duration is None else duration, Ts=setup.Ts,
        env=setup.env, reference=chirp_position if with_reference else None,
        encoder_step=setup.encoder_step, load_encoder_step=setup.load_encoder_step,
        accel_variance=setup.accel_variance if spec.kind == "SEFF" else 0.0,
        seed=seed, x0=x0, controller_on=controller_on, u_max=spec.u_max)


@dataclass(frozen=True)
class KdesTrial:
    """One k_des of :func:`max_stable_kdes`: ρ of the tuned loop (nan: no stable tuning),
    simulation bounded, RMS u and Δu [N], identified stiffness [N/m]."""

    k_multiple: float
    rho: float
    sim_stable: bool
    u_rms: float
    du_rms: float
    k_identified: float

    @property
    def stable(self) -> bool:
        return self.rho < 1.0 and self.sim_stable


def _identify_k(run: LoopRun, params: SeaParams, skip: int) -> float:
    A_c, _, Bf = _continuous(params)
    xdd = run.x @ A_c[2] + Bf[2] * run.f_ext
    X = np.column_stack([run.x[:, 3], run.x[:, 2], xdd])[skip:]
    theta, *_ = np.linalg.lstsq(X, -run.f_ext[skip:], rcond=None)
    return float(theta[0])


def max_stable_kdes(controller: ControllerKind, params: SeaParams | None = None,
                    multiples: Sequence[float] = KDES_MULTIPLES, seed: int = 0,
                    setup: ExperimentSetup | None = None,
                    duration: float | None = None) -> tuple[float, list[KdesTrial]]:
    """Highest k_des [N/m] of ``multiples`` × k rendered stably under Sec. 7 conditions
    (tuned loop's spectral radius < 1 and the chirp simulation bounded), with every
    trial. 0.0 if none is stable. The search does not stop at the first failure.
    """
    st = setup if setup is not None else ExperimentSetup(
        params if params is not None else SeaParams.preset("experiment"))
    trials: list[KdesTrial] = []
    best = 0.0
    for km in multiples:
        k_des = km * st.params.k
        try:
            spec, rho = tuned_experiment_spec(controller, st, k_des)
        except SimulationError:
            trials.append(KdesTrial(km, math.nan, False, math.nan, math.nan, math.nan))
            continue
        run = experiment_run(spec, st, seed=seed, duration=duration)
        skip = round(0.5 / st.Ts)
        ok = run.stable
        u = run.u[skip:]
        trial = KdesTrial(km, rho, ok, _rms(u) if ok else math.nan,
                          _rms(np.diff(u)) if ok else math.nan,
                          _identify_k(run, st.params, skip) if ok else math.nan)
        trials.append(trial)
        if trial.stable:
            best = max(best, k_des)
    return best, trials
