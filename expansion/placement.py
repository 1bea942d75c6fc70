"""Pre-test sensor placement: effective independence and an observability check.

* Effective independence (Kammer 1991): from candidate locations, delete one at a time
  the candidate that contributes least to the Fisher information Phi_s^T Phi_s of the
  target modes (smallest diagonal of the projector Phi_s (Phi_s^T Phi_s)^-1 Phi_s^T).
* :func:`check_layout`: rank of the target modes at the sensors, AutoMAC (can two modes be
  told apart?) and per-mode visibility (RMS at the sensors relative to the RMS over the
  structure); flags layouts that cannot see or distinguish a mode.
"""

import numpy as np
import xarray as xr

from hcdamp.data.errors import InputError
from hcdamp.expansion.correlate import mac

MAX_AUTOMAC = 0.5  # off-diagonal AutoMAC above this: two target modes look alike at the sensors
MIN_VISIBILITY = 0.2  # sensor RMS / field RMS below this: the layout hardly sees the mode


def effective_independence(Phi_c, n_sensors):
    """Choose `n_sensors` of the candidate rows by Kammer's effective independence.

    Parameters
    ----------
    Phi_c : array_like
        (n_candidates, k) target mode shapes at the candidate locations.
    n_sensors : int
        Number to keep, >= k.

    Returns
    -------
    numpy.ndarray
        Indices of the kept candidates, ascending.
    """
    Phi_c = np.asarray(Phi_c, dtype=float)
    n, k = Phi_c.shape
    if not k <= n_sensors <= n:
        raise InputError(f"effective independence needs k={k} <= sensors={n_sensors} <= candidates={n}")
    keep = np.arange(n)
    while keep.size > n_sensors:
        P = Phi_c[keep]
        Q, _ = np.linalg.qr(P)
        ed = np.sum(Q**2, axis=1)  # diagonal of the projector
        keep = np.delete(keep, np.argmin(ed))
    return keep


def check_layout(Phi_s, Phi_full_rms, labels=None):
    """Observability and distinguishability of target modes with a sensor layout.

    Parameters
    ----------
    Phi_s : array_like
        (k, m) target mode shapes at the sensors.
    Phi_full_rms : array_like
        (k,) RMS of each mode's deflection over the structure (same units).
    labels : list of str, optional

    Returns
    -------
    xarray.Dataset
        ``automac(mode, mode_)``, ``visibility(mode)``, ``flag(mode)`` (text, "" if fine),
        attrs ``rank`` and ``ok``.
    """
    Phi_s = np.atleast_2d(np.asarray(Phi_s, dtype=float))
    k, m = Phi_s.shape
    labels = [str(i + 1) for i in range(k)] if labels is None else list(labels)
    am = mac(Phi_s, Phi_s)
    vis = np.sqrt(np.mean(Phi_s**2, axis=1)) / np.maximum(np.asarray(Phi_full_rms, dtype=float), 1e-300)
    rank = int(np.linalg.matrix_rank(Phi_s, tol=1e-6 * np.abs(Phi_s).max()))
    flags = []
    for i in range(k):
        issues = []
        if vis[i] < MIN_VISIBILITY:
            issues.append(f"the sensors hardly see mode {labels[i]} (visibility {vis[i]:.2f} < {MIN_VISIBILITY})")
        alike = [labels[j] for j in range(k) if j != i and am[i, j] > MAX_AUTOMAC]
        if alike:
            issues.append(f"mode {labels[i]} looks like {', '.join(alike)} at the sensors (AutoMAC > {MAX_AUTOMAC})")
        flags.append("; ".join(issues))
    if rank < k:
        flags = [f + ("; " if f else "") + f"the target modes have rank {rank} < {k} at the sensors" for f in flags]
    return xr.Dataset(
        {
            "automac": (("mode", "mode_"), am, {"units": "1"}),
            "visibility": ("mode", vis, {"units": "1"}),
            "flag": ("mode", np.array(flags, dtype=str)),
        },
        coords={"mode": labels, "mode_": labels},
        attrs={"rank": rank, "ok": int(rank == k and not any(flags)), "n_sensors": m},
    )
