"""Estimator and control variants of SEFF for robustness to model error (issue 14).

The paper's filter (:func:`sea_codegen.numeric.steps.design_step`: motor encoder + load
accelerometer, random-walk :math:`f_{ext}`) infers :math:`x_l, \\dot x_l, f_{ext}` through
its model of the motor side; errors in :math:`M_m` and :math:`k` then pass through the
large gains of a high :math:`k_{des}`. The variants here change the estimator's model (and,
where it has a new state, the gain on it); the control law (15) is unchanged. Each reads
the sensors of its noise specification (``NoiseSpec.sensors``,
:class:`~sea_codegen.sensors.SensorSet`: the paper's, or a set with a load encoder or a
torque sensor), their rows derived as the generated step's
(:func:`~sea_codegen.numeric.estimator.numeric_model`):

``"paper"``
    The paper's filter, as generated.
``"ramp"``
    A first-order (ramp) force model, :math:`\\ddot f_{ext} = w_{ext}` (Remark 1); the
    gain on :math:`\\dot f_{ext}` is 0.
``"motor-disturbance"``
    An extra motor-side force state :math:`d` (unknown input), first-order Gauss-Markov,
    :math:`\\dot d = -d/\\tau_d + w_d`, entering as :math:`M_m\\ddot x_m = u + d - f_s -
    B_m\\dot x_m`; it absorbs :math:`M_m, B_m` errors. A random walk (:math:`\\tau_d =
    \\infty`) is not observable (:math:`x_l + c`, :math:`f_{ext} - kc`, :math:`d - kc` give
    the same measurements). With ``compensate`` the law cancels it, :math:`u = -K\\hat x
    - \\hat d` (a disturbance observer).

(A load encoder, once the variant ``"load-encoder"``, is a sensor set of the noise
specification: ``NoiseSpec(sensors=("motor_encoder", "load_accel", "load_encoder"))``.)

:func:`variant_step` returns the discrete model and the current-estimate Kalman gain,
:func:`variant_gains` the run-time gains. SI units throughout.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Literal, get_args

import numpy as np
import numpy.typing as npt
import scipy.linalg

from sea_codegen.design import NoiseSpec
from sea_codegen.errors import EstimatorError
from sea_codegen.laws import SEFF_SPRING
from sea_codegen.numeric import estimator as est
from sea_codegen.numeric.gains import seff_gains
from sea_codegen.numeric.steps import design_step
from sea_codegen.params import SeaParams
from sea_codegen.plant import numeric_plant
from sea_codegen.sensors import SensorSet

Array = npt.NDArray[np.float64]
Kind = Literal["paper", "ramp", "motor-disturbance"]
KINDS: tuple[str, ...] = get_args(Kind)
"""The estimator variants."""
DEFAULT_TAU_D = 0.05
"""Default time constant of the motor-disturbance state [s]."""
DEFAULT_DISTURBANCE_PSD = 1.0
"""Default PSD of the motor-disturbance noise w_d [N²/s]."""


@dataclass(frozen=True)
class Variant:
    """One estimator variant (see the module).

    Parameters
    ----------
    kind : {"paper", "ramp", "motor-disturbance"}
        The estimator model.
    tau_d : float
        Motor-disturbance time constant [s], > 0 (``"motor-disturbance"``).
    disturbance_psd : float
        PSD of its driving noise [N²/s], > 0 (``"motor-disturbance"``).
    compensate : bool
        Cancel the estimated motor disturbance in the law (``"motor-disturbance"``).
    spring_psd : float
        PSD [N² s] of a white force pair the filter assumes in the spring (+ on the motor,
        - on the load: how an error of k acts), >= 0; 0 (default) as the paper.

    Raises
    ------
    EstimatorError
        For an unknown kind or a value out of range.
    """

    kind: Kind = "paper"
    tau_d: float = DEFAULT_TAU_D
    disturbance_psd: float = DEFAULT_DISTURBANCE_PSD
    compensate: bool = True
    spring_psd: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise EstimatorError(f"estimator variant must be one of {', '.join(KINDS)}, "
                                 f"got {self.kind!r}")
        for name in ("tau_d", "disturbance_psd"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise EstimatorError(f"{name} must be finite and > 0, got {value!r}")
        if not (isinstance(self.spring_psd, (int, float)) and math.isfinite(self.spring_psd)
                and self.spring_psd >= 0):
            raise EstimatorError(f"spring_psd must be finite and >= 0, got "
                                 f"{self.spring_psd!r}")

    @property
    def generated(self) -> bool:
        """True when ``sea-codegen generate`` emits this variant's step (the paper's
        model; for the sensor sets of which a C exists)."""
        return self.kind == "paper"


@dataclass(frozen=True)
class VariantStep:
    """The discrete filter of a variant (current-estimate form, as the generated step).

    Attributes
    ----------
    state, outputs : tuple of str
        Names of the estimate and of the measurements.
    A_d, B_d : numpy.ndarray
        ZOH model (n, n) and motor-force column (n, 1).
    C : numpy.ndarray
        (p, n) measurement matrix of the filter's model.
    M : numpy.ndarray
        (n, p) current-estimate Kalman gain.
    R : numpy.ndarray
        (p, p) measurement covariance.
    sensors : SensorSet
        The sensors of the measurements.
    split : DelayedInput or None
        The sample split by a delay the step knows (:func:`~sea_codegen.numeric.
        estimator.split_input`; None: no delay).
    """

    state: tuple[str, ...]
    outputs: tuple[str, ...]
    A_d: Array
    B_d: Array
    C: Array
    M: Array
    R: Array
    sensors: SensorSet
    split: est.DelayedInput | None = None

    @property
    def n(self) -> int:
        """Number of estimator states."""
        return len(self.state)


def _augmented(params: SeaParams, variant: Variant, noise: NoiseSpec
               ) -> tuple[Array, Array, Array, Array, Array, tuple[str, ...],
                          tuple[str, ...], Array]:
    p = numeric_plant(params)
    order: Literal[0, 1] = 1 if variant.kind == "ramp" else 0
    state = ["xdot_m", "x_m", "xdot_l", "x_l", "f_ext"] + (["fdot_ext"] if order else [])
    if variant.kind == "motor-disturbance":
        state.append("d_m")
    n = len(state)
    A = np.zeros((n, n))
    A[:4, :4] = p.A
    A[:4, 4] = p.B_f
    if order:
        A[4, 5] = 1.0
    B = np.zeros((n, 1))
    B[:4, 0] = p.B
    cols = [np.zeros(n), np.zeros(n)]
    cols[0][:4] = p.B
    cols[1][4 + order] = 1.0
    psd = [noise.motor_force_psd, noise.force_psd_for(order)]
    if variant.kind == "motor-disturbance":
        A[:4, n - 1] = p.B
        A[n - 1, n - 1] = -1.0 / variant.tau_d
        cols.append(np.eye(n)[n - 1])
        psd.append(variant.disturbance_psd)
    if variant.spring_psd > 0:
        cols.append(np.concatenate([p.B + p.B_f, np.zeros(n - 4)]))  # +1/M_m, -1/M_l
        psd.append(variant.spring_psd)
    G = np.column_stack(cols)
    # the sensors' rows on the state of the generated step's model (derived), and 0 on the
    # variant's own state d_m (no sensor reads it)
    nm = est.numeric_model(params, order, "load", "none", noise.sensors)
    C = np.zeros((noise.sensors.n_y, n))
    C[:, :nm.C.shape[1]] = nm.C
    return (A, B, G, np.diag(psd), C, tuple(state), nm.outputs,
            np.diag(noise.measurement_variances()))


@functools.cache
def variant_step(params: SeaParams, variant: Variant = Variant(), Ts: float = 1e-3,
                 noise: NoiseSpec | None = None, delay: float = 0.0) -> VariantStep:
    """The steady-state filter of ``variant`` built for the believed ``params`` at ``Ts``
    [s] with the noise specification ``noise`` (default :class:`NoiseSpec`); with a
    ``delay`` [s] it knows (0 < delay <= Ts) its sample split by it (``split``).

    Raises
    ------
    EstimatorError
        If the Kalman DARE has no stabilising solution.
    """
    noise = NoiseSpec() if noise is None else noise
    if variant.kind == "paper" and variant.spring_psd == 0.0:
        d = design_step(params, SEFF_SPRING, Ts, noise, delay=delay)
        R = np.diag(noise.measurement_variances())
        return VariantStep(d.state, d.outputs, d.A_d, d.B_d, d.C, d.M, R, noise.sensors,
                           d.split)
    A, B, G, Qc, C, state, outputs, R = _augmented(params, variant, noise)
    nn = A.shape[0]
    zoh = np.zeros((nn + 1, nn + 1))
    zoh[:nn, :nn], zoh[:nn, nn:] = A, B
    ezoh = scipy.linalg.expm(zoh * Ts)
    van = np.zeros((2 * nn, 2 * nn))  # Q by Van Loan, as estimator.discretize
    van[:nn, :nn] = -A
    van[:nn, nn:] = G @ Qc @ G.T
    van[nn:, nn:] = A.T
    F = scipy.linalg.expm(van * Ts)
    Q = F[nn:, nn:].T @ F[:nn, nn:]
    model = est.NumericModel(A=A, B=B, G=G, C=C, D=np.zeros((C.shape[0], 1)), state=state,
                             inputs=("f_m",), outputs=outputs,
                             process_noise=tuple(f"w{i}" for i in range(G.shape[1])),
                             measurement_noise=outputs, force_order=0,
                             accelerometer="load", gravity="none", sensors=noise.sensors)
    dm = est.DiscreteModel(A=ezoh[:nn, :nn], B=ezoh[:nn, nn:], C=C,
                           D=np.zeros((C.shape[0], 1)), Q=0.5 * (Q + Q.T), R=R, Qc=Qc, G=G,
                           Ts=Ts, model=model)
    kg = est.steady_state_kalman(dm)
    return VariantStep(state, outputs, dm.A, dm.B, C, kg.M, R, noise.sensors,
                       est.split_input(dm, delay) if delay > 0.0 else None)


def variant_gains(params: SeaParams, variant: Variant, k_des: float, P: float,
                  D: float) -> Array:
    """Gains ``K`` (``u = -K x_e``) of the spring law (15) built for ``params`` on the
    variant's estimate: 0 on :math:`\\dot f_{ext}`, 1 on a compensated motor disturbance
    (0 uncompensated).

    Raises
    ------
    GainError
        From :func:`~sea_codegen.numeric.gains.seff_gains`.
    """
    K = np.asarray(seff_gains(params, k_des, P, D).K, dtype=np.float64)
    if variant.kind == "ramp":
        return np.append(K, 0.0)
    if variant.kind == "motor-disturbance":
        return np.append(K, 1.0 if variant.compensate else 0.0)
    return K
