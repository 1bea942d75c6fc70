"""FRF memory: a 1000 s x 14 channel recording at 12.8 kHz, streamed from a lazily opened file.

The recording (717 MB of float32 samples, 1.4 GB as float64) is written once to a NetCDF file;
a fresh process then opens it lazily and estimates H1 + coherence at 0.5 Hz, 2/3 overlap.
Reported: peak Python allocations (tracemalloc) and peak resident set size (getrusage) of that
process (peak mark reset after imports, /proc/self/clear_refs), minus its RSS after imports — side by side with scipy.signal.csd/welch on the same data
held in memory (the naive way, which needs the whole recording as float64), one channel at a time.

Run:  python tests/bench/bench_frf_memory.py [--duration 1000] [--keep FILE]
"""

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

FS, N_CH = 12800.0, 14


def child(path, mode):
    import tracemalloc

    import scipy.signal as ss

    from hcdamp import ema

    rss0 = _status("VmRSS")
    Path("/proc/self/clear_refs").write_text("5")  # reset the peak-RSS mark (Linux)
    tracemalloc.start()
    t0 = time.perf_counter()
    if mode == "hcdamp":
        rec = ema.open_recording(path)
        ds = ema.estimate_frf(rec)
        rec.close()
        n_avg = ds.attrs["n_averages"]
    else:
        rec = ema.open_recording(path)
        data = rec["accel"].values.astype(np.float64)
        rec.close()
        kw = dict(fs=FS, window="hann", nperseg=25600, noverlap=17067)
        pxx = ss.welch(data[-1], **kw)[1]
        h1 = []
        for row in data[:-1]:  # one channel at a time: broadcasting all 13 would need ~8 GB here
            pxy = ss.csd(data[-1], row, **kw)[1]
            h1.append((pxy / pxx, np.abs(pxy) ** 2 / (pxx * ss.welch(row, **kw)[1])))
        n_avg = (data.shape[1] - 17067) // (25600 - 17067)
    seconds = time.perf_counter() - t0
    peak = tracemalloc.get_traced_memory()[1]
    rss = _status("VmHWM")
    print(json.dumps({"mode": mode, "seconds": seconds, "tracemalloc_peak_mb": peak / 2**20,
                      "rss_after_imports_mb": rss0, "rss_peak_mb": rss, "n_averages": n_avg}))


def _status(key):
    """A memory figure of this process from /proc/self/status, in MB."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(key + ":"):
            return int(line.split()[1]) / 1024
    raise KeyError(key)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--duration", type=float, default=1000.0)
    parser.add_argument("--keep", default=None, help="reuse / keep the recording file here")
    parser.add_argument("--child", nargs=2, metavar=("PATH", "MODE"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        return child(*args.child)
    from hcdamp import ema

    path = Path(args.keep) if args.keep else Path(tempfile.mkdtemp()) / "long.nc"
    if not path.exists():
        rng = np.random.default_rng(0)
        n = int(args.duration * FS)
        data = rng.standard_normal((N_CH, n), dtype=np.float32)
        rec = ema.make_recording(data, [f"{i + 1}Z" for i in range(N_CH - 1)] + ["base"], FS)
        ema.write_recording(rec, path)
        del rec, data
    size = path.stat().st_size / 2**20
    print(f"recording: {args.duration:g} s x {N_CH} ch at {FS:g} Hz, file {size:.0f} MB", file=sys.stderr)
    results = []
    for mode in ("hcdamp", "scipy"):
        out = subprocess.run([sys.executable, __file__, "--child", str(path), mode],
                             capture_output=True, text=True, check=True)
        results.append(json.loads(out.stdout.strip().splitlines()[-1]))
    print("| method | time (s) | tracemalloc peak (MB) | peak RSS (MB) | RSS after imports (MB) | averages |")
    print("|---|---|---|---|---|---|")
    for r in results:
        print(f"| {r['mode']} | {r['seconds']:.1f} | {r['tracemalloc_peak_mb']:.0f} | {r['rss_peak_mb']:.0f} | "
              f"{r['rss_after_imports_mb']:.0f} | {r['n_averages']} |")
    if not args.keep:
        path.unlink()


if __name__ == "__main__":
    main()
