"""Modal assurance criterion (MAC), AutoMAC, COMAC and mode pairing of identified shapes.

The arithmetic is :mod:`hcdamp.data.correlation` (one implementation for ``ema`` and
``expansion``), whose axis convention this module shares: shapes are arrays over
**(dof, mode)**, complex or real.  The names here are kept for their callers.
"""

from hcdamp.data import correlation as _correlation
from hcdamp.data.correlation import automac, comac, mac, mac_columns  # noqa: F401  (re-exported)

__all__ = ["automac", "comac", "mac", "mac_columns", "pair"]


def pair(mac_matrix, threshold=0.6):
    """Pair modes one-to-one by maximum total MAC (Hungarian assignment).

    :func:`hcdamp.data.correlation.pair` with ``min_mac=threshold``.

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
    return _correlation.pair(mac_matrix, min_mac=threshold)
