"""SEFF gains (15)/(17): solved gains render the target; the printed ones do not."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from sea_codegen import model as m
from sea_codegen.derive import bic, paper, seff
from sea_codegen.errata.compare import default_sampler
from sea_codegen.errata.crosscheck import state_feedback_impedance
from tests import _numeric as num


def _impedance_error(gains: sp.MatrixBase, damping: sp.Expr, seed: int = 3) -> float:
    """Max rel. error of the numerically computed impedance against M_l s + b + k_des/s."""
    rng = np.random.default_rng(seed)
    worst = 0.0
    for _ in range(8):
        point = default_sampler(rng)
        s_vals = num.freqs(rng)
        got = state_feedback_impedance(num.row(gains, point), point, s_vals)
        b = float(damping.subs(point))
        want = point[m.M_l] * s_vals + b + point[m.k_des] / s_vals
        worst = max(worst, num.rel(got, want))
    return worst


def test_spring_gains_render_target_symbolically() -> None:
    d = seff.derive_spring()
    assert sp.cancel(d.impedance - seff.target_impedance()) == 0


def test_spring_gains_render_target_numerically() -> None:
    assert _impedance_error(seff.derive_spring().gains, m.B_l) < 1e-9


def test_printed_15_does_not_render_target_and_only_K_f_is_wrong() -> None:
    printed = paper.seff_gains_15()
    assert _impedance_error(printed, m.B_l) > 1e-2
    fixed = sp.Matrix(printed)
    fixed[4] = -fixed[4]
    assert _impedance_error(fixed, m.B_l) < 1e-9
    assert sp.simplify(fixed - seff.derive_spring().gains) == sp.zeros(1, 5)


def test_characteristic_polynomial_factors_into_load_and_motor_modes() -> None:
    d = seff.derive_spring()
    expected = (m.M_l * m.s**2 + m.B_l * m.s + m.k_des) * (
        m.M_m * m.s**2 + (m.B_m + m.D) * m.s + m.k + m.P
    )
    assert sp.expand(d.char_poly - expected) == 0


def test_eigenvalues_match_numeric_closed_loop() -> None:
    rng = np.random.default_rng(4)
    d = seff.derive_spring()
    for _ in range(5):
        point = default_sampler(rng)
        pl = num.plant(point)
        K = num.row(d.gains, point)
        A_cl = pl["A"] - pl["B"] @ K[:4].reshape(1, 4)
        got = np.sort_complex(np.linalg.eigvals(A_cl))
        want = np.sort_complex(np.roots(np.array(sp.Poly(d.char_poly.subs(point), m.s)
                                                 .all_coeffs(), dtype=float)))
        assert num.rel(got, want) < 1e-9
        printed = np.sort_complex(
            np.array([complex(lam.subs(point)) for lam in paper.seff_eigenvalues_16()])
        )
        assert num.rel(printed, want) < 1e-9


def test_seff_equals_bic_af_with_scaled_pd() -> None:
    af = bic.bic_af_state_feedback(m.P / m.k, m.D / m.k)
    assert sp.simplify(af - seff.derive_spring().gains) == sp.zeros(1, 5)
    rng = np.random.default_rng(5)
    point = default_sampler(rng)
    assert num.rel(num.row(af, point), num.row(seff.derive_spring().gains, point)) < 1e-12


def test_voigt_gains_render_target() -> None:
    v = seff.derive_voigt()
    target = seff.target_impedance(damping=m.b_des)
    assert sp.cancel(v.impedance - target) == 0
    assert _impedance_error(v.gains, m.b_des) < 1e-9


def test_printed_17_fails_and_flipping_Lambda_Dl2_repairs_it() -> None:
    assert _impedance_error(paper.seff_voigt_gains_17(), m.b_des) > 1e-2
    spring = seff.derive_spring().gains
    p17 = paper.seff_voigt_extra_17()
    repaired = sp.Matrix(
        [[spring[0], spring[1], spring[2] - p17["Lambda_Dl2"], spring[3] + p17["Lambda_Pl2"],
          spring[4] + p17["Lambda_f2"], p17["Lambda_df"]]]
    )
    assert _impedance_error(repaired, m.b_des) < 1e-9


def test_voigt_reduces_to_spring_when_b_des_is_B_l() -> None:
    v = seff.derive_voigt().gains.subs(m.b_des, m.B_l)
    s = seff.derive_spring().gains
    assert sp.simplify(v[:, :5] - s) == sp.zeros(1, 5)
    assert v[5] == 0


@pytest.mark.parametrize("kd_factor", [0.5, 1.0, 2.0])
def test_spring_at_k_des_equal_k_needs_no_force_feedback(kd_factor: float) -> None:
    K = seff.derive_spring().gains.subs(m.k_des, kd_factor * m.k)
    assert (sp.simplify(K[4]) == 0) == (kd_factor == 1.0)
