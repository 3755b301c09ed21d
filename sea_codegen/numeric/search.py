"""Derivative-free search: a grid's best point and bounded Nelder-Mead.

The tuners (:mod:`sea_codegen.analysis.tuning`, :mod:`sea_codegen.analysis.tuning.robust`) search
two to a dozen log-coordinates with a coarse grid and then Nelder-Mead. These are the
iterates of :func:`scipy.optimize.brute` (``finish=None``) and of
:func:`scipy.optimize.minimize` (``method="Nelder-Mead"`` with bounds, the standard
coefficients) point for point and bit for bit, ``tests/test_search.py`` checks it on random
problems. They are here because importing :mod:`scipy.optimize` costs 0.17-0.23 s
(linprog, shgo, the FFT and special functions it loads eagerly), most of what a cold
``sea-codegen simulate --table2`` spends on imports beyond NumPy and :mod:`scipy.linalg`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

Objective = Callable[[np.ndarray], float]
"""f(x) -> a real number; x is the search's own copy of the point."""

_REFLECT, _EXPAND, _CONTRACT, _SHRINK = 1.0, 2.0, 0.5, 0.5
"""Nelder-Mead's coefficients (rho, chi, psi, sigma): the standard, non-adaptive ones."""
_STEP, _STEP_AT_ZERO = 0.05, 0.00025
"""The first simplex: 5 % of each coordinate, 0.00025 where it is 0."""


@dataclass(frozen=True)
class SearchResult:
    """The best point ``x`` found, its value ``fun``, and the evaluations ``nfev`` and
    iterations ``nit`` it took (Nelder-Mead counts its first simplex as iteration 1)."""

    x: np.ndarray
    fun: float
    nfev: int
    nit: int


def minimize_on_grid(func: Objective, ranges: Sequence[slice]) -> SearchResult:
    """The best point of a regular grid.

    Parameters
    ----------
    func : callable
        The objective, f(x) for x of shape (N,).
    ranges : sequence of slice
        One ``slice(start, stop, step)`` per coordinate, as :data:`numpy.mgrid` takes it
        (a real step excludes ``stop``).

    Returns
    -------
    SearchResult
        The first grid point, in C order of the grid, with the least value.
    """
    # one slice alone, as scipy indexes it: mgrid's points differ by an ulp from the
    # (slice,) tuple's
    grid = np.mgrid[ranges[0]][None] if len(ranges) == 1 else np.mgrid[tuple(ranges)]
    points = grid.reshape(len(ranges), -1).T
    values = np.array([func(p.copy()) for p in points], dtype=float)
    i = int(np.argmin(values))
    return SearchResult(points[i].copy(), float(values[i]), len(points), 1)


def _first_simplex(x0: np.ndarray) -> np.ndarray:
    sim = np.empty((x0.size + 1, x0.size))
    sim[0] = x0
    for k in range(x0.size):
        y = x0.copy()
        y[k] = (1 + _STEP) * y[k] if y[k] != 0 else _STEP_AT_ZERO
        sim[k + 1] = y
    return sim


def minimize_nelder_mead(func: Objective, x0: Sequence[float] | np.ndarray,
                         bounds: Sequence[tuple[float, float]], *, xatol: float = 1e-4,
                         fatol: float = 1e-4, maxiter: int,
                         initial_simplex: np.ndarray | None = None) -> SearchResult:
    """Bounded Nelder-Mead: every vertex the simplex tries is clipped to the box.

    Parameters
    ----------
    func : callable
        The objective, f(x) for x of shape (N,).
    x0 : array_like, shape (N,)
        The start (clipped to the bounds).
    bounds : sequence of (lower, upper)
        The box, one pair per coordinate.
    xatol, fatol : float
        Stop when every vertex is within ``xatol`` of the best one in every coordinate
        and within ``fatol`` of its value.
    maxiter : int
        At most this many iterations (the first simplex is the first).
    initial_simplex : array_like, shape (N + 1, N), optional
        The first simplex; default ``x0`` and ``x0`` with each coordinate 5 % larger
        (0.00025 where it is 0), reflected into the box where it leaves it.

    Returns
    -------
    SearchResult
        The best vertex of the last simplex.

    Raises
    ------
    ValueError
        If a lower bound exceeds its upper bound, or the shapes do not agree.
    """
    lb, ub, sim = _box_and_simplex(x0, bounds, initial_simplex)
    n = sim.shape[1]
    nfev = [0]

    def f(p: np.ndarray) -> float:
        nfev[0] += 1
        return func(p.copy())

    fsim = np.array([f(p) for p in sim], dtype=float)
    for _ in range(2):  # twice, as scipy does: an unstable argsort may reorder ties
        order = np.argsort(fsim)
        sim, fsim = np.take(sim, order, 0), np.take(fsim, order, 0)
    nit = 1
    while nit < maxiter:
        with np.errstate(invalid="ignore"):  # inf - inf: not converged
            if (np.max(np.ravel(np.abs(sim[1:] - sim[0]))) <= xatol
                    and np.max(np.abs(fsim[0] - fsim[1:])) <= fatol):
                break
        _iterate(sim, fsim, f, lb, ub, n)
        nit += 1
        order = np.argsort(fsim)
        sim, fsim = np.take(sim, order, 0), np.take(fsim, order, 0)
    return SearchResult(sim[0], float(np.min(fsim)), nfev[0], nit)


def _box_and_simplex(x0: Sequence[float] | np.ndarray, bounds: Sequence[tuple[float, float]],
                     initial_simplex: np.ndarray | None
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(lower bounds, upper bounds, the first simplex reflected into the box) of
    :func:`minimize_nelder_mead`, the shapes checked."""
    lb = np.array([b[0] for b in bounds], dtype=float)
    ub = np.array([b[1] for b in bounds], dtype=float)
    x = np.asarray(x0, dtype=float).ravel()
    if lb.size != x.size or (lb > ub).any():
        raise ValueError(f"bounds {list(bounds)} do not give a box for a start of size "
                         f"{x.size}: one (lower, upper) pair per coordinate, lower <= upper")
    x = np.clip(x, lb, ub)
    n = x.size
    if initial_simplex is None:
        sim = _first_simplex(x)
    else:
        sim = np.array(initial_simplex, dtype=float)
        if sim.shape != (n + 1, n):
            raise ValueError(f"initial_simplex has shape {sim.shape}; it needs "
                             f"{(n + 1, n)}, one vertex per row")
    return lb, ub, np.clip(np.where(sim > ub, 2 * ub - sim, sim), lb, ub)


def _iterate(sim: np.ndarray, fsim: np.ndarray, f: Objective, lb: np.ndarray,
             ub: np.ndarray, n: int) -> None:
    """One Nelder-Mead iteration on the sorted simplex ``sim`` (values ``fsim``), in
    place: reflect the worst vertex through the centroid of the others, expand, contract
    outside or inside, or shrink towards the best; every point clipped to the box."""
    xbar = np.add.reduce(sim[:-1], 0) / n
    xr = np.clip((1 + _REFLECT) * xbar - _REFLECT * sim[-1], lb, ub)
    fxr = f(xr)
    if fxr < fsim[0]:
        xe = np.clip((1 + _REFLECT * _EXPAND) * xbar - _REFLECT * _EXPAND * sim[-1],
                     lb, ub)
        fxe = f(xe)
        sim[-1], fsim[-1] = (xe, fxe) if fxe < fxr else (xr, fxr)
        return
    if fxr < fsim[-2]:
        sim[-1], fsim[-1] = xr, fxr
        return
    if fxr < fsim[-1]:  # outside contraction
        xc = np.clip((1 + _CONTRACT * _REFLECT) * xbar
                     - _CONTRACT * _REFLECT * sim[-1], lb, ub)
        fxc = f(xc)
        shrink = not fxc <= fxr
        if not shrink:
            sim[-1], fsim[-1] = xc, fxc
    else:  # inside contraction
        xcc = np.clip((1 - _CONTRACT) * xbar + _CONTRACT * sim[-1], lb, ub)
        fxcc = f(xcc)
        shrink = not fxcc < fsim[-1]
        if not shrink:
            sim[-1], fsim[-1] = xcc, fxcc
    if shrink:
        for j in range(1, n + 1):
            sim[j] = np.clip(sim[0] + _SHRINK * (sim[j] - sim[0]), lb, ub)
            fsim[j] = f(sim[j])
