"""FRF speed: hcdamp vs scipy.signal (csd/welch broadcast) vs sdypy-frf, side by side.

14 channels (13 responses + base) x 60 s at 12.8 kHz, 0.5 Hz resolution (nperseg 25600),
Hann, H1 + H2 + coherence.  Medians of ``--runs`` runs, interleaved (hcdamp, scipy, sdypy-frf,
hcdamp, ...) so that load changes on a shared machine hit all three alike, after one warm-up
run each (pyfftw plans/wisdom and numba compilation excluded; both are cached between processes).
Wall and process CPU seconds are reported, and the ratio of each peer to hcdamp.

Same settings on all sides: Hann, nperseg 25600 (0.5 Hz), the overlap of the row (2/3, hcdamp's
default; 1/2, sdypy-frf's default ``noverlap = nperseg // 2``), constant detrend of each segment,
one-sided densities, no zero padding.  sdypy-frf's own defaults (``window="none"``, ``nperseg`` = the
whole record, one segment, ``fft_len`` = the record length) are not Welch averaging, so it is given
``window="hann", nperseg, noverlap, fft_len=nperseg``.  It windows with ``numpy.hanning``
(symmetric); hcdamp and scipy use the periodic Hann.  The window's samples do not change the cost;
the agreement column reruns hcdamp with ``numpy.hanning``.

Run:  python tests/bench/bench_frf.py [--runs 5] [--threads N] [--split]
(``--split``: process CPU seconds of hcdamp's stages, single thread.)
"""

import argparse
import os
import sys
import time
import warnings

import numpy as np
import scipy.signal as ss
from sdypy.FRF import FRF

from hcdamp import ema
from hcdamp.ema import spectra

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


def ours(rec, nperseg, noverlap, window="hann", threads=None):
    ds = ema.estimate_frf(rec, resolution=FS / nperseg, overlap=noverlap / nperseg, window=window,
                          threads=threads)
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
    """Wall and CPU seconds of each function's runs, interleaved so load changes hit all alike."""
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
    return {k: np.array(v) for k, v in wall.items()}, {k: np.array(v) for k, v in cpu.items()}


def stage_split(rec, nperseg, noverlap, runs):
    """Median process CPU seconds of hcdamp's stages (one thread, so the stages add up)."""
    spent = {}

    def timed(name, fn):
        def run(*a, **k):
            t0 = time.process_time()
            out = fn(*a, **k)
            spent[name] = spent.get(name, 0.0) + time.process_time() - t0
            return out
        return run

    originals = (spectra.window_segments, spectra.accumulate_cross, spectra.RealFFT.__call__)
    spectra.window_segments = timed("detrend + window", originals[0])
    spectra.accumulate_cross = timed("cross/auto accumulation", originals[1])
    spectra.RealFFT.__call__ = timed("FFT", originals[2])
    try:
        rows = []
        for _ in range(runs + 1):
            spent.clear()
            t0 = time.process_time()
            ours(rec, nperseg, noverlap, threads=1)
            total = time.process_time() - t0
            rows.append({**spent, "rest (xarray, H1/H2/coherence)": total - sum(spent.values()), "total": total})
    finally:
        spectra.window_segments, spectra.accumulate_cross, spectra.RealFFT.__call__ = originals
    return {k: float(np.median([r[k] for r in rows[1:]])) for k in rows[0]}


def machine():
    with open("/proc/cpuinfo") as info:
        model = next((line.split(":", 1)[1].strip() for line in info if line.startswith("model name")), "?")
    return f"nproc {os.cpu_count()}, {model}, load average {' '.join(f'{v:.1f}' for v in os.getloadavg())}"


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--threads", type=int, default=None, help="hcdamp threads (default all cores)")
    parser.add_argument("--split", action="store_true", help="also print hcdamp's CPU split by stage")
    args = parser.parse_args()
    print(f"machine: {machine()}", file=sys.stderr, flush=True)
    data = make_data()
    rec = ema.make_recording(data, [f"{i + 1}Z" for i in range(N_RESP)] + ["base"], FS)
    nperseg = int(FS / 0.5)
    rows = []
    for label, noverlap in (("2/3", int(round(2 / 3 * nperseg))), ("1/2", nperseg // 2)):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # 1/2 overlap warns (swept-peak bias), on purpose here
            wall, cpu = interleaved({
                "hcdamp": lambda: ours(rec, nperseg, noverlap, threads=args.threads),
                "scipy": lambda: with_scipy(data, nperseg, noverlap),
                "sdypy": lambda: with_sdypy(data, nperseg, noverlap),
            }, args.runs)
            a, b, c = (ours(rec, nperseg, noverlap), with_scipy(data, nperseg, noverlap),
                       with_sdypy(data, nperseg, noverlap))
            # sdypy-frf windows with numpy.hanning (symmetric Hann): compare at its definition
            a_sym = ours(rec, nperseg, noverlap, window=np.hanning(nperseg))
        lines = slice(1, None)  # DC: sdypy-frf's accelerance conversion divides by w = 0
        err_scipy = max(np.max(np.abs(p[:, lines] - q[:, lines]) / np.abs(q[:, lines])) for p, q in zip(a, b))
        err_sdypy = max(np.max(np.abs(p[:, lines] - q[:, lines]) / np.abs(q[:, lines])) for p, q in zip(a_sym, c))
        # per-run ratios pair each hcdamp run with the peer run right after it
        spread = {peer: (cpu[peer] / cpu["hcdamp"]).min() for peer in ("scipy", "sdypy")}
        wall, cpu = ({k: float(np.median(v)) for k, v in d.items()} for d in (wall, cpu))
        rows.append((label, wall, cpu, spread, err_scipy, err_sdypy))
        print(rows[-1], file=sys.stderr, flush=True)
    print("| overlap | hcdamp wall (CPU) s | scipy.signal wall (CPU) s | sdypy-frf wall (CPU) s "
          "| scipy / hcdamp wall (CPU) [worst run CPU] | sdypy-frf / hcdamp wall (CPU) [worst run CPU] "
          "| max rel. diff vs scipy | vs sdypy-frf (symmetric Hann) |")
    print("|---|---|---|---|---|---|---|---|")
    for label, w, c, lo, e_s, e_f in rows:
        print(f"| {label} | {w['hcdamp']:.3f} ({c['hcdamp']:.3f}) | {w['scipy']:.3f} ({c['scipy']:.3f}) "
              f"| {w['sdypy']:.3f} ({c['sdypy']:.3f}) "
              f"| {w['scipy'] / w['hcdamp']:.2f}x ({c['scipy'] / c['hcdamp']:.2f}x) [{lo['scipy']:.2f}x] "
              f"| {w['sdypy'] / w['hcdamp']:.2f}x ({c['sdypy'] / c['hcdamp']:.2f}x) [{lo['sdypy']:.2f}x] "
              f"| {e_s:.1e} | {e_f:.1e} |")
    if args.split:
        split = stage_split(rec, nperseg, int(round(2 / 3 * nperseg)), args.runs)
        print("\n| hcdamp stage, 2/3 overlap, 1 thread | process CPU s |\n|---|---|")
        for name, seconds in split.items():
            print(f"| {name} | {seconds:.3f} |")
    print(f"machine after: {machine()}", file=sys.stderr)


if __name__ == "__main__":
    main()
