"""SEREP and its Tikhonov-regularised form (minimum dynamic residual in a modal basis).

SEREP writes the expanded shape as a combination of k FE modes fitted to the sensors:
``phi = Phi q``, ``q = (C Phi)^+ phi_m`` with a truncated pseudo-inverse (singular values
below ``rcond * s_max`` dropped).  Its reliability is the condition number of C Phi and
the redundancy m - k: with as many modes as sensors the fit is an interpolation that
follows the noise (:mod:`hcdamp.expansion.diagnostics` warns).

The regularised form (:func:`mdre`) keeps many FE modes and penalises the dynamic
residual instead of truncating: minimise over q
``sum_j (lambda_j - w^2)^2 / lambda_j q_j^2 + alpha |C Phi q - phi_m|^2``, the
strain-energy norm ``|(K - w^2 M) phi|^2_{K^-1}`` of the residual force restricted to
the basis (Balmes' minimum dynamic residual expansion); alpha follows the discrepancy
principle, sensor misfit = the stated relative noise level.
"""

import numpy as np

from hcdamp.data.errors import InputError
from hcdamp.expansion.aliasing import sensor_auto_mac

RCOND = 1e-3  # truncation of the SEREP pseudo-inverse, relative to the largest singular value


def serep(Phi, C, phi_m, rcond=RCOND):
    """SEREP expansion on the FE basis `Phi`.

    Parameters
    ----------
    Phi : numpy.ndarray
        (k, n_dofs) FE mode shapes.
    C : scipy.sparse matrix
        (m, n_dofs) sensor rows.
    phi_m : numpy.ndarray
        (n_modes, m) real measured shapes.
    rcond : float
        Relative singular-value cut-off.

    Returns
    -------
    shapes : numpy.ndarray
        (n_modes, n_dofs).
    condition : float
        s_max / s_min of C Phi over the retained singular values (inf if rank 0).
    rank : int
        Number of retained singular values.
    """
    Phi = np.atleast_2d(Phi)
    A = np.asarray(C @ Phi.T)  # (m, k)
    U, s, Vt = np.linalg.svd(A, full_matrices=False)
    keep = s > rcond * s[0]
    q = (Vt[keep].T / s[keep]) @ (U[:, keep].T @ np.asarray(phi_m, dtype=float).T)  # (k, n_modes)
    return (Phi.T @ q).T, float(s[keep][0] / s[keep][-1]), int(keep.sum())


def basis_condition(Phi_s):
    """cond_2 of the sensor-restricted basis (m, k); inf when rank-deficient."""
    s = np.linalg.svd(Phi_s, compute_uv=False)
    return float(s[0] / s[-1]) if s[-1] > 0 else np.inf


def auto_basis(fe_frequency, Phi_s, frequency_hz, max_condition, max_modes, first=None, exclude=(), max_auto_mac=None):
    """Choose a well-conditioned SEREP basis for the measured band.

    Modes are taken in order of |log(f_fe / f_nearest measured)| (`first` before all) and kept
    while the basis stays below `max_condition`, within `max_modes` and, with `max_auto_mac`,
    free of two modes that look alike at the sensors (sensor auto-MAC above it,
    :mod:`hcdamp.expansion.aliasing`).

    Parameters
    ----------
    fe_frequency : numpy.ndarray
        (k_all,) FE frequencies, Hz.
    Phi_s : numpy.ndarray
        (m, k_all) FE shapes at the sensors.
    frequency_hz : numpy.ndarray
        Measured frequencies, Hz.
    max_condition : float
    max_modes : int
    first : int, optional
        FE mode that must be in the basis (the one the measured mode is paired with).
    exclude : sequence of int
        FE modes never taken (e.g. the paired mode's aliased partners).
    max_auto_mac : float, optional

    Returns
    -------
    list of int
        Indices into the FE modes, ascending.
    """
    dist = np.min(np.abs(np.log(fe_frequency[:, None] / np.asarray(frequency_hz)[None, :])), axis=1)
    order = [int(j) for j in np.argsort(dist) if int(j) not in set(exclude) and j != first]
    if first is not None:
        order = [int(first)] + order
    auto = None if max_auto_mac is None else sensor_auto_mac(Phi_s)
    chosen = []
    for j in order:
        if len(chosen) >= max_modes:
            break
        if auto is not None and chosen and auto[j, chosen].max() > max_auto_mac:
            continue
        trial = chosen + [j]
        if basis_condition(Phi_s[:, trial]) <= max_condition:
            chosen = trial
    return sorted(chosen)


def mdre(fe_frequency, Phi, C, frequency_hz, phi_m, noise):
    """Regularised expansion: minimum dynamic residual in the FE modal basis (see module doc).

    Parameters
    ----------
    fe_frequency : numpy.ndarray
        (k,) FE frequencies, Hz (> 0).
    Phi : numpy.ndarray
        (k, n_dofs) unit-modal-mass FE shapes.
    C : scipy.sparse matrix
        (m, n_dofs) sensor rows.
    frequency_hz : numpy.ndarray
        (n_modes,) measured frequencies, Hz.
    phi_m : numpy.ndarray
        (n_modes, m) real measured shapes.
    noise : float
        Relative sensor noise level (e.g. 0.02): the target misfit |C phi - phi_m| / |phi_m|.

    Returns
    -------
    shapes : numpy.ndarray
        (n_modes, n_dofs).
    misfit : numpy.ndarray
        (n_modes,) achieved relative sensor misfit.
    maps : numpy.ndarray
        (n_modes, k, m) linear maps phi_m -> q at the chosen alpha (phi = Phi^T q), for the noise gain.
    """
    if not 0 < noise < 1:
        raise InputError(f"noise level must be in (0, 1), got {noise}")
    lam = (2 * np.pi * np.asarray(fe_frequency, dtype=float)) ** 2
    if np.any(lam <= 0):
        raise InputError("regularised expansion needs FE frequencies > 0 (no rigid-body modes)")
    A = np.asarray(C @ np.atleast_2d(Phi).T)  # (m, k)
    shapes, misfits, maps = [], [], []
    for f, pm in zip(np.asarray(frequency_hz, dtype=float), np.asarray(phi_m, dtype=float)):
        w = (lam - (2 * np.pi * f) ** 2) ** 2 / lam
        scale = w.mean() / max(np.linalg.norm(A, 2) ** 2, 1e-300)

        def solve(log_a):
            a = scale * 10.0**log_a
            R = np.linalg.solve(np.diag(w) + a * A.T @ A, a * A.T)
            return R, np.linalg.norm(A @ (R @ pm) - pm) / np.linalg.norm(pm)

        lo, hi = -12.0, 12.0  # misfit decreases monotonically with alpha
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if solve(mid)[1] > noise else (lo, mid)
        R, r = solve(hi)
        shapes.append(np.atleast_2d(Phi).T @ (R @ pm))
        misfits.append(r)
        maps.append(R)
    return np.array(shapes), np.array(misfits), np.array(maps)
