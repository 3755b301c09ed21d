"""The actuator on the bench, symbolically: the force loop driven by the delayed command
over one sample.

The drive's force (current) loop is first order, :math:`\\dot f_m = \\omega_c (u_c - f_m)`;
over the sample :math:`[0, T_s)` the command is the previous tick's :math:`u_{k-1}` until
the delay :math:`\\tau` and :math:`u_k` after it. :func:`force_over_sample` solves the two
pieces of that ODE (:func:`sympy.dsolve`, each from where the other ended) and returns the
sampled force loop

.. math::

    f_{m,k+1} = a\\,f_{m,k} + b_{old}\\,u_{k-1} + b_{new}\\,u_k,

the row of the motor force in the numeric discretisation of
:func:`sea_codegen.plant.actuated_over_sample` (checked in ``tests/test_plant.py``).
:func:`held_force_over_sample` is the ideal force source's :math:`\\int_0^{T_s} f_m\\,dt`
split the same way: the impulse the plant receives, which the plant's columns
:math:`G_{old}, G_{new}` carry to its states.

:func:`delayed_input_split` is the same split for a linear model
:math:`\\dot x = Ax + Bu` (the Kalman filter's, which the delay-aware step advances with):
the variation of constants over the two pieces of the sample,

.. math::

    x_{k+1} = e^{AT_s}x_k + \\underbrace{e^{A(T_s-\\tau)}\\Gamma(\\tau)}_{B_{old}}u_{k-1}
    + \\underbrace{\\Gamma(T_s-\\tau)}_{B_{new}}u_k, \\qquad
    \\Gamma(h) = \\int_0^h e^{As}ds\\,B,

integrated by SymPy for a model whose exponential it can take (the motor alone, the
scalar model; ``tests/test_hardware.py``); the numeric discretisation,
:func:`sea_codegen.numeric.estimator.split_input`, evaluates the two factored forms.
"""

from __future__ import annotations

from functools import cache

import sympy as sp

t = sp.Symbol("t", nonnegative=True)
"""Time within the sample [s]."""
T_s, tau_d = sp.symbols("T_s tau_d", positive=True)
"""Sample time and delay [s] (0 < tau_d < T_s)."""
omega_c = sp.Symbol("omega_c", positive=True)
"""Force-loop bandwidth [rad/s]."""
f_0, u_old, u_new = sp.symbols("f_0 u_old u_new", real=True)
"""Motor force at the sample instant, the previous and this tick's command [N]."""


def _piece(start: sp.Expr, command: sp.Expr, t0: sp.Expr) -> sp.Expr:
    """:math:`f_m(t)` from :math:`f_m(t_0) = ` ``start`` under a held ``command``."""
    f = sp.Function("f")
    ode = sp.Eq(f(t).diff(t), omega_c * (command - f(t)))
    return sp.simplify(sp.dsolve(ode, f(t), ics={f(t0): start}).rhs)


@cache
def force_over_sample() -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """:math:`(a, b_{old}, b_{new})` of the sampled force loop (module docstring):
    :math:`e^{-\\omega_c T_s}`, :math:`e^{-\\omega_c (T_s - \\tau)}(1 - e^{-\\omega_c\\tau})`
    and :math:`1 - e^{-\\omega_c (T_s - \\tau)}` [1], derived from the ODE."""
    f_tau = _piece(f_0, u_old, sp.Integer(0)).subs(t, tau_d)
    f_end = sp.expand(_piece(f_tau, u_new, tau_d).subs(t, T_s))
    return tuple(sp.simplify(f_end.coeff(v)) for v in (f_0, u_old, u_new))  # type: ignore[return-value]


@cache
def held_force_over_sample() -> tuple[sp.Expr, sp.Expr]:
    """:math:`(\\tau, T_s - \\tau)`: the impulse [N s per N] of :math:`u_{k-1}` and of
    :math:`u_k` over the sample with an ideal force source, :math:`\\int_0^{T_s} u_c\\,dt`
    of the delayed command (their sum is :math:`T_s`: a delay shifts the impulse, it does
    not change it)."""
    command = sp.Piecewise((u_old, t < tau_d), (u_new, True))
    impulse = sp.expand(sp.piecewise_fold(sp.integrate(command, (t, 0, T_s))))
    impulse = sp.simplify(impulse.subs(sp.Min(T_s, tau_d), tau_d))
    return sp.simplify(impulse.coeff(u_old)), sp.simplify(impulse.coeff(u_new))


def delayed_input_split(A: sp.Matrix, B: sp.Matrix) -> tuple[sp.Matrix, sp.Matrix]:
    """:math:`(B_{old}, B_{new})` of :math:`\\dot x = Ax + Bu` over the sample with the
    command :math:`u_{k-1}` until :math:`\\tau` (``tau_d``) and :math:`u_k` after it: the
    integrals :math:`\\int_0^{\\tau} e^{A(T_s-t)}dt\\,B` and
    :math:`\\int_{\\tau}^{T_s} e^{A(T_s-t)}dt\\,B` of the variation of constants, by SymPy
    (``A`` a matrix SymPy can exponentiate). Units: those of :math:`x` per unit of
    :math:`u`."""
    kernel = (A * (T_s - t)).exp() * B
    old = kernel.applyfunc(lambda e: sp.integrate(e, (t, 0, tau_d)))
    new = kernel.applyfunc(lambda e: sp.integrate(e, (t, tau_d, T_s)))
    return old.applyfunc(sp.simplify), new.applyfunc(sp.simplify)


def factored_split(A: sp.Matrix, B: sp.Matrix) -> tuple[sp.Matrix, sp.Matrix]:
    """The factored forms :func:`~sea_codegen.numeric.estimator.split_input` evaluates,
    :math:`(e^{A(T_s-\\tau)}\\Gamma(\\tau), \\Gamma(T_s-\\tau))`, :math:`\\Gamma(h) =
    \\int_0^h e^{As}ds\\,B`, for comparison with :func:`delayed_input_split`."""
    s = sp.Symbol("s", nonnegative=True)

    def gamma(h: sp.Expr) -> sp.Matrix:
        return ((A * s).exp() * B).applyfunc(lambda e: sp.integrate(e, (s, 0, h)))

    return ((A * (T_s - tau_d)).exp() * gamma(tau_d)).applyfunc(sp.simplify), \
        gamma(T_s - tau_d).applyfunc(sp.simplify)


__all__ = ["delayed_input_split", "factored_split", "force_over_sample",
           "held_force_over_sample"]
