"""The example's trajectory generator ``examples/firmware/min_jerk.c``, on the host.

Compiled with the flags of the generated code (``-Wdouble-promotion -Wfloat-conversion
-Werror``) and called through cffi: its samples against the float64 minimum-jerk formulas
within float32 rounding over random moves, exact A / B and zero derivatives outside the
move, NaN time, how many values it writes, and the refusals of ``min_jerk_init`` (which
the firmware test on QEMU never reaches).
"""

from __future__ import annotations

import hashlib
import importlib.util
import math
import subprocess
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from sea_codegen.codegen.cbuild import STRICT_CFLAGS

SRC = Path(__file__).resolve().parent.parent / "examples" / "firmware"
EPS32 = float(np.finfo(np.float32).eps)
CDEF = """
typedef struct { float a, b, t_start, inv_t, d1, d2, d3; } min_jerk;
int min_jerk_init(min_jerk *m, float a, float b, float t_move, float t_start);
void min_jerk_sample(const min_jerk *m, float t, float *r, int n);
"""


@pytest.fixture(scope="module")
def mj(tmp_path_factory: pytest.TempPathFactory) -> Any:
    import cffi

    work = tmp_path_factory.mktemp("min_jerk")
    key = hashlib.sha256((SRC / "min_jerk.c").read_bytes()
                         + (SRC / "min_jerk.h").read_bytes()).hexdigest()[:8]
    obj = work / "min_jerk.o"
    subprocess.run(["cc", *STRICT_CFLAGS, "-fPIC", "-I", str(SRC), "-c",
                    str(SRC / "min_jerk.c"), "-o", str(obj)], check=True)
    ffi = cffi.FFI()
    ffi.cdef(CDEF)
    modname = f"_min_jerk_{key}"
    ffi.set_source(modname, '#include "min_jerk.h"', include_dirs=[str(SRC)],
                   extra_objects=[str(obj)])
    so = ffi.compile(tmpdir=str(work), verbose=False)
    spec = importlib.util.spec_from_file_location(modname, so)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _move(mj: Any, a: float, b: float, T: float, t0: float) -> Any:
    m = mj.ffi.new("min_jerk *")
    assert mj.lib.min_jerk_init(m, a, b, T, t0) == 0
    return m


def _sample(mj: Any, m: Any, t: float, n: int = 4) -> np.ndarray:
    r = mj.ffi.new("float[5]", [7.0] * 5)
    mj.lib.min_jerk_sample(m, t, r, n)
    return np.array(list(r), dtype=np.float64)


def _numpy(t: float, a: float, b: float, T: float, t0: float) -> np.ndarray:
    """float64 x [m], v [m/s], a [m/s^2], jerk [m/s^3] of the move at t [s]."""
    s = (t - t0) / T
    if s <= 0:
        return np.array([a, 0.0, 0.0, 0.0])
    if s >= 1:
        return np.array([b, 0.0, 0.0, 0.0])
    h = b - a
    return np.array([a + h * (10 * s**3 - 15 * s**4 + 6 * s**5),
                     h / T * (30 * s**2 - 60 * s**3 + 30 * s**4),
                     h / T**2 * (60 * s - 180 * s**2 + 120 * s**3),
                     h / T**3 * (60 - 360 * s + 360 * s**2)])


def test_samples_match_the_float64_formulas(mj: Any) -> None:
    """200 random moves (A, B in +-1 m, T from 10 ms to 10 s, a start up to 100 s), 60
    float32 times each over [t0 - T/4, t0 + 5T/4]: each component within 16 float32
    roundoffs of its largest value over the move (|A| + |B| for the position: the blend
    (1 - p) A + p B); a T 1e-5 longer is outside that."""
    rng = np.random.default_rng(2)
    worst, worst_wrong = 0.0, 0.0
    for _ in range(200):
        a, b = (float(np.float32(v)) for v in rng.uniform(-1, 1, 2))
        T = float(np.float32(10 ** rng.uniform(-2, 1)))
        t0 = float(np.float32(rng.uniform(0, 100)))
        m = _move(mj, a, b, T, t0)
        h = abs(b - a)
        scale = np.array([abs(a) + abs(b), 1.875 * h / T, 5.78 * h / T**2, 60 * h / T**3])
        for t in np.linspace(t0 - T / 4, t0 + 1.25 * T, 60).astype(np.float32):
            got = _sample(mj, m, float(t))[:4]
            # the float64 formulas at the float32 time and the float32 s the C computes
            worst = max(worst, float(np.max(np.abs(got - _numpy(float(t), a, b, T, t0))
                                            / (16 * EPS32 * scale))))
            worst_wrong = max(worst_wrong, float(np.max(
                np.abs(got - _numpy(float(t), a, b, T * (1 + 1e-5), t0))
                / (16 * EPS32 * scale))))
    print(f"min_jerk_sample: max error / tolerance = {worst:.3f}")
    assert worst <= 1.0
    assert worst_wrong > 1.0


def test_outside_the_move_and_at_the_ends(mj: Any) -> None:
    """Before the start, at it, and for a NaN time: exactly A and zeros; at the end and
    after it: exactly B and zeros (even where A + (B - A) is not B in float32)."""
    a, b, T, t0 = 0.7, -0.9, 0.7, 1.25
    assert np.float32(a) + (np.float32(b) - np.float32(a)) != np.float32(b)
    m = _move(mj, a, b, T, t0)
    A, B = float(np.float32(a)), float(np.float32(b))
    for t in (-1e30, 0.0, 1.0, t0):
        assert _sample(mj, m, t)[:4].tolist() == [A, 0.0, 0.0, 0.0], t
    assert _sample(mj, m, math.nan)[:4].tolist() == [A, 0.0, 0.0, 0.0]
    for t in (t0 + T, t0 + T + 1e-3, 1e30, math.inf):
        assert _sample(mj, m, t)[:4].tolist() == [B, 0.0, 0.0, 0.0], t
    inside = _sample(mj, m, t0 + T / 2)
    assert inside[0] == pytest.approx((a + b) / 2, abs=1e-6) and inside[1] * (b - a) > 0


@pytest.mark.parametrize("n", [0, 1, 2, 3, 4])
def test_writes_n_values(mj: Any, n: int) -> None:
    m = _move(mj, 0.0, 0.01, 0.5, 0.0)
    r = _sample(mj, m, 0.2, n)
    assert np.all(r[n:] == 7.0)  # untouched
    assert np.all(r[:n] != 7.0)


@pytest.mark.parametrize(
    ("a", "b", "T", "t0"),
    [(0.0, 0.01, 0.0, 0.0), (0.0, 0.01, -0.5, 0.0), (0.0, 0.01, math.nan, 0.0),
     (0.0, 0.01, math.inf, 0.0), (math.nan, 0.01, 0.5, 0.0), (0.0, -math.inf, 0.5, 0.0),
     (0.0, 0.01, 0.5, math.nan), (0.0, 1.0, 1e-15, 0.0)],  # the last: (B - A)/T^3 overflows
)
def test_init_refuses(mj: Any, a: float, b: float, T: float, t0: float) -> None:
    """Status 1 and the struct untouched (the move in use stays)."""
    m = _move(mj, 0.5, 0.6, 2.0, 3.0)
    before = bytes(mj.ffi.buffer(m))
    assert mj.lib.min_jerk_init(m, a, b, T, t0) == 1
    assert bytes(mj.ffi.buffer(m)) == before
    assert mj.lib.min_jerk_init(m, 0.0, 0.01, 0.5, 0.0) == 0  # a good one is accepted
