"""Stabilization diagram and fully automatic pole selection.

A pole of order p is *stable* when the previous order has a pole within ``tol_frequency``
(relative) in frequency, ``tol_damping`` (relative) in damping ratio and with a shape
MAC above ``tol_mac``.  Automatic selection clusters the stable physical poles in
frequency (single linkage, relative gap ``tol_cluster``; a cluster holding two poles of one
order in enough orders is two modes and is split), keeps clusters that appear
in at least ``min_fraction`` of the orders, and represents each by the member nearest
to the cluster's median frequency and damping.  The user gives only the band.
"""

import numpy as np
import xarray as xr

from hcdamp.ema.lscf import pole_frequency_damping
from hcdamp.ema.mac import mac_columns

#: Gap between the two halves of a split cluster, in the sum of their frequency standard deviations.
SPLIT_CONTRAST = 2.0


def diagram(orders, band, tol_frequency=0.005, tol_damping=0.05, tol_mac=0.95, max_damping=0.2):
    """Build the stabilization diagram from :func:`hcdamp.ema.lscf.poles_all_orders` output.

    Parameters
    ----------
    orders : list of dict
        ``order``, ``poles`` (rad/s), ``shapes`` (n_outputs, n_poles) per order.
    band : (float, float)
        Frequency band (Hz); poles outside it are dropped.
    tol_frequency, tol_damping, tol_mac : float
        Stability criteria against the previous order.
    max_damping : float
        Poles with larger damping ratios (or negative ones) count as non-physical.

    Returns
    -------
    xarray.Dataset
        Over ``pole``: ``frequency`` (Hz), ``damping_ratio``, ``order``, booleans
        ``stable_frequency``, ``stable_damping``, ``stable_mac``, ``stable`` (all three),
        and ``shape(pole, output)`` complex on the FRF outputs listed in attrs ``outputs``.
    """
    rows = []
    prev = None
    for entry in orders:
        fn, zeta = pole_frequency_damping(entry["poles"])
        keep = (fn >= band[0]) & (fn <= band[1]) & (zeta > 0) & (zeta < max_damping)
        fn, zeta, shapes = fn[keep], zeta[keep], entry["shapes"][:, keep]
        sf = np.zeros(fn.size, bool)
        sd = np.zeros(fn.size, bool)
        sm = np.zeros(fn.size, bool)
        if prev is not None and prev[0].size and fn.size:
            j = np.argmin(np.abs(fn[:, None] - prev[0][None, :]), axis=1)
            sf = np.abs(fn - prev[0][j]) <= tol_frequency * fn
            sd = np.abs(zeta - prev[1][j]) <= tol_damping * zeta
            sm = mac_columns(shapes, prev[2][:, j]) >= tol_mac
        rows.append((np.full(fn.size, entry["order"]), fn, zeta, sf, sd, sm, shapes))
        prev = (fn, zeta, shapes)
    cat = [np.concatenate([r[i] for r in rows]) for i in range(6)]
    shapes = np.concatenate([r[6] for r in rows], axis=1).T
    return xr.Dataset(
        {
            "frequency": ("pole", cat[1], {"units": "Hz"}),
            "damping_ratio": ("pole", cat[2], {"units": "1"}),
            "order": ("pole", cat[0].astype(int)),
            "stable_frequency": ("pole", cat[3]),
            "stable_damping": ("pole", cat[4]),
            "stable_mac": ("pole", cat[5]),
            "stable": ("pole", cat[3] & cat[4] & cat[5]),
            "shape": (("pole", "output"), shapes),
        },
        attrs={"outputs": [int(i) for i in orders[0]["outputs"]] if orders else [],"tol_frequency": tol_frequency, "tol_damping": tol_damping, "tol_mac": tol_mac,
               "max_damping": max_damping, "n_orders": len(orders), "band": list(band)},
    )


def select(diag, min_fraction=0.3, tol_cluster=0.005, edge=0.01):
    """Pick physical poles automatically from a stabilization diagram.

    Parameters
    ----------
    diag : xarray.Dataset
        From :func:`diagram`.
    min_fraction : float
        A cluster must hold stable poles from at least this fraction of the orders.
    tol_cluster : float
        Relative frequency gap that separates two clusters.
    edge : float
        Poles within this fraction of the band width from either band edge are ignored
        (band-edge poles model out-of-band modes).

    Returns
    -------
    xarray.Dataset
        Over ``mode``: ``frequency``, ``damping_ratio`` (of the representative pole),
        ``frequency_spread``, ``damping_spread`` (cluster standard deviations), ``count``
        (orders in the cluster), ``shape(mode, output)`` (outputs as in the diagram).
    """
    lo, hi = diag.attrs["band"]
    margin = edge * (hi - lo)
    ok = diag["stable"].values & (diag["frequency"].values > lo + margin) & (diag["frequency"].values < hi - margin)
    idx = np.flatnonzero(ok)
    fn = diag["frequency"].values[idx]
    order = np.argsort(fn)
    idx, fn = idx[order], fn[order]
    clusters = np.split(idx, np.flatnonzero(np.diff(fn) > tol_cluster * fn[1:]) + 1) if idx.size else []
    need = max(3, min_fraction * diag.attrs["n_orders"])
    clusters = [part for members in clusters for part in _split_pairs(diag, members, need, tol_cluster)]
    picked = []
    for members in clusters:
        members = _one_per_order(diag, members)
        if members.size < need:
            continue
        f = diag["frequency"].values[members]
        z = diag["damping_ratio"].values[members]
        dist = np.abs(f / np.median(f) - 1) / tol_cluster + np.abs(z / np.median(z) - 1) / 0.05
        best = members[np.argmin(dist)]
        picked.append((best, f.std(), z.std(), members.size))
    best = np.array([p[0] for p in picked], dtype=int)
    return xr.Dataset(
        {
            "frequency": ("mode", diag["frequency"].values[best], {"units": "Hz"}),
            "damping_ratio": ("mode", diag["damping_ratio"].values[best], {"units": "1"}),
            "frequency_spread": ("mode", np.array([p[1] for p in picked]), {"units": "Hz"}),
            "damping_spread": ("mode", np.array([p[2] for p in picked])),
            "count": ("mode", np.array([p[3] for p in picked], dtype=int)),
            "shape": (("mode", "output"), diag["shape"].values[best]),
        },
        attrs={"min_fraction": min_fraction, "tol_cluster": tol_cluster, "outputs": diag.attrs["outputs"]},
    )


def _split_pairs(diag, members, need, tol_cluster):
    """Split a cluster that holds two modes: two stable poles of one order, in at least `need` orders.

    Single linkage chains two close modes (402.0/406.5 Hz, ζ = 0.010 each) into one cluster
    through the single merged pole that low orders place between them; one representative
    per cluster then drops one of two modes the diagram holds at every higher order.  The
    split is at the median, over those orders, of the midpoint of their widest gap between
    consecutive poles, if the two sides' median frequencies are at least `tol_cluster` apart
    (relative: the gap single linkage would have needed) and :data:`SPLIT_CONTRAST` times the
    sum of the sides' standard deviations (two modes, not the scattered poles of one heavily
    damped mode under loosened criteria); each side is split again if it still holds pairs.

    Returns
    -------
    list of ndarray
        The member indices of each cluster.
    """
    f = diag["frequency"].values[members]
    o = diag["order"].values[members]
    cuts = []
    for order in np.unique(o):
        fo = np.sort(f[o == order])
        if fo.size >= 2:
            k = int(np.argmax(np.diff(fo)))
            cuts.append(0.5 * (fo[k] + fo[k + 1]))
    if len(cuts) < need:
        return [members]
    cut = np.median(cuts)
    low, high = members[f < cut], members[f >= cut]
    if not (low.size and high.size):
        return [members]
    fl, fh = diag["frequency"].values[low], diag["frequency"].values[high]
    gap = np.median(fh) - np.median(fl)
    if gap < tol_cluster * np.median(fh) or gap < SPLIT_CONTRAST * (fl.std() + fh.std()):
        return [members]
    return _split_pairs(diag, low, need, tol_cluster) + _split_pairs(diag, high, need, tol_cluster)


def _one_per_order(diag, members):
    """Keep, per order, the cluster member nearest the cluster's median frequency."""
    f = diag["frequency"].values[members]
    o = diag["order"].values[members]
    med = np.median(f)
    keep = []
    for order in np.unique(o):
        sub = members[o == order]
        keep.append(sub[np.argmin(np.abs(diag["frequency"].values[sub] - med))])
    return np.asarray(keep, dtype=int)

