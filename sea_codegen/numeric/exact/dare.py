"""The stabilising solution of the filter DARE refined to the same doubles on every machine:
Newton steps from a LAPACK solution, the residuals in fixed point (Python ints), each
correction's Stein equation in double.
"""

from __future__ import annotations

import math

import numpy as np

from sea_codegen.numeric.exact.linalg import (
    _DARE_BITS,
    _NEWTON_STEPS,
    _REL_BITS,
    Array,
    _bareiss,
    _Ints,
    _ints,
    _Limbs,
    _round,
)


def refine_filter_dare(A: Array, C: Array, Q: Array, R: Array, P0: Array
                       ) -> tuple[Array, Array]:
    """The stabilising solution ``P`` of the filter DARE
    :math:`P = A P A^T - A P C^T (C P C^T + R)^{-1} C P A^T + Q` and the current-estimate
    gain :math:`M = P C^T (C P C^T + R)^{-1}`, refined from a LAPACK solution ``P0``; both
    the same doubles on every machine.

    Each Newton step evaluates the residual in fixed point (:data:`_DARE_BITS` fraction
    bits, Python ints; states and outputs scaled by powers of two near the square roots
    of the diagonals of ``P0`` and ``R``, exactly), solves the Stein equation of the
    correction :math:`\\Delta = F \\Delta F^T + \\mathcal{R}(P)` with the closed-loop
    filter matrix :math:`F = A (I - M C)` in double (the Kronecker form, as SciPy's
    ``solve_discrete_lyapunov``) and adds it in fixed point. Each correction is ~1e-15 of
    the one before (the double solve): from the third step on, the steps stop when the
    largest correction relative to its entry, times that ratio, is below 10**-DPS/256.

    Parameters
    ----------
    A, C, Q, R : numpy.ndarray
        Discrete model (n, n), (p, n) and noise covariances (n, n), (p, p).
    P0 : numpy.ndarray
        Approximate stabilising solution (n, n), e.g. SciPy's ``solve_discrete_are``.

    Returns
    -------
    P, M : numpy.ndarray
        The a-priori covariance (n, n) and the filter gain (n, p), each entry within
        10**-:data:`DPS` relative of the exact solution before its rounding to double
        (after at most 8 steps).
    """
    F, n = _DARE_BITS, A.shape[0]
    dx = np.frexp(np.abs(np.diag(P0)))[1].astype(np.int64) // 2
    dy = np.frexp(np.abs(np.diag(R)))[1].astype(np.int64) // 2

    def fixed(x: Array, r: _Limbs, c: _Limbs) -> _Ints:  # x_ij 2**(F - r_i - c_j)
        return _ints(np.asarray(x, dtype=np.float64), F - r[:, None] - c[None, :])

    a, c, q = fixed(A, dx, -dx), fixed(C, dy, -dx), fixed(Q, dx, dx)
    r, p = fixed(R, dy, dy), fixed(P0, dx, dx)

    def mul(x: _Ints, y: _Ints) -> _Ints:
        return np.asarray((x @ y) >> F)

    def gain(p: _Ints) -> _Ints:
        cp = mul(c, p)
        num, den = _bareiss((mul(cp, c.T) + r).T, cp)  # S^T M^T = C P
        return np.asarray(((num << F) // den).T)

    last = math.inf
    for step in range(1, 9):
        f = a - mul(mul(a, gain(p)), c)  # A (I - M C)
        resid = mul(mul(f, p), a.T) + q - p  # A (P - M C P) A^T + Q - P
        fd = np.ldexp(f.astype(np.float64), -F)  # (the same doubles everywhere)
        wd = np.ldexp(((resid + resid.T) >> 1).astype(np.float64), -F)
        kron = (fd[:, None, :, None] * fd[None, :, None, :]).reshape(n * n, n * n)
        X = np.linalg.solve(np.eye(n * n) - kron, wd.ravel()).reshape(n, n)
        dp = _ints(0.5 * (X + X.T), F)
        p = p + dp
        if step >= _NEWTON_STEPS - 1:
            rel = max(abs(x) / abs(y) if y else math.inf
                      for x, y in zip(dp.ravel().tolist(), p.ravel().tolist(), strict=True))
            if step >= _NEWTON_STEPS and rel * rel <= last * 2.0**-(_REL_BITS + 8):
                break  # the error left, about rel times the last ratio, is below 10**-DPS
            last = rel
    m = gain(p)
    return (_round(p, dx[:, None] + dx[None, :] - F),
            _round(m, dx[:, None] - dy[None, :] - F))
