"""BIC (9) and BIC-AF (10)-(13), Remark 2."""

from __future__ import annotations

import numpy as np
import sympy as sp

from sea_codegen import model as m
from sea_codegen.derive import bic, paper
from sea_codegen.errata.compare import compare, default_sampler
from sea_codegen.errata.crosscheck import state_feedback_impedance
from tests import _numeric as num


def _bic_state_feedback(point: dict[sp.Symbol, float]) -> np.ndarray:
    """BIC with the ideal PD as a state feedback (spring): typed by hand."""
    lp, ld, k, kd = point[m.Lambda_P], point[m.Lambda_D], point[m.k], point[m.k_des]
    # u = lp(-kd x_l - k(x_m - x_l)) + ld(-kd xdot_l - k(xdot_m - xdot_l)) = -K x_e
    return -np.array([-ld * k, -lp * k, -ld * kd + ld * k, -lp * kd + lp * k, 0.0])


def test_bic_impedance_matches_9() -> None:
    I = bic.rendered_impedance_bic("spring")
    assert sp.cancel(I - paper.bic_impedance_9()) == 0
    rng = np.random.default_rng(0)
    for _ in range(6):
        point = default_sampler(rng)
        s_vals = num.freqs(rng)
        got = state_feedback_impedance(_bic_state_feedback(point), point, s_vals)
        want = np.array([complex(I.subs(point).subs(m.s, sv)) for sv in s_vals])
        assert num.rel(got, want) < 1e-9


def test_bic_static_stiffness_is_scaled_without_fs_feedforward() -> None:
    I = bic.rendered_impedance_bic("spring")
    assert sp.simplify(bic.stiffness_at_dc(I) - m.Lambda_P * m.k_des / (1 + m.Lambda_P)) == 0
    ff = bic.rendered_impedance_bic("spring", feedforward=True)
    assert bic.stiffness_at_dc(ff) == m.k_des
    rng = np.random.default_rng(1)
    point = default_sampler(rng)
    w = 1e-4j
    got = state_feedback_impedance(_bic_state_feedback(point), point, np.array([w]))[0] * w
    lp = point[m.Lambda_P]
    assert abs(got.real - lp / (1 + lp) * point[m.k_des]) < 1e-6 * point[m.k_des]


def test_bic_af_renders_desired_plus_load() -> None:
    for target, I_d in (("spring", paper.I_k()), ("voigt", paper.I_V())):
        I = bic.rendered_impedance_bic_af(target)  # type: ignore[arg-type]
        assert sp.cancel(I - (I_d + m.M_l * m.s + m.B_l)) == 0
        assert compare(I, paper.bic_af_impedance_claim(I_d)).equal


def test_bic_af_state_feedback_renders_spring_numerically() -> None:
    K = bic.bic_af_state_feedback(m.Lambda_P, m.Lambda_D)
    rng = np.random.default_rng(2)
    for _ in range(6):
        point = default_sampler(rng)
        s_vals = num.freqs(rng)
        got = state_feedback_impedance(num.row(K, point), point, s_vals)
        want = point[m.M_l] * s_vals + point[m.B_l] + point[m.k_des] / s_vals
        assert num.rel(got, want) < 1e-9


def test_feedforward_12_matches_and_13_does_not() -> None:
    d12 = bic.feedforward_time_domain("spring")
    for key, val in paper.feedforward_12().items():
        assert sp.simplify(d12[key] - val) == 0
    d13 = bic.feedforward_time_domain("voigt")
    assert d13["xdddot_l"] == m.M_m * m.b_des / m.k  # the jerk term (13) lacks
    p13 = paper.feedforward_13()
    # (13) has each term one derivative too low:
    assert sp.simplify(p13["xddot_l"] - d13["xdddot_l"]) == 0
    assert sp.simplify(p13["xdot_l"] - d13["xddot_l"]) == 0
    assert sp.simplify(p13["x_l"] - d13["xdot_l"] - d13["x_l"]) == 0


def test_remark2_spring_port_matches_and_real_part_b1_differs() -> None:
    sport, re = bic.remark2_spring_port()
    assert sp.cancel(sport - paper.remark2_spring_port()) == 0
    rng = np.random.default_rng(3)
    worst_d, worst_p = 0.0, 0.0
    for _ in range(8):
        point = default_sampler(rng)
        w = point[m.omega]
        z = complex(sport.subs(point).subs(m.s, 1j * w))
        worst_d = max(worst_d, num.rel(float(re.subs(point)), z.real))
        worst_p = max(worst_p, num.rel(float(paper.remark2_real_part().subs(point)), z.real))
    assert worst_d < 1e-9
    assert worst_p > 1e-3
