"""Machine-independent numbers (the package numeric/exact/): the generated C's constants do not
depend on the CPU's BLAS kernels."""

from __future__ import annotations

import os
import subprocess
import sys
from fractions import Fraction
from pathlib import Path
from typing import Any

import mpmath
import numpy as np
import pytest
import scipy.linalg

from sea_codegen.errors import NumericalError
from sea_codegen.numeric import estimator as est
from sea_codegen.numeric import exact
from sea_codegen.numeric.exact import fixed_expm
from sea_codegen.params import FIELDS, SeaParams

ROOT = Path(__file__).resolve().parent.parent
P = SeaParams.preset("simulation")


def _model(order: int = 0, params: SeaParams = P) -> est.DiscreteModel:
    return est.discretize(est.numeric_model(params, order, "load", "none"), 1e-3)


def test_expm_solve_matmul_agree_with_lapack() -> None:
    rng = np.random.default_rng(4)
    for n in (2, 5, 8):
        a = rng.normal(size=(n, n))
        np.testing.assert_allclose(exact.expm(a), scipy.linalg.expm(a), rtol=1e-12,
                                   atol=1e-13)
        b = rng.normal(size=(n, 3))
        np.testing.assert_allclose(exact.solve(a, b), np.linalg.solve(a, b), rtol=1e-10)
        np.testing.assert_allclose(exact.matmul(a, b, b.T), a @ b @ b.T, rtol=1e-13,
                                   atol=1e-13)
        s = exact.symmetric_product(a, a.T)
        assert np.array_equal(s, s.T)
    assert not np.signbit(exact.matmul(np.array([[-0.0]]), np.array([[1.0]]))).any()


def _mp(a: Any) -> Any:
    return mpmath.matrix([[mpmath.mpf(float(v)) for v in row] for row in np.atleast_2d(a)])


def _doubles(m: Any) -> np.ndarray:
    """An mpmath matrix rounded to the nearest doubles (mpmath rounds correctly)."""
    return np.array([[float(m[i, j]) for j in range(m.cols)] for i in range(m.rows)]) + 0.0


def _mp_expm(a: np.ndarray) -> np.ndarray:
    with mpmath.workdps(60):
        return _doubles(mpmath.expm(_mp(a)))


def _mp_dare(A: np.ndarray, C: np.ndarray, Q: np.ndarray, R: np.ndarray, P0: np.ndarray
             ) -> tuple[np.ndarray, np.ndarray]:
    """The filter DARE's P and M at 60 digits: five Newton steps of the mpmath version
    (the corrections' Stein equations in double; exact.py takes three)."""
    d = np.sqrt(np.abs(np.diag(P0)))
    with mpmath.workdps(60):
        a, c, q, r, p = (_mp(x) for x in (A, C, Q, R, P0))
        for _ in range(5):
            m = p * c.T * mpmath.inverse(c * p * c.T + r)
            resid = a * (p - m * c * p) * a.T + q - p
            F = _doubles(a * (mpmath.eye(a.rows) - m * c)) / d[:, None] * d[None, :]
            X = scipy.linalg.solve_discrete_lyapunov(F, _doubles(resid + resid.T) / 2
                                                     / np.outer(d, d))
            p = p + _mp(0.5 * (X + X.T) * np.outer(d, d))
        return _doubles(p), _doubles(p * c.T * mpmath.inverse(c * p * c.T + r))


def _random_designs(seed: int, count: int, monkeypatch: pytest.MonkeyPatch
                    ) -> list[tuple[est.DiscreteModel, list[np.ndarray]]]:
    """Discrete models of random plants (each parameter of the simulation preset times
    10**U(-1, 1): nonzero entries of A from ~0.3 to ~1e5 [1/s, 1/s²]), random noises
    (PSDs over seven decades: Q from ~1e-25 to ~1), both force orders, Ts of 0.5, 1 or
    2 ms; with the matrices discretize gave expm (its ZOH and Van Loan blocks)."""
    rng = np.random.default_rng(seed)
    seen: list[np.ndarray] = []
    expm = exact.expm
    monkeypatch.setattr(exact, "expm", lambda m: seen.append(np.array(m)) or expm(m))
    out = []
    for i in range(count):
        params = SeaParams(**{f: getattr(P, f) * 10 ** rng.uniform(-1, 1) for f in FIELDS})
        noise = est.NoiseSpec(motor_force_psd=10 ** rng.uniform(-8, -3),
                              force_psd=10 ** rng.uniform(-1, 6))
        nm = est.numeric_model(params, i % 2, "load", "none")
        seen.clear()
        out.append((est.discretize(nm, float(rng.choice([5e-4, 1e-3, 2e-3])), noise),
                    list(seen)))
    monkeypatch.setattr(exact, "expm", expm)
    return out


def test_expm_gives_the_correctly_rounded_doubles(monkeypatch: pytest.MonkeyPatch) -> None:
    """The doubles nearest to e^A (mpmath at 60 digits) on the matrices discretize makes
    for random plants and noises, and on random dense ones (norms 1.5 to 10: squared)."""
    designs = _random_designs(7, 4, monkeypatch)
    mats = [m for _, seen in designs for m in seen]
    assert [m.shape for m in mats] == [(6, 6), (10, 10), (7, 7), (12, 12)] * 2
    rng = np.random.default_rng(3)
    mats += [rng.normal(size=(n, n)) * scale for n, scale in ((3, 0.3), (5, 2.0), (8, 1.0))]
    for m in mats:
        got = exact.expm(m)
        ref = _mp_expm(m)
        assert np.array_equal(got, ref), (m.shape, np.argwhere(got != ref))


@pytest.mark.parametrize("a", [
    [[800.0]],  # beyond double range: inf
    [[-700.0]],  # 1e-304: the precision raised until the entry has its digits
    [[1.0, -1.0], [1.0, -1.0]],  # nilpotent part: an entry cancels to exactly 0
    [[-50.0, 1.0], [0.0, 1.0]],  # entries 2e-22 and 2.7 from one exponential
    [[0.0, 1e10], [-1e-10, 0.0]],  # balanced to a rotation
    [[1.0, 1e300], [0.0, 1.0]],  # norm beyond 2**32 even balanced: mpmath, as before
])
def test_expm_of_extreme_matrices(a: list[list[float]]) -> None:
    assert np.array_equal(exact.expm(np.array(a)), _mp_expm(np.array(a)))


def test_refined_dare_gives_the_correctly_rounded_doubles(monkeypatch: pytest.MonkeyPatch
                                                          ) -> None:
    for dm, _ in _random_designs(11, 4, monkeypatch):
        P0 = scipy.linalg.solve_discrete_are(dm.A.T, dm.C.T, dm.Q, dm.R)
        P0 = 0.5 * (P0 + P0.T)
        P, M = exact.refine_filter_dare(dm.A, dm.C, dm.Q, dm.R, P0)
        Pr, Mr = _mp_dare(dm.A, dm.C, dm.Q, dm.R, P0)
        assert np.array_equal(P, Pr) and np.array_equal(M, Mr)


def _fractions(a: np.ndarray) -> list[list[Fraction]]:
    return [[Fraction(float(v)) for v in row] for row in np.atleast_2d(a)]


def _fmul(a: list[list[Fraction]], b: list[list[Fraction]]) -> list[list[Fraction]]:
    return [[sum((x * y for x, y in zip(row, col, strict=True)), Fraction(0))
             for col in zip(*b, strict=True)] for row in a]


def _fsolve(a: list[list[Fraction]], b: list[list[Fraction]]) -> list[list[Fraction]]:
    n = len(a)
    m = [ra + rb for ra, rb in zip(a, b, strict=True)]
    for k in range(n):
        piv = next(i for i in range(k, n) if m[i][k] != 0)
        m[k], m[piv] = m[piv], m[k]
        for i in range(n):
            if i != k:
                f = m[i][k] / m[k][k]
                m[i] = [x - f * y for x, y in zip(m[i], m[k], strict=True)]
    return [[x / m[i][i] for x in m[i][n:]] for i in range(n)]


def test_products_and_solve_are_exact_then_rounded() -> None:
    """matmul, symmetric_product and solve round the exact rational result (entries
    over 40 decades, of both signs, with zeros)."""
    rng = np.random.default_rng(5)
    for n in (1, 3, 6):
        def rand(r: int, c: int) -> np.ndarray:
            x = rng.choice([-1.0, 1.0], (r, c)) * 10 ** rng.uniform(-20, 20, (r, c))
            return np.where(rng.random((r, c)) < 0.2, 0.0, x)
        a, b, c = rand(n, n), rand(n, 2), rand(2, n)
        fa, fb, fc = _fractions(a), _fractions(b), _fractions(c)
        assert np.array_equal(exact.matmul(a, b, c),
                              np.array(_fmul(_fmul(fa, fb), fc), dtype=float))
        ab = _fmul(fa, _fractions(a.T))
        sym = [[(ab[i][j] + ab[j][i]) / 2 for j in range(n)] for i in range(n)]
        assert np.array_equal(exact.symmetric_product(a, a.T), np.array(sym, dtype=float))
        a = a + np.diag(10.0 ** rng.uniform(-20, 20, n))  # nonsingular
        assert np.array_equal(exact.solve(a, b),
                              np.array(_fsolve(_fractions(a), fb), dtype=float))
    # typed (a one-line CLI message, not a traceback)
    with pytest.raises(NumericalError, match="exact: the matrix is singular"):
        exact.solve(np.ones((2, 2)), np.ones(2))
    with pytest.raises(NumericalError, match="exact: the matrices must be finite"):
        exact.symmetric_product(np.full((2, 2), np.inf), np.eye(2))


def test_fixed_point_limbs_compute_in_exact_integers() -> None:
    """The int64 limbs of expm: the values they hold are exact integers (units of
    2**-F); a product is the exact one floored to F bits (within one unit: a carry may
    stay in the dropped limbs), a division the exact floor."""
    rng = np.random.default_rng(2)
    fx = fixed_expm._Fixed(4, 150)
    mant = rng.integers(-(2**53) + 1, 2**53, size=(2, 4, 4))
    pos = rng.integers(-60, fx.F + 30, size=(2, 4, 4))
    x, y = fx.place(mant[0], pos[0]), fx.place(mant[1], pos[1])
    vx, vy = fx.ints(x), fx.ints(y)
    floor = np.vectorize(lambda m, p: m << p if p >= 0 else m >> -p, otypes=[object])
    assert np.array_equal(vx, floor(mant[0].astype(object), pos[0].astype(object)))
    err = fx.ints(fx.mul(x, y)) - ((vx @ vy) >> fx.F)
    assert np.all(np.abs(err) <= 1)
    assert np.array_equal(fx.ints(fx.div(x, 3**20)), vx // 3**20)


@pytest.mark.parametrize("order", [0, 1])
def test_refined_dare_is_the_solution_whatever_the_start(order: int) -> None:
    dm = _model(order)
    P0 = scipy.linalg.solve_discrete_are(dm.A.T, dm.C.T, dm.Q, dm.R)
    P0 = 0.5 * (P0 + P0.T)
    Pr, M = exact.refine_filter_dare(dm.A, dm.C, dm.Q, dm.R, P0)
    # a start off by 1e-10 (relative: far more than any two LAPACKs differ) gives the
    # same doubles
    rng = np.random.default_rng(1)
    noisy = P0 * (1.0 + 1e-10 * rng.standard_normal(P0.shape))
    Pr2, M2 = exact.refine_filter_dare(dm.A, dm.C, dm.Q, dm.R, 0.5 * (noisy + noisy.T))
    assert np.array_equal(M, M2) and np.array_equal(Pr, Pr2)
    # ... and solves the DARE to the rounding of P, scaled by its diagonal
    S = dm.C @ Pr @ dm.C.T + dm.R
    res = (dm.A @ Pr @ dm.A.T - dm.A @ Pr @ dm.C.T @ np.linalg.solve(S, dm.C @ Pr @ dm.A.T)
           + dm.Q - Pr)
    d = np.sqrt(np.diag(Pr))
    assert np.max(np.abs(res) / np.outer(d, d)) < 1e-12
    np.testing.assert_allclose(M, Pr @ dm.C.T @ np.linalg.inv(S), rtol=1e-9)


@pytest.mark.slow
def test_generated_c_does_not_depend_on_the_blas_kernel(tmp_path: Path) -> None:
    """`sea-codegen generate` with OpenBLAS forced onto another kernel family (Prescott:
    SSE3, no FMA, no AVX) writes the committed generated/ byte for byte. Before
    numeric/exact.py it did not (6 of 24 files differed in the last digits of the Kalman
    gain and of the BIC filters)."""
    env = dict(os.environ, OPENBLAS_CORETYPE="Prescott", OPENBLAS_VERBOSE="2")
    out = tmp_path / "gen"
    proc = subprocess.run([sys.executable, "-m", "sea_codegen.cli", "generate", "--out",
                           str(out)], cwd=ROOT, env=env, capture_output=True, text=True,
                          timeout=600, check=False)
    assert proc.returncode == 0, proc.stderr[-2000:]
    # OpenBLAS says which kernel it took (a pre-SSE4 one; the default here is a Zen or
    # Haswell one)
    assert "Core: " in proc.stdout + proc.stderr
    differ = [p.name for p in sorted(out.iterdir())
              if p.read_bytes() != (ROOT / "generated" / p.name).read_bytes()]
    assert differ == []
