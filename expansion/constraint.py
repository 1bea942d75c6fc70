"""The sensor constraint ``C phi = phi_m`` eliminated from a model: phi = Q psi + G phi_m.

docs/theory.md writes off-node EMS as the saddle-point system
``[K - w^2 M, C^T; C, 0] [phi; lambda] = [0; phi_m]``.  Here the same solution is
obtained by eliminating one *master* DOF per sensor (the UZ DOF with the largest
interpolation weight, >= 1/4 for bilinear and >= 1/3 for linear triangles):
``phi[masters] = C_m^-1 (phi_m - C_f psi)``, ``phi[others] = psi``.  The reduced matrices
``Q^T K Q``, ``Q^T M Q`` stay symmetric with a positive diagonal, so the dynamic
stiffness can be factorised without saddle-point pivoting, and the sensor-pinned
structure (all phi with C phi = 0) is the ordinary eigenproblem
``Q^T K Q psi = lambda Q^T M Q psi``.  For sensors on nodes, C_m = I and this is exactly
the measured/unmeasured partition of the paper's eq. 18.
"""

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from hcdamp.data.errors import InputError

MAX_CONSTRAINT_CONDITION = 1e6  # cond(C_m) above this: two sensors cannot be told apart on this mesh


@dataclass
class Elimination:
    """phi = Q psi + G phi_m, and the reduced model matrices.

    Attributes
    ----------
    Q : scipy.sparse.csr_matrix
        (n, n - m) basis of the DOF vectors with C phi = 0.
    G : scipy.sparse.csr_matrix
        (n, m) lift: C G = I.
    K_r, M_r : scipy.sparse.csc_matrix
        Q^T K Q and Q^T M Q, (n - m, n - m).
    K_g, M_g : numpy.ndarray
        Q^T K G and Q^T M G, (n - m, m), dense.
    """

    Q: sp.csr_matrix
    G: sp.csr_matrix
    K_r: sp.csc_matrix
    M_r: sp.csc_matrix
    K_g: np.ndarray
    M_g: np.ndarray


def _masters(C):
    """Pick one distinct DOF per sensor row, largest |weight| first."""
    C = C.tocsr()
    order = np.argsort([-np.abs(C.data[C.indptr[s]:C.indptr[s + 1]]).max() for s in range(C.shape[0])])
    taken, masters = set(), np.empty(C.shape[0], dtype=np.int64)
    for s in order:
        cols = C.indices[C.indptr[s]:C.indptr[s + 1]]
        vals = np.abs(C.data[C.indptr[s]:C.indptr[s + 1]])
        for k in np.argsort(-vals):
            if cols[k] not in taken:
                masters[s] = cols[k]
                taken.add(cols[k])
                break
        else:
            raise InputError(f"sensor {s + 1} shares all its DOFs with other sensors: too many sensors in one element")
    return masters


def eliminate(K, M, C):
    """Eliminate the sensor constraint from K and M.

    Parameters
    ----------
    K, M : scipy.sparse matrix
        (n, n) stiffness and mass.
    C : scipy.sparse matrix
        (m, n) sensor rows from :func:`hcdamp.expansion.sensors.map_sensors`.

    Returns
    -------
    Elimination
    """
    C = sp.csr_matrix(C)
    m, n = C.shape
    masters = _masters(C)
    is_master = np.zeros(n, dtype=bool)
    is_master[masters] = True
    others = np.flatnonzero(~is_master)
    Cm = C[:, masters].toarray()
    cond = np.linalg.cond(Cm)
    if not cond < MAX_CONSTRAINT_CONDITION:
        raise InputError(f"the sensors cannot be told apart on this mesh (constraint condition number {cond:.3g})")
    Cm_inv = np.linalg.inv(Cm)
    Cf = C[:, others]
    used = np.unique(Cf.indices)
    block = -(Cm_inv @ Cf[:, used].toarray())  # (m, few) coupling of masters to neighbouring DOFs
    nf = others.size
    rows = np.concatenate([others, np.repeat(masters, used.size)])
    cols = np.concatenate([np.arange(nf), np.tile(used, m)])
    vals = np.concatenate([np.ones(nf), block.ravel()])
    Q = sp.csr_matrix((vals, (rows, cols)), shape=(n, nf))
    Q.eliminate_zeros()
    G = sp.csr_matrix((Cm_inv.ravel(), (np.repeat(masters, m), np.tile(np.arange(m), m))), shape=(n, m))
    K, M = sp.csr_matrix(K), sp.csr_matrix(M)
    QT = Q.T.tocsr()
    return Elimination(
        Q=Q,
        G=G,
        K_r=(QT @ K @ Q).tocsc(),
        M_r=(QT @ M @ Q).tocsc(),
        K_g=(QT @ (K @ G)).toarray(),
        M_g=(QT @ (M @ G)).toarray(),
    )
