"""NumPy reference of the generated 1 kHz step: the specification the C is tested against.

One tick of :class:`ReferenceStep.step`, in float64, with the matrices of a
:class:`~sea_codegen.codegen.functions.StepDesign` (no formula is retyped here):

1. a latched fault (:data:`FAULT`) returns at once, ``u = 0``, nothing changed;
2. measurement update :math:`\\hat x = x^- + M\\nu`, :math:`\\nu = y - C x^-`;
3. control :math:`u = -K\\hat x + K_r r` (the reference ``r`` = ``[x_lr, xdot_lr, ...]``,
   :mod:`sea_codegen.derive.tracking`; the sum is formed as the C forms it, the reference
   term added to :math:`-K\\hat x`), limited to :math:`\\pm u_{max}` (``u_max = inf``: no
   limit);
4. time update :math:`x^-_{next} = A_d\\hat x + B_d u` with the limited ``u``;
5. the tick is **rejected** when ``u_max`` is not > 0 (NaN; :data:`BAD_INPUT`), when a
   sensor's innovation is outside the design's gate :math:`|\\nu_j| \\le g_j`
   (:attr:`StepDesign.gate`, a NaN or an infinity is outside it; each sensor its own bit,
   :data:`REJECT_BITS` in the order of ``y``: :data:`REJECT_Y0` for the motor encoder,
   :data:`REJECT_Y1` for the paper's accelerometer, all bits of the sensors outside), or
   else when
   :math:`u` or :math:`x^-_{next}` is not finite (:data:`BAD_INPUT` if ``r`` is not
   finite, else :data:`BAD_RESULT`: a non-finite ``K`` ends here; ``K`` is not checked on
   its own, the C does not either). A rejected tick applies the **held force**, the last
   tick's force limited to :math:`\\pm u_{max}` (0 when ``u_max`` is not > 0), and
   predicts with it, :math:`x^-_{next} = A_d x^- + B_d u_{held}` (the measurement is not
   used; :meth:`predict`), so that the estimate knows the force the plant got;
   ``x_post`` is NaN (the C writes a NaN: the tick has no estimate from its readings). After
   ``safety.fault_ticks`` rejected ticks in a row the fault latches: :data:`FAULT` plus
   the status of the tick that latched it, ``u = 0``, until :meth:`start`,
   :meth:`reset` (or a new step);
6. on a good tick, the optional slew limit (:meth:`slew`) limits ``u`` to
   :math:`u_{prev} \\pm \\Delta u_{max}` (then again to :math:`\\pm u_{max}`) and corrects
   the time update by :math:`B_d(u_{slew} - u)` (it is linear in ``u``); the tick counts as
   saturated when the applied force is not the law's (:attr:`n_sat` consecutive ticks),
   and reports :data:`SATURATED` (``u`` applied, the state advanced) from the
   ``safety.saturation_ticks``-th on.

:meth:`applied` tells the step the force the plant actually got (a drive's own clamp, a
measured force): :math:`x^- \\mathrel{+}= B_d(u_{applied} - u_{prev})`, exact (the time
update is linear in ``u``).

This mirrors the C API of ``templates/step_api.c.in`` one to one; ``tests/test_cbuild.py``
checks the generated C against it.

Accuracy of the float32 variant (the bound used by the tests)
---------------------------------------------------------------
Every output of the generated step is an expression of sums of products
:math:`s = \\sum_{j=1}^{m} a_j v_j` (constants :math:`a_j` of :math:`C`, :math:`M`,
:math:`K`, :math:`[A_d, B_d]`; operands :math:`v_j` the state, the inputs and the
previous stage). In float32
(unit roundoff :math:`u = 2^{-24}`) each term carries at most :math:`m + 2` rounding
factors :math:`(1 + \\delta)`, :math:`|\\delta| \\le u`: the rounding of the constant, of the
operand (the float64 input cast to float32), of the product, and of up to :math:`m - 1`
additions (any summation order). Hence (Higham, *Accuracy and Stability of Numerical
Algorithms*, Lemma 3.1 and Sec. 3.1)

.. math::

    |\\mathrm{fl}(s) - s| \\le \\gamma_{m+2} \\sum_j |a_j||v_j|, \\qquad
    \\gamma_k = \\frac{k u}{1 - k u},

and an error :math:`e` already present in the operands adds :math:`\\sum_j |a_j| e_j`. Per
tick, with :math:`N` states (the C evaluates in stages): the innovation
:math:`r = y - Cx^-` has :math:`m = N + 1` terms, :math:`\\hat x = x^- + Mr` has
:math:`m = N_Y + 1` (operands :math:`x^-` and the :math:`N_Y` entries of the computed
:math:`r`; 3 for the paper's two sensors),
:math:`u` has :math:`m = N` (operands the computed :math:`\\hat x`),
:math:`x^-_{next}` has :math:`m = N + 1`; the clamp is exact and 1-Lipschitz. The float64
reference's own error (same form with :math:`u = 2^{-53}` on the unexpanded
:math:`x^- + M(y - Cx^-)`) is added; it is eight orders of magnitude smaller.
:func:`step_error_bound` evaluates this bound for one tick.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from sea_codegen.numeric import exact, rebase, stability
from sea_codegen.numeric.gains import bic_gains, bic_reference_gains, seff_gains
from sea_codegen.numeric.gate import bic_bound
from sea_codegen.numeric.steps import BicDesign, StepDesign

Array = npt.NDArray[np.float64]

def exact_matmul(a: npt.ArrayLike, b: npt.ArrayLike) -> Array:
    """``a @ b`` (matrices or vectors) correctly rounded, the same on every machine
    (:func:`sea_codegen.numeric.exact.matmul`): what a reference built with
    ``exact=True`` multiplies with, where its numbers are printed (the generated
    known-answer vectors) and BLAS's last digits must not reach them."""
    av, bv = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    out = exact.matmul(av if av.ndim == 2 else av[None, :], bv if bv.ndim == 2 else bv[:, None])
    if av.ndim == 1:
        out = out[0]
    return np.asarray(out[..., 0] if bv.ndim == 1 else out, dtype=np.float64)

"""A float64 NumPy array."""

BIC_REFERENCE: tuple[str, ...] = ("x_lr", "xdot_lr", "xddot_lr")
"""The reference input ``r`` of the BIC / BIC-AF step [m, m/s, m/s²]: ``x_lr`` goes through
the load encoder's filters, the derivatives feed the motor forward."""

OK = 0
"""Status: the tick was computed and applied."""
BAD_INPUT = 1
"""Status bit: ``u_max`` not > 0, or a non-finite ``r`` (or ``x0``, ``u_applied``); a tick
with it is rejected (the held force, predicted)."""
BAD_RESULT = 2
"""Status bit: a non-finite result (also from a non-finite ``K``); rejected."""
REJECT_Y0 = 4
"""Status bit: the first sensor's reading (the motor encoder ``x_m_enc``) is not one the
model explains (outside the gate, or not finite); rejected."""
REJECT_Y1 = 8
"""Status bit: the second sensor's reading (SEFF the paper's accelerometer ``a_l``, or the
second entry of ``y`` of another sensor set; BIC the load encoder ``x_l_enc``); rejected."""
REJECT_Y2 = 64
"""Status bit: the third sensor's reading (SEFF, a set of three or four sensors: the third
entry of ``y``); rejected. (Past :data:`SATURATED` and :data:`FAULT`, whose values are the
paper's step's.)"""
REJECT_Y3 = 128
"""Status bit: the fourth sensor's reading (SEFF, the set of all four sensors); rejected."""
REJECT_BITS: tuple[int, ...] = (REJECT_Y0, REJECT_Y1, REJECT_Y2, REJECT_Y3)
"""The status bit of each entry of ``y``, in order (the C's ``<PREFIX>_REJECT_<OUTPUT>``)."""
SATURATED = 16
"""Status: a good tick (``u`` applied, the state advanced) after ``saturation_ticks``
consecutive ticks whose force was limited (the limit or the slew limit active)."""
FAULT = 32
"""Status bit: the latched fault (``fault_ticks`` rejected ticks in a row, a state that
cannot advance, a non-finite start); ``u = 0``, nothing changes until a start or reset. The
other bits say what latched it."""
REJECTED = BAD_INPUT | BAD_RESULT | REJECT_Y0 | REJECT_Y1 | REJECT_Y2 | REJECT_Y3 | FAULT
"""The bits of a tick that did not apply the law (every status but OK and SATURATED)."""


def reject_bit(j: int) -> int:
    """The status bit of the reading ``y[j]`` (:data:`REJECT_BITS`)."""
    return REJECT_BITS[j]


def reject_bits(outside: npt.ArrayLike) -> int:
    """The status bits of the readings ``outside`` says are outside the gate (one bool per
    entry of ``y``)."""
    return sum(bit for bit, out in zip(REJECT_BITS, np.asarray(outside).reshape(-1),
                                       strict=False) if out)


COUNT_MAX = 2**32 - 1
"""The counts saturate here (``uint32_t`` in the C)."""

U_F32 = 2.0**-24
"""Unit roundoff of IEEE float32."""
U_F64 = 2.0**-53
"""Unit roundoff of IEEE float64."""


def split_gains(K: npt.ArrayLike, n: int, n_ref: int, r: npt.ArrayLike | None,
                n_r: int | None = None) -> tuple[Array, Array, Array]:
    """``(K_x, K_r, r)`` from the gains of a step: ``K`` holds the ``n`` feedback gains and,
    as the C's ``K[N_GAINS]``, the ``n_ref`` reference gains after them; ``r`` has ``n_r``
    values (default ``n_ref``; BIC: 3 inputs, 6 reference signals). ``r`` None is the
    reference at rest at 0. A ``K`` of ``n`` gains has no reference gains: ``r`` must then
    be None or zero.

    Raises
    ------
    ValueError
        For a wrong length, or a non-zero ``r`` without reference gains.
    """
    Kv = np.asarray(K, dtype=np.float64).reshape(-1)
    n_r = n_ref if n_r is None else n_r
    rv = np.zeros(n_r) if r is None else np.asarray(r, dtype=np.float64).reshape(-1)
    if rv.shape != (n_r,):
        raise ValueError(f"r must have {n_r} values, got shape {rv.shape}")
    if Kv.shape == (n,):
        if np.any(rv != 0.0):
            raise ValueError(f"K has the {n} feedback gains only: pass the {n + n_ref} gains "
                             "of all_gains to use a reference")
        return Kv, np.zeros(n_ref), rv
    if Kv.shape != (n + n_ref,):
        raise ValueError(f"K must have {n} or {n + n_ref} values, got shape {Kv.shape}")
    return Kv[:n], Kv[n:], rv


def blend(K0: npt.ArrayLike, K1: npt.ArrayLike, w: float) -> tuple[int, Array]:
    """``<name>_blend``: :math:`K = (1 - w)K_0 + wK_1`, formed as the C forms it
    (``(1 - w) K0[i] + w K1[i]``: exactly ``K0`` at ``w = 0`` and ``K1`` at ``w = 1``).

    Parameters
    ----------
    K0, K1 : array_like
        Two gain vectors of one step (its ``K[N_GAINS]``), of one shape [SI].
    w : float
        The weight of ``K1`` [1], in [0, 1].

    Returns
    -------
    status : int
        0, or 1 (``w`` not in [0, 1], NaN) or 2 (a result not finite).
    K : numpy.ndarray
        The gains; NaN unless the status is 0 (the C does not write ``K``).

    Raises
    ------
    ValueError
        For ``K0`` and ``K1`` of different shapes.
    """
    k0 = np.asarray(K0, dtype=np.float64).reshape(-1)
    k1 = np.asarray(K1, dtype=np.float64).reshape(-1)
    if k0.shape != k1.shape:
        raise ValueError(f"K0 and K1 differ in shape: {k0.shape}, {k1.shape}")
    wf = float(w)
    bad = np.full(k0.shape, np.nan)
    if not (0.0 <= wf <= 1.0):
        return BAD_INPUT, bad
    with np.errstate(all="ignore"):
        K = (1.0 - wf) * k0 + wf * k1
    if not np.all(np.isfinite(K)):
        return BAD_RESULT, bad
    return OK, np.asarray(K, dtype=np.float64)


def gamma(k: int, unit: float = U_F32) -> float:
    """Higham's :math:`\\gamma_k = k u / (1 - k u)` (dimensionless)."""
    return k * unit / (1.0 - k * unit)


class _Supervised:
    """The supervision both references share with their C (module docstring, steps 1, 5
    and 6): the held force, the slew limit, the counts and the latched fault.

    Attributes
    ----------
    u_prev : float
        The force the last tick applied and the state was advanced with [N] (the held
        force of a rejected tick; :meth:`applied` overwrites it).
    du_max : float
        The slew limit [N per tick], 0 off (a setting: :meth:`slew`; kept by ``start``
        and ``reset``, cleared by ``init``).
    n_sat : int
        Consecutive good ticks whose applied force was limited (saturates at 2^32 - 1).
    n_rej : int
        Consecutive rejected ticks (and :meth:`predict` calls).
    fault : int
        0, or the latched fault: :data:`FAULT` and the status bits that latched it.
    """

    u_prev: float
    du_max: float
    n_sat: int
    n_rej: int
    fault: int
    _sat_ticks: int
    _fault_ticks: int

    def _clear(self, settings: bool) -> None:
        """What ``init`` / ``start`` / ``reset`` set: counts, fault and held force 0 (and
        the slew setting off for ``init``)."""
        self.u_prev = 0.0
        self.n_sat = self.n_rej = self.fault = 0
        if settings:
            self.du_max = 0.0

    def slew(self, du_max: float) -> int:
        """``<name>_slew``: the slew limit of ``u``, ``du_max`` [N per tick] >= 0 (0 or
        ``inf``: off); 1 (setting kept) for a NaN or a negative value."""
        v = float(du_max)
        if not v >= 0.0:
            return BAD_INPUT
        self.du_max = 0.0 if math.isinf(v) else v
        return OK

    def _held(self, u_max: float) -> float:
        """The force of a rejected tick: the last one, limited to ``±u_max`` (0 when
        ``u_max`` is not > 0) [N]."""
        return min(max(self.u_prev, -u_max), u_max) if u_max > 0.0 else 0.0

    def _slewed(self, u: float, u_max: float) -> float:
        """``u`` [N] through the slew limit (then ``±u_max`` again), when it is on."""
        if not self.du_max > 0.0:
            return u
        u_s = min(max(u, self.u_prev - self.du_max), self.u_prev + self.du_max)
        return min(max(u_s, -u_max), u_max)

    def _good(self, u_out: float, u_law: float) -> int:
        """The counts of a good tick that applied ``u_out`` where the law asked ``u_law``
        [N]; its status (OK or SATURATED)."""
        self.n_sat = min(self.n_sat + 1, COUNT_MAX) if u_out != u_law else 0
        self.n_rej = 0
        self.u_prev = u_out
        return SATURATED if self.n_sat >= self._sat_ticks else OK

    def _rejected(self, status: int, u_held: float) -> tuple[int, float]:
        """The counts of a rejected tick whose state was advanced with ``u_held`` [N]:
        ``(status, u)``, or the latched fault and 0 N on the ``fault_ticks``-th."""
        self.u_prev = u_held
        self.n_rej = min(self.n_rej + 1, COUNT_MAX)
        if self.n_rej >= self._fault_ticks:
            return self._latch(status), 0.0
        return status, u_held

    def _latch(self, status: int) -> int:
        """Latch the fault with the bits ``status``; return it."""
        self.fault = FAULT | status
        return self.fault


class ReferenceStep(_Supervised):
    """Float64 reference of the generated step (one actuator).

    Parameters
    ----------
    design : StepDesign
        The baked-in model: ``A_d``, ``B_d``, ``C``, ``M``, ``params``, the gate
        (``design.gate.bound``) and the counts (``design.safety``).
    x0 : array_like, optional
        Initial a-priori estimate (order ``design.state``, SI units); zero by default.
    exact : bool
        Multiply with :func:`exact_matmul` (the known-answer vectors), not BLAS.

    Attributes
    ----------
    design : StepDesign
        As passed.
    x_pred : numpy.ndarray
        A-priori estimate of the next tick, shape (N,), float64, units of ``design.state``
        (m/s, m, m/s, m, N; the Voigt step also N/s).
    u_prev, du_max, n_sat, n_rej, fault
        The supervision (:class:`_Supervised`), as the C's state struct.
    """

    def __init__(self, design: StepDesign, x0: npt.ArrayLike | None = None,
                 exact: bool = False) -> None:
        self.design = design
        self._mm = exact_matmul if exact else np.matmul
        self._gate = design.gate.bound
        self._sat_ticks = design.safety.saturation_ticks
        self._fault_ticks = design.safety.fault_ticks
        self.x_pred: Array = np.zeros(design.n)
        self._clear(settings=True)
        if x0 is not None and self.reset(x0) != OK:
            raise ValueError("x0 must be finite and of length N")

    def state(self) -> Array:
        """A copy of ``x_pred``, the state the next tick starts from."""
        return self.x_pred.copy()

    def shift(self, c: float) -> int:
        """``<name>_shift``: the positions of the state (``x_m``, ``x_l``:
        :func:`sea_codegen.numeric.rebase.seff_shift`) minus ``c`` [m], the frame re-based
        by ``c`` (the loop does not change when the encoder reading and the reference move
        by the same ``c``).

        Returns
        -------
        int
            0; 1 (state kept) for a non-finite ``c``; 2 (state kept) for a result not
            finite.
        """
        cf = float(c)
        if not math.isfinite(cf):
            return BAD_INPUT
        with np.errstate(all="ignore"):
            x = self.x_pred - cf * rebase.seff_shift(self.design)
        if not np.all(np.isfinite(x)):
            return BAD_RESULT
        self.x_pred = x
        return OK

    def init(self) -> None:
        """``<name>_init``: the zero state, counts, fault and slew setting cleared."""
        self.x_pred = np.zeros(self.design.n)
        self._clear(settings=True)

    def reset(self, x0: npt.ArrayLike) -> int:
        """Set the a-priori estimate (counts, fault and held force cleared, the slew
        setting kept); returns 1 (state kept) if ``x0`` is not finite."""
        x = np.asarray(x0, dtype=np.float64).reshape(-1)
        if x.shape != (self.design.n,) or not np.all(np.isfinite(x)):
            return BAD_INPUT
        self.x_pred = x.copy()
        self._clear(settings=False)
        return OK

    def start(self, y0: npt.ArrayLike, r0: npt.ArrayLike | None = None) -> int:
        """Start-up from the first readings (``<name>_start``): the actuator at rest as
        they show it, ``x_pred = rest @ y0`` (:func:`~sea_codegen.numeric.steps.rest_map`).

        Parameters
        ----------
        y0 : array_like
            The first readings, as ``y`` (``design.outputs``; the paper's sensors:
            ``[x_m_enc [m], a_l [m/s²]]``): the ``y`` of the first tick.
        r0 : array_like, optional
            The reference of the first tick, shape (N_REF,); None: 0. Checked, not
            stored (the step keeps no state of the reference); ``[y0[0], 0, ...]`` (the
            reference at the current position) makes the first tick command no force.

        Returns
        -------
        int
            0, with the velocities 0 and, for the paper's sensors, ``x_m = x_l = y0[0]``
            and ``f_ext = 0`` (the load is taken where the motor is: there is no load
            encoder, and at rest with no external force the spring is relaxed; with a load
            encoder or a torque sensor the deflection they read, held by ``f_ext``); 1
            the counts, the fault and the held force cleared (the slew setting kept); 1
            (nothing changed) if ``y0`` or ``r0`` is not finite (or of the wrong length).
        """
        d = self.design
        y = np.asarray(y0, dtype=np.float64).reshape(-1)
        r = None if r0 is None else np.asarray(r0, dtype=np.float64).reshape(-1)
        if (y.shape != (d.n_y,) or not np.all(np.isfinite(y))
                or (r is not None and (r.shape != (d.n_ref,) or not np.all(np.isfinite(r))))):
            return BAD_INPUT
        self.x_pred = np.asarray(self._mm(d.rest, y), dtype=np.float64) + 0.0  # no -0
        self._clear(settings=False)
        return OK

    def _gains_and_ref(self, K: npt.ArrayLike, r: npt.ArrayLike | None
                       ) -> tuple[Array, tuple[Array, Array] | None]:
        d = self.design
        if r is None and isinstance(K, np.ndarray) and K.dtype == np.float64 and K.shape == (
                d.n,):
            # the common case of a simulation (no reference, the n feedback gains): what
            # split_gains returns, without its checks and copies; K_r @ r is then 0.0
            return K, None
        Kv, K_r, rv = split_gains(K, d.n, d.n_ref, r)
        return Kv, (K_r, rv)

    def step(self, y: npt.ArrayLike, K: npt.ArrayLike, u_max: float,
             r: npt.ArrayLike | None = None) -> tuple[int, float, Array]:
        """One tick (module docstring).

        Parameters
        ----------
        y : array_like
            The readings, shape (N_Y,), in the order of ``design.outputs`` (the paper's
            sensors: ``[x_m_enc [m], a_l [m/s²]]``).
        K : array_like
            Gains, shape (N,) or (N + N_REF,) (:meth:`all_gains`):
            ``u = -K[:N] @ x_post + K[N:] @ r`` [N/(unit of the state), N/(unit of r)].
        u_max : float
            Force limit [N], > 0 (``inf``: no limit).
        r : array_like, optional
            The reference, shape (N_REF,): ``design.reference`` = ``[x_lr [m],
            xdot_lr [m/s], xddot_lr [m/s²] (, xdddot_lr [m/s³])]``; None: 0.

        Returns
        -------
        status : int
            0 OK or :data:`SATURATED` (applied, the state advanced); else a rejected
            tick's bits (:data:`BAD_INPUT`, :data:`BAD_RESULT`, :data:`REJECT_Y0`,
            :data:`REJECT_Y1`), or the latched :data:`FAULT` with its bits.
        u : float
            The motor force to apply [N]: the law's, limited; a rejected tick's held
            force; 0 under a fault.
        x_post : numpy.ndarray
            A-posteriori estimate, shape (N,); NaN unless the tick was applied (the C
            writes NaN on a rejected tick).
        """
        d = self.design
        nan = np.full(d.n, np.nan)
        if self.fault:
            return self.fault, 0.0, nan
        yv = np.asarray(y, dtype=np.float64).reshape(-1)
        Kv, ref = self._gains_and_ref(K, r)
        u_lim = float(u_max)
        with np.errstate(all="ignore"):
            if not u_lim > 0.0:
                return (*self._reject(BAD_INPUT, u_lim), nan)
            mm = self._mm
            nu = yv - mm(d.C, self.x_pred)
            outside = ~(np.abs(nu) <= self._gate)  # NaN: outside
            bits = reject_bits(outside)  # each sensor's own bit
            if bits:
                return (*self._reject(bits, u_lim), nan)
            x_post = self.x_pred + mm(d.M, nu)
            x_u = x_post if d.split is None else self._ahead(x_post)
            u = float(-mm(Kv, x_u)) + (0.0 if ref is None else float(mm(ref[0], ref[1])))
            u_applied = min(max(u, -u_lim), u_lim)
            x_next = self._advance(x_post, x_u, u_applied)
            if not (math.isfinite(u) and np.isfinite(x_next).all()):
                bad = BAD_RESULT if ref is None or np.isfinite(ref[1]).all() else BAD_INPUT
                return (*self._reject(bad, u_lim), nan)
            u_out = self._slewed(u_applied, u_lim)
            if u_out != u_applied:  # the time update is linear in u
                x_next = x_next + d.B_new[:, 0] * (u_out - u_applied)
        self.x_pred = x_next
        return self._good(u_out, u), u_out, x_post

    def _ahead(self, x_post: Array) -> Array:
        """The delay-aware step's prediction, the state when this tick's force acts:
        :math:`x_\\tau = A_\\tau\\hat x + \\Gamma_\\tau u_{prev}` (a whole tick: the next
        a-priori state)."""
        sp_ = self.design.split
        assert sp_ is not None
        return np.asarray(self._mm(sp_.A_tau, x_post) + sp_.G_tau[:, 0] * self.u_prev,
                          dtype=np.float64)

    def _advance(self, x_hat: Array, x_u: Array, u: float) -> Array:
        """The time update from the estimate ``x_hat`` with the force ``u`` [N]:
        :math:`A_d\\hat x + B_d u`; with a delay :math:`A_d\\hat x + B_{old}u_{prev} +
        B_{new}u` (a whole tick: ``x_u``, the prediction, which ``u`` does not reach)."""
        d = self.design
        if d.split is None:
            return np.asarray(self._mm(d.A_d, x_hat) + d.B_d[:, 0] * u, dtype=np.float64)
        if d.full_tick:
            return x_u
        return np.asarray(self._mm(d.A_d, x_hat) + d.B_old[:, 0] * self.u_prev
                          + d.B_new[:, 0] * u, dtype=np.float64)

    def _reject(self, status: int, u_max: float) -> tuple[int, float]:
        """A rejected tick: predict with the held force; ``(status, u)``."""
        u_held = self._held(u_max)
        if self._predict(u_held):
            return self._rejected(status, u_held)
        return self._latch(status | BAD_RESULT), 0.0

    def _predict(self, u: float) -> bool:
        """``x_pred <- A_d x_pred + B_d u`` (with a delay ``+ B_old u_prev``, ``B_new``
        for ``B_d``); False (state kept) if it is not finite."""
        d = self.design
        with np.errstate(all="ignore"):
            if d.split is None:
                x_next = self._mm(d.A_d, self.x_pred) + d.B_d[:, 0] * u
            else:
                x_next = self._mm(d.A_d, self.x_pred) + d.B_old[:, 0] * self.u_prev
                if not d.full_tick:
                    x_next = x_next + d.B_new[:, 0] * u
        if not np.isfinite(x_next).all():
            return False
        self.x_pred = x_next
        return True

    def predict(self, u_applied: float) -> int:
        """``<name>_predict``: a tick without a usable reading, the time update only,
        ``x_pred <- A_d x_pred + B_d u_applied``, counted as a rejected tick.

        Parameters
        ----------
        u_applied : float
            The force the plant gets this tick [N].

        Returns
        -------
        int
            0; 1 (nothing changed) for a non-finite ``u_applied``; the latched fault if
            there is one, or if this call is the ``fault_ticks``-th rejected tick in a row
            (``FAULT`` and every sensor's bit, e.g. ``REJECT_Y0 | REJECT_Y1``: no reading)
            or the state cannot advance.
        """
        if self.fault:
            return self.fault
        u = float(u_applied)
        if not math.isfinite(u):
            return BAD_INPUT
        if not self._predict(u):
            return self._latch(BAD_RESULT)
        status, _ = self._rejected(reject_bits([True] * self.design.n_y), u)
        return status if status & FAULT else OK

    def applied(self, u_applied: float) -> int:
        """``<name>_applied``: the force the plant got this tick instead of the step's
        ``u`` (a drive's own clamp, a measured force) [N]: ``x_pred += B_d (u_applied -
        u_prev)``, exact (the time update is linear in ``u``), and ``u_prev = u_applied``.
        Returns 0; 1 (nothing changed) for a non-finite ``u_applied`` or result; the
        latched fault if there is one."""
        if self.fault:
            return self.fault
        u = float(u_applied)
        with np.errstate(all="ignore"):
            x_next = self.x_pred + self.design.B_new[:, 0] * (u - self.u_prev)
        if not (math.isfinite(u) and np.isfinite(x_next).all()):
            return BAD_INPUT
        self.x_pred = x_next
        self.u_prev = u
        return OK

    def run(
        self, y_seq: npt.ArrayLike, K: npt.ArrayLike, u_max: float,
        r_seq: npt.ArrayLike | None = None,
    ) -> tuple[int, Array, Array]:
        """:meth:`step` over the rows of ``y_seq`` (n × N_Y) and ``r_seq`` (n × N_REF, None:
        0).

        Returns
        -------
        bad : int
            Number of rejected ticks (a status with a :data:`REJECTED` bit).
        u : numpy.ndarray
            Applied forces [N], shape (n,).
        x_post : numpy.ndarray
            Estimates, shape (n, N) (NaN rows for rejected ticks).
        """
        ys = np.asarray(y_seq, dtype=np.float64).reshape(-1, self.design.n_y)
        rs = (None if r_seq is None else
              np.asarray(r_seq, dtype=np.float64).reshape(len(ys), self.design.n_ref))
        u = np.zeros(len(ys))
        x_post = np.full((len(ys), self.design.n), np.nan)
        bad = 0
        for i, yi in enumerate(ys):
            status, u[i], x_post[i] = self.step(yi, K, u_max, None if rs is None else rs[i])
            bad += bool(status & REJECTED)
        return bad, u, x_post

    def gains(self, tuning: Sequence[float]) -> Array:
        """Gains ``K`` for ``tuning = (k_des [N/m], P [N/m], D [N s/m][, b_des [N s/m]])``.

        Evaluated by :func:`sea_codegen.numeric.gains.seff_gains` on ``design.params``, which
        raises :class:`~sea_codegen.errors.GainError` where ``<name>_gains`` returns
        ``BAD_INPUT`` (and does not write ``K``): a value not finite, ``k_des <= 0``,
        ``b_des < 0``, a motor mode that is not stable (``k + P <= 0`` or
        ``B_m + D <= 0``; Voigt: also its shifted motor mode, see
        :func:`~sea_codegen.numeric.gains.closed_loop_poles`), a sampled loop (the
        baked-in plant at ``design.Ts``) of spectral radius
        :data:`~sea_codegen.numeric.stability.RHO_LIMIT` or more
        (:class:`~sea_codegen.errors.UnstableLoopError`), and where it returns
        ``BAD_RESULT``: a gain not finite.
        """
        return self._gains(tuning)[:self.design.n]

    def all_gains(self, tuning: Sequence[float]) -> Array:
        """What ``<name>_gains`` writes, ``K[N_GAINS]``: the N gains of :meth:`gains` then
        the N_REF reference gains ``K_r`` (``u = -K x_e + K_r r``, ``r`` =
        ``design.reference``); refuses the same tunings."""
        return self._gains(tuning)

    def _gains(self, tuning: Sequence[float]) -> Array:
        t = [float(v) for v in tuning]
        if len(t) != len(self.design.gain_args):
            raise ValueError(f"tuning must be {self.design.gain_args}, got {len(t)} values")
        b_des = t[3] if len(t) == 4 else None
        g = seff_gains(self.design.params, t[0], t[1], t[2], b_des, Ts=self.design.Ts)
        return np.concatenate([np.asarray(g.K, dtype=np.float64),
                               np.asarray(g.K_r, dtype=np.float64)])


@dataclass(frozen=True)
class StepBound:
    """Componentwise error bounds of one float32 tick (see the module docstring).

    Attributes
    ----------
    x_post : numpy.ndarray
        Bound on ``|x_post_f32 - x_post_ref|``, shape (N,), units of the state.
    u : float
        Bound on ``|u_f32 - u_ref|`` (before and after the clamp) [N].
    x_pred : numpy.ndarray
        Bound on ``|x_pred_next_f32 - x_pred_next_ref|``, shape (N,).
    """

    x_post: Array
    u: float
    x_pred: Array


def step_error_bound(
    design: StepDesign,
    x_pred: npt.ArrayLike,
    y: npt.ArrayLike,
    K: npt.ArrayLike,
    x_post: npt.ArrayLike,
    u: float,
    unit: float = U_F32,
    r: npt.ArrayLike | None = None,
    u_prev: float = 0.0,
) -> StepBound:
    """Error bound of the generated step against :class:`ReferenceStep`.

    ``unit`` is the unit roundoff of the C arithmetic: :data:`U_F32` for the ``_f32``
    variants, :data:`U_F64` for the double ones (whose inputs are then exact).

    Parameters
    ----------
    design : StepDesign
        The baked-in model.
    x_pred, y, K : array_like
        The float64 inputs of the tick (the float32 step gets them rounded).
    x_post, u : array_like, float
        The reference outputs of the tick (``u`` before the clamp) [SI].
    unit : float
        Unit roundoff of the C arithmetic (dimensionless).
    r : array_like, optional
        The reference of the tick (with ``K`` of N + N_REF gains); the reference term
        :math:`K_r r` makes :math:`u` a sum of :math:`m = N + N_{REF}` terms.
    u_prev : float
        The state's ``u_prev`` [N] (a delay-aware step's prediction and time update read
        it: :func:`_delayed_bound`).

    Returns
    -------
    StepBound
    """
    n = design.n
    # Underflow: each operation may also add an absolute error of half the smallest
    # subnormal (η/2), which the relative model above does not cover.
    eta = 2.0**-149 if unit > U_F64 else 2.0**-1074
    xp = np.abs(np.asarray(x_pred, dtype=np.float64))
    yv = np.abs(np.asarray(y, dtype=np.float64))
    Kx, Kr, rv = split_gains(K, n, design.n_ref, r)
    m_u = n + (design.n_ref if np.size(K) > n else 0)  # terms of u
    Ka, Kra, refa = np.abs(Kx), np.abs(Kr), np.abs(rv)
    xh = np.abs(np.asarray(x_post, dtype=np.float64))
    Ma, Ca = np.abs(design.M), np.abs(design.C)
    # float64 reference's own error on x_pred + M (y - C x_pred) (m = N + 2 terms deep).
    ref64 = gamma(n + 3, U_F64) * (xp + Ma @ (yv + Ca @ xp))
    # The C computes in stages: r = y - C x_pred (m = N + 1 terms), then x_pred + M r
    # (m = N_Y + 1 terms: x_pred_i, M_i0 r_0, ..., M_i(N_Y-1) r_(N_Y-1)), r carrying b_r.
    m_x = design.n_y + 1
    ra = yv + Ca @ xp
    b_r = gamma(n + 3, unit) * ra + (n + 3) * eta * (1.0 + Ca.sum(axis=1))
    b_xh = (Ma @ b_r + gamma(m_x + 2, unit) * (xp + Ma @ (ra + b_r)) + ref64
            + (m_x + 2) * eta * (1.0 + Ma.sum(axis=1)))
    if design.split is not None:
        return _delayed_bound(design, xh, b_xh, abs(float(u_prev)), (Ka, Kra, refa, m_u),
                              float(u), unit, eta)
    # u = -K x_post (+ K_r r): operands carry b_xh; their magnitude is at most
    # |x_post| + b_xh; the reference adds n_ref terms to the sum.
    b_u = float(Ka @ b_xh + gamma(m_u + 2, unit) * (Ka @ (xh + b_xh) + Kra @ refa)
                + gamma(m_u + 1, U_F64) * (Ka @ xh + Kra @ refa)
                + (m_u + 2) * eta * (1.0 + Ka.sum() + Kra.sum()))
    Aa, Ba = np.abs(design.A_d), np.abs(design.B_d[:, 0])
    ua = abs(float(u)) + b_u
    b_xn = (Aa @ b_xh + Ba * b_u + gamma(n + 3, unit) * (Aa @ (xh + b_xh) + Ba * ua)
            + gamma(n + 2, U_F64) * (Aa @ xh + Ba * abs(float(u)))
            + (n + 3) * eta * (1.0 + Aa.sum(axis=1) + Ba))
    return StepBound(x_post=b_xh, u=b_u, x_pred=b_xn)


def _delayed_bound(design: StepDesign, xh: Array, b_xh: Array, up: float,
                   law: tuple[Array, Array, Array, int], u: float, unit: float,
                   eta: float) -> StepBound:
    """:func:`step_error_bound` after the measurement update for a delay-aware step: the
    prediction :math:`x_\\tau = A_\\tau\\hat x + \\Gamma_\\tau u_{prev}` (:math:`m = N + 1`
    terms), :math:`u` from it, the time update :math:`A_d\\hat x + B_{old}u_{prev} +
    B_{new}u` (:math:`m = N + 2`; a whole tick: :math:`x_\\tau` itself). ``up`` is
    :math:`|u_{prev}|` [N], ``law`` ``(|K|, |K_r|, |r|, m_u)``."""
    n = design.n
    Ka, Kra, refa, m_u = law
    split = design.split
    assert split is not None
    At, Gt = np.abs(split.A_tau), np.abs(split.G_tau[:, 0])
    xta = At @ xh + Gt * up
    b_xt = (At @ b_xh + gamma(n + 3, unit) * (At @ (xh + b_xh) + Gt * up)
            + gamma(n + 2, U_F64) * xta + (n + 3) * eta * (1.0 + At.sum(axis=1) + Gt))
    b_u = float(Ka @ b_xt + gamma(m_u + 2, unit) * (Ka @ (xta + b_xt) + Kra @ refa)
                + gamma(m_u + 1, U_F64) * (Ka @ xta + Kra @ refa)
                + (m_u + 2) * eta * (1.0 + Ka.sum() + Kra.sum()))
    if design.full_tick:
        return StepBound(x_post=b_xh, u=b_u, x_pred=b_xt)
    Aa, Bo, Bn = (np.abs(design.A_d), np.abs(design.B_old[:, 0]),
                  np.abs(design.B_new[:, 0]))
    ua = abs(u) + b_u
    b_xn = (Aa @ b_xh + Bn * b_u + gamma(n + 4, unit) * (Aa @ (xh + b_xh) + Bo * up + Bn * ua)
            + gamma(n + 3, U_F64) * (Aa @ xh + Bo * up + Bn * abs(u))
            + (n + 4) * eta * (1.0 + Aa.sum(axis=1) + Bo + Bn))
    return StepBound(x_post=b_xh, u=b_u, x_pred=b_xn)


# =======================================================================================
# BIC / BIC-AF
# =======================================================================================


class BicReference(_Supervised):
    """Float64 reference of the generated BIC / BIC-AF step (``templates/bic_api.c.in``).

    One tick of :meth:`step`, with the matrices of a
    :class:`~sea_codegen.codegen.functions.BicDesign`:

    1. a latched fault (:data:`FAULT`) returns at once, ``u = 0``, nothing changed;
    2. the reading check (:mod:`sea_codegen.numeric.gate`): each encoder's second
       difference :math:`\\Delta^2 y = (y - y_1) - d_1` (``y_1`` the last reading used,
       ``d_1`` the last first difference) within the constant bound
       ``design.gate.bound``, or else within the full bound of the forces of the tick
       before (:func:`~sea_codegen.numeric.gate.bic_bound_expressions`); an encoder
       outside both (or not finite) is rejected (:data:`REJECT_Y0` the motor encoder,
       :data:`REJECT_Y1` the load encoder) and its reading replaced by the extrapolation
       :math:`y_1 + d_1`;
    3. signals :math:`\\sigma = C_\\sigma z + D_\\sigma y` (order
       :data:`~sea_codegen.codegen.functions.BIC_SIGNALS`), :math:`u = -K\\sigma`; the
       reference signals :math:`\\rho` (:data:`~sea_codegen.derive.tracking.
       BIC_REFERENCE_SIGNALS`: ``x_lr``, its derivatives through the load encoder's
       filters, ``xdot_lr``, ``xddot_lr``) add :math:`K_r\\rho`, formed as the C forms it,
       :math:`u - (0 - K_r\\rho)` (exactly :math:`u` for a zero reference);
    4. time update :math:`z^+ = A_z z + B_z y`, :math:`z_r^+ = A_r z_r + B_r x_{lr}` with
       the readings of step 2;
    5. a tick is rejected for a rejected encoder, ``u_max`` not > 0 (:data:`BAD_INPUT`),
       or a non-finite :math:`u`, :math:`z^+`, :math:`z_r^+` (:data:`BAD_INPUT` if ``r``
       is not finite, else :data:`BAD_RESULT`): it applies the held force (the last,
       limited to :math:`\\pm u_{max}`), and the filters advance with the readings of step
       2 (``z_r`` kept if its update is not finite); ``fault_ticks`` in a row latch the
       fault, as the SEFF step (:class:`ReferenceStep`);
    6. a good tick limits :math:`u` to :math:`\\pm u_{max}` and by the optional slew limit,
       counts saturation, and commits :math:`z^+, z_r^+`.

    Parameters
    ----------
    design : BicDesign
        The baked-in filters, actuator parameters, the check and the counts.
    exact : bool
        Multiply with :func:`exact_matmul` (the known-answer vectors), not BLAS.

    Attributes
    ----------
    design : BicDesign
    z : numpy.ndarray
        Filter state, shape (n,) (1 stage for x_m, 3 chained for x_l) [m, m·s^-i τ^i].
    z_r : numpy.ndarray
        Filter state of the reference (3 chained stages, the load encoder's filters).
    y1, d1 : numpy.ndarray
        The last readings used and their first differences [m], shape (2,).
    u_prev2 : float
        The force of the tick before the last [N].
    u_prev, du_max, n_sat, n_rej, fault
        The supervision (:class:`_Supervised`), as the C's state struct.
    """

    def __init__(self, design: BicDesign, exact: bool = False) -> None:
        self.design = design
        self._mm = exact_matmul if exact else np.matmul
        self._gate = design.gate.bound
        p = design.params
        self._bound = functools.partial(bic_bound, design.gate, p.k, p.B_m, p.B_l, design.Ts)
        self._sat_ticks = design.safety.saturation_ticks
        self._fault_ticks = design.safety.fault_ticks
        self.du_max = 0.0
        self.init(0.0, 0.0)

    def init(self, x_m0: float, x_l0: float, x_lr0: float = 0.0) -> None:
        """Filters at rest for constant readings: ``z = z_rest @ [x_m0, x_l0]`` [m], the
        reference's at rest for ``x_lr0`` [m]; the history at rest there, the counts and
        the slew setting cleared. A non-finite value leaves every filter at 0 and latches
        the fault ``FAULT | BAD_INPUT`` (until :meth:`start`, or ``init`` with finite
        values): the filters never hold a NaN."""
        v = np.array([float(x_m0), float(x_l0), float(x_lr0)])
        ok = bool(np.all(np.isfinite(v)))
        if not ok:
            v = np.zeros(3)
        self.z = np.asarray(self._mm(self.design.z_rest, v[:2]), dtype=np.float64)
        self.z_r = np.asarray(self.design.reference_chain[4] * v[2], dtype=np.float64)
        self.y1 = v[:2].copy()
        self.d1 = np.zeros(2)
        self.u_prev2 = 0.0
        self._clear(settings=True)
        if not ok:
            self._latch(BAD_INPUT)

    def start(self, y0: npt.ArrayLike, r0: npt.ArrayLike | None = None) -> int:
        """:meth:`init` from the first readings, checked (``<name>_start``, the shape of
        :meth:`ReferenceStep.start`); the slew setting kept.

        Parameters
        ----------
        y0 : array_like
            The first readings ``[x_m_enc [m], x_l_enc [m]]``.
        r0 : array_like, optional
            The reference of the first tick ``[x_lr [m], xdot_lr [m/s], xddot_lr
            [m/s²]]``; None: 0. Its ``x_lr`` sets the reference's filters.

        Returns
        -------
        int
            0 (``init(y0[0], y0[1], r0[0])``), or 1, nothing changed, if ``y0`` or ``r0``
            is not finite (or of the wrong length).
        """
        y = np.asarray(y0, dtype=np.float64).reshape(-1)
        r = np.zeros(3) if r0 is None else np.asarray(r0, dtype=np.float64).reshape(-1)
        if (y.shape != (2,) or r.shape != (3,) or not np.all(np.isfinite(y))
                or not np.all(np.isfinite(r))):
            return BAD_INPUT
        du_max = self.du_max
        self.init(float(y[0]), float(y[1]), float(r[0]))
        self.du_max = du_max
        return OK

    def state(self) -> Array:
        """A copy of ``z``."""
        return self.z.copy()

    def shift(self, c: float) -> int:
        """``<name>_shift``: the filter states of a common shift by ``c`` [m] of both
        encoders and the reference (:func:`sea_codegen.numeric.rebase.bic_shift`)
        subtracted, the frame re-based by ``c``; 0, 1 (a non-finite ``c``) or 2 (a result
        not finite), the state kept unless 0."""
        cf = float(c)
        if not math.isfinite(cf):
            return BAD_INPUT
        z_s, zr_s = rebase.bic_shift(self.design)
        with np.errstate(all="ignore"):
            z, zr = self.z - cf * z_s, self.z_r - cf * zr_s
        if not (np.all(np.isfinite(z)) and np.all(np.isfinite(zr))):
            return BAD_RESULT
        self.z, self.z_r = z, zr
        return OK

    def signals(self, y: npt.ArrayLike) -> Array:
        """:math:`\\sigma = C_\\sigma z + D_\\sigma y` for the current state (no update)."""
        yv = np.asarray(y, dtype=np.float64).reshape(-1)
        return np.asarray(self._mm(self.design.C_sig, self.z) + self._mm(self.design.D_sig, yv),
                          dtype=np.float64)

    def reference_signals(self, r: npt.ArrayLike) -> Array:
        """:math:`\\rho` (6,) for the current reference state and ``r`` =
        :data:`BIC_REFERENCE` (no update)."""
        rv = np.asarray(r, dtype=np.float64).reshape(-1)
        _, _, C_r, D_r, _ = self.design.reference_chain
        return np.concatenate([[rv[0]], self._mm(C_r, self.z_r) + D_r * rv[0], rv[1:]])

    def check(self, y: npt.ArrayLike) -> tuple[int, Array]:
        """The reading check of step 2 (no update): the reject bits and the readings the
        filters take [m]."""
        yv = np.asarray(y, dtype=np.float64).reshape(-1)
        with np.errstate(all="ignore"):
            dd = (yv - self.y1) - self.d1
            ok = np.abs(dd) <= self._gate
            if not ok.all():
                full = self._bound((self.u_prev, self.u_prev2, *self.y1, *self.d1))
                ok |= np.abs(dd) <= np.asarray(full)
        bits = (0 if ok[0] else REJECT_Y0) | (0 if ok[1] else REJECT_Y1)
        return bits, np.where(ok, yv, self.y1 + self.d1)

    def step(self, y: npt.ArrayLike, K: npt.ArrayLike, u_max: float,
             r: npt.ArrayLike | None = None) -> tuple[int, float]:
        """One tick: ``y = [x_m_enc, x_l_enc]`` [m], ``K`` (6,) on the signals or (12,)
        with the reference gains after them (:meth:`all_gains`), ``u_max`` [N], ``r`` =
        :data:`BIC_REFERENCE` [m, m/s, m/s²] (None: 0).

        Returns ``(status, u)`` (the statuses of :meth:`ReferenceStep.step`); ``u`` is
        the motor force to apply [N].
        """
        d = self.design
        yv = np.asarray(y, dtype=np.float64).reshape(-1)
        if yv.shape != (2,):
            raise ValueError("y must have 2 values")
        Kv, K_r, rv = split_gains(K, 6, 6, r, n_r=len(BIC_REFERENCE))
        if self.fault:
            return self.fault, 0.0
        u_lim = float(u_max)
        A_r, B_r, _, _, _ = d.reference_chain
        bits, yu = self.check(yv)
        with np.errstate(all="ignore"):
            mm = self._mm
            sigma = mm(d.C_sig, self.z) + mm(d.D_sig, yu)
            u = float(-mm(Kv, sigma))
            u = u - (0.0 - float(mm(K_r, self.reference_signals(rv))))
            z_next = mm(d.A_z, self.z) + mm(d.B_z, yu)
            zr_next = mm(A_r, self.z_r) + B_r * rv[0]
        if not u_lim > 0.0:
            bits |= BAD_INPUT
        finite = bool(np.all(np.isfinite(z_next)) and np.all(np.isfinite(zr_next)))
        if not bits and not (math.isfinite(u) and finite):
            bits = BAD_RESULT if np.all(np.isfinite(rv)) else BAD_INPUT
        if bits:
            return self._reject(bits, u_lim, yu, z_next, zr_next)
        u_out = self._slewed(min(max(u, -u_lim), u_lim), u_lim)
        self._advance(yu, z_next, zr_next)
        return self._good(u_out, u), u_out

    def _advance(self, yu: Array, z_next: Array, zr_next: Array) -> None:
        """Commit the filters, the history with the readings ``yu`` used."""
        self.d1 = yu - self.y1
        self.y1 = np.asarray(yu, dtype=np.float64).copy()
        self.z = np.asarray(z_next, dtype=np.float64)
        self.z_r = np.asarray(zr_next, dtype=np.float64)
        self.u_prev2 = self.u_prev

    def _reject(self, status: int, u_max: float, yu: Array, z_next: Array,
                zr_next: Array) -> tuple[int, float]:
        """A rejected tick: the filters advance with ``yu`` (``z_r`` kept if its update
        is not finite), the held force; ``(status, u)``."""
        if not np.all(np.isfinite(z_next)):
            return self._latch(status | BAD_RESULT), 0.0
        self._advance(yu, z_next, zr_next if np.all(np.isfinite(zr_next)) else self.z_r)
        return self._rejected(status, self._held(u_max))

    def predict(self, u_applied: float) -> int:
        """``<name>_predict``: a tick without readings, both encoders extrapolated
        (:math:`y_1 + d_1`) through the filters (``z_r`` kept), ``u_prev = u_applied``
        [N], counted as a rejected tick. Returns 0; 1 (nothing changed) for a non-finite
        ``u_applied``; the latched fault (as :meth:`ReferenceStep.predict`)."""
        if self.fault:
            return self.fault
        u = float(u_applied)
        if not math.isfinite(u):
            return BAD_INPUT
        d = self.design
        yu = self.y1 + self.d1
        with np.errstate(all="ignore"):
            z_next = self._mm(d.A_z, self.z) + self._mm(d.B_z, yu)
        if not np.all(np.isfinite(z_next)):
            return self._latch(BAD_RESULT)
        self._advance(yu, z_next, self.z_r)
        status, _ = self._rejected(REJECT_Y0 | REJECT_Y1, u)
        return status if status & FAULT else OK

    def applied(self, u_applied: float) -> int:
        """``<name>_applied``: the force the plant got this tick [N] (the BIC filters do
        not depend on it; it is the held force of a next rejected tick and enters the
        reading check's bound). 0; 1 for a non-finite value; the latched fault."""
        if self.fault:
            return self.fault
        u = float(u_applied)
        if not math.isfinite(u):
            return BAD_INPUT
        self.u_prev = u
        return OK

    def run(self, y_seq: npt.ArrayLike, K: npt.ArrayLike, u_max: float,
            r_seq: npt.ArrayLike | None = None) -> tuple[int, Array]:
        """:meth:`step` over the rows of ``y_seq`` (n × 2) and ``r_seq`` (n × 3, None: 0);
        returns (the count of rejected ticks, u (n,))."""
        ys = np.asarray(y_seq, dtype=np.float64).reshape(-1, 2)
        rs = None if r_seq is None else np.asarray(r_seq, dtype=np.float64).reshape(-1, 3)
        u = np.zeros(len(ys))
        bad = 0
        for i, yi in enumerate(ys):
            status, u[i] = self.step(yi, K, u_max, None if rs is None else rs[i])
            bad += bool(status & REJECTED)
        return bad, u

    def gains(self, tuning: Sequence[float]) -> Array:
        """``K`` (6,) for ``tuning`` = :data:`~sea_codegen.derive.bic.BIC_TUNING`
        (Λ_P [1], Λ_D [s], k_des [N/m], b_des [N s/m], ff_ref, ff_s, af), by
        :func:`sea_codegen.numeric.gains.bic_gains` on ``design.params``.

        Raises
        ------
        GainError
            Where ``<name>_gains`` returns ``BAD_INPUT`` (``K`` not written): a value not
            finite, ``k_des <= 0``, ``b_des < 0``, or a motor mode (load held, ideal
            derivatives) :math:`M_m s^2 + (B_m + \\Lambda_D k)s + k(1 + \\Lambda_P - ff_s)`
            that is not stable (``1 + Λ_P - ff_s <= 0`` or ``B_m + Λ_D k <= 0``), a
            sampled loop (plant and filters, :func:`sea_codegen.numeric.stability.
            step_loop`) of spectral radius :data:`~sea_codegen.numeric.stability.
            RHO_LIMIT` or more (:class:`~sea_codegen.errors.UnstableLoopError`); and where
            it returns ``BAD_RESULT``: a gain not finite.
        """
        return bic_gains(self.design.params, tuning, stability.step_loop(self.design))

    def all_gains(self, tuning: Sequence[float]) -> Array:
        """What ``<name>_gains`` writes, ``K[12]``: :meth:`gains`, then the reference gains
        :func:`sea_codegen.numeric.gains.bic_reference_gains`; refuses the same tunings."""
        loop = stability.step_loop(self.design)
        return np.concatenate([bic_gains(self.design.params, tuning, loop),
                               bic_reference_gains(self.design.params, tuning, loop)])
