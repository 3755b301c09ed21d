"""Position references (sea_codegen.sim.trajectory): the columns are each other's
derivatives, the ends are at rest, bad values are refused."""

from __future__ import annotations

import numpy as np
import pytest

from sea_codegen.errors import SimulationError
from sea_codegen.sim import trajectory as tj


def _check_derivatives(traj: tj.Trajectory, t: np.ndarray, rtol: float = 1e-4) -> None:
    """Each column is the time derivative of the one before (central differences)."""
    h = 1e-6
    here, up, down = traj(t), traj(t + h), traj(t - h)
    for i in range(tj.N_COLUMNS - 1):
        fd = (up[:, i] - down[:, i]) / (2 * h)
        scale = max(float(np.max(np.abs(here[:, i + 1]))), 1e-12)
        np.testing.assert_allclose(fd, here[:, i + 1], rtol=0, atol=rtol * scale,
                                   err_msg=f"column {i + 1} of {traj.description}")


@pytest.mark.parametrize("seed", range(3))
def test_columns_are_derivatives(seed: int) -> None:
    rng = np.random.default_rng(seed)
    a, b = rng.uniform(-0.01, 0.01, 2)
    t0, T = rng.uniform(0.1, 0.5), rng.uniform(0.1, 1.0)
    # away from the pieces' joints, where the jerk (or a higher derivative) jumps
    t_mj = np.concatenate([rng.uniform(t0 + 0.01, t0 + T - 0.01, 20),
                           rng.uniform(0, t0 - 0.01, 5), rng.uniform(t0 + T + 0.01, 3, 5)])
    _check_derivatives(tj.min_jerk(a, b, t0, T), t_mj)
    t = rng.uniform(0.02, 9.9, 40)
    t = t[np.abs(t - 0.5) > 0.01]
    _check_derivatives(tj.chirp_reference(), t)
    _check_derivatives(tj.sine_reference(float(rng.uniform(0.5, 5)), 2e-3), t)


def test_min_jerk_ends_at_rest() -> None:
    traj = tj.min_jerk(1e-3, 4e-3, 0.5, 0.2)
    r = traj(np.array([0.0, 0.5, 0.6, 0.7, 1.0]))
    np.testing.assert_allclose(r[[0, 1], 0], 1e-3)
    np.testing.assert_allclose(r[[3, 4], 0], 4e-3)
    np.testing.assert_allclose(r[2, 0], 2.5e-3)  # half way at half time
    np.testing.assert_allclose(r[[0, 1, 3, 4], 1:3], 0.0, atol=1e-15)
    assert r[2, 1] == pytest.approx(1.875 * 3e-3 / 0.2)  # peak velocity 15/8 (b-a)/T
    # the jerk is 60 (b - a) / T^3 just after the start: the one jump of the move
    assert traj(np.array([0.5 + 1e-9]))[0, 3] == pytest.approx(60 * 3e-3 / 0.2**3, rel=1e-6)


def test_chirp_starts_at_rest_and_is_the_paper_chirp_after_the_fade() -> None:
    traj = tj.chirp_reference()
    assert np.all(traj(np.array([0.0]))[0, :3] == 0.0)
    t = np.linspace(0.5, 10.0, 500)
    ph = 2 * np.pi * (0.2 * t + 0.5 * (2.8 / 10.0) * t**2)
    np.testing.assert_allclose(traj(t)[:, 0], 3e-3 * np.sin(ph), atol=1e-15)


def test_sampled_reference_follows_a_smooth_signal() -> None:
    t = np.arange(0, 2.0, 1e-3)
    x = 2e-3 * np.sin(2 * np.pi * 1.5 * t)
    traj = tj.sampled_reference(t, x)
    tq = np.linspace(0.2, 1.8, 50)
    w = 2 * np.pi * 1.5
    exact = 2e-3 * np.column_stack([np.sin(w * tq), w * np.cos(w * tq),
                                    -w**2 * np.sin(w * tq), -w**3 * np.cos(w * tq)])
    got = traj(tq)
    for i in range(4):
        np.testing.assert_allclose(got[:, i], exact[:, i], atol=1e-6 * np.max(np.abs(exact[:, i])))
    outside = traj(np.array([-1.0, 5.0]))
    np.testing.assert_allclose(outside[:, 0], [x[0], x[-1]])
    assert np.all(outside[:, 1:] == 0.0)


@pytest.mark.parametrize(("call", "match"), [
    (lambda: tj.min_jerk(0.0, 1e-3, 0.0, 0.0), "T must be finite and > 0"),
    (lambda: tj.min_jerk(float("nan"), 1e-3, 0.0, 0.1), "a must be finite"),
    (lambda: tj.chirp_reference(amplitude=-1e-3), "amplitude must be finite and > 0"),
    (lambda: tj.sine_reference(0.0), "freq_hz must be finite and > 0"),
    (lambda: tj.sampled_reference([0, 1, 2], [0, 0, 0]), "at least 6 samples"),
    (lambda: tj.sampled_reference(np.arange(8.0)[::-1], np.zeros(8)), "increase strictly"),
    (lambda: tj.sampled_reference(np.arange(8.0), [0, 0, np.inf, 0, 0, 0, 0, 0]),
     "must be finite"),
])
def test_bad_trajectories_are_refused(call: object, match: str) -> None:
    with pytest.raises(SimulationError, match=match):
        call()  # type: ignore[operator]
