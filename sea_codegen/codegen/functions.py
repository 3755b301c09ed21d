"""The 1 kHz Kalman-filter + SEFF step, defined in SymPy and converted to CasADi functions.

The step uses the *current-estimate* form of the steady-state Kalman filter (see
:class:`sea_codegen.numeric.estimator.KalmanGain`): the control of tick k uses the measurement of
tick k, one sample less delay than the predictor form. Per tick:

1. measurement update :math:`\\hat x_k = \\hat x_k^- + M(y_k - C\\hat x_k^-)`;
2. control :math:`u_k = -K\\hat x_k + K_r r_k` (``r`` the position reference and its
   derivatives, :mod:`sea_codegen.derive.tracking`; the reference term is added to today's
   :math:`-K\\hat x_k`, so a zero reference leaves every output as it was), limited to
   :math:`\\pm u_{max}`;
3. time update :math:`\\hat x_{k+1}^- = A_d\\hat x_k + B_d u_k^{applied}`, so the estimator is
   fed the force actually applied.

All three are one CasADi function ``<name>_tick``; :func:`sea_codegen.codegen.emit.step_fields`
writes its SX graph as straight-line C into the API's step function (one function per
interrupt, the estimate stays in registers, the state is read once and written once). The
tick also outputs the innovation :math:`y_k - C\\hat x_k^-`, which the wrapper gates
(:mod:`sea_codegen.numeric.gate`). :func:`build_supervision_functions` gives the two
pieces of the time update the wrapper uses apart (issue 30): the time update alone,
:math:`A_d x^- + B_d u` (a rejected tick, ``<name>_predict``), and the correction
:math:`x^- + B_d\\Delta u` (``<name>_applied`` and the slew limit: the time update is
linear in :math:`u`).

``gains`` evaluates the SEFF gain formulas derived in :mod:`sea_codegen.derive.seff` and
the reference gains of :mod:`sea_codegen.derive.tracking` (model parameters baked in) so that
:math:`k_{des}, P, D` (and :math:`b_{des}`) can change at run time. Model parameters,
:math:`A_d, B_d, C, M` are baked in as constants.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import sympy as sp

from sea_codegen import model as m
from sea_codegen.codegen.sx import matrix_to_sx, sx_symbols
from sea_codegen.derive import seff, tracking
from sea_codegen.derive.bic import bic_gain_expressions
from sea_codegen.numeric.gate import bic_bound_expressions
from sea_codegen.numeric.steps import BicDesign, StepDesign


def _const(a: np.ndarray) -> sp.Matrix:
    """NumPy array → SymPy matrix of exact binary floats (53-bit sp.Float)."""
    return sp.Matrix(a.shape[0], a.shape[1], [sp.Float(float(v), 17) for v in a.ravel()])


def step_expressions(design: StepDesign) -> dict[str, sp.Matrix]:
    """The step as SymPy expressions, in stages.

    Inputs: ``x_pred`` (symbols ``xp*``), ``y`` (``y0, ..``: the N_Y readings of the
    design's sensors, ``design.outputs``), ``K`` (``K*``: the N
    feedback gains, then the N_REF reference gains), ``u_max``, ``ref`` (``ref*``: the
    reference ``design.reference``). Each stage is written in the symbols of the previous
    one (``r*`` innovation, ``xh*`` estimate, ``u``), so that SymPy does not distribute the
    constant matrices over the sums (which would turn :math:`A_d(x + M(y - Cx))` into a
    dense product of about 1.5 times the multiplications); :func:`build_functions` chains
    the stages in CasADi. The feedback term ``u_fb`` is today's :math:`-K\\hat x`; the
    reference term ``u_ref`` is added to it.
    """
    n, n_ref, n_y = design.n, design.n_ref, design.n_y
    x_pred = sp.Matrix(sp.symbols(f"xp0:{n}", real=True))
    y = sp.Matrix(sp.symbols(f"y0:{n_y}", real=True))
    K_all = sp.symbols(f"K0:{n + n_ref}", real=True)
    K = sp.Matrix([K_all[:n]])
    K_r = sp.Matrix([K_all[n:]])
    ref = sp.Matrix(sp.symbols(f"ref0:{n_ref}", real=True))
    u_max = sp.Symbol("u_max", positive=True)
    r = sp.Matrix(sp.symbols(f"r0:{n_y}", real=True))
    x_hat = sp.Matrix(sp.symbols(f"xh0:{n}", real=True))
    u = sp.Symbol("u", real=True)
    u_fb, u_ref = sp.symbols("u_fb u_ref", real=True)
    return {
        "x_pred": x_pred, "y": y, "K": sp.Matrix([K_all]), "u_max": sp.Matrix([u_max]),
        "ref": ref,
        # stage 1: innovation r = y - C x_pred
        "r_sym": r, "r": y - _const(design.C) * x_pred,
        # stage 2: measurement update (current estimate)
        "x_hat_sym": x_hat, "x_post": x_pred + _const(design.M) * r,
        # stage 3: control, and its limited value (the raw one is an output too: the limit
        # would turn a NaN or an infinity into +-u_max, so the wrapper tests the raw one)
        "u_fb_sym": sp.Matrix([u_fb]), "u_fb": -(K * x_hat),
        "u_ref_sym": sp.Matrix([u_ref]), "u_ref": K_r * ref,
        "u_raw_sym": sp.Matrix([sp.Symbol("u_raw", real=True)]),
        "u_raw": sp.Matrix([sp.Add(u_fb, u_ref, evaluate=False)]),
        "u_sym": sp.Matrix([u]),
        "u": sp.Matrix([sp.Max(-u_max, sp.Min(sp.Symbol("u_raw", real=True), u_max),
                               evaluate=False)]),
        # stage 4: time update with the applied force
        "x_next": _const(design.A_d) * x_hat + _const(design.B_d) * sp.Matrix([u]),
    }


def delayed_step_expressions(design: StepDesign) -> dict[str, sp.Matrix]:
    """:func:`step_expressions` of a delay-aware step (``design.split``; the paper's step
    has none): one more input, ``u_prev`` (the force of the tick before, acting for the
    part of the sample before the delay), and one more stage between the measurement
    update and the control, the prediction ``x_tau`` (symbols ``xt*``) of the state at
    the instant this tick's force acts,
    :math:`x_\\tau = A_\\tau\\hat x + \\Gamma_\\tau u_{prev}`, from which the force is
    computed; the time update is :math:`A_d\\hat x + B_{old}u_{prev} + B_{new}u` (a
    whole-tick delay: :math:`x_\\tau` itself, which the force does not reach)."""
    split = design.split
    if split is None:
        raise ValueError(f"{design.name}: the step has no delay")
    e = step_expressions(design)
    u_prev = sp.Symbol("u_prev", real=True)
    x_tau = sp.Matrix(sp.symbols(f"xt0:{design.n}", real=True))
    K = sp.Matrix([list(e["K"])[:design.n]])
    u = e["u_sym"]
    e["u_prev"] = sp.Matrix([u_prev])
    e["x_tau_sym"] = x_tau
    e["x_tau"] = (_const(split.A_tau) * e["x_hat_sym"]
                  + _const(split.G_tau[:, :1]) * sp.Matrix([u_prev]))
    e["u_fb"] = -(K * x_tau)
    e["x_next"] = (x_tau if design.full_tick else
                   _const(design.A_d) * e["x_hat_sym"]
                   + _const(design.B_old) * sp.Matrix([u_prev]) + _const(design.B_new) * u)
    return e


def gain_expressions(design: StepDesign) -> tuple[list[sp.Symbol], sp.Matrix]:
    """The derived gain formulas with the model parameters substituted: the row of the N
    feedback gains (:mod:`sea_codegen.derive.seff`) then the N_REF reference gains
    (:func:`sea_codegen.derive.tracking.seff_feedforward`)."""
    voigt = design.law.voigt
    der = seff.derive_voigt() if voigt else seff.derive_spring()
    subs = {k: sp.Float(v, 17) for k, v in m.param_subs(design.params.as_dict()).items()}
    args = [m.k_des, m.P, m.D] + ([m.b_des] if voigt else [])
    gains = sp.Matrix(der.gains).subs(subs)
    K_r = sp.Matrix(tracking.seff_feedforward(voigt).K_r).subs(subs)
    return args, gains.row_join(K_r)


def build_functions(design: StepDesign, prefix: str | None = None) -> list[ca.Function]:
    """CasADi functions ``<prefix>_tick`` and ``<prefix>_gains_eval``.

    ``prefix`` defaults to ``design.name``.
    """
    prefix = design.name if prefix is None else prefix
    delayed = design.split is not None
    e = delayed_step_expressions(design) if delayed else step_expressions(design)
    extra = [*e["u_prev"]] if delayed else []
    syms = [*e["x_pred"], *e["y"], *e["K"], *e["u_max"], *e["ref"], *extra]
    sx: dict[sp.Symbol, ca.SX] = sx_symbols(syms)

    def vec(mat: sp.Matrix) -> ca.SX:
        return ca.vertcat(*[sx[s] for s in mat])

    # chain the stages: each intermediate symbol stands for the SX of its stage
    stages = (("r", "r_sym"), ("x_post", "x_hat_sym"),
              *((("x_tau", "x_tau_sym"),) if delayed else ()), ("u_fb", "u_fb_sym"),
              ("u_ref", "u_ref_sym"), ("u_raw", "u_raw_sym"), ("u", "u_sym"))
    for stage, sym in stages:
        value = matrix_to_sx(e[stage], sx)
        for i, s in enumerate(e[sym]):
            sx[s] = value[i]
    ins = [vec(e["x_pred"]), vec(e["y"]), vec(e["K"].T), vec(e["u_max"]), vec(e["ref"])]
    names = ["x_pred", "y", "K", "u_max", "r"]
    tick = ca.Function(
        f"{prefix}_tick", ins + ([vec(e["u_prev"])] if delayed else []),
        [vec(e["x_hat_sym"]), vec(e["u_raw_sym"]), vec(e["u_sym"]),
         matrix_to_sx(e["x_next"], sx), vec(e["r_sym"])],
        names + (["u_prev"] if delayed else []),
        ["x_post", "u_raw", "u", "x_pred_next", "innovation"],
    )
    args, gains = gain_expressions(design)
    return [tick, *_gain_functions(prefix, args, gains[:, :design.n], gains[:, design.n:])]


def build_supervision_functions(design: StepDesign, prefix: str | None = None
                                ) -> list[ca.Function]:
    """CasADi functions ``<prefix>_time_update`` (x_pred, u) → :math:`A_d x^- + B_d u`,
    the tick's stage 4 with :math:`x^-` for :math:`\\hat x` (the time update without a
    measurement), and ``<prefix>_correct`` (x_pred, du) → :math:`x^- + B_d\\,du` (the
    change of the time update when the applied force differs by ``du`` from the one it
    was made with), from the same expressions as the tick."""
    prefix = design.name if prefix is None else prefix
    e = step_expressions(design)
    du = sp.Symbol("du", real=True)
    if design.split is None:
        x_next = e["x_next"].subs(dict(zip(e["x_hat_sym"], e["x_pred"], strict=True)))
        correct = e["x_pred"] + _const(design.B_d) * sp.Matrix([du])
        sx = sx_symbols([*e["x_pred"], *e["u_sym"], du])
        extra, names = [], ["x_pred", "u"]
    else:  # with the force of the tick before: A_d x + B_old u_prev + B_new u
        u_prev = sp.Symbol("u_prev", real=True)
        x_next = _const(design.A_d) * e["x_pred"] + _const(design.B_old) * sp.Matrix([u_prev])
        if not design.full_tick:
            x_next += _const(design.B_new) * e["u_sym"]
        correct = e["x_pred"] + _const(design.B_new) * sp.Matrix([du])
        sx = sx_symbols([*e["x_pred"], *e["u_sym"], du, u_prev])
        extra, names = [sx[u_prev]], ["x_pred", "u", "u_prev"]
    x_in = ca.vertcat(*[sx[s] for s in e["x_pred"]])
    return [ca.Function(f"{prefix}_time_update", [x_in, sx[e["u_sym"][0]], *extra],
                        [matrix_to_sx(x_next, sx)], names, ["x_pred_next"]),
            ca.Function(f"{prefix}_correct", [x_in, sx[du]], [matrix_to_sx(correct, sx)],
                        ["x_pred", "du"], ["x_pred_next"])]


def _gain_functions(prefix: str, args: list[sp.Symbol], gains: sp.Matrix,
                    ref_gains: sp.Matrix) -> list[ca.Function]:
    """``<prefix>_gains_eval`` (tuning → the feedback gains, the function of before the
    reference, unchanged) and ``<prefix>_ref_gains_eval`` (tuning → the reference gains):
    two functions, so that the compiler cannot share (and fuse differently) the
    subexpressions the two have in common; the wrapper calls both."""
    gsx = sx_symbols(args)
    tuning = ca.vertcat(*[gsx[a] for a in args])
    return [ca.Function(f"{prefix}_gains_eval", [tuning], [matrix_to_sx(gains.T, gsx)],
                        ["tuning"], ["K"]),
            ca.Function(f"{prefix}_ref_gains_eval", [tuning],
                        [matrix_to_sx(ref_gains.T, gsx)], ["tuning"], ["K_r"])]


# =======================================================================================
# BIC / BIC-AF
# =======================================================================================


def build_bic_functions(design: BicDesign, prefix: str | None = None) -> list[ca.Function]:
    """CasADi functions ``<prefix>_update`` (z, y, K_b) → (z⁺, u), the step of before the
    reference, unchanged; ``<prefix>_ref_update`` (z_r, r, K_r) → (z_r⁺, u_ref), the
    reference's filters (the load encoder's,
    :attr:`~sea_codegen.numeric.steps.BicDesign.reference_chain`) and its term
    ``u_ref = K_r ρ`` on :data:`~sea_codegen.derive.tracking.BIC_REFERENCE_SIGNALS`, which
    the wrapper adds (``u - (0 - u_ref)``, exactly ``u`` for a zero reference); and the
    gain functions (:func:`_gain_functions`): the 6 gains K_b, the 6 reference gains."""
    prefix = design.name if prefix is None else prefix
    n = design.n
    z = sp.Matrix(sp.symbols(f"z0:{n}", real=True))
    y = sp.Matrix(sp.symbols("y0:2", real=True))
    Kb = sp.Matrix([sp.symbols("Kb0:6", real=True)])
    sigma = _const(design.C_sig) * z + _const(design.D_sig) * y
    u = -(Kb * sigma)
    z_next = _const(design.A_z) * z + _const(design.B_z) * y
    sx = sx_symbols([*z, *y, *Kb])
    update = ca.Function(
        f"{prefix}_update",
        [ca.vertcat(*[sx[s] for s in z]), ca.vertcat(*[sx[s] for s in y]),
         ca.vertcat(*[sx[s] for s in Kb])],
        [matrix_to_sx(z_next, sx), matrix_to_sx(u, sx)],
        ["z", "y", "K"], ["z_next", "u"],
    )
    A_r, B_r, C_r, D_r, _ = design.reference_chain
    z_r = sp.Matrix(sp.symbols("zr0:3", real=True))
    ref = sp.Matrix(sp.symbols("ref0:3", real=True))
    K_r = sp.Matrix([sp.symbols("Kr0:6", real=True)])
    rho = sp.Matrix([ref[0], *(_const(C_r) * z_r + _const(D_r[:, None]) * ref[0]), ref[1],
                     ref[2]])
    rsx = sx_symbols([*z_r, *ref, *K_r])

    def vec(syms: sp.Matrix) -> ca.SX:
        return ca.vertcat(*[rsx[s] for s in syms])

    ref_update = ca.Function(
        f"{prefix}_ref_update", [vec(z_r), vec(ref), vec(K_r)],
        [matrix_to_sx(_const(A_r) * z_r + _const(B_r[:, None]) * ref[0], rsx),
         matrix_to_sx(K_r * rho, rsx)],
        ["z_r", "r", "K_r"], ["z_r_next", "u_ref"],
    )
    args, gains = bic_gain_expressions()
    _, ref_gains = tracking.bic_reference_gain_expressions()
    subs = {k_: sp.Float(v, 17) for k_, v in m.param_subs(design.params.as_dict()).items()}
    return [update, ref_update, *_gain_functions(prefix, args, gains.subs(subs),
                                                 ref_gains.subs(subs))]


def build_bic_supervision_functions(design: BicDesign, prefix: str | None = None
                                    ) -> list[ca.Function]:
    """CasADi functions ``<prefix>_filters`` (z, y) → :math:`A_z z + B_z y` (the update of
    the derivative filters alone: ``<prefix>_predict``, with the readings extrapolated)
    and ``<prefix>_bound`` (the history, :data:`~sea_codegen.numeric.gate.BIC_HISTORY`)
    → the full bound of the reading check on each encoder's second difference
    (:func:`~sea_codegen.numeric.gate.bic_bound_expressions`) [m]."""
    prefix = design.name if prefix is None else prefix
    z = sp.Matrix(sp.symbols(f"z0:{design.n}", real=True))
    y = sp.Matrix(sp.symbols("y0:2", real=True))
    p = design.params
    hist, bounds = bic_bound_expressions(design.gate, p.k, p.B_m, p.B_l, design.Ts)
    sx = sx_symbols([*z, *y, *hist])
    filters = ca.Function(
        f"{prefix}_filters", [ca.vertcat(*[sx[s] for s in z]), ca.vertcat(*[sx[s] for s in y])],
        [matrix_to_sx(_const(design.A_z) * z + _const(design.B_z) * y, sx)], ["z", "y"],
        ["z_next"])
    bound = ca.Function(f"{prefix}_bound", [ca.vertcat(*[sx[s] for s in hist])],
                        [matrix_to_sx(sp.Matrix(bounds), sx)], ["history"], ["bound"])
    return [filters, bound]
