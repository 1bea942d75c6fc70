"""Half-power bandwidth of one (background-compensated) mode, with the window bias corrected.

The input is one FRF column in which every other mode and the residual terms have been
subtracted (:func:`hcdamp.ema.lsfd.isolate`), so what is left is A ω²/(Ω² − ω² + 2iζΩω).  Its
receptance form m(ω) = |H|/ω² gives exact half-power relations: with ω₁, ω₂ the
interpolated −3 dB points,

    ρ = (ω₂² − ω₁²)/(ω₂² + ω₁²) = 2ζ√(1−ζ²)/(1−2ζ²)  ⇒  ζ_m = √((1 − 1/√(1+ρ²))/2),
    Ω² = (ω₁² + ω₂²) / (2(1 − 2ζ²)),

so no O(ζ²) error is made.  1/m² is quadratic in ω², so the peak and the crossings are
interpolated with a quadratic in (ω², 1/m²) through neighbouring lines (exact for an
SDOF).  The window smoothing widens the bandwidth by Δζ/ζ = 2σ²/(ζf)² (Hann:
(2/3)(Δf/(ζf))², :mod:`hcdamp.ema.resolution`); it is inverted exactly (the fixed point of
ζ = ζ_m/(1 + 2σ²/(ζf)²) is a quadratic root).
"""

import numpy as np

from hcdamp.data.errors import InputError


def exact_zeta(w1, w2):
    """Damping ratio and Ω (rad/s) from the half-power points ω₁ < ω₂ (rad/s) of a receptance."""
    rho = (w2**2 - w1**2) / (w2**2 + w1**2)
    zeta = np.sqrt((1 - 1 / np.sqrt(1 + rho**2)) / 2)
    return zeta, np.sqrt((w1**2 + w2**2) / (2 * (1 - 2 * zeta**2)))


def correct_resolution(zeta_m, fn, variance):
    """Invert the window bias ζ_m = ζ (1 + 2σ²/(ζ fn)²) for ζ.

    The fixed point of ζ = ζ_m/(1 + 2σ²/(ζf)²) solves ζ² − ζ_m ζ + 2σ²/f² = 0; the larger
    root is the one continuous with ζ = ζ_m at σ = 0.  NaN when no root exists (the bias
    is too large to invert: Δf/(ζf) beyond ~0.7 for Hann).

    Parameters
    ----------
    zeta_m : float
        Measured (biased) damping ratio.
    fn : float
        Natural frequency (Hz).
    variance : float
        Window kernel variance σ² (Hz²); 0 disables the correction.
    """
    disc = zeta_m**2 - 8 * variance / fn**2
    return 0.5 * (zeta_m + np.sqrt(disc)) if disc >= 0 else np.nan


def _parabola(x, y):
    """Coefficients (a, b, c) of y = a t² + b t + c, t = x − x[1], through three points."""
    t0, t2 = x[0] - x[1], x[2] - x[1]
    d0, d2 = y[0] - y[1], y[2] - y[1]
    det = t0 * t2 * (t0 - t2)
    return (d0 * t2 - d2 * t0) / det, (d2 * t0**2 - d0 * t2**2) / det, y[1]


def _crossing(x, y, level, side):
    """Where the parabola through three points (x, y) reaches `level`: lower (−1) or upper (+1) root."""
    a, b, c = _parabola(x, y)
    disc = b * b - 4 * a * (c - level)
    if a == 0 or disc < 0:
        return np.interp(level, y if y[0] < y[-1] else y[::-1], x if y[0] < y[-1] else x[::-1])
    return x[1] + (-b + side * np.sqrt(disc)) / (2 * a)


def _estimate_one(h, frequency, fn0, zeta0, variance):
    """Half-power estimate on one FRF column (see :func:`estimate`).

    Parameters
    ----------
    h : array_like, shape (F,)
        Isolated modal FRF (complex).
    frequency : array_like, shape (F,)
        Line frequencies (Hz).
    fn0, zeta0 : float
        Current estimate (selects the peak within ±3 half-bandwidths).
    variance : float
        Window kernel variance σ² (Hz²) for the resolution correction (0: none).

    Returns
    -------
    fn : float
        Natural frequency (Hz), NaN if the −3 dB points were not found.
    zeta : float
        Damping ratio, NaN likewise.
    reason : str
        "" or why the estimate failed.
    """
    f = np.asarray(frequency, dtype=float)
    w2 = (2 * np.pi * f) ** 2
    inv = w2**2 / np.maximum(np.abs(h) ** 2, 1e-300)  # 1/m², quadratic in ω² for an SDOF
    half = max(3 * zeta0 * fn0, 2 * (f[1] - f[0]))
    win = np.flatnonzero(np.abs(f - fn0) <= half)
    if win.size < 3:
        return np.nan, np.nan, "fewer than three frequency lines in the half-power band"
    k = win[np.argmin(inv[win])]
    while 0 < k < f.size - 1 and inv[k] > min(inv[k - 1], inv[k + 1]):  # climb to the local peak
        k += 1 if inv[k + 1] < inv[k - 1] else -1
    if k in (0, f.size - 1):
        return np.nan, np.nan, "the resonance peak lies on the band edge"
    a, b, c = _parabola(w2[k - 1:k + 2], inv[k - 1:k + 2])
    peak = c - b * b / (4 * a) if a > 0 else inv[k]
    if not 0 < peak <= inv[k]:
        return np.nan, np.nan, "the resonance peak is not resolved by the frequency lines"
    level = 2 * peak
    below = inv < level
    left, right = below[k::-1], below[k:]
    if not below[k] or left.all() or right.all():
        return np.nan, np.nan, "a -3 dB point lies outside the band"
    lo = k - np.argmin(left)  # first line at or above the level on either side of the peak
    hi = k + np.argmin(right)
    # the crossing lies between lo and lo + 1 (hi − 1 and hi); parabola through the next line inward
    w_lo = _crossing(w2[lo:lo + 3], inv[lo:lo + 3], level, -1)
    w_hi = _crossing(w2[hi - 2:hi + 1], inv[hi - 2:hi + 1], level, +1)
    if not (w2[lo] <= w_lo <= w2[lo + 1] and w2[hi - 1] <= w_hi <= w2[hi]):
        w_lo = np.interp(level, inv[[lo + 1, lo]], w2[[lo + 1, lo]])  # the parabola misses: linear crossing
        w_hi = np.interp(level, inv[[hi - 1, hi]], w2[[hi - 1, hi]])
    zeta_m, om = exact_zeta(np.sqrt(w_lo), np.sqrt(w_hi))
    if not (np.isfinite(zeta_m) and 0 < zeta_m < 1 / np.sqrt(2)):
        return np.nan, np.nan, "the -3 dB points give no underdamped mode (bandwidth too wide)"
    fn = om / (2 * np.pi)
    zeta = correct_resolution(zeta_m, fn, variance)
    if np.isnan(zeta):
        return np.nan, np.nan, "the window's resolution bias is too large to correct"
    return fn, zeta, ""


def estimate(h, frequency, fn0, zeta0, variance=0.0):
    """Half-power natural frequency and damping ratio of one isolated mode, per FRF column.

    Parameters
    ----------
    h : array_like, shape (F, C)
        Isolated modal FRFs (complex).
    frequency : array_like, shape (F,)
        Line frequencies (Hz).
    fn0, zeta0 : float
        Current estimate (selects the peak within ±3 half-bandwidths).
    variance : float
        Window kernel variance σ² (Hz²) for the resolution correction (0: none).

    Returns
    -------
    fn : ndarray, shape (C,)
        Natural frequencies (Hz), NaN where the −3 dB points were not found.
    zeta : ndarray, shape (C,)
        Damping ratios, NaN likewise.
    reasons : list of str
        Why estimates failed (empty if none did).
    """
    f = np.asarray(frequency, dtype=float)
    h = np.asarray(h)
    if f.ndim != 1 or f.size < 3 or np.any(np.diff(f) <= 0) or h.shape[:1] != f.shape:
        raise InputError("half-power needs at least three increasing frequency lines, one per FRF row")
    if not (np.all(np.isfinite(h)) and np.isfinite(fn0) and np.isfinite(zeta0) and fn0 > 0 and zeta0 > 0):
        raise InputError("half-power needs finite FRF values and a positive starting frequency and damping ratio")
    h = h.reshape(f.size, -1)
    got = [_estimate_one(h[:, c], f, fn0, zeta0, variance) for c in range(h.shape[1])]
    return (np.array([g[0] for g in got]), np.array([g[1] for g in got]),
            sorted({g[2] for g in got if g[2]}))
