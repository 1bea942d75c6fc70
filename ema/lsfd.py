"""Least-squares frequency-domain (LSFD) modal constants, residual terms and pole refinement.

The model of every FRF column ``o`` (response × reference) is

    H_o(ω) = Σ_r A_ro g_r(ω) + Σ_p C_op u_p(f),   g_r(ω) = ω² / (Ω_r² − ω² + 2i ζ_r Ω_r ω),

with complex modal constants ``A_ro`` and residual terms u_p: the classical 1 and (f/f_hi)²
(:data:`RESIDUAL_POWERS`), or the extended (f_lo/f)², f_lo/f, 1, (f/f_hi)², (f/f_hi)³,
(f/f_hi)⁴ (:data:`EXTENDED_POWERS`).  For the absolute-acceleration
transmissibility of a base-excited structure A_ro = φ_ro Γ_r exactly (real for modal
damping); for an accelerance it is −φ_ro φ_ri.  A mode below the band contributes
−A(1 + 2iζΩ/ω + (1 − 4ζ²)Ω²/ω² + …) (the "1" is also the rigid term of a
transmissibility), a mode above it A(ω²/Ω²)(1 − 2iζω/Ω + (1 − 4ζ²)ω²/Ω² + …): the
powers −2…0 and 2…4 are these series to second order beyond the classical mass and
stiffness lines (1 and ω²).  The extra terms matter for heavily damped neighbours just
outside the band: with only 1 and ω², a ζ = 0.15 mode at 162.7 Hz identified in
100–300 Hz beside ζ = 0.05/0.10 modes at 541/601 Hz is biased by +0.04% in frequency
and +0.13% in damping on exact data; with them, by < 0.001%.  They serve the pole
refinement (:func:`refine`, where the poles move freely) when they lower the residual
clearly (:func:`choose_residuals`: on a wide band they also fit the smooth H1 noise bias
near the band edge, which costs the mode next to it); with poles held at an SDOF
estimate (:func:`isolate`) four more smooth terms absorb part of a broad mode and pull the
fixed point away (+2.5% on that ζ = 0.15 mode), so the SDOF methods keep the classical pair.

:func:`refine` adjusts the poles by variable projection (Golub–Pereyra): the modal
constants are eliminated by linear least squares and the frequencies and damping ratios
minimise the weighted residual.  Their covariance is the cluster-robust (sandwich)
estimate over blocks of :data:`CLUSTER_LINES` lines × all columns: FRF noise is
correlated between neighbouring lines (Welch) and, through the reference channel's noise
(H1 ≈ H (1 − N_x/X)), between channels — 82–90% correlated near the resonances of the
synthetic sweep — which a covariance that treats columns as independent misses.
"""

import numpy as np
from scipy.optimize import least_squares

from hcdamp.data.errors import InputError

#: Exponents p of the classical residual terms, the mass and stiffness lines: 1 and (f/f_hi)².
RESIDUAL_POWERS = (0, 2)
#: Exponents of the extended residual terms: (f_lo/f)^-p for p < 0, (f/f_hi)^p for p >= 0 (module docstring).
EXTENDED_POWERS = (-2, -1, 0, 2, 3, 4)
#: Ratio of weighted residual sums (classical / extended terms) above which :func:`choose_residuals` takes the
#: extended terms.  Measured: 3.9 and 6.3 where heavily damped out-of-band modes bias the classical fit
#: (ζ = 0.15 mode in 100-300 Hz; 541/601 Hz in 450-700 Hz), 1.01-1.06 on the paper's sweep in 120-1000 Hz
#: at 1-10% noise, where the extended terms only fit the H1 noise bias near the band edge (and move the
#: 884.5 Hz mode's damping by +0.2% at 10% noise).
EXTENDED_GAIN = 1.25
#: Band width, in the widest mode's ζf, below which :func:`choose_residuals` keeps the classical terms: on a
#: band not much wider than a mode, four more smooth terms trade off with the mode itself (a ζ = 0.15 mode at
#: 162.7 Hz in 130-200 Hz, 2.9 ζf wide, moves by -1.2% with them).
EXTENDED_MIN_WIDTH = 4.0
#: Lines per cluster of the sandwich covariance (Welch noise is correlated over ~2 lines).
CLUSTER_LINES = 4


def modal_basis(frequency, fn, zeta):
    """Return g_r(ω) = ω²/(Ω_r² − ω² + 2iζ_rΩ_rω), shape (frequency, mode).

    Parameters
    ----------
    frequency : array_like, shape (F,)
        Frequency lines (Hz).
    fn : array_like, shape (R,)
        Undamped natural frequencies (Hz).
    zeta : array_like, shape (R,)
        Damping ratios.
    """
    w = 2 * np.pi * np.asarray(frequency, dtype=float)[:, None]
    om = 2 * np.pi * np.asarray(fn, dtype=float)[None, :]
    return w**2 / (om**2 - w**2 + 2j * np.asarray(zeta, dtype=float)[None, :] * om * w)


def residual_basis(frequency, residuals=RESIDUAL_POWERS):
    """Return the residual-term columns u_p(f), shape (frequency, len(residuals)).

    Parameters
    ----------
    frequency : array_like, shape (F,)
        Frequency lines (Hz).
    residuals : sequence of int
        Exponents p (:data:`RESIDUAL_POWERS`, :data:`EXTENDED_POWERS`; empty for none).  Negative
        powers are of f_lo/f, the others of f/f_hi (f_lo, f_hi the first and last line), so every
        column is at most 1 in magnitude.
    """
    f = np.asarray(frequency, dtype=float)
    cols = [(f[0] / f) ** -p if p < 0 else (f / f[-1]) ** p for p in residuals]
    return np.stack(cols, axis=1).astype(complex) if cols else np.empty((f.size, 0), dtype=complex)


def _as_columns(values):
    """(F, ...) complex -> (F, n_columns) and the trailing shape."""
    values = np.asarray(values)
    return values.reshape(values.shape[0], -1), values.shape[1:]


def fit(values, frequency, fn, zeta, residuals=RESIDUAL_POWERS):
    """Linear least-squares modal constants and residual terms for fixed poles.

    Parameters
    ----------
    values : array_like, shape (F, ...)
        FRF values, complex; trailing axes (response, reference) are fitted independently.
    frequency : array_like, shape (F,)
        Frequency lines (Hz).
    fn, zeta : array_like, shape (R,)
        Poles as natural frequencies (Hz) and damping ratios.
    residuals : sequence of int
        Exponents of the residual terms (:func:`residual_basis`); empty for none.

    Returns
    -------
    constants : ndarray, shape (R, ...)
        Modal constants A.
    residual : ndarray, shape (len(residuals), ...)
        Residual-term coefficients C_p.
    model : ndarray, shape (F, ...)
        The fitted FRF.
    """
    cols, trailing = _as_columns(values)
    basis = np.concatenate([modal_basis(frequency, fn, zeta), residual_basis(frequency, residuals)], axis=1)
    if basis.shape[0] < basis.shape[1]:
        raise InputError(f"{basis.shape[0]} frequency lines cannot fit {basis.shape[1]} terms; widen the band")
    coef, *_ = np.linalg.lstsq(basis, cols, rcond=None)
    model = basis @ coef
    r = len(np.atleast_1d(fn))
    return (coef[:r].reshape((r,) + trailing), coef[r:].reshape((-1,) + trailing),
            model.reshape((-1,) + trailing))


def isolate(values, frequency, fn, zeta, residuals=RESIDUAL_POWERS):
    """Return, for every mode, the FRF with all other terms subtracted (background compensation).

    Parameters
    ----------
    values, frequency, fn, zeta, residuals
        As for :func:`fit`.

    Returns
    -------
    isolated : ndarray, shape (R,) + values.shape
        A_r g_r(ω) plus the fit residual (noise and model error), per mode r.
    constants : ndarray, shape (R, ...)
        Modal constants of the fit.
    """
    values = np.asarray(values)
    constants, _, model = fit(values, frequency, fn, zeta, residuals)
    g = modal_basis(frequency, fn, zeta).T.reshape((len(fn), -1) + (1,) * (values.ndim - 1))
    own = g * constants[:, None]
    return (values - model)[None] + own, constants


def choose_residuals(values, frequency, fn, zeta):
    """Residual-term exponents for a fit: :data:`EXTENDED_POWERS` if they lower the residual by :data:`EXTENDED_GAIN`
    and the band is at least :data:`EXTENDED_MIN_WIDTH` ζf of the widest mode wide, else :data:`RESIDUAL_POWERS`.

    Parameters
    ----------
    values, frequency, fn, zeta
        As for :func:`fit` (the poles held fixed).

    Returns
    -------
    tuple of int
        :data:`RESIDUAL_POWERS` or :data:`EXTENDED_POWERS`.
    """
    f = np.asarray(frequency, dtype=float)
    if f[-1] - f[0] < EXTENDED_MIN_WIDTH * np.max(np.asarray(zeta) * np.asarray(fn), initial=0.0):
        return RESIDUAL_POWERS
    _, _, model = fit(values, frequency, fn, zeta, RESIDUAL_POWERS)
    w = column_weights(values, model)
    rss = [np.sum(np.abs(_as_columns(np.asarray(values) - m)[0] * w) ** 2)
           for m in (model, fit(values, frequency, fn, zeta, EXTENDED_POWERS)[2])]
    return EXTENDED_POWERS if rss[0] > EXTENDED_GAIN * rss[1] else RESIDUAL_POWERS


def column_weights(values, model):
    """Per-column weights 1/σ_o from the residual of a fit (σ = RMS residual)."""
    cols, _ = _as_columns(values)
    res, _ = _as_columns(np.asarray(values) - model)
    sigma = np.sqrt(np.mean(np.abs(res) ** 2, axis=0))
    floor = 1e-12 * np.sqrt(np.mean(np.abs(cols) ** 2, axis=0)) + 1e-300
    return 1.0 / np.maximum(sigma, floor)


def cluster_covariance(jac, fun, n_lines):
    """Sandwich covariance (JᵀJ)⁻¹ (Σ_b s_b s_bᵀ) (JᵀJ)⁻¹ of least-squares parameters, clusters of lines.

    Parameters
    ----------
    jac : ndarray, shape (2 F C, n)
        Jacobian of the real-stacked residual [Re e, Im e], e of shape (F, C) raveled line-major.
    fun : ndarray, shape (2 F C,)
        The residual at the solution.
    n_lines : int
        F, the number of lines.

    Returns
    -------
    ndarray, shape (n, n)
        Covariance; the scores s_b = Σ_{rows of block b} J_rowᵀ e_row are summed over
        :data:`CLUSTER_LINES` neighbouring lines and every column, so any noise correlation
        within a block (between lines or between channels) is kept.
    """
    n = jac.shape[1]
    half = fun.size // 2
    per_line = (jac[:half] * fun[:half, None] + jac[half:] * fun[half:, None]).reshape(n_lines, -1, n).sum(axis=1)
    n_block = -(-n_lines // CLUSTER_LINES)
    pad = np.zeros((n_block * CLUSTER_LINES - n_lines, n))
    scores = np.concatenate([per_line, pad]).reshape(n_block, CLUSTER_LINES, n).sum(axis=1)
    bread = np.linalg.inv(jac.T @ jac)
    return bread @ (scores.T @ scores) @ bread


def refine(values, frequency, fn, zeta, residuals=RESIDUAL_POWERS):
    """Refine poles by weighted nonlinear least squares (variable projection), with covariance.

    Parameters
    ----------
    values, frequency, fn, zeta, residuals
        As for :func:`fit`; `fn`, `zeta` are the starting poles (e.g. from LSCF).

    The covariance is :func:`cluster_covariance` (noise correlated between neighbouring lines
    and between columns is kept), scaled by n_data/dof for the degrees of freedom the fit
    takes (modal constants and residual terms per column).

    Returns
    -------
    dict
        ``frequency`` (R,) Hz, ``damping_ratio`` (R,), ``frequency_std``, ``damping_ratio_std``
        (one standard deviation), ``constants`` (R, ...), ``residual``, ``model``, ``weights``
        (per column), ``success`` (bool).
    """
    fn0 = np.asarray(fn, dtype=float)
    z0 = np.asarray(zeta, dtype=float)
    cols, trailing = _as_columns(values)
    f = np.asarray(frequency, dtype=float)
    _, _, model0 = fit(values, f, fn0, z0, residuals)
    weights = column_weights(values, model0)
    wcols = cols * weights[None, :]
    res_basis = residual_basis(f, residuals)
    r = fn0.size
    # unknowns: relative frequency change and log damping ratio (well scaled, ζ stays > 0)
    def unpack(x):
        return fn0 * (1 + x[:r]), z0 * np.exp(x[r:])

    def resid(x):
        fr, zr = unpack(x)
        basis = np.concatenate([modal_basis(f, fr, zr), res_basis], axis=1)
        q, _ = np.linalg.qr(basis)
        e = wcols - q @ (q.conj().T @ wcols)
        return np.concatenate([e.real.ravel(), e.imag.ravel()])

    sol = least_squares(resid, np.zeros(2 * r), method="lm", x_scale=np.r_[np.full(r, 1e-4), np.full(r, 1e-2)])
    fr, zr = unpack(sol.x)
    n_data = sol.fun.size
    n_linear = 2 * (r + res_basis.shape[1]) * cols.shape[1]
    dof = max(n_data - n_linear - 2 * r, 1)
    try:
        cov = cluster_covariance(sol.jac, sol.fun, f.size) * n_data / dof
        std = np.sqrt(np.clip(np.diag(cov), 0, None))
    except np.linalg.LinAlgError:
        std = np.full(2 * r, np.inf)
    constants, residual, model = fit(values, f, fr, zr, residuals)
    return {
        "frequency": fr,
        "damping_ratio": zr,
        "frequency_std": fn0 * std[:r],
        "damping_ratio_std": zr * std[r:],
        "constants": constants,
        "residual": residual,
        "model": model,
        "weights": weights.reshape(trailing),
        "success": bool(sol.success),
        "nfev": int(sol.nfev),
    }
