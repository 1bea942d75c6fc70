"""Sensor mapping: exactness of the interpolation, signs, edges, and refused layouts."""

import numpy as np
import pytest
import xarray as xr

from hcdamp.data import load_sensors, read_sensors_csv
from hcdamp.data.errors import InputError
from hcdamp.data.femodel import dof_table
from hcdamp.expansion.sensors import map_sensors, read_sensor_table


def _sensors(xy, direction="+Z"):
    xy = np.atleast_2d(xy)
    return xr.Dataset(coords={"channel": [f"s{i}" for i in range(len(xy))], "x": ("channel", xy[:, 0]),
                              "y": ("channel", xy[:, 1]), "direction": ("channel", [direction] * len(xy))})


def _bilinear_field(x, y):
    return 0.3 + 1.1 * x - 0.7 * y + 2.3 * x * y


def test_bilinear_reproduces_bilinear_field_and_nodes(plate, rng_seed):
    uz = plate.dofs.component.values == "UZ"
    w = np.where(uz, _bilinear_field(plate.dofs.x.values, plate.dofs.y.values), 0.0)
    rng = np.random.default_rng(rng_seed(1))
    pts = rng.uniform([-0.6, -0.55], [0.6, 0.55], size=(20, 2))
    sm = map_sensors(plate.dofs, _sensors(pts))
    assert sm.interpolation == "bilinear"
    np.testing.assert_allclose(sm.C @ w, _bilinear_field(pts[:, 0], pts[:, 1]), rtol=1e-12, atol=1e-12)
    # a sensor on a node reads exactly that node's UZ DOF
    d = int(np.flatnonzero(uz)[37])
    on = map_sensors(plate.dofs, _sensors([plate.dofs.x.values[d], plate.dofs.y.values[d]]))
    assert on.C.nnz == 1 and on.C[0, d] == pytest.approx(1.0)


def test_delaunay_reproduces_linear_field_on_unstructured_nodes(rng_seed):
    rng = np.random.default_rng(rng_seed(2))
    pts = np.vstack([rng.uniform(-1, 1, size=(60, 2)), [[-1, -1], [1, -1], [1, 1], [-1, 1]]])
    n = pts.shape[0]
    dofs = dof_table(np.repeat(np.arange(n), 2), np.repeat(pts[:, 0], 2), np.repeat(pts[:, 1], 2),
                     np.tile(["UZ", "ROTX"], n))
    field = lambda x, y: 0.5 - 2.0 * x + 0.25 * y  # noqa: E731
    w = np.where(dofs.component.values == "UZ", field(dofs.x.values, dofs.y.values), 9.9)
    q = rng.uniform(-0.9, 0.9, size=(15, 2))
    sm = map_sensors(dofs, _sensors(q))
    assert sm.interpolation == "delaunay"
    np.testing.assert_allclose(sm.C @ w, field(q[:, 0], q[:, 1]), rtol=1e-12, atol=1e-12)
    with pytest.raises(InputError, match="outside the mesh"):
        map_sensors(dofs, _sensors([1.2, 0.0]))


def test_direction_sign_and_clamped_outline(plate):
    uz = plate.dofs.component.values == "UZ"
    w = np.where(uz, 1.0, 0.0)
    plus = map_sensors(plate.dofs, _sensors([0.1, 0.1]))
    minus = map_sensors(plate.dofs, _sensors([0.1, 0.1], "-Z"))
    assert (minus.C @ w)[0] == pytest.approx(-(plus.C @ w)[0])
    # between the last free node (x = 0.65) and the clamped edge (0.7): outside without the outline ...
    with pytest.raises(InputError, match="outside the mesh"):
        map_sensors(plate.dofs, _sensors([0.69, 0.0]))
    # ... and w falls linearly to zero at the edge with it (unit field on the free nodes)
    edge = map_sensors(plate.dofs, _sensors([0.69, 0.0]), outline=plate.meta["outline_m"])
    assert (edge.C @ w)[0] == pytest.approx((0.7 - 0.69) / 0.05, rel=1e-9)


def test_refused_layouts(plate):
    with pytest.raises(InputError, match="outside the mesh"):
        map_sensors(plate.dofs, _sensors([0.8, 0.0]), outline=plate.meta["outline_m"])
    with pytest.raises(InputError, match="duplicates"):
        map_sensors(plate.dofs, _sensors([[0.1, 0.2], [0.1, 0.2]]))
    with pytest.raises(InputError, match="direction"):
        map_sensors(plate.dofs, _sensors([0.1, 0.2], "+X"))
    with pytest.raises(InputError, match="duplicate sensor names"):
        read_sensors_csv("name,x,y\na,0,0\na,0.1,0\n")
    with pytest.raises(InputError, match="no free UZ DOF"):
        map_sensors(plate.dofs, read_sensor_table("name,node\na,0\n"))


def test_node_table_and_default_layout(plate):
    node = int(plate.dofs.node.values[30])
    sm = map_sensors(plate.dofs, read_sensor_table(f"name,node,direction\nA,{node},-Z\n"))
    assert sm.interpolation == "node" and sm.C[0, 30 - 30 % 3] == pytest.approx(-1.0)
    default = map_sensors(plate.dofs, load_sensors(), outline=plate.meta["outline_m"])
    assert default.C.shape == (13, plate.K.shape[0])
    np.testing.assert_allclose(np.asarray(default.C.sum(axis=1)).ravel(), 1.0)  # partition of unity, inside
