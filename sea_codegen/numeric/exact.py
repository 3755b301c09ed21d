"""Machine-independent numbers for what the generated C bakes in.

LAPACK and BLAS (OpenBLAS picks its kernels by CPU) return the matrix exponential and the
Riccati solution to about 1e-13 relative, with last digits that differ from one CPU to
another; the generated C prints those numbers, so ``make generate`` would write other
bytes on another machine (and the C would not be the one the NumPy reference checks).
The functions here give the same doubles on every machine: they compute in
:mod:`mpmath` at :data:`DPS` significant digits (pure Python, the same operations
everywhere) and round once to double at the end, so that the result is the correctly
rounded exact value but for a cancellation far below that precision.

* :func:`expm`: :math:`e^{A}` of a small matrix (mpmath's scaling and squaring).
* :func:`refine_filter_dare`: the stabilising solution of the filter DARE from a
  LAPACK solution by Newton steps whose residuals are evaluated at :data:`DPS` digits
  (each step squares the error; the Stein equation of the correction is solved in
  double, which is enough: the correction is ~1e-13 of the solution).
* :func:`solve`: :math:`A^{-1}B` (Gaussian elimination with partial pivoting);
  :func:`matmul`, :func:`symmetric_product`: products.

The inputs are doubles, taken exactly. SI units are the callers'.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import mpmath
import numpy as np
import numpy.typing as npt
import scipy.linalg

Array = npt.NDArray[np.float64]
DPS = 34
"""Working precision [significant decimal digits]."""
_NEWTON_STEPS = 3


def _mp(a: npt.ArrayLike) -> Any:
    arr = np.atleast_2d(np.asarray(a, dtype=np.float64))
    return mpmath.matrix([[mpmath.mpf(float(v)) for v in row] for row in arr])


def _float(m: Any, shape: tuple[int, ...]) -> Array:
    out = np.array([[float(m[i, j]) for j in range(m.cols)] for i in range(m.rows)],
                   dtype=np.float64)
    return out.reshape(shape) + 0.0  # no negative zeros


def _at_precision(fn: Callable[[], Array]) -> Array:
    with mpmath.workdps(DPS):
        return fn()


def expm(a: npt.ArrayLike) -> Array:
    """:math:`e^{A}` of a square matrix ``a``, the same doubles on every machine."""
    arr = np.asarray(a, dtype=np.float64)
    return _at_precision(lambda: _float(mpmath.expm(_mp(arr)), arr.shape))


def matmul(*mats: npt.ArrayLike) -> Array:
    """The product of 2-D matrices, rounded once to double (the same on every machine)."""
    arrs = [np.asarray(m, dtype=np.float64) for m in mats]

    def run() -> Array:
        out = _mp(arrs[0])
        for m in arrs[1:]:
            out = out * _mp(m)
        return _float(out, (arrs[0].shape[0], arrs[-1].shape[1]))

    return _at_precision(run)


def symmetric_product(a: npt.ArrayLike, b: npt.ArrayLike) -> Array:
    """:math:`(AB + (AB)^T)/2`, rounded once to double (the same on every machine)."""
    A, B = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)

    def run() -> Array:
        p = _mp(A) * _mp(B)
        return _float((p + p.T) / 2, (A.shape[0], B.shape[1]))

    return _at_precision(run)


def solve(a: npt.ArrayLike, b: npt.ArrayLike) -> Array:
    """:math:`A^{-1} B` for a square ``a`` and a matrix ``b``, the same doubles on every
    machine."""
    A = np.asarray(a, dtype=np.float64)
    B = np.asarray(b, dtype=np.float64)
    B2 = B.reshape(B.shape[0], -1)

    def run() -> Array:
        lhs = _mp(A)
        cols = [mpmath.lu_solve(lhs, _mp(B2[:, j:j + 1])) for j in range(B2.shape[1])]
        out = mpmath.matrix(B2.shape[0], B2.shape[1])
        for j, c in enumerate(cols):
            for i in range(B2.shape[0]):
                out[i, j] = c[i]
        return _float(out, B.shape)

    return _at_precision(run)


def refine_filter_dare(A: Array, C: Array, Q: Array, R: Array, P0: Array
                       ) -> tuple[Array, Array]:
    """The stabilising solution ``P`` of the filter DARE
    :math:`P = A P A^T - A P C^T (C P C^T + R)^{-1} C P A^T + Q` and the current-estimate
    gain :math:`M = P C^T (C P C^T + R)^{-1}`, refined from a LAPACK solution ``P0``; both
    the same doubles on every machine.

    Each Newton step evaluates the residual at :data:`DPS` digits, solves the Stein
    equation of the correction :math:`\\Delta = F \\Delta F^T + \\mathcal{R}(P)` with the
    closed-loop filter matrix :math:`F = A (I - M C)` in double, and adds it at
    :data:`DPS` digits.
    """

    def run() -> Array:
        a, c, q, r = _mp(A), _mp(C), _mp(Q), _mp(R)
        p = _mp(P0)
        # the Stein equations in double, balanced by powers of two (exact scalings): the
        # covariance spans ~13 decades (x_m in m^2 to f_ext in N^2)
        d = np.exp2(np.round(np.log2(np.sqrt(np.abs(np.diag(P0))) + 1e-300)))
        for _ in range(_NEWTON_STEPS):
            s_inv = mpmath.inverse(c * p * c.T + r)
            m = p * c.T * s_inv
            ap = a * p
            resid = ap * a.T - ap * c.T * s_inv * c * p * a.T + q - p
            resid = (resid + resid.T) / 2
            F = _float(a * (mpmath.eye(a.rows) - m * c), A.shape)
            W = _float(resid, P0.shape) / np.outer(d, d)
            X = scipy.linalg.solve_discrete_lyapunov(F / d[:, None] * d[None, :], W)
            p = p + _mp(0.5 * (X + X.T) * np.outer(d, d))
        s = c * p * c.T + r
        m = p * c.T * mpmath.inverse(s)
        return np.concatenate([_float(p, P0.shape), _float(m, (A.shape[0], C.shape[0]))],
                              axis=1)

    both = _at_precision(run)
    n = A.shape[0]
    return both[:, :n].copy(), both[:, n:].copy()
