"""Exact grid posterior of at most two parameters, and posterior-predictive quantiles.

Model of one measured damping ratio ``zeta_i`` (natural logs)::

    log zeta_i = mu_i(theta) + e_i,   e_i ~ N(0, sigma^2 + s_i(theta)^2)

with ``mu_i`` the forward model's log damping, ``s_i`` its identification standard
deviation (the spread of the estimators, :func:`hcdamp.validation.calibration.forward.observation`)
and ``sigma`` the unknown measurement-and-model scatter.  The source paper states no
uncertainty of its damping ratios, so ``sigma`` is marginalised with a log-uniform
(Jeffreys) prior on [:data:`SIGMA_LO`, :data:`SIGMA_HI`] = [1%, 100%] in log damping.
The parameters' prior is uniform in their logarithms within their bounds (scale factors).

For one or two parameters the posterior is computed exactly on a bounded grid
(numerical quadrature over theta and sigma): a standard, sampler-free method with no
chain to converge or tune, so no sampler (emcee) is added.  ``mu`` and ``s`` are known at
the forward-evaluation nodes and interpolated (cubic in log theta) onto the finer
posterior grid; the interpolation error is measured in ``tests/bench/bench_calibrate.py``.
"""

import numpy as np

#: Bounds of the log-scatter prior (natural-log units: 0.01 = 1%).
SIGMA_LO, SIGMA_HI = 0.01, 1.0
#: Quadrature points of sigma.
N_SIGMA = 80
#: Posterior grid points per parameter (one and two parameters).
FINE_1D, FINE_2D = 241, 81
#: Components of a predictive mixture (systematic resampling of the posterior weights).
N_MIX = 2000
#: Points of the mixture CDF grid of a predictive quantile.
QUANTILE_GRID = 401


def sigma_grid():
    """Quadrature points of sigma and their log prior-times-step weights (log-uniform prior)."""
    s = np.exp(np.linspace(np.log(SIGMA_LO), np.log(SIGMA_HI), N_SIGMA))
    return s, np.full(N_SIGMA, -np.log(N_SIGMA))


def fine_axes(log_bounds):
    """Posterior grid: uniform in log theta over each parameter's bounds (list of 1-D arrays)."""
    n = FINE_1D if len(log_bounds) == 1 else FINE_2D
    return [np.linspace(lo, hi, n) for lo, hi in log_bounds]


def interpolate(log_nodes, table, log_axes):
    """Cubic interpolation of node values onto the posterior grid.

    Parameters
    ----------
    log_nodes : list of numpy.ndarray
        Log of each parameter's nodes (ascending, at least 4).
    table : numpy.ndarray
        ``(n_1[, n_2], D)`` values at the nodes (NaN where the model gave no number).
    log_axes : list of numpy.ndarray
        Log of the posterior grid's axes.

    Returns
    -------
    numpy.ndarray
        ``(G, D)`` with ``G`` the flattened grid (C order).  A NaN node (no estimator gave a
        number there) spreads through that datum's cubic spline, so the datum is NaN on much
        of the grid: those points get zero likelihood, and if none is left the calibration
        stops with an error (:func:`posterior`) - never a silent number.
    """
    from scipy.interpolate import RegularGridInterpolator

    mesh = np.meshgrid(*log_axes, indexing="ij")
    pts = np.stack([m.ravel() for m in mesh], axis=1)
    interp = RegularGridInterpolator(tuple(log_nodes), table, method="cubic")
    return interp(pts)


def log_likelihood(mu, sd, y, sigma):
    """``(G, S)`` log likelihood of data `y` (D,) for grid means/sds (G, D) and scatters (S,).

    A grid point with a NaN mean for a datum gets -inf (it cannot explain that datum).
    """
    var = sigma[None, None, :] ** 2 + sd[:, :, None] ** 2
    r = (y[None, :, None] - mu[:, :, None]) ** 2 / var
    ll = -0.5 * (r + np.log(2 * np.pi * var))
    ll = np.where(np.isfinite(ll), ll, -np.inf)
    return ll.sum(axis=1)


def posterior(mu, sd, y):
    """Normalised posterior weights ``(G, S)`` on the grid (theta prior uniform on the grid).

    Raises
    ------
    hcdamp.data.errors.InputError
        When no grid point can explain the data (every likelihood zero).
    """
    from hcdamp.data.errors import InputError

    sigma, lw = sigma_grid()
    lp = log_likelihood(mu, sd, y, sigma) + lw[None, :]
    top = lp.max()
    if not np.isfinite(top):
        raise InputError("no parameter value within the bounds gives a damping estimate for every measured mode")
    w = np.exp(lp - top)
    return w / w.sum()


def weighted_quantiles(x, w, q):
    """Quantiles `q` of values `x` with weights `w` (linear in the cumulative weight)."""
    order = np.argsort(x)
    x, c = np.asarray(x, float)[order], np.cumsum(np.asarray(w, float)[order])
    c = (c - 0.5 * np.asarray(w, float)[order]) / c[-1]
    return np.interp(q, c, x)


def predictive_quantiles(weights, mu, sd, sigma, q=(0.05, 0.5, 0.95)):
    """Quantiles of the posterior-predictive log damping of each new datum.

    Parameters
    ----------
    weights : numpy.ndarray
        ``(G, S)`` posterior weights over grid points and sigma.
    mu, sd : numpy.ndarray
        ``(G, D)`` forward-model log damping and identification s.d. of each new datum.
    sigma : numpy.ndarray
        ``(S,)``.
    q : sequence of float

    Returns
    -------
    numpy.ndarray
        ``(D, len(q))`` quantiles of log zeta (NaN where the model gives no number at any
        retained grid point).
    """
    from scipy.special import ndtr

    # at most N_MIX equally weighted components by deterministic systematic resampling of the
    # (grid point, sigma) weights: the mixture CDF moves by at most 1/N_MIX (0.05% at 2000)
    flat = weights.ravel() / weights.sum()
    c = np.cumsum(flat)
    picks = np.minimum(np.searchsorted(c, (np.arange(N_MIX) + 0.5) / N_MIX), flat.size - 1)
    g, s = np.unravel_index(picks, weights.shape)
    w = np.full(picks.size, 1.0 / picks.size)
    out = np.full((mu.shape[1], len(q)), np.nan)
    for d in range(mu.shape[1]):
        m, v = mu[g, d], sigma[s] ** 2 + sd[g, d] ** 2
        ok = np.isfinite(m)
        if not ok.any():
            continue
        m, sdev, ww = m[ok], np.sqrt(v[ok]), w[ok] / w[ok].sum()
        # the mixture's CDF on a grid over +-6 of its widest component, linear in between:
        # CDF slope <= 1/(sqrt(2 pi) min sd), so the quantile error is below step^2/min sd
        grid = np.linspace((m - 6 * sdev).min(), (m + 6 * sdev).max(), QUANTILE_GRID)
        cdf = np.zeros_like(grid)
        cdf = ww @ ndtr((grid[None, :] - m[:, None]) / sdev[:, None])
        out[d] = np.interp(q, cdf, grid)
    return out


def systematic_resample(weights, k):
    """`k` representative grid points of a posterior: deterministic systematic resampling.

    Parameters
    ----------
    weights : numpy.ndarray
        ``(G, S)`` posterior weights.
    k : int

    Returns
    -------
    index : numpy.ndarray
        Distinct grid-point indices.
    share : numpy.ndarray
        Their weights (multiplicity / k).
    """
    wt = weights.sum(axis=1)
    c = np.cumsum(wt) / wt.sum()
    picks = np.minimum(np.searchsorted(c, (np.arange(k) + 0.5) / k), wt.size - 1)
    idx, count = np.unique(picks, return_counts=True)
    return idx, count / k
