"""Static (Guyan) expansion: the deflection of the model under the sensor readings alone.

``phi = T_0 phi_m`` with T_0 the EMS transfer at zero frequency (:func:`hcdamp.expansion.ems.transfer`)
-- the inertia of the unmeasured DOFs is neglected, so the error grows like
(f / f_pinned,1)^2 with f_pinned,1 the first frequency of the sensor-pinned structure;
:mod:`hcdamp.expansion.diagnostics` flags modes too close to it.
"""

import numpy as np

from hcdamp.expansion.ems import transfer


def static(elim, phi_m):
    """Expand measured shapes statically.

    Parameters
    ----------
    elim : expansion.constraint.Elimination
    phi_m : array_like
        (n_modes, n_sensors) real measured shapes.

    Returns
    -------
    shapes : numpy.ndarray
        (n_modes, n_dofs).
    T : numpy.ndarray
        (n_dofs, n_sensors) static transfer matrix, shared by all modes.
    """
    T, _ = transfer(elim, 0.0)
    return np.asarray(phi_m, dtype=float) @ T.T, T
