"""Noise prediction vs simulation, the Sec. 7 loop, max_stable_kdes."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
import pytest

from sea_codegen.analysis import experiments as ex
from sea_codegen.analysis.noise import noise_table
from sea_codegen.design import Design
from sea_codegen.params import SeaParams

SIM = SeaParams.preset("simulation")

U_FACTOR = 1.25
"""Allowed ratio measured/predicted RMS u (slow closed-loop modes: ~40 independent samples
in 9 s, so a 10-20 % sampling error of the RMS is possible)."""
DU_FACTOR = 1.10
"""Allowed ratio for RMS Δu (nearly white: thousands of independent samples)."""


def _within(a: float, b: float, factor: float) -> bool:
    return 1.0 / factor <= a / b <= factor


@pytest.fixture(scope="module")
def rows() -> list[dict[str, Any]]:
    cases = (("k", 1.0, None), ("2k,2Bl", 2.0, 2.0))
    return noise_table(Design(SIM), seed=1, cases=cases)


def test_dithered_noise_matches_prediction(rows: list[dict[str, Any]]) -> None:
    assert len(rows) == 5  # k: BIC, BIC-AF, SEFF; 2k,2Bl: BIC-AF, SEFF
    for r in rows:
        assert _within(r["u_rms_dith"], r["u_rms_pred"], U_FACTOR), r
        assert _within(r["du_rms_dith"], r["du_rms_pred"], DU_FACTOR), r
        # the bound has teeth: a prediction for twice the noise std would fail it
        assert not _within(r["du_rms_dith"], 2.0 * r["du_rms_pred"], DU_FACTOR)


def test_quantised_encoders_stick(rows: list[dict[str, Any]]) -> None:
    """Quantisation of a plant at rest is not white noise: BIC / BIC-AF read a constant.
    SEFF moves the motor through its accelerometer-driven estimate, and the quantised run
    agrees with the white-noise prediction."""
    for r in rows:
        if r["controller"] in ("BIC", "BIC-AF"):
            assert r["u_rms_meas"] == 0.0 < r["u_rms_pred"]
        else:
            assert _within(r["du_rms_meas"], r["du_rms_pred"], DU_FACTOR)


def _energy(x: np.ndarray, p: SeaParams, k_env: float) -> np.ndarray:
    return np.asarray(0.5 * (p.M_m * x[:, 0] ** 2 + p.M_l * x[:, 2] ** 2
                             + p.k * (x[:, 1] - x[:, 3]) ** 2 + k_env * x[:, 3] ** 2))


def test_contact_loop_controller_off_decays() -> None:
    """run_in_contact (the noise study's loop) with the controller off: a passive plant
    against a spring-damper loses energy."""
    setup = ex.ExperimentSetup.default()
    design, _ = ex.tuned_experiment_design("SEFF", setup, setup.params.k)
    stepper, K = ex.reference_stepper(design)
    run = ex.run_in_contact("SEFF", stepper, K, setup.params, duration=3.0, env=setup.env,
                            x0=(0.0, 2e-3, 0.0, -1e-3), controller_on=False)
    assert run.stable and np.all(run.u == 0.0)
    E = _energy(run.x, setup.params, setup.env.k_env)
    # passive plant + spring-damper environment: energy never grows, and decays
    assert np.all(np.diff(E) <= 1e-9 * E[0])
    assert E[-1] < 1e-6 * E[0]
    # f_ext is the environment's force on the tick's state
    np.testing.assert_allclose(run.f_ext, setup.env.k_env * run.x[:, 3]
                               + setup.env.b_env * run.x[:, 2], rtol=1e-12, atol=1e-15)


def test_experiment_run_follows_the_reference_through_the_contact() -> None:
    """Sec. 7 as the paper runs it: the chirp is the step's reference, the environment is
    fixed to the ground; the load follows x_lr as the springs share it,
    x_l / x_lr ≈ k_des / (k_des + k_env), within what the exact target does."""
    setup = ex.ExperimentSetup.default()
    design, rho = ex.tuned_experiment_design("BIC-AF", setup, setup.params.k)
    assert rho < 1.0
    run = ex.experiment_run(design, setup, duration=4.0, backend="numpy")
    assert run.stable and run.x_lr is not None
    ratio = np.max(np.abs(run.x[:, 3])) / np.max(np.abs(run.x_lr[:, 0]))
    expect = setup.params.k / (setup.env.k_env + setup.params.k)
    assert 0.95 * expect < ratio < 1.05 * expect
    e = run.x[500:, 3] - run.x_lr[500:, 0]
    ideal = ex.ideal_tracking_error(design, setup.env, run.t, run.x_lr[:, 0])[500:]
    assert ex.rms(e) == pytest.approx(ex.rms(ideal), rel=0.02)
    # the ideal error is not zero: the contact takes its share
    assert ex.rms(ideal) > 0.1 * ex.rms(run.x_lr[500:, 0])


def test_sec7_table_rows() -> None:
    rows = ex.sec7_table(multiples=(1.0, 2.0), controllers=("BIC", "SEFF"), duration=2.0,
                         backend="numpy")
    assert [(r.controller, r.k_multiple) for r in rows] == [
        ("BIC", 1.0), ("SEFF", 1.0), ("SEFF", 2.0)]  # BIC up to k only
    for r in rows:
        assert r.stable and r.passive and abs(r.k_err_pct) < 1.0, r
        assert r.tracking_rms == pytest.approx(r.tracking_target, rel=0.05), r


def test_bic_af_at_2k_is_destabilised_by_a_stiff_passive_environment() -> None:
    """What 'BIC-AF cannot reach 2k' can mean: its tuned 2k loop is stable in the soft
    contact of Sec. 7 but not passive, and a stiff wall (k_env = 1.6e5 N/m) destabilises
    it, in the sampled loop and in time; SEFF at 2k (passive) is stable against every
    environment of the grid."""
    setup = ex.ExperimentSetup.default()
    k_envs, b_envs = np.geomspace(1e2, 1e6, 21), (0.0, 1.0, 5.0)
    af, _ = ex.tuned_experiment_design("BIC-AF", setup, 2 * setup.params.k)
    seff, _ = ex.tuned_experiment_design("SEFF", setup, 2 * setup.params.k)
    assert ex.environment_scan(af, k_envs, b_envs)[0][0] > 1.0
    assert ex.environment_scan(seff, k_envs, b_envs)[0][0] < 1.0
    wall = dataclasses.replace(setup, env=ex.Environment(k_env=1.6e5, b_env=0.0))
    assert not ex.experiment_run(af, wall, duration=3.0, backend="numpy").stable
    assert ex.experiment_run(seff, wall, duration=3.0, backend="numpy").stable


K_ID_REL = 0.01
"""Allowed relative error of the stiffness a stable trial identifies against its k_des
(measured, seed 0, 1.5 s: at most 0.24 %, BIC at 2k; 4x margin)."""


@pytest.mark.parametrize("kind", ["BIC", "BIC-AF", "SEFF"])
def test_max_stable_kdes_returns_value(kind: str) -> None:
    k = SeaParams.preset("experiment").k
    best, trials = ex.max_stable_kdes(kind, multiples=(1.0, 2.0), duration=1.5)
    assert [t.k_multiple for t in trials] == [1.0, 2.0]
    # the promise: the largest stable k_des of the trials (0.0 if none)
    assert best == max((t.k_multiple * k for t in trials if t.stable), default=0.0)
    # k_des = k is within reach of every controller
    assert trials[0].stable, trials[0]
    assert best in (k, 2.0 * k)
    for t in trials:
        if t.stable:
            assert math.isfinite(t.u_rms) and math.isfinite(t.du_rms)
            assert t.k_identified == pytest.approx(t.k_multiple * k, rel=K_ID_REL), t
