"""FRF estimation: agreement with scipy, known answers, noise biases, sweeps, failures."""

import tracemalloc
import warnings

import numpy as np
import pytest
import scipy.signal as ss

from hcdamp import ema
from hcdamp.data.errors import InputError
from hcdamp.ema import spectra

FS = 2048.0


def _recording(responses, base, fs=FS, names=None, unit="g"):
    rows = np.vstack([np.atleast_2d(responses), base])
    names = names or [f"{i + 1}Z" for i in range(rows.shape[0] - 1)] + ["base"]
    return ema.make_recording(rows, names, fs, unit=unit)


def test_agrees_with_scipy_to_1e10(small_recording):
    """H1, H2, coherence and PSD equal scipy.signal's csd/welch/coherence at the same settings."""
    rec = ema.convert_units(small_recording, "g")
    x = rec["accel"].values.astype(np.float64)
    ds = ema.estimate_frf(rec, resolution=1.0, block_segments=3)
    kw = dict(fs=FS, window="hann", nperseg=ds.attrs["nperseg"], noverlap=ds.attrs["noverlap"])
    _, pxy = ss.csd(x[2], x[:2], **kw)
    _, pxx = ss.welch(x[2], **kw)
    _, pyy = ss.welch(x[:2], **kw)
    _, coh = ss.coherence(x[2], x[:2], **kw)
    h2, _ = ema.frf_from_spectra(ds, "H2")
    np.testing.assert_allclose(ds["frf"].values[:, :, 0], (pxy / pxx).T, rtol=1e-10)
    np.testing.assert_allclose(h2.values[:, :, 0], (pyy / np.conj(pxy)).T, rtol=1e-10)
    np.testing.assert_allclose(ds["coherence"].values, coh.T, rtol=1e-10)
    np.testing.assert_allclose(ds["psd"].values[:, :2], pyy.T, rtol=1e-10)
    nov = ds.attrs["noverlap"]
    assert ds.attrs["n_averages"] == (x.shape[1] - nov) // (ds.attrs["nperseg"] - nov)  # scipy's count


def test_scipy_fft_fallback_matches_pyfftw(small_recording, monkeypatch):
    ref = ema.estimate_frf(small_recording, resolution=2.0)
    monkeypatch.setattr(spectra, "pyfftw", None)
    alt = ema.estimate_frf(small_recording, resolution=2.0)
    assert spectra.RealFFT.cached((1, 1, 8)).backend == "scipy"
    np.testing.assert_allclose(alt["frf"].values, ref["frf"].values, rtol=1e-12)


def test_window_corrections():
    hann = ema.window_corrections(ema.get_window("hann", 1024))
    assert hann["amplitude"] == pytest.approx(2.0) and hann["enbw_bins"] == pytest.approx(1.5)
    assert hann["energy"] == pytest.approx(np.sqrt(8 / 3))
    box = ema.window_corrections(ema.get_window("boxcar", 64))
    assert box == pytest.approx({"amplitude": 1.0, "energy": 1.0, "enbw_bins": 1.0})
    # flat top reads a sine amplitude between lines to 0.1%: amplitude correction is right
    n, fs = 4096, 4096.0
    t = np.arange(n) / fs
    for window in ("flattop", "hann"):
        w = ema.get_window(window, n)
        amp = np.abs(np.fft.rfft(np.sin(2 * np.pi * 100.5 * t) * w)).max() * 2 / n
        got = amp * ema.window_corrections(w)["amplitude"]
        assert got == pytest.approx(1.0, rel=2e-3 if window == "flattop" else 0.16)  # Hann: -1.42 dB
    with pytest.raises(InputError, match="unknown window 'hanning2'"):
        ema.get_window("hanning2", 16)
    np.testing.assert_allclose(ema.get_window(np.hanning(16), 16), ss.get_window("hann", 16, fftbins=False), atol=1e-15)
    with pytest.raises(InputError, match="window samples must be 16 finite values"):
        ema.get_window(np.ones(15), 16)


def test_random_base_excitation_gives_exact_transmissibility(simulate, exact_frf, rng_seed):
    """Noise-free 2-DOF plate-like system: H1 = H2 = Hv = exact FRF within the Hann leakage bias."""
    rng = np.random.default_rng(rng_seed(11))
    base = rng.standard_normal(int(120 * FS))
    fn, zeta, share = [160.0, 540.0], [0.02, 0.015], [1.3, -0.4]
    resp = simulate(base, FS, fn, zeta, share)
    ds = ema.estimate_frf(_recording(resp, base), band=(20, 900))
    f = ds["frequency"].values
    exact = exact_frf(f, FS, fn, zeta, share)
    # tolerance: Hann resolution bias (B_e/B_r)²/3 < 0.5% at the peaks, plus 3x the random error
    # sqrt(1-γ²)/(γ sqrt(2 n)) (Bendat & Piersol) with n = n_averages/2 for 2/3-overlap segments;
    # γ² < 1 near the peaks because the response rings (τ = 1/ζω = 50 ms) across segment edges
    coh = ds["coherence"].values[:, 0]
    random_error = np.sqrt(1 - coh) / np.sqrt(coh * ds.attrs["n_averages"])
    for est in ("H1", "H2", "Hv"):
        h, _ = ema.frf_from_spectra(ds, est)
        err = np.abs(h.values[:, 0, 0] / exact - 1)
        assert np.all(err < 0.005 + 3 * random_error), est
        assert np.max(err) < 0.015, est
    assert np.min(coh) > 0.97
    assert ds.attrs["units"] == "g/g" and ds.attrs["function"] == "transmissibility"


def test_noise_biases_h1_h2_as_predicted(simulate, rng_seed):
    """Input noise biases H1 low by Sxx/(Sxx+Snn), output noise biases H2 high; coherence as predicted."""
    rng = np.random.default_rng(rng_seed(5))
    n = int(200 * FS)
    base = rng.standard_normal(n)
    resp = simulate(base, FS, 300.0, 0.03)
    noise = 0.5  # noise std relative to the unit-variance white input
    band = (50, 250)  # below resonance, where |H| ~ 1..3
    # noise on the reference: H1 low by 1/(1+0.25), H2 unbiased
    ds = ema.estimate_frf(_recording(resp, base + noise * rng.standard_normal(n)), band=band)
    h2, _ = ema.frf_from_spectra(ds, "H2")
    ratio = np.abs(ds["frf"].values[:, 0, 0] / h2.values[:, 0, 0])
    assert np.median(ratio) == pytest.approx(1 / (1 + noise**2), rel=0.01)
    np.testing.assert_allclose(np.median(ds["coherence"].values), 1 / (1 + noise**2), rtol=0.01)
    # noise on the response: H2 high by 1 + Snn/Syy, H1 unbiased, Hv between
    out_noise = noise * rng.standard_normal(n)
    ds = ema.estimate_frf(_recording(resp + out_noise, base), band=band)
    h1 = ds["frf"].values[:, 0, 0]
    h2 = ema.frf_from_spectra(ds, "H2")[0].values[:, 0, 0]
    hv = ema.frf_from_spectra(ds, "Hv")[0].values[:, 0, 0]
    syy = ds["psd"].sel(channel="1Z").values - 2 / FS * noise**2  # response PSD without the noise
    np.testing.assert_allclose(np.median(np.abs(h2 / h1)), np.median(1 + 2 / FS * noise**2 / syy), rtol=0.01)
    assert np.all((np.abs(hv) >= np.abs(h1) * (1 - 1e-9)) & (np.abs(hv) <= np.abs(h2) * (1 + 1e-9)))


def test_two_references_recover_both_paths(rng_seed):
    """y = h_a * x_a + h_b * x_b with independent inputs: multi-reference H1 and Hv give both FRFs."""
    rng = np.random.default_rng(rng_seed(2))
    n = int(60 * FS)
    xa, xb = rng.standard_normal((2, n))
    ba, bb = ss.firwin(31, 0.2), ss.firwin(31, [0.1, 0.4], pass_zero=False)
    y = ss.lfilter(ba, 1, xa) + ss.lfilter(bb, 1, xb)
    rec = ema.make_recording(np.vstack([y, xa, xb]), ["1Z", "refA", "refB"], FS)
    ds = ema.estimate_frf(rec, ["refA", "refB"], resolution=1.0, band=(0, 800))
    f = ds["frequency"].values
    ha, hb = (ss.freqz(b, 1, worN=f, fs=FS)[1] for b in (ba, bb))
    big = (np.abs(ha) > 0.1) & (np.abs(hb) > 0.1)
    for est in ("H1", "Hv"):
        h = ema.frf_from_spectra(ds, est)[0].values
        np.testing.assert_allclose(h[big, 0, 0], ha[big], rtol=0.03, atol=0.01)
        np.testing.assert_allclose(h[big, 0, 1], hb[big], rtol=0.03, atol=0.01)
    # the 31-tap filter memory crossing segment edges costs ~L/N of coherence (N = 2048)
    np.testing.assert_allclose(ds["coherence"].values[big, 0], 1.0, atol=31 / 2048)
    with pytest.raises(InputError, match="H2 needs exactly one reference"):
        ema.estimate_frf(rec, ["refA", "refB"], resolution=4.0, estimator="H2")


def test_coherent_references_warn(rng_seed):
    rng = np.random.default_rng(rng_seed(4))
    x = rng.standard_normal(int(20 * FS))
    rec = ema.make_recording(np.vstack([x, x, 2 * x]), ["1Z", "refA", "refB"], FS)
    with pytest.warns(RuntimeWarning, match="reference channels are coherent"):
        ema.estimate_frf(rec, ["refA", "refB"], resolution=4.0)


def _swept_peaks(simulate, overlap, offsets, rate=8.0, fn=100.0, zeta=0.02, fs=1024.0):
    """Peak |H1| of a linear sine sweep 50-150 Hz through an SDOF, for several start offsets."""
    t = np.arange(int(100 / rate * fs)) / fs
    sweep = np.sin(2 * np.pi * (50 * t + 0.5 * rate * t**2))
    nperseg = int(fs / 0.5)
    step = nperseg - int(round(overlap * nperseg))
    peaks = []
    for d in offsets:
        base = np.concatenate([np.zeros(int(d * step)), sweep, np.zeros(nperseg)])
        rec = _recording(simulate(base, fs, fn, zeta), base, fs=fs)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ds = ema.estimate_frf(rec, overlap=overlap, band=(80, 120))
        peaks.append(np.abs(ds["frf"].values[:, 0, 0]).max())
    return np.array(peaks) * 2 * zeta / np.sqrt(1 + (2 * zeta) ** 2)  # / exact peak


def test_half_overlap_biases_swept_peak_two_thirds_does_not(simulate):
    """A sweep crossing a resonance between 50%-overlap Hann segments is weighted by where it falls
    (Σw² ripples by 67%): the peak moves by several % with the crossing time.  At 2/3 it is constant
    (only the Hann bias, a few % low)."""
    offsets = np.linspace(0, 1, 6, endpoint=False)
    half = _swept_peaks(simulate, 0.5, offsets)
    third = _swept_peaks(simulate, 2 / 3, offsets)
    assert np.ptp(half) > 0.08  # up to about ±5% around its mean
    assert np.ptp(third) < 0.01
    assert 0.9 < third.mean() < 1.0
    assert spectra.overlap_ripple(ema.get_window("hann", 2048), 1024) == pytest.approx(2 / 3, rel=1e-3)
    assert spectra.overlap_ripple(ema.get_window("hann", 2049), 683) < 0.005


def test_half_overlap_warns(small_recording):
    with pytest.warns(UserWarning, match="weights time unevenly"):
        ema.estimate_frf(small_recording, overlap=0.5)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ema.estimate_frf(small_recording, overlap=0.75)
        ema.estimate_frf(small_recording, window="boxcar", overlap=0.0)


def test_keep_segments_and_bootstrap(small_recording, rng_seed):
    ds = ema.estimate_frf(small_recording, resolution=2.0, keep_segments=True, block_segments=2)
    assert ds.sizes["segment"] == ds.attrs["n_averages"]
    h, coh = ema.frf_from_segments(ds)
    np.testing.assert_allclose(h.values, ds["frf"].values, rtol=1e-12)
    np.testing.assert_allclose(coh.values, ds["coherence"].values, rtol=1e-10)
    counts = np.random.default_rng(rng_seed(0)).multinomial(ds.sizes["segment"], np.full(ds.sizes["segment"], 1 / ds.sizes["segment"]))
    hb, _ = ema.frf_from_segments(ds, counts)
    assert not np.allclose(hb.values, h.values)
    with pytest.raises(InputError, match="non-negative"):
        ema.frf_from_segments(ds, -np.ones(ds.sizes["segment"]))
    with pytest.raises(InputError, match="without keep_segments"):
        ema.frf_from_segments(ema.estimate_frf(small_recording, resolution=2.0))


def _peak_allocation(path):
    lazy = ema.open_recording(path)
    ema.estimate_frf(lazy, block_segments=4)  # plans and compiles outside the measurement
    tracemalloc.start()
    ema.estimate_frf(lazy, block_segments=4)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    lazy.close()
    return peak


def test_streaming_is_exact_and_memory_bounded(small_recording, tmp_path, rng_seed):
    """Blocks of 1 segment give the same FRF as one block; memory does not grow with the duration."""
    one = ema.estimate_frf(small_recording, block_segments=1)
    many = ema.estimate_frf(small_recording, block_segments=64)
    np.testing.assert_allclose(one["frf"].values, many["frf"].values, rtol=1e-12)
    rng = np.random.default_rng(rng_seed(0))
    fs, n_ch = 4096.0, 8
    peaks, sizes = [], []
    for duration in (20, 60):
        rec = ema.make_recording(rng.standard_normal((n_ch, int(duration * fs))).astype(np.float32),
                                 [f"{i}Z" for i in range(1, n_ch)] + ["base"], fs)
        ema.write_recording(rec, tmp_path / f"{duration}.nc")
        sizes.append(rec["accel"].nbytes)
        del rec
        peaks.append(_peak_allocation(tmp_path / f"{duration}.nc"))
    assert peaks[1] < 1.1 * peaks[0]  # 3x the samples, same memory
    assert peaks[1] < 0.6 * sizes[1]  # under the float32 recording itself


def test_nan_in_lazy_recording_names_channel(tmp_path):
    data = np.zeros((2, 8192), dtype=np.float32)
    rec = ema.make_recording(data, ["1Z", "base"], FS)
    rec["accel"].values[0, 5000] = np.nan  # bypasses make_recording's check, as a damaged file would
    ema.write_recording(rec, tmp_path / "nan.nc")
    with pytest.raises(InputError, match=r"channel\(s\) 1Z"):
        ema.estimate_frf(ema.open_recording(tmp_path / "nan.nc"))


def test_bad_settings_fail_loudly(small_recording):
    with pytest.raises(InputError, match="too low for the band up to 1500 Hz"):
        ema.estimate_frf(small_recording, band=(0, 1500))
    with pytest.raises(InputError, match="shorter than one segment"):
        ema.estimate_frf(small_recording, resolution=0.05)
    with pytest.raises(InputError, match="unknown estimator"):
        ema.estimate_frf(small_recording, estimator="H3")
    with pytest.raises(InputError, match="overlap must be a fraction"):
        ema.estimate_frf(small_recording, overlap=1.0)
    with pytest.raises(InputError, match="unknown window"):
        ema.estimate_frf(small_recording, window="nope")
