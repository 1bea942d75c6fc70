"""FRF speed: hcdamp vs scipy.signal (csd/welch broadcast) vs sdypy-frf, side by side.

14 channels (13 responses + base) x 60 s at 12.8 kHz, 0.5 Hz resolution (nperseg 25600),
Hann, H1 + H2 + coherence.  Medians of ``--runs`` runs, interleaved (hcdamp, scipy, sdypy-frf,
hcdamp, ...) so that load changes on a shared machine hit all three alike, after one warm-up
run each (pyfftw plans/wisdom and numba compilation excluded; both are cached between processes).
Wall and process CPU seconds are reported.

Run:  /work/venv/bin/python tests/bench/bench_frf.py [--runs 5]
"""

import argparse
import sys
import time
import warnings

import numpy as np
import scipy.signal as ss
from sdypy.FRF import FRF

import ema

FS, DURATION, N_RESP = 12800.0, 60.0, 13


def make_data(seed=0):
    rng = np.random.default_rng(seed)
    n = int(FS * DURATION)
    base = rng.standard_normal(n)
    resp = np.empty((N_RESP, n))
    for i in range(N_RESP):  # one lightly damped resonance per channel + noise
        fn, zeta = 150.0 + 60.0 * i, 0.01
        w = 2 * np.pi * fn / FS
        r = np.exp(-zeta * w)
        resp[i] = ss.lfilter([1 - r], [1, -2 * r * np.cos(w), r * r], base) + 0.05 * rng.standard_normal(n)
    return np.vstack([resp, base]).astype(np.float32)


def ours(rec, nperseg, noverlap, window="hann"):
    ds = ema.estimate_frf(rec, resolution=FS / nperseg, overlap=noverlap / nperseg, window=window)
    h2, _ = ema.frf_from_spectra(ds, "H2")
    return ds["frf"].values[:, :, 0].T, h2.values[:, :, 0].T, ds["coherence"].values.T


def with_scipy(data, nperseg, noverlap):
    x = data[-1].astype(np.float64)
    y = data[:-1].astype(np.float64)
    kw = dict(fs=FS, window="hann", nperseg=nperseg, noverlap=noverlap)
    _, pxy = ss.csd(x, y, **kw)
    _, pxx = ss.welch(x, **kw)
    _, pyy = ss.welch(y, **kw)
    return pxy / pxx, pyy / np.conj(pxy), np.abs(pxy) ** 2 / (pxx * pyy)


def with_sdypy(data, nperseg, noverlap):
    x = data[-1].astype(np.float64)
    y = data[:-1].astype(np.float64)
    frf = FRF(int(FS), exc=x, resp=y[None, :, :], exc_type="a", resp_type="a", window="hann",
              nperseg=nperseg, noverlap=noverlap, fft_len=nperseg)
    # acceleration/acceleration: the accelerance form undoes sdypy-frf's conversion to receptance
    return (frf.get_FRF("H1", frf_form="accelerance")[:, 0, :], frf.get_FRF("H2", frf_form="accelerance")[:, 0, :],
            frf.get_coherence())


def interleaved(fns, runs):
    """Median wall and CPU seconds of each function, runs interleaved so load changes hit all alike."""
    for fn in fns.values():
        fn()  # warm-up: plans, compilation, caches
    wall = {k: [] for k in fns}
    cpu = {k: [] for k in fns}
    for _ in range(runs):
        for key, fn in fns.items():
            w0, c0 = time.perf_counter(), time.process_time()
            fn()
            wall[key].append(time.perf_counter() - w0)
            cpu[key].append(time.process_time() - c0)
    return {k: float(np.median(v)) for k, v in wall.items()}, {k: float(np.median(v)) for k, v in cpu.items()}


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--runs", type=int, default=5)
    args = parser.parse_args()
    data = make_data()
    rec = ema.make_recording(data, [f"{i + 1}Z" for i in range(N_RESP)] + ["base"], FS)
    nperseg = int(FS / 0.5)
    rows = []
    for label, noverlap in (("2/3", int(round(2 / 3 * nperseg))), ("1/2", nperseg // 2)):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # 1/2 overlap warns (swept-peak bias), on purpose here
            wall, cpu = interleaved({
                "hcdamp": lambda: ours(rec, nperseg, noverlap),
                "scipy": lambda: with_scipy(data, nperseg, noverlap),
                "sdypy": lambda: with_sdypy(data, nperseg, noverlap),
            }, args.runs)
            a, b, c = ours(rec, nperseg, noverlap), with_scipy(data, nperseg, noverlap), with_sdypy(data, nperseg, noverlap)
            # sdypy-frf windows with numpy.hanning (symmetric Hann): compare at its definition
            a_sym = ours(rec, nperseg, noverlap, window=np.hanning(nperseg))
        lines = slice(1, None)  # DC: sdypy-frf's accelerance conversion divides by w = 0
        err_scipy = max(np.max(np.abs(p[:, lines] - q[:, lines]) / np.abs(q[:, lines])) for p, q in zip(a, b))
        err_sdypy = max(np.max(np.abs(p[:, lines] - q[:, lines]) / np.abs(q[:, lines])) for p, q in zip(a_sym, c))
        rows.append((label, wall, cpu, err_scipy, err_sdypy))
        print(rows[-1], file=sys.stderr, flush=True)
    print("| overlap | hcdamp wall (CPU) s | scipy.signal wall (CPU) s | sdypy-frf wall (CPU) s "
          "| scipy / hcdamp wall (CPU) | sdypy-frf / hcdamp wall (CPU) "
          "| max rel. diff vs scipy | vs sdypy-frf (symmetric Hann) |")
    print("|---|---|---|---|---|---|---|---|")
    for label, w, c, e_s, e_f in rows:
        print(f"| {label} | {w['hcdamp']:.3f} ({c['hcdamp']:.3f}) | {w['scipy']:.3f} ({c['scipy']:.3f}) "
              f"| {w['sdypy']:.3f} ({c['sdypy']:.3f}) "
              f"| {w['scipy'] / w['hcdamp']:.2f}x ({c['scipy'] / c['hcdamp']:.2f}x) "
              f"| {w['sdypy'] / w['hcdamp']:.2f}x ({c['sdypy'] / c['hcdamp']:.2f}x) | {e_s:.1e} | {e_f:.1e} |")

if __name__ == "__main__":
    main()
