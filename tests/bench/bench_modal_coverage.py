"""Empirical coverage of the 95% intervals of ``ema.modal.identify``: Monte Carlo over noise realisations.

Run by hand:  python tests/bench/bench_modal_coverage.py [--seeds 30] [--noise 0.01 0.05 0.1]
              [--workers 2] [--cache DIR]
Writes a Markdown table to stdout (copied into BENCHMARKS.md, modal session 2).

Data: the exact base-excited sweep of :mod:`hcdamp.ema.synth` (paper's four modes + six weak ones, 13 channels +
base, 100 s, 10-1000 Hz, 0.5 g) simulated once without noise; each realisation adds white noise of the given
fraction of each channel's RMS exactly as ``simulate_sweep(noise=...)`` does (seeded), then
``estimate_frf`` (H1, Hann, 0.5 Hz, 2/3 overlap, 120-1000 Hz) and the three methods.  For each method,
noise level, mode and quantity (f, ζ): coverage = fraction of realisations whose 95% interval holds the true
value; also the median interval half-width (and for f its spread, largest / smallest over the realisations),
the Monte Carlo RMS error and the mean error (bias), all relative.
The peer is the naive version: the same estimate with the noise-only intervals (``ci="noise"``) beside the
default honest ones, from the same FRFs.
FRFs are cached (``--cache``) so that the identification can be re-run cheaply.
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import time
import warnings
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import xarray as xr

from hcdamp.ema import modal, synth
from hcdamp.ema.frf import estimate_frf

TRUE_F = np.array([162.7, 541.4, 601.3, 884.5])
TRUE_Z = np.array([0.0227, 0.0142, 0.0158, 0.0098])
BAND = (120.0, 1000.0)
_CLEAN = {}


def noisy_recording(noise, seed, duration=100.0):
    """``simulate_sweep(noise=noise, seed=seed)`` of the default modes, the clean part simulated once per process."""
    if duration not in _CLEAN:
        _CLEAN[duration] = synth.simulate_sweep(duration=duration, noise=0.0)
    rec = _CLEAN[duration].copy(deep=True)
    x = rec["accel"].values.astype(float)
    rms = np.sqrt(np.mean(x**2, axis=1, keepdims=True))
    rng = np.random.default_rng(seed)
    rec["accel"].values[:] = (x + noise * rms * rng.standard_normal(x.shape)).astype(np.float32)
    return rec


def frf_path(cache, noise, seed, duration):
    return Path(cache) / f"frf_{duration:g}s_{noise:g}_{seed}.nc"


def make_frf(args):
    noise, seed, duration, cache = args
    path = frf_path(cache, noise, seed, duration)
    if not path.exists():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            frf = estimate_frf(noisy_recording(noise, seed, duration), band=BAND)
            frf[["frf", "coherence"]].assign_attrs(frf.attrs).to_netcdf(path, engine="h5netcdf", invalid_netcdf=True)
    return str(path)


def identify_one(args):
    """Estimates and intervals of one FRF by every method and interval kind: rows of a table."""
    path, methods, kinds = args
    frf = xr.load_dataset(path, engine="h5netcdf")
    rows = []
    for m in methods:
        for kind in kinds:
            t0 = time.process_time()
            md = modal.identify(frf, m) if kind == "default" else modal.identify(frf, m, ci=kind)
            cpu = time.process_time() - t0
            k = [int(np.argmin(np.abs(md["frequency"].values - f))) for f in TRUE_F]
            rows.append(dict(method=m, kind=kind, cpu=cpu,
                             f=md["frequency"].values[k], z=md["damping_ratio"].values[k],
                             f_ci=md["frequency_ci"].values[k], z_ci=md["damping_ratio_ci"].values[k],
                             warned=np.array([bool(str(w)) for w in md["warning"].values[k]])))
    return rows


def coverage_table(results):
    """Markdown rows: method, kind, noise, then per mode coverage of f and ζ, median half-width and RMS error."""
    lines = ["| noise | method | CI | coverage f (4 modes) | coverage ζ (4 modes) | ζ half-width % (median) | "
             "ζ RMS error % | ζ bias % | f half-width % | f half-width max/min | f RMS error % | warned |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for (noise, m, kind), rows in sorted(results.items()):
        f = np.array([r["f"] for r in rows])
        z = np.array([r["z"] for r in rows])
        fc = np.array([r["f_ci"] for r in rows])
        zc = np.array([r["z_ci"] for r in rows])
        cov_f = np.mean((fc[..., 0] <= TRUE_F) & (TRUE_F <= fc[..., 1]), axis=0)
        cov_z = np.mean((zc[..., 0] <= TRUE_Z) & (TRUE_Z <= zc[..., 1]), axis=0)
        hw_z = np.median((zc[..., 1] - zc[..., 0]) / 2 / TRUE_Z, axis=0) * 100
        hw_f = np.median((fc[..., 1] - fc[..., 0]) / 2 / TRUE_F, axis=0) * 100
        spread_f = np.max(fc[..., 1] - fc[..., 0], axis=0) / np.min(fc[..., 1] - fc[..., 0], axis=0)
        rms_z = np.sqrt(np.mean((z / TRUE_Z - 1) ** 2, axis=0)) * 100
        bias_z = np.mean(z / TRUE_Z - 1, axis=0) * 100
        rms_f = np.sqrt(np.mean((f / TRUE_F - 1) ** 2, axis=0)) * 100
        warned = np.mean([r["warned"] for r in rows])

        def fmt(v, p):
            return " / ".join(f"{x:.{p}f}" for x in v)
        lines.append(f"| {noise:.0%} | {m} | {kind} | {fmt(cov_f, 2)} | {fmt(cov_z, 2)} | {fmt(hw_z, 3)} | "
                     f"{fmt(rms_z, 3)} | {fmt(bias_z, 3)} | {fmt(hw_f, 4)} | {fmt(spread_f, 1)} | {fmt(rms_f, 4)} | {warned:.0%} |")
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=30)
    ap.add_argument("--noise", type=float, nargs="+", default=[0.01, 0.05, 0.1])
    ap.add_argument("--methods", nargs="+", default=list(modal.METHODS))
    ap.add_argument("--kinds", nargs="+", default=["noise", "total"])
    ap.add_argument("--duration", type=float, default=100.0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--cache", default="tests/bench/out/coverage", help="folder of cached runs (created)")
    args = ap.parse_args()
    Path(args.cache).mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    jobs = [(n, 1000 + s, args.duration, args.cache) for n in args.noise for s in range(args.seeds)]
    with ProcessPoolExecutor(args.workers) as pool:
        paths = list(pool.map(make_frf, jobs))
        t1 = time.perf_counter()
        out = list(pool.map(identify_one, [(p, args.methods, args.kinds) for p in paths]))
    results = {}
    for (noise, *_), rows in zip(jobs, out):
        for r in rows:
            results.setdefault((noise, r["method"], r["kind"]), []).append(r)
    cpu = {k: np.median([r["cpu"] for r in v]) for k, v in results.items()}
    print(f"{len(jobs)} realisations ({args.seeds} seeds x {len(args.noise)} noise levels), {args.duration:g} s "
          f"sweeps; FRFs {t1 - t0:.0f} s, identification {time.perf_counter() - t1:.0f} s wall, "
          f"{args.workers} workers\n")
    print(coverage_table(results))
    print("\nmedian CPU s per identify:", ", ".join(f"{m}/{k}: {v:.2f}" for (n, m, k), v in sorted(cpu.items())
                                                  if n == args.noise[0]))


if __name__ == "__main__":
    main()
