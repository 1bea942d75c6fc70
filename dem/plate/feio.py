"""FE model exchange: MatrixMarket folders and ANSYS ``.full`` files.

A MatrixMarket model folder holds ``M.mtx`` and ``K.mtx`` (symmetric, free DOFs only)
and ``dofs.csv`` with the columns ``node,x,y,dof`` (``dof`` in UZ, ROTX, ROTY; x, y in
metres), one line per matrix row.  Writing is atomic: the three files are written
into a temporary folder beside the target and only then moved in, so a failure
leaves nothing half-written.

ANSYS ``.full`` files are read through the optional ``ansys-mapdl-reader`` package
(``pip install hcdamp[ansys]``), imported only when needed.  A ``.full`` file holds
the upper triangles of K and M over all equations (constrained rows zeroed) but no
coordinates: those come from a ``node,x,y`` CSV.
"""

import csv
import io
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np
import scipy.io
import scipy.sparse as sp

from hcdamp.data.errors import InputError
from hcdamp.data.femodel import COMPONENTS, FEModel, dof_table

FILES = ("M.mtx", "K.mtx", "dofs.csv")
ANSYS_DOF_LABELS = ("UX", "UY", "UZ", "ROTX", "ROTY", "ROTZ")


def _dofs_csv_text(dofs):
    out = io.StringIO()
    out.write("node,x,y,dof\n")
    for n, x, y, c in zip(dofs["node"].values, dofs["x"].values, dofs["y"].values, dofs["component"].values):
        out.write(f"{int(n)},{float(x)!r},{float(y)!r},{c}\n")
    return out.getvalue()


def write_matrix_market(fe, folder):
    """Write an FE model as ``M.mtx``, ``K.mtx`` and ``dofs.csv`` into `folder`, atomically.

    Parameters
    ----------
    fe : data.femodel.FEModel
        Model over its free DOFs.
    folder : str or os.PathLike
        Destination folder, created if missing; existing files of the same names are replaced.

    Returns
    -------
    pathlib.Path
        The folder.
    """
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise InputError(f"{folder} exists and is not a folder")
    folder.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{folder.name}.", dir=folder.parent))
    try:
        comment = " ".join(f"{k}={v}" for k, v in fe.meta.items())
        scipy.io.mmwrite(tmp / "M.mtx", fe.M, comment=f"hcdamp mass, kg / kg m^2; {comment}", symmetry="symmetric")
        scipy.io.mmwrite(
            tmp / "K.mtx", fe.K, comment=f"hcdamp stiffness, N/m / N m/rad; {comment}", symmetry="symmetric"
        )
        (tmp / "dofs.csv").write_text(_dofs_csv_text(fe.dofs))
        if not folder.exists():
            os.rename(tmp, folder)
        else:
            for name in FILES:
                os.replace(tmp / name, folder / name)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp)
    return folder


def _read_dofs_csv(path):
    try:
        rows = list(csv.DictReader(io.StringIO(path.read_text())))
    except UnicodeDecodeError:
        raise InputError(f"{path}: not a text CSV file") from None
    if not rows or not {"node", "x", "y", "dof"} <= set(rows[0]):
        raise InputError(f"{path}: expected the columns node,x,y,dof")
    try:
        node = [int(r["node"]) for r in rows]
        x = [float(r["x"]) for r in rows]
        y = [float(r["y"]) for r in rows]
    except (TypeError, ValueError):
        raise InputError(f"{path}: node must be integers and x, y numbers (m)") from None
    labels = [(r["dof"] or "").strip() for r in rows]
    bad = sorted(set(labels) - set(COMPONENTS))
    if bad:
        raise InputError(f"{path}: unknown DOF labels {bad}; expected one of {', '.join(COMPONENTS)}")
    return dof_table(node, x, y, labels)


def _read_mtx(path):
    try:
        A = scipy.io.mmread(path)
    except (ValueError, OSError, IndexError, TypeError) as exc:
        raise InputError(f"{path}: not a readable MatrixMarket matrix ({exc})") from None
    if not sp.issparse(A):
        A = sp.csr_matrix(A)
    return sp.csr_matrix(A, dtype=float)


def read_matrix_market(folder):
    """Read a MatrixMarket model folder (``M.mtx``, ``K.mtx``, ``dofs.csv``).

    Returns
    -------
    data.femodel.FEModel

    Raises
    ------
    InputError
        If a file is missing, corrupt, or the matrices and DOF table disagree.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise InputError(f"{folder}: not a model folder (expected M.mtx, K.mtx, dofs.csv)")
    missing = [name for name in FILES if not (folder / name).is_file()]
    if missing:
        raise InputError(f"{folder}: missing {', '.join(missing)}")
    dofs = _read_dofs_csv(folder / "dofs.csv")
    M, K = _read_mtx(folder / "M.mtx"), _read_mtx(folder / "K.mtx")
    return FEModel(M=M, K=K, dofs=dofs, meta={"source": f"MatrixMarket {folder}"})


def _read_nodes_csv(path):
    try:
        rows = list(csv.DictReader(io.StringIO(Path(path).read_text())))
        table = {int(r["node"]): (float(r["x"]), float(r["y"])) for r in rows}
    except FileNotFoundError:
        raise InputError(f"node coordinates file {path} not found (CSV node,x,y in metres)") from None
    except (KeyError, TypeError, ValueError, UnicodeDecodeError):
        raise InputError(f"{path}: expected a CSV with the columns node,x,y (m)") from None
    if not table:
        raise InputError(f"{path}: no nodes")
    return table


def full_to_femodel(dof_ref, K_upper, M_upper, nodes, dof_labels=ANSYS_DOF_LABELS, source="ANSYS .full"):
    """Turn the raw content of a ``.full`` file into an FE model over the plate DOFs.

    Parameters
    ----------
    dof_ref : array_like
        ``(n, 2)`` node number and DOF index of each equation.
    K_upper, M_upper : scipy.sparse matrix
        Upper triangles (diagonal included) of K and M, ``n x n``.
    nodes : dict
        ``{node: (x, y)}`` coordinates, m.
    dof_labels : sequence of str
        Label of each DOF index (ANSYS order UX, UY, UZ, ROTX, ROTY, ROTZ).

    Returns
    -------
    data.femodel.FEModel
        Over the UZ, ROTX, ROTY equations that are not constrained (zero rows dropped).
        In-plane DOFs (UX, UY, ROTZ) are dropped too, which is exact only if they are
        decoupled from bending (a flat symmetric laminate): otherwise InputError.
    """
    dof_ref = np.asarray(dof_ref)
    n = dof_ref.shape[0]
    if dof_ref.ndim != 2 or dof_ref.shape[1] != 2 or K_upper.shape != (n, n) or M_upper.shape != (n, n):
        raise InputError(f"{source}: DOF reference and matrix sizes do not match")

    def symmetric(A):
        U = sp.triu(sp.csr_matrix(A, dtype=float))
        return (U + U.T - sp.diags(U.diagonal())).tocsr()

    K, M = symmetric(K_upper), symmetric(M_upper)
    if dof_ref[:, 1].max() >= len(dof_labels) or dof_ref[:, 1].min() < 0:
        raise InputError(f"{source}: DOF index outside {list(dof_labels)}")
    label = np.asarray(dof_labels)[dof_ref[:, 1]]
    live = (abs(K).sum(axis=1).A1 > 0) | (abs(M).sum(axis=1).A1 > 0)
    keep = np.flatnonzero(live & np.isin(label, COMPONENTS))
    drop = np.flatnonzero(live & ~np.isin(label, COMPONENTS))
    if drop.size:
        coupling = abs(K[keep][:, drop]).max() if keep.size else 0.0
        if coupling > 1e-9 * abs(K).max():
            raise InputError(
                f"{source}: bending DOFs are coupled to in-plane DOFs (max |K| {coupling:.3g}); "
                "only decoupled plate models can be reduced to UZ, ROTX, ROTY"
            )
    if keep.size == 0:
        raise InputError(f"{source}: no free UZ, ROTX, ROTY DOFs")
    node = dof_ref[keep, 0]
    unknown = sorted(set(node.tolist()) - set(nodes))
    if unknown:
        raise InputError(f"{source}: no coordinates for nodes {unknown[:5]}{' ...' if len(unknown) > 5 else ''}")
    xy = np.array([nodes[k] for k in node])
    dofs = dof_table(node, xy[:, 0], xy[:, 1], label[keep])
    return FEModel(M=M[keep][:, keep], K=K[keep][:, keep], dofs=dofs, meta={"source": source})


def read_ansys_full(path, nodes_csv=None):
    """Read an ANSYS ``.full`` file (needs the optional ``ansys-mapdl-reader``).

    Parameters
    ----------
    path : str or os.PathLike
        The ``.full`` file.
    nodes_csv : str or os.PathLike, optional
        CSV ``node,x,y`` (m) of the node coordinates; default ``nodes.csv`` beside the file.

    Returns
    -------
    data.femodel.FEModel
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(f"ANSYS full file {path} not found")
    try:
        from ansys.mapdl import reader as mapdl_reader
    except ImportError:
        raise InputError(
            "reading ANSYS .full files needs the optional ansys-mapdl-reader package: pip install 'hcdamp[ansys]'"
        ) from None
    nodes = _read_nodes_csv(path.with_name("nodes.csv") if nodes_csv is None else nodes_csv)
    try:
        dof_ref, K, M = mapdl_reader.read_binary(str(path)).load_km(sort=True)
    except Exception as exc:  # the reader raises bare Exceptions on corrupt or unsupported files
        raise InputError(f"{path}: not a readable ANSYS full file ({exc})") from None
    if K is None or M is None:
        raise InputError(f"{path}: the full file lacks a stiffness or mass matrix")
    return full_to_femodel(dof_ref, K, M, nodes, source=f"ANSYS {path.name}")
