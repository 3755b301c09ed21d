"""Noise transfer functions against independent numeric closed loops."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from sea_codegen import model as m
from sea_codegen.derive import kfseff, noise, seff
from sea_codegen.errata.compare import default_sampler
from tests import _numeric as num


def _eval(expr: sp.Expr, point: dict[sp.Symbol, float], sv: complex) -> complex:
    syms = sorted(expr.free_symbols - {m.s}, key=lambda x: x.name)
    fn = sp.lambdify([*syms, m.s], expr, "numpy")
    return complex(fn(*(point[x] for x in syms), sv))


@pytest.mark.parametrize("controller", ["BIC", "BIC-AF"])
def test_bic_noise_against_numeric_loop(controller: str) -> None:
    r = noise.bic_noise(controller)  # type: ignore[arg-type]
    rng = np.random.default_rng(0)
    for _ in range(3):
        point = default_sampler(rng)
        point[noise.tau] = 1.0 / (2 * np.pi * 100.0)
        Mm, Bm, Ml, Bl, k = (point[x] for x in m.PARAM_SYMBOLS)
        lp, ld, kd = point[m.Lambda_P], point[m.Lambda_D], point[m.k_des]
        for sv in num.freqs(rng, 2):
            d1 = sv / (point[noise.tau] * sv + 1)
            C = lp + ld * d1
            # u = C(-kd xl~ - k(xm~ - xl~)) [- u_ff(xl~)], typed by hand
            Hm, Hl = -C * k, -C * (kd - k)
            if controller == "BIC-AF":
                r_ = kd / k - 1
                Hl -= kd + Bm * r_ * d1 + Mm * r_ * d1**2
            # plant: (Mm s^2 + Bm s + k) Xm - k Xl = U ; -k Xm + (Ml s^2 + Bl s + k) Xl = 0
            for j, (vm, vl) in enumerate(((1.0, 0.0), (0.0, 1.0))):
                A = np.array(
                    [[Mm * sv**2 + Bm * sv + k, -k, -1.0],
                     [-k, Ml * sv**2 + Bl * sv + k, 0.0],
                     [-Hm, -Hl, 1.0]], dtype=complex)
                rhs = np.array([0.0, 0.0, Hm * vm + Hl * vl], dtype=complex)
                _Xm, Xl, U = np.linalg.solve(A, rhs)
                assert num.rel(_eval(r["u"][j], point, sv), U) < 1e-9
                assert num.rel(_eval(r["xdot_l"][j], point, sv), sv * Xl) < 1e-9


@pytest.mark.slow
def test_seff_noise_against_numeric_observer_loop() -> None:
    r = noise.seff_noise()
    ed = kfseff.error_dynamics()
    rng = np.random.default_rng(1)
    point = default_sampler(rng)
    point |= {sym: float(rng.normal(0, 50)) for sym in ed.L}
    pl = num.plant(point)
    K = num.row(seff.derive_spring().gains, point)
    L = np.array(ed.L.subs(point), dtype=float)
    Ae = np.block([[pl["A"], pl["B_f"]], [np.zeros((1, 5))]])
    Be = np.vstack([pl["B"], [[0.0]]])
    Ce = np.hstack([pl["C"], pl["D_f"]])
    # big state [x (4), xhat (5)]; f_ext = 0; y = C x + v; u = -K xhat
    Cx = pl["C"]
    A_big = np.block([[pl["A"], -pl["B"] @ K.reshape(1, 5)],
                      [L @ Cx, Ae - Be @ K.reshape(1, 5) - L @ Ce]])
    B_big = np.vstack([np.zeros((4, 2)), L])
    for sv in num.freqs(rng, 3):
        X = np.linalg.solve(sv * np.eye(9) - A_big, B_big)
        U = -K @ X[4:, :]
        V = X[2, :]  # x[2] is xdot_l
        lam = {**point}
        for j in range(2):
            assert num.rel(_eval(r["u"][j], lam, sv), U[j]) < 1e-9
            assert num.rel(_eval(r["xdot_l"][j], lam, sv), V[j]) < 1e-9
