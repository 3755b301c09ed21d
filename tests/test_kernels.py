"""The fast paths of the tuner and the BIC design give the numbers of the plain ones, bit
for bit (Table 2 must not move): loop_radius, predict_noise_and_jitter, the cached forced
response of loop_impedance, evaluate's duplicate parameter sets, _cont2discrete."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
import scipy.signal

from sea_codegen.analysis import fidelity
from sea_codegen.analysis.passivity import box_corners
from sea_codegen.analysis.tuning import default_tuning
from sea_codegen.numeric import steps
from sea_codegen.numeric.design import Controller, Design
from sea_codegen.params import SeaParams
from sea_codegen.plant import numeric_plant, transition
from sea_codegen.sim import loop as lp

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
    K = d.gains()
    for s in (1.0, 2.0, 0.5):
        assert lp.loop_radius(d, gain_scale=s, gains=K) == lp.assemble_loop(
            d, gain_scale=s, gains=K).spectral_radius
    loop = lp.assemble_loop(d, gains=K)
    assert lp.predict_noise_and_jitter(loop) == (*lp.predict_noise(loop),
                                                 lp.predict_jitter(loop))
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
