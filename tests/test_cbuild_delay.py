"""The delay-aware step (issue 26 item 3) on the host: a design that declares
``[hardware] delay`` generates a step whose model has the force of the tick before act
until the delay and which computes its force from the state predicted to the instant the
force acts. The C (cffi, double and float32) against the NumPy reference
(:class:`sea_codegen.reference.ReferenceStep`), and the reference against the split
sample it is built from (:func:`sea_codegen.numeric.estimator.split_input`): one tick,
``_applied``, ``_predict`` and a rejected tick (the held force), the known-answer
self-test; the paper's step where nothing is declared."""

from __future__ import annotations

import functools
from typing import Any

import numpy as np
import pytest

from sea_codegen.codegen.backend import load_design_step
from sea_codegen.codegen.paths import generated_dir_for, paper_generated_dir
from sea_codegen.design import Controller, Design, Hardware
from sea_codegen.laws import SEFF_SPRING, SEFF_VOIGT
from sea_codegen.numeric import baked
from sea_codegen.params import SeaParams
from sea_codegen.reference import OK, REJECT_Y1, ReferenceStep, step_error_bound

SIM = SeaParams.preset("simulation")
TS = 1e-3


@functools.cache
def design(delay: float, voigt: bool = False) -> Design:
    law = SEFF_VOIGT if voigt else SEFF_SPRING
    return Design(SIM, Controller(law, 2 * SIM.k, P=4000.0, D=60.0,
                                  b_des=9.866 if voigt else None),
                  hardware=Hardware(delay=delay))


def _state(rng: np.random.Generator, n: int) -> np.ndarray:
    return np.asarray(rng.normal(size=n) * np.r_[0.01, 1e-3, 0.01, 1e-3, 2.0, 20.0][:n],
                      dtype=np.float64)


@pytest.mark.parametrize(("delay", "voigt"), [(4e-4, False), (TS, False), (7e-4, True)])
def test_the_reference_tick_is_the_split_sample(delay: float, voigt: bool) -> None:
    """One good tick: u = -K x_tau with x_tau = A_tau x_post + G_tau u_prev (the state
    when the force acts), the next a-priori state A_d x_post + B_old u_prev + B_new u;
    u_prev becomes u. Without the prediction (u from x_post) or with the time update of
    the paper's step the numbers differ by far more than rounding."""
    d = design(delay, voigt)
    sd = baked.seff_step(d)
    assert sd.delay == delay and sd.split is not None
    K = baked.gains(d)
    ref = ReferenceStep(sd)
    rng = np.random.default_rng(5)
    x0 = _state(rng, sd.n)
    ref.reset(x0)
    ref.u_prev = 2.5
    y = sd.C @ x0 + np.array([2e-7, 0.03])
    status, u, x_post = ref.step(y, K, 1e3)
    assert status == OK
    x_tau = sd.split.A_tau @ x_post + sd.split.G_tau[:, 0] * 2.5
    assert u == pytest.approx(-K @ x_tau, rel=1e-12)
    assert abs(u - (-K @ x_post)) > 1e-6 * abs(u)  # (1e-4 to 1e-2 here)
    model = sd.A_d @ x_post + sd.B_old[:, 0] * 2.5 + sd.B_new[:, 0] * u
    scale = np.abs(sd.A_d) @ np.abs(x_post) + np.abs(sd.B_d[:, 0]) * (2.5 + abs(u))
    assert np.all(np.abs(ref.x_pred - model) <= 1e-13 * scale)
    paper = sd.A_d @ x_post + sd.B_d[:, 0] * u
    assert np.max(np.abs(paper - model) / scale) > 1e-4
    assert ref.u_prev == u


def _c(delay: float, precision: str) -> Any:
    return load_design_step(design(delay), precision)  # type: ignore[arg-type]


@pytest.mark.parametrize("precision", ["double", "float"])
@pytest.mark.parametrize("delay", [4e-4, TS])
def test_the_c_step_is_the_reference(delay: float, precision: str) -> None:
    """The generated delay-aware step against the reference from 60 random states and
    held forces: every status equal, u and the next state within the error bound of the
    arithmetic (step_error_bound with u_prev; measured: at most 0.1 of it)."""
    d = design(delay)
    sd = baked.seff_step(d)
    K = baked.gains(d)
    c = _c(delay, precision)
    assert c.self_test() == 0
    f32 = precision == "float"
    unit = 2.0**-24 if f32 else 2.0**-53
    rng = np.random.default_rng(11)
    worst = 0.0
    for _ in range(60):
        x0, up = _state(rng, sd.n), float(rng.normal() * 3.0)
        y = sd.C @ x0 + rng.normal(size=2) * np.array([1e-6, 0.1])
        if f32:  # the float32 step's inputs, exactly
            x0, up, y = (np.float32(x0).astype(float), float(np.float32(up)),
                         np.float32(y).astype(float))
        ref = ReferenceStep(sd, x0)
        ref.u_prev = up
        c.reset(x0)
        c.set_supervision(u_prev=up)
        s_ref, u_ref, x_post = ref.step(y, K, 1e3)
        s_c, u_c, _ = c.step(y, K, 1e3)
        assert s_c == s_ref == OK
        b = step_error_bound(sd, x0, y, K, x_post, u_ref, unit=unit, u_prev=up)
        worst = max(worst, abs(u_c - u_ref) / b.u,
                    float(np.max(np.abs(c.state() - ref.x_pred) / b.x_pred)))
    assert worst <= 1.0
    assert c.supervision()["u_prev"] == pytest.approx(u_c, rel=1e-6)


@pytest.mark.parametrize("delay", [4e-4, TS])
def test_a_rejected_tick_applied_and_predict_know_the_delay(delay: float) -> None:
    """The held force of a rejected tick, _applied and _predict advance the state with
    the force of the tick before for the part of the sample before the delay (B_old
    u_prev) and the new one after it (B_new): C (double) and reference alike."""
    d = design(delay)
    sd = baked.seff_step(d)
    K = baked.gains(d)
    c = _c(delay, "double")
    x0 = _state(np.random.default_rng(2), sd.n)
    ref = ReferenceStep(sd, x0)
    c.reset(x0)
    ref.u_prev = 4.0
    c.set_supervision(u_prev=4.0)
    bad = sd.C @ x0 + np.array([0.0, np.nan])
    assert ref.step(bad, K, 3.0)[:2] == c.step(bad, K, 3.0)[:2] == (REJECT_Y1, 3.0)
    held = sd.A_d @ x0 + sd.B_old[:, 0] * 4.0 + sd.B_new[:, 0] * 3.0
    np.testing.assert_allclose(ref.x_pred, held, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(c.state(), ref.x_pred, rtol=1e-12, atol=1e-15)
    before = ref.x_pred.copy()
    assert ref.applied(-1.0) == c.applied(-1.0) == OK  # the plant got -1 N, not 3 N
    np.testing.assert_allclose(ref.x_pred, before + sd.B_new[:, 0] * (-4.0), rtol=1e-12,
                               atol=1e-15)
    np.testing.assert_allclose(c.state(), ref.x_pred, rtol=1e-12, atol=1e-15)
    before = ref.x_pred.copy()
    assert ref.predict(2.0) == c.predict(2.0) == OK
    np.testing.assert_allclose(
        ref.x_pred, sd.A_d @ before + sd.B_old[:, 0] * -1.0 + sd.B_new[:, 0] * 2.0,
        rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(c.state(), ref.x_pred, rtol=1e-12, atol=1e-15)
    # a good tick through the slew limit: the time update corrected by B_new du
    assert ref.slew(0.5) == c.slew(0.5) == OK
    y = sd.C @ ref.x_pred
    s_ref, u_ref, _ = ref.step(y, K, 1e3)
    s_c, u_c, _ = c.step(y, K, 1e3)
    assert s_ref == s_c == OK and u_ref == u_c
    assert abs(u_ref - 2.0) == pytest.approx(0.5)  # u_prev (2 N, _predict's) +- du_max
    np.testing.assert_allclose(c.state(), ref.x_pred, rtol=1e-12, atol=1e-15)
    if delay == TS:  # a whole tick: the force of this tick does not act within it
        assert not sd.B_new.any()


def test_no_delay_declared_is_the_papers_step() -> None:
    """A design with a force loop or friction but no delay generates the paper's C (the
    committed generated/); a delay gives other C."""
    bench = Design(SIM, hardware=Hardware(force_bandwidth=800.0, coulomb_m=0.5))
    assert baked.seff_step(bench).split is None
    assert generated_dir_for(bench) == paper_generated_dir()
    assert generated_dir_for(Design(SIM, hardware=Hardware(delay=2e-4))) != \
        paper_generated_dir()
