"""How the load of the implemented loop follows a reference motion :math:`x_{lr}`.

The reference enters the loop of :func:`sea_codegen.sim.loop.assemble_loop` only through the
step's feedforward :math:`K_r r` (the column :attr:`~sea_codegen.sim.loop.Loop.b_u`); the
derivation it is checked against is :mod:`sea_codegen.derive.tracking`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt

from sea_codegen.design import Design
from sea_codegen.numeric import baked
from sea_codegen.params import SeaParams
from sea_codegen.sim.loop import Environment, Loop, assemble_loop

__all__ = ["loop_tracking", "reference_feedforward", "tracking_response"]

CArray = npt.NDArray[np.complex128]


def reference_feedforward(design: Design, omegas: npt.ArrayLike) -> CArray:
    """The step's reference term :math:`K_r r` [N] for the reference
    :math:`x_{lr} = e^{j\\omega t}` [m] sampled at the ticks, per unit of :math:`x_{lr}`.

    SEFF: :math:`r = [1, j\\omega, (j\\omega)^2(, (j\\omega)^3)]` (the exact derivatives).
    BIC / BIC-AF: the signals :data:`~sea_codegen.derive.tracking.BIC_REFERENCE_SIGNALS`,
    the filtered derivatives through the step's reference filters at
    :math:`z = e^{j\\omega T_s}`.

    Raises
    ------
    GainError
        Without a tuned controller, or for a tuning the gains refuse.
    """
    w = np.asarray(omegas, dtype=float)
    c = design.require_controller()
    K_all = baked.all_gains(design)
    jw = 1j * w
    if c.is_seff:
        n = baked.seff_step(design).n
        rho = np.stack([jw**i for i in range(baked.n_ref(design))], axis=1)
        return np.asarray(rho @ K_all[n:])
    A_r, B_r, C_r, D_r, _ = baked.bic_step(design).reference_chain
    z = np.exp(jw * design.Ts)
    M = z[:, None, None] * np.eye(A_r.shape[0])[None] - A_r[None]
    zr = np.linalg.solve(M, np.broadcast_to(B_r.astype(complex), (len(w), B_r.size))[:, :, None])
    filt = (C_r[None] @ zr)[:, :, 0] + D_r[None]
    rho = np.column_stack([np.ones_like(jw), filt, jw, jw**2])
    return np.asarray(rho @ K_all[-rho.shape[1]:])


def loop_tracking(loop: Loop, design: Design, omegas: npt.ArrayLike) -> CArray:
    """:math:`X_l/X_{lr}` at the ticks of an assembled ``loop`` of ``design``, at
    ``omegas`` [rad/s] (see :func:`tracking_response`)."""
    w = np.asarray(omegas, dtype=float)
    n = loop.A.shape[0]
    M = np.exp(1j * w * loop.Ts)[:, None, None] * np.eye(n)[None] - loop.A[None]
    b = loop.b_u[None, :, None] * reference_feedforward(design, w)[:, None, None]
    return np.asarray(np.linalg.solve(M, b)[:, 3, 0])


def tracking_response(design: Design, f_hz: npt.ArrayLike, plant: SeaParams | None = None,
                      environment: Environment | None = None) -> Any:
    """How the load follows the reference in the implemented loop:
    :math:`X_l(kT_s)/X_{lr}(kT_s)` for :math:`x_{lr} = e^{j\\omega t}`, as a
    python-control frequency response.

    The reference enters the loop only through the step's feedforward :math:`K_r r`
    (:func:`reference_feedforward`, the column :attr:`Loop.b_u`); the loop itself (``A``)
    is the one of :func:`assemble_loop`, so the reference changes neither stability nor
    the impedance. With the target rendered exactly,
    :math:`X_l/X_{lr} = Z/(I_o + Z + Z_{env})` (:mod:`sea_codegen.derive.tracking`;
    :math:`Z_{env} = k_{env}/s + b_{env}`): 1 for a free load at low frequency, less in
    contact.

    Parameters
    ----------
    design : Design
        With a tuned controller.
    f_hz : array_like
        Frequencies [Hz], up to the Nyquist frequency.
    plant : SeaParams, optional
        The true actuator (default ``design.sea``).
    environment : Environment, optional
        A spring-damper between the load and the ground.

    Returns
    -------
    control.FrequencyResponseData
        Dimensionless [m/m] at ``omega = 2 pi f_hz`` [rad/s].
    """
    import control

    w = 2 * math.pi * np.asarray(f_hz, dtype=float)
    loop = assemble_loop(design, plant, environment)
    return control.frd(loop_tracking(loop, design, w), w, name="tracking")
