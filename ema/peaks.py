"""Mode indicators of an FRF matrix and peak picking on them.

* MIF sum: Σ_o,i |H_oi(f)| — robust, every channel adds;
* CMIF: singular values of the (response × reference) matrix per line (Shih et al. 1988);
  with one reference the first CMIF is the Euclidean norm of the FRF column.

Peaks are local maxima of the indicator (in dB) with a minimum prominence; for a
transmissibility the rigid background ("1") is removed first so weak modes stand out.
"""

import numpy as np
from scipy.signal import find_peaks

from hcdamp.data.errors import InputError


def mif_sum(values):
    """Sum of FRF magnitudes over all (response, reference) columns, shape (F,)."""
    v = np.asarray(values)
    return np.abs(v).reshape(v.shape[0], -1).sum(axis=1)


def cmif(values):
    """Complex mode indicator function: singular values per line, shape (F, min(n_o, n_i))."""
    v = np.asarray(values)
    if v.ndim != 3:
        raise InputError("CMIF needs FRF values shaped (frequency, response, reference)")
    return np.linalg.svd(v, compute_uv=False)


def pick(values, frequency, indicator="sum", min_prominence_db=3.0, background=None):
    """Frequencies of the peaks of a mode indicator.

    Parameters
    ----------
    values : array_like, shape (F, n_o, n_i)
        FRF lines, complex.
    frequency : array_like, shape (F,)
        Line frequencies (Hz).
    indicator : {"sum", "cmif"}
        Which indicator to use (the first CMIF singular value for "cmif").
    min_prominence_db : float
        Minimum prominence of a peak (dB of the indicator).
    background : complex or None
        Constant subtracted from every FRF before the indicator (1 for a transmissibility).

    Returns
    -------
    ndarray of int
        Line indices of the peaks, increasing in frequency (band-edge lines excluded).
    """
    v = np.asarray(values)
    if background is not None:
        v = v - background
    if indicator == "sum":
        ind = mif_sum(v)
    elif indicator == "cmif":
        ind = cmif(v)[:, 0]
    else:
        raise InputError(f"unknown mode indicator {indicator!r}; use 'sum' or 'cmif'")
    db = 20 * np.log10(np.maximum(ind, 1e-300))
    idx, _ = find_peaks(db, prominence=min_prominence_db)
    return idx[(idx > 0) & (idx < len(frequency) - 1)]
