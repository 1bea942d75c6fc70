"""Least-squares frequency-domain (LSFD) modal constants, residual terms and pole refinement.

The model of every FRF column ``o`` (response × reference) is

    H_o(ω) = Σ_r A_ro g_r(ω) + C_o + D_o (f/f_max)²,   g_r(ω) = ω² / (Ω_r² − ω² + 2i ζ_r Ω_r ω),

with complex modal constants ``A_ro``.  For the absolute-acceleration transmissibility of
a base-excited structure A_ro = φ_ro Γ_r exactly (real for modal damping); for an
accelerance it is −φ_ro φ_ri.  The lower residual ``C`` carries the rigid "1" of a
transmissibility and the mass lines of modes below the band, the upper residual ``D`` the
stiffness lines of modes above it (both ∝ 1 and ∝ ω² for acceleration FRFs).

:func:`refine` adjusts the poles by variable projection (Golub–Pereyra): the modal
constants are eliminated by linear least squares and the frequencies and damping ratios
minimise the weighted residual, which gives their covariance from the Jacobian.
"""

import numpy as np
from scipy.optimize import least_squares
from threadpoolctl import threadpool_limits

from data.errors import InputError

#: Lags (lines) over which the residual's correlation is summed for the variance inflation.
CORRELATION_LAGS = 4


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


def residual_basis(frequency, residuals=True):
    """Return the residual-term columns [1, (f/f_max)²], shape (frequency, 2), or (frequency, 0)."""
    f = np.asarray(frequency, dtype=float)
    if not residuals:
        return np.empty((f.size, 0), dtype=complex)
    return np.stack([np.ones_like(f), (f / f[-1]) ** 2], axis=1).astype(complex)


def _as_columns(values):
    """(F, ...) complex -> (F, n_columns) and the trailing shape."""
    values = np.asarray(values)
    return values.reshape(values.shape[0], -1), values.shape[1:]


def fit(values, frequency, fn, zeta, residuals=True):
    """Linear least-squares modal constants and residual terms for fixed poles.

    Parameters
    ----------
    values : array_like, shape (F, ...)
        FRF values, complex; trailing axes (response, reference) are fitted independently.
    frequency : array_like, shape (F,)
        Frequency lines (Hz).
    fn, zeta : array_like, shape (R,)
        Poles as natural frequencies (Hz) and damping ratios.
    residuals : bool
        Include the lower and upper residual terms.

    Returns
    -------
    constants : ndarray, shape (R, ...)
        Modal constants A.
    residual : ndarray, shape (2 or 0, ...)
        Residual-term coefficients (C, D).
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


def isolate(values, frequency, fn, zeta, residuals=True):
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


def column_weights(values, model):
    """Per-column weights 1/σ_o from the residual of a fit (σ = RMS residual)."""
    cols, _ = _as_columns(values)
    res, _ = _as_columns(np.asarray(values) - model)
    sigma = np.sqrt(np.mean(np.abs(res) ** 2, axis=0))
    floor = 1e-12 * np.sqrt(np.mean(np.abs(cols) ** 2, axis=0)) + 1e-300
    return 1.0 / np.maximum(sigma, floor)


@threadpool_limits.wrap(limits=1, user_api="blas")  # threaded BLAS loses on these small problems
def correlation_factor(residual, lags=CORRELATION_LAGS):
    """Variance inflation 1 + 2 Σ_k ρ(k) of a sum over lines, from the residual's line-to-line correlation.

    Welch estimates of neighbouring lines share data (window overlap in frequency), so
    their noise is correlated and a least-squares covariance that assumes independent
    lines is too small by this factor (≈ 1.5-2.5 for Hann).

    Parameters
    ----------
    residual : array_like, shape (F, ...)
        Fit residual, complex.
    lags : int
        Largest lag summed.
    """
    e = np.asarray(residual).reshape(np.shape(residual)[0], -1)
    power = np.sum(np.abs(e) ** 2)
    if power == 0:
        return 1.0
    rho = [np.sum((e[k:] * e[:-k].conj()).real) / power for k in range(1, lags + 1)]
    return float(max(1.0, 1.0 + 2.0 * np.sum(rho)))


def refine(values, frequency, fn, zeta, residuals=True):
    """Refine poles by weighted nonlinear least squares (variable projection), with covariance.

    Parameters
    ----------
    values, frequency, fn, zeta, residuals
        As for :func:`fit`; `fn`, `zeta` are the starting poles (e.g. from LSCF).

    The covariance s²(JᵀJ)⁻¹ is inflated by :func:`correlation_factor` of the final
    residual, because neighbouring lines of a Welch estimate are not independent.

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
    e = sol.fun[: sol.fun.size // 2] + 1j * sol.fun[sol.fun.size // 2:]
    s2 = 2 * sol.cost / dof * correlation_factor(e.reshape(f.size, -1))
    jtj = sol.jac.T @ sol.jac
    try:
        cov = s2 * np.linalg.inv(jtj)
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
