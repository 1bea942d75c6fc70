"""Spatial aliasing of FE modes at the sensors, and whether an expanded shape is the mode it claims.

With few sensors two FE modes can look alike at the sensors: their restrictions ``C phi_a``
and ``C phi_b`` are nearly parallel (sensor auto-MAC near 1).  A SEREP fit cannot tell them
apart, and a basis that lacks the measured mode but holds its look-alike returns the
look-alike with a perfect sensor fit.  Three checks guard against that:

* :func:`identify` pairs each measured mode with one FE mode (sensor MAC, one-to-one, within
  a frequency window: :func:`hcdamp.expansion.correlate.pair_modes`) and names its aliased partners
  (sensor auto-MAC above :data:`hcdamp.expansion.diagnostics.MAX_SENSOR_AUTOMAC`).  A partner inside
  the frequency window makes the pairing ambiguous: neither the sensors nor the frequency
  identify the mode.  A partner outside it is excluded from the mode's SEREP basis
  (:func:`hcdamp.expansion.serep.auto_basis`).
* :func:`basis_aliasing` is the largest sensor auto-MAC inside a given basis.
* :func:`shape_check` compares the expanded shape with every FE mode (full field,
  mass-weighted): a result that resembles another FE mode more than the paired one, or
  the paired one by less than :data:`hcdamp.expansion.diagnostics.MIN_PAIRED_MAC`, is flagged.
"""

import numpy as np

from hcdamp.expansion.correlate import mac, pair_modes

PAIR_WINDOW = 0.2  # relative frequency window of the pairing (model error of the frequencies)


def sensor_auto_mac(Phi_s):
    """MAC between FE modes restricted to the sensors, (k, k), diagonal zeroed.

    Parameters
    ----------
    Phi_s : numpy.ndarray
        (m, k) FE shapes at the sensors (C Phi^T).
    """
    A = mac(np.asarray(Phi_s).T, np.asarray(Phi_s).T)
    np.fill_diagonal(A, 0.0)
    return A


def identify(fe_frequency, Phi_s, frequency_hz, phi_m, max_auto_mac, window=PAIR_WINDOW):
    """Pair measured modes with FE modes and find the FE modes they cannot be told from.

    Parameters
    ----------
    fe_frequency : numpy.ndarray
        (k,) FE frequencies, Hz.
    Phi_s : numpy.ndarray
        (m, k) FE shapes at the sensors.
    frequency_hz : numpy.ndarray
        (n,) measured frequencies, Hz.
    phi_m : numpy.ndarray
        (n, m) real measured shapes.
    max_auto_mac : float
        Sensor auto-MAC above which two FE modes are aliased.
    window : float
        Relative frequency window of the pairing and of the ambiguity.

    Returns
    -------
    dict
        Per measured mode: ``paired`` (FE index, -1 where no FE mode lies in the window),
        ``alias_mac`` (largest sensor auto-MAC of the paired mode with any other FE mode),
        ``partner`` (that FE mode's index, -1 if none), ``aliased`` (list of FE indices above
        `max_auto_mac`), ``ambiguous`` (bool: an aliased partner lies inside the window).
    """
    f = np.asarray(frequency_hz, dtype=float)
    fe_f = np.asarray(fe_frequency, dtype=float)
    paired = pair_modes(mac(phi_m, np.asarray(Phi_s).T), f, fe_f, window=window, min_mac=0.0)
    auto = sensor_auto_mac(Phi_s)
    n = f.size
    out = dict(paired=paired, alias_mac=np.full(n, np.nan), partner=np.full(n, -1), aliased=[[] for _ in range(n)],
               ambiguous=np.zeros(n, bool))
    for i, j in enumerate(paired):
        if j < 0:
            continue
        out["partner"][i] = int(np.argmax(auto[j]))
        out["alias_mac"][i] = float(auto[j, out["partner"][i]])
        out["aliased"][i] = [int(a) for a in np.flatnonzero(auto[j] > max_auto_mac)]
        near = np.abs(fe_f[out["aliased"][i]] - f[i]) <= window * f[i]
        out["ambiguous"][i] = bool(near.any())
    return out


def basis_aliasing(Phi_s):
    """Largest sensor auto-MAC inside a basis and the pair (positions in the basis) that has it.

    Returns
    -------
    (float, (int, int))
        0 and (0, 0) for a one-mode basis.
    """
    if np.asarray(Phi_s).shape[1] < 2:
        return 0.0, (0, 0)
    A = sensor_auto_mac(Phi_s)
    a, b = np.unravel_index(int(np.argmax(A)), A.shape)
    return float(A[a, b]), (int(a), int(b))


def shape_check(shape, fe_shape, M, paired):
    """Full-field MAC of an expanded shape with every FE mode.

    Parameters
    ----------
    shape : numpy.ndarray
        (n_dofs,) expanded shape.
    fe_shape : numpy.ndarray
        (k, n_dofs) FE shapes.
    M : scipy.sparse matrix
        Mass (weighting).
    paired : int
        Index of the FE mode the measured mode is paired with (-1: none).

    Returns
    -------
    (float, int, float)
        MAC with the paired mode (NaN if none), index of the most similar FE mode, its MAC.
    """
    row = mac(shape, fe_shape, M)[0]
    best = int(np.argmax(row))
    return (float(row[paired]) if paired >= 0 else np.nan), best, float(row[best])
