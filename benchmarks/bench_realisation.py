"""How far a sparse realisation of the estimator takes the float32 step on the Cortex-M4F
(run: ``.venv/bin/python benchmarks/bench_realisation.py``; about a minute).

Issue 29 asks for the generated SEFF spring step in at most 150 cycles (Voigt 175) by the
timing model of :mod:`sea_codegen.codegen.m4cycles`. This experiment measures what the
realisation of the filter can give, with ``bench_firmware.py``'s machinery (the same
build, ``-O2 -ffp-contract=off``, the same QEMU trace of ``fw_bench.c``, the same model),
on four variants of each generated step, each with ``x_post`` written (as ``fw_bench.c``
calls it) and with ``x_post = NULL``:

* ``generated``: the committed step (physical state ``x``; API 3's supervision);
* ``generated, no supervision``: its arithmetic alone, the supervision cut out of a copy
  (no NULL, ``u_max`` and ``r`` tests, no gate, finiteness test, counts, slew limit,
  fault; ``u`` is the limited force);
* ``modal``: the state in a real Jordan basis, ``z = T^-1 x`` (:func:`modal_basis`), the
  tick in the ``z_post`` form: ``nu = y - C T z``, ``z_post = z + T^-1 M nu``,
  ``u_raw = K_r r - (K T) z_post`` (``K T`` formed once in ``_gains``, outside the
  interrupt), ``z' = T^-1 A_d T z_post + T^-1 B_d u``, ``x_post = T z_post``; with the
  generated step's supervision around it, unchanged;
* ``modal, no supervision``: that arithmetic alone.

``T^-1 A_d T`` is block diagonal: a Jordan block of the eigenvalue 1 (the common position
with f_ext, and its derivative for Voigt; its ones exact, no multiply), the real pole of the
common velocity (one multiply), the resonance's rotation block (four). Its columns are
scaled so that the encoder row ``C T`` holds ones (no multiply) and the Jordan chain
keeps its ones (:func:`modal_basis`). Everything is derived from the design's matrices
(NumPy), nothing typed. The modal C is an experiment: its numbers are not held to the
float32 bound by the tests, and the generated step does not use it (docs/embedding.md,
"Cost per tick", says why).
"""

from __future__ import annotations

import argparse
import importlib.util
import shutil
import sys
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

import numpy as np

from sea_codegen.numeric.steps import StepDesign, design_step
from sea_codegen.params import SeaParams

HERE = Path(__file__).resolve().parent
STEPS = {"SEFF spring": ("seff-spring", "seff_spring_f32"),
         "SEFF Voigt": ("seff-voigt", "seff_voigt_f32")}
"""The steps measured: bench_firmware's label, the design's name, the files' prefix."""
TICK_START = "        /* measurement update"
TICK_END = "        /* One test for all"
"""The generated step's arithmetic lies between these lines (it ends with ``nu0``, ``nu1``)."""


@dataclass(frozen=True)
class Realisation:
    """The filter in the basis ``x = T z``.

    Attributes
    ----------
    T : numpy.ndarray
        The basis (columns), physical units per unit of ``z``.
    A, B, C, M : numpy.ndarray
        ``T^-1 A_d T``, ``T^-1 B_d`` (a column), ``C T`` and ``T^-1 M``; entries that
        are zero by the structure (round-off: at most 1e-9 of the sum of the magnitudes
        of the products that form them; for ``T``, of its column's largest entry) set to
        0, the Jordan block's ones to 1.
    """

    T: np.ndarray
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    M: np.ndarray


def modal_basis(A: np.ndarray, c0: np.ndarray, tol: float = 1e-6) -> np.ndarray:
    """A real Jordan basis of ``A`` (columns): the chain of the eigenvalue 1 first
    (``(A - I) v1 = 0``, ``(A - I) v_{k+1} = v_k``), each scaled and shifted along ``v1`` so
    that ``c0 v1 = 1`` and ``c0 v_k = 0`` after it (the chain's ones stay exact); then each
    other real eigenvector and each complex pair's real and imaginary parts, scaled so
    that ``c0 v = 1`` (``c0``: a measurement row, the encoder's). Eigenvalues within
    ``tol`` of 1 form the chain."""
    n = A.shape[0]
    w, V = np.linalg.eig(A)
    one = np.abs(w - 1.0) < tol
    eye = np.eye(n)
    _, _, vh = np.linalg.svd(A - eye)
    chain = [vh[-1] / (c0 @ vh[-1])]
    for _ in range(int(one.sum()) - 1):
        v = np.linalg.lstsq(A - eye, chain[-1], rcond=None)[0]
        chain.append(v - (c0 @ v) * chain[0])
    cols = list(chain)
    for k in np.flatnonzero(~one):
        if abs(w[k].imag) < 1e-12:
            cols.append(V[:, k].real)
        elif w[k].imag > 0:
            cols += [V[:, k].real, V[:, k].imag]
    T = np.column_stack(cols)
    for j in range(len(chain), n):
        if abs(c0 @ T[:, j]) > 1e-9 * np.abs(T[:, j]).max():
            T[:, j] /= c0 @ T[:, j]
    return T


def deflection_basis(state: tuple[str, ...]) -> np.ndarray:
    """The physical state with ``x_l`` replaced by the spring's deflection
    ``x_m - x_l`` (``x_l = x_m - z_l``): the rigid motion leaves the deflection, so the
    columns of ``x_m`` in ``A_d`` and in the accelerometer's row of ``C`` become unit
    vectors and zeros."""
    T = np.eye(len(state))
    m, ell = state.index("x_m"), state.index("x_l")
    T[ell, m], T[ell, ell] = 1.0, -1.0
    return T


def realise(design: StepDesign, basis: str = "modal") -> Realisation:
    """The design's filter in :func:`modal_basis` of its ``A_d`` and encoder row, or
    (``basis="deflection"``) :func:`deflection_basis` (the round-off zeros set to 0:
    :class:`Realisation`)."""
    def clean(X: np.ndarray, scale: np.ndarray) -> np.ndarray:
        out = np.array(X, dtype=float)
        out[np.abs(out) <= 1e-9 * scale] = 0.0
        out[np.abs(out - 1.0) < 1e-9] = 1.0
        return out
    T = modal_basis(design.A_d, design.C[0]) if basis == "modal" \
        else deflection_basis(design.state)
    T = clean(T, np.abs(T).max(axis=0, keepdims=True))
    Ti = np.linalg.inv(T)
    a = np.abs
    return Realisation(T, clean(Ti @ design.A_d @ T, a(Ti) @ a(design.A_d) @ a(T)),
                       clean(Ti @ design.B_d, a(Ti) @ a(design.B_d)),
                       clean(design.C @ T, a(design.C) @ a(T)), Ti @ design.M)


def float32_error(design: StepDesign, r: Realisation, ticks: int = 3000,
                  seed: int = 1) -> tuple[float, float]:
    """The error of the float32 estimate ``x_post`` in ``r``'s basis (mapped back through
    ``T``) over the error in the physical basis, each state's largest against the float64
    filter over ``ticks`` ticks of the design's plant driven by a sine of 20 N and noise
    (readings with 1 um and 0.05 m/s^2 of noise): the smallest and the largest ratio over
    the states (NumPy float32 products, not the C's order of operations)."""
    f = np.float32
    A, B, C, M = design.A_d, design.B_d[:, 0], design.C, design.M
    A32, B32, C32, M32 = (np.asarray(X, dtype=f) for X in (A, B, C, M))
    Az, Bz, Cz, Mz, Tz = (np.asarray(X, dtype=f) for X in (r.A, r.B[:, 0], r.C, r.M, r.T))
    rng = np.random.default_rng(seed)
    n = design.n
    x_true, x64 = np.zeros(n), np.zeros(n)
    x32, z32 = np.zeros(n, dtype=f), np.zeros(n, dtype=f)
    err_x, err_z = np.zeros(n), np.zeros(n)
    for k in range(ticks):
        u = 20.0 * np.sin(0.01 * k) + 2.0 * rng.normal()
        x_true = A @ x_true + B * u
        y = C @ x_true + np.array([1e-6, 0.05]) * rng.normal(size=2)
        y32 = y.astype(f)
        xh = x64 + M @ (y - C @ x64)
        x64 = A @ xh + B * u
        xh32 = x32 + M32 @ (y32 - C32 @ x32)
        x32 = A32 @ xh32 + B32 * f(u)
        zh32 = z32 + Mz @ (y32 - Cz @ z32)
        z32 = Az @ zh32 + Bz * f(u)
        err_x = np.maximum(err_x, np.abs(xh32 - xh))
        err_z = np.maximum(err_z, np.abs(Tz @ zh32 - xh))
    return float((err_z / err_x).min()), float((err_z / err_x).max())


def _lit(v: float) -> str:
    return f"{np.float32(v):.9e}f"


def _dot(terms: list[tuple[float, str]]) -> str:
    """The C sum of ``coefficient * name`` (a coefficient 1 or -1 without a multiply, 0
    left out)."""
    out = ""
    for c, name in terms:
        if c == 0.0:
            continue
        term = name if abs(c) == 1.0 else f"({_lit(abs(c))} * {name})"
        out = (("-" if c < 0 else "") + term) if not out else \
            f"({out} {'-' if c < 0 else '+'} {term})"
    return out or "0.0f"


def modal_tick(r: Realisation, n_ref: int) -> str:
    """The C of the modal tick (defines what the generated step's supervision reads:
    ``nu0``, ``nu1``, ``xh*``, ``u_raw``, ``u_lim``, ``xn*``; the state holds ``z``)."""
    n = r.T.shape[0]
    z = [f"z{j}" for j in range(n)]
    zp = [f"zp{j}" for j in range(n)]
    lines = [f"        const float z{j} = s->x_pred[{j}];" for j in range(n)]
    for i in range(2):
        lines.append(f"        const float nu{i} = y[{i}] - "
                     f"{_dot([(r.C[i, j], z[j]) for j in range(n)])};")
    for i in range(n):
        lines.append(f"        const float zp{i} = z{i} + "
                     f"{_dot([(r.M[i, 0], 'nu0'), (r.M[i, 1], 'nu1')])};")
    ref = _dot([(1.0, f"(K[{n + j}] * r[{j}])") for j in range(n_ref)])
    fb = _dot([(1.0, f"(K[{j}] * zp{j})") for j in range(n)])
    lines += [f"        const float u_raw = {ref} - {fb};",
              "        const float t81 = ((u_max < u_raw) ? u_max : u_raw) + 0.f;",
              "        const float u_lim = ((t81 < -u_max) ? -u_max : t81) + 0.f;"]
    for i in range(n):
        lines.append(f"        const float xn{i} = "
                     f"{_dot([*((r.A[i, j], zp[j]) for j in range(n)), (r.B[i, 0], 'u_lim')])};")
        lines.append(f"        const float xh{i} = "
                     f"{_dot([(r.T[i, j], zp[j]) for j in range(n)])};")
    return "\n".join(lines) + "\n"


def modal_gains(r: Realisation) -> str:
    """The C that turns ``_gains``' physical state gains ``g[0..n-1]`` into ``K T``."""
    n = r.T.shape[0]
    lines = ["    {", f"        float gz[{n}];", "        int j;"]
    lines += [f"        gz[{j}] = {_dot([(r.T[i, j], f'g[{i}]') for i in range(n)])};"
              for j in range(n)]
    lines += [f"        for (j = 0; j < {n}; ++j) {{", "            g[j] = gz[j];",
              "        }", "    }"]
    return "\n".join(lines) + "\n"


def _cut(text: str, start: str, end: str, new: str, keep_end: bool = True) -> str:
    """``text`` with the part from the line ``start`` to ``end`` replaced by ``new``."""
    if start not in text or end not in text:
        raise SystemExit(f"the generated step has changed: no {start.strip()!r} or "
                         f"{end.strip()!r} (bench_realisation.py cuts there)")
    a = text.index(start)
    b = text.index(end, a)
    return text[:a] + new + text[b if keep_end else b + len(end):]


def strip_supervision(text: str) -> str:
    """The generated step's API file with the step's supervision cut out (the arithmetic
    and the stores of ``x_post`` and the state kept; ``*u`` the limited force)."""
    text = _cut(text, "    /* NULL checks", "    {\n", "")
    text = _cut(text, TICK_END, "        /* outputs: x_post",
                "        (void)r; (void)u_raw;\n")
    return _cut(text, "        {\n            float u_out = u_lim;",
                "            return status;\n        }\n",
                "        *u = u_lim;\n        return 0;\n", keep_end=False)


def modal_source(text: str, r: Realisation, n_ref: int) -> str:
    """The generated step's API file with the modal tick and ``K T`` in ``_gains``."""
    text = _cut(text, TICK_START, TICK_END, modal_tick(r, n_ref))
    n = r.T.shape[0]
    store = f"    for (i = 0; i < {n + n_ref}; ++i) {{\n        K[i] = g[i];"
    if store not in text:
        raise SystemExit("the generated _gains has changed (bench_realisation.py inserts "
                         "K T before its store of K)")
    return text.replace(store, modal_gains(r) + store, 1)


def _replace(text: str, old: str, new: str, what: str) -> str:
    """``text`` with its one ``old`` replaced by ``new``; a ``SystemExit`` naming
    ``what`` if ``old`` is not there exactly once (a bench built from an unchanged copy
    would measure the wrong thing, or fail in QEMU with no reason given)."""
    if text.count(old) != 1:
        raise SystemExit(f"fw_bench.c has changed: {what} not found once "
                         f"(bench_realisation.py replaces {old.strip()!r})")
    return text.replace(old, new)


def bench_source(text: str, encoder: str, x_post: bool) -> str:
    """``fw_bench.c`` reading the encoder 1 um past ``encoder`` (a C expression of ``s``:
    the model's x_m in the state's basis), with ``x_post`` or NULL."""
    text = _replace(text, "set_ref(r, NR, i);\n        y[0] = s.x_pred[1] + 1e-6f;\n",
                    f"set_ref(r, NR, i);\n        y[0] = {encoder} + 1e-6f;\n",
                    "the SEFF steps' encoder reading")
    if not x_post:
        text = _replace(text, "st = P_STEP(&s, y, r, K, 60.0f, &u, x_post);",
                        "st = P_STEP(&s, y, r, K, 60.0f, &u, (float *)0);\n"
                        "        (void)x_post;", "the SEFF steps' call")
    return text


def _firmware_bench() -> ModuleType:
    spec = importlib.util.spec_from_file_location("bench_firmware", HERE / "bench_firmware.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


VARIANTS: dict[str, Callable[[str, Realisation, int], str] | None] = {
    "generated": None,
    "generated, no supervision": lambda t, r, k: strip_supervision(t),
    "modal": lambda t, r, k: modal_source(t, r, k),
    "modal, no supervision": lambda t, r, k: strip_supervision(modal_source(t, r, k)),
    "deflection": lambda t, r, k: modal_source(t, r, k),
    "deflection, no supervision": lambda t, r, k: strip_supervision(modal_source(t, r, k)),
}


def measure(label: str, variant: str, x_post: bool, work: Path) -> tuple[float, float]:
    """Instructions and cycles per call (r moving) of one variant of one step."""
    fw = _firmware_bench()
    name, prefix = STEPS[label]
    design = design_step(SeaParams.preset("simulation"), name)
    r = realise(design, variant.split(",")[0] if variant.startswith("deflection")
                else "modal")
    gen = work / "gen"
    bench = work / "bench"
    shutil.copytree(fw.GEN, gen)
    shutil.copytree(HERE, bench, ignore=shutil.ignore_patterns("__pycache__", "data"))
    make = VARIANTS[variant]
    api = gen / f"{prefix}_api.c"
    if make is not None:
        api.write_text(make(api.read_text(), r, design.n_ref))
    modal = not variant.startswith("generated")
    enc = _dot([(r.C[0, j], f"s.x_pred[{j}]") for j in range(design.n)]) if modal \
        else "s.x_pred[1]"
    fwb = bench / "fw_bench.c"
    fwb.write_text(bench_source(fwb.read_text(), enc, x_post))
    # the cut leaves unused helpers and variables
    cflags = (*(f for f in fw.CFLAGS if f != "-Werror"), "-w")
    elf, _ = fw._build(label, work, moving=True, gen=gen, bench=bench, cflags=cflags)
    n, c = fw._measure(elf, fw.IMPLS[label].funcs, work)
    return float(n), float(c)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="bench_realisation.py", description=(
        "Cycles per tick (the M4F timing model) of the float32 SEFF steps: generated, "
        "modal realisation, each with and without API 3's supervision, x_post written "
        "or NULL. Needs arm-none-eabi-gcc and qemu-system-arm."))
    parser.parse_args(argv)
    print("Cortex-M4F, float32, -O2 -ffp-contract=off, reference moving; instructions / "
          "cycles (model) per call\n")
    print(f"{'step':12s} {'variant':28s} {'x_post written':>16s} {'x_post NULL':>16s}")
    for label in STEPS:
        for variant in VARIANTS:
            cells = []
            for x_post in (True, False):
                with tempfile.TemporaryDirectory() as tmp:
                    n, c = measure(label, variant, x_post, Path(tmp))
                cells.append(f"{n:6.0f} / {c:6.0f}")
            print(f"{label:12s} {variant:28s} {cells[0]:>16s} {cells[1]:>16s}", flush=True)
    print("\nfloat32 x_post: each state's largest error in the realisation's basis over "
          "the generated basis's (3000 ticks, NumPy float32), smallest and largest ratio; "
          "cond(T)")
    for label, (name, _) in STEPS.items():
        design = design_step(SeaParams.preset("simulation"), name)
        for basis in ("modal", "deflection"):
            r = realise(design, basis)
            lo, hi = float32_error(design, r)
            print(f"{label:12s} {basis:12s} {lo:5.2f} .. {hi:5.2f}   "
                  f"{np.linalg.cond(r.T):9.2e}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
