"""Exact linear algebra on doubles: the inputs' exact values as integers, products and
:math:`A^{-1}B` in integers (fraction-free Gaussian elimination, Bareiss), one correct
rounding to double at the end; and the helpers the fixed-point modules share (the split
into mantissa and exponent, the rounding of a scaled integer).
"""

from __future__ import annotations

import contextlib
import math

import numpy as np
import numpy.typing as npt

from sea_codegen.errors import NumericalError

Array = npt.NDArray[np.float64]
_Ints = npt.NDArray[np.object_]  # Python ints
_Limbs = npt.NDArray[np.int64]
DPS = 34
"""Precision [significant decimal digits]: :func:`expm` and :func:`refine_filter_dare`
are within 10**-DPS relative of the exact value, entry by entry, before the rounding."""
_REL_BITS = math.ceil(DPS * math.log2(10))
_NEWTON_STEPS = 3
_DARE_BITS = 2 * _REL_BITS
_NEG = -(1 << 40)  # log2 of 0 in the magnitude estimates


def _split(a: Array) -> tuple[_Limbs, _Limbs]:
    """``a == mant * 2**expo`` exactly, integers with ``|mant| < 2**53``."""
    if not np.isfinite(a).all():
        raise NumericalError("exact: the matrices must be finite (overflow: extreme inputs)")
    m, e = np.frexp(a)
    return (m * 2.0**53).astype(np.int64), e.astype(np.int64) - 53


def _ints(a: Array, shift: npt.ArrayLike) -> _Ints:
    """``floor(a * 2**shift)`` entrywise, as Python ints (``shift`` broadcasts)."""
    mant, ex = _split(a)
    sh = (ex + np.asarray(shift, dtype=np.int64)).ravel().tolist()
    out = np.array([m << k if k >= 0 else m >> -k
                    for m, k in zip(mant.ravel().tolist(), sh, strict=True)], dtype=object)
    return out.reshape(mant.shape)


def _exact(a: npt.ArrayLike) -> tuple[_Ints, int]:
    """``a == ints * 2**e`` exactly, with one exponent ``e`` for the matrix."""
    mant, ex = _split(arr := np.asarray(a, dtype=np.float64))
    e = int(ex[mant != 0].min()) if np.any(mant != 0) else 0
    return _ints(arr, -e), e


def _ratio(num: int, den: int) -> float:
    try:
        return num / den
    except OverflowError:
        return math.inf if num > 0 else -math.inf


def _round(v: _Ints, k: npt.ArrayLike, den: int = 1) -> Array:
    """``v * 2**k / den`` (``k`` broadcasts, ``den > 0``) rounded once to double."""
    ks = np.zeros(v.shape, dtype=np.int64) + np.asarray(k, dtype=np.int64)
    if den == 1:  # float(int) rounds correctly, the scaling is exact: but to subnormals
        with np.errstate(over="ignore"), contextlib.suppress(OverflowError):  # or inf
            out = np.ldexp(v.astype(np.float64), ks)
            if np.all((out == 0) | ((abs(out) >= 2.0**-1022) & (abs(out) < math.inf))):
                return out + 0.0
    out = np.array([_ratio(x << k, den) if k >= 0 else _ratio(x, den << -k) for x, k
                    in zip(v.ravel().tolist(), ks.ravel().tolist(), strict=True)])
    return out.reshape(v.shape) + 0.0


def _bareiss(a: _Ints, b: _Ints) -> tuple[_Ints, int]:
    """``(x, den)``, ``den > 0``, with ``a @ x == den * b`` exactly: fraction-free Gaussian
    elimination (Bareiss) with row exchanges; every division is exact."""
    n, cols = len(a), b.shape[1]
    m = [ra + rb for ra, rb in zip(a.tolist(), b.tolist(), strict=True)]
    prev = 1
    for k in range(n):
        piv = next((i for i in range(k, n) if m[i][k]), None)
        if piv is None:
            raise NumericalError("exact: the matrix is singular")
        m[k], m[piv] = m[piv], m[k]
        rk = m[k]
        for i in range(k + 1, n):
            ri, f = m[i], m[i][k]
            m[i] = ri[:k + 1] + [(rk[k] * x - f * y) // prev
                                 for x, y in zip(ri[k + 1:], rk[k + 1:], strict=True)]
        prev = rk[k]
    den = m[n - 1][n - 1]
    x: list[list[int]] = [[]] * n
    for i in range(n - 1, -1, -1):
        ri = m[i]
        x[i] = [(den * ri[n + j] - sum(ri[t] * x[t][j] for t in range(i + 1, n))) // ri[i]
                for j in range(cols)]
    out = np.array(x, dtype=object).reshape(n, cols)
    return (-out, -den) if den < 0 else (out, den)


def matmul(*mats: npt.ArrayLike) -> Array:
    """The product of 2-D matrices, rounded once to double (the same on every machine).

    Parameters
    ----------
    *mats : array_like
        Finite matrices of chaining shapes.

    Returns
    -------
    numpy.ndarray
        The correctly rounded exact product (no negative zeros).
    """
    v, e = _exact(mats[0])
    for m in mats[1:]:
        w, f = _exact(m)
        v, e = v @ w, e + f
    return _round(v, e)


def symmetric_product(a: npt.ArrayLike, b: npt.ArrayLike) -> Array:
    """:math:`(AB + (AB)^T)/2`, rounded once to double (the same on every machine).

    Parameters
    ----------
    a, b : array_like
        Finite matrices with ``a @ b`` square.

    Returns
    -------
    numpy.ndarray
        The correctly rounded exact symmetric part of ``a @ b``.
    """
    (v, e), (w, f) = _exact(a), _exact(b)
    p = v @ w
    return _round(p + p.T, e + f - 1)


def solve(a: npt.ArrayLike, b: npt.ArrayLike) -> Array:
    """:math:`A^{-1} B` for a square ``a`` and a matrix ``b``, the same doubles on every
    machine.

    Parameters
    ----------
    a : array_like
        Finite square matrix (n, n).
    b : array_like
        Finite right-hand side, shape (n,) or (n, k).

    Returns
    -------
    numpy.ndarray
        The correctly rounded exact solution, shaped as ``b``.

    Raises
    ------
    NumericalError
        If ``a`` is singular (exactly), or an input is not finite.
    """
    B = np.asarray(b, dtype=np.float64)
    (ia, ea), (ib, eb) = _exact(a), _exact(B.reshape(B.shape[0], -1))
    x, den = _bareiss(ia, ib)
    return _round(x, eb - ea, den).reshape(B.shape)

