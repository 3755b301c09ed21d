"""The paper's printed equations, transcribed once, exactly as printed.

Nothing here is derived: each function returns a printed expression in the model symbols
of :mod:`sea_codegen.model`. :mod:`sea_codegen.errata.crosscheck` compares each one with the
SymPy derivation of :mod:`sea_codegen.derive` and publishes the verdict in
``derivations/errata.md``; ``tests/test_crosscheck.py`` and ``tests/test_modelerr.py``
assert the verdicts.

Sections 2-4: (2), (8), (9), (11)-(13), Remark 2, (15), the eigenvalues after (16), the
rendered impedance of SEFF, (17), (19), (20) and the error-to-velocity transfer functions
of Sec. 4. Where the extracted text is garbled, the reading is stated at the function.

Sec. 5 (model errors):
Interpretations of the OCR-garbled source (every one is listed here and at the function):

1. :math:`D_\\Delta(s)`: printed "s^3 + Δk ΔMl Ml Mm + s^2 ..." is read as
   :math:`s^3 \\Delta_k\\Delta_{M_l}M_lM_m + s^2 \\dots` (a "+" in place of the product).
2. :math:`I_\\Delta(s) = B_l + M_l s + N_I(s)/D_I(s)`: :math:`N_I, D_I` are read as the
   :math:`N_\\Delta, D_\\Delta` defined right below it.
3. (22) :math:`\\omega_m` is printed as :math:`(\\dots)^{1/2}`; :func:`omega_m_squared`
   returns the bracket (the square), exactly as printed.
4. (22) :math:`P_\\omega`: "P_ω = P > (bound)" is read as "the condition P > bound";
   :func:`P_omega_bound` returns the bound.
5. (23): the trailing factor :math:`(k_{des} - \\Delta_k k)` printed after the big bracket
   is read as a factor of the *last* term of the bracket,
   :math:`2B_l\\Delta_{M_m}M_lM_m^2(B_m(\\dots) + D(\\dots))(k_{des} - \\Delta_k k)`. Read as
   a factor of the whole bracket, (23) is dimensionally inconsistent (its first two bracket
   terms would carry :math:`(k_{des} - \\Delta_k k)^3`, one stiffness too many) and no f(u)
   could make it hold; with this reading the difference to the derived value is an exact
   multiple of :math:`2M_mM_l(D + B_m)`, as (23) requires. :func:`eq23_without_f` returns
   the printed right-hand side with the term :math:`2M_mM_l(D + B_m)f(u)` removed.
6. (24) is printed in :math:`z` with powers :math:`z^5 \\dots z^1`, i.e. :math:`z` times a
   quartic; :func:`char_poly_24` returns the coefficients of :math:`z^5 \\dots z^1` as
   the coefficients of :math:`s^4 \\dots s^0` of the quartic.
7. (25): the two lines are two conditions "P > bound"; :func:`conditions_25` returns the
   two bounds (first line: coefficient of :math:`z^3`, second: :math:`z^2`).
"""

from __future__ import annotations

import sympy as sp

from sea_codegen.derive import tables
from sea_codegen.model import (
    B_l,
    B_m,
    D,
    Delta_Bl,
    Delta_Bm,
    Delta_k,
    Delta_Ml,
    Delta_Mm,
    Lambda_D,
    Lambda_P,
    M_l,
    M_m,
    P,
    b_des,
    k,
    k_des,
    omega,
    s,
)

# Shorthands used throughout the printed Sec. 5.
_kd = k_des - Delta_k * k  # (k_des - Δk k)


def N_Delta() -> sp.Expr:
    """:math:`N_\\Delta(s)` as printed in Sec. 5.1 (after the first display)."""
    return (
        s**2 * M_l * M_m * (Delta_Mm * k_des - Delta_k * Delta_Mm * k + Delta_k * Delta_Ml * k)
        + s
        * (
            B_m * Delta_Ml * M_l * (Delta_Bm * k_des + Delta_k * k - Delta_k * Delta_Bm * k)
            + Delta_Ml * D * M_l * k_des
            - B_l * Delta_Mm * M_m * (Delta_Bl - 1) * (k_des - Delta_k * k)
        )
        + Delta_Ml * M_l * k_des * (P + Delta_k * k)
    )


def D_Delta() -> sp.Expr:
    """:math:`D_\\Delta(s)` as printed in Sec. 5.1.

    Interpretation 1: the printed "s^3 + Δk ΔMl Ml Mm" is :math:`s^3\\Delta_k\\Delta_{M_l}M_lM_m`.
    """
    return (
        s**3 * Delta_k * Delta_Ml * M_l * M_m
        + s**2 * Delta_k * Delta_Ml * M_l * (D + B_m)
        + s
        * (
            Delta_k * Delta_Ml * M_l * (P + k)
            + Delta_Mm * M_m * (Delta_k - 1) * (k_des - Delta_k * k)
        )
    )


def I_Delta() -> sp.Expr:
    """:math:`I_\\Delta = B_l + M_l s + N_\\Delta/D_\\Delta` (Sec. 5.1; interpretation 2)."""
    return B_l + M_l * s + N_Delta() / D_Delta()


def bound_21() -> sp.Expr:
    """Right-hand side of (21): the impedance is stable for :math:`P >` this [N/m]."""
    return -k - Delta_Mm * M_m / (Delta_k * Delta_Ml * M_l) * (Delta_k - 1) * (k_des - Delta_k * k)


def A_n() -> sp.Expr:
    """:math:`A_n` of :math:`\\Re\\{I_\\Delta(j\\omega)\\}` (Sec. 5.1)."""
    return B_l * Delta_k**2 * Delta_Ml**2 * M_l**2 * M_m**2


def B_n() -> sp.Expr:
    """:math:`B_n` of :math:`\\Re\\{I_\\Delta(j\\omega)\\}` (Sec. 5.1)."""
    return (
        B_l * Delta_k**2 * Delta_Ml**2 * M_l**2 * (D + B_m) ** 2
        + Delta_k
        * Delta_Ml
        * M_l**2
        * M_m
        * (B_m * (Delta_Mm - Delta_Bm * Delta_Ml) - D * (Delta_Ml - Delta_Mm))
        * (k_des - Delta_k * k)
        - 2 * B_l * Delta_k**2 * Delta_Ml**2 * M_l**2 * M_m * (P + k)
        + B_l
        * Delta_k
        * Delta_Ml
        * Delta_Mm
        * M_l
        * M_m**2
        * (k_des - Delta_k * k)
        * (1 + Delta_Bl - 2 * Delta_k)
    )


def C_n() -> sp.Expr:
    """:math:`C_n` of :math:`\\Re\\{I_\\Delta(j\\omega)\\}` (Sec. 5.1)."""
    return (
        B_l
        * (
            Delta_k * k * (Delta_Ml * M_l - Delta_Mm * M_m * (Delta_k - 1))
            + Delta_Mm * M_m * k_des * (Delta_k - 1)
        )
        * (
            Delta_k * k * (Delta_Ml * M_l - Delta_Mm * M_m * (Delta_k - Delta_Bl))
            + Delta_Mm * M_m * k_des * (Delta_k - Delta_Bl)
        )
        + B_l * Delta_k**2 * Delta_Ml**2 * P**2 * M_l**2
        - Delta_k
        * Delta_Ml
        * P
        * M_l
        * (
            (B_m * Delta_Ml * M_l + B_l * Delta_Mm * M_m * (1 + Delta_Bl - 2 * Delta_k)) * _kd
            - Delta_Ml * M_l * (2 * B_l * Delta_k * k + B_m * Delta_Bm * _kd)
        )
        + B_m
        * Delta_Ml
        * M_l
        * (Delta_Mm * M_m * (Delta_k - 1) * _kd + Delta_k * Delta_Ml * M_l * k)
        * (Delta_Bm - 1)
        * _kd
        - Delta_Ml
        * M_l
        * k_des
        * (Delta_k - 1)
        * (D + B_m)
        * (-Delta_Mm * M_m * k_des + Delta_k * Delta_Mm * M_m * k + Delta_k * Delta_Ml * M_l * k)
    )


def A_d() -> sp.Expr:
    """:math:`A_d` of :math:`\\Re\\{I_\\Delta(j\\omega)\\}` (Sec. 5.1)."""
    return Delta_k * Delta_Ml * M_l * M_m


def B_d() -> sp.Expr:
    """:math:`B_d` of :math:`\\Re\\{I_\\Delta(j\\omega)\\}` (Sec. 5.1)."""
    return Delta_k * Delta_Ml * M_l * (P + k) + Delta_Mm * M_m * (Delta_k - 1) * _kd


def C_d() -> sp.Expr:
    """:math:`C_d` of :math:`\\Re\\{I_\\Delta(j\\omega)\\}` (Sec. 5.1)."""
    return Delta_k**2 * Delta_Ml**2 * M_l**2 * (D + B_m) ** 2


def real_part() -> sp.Expr:
    """Printed :math:`\\Re\\{I_\\Delta(j\\omega)\\}` as a function of ω (Sec. 5.1)."""


    w2 = omega**2
    return (A_n() * w2**2 + B_n() * w2 + C_n()) / ((A_d() * w2 - B_d()) ** 2 + C_d() * w2)


def omega_m_squared() -> sp.Expr:
    """:math:`\\omega_m^2` of (22): the printed bracket under :math:`(\\cdot)^{1/2}`
    (interpretation 3)."""
    return (
        1
        / (2 * Delta_k * Delta_Ml * B_l * M_l * M_m**2)
        * (
            -2 * B_l * Delta_k * Delta_Ml * P * M_l * M_m
            - B_l
            * M_m
            * (
                Delta_Mm * M_m * _kd * (1 + Delta_Bl - 2 * Delta_k)
                - 2 * Delta_k * Delta_Ml * M_l * k
            )
            + M_l * M_m * (B_m * (Delta_Mm - Delta_Bm * Delta_Ml) - D * (Delta_Ml - Delta_Mm)) * _kd
            + B_l * Delta_k * Delta_Ml * M_l * (D + B_m) ** 2
        )
    )


def P_omega_bound() -> sp.Expr:
    """:math:`P_\\omega` of (22): the bound in "P > bound" (interpretation 4)."""
    return (
        1
        / (2 * B_l * Delta_k * Delta_Ml * M_l * M_m)
        * (
            M_m
            * _kd
            * (
                B_m * M_l * (Delta_Mm - Delta_Bm * Delta_Ml)
                - D * M_l * (-Delta_Mm + Delta_Ml)
                + B_l * Delta_Mm * M_m * (1 + Delta_Bl - 2 * Delta_k)
            )
            + B_l * Delta_k * Delta_Ml * M_l * (D + B_m) ** 2
        )
        - k
    )


def eq23_without_f() -> sp.Expr:
    """Right-hand side of (23) without the term :math:`2M_mM_l(D + B_m)f(u)`
    (interpretation 5)."""
    return (
        B_l**2 * Delta_k**2 * Delta_Ml**2 * M_l**2 * (D + B_m) ** 4
        - 2 * B_l * Delta_k * Delta_Ml * M_l**2 * M_m * (Delta_Ml - Delta_Mm) * _kd * (D + B_m) ** 3
        - M_m
        * _kd
        * (
            M_l**2
            * M_m
            * _kd
            * (Delta_Mm * D - Delta_Ml * D + B_m * Delta_Mm - B_m * Delta_Bm * Delta_Ml) ** 2
            + B_l**2 * Delta_Mm**2 * M_m**3 * (Delta_Bl - 1) ** 2 * _kd
            + 2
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
            * _kd  # interpretation 5: the trailing factor belongs to this last term
        )
    )


def char_poly_24() -> list[sp.Expr]:
    """Coefficients of (24), :math:`z^5 \\dots z^1` read as :math:`s^4 \\dots s^0`
    (interpretation 6)."""
    return [
        Delta_k * Delta_Ml * M_l**2 * M_m,
        Delta_k * Delta_Ml * M_l * (D * M_l + B_m * M_l + B_l * M_m),
        Delta_k
        * M_l
        * (
            M_m * (Delta_Mm * k_des + Delta_Ml * k - Delta_k * Delta_Mm * k)
            + Delta_Ml * M_l * (P + k)
            + B_l * Delta_Ml * (D + B_m)
        ),
        B_m * Delta_Ml * M_l * (Delta_Bm * k_des + Delta_k * k - Delta_k * Delta_Bm * k)
        + Delta_Ml * D * M_l * k_des
        + B_l * Delta_Mm * M_m * (Delta_k - Delta_Bl) * _kd
        + B_l * Delta_k * Delta_Ml * M_l * (P + k),
        Delta_Ml * M_l * k_des * (P + Delta_k * k),
    ]


def conditions_25() -> tuple[sp.Expr, sp.Expr]:
    """The two bounds of (25), each in "P > bound" (interpretation 7).

    First: coefficient of :math:`z^3` (:math:`s^2`) positive; second: :math:`z^2`
    (:math:`s^1`).
    """
    first = (
        -k
        - B_l / M_l * (D + B_m)
        - M_m / (Delta_Ml * M_l) * (Delta_Ml * k + Delta_Mm * (k_des - Delta_k * k))
    )
    second = (
        -k
        - B_m / (B_l * Delta_k) * (Delta_Bm * k_des - Delta_k * k * (Delta_Bm - 1))
        - D * k_des / (B_l * Delta_k)
        - Delta_Mm * M_m / (Delta_k * Delta_Ml * M_l) * (Delta_k - Delta_Bl) * _kd
    )
    return first, second


# =======================================================================================
# Sections 2-4
# =======================================================================================


def plant_matrices_2() -> dict[str, sp.Matrix]:
    """The matrices of (2) as printed: A, B, B_g, B_f, C, D_g, D_f."""
    return {
        "A": sp.Matrix(
            [
                [-B_m / M_m, -k / M_m, 0, k / M_m],
                [1, 0, 0, 0],
                [0, k / M_l, -B_l / M_l, -k / M_l],
                [0, 0, 1, 0],
            ]
        ),
        "B": sp.Matrix([1 / M_m, 0, 0, 0]),
        "B_g": sp.Matrix([-1, 0, -1, 0]),
        "B_f": sp.Matrix([0, 0, -1 / M_l, 0]),
        "C": sp.Matrix([[0, 1, 0, 0], [0, k / M_l, -B_l / M_l, -k / M_l]]),
        "D_g": sp.Matrix([0, -1]),
        "D_f": sp.Matrix([0, -1 / M_l]),
    }


def augmented_matrices_8() -> dict[str, sp.Matrix]:
    """The matrices of (8) as printed, assembled from the printed (2).

    :math:`C_e = [C, D_f; 0, 0]` is printed with a zero row: it is 3×5 while
    :math:`y = [x_m^{enc}, \\Delta a]` has two entries. It is transcribed as printed.
    """
    p = plant_matrices_2()
    B_e = sp.Matrix.vstack(sp.Matrix.hstack(p["B"], p["B_g"]), sp.zeros(1, 2))
    e5 = sp.Matrix([0, 0, 0, 0, 1])
    return {
        "A_e": sp.Matrix.vstack(sp.Matrix.hstack(p["A"], p["B_f"]), sp.zeros(1, 5)),
        "B_e": B_e,
        "B_w": sp.Matrix.hstack(B_e, e5),
        "C_e": sp.Matrix.vstack(sp.Matrix.hstack(p["C"], p["D_f"]), sp.zeros(1, 5)),
        "D_e": sp.Matrix.hstack(sp.zeros(2, 1), p["D_g"]),
    }


def _G_m_inv() -> sp.Expr:
    return M_m * s + B_m


def _G_l_inv() -> sp.Expr:
    return M_l * s + B_l


def _C_pd() -> sp.Expr:
    return Lambda_P + Lambda_D * s


def I_k() -> sp.Expr:
    """:math:`I_k(s) = k_{des}/s`, Sec. 3."""
    return k_des / s


def I_V() -> sp.Expr:
    """:math:`I_V(s) = k_{des}/s + b_{des}`, Sec. 3."""
    return k_des / s + b_des


def bic_impedance_9(I: sp.Expr | None = None) -> sp.Expr:
    """(9): :math:`I_{res} = k\\frac{C I + G_m^{-1}}{s G_m^{-1} + k(C + 1)} + G_l^{-1}`."""
    I = I_k() if I is None else I
    return k * (_C_pd() * I + _G_m_inv()) / (s * _G_m_inv() + k * (_C_pd() + 1)) + _G_l_inv()


def feedforward_11(I: sp.Expr | None = None) -> sp.Expr:
    """(11): :math:`U_{ff}(s)`, the factor of :math:`\\ddot X_l(s)` in :math:`u_{ff}(s)`."""
    I = I_k() if I is None else I
    return _G_m_inv() / s * (s * I / k - 1) + I / s


def bic_af_impedance_claim(I: sp.Expr | None = None) -> sp.Expr:
    """After (11): with (11), :math:`I_{res}(s) = I(s) + G_l^{-1}(s)`."""
    I = I_k() if I is None else I
    return I + _G_l_inv()


def feedforward_12() -> dict[str, sp.Expr]:
    """(12): :math:`u_{ff}` for the spring, coefficient of each derivative of x_l."""
    return {
        "x_l": k_des,
        "xdot_l": B_m * (k_des / k - 1),
        "xddot_l": M_m * (k_des / k - 1),
        "xdddot_l": sp.Integer(0),
    }


def feedforward_13() -> dict[str, sp.Expr]:
    """(13): :math:`u_{ff}` for the Voigt model, as printed.

    Printed: :math:`\\frac1k(M_m b_{des}\\ddot x_l + (B_m b_{des} + M_m(k_{des}-k))\\dot x_l
    + (k b_{des} + B_m(k_{des}-k))x_l + k k_{des} x_l)` -- two terms on :math:`x_l`, no
    jerk (although the text says "which also depends on the load jerk").
    """
    return {
        "x_l": (k * b_des + B_m * (k_des - k)) / k + k_des,
        "xdot_l": (B_m * b_des + M_m * (k_des - k)) / k,
        "xddot_l": M_m * b_des / k,
        "xdddot_l": sp.Integer(0),
    }


def remark2_spring_port() -> sp.Expr:
    """Remark 2: spring-port impedance of BIC-AF designed without :math:`B_m`.

    .. math:: I(s)\\frac{M_m s^2 + (B_m k/k_{des} + \\Lambda_D k)s + k(1+\\Lambda_P)}
              {M_m s^2 + (B_m + \\Lambda_D k)s + k(1 + \\Lambda_P)}
    """
    num = M_m * s**2 + (B_m * k / k_des + Lambda_D * k) * s + k * (1 + Lambda_P)
    den = M_m * s**2 + (B_m + Lambda_D * k) * s + k * (1 + Lambda_P)
    return I_k() * num / den


def remark2_real_part() -> sp.Expr:
    """Remark 2: :math:`B_m (a_1\\omega^2 + a_2)/(M_m^2\\omega^4 + b_1\\omega^2 + b_2)`.

    Printed as :math:`\\Re(I_{res}(j\\omega))`; since it tends to 0 (not :math:`B_l`) it is
    read as the real part of the spring-port impedance.
    """
    a1 = M_m * (k_des - k)
    a2 = k * (k - k_des) * (1 + Lambda_P)
    b1 = (B_m + k * Lambda_D) ** 2 + 2 * k * (B_m * Lambda_D - M_m * (1 + Lambda_P))
    b2 = k**2 * (1 + Lambda_P) ** 2
    return B_m * (a1 * omega**2 + a2) / (M_m**2 * omega**4 + b1 * omega**2 + b2)


def seff_gains_15() -> sp.Matrix:
    """(15): :math:`K_e = [\\Lambda_{D_m}, \\Lambda_{P_m}, \\Lambda_{D_l}, \\Lambda_{P_l},
    K_f]`, :math:`u = -K_e x_e`."""
    r = k_des / k - 1
    return sp.Matrix(
        [
            [
                D,
                P + M_m / M_l * (k_des - k),
                r * (D + B_m - M_m / M_l * B_l),
                k_des + r * (P - k * M_m / M_l),
                M_m / M_l * r,
            ]
        ]
    )


def seff_eigenvalues_16() -> list[sp.Expr]:
    """Eigenvalues of :math:`A_{cl}` after (16); the printed "K" in :math:`\\lambda_{1,2}`
    is read as the spring stiffness :math:`k`."""
    r1 = sp.sqrt((B_m + D) ** 2 - 4 * M_m * (P + k))
    r3 = sp.sqrt(B_l**2 - 4 * k_des * M_l)
    return [
        (-(B_m + D) + r1) / (2 * M_m),
        (-(B_m + D) - r1) / (2 * M_m),
        (-B_l + r3) / (2 * M_l),
        (-B_l - r3) / (2 * M_l),
    ]


def seff_impedance_16() -> sp.Expr:
    """After (16): :math:`I_{res}(s) = k_{des}/s + G_l^{-1}(s)`."""
    return k_des / s + _G_l_inv()


def seff_voigt_extra_17() -> dict[str, sp.Expr]:
    """(17): the terms added to :math:`-K_e x_e` for the Voigt model."""
    c = (B_l - b_des) / (k * M_l**2)
    return {
        "Lambda_Pl2": k_des / (k * M_l**2) * (B_l - b_des) * (M_l * (B_m + D) - M_m * b_des),
        "Lambda_Dl2": c
        * (M_m * b_des**2 + M_l**2 * (k + P) - M_l * (b_des * (B_m + D) + M_m * k_des)),
        "Lambda_f2": c * (M_l * (B_m + D) - M_m * b_des),
        "Lambda_df": M_m / (k * M_l) * (B_l - b_des),
    }


def seff_voigt_gains_17() -> sp.Matrix:
    """(17) assembled: (15) plus the extra terms, on :math:`[\\dot x_m, x_m, \\dot x_l, x_l,
    f_{ext}, \\dot f_{ext}]`."""
    K = seff_gains_15()
    e = seff_voigt_extra_17()
    return sp.Matrix(
        [
            [
                K[0],
                K[1],
                K[2] + e["Lambda_Dl2"],
                K[3] + e["Lambda_Pl2"],
                K[4] + e["Lambda_f2"],
                e["Lambda_df"],
            ]
        ]
    )


def error_dynamics_19(L: sp.Matrix) -> sp.Matrix:
    """(19): :math:`\\dot e = [A - L_1 C, B_f; 0, L_2 D_f] e`, with :math:`L = [L_1; L_2]`
    split by rows (4 + 1) as the dimensions require."""
    p = plant_matrices_2()
    L1, L2 = L[:4, :], L[4:, :]
    top = sp.Matrix.hstack(p["A"] - L1 * p["C"], p["B_f"])
    bottom = sp.Matrix.hstack(sp.zeros(1, 4), L2 * p["D_f"])
    return sp.Matrix.vstack(top, bottom)


def true_system_20_top_right() -> str:
    """(20) rearranged: the top-right block is printed :math:`B_f - BK_x`.

    :math:`B_f` is 4×1 and :math:`B K_x` is 4×4, so the printed block is not conformable;
    it is kept as text (no expression can be formed).
    """
    return "B_f - B K_x"


def error_to_velocity_numerators_sec4() -> list[sp.Expr]:
    """Sec. 4: the printed numerator vector of :math:`\\dot X_l(s)/E(s)`."""
    return [
        D * k * M_l,
        k * (M_m * (k_des - k) + M_l * P),
        (k - k_des) * (M_l * (B_m + D) - M_m * B_l),
        (k - k_des) * (M_l * P - M_m * k) + M_l * k * k_des,
        M_m * (k - k_des),
    ]


def error_to_velocity_sec4() -> sp.Matrix:
    """Sec. 4: :math:`\\dot X_l(s)/E(s)`, the printed numerator vector (transposed) over
    :math:`M_l(M_m s^2 + (B_m + D)s + k + P) I_k(s)`."""
    nums = error_to_velocity_numerators_sec4()
    den = M_l * (M_m * s**2 + (B_m + D) * s + k + P) * I_k()
    return sp.Matrix([[n / den for n in nums]])


# =======================================================================================
# Sec. 6: Table 2 (simulation results, % errors of k, b, M): transcribed in
# sea_codegen/derive/tables.py, which needs no SymPy (the Table 2 run prints it)
# =======================================================================================

table2 = tables.table2

