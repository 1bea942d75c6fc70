"""Modes to and from NetCDF, UFF 55 and CSV; the CLI contract of ``hcdamp modal``."""

import json

import numpy as np
import pytest
import xarray as xr

from hcdamp.data.errors import InputError
from hcdamp.ema import modes as emodes
from hcdamp.ema.netcdf import write_frf
from hcdamp.validation.cli import main


@pytest.fixture(scope="module")
def identified(frf):
    from hcdamp.ema.modal import identify

    return identify(frf, "circle")


def test_uff55_round_trip(identified, tmp_path):
    path = tmp_path / "modes.uff"
    emodes.write(identified, path)
    back = emodes.read_uff55(path)
    # dataset 55 stores the eigenvalue with 6 significant digits
    assert np.allclose(back["frequency"], identified["frequency"], rtol=2e-5)
    assert np.allclose(back["damping_ratio"], identified["damping_ratio"], rtol=1e-3)
    assert np.allclose(back["shape"], identified["shape"], rtol=1e-5, atol=1e-6)
    assert list(back["channel"].values) == list(identified["channel"].values)


def test_csv_and_netcdf_round_trip(identified, tmp_path):
    emodes.write(identified, tmp_path / "m.csv")
    back = emodes.read_csv((tmp_path / "m.csv").read_text())
    assert np.allclose(back["frequency"], identified["frequency"])
    # real shapes: the identified ones are real up to a phase for this modally damped system
    s = identified["shape"].values
    assert np.allclose(np.abs(back["shape"]), np.abs(s), rtol=1e-3, atol=1e-4 * np.abs(s).max())
    emodes.write(identified, tmp_path / "m.nc")
    nc = xr.open_dataset(tmp_path / "m.nc", engine="h5netcdf").load()
    assert np.allclose(nc["damping_ratio_ci"], identified["damping_ratio_ci"])
    assert nc.attrs["method"] == "circle"


def test_bad_modes_files(tmp_path):
    with pytest.raises(InputError):
        emodes.read_csv("mode,freq\n1,2\n")
    with pytest.raises(InputError):
        emodes.read_csv("mode,frequency_hz,1Z\n1,abc,0.5\n")
    junk = tmp_path / "junk.uff"
    junk.write_text("    -1\n    55\n garbage\n")
    with pytest.raises(InputError):
        emodes.read_uff55(junk)


def test_cli_json_contract(frf, tmp_path, capsys):
    path = tmp_path / "frf.nc"
    write_frf(frf, path)
    out = tmp_path / "modes.nc"
    assert main(["modal", str(path), "--method", "lscf", "--band", "130", "950", "-o", str(out), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["method"] == "lscf"
    f = [m["frequency_hz"] for m in doc["modes"]]
    assert np.allclose(sorted(f)[:1], [162.7], rtol=5e-4) and len(f) >= 4
    for m in doc["modes"]:
        # the contract's keys, plus "reason" (null unless the damping ratio could not be estimated)
        assert set(m) == {"frequency_hz", "damping_ratio", "damping_ratio_ci", "frequency_ci", "warning", "reason"}
        assert m["reason"] is None
        assert m["damping_ratio_ci"][0] <= m["damping_ratio"] <= m["damping_ratio_ci"][1]
        assert m["warning"] is None or isinstance(m["warning"], str)
    assert doc["band_hz"] == [130.0, 950.0] and doc["band_note"] is None
    assert out.exists()


@pytest.mark.parametrize("argv", [
    ["--band", "10", "950"],  # band outside the FRF
    ["--method", "lsce"],  # unknown method (argparse)
    ["-o", "modes.xlsx"],  # unknown output format
])
def test_cli_bad_input(frf, tmp_path, capsys, argv):
    path = tmp_path / "frf.nc"
    write_frf(frf, path)
    argv = [a if a != "modes.xlsx" else str(tmp_path / a) for a in argv]
    with pytest.raises(SystemExit) if "--method" in argv else _nothing():
        status = main(["modal", str(path), "-o", str(tmp_path / "m.nc"), *argv])
        assert status == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "error" in err
    assert not (tmp_path / "m.nc").exists() and not (tmp_path / "modes.xlsx").exists()


def test_cli_missing_file(tmp_path, capsys):
    assert main(["modal", str(tmp_path / "nope.nc"), "--json"]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and len(captured.err.strip().splitlines()) == 1


class _nothing:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


def test_uff55_keeps_the_frequency_of_a_mode_whose_damping_failed(tmp_path):
    """A failed damping estimate (NaN + reason) must not drop the mode's frequency in UFF 55."""
    from hcdamp.data.datasets.modes import make_modes

    f = np.array([101.5, 230.25])
    shape = np.array([[1.0, 0.5, -0.2], [0.3, -1.0, 0.8]]) + 0j
    modes = make_modes(f, [0.012, np.nan], np.full((2, 2), np.nan), np.full((2, 2), np.nan), shape,
                       {"channel": ["1Z", "2Z", "3Z"]}, ["", "failed: no half-power points"], "half-power",
                       reason=["", "no half-power points"])
    path = tmp_path / "modes.uff"
    emodes.write(modes, path)
    back = emodes.read_uff55(path)
    np.testing.assert_allclose(back["frequency"].values, f, rtol=2e-5)  # 6 significant digits in 55
    assert back["damping_ratio"].values[0] == pytest.approx(0.012, rel=1e-3)
    assert np.isnan(back["damping_ratio"].values[1])  # still no number, never 0
    assert "no half-power points" in str(back["reason"].values[1]) and str(back["reason"].values[0]) == ""
    np.testing.assert_allclose(back["shape"].values, shape, rtol=1e-5, atol=1e-6)
