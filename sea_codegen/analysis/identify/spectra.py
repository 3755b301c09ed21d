"""The non-parametric side of the identification: Welch spectra of a log, its excited band,
the checks that the data can identify the actuator, and the initial guess.

* :func:`spectra` — Welch (cross-)spectral densities of the inputs ``w = [u(, f_ext)]`` and
  the outputs (Hann window, linear detrend per segment, 50 % overlap), the multiple
  coherence of each output with the inputs;
* :func:`informative_bins` — the bins where the inputs carry power (within 40 dB of their
  peak) and both ``x_m`` and ``a_l`` follow them (coherence >= 0.9); with the checks that
  refuse a load that does not move, a motor that does not move, an excitation too narrow,
  and an accelerometer inconsistent with the encoder (wrong units);
* :func:`initial_guess` — the five parameters from the equation error of (1) in the
  frequency domain: with the cross-spectra :math:`S_{\\cdot r}` of each signal with a
  reference input r (f_ext when logged: it is exogenous; else u), the motor and load
  equations of (1), :math:`x_l = -a_l/\\omega^2`,

  .. math::

     Z S_{ur} = (k - M_m\\omega^2 + j\\omega B_m) S_{x_m r} + \\tfrac{k}{\\omega^2} S_{a_l r},
     \\qquad
     (k - M_l\\omega^2 + j\\omega B_l) S_{a_l r} + k\\omega^2 S_{x_m r} = \\omega^2 S_{fr},

  are linear in the parameters (``Z`` the ZOH's response: the logged u is held over the
  sample); solved by least squares over the informative bins, motor side first, each row
  weighted by :math:`1/\\sqrt{|Z S_{ur}|}` (between equal weight per bin and weight by
  power: a chirp's weak bins are spoilt by leakage from its strong ones);

The figure of the measured against the fitted responses is in
:mod:`sea_codegen.analysis.identify.figure`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import scipy.signal

from sea_codegen.analysis.identify.log import IdLog
from sea_codegen.errors import IdentificationError

Array = npt.NDArray[np.float64]
CArray = npt.NDArray[np.complex128]

COHERENCE_MIN = 0.9
"""The coherence an output needs in a bin for the bin to count as informative."""
MOVING_MIN = 0.5
"""The median coherence over the excited band below which an output "does not move"."""
BAND_DB = 40.0
"""The excited band: where the inputs' power is within this many dB of its peak."""
MIN_BINS = 4
MIN_SPAN = 2.0
"""The fewest informative bins, and the least ratio of their highest to lowest frequency."""


@dataclass(frozen=True)
class Spectra:
    """Welch estimates of one stretch of a log.

    Attributes
    ----------
    f : numpy.ndarray
        (n_f,) [Hz] the bins (DC left out).
    inputs, outputs : tuple of str
        ``("u",)`` or ``("u", "f_ext")``; the output names of the log.
    S_ww : numpy.ndarray
        (n_f, n_in, n_in) input cross-spectra [N²/Hz].
    S_yw : numpy.ndarray
        (n_f, n_out, n_in) output-input cross-spectra.
    S_yy : numpy.ndarray
        (n_f, n_out) output auto-spectra.
    coherence : numpy.ndarray
        (n_f, n_out) multiple coherence of each output with the inputs, in [0, 1].
    nperseg : int
        Samples per segment.
    """

    f: Array
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    S_ww: CArray
    S_yw: CArray
    S_yy: Array
    coherence: Array
    nperseg: int

    def input_psd(self) -> Array:
        """(n_f,) the inputs' summed power spectral density [N²/Hz]."""
        return np.asarray(np.einsum("fii->f", self.S_ww).real)


def _fill(v: Array) -> Array:
    """NaN (left-out samples) replaced by linear interpolation, for the spectra only."""
    ok = np.isfinite(v)
    if ok.all():
        return v
    idx = np.arange(len(v))
    return np.interp(idx, idx[ok], v[ok])


def segment_length(n: int) -> int:
    """Welch segment: the power of two nearest n/4 (about 7 averages with the overlap),
    within [256, 16384] and <= n."""
    return int(min(n, max(256, min(16384, 2 ** round(math.log2(max(n / 4, 1)))))))


def spectra(log: IdLog, stop: int | None = None) -> Spectra:
    """Welch spectra of the first ``stop`` samples of ``log`` (default all)."""
    stop = log.n if stop is None else stop
    w = [log.u[:stop]] + ([log.f_ext[:stop]] if log.f_ext is not None else [])
    names = tuple(log.outputs)
    y = [_fill(log.outputs[o][:stop]) for o in names]
    nper = segment_length(stop)
    fs = 1.0 / log.Ts

    def csd(a: Array, b: Array) -> tuple[Array, CArray]:
        f, s = scipy.signal.csd(a, b, fs=fs, window="hann", nperseg=nper, detrend="linear")
        return f, s

    f_all, _ = csd(w[0], w[0])
    keep = f_all > 0
    ni, no = len(w), len(y)
    S_ww = np.empty((int(keep.sum()), ni, ni), dtype=np.complex128)
    S_yw = np.empty((int(keep.sum()), no, ni), dtype=np.complex128)
    S_yy = np.empty((int(keep.sum()), no))
    for i in range(ni):
        for j in range(ni):
            S_ww[:, i, j] = csd(w[i], w[j])[1][keep]  # E[conj(W_i) W_j]
        for o in range(no):
            S_yw[:, o, i] = csd(w[i], y[o])[1][keep]
    for o in range(no):
        S_yy[:, o] = csd(y[o], y[o])[1][keep].real
    coh = np.empty_like(S_yy)
    for b in range(len(S_yy)):
        inv = np.linalg.pinv(S_ww[b], rcond=1e-10)
        for o in range(no):
            s = S_yw[b, o]
            coh[b, o] = float((s.conj() @ inv @ s).real) / max(S_yy[b, o], 1e-300)
    return Spectra(f=f_all[keep], inputs=("u",) + (("f_ext",) if ni == 2 else ()),
                   outputs=names, S_ww=S_ww, S_yw=S_yw, S_yy=S_yy,
                   coherence=np.clip(coh, 0.0, 1.0), nperseg=nper)


def excited(sp: Spectra, Ts: float) -> npt.NDArray[np.bool_]:
    """The bins of the excited band: the inputs' PSD within :data:`BAND_DB` of its peak,
    below a quarter of the sampling rate."""
    p = sp.input_psd()
    return np.asarray((p >= float(np.max(p)) * 10 ** (-BAND_DB / 10)) & (sp.f < 0.25 / Ts))


def load_output(sp: Spectra) -> str:
    """The load-side output the checks and the initial guess read: the accelerometer's
    ``a_l`` when logged, else the load encoder's ``x_l``, else the torque sensor's
    ``tau_s``, else the gyroscope's ``xdot_l``."""
    return next(o for o in ("a_l", "x_l", "tau_s", "xdot_l") if o in sp.outputs)


def informative_bins(sp: Spectra, Ts: float) -> npt.NDArray[np.bool_]:
    """The bins the initial guess uses (excited, both x_m and the load output
    (:func:`load_output`: a_l, x_l or tau_s) coherent with the inputs,
    :data:`COHERENCE_MIN`), after the identifiability checks.

    Raises
    ------
    IdentificationError
        If the inputs are constant (no excitation); if a_l (the load does not move) or x_m
        (the motor does not move) follows the inputs at fewer than :data:`MIN_BINS`
        frequencies of the excited band, if the bins where both do are fewer than that or
        span less than :data:`MIN_SPAN` x in frequency, or if a_l disagrees with the second
        derivative of x_m (units).
    """
    p = sp.input_psd()
    if not float(np.max(p, initial=0.0)) > 0:  # all zero, or NaN
        inputs = " and ".join(sp.inputs)
        raise IdentificationError(
            f"no excitation: {inputs} {'is' if len(sp.inputs) == 1 else 'are'} constant over "
            "the log (an all-zero u column?); identification needs the motor force to vary, "
            "e.g. a random motor force over 0.5-50 Hz (docs/identification.md)")
    band = excited(sp, Ts)
    where = f"{sp.f[band][0]:.3g}-{sp.f[band][-1]:.3g} Hz" if band.any() else "no band"
    load = load_output(sp)
    coherent = {o: band & (sp.coherence[:, sp.outputs.index(o)] >= COHERENCE_MIN)
                for o in ("x_m", load)}
    sensor = {"a_l": "the accelerometer", "x_l": "the load encoder",
              "tau_s": "the torque sensor"}[load]
    for o, what in ((load, "the load does not move with the excitation (is it clamped, or "
                     f"{sensor} not mounted?); M_l, B_l and k need a moving load"),
                    ("x_m", "x_m does not follow u (is u the force applied, in N, and x_m "
                     "the motor's encoder?)")):
        n = int(coherent[o].sum())
        if n < MIN_BINS:
            raise IdentificationError(
                f"{what}: {o} follows the inputs (coherence >= {COHERENCE_MIN}) at {n} of the "
                f"{int(band.sum())} frequencies of the excited band {where} (Welch bins of "
                f"{1 / (sp.nperseg * Ts):.3g} Hz: a band only a few bins wide cannot show it "
                "either; excite a wider band or log longer)")
    good = coherent["x_m"] & coherent[load]
    n, span = int(good.sum()), (float(sp.f[good][-1] / sp.f[good][0]) if good.any() else 1.0)
    if n < MIN_BINS or span < MIN_SPAN:
        got = f"{sp.f[good][0]:.3g}-{sp.f[good][-1]:.3g} Hz" if good.any() else "no band"
        raise IdentificationError(
            f"excitation too narrow: x_m and {load} follow the inputs (coherence >= "
            f"{COHERENCE_MIN}) at {n} frequencies ({got}) of the excited band {where}; the "
            f"five parameters need a band of at least {MIN_SPAN:g}:1 around the spring mode, "
            "e.g. a random motor force over 0.5-50 Hz (docs/identification.md)")
    _check_units(sp, good)
    return good


def _check_units(sp: Spectra, good: npt.NDArray[np.bool_]) -> None:
    """Free load: a_l must be the load's acceleration that x_m implies. By the load equation
    of (1), :math:`-\\omega^2 X_m/A_l = (k - M_l\\omega^2 + j\\omega B_l)/k`, whose real part
    is :math:`1 - (M_l/k)\\omega^2`: fitted over the informative bins, its constant is 1/c
    for an accelerometer reading c times the acceleration (x_m in mm: c = 0.001, a_l in g:
    c = 0.1). Refused when c is determined to 20 % and outside [0.5, 2]. (Only for a log
    with the accelerometer.)"""
    if len(sp.inputs) != 1 or "a_l" not in sp.outputs:
        return
    w = 2 * np.pi * sp.f[good]
    S_x, S_a = sp.S_yw[good, sp.outputs.index("x_m"), 0], sp.S_yw[good, sp.outputs.index("a_l"), 0]
    Q = -(w**2) * S_x / S_a
    weight = 1.0 / np.abs(Q)
    A = np.column_stack([np.ones_like(w), w**2]) * weight[:, None]
    b = Q.real * weight
    sol = np.linalg.lstsq(A, b, rcond=None)[0]
    dof = max(len(w) - 2, 1)
    cov = np.linalg.inv(A.T @ A) * float(np.sum((A @ sol - b) ** 2)) / dof
    alpha, se = float(sol[0]), math.sqrt(float(cov[0, 0]))
    if alpha == 0 or se > 0.2 * abs(alpha):
        return
    c = 1.0 / alpha
    if not 0.5 <= c <= 2.0:
        raise IdentificationError(
            f"a_l reads {c:.3g} x the load acceleration x_m implies (the load equation of (1) "
            f"fitted to a_l/x_m over {sp.f[good][0]:.3g}-{sp.f[good][-1]:.3g} Hz; expected "
            "1): check the units of x_m [m] and a_l [m/s^2] (x_m in mm gives 0.001, a_l in g "
            "about 0.1) and that a_l is the load's accelerometer; with the units right, a "
            "stiff closed loop that feeds back noisy sensors biases this ratio too (up to "
            "2.4 seen): log the experiment under the recipe's gentle loop "
            "(docs/identification.md)")


def initial_guess(sp: Spectra, Ts: float, good: npt.NDArray[np.bool_]) -> Array:
    """[M_m, B_m, M_l, B_l, k] from the equation error of (1) (see the module); a value
    that comes out <= 0 is replaced by a small positive one (the fit refines it). Bins
    below 4 cycles per Welch segment are left out when enough remain: there the window's
    own slope spoils the derivatives of (1) (leakage). Without the accelerometer the
    load's acceleration is that of the load encoder, :math:`S_{a_l} = -\\omega^2 S_{x_l}`;
    with a torque sensor alone, :func:`_torque_guess`."""
    low = sp.f < 4.0 / (sp.nperseg * Ts)
    if int((good & ~low).sum()) >= MIN_BINS:
        good = good & ~low
    f = sp.f[good]
    w = 2 * np.pi * f
    Z = (1 - np.exp(-1j * w * Ts)) / (1j * w * Ts)
    # the reference: f_ext when logged (exogenous: its cross-spectra carry no sensor noise
    # fed back through a controller), else u
    r = len(sp.inputs) - 1
    Sx = sp.S_yw[good, sp.outputs.index("x_m"), r]
    Su = sp.S_ww[good, r, 0]
    Sf = sp.S_ww[good, r, 1] if len(sp.inputs) == 2 else np.zeros_like(Su)
    load = load_output(sp)
    S_load = sp.S_yw[good, sp.outputs.index(load), r]
    if load == "tau_s":
        M_m, B_m, M_l, B_l, k = _torque_guess(w, Z * Su, Sx, S_load, Sf)
    else:
        Sa = S_load if load == "a_l" else -(w**2) * S_load
        scale = 1.0 / np.sqrt(np.abs(Su) + 1e-300)
        A1 = np.column_stack([-w**2 * Sx, 1j * w * Sx, Sx + Sa / w**2]) * scale[:, None]
        M_m, B_m, k = _lstsq(A1, Z * Su * scale)
        k = k if k > 0 else 1.0
        scale = 1.0 / np.sqrt(w**2 * np.abs(Sa) + 1e-300)
        A2 = np.column_stack([-w**2 * Sa, 1j * w * Sa]) * scale[:, None]
        M_l, B_l = _lstsq(A2, (w**2 * Sf - k * (Sa + w**2 * Sx)) * scale)
    k = k if k > 0 else 1.0
    M_m = M_m if M_m > 0 else 0.1 * k / (2 * np.pi * float(f[-1])) ** 2
    M_l = M_l if M_l > 0 else M_m
    B_m = B_m if B_m > 0 else 0.01 * math.sqrt(k * M_m)
    B_l = B_l if B_l > 0 else 0.01 * math.sqrt(k * M_l)
    return np.array([M_m, B_m, M_l, B_l, k])


def _lstsq(A: CArray, b: CArray) -> list[float]:
    """The real least-squares solution of the complex equations ``A x = b``."""
    sol = np.linalg.lstsq(np.vstack([A.real, A.imag]), np.concatenate([b.real, b.imag]),
                          rcond=None)[0]
    return [float(v) for v in sol]


def _torque_guess(w: Array, ZSu: CArray, Sx: CArray, St: CArray, Sf: CArray
                  ) -> tuple[float, float, float, float, float]:
    """The initial guess from the motor encoder and a torque sensor :math:`\\tau_s =
    k(x_m - x_l)`: the motor equation of (1), :math:`Z S_u - S_\\tau = (-M_m\\omega^2 +
    j\\omega B_m) S_{x_m}`, gives M_m, B_m; the load's, with :math:`x_l = x_m - \\tau_s/k`,
    :math:`S_\\tau - S_f = (-M_l\\omega^2 + j\\omega B_l)(S_{x_m} - S_\\tau/k)`, is linear in
    :math:`M_l, B_l, M_l/k, B_l/k`, and k is their ratio (of the masses' terms)."""
    scale = 1.0 / np.sqrt(np.abs(ZSu) + 1e-300)
    M_m, B_m = _lstsq(np.column_stack([-w**2 * Sx, 1j * w * Sx]) * scale[:, None],
                      (ZSu - St) * scale)
    A2 = np.column_stack([-w**2 * Sx, 1j * w * Sx, w**2 * St, -1j * w * St]) * scale[:, None]
    M_l, B_l, m_k, _ = _lstsq(A2, (St - Sf) * scale)
    k = M_l / m_k if m_k > 0 and M_l > 0 else 1.0
    return M_m, B_m, M_l, B_l, k


__all__ = ["Spectra", "excited", "informative_bins", "initial_guess", "load_output",
           "segment_length", "spectra"]
