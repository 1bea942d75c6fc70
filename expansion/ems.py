"""EMS, expansion by mass and stiffness (paper eq. 18), for sensors on or off nodes.

For a measured mode at angular frequency w the unmeasured part solves the dynamic
stiffness with the sensor constraint (see :mod:`hcdamp.expansion.constraint`):
``(K_r - w^2 M_r) psi = -(K_g - w^2 M_g) phi_m``, ``phi = Q psi + G phi_m``.
K_r - w^2 M_r is symmetric *indefinite* (w lies above the lowest pinned frequencies), so
it is factorised by sparse LU (SuperLU) in symmetric mode -- diagonal pivots where they
pass a threshold test -- with a fill-reducing ordering computed once (minimum degree on
A^T + A) and reused for every mode of the same layout: the sparsity pattern does not
depend on w.  The whole transfer matrix ``T = phi / phi_m`` (n x m) is returned because
the diagnostics (noise gain) need it; it costs m triangular solves with the same factors,
done in blocks of ``_SOLVE_BLOCK`` columns: for the 13 columns of the 112x104 plate,
SuperLU's solve (scipy 1.17) took 0.41-0.57 s as one block, 0.28-0.36 s column by column
and 0.19-0.24 s in blocks of 2-4 (process CPU time, loaded machine), against 0.7-0.9 s for
the factorisation.
"""

import numpy as np

from hcdamp.data.errors import InputError
from hcdamp.expansion.femodes import symmetric_lu

_SOLVE_BLOCK = 4  # right-hand sides per SuperLU solve call (module doc)


def _blockwise(solve):
    """Apply a solve to a vector or, in blocks of ``_SOLVE_BLOCK`` columns, to a matrix."""
    def blocks(b):
        if b.ndim == 1:
            return solve(b)
        return np.hstack([solve(np.asfortranarray(b[:, j:j + _SOLVE_BLOCK])) for j in range(0, b.shape[1], _SOLVE_BLOCK)])
    return blocks


def _factorise(A, perm):
    """LU of A (csc) with the symmetric permutation `perm` (computed if None); returns (solve, perm)."""
    if perm is None:
        lu = symmetric_lu(A)
        return _blockwise(lu.solve), np.argsort(lu.perm_c)  # L U = Pr A Pc with A Pc = A[:, argsort(perm_c)]
    inv = np.empty_like(perm)
    inv[perm] = np.arange(perm.size)
    lu = symmetric_lu(A[perm][:, perm], permc_spec="NATURAL")
    return _blockwise(lambda b: lu.solve(np.asfortranarray(b[perm]))[inv]), perm


def _system(elim, omega2, perm):
    A = (elim.K_r - omega2 * elim.M_r).tocsc()
    try:
        solve, perm = _factorise(A, perm)
    except RuntimeError as exc:  # SuperLU: "Factor is exactly singular"
        raise InputError(
            f"EMS is singular at {np.sqrt(omega2) / 2 / np.pi:.6g} Hz: the frequency is a pinned-structure "
            f"frequency of this sensor layout ({exc})"
        ) from None
    return solve, -(elim.K_g - omega2 * elim.M_g), perm


def transfer(elim, omega2, perm=None):
    """Transfer matrix T (phi = T phi_m) of EMS at the squared angular frequency `omega2`.

    Parameters
    ----------
    elim : expansion.constraint.Elimination
        The model with the sensor constraint eliminated.
    omega2 : float
        (2 pi f)^2, rad^2/s^2; 0 gives static (Guyan) expansion.
    perm : numpy.ndarray, optional
        Fill-reducing ordering from an earlier call on the same elimination.

    Returns
    -------
    T : numpy.ndarray
        (n_dofs, n_sensors), units of the DOF (m, rad) per metre at the sensors.
    perm : numpy.ndarray
        The ordering, to pass to the next call.
    """
    solve, B, perm = _system(elim, omega2, perm)
    return elim.Q @ solve(B) + elim.G.toarray(), perm


def ems(elim, frequency_hz, phi_m, transfers=True):
    """Expand measured shapes by EMS, each at its own measured frequency.

    Parameters
    ----------
    elim : expansion.constraint.Elimination
    frequency_hz : array_like
        (n_modes,) measured natural frequencies, Hz, > 0.
    phi_m : array_like
        (n_modes, n_sensors) real measured shapes (sensor readings, sign included).
    transfers : bool
        Also return each mode's transfer matrix (n_sensors solves with the mode's factors
        instead of one); needed for the noise gain.

    Returns
    -------
    shapes : numpy.ndarray
        (n_modes, n_dofs) expanded shapes; C shapes = phi_m exactly.
    Ts : list of numpy.ndarray
        Per mode, the transfer matrix T (n_dofs, n_sensors) for the diagnostics (empty
        when `transfers` is False).
    """
    phi_m = np.asarray(phi_m, dtype=float)
    shapes, Ts, perm = [], [], None
    for f, pm in zip(np.asarray(frequency_hz, dtype=float), phi_m):
        if transfers:
            T, perm = transfer(elim, (2 * np.pi * f) ** 2, perm)
            shapes.append(T @ pm)
            Ts.append(T)
        else:
            solve, B, perm = _system(elim, (2 * np.pi * f) ** 2, perm)
            shapes.append(elim.Q @ solve(B @ pm) + elim.G @ pm)
    return np.array(shapes), Ts
