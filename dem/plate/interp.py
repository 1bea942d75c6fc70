"""Deflection and slopes at arbitrary points through the element shape functions.

The operator maps a DOF vector to ``w`` (m), ``dw/dx`` and ``dw/dy`` (rad) at given
points: sensors, DEM cell centres.  Its transpose maps point loads back to
consistent nodal loads: a force ``F_z`` (N) at the points is ``op.w.T @ F_z``; a moment
``M_x`` about X (N m, right-handed) does work on ``ROTX = dw/dy`` and is
``op.dwdy.T @ M_x``; a moment ``M_y`` about Y works on ``ROTY = -dw/dx`` and is
``-op.dwdx.T @ M_y``.
"""

from typing import NamedTuple

import numpy as np
import scipy.sparse as sp

from hcdamp.data.errors import InputError
from hcdamp.dem.plate.mesh import Mesh
from hcdamp.dem.plate.mitc4 import DOFS_PER_NODE, ROTX, ROTY, UZ, shape_functions

SLOPES = ("rotation", "gradient")


class PointOperator(NamedTuple):
    """Sparse rows ``(n_points, n_dofs)`` giving w (m), dw/dx and dw/dy (rad) at points."""

    w: sp.csr_matrix
    dwdx: sp.csr_matrix
    dwdy: sp.csr_matrix


def point_operator(plate_or_mesh, x, y, slopes="rotation"):
    """Interpolation rows for deflection and slopes at points ``(x, y)``.

    Parameters
    ----------
    plate_or_mesh : dem.plate.model.Plate or dem.plate.mesh.Mesh
        With a plate, columns are its free DOFs (``plate.fe.dofs``: boundary DOFs
        are zero in the relative motion); with a mesh, all ``3 * n_nodes`` DOFs.
    x, y : array_like
        Point coordinates, m, plate frame (origin at the centre).
    slopes : {"rotation", "gradient"}
        ``"rotation"`` (default) interpolates the Mindlin rotations,
        ``dw/dx = -ROTY``, ``dw/dy = +ROTX`` (continuous; the tilt of the section's
        normal, which the cell walls follow); ``"gradient"`` differentiates the
        interpolated deflection (piecewise constant across an element).

    Returns
    -------
    PointOperator

    Raises
    ------
    InputError
        If a point is off the plate or ``slopes`` is unknown.
    """
    if slopes not in SLOPES:
        raise InputError(f"slopes must be one of {', '.join(SLOPES)}, got {slopes!r}")
    mesh = plate_or_mesh if isinstance(plate_or_mesh, Mesh) else plate_or_mesh.mesh
    x = np.atleast_1d(np.asarray(x, dtype=float)).ravel()
    y = np.atleast_1d(np.asarray(y, dtype=float)).ravel()
    element, xi, eta = mesh.locate(x, y)
    N, dN = shape_functions(xi, eta)  # (p, 4), (p, 2, 4)
    nodes = mesh.elements[element]  # (p, 4)

    def dof(comp):
        return DOFS_PER_NODE * nodes + comp

    if slopes == "rotation":
        dwdx = (dof(ROTY), -N)
        dwdy = (dof(ROTX), N)
    else:
        hx, hy = mesh.length / mesh.nx, mesh.width / mesh.ny
        dwdx = (dof(UZ), dN[:, 0] * (2.0 / hx))
        dwdy = (dof(UZ), dN[:, 1] * (2.0 / hy))
    n_full = DOFS_PER_NODE * mesh.n_nodes
    rows = np.repeat(np.arange(x.size), 4)

    def matrix(cols, vals):
        A = sp.csr_matrix((vals.ravel(), (rows, cols.ravel())), shape=(x.size, n_full))
        return A if isinstance(plate_or_mesh, Mesh) else A[:, plate_or_mesh.free].tocsr()

    return PointOperator(w=matrix(dof(UZ), N), dwdx=matrix(*dwdx), dwdy=matrix(*dwdy))
