"""The 95% intervals are honest: empirical coverage over noise realisations, and what they contain.

Coverage = the fraction of intervals (4 paper modes x f and ζ x realisations) that hold the true value.
The FRF noise of a swept base excitation is ~85% correlated between channels near the resonances (the
reference channel's noise enters every H1 alike) and over ~2 neighbouring lines: the default-run test
builds exactly that structure on the analytic transmissibility; the slow one runs the whole chain
(exact sweep at 10% noise, Welch H1).  Tolerance: ≥ 85% covered, 2.6-3 binomial standard deviations under
the ~94% measured (30 realisations) for 48 intervals (BENCHMARKS.md, "Session 2: honest intervals", has the 30-realisation tables).
"""

import numpy as np
import pytest
import xarray as xr

from hcdamp.data.errors import InputError
from hcdamp.ema import modal, synth
from hcdamp.ema.frf import estimate_frf

from .conftest import BAND, TRUE_F, TRUE_Z, nearest

METHODS = ("lscf", "half-power", "circle")
#: Least acceptable empirical coverage of the nominal 95% intervals.
MIN_COVERAGE = 0.85


def _covered(md):
    k = nearest(md["frequency"].values, TRUE_F)
    f_lo, f_hi = md["frequency_ci"].values[k].T
    z_lo, z_hi = md["damping_ratio_ci"].values[k].T
    return np.concatenate([(f_lo <= TRUE_F) & (TRUE_F <= f_hi), (z_lo <= TRUE_Z) & (TRUE_Z <= z_hi)])


#: Line filter giving the measured line-to-line correlation of the sweep's H1 noise (lag 1: 0.36, lag 2: 0.04).
LINE_KERNEL = (0.2, 1.0, 0.2)


def _correlated_noise(rng, shape):
    """Complex Gaussian noise with the line correlation of :data:`LINE_KERNEL` (unit RMS)."""
    e = rng.standard_normal(shape) + 1j * rng.standard_normal(shape)
    e = np.apply_along_axis(np.convolve, 0, e, LINE_KERNEL, mode="same")
    return e / np.sqrt(np.mean(np.abs(e) ** 2))


@pytest.fixture(scope="module")
def analytic_realisations(rng_seed):
    """6 analytic FRFs with 0.35% common (all channels) + 0.2% per-channel relative noise."""
    f = np.arange(BAND[0], BAND[1] + 1e-9, 0.5)
    clean = synth.transmissibility(synth.default_modes(), f)
    rng = np.random.default_rng(rng_seed(7))
    out = []
    for _ in range(6):
        h = clean.values[:, :, 0]
        noisy = h * (1 + 0.0035 * _correlated_noise(rng, (f.size, 1)) + 0.002 * _correlated_noise(rng, h.shape))
        out.append(xr.Dataset({"frf": clean.copy(data=noisy[:, :, None])}, attrs={"window": "none", "units": "g/g"}))
    return out


@pytest.mark.parametrize("method", METHODS)
def test_coverage_with_channel_correlated_noise(analytic_realisations, method):
    covered = np.concatenate([_covered(modal.identify(frf, method)) for frf in analytic_realisations])
    assert covered.mean() >= MIN_COVERAGE, f"{method}: {covered.mean():.0%} of {covered.size} intervals hold the truth"


@pytest.mark.slow
@pytest.mark.parametrize("method", METHODS)
def test_coverage_on_swept_sine_at_ten_percent_noise(ten_percent_realisations, method):
    covered = np.concatenate([_covered(modal.identify(frf, method)) for frf in ten_percent_realisations])
    assert covered.mean() >= MIN_COVERAGE, f"{method}: {covered.mean():.0%} of {covered.size} intervals hold the truth"


@pytest.fixture(scope="module")
def ten_percent_realisations(sweep, rng_seed):
    """6 realisations: the session's 1% sweep with 9.95% more noise (10% in all, as simulate_sweep adds it), H1."""
    x = sweep["accel"].values.astype(float)
    rms = np.sqrt(np.mean(x**2, axis=1, keepdims=True))
    out = []
    for seed in range(6):
        rec = sweep.copy(deep=True)
        rec["accel"].values[:] = x + 0.0995 * rms * np.random.default_rng(rng_seed(100 + seed)).standard_normal(x.shape)
        out.append(estimate_frf(rec, band=BAND))
    return out


@pytest.mark.parametrize("method", METHODS)
def test_total_interval_contains_the_noise_interval_and_says_so(frf, method):
    total = modal.identify(frf, method)
    noise = modal.identify(frf, method, ci="noise")
    np.testing.assert_allclose(total["frequency"], noise["frequency"])
    for var in ("frequency_ci", "damping_ratio_ci"):
        assert np.all(total[var].values[:, 0] <= noise[var].values[:, 0])
        assert np.all(total[var].values[:, 1] >= noise[var].values[:, 1])
    assert "residual-term model" in total.attrs["ci"] and "resolution-bias" in total.attrs["ci"]
    assert "noise only" in noise.attrs["ci"] and "all channels" in noise.attrs["ci"]
    # tight at 1% noise: the damping half-width stays below 0.5% of ζ (LSCF 0.1%)
    half = np.diff(total["damping_ratio_ci"].values[nearest(total["frequency"].values, TRUE_F)], axis=1)[:, 0] / 2
    assert np.all(half / TRUE_Z < (0.001 if method == "lscf" else 0.005)), half / TRUE_Z
    with pytest.raises(InputError):
        modal.identify(frf, method, ci="wide")
