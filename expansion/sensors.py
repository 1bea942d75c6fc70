"""Sensor-to-DOF mapping: the rows C of ``phi_sensor = C phi`` from the DOF table alone.

A sensor sits anywhere on the plate, not necessarily on a node.  Its reading is the
out-of-plane deflection interpolated from the model's UZ DOFs, built from the node
coordinates of the DOF table only (the model's element connectivity is not needed):

* if the UZ nodes form a tensor-product grid (every (x_i, y_j) pair present), bilinear
  interpolation on the grid cell -- exactly the w-interpolation of bilinear (Q4, MITC4)
  elements on that grid;
* otherwise linear interpolation on a Delaunay triangulation of the UZ nodes
  (:class:`scipy.spatial.Delaunay`), exact for linear triangles and a first-order
  approximation for anything else.

Constrained edges are not in a model's DOF table.  ``outline`` = (xmin, xmax, ymin, ymax)
adds the clamped border (w = 0) to the interpolation so sensors between the last free
node and the edge are mapped; without it such a sensor is outside the mesh.
A sensor outside the mesh is an :class:`~hcdamp.data.errors.InputError`.  Direction ``+Z``
reads +w, ``-Z`` reads -w.
"""

import csv
import io
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import xarray as xr
from scipy.spatial import Delaunay

from hcdamp.data import read_sensors_csv
from hcdamp.data.errors import InputError

_SIGN = {"+Z": 1.0, "-Z": -1.0, "Z": 1.0}
_TOL = 1e-9  # m, coordinate tolerance for "on the grid line" and "inside"


@dataclass
class SensorMap:
    """Sensors mapped onto a model's DOFs.

    Attributes
    ----------
    C : scipy.sparse.csr_matrix
        (n_sensors, n_dofs) interpolation rows, sign of the direction included.
    sensors : xarray.Dataset
        The sensor table over ``channel`` (coords x, y in m, direction).
    interpolation : str
        ``"node"``, ``"bilinear"`` or ``"delaunay"``.
    """

    C: sp.csr_matrix
    sensors: xr.Dataset
    interpolation: str

    @property
    def channels(self):
        """Sensor names, in row order of ``C``."""
        return [str(c) for c in self.sensors.channel.values]


def read_sensor_table(text, source="sensors"):
    """Parse a sensor CSV, ``name,x,y[,direction]`` (m) or ``name,node[,direction]``.

    Returns
    -------
    xarray.Dataset
        Over ``channel``; coords ``x``, ``y`` (m) or ``node``, and ``direction``.
    """
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    header = next(csv.reader(io.StringIO(lines[0]))) if lines else []
    header = [h.strip() for h in header]
    if "node" not in header or {"x", "y"} <= set(header):
        return read_sensors_csv(text, source=source)
    rows = list(csv.DictReader(io.StringIO("\n".join(lines)), fieldnames=header))[1:]
    if not rows:
        raise InputError(f"{source}: no sensors")
    names, nodes, dirs = [], [], []
    for i, row in enumerate(rows, start=2):
        try:
            nodes.append(int(row["node"]))
        except (TypeError, ValueError):
            raise InputError(f"{source}: line {i}: node must be an integer node number") from None
        names.append((row.get("name") or "").strip())
        dirs.append((row.get("direction") or "+Z").strip())
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise InputError(f"{source}: duplicate sensor names: {', '.join(dup)}")
    return xr.Dataset(
        coords={"channel": names, "node": ("channel", nodes), "direction": ("channel", dirs)},
        attrs={"source": source},
    )


def _signs(sensors):
    dirs = sensors["direction"].values if "direction" in sensors.coords else ["+Z"] * sensors.sizes["channel"]
    bad = sorted({str(d) for d in dirs} - set(_SIGN))
    if bad:
        raise InputError(f"sensor directions {bad} cannot be mapped: only out-of-plane +Z or -Z are supported")
    return np.array([_SIGN[str(d)] for d in dirs])


def _grid_axes(x, y):
    """Return the grid axes if the points (x, y) form a complete tensor-product grid, else None."""
    xs = np.unique(np.round(x / _TOL).astype(np.int64)) * _TOL
    ys = np.unique(np.round(y / _TOL).astype(np.int64)) * _TOL
    if xs.size * ys.size != x.size or xs.size < 2 or ys.size < 2:
        return None
    return xs, ys


def _bilinear(x, y, uz, px, py, names, outline):
    """Rows of bilinear interpolation on the tensor grid of the UZ nodes (clamped outline added)."""
    xs, ys = _grid_axes(x, y)
    if outline is not None:
        xmin, xmax, ymin, ymax = outline
        xs = np.unique(np.concatenate([[xmin], xs[(xs > xmin) & (xs < xmax)], [xmax]]))
        ys = np.unique(np.concatenate([[ymin], ys[(ys > ymin) & (ys < ymax)], [ymax]]))
    lookup = {}
    gx = np.searchsorted(xs, x - _TOL)
    gy = np.searchsorted(ys, y - _TOL)
    for d, i, j in zip(uz, gx, gy):
        lookup[(i, j)] = d
    rows, cols, vals = [], [], []
    for s, (sx, sy) in enumerate(zip(px, py)):
        if not (xs[0] - _TOL <= sx <= xs[-1] + _TOL and ys[0] - _TOL <= sy <= ys[-1] + _TOL):
            raise InputError(
                f"sensor {names[s]} at ({sx:.4g}, {sy:.4g}) m is outside the mesh "
                f"x in [{xs[0]:.4g}, {xs[-1]:.4g}], y in [{ys[0]:.4g}, {ys[-1]:.4g}] m"
            )
        i = int(np.clip(np.searchsorted(xs, sx) - 1, 0, xs.size - 2))
        j = int(np.clip(np.searchsorted(ys, sy) - 1, 0, ys.size - 2))
        u = (sx - xs[i]) / (xs[i + 1] - xs[i])
        v = (sy - ys[j]) / (ys[j + 1] - ys[j])
        for di, dj, w in ((0, 0, (1 - u) * (1 - v)), (1, 0, u * (1 - v)), (1, 1, u * v), (0, 1, (1 - u) * v)):
            d = lookup.get((i + di, j + dj))
            if d is not None and w > 1e-12:  # a missing grid point is on the clamped outline (w = 0)
                rows.append(s)
                cols.append(d)
                vals.append(w)
    return rows, cols, vals


def _delaunay(x, y, uz, px, py, names, outline):
    """Rows of linear interpolation on a Delaunay triangulation of the UZ nodes."""
    pts = np.column_stack([x, y])
    ids = list(uz)
    if outline is not None:
        xmin, xmax, ymin, ymax = outline
        xs, ys = np.unique(np.concatenate([x, [xmin, xmax]])), np.unique(np.concatenate([y, [ymin, ymax]]))
        border = np.concatenate(
            [
                np.column_stack([xs, np.full(xs.size, ymin)]),
                np.column_stack([xs, np.full(xs.size, ymax)]),
                np.column_stack([np.full(ys.size, xmin), ys]),
                np.column_stack([np.full(ys.size, xmax), ys]),
            ]
        )
        border = np.unique(border, axis=0)
        pts = np.vstack([pts, border])
        ids += [None] * border.shape[0]
    tri = Delaunay(pts)
    q = np.column_stack([px, py])
    simplex = tri.find_simplex(q, tol=_TOL)
    rows, cols, vals = [], [], []
    for s, k in enumerate(simplex):
        if k < 0:
            raise InputError(f"sensor {names[s]} at ({px[s]:.4g}, {py[s]:.4g}) m is outside the mesh")
        T = tri.transform[k]
        b = T[:2] @ (q[s] - T[2])
        bary = np.append(b, 1 - b.sum())
        for vtx, w in zip(tri.simplices[k], bary):
            if ids[vtx] is not None and w > 1e-12:
                rows.append(s)
                cols.append(ids[vtx])
                vals.append(w)
    return rows, cols, vals


def map_sensors(dofs, sensors, outline=None):
    """Map sensors onto a model's DOFs through the shape functions of its node grid.

    Parameters
    ----------
    dofs : xarray.Dataset
        The model's DOF table (:func:`hcdamp.data.femodel.dof_table`).
    sensors : xarray.Dataset
        Over ``channel`` with coords ``x``, ``y`` (m) or ``node``, and ``direction``
        (``+Z``/``-Z``), e.g. from :func:`hcdamp.data.load_sensors` or :func:`read_sensor_table`.
    outline : tuple of float, optional
        (xmin, xmax, ymin, ymax), m: a clamped border (w = 0) outside the free nodes.

    Returns
    -------
    SensorMap

    Raises
    ------
    InputError
        Sensor outside the mesh, unknown node, unsupported direction, two sensors that
        read the same combination of DOFs (duplicates).
    """
    comp = dofs["component"].values
    uz = np.flatnonzero(comp == "UZ")
    if uz.size == 0:
        raise InputError("the model has no UZ DOFs to map out-of-plane sensors on")
    nodes = dofs["node"].values[uz]
    names = [str(c) for c in sensors.channel.values]
    sign = _signs(sensors)
    if "node" in sensors.coords and "x" not in sensors.coords:
        where = {int(n): d for n, d in zip(nodes, uz)}
        cols = []
        for name, n in zip(names, sensors["node"].values):
            if int(n) not in where:
                raise InputError(f"sensor {name}: node {int(n)} has no free UZ DOF in the model")
            cols.append(where[int(n)])
        rows, vals, kind = list(range(len(names))), [1.0] * len(names), "node"
        xs, ys = dofs["x"].values[cols], dofs["y"].values[cols]
        sensors = sensors.assign_coords(x=("channel", xs, {"units": "m"}), y=("channel", ys, {"units": "m"}))
    else:
        x, y = dofs["x"].values[uz], dofs["y"].values[uz]
        px, py = sensors["x"].values.astype(float), sensors["y"].values.astype(float)
        kind = "bilinear" if _grid_axes(x, y) is not None else "delaunay"
        build = _bilinear if kind == "bilinear" else _delaunay
        rows, cols, vals = build(x, y, uz, px, py, names, outline)
    C = sp.csr_matrix((np.asarray(vals) * sign[np.asarray(rows)], (rows, cols)), shape=(len(names), dofs.sizes["dof"]))
    _check_distinct(C, names)
    return SensorMap(C=C, sensors=sensors, interpolation=kind)


def _check_distinct(C, names):
    """Refuse empty rows and sensors reading (nearly) the same combination of DOFs."""
    for s, name in enumerate(names):
        if C.indptr[s + 1] == C.indptr[s]:
            raise InputError(f"sensor {name} lies on the constrained edge and reads nothing")
    dense = np.abs(C.toarray())  # n_sensors x n_dofs: small
    for a in range(C.shape[0]):
        for b in range(a + 1, C.shape[0]):
            if np.abs(dense[a] - dense[b]).sum() < 1e-6:
                raise InputError(f"sensors {names[a]} and {names[b]} are duplicates (same place on the mesh)")
