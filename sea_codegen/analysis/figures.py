"""Figures of the Sec. 6 reproduction (Fig. 4, the rendered impedance).

* :func:`ellipsoid_figure` — Fig. 4: ``f_ext`` against ``x_l`` for each case and controller
  (its legend entries: :func:`ellipsoid_labels`).
* :func:`bode_figure` — the impedance the *implemented sampled loop* renders, against the
  target :math:`M_l s + b + k_{des}/s`.

:mod:`sea_codegen.analysis.reproduce` writes them with Table 2. The rendered impedance is
computed analytically by :func:`sea_codegen.sim.loop.sampled_impedance` (the sampled
closed loop driven by a
sinusoidal force, exactly integrated), not fitted from the simulation;
``tests/test_figures.py`` checks it against the simulation of a sine (ideal sensors).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from sea_codegen.analysis.table2 import CONTROLLERS, TABLE2_CASES, Table2Row
from sea_codegen.numeric.design import Design
from sea_codegen.params import SeaParams
from sea_codegen.sim import run as sim
from sea_codegen.sim.loop import sampled_impedance

Array = npt.NDArray[np.float64]
CArray = npt.NDArray[np.complex128]

COLORS: dict[str, str] = {"BIC": "black", "BIC-AF": "red", "SEFF": "green"}
"""Line colour of each controller (as Fig. 4 of the paper)."""

CASE_TITLES: dict[str, str] = {
    "0.5k": r"$k_{des} = 0.5k$",
    "k": r"$k_{des} = k$",
    "2k": r"$k_{des} = 2k$",
    "0.5k,0.5Bl": r"$k_{des} = 0.5k,\ b_{des} = 0.5B_l$",
    "2k,2Bl": r"$k_{des} = 2k,\ b_{des} = 2B_l$",
}

_SHORT = {"BIC": "bic", "BIC-AF": "af", "SEFF": "seff"}


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def target_impedance(design: Design, omegas: Array) -> CArray:
    """:math:`M_l s + b + k_{des}/s` at :math:`s = j\\omega` with ``b`` the damping Table 2
    measures against (``b_des``, or ``B_l`` for a pure spring): the SymPy target of
    :func:`sea_codegen.derive.seff.target_impedance`, evaluated."""
    import sympy as sp

    from sea_codegen import model as m
    from sea_codegen.derive.seff import target_impedance as target

    c = design.require_controller()
    params = design.sea
    b = params.B_l if c.b_des is None else c.b_des
    fn = sp.lambdify((m.M_l, m.k_des, m.b_des, m.s), target(damping=m.b_des), "numpy")
    s = 1j * np.asarray(omegas, dtype=float)
    return np.asarray(fn(params.M_l, c.k_des, b, s), dtype=np.complex128)


# ---------------------------------------------------------------------------------------
# Figures
# ---------------------------------------------------------------------------------------
def _case_axes(plt: Any, title: str) -> tuple[Any, list[Any]]:
    fig, axs = plt.subplots(2, 3, figsize=(15, 8.5))
    fig.suptitle(title)
    return fig, list(axs.ravel())


def ellipsoid_labels(runs: Mapping[str, sim.SimResult], params: SeaParams
                     ) -> dict[str, str]:
    """The legend entries of :func:`ellipsoid_figure`: for each run ``"case/kind"`` of
    ``runs`` the stiffness it identifies (:func:`sea_codegen.sim.run.identify`) or
    ``"kind: unstable"``, and for every Table-2 case ``"case/desired"`` its k_des."""
    labels: dict[str, str] = {}
    for case, kf, _bf in TABLE2_CASES:
        for kind in CONTROLLERS:
            res = runs.get(f"{case}/{kind}")
            if res is None:
                continue
            if res.stable:
                ident = sim.identify(res)
                labels[f"{case}/{kind}"] = f"{kind}: $k_{{{_SHORT[kind]}}}$ = {ident.k:.0f} N/m"
            else:
                labels[f"{case}/{kind}"] = f"{kind}: unstable"
        labels[f"{case}/desired"] = f"desired: $k_{{des}}$ = {kf * params.k:.0f} N/m"
    return labels


def ellipsoid_figure(runs: Mapping[str, sim.SimResult], params: SeaParams,
                     path: Path) -> Path:
    """Fig. 4: one panel per Table-2 case, ``f_ext`` [N] against ``x_l`` [mm] for BIC
    (black), BIC-AF (red) and SEFF (green), desired stiffness dashed blue; the legend gives
    the stiffness each run identifies (:func:`ellipsoid_labels`)."""
    plt = _pyplot()
    labels = ellipsoid_labels(runs, params)
    fig, axs = _case_axes(plt, "Impedance ellipsoids (Sec. 6, Fig. 4): 5 N chirp 0.5-5.5 Hz,"
                          " 4 s; (a) pure spring, (b) Voigt model")
    panels = [axs[0], axs[1], axs[2], axs[3], axs[4]]
    for ax, (case, kf, bf) in zip(panels, TABLE2_CASES, strict=True):
        k_des = kf * params.k
        xmax = 0.0
        for kind in CONTROLLERS:
            res = runs.get(f"{case}/{kind}")
            if res is None:
                continue
            ok = np.all(np.isfinite(res.x), axis=1)
            x_mm = 1e3 * res.x[ok, 3]
            ax.plot(x_mm, res.f_ext[ok], color=COLORS[kind], lw=0.8,
                    label=labels[f"{case}/{kind}"])
            if x_mm.size:
                xmax = max(xmax, float(np.max(np.abs(x_mm))))
        xmax = xmax or 1.0
        xl = np.array([-xmax, xmax])
        ax.plot(xl, -k_des * xl * 1e-3, "b--", lw=1.5, label=labels[f"{case}/desired"])
        title = CASE_TITLES.get(case, case)
        if bf is not None:
            title += f"  ($b_{{des}}$ = {bf * params.B_l:.3g} N s/m)"
        ax.set_title(("(a) " if bf is None else "(b) ") + title)
        ax.set_xlabel("load position $x_l$ [mm]")
        ax.set_ylabel("external force $f_{ext}$ [N]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="upper right")
    axs[5].axis("off")
    axs[5].text(0.02, 0.95, _ellipsoid_note(params), va="top", fontsize=9,
                transform=axs[5].transAxes, family="monospace")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _ellipsoid_note(params: SeaParams) -> str:
    return ("black: BIC   red: BIC-AF   green: SEFF\n"
            "dashed blue: desired stiffness\n"
            "             f_ext = -k_des x_l\n\n"
            "k in the legends: least squares\n"
            "  -f_ext = k x_l + b xdot_l + M xddot_l\n"
            "  over the whole run (true states)\n\n"
            f"k   = {params.k:g} N/m\n"
            f"B_l = {params.B_l:g} N s/m\n"
            f"M_l = {params.M_l:g} kg\n"
            "BIC only for k_des <= k (as Table 2)")


def bode_figure(rows: Sequence[Table2Row], path: Path) -> Path:
    """Magnitude [N s/m, dB re 1 N s/m] and phase [deg] of the impedance the sampled loop
    renders (:func:`sea_codegen.sim.loop.sampled_impedance`) for each case and controller,
    target :math:`M_l s + b + k_{des}/s` dashed blue, from 0.1 Hz to the Nyquist
    frequency."""
    plt = _pyplot()
    Ts = rows[0].design.Ts
    cases = [c for c, _, _ in TABLE2_CASES]
    fig, axs = plt.subplots(2, len(cases), figsize=(19, 7.5), sharex=True)
    f = np.logspace(-1, math.log10(0.5 / Ts), 400)
    f[-1] = 0.5 / Ts * (1 - 1e-9)
    w = 2 * np.pi * f
    for j, case in enumerate(cases):
        mag_ax, ph_ax = axs[0, j], axs[1, j]
        design0: Design | None = None
        for r in rows:
            if r.case != case:
                continue
            design0 = r.design
            I = sampled_impedance(r.design, w)
            mag_ax.semilogx(f, 20 * np.log10(np.abs(I)), color=COLORS[r.controller], lw=1.2,
                            label=r.controller)
            ph_ax.semilogx(f, np.degrees(np.angle(I)), color=COLORS[r.controller], lw=1.2)
        if design0 is None:
            continue
        T = target_impedance(design0, w)
        mag_ax.semilogx(f, 20 * np.log10(np.abs(T)), "b--", lw=1.5, label="target")
        ph_ax.semilogx(f, np.degrees(np.angle(T)), "b--", lw=1.5)
        mag_ax.set_title(CASE_TITLES.get(case, case))
        mag_ax.set_ylabel("|I| [dB re 1 N s/m]")
        ph_ax.set_ylabel("phase of I [deg]")
        ph_ax.set_xlabel("frequency [Hz]")
        ph_ax.set_ylim(-200, 200)
        ph_ax.set_yticks([-180, -90, 0, 90, 180])
        for ax in (mag_ax, ph_ax):
            ax.grid(True, which="both", alpha=0.3)
            ax.axvline(0.5 / Ts, color="gray", lw=0.8, ls=":")
        mag_ax.legend(fontsize=8)
    fig.suptitle("Rendered impedance I(jw) = -F_ext / (jw X_l) of the sampled loop "
                 f"(Ts = {Ts * 1e3:g} ms, up to Nyquist {0.5 / Ts:g} Hz) vs target "
                 "M_l s + b + k_des/s (dashed)")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
