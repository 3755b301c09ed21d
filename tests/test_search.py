"""numeric/search.py against scipy.optimize: the same points evaluated, in the same order,
and the same result, bit for bit, on random bounded problems (bowls centred inside and
outside the box, plateaus that tie, a valley, non-finite regions)."""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable

import numpy as np
import pytest
import scipy.optimize

from sea_codegen.numeric.search import minimize_nelder_mead, minimize_on_grid

Problem = Callable[[np.ndarray], float]


def recorded(func: Problem) -> tuple[Problem, list[bytes]]:
    calls: list[bytes] = []

    def f(x: np.ndarray) -> float:
        calls.append(np.asarray(x, dtype=float).tobytes())
        return func(x)

    return f, calls


def problem(rng: np.random.Generator, n: int, kind: str) -> Problem:
    centre = rng.uniform(-1.5, 1.5, n)
    scales = 10.0 ** rng.uniform(-1, 1, n)
    if kind == "bowl":
        return lambda x: float(np.sum(scales * (x - centre) ** 2))
    if kind == "plateau":  # steps: many exact ties
        return lambda x: float(np.sum(np.floor(4 * np.abs(x - centre))))
    if kind == "valley":
        return lambda x: float(sum(100 * (x[i + 1] - x[i] ** 2) ** 2 + (1 - x[i]) ** 2
                                   for i in range(n - 1)) + (x[0] - centre[0]) ** 2)
    if kind == "holes":  # inf and nan where x_0 > 0.5
        def f(x: np.ndarray) -> float:
            if x[0] > 0.8:
                return math.nan
            return math.inf if x[0] > 0.5 else float(np.sum((x - centre) ** 2))
        return f
    raise AssertionError(kind)


KINDS = ("bowl", "plateau", "valley", "holes")


@pytest.mark.parametrize("seed", range(24))
def test_nelder_mead_is_scipys(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 6)) if seed % 4 != 2 else int(rng.integers(2, 5))
    func = problem(rng, n, KINDS[seed % 4])
    bounds = [(float(lo), float(lo + w)) for lo, w in
              zip(rng.uniform(-2, 0, n), rng.uniform(0.5, 3, n), strict=True)]
    x0 = rng.uniform(-2.5, 2.5, n)  # also outside the box: clipped
    x0[rng.random(n) < 0.2] = 0.0  # the first simplex's 0.00025 step
    xatol, fatol = float(10.0 ** rng.uniform(-6, -2)), float(10.0 ** rng.uniform(-8, -3))
    maxiter = int(rng.integers(5, 300))
    opts: dict[str, object] = {"xatol": xatol, "fatol": fatol, "maxiter": maxiter}
    simplex = None
    if seed % 3 == 0:
        lo, hi = np.array(bounds).T
        simplex = np.vstack([np.clip(x0, lo, hi), rng.uniform(-2, 2, (n, n))])
    f_ours, ours = recorded(func)
    f_scipy, theirs = recorded(func)
    res = minimize_nelder_mead(f_ours, x0, bounds, xatol=xatol, fatol=fatol, maxiter=maxiter,
                               initial_simplex=simplex)
    with np.errstate(invalid="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", scipy.optimize.OptimizeWarning)  # x0 outside
        ref = scipy.optimize.minimize(
            f_scipy, x0, method="Nelder-Mead", bounds=bounds,
            options=opts | ({} if simplex is None else {"initial_simplex": simplex}))
    assert len(ours) == len(theirs) == res.nfev == ref.nfev
    assert ours == theirs
    assert res.x.tobytes() == ref.x.tobytes()
    assert res.fun == ref.fun or (math.isnan(res.fun) and math.isnan(ref.fun))
    assert res.nit == ref.nit


@pytest.mark.parametrize("seed", range(12))
def test_grid_is_scipys_brute(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    n = seed % 3 + 1
    func = problem(rng, n, KINDS[seed % 4 if seed % 4 != 2 or n > 1 else 0])
    ranges = []
    for lo, w, k in zip(rng.uniform(-2, 0, n), rng.uniform(0.5, 3, n),
                        rng.integers(2, 9, n), strict=True):
        ranges.append(slice(lo, lo + w + 1e-12, w / (k - 1)))  # as the tuner: hi included
    f_ours, ours = recorded(func)
    f_scipy, theirs = recorded(func)
    res = minimize_on_grid(f_ours, ranges)
    with np.errstate(invalid="ignore"):
        ref = np.atleast_1d(scipy.optimize.brute(f_scipy, ranges, finish=None))
    assert ours == theirs
    assert res.x.tobytes() == ref.tobytes()
    assert res.nfev == len(ours)


def test_grid_ties_go_to_the_first_point() -> None:
    res = minimize_on_grid(lambda x: 1.0, [slice(0.0, 1.01, 0.5), slice(2.0, 3.01, 0.5)])
    assert res.x.tolist() == [0.0, 2.0] and res.nfev == 9 and res.fun == 1.0


def test_nelder_mead_finds_a_bowls_clipped_minimum() -> None:
    # the minimum of (x - 3)^2 + (y + 0.25)^2 on [0, 1]^2 is at (1, 0)
    res = minimize_nelder_mead(lambda x: float((x[0] - 3) ** 2 + (x[1] + 0.25) ** 2),
                               [0.5, 0.5], [(0.0, 1.0), (0.0, 1.0)], xatol=1e-10,
                               fatol=1e-12, maxiter=500)
    assert res.x == pytest.approx([1.0, 0.0], abs=1e-8)


def test_nelder_mead_rejects_a_bad_box() -> None:
    with pytest.raises(ValueError, match=r"one \(lower, upper\) pair per coordinate"):
        minimize_nelder_mead(lambda x: 0.0, [0.0, 0.0], [(0.0, 1.0)], maxiter=10)
    with pytest.raises(ValueError, match="lower <= upper"):
        minimize_nelder_mead(lambda x: 0.0, [0.0], [(1.0, 0.0)], maxiter=10)
    with pytest.raises(ValueError, match=r"initial_simplex has shape \(2, 2\)"):
        minimize_nelder_mead(lambda x: 0.0, [0.0, 0.0], [(0.0, 1.0)] * 2, maxiter=10,
                             initial_simplex=np.zeros((2, 2)))
