"""The signal generators of :mod:`sea_codegen.sim.signals`: the Sec. 6 chirp, the step and
sine of ``simulate --input`` and the excitations of an identification run."""

from __future__ import annotations

import numpy as np
import pytest

from sea_codegen.sim.signals import chirp, chirp_label, log_sweep, multisine, sine, step


def test_chirp_sweeps_to_f1_at_the_sweep_time() -> None:
    """Instantaneous frequency (phase of the analytic signal) rises linearly from 0.5 Hz to
    5.5 Hz at the 2 s sweep time, and on at the same rate (Simulink's chirp)."""
    import scipy.signal

    fs = 20_000.0
    t = np.arange(0.0, 4.0, 1.0 / fs)
    phase = np.unwrap(np.angle(scipy.signal.hilbert(chirp(t))))
    f_inst = np.gradient(phase, t) / (2 * np.pi)
    for t0, want in ((1.0, 3.0), (2.0, 5.5), (3.0, 8.0)):
        i = int(t0 * fs)
        assert float(np.median(f_inst[i - 200:i + 200])) == pytest.approx(want, rel=0.01)
    assert np.max(np.abs(chirp(t))) == pytest.approx(5.0, rel=1e-6)
    # the label simulate prints gives what the run applies (it said 0.5-5.5 Hz for any run)
    assert chirp_label(4.0) == ("chirp 0.5-10.5 Hz (Sec. 6: 0.5-5.5 Hz in 2 s, rising on "
                                "at 2.5 Hz/s)")
    assert chirp_label(20.0).startswith("chirp 0.5-50.5 Hz (")
    assert chirp_label(1.0).startswith("chirp 0.5-3 Hz (")


def test_excitation_signals() -> None:
    T = 20.0
    t = np.arange(20000) * 1e-3
    r = multisine(5.0, 0.5, 50.0, T, seed=3)(t)
    assert np.sqrt(np.mean(r**2)) == pytest.approx(5.0, rel=1e-6)
    spec = np.abs(np.fft.rfft(r)) / len(t)
    f = np.fft.rfftfreq(len(t), 1e-3)
    inband = (f >= 0.5) & (f <= 50.0)
    assert np.all(spec[~inband] < 1e-9) and np.ptp(spec[inband]) < 1e-9  # flat, no leakage
    s = log_sweep(2.0, 1.0, 40.0, T)(t)
    assert np.max(np.abs(s)) <= 2.0 and np.max(np.abs(s)) > 1.99


def test_step_and_sine() -> None:
    t = np.array([0.0, 0.25, 0.4999, 0.5, 1.0])
    assert np.array_equal(step(5.0, 0.5)(t), [0.0, 0.0, 0.0, 5.0, 5.0])
    assert np.array_equal(sine(2.0, 1.0)(t), 2.0 * np.sin(2 * np.pi * 1.0 * t))
