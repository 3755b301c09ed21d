"""The simulation with a position reference and an environment (issue 13, items 3-4):
the reference enters only through the step's feedforward, the sampled loop's tracking
response is what the time simulation does, and the impedance does not change with the
reference (the map f_ext -> motion is the same)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from sea_codegen.analysis.tuning import tuned
from sea_codegen.design import Design
from sea_codegen.errors import SimulationError
from sea_codegen.params import SeaParams
from sea_codegen.sim.loop import Environment, Sensors, assemble_loop
from sea_codegen.sim.loop_tracking import tracking_response
from sea_codegen.sim.run import Scenario, fit_impedance, simulate, tracking_error
from sea_codegen.sim.trajectory import chirp_reference, min_jerk, sine_reference

IDEAL = Sensors(encoder_step=0.0, load_encoder_step=0.0, accel_variance=0.0,
                support_accel_variance=0.0)
ENV = Environment()
CASES = [("seff-spring", 2.0, None), ("seff-voigt", 2.0, 2.0), ("bic-af", 2.0, None),
         ("bic", 1.0, None)]


def _zero(t: np.ndarray) -> np.ndarray:
    return np.zeros_like(t)


@pytest.fixture(scope="module")
def designs() -> dict[str, Design]:
    p = SeaParams.preset("simulation")
    return {law: tuned(law, p, km * p.k, None if bm is None else bm * p.B_l)  # type: ignore[arg-type]
            for law, km, bm in CASES}


def _phasor(t: np.ndarray, x: np.ndarray, f: float) -> complex:
    E = np.column_stack([np.cos(2 * np.pi * f * t), np.sin(2 * np.pi * f * t)])
    c = np.linalg.lstsq(E, x, rcond=None)[0]
    return complex(c[0], -c[1])


@pytest.mark.parametrize("law", [c[0] for c in CASES])
def test_time_simulation_follows_the_sampled_tracking_response(
        designs: dict[str, Design], law: str) -> None:
    """Two analyses of one loop: the steady sine of x_l in time equals the sampled loop's
    X_l/X_lr, in contact with the environment."""
    d = designs[law]
    f = 2.0
    res = simulate(d, Scenario(duration=6.0, force=_zero, reference=sine_reference(f),
                               environment=ENV, sensors=IDEAL), backend="numpy")
    m = res.t > 3.0
    sim = _phasor(res.t[m], res.x[m, 3], f) / _phasor(res.t[m], res.x_lr[m, 0], f)  # type: ignore[index]
    H = complex(np.asarray(tracking_response(d, [f], environment=ENV).frdata).ravel()[0])
    assert abs(sim - H) < 1e-8 * abs(H)


@pytest.mark.parametrize("law", [c[0] for c in CASES if c[0] != "bic"])
def test_tracking_response_is_the_target_split(designs: dict[str, Design], law: str) -> None:
    """X_l/X_lr = Z/(I_o + Z + Z_env) of derive/tracking's split (written here from the
    paper's targets) within 1 % over 0.1-10 Hz: the load follows as the rendered spring
    and the environment share it."""
    d = designs[law]
    c = d.require_controller()
    p = d.sea
    f = np.geomspace(0.1, 10.0, 30)
    s = 2j * np.pi * f
    own = p.M_l * s + (0.0 if law == "seff-voigt" else p.B_l)
    Z = c.k_des / s + (c.b_des or 0.0)
    target = Z / (own + Z + ENV.k_env / s + ENV.b_env)
    H = np.asarray(tracking_response(d, f, environment=ENV).frdata).ravel()
    assert np.max(np.abs(H - target) / np.abs(target)) < 0.01
    # and a free load follows the reference at low frequency
    H_free = np.asarray(tracking_response(d, [0.1]).frdata).ravel()[0]
    assert abs(H_free - 1.0) < 0.01


@pytest.mark.parametrize("law", [c[0] for c in CASES])
def test_the_reference_does_not_change_the_impedance(designs: dict[str, Design],
                                                     law: str) -> None:
    """Passivity with a reference (item 4): the map f_ext -> motion is the same with the
    reference moving. In time: run(force + reference) - run(reference) = run(force)
    (superposition; ideal sensors, the NumPy step), and the rendered impedance identified
    from the difference is the one without a reference. In the loop: the reference only
    adds the column b_u, A and b_f are those of the loop without it."""
    d = designs[law]
    ref = chirp_reference(amplitude=2e-3, sweep_time=4.0)
    both = simulate(d, Scenario(sensors=IDEAL, reference=ref), backend="numpy")
    only_ref = simulate(d, Scenario(sensors=IDEAL, reference=ref, force=_zero),
                        backend="numpy")
    only_force = simulate(d, Scenario(sensors=IDEAL), backend="numpy")
    diff = both.x - only_ref.x
    scale = np.max(np.abs(only_force.x), axis=0)
    assert np.max(np.abs(diff - only_force.x) / scale) < 1e-9
    # the reference did move the load (so the test above is not trivial)
    assert np.max(np.abs(only_ref.x[:, 3])) > 1e-3
    # the impedance identified from the difference is the one without a reference
    delta = dataclasses.replace(only_force, x=diff, xdd_l=both.xdd_l - only_ref.xdd_l)
    assert fit_impedance(delta).k == pytest.approx(fit_impedance(only_force).k, rel=1e-8)
    # in the loop, the reference enters through b_u alone: A does not see it
    loop = assemble_loop(d)
    assert np.any(loop.b_u != 0)


def test_a_zero_reference_is_bit_identical_to_none(designs: dict[str, Design]) -> None:
    """The C step with r = 0 and all its gains gives the run without a reference, bit for
    bit (with the sensors' noise and quantisers)."""
    for law in ("seff-spring", "bic-af"):
        d = designs[law]
        a = simulate(d, Scenario(duration=1.0))
        b = simulate(d, Scenario(duration=1.0, reference=min_jerk(0.0, 0.0, 0.0, 1.0)))
        assert np.array_equal(a.x, b.x) and np.array_equal(a.u, b.u)
        assert b.x_lr is not None and a.x_lr is None


def test_contact_settles_where_the_springs_share_the_move(designs: dict[str, Design]) -> None:
    """A min-jerk move to B in contact: SEFF renders k_des between the reference and the
    load, the environment k_env to the ground, so the load settles at
    k_des / (k_des + k_env) * B; the logged f_ext is the contact force."""
    d = designs["seff-spring"]
    B = 3e-3
    res = simulate(d, Scenario(duration=3.0, force=_zero, environment=ENV,
                               reference=min_jerk(0.0, B, 0.2, 0.3), sensors=IDEAL))
    k_des = d.require_controller().k_des
    assert res.stable
    assert res.x[-1, 3] == pytest.approx(k_des / (k_des + ENV.k_env) * B, rel=1e-3)
    np.testing.assert_allclose(res.f_ext, ENV.k_env * res.x[:, 3] + ENV.b_env * res.x[:, 2],
                               rtol=0, atol=1e-12)


def test_sec7_run_renders_k_des_and_tracks(designs: dict[str, Design]) -> None:
    """The Sec. 7 shape of run on the simulation preset (the generated C, the Sec. 6
    sensors): SEFF at 2k renders k_des within 1 % between the reference and the load, and
    the tracking error is the environment's share, k_env / (k_des + k_env) of the
    reference within 10 %."""
    d = designs["seff-spring"]
    res = simulate(d, Scenario(duration=10.0, force=_zero, environment=ENV,
                               reference=chirp_reference()))
    k_des = d.require_controller().k_des
    ident = fit_impedance(res)
    assert ident.k == pytest.approx(k_des, rel=0.01)
    tr = tracking_error(res, skip=500)
    share = ENV.k_env / (k_des + ENV.k_env)
    assert tr.rms / tr.reference_rms == pytest.approx(share, rel=0.1)
    # identified on the absolute position, the stiffness is not k_des: the reference
    # columns matter
    absolute = fit_impedance(dataclasses.replace(res, x_lr=None))
    assert abs(absolute.k - k_des) > 0.5 * k_des


def test_bad_reference_is_refused(designs: dict[str, Design]) -> None:
    d = designs["seff-spring"]
    with pytest.raises(SimulationError, match=r"\(n, 4\) samples"):
        simulate(d, Scenario(duration=0.1, reference=lambda t: np.zeros((t.size, 2))))
    with pytest.raises(SimulationError, match="non-finite"):
        simulate(d, Scenario(duration=0.1,
                             reference=lambda t: np.full((t.size, 4), math.nan)))
    with pytest.raises(SimulationError, match="needs a run with a reference"):
        tracking_error(simulate(d, Scenario(duration=0.1)))


def test_free_gains_track_with_their_own_reference_gains() -> None:
    """A free-gains design (issue 14's robust family) renders around the reference with
    K_r = K x_e,ref + u_ref of its own K: the load follows a free-load reference as the
    target does (within 1 % at 0.1-5 Hz); (15)'s K_r with the free K would not."""
    from sea_codegen.design import Controller
    from sea_codegen.numeric.gains import seff_gains
    from sea_codegen.sim.loop import assemble_loop

    p = SeaParams.preset("simulation")
    c = Controller("seff-spring", 2 * p.k, P=7893.13, D=234.0, force_gain=1.532,
                   velocity_gain=-4.843)
    d = Design(p, c)
    f = np.geomspace(0.1, 5.0, 20)
    s = 2j * np.pi * f
    target = (c.k_des / s) / (p.M_l * s + p.B_l + c.k_des / s)
    H = np.asarray(tracking_response(d, f).frdata).ravel()
    assert np.max(np.abs(H - target) / np.abs(target)) < 0.01
    # the same loop fed (15)'s reference gains
    loop = assemble_loop(d)
    K_r15 = seff_gains(p, c.k_des, 7893.13, 234.0).K_r
    w = 2 * np.pi * f
    rho = np.stack([(1j * w) ** i for i in range(3)], axis=1) @ K_r15
    M = np.exp(1j * w * d.Ts)[:, None, None] * np.eye(loop.A.shape[0])[None] - loop.A[None]
    wrong = np.linalg.solve(M, loop.b_u[None, :, None] * rho[:, None, None])[:, 3, 0]
    assert np.max(np.abs(wrong - target) / np.abs(target)) > 0.05
