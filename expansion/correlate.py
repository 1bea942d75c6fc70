"""Test-FE correlation: MAC, one-to-one pairing, frequency error, COMAC, orthogonality.

All shapes here are (mode, dof) arrays over the same DOFs (sensor channels, or a model's DOFs
for expanded shapes).  :func:`correlate` returns one xarray Dataset ready for a report.

The arithmetic of MAC, pairing and COMAC is :mod:`hcdamp.data.correlation` (one
implementation for ``ema`` and ``expansion``), whose convention is (dof, mode): the
functions below are adaptors that transpose their (mode, dof) arguments explicitly.
"""

import numpy as np
import xarray as xr

from hcdamp.data import correlation as _correlation
from hcdamp.data.errors import InputError


def _columns(a):
    """(mode, dof) rows -> the (dof, mode) columns of :mod:`hcdamp.data.correlation` (1-D: one mode)."""
    return np.atleast_2d(np.asarray(a)).T


def mac(a, b, M=None):
    """Modal assurance criterion matrix, (n_a, n_b), in [0, 1].

    Parameters
    ----------
    a, b : array_like
        (n_a, n_dof), (n_b, n_dof) real or complex shapes.
    M : scipy.sparse matrix, optional
        Weighting (mass) matrix; MAC is then |a^H M b|^2 / (a^H M a)(b^H M b).
    """
    return _correlation.mac(_columns(a), _columns(b), weight=M)


def pair_modes(mac_matrix, f_test, f_fe, window=0.2, min_mac=0.5):
    """One-to-one pairing of test and FE modes maximising total MAC within a frequency window.

    :func:`hcdamp.data.correlation.pair` (Hungarian assignment), as one index per test mode.

    Parameters
    ----------
    mac_matrix : numpy.ndarray
        (n_test, n_fe) MAC.
    f_test, f_fe : array_like
        Frequencies, Hz.
    window : float
        Admissible relative frequency difference |f_fe - f_test| / f_test.
    min_mac : float
        Pairs below this MAC are left unpaired.

    Returns
    -------
    numpy.ndarray
        (n_test,) index of the paired FE mode, -1 where none.
    """
    f_test = np.asarray(f_test, float)
    pairs = _correlation.pair(mac_matrix, min_mac=min_mac, frequency=(f_test, f_fe), window=window)
    out = np.full(f_test.size, -1)
    out[pairs[:, 0]] = pairs[:, 1]
    return out


def comac(a, b, scale=False):
    """COMAC per DOF of paired shape sets a, b (n_pairs, n_dof), in [0, 1].

    Row r of `a` is paired with row r of `b`.  :func:`hcdamp.data.correlation.comac`;
    `scale` (default False here: the rows are taken as they are) first scales each row of
    `b` onto `a` by its modal scale factor — :func:`correlate` does, because test and FE
    shapes are normalised differently.
    """
    a, b = _columns(a), _columns(b)
    n = min(a.shape[1], b.shape[1])
    return _correlation.comac(a, b, pairs=np.stack([np.arange(n)] * 2, axis=1), scale=scale)


def orthogonality(shapes, M):
    """Normalised mass cross-orthogonality phi_i^T M phi_j / sqrt(...), (n, n); identity is ideal."""
    s = np.real(np.atleast_2d(shapes))
    P = s @ (M @ s.T)
    d = np.sqrt(np.abs(np.diag(P)))
    return P / np.maximum(np.outer(d, d), 1e-300)


def correlate(test_f, test_shape, fe_f, fe_shape_sensors, channels, expanded=None, fe_shape_full=None,
              M=None, window=0.2, min_mac=0.5):
    """Correlate test modes with FE modes (at the sensors, and optionally full-field).

    Parameters
    ----------
    test_f : array_like
        (n_test,) Hz.
    test_shape : array_like
        (n_test, n_sensors) measured shapes (real, e.g. from expansion.measured.real_shapes).
    fe_f : array_like
        (n_fe,) Hz.
    fe_shape_sensors : array_like
        (n_fe, n_sensors) FE shapes at the sensors (C phi).
    channels : list of str
    expanded : array_like, optional
        (n_test, n_dof) expanded test shapes.
    fe_shape_full : array_like, optional
        (n_fe, n_dof) FE shapes on every DOF (needed with `expanded`).
    M : scipy.sparse matrix, optional
        Mass: weights the full-field MAC and gives the orthogonality of the expanded shapes.
    window, min_mac : float
        Pairing settings (:func:`pair_modes`).

    Returns
    -------
    xarray.Dataset
        ``mac(test, fe)``, ``pair(test)`` (FE mode index, -1 = unpaired), ``fe_frequency(test)``,
        ``delta_f_pct(test)`` (100 (f_test - f_fe)/f_fe), ``paired_mac(test)``, ``comac(channel)``,
        and with `expanded`: ``mac_expanded(test, fe)``, ``orthogonality(test, test_)``.
    """
    test_f, fe_f = np.asarray(test_f, float), np.asarray(fe_f, float)
    A = mac(test_shape, fe_shape_sensors)
    pair = pair_modes(A, test_f, fe_f, window, min_mac)
    ok = pair >= 0
    fe_pf = np.where(ok, fe_f[np.maximum(pair, 0)], np.nan)
    ds = xr.Dataset(
        {
            "mac": (("test", "fe"), A, {"units": "1", "long_name": "MAC at the sensors"}),
            "pair": ("test", pair),
            "fe_frequency": ("test", fe_pf, {"units": "Hz"}),
            "delta_f_pct": ("test", 100 * (test_f - fe_pf) / fe_pf, {"units": "%"}),
            "paired_mac": ("test", np.where(ok, A[np.arange(A.shape[0]), np.maximum(pair, 0)], np.nan), {"units": "1"}),
        },
        coords={"test": np.arange(1, test_f.size + 1), "fe": np.arange(1, fe_f.size + 1),
                "test_frequency": ("test", test_f, {"units": "Hz"}), "fe_mode_frequency": ("fe", fe_f, {"units": "Hz"}),
                "channel": list(channels)},
        attrs={"pairing_window": window, "pairing_min_mac": min_mac},
    )
    fs = np.asarray(fe_shape_sensors)
    cm = comac(np.asarray(test_shape)[ok], fs[pair[ok]], scale=True) if ok.any() else np.full(len(channels), np.nan)
    ds["comac"] = ("channel", cm, {"units": "1"})
    if expanded is not None:
        if fe_shape_full is None:
            raise InputError("full-field FE shapes are needed to correlate expanded shapes")
        ds["mac_expanded"] = (("test", "fe"), mac(expanded, fe_shape_full, M),
                              {"units": "1", "long_name": "full-field MAC" + (" (mass-weighted)" if M is not None else "")})
        if M is not None:
            ds["orthogonality"] = (("test", "test_"), orthogonality(expanded, M), {"units": "1"})
    return ds
