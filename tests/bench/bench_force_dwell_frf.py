"""Force-referenced and sine-dwell FRFs: accuracy against analytic FRFs, speed against scipy.

1. Accelerance of a force-excited 2-DOF chain (the system of tests/ema/test_force_frf.py,
   exact FOH discretisation), random force, 100 s at 2048 Hz, 0.25 Hz lines, 20-600 Hz:
   H1/H2/Hv relative error against the exact FRF without noise, and the biases with noise on
   the force (S_nn/S_ff = 0.25) or on the responses (same noise level relative to the force).
2. Sine-dwell accelerance of the same chain (exact continuous response to a phase-continuous
   stepped sine, tests/ema/test_dwell.py), eight 1 s dwells at 30-200 Hz: error against the
   continuous analytic accelerance with and without settling, and with 1% RMS noise.
3. Speed: ``ema.estimate_frf`` (H1 + coherence, pyfftw/numba) vs the same H1 from
   ``scipy.signal.csd`` / ``scipy.signal.welch`` (Hann, 2/3 overlap, same segments), one force
   reference and 15 accelerometers, 120 s at 4096 Hz, 0.5 Hz lines; median of 5 runs each,
   side by side in one process; and the sine-dwell estimator on 20 dwells of 16 channels.

Run from a clone:  python tests/bench/bench_force_dwell_frf.py
"""

import statistics
import sys
import time
from pathlib import Path

import numpy as np
import scipy.signal as ss

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from hcdamp import ema  # noqa: E402
from hcdamp.ema import dwell  # noqa: E402
from tests.ema.test_dwell import FREQS, _stepped_sine  # noqa: E402
from tests.ema.test_dwell import _rec as _dwell_rec  # noqa: E402
from tests.ema.test_force_frf import FS, _continuous_accelerance, _discrete_frf, _rec, _simulate  # noqa: E402

REPEATS = 5


def accuracy_force():
    rng = np.random.default_rng(21)
    force = 10.0 * rng.standard_normal(int(100 * FS))
    resp = _simulate(force)
    band = (20.0, 600.0)
    print("1. force-referenced accelerance, 2-DOF chain, 100 s at 2048 Hz, 0.25 Hz lines, 20-600 Hz")
    cases = {"no noise": (resp, force),
             "force noise (Snn/Sff=0.25)": (resp, force + 5.0 * rng.standard_normal(force.size)),
             "response noise (0.5 x RMS)": (resp + 0.5 * np.std(resp, axis=1, keepdims=True)
                                            * rng.standard_normal(resp.shape), force)}
    for name, (y, x) in cases.items():
        ds = ema.estimate_frf(_rec(y, x), band=band, resolution=0.25)
        exact = _discrete_frf(ds["frequency"].values)
        row = [f"   {name:28s} n_avg={ds.attrs['n_averages']}"]
        for est in ("H1", "H2", "Hv"):
            h = ema.frf_from_spectra(ds, est)[0].values[:, :, 0]
            row.append(f"{est} median |H/H0| {np.median(np.abs(h / exact)):.4f}"
                       + (f" (max |H/H0-1| {np.max(np.abs(h / exact - 1)):.4f})" if name == "no noise" else ""))
        if name != "no noise":
            row.append(f"predicted by the median coherence: H1 x{np.median(ds['coherence'].values):.4f} "
                       f"(force noise) or H2 x{1 / np.median(ds['coherence'].values):.4f} (response noise)")
        print("; ".join(row))


def accuracy_dwell():
    resp, force = _stepped_sine(FREQS, 1.0)
    exact = _continuous_accelerance(FREQS)
    sched = dwell.schedule(FREQS, np.arange(FREQS.size) * 1.0, np.ones(FREQS.size))
    rng = np.random.default_rng(2)
    print("2. sine-dwell accelerance, 2-DOF chain, eight 1 s dwells 30-200 Hz at 2048 Hz")
    for name, y, settle in (("settle 50% of each dwell", resp, 0.5), ("no settling", resp, 0.0),
                            ("settle 50%, 1% RMS noise", resp + 0.01 * np.std(resp, axis=1, keepdims=True)
                             * rng.standard_normal(resp.shape), 0.5)):
        ds = ema.estimate_frf(_dwell_rec(y, force, attrs=False), dwells=sched, settle_fraction=settle)
        err = np.abs(ds["frf"].values[:, :, 0] / exact - 1)
        print(f"   {name:28s} max |H/H0-1| {err.max():.2e}, median {np.median(err):.2e}, "
              f"max distortion {float(ds['harmonic_distortion'].max()):.1e}")


def _scipy_h1(x, fs, nperseg, noverlap):
    _, pxy = ss.csd(x[-1], x[:-1], fs=fs, window="hann", nperseg=nperseg, noverlap=noverlap)
    _, pxx = ss.welch(x[-1], fs=fs, window="hann", nperseg=nperseg, noverlap=noverlap)
    _, pyy = ss.welch(x[:-1], fs=fs, window="hann", nperseg=nperseg, noverlap=noverlap)
    return pxy / pxx, np.abs(pxy) ** 2 / (pxx * pyy)


def _median_time(fn, repeats=REPEATS):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def speed():
    fs, n_resp = 4096.0, 15
    rng = np.random.default_rng(0)
    n = int(120 * fs)
    force = rng.standard_normal(n)
    b, a = ss.butter(2, [80, 400], btype="band", fs=fs)
    resp = np.array([ss.lfilter(b, a, force) * (1 + 0.1 * k) + 0.05 * rng.standard_normal(n) for k in range(n_resp)])
    names = [f"{k + 1}Z" for k in range(n_resp)] + ["F"]
    rec = ema.make_recording(np.vstack([resp, force]), names, fs, unit=["m/s2"] * n_resp + ["N"])
    x = rec["accel"].values.astype(np.float64)
    ema.estimate_frf(rec)  # plans and numba compilation out of the timing
    print(f"3. speed: {n_resp} accelerometers + 1 force, 120 s at 4096 Hz, 0.5 Hz lines, H1 + coherence, "
          f"median of {REPEATS}")
    t_ema2, ds = _median_time(lambda: ema.estimate_frf(rec))
    t_ema1, _ = _median_time(lambda: ema.estimate_frf(rec, threads=1))
    nper, nov = ds.attrs["nperseg"], ds.attrs["noverlap"]
    t_sp, (h_sp, coh_sp) = _median_time(lambda: _scipy_h1(x, fs, nper, nov))
    diff = np.max(np.abs(ds["frf"].values[:, :, 0] - h_sp.T) / np.abs(h_sp.T))
    print(f"   ema.estimate_frf {t_ema2:.3f} s (2 threads), {t_ema1:.3f} s (1 thread); scipy csd/welch {t_sp:.3f} s "
          f"-> {t_sp / t_ema2:.1f}x / {t_sp / t_ema1:.1f}x; max relative difference {diff:.1e}")
    # sine dwell: 20 dwells of 1 s, 16 channels
    freqs = np.linspace(100, 300, 20)
    t = np.arange(int(20 * fs)) / fs
    k = np.minimum((t // 1.0).astype(int), 19)
    phase = 2 * np.pi * np.cumsum(freqs[k]) / fs
    ref = np.sin(phase)
    sig = np.vstack([0.5 * np.sin(phase + 0.1 * j) + 0.01 * rng.standard_normal(t.size) for j in range(n_resp)] + [ref])
    drec = ema.make_recording(sig, names, fs, unit=["m/s2"] * n_resp + ["N"])
    sched = dwell.schedule(freqs, np.arange(20.0), np.ones(20))
    t_dw, _ = _median_time(lambda: ema.estimate_frf(drec, dwells=sched))
    print(f"   sine dwell, 20 dwells x 1 s x 16 channels: {t_dw:.3f} s")


if __name__ == "__main__":
    accuracy_force()
    accuracy_dwell()
    speed()
