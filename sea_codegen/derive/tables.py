"""The paper's printed tables: Table 2 (Sec. 6), the simulation results.

Transcribed here once, apart from the equations of :mod:`sea_codegen.derive.paper` (which
re-exports it), because the run that reproduces it (``sea-codegen simulate --table2``)
prints it next to its own and otherwise needs no SymPy.
"""

from __future__ import annotations


def table2() -> dict[tuple[str, str], tuple[float, float, float]]:
    """Table 2 as printed: ``{(case, controller): (k_err, b_err, M_err)}`` in %, errors
    against k_des, the desired damping (B_l for the pure spring, b_des for Voigt) and M_l."""
    return {
        ("0.5k", "BIC"): (-0.15, 20.5, -0.24),
        ("0.5k", "BIC-AF"): (-13.00, -12.84, -0.59),
        ("0.5k", "SEFF"): (0.60, -17.76, 16.43),
        ("k", "BIC"): (-0.25, -0.49, -2.84),
        ("k", "BIC-AF"): (-0.25, -0.49, -2.84),
        ("k", "SEFF"): (-0.36, -8.06, -0.95),
        ("2k", "BIC-AF"): (5.97, 26.43, -12.10),
        ("2k", "SEFF"): (-0.62, -14.00, -13.21),
        ("0.5k,0.5Bl", "BIC"): (-0.15, 275.38, -1.87),
        ("0.5k,0.5Bl", "BIC-AF"): (-12.97, 208.74, -2.29),
        ("0.5k,0.5Bl", "SEFF"): (-0.06, -5.38, 7.82),
        ("2k,2Bl", "BIC-AF"): (6.03, 98.03, -17.78),
        ("2k,2Bl", "SEFF"): (0.08, -11.93, -5.81),
    }
