"""The experimental conditions of Sec. 7, simulated.

:func:`experiment_run`, :func:`max_stable_kdes`, :func:`sec7_table` -- Sec. 7 as the
paper describes it: the ``experiment`` preset of Table 1, motor encoder 0.1 µm, load
encoder 1 µm, load accelerometer variance 0.0006 m²/s⁴ (the larger of the two ADXL335
values of Sec. 7; the Kalman filter is designed for it), 50 Hz derivative filters for BIC /
BIC-AF. The controller is commanded "to follow a chirp reference signal with frequency
0.2-3 Hz and amplitude 3 mm, in 10 s" (:func:`~sea_codegen.sim.trajectory.chirp_reference`,
faded in over 0.5 s: the step's reference input ``r``), "in contact with a soft
environment": a spring-damper between the load and the ground,

.. math:: f_{ext} = k_{env} x_l + b_{env}\\dot x_l

(:math:`f_{ext}` positive against :math:`x_l`, the convention of (1)), with
:math:`k_{env} = 1000` N/m, :math:`b_{env} = 5` N s/m. "Soft": k_env is 0.19 k of the
experimental spring (5299 N/m) and 0.09-0.38 of the rendered k_des = 0.5k..2k, so the
controller, not the environment, sets the load's stiffness; b_env is a third of B_l. The
run is :func:`sea_codegen.sim.run.simulate` (the generated C of each design, the contact
folded into the plant's exact discretisation); the rendered stiffness is identified
between the reference and the load, :math:`-f_{ext} = k(x_l - x_{lr}) + b\\dot x_l +
M\\ddot x_l`, and the target tracking is :math:`X_l/X_{lr} = k_{des}/(k_{des} + k_{env})`
at low frequency.

:func:`run_in_contact` is a plainer loop (the NumPy steps, a contact evaluated from the
sub-step state, dithered encoders, a switch-off of the controller, a start state): the
noise study (:mod:`sea_codegen.analysis.noise`) and the energy test use it.

Tuning (:func:`tuned_experiment_design`): the default tuning of every simulation,
:func:`~sea_codegen.analysis.tuning.tuned_design` (the rendered impedance's fidelity,
stable and passive), with the Sec. 7 loop stable as well (50 Hz filters, experiment
preset, the
environment included in the plant).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from sea_codegen.analysis.table2 import case_controller
from sea_codegen.analysis.tuning import tuned_design
from sea_codegen.design import DEFAULT_ENCODER_STEP, Controller, Design, NoiseSpec
from sea_codegen.errors import SimulationError
from sea_codegen.numeric import baked
from sea_codegen.params import SeaParams
from sea_codegen.plant import numeric_plant, zoh
from sea_codegen.reference import REJECTED, BicReference, ReferenceStep
from sea_codegen.sim.loop import Environment, Loop, Sensors, assemble_loop, sampled_impedance
from sea_codegen.sim.run import (
    Backend,
    Scenario,
    SimResult,
    fit_impedance,
    simulate,
    tracking_error,
)
from sea_codegen.sim.trajectory import chirp_reference

Array = npt.NDArray[np.float64]

EXP_LOAD_ENCODER_STEP = 1e-6
"""Load encoder of Sec. 7 (RGH24X) [m]."""
EXP_ACCEL_VARIANCE = 0.0006
"""Load-accelerometer noise variance used for Sec. 7 [m²/s⁴]."""
EXP_CUTOFF_HZ = 50.0
"""Derivative-filter cut-off of Sec. 7 [Hz]."""
KDES_MULTIPLES: tuple[float, ...] = (0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0)
"""k_des / k searched by :func:`max_stable_kdes`."""


@dataclass(frozen=True)
class LoopRun:
    """Samples at the controller ticks: t (n,), x (n, 4) [ẋ_m, x_m, ẋ_l, x_l], u (n,) [N],
    f_ext (n,) [N] (at the tick); ``stable`` as in SimResult."""

    t: Array
    x: Array
    u: Array
    f_ext: Array
    stable: bool


def run_in_contact(kind: str, stepper: Any, K: Array, params: SeaParams, *,
                   duration: float, Ts: float = 1e-3, substeps: int = 10,
                   env: Environment | None = None,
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
    ``accel_variance``. ``controller_on=False`` applies u = 0 (the controller still runs,
    told that force by its ``applied``).
    """
    h = Ts / substeps
    Phi, Gam = zoh(params, h, ("u", "f_ext"))
    Gu, Gf = Gam[:, 0], Gam[:, 1]
    plant = numeric_plant(params)
    A_c, Bf = plant.A, plant.B_f
    n = round(duration / Ts)
    t = np.arange(n, dtype=np.float64) * Ts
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
        f = k_env * x[3] + b_env * x[2]
        fs[i] = f  # f_ext at the tick (the first sub-step's value)
        xm = x[1] if encoder_step <= 0 else encoder_step * round(x[1] / encoder_step)
        if kind == "SEFF":
            y = (xm + n_m[i], float(A_c[2] @ x + Bf[2] * f) + n_a[i])
        else:
            xl = x[3] if load_encoder_step <= 0 else load_encoder_step * round(
                x[3] / load_encoder_step)
            y = (xm + n_m[i], xl + n_l[i])
        out = stepper.step(y, K, u_max)
        u = float(out[1])
        if not controller_on:  # the plant gets no force: the filter is told so
            u = 0.0
            stepper.applied(u)
        elif out[0] & REJECTED:  # (off, its statuses do not reach the plant: a start
            ok = False           # away from its state is gated, and that is all)
        us[i] = u
        for _ in range(substeps):
            f = k_env * x[3] + b_env * x[2]
            x = Phi @ x + Gu * u + Gf * f
        if not np.all(np.abs(x) < 1e3):
            ok = False
            break
    stable = ok and bool(np.all(np.isfinite(xs)) and np.max(np.abs(xs[:, 3])) < 1.0)
    return LoopRun(t=t, x=xs, u=us, f_ext=fs, stable=stable)


def rms(a: Array) -> float:
    """Root mean square of ``a``."""
    return float(np.sqrt(np.mean(a**2)))


def reference_stepper(design: Design) -> tuple[Any, Array]:
    """NumPy reference step of ``design``'s controller and its gains."""
    c = design.require_controller()
    if c.is_seff:
        return ReferenceStep(baked.seff_step(design)), baked.gains(design)
    r = BicReference(baked.bic_step(design))
    r.init(0.0, 0.0)
    return r, baked.gains(design)


@dataclass(frozen=True)
class ExperimentSetup:
    """Sec. 7 conditions (see module): preset, sensors, filters, environment, chirp.

    :meth:`design` turns a controller into the design that runs there: the Kalman filter
    designed for these sensors, the derivative filters at ``cutoff_hz``.
    """

    params: SeaParams
    Ts: float = 1e-3
    encoder_step: float = DEFAULT_ENCODER_STEP
    load_encoder_step: float = EXP_LOAD_ENCODER_STEP
    accel_variance: float = EXP_ACCEL_VARIANCE
    cutoff_hz: float = EXP_CUTOFF_HZ
    env: Environment = dataclasses.field(default_factory=Environment)
    duration: float = 10.0

    @staticmethod
    def default() -> ExperimentSetup:
        return ExperimentSetup(SeaParams.preset("experiment"))

    @property
    def sensors(self) -> Sensors:
        """The sensors of Sec. 7."""
        return Sensors(encoder_step=self.encoder_step,
                       load_encoder_step=self.load_encoder_step,
                       accel_variance=self.accel_variance)

    def design(self, controller: Controller) -> Design:
        """The design of ``controller`` under these conditions."""
        return Design(self.params, dataclasses.replace(controller, cutoff_hz=self.cutoff_hz),
                      NoiseSpec(encoder_step=self.encoder_step,
                                accel_variance=self.accel_variance), self.Ts)


def experiment_loop(design: Design, setup: ExperimentSetup) -> Loop:
    """The Sec. 7 linear loop (environment in the plant, the setup's sensor noises)."""
    return assemble_loop(design, environment=setup.env, sensors=setup.sensors)


def tuned_experiment_design(kind: str, setup: ExperimentSetup, k_des: float,
                            b_des: float | None = None) -> tuple[Design, float]:
    """(design, spectral radius of the Sec. 7 loop) by the default tuning
    (:func:`~sea_codegen.analysis.tuning.tuned_design`, the fidelity tuner) of the design
    under the Sec. 7 conditions, with the loop in contact stable as well.

    Raises SimulationError if no tuning gives a stable loop.
    """
    ctrl = case_controller(kind, setup.params, k_des / setup.params.k,
                           None if b_des is None else b_des / setup.params.B_l)
    design = tuned_design(setup.design(ctrl),
                          radius=lambda d: experiment_loop(d, setup).spectral_radius)
    return design, experiment_loop(design, setup).spectral_radius


def _no_force(t: Array) -> Array:
    return np.zeros_like(t)


def experiment_run(design: Design, setup: ExperimentSetup, seed: int = 0,
                   duration: float | None = None, backend: Backend = "c") -> SimResult:
    """One Sec. 7 run of ``design``: the chirp reference through the step (3 mm,
    0.2-3 Hz over the run, ``setup.duration`` = 10 s by default), the load against the
    environment, the setup's sensors.

    Raises
    ------
    GainError
        As :func:`sea_codegen.sim.run.simulate`.
    """
    T = setup.duration if duration is None else duration
    return simulate(design, Scenario(
        duration=T, sensors=setup.sensors, force=_no_force, seed=seed,
        reference=chirp_reference(sweep_time=T), environment=setup.env), backend)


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


def max_stable_kdes(controller: str, params: SeaParams | None = None,
                    multiples: Sequence[float] = KDES_MULTIPLES, seed: int = 0,
                    setup: ExperimentSetup | None = None,
                    duration: float | None = None, backend: Backend = "c"
                    ) -> tuple[float, list[KdesTrial]]:
    """Highest k_des [N/m] of ``multiples`` × k rendered stably under Sec. 7 conditions
    (tuned loop's spectral radius < 1 and the chirp simulation bounded), with every
    trial. 0.0 if none is stable. The search does not stop at the first failure.
    ``params`` (default: the experiment preset) builds the default ``setup``; give one or
    the other.
    """
    if setup is not None and params is not None:
        raise SimulationError("max_stable_kdes: give params or setup, not both (the "
                              "setup holds the actuator)")
    st = setup if setup is not None else ExperimentSetup(
        params if params is not None else SeaParams.preset("experiment"))
    trials: list[KdesTrial] = []
    best = 0.0
    for km in multiples:
        k_des = km * st.params.k
        try:
            design, rho = tuned_experiment_design(controller, st, k_des)
        except SimulationError:
            trials.append(KdesTrial(km, math.nan, False, math.nan, math.nan, math.nan))
            continue
        run = experiment_run(design, st, seed=seed, duration=duration, backend=backend)
        skip = round(0.5 / st.Ts)
        ok = run.stable
        u = run.u[skip:]
        trial = KdesTrial(km, rho, ok, rms(u) if ok else math.nan,
                          rms(np.diff(u)) if ok else math.nan,
                          fit_impedance(run).k if ok else math.nan)
        trials.append(trial)
        if trial.stable:
            best = max(best, k_des)
    return best, trials


SEC7_MULTIPLES: tuple[float, ...] = (0.5, 1.0, 1.5, 2.0)
"""k_des / k of the paper's experiments (Fig. 5, Table 3)."""
SEC7_CONTROLLERS: tuple[str, ...] = ("BIC", "BIC-AF", "SEFF")


@dataclass(frozen=True)
class Sec7Row:
    """One run of :func:`sec7_table`.

    Attributes
    ----------
    controller : str; k_multiple : float
        k_des / k.
    rho : float
        Spectral radius of the tuned loop in contact (nan: no stable tuning).
    passive : bool
        The tuned design's sampled loop is passive (min Re I >= 0 up to Nyquist, free
        port).
    re_min : float
        That minimum [N s/m].
    stable : bool
        ρ < 1 and the run bounded.
    k_err_pct : float
        Rendered stiffness (identified on x_l - x_lr) against k_des [%].
    tracking_rms, tracking_target : float
        RMS of x_l - x_lr [m], and the same for the desired impedance rendered exactly
        (:func:`ideal_tracking_error`) [m].
    u_rms, du_rms : float
        RMS motor force and its tick-to-tick change [N].
    """

    controller: str
    k_multiple: float
    rho: float
    passive: bool
    re_min: float
    stable: bool
    k_err_pct: float
    tracking_rms: float
    tracking_target: float
    u_rms: float
    du_rms: float


@functools.cache
def _contact_tracking_coefficients() -> Callable[..., Any]:
    """The coefficients in s (highest first) of the numerator and denominator of
    :func:`sea_codegen.derive.tracking.contact_tracking` (the spring), lambdified in the
    five parameters, k_des, k_env and b_env."""
    import sympy as sp

    from sea_codegen import model as m
    from sea_codegen.derive import tracking

    num, den = sp.fraction(tracking.contact_tracking("seff-spring"))
    coeffs = [sp.Poly(e, m.s).all_coeffs() for e in (num, den)]
    fn: Callable[..., Any] = sp.lambdify(
        [*m.PARAM_SYMBOLS, m.k_des, tracking.k_env, tracking.b_env], coeffs, "numpy")
    return fn


def ideal_tracking_error(design: Design, env: Environment, t: Array, x_lr: Array
                         ) -> Array:
    """:math:`x_l - x_{lr}` [m] if the desired spring were rendered exactly between the
    reference and the load against the environment:

    .. math:: \\frac{X_l}{X_{lr}} = \\frac{k_{des}}{M_l s^2 + (B_l + b_{env})s + k_{des}
              + k_{env}}

    (:func:`sea_codegen.derive.tracking.contact_tracking`; python-control's
    ``forced_response`` of the reference samples ``x_lr`` at ``t``)."""
    import control

    p, c = design.sea, design.require_controller()
    num, den = _contact_tracking_coefficients()(p.M_m, p.B_m, p.M_l, p.B_l, p.k, c.k_des,
                                                env.k_env, env.b_env)
    sys = control.tf([float(v) for v in num], [float(v) for v in den])
    resp = control.forced_response(sys, T=t, U=x_lr)
    return np.asarray(resp.outputs, dtype=np.float64) - x_lr


def sec7_table(setup: ExperimentSetup | None = None,
               multiples: Sequence[float] = SEC7_MULTIPLES,
               controllers: Sequence[str] = SEC7_CONTROLLERS, seed: int = 0,
               duration: float | None = None, backend: Backend = "c",
               progress: Callable[[str], None] | None = None) -> list[Sec7Row]:
    """Sec. 7 re-run (see the module): every controller at every k_des, the default
    tuning with the loop in contact stable, one chirp-reference run each. BIC is run up
    to k only (as in the paper)."""
    st = setup if setup is not None else ExperimentSetup.default()
    nyq = np.geomspace(0.1, 0.5 / st.Ts, 400) * 2 * math.pi
    rows: list[Sec7Row] = []
    nan = math.nan
    for kind in controllers:
        for km in multiples:
            if kind == "BIC" and km > 1.0:
                continue
            k_des = km * st.params.k
            if progress is not None:
                progress(f"sec7: {kind} at {km:g}k")
            try:
                design, rho = tuned_experiment_design(kind, st, k_des)
            except SimulationError:
                rows.append(Sec7Row(kind, km, nan, False, nan, False, nan, nan, nan, nan,
                                    nan))
                continue
            re_min = float(np.min(sampled_impedance(design, nyq).real))
            run = experiment_run(design, st, seed=seed, duration=duration, backend=backend)
            skip = round(0.5 / st.Ts)
            ok = run.stable and rho < 1.0
            tr = tracking_error(run, skip) if ok else None
            assert run.x_lr is not None
            e_ideal = ideal_tracking_error(design, st.env, run.t, run.x_lr[:, 0])[skip:]
            u = run.u[skip:]
            rows.append(Sec7Row(
                kind, km, rho, re_min >= 0, re_min, ok,
                100 * (fit_impedance(run).k - k_des) / k_des if ok else nan,
                tr.rms if tr is not None else nan,
                rms(e_ideal) if tr is not None else nan,
                rms(u) if ok else nan, rms(np.diff(u)) if ok else nan))
    return rows


def environment_scan(design: Design, k_envs: Sequence[float], b_envs: Sequence[float]
                     ) -> list[tuple[float, float, float]]:
    """Spectral radius of ``design``'s sampled loop against every spring-damper
    environment of the grid ``k_envs`` x ``b_envs`` [N/m, N s/m], as
    ``(rho, k_env, b_env)`` sorted from the least stable. Every such environment is
    passive, so a passive design is stable against all of them; a design that is not
    passive may not be (BIC-AF at 2k, docs/simulation.md)."""
    out = [(assemble_loop(design, environment=Environment(float(k), float(b))).spectral_radius,
            float(k), float(b)) for k in k_envs for b in b_envs]
    return sorted(out, reverse=True)
