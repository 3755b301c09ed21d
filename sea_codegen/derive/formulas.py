"""The derived formulas the numeric layers evaluate, as generated, committed Python modules.

The numeric layers (the plant, the Kalman filter's model, the gains, the tuner's target,
the simulation) evaluate expressions that SymPy derives: the model matrices of (2) and (8),
the SEFF gains (15)/(17) and their reference gains, the BIC / BIC-AF run-time law, the
target impedance. Deriving them costs SymPy seconds, and importing SymPy alone a third of
a second: every process that simulated or tuned paid both at start. :func:`module_source`
prints each derived expression once, with the printer of ``sympy.lambdify(...,
modules="numpy")``, into the modules of :data:`MODULES` (committed like the C of
``generated/``):

* ``sea_codegen/gen/model_formulas.py`` -- the plant (2), the augmented models (8) and their
  variants, the load's acceleration from (1) (:mod:`sea_codegen.model`);
* ``sea_codegen/gen/seff_formulas.py`` -- the SEFF gains (15) and (17)
  (:mod:`sea_codegen.derive.seff`);
* ``sea_codegen/gen/law_formulas.py`` -- the SEFF reference gains and reference motion
  (:mod:`sea_codegen.derive.tracking`), the BIC / BIC-AF gains and reference gains
  (:mod:`sea_codegen.derive.bic`), the target impedance, and the names of states, signals
  and tunings.

No formula is typed by hand: each returned expression is the abstract syntax tree of the
lambdified function's (the same arithmetic in the same order, hence the same bits), and
``tests/test_formulas.py`` regenerates the modules and compares them byte for byte
(``pytest --update-golden`` or ``make derive`` rewrites them), checks the bits against
``sympy.lambdify`` and the values against SymPy's own substitution.

Run ``python -m sea_codegen.derive.formulas [PACKAGE_DIR]`` to (re)write them, or
``sea-codegen derive --formulas PACKAGE_DIR`` (what ``make derive`` runs), which reuses
that run's derivation.
"""

from __future__ import annotations

import ast
import inspect
import itertools
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import sympy as sp

from sea_codegen import model as m
from sea_codegen.derive import bic, seff, tracking
from sea_codegen.sensors import SENSOR_NAMES

PACKAGE = Path(__file__).resolve().parent.parent
"""The ``sea_codegen`` source folder the modules are written into by default."""
GENERATED = PACKAGE / "gen" / "seff_formulas.py"
"""The committed SEFF gain module (15)/(17)."""
FUNCTIONS: tuple[tuple[str, bool], ...] = (("spring_gains", False), ("voigt_gains", True))
"""(name, voigt) of the SEFF gain functions: the pure-spring gains (15), the Voigt (17)."""


@dataclass(frozen=True)
class Formula:
    """One generated function: ``name(*args) -> exprs`` (nested lists / tuples)."""

    name: str
    args: Callable[[], list[sp.Symbol]]
    exprs: Callable[[], Any]
    doc: str
    returns: str = "list[float]"
    arg_type: str = "float"
    printer: str = "math"
    """The lambdify module whose printer prints it: ``"math"`` (``1/x``), or ``"numpy"``
    (``x**(-1.0)``; the SEFF gains, generated so before)."""


@dataclass(frozen=True)
class Constant:
    """One generated constant ``name: annotation = repr(value())``."""

    name: str
    annotation: str
    value: Callable[[], object]
    doc: str


@dataclass(frozen=True)
class Module:
    """One generated module: its path in the package, banner, docstring and items."""

    path: str
    banner: tuple[str, ...]
    doc: str
    items: tuple[Formula | Constant, ...]

    @property
    def formulas(self) -> tuple[Formula, ...]:
        """Its functions."""
        return tuple(i for i in self.items if isinstance(i, Formula))


def formula_args(voigt: bool) -> list[sp.Symbol]:
    """Arguments of the SEFF gain formulas: ``M_m, B_m, M_l, B_l, k, k_des, P, D[, b_des]``."""
    return [*m.PARAM_SYMBOLS, m.k_des, m.P, m.D, *([m.b_des] if voigt else [])]


def _params() -> list[sp.Symbol]:
    return list(m.PARAM_SYMBOLS)


def _matrix(mat: sp.MatrixBase) -> list[list[sp.Expr]]:
    return [list(row) for row in mat.tolist()]


def _plant() -> tuple[list[list[sp.Expr]], ...]:
    pm = m.plant_model()
    return tuple(_matrix(getattr(pm, n)) for n in ("A", "B", "B_f", "B_g", "C", "D_f", "D_g"))


VARIANTS: tuple[tuple[int, str, str], ...] = tuple(
    v for v in itertools.product((0, 1), ("delta", "load"), ("input", "state", "none"))
    if not (v[2] == "state" and (v[1] == "delta" or v[0] == 1)))
"""(force_order, accelerometer, gravity) of the observable augmented models (8)."""


def augmented_name(variant: tuple[int, str, str]) -> str:
    """Name of the generated function of one augmented model."""
    return "augmented_{}_{}_{}".format(*variant)


def _augmented(variant: tuple[int, str, str]) -> tuple[list[list[sp.Expr]], ...]:
    am = m.augmented_model(*variant)  # type: ignore[arg-type]
    return tuple(_matrix(getattr(am, n)) for n in ("A_e", "B_e", "B_w", "C_e", "D_e"))


def _augmented_names() -> dict[tuple[int, str, str], tuple[tuple[str, ...], ...]]:
    out: dict[tuple[int, str, str], tuple[tuple[str, ...], ...]] = {}
    for v in VARIANTS:
        am = m.augmented_model(*v)  # type: ignore[arg-type]
        out[v] = (am.state, am.inputs, am.outputs, am.process_noise, am.measurement_noise)
    return out


def measurement_name(variant: tuple[int, str, str]) -> str:
    """Name of the generated function of the rows of every sensor of one augmented
    model."""
    return "measurement_{}_{}_{}".format(*variant)


def _measurement(variant: tuple[int, str, str]) -> tuple[list[list[sp.Expr]], ...]:
    am = m.augmented_model(*variant, sensors=SENSOR_NAMES)  # type: ignore[arg-type]
    return tuple(_matrix(getattr(am, n)) for n in ("C_e", "D_e"))


def _measurement_names() -> dict[tuple[int, str, str], tuple[tuple[str, ...], ...]]:
    out: dict[tuple[int, str, str], tuple[tuple[str, ...], ...]] = {}
    for v in VARIANTS:
        am = m.augmented_model(*v, sensors=SENSOR_NAMES)  # type: ignore[arg-type]
        out[v] = (am.sensors, am.outputs, am.measurement_noise)
    return out


def _unobservable() -> dict[tuple[str, ...], tuple[tuple[str, ...], ...]]:
    """Every set of sensors that cannot see the whole state (force model (7), the load
    accelerometer, no gravity) -> a basis of what it misses, printed per state."""
    return {names: tuple(tuple(str(e) for e in v) for v in basis)
            for names, basis in m.unobservable_sets(SENSOR_NAMES).items() if basis}


TANGENTIAL_ORDERS: tuple[int, ...] = (0, 1)
"""The force orders of the mounted accelerometer's generated rows (the step's variants: the
load accelerometer (4), no gravity input)."""


def tangential_name(force_order: int) -> str:
    """Name of the generated row of a mounted accelerometer (:func:`sea_codegen.model.
    tangential_row`)."""
    return f"tangential_{force_order}_load_none"


def _tangential_args() -> list[sp.Symbol]:
    return [*m.PARAM_SYMBOLS, m.r_a, m.g_a, m.theta_g, m.theta_0]


def _tangential(force_order: int) -> tuple[Any, ...]:
    C, D, c0 = m.tangential_row(force_order)  # type: ignore[arg-type]
    return _matrix(C), _matrix(D), c0


def _acceleration_args() -> list[sp.Symbol]:
    return [*m.PARAM_SYMBOLS, m.xm_d, m.xm, m.xl_d, m.xl, m.f_ext]


def _seff_gains(voigt: bool) -> list[sp.Expr]:
    return list((seff.derive_voigt() if voigt else seff.derive_spring()).gains)


def _reference_motion(voigt: bool) -> tuple[list[list[sp.Expr]], list[sp.Expr]]:
    """``(S, q)``: :math:`x_{e,ref} = S r`, :math:`u_{ref} = q r` of
    :func:`sea_codegen.derive.tracking.seff_reference_state`."""
    x_ref, u_ref = tracking.seff_reference_state(voigt)
    syms = tracking.ref_syms[:len(tracking.seff_feedforward(voigt).reference)]
    S = [[sp.expand(x).coeff(v) for v in syms] for x in x_ref]
    return S, [sp.expand(u_ref).coeff(v) for v in syms]


def _bic_args() -> list[sp.Symbol]:
    return [*m.PARAM_SYMBOLS, *bic.bic_gain_expressions()[0]]


_PARAMS_DOC = "(arguments in SI units: ``M_m, B_m, M_l, B_l, k``)"
_M = "list[list[float]]"

MODULES: tuple[Module, ...] = (
    Module(
        "gen/model_formulas.py",
        ("# Generated by sea_codegen.derive.formulas (`make derive`) with SymPy {sympy} "
         "from sea_codegen/model.py", "# (plant_model: (2), augmented_model: (8) and "
         "variants, accelerations: (1)), printed as sympy.lambdify prints them."),
        "The model's matrices and the load's acceleration of :mod:`sea_codegen.model`, "
        "generated by\n:mod:`sea_codegen.derive.formulas` " + _PARAMS_DOC + ".",
        (Formula("plant_matrices", _params, _plant,
                 "``A, B, B_f, B_g, C, D_f, D_g`` of (2) (:func:`sea_codegen.model.plant_model`"
                 ").", f"tuple[{_M}, ...]"),
         *(Formula(augmented_name(v), _params, lambda v=v: _augmented(v),  # type: ignore[misc]
                   "``A_e, B_e, B_w, C_e, D_e`` of :func:`sea_codegen.model.augmented_model`"
                   f"{v}.", f"tuple[{_M}, ...]") for v in VARIANTS),
         Constant("AUGMENTED_NAMES", "dict[tuple[int, str, str], tuple[tuple[str, ...], "
                  "...]]", _augmented_names,
                  "(force_order, accelerometer, gravity) -> the names of the state, inputs, "
                  "outputs, process noise and measurement noise."),
         *(Formula(measurement_name(v), _params,
                   lambda v=v: _measurement(v),  # type: ignore[misc]
                   "``C, D`` rows of every sensor (``MEASUREMENT_NAMES``) of "
                   f":func:`sea_codegen.model.augmented_model`{v}.", f"tuple[{_M}, ...]")
           for v in VARIANTS),
         Constant("MEASUREMENT_NAMES", "dict[tuple[int, str, str], tuple[tuple[str, ...], "
                  "...]]", _measurement_names,
                  "(force_order, accelerometer, gravity) -> the sensors of the rows of "
                  "``measurement_*``, their outputs and their measurement noises."),
         Constant("UNOBSERVABLE", "dict[tuple[str, ...], tuple[tuple[str, ...], ...]]",
                  _unobservable,
                  "Sensor sets that cannot see the whole state (the load accelerometer, no "
                  "gravity, force model (7)) -> a basis of the states they miss "
                  "(:func:`sea_codegen.model.unobservable_directions`, one entry per state)."),
         Formula("load_acceleration", _acceleration_args,
                 lambda: m.accelerations()[1].subs(m.a_g, 0),
                 ":math:`\\ddot x_l` [m/s²] of (1) without gravity.", "Any", "Any"),
         *(Formula(tangential_name(fo), _tangential_args,
                   lambda fo=fo: _tangential(fo),  # type: ignore[misc]
                   "``C, D, c0`` of a mounted accelerometer's reading [m/s²] linearised "
                   f"about ``theta_0`` (:func:`sea_codegen.model.tangential_row`, order {fo}; "
                   "``g_a = 0``: the reading without its gravity term).",
                   "tuple[list[list[float]], list[list[float]], float]")
           for fo in TANGENTIAL_ORDERS),
         Formula("tangential_reading", lambda: [m.r_a, m.g_a, m.theta_g, m.xl_dd, m.xl],
                 m.tangential_acceleration,
                 "A mounted accelerometer's tangential axis [m/s²] "
                 "(:func:`sea_codegen.model.tangential_acceleration`).", "float"),
         Formula("radial_reading", lambda: [m.r_a, m.g_a, m.theta_g, m.xl_d, m.xl],
                 m.radial_acceleration,
                 "Its radial axis [m/s²] (:func:`sea_codegen.model.radial_acceleration`).",
                 "float"),
         Formula("tangential_gravity", lambda: [m.g_a, m.theta_g, m.xl],
                 lambda: m.tangential_acceleration().subs(m.r_a, 0),
                 "The gravity term of :func:`tangential_reading` [m/s²] (what the caller "
                 "compensates).", "float"))),
    Module(
        "gen/seff_formulas.py",
        ("# Generated by sea_codegen.derive.formulas (`make derive`) with SymPy {sympy} "
         "from sea_codegen/derive/seff.py", "# (derive_spring: (15), derive_voigt: (17)), "
         "printed as sympy.lambdify prints them."),
        "The SEFF gain formulas (15) and (17) of :mod:`sea_codegen.derive.seff`, generated "
        "by\n:mod:`sea_codegen.derive.formulas` (arguments in SI units: ``M_m, B_m, M_l, "
        "B_l, k, k_des,\nP, D[, b_des]``).",
        tuple(Formula(name, lambda v=voigt: formula_args(v),  # type: ignore[misc]
                      lambda v=voigt: _seff_gains(v),  # type: ignore[misc]
                      ("The SEFF Voigt gains (17), ``u = -K x_e`` on "
                       "``derive.seff.VOIGT_STATE``." if voigt else
                       "The SEFF pure-spring gains (15), ``u = -K x_e`` on "
                       "``derive.seff.SPRING_STATE``."), printer="numpy")
              for name, voigt in FUNCTIONS)),
    Module(
        "gen/law_formulas.py",
        ("# Generated by sea_codegen.derive.formulas (`make derive`) with SymPy {sympy} "
         "from sea_codegen/derive/tracking.py,", "# derive/bic.py and derive/seff.py, "
         "printed as sympy.lambdify prints them."),
        "The control laws' formulas and names, generated by "
        ":mod:`sea_codegen.derive.formulas`: the SEFF\nreference gains and reference "
        "motion (:mod:`sea_codegen.derive.tracking`), the BIC / BIC-AF gains\nand "
        "reference gains (:mod:`sea_codegen.derive.bic`), the target impedance "
        "(:mod:`sea_codegen.derive.seff`)\n(SI units).",
        (Constant("SPRING_STATE", "tuple[str, ...]", lambda: seff.SPRING_STATE,
                  "The SEFF pure-spring estimator state."),
         Constant("VOIGT_STATE", "tuple[str, ...]", lambda: seff.VOIGT_STATE,
                  "The SEFF Voigt estimator state."),
         Constant("REFERENCE", "tuple[str, ...]", lambda: tracking.REFERENCE,
                  "The reference and its derivatives [m, m/s, m/s², m/s³]."),
         Constant("SPRING_REFERENCE", "tuple[str, ...]",
                  lambda: tracking.seff_feedforward(False).reference,
                  "The reference input of the SEFF pure-spring law."),
         Constant("VOIGT_REFERENCE", "tuple[str, ...]",
                  lambda: tracking.seff_feedforward(True).reference,
                  "The reference input of the SEFF Voigt law."),
         Constant("BIC_SIGNALS", "tuple[str, ...]", lambda: bic.BIC_SIGNALS,
                  "The signals of the BIC / BIC-AF law."),
         Constant("BIC_TUNING", "tuple[str, ...]", lambda: bic.BIC_TUNING,
                  "The run-time tuning of the BIC / BIC-AF step."),
         Constant("BIC_REFERENCE_SIGNALS", "tuple[str, ...]",
                  lambda: tracking.BIC_REFERENCE_SIGNALS,
                  "What the reference contributes to the BIC / BIC-AF step."),
         *(Formula(f"{name}_reference_gains", lambda v=voigt: formula_args(v),  # type: ignore[misc]
                   lambda v=voigt: list(tracking.seff_feedforward(v).K_r),  # type: ignore[misc]
                   f"SEFF {name} reference gains ``K_r`` (``u += K_r r``).")
           for name, voigt in (("spring", False), ("voigt", True))),
         *(Formula(f"{name}_reference_motion", _params,
                   lambda v=voigt: _reference_motion(v),  # type: ignore[misc]
                   f"``(S, q)`` of the SEFF {name} law's reference motion, "
                   ":math:`x_{e,ref} = S r`, :math:`u_{ref} = q r`.",
                   "tuple[list[list[float]], list[float]]")
           for name, voigt in (("spring", False), ("voigt", True))),
         Formula("bic_gains", _bic_args, lambda: _matrix(bic.bic_gain_expressions()[1]),
                 "BIC / BIC-AF gains on ``BIC_SIGNALS`` (``u = -K_b sigma``), the params "
                 "then ``BIC_TUNING``.", _M),
         Formula("bic_reference_gains", _bic_args,
                 lambda: _matrix(tracking.bic_reference_gain_expressions()[1]),
                 "BIC / BIC-AF reference gains on ``BIC_REFERENCE_SIGNALS``, the params then "
                 "``BIC_TUNING``.", _M),
         Formula("target_impedance", lambda: [m.M_l, m.k_des, m.b_des, m.s],
                 lambda: seff.target_impedance(damping=m.b_des),
                 "The target :math:`M_l s + b_{des} + k_{des}/s` [N s/m].", "Any", "Any"))),
)
"""The generated modules, in the order :func:`write_modules` writes them."""


def lambdified(formula: Formula) -> Callable[..., Any]:
    """``sympy.lambdify`` of a formula (what the generated function reproduces)."""
    fn: Callable[..., Any] = sp.lambdify(formula.args(), formula.exprs(),
                                         modules=formula.printer)
    return fn


MATH_NAMES: tuple[str, ...] = ("cos", "sin")
"""The functions of :mod:`math` a generated formula may call (a mounted accelerometer's
gravity term); the module imports them."""


def returned_expression(formula: Formula) -> ast.expr:
    """What the lambdified formula returns, as a Python syntax tree.

    Raises
    ------
    ValueError
        If the lambdified function is not one ``return`` of arithmetic on its arguments and
        the :data:`MATH_NAMES` (then the generated module would need lambdify's namespace).
    """
    fn = lambdified(formula)
    code = fn.__code__
    if set(code.co_names) - set(MATH_NAMES):
        raise ValueError(f"{formula.name}: the lambdified expressions use globals "
                         f"{code.co_names}")
    body = ast.parse(inspect.getsource(fn)).body[0]
    if not (isinstance(body, ast.FunctionDef) and len(body.body) == 1
            and isinstance(body.body[0], ast.Return) and body.body[0].value is not None):
        raise ValueError(f"{formula.name}: the lambdified function is not one `return`")
    return body.body[0].value


def _indented(node: ast.expr) -> str:
    """The returned value, one element per line for a list or tuple."""
    if isinstance(node, (ast.List, ast.Tuple)) and node.elts:
        open_, close = ("[", "]") if isinstance(node, ast.List) else ("(", ")")
        items = "".join(f"        {ast.unparse(e)},\n" for e in node.elts)
        return f"{open_}\n{items}    {close}"
    return ast.unparse(node)


def _function(f: Formula) -> str:
    args = ", ".join(f"{a.name}: {f.arg_type}" for a in f.args())
    raw = "r" if "\\" in f.doc else ""
    return (f"def {f.name}({args}) -> {f.returns}:\n"
            f'    {raw}"""{f.doc}"""\n'
            f"    return {_indented(returned_expression(f))}\n")


def _constant(c: Constant) -> str:
    return f'{c.name}: {c.annotation} = {c.value()!r}\n"""{c.doc}"""\n'


def module_source(mod: Module) -> str:
    """The text of one generated module of :data:`MODULES`."""
    banner = "".join(line.format(sympy=sp.__version__) + "\n" for line in mod.banner)
    banner += ("# Do not edit: run `make derive` (tests/test_formulas.py checks it is "
               "current).\n# ruff: noqa: E501\n")
    typing = ("\nfrom typing import Any\n" if any("Any" in (f.returns, f.arg_type)
                                                  for f in mod.formulas) else "")
    consts = "".join(_constant(c) for c in mod.items if isinstance(c, Constant))
    functions = "\n\n".join(_function(f) for f in mod.formulas)
    used = sorted(n for n in MATH_NAMES if f"{n}(" in functions)
    if used:  # before typing (the imports sorted)
        typing = f"\nfrom math import {', '.join(used)}\n{typing.lstrip(chr(10))}"
    head = f'{banner}"""{mod.doc}\n"""\n{typing}'
    if consts:
        head += f"\n{consts}"
    return f"{head}\n\n{functions}"


def write_modules(package: Path = PACKAGE) -> list[Path]:
    """Write every module of :data:`MODULES` into the package folder ``package``."""
    out = []
    for mod in MODULES:
        path = package / mod.path
        path.write_text(module_source(mod), encoding="utf-8")
        out.append(path)
    return out


if __name__ == "__main__":
    for written in write_modules(Path(sys.argv[1]) if len(sys.argv) > 1 else PACKAGE):
        print(written)
