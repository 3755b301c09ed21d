"""Sec. 5 (model errors): derived identities, checked symbolically and numerically,
and the verdict on every printed equation (:mod:`sea_codegen.derive.paper`)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
import sympy as sp

from sea_codegen import model as m
from sea_codegen.derive import modelerr as me
from sea_codegen.derive import paper, seff
from sea_codegen.errata import sec5
from sea_codegen.errata.compare import compare

TOL = 1e-9
ONES = {d: 1 for d in m.DELTA_SYMBOLS}
SYMS = sec5._ALL_SYMBOLS


# ---------------------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------------------


def _draws(seed: int, n: int) -> dict[sp.Symbol, np.ndarray]:
    return me.sample_draws(np.random.default_rng(seed), n)


def _point(draws: dict[sp.Symbol, np.ndarray], i: int) -> dict[sp.Symbol, float]:
    return {x: float(draws[x][i]) for x in SYMS}


def _num(expr: sp.Expr, point: dict[sp.Symbol, float]) -> complex:
    return complex(sp.N(expr.subs(point), 30))


def _rel(a: complex, b: complex) -> float:
    return abs(a - b) / max(abs(a), abs(b), 1e-300)


@pytest.fixture(scope="module")
def spring_gains() -> sp.Matrix:
    return seff.derive_spring().gains


def _numeric_closed_loop(point: dict[sp.Symbol, float], gains: sp.Matrix) -> tuple[Any, Any]:
    """A_cl, B_cl built numerically: the *unperturbed* symbolic gains evaluated at the
    Δ-scaled parameter values, applied to the numeric true plant (independent of the
    symbolic substitution done in modelerr)."""
    scaled = dict(point)
    for p, d in zip(m.PARAM_SYMBOLS, m.DELTA_SYMBOLS, strict=True):
        scaled[p] = point[p] * point[d]
    K = np.array([float(g.subs(scaled)) for g in gains])
    plant = m.plant_model()
    A = np.array(plant.A.subs(point), dtype=float)
    B = np.array(plant.B.subs(point), dtype=float)
    B_f = np.array(plant.B_f.subs(point), dtype=float)
    return A - B @ K[None, :4], B_f - B * K[4]


# ---------------------------------------------------------------------------------------
# gains and impedance
# ---------------------------------------------------------------------------------------


def test_perturbed_gains_reduce_to_spring_gains(spring_gains: sp.Matrix) -> None:
    g = me.perturbed_gains()
    assert g.shape == (1, 5)
    assert all(sp.cancel(a - b) == 0 for a, b in zip(g.subs(ONES), spring_gains, strict=True))
    # and with errors they really differ (e.g. K_f uses Δ_Mm M_m / (Δ_Ml M_l))
    assert sp.cancel(g[4] - spring_gains[4]) != 0
    rng = np.random.default_rng(1)
    for _ in range(5):
        pt = _point(_draws(int(rng.integers(1 << 30)), 1), 0)
        scaled = {p: pt[p] * pt[d] for p, d in zip(m.PARAM_SYMBOLS, m.DELTA_SYMBOLS, strict=True)}
        for a, b in zip(g, spring_gains, strict=True):
            assert _rel(_num(a, pt), _num(b, {**pt, **scaled})) < TOL


def test_impedance_reduces_to_target_without_errors() -> None:
    I0 = me.impedance_with_errors().subs(ONES)
    target = m.M_l * m.s + m.B_l + m.k_des / m.s
    d = compare(I0, target, n_points=10)
    assert d.equal
    # with errors, the rendered impedance is not the target
    assert sp.cancel(me.impedance_with_errors() - target) != 0


def test_impedance_parts_recompose() -> None:
    N, D = me.impedance_parts()
    recomposed = m.B_l + m.M_l * m.s + N / D
    assert compare(recomposed, me.impedance_with_errors(), n_points=10).equal
    dp, np_ = sp.Poly(D, m.s), sp.Poly(N, m.s)
    assert dp.degree() == 3 and np_.degree() <= 2
    assert sp.expand(dp.LC() - m.Delta_k * m.Delta_Ml * m.M_l * m.M_m) == 0
    assert D.subs(m.s, 0) == 0


def test_impedance_matches_closed_loop_transfer_function(spring_gains: sp.Matrix) -> None:
    """I_Δ(s) = -1/W_cl,3(s) with W_cl = (sI - A_cl)^-1 B_cl built numerically."""
    fn = sp.lambdify([*SYMS, m.s], me.impedance_with_errors(), "numpy")
    draws = _draws(2, 6)
    for i in range(6):
        pt = _point(draws, i)
        A_cl, B_cl = _numeric_closed_loop(pt, spring_gains)
        for s_val in (3j, 70j, 1.5 + 400j, -20 + 5j):
            W = np.linalg.solve(s_val * np.eye(4) - A_cl, B_cl)[:, 0]
            ref = -1.0 / W[2]
            assert _rel(fn(*pt.values(), s_val), ref) < 1e-8


def test_printed_N_Delta_D_Delta_match() -> None:
    N, D = me.impedance_parts()
    assert compare(N, paper.N_Delta(), n_points=10).equal
    assert compare(D, paper.D_Delta(), n_points=10).equal
    assert compare(me.impedance_with_errors(), paper.I_Delta(), n_points=10).equal


def test_printed_D_Delta_without_ocr_fix_differs() -> None:
    """Literal OCR reading 's^3 + Δk ΔMl Ml Mm' is not the derived D_Δ (fix is needed)."""
    lead = m.Delta_k * m.Delta_Ml * m.M_l * m.M_m
    literal = paper.D_Delta() - m.s**3 * lead + m.s**3 + lead
    assert not compare(literal, me.impedance_parts()[1], n_points=4).equal


# ---------------------------------------------------------------------------------------
# (21) stability of the impedance
# ---------------------------------------------------------------------------------------


def test_condition_21_matches_printed_and_roots() -> None:
    st = me.stability_condition_21()
    assert compare(st.P_min, paper.bound_21(), n_points=10).equal
    assert sp.expand(st.damping - (m.D + m.B_m)) == 0
    fn = sp.lambdify(SYMS, [st.a, st.b, st.c, st.P_min, st.damping], "numpy")
    draws = _draws(3, 400)
    draws[m.D] = np.random.default_rng(3).uniform(-30, 100, 400)  # allow D + B_m < 0
    a, b, c, pmin, damp = (np.broadcast_to(v, (400,)) for v in fn(*sec5._args(draws)))
    predicted = (draws[m.P] > pmin) & (damp > 0)
    actual = np.array([np.max(np.roots([a[i], b[i], c[i]]).real) < 0 for i in range(400)])
    assert predicted.any() and (~predicted).any()
    assert np.array_equal(predicted, actual)


# ---------------------------------------------------------------------------------------
# Real part of I_Δ(jω)
# ---------------------------------------------------------------------------------------


def test_real_part_formula_symbolic() -> None:
    c = me.real_part_coefficients()
    n, d = sp.fraction(me.impedance_with_errors())
    w = m.omega
    nj, dj = sp.expand(n.subs(m.s, sp.I * w)), sp.expand(d.subs(m.s, sp.I * w))
    ndc = sp.expand(nj * sp.conjugate(dj))
    re_num = sp.expand((ndc + sp.conjugate(ndc)) / 2)
    absd = sp.expand(dj * sp.conjugate(dj))
    x = w**2
    f_num = c["A_n"] * x**2 + c["B_n"] * x + c["C_n"]
    f_den = (c["A_d"] * x - c["B_d"]) ** 2 + c["C_d"] * x
    assert sp.expand(re_num * f_den - f_num * absd) == 0


def test_real_part_formula_numeric() -> None:
    c = me.real_part_coefficients()
    x = m.omega**2
    formula = (c["A_n"] * x**2 + c["B_n"] * x + c["C_n"]) / (
        (c["A_d"] * x - c["B_d"]) ** 2 + c["C_d"] * x
    )
    f_re = sp.lambdify([*SYMS, m.omega], formula, "numpy")
    f_I = sp.lambdify([*SYMS, m.s], me.impedance_with_errors(), "numpy")
    grid = np.logspace(-1, 4, 200)
    draws = _draws(4, 10)
    for i in range(10):
        args = list(_point(draws, i).values())
        ref = np.real(f_I(*args, 1j * grid))
        val = f_re(*args, grid)
        assert np.max(np.abs(val - ref) / np.maximum(np.abs(ref), 1e-12)) < 1e-8


def test_real_part_includes_B_l() -> None:
    """At Δ = 1, Re{I} = B_l exactly (so the formula is the full real part)."""
    c = {k: v.subs(ONES) for k, v in me.real_part_coefficients().items()}
    x = m.omega**2
    re0 = (c["A_n"] * x**2 + c["B_n"] * x + c["C_n"]) / (
        (c["A_d"] * x - c["B_d"]) ** 2 + c["C_d"] * x
    )
    assert sp.cancel(re0 - m.B_l) == 0


@pytest.mark.parametrize("name", me.NAMES_RE)
def test_printed_real_part_coefficients_match(name: str) -> None:
    printed = getattr(paper, name)()
    assert compare(me.real_part_coefficients()[name], printed, n_points=10).equal


# ---------------------------------------------------------------------------------------
# (22): stationary point, P_ω
# ---------------------------------------------------------------------------------------


def _numerator_samples(args: list[float], xs: np.ndarray) -> np.ndarray:
    """N(x), x = ω², from the complex I_Δ(jω) times the printed-form denominator."""
    c = me.real_part_coefficients()
    f_I = sp.lambdify([*SYMS, m.s], me.impedance_with_errors(), "numpy")
    f_d = sp.lambdify(
        [*SYMS, m.omega], (c["A_d"] * m.omega**2 - c["B_d"]) ** 2 + c["C_d"] * m.omega**2, "numpy"
    )
    w = np.sqrt(xs)
    return np.real(f_I(*args, 1j * w)) * f_d(*args, w)


def test_stationary_point_numeric() -> None:
    """ω_m² is the vertex of the numerically sampled N(ω²); N_min its value."""
    st = me.stationary_point()
    fn = sp.lambdify(SYMS, [st["omega_m2"], st["N_min"], st["P_omega"]], "numpy")
    draws = _draws(5, 40)
    checked = 0
    for i in range(40):
        pt = _point(draws, i)
        args = list(pt.values())
        wm2, nmin, pw = (float(v) for v in fn(*args))
        if wm2 <= 0:
            assert pt[m.P] <= pw * (1 + 1e-12) + 1e-9
            continue
        assert pt[m.P] > pw
        xs = wm2 * np.array([0.5, 1.0, 1.5])
        n_vals = _numerator_samples(args, xs)
        quad = np.polyfit(xs, n_vals, 2)
        assert _rel(-quad[1] / (2 * quad[0]), wm2) < 1e-6
        assert _rel(n_vals[1], nmin) < 1e-6
        checked += 1
    assert checked >= 5


def test_N_min_is_affine_in_P() -> None:
    st = me.stationary_point()
    assert sp.Poly(st["N_min"], m.P).degree() == 1
    assert sp.expand(sp.diff(st["N_min"], m.P) - st["dN_min_dP"]) == 0


def test_printed_omega_m_differs_by_three_signs() -> None:
    """Printed (22) ω_m² ≠ -B_n/(2A_n); it equals it after reversing the signs of the P term,
    the M_lM_m(B_m(..) - D(..))(k_des - Δk k) term and the B_lΔkΔMlM_l(D+B_m)² term."""
    derived = me.stationary_point()["omega_m2"]
    assert not compare(derived, paper.omega_m_squared(), n_points=6).equal
    assert not compare(-derived, paper.omega_m_squared(), n_points=6).equal
    s_ = sp.symbols("sigma1:4")
    from sea_codegen.model import (
        B_l,
        B_m,
        D,
        Delta_Bl,
        Delta_Bm,
        Delta_k,
        Delta_Ml,
        Delta_Mm,
        M_l,
        M_m,
        P,
        k,
        k_des,
    )

    kd = k_des - Delta_k * k
    X = B_m * (Delta_Mm - Delta_Bm * Delta_Ml) - D * (Delta_Ml - Delta_Mm)
    signed = (
        s_[0] * 2 * B_l * Delta_k * Delta_Ml * P * M_l * M_m
        - B_l
        * M_m
        * (Delta_Mm * M_m * kd * (1 + Delta_Bl - 2 * Delta_k) - 2 * Delta_k * Delta_Ml * M_l * k)
        + s_[1] * M_l * M_m * X * kd
        + s_[2] * B_l * Delta_k * Delta_Ml * M_l * (D + B_m) ** 2
    ) / (2 * Delta_k * Delta_Ml * B_l * M_l * M_m**2)
    printed_signs = {s_[0]: -1, s_[1]: 1, s_[2]: 1}
    assert sp.cancel(signed.subs(printed_signs) - paper.omega_m_squared()) == 0
    corrected = {s_[0]: 1, s_[1]: -1, s_[2]: -1}
    assert compare(signed.subs(corrected), derived, n_points=6).equal


def test_printed_P_omega_matches() -> None:
    assert compare(me.stationary_point()["P_omega"], paper.P_omega_bound(), n_points=10).equal


# ---------------------------------------------------------------------------------------
# (23) and f(u)
# ---------------------------------------------------------------------------------------


def test_eq23_reading_and_f_of_u() -> None:
    """With interpretation 5, 4B_lM_m²N(ω_m²) - printed is 2M_mM_l(D+B_m) f(u), f affine."""
    f = sec5.eq23_f_of_u()
    fp = sp.Poly(f, me.u_P)
    assert fp.degree() == 1
    f1 = (
        2
        * m.B_l
        * m.Delta_k
        * m.Delta_Ml
        * m.M_l
        * (
            m.B_l * m.Delta_k * m.Delta_Ml * (m.D + m.B_m)
            - m.M_m * (m.Delta_Ml - m.Delta_Mm) * (m.k_des - m.Delta_k * m.k)
        )
    )
    assert sp.expand(fp.all_coeffs()[0] - f1) == 0
    # numeric: the identity (23) holds with this f at random draws
    st = me.stationary_point()
    lhs = sec5.EQ23_NORMALISATION * st["N_min"].subs(m.P, st["P_omega"] + me.u_P)
    rhs = paper.eq23_without_f() + 2 * m.M_m * m.M_l * (m.D + m.B_m) * f
    draws = _draws(6, 5)
    for i in range(5):
        pt = {**_point(draws, i), me.u_P: 1234.5}
        assert _rel(_num(lhs, pt), _num(rhs, pt)) < TOL


def test_eq23_whole_bracket_reading_is_impossible() -> None:
    """Read with the trailing (k_des - Δk k) on the whole bracket, (23) admits no f(u):
    4B_lM_m²N(ω_m²) - printed does not vanish at D = -B_m (so it is no multiple of D + B_m)."""
    from sea_codegen.model import (
        B_l,
        B_m,
        D,
        Delta_Bl,
        Delta_Bm,
        Delta_k,
        Delta_Ml,
        Delta_Mm,
        M_l,
        M_m,
        k,
        k_des,
    )

    kd = k_des - Delta_k * k
    W = D + B_m
    head = (
        B_l**2 * Delta_k**2 * Delta_Ml**2 * M_l**2 * W**4
        - 2 * B_l * Delta_k * Delta_Ml * M_l**2 * M_m * (Delta_Ml - Delta_Mm) * kd * W**3
    )
    Q = (
        M_l**2
        * M_m
        * kd
        * (Delta_Mm * D - Delta_Ml * D + B_m * Delta_Mm - B_m * Delta_Bm * Delta_Ml) ** 2
    )
    R = B_l**2 * Delta_Mm**2 * M_m**3 * (Delta_Bl - 1) ** 2 * kd
    L = (
        2
        * B_l
        * Delta_Mm
        * M_l
        * M_m**2
        * (
            B_m
            * (
                Delta_Mm
                + Delta_Bm * Delta_Ml
                + Delta_Bl * Delta_Mm
                - Delta_Bl * Delta_Bm * Delta_Ml
                - 2 * Delta_k * Delta_Mm
            )
            + D
            * (
                Delta_Mm
                + Delta_Ml
                + Delta_Bl * Delta_Mm
                - Delta_Bl * Delta_Ml
                - 2 * Delta_k * Delta_Mm
            )
        )
    )
    chosen = head - M_m * kd * (Q + R + L * kd)
    whole = head - M_m * kd * (Q + R + L) * kd
    assert sp.expand(chosen - paper.eq23_without_f()) == 0
    st = me.stationary_point()
    lhs = sp.expand(sec5.EQ23_NORMALISATION * st["N_min"].subs(m.P, st["P_omega"] + me.u_P))
    assert sp.expand((lhs - chosen).subs(D, -B_m)) == 0
    assert sp.expand((lhs - whole).subs(D, -B_m)) != 0


def test_f_u_claim_fails() -> None:
    """The claim 'f(u) positive and increasing in u' does not hold in general."""
    res = sec5.check_f_u_claim(seed=0, draws=2000)
    assert res["verdict"] == "fails"
    assert res["affine"] < 1e-9
    assert res["f"]["positive"] < 0.9
    assert res["g"]["increasing"] < 1.0
    # explicit: Δk > 1, k_des = Δk k gives f(0) = -2 B_l M_m Δ_Ml² Δk² (Δk - 1) M_l k² < 0
    f0 = sec5.eq23_f_of_u().subs(me.u_P, 0).subs(m.k_des, m.Delta_k * m.k)
    expected = -2 * m.B_l * m.M_m * m.Delta_Ml**2 * m.Delta_k**2 * (m.Delta_k - 1) * m.M_l * m.k**2
    assert sp.expand(f0 - expected) == 0


# ---------------------------------------------------------------------------------------
# (24) characteristic polynomial, Routh–Hurwitz, (25)
# ---------------------------------------------------------------------------------------


def test_char_poly_normalisation_and_factorisation() -> None:
    cp = me.characteristic_polynomial()
    assert cp.degree() == 4
    assert sp.expand(cp.LC() - me.CHAR_POLY_LEADING) == 0
    at_one = sp.factor(cp.as_expr().subs(ONES))
    expected = (
        m.M_l
        * (m.M_l * m.s**2 + m.B_l * m.s + m.k_des)
        * (m.M_m * m.s**2 + (m.B_m + m.D) * m.s + m.k + m.P)
    )
    assert sp.expand(at_one - expected) == 0


def test_char_poly_is_numerator_of_impedance() -> None:
    """det(sI - A_cl) (normalised) = (B_l + M_l s) D_Δ + N_Δ: I_Δ = Z(s)/D_Δ(s)."""
    N, D = me.impedance_parts()
    cp = me.characteristic_polynomial().as_expr()
    assert sp.expand(cp - ((m.B_l + m.M_l * m.s) * D + N)) == 0


def test_char_poly_roots_are_eigenvalues(spring_gains: sp.Matrix) -> None:
    coeffs = sp.lambdify(SYMS, me.characteristic_polynomial().all_coeffs(), "numpy")
    draws = _draws(7, 8)
    for i in range(8):
        pt = _point(draws, i)
        A_cl, _ = _numeric_closed_loop(pt, spring_gains)
        eig = np.sort_complex(np.linalg.eigvals(A_cl))
        roots = np.sort_complex(np.roots(np.array(coeffs(*pt.values()), dtype=float)))
        assert np.max(np.abs(eig - roots) / np.maximum(np.abs(eig), 1e-12)) < 1e-8


@pytest.mark.parametrize("i", range(5))
def test_printed_char_poly_24_matches(i: int) -> None:
    derived = me.characteristic_polynomial().all_coeffs()[i]
    assert compare(derived, paper.char_poly_24()[i], n_points=10).equal


def test_routh_hurwitz_agrees_with_roots() -> None:
    conds = me.routh_hurwitz_conditions()
    assert len(conds) == 7
    fc = sp.lambdify(SYMS, conds, "numpy")
    fa = sp.lambdify(SYMS, me.characteristic_polynomial().all_coeffs(), "numpy")
    n = 3000
    draws = _draws(8, n)
    args = sec5._args(draws)
    vals = np.stack([np.broadcast_to(v, (n,)) for v in fc(*args)])
    coeffs = np.stack([np.broadcast_to(v, (n,)) for v in fa(*args)], axis=1)
    hurwitz = np.all(vals > 0, axis=0)
    maxre = np.array([np.max(np.roots(c).real) for c in coeffs])
    scale = np.max(np.abs(np.array([np.roots(c) for c in coeffs])), axis=1)
    clear = np.abs(maxre) > 1e-7 * scale
    assert hurwitz[clear].any() and (~hurwitz[clear]).any()
    assert np.array_equal(hurwitz[clear], maxre[clear] < 0)


def test_hurwitz_quartic_symbolic_known_cases() -> None:
    # (s+1)^4: stable; s^4 + s^3 + s^2 + s + 1: unstable though all coefficients positive
    assert all(v > 0 for v in me.hurwitz_quartic(1, 4, 6, 4, 1))
    assert min(me.hurwitz_quartic(1, 1, 1, 1, 1)) <= 0


def test_conditions_25_match_printed() -> None:
    derived = me.conditions_25_derived()
    printed = paper.conditions_25()
    assert compare(derived["s2"], printed[0], n_points=10).equal
    assert compare(derived["s1"], printed[1], n_points=10).equal


TABLE1_COUNTEREXAMPLE: dict[sp.Symbol, float] = {
    **me.SIM_PARAMS,
    **{d: 1.0 for d in m.DELTA_SYMBOLS},
    m.Delta_Mm: 1.1,
    m.k_des: 0.5 * 3858.0,
    m.P: 3858.0,
    m.D: 20.0,
}


def test_conditions_25_not_sufficient_table1(spring_gains: sp.Matrix) -> None:
    """Table 1 (simulation), k_des = k/2, P = k, D = 20, only Δ_Mm = 1.1: (21), (25), P_ω
    hold, all coefficients positive, but the closed loop is unstable (Δ3 < 0)."""
    pt = TABLE1_COUNTEREXAMPLE
    b1, b2 = (float(b.subs(pt)) for b in paper.conditions_25())
    assert pt[m.P] > b1 and pt[m.P] > b2
    assert pt[m.P] > float(paper.bound_21().subs(pt))
    assert pt[m.P] > float(paper.P_omega_bound().subs(pt))
    conds = [float(c.subs(pt)) for c in me.routh_hurwitz_conditions()]
    assert all(c > 0 for c in conds[:6]) and conds[6] < 0
    A_cl, _ = _numeric_closed_loop(pt, spring_gains)
    assert np.max(np.linalg.eigvals(A_cl).real) > 4.0
    # consistent with passivity: the exact passivity test fails (N(ω_m²) < 0)
    assert not me.passivity_conditions().holds(pt)


def test_find_counterexample_25() -> None:
    res = sec5.find_counterexample_25(seed=0, draws=20000)
    assert res is not None
    assert res["hits"] > 100
    assert res["max_real_part"] > 0
    assert max(e.real for e in res["eigenvalues"]) > 0
    assert all(c > 0 for c in res["coefficients"])
    assert res["hurwitz"][6] <= 0
    assert res["point"]["P"] > max(res["bounds_25"])


def test_claim_only_z3_z2_can_be_negative_is_false() -> None:
    """(25) text: 'the only ones that can become negative' — a0 ∝ P + Δk k can too."""
    pt = {**TABLE1_COUNTEREXAMPLE, m.Delta_Mm: 1.0, m.D: 500.0, m.P: -1.2 * 3858.0}
    b1, b2 = (float(b.subs(pt)) for b in paper.conditions_25())
    assert pt[m.P] > b1 and pt[m.P] > b2
    a0 = float(me.characteristic_polynomial().all_coeffs()[4].subs(pt))
    assert a0 < 0


# ---------------------------------------------------------------------------------------
# passivity
# ---------------------------------------------------------------------------------------


def test_passivity_conditions_numeric() -> None:
    """Exact conditions ⇔ min over a fine ω grid of Re{I_Δ(jω)} ≥ 0 (on draws with a stable
    impedance and positive residue at s = 0), and strict passivity implies closed-loop
    stability (I_Δ = Z/D_Δ, so positive-real I_Δ has its zeros, the closed-loop poles,
    in the left half plane)."""
    pc = me.passivity_conditions()
    st = pc.stability
    exprs = [pc.A_n, pc.B_n, pc.C_n, pc.discriminant, pc.residue_0, st.P_min, st.damping]
    fc = sp.lambdify(SYMS, exprs, "numpy")
    f_I = sp.lambdify([*SYMS, m.s], me.impedance_with_errors(), "numpy")
    fa = sp.lambdify(SYMS, me.characteristic_polynomial().all_coeffs(), "numpy")
    n = 300
    draws = _draws(9, n)
    args = sec5._args(draws)
    A_n, B_n, C_n, disc, res0, pmin, damp = (np.broadcast_to(v, (n,)) for v in fc(*args))
    stable = (draws[m.P] > pmin) & (damp > 0) & (res0 > 0)
    passive = (A_n > 0) & (C_n >= 0) & ((B_n >= 0) | (disc <= 0)) & stable
    grid = np.logspace(-2, 5, 4000)
    seen = {True: 0, False: 0}
    for i in np.flatnonzero(stable):
        a = [x[i] for x in args]
        re_min = float(np.min(np.real(f_I(*a, 1j * grid))))
        if abs(re_min) < 1e-3 * draws[m.B_l][i]:
            continue  # too close to the boundary for a grid test
        seen[bool(passive[i])] += 1
        assert bool(passive[i]) == (re_min > 0)
        if seen[bool(passive[i])] <= 2:  # the dataclass helper agrees (slow: a few draws)
            assert pc.holds(_point(draws, i)) == bool(passive[i])
        if passive[i]:
            assert np.max(np.roots(np.array(fa(*a), float)).real) < 0
    assert seen[True] > 5 and seen[False] > 5
