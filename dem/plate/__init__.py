"""The honeycomb sandwich plate: MITC4 Mindlin-Reissner FE model, modes, updating, FE I/O.

Public API (SI units, loaded on first use, :mod:`hcdamp.data._lazy`; plate frame with origin at the centre, X along L, Y along W;
DOFs UZ, ROTX, ROTY per node, right-handed, thin limit ROTX = +dw/dy, ROTY = -dw/dx;
nodes numbered from 0 row by row, global DOF ``3 * node + (0, 1, 2)``):

``build_plate(props=None, mesh="112x104", edge_rotational_stiffness=None, element_scale=None) -> Plate``
    Assembled model (``DEFAULT_MESH`` = "112x104": first 12 frequencies within 0.17% of
    converged; "56x52" is 4x cheaper and within 0.7%).  ``plate.fe`` is a
    :class:`hcdamp.data.femodel.FEModel` (M, K, DOF table) over the free DOFs; ``plate.K``/``plate.M`` are over all DOFs; ``plate.free`` /
    ``plate.boundary`` index them; ``plate.transmission`` (T) and ``plate.base_load``
    (``M_ss T + M_sb 1_b``) describe base excitation; ``plate.total_mass`` in kg;
    ``plate.expand(u_free)`` scatters to all DOFs.  ``element_scale`` scales the
    section element by element (keys of ``SCALED_PARTS``: "bending", "shear_x",
    "shear_y", "mass"; a factor, one per element, or ``f(x_m, y_m)``);
    ``box_scale((x0, x1), (y0, y1), factor)`` makes a local patch of it.
``solve_modes(plate, count=12) -> xarray.Dataset``
    ``frequency(mode)`` Hz, mass-normalised ``shape(mode, dof)``, ``participation``
    (Gamma), ``effective_mass_fraction`` (Gamma^2 / mass), coords ``label`` "(m,n)".
``point_operator(plate_or_mesh, x, y, slopes="rotation") -> PointOperator``
    Sparse rows ``.w``, ``.dwdx``, ``.dwdy`` (n_points x n_dofs) at arbitrary points;
    transposes give consistent nodal loads.
``update_plate(measured_hz, labels, params=("gxz", "gyz", "ef"), props=None, mesh=DEFAULT_MESH,
edge_rotational_stiffness=None, bounds_factor=4.0) -> UpdateResult``
    Bounded Gauss-Newton fit of G_xz, G_yz, E_f (and edge stiffness "kr") to measured
    frequencies with analytic sensitivities, modes paired by label; ``.frequencies`` and
    ``.parameters`` Datasets, ``.props`` updated.
``solve_eigen(K, M, count) -> (frequency_hz, phi)``
    The shift-invert Lanczos used by :func:`solve_modes`, for any FE model.
``write_matrix_market(fe, folder)``, ``read_matrix_market(folder)``, ``read_ansys_full(path)``
    FE model exchange (``M.mtx``, ``K.mtx``, ``dofs.csv``; ANSYS ``.full``).
"""

from hcdamp.data._lazy import attach

__getattr__, __dir__, __all__ = attach(__name__, {
    "feio": ["read_ansys_full", "read_matrix_market", "write_matrix_market"],
    "interp": ["PointOperator", "point_operator"],
    "mesh": ["Mesh", "parse_mesh_spec", "rectangular_mesh"],
    "model": ["DEFAULT_MESH", "SCALED_PARTS", "Plate", "box_scale", "build_plate"],
    "modes": ["solve_eigen", "solve_modes"],
    "section": ["Section", "sandwich_section"],
    "update": ["UpdateResult", "update_plate"],
})
