"""Noise prediction vs simulation, the Sec. 7 loop, max_stable_kdes."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from sea_codegen.analysis import experiments as ex
from sea_codegen.analysis.noise import noise_table
from sea_codegen.numeric.design import Design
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


def test_experiment_loop_controller_off_decays() -> None:
    setup = ex.ExperimentSetup.default()
    design, _ = ex.tuned_experiment_design("SEFF", setup, setup.params.k)
    run = ex.experiment_run(design, setup, controller_on=False, with_reference=False,
                            x0=(0.0, 2e-3, 0.0, -1e-3), duration=3.0)
    assert run.stable and np.all(run.u == 0.0)
    E = _energy(run.x, setup.params, setup.env.k_env)
    # passive plant + spring-damper environment: energy never grows, and decays
    assert np.all(np.diff(E) <= 1e-9 * E[0])
    assert E[-1] < 1e-6 * E[0]
    # f_ext is the environment's force on the tick's state
    np.testing.assert_allclose(run.f_ext, setup.env.k_env * run.x[:, 3]
                               + setup.env.b_env * run.x[:, 2], rtol=1e-12, atol=1e-15)


def test_experiment_run_renders_stiffness() -> None:
    setup = ex.ExperimentSetup.default()
    design, rho = ex.tuned_experiment_design("BIC-AF", setup, setup.params.k)
    assert rho < 1.0
    run = ex.experiment_run(design, setup, duration=4.0)
    assert run.stable
    # the load follows the chirp through the soft environment: x_l ≈ k_env/(k_env+k_des)
    ratio = np.max(np.abs(run.x[:, 3])) / np.max(np.abs(run.x_r))
    expect = setup.env.k_env / (setup.env.k_env + setup.params.k)
    assert 0.7 * expect < ratio < 1.3 * expect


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
