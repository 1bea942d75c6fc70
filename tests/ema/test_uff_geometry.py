"""Geometry (15/2411 nodes, 18/2420 systems, 164 units) and UFF 55 shapes with all components."""

import importlib.util
import pathlib

import numpy as np
import pytest
import pyuff

from hcdamp.data.errors import InputError
from hcdamp.ema import modes as emodes
from hcdamp.ema.uff import read_frf_uff
from hcdamp.ema.uff_geometry import read_nodes_uff, read_sensors_uff

_SPEC = importlib.util.spec_from_file_location("uff_fixtures", pathlib.Path(__file__).with_name("uff_fixtures.py"))
fx = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(fx)


def test_2411_in_mm_with_a_turned_displacement_system(tmp_path):
    path = tmp_path / "geo.unv"
    nodes = [(1, 0, 0, (100.0, 50.0, 0.0)), (2, 0, 2, (-200.0, 25.0, 3.0)), (3, 2, 0, (10.0, 20.0, 30.0))]
    path.write_text(fx.uff164(1000.0, 1.0, "mm") + fx.uff18([fx.rotated_about_x(2)]) + fx.uff2411(nodes))
    geo = read_nodes_uff(path)
    np.testing.assert_allclose(geo["xyz"][:2], [[0.1, 0.05, 0.0], [-0.2, 0.025, 0.003]])
    # node 3 is defined in system 2 (y, z turned): global (10, -20, -30) mm
    np.testing.assert_allclose(geo["xyz"][2], [0.01, -0.02, -0.03], atol=1e-15)
    sensors = read_sensors_uff(path)  # geometry only: one +Z sensor per node, in its displacement system
    assert list(sensors["channel"].values) == ["1Z", "2Z", "3Z"]
    assert list(sensors["direction"].values) == ["+Z", "-Z", "+Z"]
    np.testing.assert_allclose(sensors["x"].values, [0.1, -0.2, 0.01])
    assert "164" in sensors.attrs["length_units"]


def test_15_with_58_response_dofs(tmp_path):
    path = tmp_path / "geo15.uff"
    uf = pyuff.UFF(str(path))
    uf.write_sets(pyuff.prepare_15(node_nums=[5, 1], def_cs=[0, 0], disp_cs=[0, 0], color=[1, 1],
                                   x=[0.5, 0.0], y=[0.25, 0.0], z=[0.0, 0.0]), mode="add")
    text = path.read_text() + fx.ascii58("m/s2/N")  # response node 5, direction 3 (+Z); reference 1
    text += fx.ascii58("m/s2/N").replace("NONE               5   3", "NONE               5   1")
    path.write_text(text)
    sensors = read_sensors_uff(path)
    assert list(sensors["channel"].values) == ["5Z", "5X"] and list(sensors["direction"].values) == ["+Z", "+X"]
    np.testing.assert_allclose(sensors["y"].values, [0.25, 0.25])
    assert "metres assumed" in sensors.attrs["length_units"]


def test_geometry_refusals(tmp_path):
    path = tmp_path / "g.uff"
    path.write_text(fx.uff2411([(1, 0, 7, (0.0, 0.0, 0.0))]))
    with pytest.raises(InputError, match="coordinate system 7 is used but not defined"):
        read_sensors_uff(path)
    path.write_text(fx.uff18([fx.rotated_about_x(2)]).replace(f"{2:10d}{0:10d}{0:10d}", f"{2:10d}{1:10d}{0:10d}")
                    + fx.uff2411([(1, 2, 0, (0.0, 0.0, 0.0))]))
    with pytest.raises(InputError, match="not Cartesian"):
        read_sensors_uff(path)
    path.write_text(fx.ascii58("m/s2/N"))
    with pytest.raises(InputError, match="no node coordinates"):
        read_sensors_uff(path)
    path.write_text(fx.uff2411([(1, 0, 0, (0.0, 0.0, 0.0))]) + fx.ascii58("m/s2/N"))
    with pytest.raises(InputError, match=r"response node\(s\) 5 .* no coordinates"):
        read_sensors_uff(path)


def test_uff55_six_components_and_round_trip(tmp_path):
    rows = fx.shape_rows(3)
    path = tmp_path / "six.uff"
    path.write_text(fx.uff2411([(11, 0, 0, (0.0, 0.0, 0.0)), (12, 0, 0, (0.1, 0.2, 0.0)), (13, 0, 0, (0.3, 0.1, 0.0))])
                    + fx.uff55([11, 12, 13], rows, 42.5))
    modes = emodes.read_uff55(path)
    assert modes.attrs["components"] == ["X", "Y", "Z", "RX", "RY", "RZ"]
    assert modes.sizes["dof"] == 18 and modes["frequency"].values[0] == pytest.approx(42.5)
    channels = list(modes["channel"].values)
    for k, comp in enumerate(["X", "Y", "Z", "RX", "RY", "RZ"]):
        for i, node in enumerate([11, 12, 13]):
            j = channels.index(f"{node}{comp}")
            assert modes["shape"].values[0, j] == pytest.approx(rows[i, k], abs=1e-9)
            assert modes["direction"].values[j] == f"+{comp}"
    np.testing.assert_allclose(modes["x"].values[channels.index("12Z")], 0.1)
    out = tmp_path / "back.uff"
    emodes.write(modes.assign(damping_ratio=("mode", [0.01])), out)
    back = emodes.read_uff55(out)
    assert sorted(back["channel"].values) == sorted(channels)
    order = [list(back["channel"].values).index(c) for c in channels]
    np.testing.assert_allclose(back["shape"].values[0, order], modes["shape"].values[0], rtol=1e-5)
    z, dropped = emodes.select_directions(back)
    assert sorted(z["channel"].values) == ["11Z", "12Z", "13Z"] and len(dropped) == 15


def test_uff55_zero_components_left_out(tmp_path):
    rows = fx.shape_rows(2)
    rows[:, [0, 1, 3, 4, 5]] = 0.0
    path = tmp_path / "z.uff"
    path.write_text(fx.uff55([1, 2], rows, 10.0))
    modes = emodes.read_uff55(path)
    assert list(modes["channel"].values) == ["1Z", "2Z"] and modes.attrs["components"] == ["Z"]


def test_frf_file_with_geometry_through_modal_and_expand(tmp_path, capsys):
    from hcdamp.validation.cli import main

    freqs = np.arange(0.5, 400.0, 0.5)
    w = 2 * np.pi * freqs
    om = 2 * np.pi * 120.0
    h = -w ** 2 / (om ** 2 - w ** 2 + 2j * 0.02 * om * w)
    pos_mm = [(-300.0, -200.0), (250.0, -150.0), (-100.0, 300.0), (350.0, 250.0)]
    shapes = [1.0, 0.7, -0.4, 0.2]
    path = tmp_path / "test.uff"
    uf = pyuff.UFF(str(path))
    for k, s in enumerate(shapes):
        uf.write_sets(pyuff.prepare_58(
            binary=0, func_type=4, rsp_node=k + 1, rsp_dir=3, ref_node=1, ref_dir=3, id1="FRF", rsp_ent_name="pt",
            ref_ent_name="pt", data=s * h, x=freqs, abscissa_spacing=1, abscissa_min=0.5, abscissa_inc=0.5,
            abscissa_spec_data_type=18, ordinate_spec_data_type=12, ordinate_axis_units_lab="m/s2",
            orddenom_spec_data_type=13, orddenom_axis_units_lab="N"), mode="add")
    path.write_text(fx.uff164(1000.0, 1.0, "mm") + fx.uff2411(
        [(k + 1, 0, 0, (x, y, 0.0)) for k, (x, y) in enumerate(pos_mm)]) + path.read_text())
    frf = read_frf_uff(path)
    np.testing.assert_allclose(frf["x"].values, [p[0] / 1000 for p in pos_mm])
    modes = tmp_path / "modes.uff"
    assert main(["modal", str(path), "-o", str(modes)]) == 0
    back = emodes.read_uff55(modes)  # the modes file carries the positions (2411)
    np.testing.assert_allclose(back["y"].values, [p[1] / 1000 for p in pos_mm])
    capsys.readouterr()
    for sensors in (path, modes):
        code = main(["expand", str(modes), "--model", "builtin", "--mesh", "14x13", "--sensors", str(sensors),
                     "--json"])
        assert code == 0, capsys.readouterr().err
        capsys.readouterr()
