"""What ``sea-codegen simulate`` reports of one run: its ``--json`` object
(:func:`simulation_report`) and the text it prints (:func:`format_report`)."""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from sea_codegen.cli.inputs import DEFAULT_AMPLITUDE, InputSpec, design_dict
from sea_codegen.cli.motion import DEFAULT_REF_AMPLITUDE
from sea_codegen.kinds import LINEAR, ActuatorKind, kind_named
from sea_codegen.laws import law_named
from sea_codegen.sensors import PAPER_SENSORS, AccelMount, SensorSet

if TYPE_CHECKING:
    from sea_codegen.design import Design
    from sea_codegen.params import SeaParams
    from sea_codegen.sim.run import SimResult
    from sea_codegen.sim.trajectory import Trajectory


def _pct(value: float, target: float) -> float | None:
    if target == 0 or not math.isfinite(value):
        return None
    return 100.0 * (value - target) / target


def _finite(value: float) -> float | None:
    return value if math.isfinite(value) else None


def simulation_report(design: Design, res: SimResult, tuning: str, spec: InputSpec,
            amplitude: float | None, duration: float, args: argparse.Namespace,
            reference: Trajectory | None = None, plant: SeaParams | None = None
            ) -> dict[str, Any]:
    from sea_codegen.sim.run import fit_impedance, tracking_error

    c = design.require_controller()
    p = design.sea
    assert c.P is not None and c.D is not None
    b_target = p.B_l if c.b_des is None else c.b_des
    target = {"k": c.k_des, "b": b_target, "M": p.M_l}
    stable = res.stable
    # a free load with no applied force carries no force: nothing to identify
    loaded = bool(np.any(res.f_ext[np.isfinite(res.f_ext)] != 0.0))
    if stable and loaded:
        ident = fit_impedance(res, relative_damping=c.law.voigt)
        identified: dict[str, float | None] = {"k": ident.k, "b": ident.b, "M": ident.M}
        errors = {name: _pct(getattr(ident, name), target[name]) for name in target}
    else:
        identified = {name: None for name in target}
        errors = {name: None for name in target}
    u = res.u[np.isfinite(res.u)]
    bic = not c.is_seff
    tracking = None
    if reference is not None:
        tr = tracking_error(res)
        tracking = {"rms": _finite(tr.rms), "peak": _finite(tr.peak),
                    "reference_rms": _finite(tr.reference_rms)}
    env = args.environment
    return {
        "law": c.law.name, "controller": c.kind, "k_des": c.k_des, "b_des": c.b_des,
        "P": c.P, "D": c.D,
        "Lambda_P": c.P / p.k if bic else None, "Lambda_D": c.D / p.k if bic else None,
        "tuning": tuning,
        "input": {**spec.as_json_dict(),
                  "amplitude": None if spec.kind in ("csv", "none") else (
                      DEFAULT_AMPLITUDE if amplitude is None else amplitude),
                  "duration": duration, "seed": args.seed, "backend": args.backend},
        "excite_u": None if args.excite_u is None else args.excite_u.as_json_dict(),
        "reference": None if reference is None else {
            "signal": reference.kind, "description": reference.description,
            "amplitude": None if reference.kind == "samples" else (
                args.ref_amplitude if args.ref_amplitude is not None else DEFAULT_REF_AMPLITUDE)},
        "environment": None if env is None else {"k_env": env.k_env, "b_env": env.b_env},
        "tracking": tracking,
        "stable": stable, "ticks": len(res.t),
        "identified": identified, "target": target, "error_pct": errors,
        "u_rms": _finite(float(np.sqrt(np.mean(u**2)))) if u.size else None,
        "u_peak": _finite(float(np.max(np.abs(u)))) if u.size else None,
        # ticks the step's output sat at the design's u_max (None: no limit, or an
        # excitation added to u hides it)
        "u_at_limit_ticks": (int(np.sum(np.abs(u) >= c.u_max * (1 - 1e-7)))
                             if math.isfinite(c.u_max) and args.excite_u is None else None),
        "design": design_dict(design),
        # the actuator simulated when it is not the design's (--plant)
        "plant": None if plant is None else plant.named(),
        "csv": None if args.csv is None else str(args.csv),
        "plot": None if args.plot is None else str(args.plot),
    }


def bench_text(hw: dict[str, Any], u: ActuatorKind = LINEAR) -> str:
    """The ``[hardware]`` of a design's JSON (:func:`~sea_codegen.cli.inputs.design_dict`)
    in words, in the units of the actuator's kind ``u``; "" for the ideal actuator."""
    parts = []
    if hw["delay"]:
        parts.append(f"delay {1e3 * hw['delay']:g} ms")
    if hw["force_bandwidth"] is not None:
        parts.append(f"force loop {hw['force_bandwidth']:g} Hz")
    if hw["coulomb_m"] or hw["stiction_m"]:
        stiction = ("" if hw["stiction_m"] is None else
                    f" (breakaway {hw['stiction_m']:g} {u.force}, v_s "
                    f"{hw['stribeck_velocity']:g} {u.velocity})")
        parts.append(f"Coulomb friction {hw['coulomb_m']:g} {u.force} on the motor{stiction}")
    if hw["coulomb_l"]:
        parts.append(f"Coulomb friction {hw['coulomb_l']:g} {u.force} on the load")
    return ", ".join(parts)


def friction_report(res: SimResult, ideal: SimResult, voigt: bool) -> dict[str, Any]:
    """What the design's friction changed in a run: the rendered k [N/m], b [N s/m] and
    the port's energy [J] (:func:`~sea_codegen.sim.run.port_energy`) of the run
    (``res``) against the same run without friction (``ideal``), and the energy the
    friction took [J]."""
    from sea_codegen.sim.run import fit_impedance, port_energy

    out: dict[str, Any] = {"dissipated": _finite(float(np.nansum(res.friction)))
                           if res.friction is not None else None}
    for name, r in (("with", res), ("without", ideal)):
        ok = r.stable and bool(np.any(r.f_ext[np.isfinite(r.f_ext)] != 0.0))
        fit = fit_impedance(r, relative_damping=voigt) if ok else None
        e = port_energy(r)
        u = r.u[np.isfinite(r.u)]
        out[name] = {"k": None if fit is None else fit.k, "b": None if fit is None else fit.b,
                     "energy_in": e.into, "energy_out": e.out, "least": e.least,
                     "u_rms": float(np.sqrt(np.mean(u**2))) if u.size else None,
                     "stable": r.stable}
    return out


def _friction_lines(f: dict[str, Any], u: ActuatorKind = LINEAR) -> list[str]:
    """The ``friction:`` lines of the text report (units of the actuator's kind ``u``)."""
    w, wo = f["with"], f["without"]

    def change(key: str, unit: str) -> str:
        a, b = wo[key], w[key]
        label = key.replace("_", " ")
        if a is None or b is None:
            return f"{label} -"
        pct = "" if a == 0 else f" ({100 * (b - a) / abs(a):+.3g} %)"
        return f"{label} {a:.5g} -> {b:.5g} {unit}{pct}"

    active = (" (the port gave out more than it had been given: active)"
              if w["least"] < 0 <= wo["least"] else "")
    took = "" if f["dissipated"] is None else f"; the friction took {f['dissipated']:.4g} J"
    return [f"friction: against the same run without it: {change('k', u.stiffness)}, "
            f"{change('b', u.damping)}, {change('u_rms', u.force)}{took}",
            f"          port energy in {wo['energy_in']:.4g} -> {w['energy_in']:.4g} J, out "
            f"{wo['energy_out']:.4g} -> {w['energy_out']:.4g} J, least running net "
            f"{wo['least']:.3g} -> {w['least']:.3g} J{active}"]


_TUNING_TEXT = {"options": "from --P/--D", "design": "from the design file",
                "default": "default tuning (sea_codegen.analysis.tuning.tuned_design)"}


def report_kind(r: dict[str, Any]) -> ActuatorKind:
    """The actuator kind of a report (``r["design"]["sea"]["kind"]``, linear without)."""
    return kind_named(r["design"]["sea"].get("kind", "linear"))


# long: the report's lines in the order printed, one f-string each
def format_report(r: dict[str, Any], source: str = "") -> str:
    """The text ``simulate`` prints for one design (``r`` is its ``--json`` object), in the
    units of its actuator's kind."""
    lines = _design_lines(r, source) + _run_lines(r) + _result_lines(r)
    return "\n".join(lines)


def _design_lines(r: dict[str, Any], source: str) -> list[str]:
    """The design, its tuning, the actuator and the plant of the run."""
    d = r["design"]
    u = report_kind(r)
    b_des = "none (pure spring)" if r["b_des"] is None else f"{r['b_des']:.6g} {u.damping}"
    lines = [
        f"design:   {r['law']} ({r['controller']}), k_des = {r['k_des']:.6g} {u.stiffness}, "
        f"b_des = {b_des}" + (f"  [{source}]" if source else ""),
        f"tuning:   P = {r['P']:.6g} {u.stiffness}, D = {r['D']:.6g} {u.damping}, "
        f"{_TUNING_TEXT[r['tuning']]}",
    ]
    if r["Lambda_P"] is not None:
        lines.append(f"          Lambda_P = P/k = {r['Lambda_P']:.6g}, "
                     f"Lambda_D = D/k = {r['Lambda_D']:.6g} s")
    ctrl = d["controller"] or {}
    if ctrl.get("force_gain", 1.0) != 1.0 or ctrl.get("velocity_gain", 0.0) != 0.0:
        lines.append(u.words(f"          free gains: f_ext gain x{ctrl['force_gain']:.4g}, "
                             f"xdot_l gain {ctrl['velocity_gain']:+.4g} {u.damping} "
                             "(not (15)'s)"))
    sensors = d["estimator"]["sensors"]
    mount = d["estimator"].get("accel_radius")
    if r["controller"] == "SEFF" and (tuple(sensors) != PAPER_SENSORS.names or mount):
        e = d["estimator"]
        accel = None if mount is None else AccelMount(
            mount, e["accel_gravity"], e["gravity_angle"], e["operating_angle"])
        lines.append(f"sensors:  y = [{SensorSet(tuple(sensors), accel).y_doc(u)}]")
    sea = ", ".join(f"{k} = {v:g}" for k, v in d["sea"].items() if k != "kind")
    kind = "" if u.linear else f"{u.name} joint: "
    lines.append(f"actuator: {kind}{sea} (SI), Ts = {d['Ts']:g} s")
    if d.get("drive") is not None:
        dr = d["drive"]
        lines.append(f"drive:    gear ratio {dr['gear_ratio']:g}, J_m = N^2 (rotor + gearbox "
                     "inertia), b_m = N^2 rotor_damping" + (
                         "" if not ctrl or ctrl.get("u_max") is None else
                         f", u_max = {ctrl['u_max']:g} {u.force} at the joint"))
    bench = bench_text(d["hardware"], u)
    if bench:
        knows = r["controller"] == "SEFF" and d["hardware"]["delay"]
        lines.append(f"bench:    {bench} ([hardware]; " + (
            "the SEFF step predicts over the delay, the rest the controller does not model)"
            if knows else "the controller does not model it)"))
    if r.get("plant") is not None:
        run_on = ", ".join(f"{k} = {v:g}" for k, v in r["plant"].items())
        lines.append(f"plant:    {run_on} (SI): the run's actuator, not the one the "
                     "controller is built for")
    return lines


def _run_lines(r: dict[str, Any]) -> list[str]:
    """The input, the excitation, the reference and the contact of the run."""
    lines: list[str] = []
    u = report_kind(r)
    inp = r["input"]
    amp = "" if inp["amplitude"] is None else f", amplitude {inp['amplitude']:g} {u.force}"
    what = InputSpec(inp["signal"], inp["freq_hz"],
                     None if inp["file"] is None else Path(inp["file"])
                     ).describe(inp["duration"])
    if inp["signal"] == "none" and r.get("environment") is not None:
        what = "none applied (the contact's only)"
    lines.append(f"input:    {u.name_of('f_ext')} = {what}{amp}, {inp['duration']:g} s "
                 f"({r['ticks']} ticks), seed {inp['seed']}, backend {inp['backend']}")
    ex = r.get("excite_u")
    if ex is not None:
        lines.append(f"excite:   u += {ex['signal']} {ex['amplitude']:g} {u.force}"
                     f"{' RMS' if ex['signal'] == 'multisine' else ''}, "
                     f"{ex['f0_hz']:g}-{ex['f1_hz']:g} Hz (logged in u)")
    ref = r.get("reference")
    if ref is not None:
        lines.append(f"reference: {u.name_of('x_lr')} = {ref['description']}")
    env = r.get("environment")
    if env is not None:
        lines.append(f"contact:  spring-damper to the ground, k_env = {env['k_env']:g} "
                     f"{u.stiffness}, b_env = {env['b_env']:g} {u.damping} "
                     f"({u.name_of('f_ext')} = the contact {u.force_word})")
    return lines


def _result_lines(r: dict[str, Any]) -> list[str]:
    """The verdict, the identified impedance against its target, the force, the tracking,
    the files written and how the impedance was fitted."""
    lines: list[str] = []
    u = report_kind(r)
    verdict = ("stable" if r["stable"] else
               f"UNSTABLE or out of range (a tick failed or |{u.name_of('x_l')}| >= "
               f"{u.travel_text})")
    lines.append(f"run:      {verdict}")
    lines.append("")
    pad = 11 if u.linear else 15
    lines.append(f"  {'':{pad}s} {'identified':>12s} {'target':>12s} {'error':>10s}")
    mass = "M" if u.linear else "J"
    for name, unit in (("k", u.stiffness), ("b", u.damping), ("M", u.mass)):
        value, err = r["identified"][name], r["error_pct"][name]
        v_txt = "-" if value is None else f"{value:.6g}"
        e_txt = ("n/a" if not r["stable"] or r["target"][name] == 0 else "-") \
            if err is None else f"{err:+.2f} %"
        label = f"  {mass if name == 'M' else name} [{unit}]"
        lines.append(label.ljust(pad + 2) + f" {v_txt:>12s} "
                     f"{r['target'][name]:>12.6g} {e_txt:>10s}")
    lines.append("")
    rms = "-" if r["u_rms"] is None else f"{r['u_rms']:.4g}"
    peak = "-" if r["u_peak"] is None else f"{r['u_peak']:.4g}"
    at_limit = r.get("u_at_limit_ticks")
    limit = "" if at_limit is None else (
        f"; at the limit u_max = {r['design']['controller']['u_max']:g} {u.force} in "
        f"{at_limit} of "
        f"{r['ticks']} ticks" + (" (the rendered impedance is not the linear loop's)"
                                 if at_limit else ""))
    lines.append(f"u [{u.force}]:".ljust(10) + f"rms {rms}, peak {peak}{limit}")
    if r.get("friction") is not None:
        lines += _friction_lines(r["friction"], u)
    tr = r.get("tracking")
    if tr is not None and tr["rms"] is not None:
        share = (f" ({100 * tr['rms'] / tr['reference_rms']:.3g} % of the reference's rms)"
                 if tr["reference_rms"] else "")
        lines.append(u.words(f"tracking: x_l - x_lr rms {1e3 * tr['rms']:.4g} {u.milli}, peak "
                             f"{1e3 * tr['peak']:.4g} {u.milli}{share}"))
    for key, label in (("csv", "traces:   "), ("plot", "figure:   ")):
        if r[key] is not None:
            lines.append(f"{label}{r[key]}")
    if r["stable"] and r["identified"]["k"] is None:
        lines.append(f"(no external {u.force_word} over the run: nothing to identify; add "
                     "--environment or --input)")
    elif r.get("reference") is None:
        lines.append(u.words(f"(least squares -f_ext = k x_l + b xdot_l + {mass} xddot_l over "
                             "the run)"))
    else:
        rel = "(xdot_l - xdot_lr)" if law_named(r["law"]).voigt else "xdot_l"
        lines.append(u.words(f"(least squares -f_ext = k (x_l - x_lr) + b {rel} + {mass} "
                             "xddot_l over the run)"))
    return lines
