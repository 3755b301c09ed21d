"""Re-basing the positions of a step's state (issue 30, item 7): what ``<prefix>_shift``
subtracts.

The loop does not depend on where its zero of position is: a common shift :math:`c` of the
motor and load positions, of the encoder readings and of the reference leaves every force
the same, because the step's model, its measurement and its gains are invariant under it.
For SEFF, with :math:`e` the state of a shift by 1 m (``x_m`` and ``x_l`` 1, the rest 0):
:math:`A_d e = e` (a rigid translation), :math:`C e = (1, 0)` (the encoder reads it, the
accelerometer does not; with another sensor set each encoder reads 1, an accelerometer or
a torque sensor 0) and :math:`K e = K_r[0]` (the gains on the two positions add up to
the reference's); for BIC the filters at rest for constant readings, ``z_rest``, give the
filter state of the shift (1 on the position stages, 0 on the derivative stages) and the
position gains add up to the reference's likewise. :func:`seff_shift` and
:func:`bic_shift` return those vectors after checking the model's half of the invariance
(the gains' half is :func:`sea_codegen.derive.tracking`'s identity, checked by the tests
on every tuning).

In float32 the subtraction ``x - c`` is exact when :math:`c/2 \\le x \\le 2c` (Sterbenz's
lemma), so a shift by a value near the present position (a firmware shifts by the distance
it has moved, rounded to whole encoder counts) changes the state by exactly :math:`c`; with
a coefficient 1 (all of them here) nothing else rounds.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from sea_codegen.errors import ParameterError
from sea_codegen.numeric.steps import BicDesign, StepDesign

Array = npt.NDArray[np.float64]


def seff_shift(design: StepDesign) -> Array:
    """The state of a common shift of the positions by 1 m, ``x_m`` and ``x_l`` 1
    (:attr:`StepDesign.state` order).

    Raises
    ------
    ParameterError
        If the step's model is not invariant under it (``A_d e = e``, ``C e`` 1 for each
        position sensor, the encoders, and 0 for the others, e.g. ``(1, 0)`` for the
        paper's set, within 1e-12).
    """
    e = np.array([1.0 if x in ("x_m", "x_l") else 0.0 for x in design.state])
    read = [1.0 if s.quantity == "position" else 0.0 for s in design.noise.sensors.sensors]
    if not (np.allclose(design.A_d @ e, e, rtol=0.0, atol=1e-12)
            and np.allclose(design.C @ e, read, rtol=0.0, atol=1e-12)):
        raise ParameterError(f"{design.name}: the model is not invariant under a common "
                             "shift of the positions; no re-basing")
    return e


def bic_shift(design: BicDesign) -> tuple[Array, Array]:
    """The filter states ``(z, z_r)`` of a common shift by 1 m of both encoders and of the
    reference: the rest states ``z_rest @ (1, 1)`` and the reference chain's rest state
    (entries within 1e-12 of an integer taken as it: 1 and 0 here).

    Raises
    ------
    ParameterError
        If a rest state is not a rest state (``(I - A) z = B``, within 1e-9) or the
        filtered derivatives of the shift are not 0 (the signals: positions 1,
        derivatives 0).
    """
    z = design.z_rest @ np.ones(2)
    A_r, B_r, _, _, rest = design.reference_chain
    sig = design.C_sig @ z + design.D_sig @ np.ones(2)
    ok = (np.allclose((np.eye(design.n) - design.A_z) @ z, design.B_z @ np.ones(2),
                      rtol=0.0, atol=1e-9)
          and np.allclose((np.eye(3) - A_r) @ rest, B_r, rtol=0.0, atol=1e-9)
          and np.allclose(sig, [1.0, 1.0, 0.0, 0.0, 0.0, 0.0], rtol=0.0,
                          atol=1e-9 * float(np.abs(design.C_sig).max())))
    if not ok:
        raise ParameterError(f"{design.name}: the filters are not invariant under a common "
                             "shift of the positions; no re-basing")
    return _integral(z), _integral(rest)


def _integral(v: Array) -> Array:
    """``v`` with the entries within 1e-12 of an integer set to it: the rest state of a
    position stage is the position itself, 1 per metre; the solve of ``z_rest`` gives
    ``1 - 1.1e-16`` (its rounding)."""
    r = np.round(v)
    return np.where(np.abs(v - r) <= 1e-12, r, v) + 0.0
