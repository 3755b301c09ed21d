"""The symbolic SEA model: the one model factory shared by derivations, tests and codegen.

Everything here is *derived* from the equations of motion (1) of the paper; the printed
matrices of (2) and (8) live in :mod:`sea_codegen.derive.paper` and are compared with these in
:mod:`sea_codegen.errata.crosscheck`.

Conventions (SI units throughout):

* plant state :math:`x = [\\dot x_m, x_m, \\dot x_l, x_l]^T` [m/s, m, m/s, m];
* input :math:`u = f_m` [N], motor force;
* external force :math:`f_{ext}` [N] acts on the load, positive against :math:`x_l`
  (it appears as :math:`f_s - f_{ext}` in (1));
* gravity acceleration :math:`a_g` [m/s²] acts on both masses.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable
from dataclasses import dataclass
from functools import cache
from typing import Literal

import sympy as sp
from sympy.polys.matrices import DomainMatrix

from sea_codegen.sensors import PAPER_SENSORS, SENSOR_NAMES, sensor_named

# ---------------------------------------------------------------------------------------
# Symbols (immutable SymPy atoms; module-level constants, not mutable state)
# ---------------------------------------------------------------------------------------
M_m, M_l, k = sp.symbols("M_m M_l k", positive=True)
B_m, B_l = sp.symbols("B_m B_l", nonnegative=True)
PARAM_SYMBOLS: tuple[sp.Symbol, ...] = (M_m, B_m, M_l, B_l, k)
"""Model parameters, in :data:`sea_codegen.params.FIELDS` order."""

P, D = sp.symbols("P D", real=True)
"""Tuning of the SEFF controller [N/m] and [N s/m] (same role as Λ_P k, Λ_D k)."""
k_des = sp.Symbol("k_des", positive=True)
"""Desired stiffness [N/m]."""
b_des = sp.Symbol("b_des", nonnegative=True)
"""Desired damping of the Voigt model [N s/m]."""
Lambda_P, Lambda_D = sp.symbols("Lambda_P Lambda_D", real=True)
"""Gains of the dimensionless force PD controller C(s) = Λ_P + Λ_D s of BIC / BIC-AF."""

s = sp.Symbol("s")
"""Laplace variable [1/s]."""
omega = sp.Symbol("omega", real=True)
"""Angular frequency [rad/s]."""

# Multiplicative model errors of Sec. 5: the controller uses M_m Δ_Mm, ..., k Δ_k.
Delta_Mm, Delta_Bm, Delta_Ml, Delta_Bl, Delta_k = sp.symbols(
    "Delta_Mm Delta_Bm Delta_Ml Delta_Bl Delta_k", positive=True
)
DELTA_SYMBOLS: tuple[sp.Symbol, ...] = (Delta_Mm, Delta_Bm, Delta_Ml, Delta_Bl, Delta_k)
"""Δ factors in :data:`PARAM_SYMBOLS` order."""

# Time-domain signals (plain symbols: the model is linear, we only need coefficients).
xm_d, xm, xl_d, xl = sp.symbols("xdot_m x_m xdot_l x_l", real=True)
xm_dd, xl_dd = sp.symbols("xddot_m xddot_l", real=True)
f_m, f_s, f_ext, f_ext_d, a_g = sp.symbols("f_m f_s f_ext fdot_ext a_g", real=True)

# A rotary joint's load accelerometer on the link (sensors.AccelMount): its radius, g, the
# link angle at which gravity lies along its tangential axis, the operating angle.
r_a, g_a = sp.symbols("r_a g_a", positive=True)
theta_g, theta_0 = sp.symbols("theta_g theta_0", real=True)

STATE_NAMES: tuple[str, ...] = ("xdot_m", "x_m", "xdot_l", "x_l")
"""Names of the plant state x, in order."""


def equations_of_motion() -> list[sp.Eq]:
    """Return the equations of motion (1) of the two-mass SEA.

    .. math::

        f_m - f_s &= M_m(\\ddot x_m + a_g) + B_m \\dot x_m \\\\
        f_s &= k (x_m - x_l) \\\\
        f_s - f_{ext} &= M_l(\\ddot x_l + a_g) + B_l \\dot x_l
    """
    return [
        sp.Eq(f_m - f_s, M_m * (xm_dd + a_g) + B_m * xm_d),
        sp.Eq(f_s, k * (xm - xl)),
        sp.Eq(f_s - f_ext, M_l * (xl_dd + a_g) + B_l * xl_d),
    ]


@cache
def accelerations() -> tuple[sp.Expr, sp.Expr]:
    """Solve (1) for the accelerations :math:`(\\ddot x_m, \\ddot x_l)` [m/s²]."""
    sol = sp.solve(equations_of_motion(), [xm_dd, xl_dd, f_s], dict=True)[0]
    return sp.expand(sol[xm_dd]), sp.expand(sol[xl_dd])


@dataclass(frozen=True)
class PlantModel:
    """State-space matrices of (2), derived from (1).

    .. math::

        \\dot x = A x + B u + B_g a_g + B_f f_{ext}, \\qquad
        y = C x + D_g a_g + D_f f_{ext}

    with :math:`y = [x_m, \\ddot x_l]^T`.
    """

    A: sp.ImmutableMatrix
    B: sp.ImmutableMatrix
    B_g: sp.ImmutableMatrix
    B_f: sp.ImmutableMatrix
    C: sp.ImmutableMatrix
    D_g: sp.ImmutableMatrix
    D_f: sp.ImmutableMatrix


def _coefficients(exprs: list[sp.Expr], variables: list[sp.Symbol]) -> sp.ImmutableMatrix:
    """Jacobian of linear expressions: the matrix M with exprs = M @ variables."""
    return sp.ImmutableMatrix(sp.Matrix(exprs).jacobian(sp.Matrix(variables)))


@cache
def plant_model() -> PlantModel:
    """Derive the state-space model (2) from the equations of motion (1)."""
    acc_m, acc_l = accelerations()
    x = [xm_d, xm, xl_d, xl]
    xdot = [acc_m, xm_d, acc_l, xl_d]
    y = [xm, acc_l]
    return PlantModel(
        A=_coefficients(xdot, x),
        B=_coefficients(xdot, [f_m]),
        B_g=_coefficients(xdot, [a_g]),
        B_f=_coefficients(xdot, [f_ext]),
        C=_coefficients(y, x),
        D_g=_coefficients(y, [a_g]),
        D_f=_coefficients(y, [f_ext]),
    )


ForceOrder = Literal[0, 1]
Accelerometer = Literal["delta", "load"]
Gravity = Literal["input", "state", "none"]


@dataclass(frozen=True)
class AugmentedModel:
    """Continuous-time model of the Kalman filter (8) and its variants.

    .. math::

        \\dot x_e = A_e x_e + B_e u_e + B_w w, \\qquad y = C_e x_e + D_e u_e + v

    Attributes
    ----------
    A_e, B_e, B_w, C_e, D_e : sympy.Matrix
        System matrices.
    state, inputs, outputs, process_noise, measurement_noise : tuple of str
        Names of the entries of :math:`x_e, u_e, y, w, v`, in order.
    force_order : int
        0: zero-order force model (7), :math:`\\dot f_{ext} = w_{ext}`;
        1: first-order model of Remark 1/3, :math:`\\ddot f_{ext} = w_{ext}`.
    accelerometer : str
        ``"delta"``: :math:`\\Delta a = a_l - a_r = \\ddot x_l + v_\\Delta` (support
        accelerometer present, (5)); ``"load"``: :math:`a_l = \\ddot x_l + a_g + v_{al}` (4).
    gravity : str
        ``"input"``: :math:`a_g` a known input (as in (8)); ``"state"``: :math:`a_g` estimated
        as a random-walk state; ``"none"``: :math:`a_g = 0`.
    """

    A_e: sp.Matrix
    B_e: sp.Matrix
    B_w: sp.Matrix
    C_e: sp.Matrix
    D_e: sp.Matrix
    state: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    process_noise: tuple[str, ...]
    measurement_noise: tuple[str, ...]
    force_order: int
    accelerometer: str
    gravity: str
    sensors: tuple[str, ...] = PAPER_SENSORS.names


def augmented_model(
    force_order: ForceOrder = 0,
    accelerometer: Accelerometer = "delta",
    gravity: Gravity = "input",
    allow_unobservable: bool = False,
    sensors: Iterable[str] | None = None,
) -> AugmentedModel:
    """Derive the augmented Kalman-filter model (8), or one of its variants.

    Parameters
    ----------
    force_order : {0, 1}
        Order of the stochastic external-force model: 0 is (7) (state :math:`f_{ext}`),
        1 adds :math:`\\dot f_{ext}` as a state (Remark 1/3, needed by SEFF Voigt).
    accelerometer : {"delta", "load"}
        Measurement of the load acceleration: the difference :math:`\\Delta a` of the load
        and support accelerometers (5), or the load accelerometer alone (4).
    gravity : {"input", "state", "none"}
        How :math:`a_g` [m/s²] enters: a known input (8), a random-walk state to estimate,
        or absent.
    allow_unobservable : bool
        Build the model even for the two combinations whose state is not observable
        (see Raises); only for the tests that show why they are refused.
    sensors : iterable of str, optional
        The sensors of ``y`` (:data:`sea_codegen.sensors.SENSOR_NAMES`, any of them, put
        in that order; :func:`sensor_outputs`); default the paper's, motor encoder and
        load accelerometer. Not validated as a :class:`~sea_codegen.sensors.SensorSet`
        (a set without the motor encoder is built too: :func:`unobservable_directions`
        shows what it misses).

    Returns
    -------
    AugmentedModel
        With :math:`x_e = [\\dot x_m, x_m, \\dot x_l, x_l, f_{ext}(, \\dot f_{ext})(, a_g)]`,
        :math:`y = [x_m^{enc}, \\Delta a \\text{ or } a_l]` for the paper's sensors.

    Raises
    ------
    ValueError
        For an unknown option, and for the unobservable combinations
        ``accelerometer="delta", gravity="state"`` (:math:`\\Delta a` removes gravity; with
        the support accelerometer :math:`a_g = a_r` is measured: use ``gravity="input"``) and
        ``accelerometer="load", gravity="state", force_order=1`` (a constant :math:`a_g` and
        the force ramp cannot be told apart).
    """
    _check_variant(force_order, accelerometer, gravity, allow_unobservable)
    acc_m, acc_l = accelerations()
    xdot, state_syms, state, inputs_syms, inputs, noise_syms = _dynamics(
        acc_m, acc_l, force_order, gravity)
    names = PAPER_SENSORS.names if sensors is None else _ordered(sensors)
    y, outputs, noises = sensor_outputs(acc_l, accelerometer, gravity, names)

    return AugmentedModel(
        A_e=_coefficients(xdot, state_syms),
        B_e=_coefficients(xdot, inputs_syms),
        B_w=_coefficients(xdot, noise_syms),
        C_e=_coefficients(y, state_syms),
        D_e=_coefficients(y, inputs_syms),
        state=tuple(state),
        inputs=tuple(inputs),
        outputs=tuple(outputs),
        process_noise=tuple(str(n) for n in noise_syms),
        measurement_noise=tuple(noises),
        force_order=force_order,
        accelerometer=accelerometer,
        gravity=gravity,
        sensors=names,
    )


def _check_variant(force_order: int, accelerometer: str, gravity: str,
                   allow_unobservable: bool) -> None:
    """Refuse an unknown option and (unless ``allow_unobservable``) the two unobservable
    combinations of :func:`augmented_model`."""
    if force_order not in (0, 1):
        raise ValueError(f"force_order must be 0 or 1, got {force_order!r}")
    if accelerometer not in ("delta", "load"):
        raise ValueError(f"accelerometer must be 'delta' or 'load', got {accelerometer!r}")
    if gravity not in ("input", "state", "none"):
        raise ValueError(f"gravity must be 'input', 'state' or 'none', got {gravity!r}")

    if gravity == "state" and not allow_unobservable:
        if accelerometer == "delta":
            raise ValueError(
                "gravity='state' with accelerometer='delta' is not observable: the support "
                "accelerometer measures a_g, so pass it as an input (gravity='input')"
            )
        if force_order == 1:
            raise ValueError(
                "gravity='state' with force_order=1 is not observable (a_g and the force "
                "ramp cannot be told apart): use gravity='input' or force_order=0"
            )


def _dynamics(acc_m: sp.Expr, acc_l: sp.Expr, force_order: int, gravity: str
              ) -> tuple[list[sp.Expr], list[sp.Symbol], list[str], list[sp.Symbol], list[str],
                         list[sp.Symbol]]:
    """The augmented dynamics of :func:`augmented_model`: (the derivatives of the state,
    the state's symbols and names, the inputs' symbols and names, the process noises)."""
    state_syms: list[sp.Symbol] = [xm_d, xm, xl_d, xl, f_ext]
    state = [*STATE_NAMES, "f_ext"]
    xdot: list[sp.Expr] = [acc_m, xm_d, acc_l, xl_d]
    w_p, w_g, w_ext = sp.symbols("w_p w_g w_ext", real=True)
    # Process noise: w_p enters like the motor force, w_g like gravity (8).
    noise_in = {f_m: f_m + w_p, a_g: a_g + w_g}
    xdot = [e.subs(noise_in, simultaneous=True) for e in xdot]
    if force_order == 0:
        xdot.append(w_ext)
    else:
        state_syms.append(f_ext_d)
        state.append("fdot_ext")
        xdot += [f_ext_d, w_ext]
    inputs_syms: list[sp.Symbol] = [f_m]
    inputs = ["f_m"]
    if gravity == "input":
        inputs_syms.append(a_g)
        inputs.append("a_g")
    elif gravity == "state":
        state_syms.append(a_g)
        state.append("a_g")
        xdot.append(w_g)
    if gravity == "none":
        xdot = [e.subs({a_g: 0, w_g: 0}) for e in xdot]
        noise_syms = [w_p, w_ext]
    elif gravity == "state":
        # The random walk of a_g replaces the gravity-input noise entering the dynamics.
        xdot = [e.subs(w_g, 0) for e in xdot[:-1]] + [w_g]
        noise_syms = [w_p, w_g, w_ext]
    else:
        noise_syms = [w_p, w_g, w_ext]
    return xdot, state_syms, state, inputs_syms, inputs, noise_syms


def _ordered(sensors: Iterable[str]) -> tuple[str, ...]:
    """Sensor names in the order of :data:`~sea_codegen.sensors.SENSOR_NAMES` (each known:
    :class:`~sea_codegen.errors.EstimatorError` otherwise)."""
    names = {sensor_named(n).name for n in sensors}
    return tuple(n for n in SENSOR_NAMES if n in names)


@cache
def spring_force() -> sp.Expr:
    """The spring force :math:`f_s` [N] of (1) in the plant state, solved from the
    equations of motion (:math:`k(x_m - x_l)`): what a spring torque sensor reads."""
    sol = sp.solve(equations_of_motion(), [xm_dd, xl_dd, f_s], dict=True)[0]
    return sp.expand(sol[f_s])


def sensor_outputs(acc_l: sp.Expr, accelerometer: str, gravity: str,
                   sensors: tuple[str, ...]) -> tuple[list[sp.Expr], list[str], list[str]]:
    """What each sensor of ``sensors`` reads (noise-free), its ``y`` name and its noise's
    name: the motor encoder :math:`x_m`; the load accelerometer :math:`\\Delta a` (5) or
    :math:`a_l = \\ddot x_l + a_g` (4) with ``acc_l`` the load acceleration of (1); the
    load encoder :math:`x_l`; the spring torque sensor :math:`f_s` (:func:`spring_force`);
    the load gyroscope :math:`\\dot x_l` (a rotary joint's :math:`\\dot\\theta_l`)."""
    load_acc = acc_l if accelerometer == "delta" else acc_l + a_g
    if gravity == "none":
        load_acc = load_acc.subs(a_g, 0)
    reads = {"motor_encoder": xm, "load_accel": sp.expand(load_acc), "load_encoder": xl,
             "spring_torque": spring_force(), "load_gyro": xl_d}
    y, outputs, noises = [], [], []
    for name in sensors:
        s = sensor_named(name)
        y.append(reads[name])
        delta = name == "load_accel" and accelerometer == "delta"
        outputs.append("delta_a" if delta else s.output)
        noises.append("v_delta" if delta else s.noise)
    return y, outputs, noises


def tangential_acceleration() -> sp.Expr:
    r"""What a MEMS accelerometer on a rotary joint's link reads along its tangential axis
    [m/s²] (noise-free; :class:`~sea_codegen.sensors.AccelMount`): the specific force
    :math:`\ddot{\vec p} - \vec g` at :math:`\vec p = r_a (\cos\theta, \sin\theta)`,
    :math:`\theta = \theta_l - \theta_g` measured from the link horizontal, gravity
    :math:`\vec g = (0, -g_a)`, projected on the tangent :math:`(-\sin\theta,
    \cos\theta)`: :math:`r_a\ddot\theta_l + g_a\cos(\theta_l - \theta_g)` (``x_l``
    the link angle, ``xddot_l`` its acceleration)."""
    return _link_specific_force()[0]


def radial_acceleration() -> sp.Expr:
    r"""The same accelerometer's radial axis (outwards along the link) [m/s²]:
    :math:`-r_a\dot\theta_l^2 + g_a\sin(\theta_l - \theta_g)` -- the centripetal term
    and gravity's radial part, which the step's model has not (an error when a misaligned
    sensor mixes it into :func:`tangential_acceleration`)."""
    return _link_specific_force()[1]


@cache
def _link_specific_force() -> tuple[sp.Expr, sp.Expr]:
    """(tangential, radial) specific force of a point of the link at the radius ``r_a``,
    derived from its position: :func:`tangential_acceleration`."""
    t = sp.Symbol("t", real=True)
    th = sp.Function("theta")(t)
    angle = th - theta_g
    pos = sp.Matrix([r_a * sp.cos(angle), r_a * sp.sin(angle)])
    force = pos.diff(t, 2) - sp.Matrix([0, -g_a])
    tangent = sp.Matrix([-sp.sin(angle), sp.cos(angle)])
    radial = sp.Matrix([sp.cos(angle), sp.sin(angle)])
    subs = {th.diff(t, 2): xl_dd, th.diff(t): xl_d, th: xl}
    return tuple(sp.simplify(sp.expand((force.T * d)[0]).subs(subs)) for d in (tangent, radial))


def tangential_row(force_order: ForceOrder = 0) -> tuple[sp.Matrix, sp.Matrix, sp.Expr]:
    r"""The mounted accelerometer's row of the augmented model (load accelerometer (4), no
    gravity input): :func:`tangential_acceleration` with :math:`\ddot x_l` of (1),
    linearised in :math:`x_l` about :math:`\theta_0`: ``(C, D, c0)`` with the reading
    :math:`\approx C x_e + D u_e + c_0`. With ``g_a = 0`` it is :math:`r_a` times the load
    accelerometer's row (the gravity term compensated by the caller)."""
    am = augmented_model(force_order, "load", "none", sensors=("load_accel",))
    syms = {"xdot_m": xm_d, "x_m": xm, "xdot_l": xl_d, "x_l": xl, "f_ext": f_ext,
            "fdot_ext": f_ext_d}
    state = [syms[n] for n in am.state]
    inputs = [f_m]
    acc = (am.C_e * sp.Matrix(state) + am.D_e * sp.Matrix(inputs))[0]
    exact = tangential_acceleration().subs(xl_dd, acc)
    gravity = exact - r_a * acc  # g cos(x_l - theta_g): the one term in x_l not linear
    linear = r_a * acc + gravity.subs(xl, theta_0) + gravity.diff(xl).subs(xl, theta_0) * (
        xl - theta_0)
    C = _coefficients([linear], state)
    D = _coefficients([linear], inputs)
    c0 = sp.expand(linear - (C * sp.Matrix(state) + D * sp.Matrix(inputs))[0])
    return C, D, c0


def unobservable_directions(sensors: Iterable[str], force_order: ForceOrder = 0
                            ) -> list[sp.Matrix]:
    """A basis of the states the ``sensors`` cannot see (the null space of the
    observability matrix :math:`[C; CA; \\dots; CA^{n-1}]` of the augmented model with
    the load accelerometer (4) and no gravity), generic in the parameters; empty when the
    state is observable. For example the load accelerometer alone misses a common shift of
    :math:`x_m` and :math:`x_l` (``[0, 1, 0, 1, 0]``)."""
    am = augmented_model(force_order, "load", "none", sensors=sensors)
    blocks, power = [], sp.eye(am.A_e.shape[0])
    for _ in range(am.A_e.shape[0]):
        blocks.append(am.C_e * power)
        power = power * am.A_e
    return [sp.simplify(v) for v in nullspace(sp.Matrix.vstack(*blocks))]


def unobservable_sets(names: tuple[str, ...] = SENSOR_NAMES, force_order: ForceOrder = 0
                      ) -> dict[tuple[str, ...], list[sp.Matrix]]:
    """:func:`unobservable_directions` of every non-empty subset of ``names`` (in the
    order of :func:`itertools.combinations`; the same bases), the work shared: the model
    with every sensor is built once and its observability matrix :math:`C_i A^j` put in
    one field of rational functions once; a subset's matrix is its sensors' rows of it.
    A subset that holds an observable one is observable (its observability matrix holds
    the other's rows): its basis is empty without a reduction."""
    every = augmented_model(force_order, "load", "none", sensors=names)
    n, rows = every.A_e.shape[0], every.C_e.shape[0]
    if rows != len(names):
        raise ValueError(f"one row per sensor expected, got {rows} for {names}")
    blocks, power = [], sp.eye(n)
    for _ in range(n):
        blocks.append(every.C_e * power)
        power = power * every.A_e
    field = DomainMatrix.from_Matrix(sp.Matrix.vstack(*blocks)).to_field()
    out: dict[tuple[str, ...], list[sp.Matrix]] = {}
    observable: list[set[str]] = []
    for r in range(1, len(names) + 1):
        for subset in itertools.combinations(range(len(names)), r):
            key = tuple(names[i] for i in subset)
            if any(seen <= set(key) for seen in observable):
                out[key] = []
                continue
            picked = [j * rows + i for j in range(n) for i in subset]  # C_S A^j, j-major
            basis = _nullspace_of(field.extract(picked, list(range(n))))
            out[key] = [sp.simplify(v) for v in basis]
            if not basis:
                observable.append(set(key))
    return out


def nullspace(mat: sp.Matrix) -> list[sp.Matrix]:
    """The null space of ``mat`` as :meth:`sympy.Matrix.nullspace` gives it (one vector per
    free column of the reduced row echelon form, in column order, 1 at its free column and
    0 at the others), the reduction done exactly in the field of rational functions of the
    entries' symbols (:class:`~sympy.polys.matrices.DomainMatrix`): a zero is a zero of
    the field, not what ``simplify`` makes of it, and a 5-column observability matrix of
    the model takes milliseconds instead of up to 2 s (``make derive`` asks for 31)."""
    return _nullspace_of(DomainMatrix.from_Matrix(mat).to_field())


def _nullspace_of(mat: DomainMatrix) -> list[sp.Matrix]:
    """:func:`nullspace` of a matrix already in a field."""
    reduced, pivots = mat.rref()
    rows = reduced.to_Matrix()
    basis = []
    for free in (j for j in range(mat.shape[1]) if j not in pivots):
        v = sp.zeros(mat.shape[1], 1)
        v[free] = 1
        for i, p in enumerate(pivots):
            v[p] = -rows[i, free] / rows[i, p]
        basis.append(v)
    return basis


def param_subs(values: dict[str, float]) -> dict[sp.Symbol, float]:
    """Map ``{"M_m": .., ...}`` (as :meth:`SeaParams.as_dict`) onto the model symbols."""
    return {sym: values[sym.name] for sym in PARAM_SYMBOLS}
