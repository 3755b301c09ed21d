"""What a :class:`~sea_codegen.design.Design` bakes into its step, and the gains it runs
with: the SEFF Kalman-filter step or the BIC / BIC-AF filters (:mod:`sea_codegen.numeric.steps`)
and the run-time gains of its controller (:mod:`sea_codegen.numeric.gains`).
"""

from __future__ import annotations

import numpy as np

from sea_codegen.design import Design
from sea_codegen.errors import EstimatorError
from sea_codegen.laws import seff_law
from sea_codegen.numeric.gains import (
    bic_gains,
    bic_reference_gains,
    free_gains,
    reference_gains_for,
    seff_gains,
)
from sea_codegen.numeric.steps import BicDesign, StepDesign, design_bic_step, design_step


def seff_step(design: Design, voigt: bool | None = None) -> StepDesign:
    """The SEFF step this design generates: Kalman filter of ``estimator`` for ``sea``
    at ``Ts``, with the gate and counts of ``safety``; ``voigt`` defaults to the
    controller's law (spring without one); the delay of its ``[hardware]`` (the step
    knows it: :attr:`~sea_codegen.numeric.steps.StepDesign.split`)."""
    if voigt is None:
        voigt = design.controller is not None and design.controller.law.voigt
    return design_step(design.sea, seff_law(voigt), design.Ts, design.estimator, design.safety,
                       design.hardware.delay)


def check_estimator(design: Design) -> None:
    """Refuse, at design time, an estimator whose Kalman filter cannot be built: the SEFF
    step of the design's law (the spring's without a controller; nothing for BIC /
    BIC-AF, which read their own encoders) for its sensor set and noises.

    Raises
    ------
    EstimatorError
        The reason (a noise of 0 on a sensor of the set, no stabilising solution of the
        DARE, a filter that is not stable), with the sensor set named.
    """
    c = design.controller
    if c is not None and not c.is_seff:
        return
    try:
        seff_step(design)
    except EstimatorError as exc:
        raise EstimatorError(f"[estimator] sensors {design.estimator.sensors.text}: the "
                             f"Kalman filter cannot be built: {exc}") from None


def bic_step(design: Design) -> BicDesign:
    """The BIC / BIC-AF step: derivative filters of the controller's ``cutoff_hz``
    and ``filter`` (100 Hz Tustin without a controller), the reading check of the
    estimator's ``encoder_step`` and of ``safety``."""
    c = design.controller
    cutoff, method = (100.0, "bilinear") if c is None else (c.cutoff_hz, c.filter)
    return design_bic_step(design.sea, design.Ts, cutoff_hz=cutoff, method=method,
                           encoder_step=design.estimator.encoder_step, safety=design.safety)


def gains(design: Design) -> np.ndarray:
    """The run-time gains ``K`` of the controller (``u = -K @ x_e`` for SEFF, on
    :data:`~sea_codegen.derive.bic.BIC_SIGNALS` for BIC / BIC-AF).

    Raises
    ------
    GainError
        Without a tuned controller, or (SEFF) for an unstable tuning.
    """
    c = design.require_controller()
    P, D = c.require_tuning()
    if c.is_seff:
        K = np.asarray(seff_gains(design.sea, c.k_des, P, D, c.b_des, reference=False).K,
                       dtype=np.float64)
        if c.free_gains:
            K = free_gains(K, design.sea, c.k_des, c.force_gain, c.velocity_gain)
        return K
    return bic_gains(design.sea, c.bic_tuning(design.sea))


def all_gains(design: Design) -> np.ndarray:
    """All the run-time gains, as the C's ``K[N_GAINS]``: :func:`gains` (the
    feedback gains), then the reference gains :math:`K_r` of
    :mod:`sea_codegen.derive.tracking` (:func:`n_ref` of them for SEFF, on ``r =
    [x_lr, xdot_lr, xddot_lr(, xdddot_lr)]``; the six on
    :data:`~sea_codegen.derive.tracking.BIC_REFERENCE_SIGNALS` for BIC / BIC-AF).

    Raises
    ------
    GainError
        As :func:`gains`.
    """
    c = design.require_controller()
    P, D = c.require_tuning()
    if c.is_seff:
        g = seff_gains(design.sea, c.k_des, P, D, c.b_des)
        if c.free_gains:
            # the reference gains of the free K: K_r = K x_e,ref + u_ref on the
            # reference motion (derive/tracking.seff_reference_state), not (15)'s
            K = gains(design)
            return np.concatenate([K, reference_gains_for(design.sea, K, c.law.voigt)])
        return np.concatenate([np.asarray(g.K, dtype=np.float64),
                               np.asarray(g.K_r, dtype=np.float64)])
    tuning = c.bic_tuning(design.sea)
    return np.concatenate([bic_gains(design.sea, tuning),
                           bic_reference_gains(design.sea, tuning)])


def n_ref(design: Design) -> int:
    """Length of the step's reference input ``r`` (``[x_lr, xdot_lr, xddot_lr]``, and
    ``xdddot_lr`` for SEFF Voigt)."""
    c = design.require_controller()
    return seff_step(design).n_ref if c.is_seff else bic_step(design).n_ref


__all__ = ["all_gains", "bic_step", "check_estimator", "gains", "n_ref", "seff_step"]
