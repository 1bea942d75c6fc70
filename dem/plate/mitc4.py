"""MITC4 Mindlin-Reissner plate element, vectorised over all elements.

Three DOFs per node, in this order: ``UZ`` (w, m), ``ROTX``, ``ROTY`` (right-handed
rotations about X and Y, rad).  With the normal's rotations ``psi_x = -ROTY`` and
``psi_y = +ROTX`` (thin limit: psi = grad w),

* curvatures  ``k_xx = psi_x,x``, ``k_yy = psi_y,y``, ``2 k_xy = psi_x,y + psi_y,x``;
* shear       ``gamma_xz = w,x - psi_x``, ``gamma_yz = w,y - psi_y``.

The transverse shear strains are the MITC4 assumed field of Bathe and Dvorkin
(1985): covariant shear strains tied at the edge midpoints and interpolated
linearly across the element, which removes shear locking while keeping the
element's rank (no spurious zero-energy modes).  Bending, shear and the consistent
mass (translational plus rotary inertia) are integrated with 2x2 Gauss points.

All element matrices are computed at once with :func:`numpy.einsum` and batched
matmuls over arrays ``(element, gauss point, ...)`` (no Python loop over elements)
and summed into CSR matrices by :class:`Assembler` (one sort per mesh, one
:func:`numpy.bincount` per matrix).
"""

import numpy as np
import scipy.sparse as sp

DOFS_PER_NODE = 3
UZ, ROTX, ROTY = 0, 1, 2

_CORNERS = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
_G = 1.0 / np.sqrt(3.0)
_GAUSS = np.array([[-_G, -_G], [_G, -_G], [_G, _G], [-_G, _G]])  # weights all 1


def shape_functions(xi, eta):
    """Bilinear shape functions and their natural derivatives.

    Parameters
    ----------
    xi, eta : array_like
        Local coordinates in [-1, 1], same shape ``s``.

    Returns
    -------
    N : numpy.ndarray
        ``s + (4,)`` shape function values.
    dN : numpy.ndarray
        ``s + (2, 4)`` derivatives d/dxi (row 0) and d/deta (row 1).
    """
    xi = np.asarray(xi, dtype=float)[..., None]
    eta = np.asarray(eta, dtype=float)[..., None]
    a, b = _CORNERS[:, 0], _CORNERS[:, 1]
    N = 0.25 * (1 + a * xi) * (1 + b * eta)
    dN = np.stack([0.25 * a * (1 + b * eta), 0.25 * b * (1 + a * xi)], axis=-2)
    return N, dN


def _jacobian(coords, dN):
    """Jacobian ``J[..., k, i] = d x_i / d xi_k`` for coords (e, 4, 2) and dN (g, 2, 4)."""
    return np.einsum("gka,eai->egki", dN, coords)


def _covariant_shear_rows(coords, xi, eta):
    """Rows giving the covariant shear strains (gamma_xi, gamma_eta) at one point, per element.

    ``gamma_xi = w,xi - psi . x,xi`` with ``psi = (-ROTY, ROTX)``; returns (e, 2, 12).
    """
    N, dN = shape_functions(xi, eta)
    J = _jacobian(coords, dN[None])[:, 0]  # (e, 2, 2): J[e, k, i] = dx_i/dxi_k
    rows = np.zeros((coords.shape[0], 2, 4, DOFS_PER_NODE))
    rows[:, :, :, UZ] = dN[None, :, :]
    # -psi . x,k = ROTY * x,k - ROTX * y,k
    rows[:, :, :, ROTY] = J[:, :, 0, None] * N[None, None, :]
    rows[:, :, :, ROTX] = -J[:, :, 1, None] * N[None, None, :]
    return rows.reshape(coords.shape[0], 2, 4 * DOFS_PER_NODE)


def _mitc_shear_matrix(coords):
    """Assumed Cartesian shear strain rows at the 2x2 Gauss points, (e, g, 2, 12)."""
    # tying points: A, C (edge midpoints eta = -1, +1) for gamma_xi; D, B (xi = -1, +1) for gamma_eta
    A, C = (_covariant_shear_rows(coords, 0, s)[:, None, 0] for s in (-1, 1))
    D, B = (_covariant_shear_rows(coords, s, 0)[:, None, 1] for s in (-1, 1))
    xi, eta = _GAUSS[:, 0][None, :, None], _GAUSS[:, 1][None, :, None]
    g_xi = 0.5 * (1 - eta) * A + 0.5 * (1 + eta) * C
    g_eta = 0.5 * (1 - xi) * D + 0.5 * (1 + xi) * B
    natural = np.stack([g_xi, g_eta], axis=2)  # (e, g, 2, 12): J @ gamma_cart
    _, dN = shape_functions(_GAUSS[:, 0], _GAUSS[:, 1])
    return np.einsum("egik,egkd->egid", np.linalg.inv(_jacobian(coords, dN)), natural)


def element_matrices(coords, section):
    """Element stiffness parts and consistent mass of MITC4 plate elements.

    Parameters
    ----------
    coords : numpy.ndarray
        ``(n_elements, 4, 2)`` corner coordinates (counter-clockwise), m.
    section : dem.plate.section.Section
        Stiffness and inertia per area.

    Returns
    -------
    dict of numpy.ndarray
        ``(n_elements, 12, 12)`` matrices: ``bending`` (N m), ``shear_x`` and
        ``shear_y`` (the X-Z and Y-Z transverse shear parts), ``mass``.  The element
        stiffness is ``bending + shear_x + shear_y``.
    """
    coords = np.asarray(coords, dtype=float)
    ne = coords.shape[0]
    N, dN = shape_functions(_GAUSS[:, 0], _GAUSS[:, 1])  # (g, 4), (g, 2, 4)
    J = _jacobian(coords, dN)
    detJ = np.linalg.det(J)
    if np.any(detJ <= 0):
        raise ValueError("element with non-positive Jacobian: nodes must be counter-clockwise and non-degenerate")
    dNx = np.einsum("egik,gka->egia", np.linalg.inv(J), dN)  # (e, g, 2, 4) d/dx, d/dy

    Bb = np.zeros((ne, 4, 3, 4, DOFS_PER_NODE))
    Bb[:, :, 0, :, ROTY] = -dNx[:, :, 0]  # psi_x,x
    Bb[:, :, 1, :, ROTX] = dNx[:, :, 1]  # psi_y,y
    Bb[:, :, 2, :, ROTY] = -dNx[:, :, 1]  # psi_x,y
    Bb[:, :, 2, :, ROTX] = dNx[:, :, 0]  # psi_y,x
    Bb = Bb.reshape(ne, 4, 3, 12)
    Bs = _mitc_shear_matrix(coords)

    w = detJ[:, :, None, None]
    Kb = _gauss_sum(Bb, w * np.einsum("ij,egjq->egiq", section.bending_matrix(), Bb))
    Ksx = section.shear_stiffness_x * _gauss_sum(Bs[:, :, :1], w * Bs[:, :, :1])
    Ksy = section.shear_stiffness_y * _gauss_sum(Bs[:, :, 1:], w * Bs[:, :, 1:])

    Mn = np.einsum("eg,ga,gb->eab", detJ, N, N)  # (e, 4, 4) integral of N_a N_b
    inertia = np.diag([section.mass_per_area, section.rotary_inertia, section.rotary_inertia])
    Me = np.einsum("eab,cd->eacbd", Mn, inertia).reshape(ne, 12, 12)
    return {"bending": Kb, "shear_x": Ksx, "shear_y": Ksy, "mass": Me}


def _gauss_sum(B, WDB):
    """``sum_g B_g^T (W D B)_g`` for arrays (e, g, r, 12), as one batched matmul -> (e, 12, 12)."""
    ne = B.shape[0]
    return np.matmul(B.reshape(ne, -1, 12).transpose(0, 2, 1), WDB.reshape(ne, -1, 12))


def element_dofs(elements):
    """Global DOF numbers ``3 * node + component`` of each element, ``(n_elements, 12)``."""
    return (DOFS_PER_NODE * np.asarray(elements)[:, :, None] + np.arange(DOFS_PER_NODE)).reshape(-1, 12)


class Assembler:
    """Sum element matrices into CSR matrices with a sparsity pattern computed once.

    Parameters
    ----------
    elements : numpy.ndarray
        ``(n_elements, 4)`` node numbers.
    n_nodes : int
        Number of nodes (``3 * n_nodes`` DOFs).

    Notes
    -----
    Each call is one :func:`numpy.bincount` over the element entries, so assembling
    several matrices on one mesh (stiffness parts, mass) sorts the indices only once;
    :meth:`restriction` extracts a principal submatrix (e.g. the free DOFs) of any
    matrix with this pattern by a precomputed mask.
    """

    def __init__(self, elements, n_nodes):
        dofs = element_dofs(elements)
        self.n = DOFS_PER_NODE * n_nodes
        rows = np.broadcast_to(dofs[:, :, None], (dofs.shape[0], 12, 12)).ravel()
        cols = np.broadcast_to(dofs[:, None, :], (dofs.shape[0], 12, 12)).ravel()
        keys, self._slot = np.unique(rows * self.n + cols, return_inverse=True)
        self._rows = keys // self.n
        self._indices = (keys % self.n).astype(np.int32)
        self._indptr = np.concatenate([[0], np.cumsum(np.bincount(self._rows, minlength=self.n))]).astype(np.int32)

    def __call__(self, matrices):
        """Return the CSR sum of ``(n_elements, 12, 12)`` element matrices."""
        data = np.bincount(self._slot, weights=matrices.ravel(), minlength=self._indices.size)
        return sp.csr_matrix((data, self._indices.copy(), self._indptr.copy()), shape=(self.n, self.n))

    def restriction(self, keep):
        """Return ``f(A) = A[keep][:, keep]`` for CSR matrices ``A`` made by this assembler.

        Parameters
        ----------
        keep : numpy.ndarray
            Sorted DOF numbers to keep.
        """
        number = np.full(self.n, -1)
        number[keep] = np.arange(len(keep))
        r, c = number[self._rows], number[self._indices]
        mask = (r >= 0) & (c >= 0)
        indices = c[mask].astype(np.int32)
        indptr = np.concatenate([[0], np.cumsum(np.bincount(r[mask], minlength=len(keep)))]).astype(np.int32)
        shape = (len(keep), len(keep))

        def restrict(A):
            return sp.csr_matrix((A.data[mask], indices.copy(), indptr.copy()), shape=shape)

        return restrict


def assemble(elements, matrices, n_nodes):
    """Sum element matrices ``(n_elements, 12, 12)`` into a ``3 n_nodes`` square CSR matrix."""
    return Assembler(elements, n_nodes)(matrices)
