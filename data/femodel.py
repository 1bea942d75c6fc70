"""The finite-element model exchanged between packages: M, K and a DOF table.

Whatever produced it (the built-in plate of :mod:`hcdamp.dem.plate`, MatrixMarket files, an
ANSYS ``.full`` file), a model is sparse mass and stiffness matrices over the free
DOFs plus a DOF table saying where each DOF is.  :mod:`hcdamp.expansion` consumes it without
knowing its origin.
"""

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
import xarray as xr

from hcdamp.data.errors import InputError

COMPONENTS = ("UZ", "ROTX", "ROTY")


def dof_table(node, x, y, component):
    """Build a DOF table: a Dataset over ``dof`` with coords node, x (m), y (m), component.

    Parameters
    ----------
    node : array_like of int
        Node number of each DOF.
    x, y : array_like of float
        Node coordinates, m, plate frame.
    component : array_like of str
        One of ``UZ`` (deflection, m), ``ROTX``, ``ROTY`` (right-handed rotations about
        X and Y, rad; in the thin-plate limit ROTX = +dw/dy and ROTY = -dw/dx).
    """
    node = np.asarray(node, dtype=np.int64)
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    component = np.asarray(component, dtype=str)
    n = node.size
    if not (x.size == y.size == component.size == n):
        raise InputError("DOF table columns node, x, y, component must have the same length")
    bad = sorted(set(component.tolist()) - set(COMPONENTS))
    if bad:
        raise InputError(f"unknown DOF labels {bad}; expected one of {', '.join(COMPONENTS)}")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        raise InputError("DOF table coordinates must be finite")
    return xr.Dataset(
        coords={
            "dof": np.arange(n),
            "node": ("dof", node),
            "x": ("dof", x, {"units": "m"}),
            "y": ("dof", y, {"units": "m"}),
            "component": ("dof", component),
        }
    )


@dataclass
class FEModel:
    """Mass and stiffness over the free DOFs, with their DOF table.

    Attributes
    ----------
    M, K : scipy.sparse.csr_matrix
        Mass (kg, kg m^2) and stiffness (N/m, N m/rad) matrices, square, symmetric.
    dofs : xarray.Dataset
        DOF table from :func:`dof_table`, one entry per row of M and K.
    meta : dict
        Free-form description (source, mesh, properties).
    """

    M: sp.csr_matrix
    K: sp.csr_matrix
    dofs: xr.Dataset
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        self.M = sp.csr_matrix(self.M)
        self.K = sp.csr_matrix(self.K)
        n = self.dofs.sizes["dof"]
        for name, A in (("M", self.M), ("K", self.K)):
            if A.shape[0] != A.shape[1]:
                raise InputError(f"{name} must be square, got {A.shape[0]} x {A.shape[1]}")
            if A.shape[0] != n:
                raise InputError(f"{name} is {A.shape[0]} x {A.shape[1]} but the DOF table has {n} DOFs")
            if not np.all(np.isfinite(A.data)):
                raise InputError(f"{name} has non-finite entries")
            asym = abs(A - A.T).max() if A.nnz else 0.0
            scale = abs(A).max() if A.nnz else 1.0
            if asym > 1e-8 * scale:
                raise InputError(f"{name} is not symmetric (max |A - A^T| = {asym:.3g}, max |A| = {scale:.3g})")
        if self.M.diagonal().min() <= 0:
            raise InputError("M must be positive definite: it has a non-positive diagonal entry")
