"""Independent numeric helpers for the tests (plain NumPy, equations typed from (1))."""

from __future__ import annotations

import numpy as np
import sympy as sp

from sea_codegen import model as m


def plant(point: dict[sp.Symbol, float]) -> dict[str, np.ndarray]:
    """(1) written out by hand: x = [xdot_m, x_m, xdot_l, x_l]."""
    Mm, Bm, Ml, Bl, k = (point[s] for s in m.PARAM_SYMBOLS)
    A = np.array(
        [
            [-Bm / Mm, -k / Mm, 0.0, k / Mm],
            [1.0, 0.0, 0.0, 0.0],
            [0.0, k / Ml, -Bl / Ml, -k / Ml],
            [0.0, 0.0, 1.0, 0.0],
        ]
    )
    B = np.array([[1.0 / Mm], [0.0], [0.0], [0.0]])
    Bf = np.array([[0.0], [0.0], [-1.0 / Ml], [0.0]])
    C = np.array([[0.0, 1.0, 0.0, 0.0], [0.0, k / Ml, -Bl / Ml, -k / Ml]])
    Df = np.array([[0.0], [-1.0 / Ml]])
    return {"A": A, "B": B, "B_f": Bf, "C": C, "D_f": Df}


def row(expr: sp.MatrixBase, point: dict[sp.Symbol, float]) -> np.ndarray:
    """Evaluate a row of expressions at a point (floats)."""
    return np.array(sp.Matrix(expr).subs(point).evalf(), dtype=float).ravel()


def rel(a: np.ndarray | complex, b: np.ndarray | complex) -> float:
    a, b = np.asarray(a), np.asarray(b)
    return float(np.max(np.abs(a - b) / np.maximum(np.abs(b), 1e-300)))


def freqs(rng: np.random.Generator, n: int = 8) -> np.ndarray:
    """Random s on the imaginary axis, 0.1 .. 3000 rad/s."""
    return 1j * np.exp(rng.uniform(np.log(0.1), np.log(3000.0), n))
