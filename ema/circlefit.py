"""SDOF circle fit (Kennedy–Pancu) of one isolated mode in one FRF column.

For an acceleration FRF H = A ω²/(Ω² − ω² + 2iζΩω) the mobility form Y = iH/ω equals
A/(2ζΩ) · 1/(1 + iν), ν = (ω² − Ω²)/(2ζΩω): an exact circle for viscous damping.  A
circle is fitted algebraically (Kåsa) to the lines within ±1.5 half-bandwidths; the
angles ψ_k of the points seen from its centre obey

    ψ_k = ψ_r − 2 arctan((ω_k² − Ω²)/(2ζΩω_k)),

which is fitted for (ψ_r, Ω, ζ) by Gauss–Newton: the natural frequency is where the angular spacing is
largest and ζ follows from the spacing on either side (the classical pairwise formula
ζ = (ω_b² − ω_a²)/(2Ω(ω_a tan(θ_a/2) + ω_b tan(θ_b/2))) is this relation for two points).
The data should be resolution-corrected first (:func:`hcdamp.ema.resolution.sharpen`).
"""

import numpy as np

from hcdamp.data.errors import InputError

#: Fewest lines a circle fit accepts.
MIN_POINTS = 5
#: Most Gauss-Newton iterations of the angle fit (it converges in 3-5 from the circle's start).
GAUSS_NEWTON_STEPS = 20


def fit_circle(z):
    """Algebraic (Kåsa) circles through complex points `z` (..., K); returns (centre, radius) per row."""
    z = np.asarray(z)
    # Centred and scaled to unit RMS first: the same circle, but the normal equations of
    # points of size s next to the column of ones have condition ~1/s^4 otherwise (1e11 for
    # a mobility circle of 1e-7 m/s/N: a 1e-8 bias of the natural frequency at zeta = 0.1)
    mid = z.mean(axis=-1, keepdims=True)
    scale = np.sqrt(np.mean(np.abs(z - mid) ** 2, axis=-1, keepdims=True))
    scale = np.where(scale > 0, scale, 1.0)
    u = (z - mid) / scale
    x, y = u.real, u.imag
    a = np.stack([x, y, np.ones_like(x)], axis=-1)  # (..., K, 3)
    rhs = (x**2 + y**2)[..., None]
    at = np.swapaxes(a, -1, -2)
    sol = (np.linalg.pinv(at @ a) @ (at @ rhs))[..., 0]  # pinv: one degenerate column must not stop the rest
    centre = 0.5 * (sol[..., 0] + 1j * sol[..., 1])
    with np.errstate(invalid="ignore"):
        radius = np.sqrt(sol[..., 2] + np.abs(centre) ** 2)
    return mid[..., 0] + scale[..., 0] * centre, scale[..., 0] * radius


def estimate(h, frequency, fn0, zeta0):
    """Circle-fit natural frequency and damping ratio of one isolated mode, per FRF column.

    Parameters
    ----------
    h : array_like, shape (F, C)
        Isolated modal FRFs (complex), resolution-corrected.
    frequency : array_like, shape (F,)
        Line frequencies (Hz).
    fn0, zeta0 : float
        Current estimate (selects the lines used).

    Returns
    -------
    fn : ndarray, shape (C,)
        Natural frequencies (Hz), NaN where the fit failed.
    zeta : ndarray, shape (C,)
        Damping ratios, NaN likewise.
    reasons : list of str
        Why fits failed (empty if none did).
    """
    f = np.asarray(frequency, dtype=float)
    h = np.asarray(h)
    if f.ndim != 1 or np.any(np.diff(f) <= 0) or h.shape[:1] != f.shape:
        raise InputError("the circle fit needs increasing frequency lines, one per FRF row")
    if not (np.all(np.isfinite(h)) and np.isfinite(fn0) and np.isfinite(zeta0) and fn0 > 0 and zeta0 > 0):
        raise InputError("the circle fit needs finite FRF values and a positive starting frequency and damping ratio")
    h = h.reshape(f.size, -1)
    n_col = h.shape[1]
    w = 2 * np.pi * f
    sel = np.flatnonzero(np.abs(f - fn0) <= 1.5 * zeta0 * fn0)
    if sel.size < MIN_POINTS:
        k = np.argmin(np.abs(f - fn0))
        sel = np.arange(max(k - 2, 0), min(k + 3, f.size))
        if sel.size < MIN_POINTS:
            nan = np.full(n_col, np.nan)
            return nan, nan.copy(), ["fewer than five lines around the resonance"]
    ws = w[sel]
    y = (1j * h[sel] / ws[:, None]).T  # (C, K) mobility form
    centre, radius = fit_circle(y)
    # start: with the background subtracted the circle passes through the origin, so the
    # resonance point is the antipode of the origin, at angle arg(centre) from the centre
    p = np.stack([np.angle(centre), np.full(n_col, 2 * np.pi * fn0), np.full(n_col, zeta0)], axis=1)
    ok = np.ones(n_col, bool)
    for _ in range(GAUSS_NEWTON_STEPS):
        psi_r, om, zeta = (p[:, i:i + 1] for i in range(3))
        delta = np.angle((y - centre[:, None]) * np.exp(-1j * psi_r))  # ψ_k − ψ_r, wrapped
        nu = (ws**2 - om**2) / (2 * zeta * om * ws)
        res = delta + 2 * np.arctan(nu)
        dnu = 2 / (1 + nu**2)
        jac = np.stack([-np.ones_like(nu), dnu * -(ws**2 + om**2) / (2 * zeta * om**2 * ws), dnu * -nu / zeta],
                       axis=-1)  # (C, K, 3)
        jt = np.swapaxes(jac, -1, -2)
        step = (np.linalg.pinv(jt @ jac) @ -(jt @ res[..., None]))[..., 0]
        new = p + step
        ok &= np.all(np.isfinite(new), axis=1) & (new[:, 1] > 0) & (new[:, 2] > 0)
        p = np.where(ok[:, None], new, p)  # a failed column keeps its last finite iterate (NaN would stop pinv)
        if np.all(np.abs(step[ok][:, 1:] / p[ok][:, 1:]) < 1e-10):
            break
    om, zeta = p[:, 1], p[:, 2]
    ok &= np.isfinite(radius) & (ws[0] < om) & (om < ws[-1])
    reasons = [] if ok.all() else ["the circle fit did not converge to a resonance inside its lines"]
    return np.where(ok, om / (2 * np.pi), np.nan), np.where(ok, zeta, np.nan), reasons
