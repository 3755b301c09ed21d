"""The hand-written unrolled SEFF spring step of the benchmark (``benchmarks/hand_seff_spring.c``,
issue 15, item 2) computes the same step as the generated one: compiled on the host (the
design's matrices in ``baseline_matrices.h``, as ``benchmarks/bench_firmware.py`` writes
them), its outputs match the NumPy reference within the error bound the generated step is
held to (:func:`~sea_codegen.reference.step_error_bound`: float32 and float64), and its
status codes are the generated step's on bad inputs. The like-for-like one with API 3's
checks (``benchmarks/hand_seff_spring_api3.c``, in the generated float32 step's place:
``tests/_hand.py``) is held to the generated step's contract: its self-test, its
statuses, counts and fault, and its tick on the benchmark's inputs.
"""

from __future__ import annotations

import importlib.util
import math
import subprocess
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from sea_codegen.codegen.cbuild import STRICT_CFLAGS, load_step
from sea_codegen.numeric.steps import StepDesign, design_step
from sea_codegen.params import SeaParams
from sea_codegen.reference import (
    BAD_INPUT,
    BAD_RESULT,
    FAULT,
    OK,
    REJECT_Y0,
    REJECTED,
    SATURATED,
    U_F32,
    ReferenceStep,
    step_error_bound,
)
from tests._bench import load_bench
from tests._hand import load_hand3
from tests.test_cbuild_reference import SEFF, check_one_tick

REPO = Path(__file__).resolve().parent.parent
HAND = REPO / "benchmarks" / "hand_seff_spring.c"
PARAMS = SeaParams.preset("simulation")
TUNING = SEFF["seff_spring"][1]


def matrices_header(design: StepDesign, real: str) -> str:
    """``baseline_matrices.h`` as the benchmarks write it (bench_step._matrices_header)."""
    header: str = load_bench("bench_step")._matrices_header(design, real)
    return header


class HandStep:
    """The hand step behind the interface of :class:`~sea_codegen.codegen.cwrap.CStep`
    that :func:`tests.test_cbuild_reference.check_one_tick` uses."""

    def __init__(self, module: Any, dtype: Any) -> None:
        self.ffi, self.lib = module.ffi, module.lib
        self.dtype = np.dtype(dtype)
        self.ct = "float" if self.dtype == np.float32 else "double"
        self.s = self.ffi.new("hand_state *")

    def _ptr(self, a: np.ndarray) -> Any:
        return self.ffi.cast(f"{self.ct} *", self.ffi.from_buffer(a))

    def state(self) -> np.ndarray:
        return np.frombuffer(self.ffi.buffer(self.s.x_pred), dtype=self.dtype).copy()

    def reset(self, x: Any) -> int:
        for i, v in enumerate(np.asarray(x, dtype=self.dtype)):
            self.s.x_pred[i] = float(v)
        return OK

    def step(self, y: Any, K: Any, u_max: float, r: Any = None) -> tuple[int, float, np.ndarray]:
        yv = np.ascontiguousarray(y, dtype=self.dtype)
        Kv = np.ascontiguousarray(K, dtype=self.dtype)
        rv = None if r is None else np.ascontiguousarray(r, dtype=self.dtype)
        u = self.ffi.new(f"{self.ct} *")
        x_post = np.full(5, np.nan, dtype=self.dtype)
        status = self.lib.hand_step(self.s, self._ptr(yv), self.ffi.NULL if rv is None
                                    else self._ptr(rv), self._ptr(Kv), float(u_max), u,
                                    self._ptr(x_post))
        return int(status), float(u[0]), x_post.astype(np.float64)


@pytest.fixture(scope="module")
def hand(tmp_path_factory: pytest.TempPathFactory) -> Any:
    import cffi

    design = design_step(PARAMS, "seff-spring")
    built = {}
    for real in ("float", "double"):
        work = tmp_path_factory.mktemp(f"hand_{real}")
        (work / "baseline_matrices.h").write_text(matrices_header(design, real))
        obj = work / "hand.o"
        subprocess.run(["cc", *STRICT_CFLAGS, "-fPIC", "-I", str(work), "-I", str(HAND.parent),
                        "-c", str(HAND), "-o", str(obj)], check=True)
        modname = f"_hand_seff_spring_{real}"
        ffi = cffi.FFI()
        ffi.cdef(f"typedef struct {{ {real} x_pred[5]; }} hand_state;\n"
                 f"int hand_step(hand_state *s, const {real} y[2], const {real} r[3], "
                 f"const {real} K[8], {real} u_max, {real} *u, {real} x_post[5]);")
        ffi.set_source(modname, '#include "hand_seff_spring.h"',
                       include_dirs=[str(work), str(HAND.parent)], extra_objects=[str(obj)])
        so = ffi.compile(tmpdir=str(work), verbose=False)
        spec = importlib.util.spec_from_file_location(modname, so)
        assert spec is not None and spec.loader is not None
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        built[real] = module
    return lambda dtype: HandStep(built["float" if dtype == np.float32 else "double"], dtype)


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_hand_step_matches_numpy_within_the_bound(hand: Any, dtype: Any) -> None:
    """Random states, sensors, references, limits: u, x_post and the next state within
    step_error_bound (the generated step's bound), status OK."""
    d = design_step(PARAMS, "seff-spring")
    worst = check_one_tick(hand(dtype), d, TUNING)
    print(np.dtype(dtype).name, "hand step: u error / bound", worst)


def test_hand_step_statuses_are_the_generated_steps(hand: Any) -> None:
    """Bad y, r, u_max and an overflowing state: the hand step refuses the ticks the
    generated float32 step rejects, with u = 0 (both: the held force of a state just
    reset is 0); good ticks in between agree within float32 rounding. The hand step keeps
    API 2's rejected tick (the state kept, no gate, no counts): the benchmark compares the
    good tick's path, which is the same arithmetic."""
    d = design_step(PARAMS, "seff-spring")
    h, g = hand(np.float32), load_step("seff_spring_f32")
    K = ReferenceStep(d).all_gains(TUNING)
    good_y, good_r = [1e-6, 0.2], [1e-4, 1e-3, 0.0]  # within the gate from rest at 0
    cases = [([math.nan, 0.2], good_r, 60.0, None), ([1e-6, math.inf], good_r, 60.0, None),
             (good_y, [1e-4, math.nan, 0.0], 60.0, None), (good_y, good_r, 0.0, None),
             (good_y, good_r, math.nan, None), (good_y, None, 60.0, None),
             (good_y, good_r, 60.0, [1e37, 1e37, 0.0, 0.0, 0.0]), (good_y, good_r, 5.0, None)]
    for y, r, u_max, x0 in cases:
        for st in (h, g):
            st.reset(np.zeros(5) if x0 is None else x0)
        before = h.state()
        sh, uh, xh = h.step(y, K, u_max, r)
        sg, ug, xg = g.step(y, K, u_max, r)
        assert (sh != OK) == bool(sg & REJECTED), (y, r, u_max, x0, sh, sg)
        if sh != OK:
            assert uh == ug == 0.0 and np.array_equal(h.state(), before)
            assert sh in (BAD_INPUT, BAD_RESULT)
        else:
            assert uh == pytest.approx(ug, rel=1e-5, abs=1e-6)
            assert np.allclose(xh, xg, rtol=1e-5, atol=1e-9)
            assert abs(uh) <= u_max


# The hand-written step with API 3's checks (hand_seff_spring_api3.c, tests/_hand.py): the
# generated step's contract. tests/test_cbuild_safety.py runs the generated step's
# supervision tests (held force, counts, fault, slew limit, saturation) on it too.

def test_hand3_step_matches_numpy_within_the_bound() -> None:
    """Random states, readings within the gate, references, limits: u, x_post and the
    next state within the generated float32 step's step_error_bound, status OK."""
    d = design_step(PARAMS, "seff-spring")
    worst = check_one_tick(load_hand3(), d, TUNING)
    print("float32 hand step (API 3): u error / bound", worst)


def test_hand3_step_passes_the_generated_self_test() -> None:
    """The generated known-answer vector (nine ticks from a reset, the last rejected
    with the held force, then _applied) on the hand step in the generated one's place."""
    assert load_hand3().self_test() == OK


def _fw_bench_inputs(K: np.ndarray, ticks: int = 64
                     ) -> list[tuple[np.ndarray, np.ndarray]]:
    """The readings and references of fw_bench.c's SEFF spring run (r moving:
    set_ref's ramp; the encoder 1 um past the state's x_m, the accelerometer 0.1 m/s^2),
    driven by the generated step: (x_pred before the tick, r) per tick."""
    g = load_step("seff_spring_f32")
    out = []
    for i in range(ticks):
        r = np.array([1e-5 * i, 1e-2, 0.05 * (i % 7) - 0.15], dtype=np.float32)
        x = g.state()
        out.append((x, r))
        y = np.array([x[1] + np.float32(1e-6), 0.1], dtype=np.float32)
        assert g.step(y, K, 60.0, r)[0] == OK
    return out


def test_hand3_step_computes_the_generated_steps_tick_on_the_benchs_inputs() -> None:
    """On each tick of bench_firmware's run (fw_bench.c's readings and moving reference,
    its tuning and u_max, from the generated step's state), the hand step with API 3's
    checks, the generated step and the NumPy reference: the same status (OK), u, x_post
    and the next state of both steps within the float32 step_error_bound of the
    reference's."""
    d = design_step(PARAMS, "seff-spring")
    h, g, ref = load_hand3(), load_step("seff_spring_f32"), ReferenceStep(d)
    K = g.all_gains((7716.0, 4000.0, 60.0))
    K64 = K.astype(np.float64)
    for x, r in _fw_bench_inputs(K):
        y = np.array([x[1] + np.float32(1e-6), 0.1], dtype=np.float32)
        x64, y64, r64 = (v.astype(np.float64) for v in (x, y, r))
        assert ref.reset(x64) == OK
        sr, ur, xr = ref.step(y64, K64, 60.0, r64)
        u_raw = float(-(K64[:d.n] @ xr) + K64[d.n:] @ r64)
        b = step_error_bound(d, x64, y64, K64, xr, u_raw, U_F32, r=r64)
        for c in (h, g):
            assert c.reset(x) == OK
            sc, uc, xc = c.step(y, K, 60.0, r)
            assert sc == sr == OK
            assert abs(uc - ur) <= b.u
            assert np.all(np.abs(xc - xr) <= b.x_post)
            assert np.all(np.abs(c.state() - ref.x_pred) <= b.x_pred)


def test_hand3_step_statuses_are_the_generated_steps() -> None:
    """Bad y (each sensor outside the gate, NaN, infinite), r, u_max, an overflowing
    state, a non-finite K: the hand step returns the generated step's status bits, the
    same held force, the same state and supervision, x_post NaN; good ticks in between
    agree within float32 rounding."""
    d = design_step(PARAMS, "seff-spring")
    h, g = load_hand3(), load_step("seff_spring_f32")
    K = ReferenceStep(d).all_gains(TUNING)
    bad_K = K.copy()
    bad_K[2] = math.inf
    good_y, good_r = [1e-6, 0.2], [1e-4, 1e-3, 0.0]  # within the gate from rest at 0
    cases = [(good_y, good_r, 60.0, None, K), ([1e-3, 0.2], good_r, 60.0, None, K),
             ([1e-6, 500.0], good_r, 60.0, None, K), ([1e-3, -500.0], good_r, 60.0, None, K),
             ([math.nan, 0.2], good_r, 60.0, None, K), ([1e-6, math.inf], good_r, 60.0, None, K),
             (good_y, [1e-4, math.nan, 0.0], 60.0, None, K), (good_y, good_r, 0.0, None, K),
             (good_y, good_r, math.nan, None, K), (good_y, None, 60.0, None, K),
             (good_y, good_r, 60.0, [1e37, 1e37, 0.0, 0.0, 0.0], K),
             (good_y, good_r, 5.0, None, K), (good_y, good_r, 60.0, None, bad_K),
             ([1e-3, 0.2], good_r, 2.0, None, K)]  # the held force 3 N limited to 2
    for y, r, u_max, x0, gains in cases:
        for st in (h, g):
            st.reset(np.zeros(5) if x0 is None else x0)
            st.set_supervision(u_prev=3.0)  # the held force of a rejected tick
        sh, uh, xh = h.step(y, gains, u_max, r)
        sg, ug, xg = g.step(y, gains, u_max, r)
        assert sh == sg, (y, r, u_max, x0, sh, sg)
        assert uh == pytest.approx(ug, rel=1e-5, abs=1e-6)
        assert np.allclose(h.state(), g.state(), rtol=1e-5, atol=1e-9)
        assert h.supervision() == pytest.approx(g.supervision(), rel=1e-6)
        if sh & REJECTED:
            assert np.all(np.isnan(xh)) and np.all(np.isnan(xg))
        else:
            assert np.allclose(xh, xg, rtol=1e-5, atol=1e-9)


def test_hand3_step_counts_over_a_run_as_the_generated_step() -> None:
    """A run of both steps from rest, no reset between the ticks: 55 ticks whose force is
    limited (SATURATED from the 50th), one that is not (the count back to 0), 3 readings
    outside the gate (the held force, counted), a good tick (the count back to 0), 10
    rejected (the fault latched), then good readings (the fault returned): the same
    status and supervision each tick, u and the state within float32 rounding."""
    d = design_step(PARAMS, "seff-spring")
    h, g = load_hand3(), load_step("seff_spring_f32")
    K = ReferenceStep(d).all_gains(TUNING)
    ticks = ([([2e-7, 50.0], 0.01)] * 55 + [([2e-7, 0.5], 1e6)] + [([1e-3, 0.5], 50.0)] * 3
             + [([2e-7, 0.5], 50.0)] + [([1e-3, 0.5], 50.0)] * 10 + [([2e-7, 0.5], 50.0)])
    statuses = []
    for offset, u_max in ticks:
        y = d.C @ g.state().astype(np.float64) + np.array(offset)
        sh, uh, _ = h.step(y, K, u_max)
        sg, ug, _ = g.step(y, K, u_max)
        assert sh == sg
        assert uh == pytest.approx(ug, rel=1e-4, abs=1e-6)
        assert h.supervision() == pytest.approx(g.supervision(), rel=1e-4, abs=1e-6)
        scale = np.abs(d.A_d) @ np.abs(g.state()) + 1e-9
        assert np.all(np.abs(h.state() - g.state()) <= 1e-4 * scale)
        statuses.append(sg)
    assert statuses[48] == OK and statuses[49:55] == [SATURATED] * 6 and statuses[55] == OK
    assert statuses[56:59] == [REJECT_Y0] * 3 and statuses[59] == OK
    assert statuses[69] == statuses[70] == FAULT | REJECT_Y0
