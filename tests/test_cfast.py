"""The fast per-call path (:mod:`sea_codegen.codegen.cfast`) against ``step``, bit for bit.

Two wrappers of the same compiled step, each with its own state, are fed the same ticks:
one through :meth:`CStep.step` / :meth:`CBicStep.step` (the NumPy-converting path), one
through the bound step of ``bind``. Every output (status, u, x_post) and the state after
every tick must have the same bits, on random inputs with non-finite values, values above
FLT_MAX (inf in float32), a force limit that is refused, gains that change (a new ``K``
rebinds), with and without a reference; the refusals must be the same (ValueError, and
the state untouched). The readings are the model's prediction plus a draw on the scale of
the design's gate (issue 30: a reading the model cannot explain is rejected), so that good
and rejected ticks are both compared.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from sea_codegen.codegen.cbuild import CBicStep, CStep, load_bic_step, load_step
from sea_codegen.params import SeaParams
from sea_codegen.reference import REJECTED
from tests._designs import bic_design, seff_design

K_SPRING = SeaParams.preset("simulation").k
SEFF = {"seff_spring": (2 * K_SPRING, 4000.0, 60.0),
        "seff_voigt": (2 * K_SPRING, 4000.0, 60.0, 10.0)}
BIC = {"bic": (2.0, 0.01, K_SPRING, 0.0, 0.0, 0.0, 0.0),
       "bic_af": (5.0, 0.05, 2 * K_SPRING, 20.0, 0.0, 0.0, 1.0)}
ODD = (math.nan, math.inf, -math.inf, 1e39, -3.5e38, 1e307, 0.0, -0.0)
"""Values a draw may take instead of a normal one (1e39, -3.5e38: inf in float32)."""


def bits(v: Any, dtype: Any = np.float64) -> bytes:
    return np.asarray(v, dtype=dtype).tobytes()


def draw(rng: np.random.Generator, scale: np.ndarray) -> list[float]:
    """Normal values of ``scale``, one in four replaced by an odd value."""
    v = [float(x) for x in rng.normal(0.0, 1.0, len(scale)) * scale]
    if rng.random() < 0.25:
        v[int(rng.integers(len(v)))] = ODD[int(rng.integers(len(ODD)))]
    return v


def u_max_draw(rng: np.random.Generator) -> float:
    choices = (100.0, 100.0, 100.0, 5.0, math.inf, 0.0, -1.0, math.nan, 1e39, 1e-30)
    return choices[int(rng.integers(len(choices)))]


def seff_pair(name: str) -> tuple[CStep, CStep]:
    return load_step(name), load_step(name)


def near_prediction(rng: np.random.Generator, pred: np.ndarray, gate: np.ndarray
                    ) -> list[float]:
    """The prediction plus a draw of 0.3 times the gate (one in twenty ten times that:
    outside it), one in four an odd value (:func:`draw`)."""
    scale = 0.3 * gate * (10.0 if rng.random() < 0.05 else 1.0)
    return [float(p) + v for p, v in zip(pred, draw(rng, scale), strict=True)]


@pytest.mark.parametrize("precision", ["", "_f32"])
@pytest.mark.parametrize("law", list(SEFF))
@pytest.mark.parametrize("with_ref", [False, True])
def test_seff_fast_equals_step_bit_for_bit(law: str, precision: str, with_ref: bool) -> None:
    old, new = seff_pair(law + precision)
    dt = old.dtype
    K_all = old.all_gains(SEFF[law])
    rng = np.random.default_rng(hash((law, precision, with_ref)) % 2**32)
    K: Any = K_all
    bound = new.bind(K, 100.0)
    r_scale = np.array([1e-3, 1e-2, 1.0, 10.0][: old.n_ref])
    x0 = np.array([0.05, 1e-3, 0.05, 1e-3, 2.0, 20.0][: old.n])
    design = seff_design(law)
    bad = 0
    for i in range(3000):
        if i % 100 == 0:  # restart from a random state (and clear a latched fault)
            x = x0 * rng.normal(size=old.n)
            assert old.reset(x) == new.reset(x) == 0
        if rng.random() < 0.02:  # new gains: a new object, so step rebinds
            K = (K_all * rng.uniform(0.5, 1.5, len(K_all))).astype(
                dt if rng.random() < 0.5 else np.float64)
            if rng.random() < 0.1:
                K[int(rng.integers(len(K)))] = ODD[int(rng.integers(3))]
        u_max = u_max_draw(rng)
        y = near_prediction(rng, design.C @ old.state().astype(np.float64),
                            design.gate.bound)
        r = draw(rng, r_scale) if with_ref else None
        form = i % 4  # the forms of y the loop may pass: tuple, list, float64/dtype row
        with np.errstate(over="ignore"):  # 1e39 is inf in float32
            yy: Any = (tuple(y), y, np.array(y), np.array(y).astype(dt))[form]
        want = old.step(y, K, u_max, r)
        got = bound.step(yy, K, u_max, None if r is None else tuple(r))
        assert type(got[0]) is int and type(got[1]) is float and type(got[2]) is list
        assert got[0] == want[0], (i, y, r, u_max)
        assert bits(got[1]) == bits(want[1]), (i, got, want)
        assert bits(got[2], dt) == bits(want[2], dt), (i, got, want)
        assert old.state().tobytes() == new.state().tobytes(), i
        assert old.supervision() == new.supervision(), i
        bad += (want[0] & REJECTED) != 0
    assert 200 < bad < 2700  # both good and refused (about 2 in 3 with r) ticks compared


@pytest.mark.parametrize("precision", ["", "_f32"])
@pytest.mark.parametrize("law", list(BIC))
@pytest.mark.parametrize("with_ref", [False, True])
def test_bic_fast_equals_step_bit_for_bit(law: str, precision: str, with_ref: bool) -> None:
    old, new = load_bic_step("bic" + precision), load_bic_step("bic" + precision)
    dt = old.dtype
    K_all = old.all_gains(BIC[law])
    rng = np.random.default_rng(hash((law, precision, with_ref)) % 2**32)
    K: Any = K_all
    bound = new.bind(K, 100.0)
    bad = 0
    gate = bic_design().gate.bound
    for i in range(3000):
        if i % 100 == 0:
            old.init(1e-3, 2e-3, 1e-3)
            new.init(1e-3, 2e-3, 1e-3)
        if rng.random() < 0.02:
            K = (K_all * rng.uniform(0.5, 1.5, len(K_all))).astype(dt)
        u_max = u_max_draw(rng)
        sup = old.supervision()  # the readings' extrapolation, which the check centres on
        y = near_prediction(rng, np.add(sup["y1"], sup["d1"]), gate)
        r = draw(rng, np.array([1e-3, 1e-2, 1.0])) if with_ref else None
        yy: Any = (tuple(y), y, np.array(y))[i % 3]
        want = old.step(y, K, u_max, r)
        got = bound.step(yy, K, u_max, None if r is None else np.array(r))
        assert type(got[0]) is int and type(got[1]) is float
        assert got[0] == want[0], (i, y, r, u_max)
        assert bits(got[1]) == bits(want[1]), (i, got, want)
        assert old.state().tobytes() == new.state().tobytes(), i
        assert old.reference_state().tobytes() == new.reference_state().tobytes(), i
        assert old.supervision() == new.supervision(), i
        bad += (want[0] & REJECTED) != 0
    assert 200 < bad < 2700


@pytest.mark.parametrize("name", ["seff_spring", "seff_voigt_f32", "bic", "bic_f32"])
def test_feedback_gains_only_padding_and_refusal(name: str) -> None:
    """A K of the feedback gains alone: padded with zero reference gains (r = 0 and r =
    None as with all the gains), a non-zero or NaN r refused by both paths."""
    seff = name.startswith("seff")
    pair: tuple[Any, Any] = (seff_pair(name) if seff
                             else (load_bic_step(name), load_bic_step(name)))
    old, new = pair
    tuning = SEFF[name.removesuffix("_f32")] if seff else BIC["bic"]
    K_fb = old.gains(tuning)
    bound = new.bind(K_fb, 50.0)
    y = (2e-6, 0.3) if seff else (2e-6, 2e-6)  # within the gate (issue 30)
    zero = [0.0] * old.n_r
    for r in (None, zero, np.zeros(old.n_r)):
        want, got = old.step(y, K_fb, 50.0, r), bound(y, r)
        assert bits(got[:2]) == bits(want[:2])
        if seff:
            assert bits(got[2], old.dtype) == bits(want[2], old.dtype)
    for r in ([0.0] * (old.n_r - 1) + [1e-3], [math.nan, *zero[1:]], np.full(old.n_r, 1e-30)):
        before = new.state().tobytes()
        with pytest.raises(ValueError, match="feedback gains only"):
            old.step(y, K_fb, 50.0, r)
        with pytest.raises(ValueError, match="feedback gains only"):
            bound(y, r)
        assert new.state().tobytes() == before
    # with all the gains the same r is taken
    full = new.bind(old.all_gains(tuning), 50.0)
    assert full(y, [0.0] * (old.n_r - 1) + [1e-3])[0] == 0


@pytest.mark.parametrize("name", ["seff_spring", "seff_spring_f32", "bic_f32"])
def test_fast_path_refusals(name: str) -> None:
    """Wrong lengths of y, r, K are refused with ValueError, as by step, and the state is
    untouched; a failed rebind keeps the old binding."""
    seff = name.startswith("seff")
    c: Any = load_step(name) if seff else load_bic_step(name)
    K = c.all_gains(SEFF["seff_spring"] if seff else BIC["bic"])
    bound = c.bind(K, 10.0)
    y = (1e-6, 0.2) if seff else (1e-6, 1e-6)  # within the gate (issue 30)
    first = bound(y)
    before = c.state().tobytes()
    for bad_y in ((1.0,), [1.0, 2.0, 3.0], np.zeros(3), "ab"):
        with pytest.raises(ValueError):
            c.step(bad_y, K, 10.0)
        with pytest.raises(ValueError):
            bound(bad_y)
    for bad_r in ([0.0] * (c.n_r + 1), np.zeros(c.n_r - 1)):
        with pytest.raises(ValueError):
            c.step(y, K, 10.0, bad_r)
        with pytest.raises(ValueError):
            bound(y, bad_r)
    for bad_K in (K[:-1], np.zeros(len(K) + 1)):
        with pytest.raises(ValueError):
            c.step(y, bad_K, 10.0)
        with pytest.raises(ValueError):
            bound.step(y, bad_K, 10.0)
        with pytest.raises(ValueError):
            c.bind(bad_K, 10.0)
    assert c.state().tobytes() == before
    # shapes step takes (flattened) are taken too
    flat = np.array([y])
    assert bound(flat)[0] == bound(flat.T)[0] == 0
    assert bound(y)[0] == first[0] == 0  # the binding survived the failed rebinds


def test_bound_step_shares_the_state_and_rebinds_on_a_new_object() -> None:
    c = load_step("seff_spring")
    K = c.all_gains(SEFF["seff_spring"])
    bound = c.bind(K, 100.0)
    assert bound.c is c
    x = np.array([0.01, 1e-3, 0.02, 2e-3, 1.0])
    c.reset(x)
    ref = load_step("seff_spring")
    ref.reset(x)
    y = (1e-3, 0.5)
    assert bits(bound(y)[2]) == bits(ref.step(y, K, 100.0)[2])
    assert c.state().tobytes() == ref.state().tobytes()
    K2 = 1.1 * K  # another object: step converts it
    assert bits(bound.step(y, K2, 100.0)[2]) == bits(ref.step(y, K2, 100.0)[2])
    assert bits(bound.step(y, K2, 7.0)[1]) == bits(ref.step(y, K2, 7.0)[1])  # new u_max
    # documented: K compared by identity, a change in place is not seen until a rebind
    K2 *= 2.0
    want = ref.step(y, K2 / 2.0, 7.0)
    assert bits(bound.step(y, K2, 7.0)[1]) == bits(want[1])
    bound.rebind(K2, 7.0)
    assert bits(bound.step(y, K2, 7.0)[1]) == bits(ref.step(y, K2, 7.0)[1])


def test_bic_bound_shares_the_filters() -> None:
    c: CBicStep = load_bic_step("bic")
    K = c.all_gains(BIC["bic"])
    bound = c.bind(K, 100.0)
    ref = load_bic_step("bic")
    for s in (c, ref):
        s.init(1e-3, 2e-3)
    y = (1.2e-3, 2.1e-3)
    assert bits(bound(y)) == bits(ref.step(y, K, 100.0))
    assert c.state().tobytes() == ref.state().tobytes()


@pytest.mark.parametrize("name", ["seff_spring", "seff_voigt_f32", "bic", "bic_f32"])
@pytest.mark.parametrize("with_ref", [False, True])
def test_run_equals_the_steps_bit_for_bit(name: str, with_ref: bool) -> None:
    """``run`` (outputs not pre-filled, NaN written after the C where it leaves x_post
    unwritten) gives the bits of ``step`` tick by tick, into new arrays or into ``out``;
    a refused u_max gives all-NaN x_post."""
    seff = name.startswith("seff")
    rng = np.random.default_rng(11)
    n_ticks = 400
    # readings and references small enough that the state stays near 0, within the gate
    y_scale = np.array([2e-6, 0.3 if seff else 2e-6])
    r_scale = np.array([1e-6, 1e-5, 1e-3, 1e-2])
    for u_max in (100.0, math.nan, 0.0):
        c: Any = load_step(name) if seff else load_bic_step(name)
        tick: Any = load_step(name) if seff else load_bic_step(name)
        K = c.all_gains(SEFF[name.removesuffix("_f32")] if seff else BIC["bic"])
        ys = np.array([draw(rng, y_scale) for _ in range(n_ticks)])
        rs = np.array([draw(rng, r_scale[: c.n_r]) for _ in range(n_ticks)]) if with_ref else None
        with np.errstate(over="ignore"):
            ys_c = ys.astype(c.dtype) if name.endswith("_f32") else ys  # taken as it is
        outs = [c.run(ys_c, K, u_max, rs)]
        c2: Any = load_step(name) if seff else load_bic_step(name)
        given = ((np.full(n_ticks, 7.0, c.dtype), np.full((n_ticks, c.n), 7.0, c.dtype))
                 if seff else np.full(n_ticks, 7.0, c.dtype))
        outs.append(c2.run(ys, K, u_max, rs, out=given))
        if seff:
            assert outs[1][1] is given[0] and outs[1][2] is given[1]
        else:
            assert outs[1][1] is given
        steps = [tick.step(ys[i], K, u_max, None if rs is None else rs[i])
                 for i in range(n_ticks)]
        for got in outs:
            assert got[0] == sum((s[0] & REJECTED) != 0 for s in steps)  # SATURATED: good
            assert bits(got[1], c.dtype) == bits([s[1] for s in steps], c.dtype)
            if seff:
                assert bits(got[2], c.dtype) == bits([s[2] for s in steps], c.dtype)
                if not u_max > 0:
                    assert np.all(np.isnan(got[2]))
        assert c.state().tobytes() == c2.state().tobytes() == tick.state().tobytes()
        assert 0 < got[0] < n_ticks or not u_max > 0


@pytest.mark.parametrize("name", ["seff_spring_f32", "bic"])
def test_run_out_refusals(name: str) -> None:
    seff = name.startswith("seff")
    c: Any = load_step(name) if seff else load_bic_step(name)
    K = c.all_gains(SEFF["seff_spring"] if seff else BIC["bic"])
    ys = np.zeros((10, 2))
    other = np.float64 if c.dtype == np.float32 else np.float32
    x_ok = np.zeros((10, c.n if seff else 1), c.dtype)
    for u in (np.zeros(9, c.dtype), np.zeros(10, other), np.zeros(20, c.dtype)[::2],
              np.zeros((10, 1), c.dtype)):
        with pytest.raises(ValueError, match="out"):
            c.run(ys, K, 1.0, out=(u, x_ok) if seff else u)
    if seff:
        for x in (np.zeros((10, c.n + 1), c.dtype), np.zeros((c.n, 10), c.dtype).T):
            with pytest.raises(ValueError, match="out"):
                c.run(ys, K, 1.0, out=(np.zeros(10, c.dtype), x))
    ro = np.zeros(10, c.dtype)
    ro.flags.writeable = False
    with pytest.raises(ValueError, match="out"):
        c.run(ys, K, 1.0, out=(ro, x_ok) if seff else ro)
