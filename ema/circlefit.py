"""SDOF circle fit (Kennedy–Pancu) of one isolated mode in one FRF column.

For an acceleration FRF H = A ω²/(Ω² − ω² + 2iζΩω) the mobility form Y = iH/ω equals
A/(2ζΩ) · 1/(1 + iν), ν = (ω² − Ω²)/(2ζΩω): an exact circle for viscous damping.  A
circle is fitted algebraically (Kåsa) to the lines within ±1.5 half-bandwidths; the
angles ψ_k of the points seen from its centre obey

    ψ_k = ψ_r − 2 arctan((ω_k² − Ω²)/(2ζΩω_k)),

which is fitted for (ψ_r, Ω, ζ) by Gauss–Newton: the natural frequency is where the angular spacing is
largest and ζ follows from the spacing on either side (the classical pairwise formula
ζ = (ω_b² − ω_a²)/(2Ω(ω_a tan(θ_a/2) + ω_b tan(θ_b/2))) is this relation for two points).
The data should be resolution-corrected first (:func:`ema.resolution.sharpen`).
"""

import numpy as np

#: Fewest lines a circle fit accepts.
MIN_POINTS = 5
#: Gauss-Newton iterations of the angle fit (it converges in 3-5 from the circle's start).
GAUSS_NEWTON_STEPS = 20


def fit_circle(z):
    """Algebraic (Kåsa) circle through complex points `z`; returns (centre, radius)."""
    x, y = z.real, z.imag
    a = np.stack([x, y, np.ones_like(x)], axis=1)
    sol, *_ = np.linalg.lstsq(a, x**2 + y**2, rcond=None)
    centre = 0.5 * (sol[0] + 1j * sol[1])
    return centre, np.sqrt(sol[2] + abs(centre) ** 2)


def estimate(h, frequency, fn0, zeta0):
    """Circle-fit natural frequency and damping ratio of one isolated mode.

    Parameters
    ----------
    h : array_like, shape (F,)
        Isolated modal FRF (complex), resolution-corrected.
    frequency : array_like, shape (F,)
        Line frequencies (Hz).
    fn0, zeta0 : float
        Current estimate (selects the lines used).

    Returns
    -------
    fn : float
        Natural frequency (Hz), NaN on failure.
    zeta : float
        Damping ratio, NaN on failure.
    reason : str
        "" or why the fit failed.
    """
    f = np.asarray(frequency, dtype=float)
    w = 2 * np.pi * f
    sel = np.flatnonzero(np.abs(f - fn0) <= 1.5 * zeta0 * fn0)
    if sel.size < MIN_POINTS:
        k = np.argmin(np.abs(f - fn0))
        sel = np.arange(max(k - 2, 0), min(k + 3, f.size))
        if sel.size < MIN_POINTS:
            return np.nan, np.nan, "fewer than five lines around the resonance"
    y = 1j * np.asarray(h)[sel] / w[sel]
    centre, _ = fit_circle(y)
    ws = w[sel]
    # start: with the background subtracted the circle passes through the origin, so the
    # resonance point is the antipode of the origin, at angle arg(centre) from the centre
    p = np.array([np.angle(centre), 2 * np.pi * fn0, zeta0])
    for _ in range(GAUSS_NEWTON_STEPS):
        psi_r, om, zeta = p
        delta = np.angle((y - centre) * np.exp(-1j * psi_r))  # ψ_k − ψ_r, wrapped
        nu = (ws**2 - om**2) / (2 * zeta * om * ws)
        res = delta + 2 * np.arctan(nu)
        dnu = 2 / (1 + nu**2)
        jac = np.stack([-np.ones_like(ws), dnu * -(ws**2 + om**2) / (2 * zeta * om**2 * ws), dnu * -nu / zeta], axis=1)
        step, *_ = np.linalg.lstsq(jac, -res, rcond=None)
        p = p + step
        if not (p[2] > 0 and p[1] > 0):
            return np.nan, np.nan, "the circle fit did not converge to a resonance inside its lines"
        if np.all(np.abs(step[1:] / p[1:]) < 1e-10):
            break
    psi_r, om, zeta = p
    if not ws[0] < om < ws[-1]:
        return np.nan, np.nan, "the circle fit did not converge to a resonance inside its lines"
    return om / (2 * np.pi), zeta, ""
