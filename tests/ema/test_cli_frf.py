"""``hcdamp frf``: outputs for each input format, and one-line exit-2 failures with no file left."""

import json

import numpy as np
import pytest
import pyuff

from hcdamp import ema
from hcdamp.validation.cli import main


@pytest.fixture
def files(small_recording, tmp_path):
    paths = {"nc": tmp_path / "rec.nc", "uff": tmp_path / "rec.uff", "csv": tmp_path / "rec.csv"}
    ema.write_recording(small_recording, paths["nc"])
    ema.write_recording_uff(small_recording, paths["uff"])
    ema.write_recording_csv(small_recording, paths["csv"])
    return paths


@pytest.mark.parametrize("kind", ["nc", "uff", "csv"])
def test_frf_command_writes_netcdf(files, tmp_path, kind, capsys):
    out = tmp_path / f"frf_{kind}.nc"
    assert main(["frf", str(files[kind]), "-o", str(out), "--band", "10", "500", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["references"] == ["base"] and summary["responses"] == ["1Z", "2Z"]
    ds = ema.read_frf(out)
    assert ds.attrs["estimator"] == "H1" and ds.attrs["resolution"] == 0.5 and ds.attrs["units"] == "g/g"
    rec = ema.read_recording(files[kind])
    expected = ema.estimate_frf(rec, band=(10, 500))
    rec.close()
    np.testing.assert_allclose(ds["frf"].values, expected["frf"].values, rtol=1e-12)


def test_frf_command_options_and_uff_output(files, tmp_path):
    out = tmp_path / "frf.uff"
    assert main(["frf", str(files["nc"]), "-o", str(out), "--reference", "100", "--resolution", "2",
                 "--window", "hamming", "--overlap", "0.75", "--estimator", "Hv"]) == 0
    sets = pyuff.UFF(str(out)).read_sets()
    assert [s["func_type"] for s in sets] == [5, 5, 6, 6]  # two FRFs, then their coherences
    assert np.diff(sets[0]["x"][:2])[0] == pytest.approx(2.0)


def test_frf_command_warns_on_one_line(files, tmp_path, capsys):
    out = tmp_path / "half.nc"
    assert main(["frf", str(files["nc"]), "-o", str(out), "--overlap", "0.5"]) == 0
    err = capsys.readouterr().err
    assert err.startswith("hcdamp: warning: hann window at 0.5 overlap weights time unevenly") and out.exists()


def _one_line_exit2(argv, out, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("hcdamp: error:") and "\n" not in err and "Traceback" not in err
    assert not out.exists() and not list(out.parent.glob(f".{out.name}*"))
    return err


def test_bad_inputs_exit_2_one_line_no_file(files, tmp_path, capsys):
    out = tmp_path / "out.nc"
    raw = files["uff"].read_bytes()
    cut = tmp_path / "cut.uff"
    cut.write_bytes(raw[:-5000])
    assert "truncated" in _one_line_exit2(["frf", str(cut), "-o", str(out)], out, capsys)
    nan = tmp_path / "nan.csv"
    nan.write_text("time [s],1Z [g],base [g]\n" + "".join(f"{i / 100},{'nan' if i == 7 else 1},{i % 3}\n"
                                                         for i in range(400)))
    assert "1Z" in _one_line_exit2(["frf", str(nan), "-o", str(out), "--resolution", "1"], out, capsys)
    jitter = tmp_path / "jitter.csv"
    jitter.write_text("time [s],1Z [g],base [g]\n" + "".join(f"{i / 100 + (0.004 if i == 50 else 0)},1,{i % 3}\n"
                                                            for i in range(400)))
    assert "non-uniform" in _one_line_exit2(["frf", str(jitter), "-o", str(out)], out, capsys)
    ragged = tmp_path / "ragged.csv"
    ragged.write_text("time [s],1Z [g],base [g]\n0,1,2\n0.01,1\n")
    _one_line_exit2(["frf", str(ragged), "-o", str(out)], out, capsys)
    assert "too low for the band" in _one_line_exit2(
        ["frf", str(files["nc"]), "-o", str(out), "--band", "0", "1500"], out, capsys)
    noref = tmp_path / "noref.nc"
    ema.write_recording(ema.make_recording(np.ones((2, 8192)), ["1Z", "2Z"], 2048.0), noref)
    assert "channels: 1Z, 2Z" in _one_line_exit2(["frf", str(noref), "-o", str(out)], out, capsys)
    assert "not a channel" in _one_line_exit2(["frf", str(files["nc"]), "-o", str(out), "--reference", "9Z"],
                                              out, capsys)
    units = tmp_path / "units.csv"
    units.write_text("time [s],1Z [mm/s],base [g]\n0,1,2\n0.01,1,2\n")
    assert "unknown unit" in _one_line_exit2(["frf", str(units), "-o", str(out)], out, capsys)
    assert "No such file" in _one_line_exit2(["frf", str(tmp_path / "missing.uff"), "-o", str(out)], out, capsys)
    with pytest.raises(SystemExit) as exc:  # usage errors exit through argparse, also with status 2
        main(["frf", str(files["nc"]), "-o", str(out), "--estimator", "H3"])
    assert exc.value.code == 2 and "invalid choice: 'H3'" in capsys.readouterr().err and not out.exists()


def test_frf_command_uff_output_keeps_the_coherence(files, tmp_path):
    """``hcdamp frf -o X.uff`` writes the coherence beside the FRFs, and it reads back unchanged.

    Before, the command wrote the FRFs only: ``hcdamp modal X.uff`` then had no coherence to
    drop the unexcited lines with, while the same FRF written as ``.nc`` had one.
    """
    nc, uff = tmp_path / "frf.nc", tmp_path / "frf.uff"
    for out in (nc, uff):
        assert main(["frf", str(files["nc"]), "-o", str(out), "--band", "10", "500"]) == 0
    sets = pyuff.UFF(str(uff)).read_sets()
    assert sorted(s["func_type"] for s in sets) == [5, 5, 6, 6]
    from_nc, from_uff = ema.read_frf(nc), ema.read_frf_uff(uff)
    assert "coherence" in from_uff
    np.testing.assert_allclose(from_uff["coherence"].values[:, :, 0], from_nc["coherence"].values, atol=1e-12)
    h = from_nc["frf"].values  # ASCII 58 keeps 12 significant digits per part
    np.testing.assert_allclose(from_uff["frf"].values, h, rtol=1e-10, atol=1e-10 * np.abs(h).max())
