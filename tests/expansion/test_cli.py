"""``hcdamp expand`` end to end: JSON contract, output file, and bad input (exit 2, one line, no file)."""

import json
from importlib import resources

import numpy as np
import pytest
import scipy.io
import scipy.sparse as sp
import xarray as xr

from hcdamp.dem.plate import write_matrix_market
from hcdamp.expansion.sensors import map_sensors
from hcdamp.data import load_sensors
from hcdamp.validation.cli import main

SENSORS = str(resources.files("hcdamp.data").joinpath("sensors.csv"))


@pytest.fixture(scope="module")
def case(tmp_path_factory, plate, scenario):
    root = tmp_path_factory.mktemp("expand")
    model = write_matrix_market(plate, root / "model")
    fe = scenario["nominal_modes"]
    sm = map_sensors(plate.dofs, load_sensors())
    pick = [0, 3]
    phi = (sm.C @ fe.shape.values[pick].T).T
    lines = ["mode,frequency_hz," + ",".join(sm.channels)]
    lines += [f"{i + 1},{float(fe.frequency.values[j])!r}," + ",".join(repr(float(v)) for v in phi[i]) for i, j in enumerate(pick)]
    (root / "modes.csv").write_text("\n".join(lines) + "\n")
    return root, model, fe.shape.values[pick]


def _run(capsys, argv):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def test_expand_json_and_file(case, capsys, plate):
    root, model, truth = case
    out_nc = root / "expanded.nc"
    code, out, err = _run(capsys, [
        "expand", str(root / "modes.csv"), "--model", str(model), "--sensors", SENSORS, "--method", "ems",
        "-o", str(out_nc), "--json"])
    assert code == 0, err
    doc = json.loads(out)
    assert doc["method"] == "ems" and len(doc["modes"]) == 2
    # the contract's keys, plus the per-mode spatial-aliasing summary (None: no FE modes computed by EMS)
    assert set(doc["modes"][0]) == {"frequency_hz", "method_used", "noise_gain", "gap", "warning", "aliasing"}
    assert doc["modes"][0]["aliasing"] is None
    with xr.open_dataset(out_nc, engine="h5netcdf") as ds:
        assert ds.shape.dims == ("mode", "dof") and ds.sizes["dof"] == plate.K.shape[0]
        np.testing.assert_array_equal(ds.component.values, plate.dofs.component.values)
        for i in range(2):  # exact data: the FE modes come back
            s = ds.shape.values[i]
            assert abs(s @ truth[i]) / (np.linalg.norm(s) * np.linalg.norm(truth[i])) > 1 - 1e-9


def test_expand_json_reports_aliasing_for_serep(case, capsys, scenario):
    """SEREP computes the FE modes: the JSON names each mode's paired FE mode and its closest look-alike."""
    root, model, _ = case
    code, out, err = _run(capsys, ["expand", str(root / "modes.csv"), "--model", str(model), "--sensors", SENSORS,
                                   "--method", "serep", "--json"])
    assert code == 0, err
    fe_f = scenario["nominal_modes"].frequency.values
    for m, j in zip(json.loads(out)["modes"], [0, 3]):
        a = m["aliasing"]
        assert a["paired_fe_hz"] == pytest.approx(fe_f[j], rel=1e-6)  # exact data pairs with its own mode
        assert 0 <= a["max_auto_mac"] < 1 and a["partner_hz"] != pytest.approx(fe_f[j], rel=1e-6)
        assert m["warning"] is None


def _bad(capsys, tmp_path, argv):
    out_nc = tmp_path / "bad.nc"
    code, out, err = _run(capsys, argv + ["-o", str(out_nc)])
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and err.startswith("hcdamp: error:")
    assert not out_nc.exists()
    return err


def _broken_model(tmp_path, model, name, matrix=None, dofs=None):
    folder = tmp_path / name
    folder.mkdir()
    for f in ("M.mtx", "K.mtx", "dofs.csv"):
        (folder / f).write_bytes((model / f).read_bytes())
    if matrix is not None:
        scipy.io.mmwrite(folder / "M.mtx", matrix)
    if dofs is not None:
        (folder / "dofs.csv").write_text(dofs)
    return folder


def test_bad_input(case, capsys, tmp_path, plate):
    root, model, _ = case
    modes = str(root / "modes.csv")
    args = lambda m=str(model), s=SENSORS, md=modes: ["expand", md, "--model", m, "--sensors", s]  # noqa: E731
    n = plate.K.shape[0]
    M = plate.M.tocsr()
    # M/K shapes and DOF table
    _bad(capsys, tmp_path, args(m=str(_broken_model(tmp_path, model, "rect", matrix=M[:, :-1]))))
    dofs_short = "\n".join((model / "dofs.csv").read_text().splitlines()[:-3]) + "\n"
    _bad(capsys, tmp_path, args(m=str(_broken_model(tmp_path, model, "short", dofs=dofs_short))))
    # non-symmetric M, indefinite M
    _bad(capsys, tmp_path, args(m=str(_broken_model(tmp_path, model, "asym", matrix=M + sp.eye(n, n, 1) * 1e-3))))
    indef = M + sp.diags([np.full(n - 3, 10.0)], [3]) + sp.diags([np.full(n - 3, 10.0)], [-3])
    err = _bad(capsys, tmp_path, args(m=str(_broken_model(tmp_path, model, "indef", matrix=indef))))
    assert "positive definite" in err
    # modes naming unknown sensors, frequency <= 0
    text = (root / "modes.csv").read_text()
    (tmp_path / "unknown.csv").write_text(text.replace("13Z", "99Z"))
    assert "not in the sensor table" in _bad(capsys, tmp_path, args(md=str(tmp_path / "unknown.csv")))
    lines = text.splitlines()
    parts = lines[1].split(",")
    parts[1] = "-5.0"
    (tmp_path / "negf.csv").write_text("\n".join([lines[0], ",".join(parts)]) + "\n")
    assert "> 0 Hz" in _bad(capsys, tmp_path, args(md=str(tmp_path / "negf.csv")))
    # sensor off the plate, duplicate sensors
    (tmp_path / "off.csv").write_text("name,x,y\n" + "\n".join(f"{i}Z,{0.05 * i},0.1" for i in range(1, 13)) + "\n13Z,2.0,0\n")
    assert "outside the mesh" in _bad(capsys, tmp_path, args(s=str(tmp_path / "off.csv")))
    (tmp_path / "dup.csv").write_text("name,x,y\n" + "\n".join(f"{i}Z,{0.05 * i},0.1" for i in range(1, 13)) + "\n13Z,0.05,0.1\n")
    assert "duplicates" in _bad(capsys, tmp_path, args(s=str(tmp_path / "dup.csv")))
    (tmp_path / "dupname.csv").write_text("name,x,y\n1Z,0,0\n1Z,0.1,0\n")
    assert "duplicate sensor names" in _bad(capsys, tmp_path, args(s=str(tmp_path / "dupname.csv")))
    _bad(capsys, tmp_path, args(m=str(tmp_path / "nowhere")))
