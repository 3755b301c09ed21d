"""The SymPy → CasADi SX converter, tested on its own against SymPy's lambdify."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from sea_codegen import model as m
from sea_codegen.codegen.sx import matrix_to_sx, sx_symbols, to_sx
from sea_codegen.derive import seff
from sea_codegen.errors import ConversionError

X, Y, Z = sp.symbols("x y z", positive=True)


def _compare(expr: sp.Expr, syms: list[sp.Symbol], values: list[float]) -> tuple[float, float]:
    sx = sx_symbols(syms)
    f = ca.Function("f", [sx[s] for s in syms], [to_sx(expr, sx)])
    got = float(f(*values))
    want = float(sp.lambdify(syms, expr, "math")(*values))
    return got, want


@pytest.mark.parametrize(
    "expr",
    [
        X + Y * Z,
        X**3 - 2 * Y**-2 + sp.Rational(3, 7) * Z,
        sp.sqrt(X) / (1 + Y) ** sp.Rational(-1, 2),
        sp.sin(X) * sp.exp(-Y) + sp.Abs(Z - 2) + sp.log(X + Y),
        X ** sp.Rational(3, 2) + sp.pi * Y + sp.Float(0.125),
        (X - Y) ** 0 + 5,
    ],
)
def test_known_expressions(expr: sp.Expr) -> None:
    got, want = _compare(expr, [X, Y, Z], [1.3, 0.7, 2.9])
    assert got == pytest.approx(want, rel=1e-14)


def _expr_strategy() -> st.SearchStrategy[sp.Expr]:
    leaves = st.sampled_from([X, Y, Z, sp.Integer(2), sp.Rational(1, 3), sp.Float(1.5)])

    def extend(children: st.SearchStrategy[sp.Expr]) -> st.SearchStrategy[sp.Expr]:
        return st.one_of(
            st.tuples(children, children).map(lambda t: t[0] + t[1]),
            st.tuples(children, children).map(lambda t: t[0] * t[1]),
            st.tuples(children, st.integers(-3, 3)).map(lambda t: t[0] ** t[1]),
            children.map(lambda c: sp.sqrt(c * c + 1)),
            children.map(sp.cos),
        )

    return st.recursive(leaves, extend, max_leaves=12)


@settings(max_examples=150, deadline=None)
@given(_expr_strategy(), st.lists(st.floats(0.2, 3.0), min_size=3, max_size=3))
def test_random_expressions(expr: sp.Expr, values: list[float]) -> None:
    want_expr = sp.lambdify([X, Y, Z], expr, "math")
    try:
        want = float(want_expr(*values))
    except (ZeroDivisionError, OverflowError):
        return
    if not np.isfinite(want):
        return
    got, _ = _compare(expr, [X, Y, Z], values)
    assert got == pytest.approx(want, rel=1e-12, abs=1e-12)


def test_derived_gains_convert() -> None:
    gains = seff.derive_spring().gains
    syms = [*m.PARAM_SYMBOLS, m.k_des, m.P, m.D]
    sx = sx_symbols(syms)
    f = ca.Function("K", [sx[s] for s in syms], [matrix_to_sx(gains, sx)])
    vals = [1.793, 2.008, 0.445, 4.933, 3858.0, 7716.0, 4000.0, 60.0]
    got = np.array(f(*vals)).ravel()
    want = np.array(sp.lambdify(syms, list(gains), "numpy")(*vals), dtype=float)
    assert np.allclose(got, want, rtol=1e-14, atol=0)


def test_unsupported_and_missing() -> None:
    with pytest.raises(ConversionError, match="no CasADi symbol"):
        to_sx(X + Y, {X: ca.SX.sym("x")})
    with pytest.raises(ConversionError, match="cannot convert"):
        to_sx(sp.gamma(X), sx_symbols([X]))
    with pytest.raises(ConversionError, match="complex"):
        to_sx(sp.I * X, sx_symbols([X]))


@pytest.mark.parametrize("value", [-5.0, -0.5, 0.0, 0.7, 3.0, float("inf"), float("-inf")])
def test_min_max_limit(value: float) -> None:
    u, lim = sp.symbols("u lim", real=True)
    expr = sp.Max(-lim, sp.Min(u, lim), evaluate=False)
    sx = sx_symbols([u, lim])
    f = ca.Function("f", [sx[u], sx[lim]], [to_sx(expr, sx)])
    assert float(f(value, 1.5)) == min(max(value, -1.5), 1.5)
    cg = ca.CodeGenerator("lim", {"with_header": False})
    cg.add(f)
    assert "fmin" not in cg.dump() and "fmax" not in cg.dump()
