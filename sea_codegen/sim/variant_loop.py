"""The implemented loop of an estimator variant (:mod:`sea_codegen.numeric.variants`).

The same assembly as the SEFF branch of :func:`sea_codegen.sim.loop.assemble_loop` (the
plant sampled at Ts in :data:`~sea_codegen.sim.loop.LOOP_SUBSTEPS` sub-steps, the
current-estimate filter, :math:`u = -K\\hat x_e`), for any measurement set: the filter's
model and gains are built for the believed parameters, the plant is the true one. For the
``"paper"`` variant it gives the matrices of :func:`~sea_codegen.sim.loop.assemble_loop`
(checked in the tests).
"""

from __future__ import annotations

import numpy as np

from sea_codegen.design import Hardware
from sea_codegen.numeric.variants import Array, VariantStep
from sea_codegen.params import SeaParams
from sea_codegen.plant import held_over_sample
from sea_codegen.sim.frames import sensor_rows
from sea_codegen.sim.loop import LOOP_SUBSTEPS, Loop, PredictedStep, Sensors, predicted_loop


def variant_loop(step: VariantStep, K: Array, plant: SeaParams, Ts: float,
                 gain_scale: float = 1.0, sensors: Sensors | None = None) -> Loop:
    """The sampled loop of the filter ``step`` and gains ``K`` on the true ``plant``.

    Parameters
    ----------
    step : VariantStep
        The filter built for the believed parameters.
    K : numpy.ndarray
        (n,) gains, ``u = -K x_e``.
    plant : SeaParams
        The true actuator.
    Ts : float
        Sample time [s].
    gain_scale : float
        A factor on K (gain margins).
    sensors : Sensors, optional
        The true sensors' noises (the covariance ``V`` of the step's readings; default
        :class:`~sea_codegen.sim.loop.Sensors`).
    """
    Phi, Gu_s, Gf_s = held_over_sample(plant, Ts, LOOP_SUBSTEPS)
    Gu, Gf = Gu_s[:, None], Gf_s.sum(axis=0)
    Cp, Df = sensor_rows(plant, step.sensors)
    Kr = gain_scale * np.asarray(K, dtype=float)[None, :]
    G = np.eye(step.n) - step.M @ step.C
    H = step.M @ Cp
    AK = step.A_d - step.B_d @ Kr
    A = np.block([[Phi - Gu @ Kr @ H, -Gu @ Kr @ G], [AK @ H, AK @ G]])
    B_v = np.vstack([-Gu @ Kr @ step.M, AK @ step.M])
    direct = np.concatenate([-(Gu @ (Kr @ step.M @ Df)), AK @ step.M @ Df])
    b_f = direct + np.concatenate([Gf, np.zeros(step.n)])
    V = np.diag((Sensors() if sensors is None else sensors).variances(step.sensors))
    return Loop(A=A, b_f=b_f, direct=direct, B_v=B_v,
                C_u=np.hstack([-Kr @ H, -Kr @ G]), d_f=float((-Kr @ step.M @ Df)[0]),
                D_u=-Kr @ step.M, V=V, Ts=Ts,
                b_u=np.concatenate([Gu[:, 0], step.B_d[:, 0]]))


def delayed_variant_loop(step: VariantStep, K: Array, plant: SeaParams, hardware: Hardware,
                         ideal: Loop) -> Loop:
    """The loop of a delay-aware variant ``step`` (its ``split``) with gains ``K`` on the
    true ``plant`` with ``hardware``'s delay and force loop
    (:func:`sea_codegen.sim.loop.predicted_loop`); ``ideal`` is :func:`variant_loop` of
    the same step and gains (its noise covariance and external-force columns)."""
    if step.split is None:
        raise ValueError("the variant step knows no delay: use variant_loop")
    Cp, Df = sensor_rows(plant, step.sensors)
    G = np.eye(step.n) - step.M @ step.C
    return predicted_loop(ideal, plant, hardware, None,
                          PredictedStep(step.A_d, step.M, step.split,
                                        np.asarray(K, dtype=float), step.M @ Cp, G, Df))
