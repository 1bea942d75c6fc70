"""MITC4 element: patch test, rigid-body modes, rank, locking, mass integrals, definiteness."""

import numpy as np
import pytest
import scipy.sparse.linalg as spla

from hcdamp.data import load_plate
from hcdamp.data.errors import InputError
from hcdamp.dem.plate import build_plate, rectangular_mesh, sandwich_section
from hcdamp.dem.plate.mitc4 import assemble, element_matrices
from hcdamp.dem.plate.modes import solve_eigen


def _assembled(mesh_nodes, elements, section):
    em = element_matrices(mesh_nodes[elements], section)
    n = mesh_nodes.shape[0]
    K = sum(assemble(elements, em[k], n) for k in ("bending", "shear_x", "shear_y"))
    return K, assemble(elements, em["mass"], n)


def _distorted_mesh(seed):
    m = rectangular_mesh(1.4, 1.3, 5, 4)
    nodes = m.nodes.copy()
    interior = np.setdiff1d(np.arange(m.n_nodes), m.boundary_nodes())
    nodes[interior] += np.random.default_rng(seed).uniform(-0.08, 0.08, (interior.size, 2))
    return m, nodes


def _field(nodes, kx, ky, kxy):
    """Nodal DOFs of w = kx x^2/2 + ky y^2/2 + kxy x y with psi = grad w (ROTY = -w_x, ROTX = w_y)."""
    x, y = nodes[:, 0], nodes[:, 1]
    u = np.zeros(3 * len(x))
    u[0::3] = 0.5 * kx * x**2 + 0.5 * ky * y**2 + kxy * x * y
    u[1::3] = ky * y + kxy * x
    u[2::3] = -(kx * x + kxy * y)
    return u


@pytest.mark.parametrize("distorted", [False, True])
def test_constant_curvature_patch_test(distorted, rng_seed):
    """Constant curvature: exact bending energy, no shear energy, interior nodes in equilibrium."""
    s = sandwich_section()
    m, nodes = _distorted_mesh(rng_seed(0)) if distorted else (rectangular_mesh(1.4, 1.3, 5, 4), None)
    nodes = m.nodes if nodes is None else nodes
    K, _ = _assembled(nodes, m.elements, s)
    kx, ky, kxy = 0.3, -0.2, 0.15
    u = _field(nodes, kx, ky, kxy)
    kappa = np.array([kx, ky, 2 * kxy])
    exact = 0.5 * 1.4 * 1.3 * kappa @ s.bending_matrix() @ kappa
    assert 0.5 * u @ (K @ u) == pytest.approx(exact, rel=1e-10)
    em = element_matrices(nodes[m.elements], s)
    ue = u.reshape(-1, 3)[m.elements].reshape(-1, 12)
    for part in ("shear_x", "shear_y"):
        assert abs(np.einsum("ep,epq,eq->", ue, em[part], ue)) < 1e-10 * exact
    interior = np.setdiff1d(np.arange(m.n_nodes), m.boundary_nodes())
    f = (K @ u).reshape(-1, 3)[interior]
    assert np.abs(f).max() < 1e-9 * np.abs(K @ u).max()


def test_free_patch_has_exactly_three_rigid_modes(rng_seed):
    m, nodes = _distorted_mesh(seed=rng_seed(1))
    K, _ = _assembled(nodes, m.elements, sandwich_section())
    x, y = nodes[:, 0], nodes[:, 1]
    for w, rotx, roty in [(1.0 + 0 * x, 0 * x, 0 * x), (y, 1 + 0 * x, 0 * x), (x, 0 * x, -1 + 0 * x)]:
        u = np.column_stack([w, rotx, roty]).ravel()
        assert np.abs(K @ u).max() < 1e-9 * abs(K).max()
    ev = np.linalg.eigvalsh(K.toarray())
    assert np.sum(ev < 1e-9 * ev.max()) == 3  # no spurious zero-energy (hourglass) modes


def test_mass_integrals_exact(rng_seed):
    """Consistent mass integrates rigid translation (any mesh) and rotation (rectangles) exactly."""
    s = sandwich_section()
    area = 1.4 * 1.3
    m, nodes = _distorted_mesh(seed=rng_seed(2))
    _, M = _assembled(nodes, m.elements, s)
    t = np.column_stack([np.ones(m.n_nodes), np.zeros(m.n_nodes), np.zeros(m.n_nodes)]).ravel()
    assert t @ (M @ t) == pytest.approx(s.mass_per_area * area, rel=1e-12)
    rect = rectangular_mesh(1.4, 1.3, 5, 4)
    _, M0 = _assembled(rect.nodes, rect.elements, s)
    r = np.column_stack([rect.nodes[:, 1], np.ones(rect.n_nodes), np.zeros(rect.n_nodes)]).ravel()  # about X
    exact = s.mass_per_area * 1.4 * 1.3**3 / 12 + s.rotary_inertia * area
    assert r @ (M0 @ r) == pytest.approx(exact, rel=1e-12)


def test_free_dof_matrices_symmetric_positive_definite(small_plate):
    for A in (small_plate.fe.K, small_plate.fe.M):
        assert abs(A - A.T).max() <= 1e-12 * abs(A).max()
        assert np.linalg.eigvalsh(A.toarray()).min() > 0


def test_no_shear_locking_thin_limit():
    """Near-rigid core shear: clamped square plate must reach Kirchhoff's 35.985 (Leissa)."""
    props = load_plate(length_m=1.3, width_m=1.3, gxz_pa=1e14, gyz_pa=1e14)
    plate = build_plate(props, mesh="20x20")
    f, _ = solve_eigen(plate.fe.K, plate.fe.M, 1)
    s = plate.section
    lam = 2 * np.pi * f[0] * 1.3**2 * np.sqrt(s.mass_per_area / s.bending_stiffness)
    assert lam == pytest.approx(35.985, rel=0.015)


def test_transmission_is_static_rigid_translation():
    for kr in (None, 5e4):
        p = build_plate(mesh="8x6", edge_rotational_stiffness=kr)
        one_b = np.zeros(p.boundary.size)
        one_b[p.boundary % 3 == 0] = 1.0
        Kss, Ksb = p.K[p.free][:, p.free], p.K[p.free][:, p.boundary]
        res = Kss @ p.transmission + Ksb @ one_b
        assert np.abs(res).max() < 1e-9 * abs(p.K).max()
        Mss, Msb = p.M[p.free][:, p.free], p.M[p.free][:, p.boundary]
        np.testing.assert_allclose(p.base_load, Mss @ p.transmission + Msb @ one_b, rtol=1e-12, atol=1e-15)
    # T is what the static problem gives
    T = spla.spsolve(Kss.tocsc(), -(Ksb @ one_b))
    np.testing.assert_allclose(T, p.transmission, atol=1e-8)


def test_unsupported_plate_is_refused():
    """Where the eigen-solver breaks: without supports the rigid-body modes are refused loudly."""
    p = build_plate(mesh="6x5")
    with pytest.raises(InputError, match="not held"):
        solve_eigen(p.K, p.M, 4)


def test_inverted_element_is_refused():
    s = sandwich_section()
    coords = np.array([[[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.0]]])  # clockwise
    with pytest.raises(ValueError, match="Jacobian"):
        element_matrices(coords, s)
