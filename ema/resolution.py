"""Frequency-resolution (window) bias of Welch FRFs, and its correction.

A Welch FRF is, to second order, the true FRF smoothed by the window's spectral power
kernel K(f) = |W(f)|² / ∫|W|², whose variance is

    σ² = ∫ |w'(t)|² dt / (4π² ∫ w(t)² dt)     (Hann: σ² = Δf²/3, Δf = fs/nperseg),

so H_meas ≈ H + (σ²/2) H''.  This holds for stationary random excitation and, as the
tests show with the exact simulator, for slow sine sweeps processed with overlap ≥ 2/3.
Two consequences are used in ``ema``:

* a half-power bandwidth widens by Δζ/ζ = 2σ²/(ζ f)² (Hann: (2/3)(Δf/(ζf))², docs/theory.md);
* the bias is removed from the data by the three-line sharpening
  H_c = H − (σ²/2) D²H (D² the central second difference), exact to O(Δf⁴ H'''').

Windows with a jump at their ends (rectangular, Hamming) have a kernel with unbounded
variance: no second-order correction exists, and :func:`kernel_variance` returns None.
"""

import numpy as np
from scipy.signal import get_window

from hcdamp.data.errors import InputError

#: Window names that say the window is not known (FRFs from Universal Files, other tools).
UNKNOWN_WINDOWS = ("", "unknown", "none given", "n/a")
#: Largest end value (relative to the window's peak) of a window counted as continuous.
EDGE_TOLERANCE = 1e-2


def kernel_variance(window, nperseg, fs):
    """Variance σ² (Hz²) of a window's spectral power kernel, or None if it is unbounded.

    Parameters
    ----------
    window : str or tuple
        Window name as understood by :func:`scipy.signal.get_window` ("hann").
    nperseg : int
        Segment length (samples).
    fs : float
        Sampling rate (Hz).
    """
    try:
        w = get_window(window, int(nperseg))
    except (ValueError, TypeError) as exc:
        raise InputError(f"unknown window {window!r}: {exc}") from None
    if max(abs(w[0]), abs(w[-1])) > EDGE_TOLERANCE * np.max(np.abs(w)):
        return None
    dw = np.diff(np.concatenate([[0.0], w, [0.0]]))
    return float(fs**2 * np.sum(dw**2) / (4 * np.pi**2 * np.sum(w**2)))


def frf_kernel_variance(frf):
    """σ² (Hz²) from an FRF dataset's attrs ``window``, ``nperseg``, ``fs``; None if unknown.

    ``window = "none"`` marks an exact (model or harmonic-balance) FRF: no smoothing, σ² = 0.
    A window named "unknown" (or empty), or a segment length or sampling rate that is not
    positive, as an FRF read from a Universal File carries, is unknown: None.
    """
    attrs = frf.attrs
    window = str(attrs.get("window", "")).strip().lower()
    if window == "none":
        return 0.0
    if window in UNKNOWN_WINDOWS or not all(k in attrs for k in ("nperseg", "fs")):
        return None
    try:
        nperseg, fs = int(attrs["nperseg"]), float(attrs["fs"])
    except (TypeError, ValueError):
        return None
    if nperseg <= 0 or not (np.isfinite(fs) and fs > 0):
        return None
    return kernel_variance(str(attrs["window"]), nperseg, fs)


def sharpen(values, frequency, variance):
    """Remove the second-order window smoothing: H − (σ²/2) D²H along the frequency axis.

    Parameters
    ----------
    values : array_like, shape (F, ...)
        FRF lines, complex, uniformly spaced.
    frequency : array_like, shape (F,)
        Line frequencies (Hz).
    variance : float
        Kernel variance σ² (Hz²), from :func:`kernel_variance`.

    Returns
    -------
    ndarray
        Corrected FRF; the first and last lines are left as they are.
    """
    h = np.array(values, dtype=complex)
    df = np.diff(np.asarray(frequency, dtype=float))
    if df.size < 2 or np.ptp(df) > 1e-6 * df.mean():
        raise InputError("resolution correction needs uniformly spaced frequency lines")
    d2 = (h[2:] - 2 * h[1:-1] + h[:-2]) / df.mean() ** 2
    h[1:-1] -= 0.5 * variance * d2
    return h
