"""Receptance algebra of the modal plate seen from points, at one harmonic (L1's linear part).

With the retained, mass-normalised modes (``Omega_k``, ``zeta_k``, base participation
``Gamma_k``) and the deflection rows ``Phi_P`` at points, at angular frequency ``w``
(docs/theory.md, "The plate")::

    H_k = Omega_k^2 - w^2 + 2 i zeta_k Omega_k w,
    H Q = -Gamma A_b - Phi_P^T (D a),       a_P = A_b - w^2 Phi_P Q,

so that ``a = a0 + Gm (D a)`` with ``Gm = w^2 Phi_P H^-1 Phi_P^T`` and the bare plate's
point accelerations ``a0 = A_b (1 + w^2 Phi_P H^-1 Gamma)``.  Shared by the single- and
two-harmonic balances (:mod:`hcdamp.dem.coupling.harmonic`, :mod:`hcdamp.dem.coupling.two_harmonic`),
which import it and not each other.
"""

import numpy as np


def plate_receptance(modes, phi_points, w, base_accel=1.0):
    """The modal plate seen from the points at angular frequencies `w` (rad/s).

    Returns
    -------
    Hinv : numpy.ndarray
        ``(F, K)`` modal receptances ``1 / (Omega^2 - w^2 + 2 i zeta Omega w)``.
    Gm : numpy.ndarray
        ``(F, P, P)`` point receptance ``w^2 Phi_P H^-1 Phi_P^T`` (1/kg): ``a = a0 + Gm (D a)``
        with ``D a`` the points' inertial loads (N).
    a0 : numpy.ndarray
        ``(F, P)`` point accelerations of the bare plate under the base acceleration
        `base_accel` (m/s^2).
    """
    Om = 2 * np.pi * modes["frequency"].values
    zeta = modes["damping_ratio"].values
    Hinv = 1.0 / (Om[None] ** 2 - w[:, None] ** 2 + 2j * zeta[None] * Om[None] * w[:, None])
    a0 = base_accel * (1.0 + w[:, None] ** 2 * ((Hinv * modes["participation"].values[None]) @ phi_points.T))
    Gm = w[:, None, None] ** 2 * ((phi_points[None] * Hinv[:, None, :]) @ phi_points.T)
    return Hinv, Gm, a0


def plate_response(modes, Hinv, w, base_accel, loads, phi_points, phi_sensors):
    """Modal amplitudes ``Q`` (F, K) and sensor accelerations (F, S) under the base acceleration
    `base_accel` (m/s^2; 0 for a harmonic the base does not carry) and the points' inertial
    loads ``D a`` (F, P; N): ``H Q = -Gamma A_b - Phi_P^T (D a)``, ``a_s = A_b - w^2 Phi_S Q``."""
    Q = -Hinv * (modes["participation"].values[None] * base_accel + loads @ phi_points)
    return Q, base_accel - w[:, None] ** 2 * (Q @ phi_sensors.T)


def linear_points(Gm, D, a0):
    """Point accelerations (F, P) with the dynamic masses `D` (F, P; kg) frozen: ``(I - Gm D) a = a0``."""
    eye = np.eye(a0.shape[1])
    return np.linalg.solve(eye[None] - Gm * D[:, None, :], a0[:, :, None])[:, :, 0]


__all__ = ["plate_receptance", "plate_response", "linear_points"]
