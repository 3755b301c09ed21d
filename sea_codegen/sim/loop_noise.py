"""What the sensor noises do to the implemented loop: the stationary covariance of its
state and the RMS motor force, force step and load jitter it predicts.

The loop is the one :func:`sea_codegen.sim.loop.assemble_loop` assembles, driven by the
sensor noises :math:`v_k` of covariance :math:`V` through :math:`B_v` (state) and
:math:`D_u` (the motor force); the simulation measures the same numbers
(:mod:`sea_codegen.analysis.noise`).
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from sea_codegen.errors import SimulationError
from sea_codegen.numeric import fastlinalg
from sea_codegen.sim.loop import Loop

__all__ = ["noise_covariance", "predict_jitter", "predict_noise", "predict_noise_and_jitter"]

Array = npt.NDArray[np.float64]


def noise_covariance(loop: Loop) -> Array:
    """Stationary covariance :math:`P = APA^T + B_vVB_v^T` of the loop's state driven by
    the sensor noises (SI units of :math:`w`).

    Raises
    ------
    SimulationError
        If the loop is unstable (no stationary noise).
    """
    if loop.spectral_radius >= 1.0:
        raise SimulationError("the loop is unstable: no stationary noise")
    # balance the states first (metres next to filter states of m/s³): the Kronecker
    # solve is then well conditioned
    scale = fastlinalg.balance_scaling(loop.A)  # scipy.linalg.matrix_balance's
    Ti = 1.0 / scale
    Ab = loop.A * Ti[:, None] * scale[None, :]
    Bb = loop.B_v * Ti[:, None]
    Pb = fastlinalg.discrete_lyapunov(Ab, Bb @ loop.V @ Bb.T)  # SciPy's solution
    return np.asarray(Pb * scale[:, None] * scale[None, :])


def predict_noise(loop: Loop) -> tuple[float, float]:
    """(RMS u, RMS Δu) [N] in steady state, from :func:`noise_covariance` P.

    :math:`\\mathrm{var}\\,u = C_uPC_u^T + D_uVD_u^T`,
    :math:`E[u_ku_{k-1}] = C_uAPC_u^T + C_uB_vVD_u^T`,
    :math:`\\mathrm{var}\\,\\Delta u = 2(\\mathrm{var}\\,u - E[u_ku_{k-1}])`.
    """
    return _noise_from(loop, noise_covariance(loop))


def _noise_from(loop: Loop, P: Array) -> tuple[float, float]:
    var_u = float((loop.C_u @ P @ loop.C_u.T + loop.D_u @ loop.V @ loop.D_u.T)[0, 0])
    cov1 = float((loop.C_u @ loop.A @ P @ loop.C_u.T
                  + loop.C_u @ loop.B_v @ loop.V @ loop.D_u.T)[0, 0])
    return math.sqrt(max(var_u, 0.0)), math.sqrt(max(2.0 * (var_u - cov1), 0.0))


def predict_jitter(loop: Loop) -> float:
    """RMS of the load position [m] the sensor noises drive (the load's jitter), from
    :func:`noise_covariance`."""
    return _jitter(noise_covariance(loop))


def predict_noise_and_jitter(loop: Loop) -> tuple[float, float, float]:
    """(RMS u, RMS Δu, RMS x_l) [N, N, m]: :func:`predict_noise` and :func:`predict_jitter`
    from one :func:`noise_covariance` (the same numbers)."""
    P = noise_covariance(loop)
    return (*_noise_from(loop, P), _jitter(P))


def _jitter(P: Array) -> float:
    return math.sqrt(max(float(P[3, 3]), 0.0))
