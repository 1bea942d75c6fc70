"""Normal modes of the plate: shift-invert Lanczos, (m,n) labels, base-excitation participation.

Labels count half-waves along X (m) and Y (n).  A mode's deflection on the node
grid is projected on the sine patterns ``sin(m pi (x + L/2) / L) sin(n pi (y + W/2) / W)``
(the simply supported eigenfunctions, which a clamped mode (m,n) resembles away
from the edges) and labelled by the dominant pattern; ``label_purity`` is that
pattern's share of the projected energy.  A purity below 0.5 means the shape is
not one clean (m,n) pattern (near-degenerate pair, or a mesh too coarse) and the
label is flagged with a warning.
"""

import warnings

import numpy as np
import scipy.sparse.linalg as spla
import xarray as xr

from hcdamp.data.errors import InputError
from hcdamp.dem.plate.mitc4 import DOFS_PER_NODE, UZ

PURITY_WARNING = 0.5


def solve_eigen(K, M, count, shift_hz=1.0):
    """Lowest ``count`` eigenpairs of ``K phi = omega^2 M phi`` by shift-invert Lanczos.

    Parameters
    ----------
    K, M : scipy.sparse matrix
        Symmetric stiffness (positive definite) and mass.
    count : int
        Number of modes.
    shift_hz : float
        The shift sits at ``-(2 pi shift_hz)^2`` so that ``K - sigma M`` stays
        positive definite.

    Returns
    -------
    frequency : numpy.ndarray
        ``(count,)`` natural frequencies, Hz, ascending.
    phi : numpy.ndarray
        ``(n, count)`` mass-normalised shapes (``phi^T M phi = I``).
    """
    n = K.shape[0]
    if not isinstance(count, (int, np.integer)) or isinstance(count, bool) or not 1 <= count < n - 1:
        raise InputError(f"mode count must be an integer between 1 and {n - 2}, got {count!r}")
    sigma = -((2 * np.pi * shift_hz) ** 2)
    # tol 1e-10: eigenvalues agree with the machine-precision run to ~1e-13, 15% fewer iterations.
    # (SuperLU's MMD_AT_PLUS_A ordering without pivoting halves the fill but orders slower:
    # 0.6x the CPU time on 56x52, 1.3x on 112x104; the default COLAMD is kept.)
    # A fixed pseudo-random start vector: repeated solves give bit-identical modes (checkpoint resume
    # relies on it) while no symmetry class of modes is missed, as it could be from a constant vector.
    v0 = np.random.default_rng(0).standard_normal(n)
    lam, phi = spla.eigsh(K.tocsc(), k=int(count), M=M.tocsc(), sigma=sigma, which="LM", tol=1e-10, v0=v0)
    order = np.argsort(lam)
    lam, phi = lam[order], phi[:, order]
    if lam[0] <= 1e-9 * abs(lam[-1]):
        raise InputError("the stiffness matrix is singular or indefinite (rigid-body modes): the plate is not held")
    phi = phi / np.sqrt(np.einsum("ik,ik->k", phi, M @ phi))
    return np.sqrt(lam) / (2 * np.pi), phi


def _grid_deflection(plate, phi):
    """Deflection of shapes (n_free, k) on the node grid, (k, ny + 1, nx + 1)."""
    full = plate.expand(phi)
    w = full[UZ::DOFS_PER_NODE]
    return w.T.reshape(-1, plate.mesh.ny + 1, plate.mesh.nx + 1)


def half_wave_labels(plate, phi, max_waves=None):
    """Return (m, n) half-wave numbers and the label purity of shapes.

    Parameters
    ----------
    plate : dem.plate.model.Plate
    phi : numpy.ndarray
        ``(n_free, k)`` shapes over the free DOFs.
    max_waves : int, optional
        Highest half-wave number tried each way (default: a quarter of the element count).

    Returns
    -------
    m, n : numpy.ndarray of int
        Half-waves along X and Y.
    purity : numpy.ndarray
        Share of the dominant pattern in the projection, in (0, 1].
    """
    mesh = plate.mesh
    W = _grid_deflection(plate, phi)
    mx = max(4, mesh.nx // 4) if max_waves is None else max_waves
    my = max(4, mesh.ny // 4) if max_waves is None else max_waves
    u = (mesh.nodes[: mesh.nx + 1, 0] + mesh.length / 2) / mesh.length
    v = (mesh.nodes[:: mesh.nx + 1, 1] + mesh.width / 2) / mesh.width
    Sx = np.sin(np.pi * np.arange(1, mx + 1)[:, None] * u[None, :])  # (mx, nx+1)
    Sy = np.sin(np.pi * np.arange(1, my + 1)[:, None] * v[None, :])  # (my, ny+1)
    C = np.einsum("nj,kji,mi->knm", Sy, W, Sx)  # (k, my, mx)
    E = (C**2).reshape(C.shape[0], -1)
    best = E.argmax(axis=1)
    purity = E.max(axis=1) / E.sum(axis=1)
    n, m = np.unravel_index(best, (my, mx))
    return m + 1, n + 1, purity


def solve_modes(plate, count=12):
    """Lowest ``count`` modes of the plate with labels and base-excitation participation.

    Parameters
    ----------
    plate : dem.plate.model.Plate
    count : int
        Number of modes.

    Returns
    -------
    xarray.Dataset
        Over ``mode`` (1..count) and ``dof`` (the free DOFs, coords node, x, y,
        component of ``plate.fe.dofs``):

        * ``frequency(mode)``, Hz;
        * ``shape(mode, dof)``, mass-normalised (m or rad per sqrt(kg)); sign such
          that the largest deflection is positive;
        * ``participation(mode)``: ``Gamma = Phi^T (M_ss T + M_sb 1_b)``, sqrt(kg);
        * ``effective_mass_fraction(mode)``: ``Gamma^2 / total mass``;
        * coords ``label(mode)`` "(m,n)", ``m``, ``n`` and ``label_purity(mode)``;
        * attrs ``mass_kg``, ``mesh``, ``boundary``, ``n_dofs``.
    """
    freq, phi = solve_eigen(plate.fe.K, plate.fe.M, count)
    uz = np.flatnonzero(plate.free % DOFS_PER_NODE == UZ)
    peak = uz[np.abs(phi[uz]).argmax(axis=0)]
    phi = phi * np.sign(phi[peak, np.arange(phi.shape[1])])
    m, n, purity = half_wave_labels(plate, phi)
    labels = [f"({a},{b})" for a, b in zip(m, n)]
    for k in np.flatnonzero(purity < PURITY_WARNING):
        warnings.warn(
            f"mode {k + 1} ({freq[k]:.1f} Hz) is not a clean half-wave pattern "
            f"(label {labels[k]} holds {purity[k]:.0%} of the shape): its label is uncertain",
            stacklevel=2,
        )
    gamma = phi.T @ plate.base_load
    mass = plate.total_mass
    dofs = plate.fe.dofs
    return xr.Dataset(
        {
            "frequency": ("mode", freq, {"units": "Hz"}),
            "shape": (
                ("mode", "dof"),
                phi.T,
                {"units": "m/sqrt(kg) (UZ), rad/sqrt(kg) (ROTX, ROTY)", "normalisation": "mass"},
            ),
            "participation": ("mode", gamma, {"units": "sqrt(kg)", "definition": "Phi^T (M_ss T + M_sb 1_b)"}),
            "effective_mass_fraction": ("mode", gamma**2 / mass, {"units": "1"}),
        },
        coords={
            "mode": np.arange(1, count + 1),
            "label": ("mode", labels),
            "m": ("mode", m),
            "n": ("mode", n),
            "label_purity": ("mode", purity),
            **{name: dofs[name] for name in ("dof", "node", "x", "y", "component")},
        },
        attrs={
            "mass_kg": mass,
            "mesh": plate.mesh.spec,
            "boundary": plate.meta["boundary"],
            "n_dofs": int(plate.free.size),
            "method": "MITC4 Mindlin plate, shift-invert Lanczos (scipy eigsh)",
        },
    )
