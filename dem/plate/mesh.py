"""Structured rectangular mesh of the plate, origin at the plate centre.

Nodes are numbered from 0, row by row: node ``j * (nx + 1) + i`` sits at
``x = -L/2 + i L/nx``, ``y = -W/2 + j W/ny``.  Element ``e = j * nx + i`` has the
four corner nodes counter-clockwise from its lower-left corner.
"""

from dataclasses import dataclass
import re

import numpy as np

from hcdamp.data.errors import InputError

_SPEC = re.compile(r"^\s*(\d+)\s*[xX]\s*(\d+)\s*$")


def parse_mesh_spec(spec):
    """Return ``(nx, ny)`` from a spec like ``"56x52"`` or a pair of integers.

    Raises
    ------
    InputError
        If the spec is not two positive integers ``NXxNY`` (elements along X and Y).
    """
    if isinstance(spec, str):
        match = _SPEC.match(spec)
        if not match:
            raise InputError(f"mesh spec {spec!r} is not of the form NXxNY, e.g. 56x52")
        nx, ny = int(match.group(1)), int(match.group(2))
    else:
        try:
            nx, ny = spec
        except (TypeError, ValueError):
            raise InputError(f"mesh must be 'NXxNY' or a pair (nx, ny), got {spec!r}") from None
        if not all(isinstance(n, (int, np.integer)) and not isinstance(n, bool) for n in (nx, ny)):
            raise InputError(f"mesh element counts must be integers, got {spec!r}")
    if nx < 2 or ny < 2:
        raise InputError(f"mesh needs at least 2 elements each way to have interior nodes, got {nx}x{ny}")
    return int(nx), int(ny)


def model_bytes(nx, ny):
    """Estimated peak bytes of building the plate on an ``nx`` x ``ny`` mesh and solving its lowest modes.

    Measured peak resident memory above the imports (build_plate + solve_modes(count=12)):
    71 + 29 MB at 56x52 (9 063 DOFs), 245 + 186 MB at 112x104 (35 595), 519 + 505 MB at
    168x156 (79 599): assembly ~7 kB per DOF, the shift-invert factorisation growing
    like DOFs^1.25-1.35 (fill of a 2-D grid).  The estimate, 15 kB per DOF times
    (DOFs / 80 000)^0.35 above 80 000 DOFs, is above all three (by 17-36%).

    Parameters
    ----------
    nx, ny : int
        Elements along X and Y.

    Returns
    -------
    float
        Bytes.
    """
    dofs = 3.0 * (nx + 1) * (ny + 1)
    return 1.5e4 * dofs * max(1.0, dofs / 8e4) ** 0.35


@dataclass(frozen=True)
class Mesh:
    """A structured mesh of ``nx`` by ``ny`` bilinear quadrilaterals.

    Attributes
    ----------
    nx, ny : int
        Elements along X (length) and Y (width).
    length, width : float
        Plate size, m.
    nodes : numpy.ndarray
        ``(n_nodes, 2)`` node coordinates, m.
    elements : numpy.ndarray
        ``(n_elements, 4)`` node numbers, counter-clockwise.
    """

    nx: int
    ny: int
    length: float
    width: float
    nodes: np.ndarray
    elements: np.ndarray

    @property
    def n_nodes(self):
        return self.nodes.shape[0]

    @property
    def n_elements(self):
        return self.elements.shape[0]

    @property
    def spec(self):
        """The mesh as ``"NXxNY"``."""
        return f"{self.nx}x{self.ny}"

    def boundary_nodes(self):
        """Return the sorted node numbers on the four edges."""
        i = np.arange(self.n_nodes) % (self.nx + 1)
        j = np.arange(self.n_nodes) // (self.nx + 1)
        return np.flatnonzero((i == 0) | (i == self.nx) | (j == 0) | (j == self.ny))

    def locate(self, x, y):
        """Return the element and local coordinates (xi, eta) in [-1, 1] of points.

        Parameters
        ----------
        x, y : array_like
            Point coordinates, m, plate frame.

        Returns
        -------
        element, xi, eta : numpy.ndarray

        Raises
        ------
        InputError
            If a point lies off the plate.
        """
        x = np.atleast_1d(np.asarray(x, dtype=float))
        y = np.atleast_1d(np.asarray(y, dtype=float))
        if x.shape != y.shape:
            raise InputError("point coordinates x and y must have the same shape")
        tol = 1e-9 * max(self.length, self.width)
        inside = (np.abs(x) <= self.length / 2 + tol) & (np.abs(y) <= self.width / 2 + tol)
        off = ~(np.isfinite(x) & np.isfinite(y) & inside)
        if off.any():
            k = int(np.flatnonzero(off)[0])
            raise InputError(
                f"point ({x[k]:g}, {y[k]:g}) m is off the {self.length:g} x {self.width:g} m plate "
                "(origin at the centre)"
            )
        hx, hy = self.length / self.nx, self.width / self.ny
        u = (x + self.length / 2) / hx
        v = (y + self.width / 2) / hy
        i = np.clip(np.floor(u).astype(np.int64), 0, self.nx - 1)
        j = np.clip(np.floor(v).astype(np.int64), 0, self.ny - 1)
        return j * self.nx + i, 2.0 * (u - i) - 1.0, 2.0 * (v - j) - 1.0


def rectangular_mesh(length, width, nx, ny):
    """Return a :class:`Mesh` of ``nx`` by ``ny`` equal rectangles centred on the origin.

    Parameters
    ----------
    length, width : float
        Plate size along X and Y, m.
    nx, ny : int
        Element counts along X and Y (at least 2 each).
    """
    nx, ny = parse_mesh_spec((nx, ny))
    if not (np.isfinite(length) and np.isfinite(width) and length > 0 and width > 0):
        raise InputError(f"plate size must be positive, got {length!r} x {width!r} m")
    xs = np.linspace(-length / 2, length / 2, nx + 1)
    ys = np.linspace(-width / 2, width / 2, ny + 1)
    X, Y = np.meshgrid(xs, ys)
    nodes = np.column_stack([X.ravel(), Y.ravel()])
    i, j = np.meshgrid(np.arange(nx), np.arange(ny))
    n0 = (j * (nx + 1) + i).ravel()
    elements = np.column_stack([n0, n0 + 1, n0 + nx + 2, n0 + nx + 1])
    return Mesh(nx=nx, ny=ny, length=float(length), width=float(width), nodes=nodes, elements=elements)
