"""Fidelity L0: the bare plate with the particles as rigidly attached mass.

Each patch's particle mass (cells x particles per cell x sphere mass) is lumped on a
grid of points covering the patch, at least 4 x 4 and no coarser than half an element,
and added to the plate's mass through the deflection rows of the shape functions:
``M_add = sum_p m_p w_p^T w_p`` (translation only: a bed of loose spheres adds no
rotary inertia).  The modified eigenproblem ``K phi = omega^2 (M + M_add) phi`` gives
the frequencies; the base load becomes ``(M_ss + M_add) T`` because the attached mass
moves with the rigid translation.  Damping is the scene's modal damping paired by label
(the particles dissipate nothing at L0).

The transmissibility from the base to a sensor ``s`` is, with ``Gamma`` the
participation,

    H_s(omega) = 1 + sum_k omega^2 phi_sk Gamma_k / (Omega_k^2 - omega^2 + 2 i zeta_k Omega_k omega).
"""

from dataclasses import replace

import numpy as np
import scipy.sparse as sp
from hcdamp.data.datasets.frf import make_frf
from hcdamp.data.femodel import FEModel
from hcdamp.dem.coupling.modal import retained_modes, sensor_rows
from hcdamp.dem.plate import build_plate, point_operator


def patch_points(patch, mesh):
    """Grid points covering `patch` (cell centres of an n x m grid), m: ``(x, y)`` arrays."""
    hx, hy = mesh.length / mesh.nx, mesh.width / mesh.ny
    nx = max(4, int(np.ceil(2.0 * patch.size[0] / hx)))
    ny = max(4, int(np.ceil(2.0 * patch.size[1] / hy)))
    x0, x1, y0, y1 = patch.bounds()
    xs = x0 + (np.arange(nx) + 0.5) * (x1 - x0) / nx
    ys = y0 + (np.arange(ny) + 0.5) * (y1 - y0) / ny
    X, Y = np.meshgrid(xs, ys)
    return X.ravel(), Y.ravel()


def added_mass_matrix(plate, scene):
    """Sparse added mass over the plate's free DOFs, kg, and the total added mass, kg."""
    n = plate.fe.M.shape[0]
    M_add = sp.csr_matrix((n, n))
    total = 0.0
    for patch in scene.patches:
        mass = scene.particle_mass_kg(patch)
        if mass == 0:
            continue
        x, y = patch_points(patch, plate.mesh)
        w = point_operator(plate, x, y).w
        M_add = M_add + (mass / x.size) * (w.T @ w)
        total += mass
    return M_add.tocsr(), total


def loaded_modes(scene, plate=None):
    """Modes of the plate with the particle mass attached (the L0 eigenproblem).

    Returns
    -------
    plate : dem.plate.Plate
        The bare plate.
    modes : xarray.Dataset
        :func:`hcdamp.dem.coupling.modal.retained_modes` of the loaded plate; attrs
        ``particle_mass_kg``.
    """
    plate = build_plate(scene.plate_properties(), mesh=scene.mesh) if plate is None else plate
    M_add, total = added_mass_matrix(plate, scene)
    fe = plate.fe
    loaded = replace(
        plate,
        fe=FEModel(M=(fe.M + M_add).tocsr(), K=fe.K, dofs=fe.dofs, meta=dict(fe.meta, added_mass_kg=total)),
        base_load=plate.base_load + M_add @ plate.transmission,
    )
    modes = retained_modes(loaded, scene.max_mode_hz, scene.excited_damping, scene.other_damping)
    modes.attrs["particle_mass_kg"] = total
    return plate, modes


def transmissibility(modes, rows, frequency):
    """Base-to-sensor transmissibility of the modal plate (absolute / base acceleration).

    Parameters
    ----------
    modes : xarray.Dataset
        With ``omega``, ``damping_ratio``, ``participation``.
    rows : numpy.ndarray
        ``(n_sensors, n_modes)`` deflection rows at the sensors.
    frequency : array_like
        Hz.

    Returns
    -------
    numpy.ndarray
        ``(n_frequency, n_sensors)`` complex, g/g.
    """
    w = 2.0 * np.pi * np.asarray(frequency, dtype=float)[:, None]
    W, z, gam = modes.omega.values, modes.damping_ratio.values, modes.participation.values
    q = w**2 * gam / (W**2 - w**2 + 2j * z * W * w)  # (f, mode)
    return 1.0 + q @ rows.T


def frf_dataset(H, frequency, sensors, attrs):
    """An ``frf`` contract Dataset of model transmissibilities (reference = base, coherence 1).

    Built by :func:`hcdamp.data.datasets.frf.make_frf` (``estimator="model"``: no sampled signal).
    """
    H = np.asarray(H, dtype=np.complex128)
    return make_frf(
        H, np.asarray(frequency, dtype=float), [str(c) for c in sensors.channel.values], ["base"],
        function="transmissibility", units="g/g", estimator="model", coherence=np.ones(H.shape), nperseg=0,
        response_coords={"x": (sensors.x.values, {"units": "m"}), "y": (sensors.y.values, {"units": "m"}),
                         "direction": [str(d) for d in sensors.direction.values]},
        attrs=attrs, source="L0 FRF",
    )


def simulate_l0(scene, resolution_hz=0.5, plate=None):
    """Run fidelity L0 on `scene`.

    Parameters
    ----------
    scene : dem.coupling.scene.Scene
    resolution_hz : float
        Frequency spacing of the FRFs, Hz, over the excitation band (a stepped sine:
        its own frequencies).
    plate : dem.plate.Plate, optional
        The scene's bare plate to reuse (built here otherwise).

    Returns
    -------
    modes : xarray.Dataset
        Loaded-plate modes (frequency, damping_ratio, label, participation, ...).
    frf : xarray.Dataset
        Transmissibility at the scene's sensors, ``frf`` schema; attrs ``fidelity="L0"``,
        ``particle_mass_kg`` and ``points_per_patch`` (mass lumps per patch).
    """
    plate, modes = loaded_modes(scene, plate)
    sensors = scene.sensor_table()
    exc = scene.excitation
    if exc.kind == "stepped-sine":
        freq = np.unique(exc.frequencies_hz)
    else:
        freq = np.arange(min(exc.f0_hz, exc.f1_hz), exc.top_frequency_hz + resolution_hz / 2, resolution_hz)
    H = transmissibility(modes, sensor_rows(plate, modes, sensors), freq)
    points = [patch_points(p, plate.mesh)[0].size for p in scene.patches]
    frf = frf_dataset(H, freq, sensors, {"fidelity": "L0", "particle_mass_kg": modes.attrs["particle_mass_kg"],
                                          "points_per_patch": points,
                                          "method": "L0: bare plate + rigidly attached particle mass"})
    return modes, frf
