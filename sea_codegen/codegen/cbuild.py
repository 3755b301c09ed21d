"""Compile the generated C of a step with cffi (API mode) and call it from Python.

:func:`load_step` builds ``generated/<name>.c`` + ``generated/<name>_api.c`` on demand (never
on import) into a cache outside the source tree and returns a :class:`CStep`, whose methods
mirror :class:`sea_codegen.reference.ReferenceStep`. :func:`load_bic_step` does the same for
the BIC / BIC-AF step (``bic``, ``bic_f32``) and returns a :class:`CBicStep`, mirroring
:class:`sea_codegen.reference.BicReference` (both wrappers: :mod:`sea_codegen.codegen.cwrap`).

Build
    The two generated sources are compiled by the C compiler (``$CC``, default ``cc``) with
    :data:`STRICT_CFLAGS`, :data:`HOST_CFLAGS` (``-O3``; results unchanged) and
    ``extra_cflags``, so any warning in the generated code fails the build. cffi's own
    glue module is compiled with its default flags plus ``extra_cflags`` (Python's headers
    are not ``-pedantic`` clean) and linked with the objects and ``extra_ldflags``.
Cache
    ``$SEA_CODEGEN_CACHE``, else ``$XDG_CACHE_HOME/sea-codegen``, else
    ``~/.cache/sea-codegen`` (:func:`sea_codegen.codegen.paths.cache_dir`). The module is
    named ``_sea_<name>_<hash8>``, the hash covering the C sources and headers, every flag
    (the fixed ones too), the compiler, the Python and cffi versions; a rebuild happens
    only when one of them changes. Builds hold an exclusive ``flock`` on ``<module>.lock``
    and publish the shared object by an atomic rename, so concurrent test processes
    neither collide nor see a half-written file.

The float32 variants (``*_f32``) take and return float32 arrays; their accuracy against
the float64 reference is bounded in :mod:`sea_codegen.reference`
(:func:`~sea_codegen.reference.step_error_bound`).
"""

from __future__ import annotations

import fcntl
import functools
import hashlib
import importlib.util
import os
import re
import shlex
import subprocess
import sys
import sysconfig
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

import numpy as np

from sea_codegen.codegen.cwrap import BIC_N_GAINS, BIC_N_REF, BIC_N_TUNING
from sea_codegen.codegen.cwrap import CBicStep as CBicStep
from sea_codegen.codegen.cwrap import CStep as CStep
from sea_codegen.codegen.paths import DEFAULT_GENERATED_DIR as DEFAULT_GENERATED_DIR
from sea_codegen.codegen.paths import cache_dir as cache_dir
from sea_codegen.codegen.paths import paper_generated_dir
from sea_codegen.errors import BuildError

STRICT_CFLAGS: tuple[str, ...] = (
    "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-pedantic",
    "-Wdouble-promotion", "-Wfloat-conversion",
)
"""Flags every generated source must compile cleanly with."""

HOST_CFLAGS: tuple[str, ...] = ("-O3", "-fno-semantic-interposition", "-ffp-contract=off",
                                "-fno-tree-vectorize")
"""Added for the host build of the generated sources (after :data:`STRICT_CFLAGS`, before
``extra_cflags``). None changes a result bit: no ``-ffast-math``, no ``-march`` (the same
IEEE operations in the same order, on any CPU of the architecture the cache is copied
to), and ``-ffp-contract=off`` says what GCC's ``-std=c99`` already implies, for compilers
that would otherwise fuse ``a - c * b`` where the CPU has an FMA (clang on AArch64).
``-fno-semantic-interposition`` lets ``<name>_run`` inline ``<name>_step`` under ``-fPIC``
(instead of calling it through the PLT), so that the state stays in registers over the run:
10 % fewer instructions a tick (callgrind, SEFF spring double: 205 -> 184), 0-8 % less
time depending on the data and the memory layout (the tick is latency-bound, about 60
cycles; ``benchmarks/bench_step.py``). ``-fno-tree-vectorize``: GCC's SLP vectoriser packs
the float32 step's independent products into SSE vectors, and the shuffles lengthen the
latency-bound chain: 27.3 ns a tick of ``run`` against 19.4 ns without it, the double
step's time (which it leaves alone); vectors of independent IEEE operations round as the
scalars do, so no bit changes either way."""

@dataclass(frozen=True)
class _Header:
    real: str
    n: int
    n_tuning: int
    kind: str = "seff"
    """``"seff"`` (state ``x_pred``, :func:`load_step`) or ``"bic"`` (state ``z``,
    :func:`load_bic_step`)."""
    n_ref: int = BIC_N_REF
    """Length of the reference ``r``."""
    self_test: bool = False
    """The header declares ``<name>_self_test`` (generated since API version 1)."""
    has_start: bool = True
    """Whether the header declares ``<name>_start`` (a folder generated before it does
    not)."""
    has_runtime: bool = True
    """Whether the header declares ``<name>_blend`` and ``<name>_shift`` (API version 3)."""
    supervised: bool = False
    """Whether the state holds the supervision (API version 3: the held force, the slew
    setting, the counts and the fault) and the header declares ``<name>_predict``,
    ``_applied`` and ``_slew``."""
    n_y: int = 2
    """Length of ``y`` (``<NAME>_N_Y``; a header without it, the paper's sensors and BIC: 2)."""
    rejects: tuple[str, ...] = ()
    """The sensors' status bits the header defines (``REJECT_X_M_ENC``, ...), in order."""


def _parse_header(text: str, name: str) -> _Header:
    up = name.upper()
    real = re.search(r"^\s*(float|double) (x_pred|z)\[\d+\];", text, re.M)
    n = re.search(rf"^#define {up}_N (\d+)$", text, re.M)
    n_ref = re.search(rf"^#define {up}_N_REF (\d+)$", text, re.M)
    if n_ref is None:
        raise BuildError(f"{name}_api.h: no {up}_N_REF: a step without the reference input "
                         "(generated before it); regenerate it (`sea-codegen generate`)")
    st = re.search(rf"^int {name}_self_test\(void\);$", text, re.M) is not None
    has_start = re.search(rf"^int {name}_start\(", text, re.M) is not None
    has_runtime = re.search(rf"^int {name}_shift\(", text, re.M) is not None
    sup = re.search(rf"^int {name}_applied\(", text, re.M) is not None
    n_y = re.search(rf"^#define {up}_N_Y (\d+)", text, re.M)
    rejects = tuple(re.findall(rf"^#define {up}_(REJECT_\w+) \d+", text, re.M))
    if real is not None and real.group(2) == "z" and n is not None:
        return _Header(real.group(1), int(n.group(1)), BIC_N_TUNING, "bic", self_test=st,
                       has_start=has_start, has_runtime=has_runtime, supervised=sup,
                       rejects=rejects)
    ng = re.search(rf"^#define {up}_N_TUNING (\d+)$", text, re.M)
    if real is None or n is None or ng is None:
        raise BuildError(f"{name}_api.h: cannot find the state type, {up}_N or {up}_N_TUNING")
    return _Header(real.group(1), int(n.group(1)), int(ng.group(1)), n_ref=int(n_ref.group(1)),
                   self_test=st, has_start=has_start, has_runtime=has_runtime,
                   supervised=sup, n_y=2 if n_y is None else int(n_y.group(1)),
                   rejects=rejects)


def _cdef(name: str, h: _Header) -> str:
    return (_cdef_step(name, h) + (f"int {name}_self_test(void);\n" if h.self_test else "")
            + (_cdef_runtime(name, h) if h.has_runtime else ""))


def _cdef_runtime(name: str, h: _Header) -> str:
    """``<name>_blend`` and ``<name>_shift`` (API version 3)."""
    r = h.real
    kg = BIC_N_GAINS if h.kind == "bic" else h.n + h.n_ref
    return (f"int {name}_blend(const {r} K0[{kg}], const {r} K1[{kg}], {r} w, {r} K[{kg}]);\n"
            f"int {name}_shift({name}_state *s, {r} c);\n")


def _supervision(name: str, h: _Header) -> tuple[str, str]:
    """The state's supervision fields and the functions of API version 3 (empty for an
    older header)."""
    if not h.supervised:
        return "", ""
    r = h.real
    hist = f" {r} y1[2]; {r} d1[2];" if h.kind == "bic" else ""
    fields = (f"{hist} {r} u_prev;{f' {r} u_prev2;' if h.kind == 'bic' else ''} {r} du_max; "
              "uint32_t n_sat; uint32_t n_rej; uint32_t fault;")
    funcs = "".join(f"int {name}_{f}({name}_state *s, {r} {a});\n"
                    for f, a in (("predict", "u_applied"), ("applied", "u_applied"),
                                 ("slew", "du_max")))
    up = name.upper()
    funcs += "".join(f"#define {up}_{m} ...\n" for m in (
        *h.rejects, "SATURATED", "FAULT", "REJECTED", "SATURATION_TICKS", "FAULT_TICKS"))
    return fields, funcs


def _cdef_step(name: str, h: _Header) -> str:
    r, n, ng, nr = h.real, h.n, h.n_tuning, h.n_ref
    ny = h.n_y
    start = (f"int {name}_start({name}_state *s, const {r} y0[{ny}], const {r} r0[{nr}]);\n"
             if h.has_start else "")
    fields, funcs = _supervision(name, h)
    start += funcs
    if h.kind == "bic":
        kg = BIC_N_GAINS
        return f"""
typedef struct {{ {r} z[{n}]; {r} z_r[{nr}];{fields} }} {name}_state;
void {name}_init({name}_state *s, {r} x_m0, {r} x_l0, {r} x_lr0);
{start}int {name}_step({name}_state *s, const {r} y[2], const {r} r[{nr}], const {r} K[{kg}],
                {r} u_max, {r} *u);
int {name}_gains(const {r} tuning[{ng}], {r} K[{kg}]);
long {name}_run({name}_state *s, long n_steps, const {r} *y, const {r} *r, const {r} K[{kg}],
                {r} u_max, {r} *u);
"""
    kg = n + nr
    return f"""
typedef struct {{ {r} x_pred[{n}];{fields} }} {name}_state;
void {name}_init({name}_state *s);
int {name}_reset({name}_state *s, const {r} x0[{n}]);
{start}int {name}_step({name}_state *s, const {r} y[{ny}], const {r} r[{nr}], const {r} K[{kg}],
                {r} u_max, {r} *u, {r} x_post[{n}]);
int {name}_gains(const {r} tuning[{ng}], {r} K[{kg}]);
long {name}_run({name}_state *s, long n_steps, const {r} *y, const {r} *r, const {r} K[{kg}],
                {r} u_max, {r} *u, {r} *x_post);
"""


def _compiler() -> list[str]:
    return shlex.split(os.environ.get("CC", "cc"))


def _build_key(name: str, files: Sequence[Path], cflags: Sequence[str],
               ldflags: Sequence[str]) -> str:
    import cffi

    h = hashlib.sha256()
    for part in (name, *STRICT_CFLAGS, *HOST_CFLAGS, "|", *cflags, "|", *ldflags, "|",
                 *_compiler(), sys.version,
                 cffi.__version__, str(sysconfig.get_config_var("EXT_SUFFIX"))):
        h.update(part.encode() + b"\0")
    for f in files:
        h.update(f.name.encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()


def _run(cmd: list[str], cwd: Path) -> None:
    proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        raise BuildError(f"{shlex.join(cmd)} failed:\n{proc.stdout}{proc.stderr}")


def _build(name: str, modname: str, src_dir: Path, h: _Header, target: Path,
           cflags: Sequence[str], ldflags: Sequence[str]) -> None:
    """Compile into a private temporary directory, then rename onto ``target``."""
    import cffi

    with tempfile.TemporaryDirectory(prefix=f".{modname}-", dir=target.parent) as tmp:
        work = Path(tmp)
        objects = []
        for stem in (name, f"{name}_api"):
            obj = work / f"{stem}.o"
            _run([*_compiler(), *STRICT_CFLAGS, *HOST_CFLAGS, *cflags, "-fPIC", "-I",
                  str(src_dir), "-c",
                  str(src_dir / f"{stem}.c"), "-o", str(obj)], work)
            objects.append(str(obj))
        ffi = cffi.FFI()
        ffi.cdef(_cdef(name, h))
        ffi.set_source(modname, f'#include "{name}_api.h"', include_dirs=[str(src_dir)],
                       extra_objects=objects, extra_compile_args=list(cflags),
                       extra_link_args=list(ldflags))
        try:
            so = ffi.compile(tmpdir=str(work), verbose=False)
        except Exception as exc:  # distutils/setuptools raise assorted types
            raise BuildError(f"cffi build of {modname} failed: {exc}") from exc
        os.replace(so, target)


@functools.cache
def _import(modname: str, path: str) -> ModuleType:
    spec = importlib.util.spec_from_file_location(modname, path)
    if spec is None or spec.loader is None:
        raise BuildError(f"cannot load {path}")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def build_module(
    name: str,
    generated_dir: Path = DEFAULT_GENERATED_DIR,
    extra_cflags: tuple[str, ...] = (),
    extra_ldflags: tuple[str, ...] = (),
) -> Path:
    """Build (if not cached) the extension of step ``name``; return its path.

    Raises
    ------
    BuildError
        If a source is missing or the compiler fails (the message holds its output).
    """
    src_dir = Path(generated_dir).resolve()
    files = [src_dir / f for f in (f"{name}.c", f"{name}.h", f"{name}_api.c", f"{name}_api.h")]
    missing = [str(f) for f in files if not f.is_file()]
    if missing:
        raise BuildError(f"missing generated sources: {', '.join(missing)}")
    h = _parse_header(files[3].read_text(encoding="utf-8"), name)
    # the cdef too: what the module exposes changes with this module, not with the sources
    key = _build_key(name, files, (*extra_cflags, _cdef(name, h)), extra_ldflags)
    modname = f"_sea_{name}_{key[:8]}"
    cache = cache_dir()
    cache.mkdir(parents=True, exist_ok=True)
    target = cache / f"{modname}{sysconfig.get_config_var('EXT_SUFFIX') or '.so'}"
    if target.is_file():
        return target
    with open(cache / f"{modname}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            if not target.is_file():  # another process may have built it meanwhile
                _build(name, modname, src_dir, h, target, extra_cflags, extra_ldflags)
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)
    return target


def load_step(
    name: str,
    generated_dir: Path | None = None,
    extra_cflags: tuple[str, ...] = (),
    extra_ldflags: tuple[str, ...] = (),
) -> CStep:
    """Build (if needed), load and wrap the generated step ``name``.

    Parameters
    ----------
    name : str
        ``seff_spring``, ``seff_spring_f32``, ``seff_voigt`` or ``seff_voigt_f32``.
    generated_dir : Path or None
        Folder with ``<name>.c/.h`` and ``<name>_api.c/.h``; None (default): the paper's
        design, the repository's ``generated/`` (or, installed, generated into the cache).
    extra_cflags, extra_ldflags : tuple of str
        Added to the compile and link commands (e.g. sanitizers); part of the cache key.

    Returns
    -------
    CStep
        A fresh state (``init`` called) on the shared loaded module.

    Raises
    ------
    BuildError
        If the sources are missing or do not compile with :data:`STRICT_CFLAGS`.
    """
    module, h = _load(name, "seff", generated_dir, extra_cflags, extra_ldflags)
    return CStep(module, name, h.n, h.n_tuning, np.float32 if h.real == "float" else np.float64,
                 n_ref=h.n_ref, n_y=h.n_y)


def _load(name: str, kind: str, generated_dir: Path | None, extra_cflags: tuple[str, ...],
          extra_ldflags: tuple[str, ...]) -> tuple[ModuleType, _Header]:
    """Build (if needed) and import step ``name``, checking its header is of ``kind``;
    ``generated_dir`` None: the C of the paper's design
    (:func:`sea_codegen.codegen.paths.paper_generated_dir`)."""
    if generated_dir is None:
        generated_dir = paper_generated_dir()
    src = Path(generated_dir).resolve()
    header = src / f"{name}_api.h"
    if header.is_file():
        h = _parse_header(header.read_text(encoding="utf-8"), name)
        if h.kind != kind:
            loader = "load_bic_step" if h.kind == "bic" else "load_step"
            raise BuildError(f"{name} is a {h.kind} step: load it with {loader}")
    path = build_module(name, src, extra_cflags, extra_ldflags)
    h = _parse_header(header.read_text(encoding="utf-8"), name)
    return _import(path.name.split(".")[0], str(path)), h



def load_bic_step(
    name: str = "bic",
    generated_dir: Path | None = None,
    extra_cflags: tuple[str, ...] = (),
    extra_ldflags: tuple[str, ...] = (),
) -> CBicStep:
    """Build (if needed), load and wrap the generated BIC / BIC-AF step ``name``
    (``bic`` or ``bic_f32``); same build, cache and flags as :func:`load_step`.

    Returns
    -------
    CBicStep
        A fresh state (``init(0, 0)``) on the shared loaded module.

    Raises
    ------
    BuildError
        If the sources are missing, do not compile with :data:`STRICT_CFLAGS`, or are not a
        BIC step.
    """
    module, h = _load(name, "bic", generated_dir, extra_cflags, extra_ldflags)
    return CBicStep(module, name, h.n, np.float32 if h.real == "float" else np.float64)
