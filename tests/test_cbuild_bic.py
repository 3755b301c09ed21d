"""The generated BIC / BIC-AF C (``bic``, ``bic_f32``) against :class:`BicReference`.

Built by :func:`sea_codegen.codegen.cbuild.load_bic_step`. The C API has no reset, so one-step
comparisons write the struct's ``z`` through cffi (:meth:`CBicStep.set_state`).

Tolerances
----------
* Double one tick: ``scaled`` relative error < 1e-12, ``max|a - b| / max(max|b|, S)`` with
  ``S`` the magnitude the output is computed from (``Σ|a_j||v_j|`` of its sums of products,
  :func:`magnitudes`), plus the rigorous bound of :func:`tick_bound` with
  ``unit = 2**-53`` componentwise.
* Float32 one tick (:func:`tick_bound`, ``unit = 2**-24``). Every output is a sum of
  products. ``u = -Σ_i K_i σ_i`` with ``σ = C_σ z + D_σ y``: written out it has ``T`` terms
  ``K_i c_ij v_j`` (``T`` = non-zeros of ``[C_σ, D_σ]``); each term carries at most 5
  roundings (``K_i`` cast to float, constant ``c_ij``, operand ``v_j`` cast, two products)
  plus at most ``T - 1`` additions, whatever order or nesting (σ first, then K) CasADi
  chose, so ``|fl(u) - u| ≤ γ_{T+4} Σ_ij |K_i||c_ij||v_j|`` (Higham, Lemma 3.1). Row ``r``
  of ``z⁺ = A_z z + B_z y`` has ``T_r`` terms of 3 roundings (constant, operand, product)
  and ``T_r - 1`` additions: ``γ_{T_r+2} (|A_z||z| + |B_z||y|)_r``. The float64
  reference's own error (same form, ``u = 2**-53``), underflow (``(depth) η`` per unit of
  coefficient sum, ``η`` half the smallest subnormal) and, when the limit may act, the
  rounding of ``u_max`` to float (``2**-24 u_max``; the clamp is 1-Lipschitz) are added.
* Gains: polynomials in the tuning evaluated in the tree of the SymPy expressions;
  ``|fl(g) - g| ≤ γ_L |g|_abs`` (``|g|_abs`` the tree with absolute values, ``L`` the most
  roundings on a leaf-to-root path, :func:`tests.test_cbuild._abs_eval`), plus 1000 float64
  ulps of ``|g|_abs`` for the double reference. Double C vs the lambdified SymPy: 1e-12.
* Closed loop, double, 10⁴ ticks: plain relative error per signal (relative to its largest
  magnitude) < 1e-12. The loop (plant + filters + law, no limit) has spectral radius < 1
  (checked), so per-tick rounding differences are damped, not accumulated.

Tunings of the closed loop (simulation preset, 100 Hz bilinear filters, Ts = 1 ms, encoders
at both ends with additive quantisation dither of ±0.05 µm):

=========================  ======================================================  ==========
law                        (Λ_P, Λ_D [s], k_des, b_des [N s/m], ff_ref, ff_s, af)  spectral ρ
=========================  ======================================================  ==========
BIC (9), k_des = 0.5 k     (2, 0.01, 0.5 k, 0, 0, 0, 0)                            0.99505
BIC (9), k_des = k         (2, 0.01, k, 0, 0, 0, 0)                                0.99265
BIC f_ref ff, k_des = k    (2, 0.01, k, 0, 1, 0, 0)                                (tested < 1)
BIC-AF, k_des = 2 k        (5, 0.05, 2 k, 20, 0, 0, 1)                             0.98787
=========================  ======================================================  ==========

(BIC-AF at 2k with b_des = 0 found no stable point on a Λ_P ∈ [0.05, 50], Λ_D ∈ [0, 0.1]
grid; with the Voigt target b_des = 20 N s/m it is stable.)

Refused tunings (issue 11): ``bic_gains`` returns BAD_INPUT, K untouched, where
:meth:`BicReference.gains` raises (named cases and Hypothesis tunings), OK with the
reference's K next to every boundary; mutants of the checks are caught.
"""

from __future__ import annotations

import functools
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import scipy.linalg
import scipy.signal
import sympy as sp
from hypothesis import assume, event, given, settings
from hypothesis import strategies as st

from sea_codegen import model as m
from sea_codegen.codegen.cbuild import CBicStep, load_bic_step, load_step
from sea_codegen.derive.bic import BIC_TUNING, bic_gain_expressions
from sea_codegen.derive.tracking import bic_reference_gain_expressions
from sea_codegen.errors import BuildError, GainError
from sea_codegen.gen import law_formulas
from sea_codegen.numeric import stability
from sea_codegen.numeric.steps import BicDesign, design_bic_step
from sea_codegen.params import SeaParams
from sea_codegen.reference import (
    BAD_INPUT,
    BAD_RESULT,
    OK,
    REJECT_Y0,
    REJECT_Y1,
    REJECTED,
    U_F32,
    U_F64,
    BicReference,
    gamma,
)
from tests.test_cbuild import (
    EDGE,
    _abs_eval,
    _mostly,
    _with_special,
    as_seen,
    assert_gains_close,
    loop_edge,
    loops_agree,
    raw_gains,
    refuses,
    sentinel,
)

REPO = Path(__file__).resolve().parent.parent
TOL = 1e-12
TINY = 1e-280
Q = 1e-7
"""Encoder step [m] (0.1 µm)."""

LOOP_TUNINGS = {
    "bic-0.5k": (2.0, 0.01, 0.5, 0.0, 0.0, 0.0, 0.0),
    "bic-1k": (2.0, 0.01, 1.0, 0.0, 0.0, 0.0, 0.0),
    "bic-ffref-1k": (2.0, 0.01, 1.0, 0.0, 1.0, 0.0, 0.0),
    "bicaf-2k": (5.0, 0.05, 2.0, 20.0, 0.0, 0.0, 1.0),
}
"""(Λ_P, Λ_D, k_des / k, b_des, ff_ref, ff_s, af) of the closed-loop tests."""


# ------------------------------------------------------------------------------ helpers


@functools.cache
def design() -> BicDesign:
    """The committed design: simulation preset, 100 Hz bilinear filters, 1 ms."""
    return design_bic_step(SeaParams.preset("simulation"))


def rel(a: Any, b: Any) -> float:
    """max|a - b| / max(max|b|, tiny)."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    return float(np.max(np.abs(a - b)) / max(float(np.max(np.abs(b))), TINY))


def tuning_of(key: str) -> tuple[float, ...]:
    lp, ld, kf, bd, fr, ff, af = LOOP_TUNINGS[key]
    return (lp, ld, kf * design().params.k, bd, fr, ff, af)


@functools.cache
def gain_table(count: int = 24, seed: int = 7) -> tuple[np.ndarray, np.ndarray]:
    """Random tunings (both laws, all switches) and their reference gains: the first
    ``count`` draws the reference accepts (a sampled loop of radius below
    ``RHO_LIMIT``; about half of the draws are not)."""
    rng = np.random.default_rng(seed)
    k = design().params.k
    ref = BicReference(design())
    tunings: list[tuple[float, ...]] = []
    gains: list[np.ndarray] = []
    while len(tunings) < count:
        t = (rng.uniform(0.2, 10.0), rng.uniform(0.0, 0.05), k * rng.uniform(0.2, 3.0),
             rng.uniform(0.0, 30.0), float(rng.integers(0, 2)), float(rng.integers(0, 2)),
             float(len(tunings) % 2))
        if not refuses(ref.gains, t):
            tunings.append(t)
            gains.append(ref.gains(t))
    return np.array(tunings), np.array(gains)


def random_draw(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, float]:
    """A filter state near rest plus log-uniform deviations, readings near it, u_max."""
    d = design()
    pos = 1e-3 * rng.standard_normal(2) * 10.0 ** rng.uniform(-2, 2, 2)
    z = d.z_rest @ pos
    z += np.array([1e-5, 1e-5, 1e-5, 1e-3]) * rng.standard_normal(4) * 10.0 ** rng.uniform(
        -2, 2, 4)
    y = pos + 1e-5 * rng.standard_normal(2) * 10.0 ** rng.uniform(-2, 2, 2)
    u_max = float(10.0 ** rng.uniform(-1, 3)) if rng.random() < 0.9 else math.inf
    return z, y, u_max


def magnitudes(z: np.ndarray, y: np.ndarray, K: np.ndarray) -> dict[str, float]:
    """The magnitude each output is computed from: ``Σ|a_j||v_j|`` of its sums."""
    d = design()
    v = np.abs(np.concatenate([z, y]))
    s_u = float(np.abs(K) @ (np.abs(np.hstack([d.C_sig, d.D_sig])) @ v))
    s_z = float(np.max(np.abs(np.hstack([d.A_z, d.B_z])) @ v))
    return {"u": s_u, "z": s_z}


def tick_bound(z: np.ndarray, y: np.ndarray, K: np.ndarray, u_max: float,
               unit: float) -> tuple[float, np.ndarray]:
    """Bounds on ``|u_C - u_ref|`` [N] and ``|z⁺_C - z⁺_ref|`` (componentwise), see the
    module docstring; ``unit`` the unit roundoff of the C arithmetic."""
    d = design()
    eta = 2.0**-149 if unit > U_F64 else 2.0**-1074
    v = np.abs(np.concatenate([z, y]))
    G = np.abs(np.hstack([d.C_sig, d.D_sig]))
    T = int(np.count_nonzero(G))
    Ka = np.abs(np.asarray(K, dtype=np.float64))
    s_u = float(Ka @ (G @ v))
    coef_u = float(Ka @ G.sum(axis=1))
    b_u = (gamma(T + 4, unit) + gamma(T + 4, U_F64)) * s_u + (T + 4) * 2 * eta * (1 + coef_u)
    u_raw = abs(float(-(np.asarray(K) @ (d.C_sig @ z + d.D_sig @ y))))
    if math.isfinite(u_max) and u_raw + b_u >= u_max * (1 - 2 * unit):
        b_u += unit * u_max
    H = np.abs(np.hstack([d.A_z, d.B_z]))
    L = np.count_nonzero(H, axis=1) + 2
    g = np.array([gamma(int(li), unit) + gamma(int(li), U_F64) for li in L])
    b_z = g * (H @ v) + L * 2 * eta * (1 + H.sum(axis=1))
    return float(b_u), b_z


def compare_tick(c: CBicStep, ref: BicReference, z: np.ndarray, y: Any, K: np.ndarray,
                 u_max: float) -> dict[str, float] | None:
    """One tick of the C and the reference from the same ``z``.

    Asserts equal status and (on success) the bound of :func:`tick_bound` with the C's
    unit roundoff; returns the ``scaled`` errors (double C) or error / bound (float32), or
    None for a rejected tick (after checking u = 0 and the state kept).
    """
    c.set_state(z)
    ref.z = np.asarray(z, dtype=np.float64).copy()
    _at_rest_history(c, ref, y)
    sc, uc = c.step(y, K, u_max)
    sr, ur = ref.step(y, K, u_max)
    assert sc == sr, (sc, sr, z, y, K, u_max)
    if sr & REJECTED:
        assert uc == ur == 0.0  # the held force after a start
        return None
    yv = np.asarray(y, dtype=np.float64)
    unit = U_F32 if c.dtype == np.float32 else U_F64
    b_u, b_z = tick_bound(z, yv, K, u_max, unit)
    e_u = abs(uc - ur)
    e_z = np.abs(c.state().astype(np.float64) - ref.z)
    assert e_u <= b_u, (e_u, b_u, z, y, K, u_max)
    assert np.all(e_z <= b_z), (e_z, b_z, z, y, K, u_max)
    if unit == U_F32:
        return {"u": e_u / b_u, "z": float(np.max(e_z / b_z))}
    mag = magnitudes(z, yv, K)
    return {"u": e_u / max(abs(ur), mag["u"], TINY),
            "z": float(np.max(e_z)) / max(float(np.max(np.abs(ref.z))), mag["z"], TINY)}


def _at_rest_history(c: CBicStep, ref: BicReference, y: Any) -> None:
    """The reading check's history at ``y`` at rest (the last readings ``y``, no motion,
    no force), in both: the reading of the tick passes it, whatever the filter state."""
    yv = np.asarray(y, dtype=np.float64).astype(c.dtype).astype(np.float64)
    c.set_supervision(y1=yv, d1=[0.0, 0.0], u_prev=0.0, u_prev2=0.0, n_sat=0, n_rej=0,
                      fault=0)
    ref.y1, ref.d1 = yv.copy(), np.zeros(2)
    ref.u_prev = ref.u_prev2 = 0.0
    ref.n_sat = ref.n_rej = ref.fault = 0


def one_step_errors(draws: int, seed: int, c: CBicStep | None = None) -> dict[str, float]:
    """``draws`` one-tick comparisons; the max errors (see :func:`compare_tick`)."""
    c = load_bic_step() if c is None else c
    ref = BicReference(design())
    _, gains = gain_table()
    rng = np.random.default_rng(seed)
    worst = {"u": 0.0, "z": 0.0}
    for i in range(draws):
        z, y, u_max = random_draw(rng)
        errs = compare_tick(c, ref, z, y, gains[i % len(gains)], u_max)
        assert errs is not None
        for key, v in errs.items():
            worst[key] = max(worst[key], v)
    return worst


# ------------------------------------------------------------------------ closed loop


@functools.cache
def plant() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """ZOH plant (2), state [ẋ_m, x_m, ẋ_l, x_l], inputs [f_m, f_ext]; encoder matrix."""
    d = design()
    pm = m.plant_model()
    subs = m.param_subs(d.params.as_dict())

    def ev(mat: sp.Matrix) -> np.ndarray:
        return np.array(mat.subs(subs), dtype=float)

    big = np.zeros((6, 6))
    big[:4, :4], big[:4, 4:] = ev(pm.A), np.hstack([ev(pm.B), ev(pm.B_f)])
    E = scipy.linalg.expm(big * d.Ts)
    Cy = np.zeros((2, 4))
    Cy[0, 1] = Cy[1, 3] = 1.0
    return E[:4, :4], E[:4, 4:], Cy


def loop_spectral_radius(K: np.ndarray) -> float:
    """Spectral radius of plant + filters + u = -K σ (no limit), f_ext = 0."""
    d = design()
    Ad, Bd, Cy = plant()
    b = Bd[:, :1] @ K[None, :]
    big = np.block([[Ad - b @ d.D_sig @ Cy, -b @ d.C_sig], [d.B_z @ Cy, d.A_z]])
    return float(np.max(np.abs(np.linalg.eigvals(big))))


def disturbances(steps: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """f_ext [N] (4 random sines 0.5..2 N, 0.1..5.5 Hz, plus AR(1) of std 0.3 N, 1 s) and
    the encoder dither [m] (uniform ±Q/2 on both encoders), seeded."""
    rng = np.random.default_rng(seed)
    Ts = design().Ts
    t = np.arange(steps) * Ts
    f = np.zeros(steps)
    for _ in range(4):
        f += rng.uniform(0.5, 2.0) * np.sin(2 * np.pi * rng.uniform(0.1, 5.5) * t
                                            + rng.uniform(0, 2 * np.pi))
    a = 1.0 - Ts
    w = rng.standard_normal(steps) * 0.3 * math.sqrt(1 - a * a)
    w[0] = 0.3 * rng.standard_normal()
    f += scipy.signal.lfilter([1.0], [1.0, -a], w)
    return f, rng.uniform(-Q / 2, Q / 2, (steps, 2))


def closed_loop(stepper: Any, K: np.ndarray, f_ext: np.ndarray, dither: np.ndarray,
                u_max: float) -> tuple[np.ndarray, np.ndarray]:
    """Plant + ``stepper`` from rest (``init(0, 0)``); the applied u (n,) and z (n × 4)."""
    Ad, Bd, Cy = plant()
    x = np.zeros(4)
    stepper.init(0.0, 0.0)
    us = np.zeros(len(f_ext))
    zs = np.zeros((len(f_ext), design().n))
    for i, f in enumerate(f_ext):
        status, u = stepper.step(Cy @ x + dither[i], K, u_max)
        assert status == OK
        us[i], zs[i] = u, stepper.state()
        x = Ad @ x + Bd @ np.array([u, f])
    return us, zs


# ------------------------------------------------------------------------------ tests


def test_one_step_equivalence() -> None:
    worst = one_step_errors(10_000, seed=1)
    print("bic scaled", worst)
    assert max(worst.values()) < TOL, worst


def test_float32_one_step_bound() -> None:
    c = load_bic_step("bic_f32")
    assert c.dtype == np.float32
    worst = one_step_errors(5_000, seed=5, c=c)  # asserts error <= bound on every draw
    print("bic_f32 max observed error / bound", worst)
    # tight too: the worst draws reach 0.20 (u) and 0.74 (the state) of the bound
    assert worst["u"] > 0.08 and worst["z"] > 0.3, worst


@pytest.mark.parametrize("key", list(LOOP_TUNINGS))
def test_closed_loop_trajectory(key: str) -> None:
    """10⁴ ticks from rest, reference vs double C, each driving its own plant copy."""
    ref = BicReference(design())
    c = load_bic_step()
    K = ref.gains(tuning_of(key))
    rho = loop_spectral_radius(K)
    print(key, "spectral radius", rho)
    assert rho < 0.999
    f_ext, dither = disturbances(10_000, seed=3)
    u_r, z_r = closed_loop(ref, K, f_ext, dither, 200.0)
    u_c, z_c = closed_loop(c, K, f_ext, dither, 200.0)
    assert np.max(np.abs(u_r)) > 0.1  # the loop was excited
    assert np.all(np.abs(u_r) < 200.0)  # linear: the limit never acted
    errs = [rel(u_c, u_r)] + [rel(z_c[:, j], z_r[:, j]) for j in range(design().n)]
    print(key, "max rel", max(errs), errs)
    assert max(errs) < TOL, errs


@functools.cache
def gain_exprs() -> tuple[list[sp.Symbol], sp.Matrix]:
    """:func:`bic_gain_expressions` with the design's parameters (17 digits) substituted."""
    args, exprs = bic_gain_expressions()
    _, ref_exprs = bic_reference_gain_expressions()
    subs = {k_: sp.Float(v, 17) for k_, v in m.param_subs(design().params.as_dict()).items()}
    return args, exprs.row_join(ref_exprs).subs(subs)


def gain_errors(c: CBicStep) -> float:
    """Worst componentwise ``|K_C - K_ref| / max(|K_ref|, |g|_abs)`` over the gain table
    (each gain against the magnitude it is computed from, so that a small gain such as
    M_m (1 - k_des/k) next to Λ_P k ≈ 10⁴ is checked at its own scale)."""
    args, exprs = gain_exprs()
    worst = 0.0
    ref = BicReference(design())
    for t in gain_table()[0]:
        K = ref.all_gains(t)  # the 6 gains, then the 6 reference gains
        Kc = c.all_gains(t).astype(np.float64)
        values = dict(zip(args, t, strict=True))
        for i, e in enumerate(exprs):
            g_abs = _abs_eval(e, values)[0]
            worst = max(worst, abs(Kc[i] - K[i]) / max(abs(K[i]), g_abs, TINY))
    return worst


def test_gains() -> None:
    tunings, gains = gain_table()
    c, c32 = load_bic_step(), load_bic_step("bic_f32")
    args, exprs = gain_exprs()
    ratio32, worst_ref = 0.0, 0.0
    ref = BicReference(design())
    for t, K6 in zip(tunings, gains, strict=True):
        K = ref.all_gains(t)
        assert np.array_equal(K[:6], K6)
        values = dict(zip(args, t, strict=True))
        # the reference itself against a 50-digit evaluation of the expressions
        exact = np.array([float(e.evalf(50, subs=values)) for e in exprs])
        K32 = c32.all_gains(t).astype(np.float64)
        for i, e in enumerate(exprs):
            g_abs, depth = _abs_eval(e, values)
            worst_ref = max(worst_ref, abs(K[i] - exact[i]) / max(g_abs, TINY))
            bound = gamma(depth) * g_abs + 1e3 * 2.0**-53 * (g_abs + abs(K[i]))
            assert abs(K32[i] - K[i]) <= bound, (t, i, K32[i], K[i], bound, depth)
            if bound > 0.0:  # bound 0: an identically zero gain (then K32 == K == 0)
                ratio32 = max(ratio32, abs(K32[i] - K[i]) / bound)
    worst64 = gain_errors(c)
    print("bic gains: double C scaled", worst64, "reference vs exact", worst_ref,
          "f32 error / bound", ratio32)
    assert worst_ref < TOL
    assert worst64 < TOL
    for stepper in (c, c32):
        for bad in (math.nan, math.inf):
            with pytest.raises(GainError):
                stepper.gains([bad, *tunings[0][1:]])


# ----------------------------------------------------------- refused tunings (issue 11)
# bic_gains returns BAD_INPUT, K untouched, where BicReference.gains raises GainError: a
# value not finite, k_des <= 0, b_des < 0, or a motor mode (load held) M_m s^2 +
# (B_m + Λ_D k)s + k(1 + Λ_P - ff_s) that is not stable.

GOOD = (2.0, 0.01, SeaParams.preset("simulation").k, 0.0, 1.0, 0.0, 0.0)
"""A valid tuning (Λ_P, Λ_D, k_des = k, b_des, ff_ref, ff_s, af)."""


def _at(t: tuple[float, ...], i: int, v: float) -> tuple[float, ...]:
    return tuple(v if j == i else g for j, g in enumerate(t))


def bic_radius(t: tuple[float, ...]) -> float:
    """The sampled loop's spectral radius for the tuning ``t`` (the gains of the formulas,
    no checks)."""
    K = law_formulas.bic_gains(*design().params.as_dict().values(), *t)[0]
    return stability.loop_radius(stability.step_loop(design()), K)[0]


def bic_edges(side: float) -> dict[str, tuple[float, ...]]:
    """Tunings of sampled-loop radius ``RHO_LIMIT + side`` (refused for ``side = EDGE``,
    accepted for ``-EDGE``) next to each boundary of the motor-mode checks, and at a large
    k_des; the sampled check meets most of them first (not 1 + Lambda_P: with ff_ref the
    loop stays at radius 0.99990 down to 1 + Lambda_P = 1e-3, which is accepted)."""
    p = design().params
    target = stability.RHO_LIMIT + side

    def along(base: tuple[float, ...], i: int, lo: float, hi: float
              ) -> tuple[float, ...] | None:
        """The edge between ``lo`` (next to a motor-mode boundary) and ``hi``; where the
        loop is stable up to ``lo`` itself (no edge), ``lo`` for the accepted side and
        None for the refused one."""
        if bic_radius(_at(base, i, lo)) < target:
            return _at(base, i, lo) if side < 0 else None
        return _at(base, i, loop_edge(lambda v: bic_radius(_at(base, i, v)), lo, hi, target))

    ff_s = (1.0, 0.01, p.k, 0.0, 0.0, 1.0, 0.0)
    cases = {"small k_des": along(GOOD, 2, 1e-3, 10.0),
             "small 1 + Lambda_P": along(GOOD, 0, -1.0 + 1e-3, 2.0),
             "ff_s = 1, small Lambda_P": along(ff_s, 0, 1e-3, 1.0),
             "small B_m + Lambda_D k": along(GOOD, 1, (-p.B_m + 1e-3) / p.k, 0.01),
             "large k_des": along(GOOD, 2, 3.0 * p.k, p.k)}
    return {k: t for k, t in cases.items() if t is not None}


def bic_refusals() -> dict[str, tuple[float, ...]]:
    """Tunings the C must refuse, each named by its reason; with the sampled-loop check
    (issue 30) BIC-AF at 2k with b_des = 0 (radius 1.0077), Lambda_D = 0 (1.0020) and the
    edges of :func:`bic_edges` just above the limit."""
    p = design().params
    cases = {"k_des = 0": _at(GOOD, 2, 0.0), "k_des = -0": _at(GOOD, 2, -0.0),
             "k_des = -1": _at(GOOD, 2, -1.0), "b_des = -1": _at(GOOD, 3, -1.0),
             "b_des = -1e-30": _at(GOOD, 3, -1e-30),
             "1 + Lambda_P = 0": _at(GOOD, 0, -1.0), "Lambda_P = -2": _at(GOOD, 0, -2.0),
             "Lambda_P = -1e9": _at(GOOD, 0, -1e9),
             # with the spring force fed forward the mode's stiffness is k Λ_P
             "ff_s = 1, Lambda_P = 0": (0.0, 0.01, p.k, 0.0, 0.0, 1.0, 0.0),
             "ff_s = 1, Lambda_P = -0.5": (-0.5, 0.01, p.k, 0.0, 0.0, 1.0, 0.0),
             "B_m + Lambda_D k = -1": _at(GOOD, 1, -(p.B_m + 1.0) / p.k),
             "Lambda_D = -1": _at(GOOD, 1, -1.0),
             "BIC-AF, 1 + Lambda_P < 0": (-1.5, 0.05, 2 * p.k, 20.0, 0.0, 0.0, 1.0),
             "sampled loop unstable: BIC-AF 2k, b_des = 0": (5.0, 0.05, 2 * p.k, 0.0, 0.0,
                                                              0.0, 1.0),
             "sampled loop unstable: Lambda_D = 0": _at(GOOD, 1, 0.0),
             # k_des > 0 is the law's own condition: this loop (law (9)) is stable
             "k_des = -1, a stable loop": (-0.9, 0.1, -1.0, 1.0, 0.0, 0.0, 0.0)}
    for i, name in enumerate(BIC_TUNING):
        for v in (math.nan, math.inf, -math.inf):
            cases[f"{name} = {v}"] = _at(GOOD, i, v)
    cases.update({f"radius RHO_LIMIT + {EDGE:g}, {k}": t for k, t in bic_edges(EDGE).items()})
    return cases


def bic_boundaries() -> dict[str, tuple[float, ...]]:
    """Valid tunings next to each refusal: radius ``RHO_LIMIT - EDGE`` (:func:`bic_edges`;
    the old ones at the motor-mode checks, k_des = 1e-3, 1 + Lambda_P = 1e-3,
    B_m + Lambda_D k = 1e-3, Lambda_D = 0, are refused by the sampled check now)."""
    p = design().params
    cases = {f"radius RHO_LIMIT - {EDGE:g}, {k}": t for k, t in bic_edges(-EDGE).items()}
    # refused before as a load-held motor mode k (1 + Lambda_P - ff_s) < 0; its loop is
    # stable (radius 0.9964)
    cases["ff_s = 2, Lambda_P = 0.5"] = (0.5, 0.01, p.k, 0.0, 0.0, 2.0, 0.0)
    return cases


def check_bic_refusals(c: CBicStep) -> None:
    ref = BicReference(design())
    for why, t in bic_refusals().items():
        assert refuses(ref.gains, t), ("reference accepts", why, t)
        status, K = raw_gains(c, t, c.n_gains)
        assert status == BAD_INPUT, (c.name, why, t, status)
        assert np.array_equal(K, sentinel(c.n_gains, c.dtype)), (c.name, why, K)
        assert refuses(c.gains, t), (c.name, why)


def check_bic_boundaries(c: CBicStep) -> None:
    ref = BicReference(design())
    args, exprs = gain_exprs()
    for why, t in bic_boundaries().items():
        status, K = raw_gains(c, t, c.n_gains)
        assert status == OK, (c.name, why, t, status)
        seen = as_seen(c, t)
        assert_gains_close(K, ref.all_gains(seen), args, exprs, seen, c.dtype, (c.name, why))


@pytest.mark.parametrize("name", ["bic", "bic_f32"])
def test_gains_refuse_unstable_tunings(name: str) -> None:
    c = load_bic_step(name)
    check_bic_refusals(c)
    check_bic_boundaries(c)
    # a finite tuning whose gains overflow: BAD_RESULT, K untouched
    huge = 1e300 if c.dtype == np.float64 else 1e37
    status, K = raw_gains(c, (huge, 0.01, huge, 0.0, 0.0, 0.0, 0.0), c.n_gains)
    assert status == BAD_RESULT and np.array_equal(K, sentinel(c.n_gains, c.dtype))


def _bic_margins(t: tuple[float, ...]) -> list[tuple[float, float]]:
    p = design().params
    return [(1.0 + t[0] - t[5], 1.0 + abs(t[0]) + abs(t[5])),
            (p.B_m + t[1] * p.k, p.B_m + abs(t[1]) * p.k)]


_switch = st.one_of(st.sampled_from([0.0, 1.0]), st.floats(-1.0, 3.0))
_lam_d0 = -SeaParams.preset("simulation").B_m / SeaParams.preset("simulation").k
_bic_tuning = _with_special(st.tuples(
    _mostly(-1.0, -3.0, 1.5, st.floats(-3.0, 20.0), st.floats(-1.01, -0.99)),  # Λ_P [1]
    _mostly(_lam_d0, -5.0, -0.5, st.floats(-2e-3, 0.1),
            st.floats(_lam_d0 - 1e-5, _lam_d0 + 1e-5)),                        # Λ_D [s]
    _mostly(0.0, -2.0, 4.5, st.floats(-1e3, 3e4), st.floats(-1e-3, 1e-3)),    # k_des [N/m]
    _mostly(0.0, -2.0, 2.0, st.floats(-5.0, 100.0), st.floats(-1e-3, 1e-3)),  # b_des
    _switch, _switch, _switch,                                                # ff_ref, ff_s, af
))


@pytest.mark.parametrize("name", ["bic", "bic_f32"])
@settings(max_examples=400, deadline=None)
@given(draw=_bic_tuning)
def test_gains_accept_and_refuse_like_the_reference(name: str,
                                                    draw: tuple[float, ...]) -> None:
    """Random tunings: the C accepts exactly what BicReference.gains accepts (float32:
    tunings within rounding of a boundary, with values below 1e-10, or whose float32 gains
    may give a loop on the other side of the sampled check, skipped), leaves K
    untouched when it refuses, and returns the reference's gains when it accepts."""
    c = load_bic_step(name)
    ref = BicReference(design())
    t = as_seen(c, draw)
    if c.dtype == np.float32 and all(math.isfinite(v) for v in t):
        assume(all(abs(v) >= 1e-5 * s for v, s in _bic_margins(t)))
        assume(all(v == 0.0 or abs(v) >= 1e-10 for v in t))  # products would underflow
        if t[2] > 0.0 and t[3] >= 0.0:  # the loop of the float32 gains on the float64 side
            K64 = law_formulas.bic_gains(*design().params.as_dict().values(), *t)[0]
            assume(loops_agree(name, stability.step_loop(design()), t, K64))
    status, K = raw_gains(c, t, c.n_gains)
    event("refused" if status != OK else "accepted")
    assert (status != OK) == refuses(ref.gains, t), (name, t, status)
    assert status in (OK, BAD_INPUT), (name, t, status)  # no gain overflows in these ranges
    if status != OK:
        assert np.array_equal(K, sentinel(c.n_gains, c.dtype))
    else:
        assert_gains_close(K, ref.all_gains(t), *gain_exprs(), t, c.dtype, name)


@pytest.mark.parametrize("name", ["bic", "bic_f32"])
def test_rejected_ticks_hold_the_force(name: str) -> None:
    """A rejected tick (issue 30, item 5) applies the held force (the last tick's, limited
    to +-u_max; 0 for a u_max that is not > 0); the filters advance with the readings the
    check accepted and the extrapolation of a rejected one (a NaN, an infinity, a jump
    the actuator cannot make), the reference's kept for a non-finite r; the statuses name
    the encoder, BAD_INPUT for u_max or r, BAD_RESULT for a non-finite K. As the
    reference."""
    c = load_bic_step(name)
    ref = BicReference(design())
    K = gain_table()[1][1]
    y, nan, inf = np.array([1.008e-3, 1.7e-3]), math.nan, math.inf  # the motion goes on
    cases = [([nan, y[1]], K, 10.0, None, REJECT_Y0), ([y[0], inf], K, 10.0, None, REJECT_Y1),
             ([-inf, y[1]], K, 10.0, None, REJECT_Y0), ([y[0] + 1e-2, y[1]], K, 10.0, None,
                                                       REJECT_Y0),
             (y, K, nan, None, BAD_INPUT), (y, K, 0.0, None, BAD_INPUT),
             (y, K, -1.0, None, BAD_INPUT), ([nan, y[1]], K, nan, None, REJECT_Y0 | BAD_INPUT),
             (y, K, 10.0, [nan, 0.0, 0.0], BAD_INPUT),
             (y, np.where(np.arange(6) == 2, nan, K), 10.0, None, BAD_RESULT),
             (y, np.where(np.arange(6) == 0, inf, K), 10.0, None, BAD_RESULT)]
    for yy, KK, um, rr, expected in cases:
        for stepper in (c, ref):  # leave rest: derivative states and a force
            stepper.init(1e-3, 1.5e-3)
            stepper.step([1.004e-3, 1.6e-3], K, 10.0)
        z0, zr0, y1, d1 = ref.z.copy(), ref.z_r.copy(), ref.y1.copy(), ref.d1.copy()
        held = 0.0 if not um > 0.0 else min(max(ref.u_prev, -um), um)
        assert abs(held) > 0.1 or not um > 0.0
        K12 = np.concatenate([KK, np.zeros(6)])
        sc, uc = c.step(yy, K12, um, rr)
        sr, ur = ref.step(yy, K12, um, rr)
        assert sc == sr == expected, (yy, KK, um, rr, sc, sr)
        assert ur == held and uc == pytest.approx(held, rel=1e-6)
        yu = np.where([bool(expected & REJECT_Y0), bool(expected & REJECT_Y1)], y1 + d1,
                      np.asarray(yy, dtype=np.float64))
        d = design()
        assert np.allclose(ref.z, d.A_z @ z0 + d.B_z @ yu, rtol=1e-12, atol=1e-15)
        assert np.allclose(ref.y1, yu) and ref.u_prev == held
        tol = 1e-12 if c.dtype == np.float64 else 1e-5
        assert np.allclose(c.state(), ref.z, rtol=tol, atol=1e-12)
        if rr is not None:
            assert np.array_equal(ref.z_r, zr0)  # the reference's filters kept
    # run counts the rejected ticks; the others proceed as in the reference
    ys = np.tile([1e-4, 2e-4], (50, 1)) + 1e-6 * np.sin(0.1 * np.arange(50))[:, None]
    ys[[3, 17, 40], [0, 1, 0]] = [nan, inf, 1e-2]
    c.init(1e-4, 2e-4)
    ref.init(1e-4, 2e-4)
    bad_c, u_c = c.run(ys, K, 10.0)
    bad_r, u_r = ref.run(ys, K, 10.0)
    assert bad_c == bad_r == 3
    assert np.array_equal(u_r[[3, 17, 40]], u_r[[2, 16, 39]])  # the force held
    tol = TOL if c.dtype == np.float64 else 1e-3  # float32: u sums derivative terms
    assert rel(u_c, u_r) < tol
    # float32: the chain's third stage cancels its terms (1e5 times the readings)
    assert rel(c.state(), ref.state()) < (TOL if c.dtype == np.float64 else 1e-3)


@pytest.mark.parametrize("name", ["bic", "bic_f32"])
def test_force_limit(name: str) -> None:
    c = load_bic_step(name)
    ref = BicReference(design())
    K = gain_table()[1][3]
    z0 = design().z_rest @ np.array([1e-3, 2e-3]) + np.array([0.0, 0.0, 2e-5, 1e-3])
    y = np.array([1.2e-3, 2.1e-3])
    ref.z = z0.copy()
    u_free = float(-(K @ ref.signals(y)))
    assert abs(u_free) > 1.0
    tol = TOL if c.dtype == np.float64 else 1e-5
    for u_max in (abs(u_free) / 10.0, abs(u_free) * 10.0):
        c.set_state(z0)
        ref.z = z0.copy()
        _at_rest_history(c, ref, y)
        sc, uc = c.step(y, K, u_max)
        sr, ur = ref.step(y, K, u_max)
        assert sc == sr == OK
        expected = math.copysign(min(abs(u_free), u_max), u_free)
        assert ur == expected
        assert rel(uc, expected) < tol
        if u_max < abs(u_free):
            assert abs(uc) == float(np.asarray(u_max, dtype=c.dtype)) and abs(ur) == u_max
        # the filters are updated by the readings, whatever the limit
        z_next = design().A_z @ z0 + design().B_z @ y
        assert rel(ref.z, z_next) < TOL
        assert rel(c.state(), z_next) < tol


@pytest.mark.parametrize("name", ["bic", "bic_f32"])
def test_init_is_rest(name: str) -> None:
    """init(x_m0, x_l0) then constant readings: every derivative signal is zero, so u is the
    static part -(K_0 x_m0 + K_1 x_l0) on every tick, and z does not move."""
    check_init_is_rest(load_bic_step(name))


def check_init_is_rest(c: CBicStep) -> None:
    d = design()
    ref = BicReference(d)
    f32 = c.dtype == np.float32
    for i, (xm, xl) in enumerate([(1e-3, 2.5e-3), (-4e-2, 3e-2), (0.0, 0.0), (0.5, -0.2)]):
        y = np.array([xm, xl])
        K = gain_table()[1][i]
        if f32:
            y = y.astype(np.float32).astype(np.float64)
        ref.init(*y)
        c.init(*y)
        assert rel(c.state(), ref.state()) < (4 * U_F32 if f32 else TOL) or not y.any()
        sig = ref.signals(y)
        scale = np.max(np.abs(y)) / (1.0 / (2 * np.pi * d.cutoff_hz)) ** np.array([1, 1, 2, 3])
        assert np.all(np.abs(sig[2:]) <= 1e-13 * scale) or not y.any(), sig
        u_static = float(-(K[0] * xm + K[1] * xl))
        bound = tick_bound(ref.state(), y, K, math.inf, U_F32 if f32 else U_F64)[0]
        b_static = bound + float(np.abs(K[2:]) @ np.abs(sig[2:]))
        z0 = c.state()
        # the computed rest (z_rest rounded) may settle by rounding-level
        # amounts, relative to the magnitude z⁺ is computed from
        z_mag = np.abs(np.hstack([d.A_z, d.B_z])) @ np.abs(np.concatenate([z0, y]))
        for _ in range(20):
            sc, uc = c.step(y, K, math.inf)
            sr, ur = ref.step(y, K, math.inf)
            assert sc == sr == OK
            assert abs(ur - u_static) <= b_static, (ur, u_static)
            assert abs(uc - u_static) <= b_static, (uc, u_static, b_static)
        drift = np.abs(c.state().astype(np.float64) - z0)
        assert np.all(drift <= (1e-5 if f32 else TOL) * z_mag), (drift, z_mag)


def test_loaders_check_the_kind() -> None:
    with pytest.raises(BuildError, match="load_bic_step"):
        load_step("bic")
    with pytest.raises(BuildError, match="load_step"):
        load_bic_step("seff_spring")


@pytest.mark.parametrize("mutation", ["z_constant", "clamp", "init", "gain"])
def test_mutants_are_caught(tmp_path: Path, mutation: str) -> None:
    """The comparisons fail on a wrong C: a filter constant or a gain constant changed by
    ~1e-10 (relative), the force limit applied at 2 u_max, a wrong rest state."""
    src = REPO / "generated"
    for f in src.glob("bic.*"):
        (tmp_path / f.name).write_text(f.read_text())
    for f in src.glob("bic_api.*"):
        (tmp_path / f.name).write_text(f.read_text())
    target, old, new = {
        "z_constant": ("bic_api.c", "4.7811444722137647e-01", "4.7811444728137647e-01"),
        "clamp": ("bic_api.c", "if (ul > u_max)", "if (ul > 2.0 * u_max)"),
        "init": ("bic_api.c", "9.99999999999999889e-01 * m0", "9.99999999e-01 * m0"),
        "gain": ("bic.c", "1.7929999999999999e+00", "1.7930000002e+00"),
    }[mutation]
    text = (tmp_path / target).read_text()
    # the first occurrence: in the law's own function (the reference's filters and gains,
    # which share constants with it, follow in their own functions)
    assert text.count(old) >= 1
    (tmp_path / target).write_text(text.replace(old, new, 1))
    mutant = load_bic_step(generated_dir=tmp_path)
    with pytest.raises(AssertionError):
        if mutation == "init":
            check_init_is_rest(mutant)
        elif mutation == "gain":
            assert gain_errors(mutant) < TOL
        else:
            worst = one_step_errors(500, seed=2, c=mutant)
            assert max(worst.values()) < TOL


@pytest.mark.parametrize(("name", "old", "new"), [
    ("bic_f32", "|| !(tuning[3] >= 0.0f)) {", ") {"),
    ("bic", "|| !(tuning[2] > 0.0) ||", "||"),
    ("bic", "if (!bic_loop_stable(g)) {", "if (!bic_loop_stable(g) && 0) {"),
    ("bic_f32", "        if (!(r1[0] > zero)) {", "        if (0) {"),
    ("bic", "g[1] = K[0] + K[1];", "g[1] = K[1];"),
    ("bic_f32", "        if (!(r1[0] > zero)) {", "        if (!(r1[0] > 1e-9f)) {"),
])
def test_refusal_mutants_are_caught(tmp_path: Path, name: str, old: str, new: str) -> None:
    """The refusal checks fail on a C whose gains function lost a refusal or its
    sampled-loop test (or a row of its Routh table), forms the test's polynomial without
    the sum of the position gains, or refuses a valid tuning."""
    for f in (REPO / "generated").glob("bic*"):
        (tmp_path / f.name).write_text(f.read_text())
    target = tmp_path / f"{name}_api.c"
    text = target.read_text()
    assert text.count(old) == 1
    target.write_text(text.replace(old, new))
    mutant = load_bic_step(name, generated_dir=tmp_path)
    with pytest.raises(AssertionError):
        check_bic_refusals(mutant)
        check_bic_boundaries(mutant)
