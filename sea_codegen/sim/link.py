"""A rotary joint's link swinging under gravity, its accelerometer read as it is: the time
simulation that measures what the linear model of a mounted accelerometer leaves out
(issue 28; docs/sensors.md, *A rotary joint's accelerometer and gyroscope*).

The SEFF step's model of a rotary joint's accelerometer at the radius r
(:class:`~sea_codegen.sensors.AccelMount`) is linear: the gravity term
:math:`g\\cos(\\theta_l - \\theta_g)` of its reading is either compensated by the caller
with the estimated angle, or linearised about an operating angle; the radial axis'
centripetal term and gravity's radial part are not in it. Here the truth is the full
nonlinear reading (:func:`sea_codegen.model.tangential_acceleration` and
:func:`~sea_codegen.model.radial_acceleration`, generated): the joint (1) with the link's
own gravity torque :math:`m l_c g\\cos(\\theta_l - \\theta_g)` in the external torque, a
reference swing :math:`\\theta_{lr} = \\theta_c + A\\sin(2\\pi f t)` (faded in) and a small
chirp push on the link, integrated by RK4 in sub-steps with the motor torque held; the
NumPy reference of the design's step reads the encoders, the accelerometer (optionally
turned by a misalignment towards its radial axis) and a gyroscope (with a bias) and runs
the loop. :func:`swing` returns what it rendered and how far its torque estimate was off,
beside the same run with the accelerometer reading exactly what the step's model says
(``ideal``): the difference is the model's error.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from sea_codegen.design import Design
from sea_codegen.errors import SimulationError
from sea_codegen.gen import model_formulas
from sea_codegen.numeric import baked
from sea_codegen.numeric.estimator import tangential_row
from sea_codegen.plant import numeric_plant
from sea_codegen.reference import OK, SATURATED, ReferenceStep
from sea_codegen.sensors import TANGENTIAL, AccelMount
from sea_codegen.sim.run import SimResult, fit_impedance
from sea_codegen.sim.trajectory import sine_reference

Array = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Swing:
    """One run of :func:`swing` (SI: rad, N m, kg m).

    Attributes
    ----------
    amplitude : float
        A [rad] of the reference swing, >= 0.
    center : float
        :math:`\\theta_c` [rad], its centre (a linearised design's operating angle).
    frequency : float
        f [Hz] of the swing, > 0. Default 0.5.
    duration : float
        [s] of the run (the first ``settle`` seconds are not measured). Default 8.
    settle : float
        [s] left out of the measures (the start-up and the fade-in). Default 2.
    push : float
        Amplitude [N m] of the chirp torque on the link (0.5-5 Hz over the run) that the
        rendered stiffness is fitted on. Default 5 (Sec. 6's 5 N, in N m).
    static_moment : float
        :math:`m l_c` [kg m] of the link: its gravity torque
        :math:`m l_c g\\cos(\\theta_l - \\theta_g)`, part of the external torque the step
        estimates. Default 0.4.
    misalignment : float
        :math:`\\beta` [rad]: the accelerometer's axis turned towards the radial one, it
        reads :math:`\\cos\\beta\\,a_t + \\sin\\beta\\,a_r`. Default 0.
    gyro_bias : float
        [rad/s] added to a gyroscope's readings. Default 0.
    ideal : bool
        The accelerometer reads what the step's model says (:math:`r\\ddot\\theta_l`
        plus the model's gravity term: the compensation exact, the linearisation exact)
        instead of the full reading. Default False.
    seed : int
        Seed of the sensor noise.
    substeps : int
        RK4 steps per sample. Default 10.
    """

    amplitude: float
    center: float = 0.0
    frequency: float = 0.5
    duration: float = 8.0
    settle: float = 2.0
    push: float = 5.0
    static_moment: float = 0.4
    misalignment: float = 0.0
    gyro_bias: float = 0.0
    ideal: bool = False
    seed: int = 0
    substeps: int = 10


@dataclass(frozen=True)
class SwingResult:
    """What a :func:`swing` rendered and estimated, over its measured part.

    Attributes
    ----------
    k : float
        The rendered stiffness [N m/rad] (least squares of the external torque on the
        load's deviation from the reference, its velocity and acceleration:
        :func:`sea_codegen.sim.run.fit_impedance`).
    k_error : float
        ``k / k_des - 1``.
    torque_rms, torque_max : float
        RMS and largest :math:`|\\hat\\tau_{ext} - \\tau_{ext}|` [N m] (the step's estimate
        against the true external torque, the link's gravity torque included).
    rejected : int
        Ticks the step's supervision rejected (its gate), over the whole run.
    stable : bool
        Every tick applied and the swing bounded.
    result : SimResult
        The samples (for plots and checks).
    """

    k: float
    k_error: float
    torque_rms: float
    torque_max: float
    rejected: int
    stable: bool
    result: SimResult


def fed_reading(mount: AccelMount, a_t: float, theta_hat: float, c0: float) -> float:
    """What the caller feeds the step for a mounted accelerometer's reading ``a_t``
    [m/s²]: ``a_t - c0`` for a linearised design (``c0`` of
    :func:`~sea_codegen.numeric.estimator.tangential_row`), else ``a_t`` less its gravity
    term at the estimated angle ``theta_hat`` [rad] (the generated
    ``tangential_gravity``)."""
    if mount.linearised:
        return a_t - c0
    return a_t - model_formulas.tangential_gravity(mount.gravity, mount.gravity_angle,
                                                   theta_hat)


def _mount(design: Design) -> AccelMount:
    """The design's mounted accelerometer (one of radius 1 m and no gravity for a set
    without an accelerometer: never read)."""
    sensors = design.estimator.sensors
    if design.sea.kind.linear or (sensors.has("load_accel") and sensors.accel is None) or (
            set(sensors.names) - {"motor_encoder", "load_accel", "load_gyro"}):
        raise SimulationError("swing simulates a rotary joint's motor encoder, accelerometer "
                              "at a radius ([estimator] accel_radius) and gyroscope")
    return AccelMount(1.0, 0.0) if sensors.accel is None else sensors.accel


def swing(design: Design, run: Swing) -> SwingResult:
    """Simulate ``design`` (a rotary joint with a mounted accelerometer, its controller
    tuned) swinging as ``run`` says; see the module.

    Raises
    ------
    SimulationError
        For a linear actuator, an accelerometer without its mount, a sensor other than the
        motor encoder, the mounted accelerometer and the gyroscope, or a controller that
        is not SEFF.
    """
    mount = _mount(design)
    c = design.require_controller()
    if not c.is_seff:
        raise SimulationError("swing runs a SEFF step (its estimate of the torque)")
    n = round(run.duration / design.Ts)
    t = np.arange(n, dtype=np.float64) * design.Ts
    ref = sine_reference(run.frequency, max(run.amplitude, 1e-12), fade=1.0)(t)
    ref[:, 0] += run.center
    x_lr = ref[:, :baked.n_ref(design)]
    ticks = _ticks(design, mount, run, t, x_lr)
    return _measured(design, run, t, ref, *ticks)


def _reader(design: Design, mount: AccelMount, run: Swing, n: int
            ) -> Callable[[int, list[float], float, float], list[float]]:
    """``read(i, x, acc, theta_hat)``: the step's ``y`` at tick ``i`` of the state ``x``
    with the load's acceleration ``acc`` [rad/s²] and the previous estimate's angle
    ``theta_hat`` [rad] for the caller's compensation: the quantised motor encoder, the
    mounted accelerometer as the caller feeds it (:func:`fed_reading`; ``run.ideal``:
    the step's model of it exactly) with its noise, the gyroscope with noise and bias."""
    p, e = design.sea, design.estimator
    names = e.sensors.names
    c0 = tangential_row((baked.seff_step(design).law.force_order, "load", "none"),
                        p.as_dict().values(), mount)[2]
    slope = _model_slope(design, mount)
    rng = np.random.default_rng(run.seed)
    a_noise = rng.normal(0.0, math.sqrt(e.accel_variance), n).tolist()
    g_noise = rng.normal(run.gyro_bias, math.sqrt(e.gyro_variance), n).tolist()
    q = e.encoder_step
    g, th_g, r = mount.gravity, mount.gravity_angle, mount.radius
    cb, sb = math.cos(run.misalignment), math.sin(run.misalignment)

    def read(i: int, x: list[float], acc: float, theta_hat: float) -> list[float]:
        y = [q * round(x[1] / q) if q > 0 else x[1]]
        if "load_accel" in names:
            if run.ideal:
                y.append(r * acc + slope * x[3] + a_noise[i])
            else:
                a_t = model_formulas.tangential_reading(r, g, th_g, acc, x[3])
                a_r = model_formulas.radial_reading(r, g, th_g, x[2], x[3])
                y.append(fed_reading(mount, cb * a_t + sb * a_r + a_noise[i], theta_hat, c0))
        if "load_gyro" in names:
            y.append(x[2] + g_noise[i])
        return y

    return read


def _ticks(design: Design, mount: AccelMount, run: Swing, t: Array, x_lr: Array
           ) -> tuple[Array, Array, Array, Array, int, bool]:
    """The tick loop of :func:`swing`: (states, external torques, torque estimates,
    commands, rejected ticks, diverged)."""
    p = design.sea
    plant = numeric_plant(p)
    A, bu, bf = plant.A.tolist(), plant.B.tolist(), plant.B_f.tolist()
    d = baked.seff_step(design)
    step, K, u_max = ReferenceStep(d), baked.all_gains(design), design.require_controller().u_max
    h = design.Ts / run.substeps
    mg, th_g = run.static_moment * mount.gravity, mount.gravity_angle
    read = _reader(design, mount, run, t.size)
    sweep = 4.5 / (2 * run.duration)  # the push's chirp: 0.5 Hz rising to 5 Hz at the end

    def f_ext(tt: float, x: list[float]) -> float:  # the push and the link's weight
        return run.push * math.sin(2 * math.pi * (0.5 + sweep * tt) * tt) + mg * math.cos(
            x[3] - th_g)

    def deriv(x: list[float], u: float, f: float) -> list[float]:  # (1), f_ext given
        return [sum(A[i][j] * x[j] for j in range(4)) + bu[i] * u + bf[i] * f
                for i in range(4)]

    x = [0.0, run.center, 0.0, run.center]
    rows: list[tuple[list[float], float, float, float]] = []
    rejected, diverged, theta_hat = 0, False, run.center
    i_f = d.state.index("f_ext")
    for i in range(t.size):
        f_now = f_ext(t[i], x)
        acc = model_formulas.load_acceleration(p.M_m, p.B_m, p.M_l, p.B_l, p.k, x[0], x[1],
                                               x[2], x[3], f_now)
        y = read(i, x, acc, theta_hat)
        if i == 0:
            step.start(y, x_lr[0])
        status, u, x_post = step.step(y, K, u_max, x_lr[i])
        good = status in (OK, SATURATED)
        rejected += not good
        if good:
            theta_hat = float(x_post[3] + design.Ts * x_post[2])  # the next tick's angle
        rows.append((list(x), f_now, float(x_post[i_f]) if good else math.nan, float(u)))
        for j in range(run.substeps):  # RK4, the motor torque held
            x = _rk4(deriv, f_ext, float(u), t[i] + j * h, x, h)
        if not all(abs(v) < 1e3 for v in x):
            diverged = True
            break
    out = np.full((t.size, 7), np.nan)
    out[:len(rows)] = [[*r[0], r[1], r[2], r[3]] for r in rows]
    return out[:, :4], out[:, 4], out[:, 5], out[:, 6], rejected, diverged


def _rk4(deriv: Callable[[list[float], float, float], list[float]],
         f_ext: Callable[[float, list[float]], float], u: float, t0: float, x: list[float],
         h: float) -> list[float]:
    """One classical Runge-Kutta step of ``x' = deriv(x, u, f_ext(t, x))`` (the motor
    torque ``u`` held) from ``t0`` over ``h`` [s]."""

    def f(tt: float, xx: list[float]) -> list[float]:
        return deriv(xx, u, f_ext(tt, xx))

    k1 = f(t0, x)
    k2 = f(t0 + 0.5 * h, [a + 0.5 * h * b for a, b in zip(x, k1, strict=True)])
    k3 = f(t0 + 0.5 * h, [a + 0.5 * h * b for a, b in zip(x, k2, strict=True)])
    k4 = f(t0 + h, [a + h * b for a, b in zip(x, k3, strict=True)])
    return [a + h / 6 * (b1 + 2 * b2 + 2 * b3 + b4)
            for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4, strict=True)]


def _model_slope(design: Design, mount: AccelMount) -> float:
    """The step's model of the fed reading on ``theta_l`` beyond ``r theta_l''`` [m/s² per
    rad]: the linearised gravity term's slope (0 when compensated)."""
    p = design.sea.as_dict().values()
    variant = (baked.seff_step(design).law.force_order, "load", "none")
    full = tangential_row(variant, p, mount)[0]
    bare = tangential_row(variant, p, AccelMount(mount.radius, 0.0, mount.gravity_angle,
                                                 mount.operating_angle))[0]
    return float(full[3] - bare[3])


def _measured(design: Design, run: Swing, t: Array, ref: Array, x: Array, f: Array,
              f_hat: Array, u: Array, rejected: int, diverged: bool) -> SwingResult:
    """The measures of a swing's samples after ``run.settle``."""
    p = design.sea
    acc = np.asarray(model_formulas.load_acceleration(
        p.M_m, p.B_m, p.M_l, p.B_l, p.k, x[:, 0], x[:, 1], x[:, 2], x[:, 3], f),
        dtype=np.float64)
    keep = t >= run.settle
    res = SimResult(t=t[keep], x=x[keep], xdd_l=acc[keep], f_ext=f[keep], u=u[keep],
                    status=np.zeros(int(keep.sum()), dtype=np.int64),
                    y=np.zeros((int(keep.sum()), 0)), x_lr=ref[keep],
                    travel=p.kind.travel, outputs=())
    k_des = design.require_controller().k_des
    ident = fit_impedance(res)
    err = (f_hat - f)[keep]
    err = err[np.isfinite(err)]
    stable = not diverged and rejected == 0 and bool(np.all(np.isfinite(x)))
    return SwingResult(k=ident.k, k_error=ident.k / k_des - 1.0,
                       torque_rms=float(np.sqrt(np.mean(err**2))) if err.size else math.nan,
                       torque_max=float(np.max(np.abs(err))) if err.size else math.nan,
                       rejected=rejected, stable=stable, result=res)


__all__ = ["TANGENTIAL", "Swing", "SwingResult", "fed_reading", "swing"]
