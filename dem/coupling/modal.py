"""The modal plate of a scene: retained modes, their damping, exact time stepping, point rows.

Relative motion of the clamped plate (docs/theory.md, "The plate") in mass-normalised modal
coordinates ``q``::

    q'' + 2 zeta Omega q' + Omega^2 q = -Gamma z_b'' + Phi^T f,

with ``Gamma = Phi^T (M_ss T + M_sb 1_b)``.  Absolute deflection ``w = Phi q + z_b`` on
UZ (slopes: ``Phi q`` only, the base does not tilt); absolute acceleration
``Phi q'' + z_b''``.

Damping: the modes labelled like Table 3's four excited modes, "(1,1)", "(3,1)",
"(1,3)", "(3,3)", get the scene's ratio for that label (paired by shape label, never
by index); every other retained mode gets ``scene.other_damping`` (0.015).

Time stepping is exact for a force held constant over a step (zero-order hold): each
mode advances by its 2 x 2 transition matrix ``A = exp(S dt)`` and input vector
``B = int_0^dt exp(S s) ds [0, 1]^T`` with ``S = [[0, 1], [-Omega^2, -2 zeta Omega]]``;
unconditionally stable and free of phase error for any ``Omega dt``.
"""

import math
import warnings

import numpy as np
import scipy.linalg as sla

from hcdamp.dem.plate import build_plate, point_operator, solve_modes


def _weyl_count(plate, f_max):
    """Estimated number of plate modes below `f_max` (Weyl's law for a thin plate), +margin."""
    s = plate.section
    area = plate.props.length_m * plate.props.width_m
    omega = 2.0 * math.pi * f_max
    n = area / (4.0 * math.pi) * math.sqrt(s.mass_per_area / s.bending_stiffness) * omega
    return int(1.3 * n) + 8


def retained_modes(plate, max_hz, excited_damping, other_damping):
    """Every plate mode up to `max_hz`, with modal damping paired by label.

    Parameters
    ----------
    plate : dem.plate.Plate
    max_hz : float
        Highest frequency retained, Hz.
    excited_damping : dict
        ``{label: damping ratio}``, e.g. Table 3's four modes.
    other_damping : float
        Ratio of every other mode.

    Returns
    -------
    xarray.Dataset
        :func:`hcdamp.dem.plate.solve_modes` output restricted to ``frequency <= max_hz``, plus
        ``damping_ratio(mode)``, ``omega(mode)`` (rad/s).

    Warns
    -----
    UserWarning
        If a label of `excited_damping` is not among the retained modes, or appears
        more than once (then the lowest-frequency one gets it).
    """
    count = min(_weyl_count(plate, max_hz), plate.fe.M.shape[0] - 2)
    while True:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # label purity of high modes: irrelevant to damping pairing
            modes = solve_modes(plate, count=count)
        if modes.frequency.values[-1] > max_hz or count >= plate.fe.M.shape[0] - 2:
            break
        count = min(int(count * 1.5) + 4, plate.fe.M.shape[0] - 2)
    modes = modes.isel(mode=np.flatnonzero(modes.frequency.values <= max_hz))
    labels = list(modes.label.values)
    zeta = np.full(len(labels), float(other_damping))
    for label, z in excited_damping.items():
        hits = [k for k, lab in enumerate(labels) if lab == label]
        if not hits:
            warnings.warn(f"no retained mode has label {label}: its damping ratio {z} is not used", stacklevel=2)
            continue
        if len(hits) > 1:
            warnings.warn(f"{len(hits)} retained modes have label {label}; the lowest gets damping {z}", stacklevel=2)
        zeta[hits[0]] = z
    modes["damping_ratio"] = ("mode", zeta, {"units": "1", "pairing": "by (m,n) label"})
    modes["omega"] = ("mode", 2.0 * np.pi * modes.frequency.values, {"units": "rad/s"})
    return modes


def modal_plate(scene):
    """Build the plate of `scene` and its retained, damped modes.

    Returns
    -------
    plate : dem.plate.Plate
    modes : xarray.Dataset
        See :func:`retained_modes`.
    """
    plate = build_plate(scene.plate_properties(), mesh=scene.mesh)
    return plate, retained_modes(plate, scene.max_mode_hz, scene.excited_damping, scene.other_damping)


class ModalCache:
    """An explicit, bounded store of solved modal plates (:func:`modal_plate`), by what decides them.

    Nothing in hcdamp caches modal solves behind the caller's back; a caller that runs many scenes
    on one plate (a parameter sweep) holds one of these and passes ``cache.get(scene)`` on as
    ``plate_and_modes``.

    Parameters
    ----------
    size : int
        Plates kept; the store is emptied when a new one would exceed it.
    """

    def __init__(self, size=4):
        self.size = int(size)
        self._store = {}

    @staticmethod
    def key(scene):
        """What decides a scene's modal plate: plate properties, mesh, modal damping, retained range."""
        return repr((sorted(scene.plate_overrides.items()), scene.mesh, sorted(scene.excited_damping.items()),
                     scene.other_damping, scene.max_mode_hz))

    def get(self, scene):
        """``(plate, modes)`` of `scene`, solved on the first request for its :meth:`key`."""
        k = self.key(scene)
        if k not in self._store:
            if len(self._store) >= self.size:
                self._store.clear()
            self._store[k] = modal_plate(scene)
        return self._store[k]

    def clear(self):
        self._store.clear()

    def __len__(self):
        return len(self._store)


def propagator(omega, zeta, dt):
    """Exact zero-order-hold step of damped oscillators.

    Parameters
    ----------
    omega, zeta : array_like
        ``(n,)`` natural circular frequencies (rad/s) and damping ratios.
    dt : float
        Step, s.

    Returns
    -------
    A : numpy.ndarray
        ``(n, 2, 2)``: ``[q, q']_{k+1} = A [q, q']_k + B g_k``.
    B : numpy.ndarray
        ``(n, 2)``, response to a unit modal force ``g`` (m sqrt(kg) / N...) held over the step.
    """
    omega = np.asarray(omega, dtype=float)
    zeta = np.asarray(zeta, dtype=float)
    A = np.empty((omega.size, 2, 2))
    B = np.empty((omega.size, 2))
    for k, (w, z) in enumerate(zip(omega, zeta)):
        S = np.zeros((3, 3))
        S[0, 1] = 1.0
        S[1, 0] = -(w**2)
        S[1, 1] = -2.0 * z * w
        S[1, 2] = 1.0
        E = sla.expm(S * dt)
        A[k] = E[:2, :2]
        B[k] = E[:2, 2]
    return A, B


def point_rows(plate, modes, x, y):
    """Modal rows of deflection and slopes at points.

    Parameters
    ----------
    plate : dem.plate.Plate
    modes : xarray.Dataset
        With ``shape(mode, dof)`` over ``plate.fe`` DOFs.
    x, y : array_like
        Points, m, plate frame.

    Returns
    -------
    numpy.ndarray
        ``(n_points, 3, n_modes)``: rows giving ``w`` (relative, m), ``dw/dx`` and
        ``dw/dy`` (rad) from ``q``.  Their transposes give the modal forces of a point
        force ``F_z`` (row 0), a moment ``M_y`` about Y (``-row 1``, it works on
        ``ROTY = -dw/dx``) and a moment ``M_x`` about X (row 2).
    """
    op = point_operator(plate, x, y)
    phi = modes["shape"].values.T  # (dof, mode)
    return np.stack([op.w @ phi, op.dwdx @ phi, op.dwdy @ phi], axis=1)


def sensor_rows(plate, modes, sensors):
    """``(n_sensors, n_modes)`` deflection rows at the sensors (``sensors`` Dataset, coords x, y)."""
    return point_rows(plate, modes, sensors.x.values, sensors.y.values)[:, 0, :]

