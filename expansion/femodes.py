"""Normal modes of a model and of its sensor-pinned structure (sparse shift-invert Lanczos).

The shift-invert operator (K - sigma M)^-1 is factorised once per call, by SuperLU in
symmetric mode with a minimum-degree ordering on A^T + A (K - sigma M is positive definite
for sigma < 0), and shared by the rounds of :func:`eigs_below`; scipy's default inside
``eigsh`` (COLAMD, unsymmetric mode) factorised each round anew and took ~3x longer per
factorisation on the 112x104 plate (BENCHMARKS.md, Expansion).
"""

import numpy as np
import scipy.sparse.linalg as sla
import xarray as xr

from hcdamp.data.errors import InputError


SIGMA = -1.0  # rad^2/s^2: just below zero, so free (singular-K) models factorise too


PIVOT_THRESHOLD = 0.01  # SuperLU diag_pivot_thresh in symmetric mode


def symmetric_lu(A, permc_spec="MMD_AT_PLUS_A"):
    """SuperLU of a structurally symmetric matrix in symmetric mode: diagonal pivots where they pass
    :data:`PIVOT_THRESHOLD`, a fill-reducing ordering on A^T + A (or `permc_spec`, e.g. "NATURAL")."""
    return sla.splu(A.tocsc(), permc_spec=permc_spec, diag_pivot_thresh=PIVOT_THRESHOLD,
                    options=dict(SymmetricMode=True))


def shift_invert(K, M, sigma=SIGMA):
    """(K - sigma M)^-1 as a LinearOperator (one sparse LU), for ``eigsh(..., OPinv=...)``."""
    return sla.LinearOperator(K.shape, matvec=symmetric_lu(K - sigma * M).solve, dtype=float)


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
    k = min(start, n - 2)
    K, M = K.tocsc(), M.tocsc()
    op = shift_invert(K, M)
    while True:
        lam, vecs = sla.eigsh(K, k=k, M=M, sigma=SIGMA, which="LM", OPinv=op)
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
        K, M = model.K.tocsc(), model.M.tocsc()
        lam, vecs = sla.eigsh(K, k=int(count), M=M, sigma=SIGMA, which="LM", OPinv=shift_invert(K, M))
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
