"""The data contracts of hcdamp.data.datasets: constructors, complete validators, round trips.

Each validator must reject each kind of malformed dataset with ONE line that names the
source and the cause; each constructor's output must pass its own validator; a round trip
through the file formats keeps the schema version and the attrs.
"""

import numpy as np
import pytest
import xarray as xr

from hcdamp.data.datasets import check_frf, check_modes, check_recording, make_frf, make_modes, make_recording
from hcdamp.data.datasets import frf as frf_contract
from hcdamp.data.datasets import recording as rec_contract
from hcdamp.data.errors import InputError

SOURCE = "bench/run7.nc"


def _recording(**kw):
    t = np.arange(512) / 256.0
    data = np.vstack([np.sin(2 * np.pi * 10 * t), 0.5 * np.sin(2 * np.pi * 10 * t)])
    return make_recording(data, ["1Z", "base"], 256.0, is_reference=[False, True], x=[0.1, np.nan],
                          y=[0.2, np.nan], node=[1, 100], **kw)


def _frf(**kw):
    f = np.arange(1.0, 101.0)
    h = (1 + 0.1j * f)[:, None, None] * np.ones((1, 2, 1))
    args = dict(function="transmissibility", units="g/g", estimator="exact", coherence=np.ones((f.size, 2)),
                response_coords={"x": ([0.1, 0.2], {"units": "m"}), "direction": ["+Z", "+Z"]})
    args.update(kw)
    return make_frf(h, f, ["1Z", "2Z"], ["base"], **args)


def _welch(**kw):
    args = dict(estimator="H1", fs=256.0, window="hann", nperseg=512, noverlap=341, overlap=341 / 512,
                n_averages=12)
    args.update(kw)
    return _frf(**args)


def _one_line(excinfo):
    text = str(excinfo.value)
    assert "\n" not in text, text
    assert text.startswith(f"{SOURCE}: "), text
    return text


# --- recording -------------------------------------------------------------------------------

def test_make_recording_passes_its_validator_and_sets_every_required_attr():
    rec = _recording(attrs={"source": "test"})
    assert check_recording(rec, SOURCE) == rec_contract.SCHEMA_VERSION == rec.attrs["schema_version"]
    for key in rec_contract.REQUIRED_ATTRS:
        assert key in rec.attrs
    assert rec["accel"].dtype == np.float32 and rec.attrs["source"] == "test"
    assert rec["time"].values[-1] == pytest.approx(511 / 256.0)


def _drop_coord(name):
    def change(ds):
        return ds.drop_vars(name)
    return change


def _set_attr(key, value):
    def change(ds):
        ds = ds.copy()
        ds.attrs[key] = value
        return ds
    return change


def _del_attr(key):
    def change(ds):
        ds = ds.copy()
        del ds.attrs[key]
        return ds
    return change


RECORDING_DEFECTS = {
    "schema": (_set_attr("schema", "frf"), "not a recording"),
    "newer version": (_set_attr("schema_version", 7), "newer than this hcdamp reads"),
    "version not int": (_set_attr("schema_version", "1"), "schema_version must be a non-negative integer"),
    "no accel": (lambda ds: ds.drop_vars("accel"), "missing variable accel"),
    "accel transposed": (lambda ds: ds.transpose("time", "channel"), "accel has dims (time, channel)"),
    "accel complex": (lambda ds: ds.assign(accel=ds["accel"] * (1 + 1j)), "accel must be real floating-point"),
    "accel int": (lambda ds: ds.assign(accel=ds["accel"].astype(np.int32)), "accel must be real floating-point"),
    "duplicate channel": (lambda ds: ds.assign_coords(channel=["1Z", "1Z"]), "duplicate channel names 1Z"),
    "empty channel": (lambda ds: ds.assign_coords(channel=["1Z", " "]), "empty name"),
    "no unit": (_drop_coord("unit"), "missing coordinate unit(channel)"),
    "bad unit": (lambda ds: ds.assign_coords(unit=("channel", ["g", "furlong"])), "furlong"),
    "velocity unit": (lambda ds: ds.assign_coords(unit=("channel", ["g", "m/s"])), "m/s"),
    "no is_reference": (_drop_coord("is_reference"), "missing coordinate is_reference(channel)"),
    "is_reference int": (lambda ds: ds.assign_coords(is_reference=("channel", [0, 1])),
                         "coordinate is_reference must be boolean"),
    "node float": (lambda ds: ds.assign_coords(node=("channel", [1.0, 2.0])), "coordinate node must be integer"),
    "x text": (lambda ds: ds.assign_coords(x=("channel", ["a", "b"])), "coordinate x must be real"),
    "x units": (lambda ds: ds.assign_coords(x=("channel", [0.1, 0.2], {"units": "mm"})), "x has units 'mm'"),
    "no fs": (_del_attr("fs"), "missing attribute fs"),
    "fs nan": (_set_attr("fs", np.nan), "fs must be finite"),
    "fs negative": (_set_attr("fs", -256.0), "fs must be positive"),
    "fs text": (_set_attr("fs", "256"), "fs must be a number"),
    "fs disagrees with time": (_set_attr("fs", 512.0), "time coordinate steps"),
    "time decreasing": (lambda ds: ds.assign_coords(time=ds["time"].values[::-1]), "time is not strictly increasing"),
    "one sample": (lambda ds: ds.isel(time=[0]), "at least two samples"),
    "excitation not text": (_set_attr("excitation", 3.0), "excitation must be text"),
    "no start_timestamp": (_del_attr("start_timestamp"), "missing attribute start_timestamp"),
    "half dwell schedule": (_set_attr("dwell_frequencies_hz", np.array([10.0])), "dwell schedule needs all of"),
}


@pytest.mark.parametrize("defect", sorted(RECORDING_DEFECTS))
def test_check_recording_rejects_each_defect_with_one_line(defect):
    change, cause = RECORDING_DEFECTS[defect]
    with pytest.raises(InputError) as excinfo:
        check_recording(change(_recording()), SOURCE)
    assert cause in _one_line(excinfo)


def test_check_recording_reads_no_samples(tmp_path):
    """Metadata only: a lazily opened file stays lazy (the FRF estimator checks samples block by block)."""
    from hcdamp.ema.netcdf import open_recording, write_recording

    path = tmp_path / "rec.nc"
    write_recording(_recording(), path)
    with open_recording(path) as rec:
        check_recording(rec, str(path))
        assert not rec["accel"].variable._in_memory


def test_recording_version_0_accepted_where_the_layout_is_unambiguous():
    rec = _recording().drop_vars(["x", "y", "node", "sensitivity", "direction", "is_reference"])
    del rec.attrs["schema_version"], rec.attrs["excitation"], rec.attrs["start_timestamp"]
    assert check_recording(rec, SOURCE) == 0
    with pytest.raises(InputError, match="missing coordinate is_reference"):  # version 1 must be complete
        check_recording(rec.assign_attrs(schema_version=1), SOURCE)


def test_make_recording_refuses_extra_attrs_that_shadow_required_ones():
    with pytest.raises(InputError, match="extra attrs may not set fs"):
        _recording(attrs={"fs": 10.0})


@pytest.mark.parametrize("suffix", ["nc", "uff", "csv"])
def test_recording_round_trip_keeps_schema_version_and_attrs(tmp_path, suffix):
    from hcdamp.ema.csvio import write_recording_csv
    from hcdamp.ema.io import read_recording
    from hcdamp.ema.netcdf import write_recording
    from hcdamp.ema.uff import write_recording_uff

    rec = _recording(excitation="sine 10 Hz, 1 g", start_timestamp="2026-12-20T10:00:00")
    path = tmp_path / f"rec.{suffix}"
    {"nc": write_recording, "uff": write_recording_uff, "csv": write_recording_csv}[suffix](rec, path)
    back = read_recording(path)
    assert check_recording(back, str(path)) == rec_contract.SCHEMA_VERSION
    for key in rec_contract.REQUIRED_ATTRS:
        if key == "fs":
            assert back.attrs["fs"] == pytest.approx(rec.attrs["fs"], rel=1e-6)
        else:
            assert back.attrs[key] == rec.attrs[key], key
    np.testing.assert_allclose(back["accel"].values, rec["accel"].values, rtol=1e-6, atol=1e-7)


# --- FRF -------------------------------------------------------------------------------------

def test_make_frf_of_an_exact_frf_marks_sampling_as_not_applicable():
    ds = _frf()
    assert check_frf(ds, SOURCE) == frf_contract.SCHEMA_VERSION
    assert ds.attrs["estimator"] == "exact" and ds.attrs["window"] == "none"
    assert "fs" not in ds.attrs and "nperseg" not in ds.attrs  # not applicable: absent, never NaN
    assert ds.attrs["n_averages"] == 0 and ds.attrs["resolution"] == pytest.approx(1.0)
    assert ds["frf"].dtype == np.complex128 and ds["frf"].attrs["units"] == "g/g"


def test_make_frf_refuses_a_sampled_estimator_without_its_sampling():
    with pytest.raises(InputError, match="missing attribute fs"):
        _frf(estimator="H1", window="hann", nperseg=512, n_averages=4, source=SOURCE)
    with pytest.raises(InputError, match="nperseg"):
        _frf(estimator="H1", window="hann", fs=256.0, n_averages=4, source=SOURCE)
    with pytest.raises(InputError, match="missing attribute fs"):
        _frf(estimator="sine-dwell", source=SOURCE)
    assert check_frf(_welch()) == 1


def test_make_frf_refuses_real_frf_and_shapes_that_disagree():
    f = np.arange(1.0, 11.0)
    with pytest.raises(InputError, match="frf must be complex"):
        make_frf(np.ones((10, 1, 1)), f, ["1Z"], ["base"], function="transmissibility", units="g/g",
                 estimator="exact", source=SOURCE)
    with pytest.raises(InputError, match=r"expected \(frequency, response, reference\)"):
        make_frf(np.ones((10, 2, 1)) + 0j, f, ["1Z"], ["base"], function="transmissibility", units="g/g",
                 estimator="exact", source=SOURCE)


FRF_DEFECTS = {
    "schema": (_set_attr("schema", "recording"), "not an FRF dataset"),
    "no frf": (lambda ds: ds.drop_vars("frf"), "needs a variable frf(frequency, response, reference)"),
    "frf transposed": (lambda ds: ds.transpose("response", "frequency", "reference"), "needs a variable frf"),
    "frf real": (lambda ds: ds.assign(frf=np.abs(ds["frf"])), "frf must be complex"),
    "coherence complex": (lambda ds: ds.assign(coherence=ds["coherence"] + 0j), "coherence must be real"),
    "coherence dims": (lambda ds: ds.assign(coherence=ds["coherence"].T), "coherence has dims"),
    "frequency decreasing": (lambda ds: ds.assign_coords(frequency=ds["frequency"].values[::-1]),
                             "frequency is not strictly increasing"),
    "frequency nan": (lambda ds: ds.assign_coords(frequency=np.r_[np.nan, ds["frequency"].values[1:]]),
                      "frequency has NaN"),
    "frequency negative": (lambda ds: ds.assign_coords(frequency=ds["frequency"].values - 5.0),
                           "frequency must be non-negative"),
    "frequency in rad/s": (lambda ds: ds.assign_coords(frequency=("frequency", ds["frequency"].values,
                                                                  {"units": "rad/s"})), "frequency has units"),
    "duplicate response": (lambda ds: ds.assign_coords(response=["1Z", "1Z"]), "duplicate response names"),
    "unknown function": (_set_attr("function", "compliance"), "function = 'compliance' is not one of"),
    "no function": (_del_attr("function"), "missing attribute function"),
    "no units": (_del_attr("units"), "missing attribute units"),
    "units disagree": (_set_attr("units", "(m/s2)/N"), "frf has units 'g/g' but the dataset says"),
    "no estimator": (_del_attr("estimator"), "missing attribute estimator"),
    "n_averages float": (_set_attr("n_averages", 2.5), "n_averages must be an integer"),
    "n_averages missing": (_del_attr("n_averages"), "missing attribute n_averages"),
    "overlap 1": (_set_attr("overlap", 1.0), "overlap must be < 1"),
    "fs nan": (_set_attr("fs", np.nan), "fs must be finite"),
    "resolution negative": (_set_attr("resolution", -1.0), "resolution must be >= 0"),
    "node float": (lambda ds: ds.assign_coords(node=("response", [1.5, 2.5])), "coordinate node must be integer"),
}


@pytest.mark.parametrize("defect", sorted(FRF_DEFECTS))
def test_check_frf_rejects_each_defect_with_one_line(defect):
    change, cause = FRF_DEFECTS[defect]
    with pytest.raises(InputError) as excinfo:
        check_frf(change(_frf()), SOURCE)
    assert cause in _one_line(excinfo)


WELCH_DEFECTS = {
    "no fs": (_del_attr("fs"), "missing attribute fs"),
    "no nperseg": (_del_attr("nperseg"), "missing attribute nperseg"),
    "nperseg 0": (_set_attr("nperseg", 0), "needs attribute nperseg > 0"),
    "no averages": (_set_attr("n_averages", 0), "needs attribute n_averages > 0"),
    "window none": (_set_attr("window", "none"), "needs its window"),
    "no window": (_del_attr("window"), "missing attribute window"),
}


@pytest.mark.parametrize("defect", sorted(WELCH_DEFECTS))
def test_check_frf_requires_the_sampling_of_a_welch_estimate(defect):
    change, cause = WELCH_DEFECTS[defect]
    with pytest.raises(InputError) as excinfo:
        check_frf(change(_welch()), SOURCE)
    assert cause in _one_line(excinfo)


def test_estimated_frfs_pass_the_contract():
    """Every EMA-side FRF producer builds through make_frf: Welch (H1/H2/Hv) and sine dwell."""
    from hcdamp.ema import dwell
    from hcdamp.ema.frf import estimate_frf

    rec = _recording()
    for estimator in ("H1", "H2", "Hv"):
        ds = estimate_frf(rec, resolution=2.0, estimator=estimator)
        assert check_frf(ds) == 1 and ds.attrs["fs"] == 256.0 and ds.attrs["nperseg"] == 128
        np.testing.assert_allclose(np.abs(ds["frf"].sel(frequency=10.0).values), 2.0, rtol=1e-6)
    fs, f = 2048.0, np.array([40.0, 80.0])
    t = np.arange(int(2 * fs)) / fs
    x = np.where(t < 1, np.sin(2 * np.pi * f[0] * t), np.sin(2 * np.pi * f[1] * t))
    drec = make_recording(np.vstack([3 * x, x]), ["1Z", "base"], fs,
                          attrs=dwell.schedule_attrs(dwell.schedule(f, [0.0, 1.0], [1.0, 1.0])))
    ds = estimate_frf(drec)
    assert check_frf(ds) == 1 and ds.attrs["estimator"] == "sine-dwell" and ds.attrs["window"] == "none"
    np.testing.assert_allclose(np.abs(ds["frf"].values[:, 0, 0]), 3.0, rtol=1e-6)


@pytest.mark.parametrize("suffix", ["nc", "uff"])
def test_frf_round_trip_keeps_schema_version_and_attrs(tmp_path, suffix):
    from hcdamp.ema.netcdf import read_frf, write_frf
    from hcdamp.ema.uff import read_frf_uff, write_frf_uff

    ds = _welch()
    path = tmp_path / f"frf.{suffix}"
    (write_frf if suffix == "nc" else write_frf_uff)(ds, path)
    back = (read_frf if suffix == "nc" else read_frf_uff)(path)
    assert check_frf(back, str(path)) == frf_contract.SCHEMA_VERSION
    keys = ("function", "units", "estimator", "window", "nperseg", "n_averages", "fs", "overlap")
    assert {k: back.attrs[k] for k in keys} == pytest.approx({k: ds.attrs[k] for k in keys})
    np.testing.assert_allclose(back["frf"].values, ds["frf"].values, rtol=1e-10)


def test_uff_written_by_an_older_hcdamp_with_fs_nan_reads_as_no_sampling(tmp_path):
    """The old L0 FRF carried fs = NaN; its UFF settings line must not bring the NaN back."""
    from hcdamp.ema.uff import read_frf_uff, write_frf_uff

    ds = _frf(estimator="model")
    ds.attrs["fs"] = np.nan  # as the old hand-built L0 dataset had it (bypassing the contract)
    path = tmp_path / "old.uff"
    write_frf_uff(ds, path)
    back = read_frf_uff(path)
    assert back.attrs["estimator"] == "model" and "fs" not in back.attrs
    check_frf(back)


def test_frf_files_of_older_simulators_are_read_with_only_unambiguous_repairs(tmp_path):
    """An L0 file of an older hcdamp (fs NaN, no function) and an L1 file (no n_averages) still read."""
    from hcdamp.data.atomic import write_netcdf
    from hcdamp.ema.netcdf import read_frf

    f = np.arange(1.0, 11.0)
    h = np.ones((10, 1, 1)) + 0j
    old_l0 = {"schema": "frf", "schema_version": 1, "estimator": "model", "window": "none", "nperseg": 0,
              "overlap": 0.0, "n_averages": 0, "fs": np.nan, "units": "g/g"}
    old_l1 = {"schema": "frf", "schema_version": 1, "estimator": "harmonic-balance", "window": "none",
              "function": "transmissibility", "units": "g/g"}
    for name, attrs in (("l0", old_l0), ("l1", old_l1)):
        ds = xr.Dataset({"frf": (("frequency", "response", "reference"), h)},
                        coords={"frequency": f, "response": ["1Z"], "reference": ["base"]}, attrs=attrs)
        with pytest.raises(InputError):
            check_frf(ds)  # as written: not the contract
        write_netcdf(ds, tmp_path / f"{name}.nc")
        back = read_frf(tmp_path / f"{name}.nc")
        assert "fs" not in back.attrs and back.attrs["function"] == "transmissibility"
        assert back.attrs["n_averages"] == 0 and back.attrs["window"] == "none"
    # a Welch estimate missing its sampling is NOT repaired: that would invent a number
    bad = xr.Dataset({"frf": (("frequency", "response", "reference"), h)},
                     coords={"frequency": f, "response": ["1Z"], "reference": ["base"]},
                     attrs={**old_l0, "estimator": "H1"})
    write_netcdf(bad, tmp_path / "h1.nc")
    with pytest.raises(InputError, match="h1.nc: attribute fs must be finite"):
        read_frf(tmp_path / "h1.nc")


# --- modes -----------------------------------------------------------------------------------

def _modes(**kw):
    args = dict(frequency_ci=[[99.0, 101.0], [np.nan, np.nan]], damping_ratio_ci=[[0.009, 0.011], [np.nan, np.nan]],
                shape=np.array([[1.0, 0.5, -0.2], [0.3, -1.0, 0.8]]) + 0.1j,
                dofs={"channel": ["1Z", "2Z", "3Z"], "x": [0.0, 0.1, 0.2], "y": [0.0, 0.0, 0.0]},
                warning=["", "failed: no -3 dB points"], method="half-power", reason=["", "no -3 dB points"],
                band=[50.0, 300.0])
    args.update(kw)
    return make_modes([100.0, 230.0], [0.01, np.nan], **args)


def test_make_modes_passes_its_validator():
    ds = _modes()
    assert check_modes(ds, SOURCE) == 1 and ds.attrs["schema_version"] == 1 and ds.attrs["method"] == "half-power"
    assert ds["shape"].dtype == np.complex128 and ds["frequency"].attrs["units"] == "Hz"


MODES_DEFECTS = {
    "schema": (_set_attr("schema", "frf"), "not a modes dataset"),
    "no frequency": (lambda ds: ds.drop_vars("frequency"), "missing variable frequency(mode)"),
    "frequency nan": (lambda ds: ds.assign(frequency=("mode", [100.0, np.nan], {"units": "Hz"})),
                      "mode 2 has frequency nan Hz"),
    "frequency in rad/s": (lambda ds: ds.assign(frequency=("mode", [100.0, 230.0], {"units": "rad/s"})),
                           "frequency has units 'rad/s'"),
    "silent nan damping": (lambda ds: ds.assign(reason=("mode", ["", ""])),
                           "mode 2 has damping ratio nan without a reason"),
    "no reason": (lambda ds: ds.drop_vars("reason"), "missing variable reason(mode)"),
    "real shape": (lambda ds: ds.assign(shape=np.abs(ds["shape"])), "shape must be complex"),
    "shape transposed": (lambda ds: ds.assign(shape=ds["shape"].T), "shape has dims (dof, mode)"),
    "duplicate channel": (lambda ds: ds.assign_coords(channel=("dof", ["1Z", "1Z", "3Z"])), "duplicate channel"),
    "no method": (_del_attr("method"), "missing attribute method"),
    "ci over three bounds": (lambda ds: ds.isel(bound=[0, 1, 1]), "bound must have 2 entries"),
}


@pytest.mark.parametrize("defect", sorted(MODES_DEFECTS))
def test_check_modes_rejects_each_defect_with_one_line(defect):
    change, cause = MODES_DEFECTS[defect]
    with pytest.raises(InputError) as excinfo:
        check_modes(change(_modes()), SOURCE)
    assert cause in _one_line(excinfo)


@pytest.mark.parametrize("suffix", ["nc", "uff"])
def test_modes_round_trip_keeps_schema_version_frequency_and_failed_damping(tmp_path, suffix):
    from hcdamp.ema import modes as emodes

    ds = _modes()
    path = tmp_path / f"modes.{suffix}"
    emodes.write(ds, path)
    back = emodes.read(path)
    assert check_modes(back, str(path)) == 1
    np.testing.assert_allclose(back["frequency"].values, ds["frequency"].values, rtol=2e-5)
    assert back["damping_ratio"].values[0] == pytest.approx(0.01, rel=1e-3) and np.isnan(back["damping_ratio"][1])
    assert str(back["reason"].values[1]) == "no -3 dB points"
    if suffix == "nc":
        assert {k: back.attrs[k] for k in ("method", "schema", "schema_version")} == \
            {"method": "half-power", "schema": "modes", "schema_version": 1}
        np.testing.assert_array_equal(back.attrs["band"], [50.0, 300.0])


def test_modes_files_of_older_hcdamp_without_reason_are_read(tmp_path):
    from hcdamp.data.atomic import write_netcdf
    from hcdamp.ema import modes as emodes

    old = _modes().drop_vars("reason")
    old["warning"] = old["warning"].astype(str)
    write_netcdf(old, tmp_path / "old.nc")
    back = emodes.read(tmp_path / "old.nc")
    assert str(back["reason"].values[0]) == "" and "failed: no -3 dB points" in str(back["reason"].values[1])
