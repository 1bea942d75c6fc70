"""``hcdamp sweep``: a small parameter study on a 2-worker LocalCluster, resumable, combined."""

import json

import numpy as np
import pytest
import xarray as xr

from hcdamp.dem.coupling import surrogate
from hcdamp.validation.cli import main

SCENE = """
[plate]
mesh = "10x10"
[[patch]]
centre_m = [0.0, 0.0]
fill = 0.75
[particles]
dt_s = {dt!r}
[excitation]
kind = "linear-sweep"
amplitude_g = 0.5
f0_hz = 120.0
f1_hz = 260.0
rate_hz_per_s = 10.0
"""


@pytest.fixture
def sweep_setup(tmp_path, monkeypatch, tiny_map):
    cache = tmp_path / "cache"
    monkeypatch.setenv("HCDAMP_CACHE", str(cache))  # inherited by the LocalCluster's worker processes
    surrogate.write_map(tiny_map, cache / "maps" / surrogate.map_filename(27))
    scene = tmp_path / "scene.toml"
    scene.write_text(SCENE.format(dt=1.0 / (12800 * 79)))
    return scene, tmp_path / "out"


def test_small_sweep_runs_resumes_and_combines(sweep_setup, capsys):
    scene, out = sweep_setup
    argv = ["sweep", str(scene), "--fill", "0", "0.75", "--patch=0,0", "--fidelity", "L1", "L1-2h", "-o", str(out),
            "--workers", "2", "--json"]
    assert main(argv) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["ran"] == 4 and doc["skipped"] == 0 and len(doc["cases"]) == 4
    ds = xr.open_dataset(out / "sweep.nc", engine="h5netcdf").load()
    m11 = int(np.flatnonzero(ds.label.values == "(1,1)")[0])
    zeta = {}
    for fid in ("L1", "L1-2h"):
        bare = ds.where((ds.fill_fraction == 0) & (ds.fidelity == fid), drop=True).isel(case=0)
        treated = ds.where((ds.fill_fraction == 0.75) & (ds.fidelity == fid), drop=True).isel(case=0)
        assert float(bare.damping_ratio_hb[m11]) == pytest.approx(0.0227, rel=1e-9)  # Table 3, linear plate
        assert float(treated.particle_mass_kg) == pytest.approx(2400 * 27 * 1180 * 4 / 3 * np.pi * 1e-9, rel=1e-9)
        assert float(treated.damping_ratio_hb[m11]) > float(bare.damping_ratio_hb[m11])
        zeta[fid] = float(treated.damping_ratio_hb[m11])
    assert zeta["L1-2h"] != zeta["L1"] and abs(zeta["L1-2h"] / zeta["L1"] - 1) < 0.2  # (1,1): small correction
    assert len(list(out.glob("L1_*.nc"))) == 2 and len(list(out.glob("L1-2h_*.nc"))) == 2
    for case in doc["cases"]:  # like for like, as `hcdamp simulate --json` (hcdamp.validation.likeforlike)
        for m in case["modes"]:
            assert set(m["damping_by_estimator"]) == {"half-power", "circle", "lscf", "linearised"}
            assert m["estimator"] == "half-power" and m["damping_ratio"] == m["damping_by_estimator"]["half-power"]
            assert m["damping_by_estimator"]["linearised"] == pytest.approx(m["damping_ratio_hb"], rel=1e-12)
            assert {"identification_spread", "peak_transmissibility", "zeta_peak_equivalent", "peak_sensor",
                    "band_hz"} <= set(m)
    bare11 = next(m for c in doc["cases"] if c["fill_fraction"] == 0 and c["fidelity"] == "L1"
                  for m in c["modes"] if m["label"] == "(1,1)")
    for est in ("half-power", "circle", "lscf"):  # a linear plate's FRF: every estimator gives its damping
        assert bare11["damping_by_estimator"][est] == pytest.approx(0.0227, rel=0.02), est
    assert bare11["zeta_peak_equivalent"][bare11["peak_sensor"]] == pytest.approx(0.0227, rel=1e-9)  # T = T_bare
    assert ds["damping_by_estimator"].dims == ("case", "mode", "estimator")
    assert main(argv) == 0  # resumed: every case file is complete
    doc = json.loads(capsys.readouterr().out)
    assert doc["ran"] == 0 and doc["skipped"] == 4
    # --estimator chooses what damping_ratio reports, as in `hcdamp simulate`; the case files hold every
    # estimator, so the choice resumes them
    assert main(argv + ["--estimator", "lscf"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["ran"] == 0 and doc["protocol"]["estimator"] == "lscf"
    for case in doc["cases"]:
        for m in case["modes"]:
            assert m["estimator"] == "lscf" and m["damping_ratio"] == m["damping_by_estimator"]["lscf"]
            assert (m["damping_ratio"] is None) == ("reason" in m)
    ds = xr.open_dataset(out / "sweep.nc", engine="h5netcdf").load()
    np.testing.assert_array_equal(ds["damping_ratio"].values, ds["damping_by_estimator"].sel(estimator="lscf").values)


@pytest.mark.parametrize("extra", [
    ["--fill", "1.2"],
    ["--fill", "0.5", "--patch=0.7,0"],
    ["--fill", "0.5", "--patch=abc"],
    ["--fill", "0.5", "--scheduler", "tcp://127.0.0.1:9"],
])
def test_sweep_bad_input(sweep_setup, extra, capsys):
    scene, out = sweep_setup
    status = main(["sweep", str(scene), "-o", str(out)] + extra)
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and len(err) == 1 and err[0].startswith("hcdamp: error:")
    assert not (out / "sweep.nc").exists()


def test_auto_case_runs_the_planned_level_and_records_why(tmp_path):
    """A case at fidelity 'auto' below lift-off (0.01 g) runs L0 and keeps the plan's reason."""
    import warnings

    from hcdamp.dem.coupling.scene import scene_from_dict
    from hcdamp.validation.sweep import run_case

    scene = scene_from_dict({"plate": {"mesh": "10x10"}, "patch": [{"centre_m": [0.0, 0.0], "fill": 0.75}],
                             "excitation": {"kind": "linear-sweep", "amplitude_g": 0.01, "f0_hz": 120.0,
                                            "f1_hz": 260.0, "duration_s": 1.0}})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # 10x10 to 520 Hz: not every Table 3 label is retained
        path = run_case(scene, "auto", tmp_path / "case.nc")
    ds = xr.load_dataset(path, engine="h5netcdf")
    assert ds.attrs["fidelity"] == "L0" and ds.attrs["planned_fidelity"] == "L0"
    assert "below lift-off" in ds.attrs["plan_reason"]


def test_l0_case_carries_the_like_for_like_damping(tmp_path):
    """An L0 case (linear: rigid added mass) through the one protocol: every estimator gives the modal damping."""
    import warnings

    from hcdamp.dem.coupling.scene import scene_from_dict
    from hcdamp.validation.sweep import combine_cases, run_case

    scene = scene_from_dict({"plate": {"mesh": "10x10"}, "patch": [{"centre_m": [0.0, 0.0], "fill": 0.75}],
                             "excitation": {"kind": "linear-sweep", "amplitude_g": 0.5, "f0_hz": 100.0,
                                            "f1_hz": 1100.0, "duration_s": 1.0}})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # 10x10 to 1100 Hz: not every Table 3 label is retained
        path = run_case(scene, "L0", tmp_path / "case.nc")
    ds = combine_cases([path]).isel(case=0)
    z = ds["damping_by_estimator"]
    lin = z.sel(estimator="linearised").values
    assert np.isfinite(lin).all()
    ident = z.sel(estimator=["half-power", "circle", "lscf"]).values
    assert np.isfinite(ident).all()  # the four excited modes lie in the 100-1100 Hz band
    np.testing.assert_allclose(ident, np.broadcast_to(lin[:, None], ident.shape), rtol=0.03)
    np.testing.assert_array_equal(ds["damping_ratio"].values, z.sel(estimator="half-power").values)
    assert (ds["identification_spread_relative"].values < 0.05).all()
    # the bare plate is solved once per process: another fill of the layout reuses it, and gives what a
    # fresh bare run gives
    from hcdamp.validation import sweep

    real = sweep.BARE_RUNS
    assert len(real) >= 1
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        n = len(real)
        second = combine_cases([run_case(scene.with_fill(0.5), "L0", tmp_path / "half.nc")]).isel(case=0)
        assert len(real) == n  # no new bare run
        real.clear()
        fresh = combine_cases([run_case(scene.with_fill(0.5), "L0", tmp_path / "fresh.nc")]).isel(case=0)
    assert len(real) == 1
    np.testing.assert_array_equal(second["zeta_peak_equivalent"].values, fresh["zeta_peak_equivalent"].values)
