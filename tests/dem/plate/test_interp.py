"""point_operator: exact for bilinear fields, consistent loads, errors."""

import numpy as np
import pytest

from hcdamp.data.errors import InputError
from hcdamp.dem.plate import point_operator, rectangular_mesh


@pytest.fixture(scope="module")
def mesh():
    return rectangular_mesh(1.4, 1.3, 7, 5)


def _bilinear(x, y, c):
    return c[0] + c[1] * x + c[2] * y + c[3] * x * y


def test_exact_for_bilinear_fields(mesh, rng_seed):
    rng = np.random.default_rng(rng_seed(3))
    cw, crx, cry = rng.normal(size=(3, 4))
    x, y = mesh.nodes.T
    u = np.column_stack([_bilinear(x, y, cw), _bilinear(x, y, crx), _bilinear(x, y, cry)]).ravel()
    px = rng.uniform(-0.7, 0.7, 50)
    py = rng.uniform(-0.65, 0.65, 50)
    px[:3], py[:3] = [0.7, -0.7, 0.2], [0.65, 0.0, -0.65]  # on the edges and corners
    op = point_operator(mesh, px, py)
    np.testing.assert_allclose(op.w @ u, _bilinear(px, py, cw), atol=1e-12)
    np.testing.assert_allclose(op.dwdx @ u, -_bilinear(px, py, cry), atol=1e-12)  # dw/dx = -ROTY
    np.testing.assert_allclose(op.dwdy @ u, _bilinear(px, py, crx), atol=1e-12)  # dw/dy = +ROTX
    g = point_operator(mesh, px, py, slopes="gradient")
    np.testing.assert_allclose(g.dwdx @ u, cw[1] + cw[3] * py, atol=1e-12)
    np.testing.assert_allclose(g.dwdy @ u, cw[2] + cw[3] * px, atol=1e-12)


def test_transpose_is_consistent_nodal_load(mesh, rng_seed):
    """A force at a node loads that node only; virtual work of a point force is preserved."""
    node = 2 * (mesh.nx + 1) + 3
    op = point_operator(mesh, mesh.nodes[node, 0], mesh.nodes[node, 1])
    f = op.w.T @ np.array([5.0])
    assert f[3 * node] == pytest.approx(5.0) and np.count_nonzero(np.abs(f) > 1e-12) == 1
    rng = np.random.default_rng(rng_seed(4))
    u = rng.normal(size=3 * mesh.n_nodes)
    op = point_operator(mesh, [0.123], [-0.321])
    assert (op.w.T @ [2.0]) @ u == pytest.approx(2.0 * (op.w @ u)[0])


def test_plate_columns_are_free_dofs(small_plate, rng_seed):
    op = point_operator(small_plate, [0.0, 0.35], [0.0, 0.325])
    assert op.w.shape == (2, small_plate.free.size)
    full = point_operator(small_plate.mesh, [0.0, 0.35], [0.0, 0.325])
    u = np.random.default_rng(rng_seed(5)).normal(size=small_plate.free.size)
    np.testing.assert_allclose(op.w @ u, full.w @ small_plate.expand(u))


@pytest.mark.parametrize("x, y", [(0.71, 0.0), (0.0, 0.651), (-1.0, -1.0), (np.inf, 0.0)])
def test_points_off_the_plate_are_input_error(mesh, x, y):
    with pytest.raises(InputError, match="off the"):
        point_operator(mesh, [0.0, x], [0.0, y])


def test_bad_slopes_option_is_input_error(mesh):
    with pytest.raises(InputError, match="slopes"):
        point_operator(mesh, 0.0, 0.0, slopes="finite-difference")
