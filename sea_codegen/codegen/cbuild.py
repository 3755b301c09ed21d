"""Compile the generated C of a step with cffi (API mode) and call it from Python.

:func:`load_step` builds ``generated/<name>.c`` + ``generated/<name>_api.c`` on demand (never
on import) into a cache outside the source tree and returns a :class:`CStep`, whose methods
mirror :class:`sea_codegen.reference.ReferenceStep`. :func:`load_bic_step` does the same for
the BIC / BIC-AF step (``bic``, ``bic_f32``) and returns a :class:`CBicStep`, mirroring
:class:`sea_codegen.reference.BicReference`.

Build
    The two generated sources are compiled by the C compiler (``$CC``, default ``cc``) with
    :data:`STRICT_CFLAGS` plus ``extra_cflags``, so any warning in the generated code fails
    the build. cffi's own glue module is compiled with its default flags plus
    ``extra_cflags`` (Python's headers are not ``-pedantic`` clean) and linked with the
    objects and ``extra_ldflags``.
Cache
    ``$SEA_CODEGEN_CACHE``, else ``$XDG_CACHE_HOME/sea-codegen``, else
    ``~/.cache/sea-codegen``. The module is named ``_sea_<name>_<hash8>``, the hash covering
    the C sources and headers, every flag, the compiler, the Python and cffi versions; a
    rebuild happens only when one of them changes. Builds hold an exclusive ``flock`` on
    ``<module>.lock`` and publish the shared object by an atomic rename, so concurrent
    test processes neither collide nor see a half-written file.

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
from typing import Any

import numpy as np
import numpy.typing as npt

from sea_codegen.errors import BuildError, GainError

STRICT_CFLAGS: tuple[str, ...] = (
    "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-pedantic",
    "-Wdouble-promotion", "-Wfloat-conversion",
)
"""Flags every generated source must compile cleanly with."""

DEFAULT_GENERATED_DIR = Path(__file__).resolve().parents[2] / "generated"
"""The committed ``generated/`` folder of the repository."""


def cache_dir() -> Path:
    """The build cache: ``$SEA_CODEGEN_CACHE``, ``$XDG_CACHE_HOME/sea-codegen`` or
    ``~/.cache/sea-codegen`` (not created here)."""
    env = os.environ.get("SEA_CODEGEN_CACHE")
    if env:
        return Path(env)
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = Path(xdg) if xdg else Path.home() / ".cache"
    return base / "sea-codegen"


@dataclass(frozen=True)
class _Header:
    real: str
    n: int
    n_tuning: int
    kind: str = "seff"
    """``"seff"`` (state ``x_pred``, :func:`load_step`) or ``"bic"`` (state ``z``,
    :func:`load_bic_step`)."""


BIC_N_TUNING = 7
"""Length of the BIC tuning vector (``bic_gains(const real tuning[7], ...)``)."""


def _parse_header(text: str, name: str) -> _Header:
    up = name.upper()
    real = re.search(r"^\s*(float|double) (x_pred|z)\[\d+\];", text, re.M)
    n = re.search(rf"^#define {up}_N (\d+)$", text, re.M)
    if real is not None and real.group(2) == "z" and n is not None:
        return _Header(real.group(1), int(n.group(1)), BIC_N_TUNING, "bic")
    ng = re.search(rf"^#define {up}_N_TUNING (\d+)$", text, re.M)
    if real is None or n is None or ng is None:
        raise BuildError(f"{name}_api.h: cannot find the state type, {up}_N or {up}_N_TUNING")
    return _Header(real.group(1), int(n.group(1)), int(ng.group(1)))


def _cdef(name: str, h: _Header) -> str:
    r, n, ng = h.real, h.n, h.n_tuning
    if h.kind == "bic":
        return f"""
typedef struct {{ {r} z[{n}]; }} {name}_state;
void {name}_init({name}_state *s, {r} x_m0, {r} x_l0);
int {name}_step({name}_state *s, const {r} y[2], const {r} K[6], {r} u_max, {r} *u);
int {name}_gains(const {r} tuning[{ng}], {r} K[6]);
long {name}_run({name}_state *s, long n_steps, const {r} *y, const {r} K[6],
                {r} u_max, {r} *u);
"""
    return f"""
typedef struct {{ {r} x_pred[{n}]; }} {name}_state;
void {name}_init({name}_state *s);
int {name}_reset({name}_state *s, const {r} x0[{n}]);
int {name}_step({name}_state *s, const {r} y[2], const {r} K[{n}], {r} u_max,
                {r} *u, {r} x_post[{n}]);
int {name}_gains(const {r} tuning[{ng}], {r} K[{n}]);
long {name}_run({name}_state *s, long n_steps, const {r} *y, const {r} K[{n}],
                {r} u_max, {r} *u, {r} *x_post);
"""


def _compiler() -> list[str]:
    return shlex.split(os.environ.get("CC", "cc"))


def _build_key(name: str, files: Sequence[Path], cflags: Sequence[str],
               ldflags: Sequence[str]) -> str:
    import cffi

    h = hashlib.sha256()
    for part in (name, *cflags, "|", *ldflags, "|", *_compiler(), sys.version,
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
            _run([*_compiler(), *STRICT_CFLAGS, *cflags, "-fPIC", "-I", str(src_dir), "-c",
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
    key = _build_key(name, files, extra_cflags, extra_ldflags)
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


class _CArrays:
    """Array marshalling shared by :class:`CStep` and :class:`CBicStep` (which set
    ``ffi``, ``dtype`` and ``_ctype``)."""

    ffi: Any
    dtype: np.dtype[Any]
    _ctype: str

    def _ptr(self, a: npt.NDArray[Any]) -> Any:
        return self.ffi.cast(f"{self._ctype} *", self.ffi.from_buffer(a))

    def _vec(self, v: npt.ArrayLike, n: int) -> npt.NDArray[Any]:
        with np.errstate(over="ignore"):  # > FLT_MAX becomes inf, which the C rejects
            a = np.ascontiguousarray(np.asarray(v, dtype=np.float64).reshape(-1),
                                     dtype=self.dtype)
        if a.shape != (n,):
            raise ValueError(f"expected {n} values, got shape {a.shape}")
        return a

    def _real(self, v: float) -> float:
        """``v`` rounded to :attr:`dtype` (float32: > FLT_MAX becomes inf)."""
        with np.errstate(over="ignore"):
            return float(np.asarray(float(v), dtype=np.float64).astype(self.dtype))


class CStep(_CArrays):
    """One actuator's state and the generated C functions of a step.

    Parameters
    ----------
    module : module
        The cffi extension (attributes ``ffi`` and ``lib``).
    name : str
        The C prefix, e.g. ``"seff_spring_f32"``.
    n, n_tuning : int
        Number of states and tuning values.
    dtype : numpy.dtype
        ``float64`` (double variant) or ``float32`` (``_f32``).

    Attributes
    ----------
    ffi, lib
        cffi's FFI object and the compiled library.
    name : str
    n : int
    n_tuning : int
    dtype : numpy.dtype
    """

    def __init__(self, module: ModuleType, name: str, n: int, n_tuning: int,
                 dtype: npt.DTypeLike) -> None:
        self.ffi: Any = module.ffi
        self.lib: Any = module.lib
        self.name = name
        self.n = n
        self.n_tuning = n_tuning
        self.dtype = np.dtype(dtype)
        self._ctype = "float" if self.dtype == np.float32 else "double"
        self._s: Any = self.ffi.new(f"{name}_state *")
        self._fn = {f: getattr(self.lib, f"{name}_{f}")
                    for f in ("init", "reset", "step", "gains", "run")}
        self.init()

    def init(self) -> None:
        """Zero state (``<name>_init``)."""
        self._fn["init"](self._s)

    def state(self) -> npt.NDArray[Any]:
        """A copy of the struct's ``x_pred`` (units of the state), dtype :attr:`dtype`."""
        return np.frombuffer(self.ffi.buffer(self._s.x_pred), dtype=self.dtype).copy()

    def reset(self, x0: npt.ArrayLike) -> int:
        """``<name>_reset``: set ``x_pred``; 1 (state kept) if ``x0`` is not finite."""
        return int(self._fn["reset"](self._s, self._ptr(self._vec(x0, self.n))))

    def step(self, y: npt.ArrayLike, K: npt.ArrayLike,
             u_max: float) -> tuple[int, float, npt.NDArray[Any]]:
        """``<name>_step``: see :meth:`sea_codegen.reference.ReferenceStep.step`.

        Inputs are cast to :attr:`dtype`. ``x_post`` is NaN unless the status is 0.
        """
        yv, Kv = self._vec(y, 2), self._vec(K, self.n)
        u = self.ffi.new(f"{self._ctype} *")
        x_post = np.full(self.n, np.nan, dtype=self.dtype)
        status = self._fn["step"](self._s, self._ptr(yv), self._ptr(Kv),
                                  self._real(u_max), u, self._ptr(x_post))
        return int(status), float(u[0]), x_post

    def run(self, y_seq: npt.ArrayLike, K: npt.ArrayLike,
            u_max: float) -> tuple[int, npt.NDArray[Any], npt.NDArray[Any]]:
        """``<name>_run`` over the rows of ``y_seq`` (n × 2) [m, m/s²].

        Returns
        -------
        bad : int
            Number of ticks whose status was not 0.
        u : numpy.ndarray
            Applied forces [N], shape (n,) (0 for rejected ticks).
        x_post : numpy.ndarray
            Estimates, shape (n, N) (NaN rows for rejected ticks).
        """
        with np.errstate(over="ignore"):
            ys = np.ascontiguousarray(np.asarray(y_seq, dtype=np.float64).reshape(-1, 2),
                                      dtype=self.dtype)
        Kv = self._vec(K, self.n)
        steps = len(ys)
        u = np.zeros(steps, dtype=self.dtype)
        x_post = np.full((steps, self.n), np.nan, dtype=self.dtype)
        bad = self._fn["run"](self._s, steps, self._ptr(ys), self._ptr(Kv),
                              self._real(u_max), self._ptr(u), self._ptr(x_post))
        return int(bad), u, x_post

    def gains(self, tuning: Sequence[float]) -> npt.NDArray[Any]:
        """``<name>_gains``: K for ``(k_des, P, D[, b_des])`` [N/m, N/m, N s/m, N s/m].

        Raises
        ------
        GainError
            If the C returns a non-zero status: BAD_INPUT for a tuning it refuses (not
            finite, k_des <= 0, b_des < 0, an unstable motor mode), BAD_RESULT for a gain
            not finite (``seff_gains`` also checks the full-state loop's poles).
        """
        t = self._vec(tuning, self.n_tuning)
        K = np.zeros(self.n, dtype=self.dtype)
        status = int(self._fn["gains"](self._ptr(t), self._ptr(K)))
        if status != 0:
            raise GainError(f"{self.name}_gains returned status {status}")
        return K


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
    return CStep(module, name, h.n, h.n_tuning, np.float32 if h.real == "float" else np.float64)


def _load(name: str, kind: str, generated_dir: Path | None, extra_cflags: tuple[str, ...],
          extra_ldflags: tuple[str, ...]) -> tuple[ModuleType, _Header]:
    """Build (if needed) and import step ``name``, checking its header is of ``kind``;
    ``generated_dir`` None: the C of the paper's design
    (:func:`sea_codegen.codegen.backend.generated_dir_for`)."""
    if generated_dir is None:
        from sea_codegen.codegen.backend import paper_generated_dir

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



class CBicStep(_CArrays):
    """One actuator's filter state and the generated BIC / BIC-AF C functions.

    Methods mirror :class:`sea_codegen.reference.BicReference`; inputs are cast to
    :attr:`dtype` (float32 for ``bic_f32``: > FLT_MAX becomes inf, which the C rejects).

    Attributes
    ----------
    ffi, lib
        cffi's FFI object and the compiled library.
    name : str
        The C prefix, ``"bic"`` or ``"bic_f32"``.
    n : int
        Number of filter states (4).
    dtype : numpy.dtype
    """

    n_tuning = BIC_N_TUNING

    def __init__(self, module: ModuleType, name: str, n: int, dtype: npt.DTypeLike) -> None:
        self.ffi: Any = module.ffi
        self.lib: Any = module.lib
        self.name = name
        self.n = n
        self.dtype = np.dtype(dtype)
        self._ctype = "float" if self.dtype == np.float32 else "double"
        self._s: Any = self.ffi.new(f"{name}_state *")
        self._fn = {f: getattr(self.lib, f"{name}_{f}") for f in ("init", "step", "gains", "run")}
        self.init(0.0, 0.0)

    def init(self, x_m0: float, x_l0: float) -> None:
        """``<name>_init``: filters at rest for encoder readings ``(x_m0, x_l0)`` [m]."""
        self._fn["init"](self._s, self._real(x_m0), self._real(x_l0))

    def state(self) -> npt.NDArray[Any]:
        """A copy of the struct's ``z``, dtype :attr:`dtype`."""
        return np.frombuffer(self.ffi.buffer(self._s.z), dtype=self.dtype).copy()

    def set_state(self, z: npt.ArrayLike) -> None:
        """Write ``z`` into the struct (the C API has no reset; for tests), cast to
        :attr:`dtype`."""
        self.ffi.memmove(self._s.z, self._vec(z, self.n).tobytes(), self.n * self.dtype.itemsize)

    def step(self, y: npt.ArrayLike, K: npt.ArrayLike, u_max: float) -> tuple[int, float]:
        """``<name>_step``: ``(status, u)``, see
        :meth:`sea_codegen.reference.BicReference.step`."""
        yv, Kv = self._vec(y, 2), self._vec(K, 6)
        u = self.ffi.new(f"{self._ctype} *")
        status = self._fn["step"](self._s, self._ptr(yv), self._ptr(Kv), self._real(u_max), u)
        return int(status), float(u[0])

    def run(self, y_seq: npt.ArrayLike, K: npt.ArrayLike,
            u_max: float) -> tuple[int, npt.NDArray[Any]]:
        """``<name>_run`` over the rows of ``y_seq`` (n × 2) [m]: (bad count, u (n,) [N])."""
        with np.errstate(over="ignore"):
            ys = np.ascontiguousarray(np.asarray(y_seq, dtype=np.float64).reshape(-1, 2),
                                      dtype=self.dtype)
        Kv = self._vec(K, 6)
        u = np.zeros(len(ys), dtype=self.dtype)
        bad = self._fn["run"](self._s, len(ys), self._ptr(ys), self._ptr(Kv),
                              self._real(u_max), self._ptr(u))
        return int(bad), u

    def gains(self, tuning: Sequence[float]) -> npt.NDArray[Any]:
        """``<name>_gains``: K (6,) for ``(Lambda_P, Lambda_D, k_des, b_des, ff_ref, ff_s, af)``.

        Raises
        ------
        GainError
            If the C returns a non-zero status (non-finite tuning or result).
        """
        K = np.zeros(6, dtype=self.dtype)
        status = int(self._fn["gains"](self._ptr(self._vec(tuning, self.n_tuning)),
                                       self._ptr(K)))
        if status != 0:
            raise GainError(f"{self.name}_gains returned status {status}")
        return K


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
