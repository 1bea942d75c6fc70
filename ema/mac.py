"""Modal assurance criterion (MAC), AutoMAC, COMAC and mode pairing.

Shapes are arrays over (dof, mode), complex or real.  MAC_ij = |a_iᴴ b_j|² / (a_iᴴa_i · b_jᴴb_j)
(Allemang & Brown 1982); COMAC_k over paired modes (Lieven & Ewins 1988) after scaling each
pair by its modal scale factor.
"""

import numpy as np
from scipy.optimize import linear_sum_assignment

from hcdamp.data.errors import InputError


def _shapes(a, name):
    a = np.asarray(a)
    if a.ndim == 1:
        a = a[:, None]
    if a.ndim != 2 or a.shape[0] == 0:
        raise InputError(f"{name} must be shaped (dof, mode)")
    if not np.all(np.isfinite(a)):
        raise InputError(f"{name} has NaN or infinite entries")
    return a


def mac(a, b):
    """MAC matrix between shape sets `a` (dof, n) and `b` (dof, m); returns (n, m) in [0, 1]."""
    a, b = _shapes(a, "a"), _shapes(b, "b")
    if a.shape[0] != b.shape[0]:
        raise InputError(f"shapes have {a.shape[0]} and {b.shape[0]} DOFs; MAC needs the same DOFs")
    num = np.abs(a.conj().T @ b) ** 2
    den = np.outer(np.sum(np.abs(a) ** 2, axis=0), np.sum(np.abs(b) ** 2, axis=0))
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 0, num / den, 0.0)


def mac_columns(a, b):
    """MAC between matching columns of `a` and `b` (both (dof, n)); returns (n,)."""
    a, b = np.asarray(a), np.asarray(b)
    num = np.abs(np.sum(a.conj() * b, axis=0)) ** 2
    den = np.sum(np.abs(a) ** 2, axis=0) * np.sum(np.abs(b) ** 2, axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 0, num / den, 0.0)


def automac(a):
    """AutoMAC (mac(a, a)): off-diagonal values near 1 flag spatially aliased or repeated shapes."""
    return mac(a, a)


def pair(mac_matrix, threshold=0.6):
    """Pair modes one-to-one by maximum total MAC (Hungarian assignment).

    Parameters
    ----------
    mac_matrix : array_like, shape (n, m)
    threshold : float
        Pairs with MAC below it are dropped.

    Returns
    -------
    ndarray, shape (k, 2)
        Index pairs (i into the rows, j into the columns), sorted by i.
    """
    m = np.asarray(mac_matrix, dtype=float)
    rows, cols = linear_sum_assignment(-m)
    keep = m[rows, cols] >= threshold
    return np.stack([rows[keep], cols[keep]], axis=1)


def comac(a, b, pairs=None):
    """Coordinate MAC per DOF over paired modes; values near 0 flag bad sensors.

    Parameters
    ----------
    a, b : array_like, shape (dof, n) and (dof, m)
    pairs : array_like, shape (k, 2), optional
        Mode pairs; default :func:`pair` of their MAC.

    Returns
    -------
    ndarray, shape (dof,)
    """
    a, b = _shapes(a, "a"), _shapes(b, "b")
    pairs = pair(mac(a, b)) if pairs is None else np.asarray(pairs, dtype=int)
    if pairs.size == 0:
        raise InputError("COMAC needs at least one pair of modes")
    pa, pb = a[:, pairs[:, 0]], b[:, pairs[:, 1]]
    msf = np.sum(pa.conj() * pb, axis=0) / np.sum(np.abs(pb) ** 2, axis=0)  # scale b onto a
    pb = pb * msf[None, :]
    num = np.sum(np.abs(pa * pb.conj()), axis=1) ** 2
    den = np.sum(np.abs(pa) ** 2, axis=1) * np.sum(np.abs(pb) ** 2, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 0, num / den, 0.0)
