"""NumPy's and SciPy's linear algebra without their wrappers' per-call checks: the same
LAPACK routines on the same arrays, so the same doubles, for the small matrices the tuner
meets thousands of times (``tests/test_kernels.py`` checks them against the public
functions bit for bit).

* :func:`eigvals`, :func:`spectral_radius`, :func:`spectral_radii`:
  :func:`numpy.linalg.eigvals` (its gufunc, LAPACK ``dgeev``), the finiteness check and
  the error state kept;
* :func:`solve`: :func:`numpy.linalg.solve` of a stack of complex systems (``zgesv``);
* :func:`balance_scaling`: the scaling of :func:`scipy.linalg.matrix_balance`
  (``permute=False``: LAPACK ``dgebal`` directly);
* :func:`discrete_lyapunov`: :func:`scipy.linalg.solve_discrete_lyapunov`, whose direct
  method (below 10 states) solves :math:`(I - A \\otimes A)\\,vec(X) = vec(Q)` with
  :func:`scipy.linalg.solve`: for a general matrix that is LAPACK ``dgetrf`` and
  ``dgetrs`` (and ``dgecon``, only for an ill-conditioning warning, left out here).

Each falls back to the public function for an input it was not written for (another
dtype or shape), so a caller gets the public function's numbers and errors in any case.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
import scipy.linalg
from numpy.linalg import _umath_linalg as _gufuncs

from sea_codegen.errors import NumericalError

Array = npt.NDArray[np.float64]
CArray = npt.NDArray[np.complex128]


class LinAlgError(NumericalError, np.linalg.LinAlgError):
    """The errors raised here: a :class:`numpy.linalg.LinAlgError` with NumPy's message,
    and a :class:`~sea_codegen.errors.NumericalError` (the CLI's one-line message)."""


def _not_converged(err: str, flag: int) -> None:
    raise LinAlgError("Eigenvalues did not converge")


def _singular(err: str, flag: int) -> None:
    raise LinAlgError("Singular matrix")


def eigvals(a: Array) -> np.ndarray:
    """:func:`numpy.linalg.eigvals` of a square float64 matrix ``a`` (the same array: real
    when every imaginary part is zero).

    Raises
    ------
    numpy.linalg.LinAlgError
        For a non-finite ``a``, or when the eigenvalues do not converge.
    """
    if a.dtype != np.float64 or a.ndim != 2 or a.shape[0] != a.shape[1]:
        return np.linalg.eigvals(a)
    if not np.isfinite(a).all():
        raise LinAlgError("Array must not contain infs or NaNs")
    with np.errstate(call=_not_converged, invalid="call", over="ignore", divide="ignore",
                     under="ignore"):
        w: CArray = _gufuncs.eigvals(a, signature="d->D")
    return w.real if not w.imag.any() else w


def spectral_radius(a: Array) -> float:
    """Largest :math:`|\\lambda(a)|`: ``float(np.max(np.abs(np.linalg.eigvals(a))))``."""
    return float(np.max(np.abs(eigvals(a))))


def spectral_radii(a: Array) -> list[float]:
    """:func:`spectral_radius` of each matrix of the stack ``a`` (s, n, n) (the same
    numbers: one gufunc call for the stack).

    Raises
    ------
    numpy.linalg.LinAlgError
        As :func:`eigvals`.
    """
    if a.dtype != np.float64 or a.ndim != 3 or a.shape[1] != a.shape[2]:
        return [spectral_radius(m) for m in a]
    if not np.isfinite(a).all():
        raise LinAlgError("Array must not contain infs or NaNs")
    with np.errstate(call=_not_converged, invalid="call", over="ignore", divide="ignore",
                     under="ignore"):
        w: CArray = _gufuncs.eigvals(a, signature="d->D")
    # each matrix's eigenvalues real when theirs are (eigvals of that matrix alone)
    return [float(np.abs(wi.real if not wi.imag.any() else wi).max()) for wi in w]


def solve(a: CArray, b: CArray) -> CArray:
    """:func:`numpy.linalg.solve` of stacked complex128 systems ``a`` (..., n, n) and
    ``b`` (..., n, k).

    Raises
    ------
    numpy.linalg.LinAlgError
        If a matrix is singular.
    """
    if a.dtype != np.complex128 or b.dtype != np.complex128 or b.ndim != a.ndim \
            or a.ndim < 2 or a.shape[-1] != a.shape[-2]:
        return np.asarray(np.linalg.solve(a, b), dtype=np.complex128)
    with np.errstate(call=_singular, invalid="call", over="ignore", divide="ignore",
                     under="ignore"):
        x: CArray = _gufuncs.solve(a, b, signature="DD->D")
    return x


def balance_scaling(a: Array) -> Array:
    """The diagonal scaling ``s`` of ``scipy.linalg.matrix_balance(a, permute=False,
    separate=True)`` (powers of 2: ``diag(1/s) a diag(s)`` is balanced).

    Raises
    ------
    ValueError
        For a non-finite ``a`` (as :func:`scipy.linalg.matrix_balance`).
    """
    if a.dtype != np.float64 or a.ndim != 2 or a.shape[0] != a.shape[1] or a.size == 0:
        _, (scale, _perm) = scipy.linalg.matrix_balance(a, permute=False, separate=True)
        return np.asarray(scale, dtype=np.float64)
    if not np.isfinite(a).all():
        raise NumericalError("array must not contain infs or NaNs")
    _, lo, hi, ps, info = scipy.linalg.lapack.dgebal(a, scale=True, permute=False)
    if info < 0:
        raise ValueError("xGEBAL exited with the internal error "
                         f'"illegal value in argument number {-info}.".')
    scaling = np.ones_like(ps, dtype=float)
    scaling[lo:hi + 1] = ps[lo:hi + 1]
    return scaling


def discrete_lyapunov(a: Array, q: Array) -> Array:
    """:func:`scipy.linalg.solve_discrete_lyapunov` ``(a, q)``: :math:`X = AXA^T + Q` for
    float64 ``a`` (n, n) and ``q`` (n, n), without SciPy's ill-conditioning warning.

    Raises
    ------
    numpy.linalg.LinAlgError
        If :math:`I - A \\otimes A` is singular.
    ValueError
        For a non-finite input (as SciPy).
    """
    n = a.shape[0]
    if n >= 10 or a.dtype != np.float64 or q.dtype != np.float64 or a.shape != (n, n) \
            or q.shape != (n, n):  # SciPy's bilinear method, or not written for it
        return np.asarray(scipy.linalg.solve_discrete_lyapunov(a, q), dtype=np.float64)
    # SciPy's direct method: np.kron(a, a.conj()) is this product, reshaped
    lhs = np.eye(n * n) - (a[:, None, :, None] * a[None, :, None, :]).reshape(n * n, n * n)
    rhs = q.flatten()
    if not (_general(lhs) and np.isfinite(lhs).all() and np.isfinite(rhs).all()):
        return np.asarray(np.reshape(scipy.linalg.solve(lhs, rhs), q.shape))
    lu, piv, info = scipy.linalg.lapack.dgetrf(lhs)
    if info > 0:
        raise LinAlgError("A singular matrix detected.")
    x, info = scipy.linalg.lapack.dgetrs(lu, piv, rhs)
    return np.asarray(np.reshape(x, q.shape))


def _general(m: Array) -> bool:
    """True when :func:`scipy.linalg.solve` (``assume_a=None``) takes ``m`` as a general
    matrix (LU): neither diagonal, tridiagonal nor triangular (its bandwidths), and not
    symmetric (exactly)."""
    lower, upper = scipy.linalg.bandwidth(m)
    return bool(lower > 0 and upper > 0 and (lower > 1 or upper > 1)
                and not scipy.linalg.issymmetric(m))
