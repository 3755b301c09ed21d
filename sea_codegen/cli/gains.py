"""``sea-codegen gains``: the SEFF gains K of u = -K @ x_e for a design.

The same thing as :mod:`sea_codegen.numeric.gains` one level up: the command that prints
what that module computes.
"""

from __future__ import annotations

import argparse
import json
from typing import TYPE_CHECKING

from sea_codegen.cli.options import (
    PROG,
    add_controller_options,
    add_design_options,
    controller_from_args,
    design_from_args,
    params_label,
)
from sea_codegen.errors import CliError
from sea_codegen.kinds import LINEAR, ActuatorKind
from sea_codegen.params import FIELDS, UNITS, preset_names

if TYPE_CHECKING:
    from sea_codegen.numeric.gains import SeffGains

_STATE = ("xdot_m", "x_m", "xdot_l", "x_l", "f_ext", "fdot_ext")
_REFERENCE = ("x_lr", "xdot_lr", "xddot_lr", "xdddot_lr")


def gain_units(kind: ActuatorKind) -> dict[str, str]:
    """Unit of the gain multiplying each state entry of ``x_e`` (``u`` in ``kind.force``)."""
    return {n: kind.gain_unit(n) for n in _STATE}


def state_units(kind: ActuatorKind) -> dict[str, str]:
    """Unit of each state entry of ``x_e``."""
    return {n: kind.state_unit(n) for n in _STATE}


def ref_units(kind: ActuatorKind) -> dict[str, tuple[str, str]]:
    """(unit of the entry, unit of its gain) of each entry of the reference ``r`` (the
    table's short forms of the accelerations: m/s2, m/s3)."""
    short = {"xddot_lr": f"{kind.position}/s2", "xdddot_lr": f"{kind.position}/s3"}
    return {n: (short.get(n, kind.state_unit(n)), kind.gain_unit(n)) for n in _REFERENCE}


GAIN_UNITS: dict[str, str] = gain_units(LINEAR)
"""Unit of the gain multiplying each state entry of ``x_e`` (``u = f_m`` is in N)."""
STATE_UNITS: dict[str, str] = state_units(LINEAR)
"""Unit of each state entry of ``x_e``."""
REF_UNITS: dict[str, tuple[str, str]] = ref_units(LINEAR)
"""(unit of the entry, unit of its gain) of each entry of the reference ``r``."""

EPILOG = f"""\
Prints the gains K of the SEFF law  u = -K @ x_e  (u = f_m, motor force in N) with
  x_e = [xdot_m, x_m, xdot_l, x_l, f_ext]            (pure spring, no --b-des)
  x_e = [xdot_m, x_m, xdot_l, x_l, f_ext, fdot_ext]  (Voigt model, with --b-des)
in m/s, m, m/s, m, N, N/s. Gain units: xdot_* N s/m, x_* N/m, f_ext 1 (N/N), fdot_ext s.
Then the reference gains K_r of  u += K_r @ r,  r = [x_lr, xdot_lr, xddot_lr(, xdddot_lr)]
(the load-position reference and its derivatives, m, m/s, m/s^2, m/s^3): the step's
position reference input (docs/embedding.md). The C's K[N_GAINS] is K then K_r.

--params: a preset ({", ".join(preset_names())}) or a TOML file with a
[sea] table holding exactly {", ".join(f"{n} [{UNITS[n]}]" for n in FIELDS)}
(a rotary joint's: kind = "rotary", J_m, b_m, J_l, b_l, k, in N m units: then every
unit above is the joint's, N m/rad, rad, N m, ...).

examples:
  {PROG} gains --params simulation --k-des 2k --P 4000 --D 60
  {PROG} gains --params simulation --k-des 7716 --P 4000 --D 60 --json
  {PROG} gains --params my_sea.toml --k-des 0.5k --b-des 0.5Bl --P 4000 --D 60
  {PROG} gains --design my_design.toml             # law, k_des, P, D from [controller]
Negative values need '=': --P=-100.
"""


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``gains`` command."""
    p = sub.add_parser(
        "gains", help="print the SEFF gains K of u = -K @ x_e",
        description="Print the numeric SEFF state and external-force feedback gains.",
                       epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_design_options(p, params_default=None, ts=False, sensors=False)
    add_controller_options(p, law=False, u_max=False)
    p.add_argument("--json", action="store_true",
                   help="print one line of JSON instead of a table")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Print the gains of the design's SEFF law, options overriding its [controller]."""
    from sea_codegen.numeric.gains import seff_gains

    design = design_from_args(args)
    c, _ = controller_from_args(args, design, note_bic_above_k=False)
    if not c.is_seff:
        raise CliError(f"the design's law is {c.law}: gains prints SEFF gains (law "
                       "seff-spring or seff-voigt)")
    P, D = c.P, c.D
    if P is None or D is None:
        raise CliError("give --P and --D (the motor-mode tuning) or a design whose "
                       "[controller] sets them")
    # Ts: the sampled loop decides, as the generated <step>_gains does (issue 30)
    result = seff_gains(design.sea, c.k_des, P, D, b_des=c.b_des, Ts=design.Ts)
    if c.free_gains:  # the design's force_gain / velocity_gain (sea-codegen robustness)
        import dataclasses

        from sea_codegen.numeric.gains import free_gains, reference_gains_for

        K = free_gains(result.K, design.sea, c.k_des, c.force_gain, c.velocity_gain)
        result = dataclasses.replace(result, K=K, K_r=reference_gains_for(design.sea, K))
    if args.json:
        print(json.dumps(result.as_json_dict()))
    else:
        print(format_gains(result, params_label=params_label(args)))
    return 0


def format_gains(gains: SeffGains, params_label: str = "") -> str:
    """Return the human-readable table printed by ``sea-codegen gains``.

    Parameters
    ----------
    gains : SeffGains
        Result of :func:`sea_codegen.numeric.gains.seff_gains`.
    params_label : str
        Where the parameters came from (preset name or file), shown in the header.

    Returns
    -------
    str
        Several lines, no trailing newline.
    """
    k = gains.params.kind
    nm = k.name_of
    su, gu, ru = state_units(k), gain_units(k), ref_units(k)
    lines = [
        f"law:        {gains.law}",
        f"convention: u = -K @ x_e   (u = {nm('f_m')} [{k.force}])",
        "",
        f"  {'state':<10} {'[unit]':<7} {'gain':>16}  unit",
    ]
    for name, value in zip(gains.state, gains.K, strict=True):
        state_unit = f"[{su.get(name, '?')}]"
        lines.append(
            f"  {nm(name):<10} {state_unit:<7} {float(value):>16.10g}  {gu.get(name, '?')}"
        )
    lines.append("")
    lines.append(f"reference:  u += K_r @ r   (r = {nm('x_lr')} and its derivatives, the step's "
                 f"{k.position_word} reference; docs/embedding.md)")
    for name, value in zip(gains.reference, gains.K_r, strict=True):
        lines.append(f"  {nm(name):<10} {'[' + ru[name][0] + ']':<7} "
                     f"{float(value):>16.10g}  {ru[name][1]}")
    lines.append("")
    lines.append(f"k_des = {gains.k_des:.10g} {k.stiffness}")
    b_des = "none (pure spring)" if gains.b_des is None else f"{gains.b_des:.10g} {k.damping}"
    lines.append(f"b_des = {b_des}")
    source = f" ({params_label})" if params_label else ""
    lines.append(f"params{source}:")
    for name, value in gains.params.as_dict().items():
        lines.append(f"  {nm(name):<4} = {value:.10g} {k.param_unit(name)}")
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------
# Entry point
# ---------------------------------------------------------------------------------------
