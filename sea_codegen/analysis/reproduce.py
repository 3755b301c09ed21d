"""The Sec. 6 reproduction written to a folder: Table 2 (Markdown next to the paper, JSON),
Fig. 4 and the rendered impedance (``sea-codegen reproduce`` / ``make reproduce``).

The same thing as :mod:`sea_codegen.cli.reproduce` one level down: that module is the
command that writes this reproduction.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Sequence
from pathlib import Path

from sea_codegen.analysis.figures import actuator_label, bode_figure, ellipsoid_figure
from sea_codegen.analysis.table2 import Table2Row, table2
from sea_codegen.derive.tables import table2 as paper_table2
from sea_codegen.design import Design
from sea_codegen.params import SeaParams
from sea_codegen.sensors import PAPER_SENSORS
from sea_codegen.sim.run import Backend


def _fmt(v: float, digits: int = 2) -> str:
    return "n/a" if not math.isfinite(v) else f"{v:.{digits}f}"


def table2_markdown(rows: Sequence[Table2Row], backend: str = "c") -> str:
    """Our Table 2 errors [%] as a Markdown table, next to the paper's when the rows'
    actuator is the simulation preset (the paper's Table 2 is for it; for any other
    actuator the paper columns are ``-``); SEFF's sensor set named when it is not the
    paper's, ``backend`` the step's arithmetic (``"numpy"``: the NumPy reference)."""
    params = rows[0].design.sea if rows else SeaParams.preset("simulation")
    is_preset = params == SeaParams.preset("simulation")
    sensors = rows[0].design.estimator.sensors if rows else PAPER_SENSORS
    loop = ("generated C in the loop" if backend == "c" else
            "the NumPy reference of the step in the loop (the C of this sensor set is not "
            "generated yet)")
    actuator = actuator_label(params)
    u = params.kind
    paper = paper_table2() if is_preset else {}
    lines = [
        TITLE,
        "",
        f"{actuator[0].upper()}{actuator[1:]}.",
        "",
        "Errors in % of k_des, the desired damping (B_l for a pure spring, b_des for the "
        f"Voigt model) and {u.name_of('M_l')}; least squares over 4 s of a 5 {u.force} "
        f"chirp, {loop}.",
        "",
        *([] if sensors.is_paper else
          [f"SEFF reads the sensors {sensors.label} (y = [{sensors.y_doc()}]); BIC and "
           "BIC-AF their two encoders.", ""]),
        "Paper columns: the paper's Table 2 (the simulation preset)." if is_preset else
        "Paper columns: the paper's Table 2 values only for the simulation preset "
        "(Table 1); this actuator is another one, so they are \"-\".",
        "",
        "| case | controller | k err % | b err % | M err % | paper k % | paper b % "
        f"| paper M % | u rms [{u.force}] | stable |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|---|",
    ]
    for r in rows:
        ref = paper.get((r.case, r.controller))
        pk, pb, pM = ("-", "-", "-") if ref is None else tuple(f"{v:.2f}" for v in ref)
        lines.append(f"| {r.case} | {r.controller} | {_fmt(r.k_err_pct)} | "
                     f"{_fmt(r.b_err_pct)} | {_fmt(r.M_err_pct)} | {pk} | {pb} | {pM} | "
                     f"{_fmt(r.u_rms, 3)} | "
                     f"{('yes' if r.stable else 'NO') if r.tuned else 'not tunable'} |")
    notes = [f"- {r.case} {r.controller}: not tunable, not simulated: {r.reason}"
             for r in rows if not r.tuned]
    lines += ["", *notes] if notes else []
    return "\n".join(lines) + "\n"


TITLE = "# Table 2 reproduced (simulation, Sec. 6)"
"""The first line of ``table2.md``."""
BEGINS = {"table2.md": TITLE, "table2.json": '{"rows": '}
"""How the text files :func:`write_reproduction` writes begin (the figures are PNG)."""


def foreign_files(out_dir: Path) -> list[Path]:
    """The files in ``out_dir`` that :func:`write_reproduction` would replace but did not
    write: a ``table2.md`` or ``table2.json`` that does not begin as its own do
    (:data:`BEGINS`). A user's notes of that name are not overwritten by the caller."""
    foreign = []
    for name, start in BEGINS.items():
        path = out_dir / name
        if not path.exists():
            continue
        try:
            with path.open(encoding="utf-8") as fh:
                ours = fh.read(len(start)) == start
        except (OSError, UnicodeDecodeError):
            ours = False
        if not ours:
            foreign.append(path)
    return foreign


def write_reproduction(out_dir: Path, seed: int = 0, design: Design | None = None,
                       progress: Callable[[str], None] | None = None,
                       jobs: int | None = None) -> list[Path]:
    """Run Table 2 (``design``, default the simulation preset; any actuator; generated C,
    of the design's sensor set; the NumPy reference for a set whose C is not generated, an
    accelerometer at a radius linearised about an operating angle) and write
    ``table2.md`` (next to the paper's numbers for the simulation preset only),
    ``table2.json`` (as ``sea-codegen simulate --table2 --json``), ``fig4_ellipsoids.png``
    and ``bode_impedance.png`` into ``out_dir``; deterministic for a given ``seed``
    (``jobs``: the worker processes of :func:`~sea_codegen.analysis.table2.table2`).

    Returns
    -------
    list of Path
        The written files.
    """
    from sea_codegen.codegen.emit import c_generated

    sensors = PAPER_SENSORS if design is None else design.estimator.sensors
    backend: Backend = "c" if c_generated(sensors) else "numpy"  # (a linearised mount)
    rows, runs = table2(design, seed=seed, progress=progress, jobs=jobs, backend=backend)
    params = rows[0].design.sea
    out_dir.mkdir(parents=True, exist_ok=True)
    md = out_dir / "table2.md"
    md.write_text(table2_markdown(rows, backend), encoding="utf-8")
    js = out_dir / "table2.json"
    js.write_text(json.dumps({"rows": [r.as_json_dict() for r in rows]}) + "\n",
                  encoding="utf-8")
    if progress is not None:
        progress("figure: fig4_ellipsoids.png")
    fig4 = ellipsoid_figure(runs, params, out_dir / "fig4_ellipsoids.png", rows=rows)
    if progress is not None:
        progress("figure: bode_impedance.png")
    bode = bode_figure(rows, out_dir / "bode_impedance.png")
    return [md, js, fig4, bode]
