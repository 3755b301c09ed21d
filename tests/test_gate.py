"""``sea_codegen.numeric.gate``: the innovation gate of the SEFF step and the BIC reading
check, derived from the design (issue 30, item 4), at their boundaries.

The gate must pass the design's own legitimate transients -- a push (a step of
``f_ext``) up to ``gate_load_force``, a motor-side force step up to ``gate_motor_force``,
reference moves, the paper's chirp -- and reject what is beyond: the tests drive the
NumPy reference in closed loop with the design's exact ZOH plant and its sensors, and
move each budget across its boundary.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest

from sea_codegen.design import Design, SafetySpec
from sea_codegen.numeric import baked
from sea_codegen.numeric.gate import bic_bound, bic_bound_expressions, bic_gate, ceil_significant
from sea_codegen.numeric.steps import StepDesign, design_bic_step
from sea_codegen.params import SeaParams
from sea_codegen.reference import REJECT_Y0, REJECT_Y1, REJECTED, BicReference, ReferenceStep

TUNING = (7716.0, 4000.0, 60.0)


@functools.cache
def step_design(voigt: bool = False) -> StepDesign:
    return baked.seff_step(Design(SeaParams.preset("simulation")), voigt=voigt)


def test_ceil_significant() -> None:
    assert ceil_significant(9.8061e-6) == 9.81e-6
    assert ceil_significant(224.59) == 225.0
    assert ceil_significant(2.0) == 2.0
    assert ceil_significant(0.0) == 0.0


@pytest.mark.parametrize("voigt", [False, True])
def test_the_bound_is_the_sum_of_its_terms(voigt: bool) -> None:
    """g = 6 sqrt(S_jj) + 100 N h_load + 30 N h_motor, rounded up to 3 digits; the
    terms of the paper's actuator: the encoder's innovation moves 23-29 nm per newton of
    a push (the spring shields the motor), 0.70-0.73 um per newton on the motor; the
    accelerometer's 2.21 m/s^2 per newton of a push (about 1/M_l, its first tick)."""
    d = step_design(voigt)
    g = d.gate
    raw = 6.0 * g.sigma + 100.0 * g.load + 30.0 * g.motor
    assert np.all(g.bound >= raw) and np.all(g.bound <= raw * (1 + 1e-2))
    assert 2e-8 < g.load[0] < 3e-8 and 7e-7 < g.motor[0] < 7.5e-7
    assert g.load[1] == pytest.approx(1.0 / d.params.M_l, rel=0.02)
    S = d.C @ d.P @ d.C.T + d.R
    assert np.allclose(g.sigma, np.sqrt(np.diag(S)))
    assert 2e-5 < g.bound[0] < 3e-5  # the 100 um glitch and the 6.55 mm wrap far outside


def _loop(d: StepDesign, ticks: int, f_ext: np.ndarray, motor: np.ndarray | None = None,
          r: np.ndarray | None = None, seed: int = 1) -> np.ndarray:
    """The reference in closed loop with the design's exact plant and sensors (the 0.1 um
    quantiser, the accelerometer noise of the design), ``motor`` a force on the motor the
    step does not know [N]; returns the statuses."""
    ref = ReferenceStep(d)
    K = ref.all_gains(TUNING) if r is not None else ref.gains(TUNING)
    noise = np.random.default_rng(seed).standard_normal(ticks) * math.sqrt(
        d.noise.accel_variance)
    q = d.noise.encoder_step
    x = np.zeros(d.n)
    status = np.zeros(ticks, dtype=np.int64)
    for i in range(ticks):
        x[4] = f_ext[i]
        yt = d.C @ x
        status[i], u, _ = ref.step([q * round(yt[0] / q), yt[1] + noise[i]], K, math.inf,
                                   None if r is None else r[i])
        extra = 0.0 if motor is None else motor[i]
        x = d.A_d @ x + d.B_d[:, 0] * (u + extra)
    return status


def test_a_push_of_the_budget_passes_and_a_larger_one_is_rejected() -> None:
    """A push of gate_load_force (100 N, a step right after a tick: the worst case of the
    ZOH model) is accepted on every tick; 10 % more is an accelerometer reading the
    model cannot explain (REJECT_Y1) at the push."""
    d = step_design()
    ticks = 400
    for force, rejected in ((100.0, False), (110.0, True)):
        f = np.where(np.arange(ticks) >= 200, force, 0.0)
        st = _loop(d, ticks, f)
        assert bool(np.any(st & REJECTED)) == rejected, (force, np.flatnonzero(st))
        if rejected:
            assert st[200] & REJECT_Y1


def test_a_motor_side_force_of_the_budget_passes_and_a_larger_one_is_rejected() -> None:
    """An unknown motor-side force step of gate_motor_force (30 N: friction, a drive that
    does not apply the command, the spring force of a push at power-up) is accepted; 40 N
    is an encoder reading the model cannot explain (REJECT_Y0) within a few ticks."""
    d = step_design()
    ticks = 400
    zero = np.zeros(ticks)
    for force, rejected in ((30.0, False), (40.0, True)):
        motor = np.where(np.arange(ticks) >= 200, force, 0.0)
        st = _loop(d, ticks, zero, motor=motor)
        assert bool(np.any(st & REJECTED)) == rejected, (force, np.flatnonzero(st))
        if rejected:
            first = int(np.flatnonzero(st)[0])
            assert 200 <= first <= 205 and st[first] & REJECT_Y0


def test_the_designs_own_transients_pass() -> None:
    """The paper's chirp (5 N, 0.5-5.5 Hz), a 20 mm minimum-jerk move of the reference in
    0.4 s and back, and a 20 N push held from tick 0: no tick rejected."""
    from sea_codegen.sim.trajectory import min_jerk

    d = step_design()
    ticks = 3000
    t = np.arange(ticks) * d.Ts
    chirp = 5.0 * np.sin(2 * np.pi * (0.5 + 1.25 * t) * t)
    assert not np.any(_loop(d, ticks, chirp) & REJECTED)
    assert not np.any(_loop(d, ticks, np.full(ticks, 20.0)) & REJECTED)
    r = min_jerk(0.0, 0.02, 0.2, 0.4)(t)[:, :3] + min_jerk(0.0, -0.02, 1.5, 0.4)(t)[:, :3]
    assert np.max(r[:, 0]) == pytest.approx(0.02)
    assert not np.any(_loop(d, ticks, np.zeros(ticks), r=r) & REJECTED)


def test_the_budgets_move_the_gate() -> None:
    """The gate follows the design's [safety]: no budget leaves the noise term; a larger
    one widens it by its sensitivity."""
    d0 = baked.seff_step(Design(SeaParams.preset("simulation"),
                                safety=SafetySpec(gate_load_force=0.0, gate_motor_force=0.0)))
    d1 = step_design()
    assert d0.gate.bound[0] == ceil_significant(6.0 * float(d0.gate.sigma[0]))
    assert d0.gate.bound[0] < 1e-6 < d1.gate.bound[0]


def test_the_bic_check_constants() -> None:
    """BIC: Ts^2 F/M + 2q per encoder, rounded up; a reading's second difference of a
    constant acceleration a is Ts^2 a, so a motor force of the budget passes the constant
    part exactly at its edge."""
    p = SeaParams.preset("simulation")
    g = bic_gate(p.M_m, p.M_l, 1e-3, 1e-7, SafetySpec())
    assert g.bound[0] == ceil_significant(1e-6 * 30.0 / p.M_m + 2e-7)
    assert g.bound[1] == ceil_significant(1e-6 * 100.0 / p.M_l + 2e-7)
    assert design_bic_step(p).gate.bound.tolist() == g.bound.tolist()


def test_the_bic_check_rejects_a_glitch_and_passes_motion() -> None:
    """BIC's reference: a 1.5 Hz, 2 mm motion of both encoders from rest passes; a
    one-tick 100 um error of the motor encoder is rejected (its bit), the filters take the
    extrapolation, and the next tick is accepted again. The load encoder is the sensor of
    f_ext: 100 um in one tick is what a 44 N push does (its bound 225 um, the 100 N
    budget), so there it takes 1 mm to be rejected."""
    d = design_bic_step(SeaParams.preset("simulation"))
    ref = BicReference(d)
    K = ref.all_gains((1.0, 0.01, d.params.k, 0.0, 1.0, 0.0, 0.0))
    t = np.arange(800) * d.Ts
    xm = 2e-3 * (1.0 - np.cos(2 * np.pi * 1.5 * t))  # from rest, as init assumes
    xl = 1.8e-3 * (1.0 - np.cos(2 * np.pi * 1.5 * t))
    ref.init(0.0, 0.0)
    for i in range(800):
        y = [xm[i] + (1e-4 if i == 300 else 0.0), xl[i] + (1e-3 if i == 500 else 0.0)]
        status, _ = ref.step(y, K, 50.0)
        expected = REJECT_Y0 if i == 300 else (REJECT_Y1 if i == 500 else 0)
        assert status == expected, (i, status)
        if i in (300, 500):
            j = 0 if i == 300 else 1
            assert ref.y1[j] == pytest.approx([xm, xl][j][i], abs=1e-6)
    for glitch, rejected in ((2e-4, False), (3e-4, True)):  # the load's bound: 225 um
        ref.init(0.0, 0.0)
        st = [ref.step([0.0, glitch if i == 5 else 0.0], K, 50.0)[0] for i in range(8)]
        assert (st[5] == REJECT_Y1) == rejected and not any(st[:5])


def test_bic_bound_in_floats_is_the_sympy_expression() -> None:
    """The NumPy reference's full BIC bound (floats, no SymPy) and the SymPy expressions the
    C is generated from are one formula: equal to rounding at random histories, and both
    move with each history value (a term dropped from either would show)."""
    import sympy as sp

    d = design_bic_step(SeaParams.preset("simulation"))
    p = d.params
    syms, exprs = bic_bound_expressions(d.gate, p.k, p.B_m, p.B_l, d.Ts)
    f = sp.lambdify(syms, exprs, modules="math")
    rng = np.random.default_rng(30)
    for _ in range(200):
        h = np.concatenate([rng.normal(0, 50, 2), rng.normal(0, 1e-2, 2),
                            rng.normal(0, 1e-4, 2)])
        got, want = bic_bound(d.gate, p.k, p.B_m, p.B_l, d.Ts, h), f(*h)
        np.testing.assert_allclose(got, want, rtol=1e-14, atol=0.0)
    base = bic_bound(d.gate, p.k, p.B_m, p.B_l, d.Ts, np.zeros(6))
    for i in range(6):
        h = np.zeros(6)
        h[i] = 1e-3
        assert bic_bound(d.gate, p.k, p.B_m, p.B_l, d.Ts, h) != base
