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

from sea_codegen.design import DEFAULT_ACCEL_VARIANCE
from sea_codegen.numeric.variants import Array, VariantStep
from sea_codegen.params import SeaParams
from sea_codegen.plant import held_over_sample, numeric_plant
from sea_codegen.sim.loop import LOOP_SUBSTEPS, Loop


def plant_outputs(plant: SeaParams, outputs: tuple[str, ...]) -> tuple[Array, Array]:
    """(C, D_f) of the true plant for the named measurements: ``x_m_enc``, ``x_l_enc``
    [m] and ``a_l`` [m/s²] (with its :math:`f_{ext}` feed-through)."""
    p = numeric_plant(plant)
    rows, feed = [], []
    for name in outputs:
        if name == "x_m_enc":
            rows.append(np.eye(4)[1])
            feed.append(0.0)
        elif name == "x_l_enc":
            rows.append(np.eye(4)[3])
            feed.append(0.0)
        else:
            rows.append(p.C[1])
            feed.append(float(p.D_f[1]))
    return np.vstack(rows), np.array(feed)


def variant_loop(step: VariantStep, K: Array, plant: SeaParams, Ts: float,
                 gain_scale: float = 1.0) -> Loop:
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
    """
    Phi, Gu_s, Gf_s = held_over_sample(plant, Ts, LOOP_SUBSTEPS)
    Gu, Gf = Gu_s[:, None], Gf_s.sum(axis=0)
    Cp, Df = plant_outputs(plant, step.outputs)
    Kr = gain_scale * np.asarray(K, dtype=float)[None, :]
    G = np.eye(step.n) - step.M @ step.C
    H = step.M @ Cp
    AK = step.A_d - step.B_d @ Kr
    A = np.block([[Phi - Gu @ Kr @ H, -Gu @ Kr @ G], [AK @ H, AK @ G]])
    B_v = np.vstack([-Gu @ Kr @ step.M, AK @ step.M])
    direct = np.concatenate([-(Gu @ (Kr @ step.M @ Df)), AK @ step.M @ Df])
    b_f = direct + np.concatenate([Gf, np.zeros(step.n)])
    V = step.R.copy()
    V[-1, -1] = DEFAULT_ACCEL_VARIANCE
    return Loop(A=A, b_f=b_f, direct=direct, B_v=B_v,
                C_u=np.hstack([-Kr @ H, -Kr @ G]), d_f=float((-Kr @ step.M @ Df)[0]),
                D_u=-Kr @ step.M, V=V, Ts=Ts,
                b_u=np.concatenate([Gu[:, 0], step.B_d[:, 0]]))
