"""Shape correlation: MAC, AutoMAC, COMAC and one-to-one mode pairing — the one implementation.

Axis convention: every shape set is an array over **(dof, mode)** — columns are modes, as
in the modal matrix Φ.  A 1-D array is one mode.  The modes datasets store ``shape(mode,
dof)`` (rows are modes): pass ``ds["shape"].values.T``.  :mod:`hcdamp.ema.mac` uses this
convention directly; :mod:`hcdamp.expansion.correlate` keeps its (mode, dof) functions as
documented adaptors that transpose at the call.

Definitions

- MAC_ij = |a_iᴴ W b_j|² / ((a_iᴴ W a_i)(b_jᴴ W b_j)) (Allemang & Brown 1982; W = I, or a
  mass matrix for a mass-weighted MAC); 0 where a shape is zero.
- COMAC_k over paired modes r: |Σ_r a_kr b̃_kr*|² / (Σ_r |a_kr|² Σ_r |b̃_kr|²), with
  b̃_r = MSF_r b_r scaled onto a_r by the modal scale factor MSF_r = a_rᴴ b_r / b_rᴴ b_r
  (so the arbitrary scale, sign and phase of each mode drop out).  The modulus is taken of
  the sum, not of each term (the form of Lieven & Ewins 1988 with |·| per term): a DOF
  whose sign disagrees between the sets in some modes — a sensor at the wrong place — then
  lowers its COMAC instead of passing unseen.
- Pairing: one-to-one assignment maximising the total MAC (Hungarian algorithm,
  ``scipy.optimize.linear_sum_assignment``), optionally only between modes whose relative
  frequency difference is within a window; pairs below a minimum MAC are dropped.
"""

import numpy as np
from scipy.optimize import linear_sum_assignment

from hcdamp.data.errors import InputError


def shapes(a, name="shapes", finite=True):
    """`a` as a 2-D (dof, mode) array (1-D: one mode), finite unless `finite` is False; InputError otherwise."""
    a = np.asarray(a)
    if a.ndim == 1:
        a = a[:, None]
    if a.ndim != 2 or a.shape[0] == 0:
        raise InputError(f"{name} must be shaped (dof, mode), got shape {a.shape}")
    if not np.issubdtype(a.dtype, np.number):
        raise InputError(f"{name} must be numbers, got dtype {a.dtype}")
    if finite and not np.all(np.isfinite(a)):
        raise InputError(f"{name} has NaN or infinite entries")
    return a


def _same_dofs(a, b):
    if a.shape[0] != b.shape[0]:
        raise InputError(f"MAC needs shapes over the same DOFs, got {a.shape[0]} and {b.shape[0]} DOFs")


def mac(a, b, weight=None):
    """MAC matrix between the modes of `a` (dof, n) and `b` (dof, m).

    Parameters
    ----------
    a, b : array_like
        Real or complex shapes, (dof, n) and (dof, m).
    weight : array_like or scipy.sparse matrix, optional
        (dof, dof) Hermitian weighting, e.g. the mass matrix: MAC = |aᴴWb|²/((aᴴWa)(bᴴWb)).

    Returns
    -------
    numpy.ndarray
        (n, m), in [0, 1]; 0 where either shape is zero.
    """
    a, b = shapes(a, "a"), shapes(b, "b")
    _same_dofs(a, b)
    wa = a if weight is None else weight @ a
    wb = b if weight is None else weight @ b
    num = np.abs(a.conj().T @ wb) ** 2
    den = np.outer(np.real(np.sum(a.conj() * wa, axis=0)), np.real(np.sum(b.conj() * wb, axis=0)))
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 0, num / np.where(den > 0, den, 1.0), 0.0)


def mac_columns(a, b):
    """MAC between matching columns of `a` and `b` (both (dof, n)); returns (n,).

    NaN entries give NaN for their column (no error: the stabilization diagram compares
    candidate poles' shapes, some of which are undefined).
    """
    a, b = shapes(a, "a", finite=False), shapes(b, "b", finite=False)
    _same_dofs(a, b)
    num = np.abs(np.sum(a.conj() * b, axis=0)) ** 2
    den = np.sum(np.abs(a) ** 2, axis=0) * np.sum(np.abs(b) ** 2, axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 0, num / np.where(den > 0, den, 1.0), 0.0)


def automac(a):
    """AutoMAC ``mac(a, a)``: off-diagonal values near 1 flag spatially aliased or repeated shapes."""
    return mac(a, a)


def pair(mac_matrix, min_mac=0.6, frequency=None, window=None):
    """Pair modes one-to-one by maximum total MAC (Hungarian assignment).

    Parameters
    ----------
    mac_matrix : array_like, shape (n, m)
        MAC between the row set and the column set.
    min_mac : float
        Pairs with MAC below it are dropped.
    frequency : (array_like, array_like), optional
        Frequencies (Hz) of the row modes (n,) and the column modes (m,); with `window`,
        only modes with |f_col − f_row| <= window · f_row may pair.
    window : float, optional
        Admissible relative frequency difference (needs `frequency`).

    Returns
    -------
    numpy.ndarray, int, shape (k, 2)
        Index pairs (row, column), sorted by row.
    """
    m = np.asarray(mac_matrix, dtype=float)
    if m.ndim != 2:
        raise InputError(f"a MAC matrix must be 2-D, got shape {m.shape}")
    score = m
    if window is not None:
        if frequency is None:
            raise InputError("a pairing frequency window needs the modes' frequencies")
        f_row, f_col = (np.asarray(f, dtype=float) for f in frequency)
        if f_row.shape != (m.shape[0],) or f_col.shape != (m.shape[1],):
            raise InputError(f"{f_row.size} and {f_col.size} frequencies for a {m.shape[0]} x {m.shape[1]} MAC")
        ok = np.abs(f_col[None, :] - f_row[:, None]) <= window * f_row[:, None]
        score = np.where(ok, m, -1.0)
    rows, cols = linear_sum_assignment(-score)
    keep = score[rows, cols] >= min_mac
    return np.stack([rows[keep], cols[keep]], axis=1).astype(int)


def comac(a, b, pairs=None, scale=True):
    """Coordinate MAC per DOF over paired modes; values well below 1 flag bad sensors.

    Parameters
    ----------
    a, b : array_like
        (dof, n) and (dof, m) shapes over the same DOFs.
    pairs : array_like, shape (k, 2), optional
        Mode pairs (column of `a`, column of `b`); default :func:`pair` of their MAC.
    scale : bool
        Scale each paired mode of `b` onto `a` by its modal scale factor first (default),
        so the modes' arbitrary normalisation, sign and phase drop out.  False only for
        shapes already on one scale.

    Returns
    -------
    numpy.ndarray, shape (dof,)
        In [0, 1]; 0 at a DOF where either set is zero in every paired mode.
    """
    a, b = shapes(a, "a"), shapes(b, "b")
    _same_dofs(a, b)
    pairs = pair(mac(a, b)) if pairs is None else np.asarray(pairs, dtype=int).reshape(-1, 2)
    if pairs.size == 0:
        raise InputError("COMAC needs at least one pair of modes")
    pa, pb = a[:, pairs[:, 0]], b[:, pairs[:, 1]]
    if scale:
        norm = np.sum(np.abs(pb) ** 2, axis=0)
        msf = np.sum(pb.conj() * pa, axis=0) / np.where(norm > 0, norm, 1.0)  # b scaled onto a: a ≈ msf b
        pb = pb * msf[None, :]
    num = np.abs(np.sum(pa * pb.conj(), axis=1)) ** 2
    den = np.sum(np.abs(pa) ** 2, axis=1) * np.sum(np.abs(pb) ** 2, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 0, num / np.where(den > 0, den, 1.0), 0.0)
