"""The clamped sandwich plate: mesh, section, assembled M and K, free DOFs, base excitation.

Boundary conditions.  Every edge node's deflection ``UZ`` moves with the shaker
fixture (the base).  By default (``edge_rotational_stiffness=None``) the edges are
clamped: both rotations of every edge node are fixed as well.  With a finite edge
rotational stiffness ``k_r`` (N m/rad per m of edge, >= 0) the rotation *normal* to
each edge (``ROTX`` on the edges y = +-W/2, ``ROTY`` on x = +-L/2: the edge's
slope) is a free DOF tied to the fixture by a distributed rotational spring, while
the rotation *about the edge normal* (tangential, fixed by the clamped face) and
both rotations of the four corner nodes stay fixed.  ``k_r = 0`` is the "hard"
simple support of Mindlin theory; ``k_r -> inf`` recovers the clamp.

"Free" DOFs are all DOFs not fixed to the base; "boundary" DOFs are the fixed ones.

Element-wise properties.  ``element_scale`` multiplies parts of each element's matrices
by a factor per element (a local soft patch, a heavier region): ``bending`` (the face
modulus E_f), ``shear_x`` (the core's G_xz), ``shear_y`` (G_yz), ``mass`` (both densities:
mass and rotary inertia per area).  The stiffness parts in ``Plate.stiffness_parts``
include the factors, so they stay proportional to the global parameter they name;
``Plate.section`` stays the nominal section and ``meta["element_scale"]`` records the
range of each factor.

Base excitation (docs/theory.md eqs 2-4).  The base translates by ``z_b`` and does not
rotate, so the boundary DOFs move by ``1_b z_b`` with ``1_b`` = 1 on boundary ``UZ``
and 0 on boundary rotations.  The static transmission ``T`` solving
``K_ss T + K_sb 1_b = 0`` is the rigid translation (1 on free ``UZ``, 0 on free
rotations), exactly: a rigid translation strains neither the plate nor the edge
springs.  The base load vector is ``r = M_ss T + M_sb 1_b`` so that the modal
equations read ``q'' + 2 zeta Omega q' + Omega^2 q = -Phi^T r z_b'' + Phi^T f``.
"""

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from hcdamp.data import PlateProperties, load_plate
from hcdamp.data.errors import InputError
from hcdamp.data.femodel import COMPONENTS, FEModel, dof_table
from hcdamp.data.memory import check_memory
from hcdamp.dem.plate.mesh import Mesh, model_bytes, parse_mesh_spec, rectangular_mesh
from hcdamp.dem.plate.mitc4 import DOFS_PER_NODE, ROTX, ROTY, UZ, Assembler, element_matrices
from hcdamp.dem.plate.section import Section, sandwich_section

#: Default mesh of :func:`build_plate`: first 12 frequencies within 0.17% of converged.
DEFAULT_MESH = "112x104"
#: Parts of the section :func:`build_plate`'s ``element_scale`` scales (its keys).
SCALED_PARTS = ("bending", "shear_x", "shear_y", "mass")


@dataclass
class Plate:
    """An assembled plate model.

    Attributes
    ----------
    props : data.PlateProperties
        The properties it was built from.
    mesh : dem.plate.mesh.Mesh
    section : dem.plate.section.Section
    K, M : scipy.sparse.csr_matrix
        Full stiffness and mass over all ``3 * n_nodes`` DOFs (DOF ``3 * node + c``,
        c = 0, 1, 2 for UZ, ROTX, ROTY), edge springs included in K.
    stiffness_parts : dict of scipy.sparse.csr_matrix
        Free-free stiffness split by parameter: ``bending`` (proportional to the face
        modulus), ``shear_x`` (to G_xz), ``shear_y`` (to G_yz) and, with edge springs,
        ``edge`` (to k_r).  Their sum is ``fe.K``.
    free, boundary : numpy.ndarray
        Sorted global DOF numbers of the free and fixed DOFs.
    fe : data.femodel.FEModel
        M and K over the free DOFs with their DOF table.
    transmission : numpy.ndarray
        ``T`` over the free DOFs (rigid translation per unit base motion).
    base_load : numpy.ndarray
        ``r = M_ss T + M_sb 1_b`` over the free DOFs, kg.
    edge_rotational_stiffness : float or None
        N m/rad per m; None for clamped edges.
    """

    props: PlateProperties
    mesh: Mesh
    section: Section
    K: sp.csr_matrix
    M: sp.csr_matrix
    stiffness_parts: dict
    free: np.ndarray
    boundary: np.ndarray
    fe: FEModel
    transmission: np.ndarray
    base_load: np.ndarray
    edge_rotational_stiffness: float | None = None
    meta: dict = field(default_factory=dict)

    @property
    def total_mass(self):
        """Mass of the whole plate (free and boundary DOFs), kg."""
        return float(self.rigid_translation() @ (self.M @ self.rigid_translation()))

    def rigid_translation(self):
        """Full-DOF vector of a unit rigid translation (1 on every UZ, 0 on rotations)."""
        return _rigid_translation(self.mesh.n_nodes)

    def expand(self, u_free):
        """Scatter free-DOF vectors (``(n_free,)`` or ``(n_free, k)``) to all DOFs, zero on the boundary."""
        u_free = np.asarray(u_free)
        out = np.zeros((self.M.shape[0],) + u_free.shape[1:], dtype=u_free.dtype)
        out[self.free] = u_free
        return out


def _rigid_translation(n_nodes):
    u = np.zeros(DOFS_PER_NODE * n_nodes)
    u[UZ::DOFS_PER_NODE] = 1.0
    return u


def _edge_spring_matrix(mesh, k_r):
    """Consistent distributed rotational spring on the edge-normal rotations, full DOFs."""
    nx, ny = mesh.nx, mesh.ny
    hx, hy = mesh.length / nx, mesh.width / ny
    i = np.arange(nx)
    j = np.arange(ny)
    segments = [  # (node a, node b, component, length)
        (i, i + 1, ROTX, hx),  # y = -W/2
        (ny * (nx + 1) + i, ny * (nx + 1) + i + 1, ROTX, hx),  # y = +W/2
        (j * (nx + 1), (j + 1) * (nx + 1), ROTY, hy),  # x = -L/2
        (j * (nx + 1) + nx, (j + 1) * (nx + 1) + nx, ROTY, hy),  # x = +L/2
    ]
    rows, cols, vals = [], [], []
    local = np.array([[2.0, 1.0], [1.0, 2.0]]) / 6.0
    for a, b, comp, h in segments:
        da, db = DOFS_PER_NODE * a + comp, DOFS_PER_NODE * b + comp
        d = np.stack([da, db], axis=1)
        rows.append(np.repeat(d, 2, axis=1).ravel())
        cols.append(np.tile(d, (1, 2)).ravel())
        vals.append(np.broadcast_to(k_r * h * local.ravel(), (d.shape[0], 4)).ravel())
    n = DOFS_PER_NODE * mesh.n_nodes
    return sp.coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)).tocsr()


def _fixed_dofs(mesh, sprung):
    """Global DOFs fixed to the base: edge UZ, and edge rotations unless sprung (corners always)."""
    nodes = np.arange(mesh.n_nodes)
    i, j = nodes % (mesh.nx + 1), nodes // (mesh.nx + 1)
    on_x_edge = (i == 0) | (i == mesh.nx)  # x = +-L/2: normal rotation ROTY
    on_y_edge = (j == 0) | (j == mesh.ny)  # y = +-W/2: normal rotation ROTX
    edge = on_x_edge | on_y_edge
    fixed = np.zeros((mesh.n_nodes, DOFS_PER_NODE), dtype=bool)
    fixed[edge, UZ] = True
    if sprung:
        fixed[on_x_edge, ROTX] = True  # tangential on x-edges (and corners)
        fixed[on_y_edge, ROTY] = True  # tangential on y-edges (and corners)
    else:
        fixed[edge, ROTX] = True
        fixed[edge, ROTY] = True
    return np.flatnonzero(fixed.ravel())


def box_scale(x_range_m, y_range_m, factor):
    """Element factor `factor` inside an axis-aligned box, 1 elsewhere (for ``element_scale``).

    Parameters
    ----------
    x_range_m, y_range_m : (float, float)
        Box limits in the plate frame (origin at the centre), m.  An element belongs to the
        box when its centre does.
    factor : float
        Factor inside the box, > 0.

    Returns
    -------
    callable
        ``f(x, y) -> numpy.ndarray`` of factors at element centres (m).
    """
    (x0, x1), (y0, y1) = sorted(x_range_m), sorted(y_range_m)

    def scale(x, y):
        return np.where((x >= x0) & (x <= x1) & (y >= y0) & (y <= y1), float(factor), 1.0)

    return scale


def _element_factors(mesh, element_scale):
    """Validated factors ``{part: (n_elements,) array}`` from build_plate's `element_scale`."""
    if element_scale is None:
        return {}
    if not isinstance(element_scale, dict):
        raise InputError(f"element_scale must be a dict of {', '.join(SCALED_PARTS)}, got {type(element_scale).__name__}")
    unknown = set(element_scale) - set(SCALED_PARTS)
    if unknown:
        raise InputError(f"element_scale has unknown parts {sorted(unknown)}; choose from {', '.join(SCALED_PARTS)}")
    centre = mesh.nodes[mesh.elements].mean(axis=1)
    out = {}
    for name, value in element_scale.items():
        f = value(centre[:, 0], centre[:, 1]) if callable(value) else value
        try:
            f = np.broadcast_to(np.asarray(f, dtype=float), (mesh.n_elements,)).copy()
        except (TypeError, ValueError):
            raise InputError(f"element_scale[{name!r}] must be a number or {mesh.n_elements} factors, one per element") from None
        if not np.all(np.isfinite(f) & (f > 0)):
            raise InputError(f"element_scale[{name!r}] factors must be finite and > 0")
        out[name] = f
    return out


def build_plate(props=None, mesh=DEFAULT_MESH, edge_rotational_stiffness=None, element_scale=None):
    """Assemble the sandwich plate model.

    Parameters
    ----------
    props : data.PlateProperties, optional
        Geometry and materials; Table 1 by default.
    mesh : str or (int, int)
        ``"NXxNY"`` or ``(nx, ny)``: elements along X (length) and Y (width).
        The default ``"112x104"`` (12.5 mm square elements) keeps the first 12
        frequencies within 0.17% of the converged values; ``"56x52"`` (25 mm, 4x
        cheaper) is within 0.7% and ``"84x78"`` at 0.30% (convergence study in
        BENCHMARKS.md (plate)).
    edge_rotational_stiffness : float, optional
        Distributed rotational spring on the edge-normal rotations, N m/rad per m
        (>= 0); None (default) clamps the edges.  See the module docstring.
    element_scale : dict, optional
        Element-wise factors (1 = nominal, > 0) on parts of the element matrices, keys from
        :data:`SCALED_PARTS`: ``"bending"`` (E_f), ``"shear_x"`` (G_xz), ``"shear_y"`` (G_yz),
        ``"mass"`` (densities).  Each value is a number, an ``(n_elements,)`` array in mesh
        element order (``e = j * nx + i``), or a callable ``f(x, y)`` of the element-centre
        coordinates (m, plate frame) such as :func:`box_scale`.  A uniform factor equals
        the same factor on the property in `props`.

    Returns
    -------
    Plate
    """
    props = load_plate() if props is None else props
    section = sandwich_section(props)
    nx, ny = parse_mesh_spec(mesh)
    check_memory(model_bytes(nx, ny), f"the plate model on a {nx}x{ny} mesh ({3 * (nx + 1) * (ny + 1):.3g} DOFs) "
                 "and its modes")
    k_r = edge_rotational_stiffness
    if k_r is not None:
        try:
            k_r = float(k_r)
        except (TypeError, ValueError):
            raise InputError(f"edge rotational stiffness must be a number, got {k_r!r}") from None
        if not (np.isfinite(k_r) and k_r >= 0):
            raise InputError(f"edge rotational stiffness must be finite and >= 0 N m/rad/m, got {k_r!r}")
    m = rectangular_mesh(props.length_m, props.width_m, nx, ny)
    factors = _element_factors(m, element_scale)
    em = element_matrices(m.nodes[m.elements], section)
    for name, f in factors.items():
        em[name] = em[name] * f[:, None, None]
    boundary = _fixed_dofs(m, sprung=k_r is not None)
    free = np.setdiff1d(np.arange(DOFS_PER_NODE * m.n_nodes), boundary)
    assemble = Assembler(m.elements, m.n_nodes)
    restrict = assemble.restriction(free)
    full = {name: assemble(em[name]) for name in ("bending", "shear_x", "shear_y")}
    parts = {name: restrict(A) for name, A in full.items()}
    if k_r is not None:
        full["edge"] = _edge_spring_matrix(m, k_r)
        parts["edge"] = full["edge"][free][:, free].tocsr()
    K = sum(full.values()).tocsr()
    M = assemble(em["mass"])

    node = free // DOFS_PER_NODE
    comp = np.asarray(COMPONENTS)[free % DOFS_PER_NODE]
    dofs = dof_table(node, m.nodes[node, 0], m.nodes[node, 1], comp)
    dofs.attrs.update(mesh=m.spec, node_numbering="0-based, node = j*(nx+1) + i")

    meta = {
        "source": "dem.plate MITC4 sandwich plate",
        "mesh": m.spec,
        "boundary": "clamped" if k_r is None else f"edge rotational springs {k_r:g} N m/rad/m",
    }
    if factors:
        meta["element_scale"] = ",".join(
            f"{name}[{f.min():.4g}..{f.max():.4g}]" for name, f in factors.items()
        )
    fe = FEModel(M=restrict(M), K=sum(parts.values()).tocsr(), dofs=dofs, meta=dict(meta))
    rigid = _rigid_translation(m.n_nodes)
    return Plate(
        props=props,
        mesh=m,
        section=section,
        K=K,
        M=M,
        stiffness_parts=parts,
        free=free,
        boundary=boundary,
        fe=fe,
        transmission=rigid[free],
        base_load=(M @ rigid)[free],
        edge_rotational_stiffness=k_r,
        meta=meta,
    )
