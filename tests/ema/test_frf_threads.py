"""Threaded, cache-blocked Welch accumulation: every split of the work gives scipy's spectra."""

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest
import scipy.signal as ss

from hcdamp import ema
from hcdamp.data.errors import InputError

FS = 1024.0


def _two_reference_recording(seed, seconds=12.0):
    """Two independent inputs filtered into two responses, float32 as acquisition systems store them."""
    rng = np.random.default_rng(seed)
    n = int(seconds * FS)
    xa, xb = rng.standard_normal((2, n))
    y1 = ss.lfilter(ss.firwin(21, 0.3), 1, xa) + 0.5 * ss.lfilter([1, -0.6], 1, xb)
    y2 = ss.lfilter([0.2, 0.5], [1, -0.9], xb) - xa + 3.0  # an offset: the mean must be removed exactly
    rows = np.vstack([y1, xa, y2, xb]).astype(np.float32)
    return ema.make_recording(rows, ["1Z", "refA", "2Z", "refB"], FS)


@pytest.mark.parametrize("window", ["hann", "hamming"])  # hamming: a mean leaks into every line
@pytest.mark.parametrize("threads, block_segments", [(1, None), (2, 1), (2, 5), (3, 7)])
def test_cross_spectra_equal_scipy_csd_for_every_split(window, threads, block_segments, rng_seed):
    """Cross spectra of every channel with both references (references among themselves too)
    and all PSDs equal scipy.signal.csd to 1e-10, whatever the threads and blocks."""
    rec = _two_reference_recording(rng_seed(3))
    x = rec["accel"].values.astype(np.float64)
    ds = ema.estimate_frf(rec, ["refA", "refB"], resolution=4.0, window=window, band=(40, 400),
                          threads=threads, block_segments=block_segments)
    kw = dict(fs=FS, window=window, nperseg=ds.attrs["nperseg"], noverlap=ds.attrs["noverlap"])
    lines = np.isin(ss.csd(x[0], x[0], **kw)[0], ds["frequency"].values)
    for c, name in enumerate(ds["channel"].values):
        for r, ref in enumerate(ds["reference"].values):
            _, pxy = ss.csd(x[list(ds["channel"].values).index(ref)], x[c], **kw)
            np.testing.assert_allclose(ds["cross"].values[:, c, r], pxy[lines], rtol=1e-10, atol=0,
                                       err_msg=f"{name} x {ref}")
        _, pyy = ss.welch(x[c], **kw)
        np.testing.assert_allclose(ds["psd"].values[:, c], pyy[lines], rtol=1e-10)


def test_threads_give_the_single_thread_answer_and_segments(rng_seed):
    rec = _two_reference_recording(rng_seed(3))
    one = ema.estimate_frf(rec, ["refA", "refB"], resolution=2.0, threads=1, keep_segments=True)
    two = ema.estimate_frf(rec, ["refA", "refB"], resolution=2.0, threads=2, block_segments=3,
                           keep_segments=True)
    for name in ("cross", "psd", "frf", "coherence", "segment_cross", "segment_auto"):
        np.testing.assert_allclose(two[name].values, one[name].values, rtol=1e-12, atol=0, err_msg=name)


def test_nan_in_the_last_threads_segments_is_found_and_beyond_them_ignored(rng_seed):
    """A NaN met by the second thread of the last block names its channel; a NaN after the last
    segment (never read) does not raise."""
    rec = _two_reference_recording(rng_seed(3))
    ds = ema.estimate_frf(rec, "refA", resolution=2.0)
    nperseg, step, n_seg = ds.attrs["nperseg"], ds.attrs["nperseg"] - ds.attrs["noverlap"], ds.attrs["n_averages"]
    end = (n_seg - 1) * step + nperseg
    assert end < rec.sizes["time"]  # the layout leaves unread samples
    tail = rec.copy(deep=True)
    tail["accel"].values[2, end + 1] = np.inf
    np.testing.assert_allclose(ema.estimate_frf(tail, "refA", resolution=2.0, threads=2)["frf"].values,
                               ds["frf"].values, rtol=1e-12)
    bad = rec.copy(deep=True)
    bad["accel"].values[2, end - 2] = np.nan
    with pytest.raises(InputError, match=r"channel\(s\) 2Z$"):
        ema.estimate_frf(bad, "refA", resolution=2.0, threads=2, block_segments=4)


def test_concurrent_calls_do_not_share_buffers(rng_seed):
    """Two caller threads estimating different recordings at once get their own serial answers
    (the cached FFT plans and buffers are used by one call at a time)."""
    recs = [_two_reference_recording(rng_seed(s)) for s in (5, 6)]
    serial = [ema.estimate_frf(r, "refA", resolution=2.0)["frf"].values for r in recs]
    with ThreadPoolExecutor(2) as pool:
        for _ in range(3):
            both = list(pool.map(lambda r: ema.estimate_frf(r, "refA", resolution=2.0)["frf"].values, recs))
            for got, want in zip(both, serial):
                np.testing.assert_allclose(got, want, rtol=1e-12)
