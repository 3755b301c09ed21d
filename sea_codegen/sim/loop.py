"""The implemented closed loop, linear: the plant sampled at Ts with the step's linear map.

One assembly (:func:`assemble_loop`) serves the simulation's stability checks, the tuner,
the noise predictions, the experiments and the tests: the plant (1) ZOH-discretised at the
design's ``Ts`` (exact for the held motor force; an optional spring-damper environment
closed around it) and the generated step's linear map -- the current-estimate Kalman filter
and :math:`u = -K\\hat x_e` for SEFF, the filtered differentiators and the linear law for
BIC / BIC-AF -- with the force limit and the quantisers left out. Its state is
:math:`w = [x, z]`, the plant state :math:`x = [\\dot x_m, x_m, \\dot x_l, x_l]` and the
step's state :math:`z` (the a-priori estimate, or the filter states):

.. math::

    w_{k+1} = A w_k + b_f f_k + B_v v_k, \\qquad
    u_k = C_u w_k + d_f f_k + D_u v_k,

with :math:`f_k` the external force held over the sample (the accelerometer reads it at the
sample instant: :math:`d_f`, and the ``direct`` part of :math:`b_f`) and :math:`v_k` the
sensor noises (for SEFF those of the design's sensor set, in the order of ``y``: [motor
encoder, accelerometer] for the paper's; [motor encoder, load encoder] for BIC / BIC-AF)
of covariance :math:`V`.

:func:`closed_loop` returns it as a python-control :class:`control.StateSpace`;
:func:`sampled_impedance` / :func:`rendered_impedance` give the load-port impedance the
sampled loop renders with the inter-sample response included. What the sensor noises do to
this loop is :mod:`sea_codegen.sim.loop_noise`; how its load follows a reference,
:mod:`sea_codegen.sim.loop_tracking`.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from sea_codegen.design import (
    DEFAULT_ACCEL_VARIANCE,
    DEFAULT_ENCODER_STEP,
    DEFAULT_GYRO_VARIANCE,
    DEFAULT_TORQUE_VARIANCE,
    Design,
    Hardware,
)
from sea_codegen.numeric import baked, fastlinalg
from sea_codegen.numeric.estimator import DelayedInput
from sea_codegen.params import SeaParams
from sea_codegen.plant import actuated_over_sample, feedback_row
from sea_codegen.sensors import SensorSet
from sea_codegen.sim.frames import (
    LOOP_SUBSTEPS,
    SeffFrame,
    blocks,
    loop_frame,
    sample_forcing,
    shifted_identity,
)

__all__ = ["LOOP_SUBSTEPS", "OUTPUTS", "Environment", "Loop", "PredictedStep", "Sensors",
           "actuated_loop", "assemble_loop", "closed_loop", "delay_aware_loop",
           "loop_impedance", "loop_radii", "loop_radius", "predicted_loop",
           "rendered_impedance", "sampled_impedance", "spectral_radius"]

Array = npt.NDArray[np.float64]
CArray = npt.NDArray[np.complex128]


@dataclass(frozen=True)
class Sensors:
    """The sensors the plant carries (the truth; the Kalman filter's belief is the
    design's ``estimator``, whose sensor set says which of them the SEFF step reads).

    Attributes
    ----------
    encoder_step : float
        Motor encoder quantisation [m] (0: ideal). Default 0.1 µm (Sec. 6).
    load_encoder_step : float
        Load encoder quantisation [m] (BIC / BIC-AF, and SEFF with a ``load_encoder``;
        0: ideal). Default 0.1 µm.
    accel_variance : float
        Load accelerometer noise variance [m²/s⁴] (SEFF). Default 0.006 (Sec. 6).
    support_accel_variance : float
        Support accelerometer noise variance [m²/s⁴]. Default 0.006.
    torque_variance : float
        Spring torque (force) sensor noise variance [N²] (SEFF with a ``spring_torque``).
        Default :data:`~sea_codegen.design.DEFAULT_TORQUE_VARIANCE`.
    gyro_variance : float
        Load gyroscope noise variance [m²/s²; (rad/s)²] (SEFF with a ``load_gyro``).
        Default :data:`~sea_codegen.design.DEFAULT_GYRO_VARIANCE`.
    gyro_bias : float
        The load gyroscope's constant bias [m/s; rad/s] in a time simulation (the filter
        does not estimate it; 0 by default, the linear analyses take none).
    """

    encoder_step: float = DEFAULT_ENCODER_STEP
    load_encoder_step: float = DEFAULT_ENCODER_STEP
    accel_variance: float = DEFAULT_ACCEL_VARIANCE
    support_accel_variance: float = DEFAULT_ACCEL_VARIANCE
    torque_variance: float = DEFAULT_TORQUE_VARIANCE
    gyro_variance: float = DEFAULT_GYRO_VARIANCE
    gyro_bias: float = 0.0

    @classmethod
    def of(cls, design: Design) -> Sensors:
        """The sensors the design's ``estimator`` describes, as the truth: its encoder
        steps (the load encoder's when its set holds one, else the motor encoder's, as
        BIC reads it), its accelerometers' variances (support: the default if 0), its
        torque sensor's and gyroscope's variances (no gyroscope bias)."""
        e = design.estimator
        load_step = e.load_encoder_step if e.sensors.has("load_encoder") else e.encoder_step
        return cls(e.encoder_step, load_step, e.accel_variance,
                   e.support_accel_variance or DEFAULT_ACCEL_VARIANCE, e.torque_variance,
                   e.gyro_variance)

    def variances(self, sensors: SensorSet) -> list[float]:
        """The noise variances of the readings of ``sensors``, in the order of ``y``: a
        quantised encoder's ``q²/12`` [m²], the others' variances (SI)."""
        return sensors.variances({"encoder_step": self.encoder_step,
                                  "load_encoder_step": self.load_encoder_step,
                                  "accel_variance": self.accel_variance,
                                  "torque_variance": self.torque_variance,
                                  "gyro_variance": self.gyro_variance})


@dataclass(frozen=True)
class Environment:
    """A spring-damper contact on the load, :math:`f_{ext} = k_{env} x_l + b_{env}\\dot x_l`
    (positive against :math:`x_l`, the convention of (1)).

    Attributes
    ----------
    k_env : float [N/m]; b_env : float [N s/m]
    """

    k_env: float = 1000.0
    b_env: float = 5.0

    @property
    def pair(self) -> tuple[float, float]:
        """``(k_env, b_env)``, the key of :func:`sea_codegen.plant.zoh`."""
        return (self.k_env, self.b_env)

    @property
    def row(self) -> Array:
        """:math:`f_{ext} = r x` on the plant state."""
        return feedback_row(self.k_env, self.b_env)


@dataclass(frozen=True)
class Loop:
    """The sampled closed loop (see the module for the equations).

    Attributes
    ----------
    A : numpy.ndarray
        (n, n) on :math:`w = [x, z]`.
    b_f : numpy.ndarray
        (n,) external force held over the sample, ``direct`` included.
    direct : numpy.ndarray
        (n,) the part of ``b_f`` through the accelerometer's reading at the sample instant.
    B_v : numpy.ndarray
        (n, n_y) sensor noises.
    C_u : numpy.ndarray
        (1, n) motor force.
    d_f : float
        Motor force per unit of the sample-instant external force [N/N].
    D_u : numpy.ndarray
        (1, n_y) motor force per unit sensor noise.
    V : numpy.ndarray
        (n_y, n_y) sensor-noise covariance.
    Ts : float
        Sample time [s].
    b_u : numpy.ndarray
        (n,) a motor force added to the step's output (the reference feedforward
        :math:`K_r r` of :mod:`sea_codegen.derive.tracking`): the plant gets it and the
        SEFF estimator is told (its time update takes the applied force); it adds 1 N/N
        to ``u``. Nothing from :math:`f_{ext}` passes through it, so the reference leaves
        the impedance (``A``, ``b_f``) as it is.
    """

    A: Array
    b_f: Array
    direct: Array
    B_v: Array
    C_u: Array
    d_f: float
    D_u: Array
    V: Array
    Ts: float
    b_u: Array

    @functools.cached_property
    def spectral_radius(self) -> float:
        """Largest :math:`|\\lambda(A)|` (< 1: the sampled loop is stable); computed once."""
        return fastlinalg.spectral_radius(self.A)


def assemble_loop(design: Design, plant: SeaParams | None = None,
                  environment: Environment | None = None,
                  sensors: Sensors | None = None, gain_scale: float = 1.0,
                  gains: Array | None = None, hardware: Hardware | None = None) -> Loop:
    """The linear sampled loop of ``design``'s controller on the plant ``plant``.

    Parameters
    ----------
    design : Design
        The controller (its Kalman filter, gains and filters are built for
        ``design.sea``), with a tuning.
    plant : SeaParams, optional
        The true actuator (default ``design.sea``): give another one to study model
        errors (the controller's model off by the Δ of Sec. 5).
    environment : Environment, optional
        A contact closed around the plant (also in the accelerometer's reading).
    sensors : Sensors, optional
        The noise covariance ``V`` (default :class:`Sensors`).
    gain_scale : float
        A factor on the controller's gains K (1: as designed), for gain margins.
    gains : numpy.ndarray, optional
        The controller's gains K, when already computed (``design.gains()``).
    hardware : Hardware, optional
        The true actuator's delay and force loop (default ``design.hardware``): with a
        delay or a force loop the loop is :func:`actuated_loop` of the ideal one.

    Raises
    ------
    GainError
        Without a tuned controller, or for a SEFF tuning whose full-state loop is unstable.
    """
    loop = _assemble(design, plant, environment, sensors, (gain_scale,), gains, True)
    assert isinstance(loop, Loop)
    hw = design.hardware if hardware is None else hardware
    truth = design.sea if plant is None else plant
    if _knows_delay(design):
        return delay_aware_loop(design, loop, truth, hw, environment, gain_scale, gains)
    if hw.linear_ideal:
        return loop
    return actuated_loop(loop, truth, hw, environment)


def _knows_delay(design: Design) -> bool:
    """The design's step knows a delay (a SEFF controller, ``[hardware] delay > 0``)."""
    c = design.controller
    return design.hardware.delay > 0.0 and c is not None and c.is_seff


def delay_aware_loop(design: Design, ideal: Loop, plant: SeaParams, hardware: Hardware,
                     environment: Environment | None = None, gain_scale: float = 1.0,
                     gains: Array | None = None) -> Loop:
    """The loop of the delay-aware SEFF step (the design declares ``[hardware] delay``:
    :attr:`~sea_codegen.numeric.steps.StepDesign.split`) on the true actuator ``plant``
    with ``hardware``'s delay and force loop (the declared delay and the true one may
    differ); ``ideal`` is the design's loop on an ideal actuator (:func:`assemble_loop`
    without hardware: its noise covariance and external-force columns).
    :func:`predicted_loop` of the design's step and gains."""
    f = loop_frame(design, plant, None if environment is None else environment.pair)
    assert isinstance(f, SeffFrame)
    d = baked.seff_step(design)
    assert d.split is not None
    K = gain_scale * (baked.gains(design) if gains is None else gains)
    return predicted_loop(ideal, plant, hardware, environment,
                          PredictedStep(d.A_d, d.M, d.split, K, f.H, f.G, f.D_f))


@dataclass(frozen=True)
class PredictedStep:
    """What :func:`predicted_loop` needs of a delay-aware step on one plant: its model
    ``A_d`` (n, n), Kalman gain ``M`` (n, n_y) and split sample ``split``
    (:class:`~sea_codegen.numeric.estimator.DelayedInput`), its gains ``K`` (n,), and
    the measurement update on the plant, :math:`\\hat x = Hx + Gz + M(D_f f + v)`
    (``H`` (n, 4), ``G`` (n, n), ``D_f`` (n_y,))."""

    A_d: Array
    M: Array
    split: DelayedInput
    K: Array
    H: Array
    G: Array
    D_f: Array


def predicted_loop(ideal: Loop, plant: SeaParams, hardware: Hardware,
                   environment: Environment | None, step: PredictedStep) -> Loop:
    """The loop of a delay-aware step ``step`` on the true actuator ``plant`` with
    ``hardware``'s delay and force loop (:func:`sea_codegen.plant.actuated_over_sample`);
    ``ideal``: the loop of the same controller on an ideal actuator (its ``V`` and its
    external force's plant columns).

    State :math:`\\tilde w = [\\tilde x, z, u_{k-1}]`, the plant's (with :math:`f_m` of a
    force loop), the a-priori estimate and the force of the tick before, which the step
    keeps (``u_prev``) and the plant gets for the part of the sample before the delay:

    .. math::

        \\hat x = Hx + Gz + M(D_f f + v), \\quad
        u_k = -K(A_\\tau\\hat x + \\Gamma_\\tau u_{k-1}), \\quad
        z^+ = A_d\\hat x + B_{old}u_{k-1} + B_{new}u_k, \\quad
        \\tilde x^+ = \\tilde\\Phi\\tilde x + G_{new}u_k + G_{old}u_{k-1} + G_f f.
    """
    env = None if environment is None else environment.pair
    Phi, g_new, g_old = actuated_over_sample(plant, ideal.Ts, hardware.delay,
                                             hardware.omega_c, env)
    sp_, n_p, n = step.split, Phi.shape[0], step.A_d.shape[0]
    m = n_p + n + 1
    K_tau = step.K @ sp_.A_tau
    z, last = slice(n_p, n_p + n), m - 1
    C_u = np.zeros((1, m))
    C_u[0, :4], C_u[0, z] = -K_tau @ step.H, -K_tau @ step.G
    C_u[0, last] = -float(step.K @ sp_.G_tau[:, 0])
    D_u = -(K_tau @ step.M)[None, :]
    d_f = float(D_u[0] @ step.D_f)
    bu = np.concatenate([g_new, sp_.B_new[:, 0], [1.0]])
    A = np.zeros((m, m))
    A[:n_p, :n_p], A[:n_p, last] = Phi, g_old
    A[z, :4], A[z, z], A[z, last] = step.A_d @ step.H, step.A_d @ step.G, sp_.B_old[:, 0]
    A += np.outer(bu, C_u[0])
    AM = step.A_d @ step.M
    direct = bu * d_f
    direct[z] += AM @ step.D_f
    B_v = np.outer(bu, D_u[0])
    B_v[z] += AM
    b_f = direct.copy()
    b_f[:4] += ideal.b_f[:4] - ideal.direct[:4]
    return Loop(A=A, b_f=b_f, direct=direct, B_v=B_v, C_u=C_u, d_f=d_f, D_u=D_u, V=ideal.V,
                Ts=ideal.Ts, b_u=bu)


def actuated_loop(loop: Loop, plant: SeaParams, hardware: Hardware,
                  environment: Environment | None = None) -> Loop:
    """``loop`` (assembled for an ideal actuator on ``plant``) with the motor force acting
    through ``hardware``'s delay and force loop (:func:`sea_codegen.plant.
    actuated_over_sample`); the controller is left as it is (it computes :math:`u_k` from
    the tick's measurements as before, and a SEFF estimator is told that :math:`u_k` acts
    over the sample).

    The state grows to :math:`\\tilde w = [x, f_m, z, u_{k-1}]`: the motor force
    :math:`f_m` with a force loop, the previous tick's command with a delay (the
    delayed part of the sample). The controller's rows and its output
    :math:`u_k = C_u w + d_f f + D_u v` are the ideal loop's, the plant's are
    :math:`\\tilde x_{k+1} = \\tilde\\Phi\\tilde x_k + G_{new} u_k + G_{old} u_{k-1} +
    G_f f_k`. The ideal actuator gives ``loop`` back.
    """
    if hardware.linear_ideal:
        return loop
    env = None if environment is None else environment.pair
    Phi, g_new, g_old = actuated_over_sample(plant, loop.Ts, hardware.delay,
                                             hardware.omega_c, env)
    n_p = Phi.shape[0]
    n = loop.A.shape[0]
    n_z = n - 4
    lag = hardware.delay > 0.0
    m = n_p + n_z + (1 if lag else 0)
    # the controller's rows on the new state (its x columns on x, none on f_m or u_{k-1})
    C_u = np.zeros((1, m))
    C_u[0, :4], C_u[0, n_p:n_p + n_z] = loop.C_u[0, :4], loop.C_u[0, 4:]
    A = np.zeros((m, m))
    A[n_p:n_p + n_z, :4], A[n_p:n_p + n_z, n_p:n_p + n_z] = loop.A[4:, :4], loop.A[4:, 4:]
    A[:n_p, :n_p] = Phi
    A[:n_p] += np.outer(g_new, C_u[0])
    direct = np.zeros(m)
    direct[:n_p], direct[n_p:n_p + n_z] = g_new * loop.d_f, loop.direct[4:]
    B_v = np.zeros((m, loop.B_v.shape[1]))
    B_v[:n_p], B_v[n_p:n_p + n_z] = np.outer(g_new, loop.D_u[0]), loop.B_v[4:]
    b_u = np.zeros(m)
    b_u[:n_p], b_u[n_p:n_p + n_z] = g_new, loop.b_u[4:]
    if lag:
        A[:n_p, -1] = g_old
        A[-1] = C_u[0]
        direct[-1] = loop.d_f
        B_v[-1] = loop.D_u[0]
        b_u[-1] = 1.0
    # the external force held over the sample: the ideal loop's plant columns (f_m sees none)
    b_f = direct.copy()
    b_f[:4] += loop.b_f[:4] - loop.direct[:4]
    return Loop(A=A, b_f=b_f, direct=direct, B_v=B_v, C_u=C_u, d_f=loop.d_f, D_u=loop.D_u,
                V=loop.V, Ts=loop.Ts, b_u=b_u)


def loop_radius(design: Design, plant: SeaParams | None = None,
                environment: Environment | None = None, gain_scale: float = 1.0,
                gains: Array | None = None, hardware: Hardware | None = None) -> float:
    """``assemble_loop(...).spectral_radius`` (the same number) with only the loop's
    matrix ``A`` built, e.g. for the gain margins of the tuner."""
    return loop_radii(design, plant, environment, (gain_scale,), gains, hardware)[0]


def loop_radii(design: Design, plant: SeaParams | None = None,
               environment: Environment | None = None,
               gain_scales: tuple[float, ...] = (1.0,), gains: Array | None = None,
               hardware: Hardware | None = None) -> list[float]:
    """:func:`loop_radius` for each of ``gain_scales`` (the same numbers), the loops
    assembled and their eigenvalues computed as one stack (one by one through
    :func:`actuated_loop` for an actuator with a delay or a force loop)."""
    hw = design.hardware if hardware is None else hardware
    if not hw.linear_ideal or _knows_delay(design):
        return [assemble_loop(design, plant, environment, None, g, gains, hw).spectral_radius
                for g in gain_scales]
    A = _assemble(design, plant, environment, None, gain_scales, gains, False)
    assert isinstance(A, np.ndarray)
    return fastlinalg.spectral_radii(A)


def _assemble(design: Design, plant: SeaParams | None, environment: Environment | None,
              sensors: Sensors | None, scales: tuple[float, ...], gains: Array | None,
              full: bool) -> Loop | Array:
    """:func:`assemble_loop` of ``scales[0]``; ``full=False`` returns only the ``A`` of
    every gain scale (stacked). The blocks without the gains come from the design's
    cached :func:`~sea_codegen.sim.frames.loop_frame`; a stack of one gives the numbers
    of the loop alone (NumPy's matmul and eigvals loop over a stack with the same
    kernel)."""
    truth = design.sea if plant is None else plant
    f = loop_frame(design, truth, None if environment is None else environment.pair)
    Phi, Gu = f.Phi, f.Gu
    K0 = (baked.gains(design) if gains is None else gains)[None, None, :]
    if isinstance(f, SeffFrame):
        d, G, H = f.step, f.G, f.H
        K = np.array(scales, dtype=np.float64)[:, None, None] * K0
        AK, GuK = d.A_d - d.B_d @ K, Gu @ K  # Gu @ K @ H is (Gu @ K) @ H
        A = blocks(Phi - GuK @ H, -GuK @ G, AK @ H, AK @ G)
        if not full:
            return A
        A, K, AK = A[0], K[0], AK[0]
        sensors = Sensors.of(design) if sensors is None else sensors
        nK = -K
        AKM, D_u = AK @ d.M, nK @ d.M  # -K @ d.M is (-K) @ d.M
        B_v = np.concatenate([-Gu @ K @ d.M, AKM])
        C_u = np.concatenate([nK @ H, nK @ G], axis=1)
        direct = np.concatenate([-(Gu @ (K @ d.M @ f.D_f)), AKM @ f.D_f])
        d_f = float((D_u @ f.D_f)[0])
        V = np.diag(sensors.variances(d.noise.sensors))
        b_u = np.concatenate([Gu[:, 0], d.B_d[:, 0]])
    else:
        bd, Cy = f.step, f.Cy
        Kb = np.array(scales, dtype=np.float64)[:, None, None] * K0
        nGuKb = -Gu @ Kb  # -Gu @ Kb @ X is ((-Gu) @ Kb) @ X
        A = blocks(Phi - Gu @ Kb @ bd.D_sig @ Cy, nGuKb @ bd.C_sig, f.BzCy, bd.A_z)
        if not full:
            return A
        A, Kb, nGuKb = A[0], Kb[0], nGuKb[0]
        sensors = Sensors.of(design) if sensors is None else sensors
        nKb = -Kb
        D_u = nKb @ bd.D_sig
        B_v = np.concatenate([nGuKb @ bd.D_sig, bd.B_z])
        C_u = np.concatenate([D_u @ Cy, nKb @ bd.C_sig], axis=1)
        direct = np.zeros(A.shape[0])
        d_f = 0.0
        V = np.diag([sensors.encoder_step**2 / 12, sensors.load_encoder_step**2 / 12])
        b_u = np.concatenate([Gu[:, 0], np.zeros(bd.n)])
    b_f = direct + np.concatenate([f.Gf, np.zeros(A.shape[0] - 4)])
    return Loop(A=A, b_f=b_f, direct=direct, B_v=B_v, C_u=C_u, d_f=d_f, D_u=D_u, V=V,
                Ts=design.Ts, b_u=b_u)


def spectral_radius(design: Design, plant: SeaParams | None = None,
                    hardware: Hardware | None = None) -> float:
    """Largest :math:`|\\lambda|` of the sampled loop (< 1: stable); ``hardware`` the true
    actuator's delay and force loop (default ``design.hardware``)."""
    return assemble_loop(design, plant, hardware=hardware).spectral_radius


def sampled_impedance(design: Design, omegas: npt.ArrayLike,
                      plant: SeaParams | None = None,
                      hardware: Hardware | None = None) -> CArray:
    """Rendered load-port impedance of the implemented loop, :math:`I(j\\omega)` [N s/m].

    Sampled-data response: the continuous plant driven by
    :math:`f_{ext} = F e^{j\\omega t}` (exactly integrated over a sample with the motor
    force held: :math:`\\int_0^{T_s} e^{A(T_s-\\tau)}B_f e^{j\\omega\\tau}d\\tau =
    (j\\omega I - A)^{-1}(e^{j\\omega T_s}I - e^{AT_s})B_f`), the controller (the generated
    step's linear map, which also reads :math:`f_{ext}` through the accelerometer) at
    ``Ts``. The steady state at the sample instants
    :math:`w_k = (e^{j\\omega T_s}I - A)^{-1} b(\\omega) F e^{j\\omega kT_s}` gives
    :math:`I = -F/\\dot X_l(kT_s)`. Up to the Nyquist frequency :math:`\\pi/T_s`.

    Parameters
    ----------
    design : Design
        A design with a tuned controller.
    omegas : array_like
        Angular frequencies [rad/s].
    plant : SeaParams, optional
        The true actuator (default ``design.sea``).
    hardware : Hardware, optional
        Its delay and force loop (default ``design.hardware``; :func:`actuated_loop`).
    """
    loop = assemble_loop(design, plant, hardware=hardware)
    return loop_impedance(loop, design.sea if plant is None else plant, omegas)


def loop_impedance(loop: Loop, plant: SeaParams, omegas: npt.ArrayLike) -> CArray:
    """:func:`sampled_impedance` of an assembled ``loop`` on the true actuator ``plant``
    (the one :func:`assemble_loop` was given), at ``omegas`` [rad/s]."""
    w = np.asarray(omegas, dtype=float)
    key = w.tobytes()
    _, forced = sample_forcing(plant, loop.Ts, key)
    n = loop.A.shape[0]
    b = np.empty((len(w), n), dtype=complex)
    b[:] = loop.direct
    b[:, :4] += forced
    M = shifted_identity(plant, loop.Ts, key, n) - loop.A[None]
    X = fastlinalg.solve(M, b[:, :, None])[:, :, 0]
    return np.asarray(-1.0 / X[:, 2])


OUTPUTS: tuple[str, ...] = ("xdot_l", "x_l", "u")
"""Outputs of :func:`closed_loop`: load velocity [m/s], load position [m], motor force
[N]."""


def closed_loop(design: Design, plant: SeaParams | None = None,
                hardware: Hardware | None = None) -> Any:
    """The implemented loop as a discrete python-control state space (``dt = Ts``).

    Input: the external force :math:`f_{ext}` [N], held over each sample (the
    accelerometer reads it at the sample instant). Outputs :data:`OUTPUTS`:
    :math:`\\dot x_l` [m/s], :math:`x_l` [m] and :math:`u` [N] at the sample instants.
    States: the plant's four (and the motor force of a force loop), then the step's
    (a-priori estimate or filter states), then the previous tick's command with a delay
    (``hardware``, default ``design.hardware``: :func:`actuated_loop`).

    Because :math:`f_{ext}` is held here, :math:`-1/H_{f_{ext} \\to \\dot x_l}(e^{j\\omega
    T_s})` of this system is *not* the rendered impedance: that is
    :func:`rendered_impedance` (:func:`sampled_impedance`), in which the environment's
    force is a continuous sinusoid and the load's response between the samples counts.
    The two differ most in the real part, the one passivity reads (on the simulation
    preset at k_des = 2k, default tuning: Re 17.5 against 4.3 N s/m at 1 Hz;
    ``tests/test_loop.py``). Use this system for poles, time responses to a sampled force
    and the motor force; use :func:`rendered_impedance` for the impedance and passivity.

    Returns
    -------
    control.StateSpace
    """
    import control

    loop = assemble_loop(design, plant, hardware=hardware)
    n = loop.A.shape[0]
    C = np.zeros((3, n))
    C[0, 2] = C[1, 3] = 1.0
    C[2] = loop.C_u[0]
    D = np.array([[0.0], [0.0], [loop.d_f]])
    return control.ss(loop.A, loop.b_f[:, None], C, D, design.Ts, inputs=["f_ext"],
                      outputs=list(OUTPUTS), name="sea_loop")


def rendered_impedance(design: Design, f_hz: npt.ArrayLike,
                       plant: SeaParams | None = None,
                       hardware: Hardware | None = None) -> Any:
    """:math:`I(j\\omega)` of the sampled loop (:func:`sampled_impedance`, inter-sample
    response included) as a python-control frequency response.

    Parameters
    ----------
    design : Design
        With a tuned controller.
    f_hz : array_like
        Frequencies [Hz], up to the Nyquist frequency ``1 / (2 Ts)``.
    plant : SeaParams, optional
        The true actuator (default ``design.sea``).
    hardware : Hardware, optional
        Its delay and force loop (default ``design.hardware``).

    Returns
    -------
    control.FrequencyResponseData
        Response in N s/m at ``omega = 2 pi f_hz`` [rad/s].
    """
    import control

    w = 2 * math.pi * np.asarray(f_hz, dtype=float)
    return control.frd(sampled_impedance(design, w, plant, hardware), w, name="impedance")
