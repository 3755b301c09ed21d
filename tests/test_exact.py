"""Machine-independent numbers (numeric/exact.py): the generated C's constants do not
depend on the CPU's BLAS kernels."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

from sea_codegen.numeric import estimator as est
from sea_codegen.numeric import exact
from sea_codegen.params import SeaParams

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
