"""Python wrappers of one compiled step (:mod:`sea_codegen.codegen.cbuild` builds and loads
them): :class:`CStep` mirrors :class:`sea_codegen.reference.ReferenceStep`, :class:`CBicStep`
mirrors :class:`sea_codegen.reference.BicReference`, method for method.

Gains as the C writes them: ``<name>_gains`` fills ``K[N_GAINS]`` with the N feedback gains
and then the N_REF reference gains (:meth:`CStep.all_gains`); :meth:`CStep.gains` returns
the N feedback gains alone, as before the reference. ``step`` and ``run`` take either: a
``K`` of N gains is padded with zero reference gains (and then refuses a non-zero ``r``).

Per tick in a loop, use the bound step of ``bind(K, u_max)`` (:mod:`sea_codegen.codegen.
cfast`): the same results, bit for bit, without ``step``'s NumPy conversions.
"""

from __future__ import annotations

from collections.abc import Sequence
from types import ModuleType
from typing import Any

import numpy as np
import numpy.typing as npt

from sea_codegen.codegen.cfast import BoundBicStep, BoundStep
from sea_codegen.errors import GainError

BIC_N_TUNING = 7
"""Length of the BIC tuning vector (``bic_gains(const real tuning[7], ...)``)."""
BIC_N_REF = 3
"""Length of the BIC reference ``r = [x_lr, xdot_lr, xddot_lr]``."""
BIC_N_GAINS = 12
"""``K[12]`` of the BIC step: 6 gains on the signals, 6 reference gains."""


class _CArrays:
    """Array marshalling shared by :class:`CStep` and :class:`CBicStep` (which set
    ``ffi``, ``dtype``, ``_ctype``, ``n``, ``n_ref``, ``n_r`` and ``n_gains``)."""

    ffi: Any
    lib: Any
    name: str
    _s: Any
    """The C state struct (``<name>_state *``)."""
    dtype: np.dtype[Any]
    _ctype: str
    _n_fb: int
    """Number of feedback gains (the first ones of ``K``)."""
    n_r: int
    """Length of the reference input ``r``."""
    n_y: int = 2
    """Length of ``y`` (BIC and the paper's SEFF sensors: 2)."""
    n_gains: int

    def _ptr(self, a: npt.NDArray[Any]) -> Any:
        return self.ffi.cast(f"{self._ctype} *", self.ffi.from_buffer(a))

    def _vec(self, v: npt.ArrayLike, n: int) -> npt.NDArray[Any]:
        with np.errstate(over="ignore"):  # > FLT_MAX becomes inf, which the C rejects
            a = np.ascontiguousarray(np.asarray(v, dtype=np.float64).reshape(-1),
                                     dtype=self.dtype)
        if a.shape != (n,):
            raise ValueError(f"expected {n} values, got shape {a.shape}")
        return a

    def _mat(self, v: npt.ArrayLike, cols: int) -> npt.NDArray[Any]:
        if (isinstance(v, np.ndarray) and v.dtype == self.dtype and v.ndim == 2
                and v.shape[1] == cols and v.flags.c_contiguous):
            return v  # what the C reads already (the float64 round trip changes no value)
        with np.errstate(over="ignore"):
            return np.ascontiguousarray(np.asarray(v, dtype=np.float64).reshape(-1, cols),
                                        dtype=self.dtype)

    def _out(self, a: npt.NDArray[Any] | None, shape: tuple[int, ...]) -> npt.NDArray[Any]:
        """An output of ``run``: ``a`` when given (a writeable C-contiguous array of
        :attr:`dtype` and ``shape``, else ValueError), else a new one, not filled (the C
        writes it)."""
        if a is None:
            return np.empty(shape, dtype=self.dtype)
        if not (isinstance(a, np.ndarray) and a.dtype == self.dtype and a.shape == shape
                and a.flags.c_contiguous and a.flags.writeable):
            raise ValueError(f"out: expected a writeable C-contiguous {self.dtype} array "
                             f"of shape {shape}")
        return a

    def _real(self, v: float) -> float:
        """``v`` rounded to :attr:`dtype` (float32: > FLT_MAX becomes inf)."""
        with np.errstate(over="ignore"):
            return float(np.asarray(float(v), dtype=np.float64).astype(self.dtype))

    def _gains_arg(self, K: npt.ArrayLike, r: npt.ArrayLike | None) -> npt.NDArray[Any]:
        """``K[N_GAINS]`` for the C: all the gains, or the feedback gains padded with zero
        reference gains (then a non-zero reference ``r`` is refused)."""
        k = np.asarray(K, dtype=np.float64).reshape(-1)
        if k.shape == (self._n_fb,):
            if r is not None and bool(np.any(np.asarray(r, dtype=np.float64) != 0.0)):
                raise ValueError(f"K has the {self._n_fb} feedback gains only: pass the "
                                 f"{self.n_gains} gains of all_gains to use a reference")
            k = np.concatenate([k, np.zeros(self.n_gains - self._n_fb)])
        return self._vec(k, self.n_gains)

    def _ref_arg(self, r: npt.ArrayLike | None) -> Any:
        """The C pointer for ``r`` (NULL for None, the reference at rest at 0)."""
        if r is None:
            return self.ffi.NULL, None
        a = self._vec(r, self.n_r)
        return self._ptr(a), a

    def start(self, y0: npt.ArrayLike, r0: npt.ArrayLike | None = None) -> int:
        """``<name>_start``: the state from the first readings ``y0`` [SI, as ``y``] and
        the first reference ``r0`` (None: NULL); 1 (state kept) for a non-finite one. See
        :meth:`sea_codegen.reference.ReferenceStep.start` and
        :meth:`sea_codegen.reference.BicReference.start`."""
        fn = getattr(self.lib, f"{self.name}_start")
        y = self._vec(y0, self.n_y)
        rp, _keep = self._ref_arg(r0)
        return int(fn(self._s, self._ptr(y), rp))

    def blend(self, K0: npt.ArrayLike, K1: npt.ArrayLike, w: float
              ) -> tuple[int, npt.NDArray[Any]]:
        """``<name>_blend``: ``(status, K)``, :math:`K = (1 - w)K_0 + wK_1` of the
        :attr:`n_gains` gains (see :func:`sea_codegen.reference.blend`); ``K`` NaN unless
        the status is 0 (the C does not write it)."""
        k0, k1 = self._vec(K0, self.n_gains), self._vec(K1, self.n_gains)
        K = np.full(self.n_gains, np.nan, dtype=self.dtype)
        fn = getattr(self.lib, f"{self.name}_blend")
        status = int(fn(self._ptr(k0), self._ptr(k1), self._real(w), self._ptr(K)))
        return status, K

    def shift(self, c: float) -> int:
        """``<name>_shift``: the state's positions re-based by ``c`` [m] (see
        :meth:`sea_codegen.reference.ReferenceStep.shift`); its status."""
        return int(getattr(self.lib, f"{self.name}_shift")(self._s, self._real(c)))

    def predict(self, u_applied: float) -> int:
        """``<name>_predict``: a tick without a usable reading, the time update with
        ``u_applied`` [N] alone (see :meth:`sea_codegen.reference.ReferenceStep.predict`,
        :meth:`sea_codegen.reference.BicReference.predict`); its status."""
        return int(getattr(self.lib, f"{self.name}_predict")(
            self._s, self._real(u_applied)))

    def applied(self, u_applied: float) -> int:
        """``<name>_applied``: the force the plant got this tick [N] (see
        :meth:`sea_codegen.reference.ReferenceStep.applied`); its status."""
        return int(getattr(self.lib, f"{self.name}_applied")(
            self._s, self._real(u_applied)))

    def slew(self, du_max: float) -> int:
        """``<name>_slew``: the slew limit [N per tick], 0 or inf off; its status."""
        return int(getattr(self.lib, f"{self.name}_slew")(self._s, self._real(du_max)))

    def supervision(self) -> dict[str, float]:
        """The state's supervision fields: ``u_prev`` [N], ``du_max`` [N per tick],
        ``n_sat``, ``n_rej``, ``fault`` (and BIC's ``u_prev2``, ``y1``, ``d1``), as the
        reference's attributes of the same names."""
        s = self._s
        out: dict[str, Any] = {"u_prev": float(s.u_prev), "du_max": float(s.du_max),
                               "n_sat": int(s.n_sat), "n_rej": int(s.n_rej),
                               "fault": int(s.fault)}
        if hasattr(s, "u_prev2"):
            out.update(u_prev2=float(s.u_prev2), y1=[float(v) for v in s.y1],
                       d1=[float(v) for v in s.d1])
        return out

    def set_supervision(self, **fields: Any) -> None:
        """Write supervision fields into the struct (for tests: the reference's state
        copied into the C), cast to the field's type: ``u_prev``, ``du_max``, ``n_sat``,
        ``n_rej``, ``fault`` (BIC also ``u_prev2``, ``y1``, ``d1``)."""
        s = self._s
        for key, value in fields.items():
            if key in ("y1", "d1"):
                arr = getattr(s, key)
                for i, v in enumerate(value):
                    arr[i] = self._real(float(v))
            elif key in ("n_sat", "n_rej", "fault"):
                setattr(s, key, int(value))
            else:
                setattr(s, key, self._real(float(value)))

    def _call_gains(self, fn: Any, tuning: Sequence[float], n_tuning: int
                    ) -> npt.NDArray[Any]:
        K = np.zeros(self.n_gains, dtype=self.dtype)
        t = self._vec(tuning, n_tuning)  # alive during the call: the cast does not hold it
        status = int(fn(self._ptr(t), self._ptr(K)))
        if status != 0:
            raise GainError(f"{getattr(self, 'name', 'step')}_gains returned status {status}")
        return K


class CStep(_CArrays):
    """One actuator's state and the generated C functions of a SEFF step.

    Parameters
    ----------
    module : module
        The cffi extension (attributes ``ffi`` and ``lib``).
    name : str
        The C prefix, e.g. ``"seff_spring_f32"``.
    n, n_tuning, n_ref : int
        Number of states, tuning values and reference values.
    dtype : numpy.dtype
        ``float64`` (double variant) or ``float32`` (``_f32``).
    n_y : int
        Length of ``y`` (the design's sensor set's ``N_Y``; 2 for the paper's).

    Attributes
    ----------
    ffi, lib
        cffi's FFI object and the compiled library.
    name : str
    n : int
    n_tuning : int
    n_ref : int
        Length of ``r`` (``[x_lr, xdot_lr, xddot_lr(, xdddot_lr)]``).
    n_gains : int
        ``n + n_ref``, the length of the C's ``K``.
    n_y : int
        Length of ``y``.
    dtype : numpy.dtype
    """

    def __init__(self, module: ModuleType, name: str, n: int, n_tuning: int,
                 dtype: npt.DTypeLike, n_ref: int = 0, n_y: int = 2) -> None:
        self.ffi: Any = module.ffi
        self.lib: Any = module.lib
        self.name = name
        self.n = n
        self.n_tuning = n_tuning
        self.n_ref = self.n_r = n_ref
        self.n_gains = n + n_ref
        self.n_y = n_y
        self._n_fb = n
        self.dtype = np.dtype(dtype)
        self._ctype = "float" if self.dtype == np.float32 else "double"
        self._s: Any = self.ffi.new(f"{name}_state *")
        self._fn = {f: getattr(self.lib, f"{name}_{f}")
                    for f in ("init", "reset", "step", "gains", "run")}
        self.init()

    def self_test(self) -> int:
        """``<name>_self_test()``: its status (``AttributeError`` for a step generated
        before it)."""
        return int(getattr(self.lib, f"{self.name}_self_test")())

    def init(self) -> None:
        """Zero state (``<name>_init``)."""
        self._fn["init"](self._s)

    def state(self) -> npt.NDArray[Any]:
        """A copy of the struct's ``x_pred`` (units of the state), dtype :attr:`dtype`."""
        return np.frombuffer(self.ffi.buffer(self._s.x_pred), dtype=self.dtype).copy()

    def reset(self, x0: npt.ArrayLike) -> int:
        """``<name>_reset``: set ``x_pred``; 1 (state kept) if ``x0`` is not finite."""
        return int(self._fn["reset"](self._s, self._ptr(self._vec(x0, self.n))))

    def step(self, y: npt.ArrayLike, K: npt.ArrayLike, u_max: float,
             r: npt.ArrayLike | None = None) -> tuple[int, float, npt.NDArray[Any]]:
        """``<name>_step``: see :meth:`sea_codegen.reference.ReferenceStep.step`.

        ``K``: the ``n_gains`` gains of :meth:`all_gains`, or the ``n`` of :meth:`gains`;
        ``r`` (``n_ref``,) or None (passed as NULL: no reference). Inputs are cast to
        :attr:`dtype`. ``x_post`` is NaN on a rejected tick (the C writes it so).
        """
        yv, Kv = self._vec(y, self.n_y), self._gains_arg(K, r)
        rp, _keep = self._ref_arg(r)
        u = self.ffi.new(f"{self._ctype} *")
        x_post = np.full(self.n, np.nan, dtype=self.dtype)
        status = self._fn["step"](self._s, self._ptr(yv), rp, self._ptr(Kv),
                                  self._real(u_max), u, self._ptr(x_post))
        return int(status), float(u[0]), x_post

    def bind(self, K: npt.ArrayLike, u_max: float) -> BoundStep[CStep]:
        """The fast per-call path: this step with ``K`` (as for :meth:`step`) and
        ``u_max`` [N] converted once; ``bound(y, r=None) -> (status, u, x_post)`` gives
        :meth:`step`'s results bit for bit (``x_post`` a list) in about 0.5 µs
        (:mod:`sea_codegen.codegen.cfast`). Shares this step's state."""
        return BoundStep(self, K, u_max)

    def run(self, y_seq: npt.ArrayLike, K: npt.ArrayLike, u_max: float,
            r_seq: npt.ArrayLike | None = None, *,
            out: tuple[npt.NDArray[Any], npt.NDArray[Any]] | None = None
            ) -> tuple[int, npt.NDArray[Any], npt.NDArray[Any]]:
        """``<name>_run`` over the rows of ``y_seq`` (n × N_Y) [m, m/s², ...] and ``r_seq``
        (n × n_ref, None: NULL).

        ``out = (u, x_post)``: arrays of :attr:`dtype`, shapes (n,) and (n, N), to write
        the results into (and return). Reusing them across long runs saves the kernel's
        zeroing of fresh memory: over 32 MB (a million double ticks) ``numpy.empty`` maps
        new pages on every call, which costs about a quarter of the C's time.

        Returns
        -------
        bad : int
            Number of rejected ticks (a status with a bit of ``REJECTED``).
        u : numpy.ndarray
            Applied forces [N], shape (n,) (the held force for rejected ticks).
        x_post : numpy.ndarray
            Estimates, shape (n, N), as :meth:`step` gives them: NaN rows for the rejected
            ticks.
        """
        ys = self._mat(y_seq, self.n_y)
        steps = len(ys)
        rs = None if r_seq is None else self._mat(r_seq, self.n_ref)
        if rs is not None and len(rs) != steps:
            raise ValueError(f"r_seq has {len(rs)} rows for {steps} ticks")
        Kv = self._gains_arg(K, rs)
        um = self._real(u_max)
        # Not pre-filled (a pass over the memory, 10-15 % of a long run): the C writes every
        # u and every row of x_post (NaN for a rejected tick).
        u = self._out(None if out is None else out[0], (steps,))
        x_post = self._out(None if out is None else out[1], (steps, self.n))
        bad = self._fn["run"](self._s, steps, self._ptr(ys),
                              self.ffi.NULL if rs is None else self._ptr(rs), self._ptr(Kv),
                              um, self._ptr(u), self._ptr(x_post))
        return int(bad), u, x_post

    def all_gains(self, tuning: Sequence[float]) -> npt.NDArray[Any]:
        """``<name>_gains``: ``K[n_gains]`` for ``(k_des, P, D[, b_des])`` [N/m, N/m,
        N s/m, N s/m]: the ``n`` gains on ``x_e``, then the ``n_ref`` reference gains.

        Raises
        ------
        GainError
            If the C returns a non-zero status: BAD_INPUT for a tuning it refuses (not
            finite, k_des <= 0, b_des < 0, an unstable motor mode), BAD_RESULT for a gain
            not finite. The C checks the motor mode only; ``seff_gains`` also checks the
            whole full-state loop's poles.
        """
        return self._call_gains(self._fn["gains"], tuning, self.n_tuning)

    def gains(self, tuning: Sequence[float]) -> npt.NDArray[Any]:
        """The ``n`` feedback gains of :meth:`all_gains` (what ``step`` needs without a
        reference); same refusals."""
        return self.all_gains(tuning)[: self.n].copy()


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
        Number of filter states (4; the reference has 3 more, :meth:`reference_state`).
    dtype : numpy.dtype
    """

    n_tuning = BIC_N_TUNING
    n_r = BIC_N_REF
    n_gains = BIC_N_GAINS
    _n_fb = 6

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

    def self_test(self) -> int:
        """``<name>_self_test()``: its status (``AttributeError`` for a step generated
        before it)."""
        return int(getattr(self.lib, f"{self.name}_self_test")())

    def init(self, x_m0: float, x_l0: float, x_lr0: float = 0.0) -> None:
        """``<name>_init``: filters at rest for encoder readings ``(x_m0, x_l0)`` and the
        reference ``x_lr0`` [m]."""
        self._fn["init"](self._s, self._real(x_m0), self._real(x_l0), self._real(x_lr0))

    def state(self) -> npt.NDArray[Any]:
        """A copy of the struct's ``z``, dtype :attr:`dtype`."""
        return np.frombuffer(self.ffi.buffer(self._s.z), dtype=self.dtype).copy()

    def reference_state(self) -> npt.NDArray[Any]:
        """A copy of the struct's ``z_r`` (the reference's filters)."""
        return np.frombuffer(self.ffi.buffer(self._s.z_r), dtype=self.dtype).copy()

    def set_state(self, z: npt.ArrayLike) -> None:
        """Write ``z`` into the struct (the C API has no reset; for tests), cast to
        :attr:`dtype`."""
        self.ffi.memmove(self._s.z, self._vec(z, self.n).tobytes(), self.n * self.dtype.itemsize)

    def step(self, y: npt.ArrayLike, K: npt.ArrayLike, u_max: float,
             r: npt.ArrayLike | None = None) -> tuple[int, float]:
        """``<name>_step``: ``(status, u)``, see
        :meth:`sea_codegen.reference.BicReference.step` (``K``: 12 or 6 gains, ``r``: 3
        values or None)."""
        yv = self._vec(y, 2)
        Kv = self._gains_arg(K, r)
        rp, _keep = self._ref_arg(r)
        u = self.ffi.new(f"{self._ctype} *")
        status = self._fn["step"](self._s, self._ptr(yv), rp, self._ptr(Kv), self._real(u_max),
                                  u)
        return int(status), float(u[0])

    def bind(self, K: npt.ArrayLike, u_max: float) -> BoundBicStep[CBicStep]:
        """The fast per-call path: ``bound(y, r=None) -> (status, u)``, :meth:`step` with
        ``K`` and ``u_max`` [N] converted once (:mod:`sea_codegen.codegen.cfast`); shares
        this step's filters."""
        return BoundBicStep(self, K, u_max)

    def run(self, y_seq: npt.ArrayLike, K: npt.ArrayLike, u_max: float,
            r_seq: npt.ArrayLike | None = None, *, out: npt.NDArray[Any] | None = None
            ) -> tuple[int, npt.NDArray[Any]]:
        """``<name>_run`` over the rows of ``y_seq`` (n × 2) [m] and ``r_seq`` (n × 3, None:
        NULL): (bad count, u (n,) [N]); ``out``: an array for u, as :meth:`CStep.run`."""
        ys = self._mat(y_seq, 2)
        rs = None if r_seq is None else self._mat(r_seq, self.n_r)
        if rs is not None and len(rs) != len(ys):
            raise ValueError(f"r_seq has {len(rs)} rows for {len(ys)} ticks")
        Kv = self._gains_arg(K, rs)
        u = self._out(out, (len(ys),))  # the C writes every u (0 when refused)
        bad = self._fn["run"](self._s, len(ys), self._ptr(ys),
                              self.ffi.NULL if rs is None else self._ptr(rs), self._ptr(Kv),
                              self._real(u_max), self._ptr(u))
        return int(bad), u

    def all_gains(self, tuning: Sequence[float]) -> npt.NDArray[Any]:
        """``<name>_gains``: K (12,) for ``(Lambda_P, Lambda_D, k_des, b_des, ff_ref, ff_s,
        af)``: the 6 gains on the signals, then the 6 reference gains.

        Raises
        ------
        GainError
            If the C returns a non-zero status (a tuning it refuses, a non-finite result).
        """
        return self._call_gains(self._fn["gains"], tuning, self.n_tuning)

    def gains(self, tuning: Sequence[float]) -> npt.NDArray[Any]:
        """The 6 gains on the signals of :meth:`all_gains`; same refusals."""
        return self.all_gains(tuning)[:6].copy()
