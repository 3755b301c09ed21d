"""The fast per-call path of a compiled step: :meth:`CStep.bind
<sea_codegen.codegen.cwrap.CStep.bind>` and :meth:`CBicStep.bind
<sea_codegen.codegen.cwrap.CBicStep.bind>` return a :class:`BoundStep` /
:class:`BoundBicStep`, the step with its gains ``K`` and force limit ``u_max`` converted
once into preallocated cffi buffers.

A call then writes ``y`` (and ``r``) element by element into those buffers, calls the C
and reads the outputs as Python floats: no NumPy in the hot path (about 0.5 µs a call
against 7-10 µs for :meth:`CStep.step <sea_codegen.codegen.cwrap.CStep.step>`, see
``benchmarks/bench_step.py``). The results are those of ``step`` bit for bit (the same
float32 rounding of the inputs, > FLT_MAX becoming inf; the same refusals; ``x_post`` NaN
where ``step`` gives NaN), except that ``x_post`` is a new list of floats rather than an array.

Which to use: ``step`` for a call now and then (it converts everything it is given);
a bound step in a loop that calls the C at every tick with the same gains (the time
simulation, :func:`sea_codegen.sim.run.simulate`); ``run`` for a whole sequence of
measurements known beforehand (one C call).

The bound steps are constructed in one direction only: ``bind`` of
:mod:`sea_codegen.codegen.cwrap` builds them, and this module does not import cwrap; what a
bound step reads of the step it wraps is the protocol :class:`_Wrapped` (the bound step is
generic in it, so ``BoundStep[CStep].c`` is a ``CStep``).
"""

from __future__ import annotations

from typing import Any, Generic, Protocol, TypeVar

import numpy as np
import numpy.typing as npt


class _Wrapped(Protocol):
    """What a bound step reads of the compiled step it wraps (:class:`CStep
    <sea_codegen.codegen.cwrap.CStep>` and :class:`CBicStep
    <sea_codegen.codegen.cwrap.CBicStep>` have it): the cffi object, the C state and
    functions, the sizes, the conversions of ``step``, and its ``state``."""

    ffi: Any
    dtype: np.dtype[Any]
    n: int
    n_r: int
    n_gains: int
    n_y: int
    _n_fb: int
    _ctype: str
    _s: Any
    _fn: dict[str, Any]

    def _gains_arg(self, K: npt.ArrayLike, r: npt.ArrayLike | None) -> npt.NDArray[Any]: ...

    def _real(self, v: float) -> float: ...

    def state(self) -> npt.NDArray[Any]: ...


S = TypeVar("S", bound=_Wrapped)
"""The wrapped step's type (``CStep`` or ``CBicStep``)."""


def _write(buf: Any, n: int, v: Any) -> None:
    """Write the ``n`` values of ``v`` into the cffi array ``buf``: NumPy's flat float64
    view of ``v`` when cffi does not take it as it is (e.g. an array of shape (2, 1), a
    numeric string), so that ``step``'s inputs are taken here too.

    Raises
    ------
    ValueError
        If ``v`` does not hold ``n`` values.
    """
    a = np.asarray(v, dtype=np.float64).reshape(-1)
    if a.shape != (n,):
        raise ValueError(f"expected {n} values, got shape {a.shape}")
    buf[0:n] = a.tolist()


class _Bound(Generic[S]):
    """What :class:`BoundStep` and :class:`BoundBicStep` share: the buffers, the binding
    of ``K`` and ``u_max``, the reference and the delegation to the wrapped step."""

    def __init__(self, c: S, K: npt.ArrayLike, u_max: float) -> None:
        ffi, ct = c.ffi, c._ctype
        self.c = c
        self._fn: Any = c._fn["step"]
        self._s: Any = c._s
        self._null: Any = ffi.NULL
        self._n_y: int = c.n_y
        self._yb: Any = ffi.new(f"{ct}[{c.n_y}]")
        self._rb: Any = ffi.new(f"{ct}[{c.n_r}]") if c.n_r else ffi.NULL
        self._Kb: Any = ffi.new(f"{ct}[{c.n_gains}]")
        self._ub: Any = ffi.new(f"{ct} *")
        self._n_r = c.n_r
        self._K: Any = None
        self._u_max: Any = None
        self._um = 0.0
        self._fb_only = False
        self.rebind(K, u_max)

    def rebind(self, K: npt.ArrayLike, u_max: float) -> None:
        """Convert new gains ``K`` (the ``n_gains`` of ``all_gains`` or the feedback gains
        of ``gains``) and force limit ``u_max`` [N] into the buffers (the rules of
        ``step``: float32 rounding, a ``K`` of feedback gains padded with zeros and then
        a non-zero ``r`` refused).

        Raises
        ------
        ValueError
            For a ``K`` of another length (the binding is then unchanged).
        """
        c = self.c
        Kv = c._gains_arg(K, None)
        um = c._real(u_max)
        self.c.ffi.memmove(self._Kb, Kv.tobytes(), Kv.nbytes)
        self._fb_only = np.asarray(K, dtype=np.float64).reshape(-1).shape == (c._n_fb,)
        self._um = um
        self._K, self._u_max = K, u_max

    def state(self) -> npt.NDArray[Any]:
        """The wrapped step's state (:meth:`CStep.state`, :meth:`CBicStep.state`)."""
        return self.c.state()

    def _ref(self, r: Any) -> Any:
        """The C pointer for ``r`` (None: NULL), after the refusals of ``step``."""
        if r is None:
            return self._null
        if self._fb_only and bool(np.any(np.asarray(r, dtype=np.float64) != 0.0)):
            raise ValueError(f"K has the {self.c._n_fb} feedback gains only: pass the "
                             f"{self.c.n_gains} gains of all_gains to use a reference")
        rb = self._rb
        try:
            rb[0:self._n_r] = r
        except (TypeError, ValueError):
            _write(rb, self._n_r, r)
        return rb


class BoundStep(_Bound[S]):
    """A SEFF step (:class:`~sea_codegen.codegen.cwrap.CStep`) with ``K`` and ``u_max``
    bound: ``bound(y, r=None) -> (status, u, x_post)`` at about 0.5 µs a call.

    It shares the step's state (a ``reset`` of the step is seen by the next call).

    Parameters
    ----------
    c : CStep
        The step.
    K : array_like
        ``n_gains`` gains (:meth:`CStep.all_gains`) or the ``n`` feedback gains.
    u_max : float
        Force limit [N].

    Attributes
    ----------
    c : CStep
        The wrapped step (``state``, ``reset``, ``run``, ... are its methods). No
        ``__getattr__`` delegates to it: a class with one loses CPython's fast attribute
        access, which would double the cost of a call.
    """

    def __init__(self, c: S, K: npt.ArrayLike, u_max: float) -> None:
        super().__init__(c, K, u_max)
        self._n = c.n
        self._xb: Any = c.ffi.new(f"{c._ctype}[{c.n}]")
        # a NumPy view of the buffer: its tolist() reads the floats faster than cffi does
        self._xv = np.frombuffer(c.ffi.buffer(self._xb), dtype=c.dtype)

    def __call__(self, y: Any, r: Any = None) -> tuple[int, float, list[float]]:
        """One tick of ``<name>_step`` with the bound ``K`` and ``u_max``.

        Parameters
        ----------
        y : sequence of N_Y float
            The readings (``design.outputs``; the paper's ``[x_m_enc [m], a_l [m/s²]]``;
            a tuple or list of floats is the fast case, an array is converted).
        r : sequence of float, optional
            The reference (``n_ref`` values), None: NULL (no reference).

        Returns
        -------
        status : int
        u : float
            Applied force [N].
        x_post : list of float
            The estimate (``n`` values), all NaN on a rejected tick (the C writes it).

        Raises
        ------
        ValueError
            For a ``y`` or ``r`` of the wrong length, or a non-zero ``r`` with a ``K`` of
            the feedback gains only.
        """
        yb = self._yb
        try:
            if self._n_y == 2:
                yb[0], yb[1] = y
            else:
                yb[0:self._n_y] = y
        except (TypeError, ValueError):
            _write(yb, self._n_y, y)
        rp = self._null if r is None else self._ref(r)
        xb = self._xb
        status: int = self._fn(self._s, yb, rp, self._Kb, self._um, self._ub, xb)
        return status, self._ub[0], self._xv.tolist()  # (NaN on a rejected tick: the C)

    def step(self, y: Any, K: npt.ArrayLike, u_max: float, r: Any = None
             ) -> tuple[int, float, list[float]]:
        """:meth:`CStep.step`'s signature on the fast path: ``K`` and ``u_max`` are
        converted again only when ``K`` is another object than the bound one or
        ``u_max`` another value (so a ``K`` changed in place is not seen: pass a new
        array, or :meth:`rebind`). ``x_post`` is a list of floats."""
        if K is not self._K or u_max != self._u_max:
            self.rebind(K, u_max)
        return self(y, r)


class BoundBicStep(_Bound[S]):
    """A BIC / BIC-AF step (:class:`~sea_codegen.codegen.cwrap.CBicStep`) with ``K`` and
    ``u_max`` bound: ``bound(y, r=None) -> (status, u)``; shares the step's filters.

    Parameters
    ----------
    c : CBicStep
    K : array_like
        12 gains (:meth:`CBicStep.all_gains`) or the 6 on the signals.
    u_max : float
        Force limit [N].
    """

    def __call__(self, y: Any, r: Any = None) -> tuple[int, float]:
        """One tick of ``<name>_step``: ``y = [x_m_enc, x_l_enc]`` [m], ``r`` 3 values or
        None; ``(status, u [N])``, as :meth:`CBicStep.step`. Raises ValueError as
        :meth:`BoundStep.__call__`."""
        yb = self._yb
        try:
            yb[0], yb[1] = y
        except (TypeError, ValueError):
            _write(yb, 2, y)
        rp = self._null if r is None else self._ref(r)
        status: int = self._fn(self._s, yb, rp, self._Kb, self._um, self._ub)
        return status, self._ub[0]

    def step(self, y: Any, K: npt.ArrayLike, u_max: float, r: Any = None
             ) -> tuple[int, float]:
        """:meth:`CBicStep.step`'s signature on the fast path (``K`` compared by identity,
        as :meth:`BoundStep.step`)."""
        if K is not self._K or u_max != self._u_max:
            self.rebind(K, u_max)
        return self(y, r)
