"""``hcdamp expand --sensors FILE.unv``: sensor positions and directions from UFF geometry."""

import importlib.util
import json
import pathlib

import numpy as np

from hcdamp.data import load_sensors
from hcdamp.dem.plate import write_matrix_market
from hcdamp.expansion.sensors import map_sensors
from hcdamp.validation.cli import main

_FX = pathlib.Path(__file__).parents[1] / "ema" / "uff_fixtures.py"
_SPEC = importlib.util.spec_from_file_location("uff_fixtures", _FX)
fx = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(fx)


def test_expand_with_uff_geometry_in_mm_and_a_turned_sensor(tmp_path, plate, scenario, capsys):
    model = write_matrix_market(plate, tmp_path / "model")
    sensors = load_sensors()
    fe = scenario["nominal_modes"]
    truth = fe.shape.values[[0, 3]]
    phi = (map_sensors(plate.dofs, sensors).C @ truth.T).T  # +Z readings at the sensors
    n = sensors.sizes["channel"]
    # the geometry file: nodes 1..n in millimetres; node 2 measures in a system turned about X (local z = -Z)
    nodes = [(k + 1, 0, 2 if k == 1 else 0, (1000 * float(sensors.x.values[k]), 1000 * float(sensors.y.values[k]),
                                             0.0)) for k in range(n)]
    geo = tmp_path / "geometry.unv"
    geo.write_text(fx.uff164(1000.0, 1.0, "mm") + fx.uff18([fx.rotated_about_x(2)]) + fx.uff2411(nodes))
    measured = phi.copy()
    measured[:, 1] *= -1  # what the turned sensor reads
    names = [f"{k + 1}Z" for k in range(n)]
    lines = ["mode,frequency_hz," + ",".join(names)]
    lines += [f"{i + 1},{float(fe.frequency.values[j])!r}," + ",".join(repr(float(v)) for v in measured[i])
              for i, j in enumerate([0, 3])]
    modes = tmp_path / "modes.csv"
    modes.write_text("\n".join(lines) + "\n")
    out = tmp_path / "expanded.nc"
    code = main(["expand", str(modes), "--model", str(model), "--sensors", str(geo), "--method", "ems",
                 "-o", str(out), "--json"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    assert len(json.loads(captured.out)["modes"]) == 2
    import xarray as xr

    with xr.open_dataset(out, engine="h5netcdf") as ds:
        for i in range(2):  # exact data, right positions and signs: the FE modes come back
            s = ds.shape.values[i]
            assert abs(s @ truth[i]) / (np.linalg.norm(s) * np.linalg.norm(truth[i])) > 1 - 1e-9
