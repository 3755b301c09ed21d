"""derive/rational.py: the fast exact helpers give SymPy's expressions, term for term."""

from __future__ import annotations

import sympy as sp

from sea_codegen import model as m
from sea_codegen.derive import rational as r
from sea_codegen.derive.laplace import F, U, X_l, X_m, plant_equations

x, y, z = sp.symbols("x y z")
a, b = sp.symbols("a b", positive=True)
FACTORS = [
    (x**2 - y**2) / (x + 2 * y), (x + y) * (x - 3 * z) / ((y - z) * (x**2 + 1)),
    -(2 * x + 4 * y) / (6 * z), a / (x - y) + b / (x + y), (y - x) / (a * b),
]


def test_cancel_product_is_sympy_cancel() -> None:
    for nums in (FACTORS[:2], FACTORS[1:4], FACTORS):
        for dens in ([], FACTORS[2:3], [FACTORS[0], FACTORS[4]]):
            want = sp.cancel(sp.Mul(*nums) / sp.Mul(*dens))
            assert sp.srepr(r.cancel_product(nums, dens)) == sp.srepr(want)


def test_cancel_sum_and_is_zero() -> None:
    for terms in (FACTORS[:2], FACTORS[2:], FACTORS):
        assert sp.srepr(r.cancel_sum(terms)) == sp.srepr(sp.cancel(sp.Add(*terms)))
        assert not r.is_zero(terms)
        assert r.is_zero([*terms, -sp.together(sp.Add(*terms))])
    # outside the integer ring: SymPy decides
    assert r.is_zero([sp.Rational(1, 2) * x, -x / 2])
    assert sp.srepr(r.cancel_sum([sp.sqrt(2) * x, x])) == sp.srepr(sp.cancel((1 + sp.sqrt(2)) * x))


def test_transfer_2x2_is_solve_then_cancel() -> None:
    tau = sp.Symbol("tau", positive=True)
    law = -(m.Lambda_P + m.Lambda_D * m.s / (tau * m.s + 1)) * (m.k_des * X_l + m.k * (X_m - X_l))
    eqs = [e.subs(U, law) for e in plant_equations()]
    sol = sp.solve(eqs, [X_m, F], dict=True)[0]
    tf = r.transfer_2x2(eqs, [X_m, F], [X_l], extra=-1 / m.s)
    assert sp.srepr(tf[F, X_l]) == sp.srepr(sp.cancel(-sol[F] / (m.s * X_l)))
    assert sp.srepr(r.transfer_2x2(eqs, [X_m, F], [X_l])[X_m, X_l]) == sp.srepr(
        sp.cancel(sol[X_m] / X_l))


def test_adjugate_ratios_is_the_inverse() -> None:
    M = sp.Matrix([[m.s + a / x, 1, 0], [y / a, m.s, -1], [0, b, m.s + 1 / b]])
    left, right = sp.Matrix([[1, x / a, 0]]), sp.Matrix([[0, 1], [1, 0], [y, 1 / b]])
    f = (x + y) / (m.s + a)
    (got,) = r.adjugate_ratios(M, left, right, [f])
    want = (f * left * M.inv() * right).applyfunc(sp.cancel)
    assert sp.srepr(got) == sp.srepr(want)
