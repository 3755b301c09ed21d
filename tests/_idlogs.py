"""Logs for the identification tests (tests/test_identify.py, tests/test_identify_logs.py):
the recommended experiment simulated in closed loop, an open-loop log from the plant's own
ZOH, and a CSV writer."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import numpy.typing as npt

from sea_codegen.analysis.identify.result import Identification
from sea_codegen.analysis.traces import write_traces_csv
from sea_codegen.design import Controller, Design, Hardware
from sea_codegen.numeric.gains import default_tuning
from sea_codegen.params import FIELDS, SeaParams
from sea_codegen.plant import numeric_plant, zoh
from sea_codegen.sim.loop import spectral_radius
from sea_codegen.sim.run import Scenario, SimResult, simulate
from sea_codegen.sim.signals import multisine

Array = npt.NDArray[np.float64]
SIM = SeaParams.preset("simulation")
RMS, BAND, DURATION = 5.0, (0.5, 50.0), 20.0
"""The recommended excitation (docs/identification.md): 5 N RMS multisine, 0.5-50 Hz, 20 s."""


def identification_design(guess: SeaParams) -> Design:
    """The stabilising loop of the experiment: SEFF at k_des = k, motor mode at 10 Hz,
    built from the guess."""
    P, D = default_tuning(guess, 10.0)
    return Design(guess, Controller(law="seff-spring", k_des=guess.k, P=P, D=D))


def excitation_run(plant: SeaParams, guess: SeaParams | None = None,
                   duration: float = DURATION, rms: float = RMS,
                   band: tuple[float, float] = BAND, seed: int = 0,
                   hardware: Hardware | None = None) -> tuple[Design, SimResult]:
    """The recommended experiment on ``plant`` (free load, a random-phase multisine added to
    the motor force of the loop built from ``guess``), NumPy backend; ``hardware``: the
    bench's delay, force loop and friction (the design's ``[hardware]``, simulated)."""
    design = identification_design(plant if guess is None else guess)
    if hardware is not None:
        design = design.replace(hardware=hardware)
    scenario = Scenario(plant=plant, duration=duration, force=lambda t: np.zeros_like(t),
                        motor_force=multisine(rms, *band, duration, seed), seed=seed)
    return design, simulate(design, scenario, "numpy")


def write_run(path: Path, plant: SeaParams, **kw: object) -> Path:
    """:func:`excitation_run` written as ``simulate --csv`` writes it."""
    design, res = excitation_run(plant, **kw)  # type: ignore[arg-type]
    assert res.stable
    return write_traces_csv(path, res, design)


def random_actuator(rng: np.random.Generator) -> tuple[SeaParams, SeaParams]:
    """A random actuator (log-uniform: M_m 0.5-3 kg, B_m 1-30 N s/m, M_l 0.15-1 kg, B_l
    1-15 N s/m, k 1500-8000 N/m) and a guess within ±10 % on which the experiment's loop
    is stable on the true actuator."""
    lo = {"M_m": 0.5, "B_m": 1.0, "M_l": 0.15, "B_l": 1.0, "k": 1500.0}
    hi = {"M_m": 3.0, "B_m": 30.0, "M_l": 1.0, "B_l": 15.0, "k": 8000.0}
    p = SeaParams(**{n: float(math.exp(rng.uniform(math.log(lo[n]), math.log(hi[n]))))
                     for n in FIELDS})
    while True:
        guess = p.scaled(**{n: float(rng.uniform(0.9, 1.1)) for n in FIELDS})
        if spectral_radius(identification_design(guess), p) < 0.999:
            return p, guess


def random_bench(rng: np.random.Generator, friction: bool) -> Hardware:
    """A random bench: a delay of 0-1 ms, a force loop of 300-3000 Hz (log-uniform) and,
    if ``friction``, Coulomb friction on the motor of 2-15 % of the excitation's RMS."""
    return Hardware(delay=float(rng.uniform(0.0, 1e-3)),
                    force_bandwidth=float(np.exp(rng.uniform(np.log(300), np.log(3000)))),
                    coulomb_m=float(rng.uniform(0.02, 0.15)) * RMS if friction else 0.0)


def inside(r: Identification, plant: SeaParams, hw: Hardware) -> dict[str, bool]:
    """Which true values lie in their 95 % intervals (the five and the fitted bench's)."""
    return {n: miss(r, n, value(plant, hw, n)) == 0.0 for n in (*FIELDS, *r.bench)}


def value(plant: SeaParams, hw: Hardware, name: str) -> float:
    """The true value of ``name``: one of the five parameters or of the bench's."""
    return float(getattr(plant if name in FIELDS else hw, name))


def miss(r: Identification, name: str, true: float) -> float:
    """How far ``true`` lies outside the 95 % interval of ``name``, in that interval's
    half-widths on its side (0 inside; a half-width's distance from the estimate is 1, so
    a miss by more than a few is a tight interval around a wrong value)."""
    lo, hi = r.interval(name)
    if lo <= true <= hi:
        return 0.0
    est = float(r.bench[name] if name in r.bench else getattr(r.params, name))
    edge = hi if true > hi else lo
    return abs(true - est) / abs(edge - est) if edge != est else math.inf


def open_loop(plant: SeaParams, u: Array, Ts: float = 1e-3, seed: int = 0,
              encoder_step: float = 1e-7, accel_variance: float = 0.006,
              gravity: float = 0.0) -> dict[str, Array]:
    """An open-loop run: ``u`` held over each sample on ``plant`` (the plant's own ZOH,
    :func:`sea_codegen.plant.zoh`), a constant gravity ``gravity`` [m/s²] on both masses
    (1), the encoder quantised, the accelerometers noisy. Columns t, u, x_m, a_l (4), x_l
    (true) and a_r (3)."""
    Phi, Gam = zoh(plant, Ts, ("u", "a_g"))
    x = np.zeros(4)
    xs = np.empty((len(u), 4))
    for i, ui in enumerate(u):
        xs[i] = x
        x = Phi @ x + Gam[:, 0] * ui + Gam[:, 1] * gravity
    rng = np.random.default_rng(seed)
    sd = math.sqrt(accel_variance)
    # (2), (4): a_l = xddot_l + a_g = C_2 x (no f_ext); (3): a_r = a_g + v_r
    a = xs @ numeric_plant(plant).C[1] + rng.normal(0.0, sd, len(u))
    x_m = encoder_step * np.round(xs[:, 1] / encoder_step) if encoder_step > 0 else xs[:, 1]
    return {"t": np.arange(len(u)) * Ts, "u": np.asarray(u, dtype=np.float64), "x_m": x_m,
            "a_l": a, "x_l": xs[:, 3], "a_r": gravity + rng.normal(0.0, sd, len(u))}


UNITS = {"t": "s", "u": "N", "x_m": "m", "a_l": "m/s^2", "x_l": "m", "f_ext": "N",
         "a_r": "m/s^2", "x_m_enc": "m", "tau_s": "N"}


def write_log(path: Path, columns: dict[str, Array], units: dict[str, str] | None = None
              ) -> Path:
    """A CSV log: header ``name [unit]`` (``units`` override, "" for none), rows repr."""
    u = {**UNITS, **(units or {})}
    names = list(columns)
    head = [f"{n} [{u[n]}]" if u.get(n) else n for n in names]
    data = np.column_stack([columns[n] for n in names])
    with path.open("w", encoding="utf-8") as fh:
        fh.write(",".join(head) + "\n")
        for row in data:
            fh.write(",".join(repr(float(v)) for v in row) + "\n")
    return path


def read_columns(path: Path) -> dict[str, Array]:
    """The columns of a log by bare name."""
    from sea_codegen.analysis.traces import read_traces

    return read_traces(path)
