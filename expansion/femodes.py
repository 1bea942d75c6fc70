"""Normal modes of a model and of its sensor-pinned structure (sparse shift-invert Lanczos)."""

import numpy as np
import scipy.sparse.linalg as sla
import xarray as xr

from data.errors import InputError


def eigs_below(K, M, fmax_hz, start=12):
    """All eigenpairs of K v = lambda M v with frequency below `fmax_hz` (at least one).

    Parameters
    ----------
    K, M : scipy.sparse matrix
        Symmetric, M positive definite.
    fmax_hz : float
        Upper frequency, Hz.
    start : int
        First number of modes asked for; doubled until the band is covered.

    Returns
    -------
    freq : numpy.ndarray
        (k,) frequencies, Hz, ascending.
    vecs : numpy.ndarray
        (n, k) M-orthonormal eigenvectors.
    """
    n = K.shape[0]
    sigma = -1.0  # rad^2/s^2: just below zero, so free (singular-K) models factorise too
    k = min(start, n - 2)
    while True:
        lam, vecs = sla.eigsh(K.tocsc(), k=k, M=M.tocsc(), sigma=sigma, which="LM")
        order = np.argsort(lam)
        lam, vecs = lam[order], vecs[:, order]
        freq = np.sqrt(np.clip(lam, 0, None)) / (2 * np.pi)
        if freq[-1] > fmax_hz or k >= n - 2:
            keep = max(1, int(np.searchsorted(freq, fmax_hz, side="right")))
            return freq[:keep], vecs[:, :keep]
        k = min(2 * k, n - 2)


def fe_modes(model, fmax_hz=None, count=None):
    """Normal modes of a FEModel, unit modal mass, largest UZ entry positive.

    Parameters
    ----------
    model : data.femodel.FEModel
    fmax_hz : float, optional
        Return every mode below this frequency, Hz.
    count : int, optional
        Or the lowest `count` modes.

    Returns
    -------
    xarray.Dataset
        ``frequency(mode)`` Hz, ``shape(mode, dof)`` (m or rad per sqrt(kg)), DOF table coords.
    """
    if (fmax_hz is None) == (count is None):
        raise InputError("give either fmax_hz or count for the FE modes")
    if count is not None:
        lam, vecs = sla.eigsh(model.K.tocsc(), k=int(count), M=model.M.tocsc(), sigma=-1.0, which="LM")
        order = np.argsort(lam)
        freq, vecs = np.sqrt(np.clip(lam[order], 0, None)) / (2 * np.pi), vecs[:, order]
    else:
        freq, vecs = eigs_below(model.K, model.M, fmax_hz)
    uz = model.dofs["component"].values == "UZ"
    big = np.argmax(np.abs(vecs[uz]), axis=0)
    vecs = vecs * np.sign(vecs[uz][big, np.arange(vecs.shape[1])])
    return xr.Dataset(
        {
            "frequency": ("mode", freq, {"units": "Hz"}),
            "shape": (("mode", "dof"), vecs.T, {"units": "m/sqrt(kg) (UZ), rad/sqrt(kg) (ROTX, ROTY)"}),
        },
        coords={"mode": np.arange(1, freq.size + 1), **model.dofs.coords},
        attrs={"normalisation": "unit modal mass"},
    )
