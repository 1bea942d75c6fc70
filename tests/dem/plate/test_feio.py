"""MatrixMarket round trip, ANSYS .full reduction, and corrupt or mismatched files."""

import importlib.util

import numpy as np
import pytest
import scipy.sparse as sp

from hcdamp.data.errors import InputError
from hcdamp.dem.plate import read_ansys_full, read_matrix_market, write_matrix_market
from hcdamp.dem.plate.feio import full_to_femodel


def test_matrix_market_round_trip(small_plate, tmp_path):
    fe = small_plate.fe
    write_matrix_market(fe, tmp_path / "model")
    back = read_matrix_market(tmp_path / "model")
    for a, b in ((fe.M, back.M), (fe.K, back.K)):
        assert abs(a - b).max() <= 1e-15 * abs(a).max()
    for name in ("node", "x", "y", "component"):
        np.testing.assert_array_equal(back.dofs[name].values, fe.dofs[name].values)
    assert sorted(p.name for p in (tmp_path / "model").iterdir()) == ["K.mtx", "M.mtx", "dofs.csv"]
    header = (tmp_path / "model" / "dofs.csv").read_text().splitlines()[0]
    assert header == "node,x,y,dof"


def test_write_into_existing_folder_replaces_files(small_plate, tmp_path):
    (tmp_path / "m").mkdir()
    (tmp_path / "m" / "K.mtx").write_text("old")
    write_matrix_market(small_plate.fe, tmp_path / "m")
    assert read_matrix_market(tmp_path / "m").K.shape == small_plate.fe.K.shape
    assert [p.name for p in tmp_path.iterdir()] == ["m"]  # no temporary folder left behind


@pytest.fixture()
def model_dir(small_plate, tmp_path):
    return write_matrix_market(small_plate.fe, tmp_path / "model")


def test_corrupt_matrix_is_input_error(model_dir):
    (model_dir / "K.mtx").write_text("%%MatrixMarket matrix coordinate real symmetric\n3 3 1\nnot numbers\n")
    with pytest.raises(InputError, match="K.mtx"):
        read_matrix_market(model_dir)


def test_mismatched_dof_table_is_input_error(model_dir):
    lines = (model_dir / "dofs.csv").read_text().splitlines()
    (model_dir / "dofs.csv").write_text("\n".join(lines[:-1]) + "\n")
    with pytest.raises(InputError, match="DOF table"):
        read_matrix_market(model_dir)


def test_unknown_dof_label_is_input_error(model_dir):
    text = (model_dir / "dofs.csv").read_text().replace("ROTX", "UX", 1)
    (model_dir / "dofs.csv").write_text(text)
    with pytest.raises(InputError, match="unknown DOF labels"):
        read_matrix_market(model_dir)


def test_missing_file_is_input_error(model_dir):
    (model_dir / "M.mtx").unlink()
    with pytest.raises(InputError, match="missing M.mtx"):
        read_matrix_market(model_dir)


def _as_ansys(fe, coupled=False):
    """Embed a plate model in a 6-DOF-per-node .full layout: upper triangles, zero constrained rows."""
    nodes = np.unique(fe.dofs.node.values)
    index = {(int(n), c): k for k, (n, c) in enumerate((n, c) for n in nodes for c in range(6))}
    comp = {"UZ": 2, "ROTX": 3, "ROTY": 4}
    rows = np.array([index[(int(n), comp[str(c)])] for n, c in zip(fe.dofs.node.values, fe.dofs.component.values)])
    n = len(index)
    P = sp.csr_matrix((np.ones(rows.size), (rows, np.arange(rows.size))), shape=(n, rows.size))
    inplane = [k for (nd, c), k in index.items() if c in (0, 1, 5) and nd % 3]  # some in-plane DOFs live
    E = sp.csr_matrix((np.full(len(inplane), 1e6), (inplane, inplane)), shape=(n, n))
    K = P @ fe.K @ P.T + E
    if coupled:
        K = K + sp.csr_matrix(([1e3, 1e3], ([rows[0], inplane[0]], [inplane[0], rows[0]])), shape=(n, n))
    M = P @ fe.M @ P.T + 1e-3 * E / 1e6
    dof_ref = np.array(list(index.keys()))
    table = zip(fe.dofs.node.values, fe.dofs.x.values, fe.dofs.y.values)
    coords = {int(nd): (float(x), float(y)) for nd, x, y in table}
    return dof_ref, sp.triu(K).tocsc(), sp.triu(M).tocsc(), coords


def test_ansys_full_content_reduces_to_plate_model(small_plate):
    fe = small_plate.fe
    dof_ref, Ku, Mu, coords = _as_ansys(fe)
    got = full_to_femodel(dof_ref, Ku, Mu, coords)
    assert got.K.shape == fe.K.shape
    assert abs(got.K - fe.K).max() <= 1e-12 * abs(fe.K).max()
    assert abs(got.M - fe.M).max() <= 1e-12 * abs(fe.M).max()
    np.testing.assert_array_equal(got.dofs.component.values, fe.dofs.component.values)


def test_ansys_coupled_inplane_dofs_are_refused(small_plate):
    dof_ref, Ku, Mu, coords = _as_ansys(small_plate.fe, coupled=True)
    with pytest.raises(InputError, match="coupled"):
        full_to_femodel(dof_ref, Ku, Mu, coords)


def test_ansys_missing_coordinates_are_refused(small_plate):
    dof_ref, Ku, Mu, coords = _as_ansys(small_plate.fe)
    coords.pop(next(iter(coords)))
    with pytest.raises(InputError, match="no coordinates"):
        full_to_femodel(dof_ref, Ku, Mu, coords)


@pytest.mark.skipif(importlib.util.find_spec("ansys") is not None, reason="ansys-mapdl-reader installed")
def test_ansys_reader_missing_is_clear_input_error(tmp_path):
    path = tmp_path / "file.full"
    path.write_bytes(b"\0" * 64)
    with pytest.raises(InputError, match="ansys-mapdl-reader"):
        read_ansys_full(path)
