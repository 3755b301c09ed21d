"""The equations of Sec. 5 ("Model Errors") of the paper, transcribed once, as printed.

Nothing here is derived: each function returns the printed expression, in the model
symbols of :mod:`sea_codegen.model`. The derivations are in
:mod:`sea_codegen.derive.modelerr`; ``tests/test_modelerr.py`` compares the two.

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
    from sea_codegen.model import omega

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
