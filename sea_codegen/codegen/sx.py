"""Convert SymPy expressions to CasADi SX, so that CasADi's C generator emits the formulas
derived by SymPy (one source of truth: nothing is retyped for code generation).

Supported nodes: symbols, integers, rationals, floats, ``+``, ``*``, powers (integer
exponents become products via ``constpow``; ``1/2`` becomes ``sqrt``), ``Min``/``Max``
(as CasADi ``if_else``, which generates plain comparisons, not a libm call) and the
elementary functions listed in :data:`FUNCTIONS`. Anything else raises :class:`ConversionError`
naming the node, rather than generating wrong code.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import casadi as ca
import sympy as sp

from sea_codegen.errors import ConversionError

FUNCTIONS: Mapping[type, Callable[[Any], Any]] = {
    sp.sin: ca.sin,
    sp.cos: ca.cos,
    sp.tan: ca.tan,
    sp.exp: ca.exp,
    sp.log: ca.log,
    sp.Abs: ca.fabs,
    sp.tanh: ca.tanh,
    sp.atan: ca.atan,
}
"""SymPy function classes and the CasADi function each maps to."""


def to_sx(expr: sp.Basic, symbols: Mapping[sp.Symbol, ca.SX]) -> ca.SX:
    """Convert a scalar SymPy expression to CasADi SX.

    Parameters
    ----------
    expr : sympy.Basic
        The expression.
    symbols : mapping
        The SX (scalar) to use for each SymPy symbol of ``expr``.

    Raises
    ------
    ConversionError
        If ``expr`` holds a symbol missing from ``symbols`` or an unsupported node.
    """
    cache: dict[sp.Basic, ca.SX] = {}

    def conv(e: sp.Basic) -> ca.SX:
        if e in cache:
            return cache[e]
        out = _convert_node(e, conv, symbols)
        cache[e] = out
        return out

    return conv(sp.sympify(expr))


def _convert_node(
    e: sp.Basic, conv: Callable[[sp.Basic], ca.SX], symbols: Mapping[sp.Symbol, ca.SX]
) -> ca.SX:
    if isinstance(e, sp.Symbol):
        if e not in symbols:
            raise ConversionError(f"no CasADi symbol given for {e}")
        return symbols[e]
    if e.is_number and e.is_real is False:
        raise ConversionError(f"complex constant {e} cannot be converted")
    if isinstance(e, sp.Integer):
        return ca.SX(int(e))
    if isinstance(e, sp.Rational):
        return ca.SX(int(e.p)) / ca.SX(int(e.q))
    if isinstance(e, sp.Float) or e.is_Number:
        return ca.SX(float(e))
    if e in (sp.pi, sp.E):
        return ca.SX(float(e))
    if isinstance(e, sp.Add):
        args = [conv(a) for a in e.args]
        acc = args[0]
        for a in args[1:]:
            acc = acc + a
        return acc
    if isinstance(e, sp.Mul):
        args = [conv(a) for a in e.args]
        acc = args[0]
        for a in args[1:]:
            acc = acc * a
        return acc
    if isinstance(e, sp.Pow):
        base, exp = e.args
        b = conv(base)
        if exp.is_Integer:
            n = int(exp)
            if n == 0:
                return ca.SX(1)
            if n > 0:
                return ca.constpow(b, n) if n > 1 else b
            return 1 / (ca.constpow(b, -n) if n < -1 else b)
        if exp == sp.Rational(1, 2):
            return ca.sqrt(b)
        if exp == sp.Rational(-1, 2):
            return 1 / ca.sqrt(b)
        return ca.power(b, conv(exp))
    if isinstance(e, (sp.Min, sp.Max)):
        # if_else without short-circuit: plain float arithmetic, no fmin/fmax (double) call
        args = [conv(a) for a in e.args]
        acc = args[0]
        for a in args[1:]:
            pick_a = acc < a if isinstance(e, sp.Min) else acc > a
            acc = ca.if_else(pick_a, acc, a)
        return acc
    fn = FUNCTIONS.get(type(e))
    if fn is not None:
        return fn(conv(e.args[0]))
    raise ConversionError(f"cannot convert {type(e).__name__} node {e} to CasADi")


def matrix_to_sx(mat: sp.MatrixBase, symbols: Mapping[sp.Symbol, ca.SX]) -> ca.SX:
    """Convert a SymPy matrix entrywise to a dense CasADi SX matrix of the same shape."""
    out = ca.SX.zeros(mat.rows, mat.cols)
    for i in range(mat.rows):
        for j in range(mat.cols):
            out[i, j] = to_sx(mat[i, j], symbols)
    return out


def sx_symbols(symbols: list[sp.Symbol]) -> dict[sp.Symbol, ca.SX]:
    """Fresh scalar SX symbols with the same names as the SymPy ones."""
    return {s: ca.SX.sym(s.name) for s in symbols}
