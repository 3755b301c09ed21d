"""The generated steps' supervision (issue 30, items 1, 4, 5) on the host, the C (cffi)
against the NumPy reference: ``_applied`` (the force that acts, exact), ``_predict`` (a
tick without a reading), the slew limit, the saturation and rejection counts, the latched
fault and what clears it, a non-finite ``bic_init``; each for the double and the float32
variant of the three steps; and for the hand-written SEFF spring step with API 3's checks
(``benchmarks/hand_seff_spring_api3.c``, the benchmark's like-for-like baseline: the same
contract), in the float32 step's place."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from sea_codegen.codegen.cbuild import load_bic_step, load_step
from sea_codegen.reference import (
    BAD_INPUT,
    BAD_RESULT,
    FAULT,
    OK,
    REJECT_Y0,
    REJECT_Y1,
    SATURATED,
    BicReference,
    ReferenceStep,
)
from tests._designs import bic_design, seff_design
from tests._hand import load_hand3

HAND3 = "seff_spring_f32, hand-written step"
"""The hand-written SEFF spring step with API 3's checks (tests/_hand.py)."""
SEFF = ["seff_spring", "seff_spring_f32", "seff_voigt", "seff_voigt_f32", HAND3]
BIC = ["bic", "bic_f32"]


def _load(name: str) -> Any:
    return load_hand3() if name == HAND3 else load_step(name)


def _tuning(name: str) -> tuple[float, ...]:
    return (7716.0, 4000.0, 60.0) + ((9.866,) if "voigt" in name else ())


def _tol(c: Any) -> float:
    return 1e-12 if c.dtype == np.float64 else 2e-5


def _same_state(c: Any, ref: ReferenceStep) -> None:
    scale = np.abs(ref.design.A_d) @ np.abs(ref.x_pred) + 1e-9
    assert np.all(np.abs(c.state().astype(np.float64) - ref.x_pred) <= _tol(c) * scale)
    sup = c.supervision()
    assert (sup["n_sat"], sup["n_rej"], sup["fault"]) == (ref.n_sat, ref.n_rej, ref.fault)
    assert sup["u_prev"] == pytest.approx(ref.u_prev, rel=_tol(c), abs=1e-9)


def _good_ticks(c: Any, ref: ReferenceStep, K: np.ndarray, n: int, u_max: float = 50.0,
                push: float = 0.5) -> None:
    """``n`` ticks whose readings the model explains (``C x_pred`` plus a push's
    accelerometer reading), both steps from the reference's state each tick."""
    for _ in range(n):
        y = ref.design.C @ ref.x_pred + np.array([2e-7, push])
        c.reset(ref.x_pred)
        c.set_supervision(u_prev=ref.u_prev, n_sat=ref.n_sat, n_rej=ref.n_rej,
                          du_max=ref.du_max)
        sc, uc, _ = c.step(y, K, u_max)
        sr, ur, _ = ref.step(y, K, u_max)
        assert sc == sr and sc in (OK, SATURATED)
        assert uc == pytest.approx(ur, rel=_tol(c), abs=1e-6)
        _same_state(c, ref)


@pytest.mark.parametrize("name", SEFF)
def test_applied_is_the_time_update_with_the_applied_force(name: str) -> None:
    """``_applied(s, u_a)`` after a tick gives the state of a time update made with u_a:
    x_pred = A_d x_post + B_d u_a (exact: the update is linear in u), u_prev = u_a; it is
    the held force of a next rejected tick. Non-finite: BAD_INPUT, nothing changed."""
    d = seff_design(name)
    c, ref = _load(name), ReferenceStep(d)
    K = ref.gains(_tuning(name))
    _good_ticks(c, ref, K, 20)
    y = d.C @ ref.x_pred + np.array([2e-7, 0.5])
    c.reset(ref.x_pred)
    c.set_supervision(u_prev=ref.u_prev)
    _, u, x_post = ref.step(y, K, 50.0)
    c.step(y, K, 50.0)
    u_a = 0.25 * u - 1.0
    assert c.applied(u_a) == ref.applied(u_a) == OK
    expected = d.A_d @ x_post + d.B_d[:, 0] * u_a
    assert np.allclose(ref.x_pred, expected, rtol=1e-13, atol=1e-15)
    _same_state(c, ref)
    assert ref.u_prev == u_a
    before = c.state()
    assert c.applied(math.nan) == ref.applied(math.inf) == BAD_INPUT
    assert np.array_equal(c.state(), before)
    status, held, _ = ref.step([math.nan, 0.0], K, 50.0)  # the held force is u_a
    assert status == REJECT_Y0 and held == u_a


@pytest.mark.parametrize("name", SEFF)
def test_predict_counts_and_faults(name: str) -> None:
    """``_predict(s, u)``: x_pred = A_d x_pred + B_d u, u_prev = u, one rejected tick in
    the count; FAULT_TICKS in a row latch FAULT | REJECT_Y0 | REJECT_Y1; a good tick in
    between resets the count."""
    d = seff_design(name)
    c, ref = _load(name), ReferenceStep(d)
    K = ref.gains(_tuning(name))
    n_fault = getattr(c.lib, f"{c.name.upper()}_FAULT_TICKS")
    assert n_fault == d.safety.fault_ticks == 10
    _good_ticks(c, ref, K, 5)
    x0 = ref.x_pred.copy()
    assert c.predict(3.0) == ref.predict(3.0) == OK
    assert np.allclose(ref.x_pred, d.A_d @ x0 + d.B_d[:, 0] * 3.0, rtol=1e-13)
    _same_state(c, ref)
    assert ref.n_rej == 1 and ref.u_prev == 3.0
    _good_ticks(c, ref, K, 1)
    assert ref.n_rej == 0
    for i in range(n_fault):
        sc, sr = c.predict(3.0), ref.predict(3.0)
        assert sc == sr == (OK if i < n_fault - 1 else FAULT | REJECT_Y0 | REJECT_Y1)
    assert c.predict(1.0) == ref.predict(1.0) == FAULT | REJECT_Y0 | REJECT_Y1
    assert c.predict(math.nan) == FAULT | REJECT_Y0 | REJECT_Y1  # the fault first


@pytest.mark.parametrize("name", SEFF)
def test_a_persistent_fault_latches_until_a_start(name: str) -> None:
    """A non-finite K gives BAD_RESULT (the held force, predicted) and, repeated, the
    latched FAULT | BAD_RESULT on the FAULT_TICKS-th: from then on every call returns it,
    u = 0, nothing changes (also with good gains again), until _start, _reset or _init
    clear it, with the counts."""
    d = seff_design(name)
    c, ref = _load(name), ReferenceStep(d)
    K = ref.gains(_tuning(name))
    bad = K.copy()
    bad[1] = math.nan
    _good_ticks(c, ref, K, 5)
    c.reset(ref.x_pred)
    c.set_supervision(u_prev=ref.u_prev)
    held = ref.u_prev
    for i in range(10):
        y = d.C @ ref.x_pred  # the readings the model predicts: within the gate
        sc, uc, _ = c.step(y, bad, 50.0)
        sr, ur, _ = ref.step(y, bad, 50.0)
        assert sc == sr == (BAD_RESULT if i < 9 else FAULT | BAD_RESULT)
        assert ur == (held if i < 9 else 0.0) and uc == pytest.approx(ur, rel=1e-6)
    frozen = c.state()
    y = d.C @ ref.x_pred  # within the gate: only the fault rejects the tick
    for stepper in (c, ref):
        status, u, x_post = stepper.step(y, K, 50.0)
        assert (status, u) == (FAULT | BAD_RESULT, 0.0) and np.all(np.isnan(x_post))
        assert stepper.applied(1.0) == FAULT | BAD_RESULT
    assert np.array_equal(c.state(), frozen)
    clears: tuple[Callable[[Any], Any], ...] = (
        lambda s: s.start([1e-3, 0.0]), lambda s: s.reset(np.zeros(d.n)), lambda s: s.init())
    for clear in clears:
        for stepper in (c, ref):
            for _ in range(10):  # latched again
                stepper.predict(0.0)
            assert stepper.predict(0.0) & FAULT
            assert clear(stepper) in (None, OK)
        assert c.supervision()["fault"] == ref.fault == 0
        assert c.supervision()["n_rej"] == ref.n_rej == 0 == ref.n_sat
        assert ref.u_prev == 0.0 == c.supervision()["u_prev"]


@pytest.mark.parametrize("name", SEFF)
def test_slew_limit(name: str) -> None:
    """``_slew(s, du)``: each good tick's force within u_prev +- du (then +-u_max), the
    time update corrected to it; the ticks it limits count as saturated; a setting kept by
    _start and _reset, cleared by _init; NaN or negative refused."""
    d = seff_design(name)
    c, ref = _load(name), ReferenceStep(d)
    K = ref.gains(_tuning(name))
    for stepper in (c, ref):
        assert stepper.slew(0.05) == OK
        assert stepper.slew(math.nan) == stepper.slew(-1.0) == BAD_INPUT
    assert c.supervision()["du_max"] == pytest.approx(0.05)
    us = []
    for _ in range(30):
        u_before = ref.u_prev
        _good_ticks(c, ref, K, 1, push=8.0)  # a push the slew limit holds back
        us.append(ref.u_prev)
        assert abs(ref.u_prev - u_before) <= 0.05 + 1e-12
    assert ref.n_sat >= 20  # limited: counted
    y = d.C @ ref.x_pred + np.array([2e-7, 8.0])
    u_before = ref.u_prev
    _, u, x_post = ref.step(y, K, 50.0)  # the time update made with the limited force
    assert np.allclose(ref.x_pred, d.A_d @ x_post + d.B_d[:, 0] * u, rtol=1e-13, atol=1e-15)
    assert abs(float(-(K @ x_post)) - u_before) > 0.5  # what the law asked: limited
    assert u == pytest.approx(u_before + math.copysign(0.05, float(-(K @ x_post)) - u_before))
    for stepper in (c, ref):
        stepper.start([0.0, 0.0])
    assert c.supervision()["du_max"] == pytest.approx(0.05) and ref.du_max == 0.05
    c.reset(np.zeros(d.n))
    ref.reset(np.zeros(d.n))
    assert c.supervision()["du_max"] == pytest.approx(0.05) and ref.du_max == 0.05
    c.init()
    ref.init()
    assert c.supervision()["du_max"] == 0.0 == ref.du_max
    assert c.slew(math.inf) == OK and c.supervision()["du_max"] == 0.0  # inf: off


@pytest.mark.parametrize("name", ["seff_spring_f32", HAND3])
def test_the_counts_saturate_and_the_status(name: str) -> None:
    """n_sat stops at 2^32 - 1 (no wrap to 0: a SATURATED device stays SATURATED)."""
    c = _load(name)
    ref = ReferenceStep(seff_design("seff_spring_f32"))
    K = ref.gains(_tuning("seff_spring"))
    c.init()
    c.set_supervision(n_sat=2**32 - 1)
    y = [0.0, 50.0]  # an accelerometer reading within the gate whose force is limited
    status, u, _ = c.step(y, K, 0.01)
    assert abs(u) == pytest.approx(0.01) and status == SATURATED
    assert c.supervision()["n_sat"] == 2**32 - 1


@pytest.mark.parametrize("name", BIC)
def test_bic_init_with_a_nan_latches_a_fault_instead_of_a_nan_filter(name: str) -> None:
    """``bic_f32_init(s, 0, NAN, 0)`` left the filters NaN for ever (every tick status 2);
    now the filters are 0, the step returns FAULT | BAD_INPUT with u = 0 until _start (or
    a finite _init), after which it runs."""
    c, ref = load_bic_step(name), BicReference(bic_design())
    K = ref.all_gains((1.0, 0.01, bic_design().params.k, 0.0, 1.0, 0.0, 0.0))
    for stepper in (c, ref):
        stepper.init(0.0, math.nan, 0.0)
        assert np.array_equal(stepper.state(), np.zeros(4))
        for _ in range(3):
            assert stepper.step([0.0, 0.0], K, 50.0) == (FAULT | BAD_INPUT, 0.0)
        assert stepper.start([1e-3, 1e-3]) == OK
        status, _ = stepper.step([1e-3, 1e-3], K, 50.0)
        assert status == OK
        stepper.init(math.inf, 0.0, 0.0)
        assert stepper.step([0.0, 0.0], K, 50.0)[0] == FAULT | BAD_INPUT
        stepper.init(0.0, 0.0, 0.0)
        assert stepper.step([0.0, 0.0], K, 50.0)[0] == OK


@pytest.mark.parametrize("name", BIC)
def test_bic_rejects_predicts_and_holds_like_the_reference(name: str) -> None:
    """The BIC step against its reference over a motion with a motor-encoder glitch, a NaN
    load reading, a _predict tick, a slew limit and _applied: the same statuses, the held
    force on the rejected ticks, the same filters."""
    d = bic_design()
    c, ref = load_bic_step(name), BicReference(d)
    K = ref.all_gains((1.0, 0.01, d.params.k, 0.0, 1.0, 0.0, 0.0))
    t = np.arange(600) * d.Ts
    xm = 2e-3 * (1.0 - np.cos(2 * np.pi * 1.5 * t))
    xl = 1.8e-3 * (1.0 - np.cos(2 * np.pi * 1.5 * t))
    for stepper in (c, ref):
        stepper.init(0.0, 0.0)
        assert stepper.slew(0.5) == OK
    seen = set()
    for i in range(600):
        y = [xm[i] + (1e-4 if i == 100 else 0.0), math.nan if i == 200 else xl[i]]
        if i == 300:
            assert c.predict(1.0) == ref.predict(1.0) == OK
            continue
        r = [1e-3 * math.sin(2 * math.pi * t[i]), 0.0, 0.0]
        (sc, uc), (sr, ur) = c.step(y, K, 20.0, r), ref.step(y, K, 20.0, r)
        assert sc == sr, (i, sc, sr)
        assert uc == pytest.approx(ur, rel=1e-4, abs=1e-4)
        seen.add(sr)
        if i in (100, 200):
            assert sr == (REJECT_Y0 if i == 100 else REJECT_Y1)
            assert ur == ref.u_prev2  # held: the force of the tick before
        if i == 400:
            assert c.applied(-2.0) == ref.applied(-2.0) == OK
    assert {OK, REJECT_Y0, REJECT_Y1} <= seen
    tol = 1e-10 if c.dtype == np.float64 else 1e-3
    assert np.allclose(c.state(), ref.z, rtol=tol, atol=1e-9)
    assert np.allclose(c.reference_state(), ref.z_r, rtol=tol, atol=1e-9)
