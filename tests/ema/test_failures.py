"""Where each method breaks, it must say so: a warning or an InputError, never a silent wrong number.

A result is *honest* for a true mode when the reported mode nearest to it either carries a
warning or meets the method's accuracy target (a mode merged into a neighbour must leave
that neighbour warned).
"""

import numpy as np
import pytest
import xarray as xr

from hcdamp.data.errors import InputError
from hcdamp.ema import modal, synth
from hcdamp.ema.frf import estimate_frf

from .conftest import BAND, TRUE_F, TRUE_Z, nearest

METHODS = ("lscf", "half-power", "circle")
TOL = {"lscf": 0.01, "circle": 0.02, "half-power": 0.03}


def _check_honest(md, method, true_f, true_z, must_warn=()):
    k = nearest(md["frequency"].values, true_f)
    for j, (i, f0, z0) in enumerate(zip(k, true_f, true_z)):
        f, z, w = md["frequency"].values[i], md["damping_ratio"].values[i], str(md["warning"].values[i])
        if abs(f / f0 - 1) > 0.005:
            assert w, f"{method}: mode {f0} Hz silently missing (nearest {f:.1f} Hz has no warning)"
            continue
        if j in must_warn:
            assert w, f"{method}: {f0} Hz should warn"
        if not w:
            assert abs(z / z0 - 1) < TOL[method], f"{method}: silent wrong damping at {f0} Hz: {z} vs {z0}"
            assert abs(f / f0 - 1) < 5e-4, f"{method}: silent wrong frequency at {f0} Hz"


def _modified(**changes):
    m = synth.default_modes(weak=False).copy(deep=True)
    for var, (index, value) in changes.items():
        m[var].values[index] = value
    return m


@pytest.fixture(scope="module")
def high_damping(rng_seed):
    m = _modified(damping_ratio=(1, 0.06))  # 541 Hz mode: half-power bands of 541 and 601 Hz overlap
    rec = synth.simulate_sweep(m, duration=60.0, noise=0.01, seed=rng_seed(2))
    return m, estimate_frf(rec, band=BAND)


@pytest.fixture(scope="module")
def close_modes(rng_seed):
    m = _modified(frequency=(2, 553.0))  # 11.6 Hz from 541.4 Hz, bandwidths 7.7 + 8.7 Hz
    rec = synth.simulate_sweep(m, duration=60.0, noise=0.01, seed=rng_seed(3))
    return m, estimate_frf(rec, band=BAND)


@pytest.mark.parametrize("method", METHODS)
def test_resolution_too_coarse(sweep, method):
    frf = estimate_frf(sweep, resolution=4.0, band=BAND)  # Δf = 4 Hz > ζf/2 for 162.7 and 541.4 Hz
    md = modal.identify(frf, method)
    _check_honest(md, method, TRUE_F, TRUE_Z, must_warn=(0, 1))


@pytest.mark.parametrize("method", METHODS)
def test_damping_too_high(high_damping, method):
    m, frf = high_damping
    md = modal.identify(frf, method)
    warn = (1, 2) if method != "lscf" else ()  # MDOF LSCF resolves the overlap; it must then be right
    _check_honest(md, method, m["frequency"].values, m["damping_ratio"].values, must_warn=warn)


@pytest.mark.parametrize("method", METHODS)
def test_modes_closer_than_bandwidth(close_modes, method):
    m, frf = close_modes
    try:
        md = modal.identify(frf, method)
    except InputError:
        return
    _check_honest(md, method, m["frequency"].values[[1, 2]], m["damping_ratio"].values[[1, 2]], must_warn=(0, 1))


@pytest.fixture(scope="module")
def noisy(sweep, rng_seed):
    rec = sweep.copy(deep=True)
    x = rec["accel"].values.astype(float)
    rng = np.random.default_rng(rng_seed(5))
    rms = np.sqrt(np.mean(x**2, axis=1, keepdims=True))
    rec["accel"].values[:] = x + 0.0995 * rms * rng.standard_normal(x.shape)  # 1% -> 10% noise
    return estimate_frf(rec, band=BAND)


@pytest.mark.parametrize("method", METHODS)
def test_ten_percent_noise(noisy, method):
    md = modal.identify(noisy, method)
    _check_honest(md, method, TRUE_F, TRUE_Z)


@pytest.fixture(scope="module")
def clipped(sweep):
    rec = sweep.copy(deep=True)
    x = rec["accel"].sel(channel="1Z").values
    rec["accel"].loc[dict(channel="1Z")] = np.clip(x, -0.4 * np.abs(x).max(), 0.4 * np.abs(x).max())
    return estimate_frf(rec, band=BAND)


@pytest.mark.parametrize("method", METHODS)
def test_clipped_channel(clipped, method):
    md = modal.identify(clipped, method)
    _check_honest(md, method, TRUE_F, TRUE_Z, must_warn=(0,))
    assert "1Z" in str(md["warning"].values[nearest(md["frequency"].values, [162.7])[0]])


def test_bad_input(frf):
    with pytest.raises(InputError):
        modal.identify(frf, "ibrahim")
    with pytest.raises(InputError):
        modal.identify(frf, "lscf", band=(50, 900))  # below the FRF's first line
    with pytest.raises(InputError):
        modal.identify(frf, "lscf", band=(500, 505))  # too few lines
    with pytest.raises(InputError):
        modal.identify(frf.drop_vars("frf"), "lscf")
    bad = frf.copy(deep=True)
    bad["frf"].values[100, 3, 0] = np.nan
    with pytest.raises(InputError, match="4Z"):
        modal.identify(bad, "half-power")
    flat = frf.copy(deep=True)
    flat["frf"].values[:] = 1.0
    with pytest.raises(InputError):
        modal.identify(flat, "half-power")  # no resonance


def _two_modes(separation, zeta=0.01, fn=200.0):
    """One sensor, two equal modes `separation` ζf apart, swept slowly (as validation.studies.ema_maps)."""
    f = [fn, fn + separation * zeta * fn]
    return xr.Dataset(
        {"frequency": ("mode", f), "damping_ratio": ("mode", [zeta, zeta]),
         "modal_constant": (("mode", "channel"), [[1.0], [1.0]])},
        coords={"mode": [1, 2], "label": ("mode", ["(1,1)", "(2,1)"]), "channel": ["1Z"], "x": ("channel", [0.0]),
                "y": ("channel", [0.0]), "direction": ("channel", ["+Z"])})


@pytest.fixture(scope="module", params=[1.5, 2.0, 6.0])
def separated(request, rng_seed):
    """Δf = ζf/8 = 0.25 Hz, 0.5% noise, 100-300 Hz sweep over 32 s (as the map)."""
    rec = synth.simulate_sweep(_two_modes(request.param), fs=1024.0, duration=32.0, f0=100.0, f1=300.0,
                               noise=0.005, seed=rng_seed(0))
    return request.param, estimate_frf(rec, resolution=0.25)


@pytest.mark.parametrize("method", ["half-power", "circle"])
def test_merged_peak_is_named(separated, method):
    """At 1.5 and 2 ζf the -3 dB methods see one peak (damping off by > 50%): the merged-peak warning names
    it; 6 ζf apart both modes are right and nothing warns (ema_maps.separation_map: fires at 1-2 ζf, not at
    2.5 ζf and beyond)."""
    sep, frf = separated
    md = modal.identify(frf, method, (140.0, 260.0))
    merged = [w for w in md["warning"].values if "merged peak: LSCF finds 2 modes" in str(w)]
    if sep <= 2.0:
        assert merged, md["warning"].values
    else:
        assert md.sizes["mode"] == 2 and not any(str(w) for w in md["warning"].values), md["warning"].values
        np.testing.assert_allclose(md["damping_ratio"].values, 0.01, rtol=0.01)
