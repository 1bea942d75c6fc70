"""Readers and writers: NetCDF, UFF 58/58b, CSV, SEP005 — round trips, peers, corrupt files."""

import numpy as np
import pytest
import pyuff
from sdypy_sep005.sep005 import assert_sep005

from hcdamp import ema
from hcdamp.data.atomic import write_netcdf
from hcdamp.data.errors import InputError
from hcdamp.ema.uff import scan_blocks


def _same_recording(a, b, rtol=0.0):
    assert list(a["channel"].values) == list(b["channel"].values)
    assert list(a["unit"].values) == list(b["unit"].values)
    assert a.attrs["fs"] == pytest.approx(b.attrs["fs"], rel=1e-9)
    np.testing.assert_allclose(a["accel"].values, b["accel"].values, rtol=rtol, atol=0)


def test_netcdf_roundtrip_is_lazy(small_recording, tmp_path):
    path = tmp_path / "rec.nc"
    ema.write_recording(small_recording, path)
    rec = ema.open_recording(path)
    assert not rec["accel"].variable._in_memory  # opened without reading the samples
    assert rec["accel"].encoding["chunksizes"] == (3, small_recording.sizes["time"])
    _same_recording(rec, small_recording)
    for key in ("x", "y", "node", "is_reference", "direction"):
        np.testing.assert_array_equal(rec[key].values, small_recording[key].values)
    assert rec.attrs["start_timestamp"] == "2024-05-02T10:00:00"
    rec.close()


def test_netcdf_bad_files(small_recording, tmp_path):
    bad = tmp_path / "bad.nc"
    bad.write_bytes(b"\x89HDF\r\n\x1a\n" + b"\x00" * 50)
    with pytest.raises(InputError, match="not a readable NetCDF4/HDF5 file"):
        ema.read_recording(bad)
    frf_like = tmp_path / "other.nc"
    write_netcdf(small_recording.assign_attrs(schema="modes"), frf_like)
    with pytest.raises(InputError, match="not a recording"):
        ema.read_recording(frf_like)


def test_uff58b_roundtrip_ours_and_pyuff(small_recording, tmp_path):
    path = tmp_path / "rec.uff"
    ema.write_recording_uff(small_recording, path)
    rec = ema.read_recording(path)
    _same_recording(rec, small_recording)  # float32 binary: exact
    assert list(rec["is_reference"].values) == [False, False, True]
    assert list(rec["node"].values) == [1, 2, 100] and list(rec["direction"].values) == ["+Z"] * 3
    assert rec.attrs["start_timestamp"] == "2024-05-02T10:00:00"
    sets = pyuff.UFF(str(path)).read_sets()  # the peer reads our 58b
    assert [s["id1"] for s in sets] == ["1Z", "2Z", "base"]
    for s, row in zip(sets, small_recording["accel"].values):
        assert s["binary"] == 1 and s["func_type"] == 1
        np.testing.assert_array_equal(s["data"], row)
        assert 1 / s["abscissa_inc"] == pytest.approx(2048.0, rel=1e-6)


def _pyuff_time_sets(path, rows, fs, binary, units=("g", "m/s^2")):
    names = ["1Z", "base"]
    uf = pyuff.UFF(str(path))
    for i, (row, unit) in enumerate(zip(rows, units)):
        ds = pyuff.prepare_58(
            binary=binary, func_type=1, rsp_node=i + 1, rsp_dir=3, ref_node=0, ref_dir=0, id1=names[i],
            data=row, x=np.arange(row.size) / fs, abscissa_spacing=1, abscissa_min=0.0, abscissa_inc=1 / fs,
            ordinate_axis_units_lab=unit, ordinate_spec_data_type=12, abscissa_spec_data_type=17,
            orddenom_spec_data_type=0, z_axis_spec_data_type=0,
        )
        uf.write_sets(ds, mode="add")


@pytest.mark.parametrize("binary", [0, 1])
def test_reads_pyuff_written_files(tmp_path, binary, rng_seed):
    rng = np.random.default_rng(rng_seed(3))
    rows = rng.standard_normal((2, 400))
    path = tmp_path / f"peer{binary}.uff"
    _pyuff_time_sets(path, rows, 1024.0, binary)
    rec = ema.read_recording(path)
    assert list(rec["channel"].values) == ["1Z", "base"] and list(rec["unit"].values) == ["g", "m/s2"]
    assert rec.attrs["fs"] == 1024.0
    # pyuff writes doubles (ASCII with 12 digits); the recording stores float32
    np.testing.assert_allclose(rec["accel"].values, rows, rtol=2e-7, atol=1e-7)


def test_uff_truncated_and_corrupt(small_recording, tmp_path):
    path = tmp_path / "rec.uff"
    ema.write_recording_uff(small_recording, path)
    raw = path.read_bytes()
    cut = tmp_path / "cut.uff"
    cut.write_bytes(raw[: len(raw) - 1000])
    with pytest.raises(InputError, match="truncated file: dataset 58b at byte"):
        ema.read_recording(cut)
    noend = tmp_path / "noend.uff"
    blocks = scan_blocks(raw)
    noend.write_bytes(raw[: blocks[0]["end"]] + b"garbage!" + raw[blocks[0]["end"]:])
    with pytest.raises(InputError, match="is not closed by -1"):
        ema.read_recording(noend)
    text = tmp_path / "text.uff"
    text.write_bytes(b"hello\nworld\n")
    with pytest.raises(InputError, match="no Universal File datasets"):
        ema.read_recording(text)
    ascii_cut = tmp_path / "ascii.uff"
    _pyuff_time_sets(ascii_cut, np.ones((2, 40)), 100.0, 0)
    ascii_cut.write_bytes(ascii_cut.read_bytes()[:-300])
    with pytest.raises(InputError, match="truncated file|corrupt"):
        ema.read_recording(ascii_cut)


def test_uff_unknown_unit_and_mismatched_lengths(tmp_path):
    path = tmp_path / "unit.uff"
    _pyuff_time_sets(path, np.ones((2, 40)), 100.0, 1, units=("g", "mm"))
    with pytest.raises(InputError, match="channel 'base' has unknown unit 'mm'"):
        ema.read_recording(path)
    a, b = tmp_path / "a.uff", tmp_path / "b.uff"
    for p, n, name in ((a, 40, "1Z"), (b, 41, "base")):
        ema.write_recording_uff(ema.make_recording(np.ones((1, n)), [name], 100.0), p)
    joined = tmp_path / "joined.uff"
    joined.write_bytes(a.read_bytes() + b.read_bytes())
    with pytest.raises(InputError, match=r"mismatched lengths \(1Z: 40, base: 41\)"):
        ema.read_recording(joined)


def test_frf_writers_roundtrip_and_pyuff(small_recording, tmp_path):
    ds = ema.estimate_frf(small_recording, band=(10, 200))
    ema.write_frf(ds, tmp_path / "frf.nc")
    back = ema.read_frf(tmp_path / "frf.nc")
    np.testing.assert_array_equal(back["frf"].values, ds["frf"].values)
    assert back.attrs["units"] == "g/g" and back["frf"].dtype == np.complex128
    for binary in (False, True):
        path = tmp_path / f"frf{int(binary)}.uff"
        ema.write_frf_uff(ds, path, binary=binary)
        sets = pyuff.UFF(str(path)).read_sets()
        assert [s["func_type"] for s in sets] == [5, 5]  # transmissibility
        rtol = 0 if binary else 1e-10  # ASCII keeps 12 significant digits
        for s, i in zip(sets, range(2)):
            np.testing.assert_allclose(s["data"], ds["frf"].values[:, i, 0], rtol=rtol)
            np.testing.assert_allclose(s["x"], ds["frequency"].values, rtol=1e-12)
        ours = ema.read_frf_uff(path)
        assert list(ours["response"].values) == ["1Z", "2Z"] and list(ours["reference"].values) == ["base"]
        assert ours.attrs["function"] == "transmissibility" and ours.attrs["units"] == "g/g"
        np.testing.assert_allclose(ours["frf"].values, ds["frf"].values, rtol=max(rtol, 1e-15))


def test_csv_roundtrip_and_header_convention(small_recording, tmp_path):
    path = tmp_path / "rec.csv"
    ema.write_recording_csv(small_recording, path)
    rec = ema.read_recording(path)
    _same_recording(rec, small_recording, rtol=1e-7)
    assert rec.attrs["excitation"] == "random" and rec.attrs["start_timestamp"] == "2024-05-02T10:00:00"
    plain = tmp_path / "plain.csv"
    plain.write_text("time,1Z,ref\n0,1,2\n0.5,3,4\n1.0,5,6\n")
    rec = ema.read_recording(plain)
    assert list(rec["unit"].values) == ["g", "g"] and rec.attrs["fs"] == 2.0
    assert ema.select_reference(rec) == ["ref"]


@pytest.mark.parametrize("body, message", [
    ("time [s],1Z [g]\n0,1\n0.1,2\n0.3,3\n0.4,4\n", "non-uniform time base"),
    ("time [s],1Z [g],base\n0,1,1\n0.1,nan,2\n0.2,3,3\n", r"channel\(s\) 1Z"),
    ("time [s],1Z [mm]\n0,1\n0.1,2\n", "unknown unit 'mm'"),
    ("time [s],1Z [g],base\n0,1,1\n0.1,2\n", "unreadable data"),
    ("t_ms,1Z\n0,1\n1,2\n", "first column must be the time"),
])
def test_csv_bad_input(tmp_path, body, message):
    path = tmp_path / "bad.csv"
    path.write_text(body)
    with pytest.raises(InputError, match=message):
        ema.read_recording(path)


def test_sep005_roundtrip(small_recording):
    channels = ema.to_sep005(small_recording)
    assert_sep005(channels)
    assert channels[0]["unit_str"] == "g" and channels[2]["group"] == "reference"
    rec = ema.from_sep005(channels)
    _same_recording(rec, small_recording)
    for key in ("x", "y", "node", "is_reference"):
        np.testing.assert_array_equal(rec[key].values, small_recording[key].values)
    with pytest.raises(InputError, match="different sampling rates"):
        ema.from_sep005([channels[0], {**channels[1], "fs": 1000.0}])
    with pytest.raises(InputError, match="not valid SEP005"):
        ema.from_sep005([{"name": "1Z", "data": [1.0, 2.0], "unit_str": "g"}])


def test_unknown_extension(tmp_path):
    path = tmp_path / "rec.mat"
    path.write_bytes(b"x")
    with pytest.raises(InputError, match="unknown recording format '.mat'"):
        ema.read_recording(path)
