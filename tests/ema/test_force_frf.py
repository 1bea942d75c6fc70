"""Force-referenced FRFs (accelerance, mobility, receptance) and unit conversions.

The test system is a force-excited 2-DOF chain (masses m1, m2; springs k1 to ground,
k2 between), discretised exactly for piecewise-linear input (first-order hold), so the
discrete transfer function is the exact FRF of what is simulated (the hold makes it
differ from the continuous accelerance -ω² (K - ω²M + iωC)⁻¹, used by the sine-dwell
tests, by O((ωT)²)).
"""

import numpy as np
import pytest
import scipy.signal as ss

from hcdamp import ema
from hcdamp.data.errors import InputError
from hcdamp.ema import units

FS = 2048.0
M = np.diag([0.8, 0.5])  # kg
K = np.array([[3.0e5 + 2.0e5, -2.0e5], [-2.0e5, 2.0e5]])  # N/m
C = 2e-4 * K + 1.0 * M  # proportional damping, N s/m


def _state_space():
    """Force on mass 1 -> absolute accelerations of both masses."""
    minv = np.linalg.inv(M)
    a = np.block([[np.zeros((2, 2)), np.eye(2)], [-minv @ K, -minv @ C]])
    b = np.vstack([np.zeros((2, 1)), minv[:, :1]])
    c = np.hstack([-minv @ K, -minv @ C])
    d = minv[:, :1]
    return a, b, c, d


def _discrete_frf(freqs):
    ad, bd, cd, dd, _ = ss.cont2discrete(_state_space(), 1 / FS, method="foh")
    out = []
    for row in range(2):
        b, a = ss.ss2tf(ad, bd, cd[row:row + 1], dd[row:row + 1])
        out.append(ss.freqz(b[0], a, worN=np.asarray(freqs), fs=FS)[1])
    return np.array(out).T  # (frequency, response)


def _continuous_accelerance(freqs):
    w = 2 * np.pi * np.asarray(freqs)
    h = np.array([np.linalg.solve(K - wk**2 * M + 1j * wk * C, [1.0, 0.0]) for wk in w])
    return -(w**2)[:, None] * h


def _simulate(force):
    ad, bd, cd, dd, _ = ss.cont2discrete(_state_space(), 1 / FS, method="foh")
    _, y, _ = ss.dlsim((ad, bd, cd, dd, 1 / FS), force)
    return y.T  # (2, n) m/s²


@pytest.fixture(scope="module")
def force_test(rng_seed):
    rng = np.random.default_rng(rng_seed(21))
    force = 10.0 * rng.standard_normal(int(100 * FS))  # N
    return force, _simulate(force)


def _rec(resp, force, resp_unit="m/s2", force_unit="N", names=("1Z", "2Z", "hammer")):
    return ema.make_recording(np.vstack([resp, force]), list(names), FS, unit=[resp_unit, resp_unit, force_unit],
                              is_reference=[False, False, True])


def test_modes_of_the_test_system():
    w = np.sqrt(np.sort(np.linalg.eigvals(np.linalg.solve(M, K)).real))
    zeta = (1.0 / w + 2e-4 * w) / 2  # C = 1 M + 2e-4 K
    assert np.all((w / (2 * np.pi) > 40) & (w / (2 * np.pi) < 200))  # both modes well inside 20-600 Hz
    assert np.all((zeta > 0.03) & (zeta < 0.1))  # half-power bandwidths 4-30 Hz, >> 0.25 Hz lines


@pytest.mark.parametrize("estimator", ["H1", "H2", "Hv"])
def test_accelerance_mobility_receptance_match_the_analytic_frf(force_test, estimator):
    """Noise-free random force: each estimator gives the exact FRF within leakage and random error."""
    force, resp = force_test
    band = (20.0, 600.0)
    ds = ema.estimate_frf(_rec(resp, force), estimator=estimator, band=band, resolution=0.25)
    f = ds["frequency"].values
    exact = _discrete_frf(f)
    w = 2 * np.pi * f
    coh = ds["coherence"].values
    # Hann resolution bias (B_e/B_r)²/3 < 0.2% at the peaks + 3x the random error of |H|
    random_error = np.sqrt(np.clip(1 - coh, 0, None) / (coh * ds.attrs["n_averages"]))
    tol = 0.005 + 3 * random_error
    for frf_type, factor, unit in (("accelerance", np.ones(f.size), "(m/s2)/N"), ("mobility", 1 / (1j * w), "(m/s)/N"),
                                   ("receptance", -1 / w**2, "m/N")):
        got = ema.estimate_frf(_rec(resp, force), estimator=estimator, band=band, frf_type=frf_type,
                               resolution=0.25)
        assert got.attrs["function"] == frf_type and got.attrs["units"] == unit
        want = exact * factor[:, None]
        err = np.abs(got["frf"].values[:, :, 0] / want - 1)
        assert np.all(err < tol), (frf_type, float(err.max()))
    assert ds.attrs["function"] == "accelerance" and ds.attrs["reference_units_original"] == "N"


def test_units_are_converted_with_their_si_factors(force_test):
    """The same test in g / lbf, mm/s² / N and in/s² / lbf gives the same SI accelerance."""
    force, resp = force_test
    n = int(20 * FS)
    force, resp = force[:n], resp[:, :n]
    ref = ema.estimate_frf(_rec(resp, force), band=(20, 600))
    for r_unit, f_unit, r_si, f_si in (("g", "lbf", units.G, units.LBF), ("mm/s²", "N", 1e-3, 1.0),
                                       ("in/s^2", "lbf", 0.0254, 4.4482216152605), ("m/s2", "kN", 1.0, 1e3)):
        rec = _rec(resp / r_si, force / f_si, resp_unit=r_unit, force_unit=f_unit)
        got = ema.estimate_frf(rec, band=(20, 600))
        np.testing.assert_allclose(got["frf"].values, ref["frf"].values, rtol=2e-5)
        assert list(got["unit_factor"].values) == pytest.approx([r_si, r_si, f_si], rel=1e-15)
        assert list(got["unit"].values) == ["m/s2", "m/s2", "N"]
        canonical = units.canonical_unit(r_unit)
        assert got.attrs["response_units_original"] == f"{canonical},{canonical}"
        assert got.attrs["reference_units_original"] == f_unit
        assert f"hammer: {f_unit} -> N x {f_si:.10g}" in got.attrs["unit_conversion"]
    assert units.LBF == pytest.approx(0.45359237 * units.G, rel=1e-15)  # definition of the pound-force


def test_noise_on_the_force_biases_h1_not_h2(force_test, rng_seed):
    """Force-gauge noise: H1 low by S_ff/(S_ff + S_nn), H2 unbiased, within the random error of n averages."""
    force, resp = force_test
    rng = np.random.default_rng(rng_seed(4))
    noise = 5.0 * rng.standard_normal(force.size)  # N; S_nn/S_ff = 0.25
    ds = ema.estimate_frf(_rec(resp, force + noise), band=(20, 600))
    f = ds["frequency"].values
    exact = _discrete_frf(f)
    h1 = ds["frf"].values[:, :, 0]
    h2 = ema.frf_from_spectra(ds, "H2")[0].values[:, :, 0]
    hv = ema.frf_from_spectra(ds, "Hv")[0].values[:, :, 0]
    n_d = ds.attrs["n_averages"] / 2  # 2/3 overlap: about half the averages are independent
    coh = ds["coherence"].values
    random_error = np.sqrt((1 - coh) / (2 * coh * n_d))
    bias = 1 / (1 + 0.25)
    assert np.median(np.abs(h1 / exact)) == pytest.approx(bias, rel=4 * np.median(random_error) / np.sqrt(f.size))
    assert np.all(np.abs(np.abs(h2 / exact) - 1) < 0.005 + 4 * random_error)
    # total least squares lies between the two (it weights both noises by the channels' scales)
    assert np.all((np.abs(hv) >= np.abs(h1) * (1 - 1e-9)) & (np.abs(hv) <= np.abs(h2) * (1 + 1e-9)))


def test_impossible_combinations_are_refused_before_computing(force_test):
    force, resp = force_test
    rec = _rec(resp[:, :4096], force[:4096])
    with pytest.raises(InputError, match="a transmissibility needs an acceleration reference but hammer "
                                         r"measures force \[N\]; with this reference use --frf-type "
                                         "accelerance, mobility, receptance"):
        ema.estimate_frf(rec, frf_type="transmissibility")
    base = ema.make_recording(np.ones((2, 4096)), ["1Z", "base"], FS)
    with pytest.raises(InputError, match="a mobility needs a force reference but base measures acceleration"):
        ema.estimate_frf(base, frf_type="mobility")
    with pytest.raises(InputError, match=r"response channel\(s\) hammer \[N\] are not accelerometers"):
        ema.estimate_frf(rec, reference="1Z")
    with pytest.raises(InputError, match="reference channels measure different quantities"):
        ema.estimate_frf(rec, reference=["1Z", "hammer"])
    with pytest.raises(InputError, match="unknown FRF type 'inertance2'"):
        ema.estimate_frf(rec, frf_type="inertance2")


def test_single_force_channel_is_the_default_reference():
    rec = ema.make_recording(np.ones((3, 64)), ["1Z", "2Z", "F1"], FS, unit=["g", "g", "lbf"])
    assert ema.select_reference(rec) == ["F1"]
    rec = ema.make_recording(np.ones((3, 64)), ["1Z", "F2", "F1"], FS, unit=["g", "N", "lbf"])
    with pytest.raises(InputError, match="no reference channel"):
        ema.select_reference(rec)


def test_cli_mobility_from_a_csv_in_g_and_lbf_to_uff(force_test, tmp_path, capsys):
    """hcdamp frf --frf-type mobility: CSV in g and lbf -> UFF 58 type 4, velocity over force, SI values."""
    import json

    import pyuff

    from hcdamp.validation.cli import main

    force, resp = force_test
    n = int(16 * FS)
    rec = _rec(resp[:, :n] / units.G, force[:n] / units.LBF, resp_unit="g", force_unit="lbf")
    csv = tmp_path / "hammer.csv"
    ema.write_recording_csv(rec, csv)
    out = tmp_path / "mob.uff"
    assert main(["frf", str(csv), "-o", str(out), "--frf-type", "mobility", "--band", "20", "600", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["references"] == ["hammer"] and summary["function"] == "mobility"
    assert summary["units"] == "(m/s)/N" and "hammer: lbf -> N x 4.448221615" in summary["unit_conversion"]
    sets = pyuff.UFF(str(out)).read_sets()
    assert [s["func_type"] for s in sets] == [4, 4, 6, 6]  # two mobilities, then their coherences
    assert sets[0]["ordinate_spec_data_type"] == 11 and sets[0]["ordinate_axis_units_lab"].strip() == "m/s"
    assert sets[0]["orddenom_spec_data_type"] == 13 and sets[0]["orddenom_axis_units_lab"].strip() == "N"
    si = ema.estimate_frf(_rec(resp[:, :n], force[:n]), band=(20, 600), frf_type="mobility")
    np.testing.assert_allclose(sets[0]["data"], si["frf"].values[:, 0, 0], rtol=1e-4)


def test_cli_refuses_transmissibility_of_a_force_reference_in_one_line(force_test, tmp_path, capsys):
    from hcdamp.validation.cli import main

    force, resp = force_test
    nc = tmp_path / "hammer.nc"
    ema.write_recording(_rec(resp[:, :8192], force[:8192]), nc)
    out = tmp_path / "t.nc"
    assert main(["frf", str(nc), "-o", str(out), "--frf-type", "transmissibility"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"hcdamp: error: {nc}: a transmissibility needs an acceleration reference")  # names it
    assert "\n" not in err
    assert not out.exists()


def test_netcdf_units_as_other_tools_spell_them(force_test, tmp_path):
    """A NetCDF recording whose unit coords read 'G', 'mm/s^2', 'LBF': converted by the same table."""
    import xarray as xr

    force, resp = force_test
    n = int(8 * FS)
    rec = _rec(resp[:, :n], force[:n])
    other = rec.copy()
    other["accel"] = rec["accel"] * xr.DataArray([1 / units.G, 1e3, 1 / units.LBF], dims="channel")
    other = other.assign_coords(unit=("channel", np.array(["G", "mm/s^2", "LBF"], dtype=object)))
    path = tmp_path / "other.nc"
    other.to_netcdf(path, engine="h5netcdf")
    lazy = ema.open_recording(path)
    got = ema.estimate_frf(lazy, band=(20, 600))
    lazy.close()
    ref = ema.estimate_frf(rec, band=(20, 600))
    np.testing.assert_allclose(got["frf"].values, ref["frf"].values, rtol=2e-5)
    assert list(got["unit_original"].values) == ["g", "mm/s2", "lbf"]
    g = ema.convert_units(ema.open_recording(path).isel(channel=[0, 1]), "g")
    np.testing.assert_allclose(g["accel"].values, rec["accel"].values[:2] / units.G, rtol=1e-6)
