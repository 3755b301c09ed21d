"""The fast paths of the tuner and the BIC design give the numbers of the plain ones, bit
for bit (Table 2 must not move): loop_radius, predict_noise_and_jitter, the cached forced
response of loop_impedance, evaluate's duplicate parameter sets, _cont2discrete, the
loop's cached frames, numeric/fastlinalg against NumPy and SciPy, Controller.retuned and
Design.with_controller against dataclasses.replace."""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
import pytest
import scipy.linalg
import scipy.signal

from sea_codegen.analysis import fidelity
from sea_codegen.analysis.tuning import default_tuning
from sea_codegen.design import Controller, Design
from sea_codegen.errors import NumericalError, ParameterError
from sea_codegen.numeric import baked, fastlinalg, steps
from sea_codegen.params import SeaParams, box_corners
from sea_codegen.plant import numeric_plant, transition
from sea_codegen.sim import frames
from sea_codegen.sim import loop as lp
from sea_codegen.sim import loop_noise as ln

SIM = SeaParams.preset("simulation")
CASES = [("seff-spring", 2.0, None), ("seff-voigt", 0.5, 0.5), ("bic-af", 1.0, None),
         ("bic", 0.5, None)]


def _design(law: str, kf: float, bf: float | None) -> Design:
    P, D = default_tuning(SIM, 12.0, 0.7)
    ctrl = Controller(law=law, k_des=kf * SIM.k, b_des=None if bf is None else bf * SIM.B_l)  # type: ignore[arg-type]
    return Design(SIM).with_controller(ctrl.retuned(P, D))


@pytest.mark.parametrize(("law", "kf", "bf"), CASES)
def test_fast_paths_give_the_same_numbers(law: str, kf: float, bf: float | None) -> None:
    d = _design(law, kf, bf)
    K = baked.gains(d)
    for s in (1.0, 2.0, 0.5):
        assert lp.loop_radius(d, gain_scale=s, gains=K) == lp.assemble_loop(
            d, gain_scale=s, gains=K).spectral_radius
    loop = lp.assemble_loop(d, gains=K)
    assert ln.predict_noise_and_jitter(loop) == (*ln.predict_noise(loop),
                                                 ln.predict_jitter(loop))
    # the forced response, cached, against the formula computed afresh
    w = np.logspace(-1, 3, 40)
    p = numeric_plant(SIM)
    eye4 = np.eye(4)[None]
    rhs = (np.exp(1j * w * d.Ts)[:, None, None] * eye4 - transition(SIM, d.Ts)[None]) @ p.B_f
    forced = np.linalg.solve(1j * w[:, None, None] * eye4 - p.A[None], rhs[:, :, None])
    b = np.tile(loop.direct.astype(complex), (len(w), 1))
    b[:, :4] += forced[:, :, 0]
    Mz = np.exp(1j * w * d.Ts)[:, None, None] * np.eye(loop.A.shape[0])[None] - loop.A[None]
    want = -1.0 / np.linalg.solve(Mz, b[:, :, None])[:, 2, 0]
    assert np.array_equal(lp.loop_impedance(loop, SIM, w), want)
    # box_corners without uncertainty gives the nominal set twice: taken once, same result
    twice = box_corners(SIM, {})
    assert len(twice) == 2 and twice[0] == twice[1]
    assert fidelity.evaluate(d, twice, (0.1, 10.0), noise=True, gain_margin=2.0) == \
        fidelity.evaluate(d, twice[:1], (0.1, 10.0), noise=True, gain_margin=2.0)


@pytest.mark.parametrize("method", ["bilinear", "zoh", "foh"])
@pytest.mark.parametrize(("Ts", "cutoff"), [(1e-3, 100.0), (5e-4, 50.0), (2e-3, 237.0)])
def test_cont2discrete_is_scipys(method: str, Ts: float, cutoff: float) -> None:
    tau = 1.0 / (2.0 * np.pi * cutoff)
    A, B, C, D = steps._differentiator_chain(tau, 3)
    A = scipy.linalg.block_diag(A, -1.0 / tau)
    B = np.vstack([B, [[1.0 / tau]]])
    C = np.hstack([C, np.zeros((3, 1))])
    want = scipy.signal.cont2discrete((A, B, C, D), Ts, method=method)[:4]
    got = steps._cont2discrete(A, B, C, D, Ts, method)
    if method == "foh":  # SciPy's own
        assert all(np.array_equal(g, w_) for g, w_ in zip(got, want, strict=True))
    else:  # the machine-independent solves and exponential (numeric/exact.py): SciPy's
        # numbers to its rounding
        for g, w_ in zip(got, want, strict=True):
            np.testing.assert_allclose(g, w_, rtol=1e-12, atol=1e-12 * np.max(np.abs(w_)))


def _plain_assemble(design: Design, plant: SeaParams, environment: lp.Environment | None,
                    gain_scale: float) -> lp.Loop:
    """The assembly as it was before the frames (sim/loop.py at 0ff4220), verbatim."""
    from sea_codegen.plant import held_over_sample

    c = design.require_controller()
    sensors = lp.Sensors()
    env = None if environment is None else environment.pair
    Phi, Gu_s, Gf_s = held_over_sample(plant, design.Ts, lp.LOOP_SUBSTEPS, env)
    Gu, Gf = Gu_s[:, None], Gf_s.sum(axis=0)
    p = numeric_plant(plant)
    if c.is_seff:
        d = baked.seff_step(design)
        K = gain_scale * baked.gains(design)[None, :]
        Cp = np.zeros((2, 4))
        Cp[0, 1] = 1.0
        Cp[1] = p.C[1] if environment is None else p.C[1] + p.D_f[1] * environment.row
        G = np.eye(d.n) - d.M @ d.C
        H = d.M @ Cp
        AK, GuK = d.A_d - d.B_d @ K, Gu @ K
        A = np.block([[Phi - GuK @ H, -GuK @ G], [AK @ H, AK @ G]])
        B_v = np.concatenate([-Gu @ K @ d.M, AK @ d.M])
        C_u = np.concatenate([-K @ H, -K @ G], axis=1)
        D_u = -K @ d.M
        direct = np.concatenate([-(Gu @ (K @ d.M @ p.D_f)), AK @ d.M @ p.D_f])
        d_f = float((-K @ d.M @ p.D_f)[0])
        V = np.diag([sensors.encoder_step**2 / 12, sensors.accel_variance])
        b_u = np.concatenate([Gu[:, 0], d.B_d[:, 0]])
    else:
        bd = baked.bic_step(design)
        Kb = gain_scale * baked.gains(design)[None, :]
        Cy = np.zeros((2, 4))
        Cy[0, 1] = Cy[1, 3] = 1.0
        A = np.block([[Phi - Gu @ Kb @ bd.D_sig @ Cy, -Gu @ Kb @ bd.C_sig],
                      [bd.B_z @ Cy, bd.A_z]])
        B_v = np.concatenate([-Gu @ Kb @ bd.D_sig, bd.B_z])
        C_u = np.concatenate([-Kb @ bd.D_sig @ Cy, -Kb @ bd.C_sig], axis=1)
        D_u = -Kb @ bd.D_sig
        direct = np.zeros(A.shape[0])
        d_f = 0.0
        V = np.diag([sensors.encoder_step**2 / 12, sensors.load_encoder_step**2 / 12])
        b_u = np.concatenate([Gu[:, 0], np.zeros(bd.n)])
    b_f = direct + np.concatenate([Gf, np.zeros(A.shape[0] - 4)])
    return lp.Loop(A=A, b_f=b_f, direct=direct, B_v=B_v, C_u=C_u, d_f=d_f, D_u=D_u, V=V,
                   Ts=design.Ts, b_u=b_u)


@pytest.mark.parametrize(("law", "kf", "bf"), CASES)
@pytest.mark.parametrize("env", [None, lp.Environment()])
def test_the_cached_frames_give_the_plain_assembly(law: str, kf: float, bf: float | None,
                                                    env: lp.Environment | None) -> None:
    d = _design(law, kf, bf)
    for plant in (SIM, SIM.scaled(k=1.1, M_l=0.9)):
        radii = []
        for s in (1.0, 1.25, 0.8):
            want = _plain_assemble(d, plant, env, s)
            radii.append(float(np.max(np.abs(np.linalg.eigvals(want.A)))))
            got = lp.assemble_loop(d, plant, env, gain_scale=s)
            for name in ("A", "b_f", "direct", "B_v", "C_u", "D_u", "V", "b_u"):
                assert np.array_equal(getattr(got, name), getattr(want, name)), name
            assert got.d_f == want.d_f and got.Ts == want.Ts
            assert got.spectral_radius == float(np.max(np.abs(np.linalg.eigvals(want.A))))
            assert lp.loop_radius(d, plant, env, gain_scale=s) == got.spectral_radius
        # the loops of several gain scales as one stack: each one's numbers
        assert lp.loop_radii(d, plant, env, (1.0, 1.25, 0.8)) == radii
    # the frame is built once per design and plant, and read-only
    f = frames.loop_frame(d, SIM, None)
    assert frames.loop_frame(d.with_controller(d.require_controller().retuned(1.0, 2.0)),
                             SIM, None) is f
    assert not f.Gf.flags.writeable


@pytest.mark.parametrize(("law", "kf", "bf"), CASES)
def test_fast_linear_algebra_is_numpys_and_scipys(law: str, kf: float, bf: float | None
                                                  ) -> None:
    loop = lp.assemble_loop(_design(law, kf, bf))
    rng = np.random.default_rng(7)
    mats = [loop.A, numeric_plant(SIM).A, np.diag([0.5, -0.25, 0.0]), np.eye(4),
            rng.normal(size=(6, 6)), np.array([[0.0, 1.0], [-1.0, 0.0]])]
    for a in mats:
        want = np.linalg.eigvals(a)
        got = fastlinalg.eigvals(a)
        assert got.dtype == want.dtype and np.array_equal(got, want)
        assert fastlinalg.spectral_radius(a) == float(np.max(np.abs(want)))
        assert fastlinalg.spectral_radii(np.stack([a, 0.5 * a, a.T])) == [
            float(np.max(np.abs(np.linalg.eigvals(m)))) for m in (a, 0.5 * a, a.T)]
        _, (scale, _) = scipy.linalg.matrix_balance(a, permute=False, separate=True)
        assert np.array_equal(fastlinalg.balance_scaling(a), scale)
    with pytest.raises(np.linalg.LinAlgError, match="infs or NaNs"):
        fastlinalg.eigvals(np.array([[1.0, np.nan], [0.0, 1.0]]))
    with pytest.raises(NumericalError, match="infs or NaNs"):  # and typed (the CLI's line)
        fastlinalg.spectral_radii(np.full((2, 2, 2), np.nan))
    # the impedance's stacked complex solve
    n = loop.A.shape[0]
    z = np.exp(1j * np.linspace(0.01, 3.0, 20))
    M = z[:, None, None] * np.eye(n)[None] - loop.A[None]
    b = (rng.normal(size=(20, n)) + 1j * rng.normal(size=(20, n)))[:, :, None]
    assert np.array_equal(fastlinalg.solve(M, b), np.linalg.solve(M, b))
    with pytest.raises(np.linalg.LinAlgError, match="Singular"):
        fastlinalg.solve(np.zeros((2, 3, 3), dtype=complex), np.ones((2, 3, 1), dtype=complex))
    # the noise's Lyapunov equation: balanced as noise_covariance does, and raw
    scale = fastlinalg.balance_scaling(loop.A)
    Ab = loop.A / scale[:, None] * scale[None, :]
    Bb = loop.B_v / scale[:, None]
    for a, q in ((Ab, Bb @ loop.V @ Bb.T), (loop.A, loop.B_v @ loop.V @ loop.B_v.T),
                 (0.5 * np.eye(3), np.eye(3)),  # diagonal: SciPy's own branch
                 (np.array([[0.5, 0.1, 0.0], [0.1, 0.2, 0.3], [0.0, 0.3, 0.1]]), np.eye(3))):
        with warnings.catch_warnings():  # the raw loop is ill-conditioned: SciPy says so
            warnings.simplefilter("ignore", scipy.linalg.LinAlgWarning)
            want = scipy.linalg.solve_discrete_lyapunov(a, q)
        assert np.array_equal(fastlinalg.discrete_lyapunov(a, q), want)


def test_retuned_and_with_controller_are_replace() -> None:
    c = Controller(law="bic", k_des=100.0, b_des=2.0, cutoff_hz=50.0, filter="zoh")
    r = c.retuned(np.float64(10.0), 3)
    want = dataclasses.replace(c, P=10.0, D=3.0)
    assert r == want and type(r.P) is float and type(r.D) is float
    assert vars(r) == vars(want)
    with pytest.raises(ParameterError, match="P must be finite"):
        c.retuned(math.nan, 1.0)
    d = Design(SIM)
    assert d.with_controller(r) == dataclasses.replace(d, controller=r)
    assert vars(d.with_controller(r)) == vars(dataclasses.replace(d, controller=r))
    assert d.with_controller(r).with_controller(None) == d
