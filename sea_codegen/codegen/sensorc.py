"""The parts of the generated SEFF step that depend on the design's sensor set (issue 27,
item 3): ``y[N_Y]``, its documentation, the gate's test and the status bit of each sensor,
and the start-up from the first readings.

Every field is written from the set (:class:`~sea_codegen.sensors.SensorSet`, the step's
``outputs``) and from what the step bakes in (the gate's bounds, the start-up map
``design.rest``); for the paper's set (motor encoder + load accelerometer) they give the
text of before, so ``generated/`` is byte-identical. Each sensor has its own status bit,
``<PREFIX>_REJECT_<OUTPUT>`` (:func:`sea_codegen.reference.reject_bit`: 4 and 8 for the
first two entries of ``y``, as the paper's, then 64 and 128, past ``SATURATED`` and
``FAULT``), and its own gate ``<PREFIX>_GATE_<OUTPUT>``; the ``<PREFIX>_N_Y`` define is
written for every set but the paper's (whose header is as before).
"""

from __future__ import annotations

import textwrap

from sea_codegen.codegen.identity import lit
from sea_codegen.numeric.steps import StepDesign
from sea_codegen.reference import reject_bit
from sea_codegen.sensors import sensor_named

_WIDTH = 92
"""The width the header's generated comment lines are wrapped to."""


def output_unit(design: StepDesign, output: str) -> str:
    """The unit of the reading ``output`` (``x_m_enc``, ``a_l``, ...) for the design's kind
    of actuator (m or rad, m/s² or rad/s², N or N m)."""
    from sea_codegen.sensors import TANGENTIAL

    if output == TANGENTIAL:  # a mounted accelerometer reads m/s^2 on any joint
        return "m/s^2"
    kind = design.params.kind
    quantity = next(s.quantity for s in design.noise.sensors.sensors if s.output == output)
    return str(getattr(kind, quantity))


def sensor_label(output: str) -> str:
    """``"the motor encoder"`` for ``x_m_enc``, ... (the sensor's label)."""
    from sea_codegen.sensors import SENSORS, TANGENTIAL

    if output == TANGENTIAL:
        return "the tangential load accelerometer"
    return "the " + next(s.label for s in SENSORS if s.output == output)


def _comment(first: str, text: str, indent: int) -> list[str]:
    """``text`` as comment lines ``" * "``: the first after ``first``, the others indented
    by ``indent`` spaces, wrapped to :data:`_WIDTH`."""
    head = f" *   {first}"
    lines = textwrap.wrap(text, _WIDTH, initial_indent=head,
                          subsequent_indent=" *" + " " * indent, break_on_hyphens=False)
    return lines


def sensor_fields(design: StepDesign, prefix: str, real: str) -> dict[str, str]:
    """The template fields of the sensor set of the SEFF step ``design`` as ``prefix`` in
    the C type ``real``: ``y_len``, ``n_y_define``, ``y_doc_line``, ``reject_doc``,
    ``reject_all`` (``reject_all_doc``), ``gate_bits``, ``gate_ok``, ``nu_params``,
    ``nu_args``, ``start_h_doc``, ``start_c_doc``, ``start_lines``."""
    up = prefix.upper()
    outs = design.outputs
    n_y = len(outs)
    paper = design.noise.sensors.is_paper
    names = [o.upper() for o in outs]
    doc = ", ".join(f"{o} [{output_unit(design, o)}] {sensor_named(s).label}"
                    for o, s in zip(outs, design.noise.sensors.names, strict=True))
    y_doc = _comment(f"y[{n_y}]        ", "{ " + doc + " }", 16)
    bits = ", ".join(f"{up}_REJECT_{o} ({reject_bit(j)})" for j, o in enumerate(names))
    gates = " / ".join([f"{up}_GATE_{names[0]}", *(f"_GATE_{o}" for o in names[1:])])
    reject_doc = [f" *   {bits} the reading of that sensor is",
                  " *                        not one the model explains: its innovation y "
                  "- C x_pred is outside",
                  f" *                        the gate {gates} (a NaN or an infinity"]
    if len(reject_doc[0]) > 112:  # (the paper's float32 one is 104 characters)
        kept = bits.replace(" (", "\u00a0(")  # a name and its value on one line
        reject_doc[0:1] = [*(line.replace("\u00a0", " ") for line in _comment("", kept, 24)),
                           " *                        the reading of that sensor is"]
    gate_bits = "\n".join(
        f"    if (!({prefix}_abs(nu{j}) <= {up}_GATE_{o})) {{\n"
        f"        bits {'=' if j == 0 else '|='} {up}_REJECT_{o};\n    }}"
        for j, o in enumerate(names))
    nu = [f"nu{j}" for j in range(n_y)]
    params = [f"{real} {v}" for v in nu]
    nu_params = ", ".join(params) if n_y <= 2 else (
        ", ".join(params[:2]) + ",\n                              " + ", ".join(params[2:]))
    start = start_fields(design, real)
    return {
        "y_len": str(n_y),
        "n_y_define": "" if paper else f"\n#define {up}_N_Y {n_y} /* the length of y */",
        "y_doc_line": "\n".join(y_doc),
        "reject_doc": "\n".join(reject_doc),
        "reject_all": " | ".join(f"{up}_REJECT_{o}" for o in names),
        "reject_all_doc": "\n * | ".join(
            [f"REJECT_{names[0]}", " | ".join(f"REJECT_{o}" for o in names[1:])]
            if n_y > 1 else [f"REJECT_{names[0]}"]),
        "gate_bits": gate_bits,
        "gate_ok": "\n               && ".join(f"({prefix}_abs(nu{j}) <= {up}_GATE_{o})"
                                              for j, o in enumerate(names)),
        "nu_params": nu_params, "nu_args": ", ".join(nu),
        **start}


def _combination(row: list[float], real: str) -> str:
    """``sum_j row[j] y0[j]`` as C (``y0[j]`` for a coefficient 1; 0 for none)."""
    terms = []
    for j, v in enumerate(row):
        if v == 0.0:
            continue
        if v == 1.0:
            terms.append(f"y0[{j}]")
        elif v == -1.0:
            terms.append(f"-y0[{j}]")
        else:
            terms.append(f"({lit(v, real)} * y0[{j}])")
    if not terms:
        return lit(0.0, real)
    return " + ".join(terms).replace("+ -", "- ")


def _said(row: list[float]) -> str:
    """``sum_j row[j] y0[j]`` in words, e.g. ``"3858 y0[0] - 3858 y0[1]"``."""
    terms = [("" if v == 1.0 else "-" if v == -1.0 else f"{v:g} ") + f"y0[{j}]"
             for j, v in enumerate(row) if v != 0.0]
    return " + ".join(terms).replace("+ -", "- ")


def start_fields(design: StepDesign, real: str) -> dict[str, str]:
    """``<name>_start``'s stores and their documentation: the actuator at rest as the
    first readings show it, ``x_pred = rest @ y0`` (:attr:`StepDesign.rest`,
    :func:`~sea_codegen.numeric.steps.rest_map`); the paper's set: ``x_m = x_l = y0[0]``
    [m], every other state (velocities, ``f_ext``, ``fdot_ext``) 0."""
    state = design.state
    rows = [[float(v) for v in design.rest[i]] for i in range(design.n)]
    lines = [f"    s->x_pred[{i}] = {_combination(row, real)}; /* {x} */"
             for i, (x, row) in enumerate(zip(state, rows, strict=True))]
    if design.noise.sensors.is_paper:
        rest = [x for x in state if x not in ("xdot_m", "x_m", "xdot_l", "x_l", "f_ext")]
        note = "".join(f", {x} 0" for x in rest)
        c_doc = (
            "/* The actuator at rest where the motor encoder reads: x_m = x_l = y0[0] (no "
            "load encoder;\n * at rest with no external force the spring is relaxed, so "
            "the load is where the motor\n * is), velocities 0, f_ext 0" + note
            + ". y0[1] (the accelerometer) is checked, not used:\n * at rest it reads 0, "
            "and the first step's measurement update takes what it reads. r0 is")
        h_doc = (" * where the motor encoder reads, x_m = x_l = y0[0], velocities 0, f_ext 0. "
                 "r0 is the")
        return {"start_lines": "\n".join(lines), "start_c_doc": c_doc, "start_h_doc": h_doc}
    said = [f"{x} = {_said(row)}" for x, row in zip(state, rows, strict=True) if any(row)]
    said.append("the others 0")
    text = ("as they show it: " + ", ".join(said) + " (the weighted least-squares fit of "
            "x_m and the spring's deflection to y0, the velocities 0, f_ext the force that "
            "holds the load there: sea_codegen.numeric.steps.rest_map, docs/sensors.md; "
            "with a load-side position sensor pass r0[0] = the x_l above). r0 is the")
    h_doc = "\n".join(" * " + line for line in textwrap.wrap(text, _WIDTH - 3))
    c_text = ("The actuator at rest as the first readings show it, x_pred = T y0 with T "
              "the start-up map of the design (sea_codegen.numeric.steps.rest_map): "
              + ", ".join(said) + ". Every reading is checked. r0 is")
    c_lines = textwrap.wrap(c_text, _WIDTH - 3)
    c_doc = "/* " + c_lines[0] + "".join("\n * " + line for line in c_lines[1:])
    return {"start_lines": "\n".join(lines), "start_c_doc": c_doc, "start_h_doc": h_doc}
