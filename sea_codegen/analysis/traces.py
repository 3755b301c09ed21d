"""The traces of one simulated run: a CSV log at the controller ticks and a figure.

* :func:`trace_columns` / :func:`write_traces_csv` — the log of ``sea-codegen simulate
  --csv``: one header line naming each column and its unit, ``name [unit]`` separated by
  commas, then one row per controller tick (floats written with ``repr``, so they read back
  exactly; ``nan`` where a value does not exist, e.g. after a divergence). The columns
  (:data:`SEFF_COLUMNS`, :data:`BIC_COLUMNS`)::

      t [s], f_ext [N], x_m [m], x_l [m], xdot_l [m/s], u [N], x_m_enc [m],
      a_l [m/s^2], f_ext_hat [N]               (SEFF, the paper's sensors)
      ... u [N], x_m_enc [m], x_l_enc [m], tau_s [N], f_ext_hat [N]
                                               (SEFF, another sensor set: its y in order)
      ... x_m_enc [m], x_l_enc [m]             (BIC, BIC-AF: the load encoder, no estimate)

  ``x_m, x_l, xdot_l`` are the true plant states, ``x_m_enc``, ``a_l`` / ``x_l_enc`` /
  ``tau_s`` the sensor values the step read at that tick, ``u`` the motor force it applied
  over the next sample, ``f_ext_hat`` the Kalman filter's external-force estimate (the 5th
  entry of the step's ``x_post``). :func:`read_traces` reads a log back by column name.
  A rotary joint's log names and units follow its kind (:func:`columns`)::

      t [s], tau_ext [N m], theta_m [rad], theta_l [rad], omega_l [rad/s], u [N m],
      theta_m_enc [rad], alpha_l [rad/s^2], tau_ext_hat [N m]
* :func:`traces_figure` — the time traces (f_ext and its estimate, x_l, u) and the
  force–displacement loop (f_ext against x_l) with the target line
  :math:`f_{ext} = -k_{des} x_l`.

matplotlib (Agg backend) is imported on first use, as in :mod:`sea_codegen.analysis.figures`.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from sea_codegen.design import Design
from sea_codegen.kinds import KINDS, LINEAR, ActuatorKind
from sea_codegen.sensors import PAPER_SENSORS, SENSORS, TANGENTIAL
from sea_codegen.sim.run import SimResult

Array = npt.NDArray[np.float64]


def columns(kind: ActuatorKind, seff: bool, outputs: tuple[str, ...] = PAPER_SENSORS.outputs
            ) -> tuple[tuple[str, str], ...]:
    """(name, unit) of the columns of a log of an actuator of ``kind``, in order, in the
    package's names (the log's header names them in the kind's:
    ``kind.name_of(name)``): SEFF's (``seff``; its readings ``outputs``, the sensor set's
    ``y``, between ``u`` and ``f_ext_hat``) or BIC / BIC-AF's."""
    k = kind
    common = (("t", "s"), ("f_ext", k.force), ("x_m", k.position), ("x_l", k.position),
              ("xdot_l", k.velocity), ("u", k.force))
    if seff:
        quantity = {s.output: s.quantity for s in SENSORS}
        unit = {o: LINEAR.acceleration if o == TANGENTIAL else getattr(k, quantity[o])
                for o in outputs}  # a mounted accelerometer reads m/s^2 (AccelMount)
        return (*common, *((o, unit[o]) for o in outputs),
                ("f_ext_hat", k.force))
    return (*common, ("x_m_enc", k.position), ("x_l_enc", k.position))


SEFF_COLUMNS: tuple[tuple[str, str], ...] = columns(LINEAR, True)
"""(name, unit) of the columns of a SEFF log of the paper's sensors, in order."""
BIC_COLUMNS: tuple[tuple[str, str], ...] = columns(LINEAR, False)
"""(name, unit) of the columns of a BIC / BIC-AF log, in order."""


def trace_columns(res: SimResult, design: Design) -> list[tuple[str, str, Array]]:
    """The columns of the log of ``res`` (a run of ``design``): (name, unit, values (n,))
    in the order of :func:`columns` (:data:`SEFF_COLUMNS` or :data:`BIC_COLUMNS` for a
    linear actuator), then ``x_lr [m]`` for a run with a position reference; names and
    units in the actuator kind's (``theta_m [rad]``, ...)."""
    seff = design.require_controller().is_seff
    kind = design.sea.kind
    values: dict[str, Array] = {
        "t": res.t, "f_ext": res.f_ext, "x_m": res.x[:, 1], "x_l": res.x[:, 3],
        "xdot_l": res.x[:, 2], "u": res.u,
    }
    values |= {name: res.y[:, j] for j, name in enumerate(res.outputs)}
    if seff:
        x_hat = res.x_hat if res.x_hat is not None else np.full((len(res.t), 5), np.nan)
        values["f_ext_hat"] = x_hat[:, 4]
        names = columns(kind, seff, res.outputs)
    else:
        names = columns(kind, seff)
    if res.x_lr is not None:
        values["x_lr"] = res.x_lr[:, 0]
        names = (*names, ("x_lr", kind.position))
    return [(kind.name_of(name), unit, np.asarray(values[name], dtype=np.float64))
            for name, unit in names]


def _header(cols: Sequence[tuple[str, str]]) -> str:
    """The header line of a log of the columns (name, unit), without the line end."""
    return ",".join(f"{name} [{unit}]" for name, unit in cols)


def is_trace_log(path: str | Path) -> bool:
    """Whether the file at ``path`` is a log :func:`write_traces_csv` wrote: its header
    begins with the columns every log has (``t`` to ``u``, in the names of either actuator
    kind). A rig's log (``t, u, x_m, a_l``, ...) or any other file is not."""
    try:
        with Path(path).open(encoding="utf-8") as fh:
            first = fh.readline()
    except (OSError, UnicodeDecodeError):
        return False
    return any(first.startswith(_header([(k.name_of(n), u) for n, u in columns(k, False)[:6]])
                                + ",") for k in KINDS.values())


def write_traces_csv(path: str | Path, res: SimResult, design: Design) -> Path:
    """Write the log of ``res`` (see the module) to ``path``; return the path."""
    out = Path(path)
    cols = trace_columns(res, design)
    data = np.column_stack([v for _, _, v in cols])
    with out.open("w", encoding="utf-8", newline="") as fh:
        fh.write(_header([(name, unit) for name, unit, _ in cols]) + "\n")
        for row in data:
            fh.write(",".join(repr(float(v)) for v in row) + "\n")
    return out


def column_name(header: str) -> tuple[str, str | None]:
    """``"x_l [m]"`` → ``("x_l", "m")``; ``"t"`` → ``("t", None)``."""
    text = header.strip()
    if text.endswith("]") and "[" in text:
        name, _, unit = text[:-1].partition("[")
        return name.strip(), unit.strip()
    return text, None


def read_traces(path: str | Path) -> dict[str, Array]:
    """Read a log written by :func:`write_traces_csv` (any CSV with a ``name [unit]``
    header): column name → values (n,).

    Raises
    ------
    ValueError
        For an empty file, a row of the wrong length or a value that is not a number.
    """
    with Path(path).open(encoding="utf-8", newline="") as fh:
        rows = list(csv.reader(fh))
    if not rows:
        raise ValueError(f"{path}: empty file")
    names = [column_name(h)[0] for h in rows[0]]
    body = [r for r in rows[1:] if r]
    for i, r in enumerate(body, start=2):
        if len(r) != len(names):
            raise ValueError(f"{path}: line {i} has {len(r)} fields, the header {len(names)}")
    data = np.array([[float(v) for v in r] for r in body], dtype=np.float64).reshape(
        len(body), len(names))
    return {name: data[:, j] for j, name in enumerate(names)}


# ---------------------------------------------------------------------------------------
# Figure
# ---------------------------------------------------------------------------------------
def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def traces_title(design: Design) -> str:
    """The title of :func:`traces_figure`: law, k_des (b_des), P, D."""
    c = design.require_controller()
    u = design.sea.kind
    parts = [f"{c.kind} ({c.law}): k_des = {c.k_des:.6g} {u.stiffness}"]
    if c.b_des is not None:
        parts.append(f"b_des = {c.b_des:.6g} {u.damping}")
    if c.P is not None and c.D is not None:
        parts.append(f"P = {c.P:.6g} {u.stiffness}, D = {c.D:.6g} {u.damping}")
    return ", ".join(parts)


def traces_figure(res: SimResult, design: Design, path: str | Path,
                  subtitle: str = "") -> Path:
    """Draw the run ``res`` of ``design`` into ``path`` (PNG): on the left f_ext (and the
    SEFF estimate f_ext_hat) [N], x_l [mm] and u [N] against t [s]; on the right f_ext
    against x_l with the target line :math:`f_{ext} = -k_{des} x_l` over the data's x_l
    range (with a position reference: x_lr drawn too, and the loop against
    :math:`x_l - x_{lr}`, the virtual spring's stretch). ``subtitle`` is added under the
    title (e.g. the input and the identified k)."""
    plt = _pyplot()
    c = design.require_controller()
    u = design.sea.kind
    tex = u.tex
    ok = np.all(np.isfinite(res.x), axis=1)
    t, x_mm = res.t[ok], 1e3 * res.x[ok, 3]
    fig = plt.figure(figsize=(13, 7.5))
    grid = fig.add_gridspec(3, 2, width_ratios=(1.6, 1.0))
    ax_f = fig.add_subplot(grid[0, 0])
    ax_x = fig.add_subplot(grid[1, 0], sharex=ax_f)
    ax_u = fig.add_subplot(grid[2, 0], sharex=ax_f)
    ax_loop = fig.add_subplot(grid[:, 1])
    ax_f.plot(t, res.f_ext[ok], color="black", lw=1.0, label=tex("$f_{ext}$ (applied)"))
    if c.is_seff and res.x_hat is not None:
        ax_f.plot(t, res.x_hat[ok, 4], color="green", lw=0.8, alpha=0.8,
                  label=tex(r"$\hat f_{ext}$ (Kalman filter)"))
    ax_f.set_ylabel(f"external {u.force_word} [{u.force}]")
    ax_x.plot(t, x_mm, color="tab:blue", lw=1.0, label=tex("$x_l$ (true)"))
    if res.x_lr is not None:
        ax_x.plot(t, 1e3 * res.x_lr[ok, 0], color="tab:orange", lw=1.0, ls="--",
                  label=tex("$x_{lr}$ (reference)"))
        x_mm = x_mm - 1e3 * res.x_lr[ok, 0]
    ax_x.set_ylabel(f"load {u.position_word} [{u.milli}]")
    ax_u.plot(t, res.u[ok], color="tab:red", lw=0.8, label=tex("$u = f_m$ (applied)"))
    ax_u.set_ylabel(f"motor {u.force_word} [{u.force}]")
    ax_u.set_xlabel("time t [s]")
    for ax in (ax_f, ax_x, ax_u):
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="upper right")
    ax_loop.plot(x_mm, res.f_ext[ok], color="green" if c.is_seff else "red", lw=0.8,
                 label=f"{c.kind}: run")
    if x_mm.size and math.isfinite(float(np.max(np.abs(x_mm)))):
        lo, hi = float(np.min(x_mm)), float(np.max(x_mm))
        if hi - lo <= 0:
            lo, hi = lo - 1.0, hi + 1.0
        xl = np.array([lo, hi])
        ax_loop.plot(xl, -c.k_des * 1e-3 * xl, "b--", lw=1.5,
                     label=tex(f"target $f_{{ext}} = -k_{{des}} x_l$ ({c.k_des:.6g} "
                               f"{u.stiffness})" if res.x_lr is None else "target $f_{ext} = "
                               f"-k_{{des}}(x_l - x_{{lr}})$ ({c.k_des:.6g} {u.stiffness})"))
    stretch = "stretch" if u.linear else "twist"
    ax_loop.set_xlabel(tex(f"load {u.position_word} $x_l$ [{u.milli}]" if res.x_lr is None
                           else f"spring {stretch} $x_l - x_{{lr}}$ [{u.milli}]"))
    ax_loop.set_ylabel(tex(f"external {u.force_word} $f_{{ext}}$ [{u.force}]"))
    ax_loop.set_title(f"{u.force_word}-{'displacement' if u.linear else 'angle'} loop")
    ax_loop.grid(True, alpha=0.3)
    ax_loop.legend(fontsize=8, loc="upper right")
    title = traces_title(design)
    if not res.stable:
        title += "  (UNSTABLE run)"
    fig.suptitle(title + (f"\n{subtitle}" if subtitle else ""))
    fig.tight_layout()
    out = Path(path)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
