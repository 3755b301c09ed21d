"""Numeric, discrete-time steady-state Kalman filter for the augmented SEA model (8).

Data flow::

    SeaParams --numeric_model--> NumericModel --discretize(Ts, NoiseSpec)--> DiscreteModel
              --steady_state_kalman--> KalmanGain

* :func:`numeric_model` evaluates the symbolic matrices of
  :func:`sea_codegen.model.augmented_model` (no matrix is typed here);
* :func:`discretize` holds the inputs with a zero-order hold over ``Ts`` (as in Sec. 6 of
  the paper, 1 ms), turns the continuous process-noise PSDs into the covariance
  :math:`Q_d` by Van Loan's method and builds the measurement covariance :math:`R_d`;
* :func:`steady_state_kalman` solves the discrete algebraic Riccati equation and returns
  both the predictor and the current-estimate (filter) gains.

All quantities are SI. Nothing here has side effects on import.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Final

import numpy as np
import numpy.typing as npt
import scipy.linalg

from sea_codegen.design import (  # the noise specification is a part of a design
    NoiseSpec,
)
from sea_codegen.errors import EstimatorError
from sea_codegen.gen import model_formulas
from sea_codegen.numeric import exact
from sea_codegen.params import SeaParams
from sea_codegen.sensors import PAPER_SENSORS, TANGENTIAL, AccelMount, SensorSet

if TYPE_CHECKING:
    from sea_codegen import model as _model

Array = npt.NDArray[np.float64]
"""A float64 NumPy array."""

_STABILITY_MARGIN: Final = 1e-9
"""Filter poles with modulus >= 1 - this are reported as not asymptotically stable."""


@dataclass(frozen=True)
class NumericModel:
    """The augmented model (8) evaluated for one parameter set (continuous time).

    .. math::

        \\dot x_e = A x_e + B u_e + G w, \\qquad y = C x_e + D u_e + v

    Attributes
    ----------
    A, B, G, C, D : numpy.ndarray
        System matrices (SI units; ``G`` is ``B_w`` of (8)).
    state, inputs, outputs, process_noise, measurement_noise : tuple of str
        Names of the entries of :math:`x_e, u_e, y, w, v`.
    force_order : int
        0 or 1, see :func:`sea_codegen.model.augmented_model`.
    accelerometer : str
        ``"delta"`` or ``"load"``.
    gravity : str
        ``"input"``, ``"state"`` or ``"none"``.
    sensors : SensorSet
        The sensors of ``y`` (the rows of ``C``, ``D``).
    """

    A: Array
    B: Array
    G: Array
    C: Array
    D: Array
    state: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    process_noise: tuple[str, ...]
    measurement_noise: tuple[str, ...]
    force_order: int
    accelerometer: str
    gravity: str
    sensors: SensorSet = PAPER_SENSORS


@dataclass(frozen=True)
class DiscreteModel:
    """ZOH discretization of a :class:`NumericModel` with its noise covariances.

    .. math::

        x[k+1] = A x[k] + B u[k] + w_d[k], \\qquad y[k] = C x[k] + D u[k] + v[k],

    with :math:`w_d \\sim N(0, Q)`, :math:`v \\sim N(0, R)` white and independent.

    Attributes
    ----------
    A, B : numpy.ndarray
        :math:`e^{A_c T_s}` and :math:`\\int_0^{T_s} e^{A_c \\tau} d\\tau \\, B_c`.
    C, D : numpy.ndarray
        Output matrices (unchanged by sampling).
    Q : numpy.ndarray
        Process-noise covariance :math:`\\int_0^{T_s} e^{A_c\\tau} G Q_c G^T
        e^{A_c^T\\tau} d\\tau` (Van Loan), SI units of the state squared.
    R : numpy.ndarray
        Measurement-noise covariance, diagonal in the order of ``y``
        (:meth:`~sea_codegen.design.NoiseSpec.measurement_variances`; the paper's sensors:
        ``diag(q²/12 [m²], accel variance [m²/s⁴])``).
    Qc : numpy.ndarray
        The continuous PSD matrix used for ``Q``.
    G : numpy.ndarray
        Continuous noise input matrix.
    Ts : float
        Sample time [s].
    model : NumericModel
        The continuous model.
    """

    A: Array
    B: Array
    C: Array
    D: Array
    Q: Array
    R: Array
    Qc: Array
    G: Array
    Ts: float
    model: NumericModel


@dataclass(frozen=True)
class KalmanGain:
    """Steady-state Kalman filter of a :class:`DiscreteModel`.

    Two equivalent implementations, with innovation
    :math:`e[k] = y[k] - C \\hat x[k|k-1] - D u[k]`:

    * predictor form (one step): :math:`\\hat x[k+1|k] = A \\hat x[k|k-1] + B u[k] + L_p e[k]`;
    * current-estimate (filter) form: measurement update
      :math:`\\hat x[k|k] = \\hat x[k|k-1] + M e[k]`, then time update
      :math:`\\hat x[k+1|k] = A \\hat x[k|k] + B u[k]`;

    with :math:`M = P C^T (C P C^T + R)^{-1}` and :math:`L_p = A M`.

    The 1 kHz control step should use the **current-estimate form**: the control
    :math:`u[k]` is computed from :math:`\\hat x[k|k]`, which already contains the sample
    :math:`y[k]` taken in the same period, so the feedback has one sample (1 ms) less delay
    than with :math:`\\hat x[k|k-1]` of the predictor. The price is the order of the step:
    read y[k] → measurement update → compute and apply u[k] → time update with u[k]. Note
    that the innovation needs :math:`D u[k]`; :math:`D` only multiplies the gravity input
    :math:`a_g` (not :math:`f_m`), so this is not an algebraic loop.

    Attributes
    ----------
    L_p : numpy.ndarray
        Predictor gain :math:`A M`, shape (n, p).
    M : numpy.ndarray
        Current-estimate (filter) gain, shape (n, p).
    P : numpy.ndarray
        A-priori steady-state error covariance of :math:`\\hat x[k|k-1]`.
    P_post : numpy.ndarray
        A-posteriori covariance of :math:`\\hat x[k|k]`, :math:`(I - M C) P`.
    poles : numpy.ndarray
        Eigenvalues of :math:`A - L_p C` (complex), all inside the unit circle.
    """

    L_p: Array
    M: Array
    P: Array
    P_post: Array
    poles: npt.NDArray[np.complex128]


def numeric_model(
    params: SeaParams,
    force_order: _model.ForceOrder = 0,
    accelerometer: _model.Accelerometer = "delta",
    gravity: _model.Gravity = "input",
    sensors: SensorSet = PAPER_SENSORS,
) -> NumericModel:
    """Evaluate :func:`sea_codegen.model.augmented_model` for a parameter set (by its
    generated ``sea_codegen.gen.model_formulas.augmented_<force_order>_<accelerometer>_<gravity>``
    and the rows of the ``sensors`` of ``measurement_<...>``: no SymPy at run time).

    Parameters
    ----------
    params : SeaParams
        Actuator parameters (SI).
    force_order, accelerometer, gravity
        Model variant, as :func:`sea_codegen.model.augmented_model`.
    sensors : SensorSet
        The sensors of ``y`` (default the paper's, motor encoder + load accelerometer).

    Returns
    -------
    NumericModel
        Float64 matrices and the name tuples of the symbolic model.

    Raises
    ------
    ValueError
        From :func:`sea_codegen.model.augmented_model`, for an unknown option or an
        unobservable combination.
    """
    variant = (force_order, accelerometer, gravity)
    try:
        names = model_formulas.AUGMENTED_NAMES.get(variant)  # type: ignore[call-overload]
    except TypeError:  # an unhashable option
        names = None
    if names is None:  # the derivation's own message for an unknown or unobservable one
        from sea_codegen import model as _model

        _model.augmented_model(force_order, accelerometer, gravity)
        raise ValueError(f"no generated augmented model {variant!r}: run `make derive`")
    values = params.as_dict().values()
    fn = getattr(model_formulas, "augmented_{}_{}_{}".format(*variant))
    A, B, G = (np.array(mat, dtype=np.float64) for mat in fn(*values)[:3])
    state, inputs, _, process_noise, _ = names
    C, D, outputs, measurement_noise = _measurement(variant, values, sensors)
    return NumericModel(
        A=A,
        B=B,
        G=G,
        C=C,
        D=D,
        state=state,
        inputs=inputs,
        outputs=outputs,
        process_noise=process_noise,
        measurement_noise=measurement_noise,
        force_order=int(force_order),
        accelerometer=str(accelerometer),
        gravity=str(gravity),
        sensors=sensors,
    )


def _measurement(variant: tuple[int, str, str], values: Any, sensors: SensorSet
                 ) -> tuple[Array, Array, tuple[str, ...], tuple[str, ...]]:
    """The rows of ``sensors`` (C, D, the outputs' and the noises' names) of the generated
    ``measurement_<variant>`` (every sensor's row, derived in
    :func:`sea_codegen.model.sensor_outputs`)."""
    every, outputs, noises = model_formulas.MEASUREMENT_NAMES[variant]  # type: ignore[index]
    rows = [every.index(name) for name in sensors.names]
    C_all, D_all = getattr(model_formulas, "measurement_{}_{}_{}".format(*variant))(*values)
    C = np.array([C_all[i] for i in rows], dtype=np.float64)
    D = np.array([D_all[i] for i in rows], dtype=np.float64)
    names = [outputs[i] for i in rows]
    if sensors.accel is not None:  # a rotary joint's accelerometer at a radius
        j = sensors.index("load_accel")
        C[j], D[j] = tangential_row(variant, values, sensors.accel)[:2]
        names[j] = TANGENTIAL
    return C, D, tuple(names), tuple(noises[i] for i in rows)


def tangential_row(variant: tuple[int, str, str], values: Any, mount: AccelMount
                   ) -> tuple[Array, Array, float]:
    """A mounted accelerometer's row (C, D) of the augmented model ``variant`` and the
    constant ``c0`` [m/s²] the caller subtracts from its reading (the generated
    ``tangential_<order>_load_none``, :func:`sea_codegen.model.tangential_row`): linearised
    about the operating angle, or, compensated by the caller, its gravity term left out
    (``g = 0``: :math:`r` times the load accelerometer's row, ``c0 = 0``).

    Raises
    ------
    EstimatorError
        For a variant other than the load accelerometer (4) without a gravity input (the
        mounted sensor's gravity enters through the link angle).
    """
    order, accelerometer, gravity = variant
    if (accelerometer, gravity) != ("load", "none"):
        raise EstimatorError(f"a mounted accelerometer (accel_radius) is the load "
                             f"accelerometer (4) with gravity through the link angle: the "
                             f"model variant {variant!r} is not one for it")
    g = mount.gravity if mount.linearised else 0.0
    theta_0 = mount.operating_angle if mount.operating_angle is not None else 0.0
    fn = getattr(model_formulas, f"tangential_{order}_load_none")
    C, D, c0 = fn(*values, mount.radius, g, mount.gravity_angle, theta_0)
    return (np.array(C[0], dtype=np.float64), np.array(D[0], dtype=np.float64),
            float(c0))


def discretize(model: NumericModel, Ts: float, spec: NoiseSpec | None = None) -> DiscreteModel:
    """Discretize a model with a zero-order hold and compute the noise covariances.

    Parameters
    ----------
    model : NumericModel
        Continuous model.
    Ts : float
        Sample time [s], finite and > 0 (the paper uses 1e-3).
    spec : NoiseSpec, optional
        Noises; default ``NoiseSpec()``.

    Returns
    -------
    DiscreteModel
        ``A, B`` from ``expm([[A, B], [0, 0]] Ts)``; ``Q`` by Van Loan: with
        ``F = expm([[-A, G Qc G^T], [0, A^T]] Ts)``, ``Q = F22^T F12``; ``R`` diagonal.

    Raises
    ------
    EstimatorError
        If ``Ts`` is not a finite number > 0.
    """
    if isinstance(Ts, bool) or not isinstance(Ts, (int, float)):
        raise EstimatorError(f"Ts must be a real number of seconds, got {Ts!r}")
    Ts = float(Ts)
    if not math.isfinite(Ts) or Ts <= 0:
        raise EstimatorError(f"Ts must be finite and > 0 s, got {Ts!r}")
    spec = NoiseSpec() if spec is None else spec
    A, B, G = model.A, model.B, model.G
    n, m = B.shape

    zoh = np.zeros((n + m, n + m))
    zoh[:n, :n] = A
    zoh[:n, n:] = B
    ezoh = exact.expm(zoh * Ts)  # the same doubles on every machine (the C prints them)
    Ad, Bd = ezoh[:n, :n].copy(), ezoh[:n, n:].copy()

    Qc = spec.process_psd(model.process_noise, model.force_order)
    van = np.zeros((2 * n, 2 * n))
    van[:n, :n] = -A
    van[:n, n:] = exact.matmul(G, Qc, G.T)
    van[n:, n:] = A.T
    F = exact.expm(van * Ts)
    Qd = exact.symmetric_product(F[n:, n:].T, F[:n, n:])

    Rd = np.diag(spec.measurement_variances(model.sensors, model.accelerometer)
                 ).astype(np.float64)

    return DiscreteModel(
        A=Ad, B=Bd, C=model.C.copy(), D=model.D.copy(), Q=Qd, R=Rd, Qc=Qc, G=G.copy(),
        Ts=Ts, model=model,
    )


def steady_state_kalman(dm: DiscreteModel) -> KalmanGain:
    """Design the steady-state Kalman filter of a discrete model.

    Solves the filter DARE
    :math:`P = A P A^T - A P C^T (C P C^T + R)^{-1} C P A^T + Q` with
    :func:`scipy.linalg.solve_discrete_are` applied to the dual (transposed) problem
    ``(A^T, C^T, Q, R)``. See :class:`KalmanGain` for the predictor and current-estimate
    forms and for which one the 1 kHz step should use (the current-estimate one).

    Parameters
    ----------
    dm : DiscreteModel
        Discrete model with noise covariances.

    Returns
    -------
    KalmanGain
        Gains ``L_p = A M`` and ``M``, covariances and filter poles.

    Raises
    ------
    EstimatorError
        If ``R`` is singular, the DARE has no stabilizing solution, or the filter
        :math:`A - L_p C` has a pole on or outside the unit circle (typically a random-walk
        state, e.g. f_ext or a_g, whose process noise is zero: raise that PSD).
    """
    A, C, Q, R = dm.A, dm.C, dm.Q, dm.R
    zero = [s for s, r in zip(dm.model.sensors.sensors, np.diag(R), strict=True) if r <= 0]
    if zero:
        raise EstimatorError(
            f"measurement covariance R is singular (the {zero[0].label}'s noise is 0): give "
            f"{zero[0].setting} > 0"
        )
    try:
        P = np.asarray(scipy.linalg.solve_discrete_are(A.T, C.T, Q, R), dtype=np.float64)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise EstimatorError(
            f"the Kalman DARE has no stabilizing solution ({exc}; sensors: "
            f"{dm.model.sensors.label}); every random-walk state (f_ext, fdot_ext, a_g) "
            "needs a process noise > 0: raise force_psd / gravity_psd"
        ) from None
    if not np.all(np.isfinite(P)):
        raise EstimatorError("the Kalman DARE returned a non-finite covariance")
    P = 0.5 * (P + P.T)
    for refined in (False, True):
        if refined:
            # P and M = P C^T (C P C^T + R)^-1 refined to the same doubles on every
            # machine (the generated C prints M): exact.refine_filter_dare
            P, M = exact.refine_filter_dare(A, C, Q, R, P)
        else:
            M = np.asarray(np.linalg.solve(C @ P @ C.T + R, C @ P).T, dtype=np.float64)
        L_p = A @ M
        poles = np.linalg.eigvals(A - L_p @ C).astype(np.complex128)
        rho = float(np.max(np.abs(poles))) if np.all(np.isfinite(poles)) else math.inf
        if rho >= 1.0 - _STABILITY_MARGIN:
            raise EstimatorError(
                f"the Kalman filter is not asymptotically stable (spectral radius of A - "
                f"L_p C = {rho:.12g}); a random-walk state has no process noise: raise "
                "force_psd (and gravity_psd for gravity='state')"
            )
    P_post = (np.eye(A.shape[0]) - M @ C) @ P
    P_post = 0.5 * (P_post + P_post.T)
    return KalmanGain(L_p=L_p, M=M, P=P, P_post=P_post, poles=poles)


@dataclass(frozen=True)
class DelayedInput:
    """The input of a :class:`DiscreteModel` split by a delay :math:`\\tau` from the
    sample to the force acting (:func:`split_input`): over the sample the previous tick's
    :math:`u_{k-1}` acts until :math:`\\tau`, then :math:`u_k`,

    .. math::

        x_{k+1} = A_d x_k + B_{old} u_{k-1} + B_{new} u_k, \\qquad
        x(t_k + \\tau) = A_\\tau x_k + \\Gamma_\\tau u_{k-1},

    :math:`B_{new} = \\Gamma(T_s - \\tau)`, :math:`B_{old} = e^{A(T_s-\\tau)}\\Gamma(\\tau)`,
    :math:`\\Gamma(h) = \\int_0^h e^{As}ds\\,B` (the exact ZOH split of the sample, derived in
    :func:`sea_codegen.derive.hardware.delayed_input_split`; :math:`B_{old} + B_{new} =
    B_d`).

    Attributes
    ----------
    delay : float
        :math:`\\tau` [s], 0 <= delay <= Ts.
    A_tau, G_tau : numpy.ndarray
        :math:`e^{A\\tau}` (n, n) and :math:`\\Gamma(\\tau)` (n, m): the state at the
        instant the new force acts (the step's prediction).
    B_new, B_old : numpy.ndarray
        (n, m) the columns of :math:`u_k` and :math:`u_{k-1}` over the sample.
    """

    delay: float
    A_tau: Array
    G_tau: Array
    B_new: Array
    B_old: Array


def split_input(dm: DiscreteModel, delay: float) -> DelayedInput:
    """The input of ``dm`` split by ``delay`` [s] (:class:`DelayedInput`), from the
    continuous model by the block exponential of :func:`discretize` over ``delay`` and
    over ``Ts - delay`` (:mod:`sea_codegen.numeric.exact`: the same doubles on every
    machine). ``delay = 0`` gives ``B_new = B_d``, ``B_old = 0``, ``A_tau = I``; ``delay
    = Ts`` gives ``B_new = 0``, ``B_old = B_d``, ``A_tau = A_d`` exactly (the step
    predicts a whole tick ahead).

    Raises
    ------
    EstimatorError
        For a delay outside ``[0, Ts]`` (or not finite).
    """
    tau = float(delay)
    if not 0.0 <= tau <= dm.Ts:
        raise EstimatorError(f"the delay must be within 0 <= delay <= Ts = {dm.Ts:g} s, "
                             f"got {delay!r}")
    n, m = dm.B.shape
    if tau == 0.0:
        return DelayedInput(0.0, np.eye(n), np.zeros((n, m)), dm.B.copy(), np.zeros((n, m)))
    if tau == dm.Ts:
        return DelayedInput(tau, dm.A.copy(), dm.B.copy(), np.zeros((n, m)), dm.B.copy())
    return split_sample(dm.model.A, dm.model.B, dm.Ts, tau)


def split_sample(A: Array, B: Array, Ts: float, delay: float) -> DelayedInput:
    """:class:`DelayedInput` of the continuous model :math:`\\dot x = Ax + Bu` (``A``
    (n, n), ``B`` (n, m), SI) over ``Ts`` [s] split by ``delay`` [s], 0 < delay < Ts: the
    block exponentials ``expm([[A, B], [0, 0]] h)`` over ``delay`` and ``Ts - delay``
    (:mod:`sea_codegen.numeric.exact`: the same doubles on every machine)."""
    n, m = B.shape
    big = np.zeros((n + m, n + m))
    big[:n, :n], big[:n, n:] = A, B
    early = exact.expm(big * delay)  # [e^{A tau}, Gamma(tau)]
    late = exact.expm(big * (Ts - delay))  # [e^{A (Ts - tau)}, Gamma(Ts - tau)]
    return DelayedInput(float(delay), early[:n, :n].copy(), early[:n, n:].copy(),
                        late[:n, n:].copy(), exact.matmul(late[:n, :n], early[:n, n:]))
