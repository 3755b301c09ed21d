"""``benchmarks/bench_realisation.py``'s realisations of the filter (the measurement in
QEMU is not a test): each computes the generated step's tick, ``x_post``, ``u`` and the
next state, in its basis, and has the sparsity the cycle figures of docs/embedding.md
rest on."""

from __future__ import annotations

from pathlib import Path
from types import ModuleType

import numpy as np
import pytest

from sea_codegen.codegen import emulator
from sea_codegen.numeric.steps import design_step
from sea_codegen.params import SeaParams
from tests._bench import BENCHMARKS, load_bench


def _bench() -> ModuleType:
    return load_bench("bench_realisation")


@pytest.mark.parametrize("name", ["seff-spring", "seff-voigt"])
@pytest.mark.parametrize("basis", ["modal", "deflection"])
def test_the_realisation_computes_the_physical_tick(name: str, basis: str) -> None:
    """z = T^-1 x, z_post = z + T^-1 M (y - C T z), u = K_r r - (K T) z_post,
    z' = T^-1 A T z_post + T^-1 B u: T z_post, u and T z' are the physical tick's."""
    d = design_step(SeaParams.preset("simulation"), name)
    r = _bench().realise(d, basis)
    rng = np.random.default_rng(3)
    x = rng.normal(size=d.n) * np.array([0.1, 1e-3, 0.1, 1e-3, 5.0, 50.0][:d.n])
    y = d.C @ x + rng.normal(size=2) * [1e-6, 0.1]
    K = rng.normal(size=d.n) * 1e3
    xh = x + d.M @ (y - d.C @ x)
    u = -K @ xh
    xn = d.A_d @ xh + d.B_d[:, 0] * u
    z = np.linalg.solve(r.T, x)
    zp = z + r.M @ (y - r.C @ z)
    uz = -(K @ r.T) @ zp
    zn = r.A @ zp + r.B[:, 0] * uz
    assert np.allclose(r.T @ zp, xh, rtol=1e-9, atol=1e-12)
    assert uz == pytest.approx(u, rel=1e-9)
    assert np.allclose(r.T @ zn, xn, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize(("name", "chain"), [("seff-spring", 2), ("seff-voigt", 3)])
def test_the_modal_basis_is_sparse(name: str, chain: int) -> None:
    """T^-1 A_d T: the Jordan chain of the eigenvalue 1 (the common position with f_ext,
    and fdot_ext for Voigt) with exact ones, the resonance's 2x2 block, the velocity pole;
    the encoder row of C T holds ones and zeros only (no multiply)."""
    d = design_step(SeaParams.preset("simulation"), name)
    r = _bench().realise(d, "modal")
    jordan = np.eye(chain) + np.eye(chain, k=1)
    assert np.array_equal(r.A[:chain, :chain], jordan)
    assert np.count_nonzero(r.A) == chain + (chain - 1) + 4 + 1
    assert set(np.unique(r.C[0])) <= {0.0, 1.0}


@pytest.mark.parametrize("name", ["seff-spring", "seff-voigt"])
def test_the_deflection_basis_makes_the_common_position_a_unit_column(name: str) -> None:
    """With x_l replaced by x_m - x_l, A_d's column of x_m is the unit vector (rigid
    motion), and the accelerometer's row does not read x_m."""
    d = design_step(SeaParams.preset("simulation"), name)
    r = _bench().realise(d, "deflection")
    m = d.state.index("x_m")
    assert np.array_equal(r.A[:, m], np.eye(d.n)[m])
    assert r.C[1, m] == 0.0 and r.C[0, m] == 1.0


def test_help_runs_nothing(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        _bench().main(["--help"])
    assert exc.value.code == 0
    assert "x_post written or NULL" in " ".join(capsys.readouterr().out.split())


@pytest.mark.parametrize("name", ["seff-spring", "seff-voigt"])
def test_the_float32_error_of_the_realisations(name: str) -> None:
    """docs/embedding.md: in float32 the modal basis's estimate errs more than the
    physical one's on every state (its T far from orthogonal: cond 7e3, 7e6), the
    deflection basis's less or as much."""
    bench = _bench()
    d = design_step(SeaParams.preset("simulation"), name)
    lo, _ = bench.float32_error(d, bench.realise(d, "modal"))
    assert lo > 1.2
    _, hi = bench.float32_error(d, bench.realise(d, "deflection"))
    assert hi < 1.0


def test_the_bench_source_reads_the_encoder_in_the_realisations_basis() -> None:
    """The SEFF steps' encoder reading of ``fw_bench.c`` is replaced by the modal basis's
    x_m, and the call by one with ``x_post = NULL``; a ``fw_bench.c`` without the lines
    replaced is refused with the reason (issue 27's sensor-set block between the reading
    and the call had left the copy unchanged: the modal step ran on the physical basis's
    reading, and QEMU exited 1 with no reason given)."""
    bench = _bench()
    text = (BENCHMARKS / "fw_bench.c").read_text(encoding="utf-8")
    out = bench.bench_source(text, "ENC(s)", x_post=False)
    seff = out.split("P(init)(&s);", 1)[1]
    assert "y[0] = ENC(s) + 1e-6f;" in seff and "s.x_pred[1] + 1e-6f" not in seff
    assert "&u, (float *)0);" in seff and "&u, x_post);" not in seff
    assert out.split("P(init)(&s);", 1)[0] == text.split("P(init)(&s);", 1)[0]
    with pytest.raises(SystemExit, match="encoder reading not found once"):
        bench.bench_source(text.replace("set_ref(r, NR, i);\n", "set_ref(r, NR, i); "),
                           "ENC(s)", x_post=True)


@pytest.mark.embedded
def test_the_modal_variant_runs_on_the_emulated_m4f(tmp_path: Path) -> None:
    """The modal SEFF spring step (API 3's supervision kept, ``x_post = NULL``) builds and
    runs in QEMU with every tick within the gate (``fw_bench.c`` exits with an error on a
    rejected tick or a NaN force, and ``measure`` raises), and costs fewer cycles than the
    generated step measured the same way (the point of the realisation: the modal
    ``A`` has 5 multiplies where ``A_d`` has 20)."""
    if not emulator.toolchain_available():
        pytest.fail("arm-none-eabi-gcc / qemu-system-arm missing: `make toolchain`")
    bench = _bench()
    (tmp_path / "g").mkdir()
    (tmp_path / "m").mkdir()
    n_gen, c_gen = bench.measure("SEFF spring", "generated", False, tmp_path / "g")
    n_mod, c_mod = bench.measure("SEFF spring", "modal", False, tmp_path / "m")
    assert 0 < n_mod < n_gen and 0 < c_mod < c_gen
