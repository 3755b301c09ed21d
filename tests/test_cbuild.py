"""The generated C (built by :mod:`sea_codegen.codegen.cbuild`) against the NumPy reference.

Double variants (``seff_spring``, ``seff_voigt``). Every successful tick compared is
checked three ways:

* the rigorous float64 forward-error bound of :func:`sea_codegen.reference.step_error_bound`
  (``unit = 2**-53``), componentwise;
* ``scaled`` relative error < 1e-12: ``max|a - b| / max(max|b|, S, tiny)`` with ``S`` the
  magnitude the output is computed from (``max Σ|a_j||v_j|`` of its sums, see
  :func:`magnitudes`);
* ``plain`` relative error ``max|a - b| / max(max|b|, tiny)``: measured and printed, not
  asserted for single ticks. The C (CasADi) evaluates the expanded
  :math:`(I - MC)x^- + My` and NumPy :math:`x^- + M(y - Cx^-)`: equal in exact arithmetic,
  differently rounded; when :math:`u = -K\\hat x` nearly cancels (``|u| ≪ Σ|K_i||x_i|``)
  the plain relative error of a correct step exceeds 1e-12 (observed 2.2e-12 on 10⁴
  draws, while error / bound ≤ 0.12). The closed-loop trajectories do meet the plain
  1e-12 (per signal, relative to its largest magnitude).

Mutants (a constant changed by 1.3e-10, the limit at 2 u_max) must fail the comparison.

Float32 variants (``*_f32``), the bounds used:

* one tick: :func:`sea_codegen.reference.step_error_bound`. Every output is built from
  sums of products :math:`\\sum_{j\\le m} a_j v_j`; in float32 each term carries at most
  :math:`m + 2` roundings (constant, operand cast from float64, product, :math:`m - 1`
  additions), so :math:`|\\mathrm{fl}(s) - s| \\le \\gamma_{m+2}\\sum|a_j||v_j|`,
  :math:`\\gamma_k = ku/(1 - ku)`, :math:`u = 2^{-24}` (Higham, Lemma 3.1), with
  :math:`m = N + 2` for :math:`\\hat x` (operands :math:`[x^-, y]`, constants
  :math:`[I - MC, M]`, the form CasADi evaluates), :math:`m = N` for :math:`u = -K\\hat x`
  plus :math:`|K|` times the error of :math:`\\hat x`, :math:`m = N + 1` for
  :math:`A_d\\hat x + B_d u` plus the propagated errors; the float64 reference's own
  rounding is added (``reference.py`` evaluates one more γ than strictly needed). The
  observed error must be below this bound componentwise, on every draw.
* gains: the gain formulas are polynomials in the tuning, evaluated by the C in the tree of
  the SymPy expressions (``gain_expressions``). For such a tree the same argument gives
  :math:`|\\mathrm{fl}(g) - g| \\le \\gamma_L\\,|g|_{abs}`, where :math:`|g|_{abs}` is the
  tree evaluated with every constant and operand replaced by its absolute value and
  :math:`L` is the largest number of roundings on a leaf-to-root path (leaf casts,
  products, additions); :func:`_abs_eval` computes both. The reference
  (:func:`sea_codegen.numeric.gains.seff_gains`) evaluates the unsubstituted formulas in double,
  allowed 1000 float64 ulps of :math:`|g|_{abs}`, negligible next to the float32 term.
* closed loop, 10⁵ ticks: the float32 C loop and the float64 reference loop each drive
  their own plant with the same force and noise. Both loops are stable (spectral radius
  < 1, checked), so the per-tick rounding perturbation is forgotten at the loop's decay
  rate and the difference is a stationary process: its RMS over the last 10⁴ ticks must
  not exceed 3 × the RMS over the first 10⁴ (a growing, i.e. unstable or drifting,
  error would violate it; 3 leaves room for the non-stationary excitation of the force
  signal, which has the same statistics in both windows).

Closed loop (``test_closed_loop_trajectory``): with the true encoder quantiser and
k_des = 2k no bound exists (the incremental loop with the encoder level frozen has spectral
radius ≈ 1.21, see the test), so that case runs with the dithered encoder model only.

The sanitizer part compiles the double and float32 steps with ASan + UBSan and runs the
one-step check in a subprocess with ``LD_PRELOAD=libasan.so``.

Refused tunings (issue 11): ``<name>_gains`` returns BAD_INPUT and leaves a pre-filled K
unchanged for every tuning ``seff_gains`` refuses (named cases, then Hypothesis tunings
compared with the reference on accept / refuse and on K), returns OK and the reference's K
next to every boundary, and mutants of the checks are caught.
"""

from __future__ import annotations

import functools
import json
import math
import os
import shlex
import subprocess
import sys
import sysconfig
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import pytest
import scipy.linalg
import scipy.signal
import sympy as sp
from hypothesis import assume, event, given, settings
from hypothesis import strategies as st

from sea_codegen import model as m
from sea_codegen.codegen.cbuild import CStep, cache_dir, load_bic_step, load_step
from sea_codegen.codegen.functions import gain_expressions
from sea_codegen.derive import seff
from sea_codegen.errors import GainError
from sea_codegen.laws import law_named
from sea_codegen.numeric import stability
from sea_codegen.numeric.gains import gain_function
from sea_codegen.numeric.steps import StepDesign, design_step
from sea_codegen.params import SeaParams
from sea_codegen.reference import (
    BAD_INPUT,
    BAD_RESULT,
    OK,
    REJECT_Y0,
    REJECT_Y1,
    REJECTED,
    U_F64,
    ReferenceStep,
    gamma,
    step_error_bound,
)

REPO = Path(__file__).resolve().parent.parent
LAWS = {"seff_spring": "seff-spring", "seff_voigt": "seff-voigt"}
TOL = 1e-12
TINY = 1e-280
SANITIZE_CFLAGS = ("-fsanitize=address,undefined", "-fno-omit-frame-pointer",
                   "-fno-sanitize-recover=all")
SANITIZE_LDFLAGS = ("-fsanitize=address,undefined",)


# ------------------------------------------------------------------------------ helpers


@functools.cache
def design(law: str) -> StepDesign:
    """The committed design (simulation preset) of a law."""
    return design_step(SeaParams.preset("simulation"), law)  # type: ignore[arg-type]


def base(name: str) -> str:
    return name.removesuffix("_f32")


def rel(a: Any, b: Any) -> float:
    """max|a - b| / max(max|b|, tiny)."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    return float(np.max(np.abs(a - b)) / max(float(np.max(np.abs(b))), TINY))


def random_tuning(rng: np.random.Generator, law: str) -> tuple[float, ...]:
    k = SeaParams.preset("simulation").k
    t = (k * rng.uniform(0.2, 3.0), rng.uniform(1000.0, 10000.0), rng.uniform(20.0, 150.0))
    return (*t, rng.uniform(0.0, 30.0)) if law_named(law).voigt else t


@functools.cache
def gain_table(law: str, count: int = 24, seed: int = 7) -> tuple[np.ndarray, np.ndarray]:
    """``count`` random stable tunings and their gains from seff_gains (via the reference)."""
    rng = np.random.default_rng(seed)
    ref = ReferenceStep(design(law))
    tunings, gains = [], []
    while len(gains) < count:
        t = random_tuning(rng, law)
        try:
            gains.append(ref.gains(t))
        except GainError:
            continue
        tunings.append(t)
    return np.array(tunings), np.array(gains)


def random_draw(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray, float]:
    """A state (physical scales, log-uniform magnitudes), a measurement near C x (each
    innovation within 0.95 of the design's gate, log-uniform over three decades), u_max."""
    scale = np.array([0.1, 1e-3, 0.1, 1e-3, 5.0, 100.0])[:n]
    x = scale * rng.standard_normal(n) * 10.0 ** rng.uniform(-2, 2, n)
    d = design("seff-voigt" if n == 6 else "seff-spring")
    nu = d.gate.bound * rng.uniform(-0.95, 0.95, 2) * 10.0 ** rng.uniform(-3, 0, 2)
    y = d.C @ x + nu
    u_max = float(10.0 ** rng.uniform(-1, 3)) if rng.random() < 0.9 else math.inf
    return x, y, u_max


def near(d: StepDesign, x: np.ndarray, dev: tuple[float, float] = (1e-6, 0.5)) -> np.ndarray:
    """A measurement the model explains: ``C x`` plus ``dev`` [m, m/s²] (within the
    gate)."""
    return np.asarray(d.C @ np.asarray(x, dtype=np.float64) + np.asarray(dev),
                      dtype=np.float64)


def magnitudes(d: StepDesign, x: np.ndarray, y: np.ndarray, K: np.ndarray,
               x_post: np.ndarray, u: float) -> dict[str, float]:
    """The magnitude each output is computed from: ``max Σ|a_j||v_j|`` of its sums."""
    G = np.abs(np.hstack([np.eye(d.n) - d.M @ d.C, d.M]))
    s_xh = G @ np.abs(np.concatenate([x, y]))  # per entry of x_post
    s_u = float(np.abs(K) @ np.maximum(np.abs(x_post), s_xh))
    s_xn = np.abs(d.A_d) @ s_xh + np.abs(d.B_d[:, 0]) * max(abs(u), s_u)
    return {"x_post": float(np.max(s_xh)), "u": s_u, "x_pred": float(np.max(s_xn))}


def compare_tick(d: StepDesign, c: CStep, ref: ReferenceStep, x: np.ndarray, y: Any,
                 K: np.ndarray, u_max: float) -> dict[str, dict[str, float]] | None:
    """One tick of the double C step and the reference from the same state ``x``.

    Asserts equal status; on success asserts the rigorous float64 bound of
    :func:`sea_codegen.reference.step_error_bound` componentwise and returns the errors:
    ``plain`` (relative to max|ref|), ``scaled`` (relative to max(max|ref|, the magnitude
    the output is computed from, see :func:`magnitudes`)) and ``bound`` (error / bound).
    Returns None for a rejected tick (after checking the held force, 0 after a reset, and
    the state predicted alike).
    """
    assert c.reset(x) == OK and ref.reset(x) == OK
    sc, uc, xc = c.step(y, K, u_max)
    sr, ur, xr = ref.step(y, K, u_max)
    assert sc == sr, (sc, sr, x, y, K, u_max)
    if sr & REJECTED:
        assert uc == ur == 0.0
        scale = np.abs(d.A_d) @ np.abs(x)
        assert np.all(np.abs(c.state() - ref.x_pred) <= 1e-14 * scale + TINY)
        assert np.all(np.isnan(xc)) and np.all(np.isnan(xr))
        return None
    yv = np.asarray(y, dtype=np.float64)
    u_raw = float(-(K @ (x + d.M @ (yv - d.C @ x))))
    mag = magnitudes(d, x, yv, K, xr, u_raw)
    b = step_error_bound(d, x, yv, K, xr, u_raw, unit=U_F64)
    out: dict[str, dict[str, float]] = {"plain": {}, "scaled": {}, "bound": {}}
    for key, a, r, bound in (("u", uc, ur, b.u), ("x_post", xc, xr, b.x_post),
                             ("x_pred", c.state(), ref.x_pred, b.x_pred)):
        err = np.abs(np.asarray(a) - np.asarray(r))
        assert np.all(err <= bound), (key, err, bound, x, y, K, u_max)
        out["plain"][key] = rel(a, r)
        out["scaled"][key] = float(np.max(err)) / max(float(np.max(np.abs(r))), mag[key], TINY)
        out["bound"][key] = float(np.max(err / bound))
    return out


def one_step_errors(name: str, draws: int, seed: int,
                    c: CStep | None = None) -> dict[str, dict[str, float]]:
    """Run ``draws`` one-step comparisons of the double step; return the max errors."""
    law = LAWS[name]
    d = design(law)
    c = load_step(name) if c is None else c
    ref = ReferenceStep(d)
    _, gains = gain_table(law)
    rng = np.random.default_rng(seed)
    worst: dict[str, dict[str, float]] = {
        k: {"u": 0.0, "x_post": 0.0, "x_pred": 0.0} for k in ("plain", "scaled", "bound")}
    for i in range(draws):
        x, y, u_max = random_draw(rng, c.n)
        errs = compare_tick(d, c, ref, x, y, gains[i % len(gains)], u_max)
        assert errs is not None
        for kind, vals in errs.items():
            for key, v in vals.items():
                worst[kind][key] = max(worst[kind][key], v)
    return worst


SANITIZER_DRAWS = 2_000
"""One-step draws per step under ASan/UBSan (random_draw: about 200 without a force limit,
the others with one from 0.1 N to 1 kN, so the limit's both paths are taken hundreds of
times; the non-finite path by the NaN tick after them). The accuracy itself is
test_one_step_equivalence's (10 000 draws, uninstrumented); 10 000 here took 11 s more."""


def _asan_main() -> None:
    """Entry of the sanitizer subprocess: one-step checks on the instrumented builds."""
    for name in LAWS:
        c = load_step(name, extra_cflags=SANITIZE_CFLAGS, extra_ldflags=SANITIZE_LDFLAGS)
        worst = one_step_errors(name, SANITIZER_DRAWS, seed=11, c=c)
        assert max(worst["scaled"].values()) < TOL, (name, worst)
        c32 = load_step(name + "_f32", extra_cflags=SANITIZE_CFLAGS,
                        extra_ldflags=SANITIZE_LDFLAGS)
        tunings, gains = gain_table(LAWS[name])
        assert c32.start([1e-3, 0.0]) == OK  # at rest at the readings, the reference there:
        r = np.zeros((1000, c32.n_ref))      # every tick within the gate
        r[:, 0] = 1e-3
        bad, _, _ = c32.run(np.tile([1e-3, 0.0], (1000, 1)), c32.all_gains(tunings[0]), 50.0,
                            r)
        assert bad == 0
        c.step([math.nan, 0.0], gains[0], 1.0)
        print(f"{name}: {worst}")
    # the BIC / BIC-AF step too
    from sea_codegen.codegen.cbuild import load_bic_step
    from tests import test_cbuild_bic as tb

    cb = load_bic_step("bic", extra_cflags=SANITIZE_CFLAGS, extra_ldflags=SANITIZE_LDFLAGS)
    worst_bic = tb.one_step_errors(SANITIZER_DRAWS, seed=11, c=cb)
    assert max(worst_bic.values()) < TOL, worst_bic
    cb32 = load_bic_step("bic_f32", extra_cflags=SANITIZE_CFLAGS,
                         extra_ldflags=SANITIZE_LDFLAGS)
    cb32.init(1e-3, 1e-3)  # at rest at the readings: within the reading check
    bad, _ = cb32.run(np.full((1000, 2), 1e-3), tb.gain_table()[1][0].astype(np.float32),
                      50.0)
    assert bad == 0
    print(f"bic: {worst_bic}")
    print("SANITIZER-OK")


# ------------------------------------------------------------------------ closed loop


@functools.cache
def plant(params: SeaParams, Ts: float) -> tuple[np.ndarray, ...]:
    """ZOH plant (2) with inputs [f_m, f_ext]: Ad, Bd (4×2), C (2×4), D_f (2,)."""
    pm = m.plant_model()
    subs = m.param_subs(params.as_dict())

    def ev(mat: sp.Matrix) -> np.ndarray:
        return np.array(mat.subs(subs), dtype=float)

    A, B = ev(pm.A), np.hstack([ev(pm.B), ev(pm.B_f)])
    big = np.zeros((6, 6))
    big[:4, :4], big[:4, 4:] = A, B
    E = scipy.linalg.expm(big * Ts)
    return E[:4, :4], E[:4, 4:], ev(pm.C), ev(pm.D_f)[:, 0]


def loop_spectral_radius(d: StepDesign, K: np.ndarray) -> float:
    """Spectral radius of plant + estimator + u = -K x_post (no limit), f_ext = 0."""
    Ad, Bd, Cp, _ = plant(d.params, d.Ts)
    n = d.n
    G = np.eye(n) - d.M @ d.C  # x_post = G x_pred + M Cp x
    H = d.M @ Cp
    top = np.hstack([Ad - Bd[:, :1] @ K[None, :] @ H, -Bd[:, :1] @ K[None, :] @ G])
    bot = np.hstack([d.A_d @ H - d.B_d @ K[None, :] @ H, d.A_d @ G - d.B_d @ K[None, :] @ G])
    return float(np.max(np.abs(np.linalg.eigvals(np.vstack([top, bot])))))


def disturbances(steps: int, d: StepDesign, seed: int) -> dict[str, np.ndarray]:
    """Stationary excitation of the closed loop, seeded.

    ``f_ext`` [N]: four random sines (0.5..2 N, 0.1..5.5 Hz) plus an AR(1) process (time
    constant 1 s, stationary std 0.3 N) started from its stationary distribution;
    ``accel`` [m/s²]: white noise of variance 0.006; ``dither`` [m]: uniform on
    ±q/2, the quantisation error of the encoder modelled as additive noise.
    """
    rng = np.random.default_rng(seed)
    t = np.arange(steps) * d.Ts
    f = np.zeros(steps)
    for _ in range(4):
        f += rng.uniform(0.5, 2.0) * np.sin(2 * np.pi * rng.uniform(0.1, 5.5) * t
                                            + rng.uniform(0, 2 * np.pi))
    a = 1.0 - d.Ts
    w = rng.standard_normal(steps) * 0.3 * math.sqrt(1 - a * a)
    w[0] = 0.3 * rng.standard_normal()
    f += scipy.signal.lfilter([1.0], [1.0, -a], w)
    q = d.noise.encoder_step
    return {"f_ext": f, "accel": rng.standard_normal(steps) * math.sqrt(0.006),
            "dither": rng.uniform(-q / 2, q / 2, steps)}


def closed_loop(stepper: Any, d: StepDesign, K: np.ndarray, dist: dict[str, np.ndarray],
                u_max: float, encoder: str) -> tuple[np.ndarray, np.ndarray]:
    """Simulate plant + ``stepper``; return the applied u (n,) [N] and x_post (n × N).

    ``encoder="quantised"`` rounds x_m to the 0.1 µm step; ``"dithered"`` adds the
    precomputed quantisation-error sequence instead (same variance q²/12, but a sensor of
    incremental gain 1).
    """
    Ad, Bd, Cp, Df = plant(d.params, d.Ts)
    q = d.noise.encoder_step
    x = np.zeros(4)
    stepper.init()  # the plant starts at rest at 0: so does the filter, every run
    f_ext = dist["f_ext"]
    us = np.zeros(len(f_ext))
    xs = np.zeros((len(f_ext), d.n))
    for i, f in enumerate(f_ext):
        yt = Cp @ x + Df * f
        enc = q * round(yt[0] / q) if encoder == "quantised" else yt[0] + dist["dither"][i]
        status, u, xh = stepper.step((enc, yt[1] + dist["accel"][i]), K, u_max)
        assert status == OK
        us[i], xs[i] = u, xh
        x = Ad @ x + Bd @ np.array([u, f])
    return us, xs


def frozen_encoder_radius(d: StepDesign, K: np.ndarray) -> float:
    """Spectral radius of the loop's *incremental* dynamics while the quantised encoder
    does not change level (its incremental gain is 0): the loop without encoder feedback."""
    Ad, Bd, Cp, _ = plant(d.params, d.Ts)
    Cz = Cp.copy()
    Cz[0] = 0.0
    n = d.n
    G, H = np.eye(n) - d.M @ d.C, d.M @ Cz
    BK, bK = Bd[:, :1] @ K[None, :], d.B_d @ K[None, :]
    big = np.block([[Ad - BK @ H, -BK @ G], [d.A_d @ H - bK @ H, d.A_d @ G - bK @ G]])
    return float(np.max(np.abs(np.linalg.eigvals(big))))


# ------------------------------------------------------------------------------ tests


@pytest.mark.parametrize("name", list(LAWS))
def test_one_step_equivalence(name: str) -> None:
    worst = one_step_errors(name, 10_000, seed=1)
    print(name, worst)
    assert max(worst["scaled"].values()) < TOL, worst


@pytest.mark.parametrize("name", list(LAWS))
@pytest.mark.parametrize("k_factor", [0.5, 1.0, 2.0])
def test_closed_loop_trajectory(name: str, k_factor: float) -> None:
    """10⁴ closed-loop ticks, reference vs C, each driving its own plant copy.

    With the dithered encoder the incremental loop is the linear closed loop (spectral
    radius < 1, checked), so rounding differences are damped and 1e-12 holds. With the
    true quantiser, the two trajectories stay identical only while the incremental loop
    with the encoder frozen is not unstable: for k_des = 0.5k and k its spectral radius is
    1 (marginal), for k_des = 2k it is ≈ 1.21 > 1 (checked), so a 1e-16 difference grows
    ×1.21 per tick until it reaches the quantisation level (observed ≈ 0.1 N after ≈ 200
    ticks). No 1e-12 bound exists there (ρ^10⁴ is unbounded); that case is compared with
    the dithered encoder only.
    """
    d = design(LAWS[name])
    ref = ReferenceStep(d)
    c = load_step(name)
    tuning = (k_factor * d.params.k, 4000.0, 60.0) + ((5.0,) if d.law.voigt else ())
    K = ref.gains(tuning)
    assert loop_spectral_radius(d, K) < 1.0
    rho_frozen = frozen_encoder_radius(d, K)
    encoders = ["dithered"]
    # marginal: a double eigenvalue 1 (the frozen encoder and the position), which
    # eigvals returns as 1 +- ~1e-8 (the square root of the rounding)
    if rho_frozen < 1.0 + 1e-6:
        encoders.append("quantised")
    else:
        assert k_factor > 1.0 and rho_frozen > 1.1
    dist = disturbances(10_000, d, seed=3)
    for encoder in encoders:
        u_r, x_r = closed_loop(ref, d, K, dist, 200.0, encoder)
        u_c, x_c = closed_loop(c, d, K, dist, 200.0, encoder)
        assert np.max(np.abs(u_r)) > 0.1  # the loop was excited
        errs = [rel(u_c, u_r)] + [rel(x_c[:, j], x_r[:, j]) for j in range(d.n)]
        print(name, k_factor, encoder, rho_frozen, max(errs))
        assert max(errs) < TOL, (encoder, errs)


_finite = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)
_y = st.one_of(st.tuples(st.floats(-0.1, 0.1), _finite),
               st.tuples(st.sampled_from([math.nan, math.inf, -math.inf, 0.0]), _finite))
_u_max = st.one_of(st.floats(1e-3, 1e4), st.sampled_from([math.inf, 0.0, -1.0, math.nan]))


@pytest.mark.parametrize("name", list(LAWS))
@settings(max_examples=200, deadline=None)
@given(seq=st.lists(st.tuples(_y, _u_max), min_size=1, max_size=30),
       gain_index=st.integers(0, 23))
def test_hypothesis_sequences(name: str, seq: list[Any], gain_index: int) -> None:
    """Sequences of (y, u_max), the state carried by the reference and copied into the C
    before every tick (so each comparison is one step)."""
    law = LAWS[name]
    d = design(law)
    c = load_step(name)
    ref = ReferenceStep(d)
    K = gain_table(law)[1][gain_index]
    for y, u_max in seq:  # compare_tick leaves ref at its next state (or kept)
        errs = compare_tick(d, c, ref, ref.x_pred.copy(), y, K, u_max)
        if errs is not None:
            assert max(errs["scaled"].values()) < TOL, errs


@pytest.mark.parametrize("name", list(LAWS))
def test_float32_one_step_bound(name: str) -> None:
    law = LAWS[name]
    d = design(law)
    c = load_step(name + "_f32")
    assert c.dtype == np.float32
    ref = ReferenceStep(d)
    _, gains = gain_table(law)
    rng = np.random.default_rng(5)
    ratio = 0.0
    for i in range(5000):
        x, y, u_max = random_draw(rng, d.n)
        K = gains[i % len(gains)]
        assert c.reset(x) == OK and ref.reset(x) == OK
        sc, uc, xc = c.step(y, K, u_max)
        u_raw = float(-(K @ (x + d.M @ (y - d.C @ x))))
        sr, ur, xr = ref.step(y, K, u_max)
        assert sc == sr == OK
        b = step_error_bound(d, x, y, K, xr, u_raw)
        e_xh = np.abs(xc.astype(np.float64) - xr)
        e_u = abs(uc - ur)
        e_xn = np.abs(c.state().astype(np.float64) - ref.x_pred)
        assert np.all(e_xh <= b.x_post), (i, e_xh, b.x_post)
        assert e_u <= b.u, (i, e_u, b.u)
        assert np.all(e_xn <= b.x_pred), (i, e_xn, b.x_pred)
        ratio = max(ratio, float(np.max(e_xh / b.x_post)), e_u / b.u,
                    float(np.max(e_xn / b.x_pred)))
    print(name, "max observed error / bound", ratio)
    # The bound is tight as well as safe: the worst of the 5000 ticks reaches 0.43-0.48 of
    # it (SEFF spring, Voigt); a bound loosened by a factor of 2.5 would fail here.
    assert ratio > 0.2, (name, ratio)


@pytest.mark.slow
@pytest.mark.parametrize("name", list(LAWS))
def test_float32_closed_loop_no_growth(name: str) -> None:
    """10⁵ ticks, float32 C loop vs float64 reference loop (k_des = 2k, dithered encoder).

    The loop is stable (spectral radius < 1) and the excitation stationary, so the
    difference is a stationary response to the per-tick float32 rounding: its RMS over
    the last 10⁴ ticks must stay below 3 × that of the first 10⁴ (10 decay-times-long
    windows; growth, drift or a slow instability would exceed it).
    """
    d = design(LAWS[name])
    ref = ReferenceStep(d)
    c = load_step(name + "_f32")
    tuning = (2.0 * d.params.k, 4000.0, 60.0) + ((5.0,) if d.law.voigt else ())
    K = ref.gains(tuning)
    assert loop_spectral_radius(d, K) < 1.0
    steps, window = 100_000, 10_000
    dist = disturbances(steps, d, seed=9)
    u_r, x_r = closed_loop(ref, d, K, dist, 200.0, "dithered")
    u_c, x_c = closed_loop(c, d, K, dist, 200.0, "dithered")
    rms = [float(np.sqrt(np.mean(e**2))) for e in ((u_c - u_r)[:window], (u_c - u_r)[-window:])]
    ex = x_c.astype(np.float64) - x_r
    rms_x = [np.sqrt(np.mean(e**2, axis=0)) for e in (ex[:window], ex[-window:])]
    print(name, "rms u error first/last", rms, "rms u", float(np.sqrt(np.mean(u_r**2))),
          "x ratio", rms_x[1] / rms_x[0])
    assert rms[1] < 3.0 * rms[0], rms
    assert np.all(rms_x[1] < 3.0 * rms_x[0]), rms_x


def _abs_eval(e: sp.Basic, values: dict[sp.Symbol, float]) -> tuple[float, int]:
    """|e|_abs (constants and operands by absolute value) and the roundings per path."""
    if isinstance(e, sp.Symbol):
        return abs(values[e]), 1
    if isinstance(e, sp.Integer) and abs(int(e)) <= 2**24:
        return abs(float(e)), 0
    if isinstance(e, sp.Number):
        return abs(float(e)), 1
    parts = [_abs_eval(a, values) for a in e.args]
    if isinstance(e, sp.Add):
        return sum(p[0] for p in parts), max(p[1] for p in parts) + len(parts) - 1
    if isinstance(e, sp.Mul):
        return math.prod(p[0] for p in parts), sum(p[1] for p in parts) + len(parts) - 1
    if isinstance(e, sp.Pow) and e.exp.is_Integer and int(e.exp) > 0:
        k = int(e.exp)
        return parts[0][0] ** k, k * parts[0][1] + k - 1
    raise TypeError(f"unexpected node {e!r}")


@pytest.mark.parametrize("name", list(LAWS))
def test_gains(name: str) -> None:
    law = LAWS[name]
    d = design(law)
    tunings, _ = gain_table(law)
    c, c32 = load_step(name), load_step(name + "_f32")
    args, exprs = gain_expressions(d)
    worst64, ratio32 = 0.0, 0.0
    ref = ReferenceStep(d)
    for t in tunings:
        K = ref.all_gains(t)  # the feedback gains, then the reference gains
        worst64 = max(worst64, rel(c.all_gains(t), K))
        K32 = c32.all_gains(t).astype(np.float64)
        values = dict(zip(args, t, strict=True))
        for i, e in enumerate(exprs):
            g_abs, depth = _abs_eval(e, values)
            bound = gamma(depth) * g_abs + 1e3 * 2.0**-53 * (g_abs + abs(K[i]))
            assert abs(K32[i] - K[i]) <= bound, (t, i, K32[i], K[i], bound, depth)
            ratio32 = max(ratio32, abs(K32[i] - K[i]) / bound)
    print(name, "double rel", worst64, "f32 error / bound", ratio32)
    assert worst64 < TOL
    assert ratio32 > 0.3, (name, ratio32)  # tight too: 0.68-0.71 of the bound is reached
    with pytest.raises(GainError):
        c.gains([math.nan, *tunings[0][1:]])


# ----------------------------------------------------------- refused tunings (issue 11)
# <name>_gains returns BAD_INPUT, K untouched, for every tuning seff_gains refuses: a value
# not finite, k_des <= 0, b_des < 0, a motor mode that is not stable (k + P <= 0,
# B_m + D <= 0; Voigt: its shifted motor mode M_m s^2 + (B_m + K_1 + kK_6)s + (k + K_2 +
# kK_5) as well). K is pre-filled with sentinel values and must come back unchanged.


def sentinel(n: int, dtype: Any) -> np.ndarray:
    """A K pre-filled with values no gain function returns here (exact in float32)."""
    return np.asarray(-1000.0 - 0.25 * np.arange(n), dtype=dtype)


def raw_gains(c: Any, tuning: Any, n_gains: int) -> tuple[int, np.ndarray]:
    """``<name>_gains`` called directly (the wrappers raise on a non-zero status): the
    status and K, K pre-filled by :func:`sentinel`. ``c``: a CStep or CBicStep."""
    t = c._vec(tuning, c.n_tuning)
    K = sentinel(n_gains, c.dtype)
    status = int(c._fn["gains"](c._ptr(t), c._ptr(K)))
    return status, K


def as_seen(c: Any, tuning: Any) -> tuple[float, ...]:
    """The tuning as the C reads it (cast to its precision), in float64."""
    return tuple(float(v) for v in c._vec(tuning, c.n_tuning).astype(np.float64))


def refuses(gains: Callable[[Any], Any], tuning: Any) -> bool:
    """True if ``gains(tuning)`` raises GainError (the Python side's refusal)."""
    try:
        gains(tuning)
    except GainError:
        return True
    return False


def assert_gains_close(Kc: np.ndarray, K_ref: np.ndarray, args: list[sp.Symbol],
                       exprs: sp.Matrix, t: tuple[float, ...], dtype: Any, tag: Any) -> None:
    """Componentwise, each gain against the magnitude ``|g|_abs`` it is computed from
    (:func:`_abs_eval`; a gain such as k_des Λ_P - k ff_s + ... cancels): double within
    TOL |g|_abs, float32 within the bound of :func:`test_gains` (γ_L |g|_abs plus 1000
    float64 ulps)."""
    Kc = np.asarray(Kc, dtype=np.float64)
    values = dict(zip(args, t, strict=True))
    for i, e in enumerate(exprs):
        g_abs, depth = _abs_eval(e, values)
        if np.dtype(dtype) == np.float64:
            bound = TOL * max(g_abs, abs(K_ref[i]), TINY)
        else:
            bound = gamma(depth) * g_abs + 1e3 * 2.0**-53 * (g_abs + abs(K_ref[i]))
        assert abs(Kc[i] - K_ref[i]) <= bound, (tag, i, Kc[i], K_ref[i], bound)


@functools.cache
def _gain_expressions(law: str) -> tuple[list[sp.Symbol], sp.Matrix]:
    return gain_expressions(design(law))


def _voigt_mode(p: SeaParams, t: tuple[float, ...]) -> tuple[float, float]:
    """(B_m + K_1 + kK_6, k + K_2 + kK_5) of the Voigt law's motor mode, K from the
    lambdified formulas (no checks), as :func:`closed_loop_poles` builds it."""
    K = gain_function(True)(p.M_m, p.B_m, p.M_l, p.B_l, p.k, *t)
    return p.B_m + K[0] + p.k * K[5], p.k + K[1] + p.k * K[4]


def _solve_linear(f: Callable[[float], float], target: float) -> float:
    """x with f(x) = target for an affine f (the Voigt mode is affine in b_des or P)."""
    f0, f1 = f(0.0), f(1.0)
    return (target - f0) / (f1 - f0)


EDGE = 2e-6
"""How far from :data:`~sea_codegen.numeric.stability.RHO_LIMIT` the sampled-loop edges
of the refusal tests lie (the float32 check decides within 1.6e-7 of it, measured)."""


def loop_edge(radius: Callable[[float], float], refused: float, accepted: float,
              target: float) -> float:
    """The value between ``refused`` and ``accepted`` (a value of one tuning parameter)
    where ``radius`` (the sampled loop's spectral radius of the tuning with that value)
    crosses ``target``, by bisection (60 halvings: to the double's resolution)."""
    lo, hi = refused, accepted
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if radius(mid) >= target:
            lo = mid
        else:
            hi = mid
    return hi if radius(hi) < target else lo


def seff_radius(d: StepDesign, t: tuple[float, ...]) -> float:
    """The sampled loop's spectral radius for the tuning ``t`` (the gains of the formulas,
    no checks): what ``<name>_gains`` compares with ``RHO_LIMIT``."""
    p = d.params
    K = gain_function(d.law.voigt)(p.M_m, p.B_m, p.M_l, p.B_l, p.k, *t)
    return stability.loop_radius(stability.step_loop(d), K)[0]


def seff_edges(d: StepDesign, side: float) -> dict[str, tuple[float, ...]]:
    """Tunings whose sampled loop has the radius ``RHO_LIMIT + side`` (``side = EDGE``:
    refused although stable; ``-EDGE``: accepted), each next to a boundary of the
    continuous checks (k_des, k + P, B_m + D, Voigt: b_des and its motor mode's damping),
    which the sampled check now meets first: near them a pole tends to z = 1 (or the
    damping the sampling takes away is not there)."""
    p = d.params
    voigt = d.law.voigt
    good = (2 * p.k, 4000.0, 60.0, *((p.B_l,) if voigt else ()))
    target = stability.RHO_LIMIT + side

    def along(i: int, lo: float, hi: float) -> tuple[float, ...]:
        def at(v: float) -> tuple[float, ...]:
            return tuple(v if j == i else g for j, g in enumerate(good))
        return at(loop_edge(lambda v: seff_radius(d, at(v)), lo, hi, target))

    cases = {"small k_des": along(0, 1e-3, 10.0), "small k + P": along(1, -p.k + 1e-3, 0.0),
             "small B_m + D": along(2, -p.B_m + 1e-4, 60.0),
             "large k_des (issue 30)": along(0, 2e4, 2 * p.k)}
    if voigt:
        cases["small b_des"] = along(3, 0.0, p.B_l)
        b = _solve_linear(lambda b: _voigt_mode(p, (*good[:3], b))[0], 1e-2)
        cases["Voigt motor damping"] = along(3, b, p.B_l)
    return cases


def seff_refusals(d: StepDesign) -> dict[str, tuple[float, ...]]:
    """Tunings the C must refuse (BAD_INPUT, K untouched), each named by its reason; the
    base tuning (2k, 4000, 60[, 2 B_l]) is valid. With the sampled-loop check (issue 30):
    the issue's 20 kN/m at P = 4000, D = 60 (radius 1.0038), and tunings of radius just
    above the limit (:func:`seff_edges`)."""
    p = d.params
    voigt = d.law.voigt
    good = (2 * p.k, 4000.0, 60.0, *((2 * p.B_l,) if voigt else ()))

    def at(i: int, v: float) -> tuple[float, ...]:
        return tuple(v if j == i else g for j, g in enumerate(good))

    cases = {"k_des = 0": at(0, 0.0), "k_des = -0": at(0, -0.0), "k_des = -1": at(0, -1.0),
             "k_des = -1e-30": at(0, -1e-30), "P = -1e9": at(1, -1e9), "k + P = 0": at(1, -p.k),
             "k + P = -1": at(1, -p.k - 1.0), "D = -(B_m + 1)": at(2, -(p.B_m + 1.0)),
             "B_m + D = 0": at(2, -p.B_m), "D = -1e9": at(2, -1e9),
             # too much damping for the sample: a real pole at z = -4.6 (the leading
             # coefficient of the test's polynomial negative, the others positive)
             "D = 1e4": at(2, 1e4),
             # a negative motor damping: the polynomial's second coefficient negative, the
             # Routh table's later rows positive
             "D = -300": at(2, -300.0)}
    for i, name in enumerate(d.gain_args):
        for v in (math.nan, math.inf, -math.inf):
            cases[f"{name} = {v}"] = at(i, v)
    if voigt:
        # b_des >= 0 is the law's own condition: this loop is stable (radius 0.99975)
        cases["b_des = -0.1, a stable loop"] = (p.k, 4000.0, 60.0, -0.1)
        cases["b_des = -1"] = at(3, -1.0)
        cases["b_des = -1e-30"] = at(3, -1e-30)
        # the shifted motor mode: damping B_m + K_1 + k K_6 = -1 (a large b_des)
        b = _solve_linear(lambda b: _voigt_mode(p, (*good[:3], b))[0], -1.0)
        cases["Voigt motor damping < 0"] = at(3, b)
        # ... stiffness k + K_2 + k K_5 = -1 while k + P > 0 and B_m + D > 0
        t0 = (2 * p.k, 0.0, 100.0, 10.0)
        P = _solve_linear(lambda P: _voigt_mode(p, (t0[0], P, *t0[2:]))[1], -1.0)
        assert p.k + P > 0.0
        cases["Voigt motor stiffness < 0"] = (t0[0], P, *t0[2:])
    # Voigt: at b_des = B_l (at the base's 2 B_l, 20 kN/m is stable: radius 0.9983)
    # k_des > 0 is the law's own condition: the float32 gains of this one hold a static
    # stiffness K_xm + K_xl of the wrong sign, a stable loop (float64's: -4e-4 N/m)
    cases["k_des < 0, near 0"] = (-0.896484375, -3856.2216796875, -1.008,
                                  *((p.B_l,) if voigt else ()))
    cases["sampled loop unstable: 20 kN/m (issue 30)"] = (20000.0, 4000.0, 60.0,
                                                         *((p.B_l,) if voigt else ()))
    cases.update({f"radius RHO_LIMIT + {EDGE:g}, {k}": t for k, t in seff_edges(d, EDGE).items()})
    return cases


def seff_boundaries(d: StepDesign) -> dict[str, tuple[float, ...]]:
    """Valid tunings next to each refusal: the sampled loop's radius ``RHO_LIMIT - EDGE``
    next to each continuous check (:func:`seff_edges`); margins that survive the float32
    cast. (k_des = 1e-3, k + P = 1e-3 or B_m + D = 1e-4 themselves are refused now: the
    sampled loop's radius is 1 - 2e-7 or more.)"""
    return {f"radius RHO_LIMIT - {EDGE:g}, {k}": t for k, t in seff_edges(d, -EDGE).items()}


def check_gain_refusals(c: CStep, d: StepDesign) -> None:
    """Every refused tuning: the reference raises, the C returns BAD_INPUT and leaves K
    as it was; the wrapper raises GainError."""
    ref = ReferenceStep(d)
    for why, t in seff_refusals(d).items():
        assert refuses(ref.gains, t), ("reference accepts", why, t)
        status, K = raw_gains(c, t, c.n_gains)
        assert status == BAD_INPUT, (c.name, why, t, status)
        assert np.array_equal(K, sentinel(c.n_gains, c.dtype)), (c.name, why, K)
        assert refuses(c.gains, t), (c.name, why)


def check_gain_boundaries(c: CStep, d: StepDesign) -> None:
    """Every valid tuning next to a boundary: status OK and the reference's K."""
    ref = ReferenceStep(d)
    args, exprs = _gain_expressions(d.law)
    for why, t in seff_boundaries(d).items():
        status, K = raw_gains(c, t, c.n_gains)
        assert status == OK, (c.name, why, t, status)
        seen = as_seen(c, t)
        assert_gains_close(K, ref.all_gains(seen), args, exprs, seen, c.dtype, (c.name, why))


@pytest.mark.parametrize("name", [*LAWS, *(n + "_f32" for n in LAWS)])
def test_gains_refuse_unstable_tunings(name: str) -> None:
    d = design(LAWS[base(name)])
    c = load_step(name)
    check_gain_refusals(c, d)
    check_gain_boundaries(c, d)
    # a finite tuning whose gains overflow: BAD_RESULT, K untouched as well
    huge = 1e300 if c.dtype == np.float64 else 1e37
    status, K = raw_gains(c, (huge, huge, 60.0, *((10.0,) if c.n == 6 else ())), c.n_gains)
    assert status == BAD_RESULT and np.array_equal(K, sentinel(c.n_gains, c.dtype))


def _seff_margins(d: StepDesign, t: tuple[float, ...]) -> list[tuple[float, float]]:
    """(value, magnitude it is computed from) of every condition whose sign can differ
    between the precisions: k + P, B_m + D and the Voigt motor mode."""
    p = d.params
    out = [(p.k + t[1], p.k + abs(t[1])), (p.B_m + t[2], p.B_m + abs(t[2]))]
    if d.law.voigt:
        K = np.abs(gain_function(True)(p.M_m, p.B_m, p.M_l, p.B_l, p.k, *t))
        c1, c0 = _voigt_mode(p, t)
        out += [(c1, p.B_m + K[0] + p.k * K[5]), (c0, p.k + K[1] + p.k * K[4])]
    return out


def _nearly_marginal(d: StepDesign, t: tuple[float, ...]) -> bool:
    """True for a loop the reference cannot judge: k_des > 0 (and b_des >= 0) and a pole
    of the exact loop, load mode M_l s^2 + (B_l or b_des)s + k_des times the motor mode,
    within 1e-4 max(1, max|pole|) of the imaginary axis. There numpy's eigenvalues of
    A - BK (||A - BK|| ~ 1e4; clustered small poles err by ~(eps ||A||)^(1/m)) exceed
    seff_gains' 1e-9 |pole| slack, and it refuses some stable loops: e.g. k_des = 1e-9 N/m
    with k + P = 0.22 N/m (pole 1.5e-8 computed), or b_des = 0 with k_des = 3e-3 N/m and
    k + P = 1 N/m. Every check of the C is exact; :func:`seff_boundaries` has valid
    tunings in this region."""
    p = d.params
    voigt = d.law.voigt
    if not (t[0] > 0.0 and (not voigt or t[3] >= 0.0)):
        return False
    if voigt:
        load = [p.M_l, t[3], t[0]]
        c1, c0 = _voigt_mode(p, t)
    else:
        load = [p.M_l, p.B_l, t[0]]
        c1, c0 = p.B_m + t[2], p.k + t[1]
    poles = np.concatenate([np.roots(load), np.roots([p.M_m, c1, c0])])
    return bool(np.min(np.abs(poles.real)) <= 1e-4 * max(1.0, float(np.max(np.abs(poles)))))


@functools.cache
def unchecked(name: str) -> Any:
    """The generated step ``name`` (a SEFF or BIC step, either precision) with its
    sampled-loop test taken out of ``<name>_gains``: the gains the step computes, also for
    the tunings it refuses, to judge the test on the loop of its own gains. Built from a
    copy of ``generated/`` (a mutant: ``if (!<name>_loop_stable(g) && 0)``)."""
    import tempfile

    work = Path(tempfile.mkdtemp(prefix="sea_unchecked_"))
    for f in (REPO / "generated").glob(f"{base(name)}*"):
        (work / f.name).write_text(f.read_text())
    api = work / f"{name}_api.c"
    test = f"if (!{name}_loop_stable(g)) {{"
    text = api.read_text()
    assert text.count(test) == 1
    api.write_text(text.replace(test, f"if (!{name}_loop_stable(g) && 0) {{"))
    if base(name) == "bic":
        return load_bic_step(name, generated_dir=work)
    return load_step(name, generated_dir=work)


def own_loop_radius(name: str, loop: stability.GainLoop, t: tuple[float, ...]) -> float | None:
    """The sampled loop's radius with the gains the C step ``name`` computes for ``t``
    (:func:`unchecked`), None where it returns no gains (a value not finite, an
    overflow)."""
    c = unchecked(name)
    status, K = raw_gains(c, t, c.n_gains)
    if status != OK:
        return None
    return stability.loop_radius(loop, np.asarray(K, dtype=np.float64))[0]


def loops_agree(name: str, loop: stability.GainLoop, t: tuple[float, ...],
                K_ref: npt.ArrayLike) -> bool:
    """True where the C's gains and the reference's ``K_ref`` give sampled loops on one
    side of ``RHO_LIMIT``, each by more than :data:`EDGE`: there the C must decide as the
    reference. Elsewhere the C judges the loop of its own gains, which float32 rounding
    can move across the limit: e.g. k_des = 1.25 N/m, k + P = 1 N/m, B_m + D = 1 N s/m
    gives K_xm = -K_xl = 1.9e4 N/m, whose float32 values cancel exactly, a static stiffness
    of 0 instead of 2.4e-3 N/m: radius 1 + 2e-12, refused, where the float64 gains give
    0.9995, accepted."""
    own = own_loop_radius(name, loop, t)
    ref = stability.loop_radius(loop, K_ref)[0]
    lim = stability.RHO_LIMIT
    return own is not None and abs(own - lim) > EDGE and abs(ref - lim) > EDGE and (
        (own < lim) == (ref < lim))


_k = SeaParams.preset("simulation").k
_B_m = SeaParams.preset("simulation").B_m


@st.composite
def _with_special(draw: Any, finite: st.SearchStrategy[tuple[float, ...]]) -> tuple[float, ...]:
    """A finite tuple, in half the draws with one value replaced by 0, -0, NaN or ±inf."""
    t = list(draw(finite))
    spot = draw(st.one_of(st.none(), st.tuples(
        st.integers(0, len(t) - 1), st.sampled_from([0.0, -0.0, math.nan, math.inf, -math.inf]))))
    if spot is not None:
        t[spot[0]] = spot[1]
    return tuple(t)


def _mostly(start: float, lo: float, hi: float, wide: st.SearchStrategy[float],
            near: st.SearchStrategy[float]) -> st.SearchStrategy[float]:
    """In half the draws ``start + 10**e``, e uniform in [lo, hi] (the valid side of a
    boundary at ``start``, log-uniform), else ``wide`` or ``near`` (next to it)."""
    valid = st.floats(lo, hi).map(lambda e: start + 10.0**e)
    branches = (valid, valid, wide, near)  # (st.one_of would merge the two valid ones)
    return st.integers(0, 3).flatmap(lambda i: branches[i])


_seff_tuning = _with_special(st.tuples(
    _mostly(0.0, -2.0, 4.5, st.floats(-1e3, 3e4), st.floats(-1.0, 0.0)),    # k_des [N/m]
    _mostly(-_k, -1.0, 5.0, st.floats(-2 * _k, 30 * _k),
            st.floats(-_k - 1.0, -_k + 1.0)),                                # P [N/m]
    _mostly(-_B_m, -1.5, 2.7, st.floats(-50.0, 500.0),
            st.floats(-_B_m - 0.1, -_B_m + 0.1)),                            # D [N s/m]
    _mostly(0.0, -2.0, 1.6, st.floats(-5.0, 40.0), st.floats(-1e-3, 1e-3)),  # b_des (Voigt)
))


@pytest.mark.parametrize("name", [*LAWS, *(n + "_f32" for n in LAWS)])
@settings(max_examples=500, deadline=None)
@given(draw=_seff_tuning)
def test_gains_accept_and_refuse_like_the_reference(name: str,
                                                    draw: tuple[float, ...]) -> None:
    """Random tunings: the C accepts exactly the tunings the reference accepts, leaves K
    untouched when it refuses, and returns the reference's gains when it accepts. Skipped:
    float32 sums within their rounding of 0 and values below 1e-10 (whose products
    underflow, outside the relative gain bound), nearly marginal loops
    (:func:`_nearly_marginal`), where the reference's numeric pole test is not reliable,
    and (float32) tunings whose float32 gains give a loop on the other side of the sampled
    check, or near it (:func:`loops_agree`)."""
    d = design(LAWS[base(name)])
    c = load_step(name)
    t = as_seen(c, draw[: c.n_tuning])
    if all(math.isfinite(v) for v in t):
        if c.dtype == np.float32:  # the sign of a sum within its rounding of 0; underflow
            assume(all(abs(v) >= 1e-5 * s for v, s in _seff_margins(d, t)))
            assume(all(v == 0.0 or abs(v) >= 1e-10 for v in t))
            if t[0] > 0.0:  # the loop of the float32 gains on the float64 one's side
                p = d.params
                K64 = gain_function(d.law.voigt)(p.M_m, p.B_m, p.M_l, p.B_l, p.k, *t)
                assume(loops_agree(name, stability.step_loop(d), t, K64))
        assume(not _nearly_marginal(d, t))
    status, K = raw_gains(c, t, c.n_gains)
    ref_refuses = refuses(ReferenceStep(d).gains, t)
    event("refused" if status != OK else "accepted")
    assert (status != OK) == ref_refuses, (name, t, status)
    assert status in (OK, BAD_INPUT), (name, t, status)  # no gain overflows in these ranges
    if status != OK:
        assert np.array_equal(K, sentinel(c.n_gains, c.dtype))
    else:
        assert_gains_close(K, ReferenceStep(d).all_gains(t), *_gain_expressions(d.law), t,
                           c.dtype, name)


def test_voigt_motor_mode_is_the_derivations() -> None:
    """The Voigt motor mode seff_voigt_gains checks in closed form (emit._voigt_checks) is
    the derived loop's: char poly = (M_l s^2 + b_des s + k_des)(M_m s^2 + c1 s + c0), and
    equals closed_loop_poles' M_m s^2 + (B_m + K_1 + kK_6)s + (k + K_2 + kK_5)."""
    der = seff.derive_voigt()
    q, r = sp.div(sp.Poly(der.char_poly, m.s),
                  sp.Poly(m.M_l * m.s**2 + m.b_des * m.s + m.k_des, m.s))
    assert r.is_zero
    ratio = m.M_m / m.M_l
    c1 = m.B_m + m.D + ratio * (m.B_l - m.b_des)
    c0 = m.k + m.P + (m.B_l - m.b_des) * (m.B_m + m.D - ratio * m.b_des) / m.M_l
    assert sp.simplify(q.as_expr() - (m.M_m * m.s**2 + c1 * m.s + c0)) == 0
    K = der.gains
    assert sp.simplify(m.B_m + K[0] + m.k * K[5] - c1) == 0
    assert sp.simplify(m.k + K[1] + m.k * K[4] - c0) == 0


def _states_agree(c: CStep, ref: ReferenceStep, scale: np.ndarray) -> bool:
    """The C's and the reference's x_pred within the rounding of one time update (double:
    1e-14, float32: 2e-6 of the magnitude of its terms)."""
    tol = 1e-14 if c.dtype == np.float64 else 2e-6
    return bool(np.all(np.abs(c.state().astype(np.float64) - ref.x_pred) <= tol * scale))


@pytest.mark.parametrize("name", [*LAWS, *(n + "_f32" for n in LAWS)])
def test_rejected_ticks_hold_the_force_and_predict(name: str) -> None:
    """A tick the step rejects (issue 30, item 5) applies the held force -- the last
    tick's, limited to +-u_max, 0 for a u_max that is not > 0 -- and advances the state
    with it alone (x_pred = A_d x_pred + B_d u_held), x_post not written; the status names
    the sensor (a non-finite reading is outside the gate), BAD_INPUT for u_max, BAD_RESULT
    for a non-finite K (the sum). The same in the C and the reference."""
    d = design(LAWS[base(name)])
    c = load_step(name)
    ref = ReferenceStep(d)
    K = gain_table(d.law)[1][0]
    x0 = np.linspace(-1e-3, 2e-3, d.n)
    nan, inf = math.nan, math.inf
    y_ok = near(d, x0)
    cases = [([nan, y_ok[1]], K, 10.0, REJECT_Y0), ([y_ok[0], inf], K, 10.0, REJECT_Y1),
             ([-inf, y_ok[1]], K, 10.0, REJECT_Y0), ([nan, nan], K, 10.0, REJECT_Y0 | REJECT_Y1),
             (y_ok, K, nan, BAD_INPUT), (y_ok, K, 0.0, BAD_INPUT), (y_ok, K, -1.0, BAD_INPUT),
             (y_ok, K, -inf, BAD_INPUT), ([nan, y_ok[1]], K, nan, BAD_INPUT),
             (y_ok, np.where(np.arange(d.n) == 2, nan, K), 10.0, BAD_RESULT),
             (y_ok, np.where(np.arange(d.n) == 0, inf, K), 10.0, BAD_RESULT),
             (y_ok, np.where(np.arange(d.n) == 1, -inf, K), math.inf, BAD_RESULT)]
    for yy, KK, um, expected in cases:
        for stepper in (c, ref):  # a good tick first: the held force is its u (not 0)
            stepper.reset(x0)
            assert stepper.step(y_ok, K, 10.0)[0] == OK
        x1 = ref.x_pred.copy()
        c.reset(x1)
        c.set_supervision(u_prev=ref.u_prev)
        held = ref.u_prev if not um > 0.0 else min(max(ref.u_prev, -um), um)
        held = 0.0 if not um > 0.0 else held
        assert abs(held) > 0.1 or not um > 0.0
        sc, uc, xc = c.step(yy, KK, um)
        sr, ur, xr = ref.step(yy, KK, um)
        assert sc == sr == expected, (yy, KK, um, sc, sr)
        assert ur == held and abs(uc - held) <= 1e-6 * abs(held), (uc, ur, held)
        assert np.all(np.isnan(xc)) and np.all(np.isnan(xr))
        x_held = d.A_d @ x1 + d.B_d[:, 0] * held
        assert np.allclose(ref.x_pred, x_held, rtol=1e-13, atol=0.0)
        assert _states_agree(c, ref, np.abs(d.A_d) @ np.abs(x1) + np.abs(d.B_d[:, 0] * held))
        assert c.supervision()["n_rej"] == ref.n_rej == 1
        assert c.supervision()["u_prev"] == pytest.approx(held) and ref.u_prev == held
    for stepper in (c, ref):  # a non-finite x0: nothing changed
        stepper.reset(x0)
        before = np.asarray(stepper.state(), dtype=np.float64)
        assert stepper.reset(np.full(d.n, nan)) == BAD_INPUT
        assert np.array_equal(stepper.state(), before)
    # run counts the rejected ticks (NaN rows of x_post, the held force); the others
    # proceed as in the reference
    c.init()
    ref.init()
    ys = np.tile([0.0, 0.0], (50, 1))
    ys[[3, 17, 40], 0] = [nan, inf, 1e-3]
    bad_c, u_c, x_c = c.run(ys, K, 10.0)
    bad_r, u_r, x_r = ref.run(ys, K, 10.0)
    assert bad_c == bad_r == 3
    rows = [3, 17, 40]
    ok_rows = np.setdiff1d(np.arange(50), rows)
    assert np.all(np.isnan(x_c[rows])) and np.all(np.isnan(x_r[rows]))
    assert np.all(np.isfinite(x_c[ok_rows])) and np.all(np.isfinite(x_r[ok_rows]))
    assert np.array_equal(u_r[rows], u_r[[2, 16, 39]])  # the force held
    tol = TOL if c.dtype == np.float64 else 1e-4
    assert rel(u_c, u_r) < tol


@pytest.mark.parametrize("name", list(LAWS))
def test_force_limit(name: str) -> None:
    d = design(LAWS[name])
    c = load_step(name)
    ref = ReferenceStep(d)
    K = gain_table(d.law)[1][0]
    x0 = np.array([0.05, 2e-3, -0.05, 1e-3, 3.0, 50.0])[: d.n]
    y = near(d, x0)
    u_free = float(-(K @ (x0 + d.M @ (y - d.C @ x0))))
    for u_max in (abs(u_free) / 10.0, abs(u_free) * 10.0):
        c.reset(x0)
        ref.reset(x0)
        sc, uc, xc = c.step(y, K, u_max)
        sr, ur, xr = ref.step(y, K, u_max)
        assert sc == sr == OK
        expected = math.copysign(min(abs(u_free), u_max), u_free)
        assert rel(uc, expected) < TOL and rel(ur, expected) < TOL
        if u_max < abs(u_free):
            assert abs(uc) == u_max == abs(ur)
        assert rel(xc, xr) < TOL
        # the estimator is fed the applied (clamped) force
        x_next = d.A_d @ xc + d.B_d[:, 0] * uc
        assert rel(c.state(), x_next) < TOL
        assert rel(ref.x_pred, x_next) < TOL


def _compiler_spy(tmp_path: Path) -> tuple[str, Path, Path]:
    """A ``$CC`` that logs every call to ``cc.log`` and then runs the real compiler, or
    fails if the file ``forbid`` exists. Returns (CC value, log, forbid)."""
    log, forbid, spy = tmp_path / "cc.log", tmp_path / "forbid", tmp_path / "cc-spy"
    spy.write_text(
        "#!/bin/sh\n"
        f"printf '%s\\n' \"$*\" >> {shlex.quote(str(log))}\n"
        f"if [ -e {shlex.quote(str(forbid))} ]; then "
        "echo 'cc-spy: compiler call forbidden' >&2; exit 1; fi\n"
        f"exec {os.environ.get('CC', 'cc')} \"$@\"\n"
    )
    spy.chmod(0o755)
    return shlex.quote(str(spy)), log, forbid


def _repo_files() -> dict[str, object]:
    """What a build could write into the repository: every file under generated/ (with
    size and mtime) and sea_codegen/ (names), and the top-level entries."""
    out: dict[str, object] = {}
    for p in sorted(REPO.joinpath("generated").rglob("*")):
        st_ = p.stat()
        out[str(p.relative_to(REPO))] = (st_.st_size, st_.st_mtime_ns)
    out.update((str(p.relative_to(REPO)), None) for p in REPO.joinpath("sea_codegen").rglob("*"))
    out.update((p.name, None) for p in REPO.iterdir() if not p.name.startswith("."))
    return out


_STEP_CHILD = """
import json, sys
from sea_codegen.codegen.cbuild import load_step
c = load_step("seff_spring")
x0, y, K, u_max = json.loads(sys.argv[1])
c.reset(x0)
status, u, _ = c.step(y, K, u_max)
print(json.dumps([status, u]))
"""


def test_cache_is_reused_and_outside_the_tree(tmp_path: Path) -> None:
    """First load (a fresh process) builds one module into the cache; a second process
    loads it without calling the compiler; nothing is written into the repository; the
    loaded step computes the reference's u."""
    cache = tmp_path / "cache"
    cc, log, forbid = _compiler_spy(tmp_path)
    env = dict(os.environ, SEA_CODEGEN_CACHE=str(cache), CC=cc, PYTHONDONTWRITEBYTECODE="1")
    d = design("seff-spring")
    K = gain_table(d.law)[1][0]
    x0, u_max = np.array([0.05, 2e-3, -0.05, 1e-3, 3.0])[: d.n], 1e6
    y = near(d, x0)
    ref = ReferenceStep(d)
    ref.reset(x0)
    status_ref, u_ref, _ = ref.step(y, K, u_max)
    assert status_ref == OK and abs(u_ref) > 1.0
    arg = json.dumps([x0.tolist(), y.tolist(), K.tolist(), u_max])
    repo_before = _repo_files()

    def load_in_new_process() -> None:
        proc = subprocess.run([sys.executable, "-c", _STEP_CHILD, arg], cwd=REPO, env=env,
                              capture_output=True, text=True, timeout=120, check=False)
        assert proc.returncode == 0, proc.stderr[-3000:]
        status, u = json.loads(proc.stdout.splitlines()[-1])
        assert status == OK and math.isfinite(u)
        assert rel(u, u_ref) < TOL

    def cache_files() -> dict[Path, tuple[int, int, int]]:
        return {p: (p.stat().st_ino, p.stat().st_size, p.stat().st_mtime_ns)
                for p in cache.rglob("*")}

    load_in_new_process()
    calls = log.read_text().splitlines()
    assert any("seff_spring.c" in c for c in calls), calls  # the spy is the compiler
    assert any("seff_spring_api.c" in c for c in calls), calls
    first = cache_files()
    suffix = sysconfig.get_config_var("EXT_SUFFIX") or ".so"
    built = [p for p in first if p.name.endswith(suffix)]
    assert len(built) == 1 and built[0].name.startswith("_sea_seff_spring_"), first
    assert not any(p.is_dir() for p in first), first  # no build directory left behind

    log.unlink()
    forbid.touch()  # from here on, a compiler call fails the load
    load_in_new_process()
    assert not log.exists()
    assert cache_files() == first  # same inode, size and mtime: reused, not rebuilt
    assert _repo_files() == repo_before


@pytest.mark.slow
def test_sanitizer_build() -> None:
    libasan = subprocess.run(["gcc", "-print-file-name=libasan.so"], capture_output=True,
                             text=True, check=True).stdout.strip()
    if not Path(libasan).is_file():
        pytest.fail(f"libasan.so not found ({libasan!r}); install gcc's libasan")
    env = dict(os.environ, LD_PRELOAD=libasan, ASAN_OPTIONS="detect_leaks=0",
               UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1",
               SEA_CODEGEN_CACHE=str(cache_dir()))
    proc = subprocess.run([sys.executable, "-c",
                           "from tests.test_cbuild import _asan_main; _asan_main()"],
                          cwd=REPO, env=env, capture_output=True, text=True, timeout=300,
                          check=False)
    print(proc.stdout[-2000:], proc.stderr[-4000:])
    assert proc.returncode == 0, proc.stderr[-4000:]
    assert "SANITIZER-OK" in proc.stdout


_IMPORT_CHILD = """
import importlib, json, os, pkgutil, sys
SPAWN = ("subprocess.Popen", "os.system", "os.exec", "os.posix_spawn", "os.spawn",
         "os.fork", "os.forkpty", "pty.spawn")
spawned, names = [], []
sys.addaudithook(lambda ev, args: spawned.append(f"{ev} {args!r}"[:300]) if ev in SPAWN
                 else None)
try:
    import sea_codegen.codegen
    names = ["sea_codegen", "sea_codegen.reference", "sea_codegen.codegen"] + [
        m.name for m in pkgutil.walk_packages(sea_codegen.codegen.__path__,
                                              "sea_codegen.codegen.")]
    for name in names:
        importlib.import_module(name)
finally:
    mapped = []
    if os.path.exists("/proc/self/maps"):
        with open("/proc/self/maps") as f:
            mapped = sorted({ln.split()[-1] for ln in f if "/" in ln})
    print(json.dumps({"imported": names, "spawned": spawned, "mapped": mapped,
                      "modules": sorted(k for k in sys.modules if k.startswith("_sea_"))}))
"""


def test_import_does_not_build(tmp_path: Path) -> None:
    """Importing the package and its C modules compiles nothing, starts no process, loads
    no ``_sea_*`` extension and creates no cache folder."""
    cc, log, forbid = _compiler_spy(tmp_path)
    forbid.touch()
    env = dict(os.environ, SEA_CODEGEN_CACHE=str(tmp_path / "cache"), CC=cc)
    proc = subprocess.run([sys.executable, "-c", _IMPORT_CHILD], cwd=REPO, env=env,
                          capture_output=True, text=True, timeout=120, check=False)
    report = json.loads(proc.stdout.splitlines()[-1]) if proc.stdout.strip() else {}
    assert proc.returncode == 0, (report, proc.stderr[-3000:])
    assert "sea_codegen.codegen.cbuild" in report["imported"]
    assert report["modules"] == []  # no _sea_* extension imported
    loaded = [p for p in report["mapped"]
              if Path(p).name.startswith("_sea_") or p.startswith(str(tmp_path))]
    assert loaded == []  # ... nor mapped into the process by any other route
    assert report["spawned"] == []  # no compiler (nor any other process) started
    assert not log.exists()
    assert not (tmp_path / "cache").exists()


@pytest.mark.parametrize("mutation", ["constant", "clamp"])
def test_mutants_are_caught(tmp_path: Path, mutation: str) -> None:
    """The comparison fails on a wrong C: one baked-in constant changed by 1.3e-10
    (relative), or the force limit applied at 2 u_max."""
    name = "seff_spring"
    src = REPO / "generated"
    for f in src.glob(f"{name}*"):
        (tmp_path / f.name).write_text(f.read_text())
    target, old, new = {
        "constant": (f"{name}_api.c", "7.7371162968189424e+02", "7.7371162978189424e+02"),
        "clamp": (f"{name}_api.c", "const double t76 = u_max;", "const double t76 = 2.0*u_max;"),
    }[mutation]
    text = (tmp_path / target).read_text()
    assert text.count(old) == 1
    (tmp_path / target).write_text(text.replace(old, new))
    mutant = load_step(name, generated_dir=tmp_path)
    with pytest.raises(AssertionError):
        one_step_errors(name, 500, seed=2, c=mutant)


@pytest.mark.parametrize(("name", "old", "new"), [
    # the sampled loop's test removed, weakened (a row, the leading coefficient, the
    # second) or in the unbalanced form, one over-refusal
    ("seff_spring", "if (!seff_spring_loop_stable(g)) {",
     "if (!seff_spring_loop_stable(g) && 0) {"),
    ("seff_spring_f32", "        if (!(r1[0] > zero)) {", "        if (0) {"),
    ("seff_voigt", " || !(tuning[3] >= 0.0)) {", ") {"),
    ("seff_spring_f32", "|| !(tuning[0] > 0.0f)) {", ") {"),
    ("seff_spring", "if ((r0[0] > zero) && (r1[0] > zero)) {", "if (r1[0] > zero) {"),
    ("seff_spring_f32", "if ((r0[0] > zero) && (r1[0] > zero)) {", "if (r0[0] > zero) {"),
    ("seff_voigt_f32", "g[3] = K[1] + K[3];", "g[3] = K[3];"),
    ("seff_spring_f32", "        if (!(r1[0] > zero)) {", "        if (!(r1[0] > 1e-9f)) {"),
])
def test_refusal_mutants_are_caught(tmp_path: Path, name: str, old: str, new: str) -> None:
    """The refusal checks fail on a C whose gains function lost a refusal or its
    sampled-loop test (or a row of its Routh table), forms the test's polynomial without
    the sum of the position gains, or refuses a valid tuning."""
    for f in (REPO / "generated").glob(f"{base(name)}*"):
        (tmp_path / f.name).write_text(f.read_text())
    target = tmp_path / f"{name}_api.c"
    text = target.read_text()
    assert text.count(old) == 1
    target.write_text(text.replace(old, new))
    mutant = load_step(name, generated_dir=tmp_path)
    d = design(LAWS[base(name)])
    with pytest.raises(AssertionError):
        check_gain_refusals(mutant, d)
        check_gain_boundaries(mutant, d)
