"""Fast exact rational-function arithmetic for the derivations (same results as SymPy's).

:func:`sympy.cancel` of a product of large rational functions expands the product as an
expression and then takes one multivariate gcd of the expanded numerator and denominator:
seconds for the noise transfer functions. :func:`cancel_product` takes the factors apart
instead: each factor's numerator and denominator become polynomials of one ring (sparse,
over the integers), every numerator factor is cancelled against every denominator factor
(small gcds), and the products are formed at the end. In a unique factorisation domain,
pairwise coprime factors have coprime products, so the result is fully reduced; it is
normalised as :meth:`sympy.polys.rings.PolyElement.cancel` does (the denominator's leading
coefficient positive in the same ring), hence *equal, term for term*, to
``sympy.cancel(prod(nums) / prod(dens))``. Anything outside that case (coefficients not
integers, generators that are not symbols) falls back to :func:`sympy.cancel`.

:func:`cancel_sum` and :func:`is_zero` do the same for sums (over the lcm of the
denominators); :func:`transfer_2x2` solves the 2x2 Laplace-domain plant (1) under a law in
that ring (what :func:`sympy.solve` + :func:`sympy.cancel` give), :func:`adjugate_ratios`
forms :math:`\\mathrm{left}\\,M^{-1}\\,\\mathrm{right}` by fraction-free cofactors;
:func:`cramer` is the expression-level fallback. ``tests/test_rational.py`` checks each
against SymPy, expression for expression.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import reduce
from typing import Any

import sympy as sp
from sympy.polys.rings import PolyElement, sring


def _fallback(nums: Sequence[sp.Expr], dens: Sequence[sp.Expr]) -> sp.Expr:
    return sp.cancel(sp.Mul(*nums) / sp.Mul(*dens))


def cancel_product(nums: Sequence[sp.Expr], dens: Sequence[sp.Expr] = ()) -> sp.Expr:
    """``sympy.cancel(prod(nums) / prod(dens))``, computed factor by factor.

    Parameters
    ----------
    nums, dens : sequence of sympy.Expr
        Rational functions (any form: expanded or not) multiplied, and divided by.

    Returns
    -------
    sympy.Expr
        :math:`P/Q` expanded, :math:`\\gcd(P, Q) = 1`, the leading coefficient of Q
        positive: the expression :func:`sympy.cancel` returns.

    Raises
    ------
    ZeroDivisionError
        If a denominator factor is zero.
    """
    parts = [sp.sympify(f).as_numer_denom() for f in nums]
    parts += [tuple(reversed(sp.sympify(f).as_numer_denom())) for f in dens]
    flat = [x for nd in parts for x in nd]
    try:
        ring, polys = sring(flat)
    except sp.PolynomialError:
        return _fallback(nums, dens)
    if ring.domain != sp.ZZ or not all(isinstance(g, sp.Symbol) for g in ring.symbols):
        return _fallback(nums, dens)
    return _cancel_factors(ring, list(polys[0::2]), list(polys[1::2]))


def _cancel_factors(ring: Any, top: list[PolyElement], bottom: list[PolyElement]) -> sp.Expr:
    """prod(top) / prod(bottom) of one integer polynomial ring, reduced pairwise and
    normalised as :meth:`sympy.polys.rings.PolyElement.cancel`, as an expression."""
    if any(not q for q in bottom):
        raise ZeroDivisionError("cancel_product: a denominator is zero")
    if any(not p for p in top):
        return sp.Integer(0)
    for i in range(len(top)):
        for j in range(len(bottom)):
            if bottom[j] == ring.one or top[i] == ring.one:
                continue
            g, a, b = top[i].cofactors(bottom[j])
            if g != ring.one:
                top[i], bottom[j] = a, b
    P = reduce(lambda a, b: a * b, top, ring.one)
    Q = reduce(lambda a, b: a * b, bottom, ring.one)
    if Q.canonical_unit() == -ring.domain.one:
        P, Q = -P, -Q
    return P.as_expr() / Q.as_expr()


def transfer_2x2(eqs: Sequence[sp.Expr], unknowns: Sequence[sp.Symbol],
                 inputs: Sequence[sp.Symbol], extra: sp.Expr = sp.S.One
                 ) -> dict[tuple[sp.Symbol, sp.Symbol], sp.Expr]:
    """The cancelled transfer functions ``extra * d unknown / d input`` of the 2x2 linear
    system ``eqs = 0`` (linear in ``unknowns`` and ``inputs``): ``sympy.cancel`` of the
    Cramer solution, term for term.

    The coefficients are taken apart into numerators and denominators of one integer
    polynomial ring; the determinants are formed there over the product of the entry
    denominators (kept as a list of factors), and the ratio is cancelled factor by factor
    (:func:`cancel_product`). Falls back to :func:`cramer` + :func:`cancel_product` where
    the ring does not apply.
    """
    A = sp.Matrix(eqs).jacobian(sp.Matrix(unknowns))
    Bm = -sp.Matrix(eqs).jacobian(sp.Matrix(inputs))
    zero = dict.fromkeys([*unknowns, *inputs], sp.Integer(0))
    if A.shape != (2, 2) or any(a.has(*unknowns, *inputs) for a in [*A, *Bm]) or any(
            sp.expand(sp.sympify(e).xreplace(zero)) != 0 for e in eqs):
        raise ValueError("transfer_2x2: not a 2x2 system linear in the unknowns and inputs")
    entries = [*A, *Bm, extra]
    fr = _ring_fractions(entries)
    if fr is None:
        num, det = cramer(eqs, unknowns, inputs)
        return {key: cancel_product([extra, n], [det]) for key, n in num.items()}
    ring, tops, bottoms = fr
    frac = list(zip(tops, bottoms, strict=True))
    a = [frac[0:2], frac[2:4]]  # A row by row
    cols = len(inputs)
    b = [frac[4 + r * cols:4 + (r + 1) * cols] for r in range(2)]
    e_top, e_bottom = frac[-1]

    def det2(m: list[list[tuple[PolyElement, PolyElement]]]
             ) -> tuple[PolyElement, list[PolyElement]]:
        (p00, q00), (p01, q01) = m[0]
        (p10, q10), (p11, q11) = m[1]
        return p00 * p11 * q01 * q10 - p01 * p10 * q00 * q11, [q00, q01, q10, q11]

    d_num, d_dens = det2(a)
    if not d_num:
        raise ValueError("transfer_2x2: the system is singular")
    out = {}
    for i, x in enumerate(unknowns):
        for j, u in enumerate(inputs):
            m_ = [[b[r][j] if c == i else a[r][c] for c in range(2)] for r in range(2)]
            n_num, n_dens = det2(m_)
            out[x, u] = _cancel_factors(ring, [e_top, n_num, *d_dens],
                                        [e_bottom, *n_dens, d_num])
    return out


def _ring_fractions(terms: Sequence[sp.Expr]
                    ) -> tuple[Any, list[PolyElement], list[PolyElement]] | None:
    """(ring, numerators, denominators) of ``terms`` in one integer polynomial ring of
    symbols, or None where that does not hold (then the callers use SymPy)."""
    parts = [sp.sympify(f).as_numer_denom() for f in terms]
    try:
        ring, polys = sring([x for nd in parts for x in nd])
    except sp.PolynomialError:
        return None
    if ring.domain != sp.ZZ or not all(isinstance(g, sp.Symbol) for g in ring.symbols):
        return None
    return ring, list(polys[0::2]), list(polys[1::2])


def cancel_sum(terms: Sequence[sp.Expr]) -> sp.Expr:
    """``sympy.cancel(sum(terms))`` of rational functions, summed in one integer
    polynomial ring over the least common multiple of the denominators (then one gcd)."""
    fr = _ring_fractions(terms)
    if fr is None:
        return sp.cancel(sp.Add(*terms))
    ring, top, bottom = fr
    Q = reduce(lambda a, b: a.lcm(b), bottom, ring.one)
    P = ring.zero
    for p, q in zip(top, bottom, strict=True):
        P += p * Q.exquo(q)
    if not P:
        return sp.Integer(0)
    P, Q = P.cancel(Q)
    return P.as_expr() / Q.as_expr()


def is_zero(terms: Sequence[sp.Expr]) -> bool:
    """Whether the rational functions ``terms`` sum to zero identically (exact: the
    numerator over the product of the denominators, expanded in a polynomial ring)."""
    fr = _ring_fractions(terms)
    if fr is None:
        return bool(sp.cancel(sp.Add(*terms)) == 0)
    ring, top, bottom = fr
    Q = reduce(lambda a, b: a.lcm(b), bottom, ring.one)
    P = ring.zero
    for p, q in zip(top, bottom, strict=True):
        P += p * Q.exquo(q)
    return not P


def _det(A: sp.Matrix) -> sp.Expr:
    """Determinant by cofactors along the first row, the products left unexpanded (no
    simplification in between, unlike ``Matrix.det``: the callers cancel once)."""
    if A.rows == 1:
        return A[0, 0]
    return sp.Add(*[(-1) ** j * A[0, j] * _det(A.minor_submatrix(0, j))
                    for j in range(A.cols) if A[0, j] != 0])


def cramer(eqs: Sequence[sp.Expr], unknowns: Sequence[sp.Symbol],
           inputs: Sequence[sp.Symbol]) -> tuple[dict[tuple[sp.Symbol, sp.Symbol], sp.Expr],
                                                 sp.Expr]:
    """Solve the small square linear system ``eqs = 0`` for ``unknowns`` by Cramer's rule,
    as transfer functions from ``inputs`` (the right-hand side must be linear in them).

    Returns
    -------
    (numerators, det)
        :math:`\\partial\\,\\mathrm{unknown} / \\partial\\,\\mathrm{input}` =
        ``numerators[unknown, input] / det``: ``det`` the determinant of the coefficient
        matrix ``A``, each numerator that of ``A`` with the unknown's column replaced by
        the input's column of the right-hand side (both unexpanded). The callers cancel
        the ratio (:func:`cancel_product`): what :func:`sympy.solve` gives, up to the form.

    Raises
    ------
    ValueError
        If the system is not linear in the unknowns and inputs, or singular.
    """
    A = sp.Matrix(eqs).jacobian(sp.Matrix(unknowns))
    Bm = -sp.Matrix(eqs).jacobian(sp.Matrix(inputs))
    zero = dict.fromkeys([*unknowns, *inputs], sp.Integer(0))
    if any(a.has(*unknowns, *inputs) for a in [*A, *Bm]) or any(
            sp.expand(sp.sympify(e).xreplace(zero)) != 0 for e in eqs):
        raise ValueError("cramer: the system is not linear in the unknowns and inputs")
    det = _det(A)
    if sp.expand(det) == 0:
        raise ValueError("cramer: the system is singular")
    out = {}
    for i, x in enumerate(unknowns):
        for j, u in enumerate(inputs):
            Ai = A.copy()
            Ai[:, i] = Bm[:, j]
            out[x, u] = _det(Ai)
    return out, det


def adjugate_ratios(M: sp.Matrix, left: sp.Matrix, right: sp.Matrix,
                    factors: Sequence[sp.Expr]) -> list[sp.Matrix]:
    """``[cancel(f * left M^-1 right) for f in factors]`` (entrywise, each a matrix of
    ``left.rows x right.cols``) for a square ``M`` of rational functions, term for term
    :func:`sympy.cancel`'s form.

    Everything happens in one integer polynomial ring: ``M``, ``left`` and ``right`` are
    scaled to polynomial matrices by the lcm of their entries' denominators (``c_M``,
    ``c_L``, ``c_R``), so that :math:`\\mathrm{left}\\,M^{-1}\\,\\mathrm{right} =
    c_M\\,\\mathrm{left}'\\,\\mathrm{adj}(M')\\,\\mathrm{right}' /
    (c_L c_R \\det M')`; the determinant and the cofactors of ``M'`` are computed
    fraction-free there, and each ratio is cancelled factor by factor
    (:func:`cancel_product`). Far faster than expanding ``M.adjugate()`` as expressions.
    """
    from sympy.polys.matrices import DomainMatrix

    n = M.rows
    fr = _ring_fractions([*M, *left, *right, *factors])
    if fr is None:
        inv = M.inv()
        return [(f * left * inv * right).applyfunc(sp.cancel) for f in factors]
    ring, tops, bottoms = fr
    def scaled(lo: int, count: int) -> tuple[list[PolyElement], PolyElement]:
        c: PolyElement = reduce(lambda a, b: a.lcm(b), bottoms[lo:lo + count], ring.one)
        return [tops[k] * c.exquo(bottoms[k]) for k in range(lo, lo + count)], c

    Mp, c_M = scaled(0, n * n)
    Lp, c_L = scaled(n * n, left.rows * n)
    Rp, c_R = scaled(n * n + left.rows * n, n * right.cols)
    dom = ring.to_domain()
    Mr = [Mp[i * n:(i + 1) * n] for i in range(n)]

    def cofactor(i: int, j: int) -> PolyElement:
        sub = [[Mr[a][b] for b in range(n) if b != j] for a in range(n) if a != i]
        minor: PolyElement = DomainMatrix(sub, (n - 1, n - 1), dom).det()
        return minor if (i + j) % 2 == 0 else -minor

    adj = [[cofactor(j, i) for j in range(n)] for i in range(n)]  # adj[i][j] = C_ji
    det: PolyElement = DomainMatrix(Mr, (n, n), dom).det()
    if not det:
        raise ZeroDivisionError("adjugate_ratios: M is singular")
    form = [[sum((Lp[r * n + i] * adj[i][j] * Rp[j * right.cols + c]
                  for i in range(n) for j in range(n)), ring.zero)
             for c in range(right.cols)] for r in range(left.rows)]
    base = n * n + left.rows * n + n * right.cols
    out = []
    for k in range(len(factors)):
        p_f, q_f = tops[base + k], bottoms[base + k]
        out.append(sp.Matrix(left.rows, right.cols, [
            _cancel_factors(ring, [p_f, c_M, form[r][c]], [q_f, c_L, c_R, det])
            for r in range(left.rows) for c in range(right.cols)]))
    return out
