"""Laplace-domain form of the plant (1) and the load-port impedance of a linear control law.

The rendered impedance at the load port is

.. math::

    I(s) = -\\frac{F_{ext}(s)}{s X_l(s)}

(Sec. 3). A control law is given as the Laplace transform of the motor force,
:math:`U(s)`, a linear expression in :data:`X_m`, :data:`X_l` and :data:`F` whose
coefficients may be rational in :math:`s` (filters, PD controllers, force derivatives).
"""

from __future__ import annotations

import sympy as sp

from sea_codegen import model as m
from sea_codegen.derive.rational import transfer_2x2

X_m, X_l, F = sp.symbols("X_m X_l F_ext")
"""Laplace transforms of x_m, x_l [m s] and f_ext [N s]."""
U = sp.Symbol("U")
"""Laplace transform of the motor force f_m [N s]."""


def plant_equations() -> list[sp.Expr]:
    """Return (1) in the Laplace domain (zero initial state, no gravity), as ``expr = 0``.

    Obtained from :func:`sea_codegen.model.equations_of_motion` by :math:`x \\to X`,
    :math:`\\dot x \\to sX`, :math:`\\ddot x \\to s^2 X`, with :math:`f_s` eliminated.
    """
    subs = {
        m.xm: X_m,
        m.xm_d: m.s * X_m,
        m.xm_dd: m.s**2 * X_m,
        m.xl: X_l,
        m.xl_d: m.s * X_l,
        m.xl_dd: m.s**2 * X_l,
        m.f_m: U,
        m.f_ext: F,
        m.a_g: 0,
    }
    eqs = m.equations_of_motion()
    fs_value = eqs[1].rhs
    return [
        sp.expand((eq.lhs - eq.rhs).subs(m.f_s, fs_value).subs(subs))
        for eq in (eqs[0], eqs[2])
    ]


def load_port_impedance(control: sp.Expr) -> sp.Expr:
    """Rendered load-port impedance :math:`I(s) = -F(s)/(s X_l(s))` [N s/m].

    Parameters
    ----------
    control : sympy.Expr
        :math:`U(s)`, linear in :data:`X_m`, :data:`X_l`, :data:`F`.

    Returns
    -------
    sympy.Expr
        :math:`I(s)` as one cancelled rational function of :data:`sea_codegen.model.s`.
    """
    eqs = [e.subs(U, control) for e in plant_equations()]
    return transfer_2x2(eqs, [X_m, F], [X_l], extra=-1 / m.s)[F, X_l]


def transfer_to_load_velocity(control: sp.Expr, disturbance: sp.Symbol) -> sp.Expr:
    """Transfer function from an additive input ``disturbance`` in U(s) to :math:`s X_l`.

    ``control`` must contain ``disturbance`` linearly (e.g. ``-K.x + d``); F is set to 0.
    """
    eqs = [e.subs(U, control).subs(F, 0) for e in plant_equations()]
    return transfer_2x2(eqs, [X_m, X_l], [disturbance], extra=m.s)[X_l, disturbance]
