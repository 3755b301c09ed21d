"""The identity of a generated step (issue 30, item 8): what every ``<prefix>_api.h`` and
``sea_design.h`` says about itself, and the known-answer vector of ``<prefix>_self_test``.

* :data:`API_VERSION` (``<PREFIX>_API_VERSION``): an integer the firmware compares; raised
  whenever the C API (a signature, a status code, a struct) changes. The package version
  (``<PREFIX>_GENERATOR_VERSION``) is the string next to it.
* :func:`design_hash` (``<PREFIX>_DESIGN_HASH``, ``SEA_DESIGN_HASH``): the first 32 bits of a
  SHA-256 of exactly what the step bakes in -- the step (its law), the actuator, Ts, and
  for SEFF the noise specification the Kalman gain is computed from, for BIC the filter
  (cut-off, method), and the reading check (the gate, the counts) -- as exact hexadecimal
  floats (:meth:`float.hex`). The same for the double and the float32 variant of a step;
  inputs that a step does not use (BIC: the noise but the encoder step; SEFF: the BIC
  filter) do not enter it.
* :func:`known_answer`: a few ticks of inputs and the outputs the NumPy reference
  (:mod:`sea_codegen.reference`, float64, fed the inputs and the tuning as the variant's C
  type sees them) computes; ``<prefix>_self_test`` runs them on a local state and compares
  ``u`` of every tick and the state after the last within tolerances (:data:`TOL_REL`).
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import json
import math
from dataclasses import dataclass

import numpy as np

from sea_codegen.errors import GainError
from sea_codegen.kinds import LINEAR
from sea_codegen.numeric.gains import default_tuning
from sea_codegen.numeric.steps import BicDesign, StepDesign
from sea_codegen.params import FIELDS, SeaParams
from sea_codegen.reference import REJECT_Y0, BicReference, ReferenceStep, exact_matmul

API_VERSION = 3
"""The version of the generated C API: ``<PREFIX>_API_VERSION`` in every header. 1: the API
with the reference input ``r``, ``K[N_GAINS]`` and ``<prefix>_self_test``; 2: and
``<prefix>_start`` (the start-up from the first readings), and BAD_INPUT for a NULL
pointer argument of every function (issue 30); 3: ``<prefix>_gains`` refuses the tunings
whose sampled loop is not stable (``<PREFIX>_RHO_LIMIT``), ``<prefix>_blend`` and
``<prefix>_shift`` (issue 30, items 2, 6, 7); the status is a set of bits (the
innovation gate's REJECT_* naming the sensor, SATURATED, the latched FAULT), a rejected
tick applies and predicts with the held force, the state struct holds the held force, the
slew setting, the counts and the fault, and ``<prefix>_predict``, ``_applied``, ``_slew``
(issue 30, items 1, 4, 5)."""

SELF_TEST_FAILED = 15
"""``<PREFIX>_SELF_TEST_FAILED``: what ``<prefix>_self_test`` returns when a tick of the
known-answer vector is not OK or its ``u`` is off (not a status of a tick)."""

TOL_REL = {"double": 1e-9, "float": 2.0**-12}
"""The self-test's tolerance, relative to the magnitude of the terms of what it checks:
``u`` of every tick against ``sum_i |K_i x_post_i| + sum_j |K_r,j r_j|`` of the reference
(BIC: ``|K| |[sigma, rho]|``), the state after the last tick against the terms of its update
(``|A_d| |x_post| + |B_d| |u|``; BIC ``|A_z| |z| + |B_z| |y|`` and the reference's
filters); a tolerance relative to ``|u|`` alone would fail on the cancellation of those
terms. float32: 2^-12 = 2.4e-4, about 19 times the largest deviation measured on the host
(SEFF Voigt's state: 0.054 of the tolerance; u: 0.009) and passed on the emulated M4F
(built with ``-ffp-contract=off`` and ``fast``: FMA contraction rounds otherwise and still
passes);
another compiler or summation order may differ by some ulp times the condition of the
sums, which this covers; ``-ffast-math`` is refused by the C anyway. A 1 % error of a
baked-in constant fails it for 39 of the 52 constants of the SEFF spring step (the
others: coupling terms of A_d, B_d below 1e-6 and B_m in the gain formulas, whose 1 %
moves no output by 2^-12 of its terms in 8 ticks); ``tests/test_identity.py``. double:
1e-9 (deviation measured: 1e-5 of it; every constant of the spring and BIC steps
caught)."""

PARAM_MACROS: dict[str, str] = dict(zip(FIELDS, LINEAR.macros, strict=True))
"""The actuator macros ``<PREFIX>_<name>`` (SI units in the name) of a linear actuator; a
rotary joint's are its kind's (:attr:`~sea_codegen.kinds.ActuatorKind.macros`:
``J_M_KGM2``, ``B_M_NMS_PER_RAD``, ``J_L_KGM2``, ``B_L_NMS_PER_RAD``, ``K_NM_PER_RAD``)."""


def param_macros(params: SeaParams) -> dict[str, str]:
    """The actuator macro suffix of each parameter of ``params`` (by its kind)."""
    return dict(zip(FIELDS, params.kind.macros, strict=True))

TICKS = 9
"""Ticks of the known-answer vector: 8 good ones, then one whose motor encoder reading is
outside the gate (the rejected tick: the held force, the time update alone)."""
GOOD_TICKS = 8
"""The good ticks of the known-answer vector."""


def generator_version() -> str:
    """The installed package's version (``<PREFIX>_GENERATOR_VERSION``)."""
    return importlib.metadata.version("sea-codegen")


def hash_inputs(design: StepDesign | BicDesign) -> dict[str, object]:
    """What :func:`design_hash` covers, as exact hexadecimal floats: the step, the actuator,
    Ts, and the noise specification (SEFF; the values the Kalman gain is computed from,
    with the sensor set and its sensors' noises when it is not the paper's) or the filter
    (BIC), and the reading check: the gate's bounds (SEFF, BIC's constant part; BIC also
    its force budgets and the encoder step its full bound uses) and the saturation and
    fault counts."""
    out: dict[str, object] = {
        "step": design.name, "Ts": float(design.Ts).hex(),
        "actuator": {k: float(v).hex() for k, v in design.params.as_dict().items()}}
    if not design.params.kind.linear:  # the same numbers as a rotary joint: another design
        out["kind"] = design.params.kind.name
    sf = design.safety
    safety: dict[str, object] = {"gate": [float(v).hex() for v in design.gate.bound],
                                 "saturation_ticks": sf.saturation_ticks,
                                 "fault_ticks": sf.fault_ticks}
    out["safety"] = safety
    if isinstance(design, BicDesign):
        out["filter"] = {"cutoff_hz": float(design.cutoff_hz).hex(), "method": design.method}
        safety["budget"] = [float(v).hex() for v in design.gate.budget]
        safety["encoder_step"] = float(design.encoder_step).hex()
    else:
        n = design.noise
        noise = {"encoder_step": n.encoder_step, "accel_variance": n.accel_variance,
                 "motor_force_psd": n.motor_force_psd,
                 "force_psd": n.force_psd_for(design.law.force_order)}
        if not n.sensors.is_paper:  # (the paper's set: the hash of before the sensor sets)
            out["sensors"] = list(n.sensors.names)
            noise |= {s.setting: getattr(n, s.setting) for s in n.sensors.sensors}
        out["noise"] = {k: float(v).hex() for k, v in noise.items()}
    return out


def design_hash(design: StepDesign | BicDesign) -> int:
    """32 bits (the first 4 bytes, big-endian) of the SHA-256 of :func:`hash_inputs` as
    canonical JSON."""
    text = json.dumps(hash_inputs(design), sort_keys=True, separators=(",", ":"))
    return int.from_bytes(hashlib.sha256(text.encode("utf-8")).digest()[:4], "big")


def ts_ns(Ts: float) -> int:
    """The sample time in whole nanoseconds (rounded), an integer constant the
    preprocessor and ``_Static_assert`` can compare (a floating comparison is not an
    integer constant expression in C)."""
    return round(float(Ts) * 1e9)


def lit(value: float, real: str) -> str:
    """``value`` as a literal of the C type ``real``: rounded to float32 and printed as the
    shortest decimal that reads back as that float, with ``f``; a double by ``repr`` (the
    shortest that reads back as the double)."""
    v = float(value)
    if real == "float":
        text, suffix = str(np.float32(v)), "f"
    else:
        text, suffix = repr(v), ""
    if not math.isfinite(v) or not math.isfinite(float(text)):
        raise ValueError(f"{v!r} has no C literal")
    if not any(ch in text for ch in ".eE"):
        text += ".0"
    return text + suffix


@dataclass(frozen=True)
class KnownAnswer:
    """The known-answer vector of one step variant (SI units).

    Attributes
    ----------
    tuning : tuple of float
        Passed to ``<prefix>_gains``.
    init : tuple of float
        BIC: ``(x_m0, x_l0, x_lr0)`` [m] of ``bic_init``; SEFF: the state ``x0`` of
        ``_reset`` (:func:`_start_state`).
    y, r : numpy.ndarray
        Per tick the sensor values (ticks × N_Y; BIC ticks × 2) and the reference
        (ticks × N_REF).
    u_max : float
        The force limit [N] (the largest tick is clamped to it).
    status : numpy.ndarray
        Per tick the expected status (0, then ``REJECT_X_M_ENC`` for the last).
    u, tol : numpy.ndarray
        Per tick the expected force and the tolerance on it [N].
    state, state_tol : numpy.ndarray
        The state after the last tick (SEFF ``x_pred``; BIC ``z`` then ``z_r``) and the
        tolerance on each entry (units of the state).
    """

    tuning: tuple[float, ...]
    init: tuple[float, ...]
    y: np.ndarray
    r: np.ndarray
    u_max: float
    status: np.ndarray
    u: np.ndarray
    tol: np.ndarray
    state: np.ndarray
    state_tol: np.ndarray


def _as_c(values: np.ndarray | list[float] | tuple[float, ...], real: str) -> np.ndarray:
    """The values as the C type sees them (float32-rounded for ``float``), in float64."""
    a = np.asarray(values, dtype=np.float64)
    return a.astype(np.float32).astype(np.float64) if real == "float" else a


def _tuning(design: StepDesign | BicDesign) -> tuple[float, ...]:
    """The self-test's tuning: the first of a fixed list that the step's ``_gains``
    accepts (its sampled loop stable: issue 30): the paper's ``(2k, 4000, 60)`` (BIC-AF:
    ``Lambda_P = 1``, ``Lambda_D = 0.01`` s at ``k``), then the motor mode of
    :func:`~sea_codegen.numeric.gains.default_tuning` at 2k, k and k/2 (an actuator for
    which P = 4000 N/m, D = 60 N s/m is unstable, e.g. a small rotary one).

    Raises
    ------
    GainError
        If the step refuses every tuning of the list."""
    p = design.params
    P, D = default_tuning(p)
    candidates: list[tuple[float, ...]]
    if isinstance(design, BicDesign):
        candidates = [(1.0, 0.01, p.k, 0.5 * p.B_l, 0.0, 0.0, 1.0),  # BIC-AF
                      *((P / p.k, D / p.k, f * p.k, 0.5 * p.B_l, 0.0, 0.0, 1.0)
                        for f in (1.0, 0.5))]
        ref: BicReference | ReferenceStep = BicReference(design)
    else:
        bases = [(2.0 * p.k, 4000.0, 60.0), *((f * p.k, P, D) for f in (2.0, 1.0, 0.5))]
        extra = [()] if len(design.gain_args) == 3 else [(1.5 * p.B_l,), (p.B_l,)]
        candidates = [(*b, *e) for b in bases for e in extra]  # b_des the checks accept
        ref = ReferenceStep(design)
    for t in candidates:
        try:
            ref.all_gains(t)
        except GainError:
            continue
        return t
    raise GainError(f"{design.name}: no tuning for the self-test: the step refuses every "
                    f"one of {candidates}")


_TABLE = np.array([[1.0, 0.3], [1.6, -0.2], [0.7, 0.5], [-0.4, 0.1], [-1.1, -0.6],
                   [0.2, 0.4], [1.3, -0.1], [0.5, 0.2]])
"""The deviations of the good ticks' readings from what the model predicts, in units of
5 % of the gate (encoder) and of m/s² (accelerometer) or 5 % of the gate (load encoder)."""


def _reference(design: StepDesign | BicDesign) -> np.ndarray:
    """The reference of the ticks: a moving one, every entry non-zero (so that every
    constant of the tick is used): half a millimetre, centimetres per second."""
    t = np.arange(TICKS, dtype=np.float64)
    ref = [0.5e-3 * (1.0 + 0.1 * t), 0.01 + 0.002 * t, 0.1 - 0.05 * t, 1.0 - 0.25 * t]
    return np.column_stack(ref[:design.n_ref])


def _start_state(design: StepDesign, K: np.ndarray) -> np.ndarray:
    """The SEFF self-test's state at the start (``_reset``): each entry 2 N over its gain,
    of alternating sign, to two digits, so that every term of ``u`` (and of the state
    update) counts: a 1 % error of a constant moves a value by more than the tolerance
    (from the readings alone, which must stay within the gate, the state stays too small
    to show the gains on it). A state whose gain is 0 or nearly (its term at the
    estimate's standard deviation under 1e-3 of the largest; x_l at k_des = k) gets its
    standard deviation times the factor that makes the largest term 2 N. Two digits: the
    same literals on every machine, unless a value sits on a rounding boundary."""
    sd = np.sqrt(np.abs(np.diag(design.P)))
    k = np.abs(np.asarray(K[:design.n], dtype=np.float64))
    terms = k * sd
    big = float(np.max(terms))
    x0 = []
    for i in range(design.n):
        v = 2.0 / k[i] if terms[i] >= 1e-3 * big else 2.0 * sd[i] / big
        x0.append(float(f"{v:.2g}") * (1.0 if i % 2 == 0 else -1.0))
    return np.array(x0)


def _deviation(design: StepDesign | BicDesign, i: int) -> np.ndarray:
    """Tick ``i``'s readings minus the model's prediction: the table within the gate
    (no libm call: the same literals on every machine); the last tick's encoder ten
    gates off. A SEFF step of another sensor set than the paper's: each reading after the
    first from the table's second column (the third and fourth sensors' from the first
    and the second, the sign turned), the accelerometer in m/s², the others in 5 % of
    their gate."""
    g = design.gate.bound
    n_y = len(g)
    if i == GOOD_TICKS:
        return np.array([10.0 * float(g[0]), *([0.0] * (n_y - 1))])
    dev: np.ndarray = _TABLE[i] * np.array([0.5 * float(g[0]), 100.0])
    if isinstance(design, BicDesign):
        dev[1] = _TABLE[i, 1] * 0.5 * float(g[1])
    elif n_y != 2 or design.outputs[1] != "a_l":
        dev = np.array([dev[0], *(
            _TABLE[i, 1 - j % 2] * (-1.0 if j >= 2 else 1.0)
            * (100.0 if design.outputs[j] == "a_l" else 0.5 * float(g[j]))
            for j in range(1, n_y))])
    return dev


@dataclass(frozen=True)
class _Run:
    y: np.ndarray
    """The readings of the ticks (ticks × N_Y), as the C type holds them."""
    status: np.ndarray
    """The status per tick."""
    u: np.ndarray
    """u per tick [N]."""
    u_scale: np.ndarray
    """The magnitude of u's terms per tick [N] (a rejected tick: its held force's)."""
    state: np.ndarray
    """The state after the last tick (SEFF x_pred; BIC z then z_r)."""
    state_scale: np.ndarray
    """The magnitude of the terms of the last tick's state update (units of the state)."""


def _run(design: StepDesign | BicDesign, K: np.ndarray, init: np.ndarray, r: np.ndarray,
         u_max: float, real: str) -> _Run:
    """The reference's ticks, each reading the model's prediction (SEFF ``C x_pred``;
    BIC the extrapolation of the last two readings) plus :func:`_deviation`: the
    readings, statuses, u, the state after the last, the term magnitudes."""
    if isinstance(design, BicDesign):
        return _run_bic(design, K, init, r, u_max, real)
    ys: list[np.ndarray] = []
    statuses: list[int] = []
    us: list[float] = []
    scale: list[float] = []
    xs = np.zeros(0)
    mm = exact_matmul  # the same digits on every machine: they are printed
    step = ReferenceStep(design, exact=True)
    n = design.n
    assert step.reset(init) == 0
    for i, ri in enumerate(r):
        x_prior = step.state()
        yi = _as_c(mm(design.C, x_prior) + _deviation(design, i), real)
        held = scale[-1] if scale else 0.0
        status, u, x_post = step.step(yi, K, u_max, ri)
        x_used = x_prior if status else x_post
        scale.append(held if status else float(mm(np.abs(K[:n]), np.abs(x_post))
                                               + mm(np.abs(K[n:]), np.abs(ri))))
        xs = mm(np.abs(design.A_d), np.abs(x_used)) + np.abs(design.B_d[:, 0]) * abs(u)
        ys.append(yi)
        statuses.append(status)
        us.append(u)
    # then the force the plant got told (<prefix>_applied): half the last one
    assert step.applied(float(_as_c([0.5 * us[-1]], real)[0])) == 0
    xs = xs + 2.0 * np.abs(design.B_d[:, 0]) * abs(0.5 * us[-1])
    return _Run(np.asarray(ys), np.asarray(statuses), np.asarray(us), np.asarray(scale),
                step.state(), xs)


def _run_bic(design: BicDesign, K: np.ndarray, init: np.ndarray, r: np.ndarray,
             u_max: float, real: str) -> _Run:
    """:func:`_run` of the BIC step."""
    ys: list[np.ndarray] = []
    statuses: list[int] = []
    us: list[float] = []
    scale: list[float] = []
    xs = np.zeros(0)
    mm = exact_matmul
    bic = BicReference(design, exact=True)
    bic.init(*(float(v) for v in init))
    A_r, B_r = design.reference_chain[:2]
    for i, ri in enumerate(r):
        yi = _as_c(bic.y1 + bic.d1 + _deviation(design, i), real)
        yu = bic.check(yi)[1]
        sig = np.concatenate([bic.signals(yu), bic.reference_signals(ri)])
        held = scale[-1] if scale else 0.0
        xs = np.concatenate([mm(np.abs(design.A_z), np.abs(bic.z))
                             + mm(np.abs(design.B_z), np.abs(yu)),
                             mm(np.abs(A_r), np.abs(bic.z_r)) + np.abs(B_r) * abs(ri[0])])
        status, u = bic.step(yi, K, u_max, ri)
        scale.append(held if status else float(mm(np.abs(K), np.abs(sig))))
        ys.append(yi)
        statuses.append(status)
        us.append(u)
    return _Run(np.asarray(ys), np.asarray(statuses), np.asarray(us), np.asarray(scale),
                np.concatenate([bic.z, bic.z_r]), xs)


EXPECTED = (0,) * GOOD_TICKS + (REJECT_Y0,)
"""The statuses of the known-answer vector's ticks: OK, then the encoder's reject."""


def known_answer(design: StepDesign | BicDesign, real: str) -> KnownAnswer:
    """The known-answer vector of the step ``design`` in the C type ``real``
    (``"float"``/``"double"``): the reference run with the tuning, the inputs and the
    limit as that type holds them, ``u_max`` between the largest ``|u|`` and the next (one tick
    is clamped), the tolerances :data:`TOL_REL` times the magnitude of the terms of ``u``
    and of the last state update. The readings follow the model's prediction within the
    reading check (:func:`_deviation`), but the last tick's encoder.

    Raises
    ------
    ValueError
        If the ticks do not give :data:`EXPECTED` (a design whose check the table does
        not fit).
    """
    tuning = tuple(float(v) for v in _as_c(_tuning(design), real))
    if isinstance(design, BicDesign):
        K = BicReference(design).all_gains(tuning)
        init = _as_c([1e-3, 0.9e-3, float(_reference(design)[0, 0])], real)
    else:
        K = ReferenceStep(design).all_gains(tuning)
        init = _as_c(_start_state(design, K), real)
    r = _as_c(_reference(design), real)
    free = _run(design, K, init, r, math.inf, real)
    # between the two largest |u| of the good ticks: the largest is clamped, and no tick
    # before it (a clamped tick tells nothing of the gains)
    top = np.sort(np.abs(free.u[:GOOD_TICKS]))[-2:]
    u_max = float(_as_c([0.5 * (float(top[0]) + float(top[1]))], real)[0])
    run = _run(design, K, init, r, u_max, real)
    if tuple(run.status) != EXPECTED or float(np.max(np.abs(run.u))) != u_max:
        raise ValueError(f"{design.name}: the known-answer ticks give the statuses "
                         f"{tuple(int(v) for v in run.status)}, not {EXPECTED}, or no "
                         "tick is limited")
    return KnownAnswer(tuning=tuning, init=tuple(float(v) for v in init), y=run.y, r=r,
                       u_max=u_max, status=run.status, u=run.u,
                       tol=TOL_REL[real] * run.u_scale, state=run.state,
                       state_tol=TOL_REL[real] * run.state_scale)


def header_macros(design: StepDesign | BicDesign, prefix: str, real: str) -> str:
    """The identity block of ``<prefix>_api.h``: API and generator version, design hash,
    Ts (in s, and in whole ns), the actuator (and BIC's filter cut-off), the self-test's
    failure status."""
    up = prefix.upper()
    lines = [
        "/* Identity (docs/embedding.md, \"Identity and self-test\"): compare these in the",
        " * firmware, e.g. _Static_assert(SEA_DESIGN_HASH == " + up + "_DESIGN_HASH, ...). */",
        f"#define {up}_API_VERSION {API_VERSION}",
        f"#define {up}_GENERATOR_VERSION \"{generator_version()}\"",
        f"#define {up}_DESIGN_HASH 0x{design_hash(design):08x}UL",
        f"#define {up}_TS_S {lit(design.Ts, real)}",
        f"#define {up}_TS_NS {ts_ns(design.Ts)}L /* Ts [ns], for #if and static asserts */",
    ]
    macros = param_macros(design.params)
    lines += [f"#define {up}_{macros[k]} {lit(v, real)}"
              for k, v in design.params.as_dict().items()]
    if isinstance(design, BicDesign):
        lines.append(f"#define {up}_CUTOFF_HZ {lit(design.cutoff_hz, real)}")
    lines.append(f"#define {up}_SELF_TEST_FAILED {SELF_TEST_FAILED}")
    return "\n".join(lines)


def _c_array(values: np.ndarray, real: str) -> str:
    """A C initializer of a vector or (one row a line) of a matrix."""
    a = np.atleast_2d(values)
    rows = ["{" + ", ".join(lit(v, real) for v in row) + "}" for row in a]
    return ("{\n    " + ",\n    ".join(rows) + "\n}") if np.ndim(values) == 2 else rows[0]


def self_test_source(design: StepDesign | BicDesign, prefix: str, real: str) -> str:
    """``<prefix>_self_test``: the known-answer vector and the function that runs it (SEFF:
    then ``_applied`` with half the last force, before the state is compared)."""
    ka = known_answer(design, real)
    up, n_ref = prefix.upper(), design.n_ref
    bic = isinstance(design, BicDesign)
    n_gains = 12 if bic else design.n + n_ref
    init = (f"{prefix}_init(&s, {', '.join(lit(v, real) for v in ka.init)});" if bic
            else f"{prefix}_init(&s);\n    if ({prefix}_reset(&s, kat_x0) != {up}_OK) {{\n"
            f"        status = {up}_SELF_TEST_FAILED;\n    }}")
    x0 = "" if bic else (f"    static const {real} kat_x0[{design.n}] = "
                         f"{_c_array(np.asarray(ka.init), real)};\n")
    step = (f"{prefix}_step(&s, kat_y[i], kat_r[i], K, {lit(ka.u_max, real)}, &u)" if bic
            else f"{prefix}_step(&s, kat_y[i], kat_r[i], K, {lit(ka.u_max, real)}, &u, NULL)")
    state = (f"((i < {design.n}) ? s.z[i] : s.z_r[i - {design.n}])" if bic
             else "s.x_pred[i]")
    half = lit(0.5, real)
    applied = "" if bic else (
        f"    if ((status == {up}_OK) && ({prefix}_applied(&s, {half} * u) != {up}_OK)) {{\n"
        f"        status = {up}_SELF_TEST_FAILED; /* then told half the last force */\n"
        "    }\n")
    return f"""/* The known-answer vector (generated: the NumPy reference, sea_codegen.reference,
 * fed these inputs as {real} holds them) and the self-test that runs it; see the header.
 * One exit; a NaN fails every comparison. */
int {prefix}_self_test(void) {{
    static const {real} kat_tuning[{len(ka.tuning)}] = {_c_array(np.asarray(ka.tuning), real)};
    static const {real} kat_y[{TICKS}][{ka.y.shape[1]}] = {_c_array(ka.y, real)};
    static const {real} kat_r[{TICKS}][{n_ref}] = {_c_array(ka.r, real)};
    static const int kat_status[{TICKS}] = {{{", ".join(str(int(v)) for v in ka.status)}}};
    static const {real} kat_u[{TICKS}] = {_c_array(ka.u, real)};
    static const {real} kat_tol[{TICKS}] = {_c_array(ka.tol, real)};
    static const {real} kat_state[{len(ka.state)}] = {_c_array(ka.state, real)};
    static const {real} kat_state_tol[{len(ka.state)}] = {_c_array(ka.state_tol, real)};
{x0}    {prefix}_state s;
    {real} K[{n_gains}];
    {real} u = {lit(0.0, real)};
    int i;
    int status = {up}_OK;
    {init}
    if ({prefix}_gains(kat_tuning, K) != {up}_OK) {{
        status = {up}_SELF_TEST_FAILED;
    }}
    for (i = 0; (status == {up}_OK) && (i < {TICKS}); ++i) {{
        if ({step} != kat_status[i]) {{ /* 0, then the rejected tick's */
            status = {up}_SELF_TEST_FAILED;
        }} else {{
            const {real} d = u - kat_u[i];
            if (!((d <= kat_tol[i]) && (-d <= kat_tol[i]))) {{
                status = {up}_SELF_TEST_FAILED;
            }}
        }}
    }}
{applied}    for (i = 0; (status == {up}_OK) && (i < {len(ka.state)}); ++i) {{ /* the last state */
        const {real} d = {state} - kat_state[i];
        if (!((d <= kat_state_tol[i]) && (-d <= kat_state_tol[i]))) {{
            status = {up}_SELF_TEST_FAILED;
        }}
    }}
    return status;
}}
"""
