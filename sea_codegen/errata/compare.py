"""Comparing two SymPy expressions: symbolically and numerically at random points.

Used by :mod:`sea_codegen.errata.crosscheck` (printed vs derived) and by the tests.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import sympy as sp

from sea_codegen import model as m
from sea_codegen.derive.rational import is_zero

Sampler = Callable[[np.random.Generator], dict[sp.Symbol, float]]


def default_sampler(rng: np.random.Generator) -> dict[sp.Symbol, float]:
    """Random physical point: parameters around Table 1, tuning and Δ factors.

    Values are drawn log-uniformly over about a decade around the simulation preset, so that
    no term is accidentally negligible; ``s`` is drawn on the imaginary axis and off it.
    """

    def logu(lo: float, hi: float) -> float:
        return float(np.exp(rng.uniform(np.log(lo), np.log(hi))))

    k_val = logu(1e3, 1e4)
    point: dict[sp.Symbol, float] = {
        m.M_m: logu(0.5, 5.0),
        m.B_m: logu(0.5, 40.0),
        m.M_l: logu(0.1, 2.0),
        m.B_l: logu(0.5, 20.0),
        m.k: k_val,
        m.k_des: k_val * logu(0.2, 4.0),
        m.b_des: logu(0.5, 20.0),
        m.P: logu(1e2, 1e4),
        m.D: logu(1.0, 200.0),
        m.Lambda_P: logu(0.1, 5.0),
        m.Lambda_D: logu(1e-3, 5e-2),
        m.omega: logu(0.1, 3000.0),
    }
    for d in m.DELTA_SYMBOLS:
        point[d] = logu(0.7, 1.4)
    return point


def _as_matrix(expr: sp.Expr | sp.MatrixBase) -> sp.Matrix:
    if isinstance(expr, sp.MatrixBase):
        return sp.Matrix(expr)
    return sp.Matrix([[expr]])


def _evaluator(expr: sp.Expr | sp.MatrixBase
               ) -> Callable[[dict[sp.Symbol, float], complex], np.ndarray]:
    """``expr`` (any shape) lambdified once: a function of (point, s value) returning
    complex numbers (the same numbers as :func:`evaluate`: the same generated code)."""
    mat = _as_matrix(expr)
    free = sorted(mat.free_symbols, key=lambda x: x.name)
    fn = sp.lambdify(free, mat, modules="numpy")

    def at(point: dict[sp.Symbol, float], s_value: complex) -> np.ndarray:
        missing = [sym for sym in free if sym not in point and sym != m.s]
        if missing:
            raise KeyError(f"no value for symbol(s) {missing}")
        return np.asarray(fn(*[s_value if sym == m.s else point[sym] for sym in free]),
                          dtype=complex)

    return at


def evaluate(
    expr: sp.Expr | sp.MatrixBase, point: dict[sp.Symbol, float], s_value: complex
) -> np.ndarray:
    """Evaluate ``expr`` (any shape) at ``point`` and ``s = s_value`` as complex numbers."""
    return _evaluator(expr)(point, s_value)


def _difference_is_zero(x: sp.Expr, y: sp.Expr) -> bool:
    """``cancel(together(x - y)) == 0``, decided exactly in a polynomial ring where the
    entries are rational functions of symbols with integer coefficients
    (:func:`sea_codegen.derive.rational.is_zero`), by SymPy otherwise."""
    if not (isinstance(x, sp.Expr) and isinstance(y, sp.Expr)) or x.has(sp.I) or y.has(sp.I):
        return bool(sp.cancel(sp.together(x - y)) == 0)
    return is_zero([x, -y])


@dataclass(frozen=True)
class Difference:
    """Outcome of comparing two expressions.

    Attributes
    ----------
    symbolic_equal : bool
        ``cancel(a - b) == 0`` entrywise.
    max_rel_error : float
        Largest relative difference over the random points (entrywise,
        ``|a - b| / max(|a|, |b|, tiny)``).
    points : int
        Number of random points evaluated.
    """

    symbolic_equal: bool
    max_rel_error: float
    points: int

    @property
    def equal(self) -> bool:
        """Both checks agree that the expressions are the same (rel. error < 1e-9)."""
        return self.symbolic_equal and self.max_rel_error < 1e-9


def symbolic_difference(
    a: sp.Expr | sp.MatrixBase, b: sp.Expr | sp.MatrixBase
) -> sp.Matrix:
    """Entrywise ``cancel(a - b)`` (shapes must agree)."""
    A, B = _as_matrix(a), _as_matrix(b)
    if A.shape != B.shape:
        raise ValueError(f"shapes differ: {A.shape} vs {B.shape}")
    return sp.Matrix(
        A.rows, A.cols, [sp.cancel(sp.together(x - y)) for x, y in zip(A, B, strict=True)]
    )


def compare(
    a: sp.Expr | sp.MatrixBase,
    b: sp.Expr | sp.MatrixBase,
    n_points: int = 20,
    seed: int = 0,
    sampler: Sampler = default_sampler,
    s_values: Sequence[complex] | None = None,
) -> Difference:
    """Compare ``a`` and ``b`` symbolically and at ``n_points`` random points.

    ``s`` (if present) takes a value per point: alternately on the imaginary axis
    (``j ω`` with random ω) and at a random complex point.
    """
    A, B = _as_matrix(a), _as_matrix(b)
    if A.shape != B.shape:
        return Difference(False, float("inf"), 0)
    sym_equal = all(_difference_is_zero(x, y) for x, y in zip(A, B, strict=True))
    rng = np.random.default_rng(seed)
    worst = 0.0
    others = sorted((A.free_symbols | B.free_symbols) - {m.s}, key=lambda x: x.name)
    fa, fb = _evaluator(A), _evaluator(B)
    for i in range(n_points):
        point = sampler(rng)
        for sym in others:  # symbols the sampler does not know (e.g. Kalman gains L_ij)
            if sym not in point:
                point[sym] = float(rng.normal(0.0, 10.0))
        if s_values is not None:
            s_val = s_values[i % len(s_values)]
        elif i % 2 == 0:
            s_val = 1j * point[m.omega]
        else:
            s_val = complex(rng.normal(0, 100), rng.normal(0, 300))
        va, vb = fa(point, s_val), fb(point, s_val)
        scale = np.maximum(np.maximum(np.abs(va), np.abs(vb)), 1e-300)
        worst = max(worst, float(np.max(np.abs(va - vb) / scale)))
    return Difference(sym_equal, worst, n_points)
